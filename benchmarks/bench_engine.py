"""Benchmark: the batch Monte Carlo engine (:mod:`srhc_drake.engine.api`).

Measures, on this machine (numba threads = cores):

* **throughput** — path-steps per second of the exact law in one annulus (ε = 0.25, R = 3, σ = I,
  x0 at r = 1), in 2-D and in 3-D, ``paths`` paths, median of ``repeats`` batches (compilation
  excluded: one warm-up call first). Reported per CPU-second (``time.process_time`` over all
  threads: what one core delivers, whatever else shares the machine; the row "path-steps per
  second per core (exact, n=2)"), per second of wall time, and per core as wall figure / threads
  (which drops when other processes take the cores); and on one thread with the other cores idle
  (numba set to one thread, half the paths). Goal: ≥ 1·10⁷ path-steps per second per core
  (issue 2). On this shared host a core is slower while the other is busy too: the row
  "machine: …" times a chain of dependent square roots in registers (no memory, nothing shared)
  on one thread and on every core at once and gives the ratio of the speeds.
* **paper_fig2** — ``runs`` runs of the exact law on the paper's Section V example (plan from
  :func:`srhc_drake.planning.plan_selection.plan_scenario`), median wall time of ``repeats`` studies (goal ≤ 20 s for
  10⁴ runs, issue 5), with the accuracy figure from the same runs: per domain k, the mean energy
  ∫ ½ uᵀ a⁻¹ u dt integrated along the simulated paths against the mean of Fleming's
  I_k(x_entry) = −log g_k(x_entry) (paper (9)–(11)) over the same entries, relative error and its
  SE (paired differences), pooled over the ``repeats`` studies (with 10⁴ runs the SE per domain
  is ~1–1.6 %, so the plain figure of one study is mostly noise: its largest |relative error| is
  also given in SEs); the largest |relative error| over the domains must be ≤ 2 %. The same
  with the martingale control variate (energy + Σ ∇log g·σΔW, zero mean; see
  :class:`srhc_drake.engine.api.BatchResult`), whose SE is ~10× smaller and so resolves the scheme's
  bias. Outer exits, time-outs, the smallest clearance and the mean arrival time are reported too.

``run(**sizes) -> dict``: ``rows`` (name, value, unit, goal, better) for ``srhc bench`` and the
details. ``python benchmarks/bench_engine.py [--runs N] [--repeats K] [--json PATH]`` prints them.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numba
import numpy as np

from srhc_drake.engine.api import make_domain, simulate_batch, simulate_scenario
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.scenario import load_scenario


@numba.njit(error_model="numpy")
def _sqrt_chain(x, k):
    for _ in range(k):
        x = math.sqrt(x) + 3.0
    return x


@numba.njit(error_model="numpy", parallel=True)
def _sqrt_chains(out, k):
    for i in numba.prange(out.shape[0]):
        out[i] = _sqrt_chain(2.0 + i, k)


def _core_speed(repeats: int, k: int = 50_000_000) -> dict:
    """Seconds per link of a chain of dependent square roots (registers only, no memory), on one
    thread with the other cores idle and on every core at once: what the machine gives a core
    when all are busy (a shared host lowers the clock or shares the physical cores)."""
    threads = numba.get_num_threads()
    _sqrt_chains(np.empty(threads), 10)
    out = {}
    for busy in (1, threads):
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            _sqrt_chains(np.empty(busy), k)
            ts.append(time.perf_counter() - t0)
        out[busy] = statistics.median(ts) / k
    return {
        "ns_one_busy": out[1] * 1e9,
        "ns_all_busy": out[threads] * 1e9,
        "slowdown_all_busy": out[threads] / out[1],
        "threads": threads,
    }


def _throughput(paths: int, repeats: int, seed: int, n: int = 2, variant: str = "exact") -> dict:
    """Path-steps per second (module docstring), with numba's threads on every core and, apart,
    on one thread (the other cores idle)."""
    dom = [make_domain(np.zeros(n), 3.0, 0.25)]
    x0 = np.zeros(n)
    x0[0] = 1.0
    simulate_batch(dom, x0, n_paths=16, seed=seed, variant=variant)  # compile / load the cache
    walls, cpus, steps = [], [], []
    for k in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        res = simulate_batch(dom, x0, n_paths=paths, seed=seed + k, variant=variant)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        steps.append(int(res.n_steps.sum()))
    threads = numba.get_num_threads()
    per_wall = statistics.median(s / w for s, w in zip(steps, walls))
    per_cpu = statistics.median(s / c for s, c in zip(steps, cpus))
    one = []
    try:
        numba.set_num_threads(1)
        for k in range(repeats):
            t0 = time.perf_counter()
            res = simulate_batch(dom, x0, n_paths=paths // 2, seed=seed + k, variant=variant)
            one.append(int(res.n_steps.sum()) / (time.perf_counter() - t0))
    finally:
        numba.set_num_threads(threads)
    return {
        "path_steps_per_s_one_thread": statistics.median(one),
        "n": n,
        "variant": variant,
        "paths": paths,
        "threads": threads,
        "steps_per_path": statistics.median(s / paths for s in steps),
        "wall_seconds": statistics.median(walls),
        "path_steps_per_s": per_wall,
        "path_steps_per_s_per_core": per_wall / threads,
        "path_steps_per_cpu_s": per_cpu,
    }


def _plan(scenario):
    try:
        from srhc_drake.planning.plan_selection import plan_scenario
    except ImportError:  # pragma: no cover - before the planner existed
        return _hand_chain(scenario), "hand-made chain"
    return plan_scenario(scenario).domains, "domains.plan_scenario"


def _hand_chain(scenario):  # pragma: no cover - fallback only
    wps = np.array([[-2.2, -3.4], [-1.2, -3.0], [-0.5, -2.0], [-0.2, -1.0], [0.0, 0.0]])
    return [
        make_domain(w, 1.6, 0.25 if i < len(wps) - 1 else scenario.goal_tolerance)
        for i, w in enumerate(wps)
    ]


def per_domain_accuracy(res, domains) -> list[dict]:
    """Per domain: mean energy vs mean I(x_entry) over the segments run in it (module docstring);
    ``res`` is one BatchResult or a list of them (pooled)."""
    parts = res if isinstance(res, list | tuple) else [res]
    out = []
    for k, d in enumerate(domains):
        sel = []
        for r in parts:
            m = r.valid() & (r.seg_domain == k) & (r.seg_exit == 0)
            sel.append((r.seg_x_entry[m], r.seg_energy[m], r.seg_martingale[m]))
        xe, e, mg = (np.concatenate([s_[j] for s_ in sel]) for j in range(3))
        if e.size < 2:
            continue
        I = ep.cost_to_go(xe, d.center, d.eps, d.R)
        diff, cv = e - I, e + mg - I
        n = diff.size
        out.append(
            {
                "domain": k,
                "segments": int(n),
                "energy_mean": float(e.mean()),
                "I_mean": float(I.mean()),
                "relative_error": float(diff.mean() / I.mean()),
                "relative_se": float(diff.std(ddof=1) / math.sqrt(n) / I.mean()),
                "cv_relative_error": float(cv.mean() / I.mean()),
                "cv_relative_se": float(cv.std(ddof=1) / math.sqrt(n) / I.mean()),
            }
        )
    return out


def _fig2(runs: int, repeats: int, seed: int) -> dict:
    sc = load_scenario("paper_fig2")
    domains, source = _plan(sc)
    simulate_scenario(sc, domains, 16, seed=seed)  # compile / load the cache
    walls, cpus, results = [], [], []
    for k in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        res = simulate_scenario(sc, domains, runs, seed=seed + k, variant="exact")
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        results.append(res)
    acc = per_domain_accuracy(results, domains)  # all repeats pooled
    worst = max(abs(a["relative_error"]) for a in acc)
    worst_z = max(abs(a["relative_error"]) / a["relative_se"] for a in acc)
    worst_cv = max(abs(a["cv_relative_error"]) for a in acc)
    return {
        "runs": runs,
        "domains": len(domains),
        "plan": source,
        "wall_seconds": statistics.median(walls),
        "wall_seconds_all": walls,
        "cpu_seconds": statistics.median(cpus),
        "threads": numba.get_num_threads(),
        "path_steps": int(res.n_steps.sum()),
        "goal": int(res.goal.sum()),
        "outer_exits": int(res.outer.sum()),
        "timeouts": int(res.timeout.sum()),
        "min_clearance": float(np.min(res.min_clearance)),
        "arrival_time_mean": float(np.nanmean(res.arrival_time)),
        "energy_mean": float(res.energy.mean()),
        "per_domain": acc,
        "max_abs_relative_error": worst,
        "max_abs_relative_error_in_se": worst_z,
        "accuracy_runs": runs * repeats,
        "max_abs_cv_relative_error": worst_cv,
        "accuracy_holds": bool(worst <= 0.02),
    }


def run(paths: int = 20_000, runs: int = 10_000, repeats: int = 3, seed: int = 0) -> dict:
    tp = _throughput(paths, repeats, seed)
    tp3 = _throughput(paths, repeats, seed, n=3)
    f2 = _fig2(runs, repeats, seed)
    core = _core_speed(repeats)
    rows = [
        {
            "name": "path-steps per second per core, all cores busy (exact, n=2)",
            "value": tp["path_steps_per_cpu_s"],
            "unit": "1/s",
            "goal": 1e7,
            "better": "higher",
        },
        {
            "name": "path-steps per second per core, all cores busy (exact, n=3)",
            "value": tp3["path_steps_per_cpu_s"],
            "unit": "1/s",
            "goal": 1e7,
            "better": "higher",
        },
        {
            "name": "path-steps per second, one thread, other cores idle (exact, n=2)",
            "value": tp["path_steps_per_s_one_thread"],
            "unit": "1/s",
            "goal": 1e7,
            "better": "higher",
        },
        {
            "name": "path-steps per second, one thread, other cores idle (exact, n=3)",
            "value": tp3["path_steps_per_s_one_thread"],
            "unit": "1/s",
            "goal": 1e7,
            "better": "higher",
        },
        {
            "name": "machine: a core's speed with all cores busy / with one busy (register-only "
            "sqrt chain)",
            "value": 1.0 / core["slowdown_all_busy"],
            "unit": "",
            "better": "higher",
        },
        {
            "name": "engine path-steps/s (wall, all cores, exact, n=2)",
            "value": tp["path_steps_per_s"],
            "unit": "1/s",
            "better": "higher",
        },
        {
            "name": "engine path-steps/s per core (wall / threads, exact, n=2)",
            "value": tp["path_steps_per_s_per_core"],
            "unit": "1/s",
            "goal": 1e7,
            "better": "higher",
        },
        {
            "name": f"paper_fig2: {runs} runs, exact law (wall)",
            "value": f2["wall_seconds"],
            "unit": "s",
            "goal": 20.0 * runs / 10_000,
            "better": "lower",
        },
        {
            "name": f"paper_fig2: {runs} runs, exact law (CPU, all threads)",
            "value": f2["cpu_seconds"],
            "unit": "s",
            "better": "lower",
        },
        {
            "name": "paper_fig2: max per-domain |energy/I − 1|",
            "value": f2["max_abs_relative_error"],
            "unit": "",
            "goal": 0.02,
            "better": "lower",
        },
        {
            "name": "paper_fig2: max per-domain |energy/I − 1| in SE",
            "value": f2["max_abs_relative_error_in_se"],
            "unit": "SE",
            "better": "lower",
        },
        {
            "name": "paper_fig2: same, control-variate estimate",
            "value": f2["max_abs_cv_relative_error"],
            "unit": "",
            "goal": 0.02,
            "better": "lower",
        },
        {
            "name": "paper_fig2: outer exits",
            "value": f2["outer_exits"],
            "unit": "",
            "goal": 0,
            "better": "lower",
        },
    ]
    return {
        "rows": rows,
        "throughput": tp,
        "throughput_3d": tp3,
        "paper_fig2": f2,
        "core_speed": core,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--paths", type=int, default=20_000)
    p.add_argument("--runs", type=int, default=10_000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", metavar="PATH")
    a = p.parse_args()
    out = run(paths=a.paths, runs=a.runs, repeats=a.repeats, seed=a.seed)
    for r in out["rows"]:
        print(f"{r['name']:<50} {r['value']:>14.6g} {r['unit']:<4} goal {r.get('goal', '')}")
    print("per domain (relative error ± SE; control variate ± SE):")
    for d in out["paper_fig2"]["per_domain"]:
        print(
            f"  D{d['domain']}: E {d['energy_mean']:.4f}  I {d['I_mean']:.4f}  "
            f"{d['relative_error']:+.2%} ± {d['relative_se']:.2%}   "
            f"{d['cv_relative_error']:+.3%} ± {d['cv_relative_se']:.3%}"
        )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
