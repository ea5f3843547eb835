"""herd.bench.against runs one command in this tree and in a commit's worktree, and compares them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from herd.bench.against import THIS, Run, compare, last_json, main, resolve_commit, summarize

PROBE = """import json, multiprocessing, pathlib, sys
import herd


def where(_):
    import herd
    return herd.__file__


if __name__ == "__main__":
    with multiprocessing.get_context("spawn").Pool(1) as pool:  # as the learner and eval workers start
        child = pool.map(where, [0])[0]
    version = {version} * (10 if "--fast" in sys.argv else 1)
    out = pathlib.Path(sys.argv[1])
    (out / "rows.csv").write_text("row " + str({rows}))
    print("noise before the record")
    record = {{"version": version, "ms": 10.0 * version, "name": "probe"}}
    print(json.dumps({{**record, "herd": herd.__file__, "child_herd": child}}))
"""


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True).stdout


def _commit_probe(repo: Path, version: int, rows: int) -> str:
    """A `herd` package (the installed herd's name, so its editable finder must not win) with the probe."""
    (repo / "herd").mkdir(exist_ok=True)
    (repo / "herd" / "__init__.py").write_text("")
    (repo / "herd" / "probe.py").write_text(PROBE.format(version=version, rows=rows))
    _git(repo, "add", "herd")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", f"v{version}")
    return _git(repo, "rev-parse", "HEAD").strip()


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    return repo


def test_each_tree_runs_its_own_code_and_the_ratio_is_this_over_the_commit(repo: Path) -> None:
    old = _commit_probe(repo, version=1, rows=7)
    _commit_probe(repo, version=3, rows=7)
    s = compare(old[:8], "herd.probe", ["{out}"], rounds=2, files=["rows.csv"], progress=False, repo=repo)
    base = s["baseline"]
    assert [r["version"] for r in s["records"][base]] == [1, 1]
    assert [r["version"] for r in s["records"][THIS]] == [3, 3]
    assert s["this_over_baseline"]["ms"] == pytest.approx(3.0)
    assert s["files_match"] == {"rows.csv": True}
    tree = repo / ".bench-trees" / old[:12]
    for record in s["records"][base]:  # the commit's herd, in the command and in its child processes
        assert Path(record["herd"]).parent.parent == tree and Path(record["child_herd"]).parent.parent == tree
    for record in s["records"][THIS]:
        assert Path(record["herd"]).parent.parent == repo and Path(record["child_herd"]).parent.parent == repo


def test_also_adds_arguments_in_this_tree_only(repo: Path) -> None:
    old = _commit_probe(repo, version=1, rows=7)
    s = compare(old, "herd.probe", ["{out}"], rounds=1, progress=False, repo=repo, also=["--fast"])
    assert [r["version"] for r in s["records"][s["baseline"]]] == [1]
    assert [r["version"] for r in s["records"][THIS]] == [10]
    assert s["this_tree_also"] == ["--fast"]


def test_differing_files_are_reported(repo: Path) -> None:
    old = _commit_probe(repo, version=1, rows=7)
    _commit_probe(repo, version=2, rows=8)
    s = compare(old, "herd.probe", ["{out}"], rounds=1, files=["rows.csv"], progress=False, repo=repo)
    assert s["files_match"] == {"rows.csv": False}


def test_unknown_commit_is_one_clear_error(repo: Path) -> None:
    _commit_probe(repo, version=1, rows=1)
    with pytest.raises(ValueError, match="'deadbeef' is not a commit"):
        resolve_commit("deadbeef", repo)
    assert not (repo / ".bench-trees").exists()


def test_a_failing_command_names_the_tree(repo: Path) -> None:
    old = _commit_probe(repo, version=1, rows=1)
    with pytest.raises(RuntimeError, match="herd.probe failed in commit"):
        compare(old, "herd.probe", [], rounds=1, progress=False, repo=repo)  # no {out}: sys.argv[1] missing


def test_file_without_out_placeholder_is_refused(repo: Path) -> None:
    old = _commit_probe(repo, version=1, rows=1)
    with pytest.raises(ValueError, match="no argument of the command contains"):
        compare(old, "herd.probe", ["x"], files=["rows.csv"], progress=False, repo=repo)


def test_last_json_skips_other_lines() -> None:
    assert last_json('start\n{"a": 1}\n{broken\nend\n') == {"a": 1}
    assert last_json("no record") == {}


def test_summarize_ignores_booleans_and_strings() -> None:
    runs = {THIS: [Run(2.0, {"ms": 4.0, "ok": True, "n": "x"})], "commit c": [Run(1.0, {"ms": 8.0, "ok": True})]}
    s = summarize(runs, "commit c")
    assert s["this_over_baseline"] == {"wall_s": 2.0, "ms": 0.5}


def test_cli_without_separator_prints_usage(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["c9ed12a"]) == 2
    assert "usage" in capsys.readouterr().err


def test_cli_typo_commit_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["no-such-commit-xyz", "--", sys.executable]) == 1
    assert "is not a commit" in capsys.readouterr().err
