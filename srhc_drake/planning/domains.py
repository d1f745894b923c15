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

Receding horizon (paper Section IV)
-----------------------------------
:class:`RecedingHorizon` keeps ``horizon`` waypoints planned ahead of the robot. ``start(x0)``
plans the first window; ``replan(x, index)`` is called when the robot reaches ``N_index`` (0-based
into the current domain list) and returns the next window ``domains[index+1 : index+1+horizon]``,
after extending the reference path with the randomized planner just far enough to place the
waypoints of the new window (plus two of lookahead, so that the backtracking above never changes a
domain already handed out). Already planned waypoints stay: conditions (5)–(19) only couple
consecutive domains, so the tail of a valid window remains valid, and the nominal flow therefore
reproduces :func:`srhc_drake.planning.plan_selection.plan_scenario` exactly (same seed, same computations in
the same order).
If ``x`` is not on (or within ``inclusion_margin`` of) ``N_index`` — e.g. after an exit through an
outer sphere with the bounded controller — ``replan`` calls ``recover(x)``, which plans a fresh path
and all domains from ``x`` to the goal (new random stream ``(seed, generation)``) and restarts the
domain indices at 0 (``first_index`` and ``generation`` tell the caller). ``replan`` at the goal
domain returns an empty window.

The choice of k for a plan (:func:`srhc_drake.planning.plan_selection.select_navigation`) and the full plan
of a scenario (:func:`srhc_drake.planning.plan_selection.plan_scenario`) are in
:mod:`srhc_drake.planning.plan_selection`.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import Domain
from srhc_drake.core.jit import kernel, kernel_array
from srhc_drake.planning.certificate import ball_conditions, goal_radius_needed
from srhc_drake.planning.navigation import (
    NavigationFunction,
    _sphere_directions,
    beta_scale_for,
    nav_point,
)
from srhc_drake.planning.planner import PathPlanner

if TYPE_CHECKING:
    from srhc_drake.planning.certificate import PlanReport
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "Plan",
    "RecedingHorizon",
    "sphere_bounds",
    "CONDITIONS",
]

CONDITIONS = ("(5)", "(14)", "(15)", "(16)", "(19)")


# ---------------------------------------------------------------------------------------------
# Extrema of V on spheres
# ---------------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=16)
def _directions(n: int, m: int) -> tuple[np.ndarray, float]:
    """Sample directions on the unit sphere and their measured covering radius."""
    D = np.ascontiguousarray(_sphere_directions(m, n))
    if n == 1:
        return D, 0.0
    if n == 2:
        return D, float(2 * np.sin(np.pi / (2 * D.shape[0])))
    test = np.random.default_rng(7).standard_normal((20000, n))
    test /= np.linalg.norm(test, axis=1, keepdims=True)
    dist = np.sqrt(np.maximum(0, 2 - 2 * np.max(test @ D.T, axis=1)))
    return D, float(1.1 * dist.max())


