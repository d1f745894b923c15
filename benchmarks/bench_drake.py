"""Benchmark: speed of the Drake navigation diagram (diagrams/navigation.py) on ``paper_fig2``.

One run = :func:`diagrams.navigation.simulate` of ``paper_fig2`` with the default settings (exact
controller, receding-horizon planner system, RK3 with ``context.SetAccuracy(1e-8)``, white noise
held for h = ``simulation.noise_period`` = 1 ms, no Meshcat), to the goal. Figures, medians over
``runs`` seeds:

* simulated seconds per wall-clock second of ``AdvanceTo`` (the real-time factor, goal ≥ 5), and
  simulated seconds per CPU second of the process for the whole ``simulate`` call (less sensitive
  to other load on a shared machine);
* integrator steps per wall second and wall microseconds per step (the noise hold bounds the step
  by h, so the factor is about (steps per wall second) · h);
* the largest switch deviation |‖x_switch − x_i‖ − ε_i| seen (accuracy, goal ≤ 1e-6);
* the build time of the diagram (planner included; the navigation-function choice is cached).

``run(runs=3) -> dict`` with ``rows`` for ``srhc bench``; ``python benchmarks/bench_drake.py``
prints it (``--json PATH`` writes it).

Where the time goes (cProfile of one run, seeds 0-2): the integrator takes ≈ 1.08 RK3 steps per
noise hold (error control rarely shrinks a step below h; 3 derivative evaluations per step), so
the cost is the Python callbacks per hold. Measured on 2026-12-13 (2-core shared machine, same
session, medians of seeds 0-2): before — a Python plant (≈ 3.2 derivative calls per hold), a
command recomputed at every stage, three witness functions on two systems — ≈ 15 Python calls
per hold, 3.1 sim-s per wall s and per CPU s; after — plant in C++ (``AffineSystem``), one
merged witness per system, the command cached on x and plan and computed in one compiled call —
5.4 sim-s per wall s and per CPU s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time


def run(*, runs: int = 3, scenario: str = "paper_fig2", first_seed: int = 0) -> dict:
    from diagrams.navigation import build_navigation_diagram, simulate
    from srhc_drake.scenario import load_scenario

    sc = load_scenario(scenario)
    simulate(sc, first_seed, t_max=0.2)  # warm-up: numba and planner caches
    rtf, cpu, steps_per_s, us_per_step, dev, builds, sims = [], [], [], [], [], [], []
    for seed in range(first_seed, first_seed + runs):
        t0 = time.perf_counter()
        nav = build_navigation_diagram(sc)
        builds.append(time.perf_counter() - t0)
        c0 = time.process_time()
        r = simulate(sc, seed, nav=nav)
        cpu.append(r.sim_time / (time.process_time() - c0))
        rtf.append(r.real_time_factor)
        n = max(1, r.t.size - 1)  # logged samples: one per simulator step
        steps_per_s.append(n / r.wall_time)
        us_per_step.append(1e6 * r.wall_time / n)
        dev.append(r.max_switch_deviation)
        sims.append(r.sim_time)
    med = statistics.median
    return {
        "rows": [
            {
                "name": f"Drake diagram simulated s per wall s ({scenario}, default settings)",
                "value": med(rtf),
                "unit": "sim-s/s",
                "paper": None,
                "goal": 5.0,
                "better": "higher",
            },
            {
                "name": f"Drake diagram simulated s per CPU s ({scenario}, default settings)",
                "value": med(cpu),
                "unit": "sim-s/s",
                "paper": None,
                "goal": 5.0,
                "better": "higher",
            },
            {
                "name": "Drake diagram simulator steps per wall second",
                "value": med(steps_per_s),
                "unit": "1/s",
                "paper": None,
                "goal": None,
                "better": "higher",
            },
            {
                "name": "Drake diagram largest switch deviation |‖x − x_i‖ − ε_i|",
                "value": max(dev),
                "unit": "m",
                "paper": None,
                "goal": 1e-6,
                "better": "lower",
            },
        ],
        "real_time_factor": rtf,
        "sim_seconds_per_cpu_second": cpu,
        "us_per_step": us_per_step,
        "sim_seconds": sims,
        "build_seconds": builds,
        "noise_period": sc.simulation.noise_period,
        "accuracy": sc.simulation.accuracy,
        "runs": runs,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    r = run(runs=args.runs)
    for row in r["rows"]:
        print(f"{row['name']:<72} {row['value']:>10.4g} {row['unit']}")
    print(
        f"  per run: RTF {[round(v, 2) for v in r['real_time_factor']]}, "
        f"µs/step {[round(v) for v in r['us_per_step']]}, sim s {[round(v, 1) for v in r['sim_seconds']]}"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(r, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
