"""A run folder's wandb identity: one run id kept in the folder, a name from experiment, overrides and seed.

Kept in the run folder (`wandb_run_id`) because resuming a run (same folder, `herd.train` again) must
continue the same wandb run instead of opening a second one; TorchRL's WandbLogger resumes with
`resume="allow"` once it is given the id.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

RUN_ID_FILE = "wandb_run_id"


def wandb_run_id(run_dir: Path) -> str:
    """The id stored in `run_dir`, or a new one written there atomically (a kill never leaves half an id)."""
    path = Path(run_dir) / RUN_ID_FILE
    if path.is_file():
        stored = path.read_text().strip()
        if stored:
            return stored
    path.parent.mkdir(parents=True, exist_ok=True)
    run_id = uuid.uuid4().hex[:12]
    tmp = path.with_name(f".{RUN_ID_FILE}.tmp")
    tmp.write_text(run_id + "\n")
    os.replace(tmp, path)
    return run_id


def wandb_run_name(cfg: Any, run_dir: Path) -> str:
    """`<experiment>/<run folder>`: the folder's name already spells the overrides; the seed is added if absent."""
    folder = Path(run_dir).name
    name = f"{cfg.name}/{folder}"
    seed = cfg.get("seed")
    if seed is not None and "seed-" not in folder:
        name += f"__seed-{seed}"
    return name


def wandb_init_kwargs(cfg: Any, run_dir: Path) -> dict[str, Any]:
    """WandbLogger's arguments (it passes them on to wandb.init): project, mode, dir, id, name, group, config."""
    return {
        "project": cfg.logger.get("project", "herd"),
        "mode": cfg.logger.get("mode", "offline"),
        "dir": str(run_dir),
        "id": wandb_run_id(run_dir),
        "name": wandb_run_name(cfg, run_dir),
        "group": str(cfg.name),
        "config": OmegaConf.to_container(cfg, resolve=True),
        # TorchRL's WandbLogger (0.14.1) writes the installed packages to config["env"], over herd's env config
        "log_env_packages": False,
    }