def default_sphere_samples(n: int) -> int:
    return {1: 2, 2: 48, 3: 160}.get(n, 400)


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
    D, h = _directions(n, default_sphere_samples(n) if m is None else int(m))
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
        C,
        R,
        E,
        P,
        Eprev,
        world.obstacle_centers,
        world.obstacle_radii,
        world.workspace_center,
        world.workspace_radius,
    )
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
# Plan
# ---------------------------------------------------------------------------------------------
@dataclass
class Plan:
    """A complete plan: waypoints (``waypoints[0]`` = start), one domain per later waypoint.

    ``navigation`` is the evidence of the choice of k
    (:func:`srhc_drake.planning.plan_selection.select_navigation`); ``V = φ`` uses ``k`` and the
    normalization ``beta_scale`` of β (:mod:`srhc_drake.planning.navigation`). ``plan_seconds`` is the wall
    time of :func:`srhc_drake.planning.plan_selection.plan_scenario` (with the choice of k, which is cached
    per geometry, when ``k_cached`` is False); ``replan_seconds_median`` the median time of one
    receding-horizon step (placing one waypoint, extending the path as needed).

    ``method`` is ``"navigation"`` (V = φ, the navigation function with ``k``) or ``"geodesic"``
    (:mod:`srhc_drake.planning.geodesic`: ``k = 0``, ``navigation`` holds the grid's evidence
    and ``value`` the :class:`~srhc_drake.planning.geodesic.GeodesicValue` V that the
    certificate proves (19) for; a plan read from a file rebuilds it from the scenario with
    the stored resolution and path clearance, :meth:`value_function`).
    """

    scenario_name: str
    start: np.ndarray
    goal: np.ndarray
    goal_tolerance: float
    waypoints: np.ndarray
    domains: list[Domain]
    reference_path: np.ndarray
    k: float
    navigation: dict
    gamma_slope: float
    workspace: dict
    obstacles: list[dict]
    seed: int
    beta_scale: float = 1.0
    plan_seconds: float = float("nan")
    replan_seconds_median: float = float("nan")
    k_cached: bool = False
    stats: dict = field(default_factory=dict)
    nav: NavigationFunction | None = field(default=None, repr=False, compare=False)
    method: str = "navigation"
    value: object = field(default=None, repr=False, compare=False)

    @property
    def n(self) -> int:
        return int(self.start.size)

    def value_function(self, scenario: Scenario | None = None) -> Any:
        """The V of this plan: φ (:meth:`navigation_function`) or, for a geodesic plan, its
        :class:`~srhc_drake.planning.geodesic.GeodesicValue` (rebuilt from ``scenario`` with the
        plan's resolution and path clearance when the plan was read from a file)."""
        if self.method != "geodesic":
            return self.navigation_function()
        if self.value is None:
            if scenario is None:
                raise InputError("scenario", "a geodesic plan's V is rebuilt from its scenario")
            from srhc_drake.planning.geodesic import field_for_scenario

            fld, _ = field_for_scenario(
                scenario,
                h=self.navigation.get("resolution"),
                rho=self.navigation.get("path_clearance"),
            )
            self.value = fld.value
        return self.value

    def navigation_function(self) -> NavigationFunction:
        """The ``V = φ`` of this plan."""
        if self.nav is None:
            from srhc_drake.planning.navigation import SphereWorld

            world = SphereWorld(
                self.goal,
                np.asarray(self.workspace["center"]),
                self.workspace["radius"],
                np.array([o["center"] for o in self.obstacles]).reshape(-1, self.n),
                np.array([o["radius"] for o in self.obstacles]),
            )
            self.nav = NavigationFunction(world, self.k, beta_scale=self.beta_scale)
        return self.nav

    def certificate(self, scenario: Scenario) -> PlanReport:
        """The certificate of this plan for ``scenario``
        (:func:`srhc_drake.planning.certificate.certify_plan`, a ``PlanReport``)."""
        from srhc_drake.planning.certificate import certify_plan

        return certify_plan(scenario, self)

    def conditions(self, scenario: Scenario) -> dict:
        """``{cond: {"holds", "margin", "worst_waypoint", ...}}`` for (5), (14), (15), (16), (19),
        the spacing and the segments: :meth:`certificate` as a dict."""
        return self.certificate(scenario).to_dict()

    @classmethod
    def from_json_dict(cls, doc: dict) -> Plan:
        """Rebuild a plan from :meth:`to_json_dict` output (e.g. ``srhc plan --json``)."""
        nan = float("nan")
        return cls(
            scenario_name=doc.get("scenario", ""),
            start=np.asarray(doc["start"], float),
            goal=np.asarray(doc["goal"], float),
            goal_tolerance=float(doc["goal_tolerance"]),
            waypoints=np.asarray(doc["waypoints"], float),
            domains=[Domain.from_dict(d) for d in doc["domains"]],
            reference_path=np.asarray(doc.get("reference_path", []), float),
            k=float(doc["k"]),
            navigation=doc.get("navigation", {}),
            gamma_slope=float(doc["gamma_slope"]),
            workspace=doc["workspace"],
            obstacles=doc["obstacles"],
            seed=int(doc.get("seed", 0)),
            beta_scale=float(doc.get("beta_scale", 1.0)),
            plan_seconds=doc.get("plan_seconds") or nan,
            replan_seconds_median=doc.get("replan_seconds_median") or nan,
            k_cached=bool(doc.get("k_cached", False)),
            stats=doc.get("stats", {}),
            method=str(doc.get("method", "navigation")),
        )

    def to_json_dict(
        self, scenario: Scenario | None = None, *, conditions: dict | None = None
    ) -> dict:
        """The ``srhc plan --json`` document, with the ``conditions`` given or certified for
        ``scenario`` (:meth:`conditions`)."""
        if conditions is None:
            if scenario is None:
                raise InputError("conditions", "give the conditions or the scenario to certify")
            conditions = self.conditions(scenario)

        def num(x):
            x = float(x)
            return x if np.isfinite(x) else None

        return {
            "scenario": self.scenario_name,
            "n": self.n,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "goal_tolerance": self.goal_tolerance,
            "workspace": self.workspace,
            "obstacles": self.obstacles,
            "waypoints": self.waypoints.tolist(),
            "domains": [d.to_dict() for d in self.domains],
            "k": self.k,
            "beta_scale": self.beta_scale,
            "gamma_slope": self.gamma_slope,
            "conditions": conditions,
            "plan_seconds": num(self.plan_seconds),
            "replan_seconds_median": num(self.replan_seconds_median),
            "k_cached": self.k_cached,
            "navigation": self.navigation,
            "reference_path": self.reference_path.tolist(),
            "seed": self.seed,
            "stats": self.stats,
        } | ({"method": self.method} if self.method != "navigation" else {})


