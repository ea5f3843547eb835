"""herd.tables skips (and names) the folders a glob such as `runs/herd/*` matches that hold no checkpoint."""

from __future__ import annotations

from pathlib import Path

import pytest

import herd.tables
from herd.tables import holds_checkpoint, main


def _failed_start(folder: Path) -> Path:
    """What a start that stopped before its first checkpoint may leave: Hydra's files only."""
    (folder / ".hydra").mkdir(parents=True)
    (folder / "train.log").write_text("")
    return folder


def _run(folder: Path) -> Path:
    (folder / "checkpoints" / "step_00000010").mkdir(parents=True)
    return folder


def test_folders_without_a_checkpoint_are_skipped_and_named_on_stderr(tmp_path, monkeypatch, capsys):
    given = []
    monkeypatch.setattr(herd.tables, "make_tables", lambda runs, *args, **kwargs: given.extend(runs))
    run, empty = _run(tmp_path / "herd" / "a"), _failed_start(tmp_path / "herd" / "b")
    missing = tmp_path / "herd" / "typo"  # not a folder at all: still the tables' error to report
    main([str(run), str(empty), str(missing), "--out", str(tmp_path / "tables")])
    assert given == [str(run), str(missing)]
    err = capsys.readouterr().err
    assert f"skipping {empty}: no checkpoint in it" in err and str(run) not in err


def test_nothing_to_tabulate_is_one_error(tmp_path, capsys):
    empty = _failed_start(tmp_path / "herd" / "b")
    with pytest.raises(SystemExit) as exit_info:
        main([str(empty), "--out", str(tmp_path / "tables")])
    assert exit_info.value.code == 1 and "none of the 1 folder(s) given holds a checkpoint" in capsys.readouterr().err


def test_what_counts_as_holding_a_checkpoint(tmp_path):
    assert holds_checkpoint(_run(tmp_path / "run"))
    assert holds_checkpoint(tmp_path / "run" / "checkpoints")
    (tmp_path / "best_only" / "checkpoints" / "best").mkdir(parents=True)
    assert holds_checkpoint(tmp_path / "best_only")
    step = tmp_path / "shipped"
    step.mkdir()
    (step / "state.pt").write_bytes(b"")
    assert holds_checkpoint(step)
    assert not holds_checkpoint(_failed_start(tmp_path / "failed"))


@pytest.mark.parametrize("flag", [[], ["--task-metrics"]])
def test_task_metrics_columns_are_asked_for_by_a_flag(tmp_path, monkeypatch, flag):
    given = {}
    monkeypatch.setattr(herd.tables, "make_tables", lambda runs, *args, **kwargs: given.update(kwargs))
    main([str(_run(tmp_path / "herd" / "a")), "--out", str(tmp_path / "tables"), *flag])
    assert given["task_metrics"] is bool(flag)
