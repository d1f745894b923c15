"""Benchmark: planning (navigation function, randomized receding-horizon path, waypoints/domains).

Measures, on this machine, in one process after a warm-up (numba kernels loaded):

* the full plan of ``paper_fig2`` (:func:`srhc_drake.planning.plan_selection.plan_scenario`) with the choice of the
  navigation-function exponent k cached (it is cached per scenario geometry and settings), median
  of ``repeats`` plans; goal ≤ 20 ms, the paper's planner needed 0.79 s;
* the same with the caches cleared before every plan ("cold": the critical-point search for k and
  the k-ladder trials are included), median of ``cold_repeats``;
* one receding-horizon replan (:meth:`srhc_drake.planning.receding_horizon.RecedingHorizon.replan` at a nominal
  switch, from a point on the reached ε-sphere), median over all switches of ``repeats`` replays;
  goal ≤ 2 ms;
* for information, the cached full plan and the replan of the other shipped scenarios;
* planning a world seen for the first time (every cache cleared before each plan, so the choice
  of k is included): ``paper_fig2`` (goal ≤ 20 ms), ``cluttered_2d`` (≤ 60 ms), and random worlds
  of :func:`srhc_drake.planning.random_worlds.random_scenario` with 24 obstacles in 2-D and 15 spheres in 3-D
  (one world per seed, seeds ``1..worlds``; goal ≤ 150 ms), median and p99; beside them, in the
  same run, the previous rule's choice of k (spurious-minimum search, then a ladder of whole
  plans: :func:`_previous_rule`), for the ratio;
* replanning with sensing (:mod:`srhc_drake.planning.sensing`): random 2-D worlds with 20 obstacles,
  sensing radius 3, every switch of :func:`srhc_drake.planning.sensing.plan_with_sensing` replayed; the
  replans after a newly sensed obstacle (a new navigation function, path and first domain;
  goal ≤ 5 ms median, ≤ 20 ms p99) and all replans, median and p99.

Wall-clock medians (``time.perf_counter``) are the figures; process CPU-time medians are kept as
details (they are less sensitive to other load on a shared machine).

``run(repeats=...) -> dict``: ``rows`` for ``srhc bench`` plus the figures as plain keys.
``python benchmarks/bench_planning.py [--json PATH]`` prints them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from srhc_drake.planning import k_selection
from srhc_drake.planning import navigation as _nav
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.planning.receding_horizon import RecedingHorizon
from srhc_drake.scenario import load_scenario

OTHERS = ("cluttered_2d", "wind_2d", "sphere_world_3d")
RANDOM = ((2, 24), (3, 15))


def _clear_caches():
    _nav._choose_k_cached.cache_clear()
    _nav._cached_search.cache_clear()
    k_selection.clear_cache()


def _time_plans(scenario, repeats, cold=False):
    wall, cpu = [], []
    plan = None
    for _ in range(repeats):
        if cold:
            _clear_caches()
        t0, c0 = time.perf_counter(), time.process_time()
        plan = plan_scenario(scenario)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return plan, statistics.median(wall), statistics.median(cpu)


def _quantiles(values):
    v = np.asarray(values, float)
    return float(np.median(v)), float(np.quantile(v, 0.99))


def _time_new_world(scenario):
    """Wall and CPU seconds of one plan with every cache cleared; (plan or None if none exists)."""
    from srhc_drake.core.errors import PlanningError

    _clear_caches()
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        plan = plan_scenario(scenario)
    except PlanningError:
        plan = None
    return time.perf_counter() - t0, time.process_time() - c0, plan


def _previous_rule(scenario):
    """The choice of k before the goal-dominance rule, for the same-run ratio: the spurious-minimum
    search (:func:`srhc_drake.planning.navigation.choose_k`) gives k0, then whole plans along
    ``k0, ⌈1.5 k0⌉, …`` (skipping exponents whose search finds a minimum): the first certified
    one (``smallest``) or all of them (``fewest_domains``)."""
    from srhc_drake.core.errors import PlanningError
    from srhc_drake.planning.navigation import NavigationFunction, SphereWorld, beta_scale_for
    from srhc_drake.planning.receding_horizon import k_ladder

    world = SphereWorld.from_scenario(scenario)
    k0, _ = _nav.choose_k(world)
    rule = scenario.planner.k_rule
    for k in k_ladder(k0):
        if k != k0:
            res = _nav._cached_search(world.key, float(k))
            if res["minima"] or res["unresolved"]:
                continue
        nav = NavigationFunction(world, k, beta_scale=beta_scale_for(world, k, scenario.start))
        rh = RecedingHorizon(scenario, nav=nav, nav_evidence={})
        try:
            rh.start()
            rh.finish()
        except PlanningError:
            continue
        if rule == "smallest":
            break


def _time_search(scenario, repeats):
    """Median wall seconds of the previous rule's choice of k (:func:`_previous_rule`)."""
    wall = []
    for _ in range(repeats):
        _clear_caches()
        t0 = time.perf_counter()
        _previous_rule(scenario)
        wall.append(time.perf_counter() - t0)
    return statistics.median(wall)


