"""Benchmark: the 10⁴-run sampled-data study of ``paper_fig2`` at 100 Hz (issue 12).

Measures the batch engine's sampled mode (:func:`srhc_drake.engine.sampled.simulate_design`) on
the design of :func:`srhc_drake.sampled.design.design_for_rate` (100 Hz, u_max = 10, t_max =
20 s): wall seconds of ``runs`` runs (goal ≤ 20 s for 10⁴ runs, issue 12), median of ``repeats``
calls after one warm-up call (compilation, loading), and, in the same run, the naive reference
(the exact law held, no bound) with the same number of runs. Planning and the design are not
timed.

``run(**sizes) -> dict``: ``rows`` for ``srhc bench`` and the details.
``python benchmarks/bench_sampled_study.py [--runs N]`` prints them.
"""

from __future__ import annotations

import argparse
import json
import statistics

from srhc_drake.engine.sampled import simulate_design
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.sampled.design import design_for_rate
from srhc_drake.scenario import load_scenario


def run(runs: int = 10_000, repeats: int = 3, rate_hz: float = 100.0, u_max: float = 10.0) -> dict:
    sc = load_scenario("paper_fig2")
    design = design_for_rate(sc, rate_hz, u_max, t_max=20.0)
    plan = plan_scenario(sc)
    simulate_design(sc, design, 64, 0)  # warm-up: compilation / cache load
    simulate_design(sc, design, 64, 0, mode="naive", plan=plan)
    walls, naive = [], []
    for k in range(repeats):
        walls.append(simulate_design(sc, design, runs, 1 + k).wall_seconds)
        naive.append(simulate_design(sc, design, runs, 1 + k, mode="naive", plan=plan).wall_seconds)
    w = statistics.median(walls)
    scale = 10_000 / runs
    return {
        "rows": [
            {
                "name": f"sampled study, {runs} runs at {rate_hz:g} Hz (design)",
                "value": w,
                "unit": "s",
                "paper": None,
                "goal": 20.0 / scale,
                "better": "lower",
            },
            {
                "name": f"sampled study, {runs} runs at {rate_hz:g} Hz (naive law)",
                "value": statistics.median(naive),
                "unit": "s",
                "paper": None,
                "goal": None,
                "better": "lower",
            },
        ],
        "walls": walls,
        "naive_walls": naive,
        "domains": len(design.plan.domains),
    }


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    print(json.dumps(run(runs=a.runs, repeats=a.repeats), indent=1))
