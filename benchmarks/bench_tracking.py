"""Benchmark: what the exit-time controller buys over deterministic tracking on ``paper_fig2``.

In one run, with the same plan, the same number of runs and the same seed (run i = path i of the
batch engine's stream), :func:`srhc_drake.analysis.baselines.tracking.compare_on_scenario` measures:

* the collision rate of the proportional tracking baseline (u = ẋ_ref + K (x_ref − x) along the
  plan's reference path, K = 1/s, v = 1; :mod:`srhc_drake.analysis.baselines.tracking`) with its
  Clopper–Pearson 95 % interval, and that of the exit-time controller (exact law, batch engine);
* the mean arrival time and control energy of both (arrived runs);
* the same for a stiffer gain (``stiff_gain`` = 4/s): fewer collisions for more energy;
* the tracking simulator's speed: simulated path-steps per wall second.

``run(runs=...) -> dict``: ``rows`` for ``srhc bench`` plus ``comparison`` (the full result).
``python benchmarks/bench_tracking.py [--runs N] [--json PATH]`` prints them.
"""

from __future__ import annotations

import argparse
import json
import time


def run(runs: int = 2000, seed: int = 0, stiff_gain: float = 4.0) -> dict:
    from srhc_drake.analysis.baselines.tracking import (
        compare_on_scenario,
        simulate_tracking,
        tracking_summary,
    )
    from srhc_drake.analysis.studies.montecarlo import _json
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    plan = plan_scenario(sc, seed=sc.seed)
    simulate_tracking(sc, plan, runs=4, seed=seed)  # warm-up: numba kernels loaded
    t0 = time.perf_counter()
    cmp = compare_on_scenario(sc, runs=runs, seed=seed, plan=plan, milp_waypoints=None)
    wall = time.perf_counter() - t0
    et, tr = cmp["details"]["exit_time"], cmp["details"]["tracking"]
    t1 = time.perf_counter()
    sim = simulate_tracking(sc, plan, runs=runs, seed=seed + 1).sim
    sim_s = time.perf_counter() - t1
    steps = float(sim.n_steps.sum())
    stiff = tracking_summary(simulate_tracking(sc, plan, runs=runs, seed=seed, gain=stiff_gain))

    def ci(d):
        lo, hi = d["collision_ci"]
        return f"95% CI [{lo:.4f}, {hi:.4f}]"

    rows = [
        {
            "name": f"paper_fig2 P tracking (K = {tr['gain']:g}/s, v = {tr['speed']:g}): collision "
            f"rate, {runs} runs, {ci(tr)}",
            "value": tr["collision_rate"],
            "unit": "fraction",
            "better": "lower",
        },
        {
            "name": f"paper_fig2 {et['controller']} controller: collision rate, same "
            f"{runs} runs, {ci(et)}",
            "value": et["collision_rate"],
            "unit": "fraction",
            "goal": 0.0,
            "better": "lower",
        },
        {
            "name": "paper_fig2 P tracking: mean arrival time (arrived runs)",
            "value": tr["arrival_time"]["mean"],
            "unit": "s",
            "better": "lower",
        },
        {
            "name": "paper_fig2 exit-time controller: mean arrival time",
            "value": et["arrival_time"]["mean"],
            "unit": "s",
            "better": "lower",
        },
        {
            "name": "paper_fig2 P tracking: mean energy ∫ ½uᵀa⁻¹u dt (arrived runs)",
            "value": tr["energy"]["mean"],
            "unit": "",
            "better": "lower",
        },
        {
            "name": "paper_fig2 exit-time controller: mean energy ∫ ½uᵀa⁻¹u dt",
            "value": et["energy"]["mean"],
            "unit": "",
            "better": "lower",
        },
        {
            "name": f"paper_fig2 P tracking, stiffer K = {stiff_gain:g}/s: collision rate, same "
            f"{runs} runs, {ci(stiff)}",
            "value": stiff["collision_rate"],
            "unit": "fraction",
            "better": "lower",
        },
        {
            "name": f"paper_fig2 P tracking, K = {stiff_gain:g}/s: mean energy (arrived runs)",
            "value": stiff["energy"]["mean"],
            "unit": "",
            "better": "lower",
        },
        {
            "name": f"tracking simulator: path-steps per second (h = {tr['dt']:g} s)",
            "value": steps / sim_s,
            "unit": "1/s",
            "better": "higher",
        },
    ]
    return {
        "name": "tracking",
        "rows": rows,
        "comparison": _json(cmp),
        "comparison_seconds": wall,
        "tracking_seconds": sim_s,
        "stiff": stiff,
    }


def main(argv=None) -> int:
    from srhc_drake.analysis.baselines.tracking import format_comparison

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", metavar="PATH")
    a = ap.parse_args(argv)
    res = run(runs=a.runs, seed=a.seed)
    print(format_comparison(res["comparison"]))
    for r in res["rows"]:
        print(f"{r['name']:<100} {r['value']:>12.4g} {r['unit']}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