def new_world(repeats: int = 11, worlds: int = 12) -> tuple[dict, list]:
    """Plans of worlds seen for the first time (module docstring): details and rows."""
    from srhc_drake.planning.random_worlds import random_scenario

    out, rows = {}, []
    goals = {"paper_fig2": 20.0, "cluttered_2d": 60.0}
    for name, goal in goals.items():
        sc = load_scenario(name)
        t = [_time_new_world(sc) for _ in range(repeats)]
        med, p99 = _quantiles([w for w, _, _ in t])
        search = _time_search(sc, max(1, repeats // 4))
        out[f"{name}_new_world"] = {
            "plan_ms": med * 1e3,
            "plan_p99_ms": p99 * 1e3,
            "plan_cpu_ms": statistics.median(c for _, c, _ in t) * 1e3,
            "k": t[-1][2].k,
            "trials": len(t[-1][2].navigation["selection"]),
            "previous_rule_ms": search * 1e3,
            "previous_over_new": search / med,
        }
        rows.append(
            {
                "name": f"{name} plan in a new world, incl. k (median)",
                "value": med * 1e3,
                "unit": "ms",
                "paper": 790.0 if name == "paper_fig2" else None,
                "goal": goal,
                "better": "lower",
            }
        )
        rows.append(
            {
                "name": f"{name} previous rule's choice of k / new plan incl. k (same run)",
                "value": search / med,
                "unit": "x",
                "better": "higher",
            }
        )
    for n, count in RANDOM:
        t, failed, ks = [], 0, []
        for seed in range(1, worlds + 1):
            w, c, plan = _time_new_world(random_scenario(seed, n, count))
            t.append((w, c))
            failed += plan is None
            if plan is not None:
                ks.append(plan.k)
        med, p99 = _quantiles([w for w, _ in t])
        key = f"random_{n}d_{count}"
        out[key] = {
            "plan_ms": med * 1e3,
            "plan_p99_ms": p99 * 1e3,
            "plan_cpu_ms": statistics.median(c for _, c in t) * 1e3,
            "worlds": worlds,
            "no_plan": failed,
            "k": ks,
        }
        label = f"{count} {'obstacles, 2-D' if n == 2 else 'spheres, 3-D'}"
        for q, v in (("median", med), ("p99", p99)):
            rows.append(
                {
                    "name": f"random world ({label}) plan incl. k ({q})",
                    "value": v * 1e3,
                    "unit": "ms",
                    "goal": 150.0 if q == "median" else None,
                    "better": "lower",
                }
            )
    return out, rows


def sensing_replans(worlds: int = 12) -> tuple[dict, list]:
    """Replan times with sensing (module docstring): details and rows."""
    import dataclasses

    from srhc_drake.core.errors import PlanningError
    from srhc_drake.planning.random_worlds import random_scenario
    from srhc_drake.planning.sensing import plan_with_sensing
    from srhc_drake.scenario import SensingSettings

    new, every, arrived, failed = [], [], 0, 0
    for seed in range(1, worlds + 1):
        sc = dataclasses.replace(
            random_scenario(seed, 2, 20), sensing=SensingSettings(radius=3.0)
        ).validate()
        try:
            sp = plan_with_sensing(sc)
        except PlanningError:
            failed += 1
            continue
        arrived += sp.reached_goal
        new += sp.new_obstacle_seconds
        every += sp.replan_seconds
    nm, n99 = _quantiles(new)
    am, a99 = _quantiles(every)
    out = {
        "sensing_replans": {
            "new_obstacle_replan_ms": nm * 1e3,
            "new_obstacle_replan_p99_ms": n99 * 1e3,
            "new_obstacle_replans": len(new),
            "replan_ms": am * 1e3,
            "replan_p99_ms": a99 * 1e3,
            "replans": len(every),
            "worlds": worlds,
            "reached_goal": arrived,
            "no_plan": failed,
        }
    }
    rows = [
        {
            "name": "replan after a newly sensed obstacle, 2-D, 20 obstacles (median)",
            "value": nm * 1e3,
            "unit": "ms",
            "goal": 5.0,
            "better": "lower",
        },
        {
            "name": "replan after a newly sensed obstacle, 2-D, 20 obstacles (p99)",
            "value": n99 * 1e3,
            "unit": "ms",
            "goal": 20.0,
            "better": "lower",
        },
        {
            "name": "any sensing replan, 2-D, 20 obstacles (median)",
            "value": am * 1e3,
            "unit": "ms",
            "better": "lower",
        },
    ]
    return out, rows


def _time_replans(scenario, plan, repeats):
    wall, cpu = [], []
    e = np.zeros(plan.n)
    e[0] = 1.0
    for _ in range(repeats):
        rh = RecedingHorizon(scenario, nav=plan.navigation_function(), nav_evidence={})
        rh.start()
        for index in range(len(plan.domains) - 1):
            d = rh.domains[index]
            x = d.center + d.eps * e
            t0, c0 = time.perf_counter(), time.process_time()
            window = rh.replan(x, index)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            assert window[0] == plan.domains[index + 1]
    return statistics.median(wall), statistics.median(cpu)


def run(repeats: int = 30, cold_repeats: int = 5, others: bool = True, worlds: int = 12) -> dict:
    sc = load_scenario("paper_fig2")
    plan_scenario(sc)  # warm-up: numba kernels, caches
    cold_plan, cold_wall, cold_cpu = _time_plans(sc, cold_repeats, cold=True)
    plan, wall, cpu = _time_plans(sc, repeats)
    r_wall, r_cpu = _time_replans(sc, plan, max(1, repeats // 3))
    out = {
        "paper_fig2": {
            "k": plan.k,
            "domains": len(plan.domains),
            "path_length": plan.stats["path_length"],
            "plan_ms": wall * 1e3,
            "plan_cpu_ms": cpu * 1e3,
            "plan_cold_ms": cold_wall * 1e3,
            "plan_cold_cpu_ms": cold_cpu * 1e3,
            "replan_ms": r_wall * 1e3,
            "replan_cpu_ms": r_cpu * 1e3,
        }
    }
    rows = [
        {
            "name": "paper_fig2 full plan, k cached (median)",
            "value": wall * 1e3,
            "unit": "ms",
            "paper": 790.0,
            "goal": 20.0,
            "better": "lower",
        },
        {
            "name": "paper_fig2 full plan incl. choice of k (median)",
            "value": cold_wall * 1e3,
            "unit": "ms",
            "paper": 790.0,
            "better": "lower",
        },
        {
            "name": "paper_fig2 receding-horizon replan (median)",
            "value": r_wall * 1e3,
            "unit": "ms",
            "goal": 2.0,
            "better": "lower",
        },
    ]
    if others:
        for name in OTHERS:
            s = load_scenario(name)
            p, w, c = _time_plans(s, max(3, repeats // 6))
            rw, rc = _time_replans(s, p, 1)
            out[name] = {
                "k": p.k,
                "domains": len(p.domains),
                "path_length": p.stats["path_length"],
                "plan_ms": w * 1e3,
                "plan_cpu_ms": c * 1e3,
                "replan_ms": rw * 1e3,
                "replan_cpu_ms": rc * 1e3,
            }
            rows.append(
                {"name": f"{name} full plan, k cached (median)", "value": w * 1e3, "unit": "ms"}
            )
            rows.append(
                {
                    "name": f"{name} receding-horizon replan (median)",
                    "value": rw * 1e3,
                    "unit": "ms",
                    "goal": 2.0,
                    "better": "lower",
                }
            )
    nw, nw_rows = new_world(repeats=max(3, repeats // 3), worlds=worlds)
    out.update(nw)
    rows.extend(nw_rows)
    sr, sr_rows = sensing_replans(worlds=worlds)
    out.update(sr)
    rows.extend(sr_rows)
    out["rows"] = rows
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--json", metavar="PATH")
    a = ap.parse_args()
    res = run(repeats=a.repeats)
    for r in res["rows"]:
        goal = f"  (goal {r['goal']:g} {r['unit']})" if r.get("goal") is not None else ""
        print(f"{r['name']:<52} {r['value']:9.3f} {r['unit']}{goal}")
    for k, v in res.items():
        if k != "rows":
            print(k, {kk: round(vv, 3) if isinstance(vv, float) else vv for kk, vv in v.items()})
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=2)
