"""Scene and plan figures in the look of the paper's Fig. 1 and Fig. 2.

:func:`draw_scene` draws, on a matplotlib ``Axes``: contours of ``V = φ`` (the navigation
function), the workspace boundary, the obstacles (grey discs), the reference path (dotted), the
waypoints (red crosses) with their target spheres ``N_i = ∂B(x_i, ε_i)`` (red circles) and outer
spheres ``∂B(x_i, R_i)`` (black dashed circles), the goal ball (blue circle) and the start (blue
dot). Callers (the Drake run, the analysis figures) add their trajectories on top with
``ax.plot``. In 3-D the scene is projected on the first two coordinates (obstacles and domain
spheres drawn as their equatorial circles, contours on the plane through the goal).
"""

from __future__ import annotations

import numpy as np

__all__ = ["draw_scene", "plot_plan"]


def _circle(ax, c, r, **kw):
    t = np.linspace(0, 2 * np.pi, 181)
    ax.plot(c[0] + r * np.cos(t), c[1] + r * np.sin(t), **kw)


def draw_scene(ax, scenario, plan=None, *, contours: bool = True, levels: int = 18):
    """Draw the scene of ``scenario`` and, if given, the ``plan`` (:class:`~srhc_drake.domains.Plan`).

    Returns ``ax``. ``contours`` draws level sets of ``V = φ`` (the plan's k and normalization,
    or the scenario's navigation function without a plan) at quantile-spaced levels.
    """
    from matplotlib.patches import Circle

    n = int(scenario.n)
    wc = np.asarray(scenario.workspace.center, float)
    wr = float(scenario.workspace.radius)
    goal = np.asarray(scenario.goal, float)
    if contours:
        if plan is not None:
            nav = plan.navigation_function()
        else:
            from srhc_drake.navigation import navigation_for_scenario

            nav = navigation_for_scenario(scenario)[0]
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
        if finite.size:
            lv = np.unique(np.quantile(finite, np.linspace(0.02, 0.98, levels)))
            if lv.size >= 2:
                ax.contour(X, Y, V, levels=lv, cmap="viridis", linewidths=0.6, alpha=0.8)
    _circle(ax, wc, wr, color="k", lw=1.2)
    for o in scenario.obstacles:
        c = np.asarray(o.center, float)
        ax.add_patch(Circle((c[0], c[1]), float(o.radius), color="0.45", zorder=3))
    if plan is not None:
        path = np.asarray(plan.reference_path)
        if path.size:
            ax.plot(path[:, 0], path[:, 1], ":", color="k", lw=1.2, label="reference path")
        for i, d in enumerate(plan.domains):
            last = i == len(plan.domains) - 1
            _circle(ax, d.center, d.R, color="k", ls="--", lw=0.7, alpha=0.7)
            _circle(ax, d.center, d.eps, color="b" if last else "r", lw=1.0)
        W = np.asarray(plan.waypoints)
        if len(W) > 1:
            ax.plot(W[1:, 0], W[1:, 1], "x", color="r", ms=6, mew=1.5, label="waypoints", zorder=4)
    else:
        _circle(ax, goal, float(scenario.goal_tolerance), color="b", lw=1.0)
    start = np.asarray(scenario.start if plan is None else plan.start, float)
    ax.plot(start[0], start[1], "o", color="b", ms=6, zorder=5, label="start")
    ax.set_aspect("equal")
    ax.set_xlim(wc[0] - wr * 1.02, wc[0] + wr * 1.02)
    ax.set_ylim(wc[1] - wr * 1.02, wc[1] + wr * 1.02)
    ax.set_xlabel("x" if n == 2 else "x (projection)")
    ax.set_ylabel("y" if n == 2 else "y (projection)")
    return ax


def plot_plan(scenario, plan, path=None, *, zoom: bool = True, title: str | None = None):
    """A figure of the plan (:func:`draw_scene`); saved to ``path`` when given. Returns the figure.

    ``zoom`` limits the view to the plan's domains and obstacles near them.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    draw_scene(ax, scenario, plan)
    if zoom and plan is not None and plan.domains:
        C = np.array([d.center for d in plan.domains] + [np.asarray(plan.start)])
        R = np.array([d.R for d in plan.domains] + [0.0])
        lo = np.min(C[:, :2] - R[:, None], axis=0)
        hi = np.max(C[:, :2] + R[:, None], axis=0)
        pad = 0.05 * float(np.max(hi - lo))
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    k = getattr(plan, "k", None)
    ax.set_title(
        title or f"{getattr(scenario, 'name', '')}: {len(plan.domains)} domains, k = {k:g}"
    )
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    if path is not None:
        from srhc_drake.outputs import save_figure

        save_figure(fig, path, "--png", dpi=130)
    return fig
