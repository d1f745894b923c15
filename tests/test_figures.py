"""The figures explain themselves: a legend entry for every drawn element, a colour bar for V,
drift arrows where there is a drift, a 3-D view of a 3-D scene, a bounded trade-off plot that is
readable with one M."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from matplotlib.quiver import Quiver  # noqa: E402

from srhc_drake.planning.plan_selection import plan_scenario  # noqa: E402
from srhc_drake.scenario.model import load_scenario  # noqa: E402
from srhc_drake.viz import scene_figures  # noqa: E402


def _legend_texts(ax) -> list[str]:
    legend = ax.get_legend()
    assert legend is not None
    return [t.get_text() for t in legend.get_texts()]


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario("paper_fig2")
    return sc, plan_scenario(sc)


def test_plan_figure_legend_and_colour_bar(paper):
    sc, plan = paper
    fig = scene_figures.plot_plan(sc, plan)
    ax = fig.axes[0]
    texts = " | ".join(_legend_texts(ax))
    for what in (
        "obstacle",
        "outer circle R_i",
        "target circle ε_i",
        "goal ball",
        "start",
        "waypoints",
        "reference path",
    ):
        assert what in texts, what
    assert "workspace boundary" not in texts  # off-screen in the zoomed plan: no entry
    # the colour bar of V is a second axes with its label
    assert len(fig.axes) == 2
    assert "navigation function V" in fig.axes[1].get_ylabel()
    plt.close(fig)


def test_wind_scene_draws_its_drift():
    sc = load_scenario("wind_2d")
    fig, ax = scene_figures.scene_axes(sc)
    scene_figures.draw_scene(ax, sc, contours=False)
    quivers = [c for c in ax.collections if isinstance(c, Quiver)]
    assert quivers and "drift b(x)" in quivers[0].get_label()
    plt.close(fig)
    sc = load_scenario("paper_fig2")  # no drift, no arrows
    fig, ax = scene_figures.scene_axes(sc)
    scene_figures.draw_scene(ax, sc, contours=False)
    assert not [c for c in ax.collections if isinstance(c, Quiver)]
    plt.close(fig)


def test_three_d_scene_is_drawn_in_three_d():
    sc = load_scenario("sphere_world_3d")
    plan = plan_scenario(sc)
    fig = scene_figures.plot_plan(sc, plan)
    ax = fig.axes[0]
    assert ax.name == "3d"
    texts = " | ".join(_legend_texts(ax))
    for what in ("obstacle", "outer sphere R_i", "target sphere ε_i", "goal ball"):
        assert what in texts, what
    # equal scales: the three axis ranges have the same length
    spans = [abs(b - a) for a, b in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    assert max(spans) == pytest.approx(min(spans))
    plt.close(fig)


def _sweep_row(M):
    return {
        "M": M,
        "mission_failure": 0.3,
        "mission_failure_ci": (0.2, 0.4),
        "mission_failure_theory": (0.25, 0.35),
        "input_bound": 70.0,
        "per_domain_p_out": [(0.05, 0.04, 100), (0.1, 0.12, 100)],
    }


@pytest.mark.parametrize("Ms", [[5.0], [1.0, 3.0, 5.0]])
def test_bounded_trade_off_readable_with_one_or_many_M(Ms):
    from srhc_drake.analysis.figures import bounded_figure

    fig = bounded_figure([_sweep_row(M) for M in Ms])
    ax = fig.axes[0]
    lo, hi = ax.get_xlim()
    assert hi - lo >= 2.0  # not a point on an axis from 4.8 to 5.2
    texts = " | ".join(_legend_texts(ax))
    assert "input bound" in texts and "theory" in texts and "measured" in texts
    assert "penalty M" in ax.get_xlabel()
    plt.close(fig)
