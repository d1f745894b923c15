"""Agreement of the two simulators: the Drake diagram against the batch Monte Carlo engine.

The Drake diagram (:mod:`diagrams.navigation`: held white noise, RK3 with error control,
witness-isolated switches, the Itô plant) and the batch engine (:mod:`srhc_drake.engine`:
Euler–Maruyama/Heun with a state-dependent step and Brownian-bridge crossing detection) simulate
the same switched SDE (paper (1), (4)) with the same control laws (:mod:`srhc_drake.exit_problem`)
over the same domains. Their run statistics must therefore agree in distribution. For each
statistic X (arrival time at the goal ball, number of switches, and — reported, not part of the
verdict — the control energy) this module compares the Drake sample (size n₁) with the batch
sample (size n₂) by

* the two-sample Kolmogorov–Smirnov test (``scipy.stats.ks_2samp``, exact/asymptotic p-value):
  agreement requires p > ``alpha`` (0.01);
* the difference of means in standard errors, z = (x̄₁ − x̄₂) / √(s₁²/n₁ + s₂²/n₂): agreement
  requires |z| ≤ 3.

A statistic that is constant in both samples (every run traverses every domain, so the number of
switches equals the number of domains) agrees when the constants are equal; the record says so.

Known difference, modelled: the Drake diagram detects first passages on a path that is smooth
between noise samples (held noise, period h), so it sees an ε-sphere late, like a discretely
monitored barrier; to first order the sphere is shrunk by 0.5826 σ √h (Broadie, Glasserman & Kou
1997). :func:`discrete_monitoring_model` runs the batch engine on such shrunk spheres: an
independent prediction of the Drake means, reported beside the verdict.

Plans: the batch engine runs over ``plan_scenario(scenario).domains``; the Drake diagram uses its
receding-horizon planner system, which on the nominal flow reproduces that plan exactly (same seed,
:mod:`srhc_drake.domains`) — the study checks it per run (``drake_plan_identical``).

``agreement_study(...)`` returns a JSON-ready dict; ``python -m analysis.agreement --out PATH``
writes it. Drake runs are spread over ``workers`` processes (seeds 0 … n₁ − 1, one Drake
``RandomGenerator(seed)`` each); the batch engine uses ``batch_seed``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

from srhc_drake.errors import InputError

__all__ = ["compare_samples", "drake_samples", "batch_samples", "agreement_study"]

ALPHA = 0.01
Z_MAX = 3.0


def compare_samples(a, b, *, alpha: float = ALPHA, z_max: float = Z_MAX) -> dict:
    """KS test and difference of means (in standard errors) of two samples (module docstring)."""
    from scipy.stats import ks_2samp

    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 2 or b.size < 2:
        raise InputError("samples", "each sample needs at least two finite values")
    ma, mb = float(a.mean()), float(b.mean())
    va, vb = float(a.var(ddof=1)), float(b.var(ddof=1))
    se = math.sqrt(va / a.size + vb / b.size)
    out = {
        "n_drake": int(a.size),
        "n_batch": int(b.size),
        "mean_drake": ma,
        "mean_batch": mb,
        "sd_drake": math.sqrt(va),
        "sd_batch": math.sqrt(vb),
        "se_difference": se,
    }
    if va == 0.0 and vb == 0.0:
        out.update(constant=True, ks_statistic=float(ma != mb), ks_pvalue=float(ma == mb))
        out.update(z=0.0 if ma == mb else math.inf, agrees=ma == mb)
        return out
    ks = ks_2samp(a, b)
    z = (ma - mb) / se if se > 0 else 0.0
    out.update(
        constant=False,
        ks_statistic=float(ks.statistic),
        ks_pvalue=float(ks.pvalue),
        z=float(z),
        agrees=bool(ks.pvalue > alpha and abs(z) <= z_max),
    )
    return out


# ------------------------------------------------------------------------- Drake side
def _drake_chunk(args) -> list[dict]:
    scenario_ref, seeds, controller, plan_domains, t_max, noise_period = args
    from diagrams.navigation import build_navigation_diagram, simulate
    from srhc_drake.scenario import load_scenario

    scenario = load_scenario(scenario_ref) if isinstance(scenario_ref, str) else scenario_ref
    nav = build_navigation_diagram(
        scenario, controller=controller, plan=plan_domains, noise_period=noise_period
    )
    out = []
    for seed in seeds:
        r = simulate(scenario, int(seed), nav=nav, t_max=t_max)
        ms = r.markov
        doms = [(tuple(np.round(s.center, 12)), s.eps, s.R) for s in ms.segments]
        out.append(
            {
                "seed": int(seed),
                "termination": ms.termination,
                "arrival_time": float(ms.arrival_time),
                "switches": int(ms.switches),
                "energy": float(ms.energy),
                "max_switch_deviation": float(r.max_switch_deviation),
                "sim_seconds": float(r.sim_time),
                "wall_seconds": float(r.wall_time),
                "domains": doms,
            }
        )
    return out


def drake_samples(
    scenario,
    n_runs: int,
    *,
    controller: str | None = None,
    plan=None,
    workers: int = 1,
    t_max: float | None = None,
    noise_period: float | None = None,
    first_seed: int = 0,
) -> list[dict]:
    """``n_runs`` seeded Drake runs (seeds ``first_seed`` …), spread over ``workers`` processes.

    ``scenario``: a Scenario or a shipped name / path (passed to the workers as such).
    ``plan``: a list of domains for a fixed plan, or None for the receding-horizon planner.
    """
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 1:
        raise InputError("n_runs", f"must be a positive integer, got {n_runs!r}")
    seeds = list(range(first_seed, first_seed + n_runs))
    doms = None if plan is None else list(getattr(plan, "domains", plan))
    workers = max(1, min(int(workers), n_runs))
    if workers == 1:
        return _drake_chunk((scenario, seeds, controller, doms, t_max, noise_period))
    chunks = [seeds[i::workers] for i in range(workers)]
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as ex:
        parts = list(
            ex.map(
                _drake_chunk,
                [(scenario, c, controller, doms, t_max, noise_period) for c in chunks],
            )
        )
    runs = [r for p in parts for r in p]
    return sorted(runs, key=lambda r: r["seed"])


# ------------------------------------------------------------------------- batch side
def batch_samples(scenario, plan, n_paths: int, seed: int, *, controller=None, t_max=None):
    """``n_paths`` batch-engine runs over ``plan``: arrays of arrival time, switches, energy,
    termination names, and the engine's wall time."""
    from srhc_drake.engine import TERMINATION_NAMES, simulate_scenario

    kw = {} if t_max is None else {"t_max": float(t_max)}
    res = simulate_scenario(scenario, plan, n_paths, seed, controller, **kw)
    valid = res.valid()
    switches = np.where(valid, res.seg_exit == 0, False).sum(axis=1)
    return {
        "arrival_time": res.arrival_time,
        "switches": switches.astype(float),
        "energy": res.energy,
        "termination": np.array([TERMINATION_NAMES[int(t)] for t in res.termination]),
        "wall_seconds": float(res.wall_seconds),
    }


