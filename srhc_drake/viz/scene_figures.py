"""Scene and plan figures (matplotlib) in the look of the paper's Fig. 1 and Fig. 2.

:func:`draw_scene` draws, on a matplotlib ``Axes``, every element with a legend entry:

* the contours of the navigation function ``V = φ`` with a colour bar (0 at the goal, 1 on the
  obstacles and the workspace boundary);
* the workspace boundary (black), the obstacles (grey discs);
* the drift ``b(x)`` as arrows, when the scenario has one (e.g. the wind of ``wind_2d``);
* the reference path (dotted), the waypoints (red crosses), their target spheres
  ``N_i = ∂B(x_i, ε_i)`` (red circles) and outer spheres ``∂B(x_i, R_i)`` (black dashed);
* the goal ball (blue circle) and the start (blue dot).

A 3-D scene is drawn in 3-D: on an ``Axes3D`` (:func:`scene_axes` makes the right kind) the
obstacles are grey spheres, the target spheres small red spheres, the outer spheres light
wireframes, the goal ball a blue sphere, with equal scales on the three axes. Callers (the Drake
run, the analysis figures) add their trajectories with :func:`plot_path`, which draws in 2-D or
3-D alike. :func:`finish_legend` puts the legend outside the axes so that it hides nothing.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.viz.scene_parts import (
    EPS_COLOR,
    GOAL_COLOR,
    OBSTACLE_COLOR,
    DrawnPlan,
    draw_ball_scene,
    plot_circle,
)

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from srhc_drake.planning.plan import Plan
    from srhc_drake.sampled.design import SampledDesign
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "draw_design",
    "draw_scene",
    "finish_legend",
    "plot_path",
    "plot_plan",
    "scene_axes",
    "set_view",
]


def _is3d(ax: object) -> bool:
    return getattr(ax, "name", "") == "3d"


def scene_axes(
    scenario: Scenario,
    *,
    figsize: tuple[float, float] = (7.6, 6.0),
    dpi: float | None = None,
    fig: Figure | None = None,
    position: int | tuple[int, int, int] = 111,
) -> tuple[Figure, Axes]:
    """A figure and an axes fit for the scene: plain 2-D axes, or ``Axes3D`` when n = 3.

    ``fig`` adds the axes to an existing figure at ``position`` (``111`` or ``(rows, cols, k)``).
    """
    import matplotlib.pyplot as plt

    fig = fig or plt.figure(figsize=figsize, dpi=dpi)
    where = tuple(position) if isinstance(position, tuple | list) else (position,)
    if int(scenario.n) == 3:
        return fig, fig.add_subplot(*where, projection="3d")
    return fig, fig.add_subplot(*where)


def _sphere(ax, c, r, *, wire=False, **kw):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
    x = c[0] + r * np.cos(u) * np.sin(v)
    y = c[1] + r * np.sin(u) * np.sin(v)
    z = c[2] + r * np.cos(v)
    if wire:
        return ax.plot_wireframe(x, y, z, rstride=2, cstride=3, **kw)
    return ax.plot_surface(x, y, z, shade=True, linewidth=0, **kw)


def draw_scene(
    ax: Axes,
    scenario: Scenario,
    plan: DrawnPlan | None = None,
    *,
    contours: bool = True,
    levels: int = 18,
    colorbar: bool = True,
    drift: bool = True,
    known: Sequence[bool] | np.ndarray | None = None,
    shapes: bool = True,
) -> Axes:
    """Draw the scene of ``scenario`` and, if given, the ``plan`` (:class:`~srhc_drake.planning.plan.Plan`).

    Parameters
    ----------
    ax
        A matplotlib ``Axes`` (2-D scenes) or ``Axes3D`` (3-D scenes; see :func:`scene_axes`).
    contours
        Draw level sets of ``V = φ`` (the plan's k and normalisation, or the scenario's
        navigation function without a plan) at quantile-spaced levels, with a colour bar
        (``colorbar``). 2-D only.
    drift
        Draw the drift ``b(x)`` as arrows when the scenario has one. 2-D only.
    known
        With sensing: a boolean mask over ``scenario.obstacles``, True for an obstacle the robot
        sensed (drawn solid), False for one it never sensed (drawn pale and hatched, "unknown").
        None: every obstacle solid.
    shapes
        A 2-D scenario with a shape or map ``world:`` is drawn with its true shapes and its
        plan's own V (:func:`srhc_drake.viz.world_scene.draw_world_scene`); False draws only the
        ball scene without its workspace circle
        (:func:`srhc_drake.viz.scene_parts.draw_ball_scene`, what that function adds the plan
        with).

    The start drawn is always the scenario's (the run's true start), not a replan's.

    Returns
    -------
    ax
    """
    if _is3d(ax):
        return _draw_scene_3d(ax, scenario, plan)
    from srhc_drake.scenario.world_settings import has_world

    if shapes and has_world(scenario):
        from srhc_drake.viz.world_scene import draw_world_scene

        return draw_world_scene(ax, scenario, plan, contours=contours, levels=levels,
                                colorbar=colorbar, known=known)  # fmt: skip

    return draw_ball_scene(ax, scenario, plan, contours=contours, levels=levels,
                           colorbar=colorbar, drift=drift, known=known,
                           workspace=shapes)  # fmt: skip


def draw_design(ax: Axes, scenario: Scenario, design: SampledDesign) -> None:
    """The sampled-data design (:class:`~srhc_drake.sampled.design.SampledDesign`) over
    :func:`draw_scene` of its plan: the buffer δ around every obstacle (ring of radius r_j + δ),
    the workspace boundary pulled in by δ_W, and each domain's recovery ball B(x_i, R_i + w)
    (the outer sphere plus the recovery shell w, inside which a sample is commanded back at
    ‖u‖ = u_max; docs/sampled_data.md). 2-D only (3-D: nothing added)."""
    if _is3d(ax):
        return
    from matplotlib.patches import Circle

    d = design
    for j, o in enumerate(scenario.obstacles):
        c = np.asarray(o.center, float)
        ax.add_patch(
            Circle(
                (c[0], c[1]),
                float(o.radius) + d.buffer,
                facecolor=OBSTACLE_COLOR,
                alpha=0.22,
                edgecolor="none",
                zorder=2,
                label=f"obstacle buffer δ = {d.buffer:.3g}" if j == 0 else None,
            )
        )
        # the obstacle the design plans around (design.world: inflated by δ + w), where the
        # contours of its V stop (before, they stopped at an undrawn circle beyond the buffer)
        plot_circle(
            ax, c, float(o.radius) + d.buffer + d.shell, color="0.25", ls=":", lw=1.0,
            label=f"obstacle as planned: r_j + δ + w (+{d.buffer + d.shell:.3g})" if j == 0
            else None,
        )  # fmt: skip
    wc = np.asarray(scenario.workspace.center, float)
    wr = float(scenario.workspace.radius)
    plot_circle(
        ax,
        wc,
        wr - d.buffer_workspace,
        color="k",
        ls=(0, (2, 2)),
        lw=0.8,
        label=f"workspace buffer δ_W = {d.buffer_workspace:.3g}",
    )
    for i, dom in enumerate(d.plan.domains):
        plot_circle(
            ax,
            np.asarray(dom.center, float),
            float(dom.R) + d.shell,
            color="tab:orange",
            ls="-.",
            lw=0.8,
            label=f"recovery ball R_i + w (shell w = {d.shell:.3g})" if i == 0 else None,
        )


def _draw_scene_3d(ax, scenario, plan):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from srhc_drake.scenario.world_settings import has_world

    handles: list[Artist] = []
    if has_world(scenario):  # a shape world: its obstacles as voxels, its box
        from srhc_drake.viz.world_scene import draw_world_3d

        handles += draw_world_3d(ax, scenario)
    for o in scenario.obstacles:
        _sphere(ax, np.asarray(o.center, float), float(o.radius), color=OBSTACLE_COLOR, alpha=0.55)
    if scenario.obstacles:
        handles.append(Patch(color=OBSTACLE_COLOR, alpha=0.55, label="obstacle"))
    goal = np.asarray(scenario.goal, float)
    if plan is not None:
        path = np.asarray(plan.reference_path)
        if path.size:
            ax.plot(path[:, 0], path[:, 1], path[:, 2], ":", color="k", lw=1.2)
            handles.append(Line2D([], [], ls=":", color="k", label="reference path"))
        for i, d in enumerate(plan.domains):
            c = np.asarray(d.center, float)
            last = i == len(plan.domains) - 1
            _sphere(ax, c, d.R, wire=True, color="0.3", lw=0.3, alpha=0.25)
            if not last:
                _sphere(ax, c, d.eps, color=EPS_COLOR, alpha=0.6)
        handles.append(
            Line2D([], [], color="0.3", lw=0.6, label="outer sphere R_i (not to be reached)")
        )
        handles.append(
            Patch(color=EPS_COLOR, alpha=0.6, label="target sphere ε_i (switch to the next domain)")
        )
        W = np.asarray(plan.waypoints)
        if len(W) > 1:
            ax.plot(W[1:, 0], W[1:, 1], W[1:, 2], "x", color="r", ms=5, mew=1.2)
            handles.append(Line2D([], [], ls="", marker="x", color="r", label="waypoints"))
    _sphere(ax, goal, float(scenario.goal_tolerance), color=GOAL_COLOR, alpha=0.7)
    handles.append(Patch(color=GOAL_COLOR, alpha=0.7, label="goal ball"))
    start = np.asarray(scenario.start, float)
    ax.plot([start[0]], [start[1]], [start[2]], "o", color="b", ms=5)
    handles.append(Line2D([], [], ls="", marker="o", color="b", label="start"))
    ax._srhc_handles = handles  # legend proxies: 3-D surfaces have no legend entries
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=24, azim=-60)
    return ax


def plot_path(ax: Any, X: npt.ArrayLike, **kw: Any) -> Any:
    """Draw a path ``X`` (N, n) on a scene axes, in 3-D on an ``Axes3D``; returns the line."""
    X = np.asarray(X, float)
    if _is3d(ax):
        (line,) = ax.plot(X[:, 0], X[:, 1], X[:, 2], **kw)
        if kw.get("label"):
            ax._srhc_handles = [*getattr(ax, "_srhc_handles", []), line]
        return line
    (line,) = ax.plot(X[:, 0], X[:, 1], **kw)
    return line


def set_view(
    ax: Any, points: npt.ArrayLike, radii: npt.ArrayLike | None = None, pad: float = 0.05
) -> None:
    """Limit the view to the balls B(points[k], radii[k]) (radius 0 where ``radii`` is None),
    with equal scales on every axis."""
    P = np.asarray(points, float)
    r = np.zeros(len(P)) if radii is None else np.asarray(radii, float)
    lo = np.min(P - r[:, None], axis=0)
    hi = np.max(P + r[:, None], axis=0)
    if _is3d(ax):
        mid, half = (lo + hi) / 2, (1 + pad) * float(np.max(hi - lo)) / 2
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.set_box_aspect((1, 1, 1))
        return
    p = pad * float(np.max(hi[:2] - lo[:2]))
    ax.set_xlim(lo[0] - p, hi[0] + p)
    ax.set_ylim(lo[1] - p, hi[1] + p)


def _on_screen(artist: Artist, ax: Axes) -> bool:
    """True when some of ``artist``'s drawn points lie inside the view of the 2-D ``ax``."""

    group = getattr(artist, "_srhc_group", None)
    if group is not None:  # one legend entry for many artists (the obstacles): any one visible
        members = [a for a in (*ax.patches, *ax.lines) if getattr(a, "_srhc_group", None) == group]
        return any(_on_screen_one(a, ax) for a in members)
    return _on_screen_one(artist, ax)


