"""Agreement of the two simulators: the Drake diagram against the batch Monte Carlo engine.

The Drake diagram (:mod:`srhc_drake.diagrams.builder`: held white noise, RK3 with error control,
witness-isolated switches, the Itô plant) and the batch engine (:mod:`srhc_drake.engine.api`:
Euler–Maruyama/Heun with a state-dependent step and Brownian-bridge crossing detection) simulate
the same switched SDE (paper (1), (4)) with the same control laws (:mod:`srhc_drake.exitlaw.closed_form`)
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
:mod:`srhc_drake.planning.domains`) — the study checks it per run (``drake_plan_identical``).

At a control rate (``rate_hz``, issue 12) the two simulators are the sampled-data diagram
(:mod:`srhc_drake.diagrams.sampled`: :class:`~srhc_drake.systems.sampled_controller.SampledExitTimeController`, a
periodic discrete update with the held command, over the affine plant with held noise whose period
divides Δ) and the batch engine's sampled mode (``srhc_drake.engine.sampled.simulate_design``:
exact Gaussian increments over each period, Brownian-bridge crossings between samples). Both
decide at the samples with the same rules and the same compiled command
(``srhc_drake.sampled.commands.sampled_control_point`` with an input bound, the design; the
continuous law sampled as it is without one, the naive reference), over the same plan, so the
arrival time (a sample time) and the number of switches must agree in distribution with no model of
a bias: for b = 0 the Drake samples have exactly the law of the zero-order-hold SDE. The outer exits
(excursions of the samples into the recovery shell) are compared too.

``agreement_study(...)`` returns a JSON-ready dict; ``python -m srhc_drake.analysis.studies.agreement --out PATH``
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
from types import SimpleNamespace
from typing import Any

import numpy as np

from srhc_drake.analysis.statistics import standard_error
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import GOAL, OUTER, TIMEOUT

__all__ = [
    "compare_samples",
    "drake_samples",
    "batch_samples",
    "agreement_study",
    "sampled_batch_samples",
    "sampled_agreement_study",
]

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
    scenario_ref, seeds, controller, plan_domains, t_max, noise_period, *rest = args
    rate = rest[0] if rest else None
    from srhc_drake.scenario import load_scenario

    scenario = load_scenario(scenario_ref) if isinstance(scenario_ref, str) else scenario_ref
    if rate is not None:
        from srhc_drake.diagrams.sampled import build_sampled_diagram, simulate_sampled

        rate_hz, u_max = rate
        sampled_nav = build_sampled_diagram(
            scenario,
            rate_hz=rate_hz,
            u_max=u_max,
            controller=None if u_max is not None else controller,
            plan=plan_domains,
            noise_period=noise_period,
        )

        def one(seed):
            return simulate_sampled(scenario, int(seed), nav=sampled_nav, t_max=t_max)

    else:
        from srhc_drake.diagrams.builder import build_navigation_diagram, simulate

        nav = build_navigation_diagram(
            scenario, controller=controller, plan=plan_domains, noise_period=noise_period
        )

        def one(seed):
            return simulate(scenario, int(seed), nav=nav, t_max=t_max)

    out = []
    for seed in seeds:
        r = one(seed)
        ms = r.markov
        doms = [(tuple(np.round(s.center, 12)), s.eps, s.R) for s in ms.segments]
        rec = {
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
        if rate is not None:
            rec.update(
                outer_exits=int(r.outer_exits),
                recoveries=int(r.recoveries),
                lost=int(r.lost),
                max_u=float(r.max_u),
                min_clearance=float(ms.min_clearance),
            )
        out.append(rec)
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
    rate_hz: float | None = None,
    u_max: float | None = None,
) -> list[dict]:
    """``n_runs`` seeded Drake runs (seeds ``first_seed`` …), spread over ``workers`` processes.

    ``scenario``: a Scenario or a shipped name / path (passed to the workers as such).
    ``plan``: a list of domains for a fixed plan, or None for the receding-horizon planner.
    ``rate_hz``: run the sampled-data diagram at that rate instead (``srhc_drake.diagrams.sampled``; with
    ``u_max`` the design for that bound, each worker computing it; ``plan`` None: the design's
    plan, or ``plan_scenario``'s for the naive law); the records add outer exits, recoveries,
    lost samples, the largest ‖u‖ and the smallest clearance.
    """
    integer("n_runs", n_runs)
    seeds = list(range(first_seed, first_seed + n_runs))
    doms: object = None if plan is None else list(getattr(plan, "domains", plan))
    if rate_hz is not None and doms is not None:
        doms = plan if hasattr(plan, "domains") else SimpleNamespace(domains=doms)
    rate = None if rate_hz is None else (float(rate_hz), u_max)
    workers = max(1, min(int(workers), n_runs))
    if workers == 1:
        return _drake_chunk((scenario, seeds, controller, doms, t_max, noise_period, rate))
    chunks = [seeds[i::workers] for i in range(workers)]
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as ex:
        parts = list(
            ex.map(
                _drake_chunk,
                [(scenario, c, controller, doms, t_max, noise_period, rate) for c in chunks],
            )
        )
    runs = [r for p in parts for r in p]
    return sorted(runs, key=lambda r: r["seed"])


# ------------------------------------------------------------------------- batch side
def batch_samples(scenario, plan, n_paths: int, seed: int, *, controller=None, t_max=None):
    """``n_paths`` batch-engine runs over ``plan``: arrays of arrival time, switches, energy,
    termination names, and the engine's wall time."""
    from srhc_drake.engine.api import TERMINATION_NAMES, simulate_scenario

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


def sampled_batch_samples(scenario, n_paths: int, seed: int, *, design=None, plan=None, rate_hz=None,
                          controller=None, t_max=None) -> dict:  # fmt: skip
    """``n_paths`` runs of the batch engine's sampled mode: the ``design`` (its plan, law,
    shell), or without one the naive law ``controller`` over ``plan`` at ``rate_hz``. Arrays of
    arrival time (the sample time in the goal ball), switches, energy, termination names,
    recoveries (entries of the samples into a recovery shell), outer_crossed (the path crossed an
    active outer sphere), lost runs, and the wall time."""
    from srhc_drake.engine import sampled as se

    if design is not None:
        kw: dict[str, Any] = {} if t_max is None else {"t_max": float(t_max)}
        res = se.simulate_design(scenario, design, n_paths, seed, **kw)
        n_dom = len(design.plan.domains)
    else:
        if rate_hz is None:
            raise InputError("rate_hz", "the naive law needs a control rate (or give a design)")
        res = se.simulate_naive(
            scenario, plan, n_paths, seed, rate_hz=float(rate_hz), t_max=t_max,
            variant=scenario.check_controller(controller),
        )  # fmt: skip
        n_dom = len(plan.domains)
    seg_ok = np.arange(res.seg_exit.shape[1])[None, :] < res.n_segments[:, None]
    switches = np.where(seg_ok, res.seg_exit == 0, False).sum(axis=1)
    return {
        "arrival_time": res.arrival_time,
        "switches": switches.astype(float),
        "energy": res.energy,
        "termination": np.array([se.TERMINATIONS[int(t)] for t in res.termination]),
        "recoveries": res.recovery_episodes.astype(float),
        "outer_crossed": res.outer_crossed.astype(float),
        "lost": res.lost.astype(bool),
        "wall_seconds": float(res.wall_seconds),
        "domains": n_dom,
    }


#: The fields of each Drake run kept in the sampled study's record (``drake_runs``).
_DRAKE_RUN_KEYS = (
    "seed",
    "termination",
    "arrival_time",
    "switches",
    "energy",
    "outer_exits",
    "recoveries",
)


def _termination_counts(terms) -> dict:
    """How many runs ended at the goal, an outer sphere, the time limit and a collision."""
    terms = np.asarray(terms)
    return {k: int((terms == k).sum()) for k in ("goal", "outer", "timeout", "collision")}


def _sampled_comparisons(runs: list[dict], b: dict, with_design: bool) -> tuple:
    """The two-sample comparisons of the sampled study: the verdict statistics (arrival time and
    switches of the runs that reached the goal) and the reported ones (energy; with a design the
    recoveries and outer crossings per run, without one the outer-exit fraction). Returns
    (statistics, reported, Drake arrival times, Drake goal mask, batch goal mask)."""
    d_arr = np.array([r["arrival_time"] for r in runs])
    d_goal = np.array([r["termination"] == GOAL for r in runs])
    b_goal = b["termination"] == GOAL
    stats = {
        "arrival_time": compare_samples(d_arr[d_goal], b["arrival_time"][b_goal]),
        "switches": compare_samples(
            np.array([r["switches"] for r in runs], float)[d_goal], b["switches"][b_goal]
        ),
    }
    reported = {
        "energy": compare_samples(
            np.array([r["energy"] for r in runs])[d_goal], b["energy"][b_goal]
        ),
    }
    if with_design:  # entries of the samples into a recovery shell, per run
        reported["recoveries"] = compare_samples(
            np.array([r["recoveries"] for r in runs], float), b["recoveries"]
        )
        # runs whose path crossed an outer sphere: Drake sees it at its integrator steps only,
        # the batch engine on the bridge between samples too (so Drake's fraction is lower)
        reported["outer_crossed"] = compare_samples(
            np.array([r["outer_exits"] > 0 for r in runs], float), b["outer_crossed"]
        )
    else:  # the naive law: the fraction of runs that a sample beyond an outer sphere ended
        reported["outer_fraction"] = compare_samples(
            np.array([r["termination"] == OUTER for r in runs], float),
            (b["termination"] == OUTER).astype(float),
        )
    return stats, reported, d_arr, d_goal, b_goal


def _sampled_drake_record(runs: list[dict], plan, workers: int, seconds: float) -> dict:
    """The Drake side of the sampled study's record: termination counts, collisions, lost runs,
    the largest control, how many runs followed ``plan``'s domains and the real-time factor."""
    plan_key = [(tuple(np.round(d.center, 12)), d.eps, d.R) for d in plan.domains]
    identical = [r["domains"] == plan_key[: len(r["domains"])] for r in runs]
    sim = sum(r["sim_seconds"] for r in runs)
    wall = sum(r["wall_seconds"] for r in runs)
    return {
        "runs": len(runs),
        **_termination_counts([r["termination"] for r in runs]),
        "collided": int(sum(r["min_clearance"] <= 0 for r in runs)),
        "lost": int(sum(r["lost"] > 0 for r in runs)),
        "largest_u": float(max(r["max_u"] for r in runs)),
        "plan_followed": int(sum(identical)),
        "real_time_factor_mean": sim / wall if wall > 0 else math.nan,
        "seconds": seconds,
        "workers": workers,
    }


def sampled_agreement_study(
    scenario="paper_fig2",
    *,
    rate_hz: float = 100.0,
    u_max: float | None = 10.0,
    n_drake: int = 200,
    n_batch: int = 10_000,
    batch_seed: int = 2026,
    controller: str | None = None,
    workers: int = 2,
    plan=None,
    t_max: float | None = None,
    keep_samples: bool = False,
) -> dict:
    """Drake's sampled-data diagram vs the batch engine's sampled mode (module docstring) at
    ``rate_hz``: with ``u_max`` the design ``design_for_rate(scenario, rate_hz, u_max,
    plan=plan)``, without it the naive law over ``plan`` (default ``plan_scenario``). Arrival
    time and switches are the verdict (KS p > ``ALPHA``, |z| ≤ ``Z_MAX``); energy and outer exits
    are reported beside it. Returns the JSON-ready record (``keep_samples``: with the two
    arrival-time samples under ``samples``)."""
    from srhc_drake.scenario import load_scenario

    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    design = None
    td = time.perf_counter()
    if u_max is not None:
        from srhc_drake.sampled.design import design_for_rate

        design = design_for_rate(sc, rate_hz, u_max, plan=plan)
        plan_used = design.plan
        variant = "design"
    else:
        from srhc_drake.planning.plan_selection import plan_scenario

        plan_used = plan_scenario(sc) if plan is None else plan
        variant = sc.check_controller(controller)
    t0 = time.perf_counter()
    b = sampled_batch_samples(
        sc, n_batch, batch_seed, design=design, plan=plan_used, rate_hz=rate_hz,
        controller=None if design is not None else variant, t_max=t_max,
    )  # fmt: skip
    t1 = time.perf_counter()
    runs = drake_samples(
        scenario if isinstance(scenario, str) else sc,
        n_drake,
        controller=None if design is not None else variant,
        plan=plan,
        workers=workers,
        t_max=t_max,
        rate_hz=rate_hz,
        u_max=u_max,
    )
    t2 = time.perf_counter()
    stats, reported, d_arr, d_goal, b_goal = _sampled_comparisons(runs, b, design is not None)
    record = {
        "scenario": sc.name,
        "controller": variant,
        "rate_hz": float(rate_hz),
        "u_max": None if u_max is None else float(u_max),
        "risk_bound": None if design is None else float(design.risk_bound),
        "alpha": ALPHA,
        "z_max": Z_MAX,
        "agrees": all(v["agrees"] for v in stats.values()),
        "statistics": stats,
        "reported": reported,
        "drake": _sampled_drake_record(runs, plan_used, workers, t2 - t1),
        "batch": {
            "runs": int(n_batch),
            "seed": int(batch_seed),
            **_termination_counts(b["termination"]),
            "lost": int(b["lost"].sum()),
            "seconds": t1 - t0,
            "engine_seconds": b["wall_seconds"],
        },
        "design_seconds": t0 - td,
        "drake_runs": [{k: r[k] for k in _DRAKE_RUN_KEYS} for r in runs],
        "domains": len(plan_used.domains),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    if keep_samples:
        record["samples"] = {
            "drake_arrival_time": d_arr[d_goal].tolist(),
            "batch_arrival_time": b["arrival_time"][b_goal].tolist(),
        }
    return record


def discrete_monitoring_model(scenario, plan, n_paths, seed, h, variant, t_max=None) -> dict:
    """The batch engine with every ε-sphere shrunk by β σ_r √h, β = −ζ(½)/√(2π) ≈ 0.5826:
    the first-order model (Broadie, Glasserman & Kou 1997) of a first passage detected only on a
    path that is smooth between noise samples h apart — the Drake diagram's Wong–Zakai path
    (srhc_drake/systems/controller.py). Its mean arrival time predicts the Drake diagram's delay; it is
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
    a = m["arrival_time"][m["termination"] == GOAL]
    return {
        "sphere_shift": shift,
        "noise_period": h,
        "runs": int(n_paths),
        "seed": int(seed),
        "arrival_time_mean": float(a.mean()),
        "arrival_time_se": standard_error(a),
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
    from srhc_drake.planning.plan_selection import plan_scenario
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
    d_goal = np.array([r["termination"] == GOAL for r in runs])
    stats = {
        "arrival_time": compare_samples(d_arr[d_goal], b["arrival_time"][b["termination"] == GOAL]),
        "switches": compare_samples(d_sw, b["switches"]),
    }
    energy = compare_samples(d_en[d_goal], b["energy"][b["termination"] == GOAL])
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
            "outer": int(sum(r["termination"] == OUTER for r in runs)),
            "timeout": int(sum(r["termination"] == TIMEOUT for r in runs)),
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
            "goal": int((b["termination"] == GOAL).sum()),
            "outer": int((b["termination"] == OUTER).sum()),
            "timeout": int((b["termination"] == TIMEOUT).sum()),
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
    if "rate_hz" in r:
        return _format_sampled(r)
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


def _format_sampled(r: dict) -> str:
    bound = f"u_max = {r['u_max']:g}, P(collision, every sample covered) ≤ {r['risk_bound']:.3g}" if r["u_max"] else (
        "no input bound (naive law)")  # fmt: skip
    d, b = r["drake"], r["batch"]
    lines = [
        f"Drake vs batch engine at {r['rate_hz']:g} Hz on {r['scenario']} ({r['controller']}, "
        f"{bound}): {d['runs']} Drake runs, {b['runs']} batch runs — "
        f"{'AGREE' if r['agrees'] else 'DISAGREE'}",
        f"{'statistic':<14} {'Drake mean':>11} {'batch mean':>11} {'z (SE)':>8} {'KS p':>8}  agrees",
    ]
    rows = list(r["statistics"].items()) + [(k + "*", v) for k, v in r["reported"].items()]
    for name, s in rows:
        lines.append(
            f"{name:<14} {s['mean_drake']:>11.4f} {s['mean_batch']:>11.4f} {s['z']:>8.2f} "
            f"{s['ks_pvalue']:>8.3g}  {s['agrees']}"
        )
    lines.append(
        f"Drake: {d['goal']} goal / {d['outer']} outer / {d['timeout']} timeout, {d['collided']} "
        f"collided, {d['lost']} lost, largest ‖u‖ {d['largest_u']:.4g}, real-time factor "
        f"{d['real_time_factor_mean']:.2f}, {d['seconds']:.0f} s on {d['workers']} workers"
    )
    lines.append(
        f"batch: {b['goal']} goal / {b['outer']} outer / {b['timeout']} timeout / "
        f"{b['collision']} collision, {b['lost']} lost, {b['seconds']:.1f} s"
    )
    lines.append("(* reported, not part of the verdict)")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper_fig2")
    ap.add_argument("--drake-runs", type=int, default=200)
    ap.add_argument("--batch-runs", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=2026, help="batch-engine seed")
    ap.add_argument("--fixed-plan", action="store_true")
    ap.add_argument("--rate", type=float, default=None, help="control rate [Hz]: sampled-data")
    ap.add_argument("--u-max", type=float, default=None, help="with --rate: the design's bound")
    ap.add_argument("--out", default="out/agreement/paper_fig2.json")
    args = ap.parse_args(argv)
    if args.rate is not None:
        r = sampled_agreement_study(
            args.scenario,
            rate_hz=args.rate,
            u_max=args.u_max,
            n_drake=args.drake_runs,
            n_batch=args.batch_runs,
            batch_seed=args.seed,
            workers=args.workers,
        )
    else:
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
