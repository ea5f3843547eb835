"""The README's results table is what the committed lite-60k evaluations give, and follows them when they change."""

import csv
import shutil
from pathlib import Path

import pytest

from herd.evaluation import readme_table
from herd.evaluation.paper_tables import TablesError

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / readme_table.RUNS


def test_the_readme_block_is_what_the_committed_evaluations_give():
    readme = (ROOT / "README.md").read_text()
    expected = readme_table.replace_block(readme, readme_table.table_text())
    assert readme == expected, "the README's results table is stale: python -m herd.evaluation.readme_table"


def _copy_run(src: Path, root: Path) -> Path:
    """The run's config, score and evaluations (not its network or logs) under root's runs folder."""
    dest = root / readme_table.RUNS / src.name
    (dest / "checkpoints" / "best").mkdir(parents=True)
    for name in ("config.json", "score.json"):
        shutil.copy(src / "checkpoints" / "best" / name, dest / "checkpoints" / "best" / name)
    shutil.copytree(src / "eval", dest / "eval")
    return dest


def _readme(root: Path) -> Path:
    path = root / "README.md"
    path.write_text(f"# title\n\n{readme_table.BEGIN}\nold\n{readme_table.END}\n\nafter\n")
    return path


def test_a_changed_episode_changes_the_table_and_check_fails_until_rewritten(tmp_path):
    run = _copy_run(RUNS / "herd_seed0", tmp_path)
    readme = _readme(tmp_path)
    assert readme_table.main(["--readme", str(readme)]) == 0
    written = readme.read_text()
    assert written.startswith("# title\n\n") and written.endswith(f"{readme_table.END}\n\nafter\n")
    assert "| HeRD | I |" in written and "| SAM" not in written  # only the runs present
    assert readme_table.main(["--readme", str(readme), "--check"]) == 0

    episodes = next(p for p in (run / "eval").iterdir() if "+" not in p.name) / "episodes.csv"  # eval seed 1
    rows = list(csv.DictReader(episodes.open()))
    rows[0]["boxes"] = str(int(rows[0]["boxes"]) - 8)  # one small_empty episode delivers 8 fewer boxes
    with episodes.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    assert readme_table.main(["--readme", str(readme), "--check"]) == 1
    assert readme_table.main(["--readme", str(readme)]) == 0
    assert readme.read_text() != written


def test_a_run_without_its_second_eval_seed_is_named(tmp_path):
    run = _copy_run(RUNS / "herd_seed0", tmp_path)
    for folder in (run / "eval").glob("*+eval.seed=2"):
        shutil.rmtree(folder)
    with pytest.raises(TablesError, match="no committed evaluation on eval seed 2"):
        readme_table.table_text(tmp_path)


def test_the_markers_must_each_appear_once():
    with pytest.raises(ValueError, match="exactly once"):
        readme_table.replace_block("no markers here\n", "block\n")
    twice = f"{readme_table.BEGIN}\n{readme_table.END}\n{readme_table.END}\n"
    with pytest.raises(ValueError, match="exactly once"):
        readme_table.replace_block(twice, "block\n")
