"""The overlapped learner's shared replay storage costs the rows written, not the buffer's capacity."""

import re
from pathlib import Path

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from herd.training.double_dqn import random_batch
from herd.training.overlap import share_filled_rows

STATUS = Path("/proc/self/status")


def _shared_mb() -> float:
    return int(re.search(r"RssShmem:\s+(\d+)", STATUS.read_text()).group(1)) / 1024


@pytest.mark.skipif(not STATUS.exists(), reason="reads /proc/self/status")
def test_sharing_the_storage_commits_only_its_filled_rows():
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(10000), batch_size=4)
    buffer.extend(random_batch(500, torch.Generator().manual_seed(0)))
    storage = buffer.storage._storage
    before_rows = storage[:500].clone()
    shared_before = _shared_mb()
    share_filled_rows(storage, len(buffer))
    grown = _shared_mb() - shared_before
    assert all(storage.get(k).is_shared() for k in storage.keys(True, True))
    assert (storage[:500] == before_rows).all()
    assert storage.batch_size == torch.Size([10000])
    assert grown < 100, f"{grown:.0f} MB of shared memory for 500 rows (the whole capacity is 737 MB)"
