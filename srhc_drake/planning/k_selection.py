"""The choice of the navigation exponent k of a scenario's plans.

:func:`select_navigation` chooses ``k`` for the plans of a scenario: from the goal-dominance
estimate :func:`srhc_drake.planning.navigation.k_start` along the exponents
:data:`srhc_drake.planning.navigation.K_LADDER`, each trial the whole receding-horizon plan of
:class:`srhc_drake.planning.receding_horizon.RecedingHorizon`, until one satisfies every condition (5), (14)–(16),
(19) (rule ``smallest``) or the fewest domains are found (rule ``fewest_domains``, branch and
bound). The choice is cached per scenario geometry, settings, rule and seed.
Each trial is a plan of the receding horizon, whose class the caller gives (``horizon``: the
receding horizon depends on this choice when it is given no ``k``, so this module does not import
it). The full plan of a scenario is :func:`srhc_drake.planning.plan_selection.plan_scenario`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.planning import navigation as _nv
from srhc_drake.planning.certificate import goal_radius_needed
from srhc_drake.planning.navigation import (
    NavigationFunction,
    SphereWorld,
    beta_scale_for,
    navigation_for_scenario,
)
from srhc_drake.scenario.validation import K_RULES

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario

__all__ = ["clear_cache", "scenario_key", "select_navigation", "select_with_trial"]

_SELECT_CACHE: dict = {}


def clear_cache() -> None:
    """Forget every cached choice of k (a benchmark times the choice itself)."""
    _SELECT_CACHE.clear()


def scenario_key(scenario: Scenario, seed: int, options: dict) -> tuple:
    """What a plan of ``scenario`` depends on: its world, start, goal tolerance, planner settings,
    drift, the seed and the planner options (the key of the cache of the choice of k)."""
    p = scenario.planner
    settings = tuple(getattr(p, f) for f in p.__dataclass_fields__)
    return (
        SphereWorld.from_scenario(scenario).key,
        tuple(np.asarray(scenario.start, float).tolist()),
        float(scenario.goal_tolerance),
        settings,
        tuple(np.asarray(scenario.drift_matrix(), float).ravel().tolist()),
        tuple(np.asarray(scenario.drift_offset(), float).tolist()),
        int(seed),
        tuple(sorted(options.items())),
    )


class _Bounded(PlanningError):
    """A trial plan of :func:`_select` grew past the best domain count so far (not an error)."""


def _trial(horizon, scenario, seed, world, k, options, bound):
    """One trial of :func:`_select`: the whole plan with exponent k, or ``_Bounded`` as soon as it
    must end with more than ``bound`` domains: consecutive waypoints are at most ``spacing`` apart,
    so a plan with ``j`` domains whose last waypoint is at distance ``r`` from the goal ends with
    at least ``j + ⌈r / spacing⌉`` domains."""
    c = beta_scale_for(world, k, scenario.start)
    nav = NavigationFunction(world, k, beta_scale=c)
    rh = horizon(scenario, seed=seed, nav=nav, nav_evidence={}, **options)
    spacing = float(scenario.planner.spacing)

    def check():
        b = rh.builder
        r = float(np.linalg.norm(b.waypoints[-1] - world.goal))
        if bound is not None and len(b.domains) + np.ceil(r / spacing - 1e-9) > bound:
            raise _Bounded(f"more than {bound} domains", condition="bound")

    rh.start()  # the first window (as in the receding horizon: freezes the domains handed out)
    check()
    while rh.builder.place_next():
        check()
    return rh, c


def _no_plan_error(
    scenario: Scenario, trials: list, last_error: PlanningError | None
) -> PlanningError:
    """The error when no exponent admits a plan: the trial that placed the most waypoints, and,
    when it failed next to the goal, the numbers of the goal domain that collide ((14)–(15))."""
    failed = [t for t in trials if t.get("waypoint") is not None]
    best = max(failed, key=lambda t: t["waypoint"]) if failed else None
    msg = f"no navigation-function exponent k in {list(_nv.K_LADDER)} admits a plan; "
    msg += (
        f"the furthest attempt (k = {best['k']}): {best['result']}"
        if best
        else f"last: {last_error}"
    )
    s = scenario.planner
    world = SphereWorld.from_scenario(scenario)
    cg = float(world.clearance(world.goal))
    tol = float(scenario.goal_tolerance)
    Rg = min(s.R_max, cg - s.clearance_margin)
    cp = s.clearance_margin + 0.25 * s.spacing
    im = float(s.inclusion_margin)
    # the last waypoint x_{N−1} is a reference-path point (clearance ≥ cp) within R_N − im of the
    # goal, and (15) needs ε_{N−1} ≤ (R_N − tol)/2 − im, here for ε_{N−1} = eps_max/4
    if cg < cp + s.spacing or Rg < goal_radius_needed(tol, im, eps=0.25 * s.eps_max):
        msg += (
            f". Near the goal: its clearance is {cg:.4g}, so R_N ≤ min(R_max {s.R_max:g}, "
            f"{cg:.4g} − clearance_margin {s.clearance_margin:g}) = {Rg:.4g}; (15) needs "
            f"goal_tolerance {tol:g} + ε_(N−1) + {im:g} ≤ d_N ≤ {Rg:.4g} − ε_(N−1) − {im:g}, "
            f"so ε_(N−1) ≤ {max((Rg - goal_radius_needed(tol, im)) / 2, 0):.3g} and d_N ≤ {Rg - im:.4g}, while the "
            f"reference path keeps {cp:.4g} (clearance_margin + spacing {s.spacing:g}/4) from "
            "the obstacles: a goal this close to an obstacle leaves little room; move it, or "
            "lower goal_tolerance, clearance_margin or spacing"
        )
    return PlanningError(
        msg,
        waypoint=(best or {}).get("waypoint", getattr(last_error, "waypoint", None)),
        condition=(best or {}).get("condition", getattr(last_error, "condition", None)),
    )


def _trial_order(k0: int) -> tuple[list[int], list[int], list[int]]:
    """Exponents of :data:`K_LADDER` in the order :func:`_select` tries them: ``k0``, then up,
    then down (each direction a generator, so that the caller can stop it)."""
    up = [k for k in _nv.K_LADDER if k > k0]
    down = [k for k in reversed(_nv.K_LADDER) if k < k0]
    return [k0], up, down


def select_with_trial(
    horizon: type, scenario: Scenario, seed: int | None, options: dict
) -> tuple[NavigationFunction, dict, Any]:
    """``(nav, evidence, rh)``: :func:`select_navigation` with the receding horizon ``rh`` (of
    class ``horizon``) of the chosen trial, already planned to the goal, or None when the choice
    came from the cache or from a fixed ``planner.k``."""
    seed = int(scenario.seed if seed is None else seed)
    options = dict(options)
    rule = options.pop("k_rule", None) or getattr(scenario.planner, "k_rule", None) or "smallest"
    if rule not in K_RULES:
        raise InputError("planner.k_rule", f"unknown rule {rule!r}; use one of {K_RULES}")
    if float(getattr(scenario.planner, "k", 0) or 0) > 0:
        nav, ev = navigation_for_scenario(scenario)
        return nav, ev, None
    key = scenario_key(scenario, seed, {**options, "k_rule": rule})
    if key in _SELECT_CACHE:
        k, c, ev = _SELECT_CACHE[key]
        return NavigationFunction(SphereWorld.from_scenario(scenario), k, beta_scale=c), ev, None
    world = SphereWorld.from_scenario(scenario)
    s = scenario.planner
    clearance = options.get("path_clearance")
    if clearance is None:
        clearance = s.clearance_margin + 0.25 * s.spacing
    k0, kappa_max = _nv.k_start(world, scenario.start, clearance)
    trials = []
    last_error = None
    best = None  # (domains, k, c, rh)
    for direction in _trial_order(k0):
        misses = 0
        for k in direction:
            bound: int | None = best[0] if (best is not None and rule == "fewest_domains") else None
            try:
                rh, c = _trial(horizon, scenario, seed, world, k, options, bound)
            except _Bounded:
                trials.append({"k": k, "result": f"stopped: more than {bound} domains"})
                misses += 1
            except PlanningError as exc:
                last_error = exc
                trials.append(
                    {
                        "k": k,
                        "result": str(exc),
                        "waypoint": exc.waypoint,
                        "condition": exc.condition,
                    }
                )
                misses += 1
            else:
                nd = len(rh.domains)
                trials.append(
                    {"k": k, "result": "plan satisfies (5), (14)-(16), (19)", "domains": nd}
                )
                if best is None or nd < best[0] or (nd == best[0] and k < best[1]):
                    misses = misses + 1 if best is not None and nd == best[0] else 0
                    best = (nd, k, c, rh)
                else:
                    misses += 1
                if rule == "smallest":
                    break
            if rule == "fewest_domains" and best is not None and misses >= 1:
                break
        if rule == "smallest" and best is not None:
            break
    if best is None:
        raise _no_plan_error(scenario, trials, last_error)
    _, k, c, rh = best
    nav = rh.nav
    ev = {
        "method": "goal dominance (srhc_drake.planning.navigation.k_start), then the ladder",
        "k_start": k0,
        "kappa_max": kappa_max,
        "k": k,
        "beta_scale": c,
        "selection": trials,
        "k_rule": rule,
        "rule": (
            "first k with a plan that satisfies every condition, trying k_start (largest ladder "
            "exponent not above the goal dominance max kappa on the start-goal segment), then "
            "the ladder upwards, then downwards"
            if rule == "smallest"
            else "k with the fewest domains among the ladder exponents tried from k_start "
            "upwards and downwards (each direction stops at the first trial without fewer domains; "
            "a trial stops once it has more domains than the best; ties: smaller k)"
        ),
    }
    rh.nav_evidence = ev
    _SELECT_CACHE[key] = (k, c, ev)
    return nav, ev, rh


def select_navigation(
    scenario: Scenario, *, horizon: type, seed: int | None = None, **options: Any
) -> tuple[NavigationFunction, dict]:
    """``(NavigationFunction, evidence)`` used by the plans of ``scenario`` (k = 0: automatic).

    Automatic k. ``k_start`` (:func:`srhc_drake.planning.navigation.k_start`) is the largest exponent of
    the ladder ``1, 2, 3, 5, 8, 12, …, 100`` not above the goal dominance ``max κ`` on the segment
    from the start to the goal: beyond it the direction to the goal is a descent direction of
    ``φ`` along that segment (away from the obstacles), so the reference path does not wander. A
    smaller k lets the obstacles' repulsion ``∇β/(kβ)`` dominate and the decrease of V that (19)
    needs is lost; a much larger k makes ``φ`` flat near the start, with the same effect. Rule
    ``smallest`` (the default name, kept for the scenario files): the first exponent, in the
    order ``k_start``, then up the ladder, then down, whose whole receding-horizon plan satisfies
    every condition. Rule ``fewest_domains`` (keyword, or ``planner.k_rule``): from ``k_start``
    up and then down, each direction stopping at the first trial that does not give fewer domains; a
    trial is abandoned as soon as it has more domains than the best so far (branch and bound);
    ties go to the smaller k. No spurious-minimum search is run: the plan's conditions are the
    certificate, whatever the critical points of ``φ`` (the search, :func:`choose_k`, remains
    available as evidence). The result is cached per scenario geometry, settings, rule and seed;
    the evidence lists every trial. ``horizon`` is the class of the trial plans, e.g.
    :class:`srhc_drake.planning.receding_horizon.RecedingHorizon`.
    """
    nav, ev, _ = select_with_trial(horizon, scenario, seed, options)
    return nav, ev
