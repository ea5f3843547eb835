"""The run folder Hydra puts a run in, and the default folders other runs read from it, as config resolvers.

conf/config.yaml's hydra.run.dir and hydra.sweep.subdir call `${herd_run_folder:PARENT,OVERRIDES,EXCLUDED}`:
the name herd.io.run_names gives the overrides, unless only a folder of the old spelling exists under PARENT
for them; that one is kept, so a run started before the rename still resumes from its checkpoints.
`${herd_diffusion_checkpoint:${diffusion.name}}` is the checkpoint `+experiment=diffusion diffusion=NAME`
writes, so a config can default to the diffusion network it names (a HeRD run with `diffusion=paper`
reads the paper network's run, not the lite one).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import yaml
from omegaconf import OmegaConf

from herd.io.run_names import legacy_run_name, run_name

CONF = Path(__file__).resolve().parents[2] / "conf"  # <repo>/herd/training/run_folder.py
RUNS = "runs"  # hydra.run.dir's root (conf/config.yaml)


def run_folder(parent: str | Path, overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """The name of the run folder under `parent` for these overrides: the current spelling, or the old one
    when only a folder of that name exists (its checkpoints are resumed, not orphaned)."""
    overrides, exclude_keys = list(overrides), list(exclude_keys)
    name = run_name(overrides, exclude_keys)
    legacy = legacy_run_name(overrides, exclude_keys)
    parent = Path(parent)
    if legacy != name and not (parent / name).exists() and (parent / legacy).is_dir():
        return legacy
    return name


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
    from herd.io.checkpoint import RESUME_FREE_KEYS  # conf/config.yaml's exclude_keys (imports torch: lazily)

    overrides = ["+experiment=diffusion"]
    if network != experiment_default("diffusion", "diffusion"):
        overrides.append(f"diffusion={network}")
    parent = Path(root) / "diffusion"
    return str(parent / run_folder(parent, overrides, RESUME_FREE_KEYS) / "checkpoints" / "best")


def register() -> None:
    """Make the resolvers known to OmegaConf (herd.train and herd.training do it on import)."""
    OmegaConf.register_new_resolver("herd_run_folder", run_folder, replace=True)
    OmegaConf.register_new_resolver("herd_diffusion_checkpoint", diffusion_checkpoint, replace=True)
