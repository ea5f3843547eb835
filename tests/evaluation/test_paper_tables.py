"""python -m herd.tables: the paper's tables from tiny real runs, their numbers the pooled episodes, evaluated once."""

import contextlib
import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

import herd.evaluation.plan
from herd.evaluation.paper_tables import PAPER, RunPlan, pool
from herd.tables import main

CONF = str(Path(__file__).resolve().parents[2] / "conf")
TINY = (
    "+experiment=sam",
    "env=small_empty",
    "env.inactivity_cutoff=4",
    "qnet.kwargs.widths=[8,8,8]",
    "qnet.kwargs.blocks=[0,0,0]",
    "trainer.total_steps=10",
    "trainer.learning_starts=5",
    "trainer.batch_size=2",
    "trainer.buffer_size=16",
    "run.log_every=1",
    "eval.episodes=0",
    "run.progress_bar=false",
    "run.threads=1",
    "logger=csv",
)
# the SAM run also keeps a best checkpoint (a periodic evaluation of one episode); the others only `last`
RUNS = {
    "sam": ("seed=0", "run.eval_every=5", "run.eval_episodes=1"),
    "nodiff_1": ("name=no_diffusion", "seed=1"),
    "nodiff_2": ("name=no_diffusion", "seed=2"),
}
ARGS = ("--episodes", "2", "--layouts", "small_empty", "--curves", "no_diffusion")


def _train(run_dir: Path, *overrides: str) -> None:
    from herd.train import train

    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        cfg = compose("config", overrides=[*TINY, *overrides])
    train(cfg, run_dir)


@pytest.fixture(scope="module")
def runs(tmp_path_factory, one_torch_thread) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("runs")
    for key, overrides in RUNS.items():
        _train(root / key, *overrides)
    return {key: root / key for key in RUNS}


@pytest.fixture(scope="module")
def tables(runs, tmp_path_factory) -> tuple[Path, str]:
    """The command run once on the three runs (with one GIF per evaluation): (out folder, stdout)."""
    out = tmp_path_factory.mktemp("tables")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        main([*map(str, runs.values()), "--out", str(out), "--videos", "1", *ARGS])
    return out, printed.getvalue()


def _episodes(eval_dir: Path) -> list[dict]:
    with open(eval_dir / "episodes.csv", newline="") as f:
        return [r for r in csv.DictReader(f) if r["layout"] == "small_empty"]


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _eval_dirs(out: Path) -> dict[str, Path]:
    return {Path(r["run"]).name: Path(r["eval_dir"]) for r in json.loads((out / "runs.json").read_text())["runs"]}


def test_the_tables_hold_the_pooled_episodes_of_every_seed(runs, tables):
    out, stdout = tables
    dirs = _eval_dirs(out)
    assert dirs["sam"].name.startswith("best_step_") and dirs["nodiff_1"].name.startswith("step_")
    assert f"{runs['nodiff_1']}: no best checkpoint, using last" in stdout

    (row,) = _csv(out / "table2.csv")  # no_diffusion: the one ablation given, on the one layout asked for
    pooled = _episodes(dirs["nodiff_1"]) + _episodes(dirs["nodiff_2"])
    assert len(pooled) == 4 and row["experiment"] == "no_diffusion" and row["environment"] == "SmallEmpty"
    assert (int(row["seeds"]), int(row["episodes"]), row["training_seeds"]) == (2, 4, "1;2")
    for metric in ("boxes", "distance"):
        values = np.array([float(r[metric]) for r in pooled])
        assert float(row[f"{metric}_mean"]) == pytest.approx(values.mean())
        assert float(row[f"{metric}_std"]) == pytest.approx(values.std())  # population std, as the paper
    distances = np.array([float(r["distance"]) for r in pooled])
    assert distances.std() != pytest.approx(distances.std(ddof=1))  # so the check above tells the two apart
    per_seed = [np.mean([float(r["distance"]) for r in _episodes(dirs[k])]) for k in ("nodiff_1", "nodiff_2")]
    assert [float(v) for v in row["distance_per_seed"].split(";")] == pytest.approx(per_seed, abs=1e-4)
    assert float(row["paper_distance_mean"]) == PAPER["no_diffusion"]["small_empty"][2] == 130

    (sam,) = _csv(out / "table1.csv")  # HeRD not given: only the SAM row
    sam_eps = _episodes(dirs["sam"])
    assert (sam["experiment"], int(sam["seeds"]), int(sam["episodes"])) == ("sam", 1, 2)
    assert float(sam["distance_mean"]) == pytest.approx(np.mean([float(r["distance"]) for r in sam_eps]))
    assert (float(sam["paper_boxes_mean"]), float(sam["paper_boxes_std"])) == (9.90, 0.30)

    table1, table2 = (out / "table1.md").read_text(), (out / "table2.md").read_text()
    assert table1 in stdout + "\n" and table2 in stdout + "\n"  # printed as written
    assert "Not given (no runs): HeRD." in table1 and "Only diffusion policy" in table2
    assert (
        f"| No diffusion policy | SmallEmpty | {float(row['boxes_mean']):.2f} ± {float(row['boxes_std']):.2f} "
        in table2
    )

    record = json.loads((out / "runs.json").read_text())
    assert (record["eval_seed"], record["episodes"]) == (1, 2)
    assert [r["evaluated_now"] for r in record["runs"]] == [True, True, True]
    for r in record["runs"]:
        assert Path(r["checkpoint"], "state.pt").is_file() and r["layouts"] == ["small_empty"]
        assert len(r["videos"]) == 1 and Path(r["videos"][0]).is_file()  # --videos 1: one GIF per evaluation


