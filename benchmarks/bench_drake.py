"""Benchmark: speed of the Drake navigation diagram (diagrams/builder.py) on ``paper_fig2``.

One run = :func:`srhc_drake.diagrams.builder.simulate` of ``paper_fig2`` with the default settings (exact
controller, receding-horizon planner system, RK3 with ``context.SetAccuracy(1e-8)``, white noise
held for h = ``simulation.noise_period`` = 1 ms, no Meshcat), to the goal. Figures, medians over
``runs`` seeds:

* simulated seconds per wall-clock second of ``AdvanceTo`` plus reading the logs (the real-time
  factor, ``SimulationResult.real_time_factor``, goal ≥ 5), and
  simulated seconds per CPU second of the process for the whole ``simulate`` call (less sensitive
  to other load on a shared machine);
* simulator steps (logged samples) per wall second and wall microseconds per step (the noise
  hold bounds the step by h, so the factor is about (steps per wall second) · h);
* the largest switch deviation |‖x_switch − x_i‖ − ε_i| seen (accuracy, goal ≤ 1e-6);
* the build time of the diagram (planner included; the navigation-function choice is cached).

``run(runs=3) -> dict`` with ``rows`` for ``srhc bench``; ``python benchmarks/bench_drake.py``
prints it (``--json PATH`` writes it).

Where the time goes (cProfile and call counts of one run, seeds 0-2): the integrator takes
≈ 1.08 RK3 steps per noise hold h (error control rarely shrinks a step below h; 3 derivative
evaluations per step), so the cost is the number of Python callbacks per hold, each ≈ 5 µs of
pybind11 dispatch on top of its body. Measured on 2026-12-13 (2-core shared machine, the same
session, medians of 3 × seeds 0-2):

* before: Python plant (3.2 derivative calls per hold), the command recomputed on every
  evaluation and once more for the u logger, three witness functions on two systems ≈ 15 Python
  calls per hold: 3.1 sim-s per wall s, 3.1 per CPU s;
* after: plant in C++ (``AffineSystem``), command cached on x and plan and computed in one
  compiled call, one merged witness per system, u evaluated after the run instead of logged
  ≈ 8 calls per hold (3.2 command, 3 witness, 2 ``DoGetWitnessFunctions``): 6.2 sim-s per wall s
  (6.0-7.6 over the seeds), 6.1 per CPU s. Markov strings bit-identical.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time


def run(*, runs: int = 3, scenario: str = "paper_fig2", first_seed: int = 0) -> dict:
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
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
