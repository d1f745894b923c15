"""The plan of the geodesic planner: :func:`plan_geodesic` places waypoints and domains along the
reference path of the geodesic field of :mod:`srhc_drake.planning.geodesic` and returns a
:class:`~srhc_drake.planning.plan.Plan` with ``method = "geodesic"`` (docs/geodesic_planner.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.core.errors import PlanningError
from srhc_drake.core.geometry import Domain
from srhc_drake.planning.clearance_conditions import certified_clearance
from srhc_drake.planning.geodesic import (
    field_for_scenario,
    resample_path,
    shortcut_path,
)
from srhc_drake.planning.plan import Plan

if TYPE_CHECKING:
    from srhc_drake.planning.geodesic import GeodesicField
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld

__all__ = ["plan_geodesic"]


def plan_geodesic(
    scenario: Scenario,
    *,
    eps_fraction: float = 0.25,
    v_margin: float = 1e-5,
    field_: tuple[GeodesicField, World | MapWorld] | None = None,
    first_inclusion_margin: float | None = None,
) -> Plan:
    """The full geodesic plan of ``scenario``: field, reference path, waypoints and domains
    (module docstring); a :class:`srhc_drake.planning.plan.Plan` with ``method =
    "geodesic"`` and ``value`` its V. ``first_inclusion_margin``: the inclusion margin of the
    first domain around the (point) start instead of ``planner.inclusion_margin`` (still at most
    half the start's clearance beyond the clearance margin): a vehicle's recovery keeps its exit
    state that far inside (srhc_drake.robots.lagging)."""
    t0 = time.perf_counter()
    if field_ is None:
        fld, world = field_for_scenario(scenario)
    else:
        fld, world = field_
    V = fld.value
    goal = scenario.goal_array
    start = scenario.start_array
    tol = float(scenario.goal_tolerance)
    t1 = time.perf_counter()
    poly = np.vstack([start[None], fld.path_nodes])
    seg_step = 0.25 * fld.h
    poly = shortcut_path(world, poly, fld.rho, seg_step)
    path, arc = resample_path(poly, 0.5 * fld.h)
    t_path = time.perf_counter() - t1
    walk = _Walk(
        world=world,
        fld=fld,
        planner=scenario.planner,
        goal=goal,
        tol=tol,
        path=path,
        arc=arc,
        c_all=certified_clearance(world, path),
        eps_fraction=eps_fraction,
        v_margin=v_margin,
        first_im=first_inclusion_margin,
    )
    waypoints, domains = _place_domains(walk, start)
    seconds = time.perf_counter() - t0
    evidence = {
        "method": "geodesic cost-to-go on a grid (srhc_drake.planning.geodesic)",
        "resolution": fld.h,
        "path_clearance": fld.rho,
        "widest_path_clearance": fld.rho_star,
        "reach": V.reach,
        **fld.stats,
        "seconds_path": t_path,
    }
    return Plan(
        scenario_name=str(getattr(scenario, "name", "")),
        start=start.copy(),
        goal=goal.copy(),
        goal_tolerance=tol,
        waypoints=np.array(waypoints),
        domains=domains,
        reference_path=poly,
        k=0.0,
        navigation=evidence,
        gamma_slope=float(scenario.planner.gamma_slope),
        workspace=_workspace_doc(scenario)[0],
        obstacles=_workspace_doc(scenario)[1],
        seed=int(scenario.seed),
        plan_seconds=seconds,
        stats={
            "path_length": float(np.sum(np.linalg.norm(np.diff(poly, axis=0), axis=1))),
            "generation": 0,
        },
        method="geodesic",
        value=V,
    )


@dataclass(frozen=True)
class _Walk:
    """What the walk along the reference path needs: the world, the field (its V, resolution and
    path clearance), the scenario's planner settings, the goal and its tolerance, the resampled
    reference path with its arc length and certified clearance, the ε fraction and V's margin."""

    world: World | MapWorld
    fld: GeodesicField
    planner: Any
    goal: np.ndarray
    tol: float
    path: np.ndarray
    arc: np.ndarray
    c_all: np.ndarray
    eps_fraction: float
    v_margin: float
    first_im: float | None = None


def _place_domains(w: _Walk, start: np.ndarray) -> tuple[list[np.ndarray], list[Domain]]:
    """The waypoints (the start first) and domains placed along the reference path, one after
    the other (:func:`_next_domain`), until the goal's point is placed; PlanningError past 10⁵
    domains."""
    waypoints = [start.copy()]
    domains: list[Domain] = []
    eps_prev = 0.0
    lo_prev = float(w.fld.value.lower(start[None], 0.0)[0])
    i0 = 0
    last = len(w.path) - 1
    while True:
        i = len(waypoints)
        if len(domains) > 100_000:
            raise PlanningError("more than 1e5 domains", waypoint=i, condition="spacing")
        dom, i0 = _next_domain(w, waypoints[-1], i0, eps_prev, lo_prev, i)
        domains.append(dom)
        waypoints.append(dom.center)
        eps_prev = dom.eps
        lo_prev = float(w.fld.value.lower(dom.center[None], dom.eps)[0])
        if i0 == last:
            break
    return waypoints, domains


def _next_domain(
    w: _Walk, xprev: np.ndarray, i0: int, eps_prev: float, lo_prev: float, i: int
) -> tuple[Domain, int]:
    """Waypoint ``i`` and its domain, after the waypoint ``xprev`` at path point ``i0`` (its ε
    ``eps_prev``, V's lower bound ``lo_prev`` there): the farthest path point within twice the
    spacing that keeps the spacing, (15) with the inclusion margin (smaller near the start) and
    (19) (V's upper bound below ``lo_prev`` − γ by ``v_margin``), with ε at 1, 1/2 and 1/4 of its
    largest value; ``(domain, its path index)``. PlanningError naming the failing condition when
    no point is admissible."""
    s, fld, V, X_goal = w.planner, w.fld, w.fld.value, w.goal
    d = float(s.spacing)
    last = len(w.path) - 1
    j1 = int(np.searchsorted(w.arc, w.arc[i0] + 2 * d, side="right"))
    idx = np.arange(i0 + 1, min(j1, len(w.path)))
    X = w.path[idx]
    is_goal = idx == last
    dist = np.linalg.norm(X - xprev, axis=1)
    R = np.minimum(s.R_max, w.c_all[idx] - s.clearance_margin)
    im = float(s.inclusion_margin)
    if eps_prev == 0.0:
        c0 = float(certified_clearance(w.world, xprev[None])[0]) - s.clearance_margin
        im0 = im if w.first_im is None else float(w.first_im)
        im = min(im0, 0.5 * max(c0, 0.0))
    gam = float(s.gamma_slope) * float(np.linalg.norm(xprev - X_goal))
    fails = {"spacing": 0, "(15)": 0, "(19)": 0}
    for scale in (1.0, 0.5, 0.25):
        eps = scale * np.minimum.reduce(
            [np.full(len(X), s.eps_max), w.eps_fraction * dist, w.eps_fraction * R]
        )
        eps = np.where(is_goal, w.tol, eps)
        ok_d = dist <= d * (1 + 1e-12)
        far_goal = np.linalg.norm(X - X_goal, axis=1) - eps - w.tol >= im
        ok_15 = (R - dist - eps_prev >= im) & (dist - eps_prev - eps >= im) & (eps > 0)
        pre = ok_d & ok_15 & (is_goal | far_goal)
        fails["spacing"] += int(not np.any(ok_d))
        fails["(15)"] += int(np.any(ok_d) and not np.any(pre))
        cand = np.nonzero(pre)[0][::-1]
        for b0 in range(0, cand.size, 16):
            sel = cand[b0 : b0 + 16]
            ub = V.upper(X[sel], eps[sel])
            good = lo_prev - ub - gam >= w.v_margin
            if np.any(good):
                j = int(sel[np.nonzero(good)[0][0]])
                return Domain(X[j].copy(), float(R[j]), float(eps[j])), int(idx[j])
        fails["(19)"] += int(cand.size > 0)
    cond = "(19)" if fails["(19)"] else ("(15)" if fails["(15)"] else "spacing")
    raise PlanningError(
        f"waypoint {i} near {np.round(xprev, 3).tolist()}: no admissible point on the "
        f"geodesic reference path within spacing {d:g} (condition {cond} fails; "
        f"resolution {fld.h:.3g}, path clearance {fld.rho:.3g})",
        waypoint=i,
        condition=cond,
    )


def _workspace_doc(scenario) -> tuple[dict, list[dict]]:
    """``Plan.workspace`` and ``Plan.obstacles``: the balls of a ball scenario as the navigation
    plans write them; for a world scenario ``{"world": <its world entry>}`` and no balls (the
    world is the scenario's, :func:`srhc_drake.scenario.world_settings.scenario_world`)."""
    from srhc_drake.scenario.world_settings import has_world, world_document

    if has_world(scenario):
        return {"world": world_document(scenario)}, []
    ws = {
        "center": [float(c) for c in scenario.workspace.center],
        "radius": scenario.workspace.radius,
    }
    obs = [
        {"center": [float(c) for c in o.center], "radius": float(o.radius)}
        for o in scenario.obstacles
    ]
    return ws, obs