def _on_screen_one(artist: Artist, ax: Axes) -> bool:
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if isinstance(artist, Line2D):
        P = np.column_stack([np.asarray(a, float).ravel() for a in artist.get_data()])
    elif isinstance(artist, Patch):
        P = artist.get_patch_transform().transform(artist.get_path().vertices)
        lo, hi = P.min(axis=0), P.max(axis=0)  # a filled patch counts when its box meets the view
        (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
        return bool(lo[0] <= x1 and hi[0] >= x0 and lo[1] <= y1 and hi[1] >= y0)
    elif isinstance(artist, Collection):
        P = np.asarray(artist.get_offsets(), float).reshape(-1, 2)
    else:
        return True
    if P.size == 0:
        return False
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    inside = (P[:, 0] >= x0) & (P[:, 0] <= x1) & (P[:, 1] >= y0) & (P[:, 1] <= y1)
    return bool(np.any(inside))


def finish_legend(ax: Any, fontsize: float = 7) -> None:
    """The legend of every labelled element, outside the axes (below it) so that it hides nothing.
    On 2-D axes an element with nothing inside the view (e.g. the workspace boundary of a
    zoomed plan) gets no entry: call it after the limits are set."""
    handles, labels = ax.get_legend_handles_labels()
    if not _is3d(ax):
        keep = [(h, lab) for h, lab in zip(handles, labels) if _on_screen(h, ax)]
        handles, labels = [h for h, _ in keep], [lab for _, lab in keep]
    for h in getattr(ax, "_srhc_handles", []):
        if h.get_label() not in labels:
            handles.append(h)
            labels.append(h.get_label())
    from matplotlib.transforms import offset_copy

    # below the tick labels and the x label: a fixed distance in points (a fraction of the axes
    # height put the legend over the x label of a flat world such as two_rooms_map)
    below = offset_copy(ax.transAxes, fig=ax.figure, y=-38 if not _is3d(ax) else -4, units="points")
    ax.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        bbox_transform=below,
        ncol=3 if max((len(t) for t in labels), default=0) <= 34 else 2,
        fontsize=fontsize,
        frameon=False,
    )


