"""End to end: train a few hundred steps, kill, resume, evaluate; the resumed run equals an uninterrupted one."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from herd.io.checkpoint import load_checkpoint, resolve_checkpoint

TINY = [
    "+experiment=sam",
    "env=small_empty",
    "trainer.total_steps=100",
    "trainer.learning_starts=16",
    "trainer.batch_size=4",
    "trainer.buffer_size=64",
    "run.checkpoint_every=24",
    "run.log_every=20",
    "env.inactivity_cutoff=6",
    "eval.episodes=1",
    "eval.videos=0",
    "logger=csv",
    "run.progress_bar=false",
]
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled"}


def _train(run_dir: Path, extra: tuple[str, ...] = ()) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "herd.train", *TINY, *extra, f"hydra.run.dir={run_dir}"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV)


def _final_weights(run_dir: Path) -> dict[str, torch.Tensor]:
    state, _ = load_checkpoint(resolve_checkpoint(run_dir))
    assert state["counters"]["frames"] == 116
    return state["qnet"]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("full")
    proc = _train(run_dir)
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, out
    return run_dir


def test_killed_and_resumed_run_ends_with_the_same_weights(uninterrupted, tmp_path):
    run_dir = tmp_path / "killed"
    proc = _train(run_dir)
    pointer = run_dir / "checkpoints" / "last"
    deadline = time.time() + 300
    while not pointer.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    killed_at = load_checkpoint(resolve_checkpoint(run_dir))[0]["counters"]["frames"]
    assert killed_at < 116

    again = _train(run_dir)
    out, _ = again.communicate(timeout=300)
    assert again.returncode == 0, out
    assert "resuming from" in out
    result = json.loads(next(line for line in out.splitlines() if line.startswith('{"frames"')))
    assert result["finished"] and result["resumed_from"]
    want, got = _final_weights(uninterrupted), _final_weights(run_dir)
    assert want.keys() == got.keys()
    for key in want:
        assert torch.equal(want[key], got[key]), key


def test_run_folder_has_logs_eval_and_a_self_describing_checkpoint(uninterrupted):
    folder = resolve_checkpoint(uninterrupted)
    state, config = load_checkpoint(folder)
    assert config["qnet"]["name"] == "lite" and config["trainer"]["total_steps"] == 100
    assert (folder / "buffer").is_dir() and not (folder / "buffer" / "prefetch.pkl").exists()
    assert set(state) >= {"qnet", "loss", "optimizer", "updater", "egreedy", "counters", "rng"}
    assert list((uninterrupted / "logs").rglob("*.csv")), "no CSV metrics written"
    assert list((uninterrupted / "logs").rglob("eval/dqn/small_empty/boxes_mean.csv")), "no eval/ metrics logged"
    summary = json.loads((uninterrupted / "eval" / "step_00000116" / "summary.json").read_text())
    assert summary["dqn"]["small_empty"]["episodes"] == 1


def test_evaluate_compares_with_random_on_shared_seeds(uninterrupted, tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "herd.evaluate",
            str(uninterrupted),
            "--episodes",
            "2",
            "--baseline",
            "random",
            "--videos",
            "1",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "| dqn | small_empty |" in out.stdout and "| random | small_empty |" in out.stdout
    rows = list(csv.DictReader((tmp_path / "episodes.csv").open()))
    assert len(rows) == 4
    layouts = {p: [r["layout_id"] for r in rows if r["policy"] == p] for p in ("dqn", "random")}
    assert layouts["dqn"] == layouts["random"] and len(set(layouts["dqn"])) == 2  # same rooms, two of them
    assert sorted(p.name for p in (tmp_path / "videos").iterdir()) == [
        "dqn_small_empty_ep00.gif",
        "random_small_empty_ep00.gif",
    ]


def test_another_config_is_refused_with_a_clear_error(uninterrupted):
    proc = _train(uninterrupted, ("trainer.lr=0.5",))
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0
    assert "holds another run" in out and "this one has trainer.lr=0.5" in out


MINI = ["trainer.batch_size=2", "trainer.buffer_size=16", "logger=none", "run.progress_bar=false"]


def _train_to_end(*overrides: str) -> None:
    """A tiny training run in a subprocess that must succeed."""
    cmd = [sys.executable, "-m", "herd.train", *overrides, *MINI]
    out = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr


def test_herd_experiment_trains_on_mixed_rooms_and_evaluates_the_four_layouts(tmp_path):
    diffusion = Path(__file__).resolve().parents[2] / "experiments" / "diffusion_paths" / "checkpoint_best"
    _train_to_end(
        "+experiment=herd",
        f"policy.checkpoints.diffusion={diffusion}",
        "trainer.total_steps=12",
        "trainer.learning_starts=6",
        "eval.episodes=1",
        "eval.videos=0",
        "env.inactivity_cutoff=3",
        f"hydra.run.dir={tmp_path}",
    )
    (folder,) = (tmp_path / "eval").glob("step_*")  # the final step's folder, as herd.evaluate names it
    summary = json.loads((folder / "summary.json").read_text())
    assert sorted(summary["herd"]) == ["large_columns", "large_divider", "small_columns", "small_empty"]
    _, config = load_checkpoint(resolve_checkpoint(tmp_path))
    assert config["env"]["layout"] == "large_mixed" and config["reward"]["progress"] == "max"


# --- periodic evaluation and the best checkpoint --------------------------------------------------------
WITH_EVAL = ("run.eval_every=24", "run.eval_episodes=1")


def _logged(run_dir: Path, name: str) -> list[tuple[int, float]]:
    """(step, value) rows of one CSV scalar."""
    (path,) = (run_dir / "logs").rglob(f"scalars/{name}.csv")
    return [(int(step), float(value)) for step, value in (line.split(",") for line in path.read_text().split())]


@pytest.fixture(scope="module")
def with_eval(tmp_path_factory) -> tuple[Path, str]:
    run_dir = tmp_path_factory.mktemp("with_eval")
    proc = _train(run_dir, WITH_EVAL)
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, out
    return run_dir, out


def test_periodic_evaluation_does_not_change_training(uninterrupted, with_eval):
    want, got = _final_weights(uninterrupted), _final_weights(with_eval[0])
    for key in want:
        assert torch.equal(want[key], got[key]), key


def test_best_checkpoint_is_taken_at_an_evaluation_and_outlives_pruning(with_eval):
    run_dir, _ = with_eval
    checkpoints = run_dir / "checkpoints"
    score = json.loads((checkpoints / "best" / "score.json").read_text())
    assert set(score) == {"step", "boxes", "distance", "episodes", "layouts", "eval_seed"}
    assert (score["episodes"], score["layouts"], score["eval_seed"]) == (1, ["small_empty"], 1000)
    evals = [step for step, _ in _logged(run_dir, "val/boxes")]
    assert len(evals) >= 3 and all(step >= 24 * k for k, step in enumerate(evals, 1))
    # eval_every == checkpoint_every: both are taken at the same episode ends
    kept = sorted(int(p.name[5:]) for p in checkpoints.glob("step_*"))
    assert len(kept) == 3 and set(kept[:-1]) <= set(evals) and kept[-1] == 116  # older ones were pruned
    assert score["step"] in evals
    best_values = [value for _, value in _logged(run_dir, "val/best_boxes")]
    assert best_values[-1] == score["boxes"] == max(value for _, value in _logged(run_dir, "val/boxes"))
    state, _ = load_checkpoint(checkpoints / "best")
    assert state["counters"]["frames"] == score["step"] and not (checkpoints / "best" / "buffer").exists()
    assert resolve_checkpoint(run_dir).name == "step_00000116"  # `last` is still the latest step


def test_final_evaluation_reports_last_and_best_on_the_test_seeds(with_eval, tmp_path):
    from herd.evaluate import main as evaluate_main

    run_dir, out = with_eval
    step = json.loads((run_dir / "checkpoints" / "best" / "score.json").read_text())["step"]
    assert "last checkpoint (step 116)" in out and f"best checkpoint (step {step}," in out
    assert out.count("| dqn | small_empty |") == 2
    best_eval = run_dir / "eval" / f"best_step_{step:08d}" / "summary.json"
    assert json.loads(best_eval.read_text())["dqn"]["small_empty"]["episodes"] == 1
    assert f"results written to {run_dir / 'eval' / 'step_00000116'}" in out
    assert _logged(run_dir, "eval_best/dqn/small_empty/boxes_mean")
    evaluate_main([str(run_dir / "checkpoints" / "best"), "--episodes", "1", "--out", str(tmp_path)])
    assert (tmp_path / "episodes.csv").read_text().count("\n") == 2


def test_a_resumed_run_keeps_a_better_earlier_best(tmp_path):
    overrides = (*WITH_EVAL, "trainer.total_steps=20", "eval.episodes=0")
    first = _train(tmp_path, (*overrides, "run.max_wall_minutes=1e-9"))  # stops at the first episode end
    out, _ = first.communicate(timeout=300)
    assert first.returncode == 0 and '"finished": false' in out, out
    last = resolve_checkpoint(tmp_path)
    best = tmp_path / "checkpoints" / "best"
    best.mkdir()
    for name in ("state.pt", "config.json"):
        (best / name).write_bytes((last / name).read_bytes())
    planted = {"step": 1, "boxes": 99.0, "distance": 0.0, "episodes": 1, "layouts": ["small_empty"], "eval_seed": 1000}
    (best / "score.json").write_text(json.dumps(planted))

    again = _train(tmp_path, overrides)
    out, _ = again.communicate(timeout=300)
    assert again.returncode == 0 and "resuming from" in out, out
    assert json.loads((best / "score.json").read_text()) == planted
    assert _logged(tmp_path, "val/boxes") and {v for _, v in _logged(tmp_path, "val/best_boxes")} == {99.0}


# --- in this process: one logger per run, closed even when the run fails ------------------------------
CONF = str(Path(__file__).resolve().parents[2] / "conf")


def _compose(*overrides: str):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=[*TINY, *overrides])


def _spy_loggers(mp: pytest.MonkeyPatch) -> list:
    """Every logger built from now on, wherever build_logger is called from."""
    from herd.training import builders, run_logger

    built, real = [], builders.build_logger

    def spy(cfg, run_dir):
        built.append(real(cfg, run_dir))
        return built[-1]

    mp.setattr(builders, "build_logger", spy)
    mp.setattr(run_logger, "build_logger", spy)
    return built


def _closed(logger) -> bool:
    """A CSV logger is closed once every scalar file it opened is."""
    return bool(logger.experiment.files) and all(f.closed for f in logger.experiment.files.values())


@pytest.fixture(scope="module")
def failed_eval(tmp_path_factory) -> tuple[Path, list]:
    """A tiny run trained in this process whose final evaluation raises: (run folder, loggers built)."""
    import herd.evaluation.plan
    from herd.train import train

    def broken_prepare(*args, **kwargs):
        raise RuntimeError("evaluation failed")

    run_dir = tmp_path_factory.mktemp("failed_eval")
    with pytest.MonkeyPatch.context() as mp:
        built = _spy_loggers(mp)
        mp.setattr(herd.evaluation.plan, "prepare", broken_prepare)
        with pytest.raises(RuntimeError, match="evaluation failed"):
            train(_compose(*WITH_EVAL), run_dir)
    return run_dir, built


def test_a_run_has_one_logger_closed_also_when_it_fails(failed_eval):
    run_dir, built = failed_eval
    assert len(built) == 1 and _closed(built[0])
    assert _logged(run_dir, "train/loss") and _logged(run_dir, "val/boxes")


def test_a_rerun_logs_its_evaluation_with_its_one_logger_and_closes_it(failed_eval, tmp_path, monkeypatch):
    import shutil

    from herd.train import train

    shutil.copytree(failed_eval[0], tmp_path, dirs_exist_ok=True)
    built = _spy_loggers(monkeypatch)
    result = train(_compose(*WITH_EVAL), tmp_path)
    assert result["finished"] and result["eval"]["dqn"]["small_empty"]["episodes"] == 1 and result["eval_best"]
    assert len(built) == 1 and _closed(built[0])
    best_step = json.loads((tmp_path / "checkpoints" / "best" / "score.json").read_text())["step"]
    for name in ("step_00000116", f"best_step_{best_step:08d}"):  # herd.evaluate's folders for them
        assert (tmp_path / "eval" / name / "summary.json").is_file()
    assert _logged(tmp_path, "eval/dqn/small_empty/boxes_mean") and _logged(
        tmp_path, "eval_best/dqn/small_empty/boxes_mean"
    )


def test_rerunning_a_finished_run_does_not_load_its_replay_buffer(failed_eval, tmp_path, monkeypatch):
    import shutil

    from herd.train import train

    def refuse(buffer, path):
        raise AssertionError(f"loaded the replay buffer {path}")

    shutil.copytree(failed_eval[0], tmp_path, dirs_exist_ok=True)
    monkeypatch.setattr("herd.training.dqn_trainer.load_replay", refuse)
    result = train(_compose(*WITH_EVAL, "eval.episodes=0"), tmp_path)
    assert result["finished"] and result["resumed_from"].endswith("step_00000116")


# --- a path low level needs the matching policy type and a trained diffusion checkpoint -------------------
@pytest.mark.parametrize(("low_level", "policy_type"), [("diffusion", "q_diffusion"), ("herd", "herd")])
def test_the_trainer_refuses_a_low_level_without_its_policy_type(low_level, policy_type, tmp_path):
    from herd.training.dqn_trainer import DQNTrainer

    with pytest.raises(ValueError, match=f"env.low_level={low_level} trains policy.type={policy_type}"):
        DQNTrainer(_compose(f"env.low_level={low_level}"), tmp_path)
    assert not any(tmp_path.iterdir())


def test_herd_train_refuses_a_missing_diffusion_checkpoint_at_start_up(tmp_path):
    missing = tmp_path / "no_such_run"
    proc = _train(tmp_path, ("env.low_level=herd", "policy.type=herd", f"+policy.checkpoints.diffusion={missing}"))
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0
    assert f"policy.checkpoints.diffusion={missing}" in out and "+experiment=diffusion" in out, out
    assert not (tmp_path / "checkpoints").exists()


def test_a_run_whose_newest_checkpoint_is_truncated_resumes_from_the_one_before(failed_eval, tmp_path, caplog):
    import shutil

    from herd.training.dqn_trainer import DQNTrainer

    shutil.copytree(failed_eval[0] / "checkpoints", tmp_path / "checkpoints")
    steps = sorted(p.name for p in (tmp_path / "checkpoints").glob("step_*"))
    newest = tmp_path / "checkpoints" / steps[-1] / "state.pt"
    newest.write_bytes(newest.read_bytes()[: newest.stat().st_size // 2])  # killed while the disk wrote it
    with caplog.at_level("WARNING"):
        trainer = DQNTrainer(_compose(*WITH_EVAL), tmp_path)
    assert trainer.resumed_from.name == steps[-2] and trainer.frames == int(steps[-2][5:])
    messages = " ".join(r.getMessage() for r in caplog.records)
    assert f"{steps[-1]} is not intact" in messages and "no replay buffer" in messages


def test_a_rerun_shows_the_stored_evaluation_instead_of_overwriting_it(failed_eval, tmp_path, monkeypatch, capsys):
    import shutil

    import herd.evaluation.plan
    from herd.train import train

    shutil.copytree(failed_eval[0], tmp_path, dirs_exist_ok=True)
    first = train(_compose(*WITH_EVAL), tmp_path)
    stored = (tmp_path / "eval" / "step_00000116" / "summary.json").read_text()
    capsys.readouterr()

    def refuse(*args, **kwargs):
        raise AssertionError("evaluated again")

    monkeypatch.setattr(herd.evaluation.plan, "run_episodes", refuse)
    again = train(_compose(*WITH_EVAL, "eval.episodes=3"), tmp_path)  # other eval options: still not redone
    out = capsys.readouterr().out
    assert again["eval"] == first["eval"] and again["eval_best"] == first["eval_best"]
    assert f"last checkpoint (step 116), kept from {tmp_path / 'eval' / 'step_00000116'}" in out
    assert "eval.overwrite=true" in out and out.count("| dqn | small_empty |") == 2
    assert (tmp_path / "eval" / "step_00000116" / "summary.json").read_text() == stored
