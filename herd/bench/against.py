"""One benchmark command run in this tree and in a named commit's tree, interleaved, side by side.

    python -m herd.bench.against c9ed12a -- herd.bench.dqn --qnet lite --threads 1 --json
    python -m herd.bench.against c9ed12a --rounds 1 --file episodes.csv -- \\
        herd.evaluate experiments/tables_60k/runs/herd_seed0/checkpoints/best --out {out} --videos 0

The commit is checked out once into a git worktree under `.bench-trees/` (ignored by git, reused), and the
command (`python -m MODULE ARGS`) runs there with that tree first on `PYTHONPATH`, so its `herd` is the
commit's while the checkpoints and paths of the command are this checkout's (both run from the current
folder, with this virtual environment's Python). Rounds alternate which tree goes first, so a slow spell of
the machine hits both alike. `--also ARG` adds arguments in this tree only (an option the commit lacks, such
as `--also=--bf16`), so a new setting is measured against the commit as it was. `{out}` in the arguments
becomes a fresh temporary folder per run; `--file` names files under it whose contents are compared
between the trees (e.g. the per-episode rows).

Per tree it reports the median wall-clock of the whole command (start-up included) and, where the command
prints a JSON line, the median of each numeric field; then this tree over the commit's for each.
Why not `git stash` or a checkout in place: the trees must exist side by side, and nothing of this
checkout may change while it is measured.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from herd.bench.cli import machine

REPO = Path(__file__).resolve().parents[2]
TREES = REPO / ".bench-trees"
OUT = "{out}"
THIS = "this tree"


@dataclass
class Run:
    """One command in one tree: its wall-clock, its last JSON line (if any) and the compared files."""

    wall_s: float
    record: dict[str, Any]
    files: dict[str, bytes] = field(default_factory=dict)


def resolve_commit(commit: str, repo: Path = REPO) -> str:
    """The full hash of `commit`, or a ValueError naming it (a typo must not build a worktree)."""
    done = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "--verify", "--quiet", f"{commit}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise ValueError(f"{commit!r} is not a commit of {repo} (git rev-parse found nothing)")
    return done.stdout.strip()


def worktree(commit: str, repo: Path = REPO, trees: Path = TREES) -> Path:
    """A detached worktree of `commit` (made once, then reused); its files are the commit's, untouched."""
    full = resolve_commit(commit, repo)
    path = trees / full[:12]
    if not (path / ".git").exists():
        trees.mkdir(parents=True, exist_ok=True)
        subprocess.run(
            ["git", "-C", str(repo), "worktree", "add", "--detach", "--force", str(path), full],
            check=True,
            capture_output=True,
        )
    return path


