"""Benchmark: the batch engine with the time-penalised law (issue 17, docs/time_penalty.md).

Measures, in one process and alternating the laws batch by batch (A/B: the same host load for
both), path-steps per CPU-second of the exact law with q = 0 (today's law) and with a time
penalty q (the law table of :func:`srhc_drake.exitlaw.time_penalty.penalised_table`, elementary in 3-D),
in one annulus (ε = 0.25, R = 3, σ = I, x0 at r = 1) in 2-D and 3-D, and of the bounded law with
q (M = 5); medians of ``repeats`` batches of ``paths`` paths (compilation excluded). Goal: ≥ 10⁷
path-steps per second per core for the law with q, reported beside the ratio to q = 0 measured in
the same run. And, on ``paper_fig2`` with q = 3 and ``runs`` runs, the accuracy: per domain
the mean of qτ + ∫½uᵀa⁻¹u dt against the mean of −log ψ(x_entry) (generalised Fleming identity;
goal: every domain within 2 %), outer exits and the mean arrival time.

``run(**sizes) -> dict`` for ``srhc bench``; ``python benchmarks/bench_time_penalty.py`` prints it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from srhc_drake.engine.api import make_domain, simulate_batch, simulate_scenario
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.scenario import load_scenario

LAWS = (("exact", 0.0), ("exact", "q"), ("bounded", "q"))


def _ab(paths: int, repeats: int, seed: int, n: int, q: float) -> dict:
    dom = [make_domain(np.zeros(n), 3.0, 0.25)]
    x0 = np.zeros(n)
    x0[0] = 1.0
    laws = [(v, q if qq == "q" else 0.0) for v, qq in LAWS]
    rates = {law: [] for law in laws}
    for v, qq in laws:  # compile / load the cache, build the tables
        simulate_batch(dom, x0, n_paths=16, seed=seed, variant=v, M=5.0, time_penalty=qq)
    for k in range(repeats):
        for v, qq in laws:
            c0 = time.process_time()
            res = simulate_batch(
                dom, x0, n_paths=paths, seed=seed + k, variant=v, M=5.0, time_penalty=qq
            )
            rates[(v, qq)].append(int(res.n_steps.sum()) / (time.process_time() - c0))
    med = {law: statistics.median(r) for law, r in rates.items()}
    base = med[("exact", 0.0)]
    return {
        "n": n,
        "q": q,
        "paths": paths,
        "path_steps_per_cpu_s": {f"{v} q={qq:g}": m for (v, qq), m in med.items()},
        "ratio_to_q0": {f"{v} q={qq:g}": m / base for (v, qq), m in med.items()},
    }


def _fleming(runs: int, seed: int, q: float) -> dict:
    from srhc_drake.planning.plan_selection import plan_scenario

    sc = load_scenario("paper_fig2").with_time_penalty(q)
    plan = plan_scenario(sc)
    t0 = time.perf_counter()
    res = simulate_scenario(sc, plan, runs, seed)
    wall = time.perf_counter() - t0
    s = sc.isotropic_scale()
    valid = res.valid() & (res.seg_exit == 0)
    rel, rel_cv = [], []
    for k, d in enumerate(plan.domains):
        m = valid & (res.seg_domain == k)
        x = res.seg_x_entry[m]
        cost = q * (res.seg_t_exit[m] - res.seg_t_entry[m]) + res.seg_energy[m]
        J = ep.cost_to_go(x, d.center, d.eps, d.R, q=q, s=s)
        rel.append(float(cost.mean() / J.mean() - 1))
        # with the zero-mean martingale Σ ∇log ψ·σΔW added: the same mean, ~10× smaller SE
        rel_cv.append(float((cost + res.seg_martingale[m]).mean() / J.mean() - 1))
    return {
        "runs": runs,
        "q": q,
        "wall_seconds": wall,
        "relative_error_per_domain": rel,
        "max_abs_relative_error": max(abs(r) for r in rel),
        "relative_error_per_domain_control_variate": rel_cv,
        "max_abs_relative_error_control_variate": max(abs(r) for r in rel_cv),
        "outer_exits": int(res.outer.sum()),
        "mean_arrival": float(np.nanmean(res.arrival_time)),
    }


def run(paths: int = 4000, repeats: int = 5, runs: int = 10_000, seed: int = 0, q: float = 3.0):
    rows, details = [], {}
    for n in (2, 3):
        d = _ab(paths, repeats, seed, n, q)
        details[f"n{n}"] = d
        for name, v in d["path_steps_per_cpu_s"].items():
            goal = 1e7 if name != "exact q=0" else None
            rows.append(
                dict(
                    name=f"path-steps per CPU second, {name}, n={n}",
                    value=v,
                    unit="1/s",
                    paper=None,
                    goal=goal,
                    better="higher",
                )
            )
        for name, v in d["ratio_to_q0"].items():
            if name != "exact q=0":
                rows.append(
                    dict(
                        name=f"  ratio {name} / exact q=0 (same run, A/B), n={n}",
                        value=v,
                        unit="",
                        paper=None,
                        goal=None,
                        better="higher",
                    )
                )
    f = _fleming(runs, seed, q)
    details["paper_fig2"] = f
    rows += [
        dict(
            name=f"paper_fig2 q={q:g}: max per-domain |E[qτ+energy]/(−log ψ) − 1| ({runs} runs)",
            value=f["max_abs_relative_error"],
            unit="",
            paper=None,
            goal=0.02,
            better="lower",
        ),
        dict(
            name=f"paper_fig2 q={q:g}: same, control-variate estimate ({runs} runs)",
            value=f["max_abs_relative_error_control_variate"],
            unit="",
            paper=None,
            goal=0.02,
            better="lower",
        ),
        dict(
            name=f"paper_fig2 q={q:g}: outer exits ({runs} runs)",
            value=f["outer_exits"],
            unit="",
            paper=None,
            goal=0,
            better="lower",
        ),
        dict(
            name=f"paper_fig2 q={q:g}: mean arrival ({runs} runs)",
            value=f["mean_arrival"],
            unit="s",
            paper=None,
            goal=2.0,
            better="lower",
        ),
    ]
    return {"rows": rows, **details}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", type=int, default=4000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--json")
    a = ap.parse_args()
    out = run(paths=a.paths, repeats=a.repeats, runs=a.runs)
    for r in out["rows"]:
        print(f"{r['name']:<78} {r['value']:.4g} {r['unit']}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=2)
