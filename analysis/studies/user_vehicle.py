"""Monte Carlo of a user's vehicle (``srhc montecarlo --robot module:factory --engine drake``).

A user's plant is a Drake system (docs/robots.md §3), so only the Drake engine can run it: one
navigation diagram is built with ``plant=factory(world)`` (the scenario's controller variant,
or ``controller``) and simulated for seeds ``seed … seed + runs − 1``
(:func:`srhc_drake.diagrams.builder.simulate` with ``nav=``, the plan source restarted every run).
Each run reports its termination, arrival time, control energy and the smallest clearance of the
steered point x(t) (``scenario.clearance`` of the logged states; ≤ 0 is a collision). The
frequencies carry 95 % Clopper–Pearson intervals, the means their standard errors
(:func:`srhc_drake.analysis.statistics.summary`). The same is run for the point robot on the same
seeds when ``compare_point`` (the reference a vehicle that follows u exactly reproduces).

:func:`vehicle_tradeoff_study` is ``srhc tradeoff --robot module:factory``: the energy–time
trade-off of the time-penalised law (docs/time_penalty.md: u = a ∇log ψ with (L − q)ψ = 0, which
minimises E[∫ (q + ½ uᵀa⁻¹u) dt] for the point robot) flown by the user's plant, ``runs`` Drake
runs per q (the scenario with ``controller.time_penalty = q``), in the layout of
:func:`srhc_drake.analysis.studies.tradeoff.tradeoff_study` (its table and figure draw it).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from srhc_drake.scenario import Scenario

__all__ = ["user_vehicle_study", "vehicle_tradeoff_study", "MAX_VEHICLE_RUNS"]

#: Drake runs one vehicle study may ask for (a Drake run of a user's plant takes about a second)
MAX_VEHICLE_RUNS = 2000


def _runs(scenario, nav, runs: int, seed: int, simulate) -> dict:
    from srhc_drake.analysis.statistics import clopper_pearson, summary

    arrivals, energies, clear, terms, records = [], [], [], [], []
    t0 = time.perf_counter()
    for i in range(runs):
        r = simulate(scenario, seed + i, nav=nav)
        terms.append(r.termination)
        c = float(np.min(scenario.clearance(r.x)))
        clear.append(c)
        records.append({
            "seed": seed + i, "termination": r.termination, "t_end": float(r.sim_time),
            "arrival_time": float(r.sim_time), "energy": float(r.markov.energy),
            "switches": int(r.markov.switches), "recoveries": int(r.recoveries),
            "min_clearance": c,
        })  # fmt: skip
        if r.termination == "goal":
            arrivals.append(float(r.sim_time))
            energies.append(float(r.markov.energy))
    goal = sum(t == "goal" for t in terms)
    coll = sum(c <= 0 for c in clear)
    return {
        "runs": runs,
        "arrived": goal,
        "arrived_ci95": list(clopper_pearson(goal, runs)),
        "collisions": coll,
        "collisions_ci95": list(clopper_pearson(coll, runs)),
        "terminations": {t: terms.count(t) for t in sorted(set(terms))},
        "arrival_time": summary(arrivals) if arrivals else None,
        "energy": summary(energies) if energies else None,
        "min_clearance": float(min(clear)),
        "seconds": time.perf_counter() - t0,
        "_records": records,  # the per-run rows of ``srhc montecarlo --table`` (not in the JSON)
    }


def user_vehicle_study(
    scenario,
    factory,
    *,
    runs: int = 20,
    seed: int = 0,
    controller: str | None = None,
    compare_point: bool = True,
) -> dict:
    """The study of the module docstring; ``factory(scenario) -> plant``."""
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate

    variant = scenario.check_controller(controller)
    nav = build_navigation_diagram(scenario, controller=variant, plant=factory(scenario))
    out = {
        "scenario": scenario.name,
        "robot": getattr(factory, "spec", getattr(factory, "__name__", "user")),
        "controller": variant,
        "seed": seed,
        "vehicle": _runs(scenario, nav, runs, seed, simulate),
    }
    if compare_point:
        point = build_navigation_diagram(scenario, controller=variant)
        out["point_robot"] = _runs(scenario, point, runs, seed, simulate)
    return out


def _tradeoff_point(scenario, factory, q: float, *, variant: str, runs: int, seed: int,
                    t_goal: float) -> dict:  # fmt: skip
    """One point of the trade-off: ``runs`` Drake runs of the user's plant under ``variant`` with
    time penalty q (the row of :func:`srhc_drake.analysis.studies.tradeoff.tradeoff_point`)."""
    import dataclasses

    from srhc_drake.analysis.studies.tradeoff import point_row
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate

    sc = dataclasses.replace(
        scenario, controller=dataclasses.replace(scenario.controller, time_penalty=float(q))
    )
    nav = build_navigation_diagram(sc, controller=variant, plant=factory(sc))
    r = _runs(sc, nav, runs, seed, simulate)
    rec = r.pop("_records")
    goal = np.array([x["termination"] == "goal" for x in rec], bool)
    t_end = np.array([x["t_end"] for x in rec], float)
    energy = np.array([x["energy"] for x in rec], float)
    coll = int(r["collisions"])
    outer = int(sum(x["termination"] == "outer" for x in rec))
    timeouts = int(sum(x["termination"] == "timeout" for x in rec))
    row = point_row(q, variant, goal, t_end, energy, t_goal, coll, outer, timeouts)
    return {
        **row,
        "recoveries": int(sum(x["recoveries"] for x in rec)),
        "min_clearance": r["min_clearance"],
        "wall_seconds": r["seconds"],
    }


def vehicle_tradeoff_study(
    scenario: Scenario, factory: Callable[[Scenario], Any], qs: Sequence[float], *, runs: int, seed: int = 0, variant: str = "exact",
    reference: bool = True, t_goal: float = 5.0,
) -> dict:  # fmt: skip
    """The trade-off of the module docstring for each q in ``qs`` and, with ``reference``, the
    paper's law (18) when the scenario admits it; ``factory(scenario) -> plant``. An outer exit
    of the bounded law is a recovery (counted, not a failure); of the exact law a failure."""
    from srhc_drake.core.checks import integer
    from srhc_drake.core.errors import InputError
    from srhc_drake.planning.plan_selection import plan_scenario

    integer("--runs", runs)
    qs = [float(q) for q in qs]
    variant = scenario.check_controller(variant)
    if variant not in ("exact", "bounded"):
        raise InputError("--controller", "the trade-off is for the exact and bounded laws")
    total = (len(qs) + int(reference)) * int(runs)
    if total > MAX_VEHICLE_RUNS:
        raise InputError(
            "--runs",
            f"a user's vehicle runs on the Drake engine: {total} Drake runs asked, at most "
            f"{MAX_VEHICLE_RUNS} (e.g. --runs 20)",
        )
    t0 = time.perf_counter()
    kw: dict[str, Any] = dict(runs=int(runs), seed=int(seed), t_goal=float(t_goal))
    points = [_tradeoff_point(scenario, factory, q, variant=variant, **kw) for q in qs]
    ref, skipped = None, None
    if reference:
        try:
            scenario.check_controller("paper")
            ref = _tradeoff_point(scenario, factory, 0.0, variant="paper", **kw)
        except InputError as exc:  # the scenario has no paper law, or the vehicle lags it
            skipped = f"{exc.field}: {exc.message}"
    return {
        "scenario": scenario.name,
        "robot": getattr(factory, "spec", getattr(factory, "__name__", "user")),
        "engine": "drake",
        "variant": variant,
        "M": float(scenario.controller.M) if variant == "bounded" else None,
        "runs": int(runs),
        "seed": int(seed),
        "domains": len(plan_scenario(scenario).domains),
        "q": qs,
        "points": points,
        "reference": ref,
        "reference_skipped": skipped,
        "all_zero_collisions": all(p["zero_collisions"] for p in points),
        "all_zero_outer_exits": all(p["outer_exits"] == 0 for p in points),
        "outer_exits_are_recoveries": variant == "bounded",
        "seconds": time.perf_counter() - t0,
    }
