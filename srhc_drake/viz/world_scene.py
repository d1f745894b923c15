"""The scene of a 2-D shape or map world (a scenario with a ``world:`` entry, docs/worlds.md) for
the figures of :mod:`srhc_drake.viz.scene_figures`: the true shapes (boxes, polygons, capsules,
ellipses, half-planes, an occupancy map; :func:`srhc_drake.viz.world_figures.draw_world`), the
workspace's own outline (a box, not the bounding ball the planner's spheres live in), the level
sets of the plan's V (the geodesic value of :mod:`srhc_drake.planning.geodesic`, or φ) on the free
cells of a grid over the world's extent, and the plan over them
(:func:`srhc_drake.viz.scene_parts.draw_ball_scene` without its bounding-ball workspace).

Before, :func:`~srhc_drake.viz.scene_figures.draw_scene` built the sphere-world navigation
function of such a plan (``srhc plan office_2d --png`` failed with ``KeyError: 'center'``) and
drew the bounding ball as the workspace.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.viz.scene_parts import (
    OBSTACLE_COLOR,
    add_colorbar,
    add_legend_proxies,
    draw_ball_scene,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from srhc_drake.scenario.model import Scenario
    from srhc_drake.viz.scene_parts import DrawnPlan

__all__ = ["GRID", "VOXELS", "draw_world_3d", "draw_world_scene"]

#: grid points per side for the contours of V (the geodesic value costs ~0.1 ms a point)
GRID = 121


def _contours(ax, scenario, plan, world, view, levels: int, colorbar: bool) -> None:
    from matplotlib.colors import Normalize

    V_of = plan.value_function(scenario)
    xs = np.linspace(view[0][0], view[1][0], GRID)
    ys = np.linspace(view[0][1], view[1][1], GRID)
    X, Y = np.meshgrid(xs, ys)
    P = np.column_stack([X.ravel(), Y.ravel()])
    V = np.asarray(V_of.value(P), float)
    V = np.where((world.clearance(P) > 0) & np.isfinite(V), V, np.nan).reshape(X.shape)
    finite = V[np.isfinite(V)]
    if finite.size == 0:
        return
    lv = np.unique(np.quantile(finite, np.linspace(0.02, 0.98, levels)))
    if lv.size < 2:
        return
    norm = Normalize(vmin=float(lv[0]), vmax=float(lv[-1]))
    ax.contour(X, Y, V, levels=lv, cmap="viridis", norm=norm, linewidths=0.6, alpha=0.8)
    if colorbar:
        what = (
            "geodesic value V (0 at the goal)"
            if getattr(plan, "method", "") == "geodesic"
            else "navigation function V (0 at the goal, 1 on obstacles)"
        )
        add_colorbar(ax, norm, what)


def draw_world_scene(
    ax: Axes,
    scenario: Scenario,
    plan: DrawnPlan | None = None,
    *,
    contours: bool = True,
    levels: int = 18,
    colorbar: bool = True,
    known: Sequence[bool] | np.ndarray | None = None,
) -> Axes:
    """Draw a 2-D shape/map ``scenario`` and its ``plan`` on ``ax`` (module docstring); the view
    is the world's extent (:func:`srhc_drake.viz.world_figures.world_view`). Returns ``ax``."""
    from matplotlib.patches import Patch

    from srhc_drake.scenario.world_settings import scenario_world
    from srhc_drake.viz.world_figures import draw_world, world_view

    world = scenario_world(scenario)
    view = world_view(world)
    if contours and plan is not None:
        _contours(ax, scenario, plan, world, view, levels, colorbar)
    draw_world(ax, world, view=view, color=OBSTACLE_COLOR, zorder=3)
    # the plan, the start and the goal of the ball scene, without its bounding-ball workspace
    draw_ball_scene(
        ax, scenario, plan, contours=False, colorbar=False, known=known, workspace=False
    )
    handles = []
    grid = getattr(world, "map", None)
    if grid is not None:  # draw_world's image: occupied 0, unknown 0.6
        handles.append(Patch(color="0.0", label="occupied cell (map)"))
        if np.any(grid.state == -1):
            handles.append(Patch(color="0.6", label="unknown cell (map)"))
    else:
        handles.append(Patch(color=OBSTACLE_COLOR, label="obstacle (true shape)"))
    handles.append(Patch(fill=False, edgecolor="k", lw=0.8, label="workspace boundary"))
    add_legend_proxies(ax, *handles)
    ax.set_xlim(view[0][0], view[1][0])
    ax.set_ylim(view[0][1], view[1][1])
    ax.set_aspect("equal")
    return ax


#: voxels per side of the longest edge of a 3-D world's box
VOXELS = 48


def draw_world_3d(ax: Any, scenario: Scenario) -> list:
    """The obstacles of a 3-D shape world as voxels (cells of edge ≈ span / :data:`VOXELS` whose
    centre lies in an obstacle: obstacle part of the clearance ≤ 0), the workspace box as its 12
    edges, limits and box aspect on the world's extent; returns the legend proxies."""
    import itertools

    from matplotlib.artist import Artist
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from srhc_drake.core.errors import InputError
    from srhc_drake.scenario.world_settings import scenario_world
    from srhc_drake.world.clearance import World

    world = scenario_world(scenario)
    world = getattr(world, "base", world)  # a padded world (a vehicle's): its true shapes
    if not isinstance(world, World):
        raise InputError("world", "a 3-D world is made of shapes (an occupancy map is 2-D)")
    lo, hi = (np.asarray(v, float) for v in world.extent())
    h = float(np.max(hi - lo)) / VOXELS
    counts = np.maximum(1, np.round((hi - lo) / h).astype(int))
    edges = [np.linspace(lo[k], hi[k], counts[k] + 1) for k in range(3)]
    mids = [0.5 * (e[1:] + e[:-1]) for e in edges]
    C = np.stack(np.meshgrid(*mids, indexing="ij"), axis=-1)
    gap_o, _, _ = world.clearance_parts(C.reshape(-1, 3))
    filled = (np.asarray(gap_o) <= 0).reshape(C.shape[:3])
    handles: list[Artist] = []
    if filled.any():
        Xe, Ye, Ze = np.meshgrid(*edges, indexing="ij")
        ax.voxels(Xe, Ye, Ze, filled, facecolors=OBSTACLE_COLOR, edgecolor="none", alpha=0.5)
        handles.append(Patch(color=OBSTACLE_COLOR, alpha=0.5,
                             label=f"obstacle (true shape, {h:.2g} m voxels)"))  # fmt: skip
    if world.workspace is not None:
        for a, b in itertools.combinations(itertools.product(*zip(lo, hi)), 2):
            if np.sum(np.asarray(a) != np.asarray(b)) == 1:  # an edge of the box
                ax.plot(*zip(a, b), color="k", lw=0.8)
        handles.append(Line2D([], [], color="k", lw=0.8, label="workspace boundary"))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    return handles
