"""The parts of a 2-D scene figure that :mod:`srhc_drake.viz.scene_figures` and
:mod:`srhc_drake.viz.world_scene` share: the ball scene of a scenario (:func:`draw_ball_scene`:
the contours of ``V = φ``, the workspace circle, the obstacle discs, the drift arrows, the plan's
reference path, waypoints, target and outer circles, the goal ball and the start), the colours,
the colour bar (:func:`add_colorbar`) and the legend proxies (:func:`add_legend_proxies`).

It imports neither of those modules: :func:`srhc_drake.viz.scene_figures.draw_scene` dispatches a
shape/map world to :func:`srhc_drake.viz.world_scene.draw_world_scene`, which draws its plan with
:func:`draw_ball_scene` (before, world_scene imported ``draw_scene`` back: an import cycle).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.colorbar import Colorbar
    from matplotlib.colors import Normalize

    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "EPS_COLOR",
    "GOAL_COLOR",
    "OBSTACLE_COLOR",
    "DrawnPlan",
    "add_colorbar",
    "add_legend_proxies",
    "draw_ball_scene",
    "plot_circle",
]

#: the target circles / spheres ε_i
EPS_COLOR = "tab:red"
#: the goal ball
GOAL_COLOR = "tab:blue"
#: the obstacles
OBSTACLE_COLOR = "0.45"


def plot_circle(ax: Any, c: Any, r: float, **kw: Any) -> list:
    """The circle ∂B(c, r) in the plane of ``ax`` as a 181-point line (``ax.plot`` keywords)."""
    t = np.linspace(0, 2 * np.pi, 181)
    return ax.plot(c[0] + r * np.cos(t), c[1] + r * np.sin(t), **kw)


class DrawnPlan(Protocol):
    """What :func:`~srhc_drake.viz.scene_figures.draw_scene` reads of a plan: a
    :class:`~srhc_drake.planning.plan.Plan`, or the last generation of a sensing plan (:mod:`srhc_drake.viz.sensing_figures`)."""

    @property
    def domains(self) -> Sequence[Domain]: ...

    @property
    def waypoints(self) -> np.ndarray: ...

    @property
    def reference_path(self) -> np.ndarray: ...

    def navigation_function(self) -> NavigationFunction: ...


def _navigation(scenario, plan):
    if plan is not None:
        return plan.navigation_function()
    from srhc_drake.planning.navigation import navigation_for_scenario

    return navigation_for_scenario(scenario)[0]


def _draw_contours(
    ax: Axes, scenario: Scenario, plan: DrawnPlan | None, levels: int, colorbar: bool
) -> None:
    """Level sets of ``V = φ`` (the plan's, else the scenario's navigation function) on a 241 × 241
    grid over the workspace's bounding square, NaN off the free space, at ``levels`` quantiles
    (2 % to 98 %) of its values, with a colour bar when ``colorbar``; the coordinates past the
    first two are the goal's."""
    wc = np.asarray(scenario.workspace.center, float)
    wr = float(scenario.workspace.radius)
    goal = np.asarray(scenario.goal, float)
    nav = _navigation(scenario, plan)
    m = 241
    xs = np.linspace(wc[0] - wr, wc[0] + wr, m)
    ys = np.linspace(wc[1] - wr, wc[1] + wr, m)
    X, Y = np.meshgrid(xs, ys)
    P = np.tile(goal, (m * m, 1))
    P[:, 0] = X.ravel()
    P[:, 1] = Y.ravel()
    free = nav.world.clearance(P) > 0
    V = np.where(free, nav.value(P), np.nan).reshape(m, m)
    finite = V[np.isfinite(V)]
    if not finite.size:
        return
    lv = np.unique(np.quantile(finite, np.linspace(0.02, 0.98, levels)))
    if lv.size < 2:
        return
    from matplotlib.colors import Normalize

    norm = Normalize(vmin=float(lv[0]), vmax=float(lv[-1]))
    ax.contour(X, Y, V, levels=lv, cmap="viridis", norm=norm, linewidths=0.6, alpha=0.8)
    if colorbar:
        add_colorbar(ax, norm, "navigation function V (0 at the goal, 1 on obstacles)")


def _draw_obstacles(
    ax: Axes, scenario: Scenario, known: Sequence[bool] | np.ndarray | None
) -> None:
    """The obstacle discs: solid grey, or with a sensing mask ``known`` solid for the sensed ones
    and pale hatched for the never sensed; one legend entry per group (tagged ``_srhc_group``)."""
    from matplotlib.patches import Circle

    seen: set[str] = set()
    for j, o in enumerate(scenario.obstacles):
        c = np.asarray(o.center, float)
        unknown = known is not None and not bool(known[j])
        if known is None:
            group = "obstacle"
        elif unknown:
            group = "obstacle never sensed (unknown)"
        else:
            group = "obstacle sensed (known at the end)"
        style = (
            {"facecolor": "0.88", "edgecolor": "0.45", "hatch": "////", "lw": 0.8, "ls": "--"}
            if unknown
            else {"color": OBSTACLE_COLOR}
        )
        patch = Circle(
            (c[0], c[1]),
            float(o.radius),
            zorder=3,
            label=group if group not in seen else None,
            **style,
        )
        patch._srhc_group = group  # type: ignore[attr-defined]  # a legend group (finish_legend)
        seen.add(group)
        ax.add_patch(patch)


