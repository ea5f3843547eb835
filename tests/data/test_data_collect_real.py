"""A real collection: the world and the scripted demonstrator into the dataset, read back for training."""

from __future__ import annotations

import numpy as np
import pytest

from herd.collect import collect
from herd.data import DemoDataset, DemoStorage
from herd.world import WorldConfig

pytest.importorskip("herd.data.scripted_demonstrator")
pytest.importorskip("herd.data.goals")


def test_scripted_drives_become_training_samples(tmp_path):
    cfg = WorldConfig.from_dict({"layout": "large_empty", "inactivity_cutoff": 10000})
    result = collect(tmp_path / "ds", episodes=4, world_config=cfg, seed=0, progress=False, overhead=True)
    assert result.kept >= 2 and result.stored == result.kept
    storage = DemoStorage.open(tmp_path / "ds")
    data = storage.read()
    for i in range(len(storage)):
        positions = data["path"][i].numpy()[data["mask"][i].numpy()]
        gaps = np.hypot(*np.diff(positions[:-1], axis=0).T)  # recorded every 0.3 m; the goal comes last
        assert np.all(gaps > 0.29) and np.all(gaps < 0.45)
        assert np.array_equal(positions[-1], data["goal"][i].numpy())
        assert data["overhead"][i].any()
    meta = storage.metadata(0)
    assert meta["source"] == "scripted" and meta["layout"] == "large_empty" and meta["settings"]
    train = DemoDataset(tmp_path / "ds", val_fraction=0.0)
    assert len(train) == int(data["num_points"].sum())
