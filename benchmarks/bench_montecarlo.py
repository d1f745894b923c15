"""Benchmark: Monte Carlo certification speed and accuracy (issue 5).

On ``paper_fig2`` with its plan, ``runs`` (default 10⁴) batch-engine runs of the ``exact`` law:

* the wall time of the engine alone (:func:`srhc_drake.engine.api.simulate_scenario`, one call),
  median of ``repeats``; goal ≤ 20 s;
* the wall time of the whole study (:func:`srhc_drake.analysis.studies.montecarlo.run_study`: engine in chunks,
  per-domain statistics and the per-run verdicts of every run);
* accuracy measured together with the speed (a faster, biased scheme does not count): the largest
  per-domain relative error |mean energy / mean I(x_entry) − 1| against Fleming's I = −log g at
  the recorded entry states (goal ≤ 2 %), the largest per-domain |z| of the paired difference, the
  run-level energy over ΣI, collisions and outer exits (must be 0).

``run(runs=..., repeats=...) -> dict`` (``rows`` for ``srhc bench``);
``python benchmarks/bench_montecarlo.py [--runs N] [--json PATH]`` prints the figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time


def run(runs: int = 10_000, repeats: int = 3, seed: int = 0) -> dict:
    from srhc_drake.analysis.studies import montecarlo as mc
    from srhc_drake.engine.api import simulate_scenario
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    plan = plan_scenario(sc)
    simulate_scenario(sc, plan, 100, seed=seed)  # warm-up: numba kernels loaded
    engine = []
    for r in range(repeats):
        t0 = time.perf_counter()
        simulate_scenario(sc, plan, runs, seed=seed + r)
        engine.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    study = mc.run_study(sc, plan, "exact", runs=runs, seed=seed)
    study_s = time.perf_counter() - t0
    rel = [abs(d["relative_error"]) for d in study.per_domain if "relative_error" in d]
    zs = [abs(d["z"]) for d in study.per_domain if "z" in d]
    out = {
        "runs": runs,
        "domains": len(plan.domains),
        "engine_seconds_median": statistics.median(engine),
        "engine_seconds": engine,
        "study_seconds": study_s,
        "max_domain_relative_error": max(rel),
        "max_domain_abs_z": max(zs),
        "energy_over_I": study.fleming["ratio"],
        "energy_minus_I_z": study.fleming["z"],
        "collisions": study.collisions,
        "outer_exits": study.outer_exits,
        "verdicts_all_hold": study.verdicts["all_hold"],
        "arrival_time_mean": study.arrival_time["mean"],
        "energy_mean": study.energy["mean"],
    }
    out["rows"] = [
        {
            "name": f"paper_fig2 {runs} batch runs, engine (median)",
            "value": out["engine_seconds_median"],
            "unit": "s",
            "goal": 20.0,
            "better": "lower",
        },
        {
            "name": f"paper_fig2 {runs} runs, whole study with per-run verdicts",
            "value": study_s,
            "unit": "s",
            "better": "lower",
        },
        {
            "name": "per-domain energy vs Fleming's I, largest relative error",
            "value": 100 * out["max_domain_relative_error"],
            "unit": "%",
            "goal": 2.0,
            "better": "lower",
        },
        {
            "name": "collisions + outer exits (exact law)",
            "value": study.collisions + study.outer_exits,
            "unit": "runs",
            "goal": 0,
            "better": "lower",
        },
    ]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args()
    out = run(runs=args.runs, repeats=args.repeats)
    for k, v in out.items():
        if k != "rows":
            print(f"{k:>28}: {v}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, default=float)


if __name__ == "__main__":
    main()