def discrete_monitoring_model(scenario, plan, n_paths, seed, h, variant, t_max=None) -> dict:
    """The batch engine with every ε-sphere shrunk by β σ_r √h, β = −ζ(½)/√(2π) ≈ 0.5826:
    the first-order model (Broadie, Glasserman & Kou 1997) of a first passage detected only on a
    path that is smooth between noise samples h apart — the Drake diagram's Wong–Zakai path
    (srhc_drake/systems.py). Its mean arrival time predicts the Drake diagram's delay; it is
    independent of the Drake runs. σ_r is taken as √(largest eigenvalue of a)."""
    from types import SimpleNamespace

    beta = 0.5825971579390106
    s_r = math.sqrt(float(np.linalg.eigvalsh(scenario.a_matrix()).max()))
    shift = beta * s_r * math.sqrt(h)
    doms = [
        SimpleNamespace(center=d.center, R=d.R, eps=max(d.eps - shift, 0.5 * d.eps))
        for d in plan.domains
    ]
    m = batch_samples(scenario, doms, n_paths, seed, controller=variant, t_max=t_max)
    a = m["arrival_time"][m["termination"] == "goal"]
    return {
        "sphere_shift": shift,
        "noise_period": h,
        "runs": int(n_paths),
        "seed": int(seed),
        "arrival_time_mean": float(a.mean()),
        "arrival_time_se": float(a.std(ddof=1) / math.sqrt(a.size)),
        "_arrival": a,
    }


