"""A folder of memory-mapped demonstrations that survives interruption and refuses to write into bad data.

Layout of a dataset folder:

    meta.json          format, schema version, committed count, chunk size, fields, layout names, runs
    chunks/000000/     a tensordict memmap of `chunk_size` demonstrations (TensorDict.memmap_like)
    chunks/000001/     ...
    .lock              held (flock) by the one process appending

Chunks are created whole under a temporary name and renamed into place, then filled one row per
demonstration. A demonstration counts once meta.json says so: `count` is rewritten (temporary file,
fsync, rename) after its row is written, so a kill at any moment leaves every demonstration committed
before it intact, and the rows past `count` are free space. Appending only writes rows at or past
`count`; every committed row carries a CRC-32 that is checked on opening, so damage is reported, not
trained on. Any problem (truncated file, corrupt JSON, another schema version) is one DatasetError
naming it, raised before anything is written.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from herd.data.schema import FORMAT, SCHEMA_VERSION, Demonstration, checksum, field_specs

META = "meta.json"
CHUNKS = "chunks"
LOCK = ".lock"
DEFAULT_CHUNK_SIZE = 256
TMP_PREFIX = ".tmp-"


class DatasetError(ValueError):
    """A dataset that cannot be read or appended to; the message names the path and the problem."""


def _torch_dtype(name: str) -> torch.dtype:
    return getattr(torch, name)


def _expected_bytes(rows: int, shape: tuple[int, ...], dtype: str) -> int:
    return rows * math.prod(shape) * np.dtype(dtype).itemsize


def _write_json_atomic(path: Path, data: dict) -> None:
    """Replace `path` by `data` so that a reader or a kill sees the old file or the new one, never half."""
    tmp = path.with_name(f"{TMP_PREFIX}{path.name}.{os.getpid()}")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def is_blank(path: Path) -> bool:
    """No dataset here yet: missing, empty, or only what an interrupted creation leaves (lock, empty chunks/)."""
    if not path.exists():
        return True
    if not path.is_dir():
        return False
    for entry in path.iterdir():
        if entry.name == LOCK or entry.name.startswith(TMP_PREFIX):
            continue
        if entry.name == CHUNKS and entry.is_dir() and all(e.name.startswith(TMP_PREFIX) for e in entry.iterdir()):
            continue
        return False
    return True


class DemoStorage:
    """Demonstrations on disk; `open` to read, `open_for_append` to add (creating the folder if needed)."""

    def __init__(self, path: Path, meta: dict, lock_fd: int | None = None) -> None:
        self.path = path
        self.meta = meta
        self._lock_fd = lock_fd
        self._chunk_cache: dict[int, TensorDict] = {}

    # --- opening ---------------------------------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike, *, verify: bool = True) -> DemoStorage:
        """Open an existing dataset read-only, checking its schema, file sizes and (verify) checksums."""
        path = Path(path)
        if not (path / META).is_file():
            raise DatasetError(f"no demonstration dataset at {path} (no {META})")
        storage = cls(path, cls._read_meta(path))
        storage._check_files(verify)
        return storage

    @classmethod
    def open_for_append(
        cls, path: str | os.PathLike, *, overhead: bool, chunk_size: int = DEFAULT_CHUNK_SIZE
    ) -> DemoStorage:
        """Open a dataset to add demonstrations, creating it if the folder is missing or empty.

        An existing dataset is checked in full before anything is written; `overhead` must match what
        it stores. Only one process may append at a time (the folder's lock).
        """
        path = Path(path)
        if chunk_size < 1:
            raise DatasetError(f"chunk_size must be at least 1, got {chunk_size}")
        if path.exists() and not path.is_dir():
            raise DatasetError(f"{path} is a file, not a dataset folder")
        blank = is_blank(path)
        if not blank:  # validate before touching anything (not even the lock file)
            if not (path / META).is_file():
                raise DatasetError(f"{path} holds files but no {META}: not a demonstration dataset; not writing there")
            cls.open(path, verify=True)
        path.mkdir(parents=True, exist_ok=True)
        lock_fd = os.open(path / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(lock_fd)
            raise DatasetError(f"{path} is being written by another process (its {LOCK} is held)") from None
        try:
            if (path / META).is_file():  # re-read under the lock: another writer may have committed meanwhile
                storage = cls(path, cls._read_meta(path), lock_fd)
                storage._check_files(verify=False)  # checksums were verified just above
                if storage.overhead != overhead:
                    raise DatasetError(
                        f"{path} was created with overhead={str(storage.overhead).lower()}, "
                        f"this collection has overhead={str(overhead).lower()}"
                    )
            else:
                specs = field_specs(overhead)
                meta = {
                    "format": FORMAT,
                    "schema_version": SCHEMA_VERSION,
                    "count": 0,
                    "chunk_size": int(chunk_size),
                    "overhead": bool(overhead),
                    "fields": {k: {"shape": list(s), "dtype": d} for k, (s, d) in specs.items()},
                    "layouts": [],
                    "runs": [],
                }
                (path / CHUNKS).mkdir(exist_ok=True)
                _write_json_atomic(path / META, meta)
                storage = cls(path, meta, lock_fd)
            storage._remove_temporaries()
            return storage
        except BaseException:
            fcntl.flock(lock_fd, fcntl.LOCK_UN)
            os.close(lock_fd)
            raise

    @staticmethod
    def _read_meta(path: Path) -> dict:
        try:
            meta = json.loads((path / META).read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise DatasetError(f"{path / META} is corrupt or unreadable: {e}") from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise DatasetError(f"{path / META} is not a herd demonstration dataset (format {FORMAT!r} expected)")
        version = meta.get("schema_version")
        if version != SCHEMA_VERSION:
            raise DatasetError(
                f"{path} has schema version {version}, this herd reads version {SCHEMA_VERSION}; "
                "collect into a new folder (nothing was changed)"
            )
        try:
            overhead, count, chunk_size = bool(meta["overhead"]), int(meta["count"]), int(meta["chunk_size"])
            fields = {k: (tuple(v["shape"]), v["dtype"]) for k, v in meta["fields"].items()}
            if not isinstance(meta["layouts"], list) or not isinstance(meta["runs"], list):
                raise TypeError("'layouts' and 'runs' must be lists")
        except (KeyError, TypeError, ValueError) as e:
            raise DatasetError(f"{path / META} is corrupt: missing or malformed entry {e}") from None
        if fields != field_specs(overhead):
            raise DatasetError(f"{path / META}: its fields do not match schema version {SCHEMA_VERSION}")
        if count < 0 or chunk_size < 1:
            raise DatasetError(f"{path / META} is corrupt: count {count}, chunk_size {chunk_size}")
        return meta

    def _check_files(self, verify: bool) -> None:
        """Every chunk holding committed rows exists with full-size files; with `verify`, every checksum."""
        specs = field_specs(self.overhead)
        for c in range(self._chunks_needed(self.count)):
            folder = self._chunk_path(c)
            if not folder.is_dir():
                raise DatasetError(f"{self.path} is truncated: {folder.name} of {CHUNKS}/ is missing")
            for name, (shape, dtype) in specs.items():
                file = folder / f"{name}.memmap"
                want = _expected_bytes(self.chunk_size, shape, dtype)
                size = file.stat().st_size if file.is_file() else None
                if size != want:
                    problem = "is missing" if size is None else f"has {size} bytes, expected {want}"
                    raise DatasetError(f"{self.path} is truncated or corrupt: {file.relative_to(self.path)} {problem}")
            try:
                self._chunk(c)
            except Exception as e:  # tensordict's own meta.json
                where = folder.relative_to(self.path)
                raise DatasetError(f"{self.path} is corrupt: {where} does not load ({e})") from e
        if verify and self.count:
            self._verify_checksums()

    def _verify_checksums(self) -> None:
        """Every committed row against its CRC-32, one chunk at a time (memory stays one chunk)."""
        n_layouts, n_runs = len(self.meta["layouts"]), len(self.meta["runs"])
        for c in range(self._chunks_needed(self.count)):
            rows = min(self.chunk_size, self.count - c * self.chunk_size)
            chunk = self._chunk(c)
            arrays = {k: torch.as_tensor(v[:rows]).numpy() for k, v in chunk.items()}
            for j in range(rows):
                if checksum({k: a[j] for k, a in arrays.items()}) != int(arrays["checksum"][j]):
                    index = c * self.chunk_size + j
                    raise DatasetError(f"{self.path} is corrupt: demonstration {index} does not match its checksum")
            layout, run = arrays["layout"], arrays["run"]
            if (layout < 0).any() or (layout >= n_layouts).any() or (run < 0).any() or (run >= n_runs).any():
                raise DatasetError(f"{self.path} is corrupt: a demonstration names a layout or run {META} lacks")

    # --- properties --------------------------------------------------------------------------------
    @property
    def count(self) -> int:
        return int(self.meta["count"])

    def __len__(self) -> int:
        return self.count

    @property
    def chunk_size(self) -> int:
        return int(self.meta["chunk_size"])

    @property
    def overhead(self) -> bool:
        return bool(self.meta["overhead"])

    @property
    def writable(self) -> bool:
        return self._lock_fd is not None

    def _chunks_needed(self, rows: int) -> int:
        return -(-rows // self.chunk_size)

    def _chunk_path(self, c: int) -> Path:
        return self.path / CHUNKS / f"{c:06d}"

    def _chunk(self, c: int) -> TensorDict:
        if c not in self._chunk_cache:
            self._chunk_cache[c] = TensorDict.load_memmap(self._chunk_path(c))
        return self._chunk_cache[c]

    # --- reading -----------------------------------------------------------------------------------
    def read(self, fields: list[str] | tuple[str, ...] | None = None) -> dict[str, torch.Tensor]:
        """The committed demonstrations' fields as in-memory tensors [count, ...] (all fields by default)."""
        specs = field_specs(self.overhead)
        names = list(specs) if fields is None else list(fields)
        unknown = [n for n in names if n not in specs]
        if unknown:
            raise KeyError(f"unknown fields {unknown}; this dataset has {list(specs)}")
        parts: dict[str, list[torch.Tensor]] = {n: [] for n in names}
        for c in range(self._chunks_needed(self.count)):
            rows = min(self.chunk_size, self.count - c * self.chunk_size)
            chunk = self._chunk(c)
            for n in names:
                parts[n].append(torch.as_tensor(chunk[n][:rows]).clone())
        return {
            n: torch.cat(p) if p else torch.empty((0, *specs[n][0]), dtype=_torch_dtype(specs[n][1]))
            for n, p in parts.items()
        }

    def metadata(self, index: int) -> dict[str, Any]:
        """What is known of demonstration `index`: layout, room seed, source, settings, checkpoint, ..."""
        if not 0 <= index < self.count:
            raise IndexError(f"demonstration {index} out of range (dataset has {self.count})")
        c, j = divmod(index, self.chunk_size)
        chunk = self._chunk(c)
        run = self.meta["runs"][int(chunk["run"][j])]
        return {
            "index": index,
            "layout": self.meta["layouts"][int(chunk["layout"][j])],
            "world_seed": int(chunk["world_seed"][j]),
            "drive_index": int(chunk["drive_index"][j]),
            "num_points": int(chunk["num_points"][j]),
            "reached": bool(chunk["reached"][j]),
            "run": int(chunk["run"][j]),
            **{k: run.get(k) for k in ("source", "settings", "checkpoint", "seed")},
        }

    # --- writing -----------------------------------------------------------------------------------
    def add_run(self, info: dict[str, Any]) -> int:
        """Record a collection run (source, settings, checkpoint, seed, ...) and return its index."""
        self._need_writable()
        try:
            json.dumps(info)
        except (TypeError, ValueError) as e:
            raise ValueError(f"run metadata must be JSON: {e}") from None
        meta = {**self.meta, "runs": [*self.meta["runs"], {**info, "first_index": self.count}]}
        _write_json_atomic(self.path / META, meta)
        self.meta = meta
        return len(meta["runs"]) - 1

    def append(self, demo: Demonstration, run: int) -> int:
        """Write one demonstration and commit it; returns its index. A kill before the commit loses only it."""
        self._need_writable()
        if not 0 <= run < len(self.meta["runs"]):
            raise ValueError(f"run {run} was not added (dataset has {len(self.meta['runs'])} runs)")
        layouts = list(self.meta["layouts"])
        if demo.layout not in layouts:
            layouts.append(demo.layout)
        arrays = demo.arrays(layout_id=layouts.index(demo.layout), run=run, overhead=self.overhead)
        index = self.count
        c, j = divmod(index, self.chunk_size)
        chunk = self._chunk_for_writing(c)
        chunk[j] = TensorDict({k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in arrays.items()}, [])
        meta = {**self.meta, "count": index + 1, "layouts": layouts}
        _write_json_atomic(self.path / META, meta)
        self.meta = meta
        return index

    def _chunk_for_writing(self, c: int) -> TensorDict:
        """Chunk `c`, created whole under a temporary name and renamed in if it does not exist yet."""
        final = self._chunk_path(c)
        if not final.is_dir():
            tmp = final.with_name(f"{TMP_PREFIX}{final.name}.{os.getpid()}")
            shutil.rmtree(tmp, ignore_errors=True)
            specs = field_specs(self.overhead)
            template = TensorDict(
                {k: torch.empty((self.chunk_size, *s), dtype=_torch_dtype(d)) for k, (s, d) in specs.items()},
                [self.chunk_size],
            )
            template.memmap_like(tmp)  # sparse files of the full size
            os.rename(tmp, final)
            self._chunk_cache.pop(c, None)
        return self._chunk(c)

    def _remove_temporaries(self) -> None:
        """Half-created chunks and metadata files of an interrupted writer (never referenced by meta.json)."""
        for parent in (self.path, self.path / CHUNKS):
            if parent.is_dir():
                for entry in parent.iterdir():
                    if entry.name.startswith(TMP_PREFIX):
                        if entry.is_dir():
                            shutil.rmtree(entry, ignore_errors=True)
                        else:
                            entry.unlink(missing_ok=True)

    def _need_writable(self) -> None:
        if not self.writable:
            raise DatasetError(f"{self.path} was opened read-only; use DemoStorage.open_for_append")

    # --- closing -----------------------------------------------------------------------------------
    def close(self) -> None:
        """Release the chunks and the writer's lock."""
        self._chunk_cache.clear()
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> DemoStorage:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
