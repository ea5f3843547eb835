"""Run-folder checkpoints: numbered folders, a `last` pointer, atomic writes, no arbitrary unpickling.

Layout of `<run>/checkpoints/`:
    step_00006000/state.pt     tensors and plain containers only (torch.load(weights_only=True))
    step_00006000/config.json  the resolved config that wrote it
    step_00006000/buffer/      the replay buffer (herd.training.replay_files: filled rows, compressed); latest only
    last -> step_00006000      relative symlink to the latest complete folder (older runs wrote a text
                               file naming it: still read); if a kill left it missing, dangling or
                               naming a corrupt folder, latest() takes the newest intact one
    best/                      state.pt and config.json as a step folder (no buffer) and score.json: the
                               best periodic evaluation so far; never pruned, never `last`
"""

from __future__ import annotations

import json
import logging
import os
import random
import shutil
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from herd.io.run_names import FREE_ON_RESUME, renamed_run

_log = logging.getLogger(__name__)

REPO = Path(__file__).resolve().parents[2]  # <repo>/herd/io/checkpoint.py
CONFIG_YAML = REPO / "conf" / "config.yaml"
SHIPPED_ROOT = "experiments"  # the repository's committed runs; shipped configs name them relative to the repo


def run_free_keys(config_yaml: Path = CONFIG_YAML) -> tuple[str, ...]:
    """The keys left out of the run folder's name (conf/config.yaml's `exclude_keys`), read from there.

    One list: a key that does not name the run may also differ when the run resumes (each is a prefix).
    """
    hydra_cfg = yaml.safe_load(config_yaml.read_text())["hydra"]
    return tuple(hydra_cfg["job"]["config"]["override_dirname"]["exclude_keys"])


