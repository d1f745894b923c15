"""Benchmark: scaling of Monte Carlo studies (issue 7).

* Speed-up from 1 to 2 local Dask workers: the same study (``paper_fig2``, ``exact``, ``runs``
  runs in chunks of ``chunk``, no per-run verdicts, no chunk store) through
  :func:`srhc_drake.analysis.studies.durable.run_durable_study` on a ``LocalCluster`` of 1 and of 2 worker processes
  (``threads_per_worker=1``, ``NUMBA_NUM_THREADS=1``); wall time of the study after a warm-up
  study on the same cluster (workers started, kernels loaded), median of ``repeats``; speed-up =
  median(1 worker) / median(2 workers), goal ≥ 1.7. The two results are checked to be equal.
* Ceiling and efficiency: on this machine two busy cores are each slower than one busy core
  (measured: a pure arithmetic loop 12–22 % slower, the engine 15–30 %, varying from minute to
  minute — the host's load, not ours), so no software gets 2×. Before each study the workers
  compute the same ``raw_chunks`` chunks outside Dask's tasks and without assembly — the one
  worker alone, then each of the two at once — and ceiling = 2·median(alone)/median(at once) is
  the speed-up of perfectly parallel work on the two cores at that time; scaling efficiency =
  speed-up / ceiling (goal 0.95) is what the study's own overheads leave of it. The client
  (Dask's scheduler and client, writing chunk files, assembling) shares the cores with the
  workers, so the workers reduce each chunk to its digest and the client assembles the digests as
  they arrive (:class:`srhc_drake.analysis.studies.montecarlo.StudyAssembler`); the engine seconds summed over the
  chunks are reported for 1 and 2 workers. The machine's load average is recorded beside it.
* Peak resident memory of a ``big``-run study (default 10⁶) streamed to a chunk store: a fresh
  Python subprocess runs the study (a one-domain plan, so that every run's segments fall in the
  domain whose segments the assembly gathers) and reports ``getrusage(RUSAGE_SELF).ru_maxrss``;
  goal ≤ 1 GiB. The baseline (the same process after importing everything, before the study) is
  reported beside it.

``run(runs=..., chunk=..., repeats=..., big=...) -> dict`` (``rows`` for ``srhc bench``);
``python benchmarks/bench_scaling.py [--runs N] [--big N] [--json PATH]`` prints the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time

_MEMORY_SCRIPT = textwrap.dedent(
    """
    import json, resource, sys, time
    from srhc_drake.analysis.studies import durable as st
    from srhc_drake.analysis.studies.plan_file import load_plan
    from srhc_drake.analysis.studies import montecarlo as mc  # noqa: F401
    from srhc_drake.scenario import scenario_from_yaml
    from srhc_drake.engine.api import simulate_batch  # noqa: F401
    runs, chunk, out, plan_path = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4]
    sc = scenario_from_yaml('''
    name: one_domain
    n: 2
    workspace: {center: [0.0, 0.0], radius: 10.0}
    start: [-0.6, 0.0]
    goal: [0.0, 0.0]
    goal_tolerance: 0.1
    diffusion: {kind: scalar, scale: 1.0}
    ''')
    plan = load_plan(plan_path, sc)
    st.run_durable_study(sc, plan, "exact", runs=100, chunk=100, out=out + "/warm", verdicts=False)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    s = st.run_durable_study(sc, plan, "exact", runs=runs, chunk=chunk, out=out + "/big",
                             verdicts=False, fan=0)
    print(json.dumps({"seconds": time.perf_counter() - t0, "runs": s.runs,
                      "successes": s.successes, "baseline_kib": base,
                      "peak_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
    """
)


def _warm_worker() -> None:
    import srhc_drake.analysis.studies.montecarlo  # noqa: F401
    import srhc_drake.planning.plan_selection  # noqa: F401
    from srhc_drake.engine.api import make_domain, simulate_batch

    simulate_batch([make_domain((0.0, 0.0), 1.0, 0.1)], (0.5, 0.0), n_paths=2)


def _raw_chunks(ctx, ranges) -> float:
    """Wall seconds of computing ``ranges`` in this process (a worker, outside any Dask task)."""
    from srhc_drake.analysis.studies import executors
    from srhc_drake.analysis.studies import montecarlo as mc

    executors.limit_numba_threads()
    t0 = time.perf_counter()
    for first, count in ranges:
        mc.compute_chunk(ctx, first, count)
    return time.perf_counter() - t0


def _speedup(runs: int, chunk: int, repeats: int, seed: int, raw_chunks: int = 6) -> dict:
    from srhc_drake.analysis.studies import chunk_store as cs
    from srhc_drake.analysis.studies import durable as st
    from srhc_drake.analysis.studies import executors
    from srhc_drake.analysis.studies import montecarlo as mc
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    plan = plan_scenario(sc)
    kw = dict(runs=runs, chunk=chunk, seed=seed, verdicts=False)
    ctx = mc.prepare_study(sc, plan, "exact", runs=runs, seed=seed, verdicts=False)
    raw_ranges = cs.chunk_ranges(0, min(runs, raw_chunks * chunk), chunk)
    times, raw, engine, stats = {}, {}, {}, {}
    load = [os.getloadavg()[0]]
    for workers in (1, 2):
        with executors.DaskExecutor(workers=workers) as ex:
            ex.client.run(_warm_worker)  # every worker: modules imported, kernels loaded
            st.run_durable_study(
                sc, plan, "exact", executor=ex, **(kw | dict(runs=4 * workers, chunk=1))
            )
            ts, rs, es = [], [], []
            for _ in range(repeats):
                # the ceiling: every worker computes the same chunks at once, outside Dask's
                # tasks and without the assembly (the slowest worker's wall seconds)
                rs.append(max(ex.client.run(_raw_chunks, ctx, raw_ranges).values()))
                t0 = time.perf_counter()
                s = st.run_durable_study(sc, plan, "exact", executor=ex, **kw)
                ts.append(time.perf_counter() - t0)
                es.append(s.engine_seconds)
            times[workers], raw[workers], engine[workers] = ts, rs, es
            d = s.to_dict()
            stats[workers] = json.dumps(
                {k: v for k, v in d.items() if k not in ("wall_seconds", "engine_seconds")},
                sort_keys=True,
            )
    load.append(os.getloadavg()[0])
    m1, m2 = statistics.median(times[1]), statistics.median(times[2])
    r1, r2 = statistics.median(raw[1]), statistics.median(raw[2])
    ceiling = 2 * r1 / r2
    return {
        "runs": runs,
        "chunk": chunk,
        "seconds_1_worker": times[1],
        "seconds_2_workers": times[2],
        "median_1_worker": m1,
        "median_2_workers": m2,
        "speedup": m1 / m2,
        # the same chunks computed by one worker alone and by each of two workers at once
        "raw_chunks": len(raw_ranges),
        "raw_seconds_1_worker": raw[1],
        "raw_seconds_2_workers": raw[2],
        "ceiling": ceiling,
        "efficiency": (m1 / m2) / ceiling,
        # engine seconds summed over the chunks: > 1 worker's when the two cores slow each other
        "engine_seconds_1_worker": engine[1],
        "engine_seconds_2_workers": engine[2],
        "results_equal": stats[1] == stats[2],
        "cpu_count": os.cpu_count(),
        # other processes' load during the measurement (1-minute load average before and after)
        "load_average": load,
    }


def _memory(big: int, chunk: int) -> dict:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with tempfile.TemporaryDirectory() as tmp:
        plan = os.path.join(tmp, "plan.json")
        with open(plan, "w") as f:
            json.dump({"k": 1, "domains": [{"center": [0.0, 0.0], "R": 1.0, "eps": 0.1}]}, f)
        r = subprocess.run(
            [sys.executable, "-c", _MEMORY_SCRIPT, str(big), str(chunk), tmp, plan],
            capture_output=True,
            text=True,
            cwd=root,
        )
        if r.returncode != 0:
            raise RuntimeError(r.stderr.strip().splitlines()[-1] if r.stderr else "failed")
        out = json.loads(r.stdout.strip().splitlines()[-1])
        chunks = len(os.listdir(os.path.join(tmp, "big"))) - 2  # manifest, study.json
    out.update(
        peak_mib=out["peak_kib"] / 1024,
        baseline_mib=out["baseline_kib"] / 1024,
        chunks=chunks,
        runs_per_second=out["runs"] / out["seconds"],
    )
    return out


def run(
    runs: int = 48000, chunk: int = 2000, repeats: int = 3, big: int = 1_000_000, seed: int = 0
) -> dict:
    sp = _speedup(runs, chunk, repeats, seed)
    mem = _memory(big, max(chunk, big // 50))
    return {
        "rows": [
            {
                "name": "speed-up 1 → 2 local Dask workers (same study, medians)",
                "value": sp["speedup"],
                "unit": "×",
                "paper": None,
                "goal": 1.7,
                "better": "higher",
            },
            {
                "name": "ceiling: the same chunks on 1 vs 2 busy cores, no Dask, no assembly",
                "value": sp["ceiling"],
                "unit": "×",
                "paper": None,
                "goal": None,
                "better": "higher",
            },
            {
                "name": "scaling efficiency: speed-up / ceiling",
                "value": sp["efficiency"],
                "unit": "",
                "paper": None,
                "goal": 0.95,
                "better": "higher",
            },
            {
                "name": f"study wall time, 1 worker ({runs} runs)",
                "value": sp["median_1_worker"],
                "unit": "s",
                "paper": None,
                "goal": None,
                "better": "lower",
            },
            {
                "name": f"study wall time, 2 workers ({runs} runs)",
                "value": sp["median_2_workers"],
                "unit": "s",
                "paper": None,
                "goal": None,
                "better": "lower",
            },
            {
                "name": f"peak resident memory, {big:.0e}-run streamed study",
                "value": mem["peak_mib"],
                "unit": "MiB",
                "paper": None,
                "goal": 1024.0,
                "better": "lower",
            },
        ],
        "speedup": sp,
        "memory": mem,
    }


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=48000)
    ap.add_argument("--chunk", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--big", type=int, default=1_000_000)
    ap.add_argument("--json", metavar="PATH")
    a = ap.parse_args()
    res = run(runs=a.runs, chunk=a.chunk, repeats=a.repeats, big=a.big)
    print(json.dumps(res, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
