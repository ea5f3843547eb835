"""Shipped checkpoints: what evaluation reads of a checkpoint, and nothing else.

A training checkpoint also holds the target network, the optimizer's momentum, RNG states and, in the
newest one, the replay buffer: what resuming needs. A checkpoint committed to the repository only has to
be evaluated, so `slim(folder)` keeps the trained components (herd.policies.registry's state keys: the
Q-network, the diffusion model) and the counters: 0.5 instead of 1.5 MB for a lite Q-network.

    python -m herd.io.ship FOLDER [FOLDER ...]     # rewrites each FOLDER/state.pt in place
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import torch

# state.pt keys evaluation reads: the registry's components and the counters (a best folder's step)
SHIPPED_KEYS = ("qnet", "diffusion", "counters")


def slim(folder: str | os.PathLike) -> tuple[int, int]:
    """Rewrite FOLDER/state.pt with SHIPPED_KEYS only, atomically; returns (bytes before, bytes after)."""
    path = Path(folder) / "state.pt"
    if not path.is_file():
        raise FileNotFoundError(f"{folder}: no state.pt (give a checkpoint folder, e.g. RUN/checkpoints/best)")
    before = path.stat().st_size
    state = torch.load(path, weights_only=True, map_location="cpu")
    kept = {key: value for key, value in state.items() if key in SHIPPED_KEYS}
    if not any(key in kept for key in ("qnet", "diffusion")):
        raise ValueError(f"{path} holds no trained component (keys: {sorted(state)})")
    tmp = path.with_name(".state.pt.tmp")
    torch.save(kept, tmp)
    os.replace(tmp, path)
    return before, path.stat().st_size


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m herd.io.ship", description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", help="checkpoint folders (each with a state.pt)")
    args = parser.parse_args(argv)
    for folder in args.folders:
        try:
            before, after = slim(folder)
        except (FileNotFoundError, ValueError) as err:
            parser.error(str(err))
        print(f"{folder}: {before / 1e6:.2f} MB -> {after / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
