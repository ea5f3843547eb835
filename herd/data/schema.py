"""One demonstration as stored: the drive's records laid out along its 32-point interpolated path.

Every demonstration has the same shapes (the reference's padded episode, §11): entry t of `state`
(and `overhead`) is the record of the original point at t where `mask[t]`, and a copy of the last
record elsewhere. Fixed shapes are what lets storage be plain memory-mapped tensors. What a collection
run shares (source, demonstrator settings, checkpoint) is stored once per run in meta.json, and each
demonstration names its run.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from herd.data.interpolation import HORIZON, interpolate_path
from herd.data.recording import Drive

FORMAT = "herd-demonstrations"
# Bump on any change of FIELDS or of their meaning; a dataset of another version is refused.
SCHEMA_VERSION = 1
STATE_DIM = 24
OVERHEAD_SHAPE = (96, 96)
SOURCES = ("avoid", "scripted", "strategic", "teleop")  # herd.collect.DEMONSTRATORS

# name -> (shape of one demonstration's entry, numpy dtype); `checksum` is CRC-32 over the others.
FIELDS: dict[str, tuple[tuple[int, ...], str]] = {
    "path": ((HORIZON, 2), "float64"),  # interpolated positions (m, world frame); originals exact at mask
    "mask": ((HORIZON,), "bool"),  # True at the recorded (original) points
    "state": ((HORIZON, STATE_DIM), "float32"),  # the env's `state` at each original point
    "goal": ((2,), "float64"),  # the spatial goal (= path[-1])
    "num_points": ((), "int64"),  # N recorded points (= mask.sum())
    "reached": ((), "bool"),  # the drive ended within reach of the goal
    "world_seed": ((), "int64"),  # the reset seed of the room the drive happened in
    "drive_index": ((), "int64"),  # drives since that reset before this one (0: the first)
    "layout": ((), "int64"),  # index into meta.json "layouts" (the concrete layout name)
    "run": ((), "int64"),  # index into meta.json "runs" (source, settings, checkpoint, seed)
    "checksum": ((), "int64"),
}
OVERHEAD_FIELD = ("overhead", ((HORIZON, *OVERHEAD_SHAPE), "uint8"))  # optional per dataset


def field_specs(overhead: bool) -> dict[str, tuple[tuple[int, ...], str]]:
    """The fields of a dataset with or without the overhead channel."""
    return {**FIELDS, OVERHEAD_FIELD[0]: OVERHEAD_FIELD[1]} if overhead else dict(FIELDS)


def checksum(arrays: dict[str, np.ndarray]) -> int:
    """CRC-32 over every field but `checksum`, in name order: detects a demonstration's bytes changing."""
    crc = 0
    for name in sorted(arrays):
        if name != "checksum":
            crc = zlib.crc32(np.ascontiguousarray(arrays[name]).tobytes(), crc)
    return crc


@dataclass
class Demonstration:
    """One drive, interpolated and padded to the horizon; see the module docstring for the layout."""

    path: np.ndarray  # [32, 2] float64
    mask: np.ndarray  # [32] bool
    state: np.ndarray  # [32, 24] float32
    goal: np.ndarray  # [2] float64
    reached: bool
    world_seed: int
    drive_index: int
    layout: str
    overhead: np.ndarray | None = None  # [32, 96, 96] uint8

    @classmethod
    def from_drive(cls, drive: Drive, *, world_seed: int, drive_index: int, layout: str) -> Demonstration:
        """Interpolate a kept drive; its records go to the original points, copies of the last fill the rest."""
        if not drive.keep():
            raise ValueError(f"a drive with {drive.num_points} recorded points is dropped (need 3 to {HORIZON})")
        path, mask = interpolate_path(drive.positions)
        fill = np.cumsum(mask) - 1  # index of the latest original at or before each entry
        fill[~mask] = drive.num_points - 1  # non-original entries: the last record (reference)
        state = drive.states[fill]
        overhead = None
        if drive.overhead is not None:
            overhead = np.asarray(drive.overhead, dtype=np.uint8)
            if overhead.shape[1:] != OVERHEAD_SHAPE:
                raise ValueError(f"overhead frames must be {OVERHEAD_SHAPE}, got {overhead.shape[1:]}")
            overhead = overhead[fill]
        return cls(
            path=path,
            mask=mask,
            state=state.astype(np.float32),
            goal=drive.goal.astype(np.float64),
            reached=bool(drive.reached),
            world_seed=int(world_seed),
            drive_index=int(drive_index),
            layout=str(layout),
            overhead=overhead,
        )

    @property
    def num_points(self) -> int:
        return int(self.mask.sum())

    @property
    def positions(self) -> np.ndarray:
        """The recorded points, exactly as the drive recorded them ([N, 2])."""
        return self.path[self.mask]

    def arrays(self, *, layout_id: int, run: int, overhead: bool) -> dict[str, np.ndarray]:
        """The stored fields (numpy, schema dtypes), checksum included."""
        out: dict[str, Any] = {
            "path": self.path,
            "mask": self.mask,
            "state": self.state,
            "goal": self.goal,
            "num_points": self.num_points,
            "reached": self.reached,
            "world_seed": self.world_seed,
            "drive_index": self.drive_index,
            "layout": layout_id,
            "run": run,
        }
        if overhead:
            if self.overhead is None:
                raise ValueError("this dataset stores the overhead channel, but the drive recorded none")
            out["overhead"] = self.overhead
        specs = field_specs(overhead)
        arrays = {k: np.asarray(v, dtype=specs[k][1]).reshape(specs[k][0]) for k, v in out.items()}
        arrays["checksum"] = np.asarray(checksum(arrays), dtype=np.int64)
        return arrays
