"""herd.evaluation.targets: the comparison against the targets, from tables written by herd.tables' own writer."""

from __future__ import annotations

import json
import math

import pytest

from herd.evaluation import targets
from herd.evaluation.paper_tables import ENV_TITLES, LABELS, PAPER, csv_text


def row(experiment: str, env: str, boxes: list[float], distance: list[float], std: float = 1.0) -> dict:
    """A herd.tables CSV row whose seed means are `boxes` / `distance` (20 episodes each)."""
    paper = PAPER[experiment][env]
    return {
        "experiment": experiment,
        "method": LABELS[experiment],
        "environment": ENV_TITLES[env],
        "boxes_mean": sum(boxes) / len(boxes),
        "boxes_std": std,
        "distance_mean": sum(distance) / len(distance),
        "distance_std": 10 * std,
        "seeds": len(boxes),
        "episodes": 20 * len(boxes),
        "training_seeds": ";".join(str(i) for i in range(len(boxes))),
        "boxes_per_seed": ";".join(f"{v:.4f}" for v in boxes),
        "distance_per_seed": ";".join(f"{v:.4f}" for v in distance),
        "paper_boxes_mean": paper[0],
        "paper_boxes_std": paper[1],
        "paper_distance_mean": paper[2],
        "paper_distance_std": paper[3],
    }


@pytest.fixture
def tables(tmp_path):
    out = tmp_path / "tables_seed1"
    out.mkdir()
    table1 = [
        row("sam", "small_empty", [9.0, 8.0], [300.0, 340.0]),
        row("sam", "large_divider", [14.0], [500.0]),
        row("herd", "small_empty", [9.5, 9.5], [200.0, 220.0]),
        row("herd", "large_divider", [10.0, 12.0], [520.0, 540.0]),
    ]
    # paper distances, SmallEmpty: HeRD 115 < no step penalty 119 < no diffusion 130 < cumulative 150 < only 246
    table2 = [
        row("herd", "small_empty", [9.5, 9.5], [200.0, 220.0]),
        row("no_diffusion", "small_empty", [7.0], [250.0]),
        row("only_diffusion", "small_empty", [9.0], [400.0]),
        row("cumulative_progress", "small_empty", [9.0], [230.0]),  # swapped with no diffusion (paper: 150 > 130)
        row("no_step_penalty", "small_empty", [9.0], [215.0]),
    ]
    (out / "table1.csv").write_text(csv_text(table1))
    (out / "table2.csv").write_text(csv_text(table2))
    (out / "runs.json").write_text(json.dumps({"eval_seed": 1}))
    return out


def test_differences_and_targets_per_environment(tables):
    cells = targets.read_cells(tables)
    by_env = {c["environment"]: c for c in targets.against_baseline(cells)}
    assert set(by_env) == {"small_empty", "large_divider"}
    se = by_env["small_empty"]
    assert se["boxes"]["diff"] == pytest.approx(1.0)
    assert se["distance"]["diff"] == pytest.approx(-110.0)
    assert se["boxes_met"] and se["distance_met"]
    # episodes: std 1 over 40 episodes on each side; seeds: HeRD's seeds agree, SAM's are 1 box apart
    assert se["boxes"]["se_episodes"] == pytest.approx(math.sqrt(2 / 40))
    assert se["boxes"]["se_seeds"] == pytest.approx(math.sqrt(0.5 / 2))
    assert se["per_box"] == pytest.approx((210 / 9.5, 320 / 8.5))
    ld = by_env["large_divider"]
    assert not ld["boxes_met"] and not ld["distance_met"]
    assert ld["boxes"]["se_seeds"] is None  # SAM has one training seed: no seed-level error
    assert ld["seeds"] == (2, 1)


def test_distance_order_counts_the_swapped_pair(tables):
    cells = targets.read_cells(tables)
    agree, compared, wrong = targets.distance_order_agreement(cells, "small_empty")
    assert compared == 10
    assert (agree, wrong) == (9, [("no_diffusion", "cumulative_progress")])
    assert targets.distance_order_agreement(cells, "large_divider") == (0, 0, [])  # HeRD alone: nothing to order


def test_report_names_what_was_missed(tables, tmp_path):
    out = tmp_path / "targets.md"
    targets.main([str(tables), "--out", str(out)])
    text = out.read_text()
    assert "## Eval seed 1" in text
    assert "| LargeDivider | 2 / 1 | -3.00 (se: episodes" in text and "| missed | missed |" in text
    assert "Boxes met in 1 of 2, distance in 1 of 2." in text
    assert "9 of 10 pairs as the paper's; swapped: No diffusion policy / Cumulative progress reward." in text
    assert "| No diffusion policy | SmallEmpty | -2.50 (-0.05) | +40 (+15) |" in text


def test_a_folder_without_tables_is_one_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        targets.main([str(tmp_path)])
    assert "no table1.csv or table2.csv" in capsys.readouterr().err


def test_a_foreign_csv_is_named(tmp_path):
    (tmp_path / "table1.csv").write_text("experiment,environment\nsam,Nowhere\n")
    with pytest.raises(targets.TargetsError, match="not a herd.tables row"):
        targets.read_cells(tmp_path)


def test_the_odometry_is_shown_beside_distance_where_the_tables_have_it(tmp_path):
    out = tmp_path / "tables"
    out.mkdir()
    herd, sam = row("herd", "small_empty", [9.5], [200.0]), row("sam", "small_empty", [9.0], [300.0])
    herd["odometry_mean"] = 260.0  # SAM's row from an older table: no odometry
    (out / "table1.csv").write_text(csv_text([sam, herd]))
    text = targets.markdown({"seed 1": targets.read_cells(out)})
    assert "| odometry HeRD / SAM (m) |" in text and "| 260 / - |" in text
    assert "| SmallEmpty | 9.50 (10.00) | 200 (115) | 260 |" in text
    assert "chord sum" in text and "integrated path length" in text


def test_a_cell_keeps_which_training_seed_each_value_is(tmp_path):
    out = tmp_path / "tables"
    out.mkdir()
    herd = row("herd", "small_empty", [9.5, 9.0], [200.0, 210.0])
    herd["training_seeds"], herd["odometry_per_seed"] = "3;7", "250.0000;270.0000"
    (out / "table1.csv").write_text(csv_text([herd, row("sam", "small_empty", [9.0], [300.0])]))
    cells = targets.read_cells(out)
    assert cells[("herd", "small_empty")].training_seeds == (3, 7)
    assert cells[("herd", "small_empty")].odometry_per_seed == (250.0, 270.0)
    assert cells[("sam", "small_empty")].odometry_per_seed == ()  # a table from before odometry was a column