def test_pooling_weighs_every_episode_not_every_seed():
    """Seeds with unequal episode counts: the pooled mean and population std, not the mean of the seed means."""

    def plan(seed: int, boxes: list[int]) -> RunPlan:
        rows = [{"layout": "small_empty", "boxes": b, "distance": 10.0 * b} for b in boxes]
        config = {"name": "herd", "seed": seed, "env": {"layout": "large_mixed"}}
        return RunPlan(Path(f"r{seed}"), Path("c"), config, ["small_empty"], Path("e"), rows=rows)

    stats = pool([plan(0, [10, 10]), plan(1, [7])])["herd"]["small_empty"]
    assert stats["boxes_mean"] == pytest.approx(9.0) and stats["boxes_std"] == pytest.approx(np.std([10, 10, 7]))
    assert stats["boxes_per_seed"] == [10.0, 7.0] and (stats["seeds"], stats["episodes"]) == (2, 3)


def test_a_second_invocation_evaluates_nothing(runs, tables, tmp_path, monkeypatch, capsys):
    out, _ = tables
    held = {p: p.stat().st_mtime_ns for d in _eval_dirs(out).values() for p in d.rglob("*")}

    def refuse(*args, **kwargs):
        raise AssertionError("an episode was played again")

    monkeypatch.setattr(herd.evaluation.plan, "run_episodes", refuse)
    link = tmp_path / "latest"  # what `runs/no_diffusion/*` also matches: herd.train's link to the newest run
    link.symlink_to(runs["nodiff_2"], target_is_directory=True)
    main([*map(str, runs.values()), str(link), "--out", str(tmp_path), *ARGS])
    assert {p: p.stat().st_mtime_ns for d in _eval_dirs(out).values() for p in d.rglob("*")} == held
    stdout = capsys.readouterr().out
    assert stdout.count("kept from") == 3 and f"{link} and {runs['nodiff_2']} are one run (a link)" in stdout
    for name in ("table1.csv", "table2.csv", "table1.md", "table2.md"):
        assert (tmp_path / name).read_text() == (out / name).read_text()
    assert not json.loads((tmp_path / "runs.json").read_text())["runs"][0]["evaluated_now"]


def test_the_curves_figure_is_written_and_skipped_without_logs(runs, tables, tmp_path, capsys):
    out, _ = tables
    assert (out / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    main([str(runs["sam"]), "--out", str(tmp_path), "--episodes", "2", "--layouts", "small_empty"])
    assert "curves.png not written: no training logs for herd, no_diffusion" in capsys.readouterr().out
    assert not (tmp_path / "curves.png").exists() and (tmp_path / "table1.md").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{tmp}"], "is not a run folder or checkpoint"),
        (["{nodiff_1}", "{nodiff_1}/checkpoints"], "is the run {nodiff_1} again"),
        (["{nodiff_1}", "--episodes", "3"], "episodes, not the 3 asked for"),  # another seed: its own folder
        (["{nodiff_1}", "--episodes", "3"], "holds 2 small_empty episodes, not the 3 asked for"),
    ],
)
def test_bad_input_is_one_line_and_plays_nothing(runs, tables, tmp_path, monkeypatch, capsys, args, message):
    def refuse(*a, **k):
        raise AssertionError("an episode ran before the input was checked")

    monkeypatch.setattr(herd.evaluation.plan, "run_episodes", refuse)
    names = {"tmp": tmp_path, **runs}
    argv = [a.format(**names) for a in args]
    with pytest.raises(SystemExit) as exit_info:
        main(["--out", str(tmp_path / "out"), "--episodes", "2", "--layouts", "small_empty", *argv])
    err = capsys.readouterr().err
    assert exit_info.value.code == 1 and err.count("\n") == 1 and message.format(**names) in err
    assert not (tmp_path / "out").exists()


def test_a_negative_thread_count_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path), "--out", str(tmp_path / "out"), "--threads", "-1"])
    assert exit_info.value.code == 2 and "--threads must be >= 0" in capsys.readouterr().err


def test_odometry_stands_beside_distance_and_older_episodes_show_a_dash():
    from herd.evaluation.paper_tables import CSV_FIELDS, csv_text, markdown, table_rows

    def plan(name: str, rows: list[dict]) -> RunPlan:
        config = {"name": name, "seed": 0, "env": {"layout": "large_mixed"}}
        return RunPlan(Path(name), Path("c"), config, ["small_empty"], Path("e"), rows=rows)

    new = [
        {"layout": "small_empty", "boxes": "5", "distance": d, "odometry": o}
        for d, o in (("90", "110"), ("110", "150"))
    ]
    old = [{"layout": "small_empty", "boxes": "9", "distance": "90"}]  # an episodes.csv from before the column
    pooled = pool([plan("herd", new), plan("sam", old)])
    assert pooled["herd"]["small_empty"]["odometry_mean"] == pytest.approx(130.0)
    assert pooled["herd"]["small_empty"]["odometry_per_seed"] == [130.0]
    rows = table_rows(pooled, ("sam", "herd"), ("small_empty",))
    assert list(CSV_FIELDS[-3:]) == ["odometry_mean", "odometry_std", "odometry_per_seed"]  # appended
    assert csv_text(rows).splitlines()[2].endswith(",130.0,20.0,130.0000")
    text = markdown("T", rows, [], 2, 1)
    assert "| distance (m) | paper distance | odometry (m) | seeds |" in text
    assert "| 100 ± 10 | 115 ± 23 | 130 ± 20 | 1 | 2 |" in text  # HeRD
    assert "| 90 ± 0 | 219 ± 76 | - | 1 | 1 |" in text  # SAM, held from before
    assert "chord sum" in text and "integrated length" in text