# ------------------------------------------------------------------------------ study
def agreement_study(
    scenario="paper_fig2",
    *,
    n_drake: int = 200,
    n_batch: int = 10_000,
    batch_seed: int = 2026,
    controller: str | None = None,
    workers: int = 2,
    fixed_plan: bool = False,
    t_max: float | None = None,
    noise_period: float | None = None,
) -> dict:
    """Drake vs batch engine on one scenario (module docstring); returns the JSON-ready record.

    ``fixed_plan``: give the Drake diagram the batch plan's domains (no replanning) instead of its
    receding-horizon planner system.
    """
    from srhc_drake.domains import plan_scenario
    from srhc_drake.scenario import load_scenario

    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    variant = sc.check_controller(controller)
    t0 = time.perf_counter()
    plan = plan_scenario(sc)
    b = batch_samples(sc, plan, n_batch, batch_seed, controller=variant, t_max=t_max)
    t1 = time.perf_counter()
    runs = drake_samples(
        scenario if isinstance(scenario, str) else sc,
        n_drake,
        controller=variant,
        plan=plan if fixed_plan else None,
        workers=workers,
        t_max=t_max,
        noise_period=noise_period,
    )
    t2 = time.perf_counter()
    plan_key = [(tuple(np.round(d.center, 12)), d.eps, d.R) for d in plan.domains]
    identical = [r["domains"] == plan_key for r in runs]
    d_arr = np.array([r["arrival_time"] for r in runs])
    d_sw = np.array([r["switches"] for r in runs], dtype=float)
    d_en = np.array([r["energy"] for r in runs])
    d_goal = np.array([r["termination"] == "goal" for r in runs])
    stats = {
        "arrival_time": compare_samples(
            d_arr[d_goal], b["arrival_time"][b["termination"] == "goal"]
        ),
        "switches": compare_samples(d_sw, b["switches"]),
    }
    energy = compare_samples(d_en[d_goal], b["energy"][b["termination"] == "goal"])
    h = float(sc.simulation.noise_period if noise_period is None else noise_period)
    bias = discrete_monitoring_model(sc, plan, n_batch, batch_seed + 1, h, variant, t_max)
    bias["arrival_time_drake_vs_model"] = compare_samples(d_arr[d_goal], bias.pop("_arrival"))
    sim = sum(r["sim_seconds"] for r in runs)
    wall = sum(r["wall_seconds"] for r in runs)
    return {
        "scenario": sc.name,
        "controller": variant,
        "alpha": ALPHA,
        "z_max": Z_MAX,
        "agrees": all(s["agrees"] for s in stats.values()),
        "statistics": stats,
        "energy_reported": energy,
        "drake": {
            "runs": len(runs),
            "goal": int(d_goal.sum()),
            "outer": int(sum(r["termination"] == "outer" for r in runs)),
            "timeout": int(sum(r["termination"] == "timeout" for r in runs)),
            "max_switch_deviation": float(max(r["max_switch_deviation"] for r in runs)),
            "plan": "fixed" if fixed_plan else "receding_horizon",
            "drake_plan_identical": int(sum(identical)),
            "noise_period": float(
                sc.simulation.noise_period if noise_period is None else noise_period
            ),
            "accuracy": float(sc.simulation.accuracy),
            "real_time_factor_mean": sim / wall if wall > 0 else math.nan,
            "seconds": t2 - t1,
            "workers": workers,
        },
        "batch": {
            "runs": int(n_batch),
            "seed": int(batch_seed),
            "goal": int((b["termination"] == "goal").sum()),
            "outer": int((b["termination"] == "outer").sum()),
            "timeout": int((b["termination"] == "timeout").sum()),
            "dt_max": float(sc.simulation.dt_max),
            "seconds": t1 - t0,
        },
        "discrete_monitoring_model": bias,
        "drake_runs": [
            {k: r[k] for k in ("seed", "termination", "arrival_time", "switches", "energy")}
            for r in runs
        ],
        "domains": len(plan.domains),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }


def format_report(r: dict) -> str:
    lines = [
        f"Drake vs batch engine on {r['scenario']} ({r['controller']}): "
        f"{r['drake']['runs']} Drake runs, {r['batch']['runs']} batch runs — "
        f"{'AGREE' if r['agrees'] else 'DISAGREE'}",
        f"{'statistic':<14} {'Drake mean':>11} {'batch mean':>11} {'z (SE)':>8} {'KS p':>8}  agrees",
    ]
    for name, s in list(r["statistics"].items()) + [("energy*", r["energy_reported"])]:
        lines.append(
            f"{name:<14} {s['mean_drake']:>11.4f} {s['mean_batch']:>11.4f} {s['z']:>8.2f} "
            f"{s['ks_pvalue']:>8.3g}  {s['agrees']}"
        )
    d = r["drake"]
    lines.append(
        f"Drake: {d['goal']} goal / {d['outer']} outer / {d['timeout']} timeout, plan "
        f"{d['plan']} identical to the batch plan in {d['drake_plan_identical']} runs, largest "
        f"switch deviation {d['max_switch_deviation']:.2g}, real-time factor "
        f"{d['real_time_factor_mean']:.2f}, {d['seconds']:.0f} s on {d['workers']} workers"
    )
    lines.append("(* energy is reported, not part of the verdict)")
    m = r.get("discrete_monitoring_model")
    if m:
        c = m["arrival_time_drake_vs_model"]
        lines.append(
            f"discrete-monitoring model (batch engine, ε shrunk by {m['sphere_shift']:.4f} m): "
            f"arrival mean {m['arrival_time_mean']:.4f}; Drake vs model z = {c['z']:.2f}, "
            f"KS p = {c['ks_pvalue']:.3g}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper_fig2")
    ap.add_argument("--drake-runs", type=int, default=200)
    ap.add_argument("--batch-runs", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=2026, help="batch-engine seed")
    ap.add_argument("--fixed-plan", action="store_true")
    ap.add_argument("--out", default="out/agreement/paper_fig2.json")
    args = ap.parse_args(argv)
    r = agreement_study(
        args.scenario,
        n_drake=args.drake_runs,
        n_batch=args.batch_runs,
        batch_seed=args.seed,
        workers=args.workers,
        fixed_plan=args.fixed_plan,
    )
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(r, fh, indent=2)
    print(format_report(r))
    print(f"written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
