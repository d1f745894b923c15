"""Defects found in a screenshot review of every figure the CLI writes (issue 26, item 1), each
checked from the figure's data: shape and map worlds drawn with their true shapes (before,
``srhc plan office_2d --png`` failed with KeyError and forest_room_3d showed no obstacle), the
design's planning obstacles r + δ + w, the legend below the x label, the Monte Carlo figures'
legends outside the data, plain tick numbers, and ``srhc risk`` without ``--t-max``."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from srhc_drake.planning.plan_selection import plan_scenario  # noqa: E402
from srhc_drake.scenario import load_scenario  # noqa: E402
from srhc_drake.viz import scene_figures  # noqa: E402


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _plan_figure(name):
    sc = load_scenario(name)
    fig = scene_figures.plot_plan(sc, plan_scenario(sc))
    return sc, fig, fig.axes[0]


def test_shape_world_plan_draws_true_shapes_and_its_box():
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Polygon

    from srhc_drake.scenario.world_settings import scenario_world

    sc, fig, ax = _plan_figure("office_2d")
    world = scenario_world(sc)
    shapes = [c for c in ax.collections if isinstance(c, PatchCollection)]
    assert len(shapes) == 1 and len(shapes[0].get_paths()) == len(world.obstacles) == 14
    box = [p for p in ax.patches if isinstance(p, Polygon) and not p.get_fill()]
    assert len(box) == 1
    xy = box[0].get_xy()
    assert np.allclose(xy.min(axis=0), [0, 0]) and np.allclose(xy.max(axis=0), [12, 8])
    # the bounding ball (radius 7.21) is not drawn as the workspace
    assert not any(isinstance(p, Circle) and p.get_radius() > 7 for p in ax.patches)
    assert not any(len(line.get_xdata()) == 181 and np.ptp(line.get_xdata()) > 14
                   for line in ax.get_lines())  # fmt: skip
    x0, x1 = ax.get_xlim()
    assert x0 < 0 < 12 < x1 and x1 - x0 < 14  # the world's extent, padded 5 %
    texts = _legend(ax)
    assert "obstacle (true shape)" in texts and "workspace boundary" in texts
    assert "geodesic V" in ax.get_title() and "k = 0" not in ax.get_title()
    assert len(fig.axes) == 2  # the contours of the geodesic V have their colour bar
    assert "geodesic value" in fig.axes[1].get_ylabel()
    plt.close(fig)


def test_map_world_legend_names_occupied_and_unknown_cells():
    _, fig, ax = _plan_figure("two_rooms_map")
    assert ax.images, "the occupancy map is drawn as an image"
    texts = _legend(ax)
    assert "occupied cell (map)" in texts and "unknown cell (map)" in texts
    assert "obstacle (true shape)" not in texts
    plt.close(fig)


def test_legend_sits_below_the_x_label_of_a_flat_world():
    _, fig, ax = _plan_figure("two_rooms_map")
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    assert ax.get_legend().get_window_extent(r).y1 < ax.xaxis.label.get_window_extent(r).y0
    plt.close(fig)


def test_three_d_shape_world_shows_its_obstacles():
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from srhc_drake.viz.world_scene import VOXELS

    sc, fig, ax = _plan_figure("forest_room_3d")
    assert any(isinstance(c, Poly3DCollection) for c in ax.collections)
    assert ax.get_xlim() == pytest.approx((0, 8)) and ax.get_zlim() == pytest.approx((0, 3))
    labels = [h.get_label() for h in ax._srhc_handles]
    assert f"obstacle (true shape, {8 / VOXELS:.2g} m voxels)" in labels
    assert "workspace boundary" in labels
    plt.close(fig)


def test_design_figure_draws_the_obstacles_it_plans_around():
    from srhc_drake.sampled.design import design_for_rate

    sc = load_scenario("paper_fig2")
    d = design_for_rate(sc, 100.0, 10.0)
    fig = scene_figures.plot_plan(sc, None, design=d)
    ax = fig.axes[0]
    pad = d.buffer + d.shell
    for o in sc.obstacles:  # the rings of r + δ + w: where design.world's obstacles are
        rings = [
            line for line in ax.get_lines() if len(line.get_xdata()) == 181
            and np.isclose(np.hypot(line.get_xdata()[0] - o.center[0],
                                    line.get_ydata()[0] - o.center[1]), o.radius + pad)
        ]  # fmt: skip
        assert len(rings) == 1
    assert d.world(sc).obstacle_radii == pytest.approx([o.radius + pad for o in sc.obstacles])
    assert any(t.startswith("obstacle as planned: r_j + δ + w") for t in _legend(ax))
    plt.close(fig)


def _studies():
    from srhc_drake.analysis.studies.montecarlo import run_study

    sc = load_scenario("paper_fig2")
    plan = plan_scenario(sc)
    return [run_study(sc, plan, v, runs=40, seed=0, progress=False) for v in ("exact", "paper")]


def test_domain_energy_legends_are_outside_the_data():
    from srhc_drake.analysis.figures import domain_energy_figure

    fig = domain_energy_figure(_studies())
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    for ax in fig.axes:
        assert ax.get_legend().get_window_extent(r).y1 < ax.get_window_extent(r).y0
    plt.close(fig)


def test_bounded_figure_plain_ticks_and_room_above_one():
    from srhc_drake.analysis.figures import bounded_figure

    row = {
        "M": 1.0, "mission_failure": 0.3, "mission_failure_ci": (0.2, 0.4),
        "mission_failure_theory": (0.25, 0.35), "input_bound": 70.0,
        "per_domain_p_out": [(1.0, 0.4, 100), (0.1, 0.12, 100)],
    }  # fmt: skip
    fig = bounded_figure([row, {**row, "M": 5.0, "input_bound": 2.0}])
    fig.canvas.draw()
    ax2 = fig.axes[-1]  # the twin axis of the input bound
    texts = [t.get_text() for t in ax2.get_yticklabels(minor=True) + ax2.get_yticklabels()]
    texts = [t for t in texts if t]
    assert texts and not any("10^" in t or "×" in t or "$" in t for t in texts), texts
    assert "2" in texts or "20" in texts
    right = fig.axes[1]
    assert right.get_ylim()[1] > 1.0 and right.get_xlim()[1] > 1.0  # the (0.4, 1) point inside
    plt.close(fig)


def test_risk_chart_without_t_max_runs(tmp_path, capsys):
    """`srhc risk SCENE --png` without --t-max failed with TypeError: float(None)."""
    from srhc_drake.cli.main import main

    png = tmp_path / "risk.png"
    assert main(["risk", "paper_fig2", "--runs", "4", "--rates", "100", "--png", str(png)]) in (
        0,
        1,
    )
    assert png.stat().st_size > 0
