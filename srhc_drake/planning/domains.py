"""Waypoints, annulus domains, the paper's conditions (5), (14)–(16), (19), and the receding horizon.

Domains (paper Section V)
-------------------------
Around each waypoint ``x_i`` the annulus ``D_i = {ε_i < ‖x − x_i‖ < R_i}`` with inner sphere
``N_i = ∂B(x_i, ε_i)`` (the target) and outer sphere ``N_i^c = ∂B(x_i, R_i)`` (forbidden). The plan
is ``x_0 = start, x_1, …, x_N = goal``; the start carries no domain (``ε_0 = 0``, ``N_0 = {start}``)
and ``D_N`` is the goal domain with ``ε_N = goal_tolerance``. ``Plan.waypoints[0]`` is the start and
``Plan.domains[i − 1]`` is ``D_i``. The plan must satisfy the paper's conditions (5), (14)–(16),
(19) and have straight segments clear of the obstacles; their definitions and the one function that
certifies a plan are in :mod:`srhc_drake.planning.certificate` (:meth:`Plan.conditions` calls it).

While placing waypoints the planner checks the ball conditions (14), (15) in closed form and
estimates the extrema of ``V`` on a sphere by sampling ``m`` directions and adding ``1.5 · G · h``
(``G`` the largest sampled ``‖∇V‖``, ``h`` the measured covering radius of the directions times
``ε``; :func:`sphere_bounds`): what it needs to build a plan that the certificate then proves.

Waypoint placement
------------------
Greedy along the reference path of :mod:`srhc_drake.planning.planner`: from ``x_{i−1}`` the next waypoint
is the farthest path point ``x`` (within arc length ``2 d`` ahead, ``d = planner.spacing``) with

* ``‖x − x_{i−1}‖ ≤ d`` and ``[x_{i−1}, x]`` clear of obstacles by ``m = planner.clearance_margin``;
* ``R = min(R_max, c(x) − m)`` and ``ε = min(eps_max, f d_i, f R)`` (``f = eps_fraction``), or
  ``ε = goal_tolerance`` for the goal, satisfying (15)/(16) with the inclusion margin
  ``μ = planner.inclusion_margin`` (the *entry rule*, below);
* (19) with the sampled bounds.

The entry rule. With ``d_i = ‖x_i − x_{i−1}‖`` every placed domain satisfies

    ε_{i−1} + d_i ≤ R_i − μ        and        d_i − ε_{i−1} − ε_i ≥ μ,

i.e. every entry point into ``D_i`` (a point of ``N_{i−1}``, or the start) lies at least ``μ``
inside the outer sphere ``N_i^c`` and at least ``μ`` outside the inner sphere ``N_i``. The one
exception is the first domain around a point start ``x_0`` whose clearance is small: there
``μ_1 = min(μ, c_0/2)`` with ``c_0 = c(x_0) − clearance_margin``, so that a start near an obstacle
still gets a domain. The certificate checks (15)/(16) with margin 0; ``μ`` is the planner's
choice: a simulation that holds the noise over a step ``h`` resolves the law near an outer sphere
only beyond a few ``σ√h`` (docs/sensing.md, "Drake and the batch engine").

``ε`` is first reduced to the first-order bound of (19),
``0.9 (min_{N_{i−1}} V − γ − V(x)) / ((1 + 1.5 h) ‖∇V(x)‖)``, when that is not below ``ε/16``.
If no point qualifies, ``ε`` is halved (twice); if still none, ``ε_{i−1}`` of the previous (not yet
handed out) waypoint is halved and the step retried (twice). Because the farthest admissible
point is taken, waypoints are automatically denser where the corridor is narrow (that is where
waypoints get inserted). When nothing works a ``PlanningError`` names the waypoint and the
condition that failed for every candidate.

The receding horizon that hands these domains out a window at a time is
:mod:`srhc_drake.planning.receding_horizon`; the :class:`~srhc_drake.planning.plan.Plan` is in
:mod:`srhc_drake.planning.plan`.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import PlanningError
from srhc_drake.core.geometry import Domain
from srhc_drake.core.jit import kernel, kernel_array
from srhc_drake.planning.certificate import ball_conditions
from srhc_drake.planning.navigation import (
    NavigationFunction,
    default_sphere_samples,
    nav_point,
    sampled_directions,
)
from srhc_drake.planning.planner import PathPlanner

if TYPE_CHECKING:
    from srhc_drake.planning.receding_horizon import RecedingHorizon

__all__ = [
    "CONDITIONS",
    "WaypointBuilder",
    "condition_margins",
    "conditions_summary",
    "sphere_bounds",
]

CONDITIONS = ("(5)", "(14)", "(15)", "(16)", "(19)")


# ---------------------------------------------------------------------------------------------
# ---------------------------------------------------------------------------------------------
# Extrema of V on spheres
# ---------------------------------------------------------------------------------------------
@kernel(propagate=True)
def _sphere_bounds_kernel(C, eps, D, h, goal, Q, r2, sign, k, logc, lo, hi):
    n = C.shape[1]
    x = np.empty(n)
    g = np.empty(n)
    for p in range(C.shape[0]):
        if eps[p] <= 0.0:
            _, ph = nav_point(C[p], goal, Q, r2, sign, k, logc, g, False)
            lo[p] = ph
            hi[p] = ph
            continue
        vmin = np.inf
        vmax = -np.inf
        gmax = 0.0
        for j in range(D.shape[0]):
            for i in range(n):
                x[i] = C[p, i] + eps[p] * D[j, i]
            _, ph = nav_point(x, goal, Q, r2, sign, k, logc, g, False)
            gn = 0.0
            for i in range(n):
                gn += g[i] * g[i]
            gn = np.sqrt(gn)
            vmin = min(vmin, ph)
            vmax = max(vmax, ph)
            gmax = max(gmax, gn)
        delta = 1.5 * gmax * h * eps[p]
        lo[p] = vmin - delta
        hi[p] = vmax + delta


def sphere_bounds(
    nav: NavigationFunction, centers: npt.ArrayLike, eps: npt.ArrayLike, m: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of ``V = φ`` on the spheres ``∂B(centers[p], eps[p])``.

    Sampled extrema over ``m`` directions, widened by ``1.5 G h ε`` (``G`` the largest sampled
    ``‖∇φ‖``, ``h`` the covering radius of the directions). ``eps = 0`` gives ``φ(center)``.
    """
    C = kernel_array(np.atleast_2d(np.asarray(centers, float)))
    e = kernel_array(np.broadcast_to(np.asarray(eps, float), (C.shape[0],)))
    n = C.shape[1]
    D, h = sampled_directions(n, default_sphere_samples(n) if m is None else int(m))
    lo = np.empty(C.shape[0])
    hi = np.empty(C.shape[0])
    _sphere_bounds_kernel(C, e, D, h, *nav.params, lo, hi)
    return lo, hi


