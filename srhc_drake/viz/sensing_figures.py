"""The figure of a scene with sensing (docs/sensing.md): the domains of the sensing receding
horizon, known against never-sensed obstacles, the sensed region, the whole workspace.

:func:`known_mask` recomputes which obstacles the robot knows once every ball of
:class:`~srhc_drake.planning.sensing.SensingPlan` was sensed, by the planner's own rule
(:meth:`~srhc_drake.planning.sensing.Sensing.sense`): obstacle j is known when
``‖c_j − p_b‖ − r_j ≤ ρ_b`` for some sensed ball ``B(p_b, ρ_b)`` (``ρ_b = ρ − ε_b``).
:func:`plot_sensing_plan` draws :func:`~srhc_drake.viz.scene_figures.draw_scene` with the last
plan's domains (V contours of that plan), the domains of earlier plans (replaced when new
obstacles were sensed) in magenta, the sensed balls as a faint green region, the scenario's
start, and the view of the whole workspace. Used by ``srhc sensing --png`` and
``srhc plan --png`` of a scene with sensing.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from srhc_drake.planning.sensing import SensingPlan
    from srhc_drake.scenario.model import Scenario

__all__ = ["known_mask", "plot_sensing_plan"]


def known_mask(scenario: Scenario, centers: npt.ArrayLike, radii: npt.ArrayLike) -> np.ndarray:
    """Obstacles known after sensing the balls ``B(centers[b], radii[b])`` (module docstring)."""
    C = np.asarray([o.center for o in scenario.obstacles], float).reshape(-1, int(scenario.n))
    r = np.asarray([o.radius for o in scenario.obstacles], float)
    P = np.asarray(centers, float).reshape(-1, int(scenario.n))
    rho = np.asarray(radii, float).reshape(-1)
    if not len(C) or not len(P):
        return np.zeros(len(C), bool)
    d = np.linalg.norm(C[:, None, :] - P[None, :, :], axis=2) - r[:, None]
    return np.any(d <= rho[None, :], axis=1)


@dataclass
class _LastPlan:
    """What :func:`draw_scene` reads of a plan: the last generation's domains and V."""

    domains: list
    waypoints: np.ndarray
    nav: object
    start: np.ndarray
    reference_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def navigation_function(self):
        return self.nav


def plot_sensing_plan(
    scenario: Scenario,
    sp: SensingPlan,
    path: str | os.PathLike | None = None,
    *,
    title: str | None = None,
) -> Figure:
    """The figure of the sensing plan ``sp`` (module docstring); saved to ``path`` when given.
    Returns the figure."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.patches import Circle

    from srhc_drake.viz import scene_figures

    known = known_mask(scenario, sp.sensed_centers, sp.sensed_radii)
    last = int(np.max(sp.generation)) if len(sp.generation) else 0
    mine = [d for d, g in zip(sp.domains, sp.generation) if int(g) == last]
    earlier = [d for d, g in zip(sp.domains, sp.generation) if int(g) != last]
    W = np.array([sp.start] + [d.center for d in mine]) if mine else np.array([sp.start])
    plan = _LastPlan(mine, W, sp.generations[last].nav, np.asarray(sp.start))
    fig, ax = scene_figures.scene_axes(scenario, figsize=(7.4, 7.6))
    if int(scenario.n) != 2:
        scene_figures.draw_scene(ax, scenario, plan)
    else:
        scene_figures.draw_scene(ax, scenario, plan, known=known)
        th = np.linspace(0.0, 2.0 * np.pi, 181)
        for i, d in enumerate(earlier):
            c = np.asarray(d.center, float)
            ax.plot(c[0] + d.R * np.cos(th), c[1] + d.R * np.sin(th), "--", color="0.4", lw=0.6)
            ax.plot(
                c[0] + d.eps * np.cos(th),
                c[1] + d.eps * np.sin(th),
                color="m",
                lw=1.0,
                label="domain of an earlier plan (before new obstacles were sensed)"
                if i == 0
                else None,
            )
        for b, (p, rho) in enumerate(zip(sp.sensed_centers, sp.sensed_radii)):
            ax.add_patch(
                Circle(
                    (float(p[0]), float(p[1])),
                    float(rho),
                    facecolor="tab:green",
                    alpha=0.04,
                    edgecolor="none",
                    zorder=1,
                    label=f"sensed region (radius ρ = {sp.radius:g} around each reached ball)"
                    if b == 0
                    else None,
                )
            )
        wc = np.asarray(scenario.workspace.center, float)
        scene_figures.set_view(ax, wc[None, :2], [float(scenario.workspace.radius)], pad=0.02)
    ax.set_title(
        title
        or (
            f"{scenario.name}: sensing radius {sp.radius:g}, {len(sp.domains)} domains, "
            f"{sp.replans} replans ({sp.new_obstacle_replans} after a new obstacle)\n"
            f"{int(known.sum())} of {len(known)} obstacles sensed, {len(sp.generations)} plans"
        ),
        fontsize=9,
    )
    scene_figures.finish_legend(ax)
    fig.tight_layout()
    if path is not None:
        from srhc_drake.core.outputs import save_figure

        save_figure(fig, path, "--png", dpi=130, bbox_inches="tight")
    return fig
