"""The README, docs/ and the experiments' READMEs speak to a reader of the repository: no pointers to an
issue tracker they cannot see or to folders of the machine they were written on, and every repository
path they name as shipped is in the tree."""

import itertools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ISSUE = re.compile(r"\bissues? #?\d+", re.IGNORECASE)
MACHINE_PATH = re.compile(r"(?<![\w.:/~-])/(?:work|tmp|home|root|mnt|Users|scratch)/")
REPO_PATH = re.compile(r"`((?:experiments|herd|conf|tests|docs)/[^`\s]*)`")


def _texts() -> list[Path]:
    found = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    found += sorted((ROOT / "experiments").glob("*.md")) + sorted((ROOT / "experiments").glob("*/README.md"))
    return [p for p in found if p.is_file()]


def _hits(pattern: re.Pattern, text: str) -> list[str]:
    return [f"line {text.count(chr(10), 0, m.start()) + 1}: {m.group(0)}" for m in pattern.finditer(text)]


def test_the_documents_are_found():
    names = {str(p.relative_to(ROOT)) for p in _texts()}
    assert {"README.md", "docs/results.md", "experiments/tables_60k/README.md"} <= names


@pytest.mark.parametrize("path", _texts(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_issue_numbers_or_machine_paths(path):
    text = path.read_text()
    assert not _hits(ISSUE, text), f"say what the thing is instead of its issue number: {_hits(ISSUE, text)}"
    assert not _hits(MACHINE_PATH, text), f"a path of the machine it was written on: {_hits(MACHINE_PATH, text)}"


def test_the_patterns_catch_what_they_are_for():
    assert _hits(ISSUE, "as issue 20 found; Issues 11 and 21") == ["line 1: issue 20", "line 1: Issues 11"]
    assert _hits(MACHINE_PATH, "see /work/runlogs/x.sh and --out /tmp/eval") == ["line 1: /work/", "line 1: /tmp/"]
    assert not _hits(ISSUE, "`--schedule issue11`, the issue tracker")
    assert not _hits(MACHINE_PATH, "https://example.org/tmp/x, herd/tmp/x, ./tmp/x")


def _expand(path: str) -> list[str]:
    """`a/seed{0,1}/b` -> a/seed0/b, a/seed1/b (one or more brace groups)."""
    parts = re.split(r"\{([^{}]*)\}", path)
    choices = [[p] if i % 2 == 0 else p.split(",") for i, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*choices)]


def _missing_paths(text: str) -> list[str]:
    """Repository paths named in `text` that are not in the tree; a line saying "left the tree" is exempt."""
    missing = []
    for line in text.splitlines():
        if "left the tree" in line:
            continue
        for match in REPO_PATH.finditer(line):
            name = match.group(1).rstrip(".,;:)")
            if any(c in name for c in "<>*$=") or name.endswith("..."):
                continue
            missing += [p for p in _expand(name) if not (ROOT / p).exists()]
    return missing


@pytest.mark.parametrize("name", ["README.md", "docs/results.md"])
def test_every_path_the_readme_and_results_name_is_in_the_tree(name):
    assert _missing_paths((ROOT / name).read_text()) == []


def test_a_path_that_left_the_tree_must_say_so(tmp_path):
    gone = "`experiments/no_such_run/checkpoints/best`"
    assert _missing_paths(f"| {gone} | a network |") == ["experiments/no_such_run/checkpoints/best"]
    assert _missing_paths(f"| {gone} (left the tree: restore it) | a network |") == []
    assert _missing_paths("`experiments/tables_60k/runs/herd_seed{0,1,2}/checkpoints/best`") == []
