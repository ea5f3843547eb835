"""The repository's shipped full-schedule checkpoints, copied into a folder of one's own to be evaluated there.

Why a copy: an evaluation writes beside the checkpoint it reads (`<run>/eval/...`), and nothing may write
into `experiments/`. Each checkpoint becomes a run folder `DEST/<name>/checkpoints/best` that herd.tables
reads like any other; a path in a copied config that names another shipped checkpoint (HeRD's diffusion
low level) is rewritten to that one's copy, so the copies need nothing of the repository once made. A
copy whose source has changed since is made again (and its evaluations dropped); an unchanged one is kept.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
FILES = ("state.pt", "config.json", "score.json")  # a slimmed best checkpoint (herd.io.ship)
SOURCE = "shipped_from.json"  # beside checkpoints/ in each copy: where it came from, the state's digest


@dataclass(frozen=True)
class Shipped:
    """One committed checkpoint: its folder name in the copy, its path in the repository, its row label."""

    name: str
    source: str  # relative to the repository, as the shipped configs spell it
    label: str  # the method cell of its table row ("" for a component that has no row of its own)
    about: str  # the footnote: what it is, where its README is


SAM = Shipped(
    "sam",
    "experiments/tables_60k/runs/sam_small_empty_seed0/checkpoints/best",
    "SAM (shipped, lite-60k)",
    "SAM: trained in small_empty on the reference's schedule (lite-60k, stopped at 58k steps), training seed 0 "
    "(experiments/tables_60k/)",
)
HERD = Shipped(
    "herd",
    "experiments/tables_60k/runs/herd_seed0/checkpoints/best",
    "HeRD (shipped, lite-60k, trained in large rooms)",
    "HeRD: the paper's generalized policy, trained on random LargeColumns/LargeDivider rooms on the reference's "
    "schedule (lite-60k) with the shipped diffusion low level in the loop, training seed 0; small_empty is a "
    "room it never saw (experiments/tables_60k/)",
)
DIFFUSION = Shipped(
    "diffusion",
    "experiments/diffusion_paths/checkpoint_best",
    "",
    "the diffusion low level: 4,000 steps on 1,459 scripted demonstrations (experiments/diffusion_paths/)",
)
SHIPPED = (SAM, HERD, DIFFUSION)
ROWS = (SAM, HERD)  # the ones evaluated; the diffusion model is HeRD's component


def checkpoint_folder(run_dir: Path) -> Path:
    """Where the copy of a shipped checkpoint lives in its run folder: the run's `best`."""
    return run_dir / "checkpoints" / "best"


def missing(repo: Path = REPO) -> list[str]:
    """The shipped checkpoints not found in `repo` (e.g. an installed package without experiments/)."""
    return [s.source for s in SHIPPED if not all((repo / s.source / f).is_file() for f in FILES)]


def copy_shipped(dest: Path, repo: Path = REPO) -> dict[str, Path]:
    """Copy every shipped checkpoint to `dest/<name>` (a run folder); returns {name: run folder}.

    Raises FileNotFoundError, naming them, when some are not in `repo`."""
    absent = missing(repo)
    if absent:
        raise FileNotFoundError(f"no shipped checkpoint at {', '.join(str(repo / a) for a in absent)}")
    copies = {s.source: checkpoint_folder(dest / s.name).resolve() for s in SHIPPED}
    for s in SHIPPED:
        _copy_one(repo / s.source, dest / s.name, copies)
    return {s.name: dest / s.name for s in SHIPPED}


def _copy_one(source: Path, run_dir: Path, copies: dict[str, Path]) -> None:
    """One checkpoint into run_dir/checkpoints/best, atomically (a copy is whole or absent)."""
    record = {"source": str(source), "sha256": _digest(source / "state.pt")}
    target, marker = checkpoint_folder(run_dir), run_dir / SOURCE
    if target.is_dir() and marker.is_file() and json.loads(marker.read_text()) == record:
        return  # made before from the same checkpoint: kept, with its evaluations
    if run_dir.exists():
        shutil.rmtree(run_dir)  # another source, or a copy left half made: its evaluations are not this one's
    tmp = target.with_name(".best.tmp")
    tmp.mkdir(parents=True)
    for name in FILES:
        shutil.copyfile(source / name, tmp / name)
    config = json.loads((source / "config.json").read_text())
    (tmp / "config.json").write_text(json.dumps(_repointed(config, copies), indent=1, sort_keys=True) + "\n")
    os.replace(tmp, target)
    marker.write_text(json.dumps(record, indent=1) + "\n")


def _repointed(value: Any, copies: dict[str, Path]) -> Any:
    """The config with every string that names a shipped checkpoint replaced by that one's copy."""
    if isinstance(value, dict):
        return {k: _repointed(v, copies) for k, v in value.items()}
    if isinstance(value, list):
        return [_repointed(v, copies) for v in value]
    if isinstance(value, str) and value.rstrip("/") in copies:
        return str(copies[value.rstrip("/")])
    return value


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def footnote(runs: dict[str, Path]) -> str:
    """What the shipped rows are, for the table's footnote: each copy's source and the step of its best."""
    parts = []
    for s in SHIPPED:
        step = json.loads((checkpoint_folder(runs[s.name]) / "score.json").read_text()).get("step")
        parts.append(s.about + (f", best at step {int(step):,}" if step is not None else ""))
    return "Shipped rows: the repository's committed checkpoints, evaluated here. " + "; ".join(parts) + "."