def plot_plan(
    scenario: Scenario,
    plan: Plan,
    path: str | os.PathLike | None = None,
    *,
    zoom: bool = True,
    title: str | None = None,
    design: SampledDesign | None = None,
) -> Figure:
    """A figure of the plan (:func:`draw_scene`); saved to ``path`` when given. Returns the figure.

    ``zoom`` limits the view to the plan's domains and obstacles near them. With ``design`` (a
    :class:`~srhc_drake.sampled.design.SampledDesign`) the figure is the design's: its plan (drawn
    instead of ``plan``), the buffers and the recovery balls (:func:`draw_design`), zoomed to the
    recovery balls.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)

    drawn: DrawnPlan
    if design is None:
        drawn = plan
    else:
        from srhc_drake.core.errors import InputError
        from srhc_drake.planning.sensing import SensingPlan

        if isinstance(design.plan, SensingPlan):  # no reference path, one V per generation
            raise InputError(
                "design",
                "a design with sensing: draw it with "
                "srhc_drake.viz.sensing_figures.plot_sensing_plan",
            )
        drawn = design.plan
    fig, ax = scene_axes(scenario, figsize=(7.2, 7.0))
    draw_scene(ax, scenario, drawn)
    extra = 0.0
    if design is not None:
        draw_design(ax, scenario, design)
        extra = float(design.shell)
    from srhc_drake.scenario.world_settings import has_world

    if zoom and drawn is not None and drawn.domains and not has_world(scenario):
        C = np.array([d.center for d in drawn.domains] + [np.asarray(scenario.start, float)])
        R = np.array([d.R + extra for d in drawn.domains] + [0.0])
        set_view(ax, C, R)
    k = getattr(drawn, "k", None)
    kk = "geodesic V" if getattr(drawn, "method", "") == "geodesic" else f"k = {k:g}"
    head = f"{getattr(scenario, 'name', '')}: {len(drawn.domains)} domains, {kk}"
    if design is not None:
        head = (
            f"{getattr(scenario, 'name', '')} at {design.rate_hz:g} Hz, ‖u‖ ≤ {design.u_max:g}: "
            f"{len(drawn.domains)} domains, k = {k:g}\nbuffer δ = {design.buffer:.3g}, "
            f"shell w = {design.shell:.3g}, proven P(collision, covered) ≤ {design.risk_bound:.2g}"
        )
    ax.set_title(title or head, fontsize=10)
    finish_legend(ax)
    fig.tight_layout()
    if path is not None:
        from srhc_drake.core.outputs import save_figure

        save_figure(fig, path, "--png", dpi=130, bbox_inches="tight")
    return fig
