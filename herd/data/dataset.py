"""DemoDataset: the diffusion trainer's samples, one per recorded point of every demonstration (suffixes).

A sample starts at an original point t of a demonstration: its waypoints are the interpolated path
from t on, end-padded with the goal to 32 points, and its condition is the state recorded at t plus the
goal (reference §11, diffusion_policy's SequenceSampler with pad_after = 31). A demonstration with N
recorded points gives N samples. The split is by demonstration, so no room/drive is in both sides.
"""

from __future__ import annotations

import os
from typing import Literal

import numpy as np
import torch
from torch.utils.data import Dataset

from herd.data.interpolation import HORIZON
from herd.data.normalizer import DemoNormalizer
from herd.data.storage import DatasetError, DemoStorage

VAL_FRACTION = 0.02  # reference val_ratio
SPLIT_SEED = 42  # reference seed of the split and of the max_train_episodes downsampling
REFERENCE_MAX_TRAIN_EPISODES = 90  # reference max_train_episodes (None here by default: use every demo)
NORMALIZED_KEYS = ("state", "goal", "waypoints")

_M64 = (1 << 64) - 1


def _uniform(seed: int, index: np.ndarray, stream: int) -> np.ndarray:
    """A fixed pseudo-random number in [0, 1) per (seed, stream, demonstration index): splitmix64's mixer."""
    base = (seed * 0xD1B54A32D192ED03 + stream * 0x8CB92BA72F3D8DD7 + 1) & _M64
    x = index.astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(base)  # uint64 arrays wrap
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    x = x ^ (x >> np.uint64(31))
    return (x >> np.uint64(11)).astype(np.float64) / float(1 << 53)


def split_demonstrations(
    n: int, val_fraction: float = VAL_FRACTION, max_train_episodes: int | None = None, seed: int = SPLIT_SEED
) -> tuple[np.ndarray, np.ndarray]:
    """(train, val) demonstration indices, sorted.

    Each demonstration's side depends only on (seed, its index): it is in val when its draw is below
    `val_fraction`, so appending demonstrations never moves an old one across the split. As in the
    reference, a non-zero fraction puts at least one demonstration in val (the lowest draw) and keeps at
    least one for training. `max_train_episodes` keeps that many training demonstrations (lowest draws of
    a second stream) and leaves the rest unused.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    if max_train_episodes is not None and max_train_episodes < 1:
        raise ValueError(f"max_train_episodes must be at least 1 or None, got {max_train_episodes}")
    index = np.arange(n)
    u = _uniform(seed, index, 0)
    val = u < val_fraction
    if val_fraction > 0 and n > 1:
        if not val.any():
            val[np.argmin(u)] = True
        if val.all():
            val[np.argmax(u)] = False
    else:
        val[:] = False
    train = index[~val]
    if max_train_episodes is not None and len(train) > max_train_episodes:
        keep = np.argsort(_uniform(seed, train, 1), kind="stable")[:max_train_episodes]
        train = np.sort(train[keep])
    return train, index[val]


def suffix_samples(path: torch.Tensor, mask: torch.Tensor) -> dict[str, torch.Tensor]:
    """Every suffix sample of demonstrations path [D, 32, 2], mask [D, 32]: which demo, start, waypoints.

    `waypoints_valid` marks the entries that are path (False: padding with the goal).
    """
    demo, start = mask.nonzero(as_tuple=True)  # row-major: demonstrations in order, starts ascending
    steps = start[:, None] + torch.arange(HORIZON)
    valid = steps < HORIZON
    waypoints = path[demo[:, None], steps.clamp(max=HORIZON - 1)]
    return {"demo": demo, "start": start, "waypoints": waypoints, "waypoints_valid": valid}


class DemoDataset(Dataset):
    """Suffix samples of one split of a stored dataset; items are dicts of tensors.

    item["waypoints"] [32, 2] float32 (world frame, m), item["waypoints_valid"] [32] bool,
    item["state"] [24] float32, item["goal"] [2] float32, item["demo_index"] and item["start"] (int64).
    `normalizer` is fitted on the training split (also when this is the val split), ready to be saved
    with the model.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        split: Literal["train", "val"] = "train",
        val_fraction: float = VAL_FRACTION,
        max_train_episodes: int | None = None,
        seed: int = SPLIT_SEED,
        verify: bool = True,
    ) -> None:
        if split not in ("train", "val"):
            raise ValueError(f"split must be 'train' or 'val', got {split!r}")
        with DemoStorage.open(path, verify=verify) as storage:
            if storage.count == 0:
                raise DatasetError(f"{path} holds no demonstrations")
            data = storage.read(["path", "mask", "state", "goal"])
        self.path, self.split = str(path), split
        self.num_stored = len(data["mask"])
        train_ids, val_ids = split_demonstrations(self.num_stored, val_fraction, max_train_episodes, seed)
        self.train_demonstrations, self.val_demonstrations = train_ids, val_ids
        self.demonstrations = train_ids if split == "train" else val_ids
        self._samples = self._build(data, self.demonstrations)
        train = self._samples if split == "train" else self._build(data, train_ids)
        self.normalizer = DemoNormalizer.fit({k: train[k] for k in NORMALIZED_KEYS})

    @staticmethod
    def _build(data: dict[str, torch.Tensor], ids: np.ndarray) -> dict[str, torch.Tensor]:
        ids_t = torch.as_tensor(ids, dtype=torch.long)
        path, mask = data["path"][ids_t], data["mask"][ids_t]
        s = suffix_samples(path.to(torch.float32), mask)
        return {
            "waypoints": s["waypoints"],
            "waypoints_valid": s["waypoints_valid"],
            "state": data["state"][ids_t][s["demo"], s["start"]].to(torch.float32),
            "goal": data["goal"][ids_t][s["demo"]].to(torch.float32),
            "demo_index": ids_t[s["demo"]],
            "start": s["start"],
        }

    def __len__(self) -> int:
        return len(self._samples["start"])

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        return {k: v[i] for k, v in self._samples.items()}

    def tensors(self) -> dict[str, torch.Tensor]:
        """Every sample stacked ([S, ...]): for a trainer that keeps the whole set on its device."""
        return dict(self._samples)

    def __repr__(self) -> str:
        return (
            f"DemoDataset({self.path!r}, split={self.split!r}: {len(self.demonstrations)} of {self.num_stored} "
            f"demonstrations, {len(self)} samples)"
        )