# Config keys that may differ between the run that wrote a checkpoint and the one resuming it: those that do
# not name the run, and run.threads (herd.train warns that the run is no longer bit-identical to one unbroken).
RESUME_FREE_KEYS = run_free_keys() + FREE_ON_RESUME


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used: missing, corrupt, or written by another config."""


def numpy_state(state: tuple) -> dict[str, Any]:
    """A RandomState.get_state() tuple as tensors and plain values."""
    _, keys, pos, has_gauss, gauss = state
    return {
        "keys": torch.from_numpy(np.asarray(keys).astype(np.int64)),
        "pos": pos,
        "has_gauss": has_gauss,
        "gauss": gauss,
    }


def numpy_tuple(state: dict[str, Any]) -> tuple:
    return ("MT19937", state["keys"].numpy().astype(np.uint32), state["pos"], state["has_gauss"], state["gauss"])


def rng_state() -> dict[str, Any]:
    """torch, numpy and Python RNG states as tensors and ints (loadable with weights_only)."""
    version, internal, gauss_py = random.getstate()
    return {
        "torch": torch.get_rng_state(),
        "numpy": numpy_state(np.random.get_state()),
        "python": {"version": version, "internal": torch.tensor(internal, dtype=torch.int64), "gauss": gauss_py},
    }


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(numpy_tuple(state["numpy"]))
    py = state["python"]
    random.setstate((py["version"], tuple(int(v) for v in py["internal"].tolist()), py["gauss"]))


def _flatten(cfg: dict, prefix: str = "") -> dict[str, Any]:
    out = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


# Keys added after checkpoints were first written, with the value the older runs trained with.
LATER_KEYS = {"run.collector": "sync"}


def config_differences(saved: dict, current: dict) -> list[str]:
    """Keys whose values differ, ignoring the ones that may change on resume."""
    a, b = {**LATER_KEYS, **_flatten(saved)}, {**LATER_KEYS, **_flatten(current)}
    free = tuple(RESUME_FREE_KEYS)
    keys = sorted(k for k in set(a) | set(b) if not any(k == f or k.startswith(f + ".") for f in free))
    return [f"{k}: {a.get(k, '<missing>')!r} -> {b.get(k, '<missing>')!r}" for k in keys if a.get(k) != b.get(k)]


def _check_config(folder: Path, saved: dict, current: dict) -> None:
    diff = config_differences(saved, current)
    if diff:
        raise CheckpointError(
            f"checkpoint {folder} was written by another config; differing keys:\n  " + "\n  ".join(diff[:20])
        )


class Checkpointer:
    """Saves and finds the checkpoints of one run folder."""

    def __init__(self, root: str | os.PathLike, keep: int = 3) -> None:
        self.root = Path(root)
        self.keep = keep

    def save(self, step: int, state: dict[str, Any], config: dict, buffer: Any | None = None) -> Path:
        """Write `step_<step>` atomically (temporary folder, then rename) and move `last` to it.

        A folder of the same step is first renamed aside and deleted only once the new one is in place,
        so a kill at any moment leaves a complete copy for latest() to find.
        """
        self.root.mkdir(parents=True, exist_ok=True)
        self._tidy()
        final = self.root / f"step_{step:08d}"
        tmp, aside = self.root / f".tmp_{final.name}", self.root / f".old_{final.name}"
        tmp.mkdir()
        torch.save(state, tmp / "state.pt")
        (tmp / "config.json").write_text(json.dumps(config, indent=1, sort_keys=True))
        if buffer is not None:
            buffer.dumps(tmp / "buffer")
            # TorchRL pickles its prefetch queue; herd never prefetches, and loading must not unpickle
            (tmp / "buffer" / "prefetch.pkl").unlink(missing_ok=True)
        if final.exists():
            os.replace(final, aside)  # a directory cannot be renamed over a non-empty one
        os.replace(tmp, final)
        pointer = self.root / ".last.tmp"
        pointer.unlink(missing_ok=True)  # a save killed between these two lines left it
        pointer.symlink_to(final.name, target_is_directory=True)  # relative: the run folder may move
        os.replace(pointer, self.root / "last")
        shutil.rmtree(aside, ignore_errors=True)
        self._prune(final)
        return final

    def _tidy(self) -> None:
        """Undo what a save killed half-way left: partial `.tmp_step_*` folders and `.old_step_*` copies.

        Only the process that saves calls this; latest() only reads, so evaluating a live run is safe.
        """
        for tmp in self.root.glob(".tmp_step_*"):
            shutil.rmtree(tmp, ignore_errors=True)
        for aside in self.root.glob(".old_step_*"):
            final = self.root / aside.name[len(".old_") :]
            if final.exists():  # killed after the new copy went in
                shutil.rmtree(aside, ignore_errors=True)
            else:  # killed between the two renames: the old copy is the only one
                os.replace(aside, final)

    def _prune(self, latest: Path) -> None:
        """Only the latest checkpoint keeps the replay buffer; only the newest `keep` folders stay."""
        folders = sorted(p for p in self.root.glob("step_*") if p.is_dir())
        for old in folders:
            if old != latest:
                shutil.rmtree(old / "buffer", ignore_errors=True)
        for old in folders[: -self.keep] if self.keep > 0 else []:
            if old != latest:
                shutil.rmtree(old, ignore_errors=True)

    def save_best(self, state: dict[str, Any], config: dict, score: dict[str, Any]) -> Path:
        """Replace `best` atomically: write it beside, then swap it in (score.json last marks it complete)."""
        self.root.mkdir(parents=True, exist_ok=True)
        final, tmp, old = self.root / "best", self.root / ".tmp_best", self.root / ".old_best"
        self.best()  # finish a swap killed half-way before starting another
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        torch.save(state, tmp / "state.pt")
        (tmp / "config.json").write_text(json.dumps(config, indent=1, sort_keys=True))
        (tmp / "score.json").write_text(json.dumps(score, indent=1))
        shutil.rmtree(old, ignore_errors=True)
        if final.exists():
            os.replace(final, old)  # a directory cannot be renamed over a non-empty one
        os.replace(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
        return final

    def best(self) -> Path | None:
        """The `best` folder, or None; a swap killed between its two renames gets the previous best back."""
        final, old = self.root / "best", self.root / ".old_best"
        if not final.exists() and (old / "score.json").exists():
            os.replace(old, final)
        return final if (final / "score.json").exists() else None

    def best_score(self, expected_config: dict | None = None) -> dict[str, Any] | None:
        """score.json of `best`, or None; one clear CheckpointError if another config wrote it."""
        folder = self.best()
        if folder is None:
            return None
        try:
            score = json.loads((folder / "score.json").read_text())
            config = json.loads((folder / "config.json").read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise CheckpointError(f"checkpoint {folder}: unreadable score.json or config.json ({err})") from None
        if expected_config is not None:
            _check_config(folder, config, expected_config)
        return score

    def latest(self) -> Path | None:
        """The newest intact step folder (state.pt and config.json load), None for a run not yet saved.

        Normally the one `last` names. After a kill (`last` missing, naming a missing or corrupt folder,
        or behind a newer complete folder) it is the newest intact one, with a one-line warning; one
        CheckpointError if checkpoints exist but none is intact.
        """
        named = last_pointer_target(self.root / "last")
        candidates = {p.name: p for p in self.root.glob("step_*") if p.is_dir()}
        for aside in self.root.glob(".old_step_*"):  # a same-step save killed between its two renames
            candidates.setdefault(aside.name[len(".old_") :], aside)
        if named is None and not candidates:
            return None
        problems = []
        for name in sorted(candidates, reverse=True):
            folder = candidates[name]
            try:
                load_checkpoint(folder)
            except CheckpointError as err:
                detail = str(err).splitlines()[0].replace(f"checkpoint {folder}: ", "")
                problems.append(f"{name} is not intact ({textwrap.shorten(detail, 100)})")
                continue
            if name != named:
                why = "; ".join(problems) or (f"`last` names {named}" if named else "`last` is missing")
                if named is not None and named not in candidates:
                    why = f"`last` names {named}, which does not exist" + (f"; {why}" if problems else "")
                _log.warning("%s: %s; using %s, the newest intact checkpoint", self.root, why, folder.name)
            return folder
        raise CheckpointError(f"{self.root}: no intact checkpoint ({'; '.join(problems) or 'no step folder'})")


def last_pointer_target(pointer: Path) -> str | None:
    """The folder name `last` points to: a symlink (now) or a text file naming it (older runs); None if absent."""
    if pointer.is_symlink():
        return Path(os.readlink(pointer)).name
    return pointer.read_text().strip() if pointer.is_file() else None


def shipped_path(path: str | os.PathLike) -> Path:
    """A relative `experiments/...` path from the repository when the working folder has none: a shipped
    checkpoint (and the ones its config names, such as HeRD's diffusion low level) loads from any folder."""
    path = Path(path)
    if not path.is_absolute() and path.parts[:1] == (SHIPPED_ROOT,) and not path.exists() and (REPO / path).exists():
        return REPO / path
    return path


def resolve_checkpoint(path: str | os.PathLike) -> Path:
    """A step folder from a run folder, its checkpoints folder, `last` or a step or `best` folder itself.

    A path through a run folder of the old spelling (`runs/sam/+experiment=sam`) finds that run under its
    current name too (herd.io.run_names), so configs and scripts written before the rename keep working.
    A relative path into the repository's `experiments/` is found from any working folder (shipped_path).
    """
    path = shipped_path(path)
    if path.name == "last" and (path.is_symlink() or path.is_file()):
        # the checkpoints folder's latest(): the step by its own name, with its fallback after a kill
        return resolve_checkpoint(path.parent)
    for candidate in (path, path / "checkpoints"):
        if (candidate / "state.pt").exists():
            return candidate
        if (candidate / "last").exists() or any(candidate.glob("step_*")):
            found = Checkpointer(candidate).latest()
            if found is not None:
                return found
    renamed = renamed_run(path)  # an old-style run folder name, for a run named since
    if renamed is not None:
        return resolve_checkpoint(renamed)
    raise CheckpointError(f"no checkpoint found at {path} (expected a run folder, checkpoints/, step_* or best)")


def load_checkpoint(folder: str | os.PathLike, expected_config: dict | None = None) -> tuple[dict, dict]:
    """(state, config) of a step folder; one clear CheckpointError if it is corrupt or from another config."""
    folder = Path(folder)
    try:
        config = json.loads((folder / "config.json").read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise CheckpointError(f"checkpoint {folder}: unreadable config.json ({err})") from None
    if (folder / "buffer" / "prefetch.pkl").exists():
        raise CheckpointError(f"checkpoint {folder}: refusing buffer/prefetch.pkl (loading must not unpickle)")
    try:
        state = torch.load(folder / "state.pt", weights_only=True, map_location="cpu")
    except Exception as err:  # torch raises several types for truncated or foreign files
        detail = str(err).strip().splitlines()[0].split(". ")[0] if str(err).strip() else type(err).__name__
        raise CheckpointError(f"checkpoint {folder}: state.pt is corrupt or not a herd checkpoint ({detail})") from None
    if expected_config is not None:
        _check_config(folder, config, expected_config)
    return state, config
