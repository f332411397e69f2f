"""The report's figure, read from its artists (colours, gids, spans, legend boxes)."""

from __future__ import annotations

import numpy as np
import pytest

from crane_bringup.metrics import RunArrays
from crane_bringup.report import PANELS, figure

T = np.linspace(0.0, 20.0, 2001)
PHASES = [("push", 0.0, 5.0), ("coast", 5.0, 12.0), ("stop", 12.0, 20.0)]


def _run(scale: float, gantry: float = 0.0) -> RunArrays:
    x = scale * np.minimum(T, 10.0)
    sway = 0.02 * scale * np.sin(T)
    g = gantry * T
    return RunArrays(
        T, x, np.gradient(x, T), g, np.full_like(T, 20.0), sway, 0.1 * g, 1e4 * sway, 1e3 * g
    )


@pytest.fixture
def close_figures():
    import matplotlib.pyplot as plt

    yield
    plt.close("all")


def _lines_by_run(fig) -> dict[str, set[str]]:
    from matplotlib.colors import to_hex

    colours: dict[str, set[str]] = {}
    for a in fig.axes:
        for line in a.lines:
            run = line.get_gid().split(":")[0]
            colours.setdefault(run, set()).add(to_hex(line.get_color()))
    return colours


def test_one_colour_per_run_in_every_panel_and_no_idle_gantry(close_figures):
    fig = figure([("shaped", _run(1.0)), ("baseline", _run(1.5))], PHASES)
    colours = _lines_by_run(fig)
    assert set(colours) == {"shaped", "baseline"}
    assert all(len(c) == 1 for c in colours.values()), colours
    assert colours["shaped"] != colours["baseline"]
    for a in fig.axes:  # every panel draws both runs
        assert {line.get_gid().split(":")[0] for line in a.lines} == {"shaped", "baseline"}
    gids = {line.get_gid() for a in fig.axes for line in a.lines}
    assert not any("gantry" in g for g in gids)  # the gantry never moved: not drawn
    legend_texts = {t.get_text() for a in fig.axes for t in a.get_legend().get_texts()}
    assert not any("gantry" in t for t in legend_texts)


def test_a_moving_gantry_is_drawn_for_every_run(close_figures):
    fig = figure([("a", _run(1.0, gantry=0.1)), ("b", _run(1.0))], PHASES)
    gids = {line.get_gid() for a in fig.axes for line in a.lines}
    assert {"a:gantry", "b:gantry"} <= gids


def test_phases_are_shaded_in_every_panel_and_named_once(close_figures):
    fig = figure([("run", _run(1.0))], PHASES)
    assert len(fig.axes) == len(PANELS)
    for a in fig.axes:
        spans = [p for p in a.patches if (p.get_gid() or "").startswith("phase:")]
        assert [p.get_gid() for p in spans] == [f"phase:{n}" for n, _, _ in PHASES]
    names = [t.get_text() for t in fig.axes[0].texts]
    assert names == [n for n, _, _ in PHASES]


def test_every_legend_sits_right_of_its_panel_off_the_data(close_figures):
    fig = figure([("shaped", _run(1.0)), ("baseline", _run(1.5))], PHASES)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for a in fig.axes:
        legend = a.get_legend().get_window_extent(renderer)
        panel = a.get_window_extent(renderer)
        assert legend.x0 >= panel.x1, a.get_ylabel()


def test_without_a_scenario_there_are_no_phase_spans(close_figures):
    fig = figure([("run", _run(1.0))], None)
    assert not any((p.get_gid() or "").startswith("phase:") for a in fig.axes for p in a.patches)