def _draw_plan(ax: Axes, plan: DrawnPlan) -> None:
    """The plan in 2-D: the reference path (dotted), each domain's outer circle ``R_i`` (dashed)
    and target circle ``ε_i`` (red; the last domain's is the goal ball, blue), the waypoints
    past the start (red crosses)."""
    path = np.asarray(plan.reference_path)
    if path.size:
        ax.plot(path[:, 0], path[:, 1], ":", color="k", lw=1.2, label="reference path")
    for i, d in enumerate(plan.domains):
        last = i == len(plan.domains) - 1
        plot_circle(
            ax,
            d.center,
            d.R,
            color="k",
            ls="--",
            lw=0.7,
            alpha=0.7,
            label="outer circle R_i (not to be reached)" if i == 0 else None,
        )
        if last:
            plot_circle(ax, d.center, d.eps, color=GOAL_COLOR, lw=1.2, label="goal ball")
        else:
            plot_circle(
                ax,
                d.center,
                d.eps,
                color=EPS_COLOR,
                lw=1.0,
                label="target circle ε_i (switch to the next domain)" if i == 0 else None,
            )
    W = np.asarray(plan.waypoints)
    if len(W) > 1:
        ax.plot(W[1:, 0], W[1:, 1], "x", color="r", ms=6, mew=1.5, label="waypoints", zorder=4)


def _draw_drift(ax: Axes, scenario: Scenario, n_arrows: int = 13) -> None:
    """Arrows of b(x) on a grid over the free workspace, scaled so the longest is one cell."""
    wc = np.asarray(scenario.workspace.center, float)
    wr = float(scenario.workspace.radius)
    g = np.linspace(-wr, wr, n_arrows)
    X, Y = np.meshgrid(wc[0] + g, wc[1] + g)
    P = np.stack([X.ravel(), Y.ravel()], axis=1)
    keep = scenario.clearance(P) > 0
    P = P[keep]
    B = scenario.drift_function(P)
    speed = np.linalg.norm(B, axis=1)
    if not P.size or speed.max() <= 0:
        return
    cell = 2 * wr / (n_arrows - 1)
    s = float(np.max(speed))
    ax.quiver(
        P[:, 0],
        P[:, 1],
        B[:, 0],
        B[:, 1],
        color="tab:cyan",
        angles="xy",
        scale_units="xy",
        scale=s / (0.8 * cell),
        width=0.003,
        alpha=0.8,
        zorder=2,
        label=f"drift b(x) (wind; largest {s:.3g} m/s)",
    )


def draw_ball_scene(
    ax: Axes,
    scenario: Scenario,
    plan: DrawnPlan | None = None,
    *,
    contours: bool = True,
    levels: int = 18,
    colorbar: bool = True,
    drift: bool = True,
    known: Sequence[bool] | np.ndarray | None = None,
    workspace: bool = True,
) -> Axes:
    """The 2-D ball scene of ``scenario`` and ``plan`` on ``ax`` (the parameters of
    :func:`srhc_drake.viz.scene_figures.draw_scene`); ``workspace`` draws the workspace's
    bounding circle (False for a shape world, whose own outline
    :func:`srhc_drake.viz.world_scene.draw_world_scene` draws). Returns ``ax``."""
    wc = np.asarray(scenario.workspace.center, float)
    wr = float(scenario.workspace.radius)
    goal = np.asarray(scenario.goal, float)
    if contours:
        _draw_contours(ax, scenario, plan, levels, colorbar)
    if workspace:
        plot_circle(ax, wc, wr, color="k", lw=1.2, label="workspace boundary")
    _draw_obstacles(ax, scenario, known)
    if drift and scenario.has_drift():
        _draw_drift(ax, scenario)
    if plan is not None:
        _draw_plan(ax, plan)
    else:
        plot_circle(
            ax, goal, float(scenario.goal_tolerance), color=GOAL_COLOR, lw=1.2, label="goal ball"
        )
    start = np.asarray(scenario.start, float)
    ax.plot(start[0], start[1], "o", color="b", ms=6, zorder=5, label="start")
    ax.set_aspect("equal")
    ax.set_xlim(wc[0] - wr * 1.02, wc[0] + wr * 1.02)
    ax.set_ylim(wc[1] - wr * 1.02, wc[1] + wr * 1.02)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def add_colorbar(ax: Axes, norm: Normalize, label: str, cmap: str = "viridis") -> Colorbar:
    """A continuous colour bar of ``norm`` beside ``ax``, exactly as tall as the axes box
    (``make_axes_locatable``: the bar follows the drawn box of an equal-aspect axes) and with
    evenly spaced ticks (the default locator on a linear bar, not the contour levels)."""
    from matplotlib.cm import ScalarMappable
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    cax = make_axes_locatable(ax).append_axes("right", size="4%", pad=0.08)
    cb = ax.figure.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    cb.set_label(label, fontsize=8)
    cb.ax.tick_params(labelsize=7)
    cax._srhc_colorbar_of = ax
    return cb


def add_legend_proxies(ax: Any, *handles: Artist) -> None:
    """Keep ``handles`` on ``ax`` as legend entries that matplotlib cannot list itself (3-D
    surfaces, the cells of a map image); :func:`srhc_drake.viz.scene_figures.finish_legend` adds
    them to the legend."""
    ax._srhc_handles = [*getattr(ax, "_srhc_handles", []), *handles]