# ---------------------------------------------------------------------------------------------
# Waypoint construction and receding horizon
# ---------------------------------------------------------------------------------------------
class _Builder:
    """Lazily extends the reference path and places waypoints/domains one at a time."""

    def __init__(
        self, rh: RecedingHorizon, x0: np.ndarray, rng: np.random.Generator, eps0: float = 0.0
    ):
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


class RecedingHorizon:
    """Receding-horizon waypoint/domain planner (paper Section IV; see module docstring).

    Parameters
    ----------
    scenario: a :class:`srhc_drake.scenario.model.Scenario`.
    seed: seed of the randomized planner (default ``scenario.seed``).
    nav: a navigation function to use (default: from the scenario, k chosen automatically).
    eps_fraction: ``f`` in ``ε_i = min(eps_max, f d_i, f R_i)``.
    v_margin: extra margin required in (19) (in units of V).
    sphere_samples: directions used to bound V on the ε-spheres.
    k_rule: rule of :func:`srhc_drake.planning.plan_selection.select_navigation` when ``nav`` is not
        given.
    path_options: keyword arguments of :class:`srhc_drake.planning.planner.PathPlanner`.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        seed: int | None = None,
        nav: NavigationFunction | None = None,
        nav_evidence: dict | None = None,
        eps_fraction: float = 0.25,
        v_margin: float = 1e-5,
        sphere_samples: int | None = None,
        k_rule: str | None = None,
        **path_options: Any,
    ):
        self.scenario = scenario
        self.settings = scenario.planner
        self.seed = int(scenario.seed if seed is None else seed)
        if nav is None:
            from srhc_drake.planning.plan_selection import select_navigation

            nav, nav_evidence = select_navigation(
                scenario,
                seed=self.seed,
                eps_fraction=eps_fraction,
                v_margin=v_margin,
                sphere_samples=sphere_samples,
                k_rule=k_rule,
                **path_options,
            )
        self.nav = nav
        self.nav_evidence = nav_evidence or {}
        # what start() restores: a recovery may move self.nav up the k ladder during a run
        self._nav_at_start = (self.nav, self.nav_evidence)
        self.horizon = int(self.settings.horizon)
        self.goal_tolerance = float(scenario.goal_tolerance)
        self.drift_matrix = np.asarray(scenario.drift_matrix(), float)
        self.drift_offset = np.asarray(scenario.drift_offset(), float)
        if not 0 < eps_fraction < 0.5:
            raise InputError("eps_fraction", f"must be in (0, 0.5), got {eps_fraction}")
        self.eps_fraction = float(eps_fraction)
        #: m of (15)/(16) (``planner.inclusion_margin``) and the tolerance of the test of ``replan``
        self.inclusion_margin = float(self.settings.inclusion_margin)
        self.v_margin = float(v_margin)
        self.sphere_samples = sphere_samples
        self.path_options = path_options
        self.generation = 0
        self.first_index = 0
        self._b: _Builder | None = None
        #: a window may end before ``horizon`` domains when no further domain can be placed yet
        #: (sensing: the known region ends); the error that stopped it is kept here
        self.partial_windows = False
        self.window_stop: str = ""

    # -- state --------------------------------------------------------------------------------
    @property
    def _builder(self) -> _Builder:
        """The current generation's builder; PlanningError before :meth:`start`."""
        if self._b is None:
            raise PlanningError("no plan yet: start (or recover) first", condition="path")
        return self._b

    @property
    def domains(self) -> list[Domain]:
        """All domains planned so far in the current generation."""
        return list(self._b.domains) if self._b else []

    @property
    def waypoints(self) -> np.ndarray:
        return np.array(self._b.waypoints) if self._b else np.zeros((0, self.nav.world.n))

    @property
    def complete(self) -> bool:
        """True once the goal domain is planned."""
        return bool(self._b and self._b.reached_goal)

    def _ensure(self, count: int) -> None:
        b = self._builder
        while len(b.domains) < count and b.place_next():
            pass

    @property
    def knowledge_version(self) -> int:
        """Changes whenever :meth:`domain_clearance` may change (sensing); 0 for a known world."""
        return 0

    #: domains placed beyond each window (so that backtracking never changes a handed-out one)
    lookahead = 2

    def domain_clearance(self, X: npt.ArrayLike) -> np.ndarray:
        """Largest radius of a ball around ``X`` free of every obstacle: the clearance ``c(x)`` of
        condition (14) in the known world (a sensing planner also bounds it by the sensed region,
        :mod:`srhc_drake.planning.sensing`)."""
        return self.nav.world.clearance(X)

    def _window(self, first: int, count: int | None = None) -> list[Domain]:
        """``domains[first : first + horizon]``, placing up to ``count`` (default ``horizon``)
        plus :attr:`lookahead` domains from ``first`` on first."""
        self.window_stop = ""
        count = self.horizon if count is None else int(count)
        try:
            self._ensure(first + count + self.lookahead)
        except PlanningError as exc:
            if not self.partial_windows or len(self._builder.domains) <= first:
                raise
            self.window_stop = str(exc)
        b = self._builder
        b.frozen = max(b.frozen, min(first + self.horizon, len(b.domains)))
        self.first_index = first
        return list(b.domains[first : first + self.horizon])

    def _new(self, x0: npt.ArrayLike, eps0: float = 0.0) -> None:
        x0 = np.asarray(x0, float).reshape(self.nav.world.n)
        if self.nav.world.clearance(x0) <= 0:
            raise PlanningError(
                f"cannot plan from {np.round(x0, 4).tolist()}: not in the free space",
                waypoint=0,
                condition="(14)",
            )
        self._check_goal_domain(x0)
        rng = np.random.default_rng([self.seed, self.generation])
        self._b = _Builder(self, x0, rng, eps0)

    def _check_goal_domain(self, x0: np.ndarray) -> None:
        """The goal domain needs ``R_N ≥ d_N + ε_{N−1} > goal_tolerance`` ((15)); fail early."""
        world = self.nav.world
        if np.linalg.norm(x0 - world.goal) <= self.goal_tolerance:
            return
        s = self.settings
        R_goal = min(s.R_max, float(world.clearance(world.goal)) - s.clearance_margin)
        if R_goal < goal_radius_needed(self.goal_tolerance, self.inclusion_margin):
            raise PlanningError(
                f"the goal domain cannot contain the previous ε-ball: the goal's clearance allows "
                f"R ≤ {R_goal:.4g}, but (15) needs R > goal_tolerance = {self.goal_tolerance:g} "
                f"(+ 2 × inclusion margin {self.inclusion_margin:g})",
                waypoint=None,
                condition="(15)",
            )

    # -- API ----------------------------------------------------------------------------------
    def start(self, x0: npt.ArrayLike | None = None) -> list[Domain]:
        """Plan the first window from ``x0`` (default: the scenario's start); returns it.

        A new run: the navigation function and its evidence are those given at construction again
        (a :meth:`recover` of the previous run may have changed them), so a reused planner plans
        as a fresh one."""
        self.nav, self.nav_evidence = self._nav_at_start
        self.generation = 0
        self._new(self.scenario.start_array if x0 is None else x0)
        return self._window(0)

    def replan(self, x: npt.ArrayLike, index: int | None) -> list[Domain]:
        """The robot reached ``N_index`` at ``x``: return ``domains[index+1 : index+1+horizon]``.

        With ``index=None``, or when ``x`` is not within ``inclusion_margin`` of ``N_index``, a
        fresh plan is made from ``x`` (:meth:`recover`).
        """
        if self._b is None:
            raise PlanningError("replan before start", condition="path")
        x = np.asarray(x, float).reshape(self.nav.world.n)
        if index is None or not (0 <= index < len(self._b.domains)):
            return self.recover(x)
        dom = self._b.domains[index]
        if np.linalg.norm(x - dom.center) > dom.eps + self.inclusion_margin:
            return self.recover(x)
        return self._window(index + 1)

    def recover(self, x: npt.ArrayLike) -> list[Domain]:
        """Plan a fresh path and domains from an arbitrary free state ``x``; indices restart at 0.

        The new plan is completed to the goal at once (a recovery is rare, and a complete plan
        means later replans cannot fail). It first uses the current ``V``; if that admits no plan
        from ``x``, the next exponents of :func:`k_ladder` with β normalized at ``x`` are tried
        (``self.nav`` then changes; the evidence records it under ``"recoveries"``).
        """
        self.generation += 1
        x = np.asarray(x, float).reshape(self.nav.world.n)
        world = self.nav.world
        candidates = [self.nav] + [
            NavigationFunction(world, k, beta_scale=beta_scale_for(world, k, x))
            for k in k_ladder(int(np.ceil(self.nav.k)))[1:]
        ]
        error = None
        for nav in candidates:
            old = self.nav
            self.nav = nav
            try:
                self._new(x)
                self.finish()
            except PlanningError as exc:
                error = exc
                self.nav = old
                continue
            if nav is not old:
                rec = {"generation": self.generation, "k": nav.k, "beta_scale": nav.beta_scale}
                self.nav_evidence = {
                    **self.nav_evidence,
                    "recoveries": [*self.nav_evidence.get("recoveries", []), rec],
                }
            return self._window(0)
        assert error is not None  # candidates is never empty
        raise error

    def finish(self) -> None:
        """Plan the remaining waypoints up to the goal."""
        while self._builder.place_next():
            pass

    def plan(self, *, plan_seconds: float = float("nan"), k_cached: bool = False) -> Plan:
        """The current plan as a :class:`Plan` (the reference path computed so far)."""
        b = self._builder
        sc = self.scenario
        times = b.place_seconds
        return Plan(
            scenario_name=str(getattr(sc, "name", "")),
            start=np.asarray(b.x0, float),
            goal=self.nav.world.goal.copy(),
            goal_tolerance=self.goal_tolerance,
            waypoints=np.array(b.waypoints),
            domains=list(b.domains),
            reference_path=b.path.points.copy(),
            k=self.nav.k,
            navigation=self.nav_evidence,
            gamma_slope=float(self.settings.gamma_slope),
            workspace={
                "center": self.nav.world.workspace_center.tolist(),
                "radius": self.nav.world.workspace_radius,
            },
            obstacles=[
                {"center": c.tolist(), "radius": float(r)}
                for c, r in zip(self.nav.world.obstacle_centers, self.nav.world.obstacle_radii)
            ],
            seed=self.seed,
            beta_scale=self.nav.beta_scale,
            plan_seconds=plan_seconds,
            replan_seconds_median=float(np.median(times)) if times else float("nan"),
            k_cached=k_cached,
            stats={
                "path_iterations": b.path.iterations,
                "gradient_fallbacks": b.path.fallbacks,
                "path_length": b.path.arc_length,
                "generation": self.generation,
            },
            nav=self.nav,
        )


def k_ladder(k0: int, k_max: int = 100) -> list[int]:
    """``k0, ⌈1.5 k0⌉, …`` up to ``k_max``: the exponents tried by :meth:`RecedingHorizon.recover`."""
    out = [int(k0)]
    while out[-1] < k_max:
        out.append(min(k_max, int(np.ceil(1.5 * out[-1]))))
    return out
