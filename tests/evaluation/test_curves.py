import json

import matplotlib
import numpy as np
import pytest

import herd.evaluation.curves as curves_module
from herd.evaluation.curves import (
    PANELS,
    evaluation_curve,
    palette,
    plot_learning_curve,
    plot_seed_curves,
    read_scalar,
    seed_count,
)

matplotlib.use("Agg")


def fake_run(root, name, scalars, learning_starts=None, eval_every=None, warmup="uniform"):
    """A run folder as herd.train leaves it: CSV scalars and a checkpoint's resolved config."""
    run = root / name
    for scalar, rows in scalars.items():
        path = run / "logs" / "exp" / "scalars" / f"{scalar}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("".join(f"{s},{v}\n" for s, v in rows))
    if learning_starts is not None:
        config = {"trainer": {"learning_starts": learning_starts, "warmup": warmup}, "run": {"eval_every": eval_every}}
        (run / "checkpoints" / "best").mkdir(parents=True)
        (run / "checkpoints" / "best" / "config.json").write_text(json.dumps(config))
    return run


@pytest.fixture
def figures(monkeypatch):
    """The figures plot_seed_curves and plot_learning_curve save, kept open for the test to inspect."""
    kept, save = [], curves_module.save_atomic
    monkeypatch.setattr(curves_module, "save_atomic", lambda fig, out, **kw: kept.append(fig) or save(fig, out, **kw))
    monkeypatch.setattr(matplotlib.pyplot, "close", lambda fig=None: None)
    yield kept
    matplotlib.pyplot.close("all")


def legend_outside_every_axes(fig) -> bool:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend() is not None)]
    assert legends, "no legend drawn"
    return all(
        not leg.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer))
        for leg in legends
        for ax in fig.axes
    )


def test_plots_every_panel_from_csv_logs(tmp_path):
    for name, _ in PANELS:
        path = tmp_path / "logs" / "sam" / "scalars" / f"{name}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("100,1.0\n200,2.5\n")
    steps, values = read_scalar(tmp_path, "train/episode_boxes")
    assert steps.tolist() == [100, 200] and values.tolist() == [1.0, 2.5]
    out = plot_learning_curve(tmp_path, tmp_path / "curve.png")
    assert out.stat().st_size > 1000


def test_missing_logs_name_the_scalar(tmp_path):
    with pytest.raises(FileNotFoundError, match="train/episode_boxes"):
        read_scalar(tmp_path, "train/episode_boxes")


def test_periodic_evaluation_is_drawn_over_the_training_boxes_when_logged(tmp_path, monkeypatch):
    from matplotlib.axes import Axes

    for name in [n for n, _ in PANELS] + ["val/boxes"]:
        path = tmp_path / "logs" / "sam" / "scalars" / f"{name}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("100,1.0\n200,2.5\n")
    drawn = []
    plot = Axes.plot
    monkeypatch.setattr(Axes, "plot", lambda ax, *a, **k: drawn.append(k.get("label")) or plot(ax, *a, **k))
    plot_learning_curve(tmp_path, tmp_path / "curve.png")
    assert len(drawn) == len(PANELS) + 1 and "periodic greedy evaluation (held-out seeds)" in drawn


