import pytest

from herd.evaluation.curves import PANELS, plot_learning_curve, read_scalar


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
