"""The replay buffer on disk: only the filled rows, each observation map once, compressed.

TorchRL's own dump (`buffer.dumps`) writes every leaf at the buffer's full capacity as a memory map,
observation and next observation apart: 705 MB for the reference's 10,000 transitions, even when a short
run filled a hundred rows. Transition t's next observation is transition t+1's observation except at an
episode end, and the maps are mostly empty, so this format writes, in `<checkpoint>/buffer/`:

    replay.json       format, capacity, length, the writer's cursor and write count, each leaf's dtype and shape
    replay.npz        numpy's compressed archive (no pickles): every leaf's filled rows, except
                      `next.observation`, stored as `next.observation.row` (the observation row it equals, or
                      length + k for the k-th of `next.observation.extra`, the next maps no observation holds)

Which rows are equal is found by comparing bytes (a hash to find candidates, then the full maps), never
assumed from the done flags, so loading gives back exactly the rows saved, at the same storage positions,
with the same cursor: a resumed run samples what the uninterrupted one would. The in-memory buffer stays
TorchRL's (LazyTensorStorage, sampled by index); checkpoints written by TorchRL's dump still load.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from herd.io.checkpoint import CheckpointError

FORMAT = "herd-replay-1"
META, ARRAYS = "replay.json", "replay.npz"
POOLED = ("observation", ("next", "observation"))  # the second is stored as rows of the first
CHUNK = 1024  # rows written into the storage at a time on load (bounds the temporary copies)


def _name(key: str | tuple[str, ...]) -> str:
    return key if isinstance(key, str) else ".".join(key)


def _key(name: str) -> str | tuple[str, ...]:
    parts = tuple(name.split("."))
    return parts[0] if len(parts) == 1 else parts


def _digest(row: np.ndarray) -> bytes:
    return hashlib.blake2b(row.tobytes(), digest_size=16).digest()


def match_rows(first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(row, extra): second[i] == first[row[i]] where row[i] < len(first), else second[extra[row[i] - len(first)]].

    Tries first[i + 1] (the next transition of a one-env run), then any equal row (several envs, the ring's
    wrap); an equal hash is confirmed by comparing the maps.
    """
    n = len(first)
    rows, extra = np.empty(len(second), dtype=np.int64), []
    by_digest: dict[bytes, int] | None = None
    for i, row in enumerate(second):
        if i + 1 < n and np.array_equal(row, first[i + 1]):
            rows[i] = i + 1
            continue
        if by_digest is None:
            by_digest = {}
            for j in range(n):
                by_digest.setdefault(_digest(first[j]), j)
        j = by_digest.get(_digest(row))
        if j is not None and np.array_equal(row, first[j]):
            rows[i] = j
        else:
            rows[i] = n + len(extra)
            extra.append(i)
    return rows, np.asarray(extra, dtype=np.int64)


def save_replay(buffer: Any, folder: str | Path) -> None:
    """Write `buffer` (a TensorDictReplayBuffer on a TensorStorage, RoundRobinWriter) into `folder`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    storage, writer = buffer.storage, buffer._writer
    length = len(storage)
    filled = storage._storage[:length] if length else None
    arrays: dict[str, np.ndarray] = {}
    leaves: dict[str, dict[str, Any]] = {}
    if filled is not None:
        for key in filled.keys(include_nested=True, leaves_only=True):
            value = filled.get(key)
            leaves[_name(key)] = {"dtype": str(value.dtype).removeprefix("torch."), "shape": list(value.shape[1:])}
            arrays[_name(key)] = value.numpy()
        first, second = (_name(k) for k in POOLED)
        if first in arrays and second in arrays and arrays[first].shape == arrays[second].shape:
            rows, extra = match_rows(arrays[first], arrays[second])
            arrays[f"{second}.extra"] = arrays.pop(second)[extra]
            arrays[f"{second}.row"] = rows
    meta = {
        "format": FORMAT,
        "capacity": int(storage.max_size),
        "length": int(length),
        "cursor": int(writer._cursor),
        "write_count": int(writer._write_count),
        "leaves": leaves,
    }
    np.savez_compressed(folder / ARRAYS, **arrays)
    (folder / META).write_text(json.dumps(meta, indent=1))


def is_replay_folder(folder: str | Path) -> bool:
    return (Path(folder) / META).is_file()


def load_replay(buffer: Any, folder: str | Path) -> None:
    """Fill the empty `buffer` with what save_replay wrote into `folder`, rows at their saved positions.

    A folder of TorchRL's own dump (older checkpoints) is read with buffer.loads, its generator kept.
    """
    folder = Path(folder)
    if not is_replay_folder(folder):
        if not (folder / "storage").is_dir():
            raise CheckpointError(f"replay buffer {folder}: neither {META} nor a TorchRL dump")
        generator = buffer._rng
        buffer.loads(folder)
        if generator is not None:  # TorchRL's loads makes a new generator; the trainer checkpoints its own
            buffer.set_rng(generator)
        return
    try:
        meta = json.loads((folder / META).read_text())
        if meta.get("format") != FORMAT:
            raise ValueError(f"format {meta.get('format')!r}, expected {FORMAT!r}")
        arrays = np.load(folder / ARRAYS, allow_pickle=False)
    except (OSError, ValueError) as err:
        raise CheckpointError(f"replay buffer {folder}: unreadable ({err})") from None
    storage, writer = buffer.storage, buffer._writer
    if int(meta["capacity"]) != int(storage.max_size):
        raise CheckpointError(
            f"replay buffer {folder}: saved with capacity {meta['capacity']}, this buffer holds {storage.max_size}"
        )
    if len(storage):
        raise CheckpointError(f"replay buffer {folder}: loading into a buffer that already holds {len(storage)} rows")
    length = int(meta["length"])
    with arrays:
        columns = {name: arrays[name] for name in meta["leaves"] if name in arrays.files}
        first, second = (_name(k) for k in POOLED)
        if second in meta["leaves"] and second not in columns:
            pool, rows = columns[first], arrays[f"{second}.row"]
            pool_extra = arrays[f"{second}.extra"]
        for name, leaf in meta["leaves"].items():
            shape = (length, *leaf["shape"])
            got = columns[name].shape if name in columns else rows.shape + pool.shape[1:]
            if tuple(got) != shape:
                raise CheckpointError(f"replay buffer {folder}: {name} has shape {tuple(got)}, expected {shape}")
        for start in range(0, length, CHUNK):
            stop = min(start + CHUNK, length)
            chunk = {name: torch.from_numpy(np.ascontiguousarray(col[start:stop])) for name, col in columns.items()}
            if second in meta["leaves"] and second not in columns:
                picked = rows[start:stop]
                own = picked < len(pool)
                maps = np.empty((stop - start, *pool.shape[1:]), dtype=pool.dtype)
                maps[own] = pool[picked[own]]
                maps[~own] = pool_extra[picked[~own] - len(pool)]
                chunk[second] = torch.from_numpy(maps)
            data = TensorDict({_key(name): value for name, value in chunk.items()}, batch_size=[stop - start])
            storage.set(torch.arange(start, stop), data)
    if len(storage) != length:
        raise CheckpointError(f"replay buffer {folder}: {len(storage)} rows loaded, {length} saved")
    writer.load_state_dict({"_cursor": int(meta["cursor"]), "_write_count": int(meta["write_count"])})


class ReplayFiles:
    """The buffer as Checkpointer.save takes it (an object with `dumps(path)`), written by save_replay."""

    def __init__(self, buffer: Any) -> None:
        self.buffer = buffer

    def dumps(self, path: str | Path) -> None:
        save_replay(self.buffer, path)
