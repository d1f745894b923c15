"""Benchmark: planning (navigation function, randomized receding-horizon path, waypoints/domains).

Measures, on this machine, in one process after a warm-up (numba kernels loaded):

* the full plan of ``paper_fig2`` (:func:`srhc_drake.domains.plan_scenario`) with the choice of the
  navigation-function exponent k cached (it is cached per scenario geometry and settings), median
  of ``repeats`` plans; goal ≤ 20 ms, the paper's planner needed 0.79 s;
* the same with the caches cleared before every plan ("cold": the critical-point search for k and
  the k-ladder trials are included), median of ``cold_repeats``;
* one receding-horizon replan (:meth:`srhc_drake.domains.RecedingHorizon.replan` at a nominal
  switch, from a point on the reached ε-sphere), median over all switches of ``repeats`` replays;
  goal ≤ 2 ms;
* for information, the cached full plan and the replan of the other shipped scenarios.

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

from srhc_drake import domains as _dom
from srhc_drake import navigation as _nav
from srhc_drake.domains import RecedingHorizon, plan_scenario
from srhc_drake.scenario import load_scenario

OTHERS = ("cluttered_2d", "wind_2d", "sphere_world_3d")


def _clear_caches():
    _nav._choose_k_cached.cache_clear()
    _nav._cached_search.cache_clear()
    _dom._SELECT_CACHE.clear()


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


def run(repeats: int = 30, cold_repeats: int = 5, others: bool = True) -> dict:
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