def test_one_runs_panels_shade_the_warm_up_and_keep_the_legend_off_the_data(tmp_path, figures):
    run = fake_run(tmp_path, "sam", {n: [(300, 5.0), (900, 2.0)] for n, _ in PANELS}, learning_starts=500)
    plot_learning_curve(run, tmp_path / "curve.png")
    (fig,) = figures
    assert "warm-up (uniform random actions)" in [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend_outside_every_axes(fig)


def test_the_legend_counts_seeds_in_english():
    assert [seed_count(n) for n in (1, 2, 5)] == ["1 seed", "2 seeds", "5 seeds"]


@pytest.mark.parametrize("n", [1, 10, 11, 14, 20, 21, 30])
def test_every_series_gets_its_own_colour(n):
    colours = palette(n)
    assert len(colours) == n and len(set(colours)) == n


def test_periodic_evaluations_line_up_on_their_multiple_of_eval_every():
    # each evaluation runs at the first episode end after 10k, 20k, ...; seed 1 stopped after 20k
    logs = [
        (np.array([10071.0, 20256.0, 30007.0]), np.array([4.0, 13.0, 15.0])),
        (np.array([10012.0, 20003.0]), np.array([6.0, 11.0])),
    ]
    curve = evaluation_curve(logs, 10000)
    assert curve.steps.tolist() == [10000, 20000, 30000] and curve.counts.tolist() == [2, 2, 1]
    assert curve.mean.tolist() == [5.0, 12.0, 15.0]
    low, high = curve.band("min-max")
    assert low.tolist() == [4.0, 11.0, 15.0] and high.tolist() == [6.0, 13.0, 15.0]
    low, high = curve.band("± SE")  # std 1.414 / sqrt(2) = 1; one seed: no band
    assert np.allclose(high - curve.mean, [1.0, 1.0, 0.0])


def test_seed_curves_draw_the_periodic_evaluation_with_a_band_and_the_legend_outside(tmp_path, figures):
    training = [(200, 5.0), (1500, 1.9)]  # falls: the warm-up's random episodes, then early greedy play
    runs = [
        fake_run(tmp_path, f"herd_seed{s}", {"train/episode_boxes": training, "val/boxes": val}, 1000, 10000)
        for s, val in enumerate(([(10071, 4.0), (20256, 13.0)], [(10012, 6.0), (20003, 11.0)]))
    ]
    sam = fake_run(tmp_path, "sam", {"train/episode_boxes": training, "val/boxes": [(10050, 9.0)]}, 1000, 10000)
    out, notes = plot_seed_curves({"HeRD": runs, "SAM": [sam]}, tmp_path / "curves.png")
    assert out.read_bytes()[:4] == b"\x89PNG" and notes == []
    (fig,) = figures
    (ax,) = fig.axes
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert lines["HeRD (2 seeds)"].get_ydata().tolist() == [5.0, 12.0]  # the evaluations' mean, not training
    assert lines["SAM (1 seed)"].get_ydata().tolist() == [9.0]
    assert "periodic greedy evaluation" in ax.get_ylabel()
    assert len(ax.collections) == 1  # one band: HeRD's two seeds (SAM's single seed has none)
    assert "band (2+ seeds): their min-max" in ax.get_legend().get_title().get_text()
    colours = [line.get_color() for line in ax.get_lines() if not line.get_label().startswith("_")]
    assert len(set(map(str, colours))) == 2
    assert legend_outside_every_axes(fig)


def test_without_periodic_evaluations_the_warm_up_is_set_apart_from_the_training_curve(tmp_path, figures):
    rows = [(300, 5.0), (500, 5.0), (700, 4.0), (1500, 1.9)]
    run = fake_run(tmp_path, "sam", {"train/episode_boxes": rows}, learning_starts=500)
    out, notes = plot_seed_curves({"SAM": [run]}, tmp_path / "curves.png")
    assert out is not None and any("training episodes drawn" in n for n in notes)
    (ax,) = figures[0].axes
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert min(lines["SAM (1 seed)"].get_xdata()) == 700  # no point logged inside the warm-up
    marker = lines["SAM: its warm-up's episodes (uniform random actions)"]
    assert marker.get_xdata().tolist() == [500] and marker.get_ydata().tolist() == [5.0]
    assert any(line.get_linestyle() == ":" and line.get_xdata()[0] == 500 for line in ax.get_lines())
    assert "training episode" in ax.get_ylabel()


def test_runs_without_logs_write_nothing_and_say_so(tmp_path):
    (tmp_path / "empty").mkdir()
    out, notes = plot_seed_curves({"SAM": [tmp_path / "empty"]}, tmp_path / "curves.png")
    assert out is None and not (tmp_path / "curves.png").exists()
    assert any("left out" in n for n in notes)
