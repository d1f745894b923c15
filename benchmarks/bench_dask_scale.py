"""Benchmark: plain Monte Carlo of the sampled-data design at scale on Dask (issue 24, item 3).

``paper_fig2`` at ``rate`` Hz (default 100), u_max = 10 (:func:`srhc_drake.sampled.design
.design_for_rate`), real obstacles grown by ``grow`` (default 0):

* single-process throughput: ``single`` paths through
  :func:`srhc_drake.engine.sampled.simulate_design` in this process with one numba thread
  (paths per wall second and per CPU second of one core), after a warm-up call;
* the study: ``runs`` paths in chunks of ``chunk`` (≥ 10⁵ per task) on a ``LocalCluster`` of
  ``workers`` processes (one thread each, ``NUMBA_NUM_THREADS=1``) through
  :func:`srhc_drake.analysis.studies.sampled_scale.run_scale_study`, streamed to a chunk store in
  a temporary directory: its wall time, paths per engine-second and per CPU-second of a worker
  (the per-core throughput, to compare with the single-process figures; goal within 20 %; on a
  host shared with other users the CPU-second figure is the one that does not measure their
  load), the wall
  throughput per worker, and the peak resident memory of each worker (``ru_maxrss``, goal
  ≤ 1 GiB); the host's load average beside it (2 cores shared with other users: the wall
  figures depend on it);
* the collision count, its Clopper–Pearson interval and the arrival time.

``run(runs=..., chunk=..., workers=..., single=..., grow=..., rate=...) -> dict``;
``python benchmarks/bench_dask_scale.py [--runs N] [--chunk N] [--workers N] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time


def _design(rate: float):
    from srhc_drake.sampled.design import design_for_rate
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    return sc, design_for_rate(sc, rate, 10.0)


def run(
    runs: int = 400_000,
    chunk: int = 100_000,
    workers: int = 2,
    single: int = 20_000,
    grow: float = 0.0,
    rate: float = 100.0,
    seed: int = 0,
) -> dict:
    import numba

    from srhc_drake.analysis.studies.sampled_scale import run_scale_study
    from srhc_drake.engine.sampled import simulate_design

    sc, d = _design(rate)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        simulate_design(sc, d, 200, seed + 1)
        c0 = time.process_time()
        r = simulate_design(sc, d, single, seed + 1)
        single_cpu = single / (time.process_time() - c0)
        single_rate = single / r.wall_seconds
    finally:
        numba.set_num_threads(threads)
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_scale_study(
            sc,
            d,
            runs=runs,
            chunk=chunk,
            seed=seed,
            obstacle_grow=grow,
            out=os.path.join(tmp, "study"),
            workers=workers,
        )
        wall = time.perf_counter() - t0
    per_core = res["paths_per_engine_second"]
    return {
        "rate_hz": rate,
        "grow": grow,
        "runs": runs,
        "chunk": chunk,
        "workers": workers,
        "single_process_paths_per_s": single_rate,
        "dask_paths_per_engine_s": per_core,
        "per_core_ratio": per_core / single_rate,
        "single_process_paths_per_cpu_s": single_cpu,
        "dask_paths_per_cpu_s": res["paths_per_cpu_second"],
        "per_core_cpu_ratio": res["paths_per_cpu_second"] / single_cpu,
        "dask_wall_s": wall,
        "dask_paths_per_wall_s_per_worker": runs / wall / workers,
        "peak_rss_per_worker_MiB": res["peak_rss_per_worker_bytes"] / 2**20,
        "collisions": res["collisions"],
        "collision_ci": res["collision_ci"],
        "collision_upper": res["collision_upper"],
        "arrival_mean": res["arrival_time"]["mean"],
        "timeouts": res["timeouts"],
        "load_average_before": load0,
        "load_average_after": os.getloadavg(),
        "rows": [
            {"name": "single process, paths per CPU-second", "value": single_cpu, "unit": "1/s"},
            {
                "name": "Dask worker, paths per CPU-second",
                "value": res["paths_per_cpu_second"],
                "unit": "1/s",
            },
            {
                "name": "Dask/single per CPU-second",
                "value": res["paths_per_cpu_second"] / single_cpu,
                "unit": "ratio",
                "goal": 0.8,
                "better": "higher",
            },
            {"name": "Dask wall time", "value": wall, "unit": "s"},
            {
                "name": "peak RSS per worker",
                "value": res["peak_rss_per_worker_bytes"] / 2**20,
                "unit": "MiB",
                "goal": 1024,
                "better": "lower",
            },
        ],
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=400_000)
    ap.add_argument("--chunk", type=int, default=100_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--single", type=int, default=20_000)
    ap.add_argument("--grow", type=float, default=0.0)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    out = run(
        runs=a.runs, chunk=a.chunk, workers=a.workers, single=a.single, grow=a.grow, rate=a.rate
    )
    print(json.dumps({k: v for k, v in out.items() if k != "rows"}, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
