"""The full plan of a scenario, and the choice of k it rests on.

:func:`plan_scenario` runs the receding horizon
(:class:`~srhc_drake.planning.receding_horizon.RecedingHorizon`) to the goal with the exponent k
chosen by :func:`select_navigation` (:mod:`srhc_drake.planning.k_selection`: cached per geometry,
settings, rule and seed); the result is a :class:`~srhc_drake.planning.plan.Plan`.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from srhc_drake.planning import k_selection
from srhc_drake.planning.navigation import NavigationFunction
from srhc_drake.planning.plan import Plan
from srhc_drake.planning.receding_horizon import RecedingHorizon

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "is_scenario_plan",
    "plan_method",
    "plan_scenario",
    "planning_digest",
    "select_navigation",
]


def select_navigation(
    scenario: Scenario, *, seed: int | None = None, **options: Any
) -> tuple[NavigationFunction, dict]:
    """``(NavigationFunction, evidence)`` used by the plans of ``scenario``: the choice of k of
    :func:`srhc_drake.planning.k_selection.select_navigation`, its trials planned by
    :class:`~srhc_drake.planning.receding_horizon.RecedingHorizon`."""
    return k_selection.select_navigation(scenario, horizon=RecedingHorizon, seed=seed, **options)


def plan_method(scenario: Scenario) -> str:
    """``planner.method`` resolved: ``auto`` is ``navigation`` for a ball scenario (as before the
    geodesic planner existed) and ``geodesic`` for a scenario with a ``world`` entry
    (:func:`srhc_drake.planning.geodesic_horizon.resolved_plan_method`)."""
    from srhc_drake.planning.geodesic_horizon import resolved_plan_method

    return resolved_plan_method(scenario)


def plan_scenario(scenario: Scenario, *, seed: int | None = None, **options: Any) -> Plan:
    """The full plan: the receding horizon of :class:`~srhc_drake.planning.receding_horizon.RecedingHorizon` run to
    the goal; with ``planner.method`` geodesic (:func:`plan_method`) the plan of
    :func:`srhc_drake.planning.geodesic_plan.plan_geodesic` (no provenance: a study runs it as a fixed
    sequence).

    Identical to calling ``start()`` and then ``replan`` at every nominal switch. The choice of k
    (:func:`select_navigation`) is cached; ``Plan.k_cached`` says whether this call found it so.
    """
    if plan_method(scenario) == "geodesic":
        from srhc_drake.planning.geodesic_plan import plan_geodesic

        return plan_geodesic(scenario)
    t0 = time.perf_counter()
    given = dict(options)
    nav, ev, rh = k_selection.select_with_trial(RecedingHorizon, scenario, seed, options)
    options.pop("k_rule", None)
    k_cached = rh is None
    if rh is None:
        rh = RecedingHorizon(scenario, seed=seed, nav=nav, nav_evidence=ev, **options)
        rh.start()
        rh.finish()
    plan = rh.plan(plan_seconds=time.perf_counter() - t0, k_cached=k_cached)
    plan.provenance = planning_digest(scenario, plan.seed, plan.domains, **given)
    return plan


def planning_digest(scenario: Scenario, seed: int, domains: Iterable[Any], **options: Any) -> str:
    """SHA-256 (hex, 32 digits) of what :func:`plan_scenario` plans from, ``(scenario, seed,
    options)`` (:func:`srhc_drake.planning.k_selection.scenario_key`: world, start, goal tolerance,
    planner settings, drift), and of the ``domains`` it produced (centres, R, ε as exact floats)."""
    key = k_selection.scenario_key(scenario, int(seed), options)
    doms = [(tuple(map(float, d.center)), float(d.R), float(d.eps)) for d in domains]
    return hashlib.sha256(repr(("plan_scenario", key, doms)).encode()).hexdigest()[:32]


def is_scenario_plan(scenario: Scenario, plan: Plan) -> bool:
    """True when ``plan`` is what :func:`plan_scenario` gives ``scenario`` with the plan's seed
    (then the Drake diagram's receding horizon reproduces its domains), read from its
    ``provenance``; False for any other plan (one given with ``--plan`` and edited, hand-built,
    made with other options), which a diagram must follow as a fixed sequence."""
    return bool(plan.provenance) and plan.provenance == planning_digest(
        scenario, plan.seed, plan.domains
    )