def last_json(text: str) -> dict[str, Any]:
    """The last line of `text` that parses as a JSON object ({} if none): a bench's record."""
    for line in reversed(text.splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                value = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(value, dict):
                return value
    return {}


def run_in(tree: Path, module: str, args: Sequence[str], files: Sequence[str], python: str, where: str) -> Run:
    """`python -m module args` from the current folder, importing `herd` from `tree` only."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(tree), env.get("PYTHONPATH", "")) if p)
    with tempfile.TemporaryDirectory(prefix="herd-against-") as out:
        # -P: no current folder first on sys.path (run from a checkout, it would shadow the tree); the
        # editable install's finder comes after PYTHONPATH, and child processes inherit the parent's path
        argv = [python, "-P", "-m", module, *(a.replace(OUT, out) for a in args)]
        tic = time.perf_counter()
        done = subprocess.run(argv, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - tic
        if done.returncode != 0:
            tail = (done.stderr or done.stdout).strip().splitlines()[-8:]
            raise RuntimeError(f"{module} failed in {where} (exit {done.returncode}):\n" + "\n".join(tail))
        read = {}
        for name in files:
            path = Path(out) / name
            if not path.is_file():
                raise FileNotFoundError(f"{module} in {where} wrote no {name} under {{out}}")
            read[name] = path.read_bytes()
    return Run(wall, last_json(done.stdout), read)


def summarize(runs: dict[str, list[Run]], baseline: str) -> dict[str, Any]:
    """Medians per tree, this tree over the baseline's for each numeric field, and whether files match."""
    medians: dict[str, dict[str, float]] = {}
    for name, rs in runs.items():
        fields = {"wall_s": [r.wall_s for r in rs]}
        for r in rs:
            for key, value in r.record.items():
                if isinstance(value, int | float) and not isinstance(value, bool):
                    fields.setdefault(key, []).append(float(value))
        medians[name] = {key: statistics.median(vs) for key, vs in fields.items()}
    ratios = {
        key: medians[THIS][key] / medians[baseline][key]
        for key in medians[THIS]
        if key in medians[baseline] and medians[baseline][key] != 0
    }
    files = {}
    for name in runs[THIS][0].files:
        files[name] = all(r.files[name] == runs[THIS][0].files[name] for rs in runs.values() for r in rs)
    return {"medians": medians, "this_over_baseline": ratios, "files_match": files}


def compare(
    commit: str,
    module: str,
    args: Sequence[str],
    rounds: int = 2,
    files: Sequence[str] = (),
    python: str = sys.executable,
    progress: bool = True,
    repo: Path = REPO,
    also: Sequence[str] = (),
) -> dict[str, Any]:
    """Run the command `rounds` times in each tree, alternating which goes first; the summary record.

    `also`: arguments appended in this tree only."""
    if rounds < 1:
        raise ValueError(f"rounds must be >= 1, got {rounds}")
    if files and not any(OUT in a for a in args):
        raise ValueError(f"--file compares files under {OUT}, but no argument of the command contains {OUT}")
    tree = worktree(commit, repo, repo / TREES.name)
    baseline = f"commit {tree.name}"
    runs: dict[str, list[Run]] = {THIS: [], baseline: []}
    for i in range(rounds):
        order = [(baseline, tree, list(args)), (THIS, repo, [*args, *also])]
        for name, path, argv in order if i % 2 == 0 else order[::-1]:
            if progress:
                print(f"round {i + 1}/{rounds}: {module} in {name}", file=sys.stderr, flush=True)
            runs[name].append(run_in(path, module, argv, files, python, name))
    return {
        "command": " ".join(["python -m", module, *args]),
        "this_tree_also": list(also),
        "baseline": baseline,
        "rounds": rounds,
        **summarize(runs, baseline),
        "records": {name: [r.record for r in rs] for name, rs in runs.items()},
        "machine": machine(),
    }


def report(summary: dict[str, Any]) -> str:
    """A readable table: each field's median per tree and the ratio."""
    base = summary["baseline"]
    med = summary["medians"]
    also = f" (this tree also: {' '.join(summary['this_tree_also'])})" if summary["this_tree_also"] else ""
    lines = [summary["command"] + also, f"{'field':>24} {base:>16} {THIS:>16} {'ratio':>8}"]
    for key, ratio in summary["this_over_baseline"].items():
        lines.append(f"{key:>24} {med[base][key]:>16.4g} {med[THIS][key]:>16.4g} {ratio:>8.3f}")
    for name, same in summary["files_match"].items():
        lines.append(f"{name}: {'identical in every run' if same else 'DIFFERS between runs or trees'}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" not in argv:
        print("usage: python -m herd.bench.against COMMIT [options] -- MODULE [ARGS...]", file=sys.stderr)
        return 2
    cut = argv.index("--")
    own, command = argv[:cut], argv[cut + 1 :]
    p = argparse.ArgumentParser(
        prog="python -m herd.bench.against", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("commit", help="the baseline: any name git knows (hash, tag, branch)")
    p.add_argument("--rounds", type=int, default=2, help="runs per tree, alternating which goes first")
    p.add_argument("--file", action="append", default=[], help="a file under {out} to compare between the trees")
    p.add_argument("--also", action="append", default=[], help="an argument for this tree only (--also=--bf16)")
    p.add_argument("--json", action="store_true", help="one JSON line instead of the table")
    args = p.parse_args(own)
    if not command:
        p.error("no command after --: give a module and its arguments, e.g. -- herd.bench.dqn --json")
    if args.rounds < 1:
        p.error(f"--rounds must be >= 1, got {args.rounds}")
    try:
        summary = compare(args.commit, command[0], command[1:], args.rounds, args.file, also=args.also)
    except (ValueError, RuntimeError, FileNotFoundError) as err:
        print(f"herd.bench.against: {err}", file=sys.stderr)
        return 1
    print(json.dumps(summary) if args.json else report(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
