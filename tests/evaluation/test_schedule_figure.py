"""experiments/tables_60k/schedule.py's figure from the committed run logs: every series tells itself apart,
every panel has a legend, no legend covers data, and schedule.md regenerates byte for byte."""

import importlib.util
from pathlib import Path

import matplotlib
import pytest
from matplotlib.colors import to_hex

matplotlib.use("Agg")
SCRIPT = Path(__file__).resolve().parents[2] / "experiments" / "tables_60k" / "schedule.py"


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    import matplotlib.pyplot as plt

    spec = importlib.util.spec_from_file_location("schedule_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    figures, close = [], plt.close
    plt.close = lambda fig=None: figures.append(fig)  # keep the figure main() closes
    out = tmp_path_factory.mktemp("schedule")
    try:
        module.main(["--out", str(out)])
    finally:
        plt.close = close
    yield module, figures[0], out
    plt.close("all")


def series(ax):
    """The lines that stand for rows: labelled, markers on (the reference lines have none)."""
    return [line for line in ax.get_lines() if not line.get_label().startswith("_") and line.get_marker() == "o"]


def test_every_series_has_its_own_colour_and_line_style(drawn):
    _, fig, _ = drawn
    for ax in fig.axes:
        looks = [(to_hex(line.get_color()), line.get_linestyle()) for line in series(ax)]
        assert len(looks) > 1 and len(set(looks)) == len(looks)
        for style in {ls for _, ls in looks}:  # one schedule: one colour per method
            colours = [c for c, ls in looks if ls == style]
            assert len(set(colours)) == len(colours)
    assert len(series(fig.axes[0])) == len(drawn[0].RUNS)  # every row of the script is drawn


def test_methods_keep_their_colour_across_schedules(drawn):
    module, fig, _ = drawn
    by_label = {line.get_label(): to_hex(line.get_color()) for line in series(fig.axes[0])}
    herd = {c for label, c in by_label.items() if module.method_of(label) == "HeRD"}
    assert len(herd) == 1 and sum(module.method_of(label) == "HeRD" for label in by_label) >= 2


def test_every_panel_has_a_legend_outside_the_data(drawn):
    _, fig, _ = drawn
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = [ax.get_legend() for ax in fig.axes]
    assert all(legend is not None for legend in legends)
    for legend in legends:
        box = legend.get_window_extent(renderer)
        assert not any(box.overlaps(ax.get_window_extent(renderer)) for ax in fig.axes)
    for ax, legend in zip(fig.axes, legends, strict=True):  # each legend lists the series of its panel
        assert {line.get_label() for line in series(ax)} <= {t.get_text() for t in legend.get_texts()}


def test_the_table_regenerates_and_the_figure_is_written(drawn):
    _, _, out = drawn
    assert (out / "schedule.md").read_text() == (SCRIPT.parent / "schedule.md").read_text()
    assert (out / "schedule.png").read_bytes()[:4] == b"\x89PNG"
