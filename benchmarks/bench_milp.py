"""Benchmark: the chance-constrained MILP of the paper's reference [6] on ``paper_fig2``.

The paper (Section V.A) reports for that method: 8 waypoints in 1.19 s, 20 waypoints in 70.0 s, and
"that path intersected with obstacles". This script measures on this machine, with the formulation
of :mod:`srhc_drake.analysis.baselines.milp` (point robot, T = 0.5 s, Δ = 0.05, 8-face circumscribing
polygons, uniform risk allocation, HiGHS through ``scipy.optimize.milp``):

* HiGHS solve time, median of ``repeats`` solves (8 waypoints) and of ``repeats_20`` solves
  (20 waypoints), each under ``time_limit`` seconds (a hit is reported as status ``time_limit``);
* whether a straight segment between consecutive waypoints meets an obstacle (exact geometry);
* the open-loop collision rate of the plan executed on the SDE of the scenario (σ = I), path-wise
  with ``substeps`` sub-steps per Δt, and the waypoint-time collision rate that [6] bounds by Δ;
* the same with iterative risk allocation, with the noise scaled down to σ = 0.01 I (a nearly
  deterministic plan, where the waypoints are free to hop over the obstacles), and for the double
  integrator (T = 1 s, acceleration noise σ);
* the path-wise rate of the 8-waypoint plan again with ``substeps // 4`` sub-steps (how far the
  sub-stepped estimate is from converged: a coarser check misses crossings).

``run() -> dict``: ``rows`` (name, value, unit, paper, goal, better) for ``srhc bench`` and
``details`` (everything measured). ``python benchmarks/bench_milp.py [--json PATH]`` prints it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import sys
import time

import numpy as np
import scipy

from srhc_drake.analysis.baselines.milp import (
    from_scenario,
    open_loop_collision_rate,
    solve_cc_milp,
)
from srhc_drake.core.errors import PlanningError
from srhc_drake.scenario import load_scenario

PAPER = {8: 1.19, 20: 70.0}


def _plan_and_execute(problem, n_steps, *, repeats, time_limit, n_runs, seed, substeps, **kw):
    times, res, status = [], None, None
    for _ in range(repeats):
        try:
            res = solve_cc_milp(problem, n_steps, time_limit=time_limit, **kw)
        except PlanningError as exc:
            return {"n_steps": n_steps, "status": "no_plan", "message": str(exc)}
        times.append(res.solve_seconds)
        status = res.status
        if status != "optimal":  # hit the time limit: do not repeat
            break
    out = res.summary()
    out.update(
        solve_seconds=statistics.median(times),
        solve_seconds_all=times,
        status=status,
        n_binaries=res.solve_history[0]["n_binaries"],
        n_constraints=res.solve_history[0]["n_constraints"],
    )
    mc = open_loop_collision_rate(res, n_runs=n_runs, seed=seed, substeps=substeps)
    out["open_loop"] = mc.summary()
    return out


def run(
    *,
    repeats: int = 5,
    repeats_20: int = 3,
    time_limit: float = 120.0,
    n_runs: int = 2000,
    substeps: int = 200,
    seed: int = 0,
) -> dict:
    """Measure the MILP baseline on paper_fig2 (see the module docstring)."""
    t0 = time.perf_counter()
    scen = load_scenario("paper_fig2")
    problem = from_scenario(scen)
    common = dict(time_limit=time_limit, n_runs=n_runs, seed=seed, substeps=substeps)
    details: dict = {
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "python": sys.version.split()[0],
            "scipy": scipy.__version__,
            "numpy": np.__version__,
        },
        "settings": {
            "scenario": "paper_fig2",
            "model": problem.model,
            "horizon": problem.horizon,
            "risk_bound": problem.risk_bound,
            "n_faces": problem.n_faces,
            "u_max": problem.u_max,
            "time_limit": time_limit,
            "n_runs": n_runs,
            "substeps": substeps,
            "seed": seed,
        },
        "uniform": {},
        "iterative": {},
        "sigma_0.01": {},
        "double_integrator": {},
    }
    for n_steps in (8, 20):
        reps = repeats if n_steps == 8 else repeats_20
        details["uniform"][n_steps] = _plan_and_execute(problem, n_steps, repeats=reps, **common)
        details["iterative"][n_steps] = _plan_and_execute(
            problem, n_steps, repeats=1, risk_allocation="iterative", **common
        )
        quiet = dataclasses.replace(problem, sigma=0.01 * np.asarray(problem.sigma))
        details["sigma_0.01"][n_steps] = _plan_and_execute(quiet, n_steps, repeats=1, **common)
        di = from_scenario(scen, model="double_integrator")
        details["double_integrator"][n_steps] = _plan_and_execute(di, n_steps, repeats=1, **common)
    # discretization check of the path-wise rate: the same 8-waypoint plan with 4x fewer sub-steps
    plan8 = solve_cc_milp(problem, 8, time_limit=time_limit)
    coarse = open_loop_collision_rate(plan8, n_runs=n_runs, seed=seed, substeps=substeps // 4)
    details["uniform"][8]["open_loop_coarse"] = coarse.summary()

    rows = []
    for n_steps in (8, 20):
        d = details["uniform"][n_steps]
        head = f"MILP [6], {n_steps} waypoints"
        if d.get("status") == "no_plan":
            rows.append({"name": f"{head}: no plan ({d['message']})", "value": None, "unit": ""})
            continue
        rows.append(
            {
                "name": f"{head}: HiGHS solve time ({d['status']}, median of "
                f"{len(d['solve_seconds_all'])})",
                "value": d["solve_seconds"],
                "unit": "s",
                "paper": PAPER[n_steps],
                "better": "lower",
            }
        )
        rows.append(
            {
                "name": f"{head}: a segment meets an obstacle (paper: yes)",
                "value": bool(d["segments_intersect"]),
                "unit": "",
            }
        )
        ol = d["open_loop"]
        rows.append(
            {
                "name": f"{head}: open-loop path-wise collision rate ({ol['n_runs']} runs, "
                f"SE {ol['collision_se']:.2g}; goal = risk bound Δ)",
                "value": ol["collision_rate"],
                "unit": "fraction",
                "goal": d["risk_bound"],
                "better": "lower",
            }
        )
    for n_steps in (8, 20):
        q = details["sigma_0.01"][n_steps]
        if q.get("status") != "no_plan":
            rows.append(
                {
                    "name": f"MILP [6], {n_steps} waypoints, σ = 0.01 I: a segment meets an "
                    f"obstacle (paper: yes); open-loop collision rate "
                    f"{q['open_loop']['collision_rate']:.3g}",
                    "value": bool(q["segments_intersect"]),
                    "unit": "",
                }
            )
    return {
        "name": "milp",
        "rows": rows,
        "details": details,
        "seconds": time.perf_counter() - t0,
    }


def _print(result: dict) -> None:
    print(f"{'benchmark':<96} {'value':>8} {'paper':>6} {'goal':>5}")
    for r in result["rows"]:
        v, p, g = r.get("value"), r.get("paper"), r.get("goal")
        fv = "—" if v is None else (str(v) if isinstance(v, bool) else f"{v:.4g}")
        print(f"{r['name']:<96} {fv:>8} {'—' if p is None else p:>6} {'—' if g is None else g:>5}")
    d = result["details"]
    for variant in ("uniform", "iterative", "sigma_0.01", "double_integrator"):
        for n_steps, v in d[variant].items():
            if v.get("status") == "no_plan":
                print(f"  {variant:<10} N={n_steps:<3} no plan: {v['message']}")
                continue
            ol = v["open_loop"]
            print(
                f"  {variant:<10} N={n_steps:<3} solve {v['solve_seconds']:.3f} s ({v['status']}, "
                f"{v['n_solves']} solve(s)), J = {v['objective']:.4f}, "
                f"segments intersect: {v['segments_intersect']}, "
                f"collision {ol['collision_rate']:.4f} ± {ol['collision_se']:.4f} "
                f"(waypoints {ol['waypoint_collision_rate']:.4f}, Δ = {v['risk_bound']})"
            )
    c, f = d["uniform"][8].get("open_loop_coarse"), d["uniform"][8].get("open_loop")
    if c and f:
        print(
            f"  N=8 path-wise rate with {c['substeps']} sub-steps {c['collision_rate']:.4f}, "
            f"with {f['substeps']} {f['collision_rate']:.4f}"
        )
    print(f"  total {result['seconds']:.1f} s on {d['machine']['platform']}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the result as JSON to this path")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--runs", type=int, default=2000)
    args = ap.parse_args(argv)
    result = run(seed=args.seed, time_limit=args.time_limit, n_runs=args.runs)
    _print(result)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2, default=str)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
