"""`python -m herd.tables --iqm`: each method's IQM over training runs and rooms, checked by hand."""

from pathlib import Path

import pytest

import herd.tables
from herd.evaluation.iqm_table import iqm_rows, room_boxes, scores, write_iqm
from herd.tables import main

# per-seed means as pool() gives them: two seeds in each of the paper's rooms
HERD = {
    "small_empty": {"boxes_per_seed": [10.0, 9.0], "distance_per_seed": [115.0, 230.0]},
    "small_columns": {"boxes_per_seed": [8.0, 10.0], "distance_per_seed": [114.0, 114.0]},
    "large_columns": {"boxes_per_seed": [20.0, 18.0], "distance_per_seed": [339.0, 678.0]},
    "large_divider": {"boxes_per_seed": [19.0, 16.0], "distance_per_seed": [345.0, 1035.0]},
}
POOLED = {"herd": HERD, "sam": {"small_empty": {"boxes_per_seed": [7.0], "distance_per_seed": [230.0]}}}


def test_scores_are_put_on_one_scale_per_room():
    assert [room_boxes(e) for e in HERD] == [10, 10, 20, 20]
    assert scores(HERD, "boxes") == [[1.0, 0.9], [0.8, 1.0], [1.0, 0.9], [0.95, 0.8]]
    assert scores(HERD, "distance") == [[1.0, 2.0], [1.0, 1.0], [1.0, 2.0], [1.0, 3.0]]  # over the paper's HeRD


def test_the_rows_hold_the_hand_computed_iqm_and_an_interval_around_it():
    sam, herd = iqm_rows(POOLED, ["sam", "herd"])
    # boxes: sorted 0.8 0.8 0.9 0.9 | 0.95 1 1 1, a quarter (2) cut from each end: mean of 0.9 0.9 0.95 1.0
    assert herd["boxes_fraction_iqm"] == pytest.approx(0.9375)
    assert herd["distance_ratio_iqm"] == pytest.approx(1.25)  # 1 1 1 1 1 2 2 3: mean of 1 1 1 2
    assert 0.8 <= herd["boxes_fraction_low"] <= 0.9375 <= herd["boxes_fraction_high"] <= 1.0
    assert herd["runs"] == 8 and herd["environments"] == "SmallEmpty;SmallColumns;LargeColumns;LargeDivider"
    assert (sam["boxes_fraction_iqm"], sam["boxes_fraction_low"], sam["boxes_fraction_high"]) == (0.7, 0.7, 0.7)
    assert sam["distance_ratio_iqm"] == pytest.approx(2.0) and sam["runs"] == 1


def test_the_files_are_written_and_the_same_on_every_invocation(tmp_path):
    text = write_iqm(POOLED, tmp_path, episodes=20)
    assert (tmp_path / "iqm.md").read_text() == text
    assert "| HeRD | SmallEmpty, SmallColumns, LargeColumns, LargeDivider | 8 | 0.94 [" in text
    assert "20 episodes" in text and "resampled within each environment" in text
    csv_text = (tmp_path / "iqm.csv").read_text()
    assert csv_text.splitlines()[0].startswith("experiment,method,environments,runs,boxes_fraction_iqm")
    write_iqm(POOLED, tmp_path / "again", episodes=20)
    assert (tmp_path / "again" / "iqm.csv").read_text() == csv_text


def _run(folder: Path) -> Path:
    (folder / "checkpoints" / "step_00000010").mkdir(parents=True)
    return folder


@pytest.mark.parametrize("flag", [[], ["--iqm"]])
def test_the_cli_writes_the_iqm_table_when_asked(tmp_path, monkeypatch, capsys, flag):
    monkeypatch.setattr(herd.tables, "make_tables", lambda *args, **kwargs: POOLED)
    main([str(_run(tmp_path / "herd" / "a")), "--out", str(tmp_path / "tables"), *flag])
    assert (tmp_path / "tables" / "iqm.md").is_file() is bool(flag)
    assert ("Interquartile mean over training runs" in capsys.readouterr().out) is bool(flag)
