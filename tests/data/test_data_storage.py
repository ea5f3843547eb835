"""Storage: append, schema and damage errors that leave the files alone, and kill-safety."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from data_fakes import random_drive, snapshot, write_dataset

from herd.data.schema import SCHEMA_VERSION, Demonstration
from herd.data.storage import DatasetError, DemoStorage

ROOT = Path(__file__).resolve().parents[2]


def test_what_is_written_reads_back_exactly(tmp_path):
    drives = write_dataset(tmp_path / "ds", 9, chunk_size=4, overhead=True)  # 3 chunks, the last part-filled
    storage = DemoStorage.open(tmp_path / "ds")
    data = storage.read()
    assert len(storage) == 9 and data["path"].shape == (9, 32, 2) and data["overhead"].shape == (9, 32, 96, 96)
    for i, d in enumerate(drives):
        mask = data["mask"][i].numpy()
        assert np.array_equal(data["path"][i].numpy()[mask], d.positions)
        assert np.array_equal(data["state"][i].numpy()[mask], d.states)
        assert np.array_equal(data["overhead"][i].numpy()[mask], d.overhead)
    meta = storage.metadata(5)
    assert meta["layout"] == "large_empty" and meta["drive_index"] == 5 and meta["source"] == "scripted"
    assert meta["settings"] == {"fake": True} and meta["checkpoint"] is None


def test_append_adds_after_the_old_demonstrations_and_leaves_them_untouched(tmp_path):
    path = tmp_path / "ds"
    write_dataset(path, 6, seed=0, chunk_size=4)
    before = DemoStorage.open(path).read()
    chunk0 = (path / "chunks" / "000000" / "path.memmap").read_bytes()  # a full chunk: must never be written
    write_dataset(path, 5, seed=1)
    after = DemoStorage.open(path)
    assert len(after) == 11 and len(after.meta["runs"]) == 2 and after.meta["runs"][1]["first_index"] == 6
    data = after.read()
    for k, v in before.items():
        assert np.array_equal(data[k][:6].numpy(), v.numpy()), k
    assert (path / "chunks" / "000000" / "path.memmap").read_bytes() == chunk0
    assert after.metadata(7)["run"] == 1 and after.metadata(2)["run"] == 0


def test_a_folder_that_is_not_a_dataset_is_not_written(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(DatasetError, match="no meta.json"):
        DemoStorage.open_for_append(tmp_path, overhead=False)
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]
    with pytest.raises(DatasetError, match="no demonstration dataset"):
        DemoStorage.open(tmp_path / "missing")


def _damage_schema(path: Path) -> None:
    meta = json.loads((path / "meta.json").read_text())
    meta["schema_version"] = SCHEMA_VERSION + 1
    (path / "meta.json").write_text(json.dumps(meta))


def _damage_meta_json(path: Path) -> None:
    text = (path / "meta.json").read_text()
    (path / "meta.json").write_text(text[: len(text) // 2])  # a half-written file


def _truncate_memmap(path: Path) -> None:
    os.truncate(path / "chunks" / "000001" / "state.memmap", 1000)


def _remove_chunk(path: Path) -> None:
    for f in (path / "chunks" / "000001").iterdir():
        f.unlink()
    (path / "chunks" / "000001").rmdir()


def _flip_a_byte(path: Path) -> None:
    f = path / "chunks" / "000000" / "path.memmap"
    data = bytearray(f.read_bytes())
    data[8 * 64 + 3] ^= 0xFF  # demonstration 1's path
    f.write_bytes(bytes(data))


def _other_fields(path: Path) -> None:
    meta = json.loads((path / "meta.json").read_text())
    meta["fields"]["state"]["shape"] = [32, 48]
    (path / "meta.json").write_text(json.dumps(meta))


def _forget_the_runs(path: Path) -> None:
    meta = json.loads((path / "meta.json").read_text())
    meta["runs"] = []
    (path / "meta.json").write_text(json.dumps(meta))


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (_damage_schema, f"schema version {SCHEMA_VERSION + 1}, this herd reads version {SCHEMA_VERSION}"),
        (_damage_meta_json, "meta.json is corrupt"),
        (_truncate_memmap, "truncated or corrupt: chunks/000001/state.memmap has 1000 bytes"),
        (_remove_chunk, "truncated: 000001"),
        (_flip_a_byte, "demonstration 1 does not match its checksum"),
        (_other_fields, "fields do not match"),
        (_forget_the_runs, "names a layout or run meta.json lacks"),
    ],
)
def test_damage_gives_one_clear_error_and_nothing_is_modified(tmp_path, damage, message):
    path = tmp_path / "ds"
    write_dataset(path, 6, chunk_size=4)
    damage(path)
    before = snapshot(path)
    with pytest.raises(DatasetError, match=message):
        DemoStorage.open(path)
    with pytest.raises(DatasetError, match=message):
        DemoStorage.open_for_append(path, overhead=False)
    assert snapshot(path) == before


def test_appending_with_another_overhead_setting_is_refused(tmp_path):
    write_dataset(tmp_path / "ds", 2)
    with pytest.raises(DatasetError, match="overhead=false"):
        DemoStorage.open_for_append(tmp_path / "ds", overhead=True)


def test_only_one_writer_at_a_time(tmp_path):
    with (
        DemoStorage.open_for_append(tmp_path / "ds", overhead=False),
        pytest.raises(DatasetError, match="another process"),
    ):
        DemoStorage.open_for_append(tmp_path / "ds", overhead=False)
    DemoStorage.open_for_append(tmp_path / "ds", overhead=False).close()  # released


def test_a_drive_without_overhead_cannot_go_into_an_overhead_dataset(tmp_path):
    with DemoStorage.open_for_append(tmp_path / "ds", overhead=True) as s:
        run = s.add_run({"source": "scripted"})
        demo = Demonstration.from_drive(random_drive(np.random.default_rng(0)), world_seed=0, drive_index=0, layout="x")
        with pytest.raises(ValueError, match="overhead"):
            s.append(demo, run)
        assert len(s) == 0


KILLER = textwrap.dedent(
    """
    import os, signal, sys
    import numpy as np
    sys.path.insert(0, {tests!r})
    from data_fakes import random_drive
    import herd.data.storage as st
    from herd.data.schema import Demonstration

    commit = st._write_json_atomic
    def commit_or_die(path, meta):  # die after demonstration {die_at}'s row is written, before its commit
        if meta.get("count") == {die_at} + 1:
            os.kill(os.getpid(), signal.SIGKILL)
        commit(path, meta)
    st._write_json_atomic = commit_or_die
    rng = np.random.default_rng(0)
    s = st.DemoStorage.open_for_append({path!r}, overhead=False, chunk_size=4)
    run = s.add_run({{"source": "scripted"}})
    for i in range(20):
        s.append(Demonstration.from_drive(random_drive(rng), world_seed=0, drive_index=i, layout="large_empty"), run)
    """
)


def test_a_killed_writer_keeps_every_committed_demonstration(tmp_path):
    path = tmp_path / "ds"
    script = KILLER.format(tests=str(Path(__file__).parent), path=str(path), die_at=6)
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == -9, proc.stderr
    rng = np.random.default_rng(0)
    expected = [random_drive(rng) for _ in range(6)]
    storage = DemoStorage.open(path)  # checks sizes and checksums
    assert len(storage) == 6
    data = storage.read()
    for i, d in enumerate(expected):
        assert np.array_equal(data["path"][i].numpy()[data["mask"][i].numpy()], d.positions)
    # the half-written row 6 is free space: the next writer takes it over
    write_dataset(path, 3, seed=5)
    assert len(DemoStorage.open(path)) == 9
