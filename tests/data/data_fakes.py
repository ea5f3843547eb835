"""Fakes for the data tests (imported as `data_fakes`: tests/ has no packages): random drives, a world
stand-in and a demonstrator, so that storage and the collect loop are tested without the simulator."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from herd.data.recording import Drive
from herd.data.schema import Demonstration
from herd.data.storage import DemoStorage


def random_drive(rng: np.random.Generator, n: int | None = None, overhead: bool = False, reached: bool = True) -> Drive:
    """A wandering drive of n points about 0.3 m apart, ending at its goal."""
    n = int(rng.integers(3, 33)) if n is None else n
    steps = rng.normal(size=(n, 2))
    steps = 0.3 * steps / np.linalg.norm(steps, axis=1, keepdims=True)
    positions = np.cumsum(steps, axis=0) + rng.uniform(-4, 4, size=2)
    frames = rng.integers(0, 256, size=(n, 96, 96), dtype=np.uint8) if overhead else None
    return Drive(positions, rng.normal(size=(n, 24)), positions[-1], overhead=frames, reached=reached)


def write_dataset(path: Path, n: int, seed: int = 0, chunk_size: int = 4, overhead: bool = False) -> list[Drive]:
    """A dataset of n random demonstrations (appended if `path` holds one); returns their drives."""
    rng = np.random.default_rng(seed)
    drives = [random_drive(rng, overhead=overhead) for _ in range(n)]
    with DemoStorage.open_for_append(path, overhead=overhead, chunk_size=chunk_size) as storage:
        run = storage.add_run({"source": "scripted", "settings": {"fake": True}, "checkpoint": None, "seed": seed})
        for i, d in enumerate(drives):
            storage.append(Demonstration.from_drive(d, world_seed=seed, drive_index=i, layout="large_empty"), run)
    return drives


def snapshot(path: Path) -> dict[str, tuple[bytes, int]]:
    """Every file's bytes and mtime under `path`: to show that nothing was touched."""
    return {str(p.relative_to(path)): (p.read_bytes(), p.stat().st_mtime_ns) for p in path.rglob("*") if p.is_file()}


class FakeWorld:
    """Enough of BoxDeliveryWorld for the collect loop: reset(seed), a layout name, an episode end."""

    def __init__(self, config=None, episode_drives: int = 1000) -> None:
        self.layout = SimpleNamespace(name="large_empty")
        self.episode_drives = episode_drives
        self.resets: list[int] = []

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.resets.append(seed)
        self.drives = 0
        return {}

    @property
    def done(self) -> bool:
        return self.drives >= self.episode_drives


class FakeDemonstrator:
    """Drives of random length from the world's RNG (some too short or too long, some unreached)."""

    def __init__(
        self, fail_at: int | None = None, error: type[BaseException] = KeyboardInterrupt, overhead=False, **settings
    ):
        self.settings = {"fail_at": fail_at, **settings}
        self.fail_at, self.error, self.calls, self.overhead = fail_at, error, 0, overhead

    def drive(self, world: FakeWorld, goal: np.ndarray) -> Drive:
        if self.fail_at is not None and self.calls == self.fail_at:
            raise self.error()
        self.calls += 1
        world.drives += 1
        n = int(world.rng.integers(1, 36))
        drive = random_drive(world.rng, n=n, overhead=self.overhead, reached=bool(world.rng.random() > 0.1))
        drive.info = {"path_length": 0.3 * n, "collisions": 0}
        return drive


def fake_goals(world_cfg, checkpoint, epsilon, rng):
    return lambda world: rng.uniform(-4, 4, size=2)
