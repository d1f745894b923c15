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
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["user_vehicle_study"]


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