# ---------------------------------------------------------------------------------------------
def condition_margins(
    nav: NavigationFunction,
    waypoints: np.ndarray,
    domains: list[Domain],
    gamma_slope: float,
    *,
    m: int | None = None,
    eps0: float = 0.0,
) -> dict:
    """Per-domain margins of (5), (14), (15), (16), (19) and of the segment clearance: the
    planner's own check of a plan on the world of ``nav`` — the ball conditions of the certificate
    (:func:`srhc_drake.planning.certificate.ball_conditions`) and the sampled estimate of (19).

    ``waypoints[0]`` is the start (``ε_0 = eps0``: 0 for a point start, the reached ε-ball's
    radius for a plan made at a switch); ``domains[i−1]`` belongs to ``waypoints[i]``.
    Returns ``{"(14)": array, ..., "segments": array}``, each of length ``len(domains)``; a
    condition holds when its margins are ≥ 0 ((14), (15), (19), segments) or > 0 ((5), (16)).
    """
    world = nav.world
    W = np.asarray(waypoints, float)
    N = len(domains)
    if N == 0:
        z = np.zeros(0)
        return {c: z for c in (*CONDITIONS, "segments")}
    C = np.array([d.center for d in domains])
    R = np.array([d.R for d in domains])
    E = np.array([d.eps for d in domains])
    Eprev = np.concatenate([[float(eps0)], E[:-1]])
    P = W[:N]
    b = ball_conditions(
        C, R, E, P, Eprev, world.obstacle_centers, world.obstacle_radii,
        world.workspace_center, world.workspace_radius,
    )  # fmt: skip
    lo_prev, _ = sphere_bounds(nav, P, Eprev, m)
    _, hi = sphere_bounds(nav, C, E, m)
    gam = gamma_slope * np.linalg.norm(P - world.goal, axis=1)
    m19 = -(hi - lo_prev + gam)
    return {c: b[c] for c in ("(5)", "(14)", "(15)", "(16)")} | {
        "(19)": m19,
        "segments": b["segments"],
    }


