"""The run folder Hydra puts a run in, and the default folders other runs read from it, as config resolvers.

conf/config.yaml's hydra.run.dir and hydra.sweep.subdir call `${herd_run_folder:PARENT,OVERRIDES,EXCLUDED}`:
the name herd.io.run_names gives the overrides, unless no folder of that name exists under PARENT and one of
an earlier spelling holds the same run (its .hydra/overrides.yaml names it so today: the old `k=v` names,
or a name that still held trainer.total_steps); that one is kept, so its run resumes and can train on.
RUN_RECORD (run.json) in each folder keeps the full overrides and the run's hash: a start whose hash
differs (`run.name=` reused, an abbreviated name shared) is refused instead of resuming another run.
`${herd_diffusion_checkpoint:${diffusion.name}}` is the checkpoint `+experiment=diffusion diffusion=NAME`
writes, so a config can default to the diffusion network it names (a HeRD run with `diffusion=paper`
reads the paper network's run, not the lite one).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import yaml
from omegaconf import OmegaConf

from herd.io.run_names import NAME_KEY, given_name, run_hash, run_key, run_name

CONF = Path(__file__).resolve().parents[2] / "conf"  # <repo>/herd/training/run_folder.py
RUNS = "runs"  # hydra.run.dir's root (conf/config.yaml)
RUN_RECORD = "run.json"


def name_free_keys(config_yaml: Path = CONF / "config.yaml") -> tuple[str, ...]:
    """conf/config.yaml's exclude_keys: the keys that do not name a run (read from there, one list)."""
    hydra_cfg = yaml.safe_load(config_yaml.read_text())["hydra"]
    return tuple(hydra_cfg["job"]["config"]["override_dirname"]["exclude_keys"])


def _recorded_overrides(folder: Path) -> list[str] | None:
    """The task overrides a run folder was started with (its .hydra/overrides.yaml), None if unreadable."""
    try:
        overrides = yaml.safe_load((folder / ".hydra" / "overrides.yaml").read_text()) or []
    except (OSError, yaml.YAMLError):
        return None
    return [str(o) for o in overrides] if isinstance(overrides, list) else None


def _steps(folder: Path) -> int:
    """The newest checkpoint step in a run folder (0: none): which of two earlier folders got further."""
    steps = [int(p.name[5:]) for p in (folder / "checkpoints").glob("step_*") if p.name[5:].isdigit()]
    return max(steps, default=0)


def _earlier_folder(parent: Path, overrides: list[str], exclude_keys: list[str]) -> str | None:
    """A folder under `parent` of an earlier spelling that holds this run, the one trained furthest; or None.

    A folder started with `run.name=` is left alone: a named run is only found by its name.
    """
    key, found = run_key(overrides, exclude_keys), []
    for folder in sorted(parent.iterdir()) if parent.is_dir() else []:
        if folder.is_symlink() or not folder.is_dir():
            continue
        recorded = _recorded_overrides(folder)
        if recorded is None or given_name(recorded) is not None:
            continue
        try:
            if run_key(recorded, exclude_keys) == key:
                found.append(folder)
        except Exception:  # an overrides.yaml not of ours (OverrideParseException and kin)
            continue
    return max(found, key=_steps).name if found else None


def run_folder(parent: str | Path, overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """The name of the run folder under `parent` for these overrides: the current spelling, or an earlier
    one when only a folder of that spelling holds the run (its checkpoints are resumed, not orphaned)."""
    overrides, exclude_keys = [str(o) for o in overrides], [str(k) for k in exclude_keys]
    name = run_name(overrides, exclude_keys)
    if given_name(overrides) is not None or (Path(parent) / name).exists():
        return name
    return _earlier_folder(Path(parent), overrides, exclude_keys) or name


def run_record(overrides: Iterable[str], exclude_keys: Iterable[str]) -> dict:
    """What RUN_RECORD holds: the full overrides, the ones that name the run, and their hash."""
    overrides, exclude_keys = [str(o) for o in overrides], [str(k) for k in exclude_keys]
    return {
        "overrides": overrides,
        "named_by": run_key(overrides, exclude_keys),
        "hash": run_hash(overrides, exclude_keys),
    }


def _key(override: str) -> str:
    """The config key an override sets (`+trainer.lr=0.5` -> `trainer.lr`)."""
    return override.split("=", 1)[0].lstrip("+~")


def check_run_record(run_dir: str | Path, overrides: Iterable[str], exclude_keys: Iterable[str]) -> str | None:
    """Write run.json for a new run folder; for an existing one, the reason it holds another run (or None).

    Why: a folder is found by name, and `run.name=` or an abbreviated name may name two runs; the hash
    tells them apart before any checkpoint is read (the checkpoint's own config check comes after).
    """
    import json

    run_dir, record = Path(run_dir), run_record(overrides, exclude_keys)
    path = run_dir / RUN_RECORD
    if path.is_file():
        try:
            held = json.loads(path.read_text())
        except (OSError, ValueError):
            held = {}
        if held.get("hash") not in (None, record["hash"]):
            shown = " ".join(held.get("overrides") or []) or "other overrides"
            skip = {str(k) for k in exclude_keys}
            new = [o for o in record["overrides"] if o not in (held.get("overrides") or []) and _key(o) not in skip]
            named = f"another {NAME_KEY}" if given_name(record["overrides"]) else f"{NAME_KEY}=NAME"
            also = f"; this one has {' '.join(new)}" if new else ""
            return f"run folder {run_dir} holds another run ({shown}){also}; give this one {named}"
        if held.get("hash") == record["hash"]:
            return None
    run_dir.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1) + "\n")
    return None


def experiment_default(experiment: str, group: str) -> str | None:
    """The option of `group` that conf/experiment/<experiment>.yaml's defaults list picks (None: none)."""
    defaults = yaml.safe_load((CONF / "experiment" / f"{experiment}.yaml").read_text()).get("defaults") or []
    for entry in defaults:
        if isinstance(entry, dict):
            for key, value in entry.items():
                if key.split("@")[0].removeprefix("override ").strip("/") == group:
                    return str(value)
    return None


def diffusion_checkpoint(network: str, root: str | Path = RUNS) -> str:
    """`<root>/diffusion/<folder>/checkpoints/best`: what `python -m herd.train +experiment=diffusion
    diffusion=<network>` writes (the default network needs no `diffusion=` override, as typed)."""
    overrides = ["+experiment=diffusion"]
    if network != experiment_default("diffusion", "diffusion"):
        overrides.append(f"diffusion={network}")
    parent = Path(root) / "diffusion"
    return str(parent / run_folder(parent, overrides, name_free_keys()) / "checkpoints" / "best")


def register() -> None:
    """Make the resolvers known to OmegaConf (herd.train and herd.training do it on import)."""
    OmegaConf.register_new_resolver("herd_run_folder", run_folder, replace=True)
    OmegaConf.register_new_resolver("herd_diffusion_checkpoint", diffusion_checkpoint, replace=True)
