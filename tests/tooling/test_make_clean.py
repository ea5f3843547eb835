"""`make clean` removes only what make rebuilds; `make clean-runs` knows where herd writes results and
deletes them only with CONFIRM=1."""

import shutil
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
ROOT = Path(__file__).resolve().parents[2]
REBUILT = (".venv/bin", "herd.egg-info", ".pytest_cache", ".ruff_cache", "herd/__pycache__")
RESULTS = ("runs/sam/experiment-sam/checkpoints", "data/demos/chunks")


def _tree(tmp_path: Path) -> Path:
    shutil.copy(ROOT / "Makefile", tmp_path / "Makefile")
    for folder in (*REBUILT, *RESULTS):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "file").write_text("x")
    return tmp_path


def _make(tree: Path, *args: str) -> subprocess.CompletedProcess:
    out = subprocess.run(["make", "-C", str(tree), *args], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    return out


def test_make_clean_keeps_the_results(tmp_path):
    tree = _tree(tmp_path)
    _make(tree, "clean")
    assert not any((tree / folder).exists() for folder in REBUILT)
    assert all((tree / folder / "file").exists() for folder in RESULTS)


def test_clean_runs_lists_the_results_and_deletes_them_only_when_confirmed(tmp_path):
    tree = _tree(tmp_path)
    listed = _make(tree, "clean-runs").stdout
    assert "runs" in listed and "data" in listed and "CONFIRM=1" in listed
    assert all((tree / folder / "file").exists() for folder in RESULTS)
    _make(tree, "clean-runs", "CONFIRM=1")
    assert not (tree / "runs").exists() and not (tree / "data").exists()
    assert (tree / ".venv/bin/file").exists()
    assert "no results" in _make(tree, "clean-runs").stdout