def conditions_summary(margins: dict) -> dict:
    """``{cond: {"holds": bool, "margin": smallest margin}}`` from :func:`condition_margins`."""
    out = {}
    for c, v in margins.items():
        v = np.asarray(v)
        mn = float(v.min()) if v.size else float("inf")
        strict = c in ("(5)", "(16)")
        holds = bool(mn > 0) if strict else bool(mn >= 0)
        out[c] = {"holds": holds, "margin": mn if np.isfinite(mn) else None}
    return out


# ---------------------------------------------------------------------------------------------
# Waypoint construction
# ---------------------------------------------------------------------------------------------
class WaypointBuilder:
    """Lazily extends the reference path and places waypoints/domains one at a time (module
    docstring: the placement rules).

    ``rh`` is the :class:`~srhc_drake.planning.receding_horizon.RecedingHorizon` that owns it: its
    settings, navigation function ``nav``, ``domain_clearance`` and ``knowledge_version`` are read
    at every placement (a sensing planner changes the last two)."""

    def __init__(
        self, rh: RecedingHorizon, x0: np.ndarray, rng: np.random.Generator, eps0: float = 0.0
    ) -> None:
        self.rh = rh
        self.eps0 = float(eps0)  # ε of the start's ball N_0 (0: a point start)
        nav = rh.nav
        s = rh.settings
        self.path = PathPlanner(
            nav,
            x0,
            rng,
            drift_matrix=rh.drift_matrix,
            drift_offset=rh.drift_offset,
            samples=s.samples,
            horizon_time=s.horizon_time,
            dt=s.dt,
            spacing=s.spacing,
            clearance_margin=s.clearance_margin,
            **rh.path_options,
        )
        self.x0 = np.asarray(x0, float)
        self.waypoints = [self.x0]
        self.path_index = [0]
        self.domains: list[Domain] = []
        self.frozen = 0  # domains[:frozen] were handed out and never change
        self.reached_goal = bool(np.linalg.norm(self.x0 - nav.world.goal) <= rh.goal_tolerance)
        # min of V on N_{i-1} (for i = 1 the start point, or the ball N_0 of a replan)
        if self.eps0 > 0:
            self.lo_prev = float(sphere_bounds(nav, self.x0, self.eps0, rh.sphere_samples)[0][0])
        else:
            self.lo_prev = float(nav.value(self.x0[None])[0])
        self.place_seconds: list[float] = []
        self._goal_cache: tuple[int, float, float] | None = None

    @property
    def eps_prev(self) -> float:
        return self.domains[-1].eps if self.domains else self.eps0

    def _candidates(self, i0: int) -> tuple[np.ndarray, np.ndarray]:
        rh = self.rh
        d = rh.settings.spacing
        path = self.path
        path.extend_to(path.arc[i0] + 2 * d)
        pts, arc = path.points, path.arc
        j1 = int(np.searchsorted(arc, arc[i0] + 2 * d, side="right"))
        idx = np.arange(i0 + 1, min(j1, pts.shape[0]))
        return idx, pts[idx]

    def _evaluate(self, xprev, eps_prev, lo_prev, X, is_goal, eps_scale):
        """Margins of the placement tests for candidates X; returns (ok, eps, R, fail codes)."""
        rh = self.rh
        s = rh.settings
        world = rh.nav.world
        dist = np.linalg.norm(X - xprev, axis=1)
        R = np.minimum(s.R_max, rh.domain_clearance(X) - s.clearance_margin)
        eps = np.minimum.reduce(
            [np.full(len(X), s.eps_max), rh.eps_fraction * dist, rh.eps_fraction * R]
        )
        eps = eps * eps_scale
        # shrink ε so that (19) can hold to first order: max_N V ≈ V(x) + ‖∇V(x)‖ ε
        gam = s.gamma_slope * np.linalg.norm(xprev - world.goal)
        V, G = rh.nav.value_and_gradient(X)
        e19 = (
            0.8 * (lo_prev - gam - rh.v_margin - V) / np.maximum(np.linalg.norm(G, axis=1), 1e-300)
        )
        eps = np.where(e19 >= 0.0625 * eps, np.minimum(eps, e19), eps)
        eps = np.where(is_goal, rh.goal_tolerance, eps)
        im = rh.inclusion_margin
        if eps_prev == 0.0:  # the first domain around a point start (possibly near an obstacle)
            c0 = float(world.clearance(xprev)) - s.clearance_margin
            im = min(im, 0.5 * max(c0, 0.0))
        ok_d = dist <= s.spacing * (1 + 1e-12)
        ok_15 = (R - dist - eps_prev >= im) & (dist - eps_prev - eps >= im) & (eps > 0)
        ok_seg = world.segment_clearance(np.broadcast_to(xprev, X.shape), X) >= s.clearance_margin
        # keep the goal domain reachable: a waypoint's ε-ball must stay clear of the goal ball
        far_goal = np.linalg.norm(X - world.goal, axis=1) - eps - rh.goal_tolerance >= im
        ok_goalsep = is_goal | far_goal
        pre = ok_d & ok_15 & ok_seg & ok_goalsep
        ok19 = np.zeros(len(X), bool)
        cand = np.nonzero(pre)[0][::-1]  # farthest first
        goal = world.goal
        for b0 in range(0, cand.size, 8):
            sel = cand[b0 : b0 + 8]
            lo_x, hi = sphere_bounds(rh.nav, X[sel], eps[sel], rh.sphere_samples)
            good = hi - lo_prev + gam <= -rh.v_margin
            # lookahead near the goal: a waypoint within spacing of the goal must be able to
            # reach the goal domain directly ((15), (19) and the segment for the last step)
            dg = np.linalg.norm(X[sel] - goal, axis=1)
            near = ~is_goal[sel] & (dg <= s.spacing)
            if np.any(near):
                Rg, hig = self._goal_domain()
                e = eps[sel]
                step = (
                    (Rg - dg - e >= im)
                    & (dg - e - rh.goal_tolerance >= im)
                    & (hig - lo_x + s.gamma_slope * dg <= -rh.v_margin)
                    & (
                        world.segment_clearance(X[sel], np.broadcast_to(goal, X[sel].shape))
                        >= s.clearance_margin
                    )
                )
                good &= ~near | step
            ok19[sel] = good
            if np.any(good):
                break
        codes = {
            "spacing": ~(ok_d & ok_goalsep),
            "(15)": ~ok_15,
            "segment": ~ok_seg,
            "(19)": ~ok19,
        }
        return pre & ok19, eps, R, codes

    def _goal_domain(self):
        """``(R_N, upper bound of V on N_N)`` of the goal domain."""
        rh = self.rh
        version = rh.knowledge_version
        if self._goal_cache is None or self._goal_cache[0] != version:
            s = rh.settings
            world = rh.nav.world
            Rg = min(s.R_max, float(rh.domain_clearance(world.goal)) - s.clearance_margin)
            _, hig = sphere_bounds(rh.nav, world.goal, rh.goal_tolerance, rh.sphere_samples)
            self._goal_cache = (version, Rg, float(hig[0]))
        return self._goal_cache[1:]

    def place_next(self) -> bool:
        """Place the next waypoint; returns False when the goal domain has already been placed."""
        if self.reached_goal:
            return False
        t0 = time.perf_counter()
        rh = self.rh
        i = len(self.waypoints)  # index of the waypoint to place
        for back in range(3):
            xprev = self.waypoints[-1]
            i0 = self.path_index[-1]
            idx, X = self._candidates(i0)
            if idx.size:
                is_goal = self.path.done & (idx == self.path.points.shape[0] - 1)
                for eps_scale in (1.0, 0.5, 0.25):
                    ok, eps, R, codes = self._evaluate(
                        xprev, self.eps_prev, self.lo_prev, X, is_goal, eps_scale
                    )
                    if np.any(ok):
                        j = int(np.nonzero(ok)[0][-1])
                        dom = Domain(X[j].copy(), float(R[j]), float(eps[j]))
                        self.waypoints.append(dom.center)
                        self.path_index.append(int(idx[j]))
                        self.domains.append(dom)
                        lo, _ = sphere_bounds(rh.nav, dom.center, dom.eps, rh.sphere_samples)
                        self.lo_prev = float(lo[0])
                        self.reached_goal = bool(is_goal[j])
                        self.place_seconds.append(time.perf_counter() - t0)
                        return True
            # backtrack: shrink the previous ε (only if that domain was not handed out yet)
            if back == 2 or len(self.domains) <= self.frozen or not self._shrink_previous():
                break
        # report the first test that no candidate passes, in the order (15), segment, (19)
        if idx.size == 0:
            cond, msg = "path", "the reference path has no point ahead"
        else:
            alive = np.ones(idx.size, bool)
            cond = "(19)"
            for c in ("spacing", "(15)", "segment", "(19)"):
                alive &= ~codes[c]
                if not np.any(alive):
                    cond = c
                    break
            msg = f"no admissible point on the reference path within spacing {rh.settings.spacing}"
        raise PlanningError(
            f"waypoint {i} near {np.round(self.waypoints[-1], 3).tolist()}: {msg} "
            f"(condition {cond} fails)",
            waypoint=i,
            condition={"segment": "(14)", "spacing": "(15)"}.get(cond, cond),
        )

    def _shrink_previous(self) -> bool:
        """Halve ε of the last domain if (15) and (19) still hold for it; True on success."""
        rh = self.rh
        last = self.domains[-1]
        new_eps = 0.5 * last.eps
        if len(self.domains) >= 1 and self.reached_goal:
            return False
        xprev2 = self.waypoints[-2]
        eps_prev2 = self.domains[-2].eps if len(self.domains) >= 2 else self.eps0
        lo_prev2, _ = sphere_bounds(rh.nav, xprev2, eps_prev2, rh.sphere_samples)
        _, hi = sphere_bounds(rh.nav, last.center, new_eps, rh.sphere_samples)
        gam = rh.settings.gamma_slope * np.linalg.norm(xprev2 - rh.nav.world.goal)
        if not hi[0] - lo_prev2[0] + gam <= -rh.v_margin:
            return False
        dom = Domain(last.center, last.R, new_eps)
        self.domains[-1] = dom
        lo, _ = sphere_bounds(rh.nav, dom.center, dom.eps, rh.sphere_samples)
        self.lo_prev = float(lo[0])
        return True
