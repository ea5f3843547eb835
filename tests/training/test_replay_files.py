"""The replay buffer's files: exact round trip (rows, positions, cursor, later sampling), small on disk."""

import subprocess
from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.data.replay_buffers import RandomSampler

from herd.io.checkpoint import CheckpointError
from herd.training.replay_files import ARRAYS, load_replay, match_rows, save_replay

MAP = (4, 96, 96)


def _buffer(capacity: int, seed: int = 0) -> TensorDictReplayBuffer:
    storage = LazyTensorStorage(capacity)
    return TensorDictReplayBuffer(
        storage=storage, sampler=RandomSampler(), batch_size=8, generator=torch.Generator().manual_seed(seed)
    )


def _episodes(steps: int, episode_len: int, envs: int = 1, seed: int = 0) -> TensorDict:
    """`steps` transitions per env, flattened as the trainer stores them: next observation = the following
    observation of the same env except at an episode end; sparse maps, as the env's are."""
    g = torch.Generator().manual_seed(seed)

    def maps(n: int) -> torch.Tensor:
        m = torch.randint(0, 255, (n, *MAP), generator=g, dtype=torch.uint8)
        return m * (torch.rand((n, *MAP), generator=g) < 0.05)

    obs, nxt, done = [], [], []
    for _ in range(envs):
        seq = maps(steps + 1)
        ends = (torch.arange(steps) % episode_len) == episode_len - 1
        terminal = maps(steps)
        obs.append(seq[:-1])
        nxt.append(torch.where(ends[:, None, None, None], terminal, seq[1:]))
        done.append(ends[:, None])
    # (envs, steps) -> step-major rows, env after env, as batch.reshape(-1) of a ParallelEnv batch
    o, n, d = (torch.stack(x, 1).reshape(envs * steps, *x[0].shape[1:]) for x in (obs, nxt, done))
    rows = envs * steps
    return TensorDict(
        {
            "observation": o,
            "action": torch.randint(0, 9216, (rows,), generator=g),
            "next": {
                "observation": n,
                "reward": torch.randn(rows, 1, generator=g),
                "done": d,
                "terminated": d.clone(),
                "steps_to_next_obs": torch.rand(rows, 1, generator=g),
            },
        },
        batch_size=[rows],
    )


def _same(a: TensorDictReplayBuffer, b: TensorDictReplayBuffer) -> None:
    assert len(a) == len(b) and a._writer._cursor == b._writer._cursor
    assert a._writer._write_count == b._writer._write_count
    want, got = a.storage._storage[: len(a)], b.storage._storage[: len(b)]
    assert set(want.keys(True, True)) == set(got.keys(True, True))
    for key in want.keys(True, True):
        assert want.get(key).dtype == got.get(key).dtype and torch.equal(want.get(key), got.get(key)), key


@pytest.mark.parametrize(
    ("capacity", "steps", "envs"),
    [(64, 40, 1), (64, 150, 1), (64, 30, 2), (200, 200, 1)],  # part filled, wrapped, two envs, exactly full
)
def test_a_saved_buffer_loads_back_bit_for_bit_and_samples_as_the_original(capacity, steps, envs, tmp_path):
    original = _buffer(capacity)
    data = _episodes(steps, episode_len=7, envs=envs)
    for start in range(0, len(data), 5):  # several extends, as the trainer's steps
        original.extend(data[start : start + 5])
    save_replay(original, tmp_path / "buffer")
    loaded = _buffer(capacity)
    load_replay(loaded, tmp_path / "buffer")
    _same(original, loaded)
    more = _episodes(9, episode_len=4, seed=1)  # the run goes on: same rows written, same samples drawn
    original.extend(more)
    loaded.extend(more)
    _same(original, loaded)
    for _ in range(3):
        assert torch.equal(original.sample()["index"], loaded.sample()["index"])


def test_each_observation_map_is_stored_once_and_compressed(tmp_path):
    buffer = _buffer(1000)
    buffer.extend(_episodes(500, episode_len=50))
    save_replay(buffer, tmp_path / "buffer")
    with np.load(tmp_path / "buffer" / ARRAYS) as arrays:
        assert "next.observation" not in arrays.files
        assert len(arrays["next.observation.extra"]) == 10  # only the episode ends' maps
    raw = 500 * 2 * int(np.prod(MAP))  # what two full maps per transition take
    assert (tmp_path / "buffer" / ARRAYS).stat().st_size < raw / 6


def test_match_rows_finds_equal_maps_anywhere_and_keeps_the_rest():
    first = np.arange(12, dtype=np.uint8).reshape(4, 3)
    second = np.stack([first[1], first[3], np.full(3, 99, np.uint8), first[0]])
    rows, extra = match_rows(first, second)
    assert rows.tolist() == [1, 3, 4, 0] and extra.tolist() == [2]


def test_a_buffer_of_another_capacity_or_a_broken_file_is_one_clear_error(tmp_path):
    buffer = _buffer(64)
    buffer.extend(_episodes(10, episode_len=4))
    save_replay(buffer, tmp_path / "buffer")
    with pytest.raises(CheckpointError, match="capacity 64"):
        load_replay(_buffer(32), tmp_path / "buffer")
    (tmp_path / "buffer" / ARRAYS).write_bytes(b"not an archive")
    with pytest.raises(CheckpointError, match="unreadable"):
        load_replay(_buffer(64), tmp_path / "buffer")


def test_a_torchrl_dump_of_older_checkpoints_still_loads(tmp_path):
    original = _buffer(64)
    original.extend(_episodes(20, episode_len=4))
    original.dumps(tmp_path / "old")
    loaded = _buffer(64, seed=5)
    generator = loaded._rng
    load_replay(loaded, tmp_path / "old")
    _same(original, loaded)
    assert loaded._rng is generator  # the trainer's checkpointed generator stays the one sampling


def _folder_bytes(folder: Path) -> int:
    return int(subprocess.run(["du", "-sb", str(folder)], capture_output=True, text=True, check=True).stdout.split()[0])


def test_a_100_step_run_with_the_full_size_buffer_stays_small_on_disk(tiny_config, one_torch_thread, tmp_path):
    from herd.training.dqn_trainer import DQNTrainer

    cfg = tiny_config(
        "trainer.buffer_size=10000", "trainer.total_steps=84", "trainer.learning_starts=16", "logger=none"
    )
    with DQNTrainer(cfg, tmp_path) as trainer:
        trainer.run()
        assert len(trainer.buffer) == 100
    assert _folder_bytes(tmp_path) < 20e6  # TorchRL's dump wrote 705 MB whatever the run's length
    buffer = tmp_path / "checkpoints" / "last" / "buffer"
    assert _folder_bytes(buffer) / 100 < 8000  # bytes per stored transition (two raw maps: 73,728)
