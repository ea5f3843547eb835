"""DemoDataset: one suffix sample per recorded point, goal padding, the split and the training cap."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from data_fakes import write_dataset

from herd.data import REFERENCE_MAX_TRAIN_EPISODES, DemoDataset, split_demonstrations
from herd.data.storage import DatasetError


@pytest.fixture
def dataset(tmp_path):
    drives = write_dataset(tmp_path / "ds", 12, seed=3)
    return tmp_path / "ds", drives


def test_each_original_point_starts_one_sample(dataset):
    path, drives = dataset
    train = DemoDataset(path, split="train", val_fraction=0.25)
    val = DemoDataset(path, split="val", val_fraction=0.25)
    assert len(train) == sum(drives[i].num_points for i in train.demonstrations)
    assert len(val) == sum(drives[i].num_points for i in val.demonstrations)
    counts = torch.bincount(train.tensors()["demo_index"], minlength=12)
    for i in train.demonstrations:
        assert counts[i] == drives[i].num_points


def test_a_sample_is_the_rest_of_the_path_padded_with_the_goal(dataset):
    path, drives = dataset
    ds = DemoDataset(path, val_fraction=0.0)
    item = ds[0]
    assert set(item) >= {"waypoints", "state", "goal"}
    assert item["waypoints"].shape == (32, 2) and item["state"].shape == (24,) and item["goal"].shape == (2,)
    assert item["waypoints"].dtype == item["state"].dtype == item["goal"].dtype == torch.float32
    for i in range(len(ds)):
        s = ds[i]
        d = drives[int(s["demo_index"])]
        start, k = int(s["start"]), int(s["waypoints_valid"].sum())
        assert k == 32 - start  # the interpolated path from `start` to its end
        goal = torch.as_tensor(d.goal, dtype=torch.float32)
        assert torch.equal(s["goal"], goal)
        assert torch.equal(s["waypoints"][k - 1], goal) and (s["waypoints"][k:] == goal).all()  # end-padded
        # it starts at a recorded point, conditioned on the state recorded there
        j = int(np.flatnonzero(np.all(d.positions.astype(np.float32) == s["waypoints"][0].numpy(), axis=1))[0])
        assert torch.equal(s["state"], torch.as_tensor(d.states[j]))
    # the first sample of a demonstration is its whole interpolated path: recorded points at their places
    first = ds[0]
    assert int(first["start"]) == 0 and first["waypoints_valid"].all()


def test_the_split_is_by_demonstration(dataset):
    path, _ = dataset
    train = DemoDataset(path, split="train", val_fraction=0.3, seed=1)
    val = DemoDataset(path, split="val", val_fraction=0.3, seed=1)
    t, v = set(train.demonstrations.tolist()), set(val.demonstrations.tolist())
    assert t and v and not t & v and t | v == set(range(12))
    assert set(train.tensors()["demo_index"].tolist()) == t and set(val.tensors()["demo_index"].tolist()) == v


def test_split_rules():
    train, val = split_demonstrations(1000, 0.02, seed=42)
    assert 5 <= len(val) <= 40 and len(train) + len(val) == 1000
    assert len(split_demonstrations(5, 0.02)[1]) == 1  # a non-zero fraction: at least one in val
    assert len(split_demonstrations(1, 0.5)[0]) == 1  # and at least one for training
    assert len(split_demonstrations(50, 0.0)[1]) == 0
    # appending never moves a demonstration across the split
    small, big = split_demonstrations(300, 0.1, seed=7), split_demonstrations(900, 0.1, seed=7)
    assert set(small[1]) == set(big[1][big[1] < 300])
    with pytest.raises(ValueError):
        split_demonstrations(10, 1.0)


def test_max_train_episodes_caps_training_only(tmp_path):
    write_dataset(tmp_path / "ds", 120, chunk_size=64)
    capped = DemoDataset(tmp_path / "ds", max_train_episodes=REFERENCE_MAX_TRAIN_EPISODES, val_fraction=0.1)
    full = DemoDataset(tmp_path / "ds", val_fraction=0.1)
    val = DemoDataset(tmp_path / "ds", split="val", max_train_episodes=90, val_fraction=0.1)
    assert REFERENCE_MAX_TRAIN_EPISODES == 90 and len(capped.demonstrations) == 90
    assert set(capped.demonstrations) < set(full.demonstrations)
    assert np.array_equal(val.demonstrations, full.val_demonstrations)


def test_the_normaliser_is_fitted_on_training_demonstrations_only(dataset):
    path, drives = dataset
    train = DemoDataset(path, split="train", val_fraction=0.25)
    val = DemoDataset(path, split="val", val_fraction=0.25)
    wp = torch.as_tensor(np.concatenate([drives[i].positions for i in train.demonstrations]), dtype=torch.float32)
    norm = train.normalizer["waypoints"]
    torch.testing.assert_close(norm.input_min, wp.min(0).values)
    torch.testing.assert_close(norm.input_max, wp.max(0).values)
    states = torch.as_tensor(np.concatenate([drives[i].states for i in train.demonstrations]))
    torch.testing.assert_close(train.normalizer["state"].input_max, states.max(0).values)
    assert torch.equal(val.normalizer["waypoints"].scale, norm.scale)  # the val split shares it
    y = train.normalizer.normalize(train.tensors())
    assert y["waypoints"].abs().max() <= 1 + 1e-6 and y["state"].abs().max() <= 1 + 1e-6


def test_an_empty_or_missing_dataset_is_an_error(tmp_path):
    with pytest.raises(DatasetError):
        DemoDataset(tmp_path / "nothing")
    write_dataset(tmp_path / "empty", 0)
    with pytest.raises(DatasetError, match="no demonstrations"):
        DemoDataset(tmp_path / "empty")


def test_a_dataloader_batches_it(dataset):
    path, _ = dataset
    batch = next(iter(torch.utils.data.DataLoader(DemoDataset(path), batch_size=8, shuffle=True)))
    assert batch["waypoints"].shape == (8, 32, 2) and batch["state"].shape == (8, 24)
