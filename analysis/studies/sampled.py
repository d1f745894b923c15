"""Studies of sampled-data execution (issue 12): one rate (``srhc montecarlo --rate``) and the
design chart over rates (``srhc risk``).

For each rate the study builds :func:`srhc_drake.sampled.design.design_for_rate` and runs, in the
same process and with the same seed, the batch engine's sampled mode
(:mod:`srhc_drake.engine.sampled`) on

* the design (bounded law with M from u_max, buffer, recovery shell), and
* the naive reference: the continuous-time exact law over the continuous-time plan, evaluated at
  the samples and held, with no buffer and no bound;

and once per study the continuous-time exact law in the continuous engine
(:func:`srhc_drake.engine.api.simulate_scenario`, same time limit), the arrival time to beat.

Per row: collisions (events of the continuous path) with the two-sided 95 % Clopper–Pearson
interval and the one-sided 95 % upper bound (``collision_upper95``), the proven ``risk_bound``
(P(collision and every sample covered)), the runs with an uncovered sample (the condition of that
bound) and the lost runs, the mean ledger (an estimate of a proven bound with no condition),
outer exits (runs whose continuous path crossed an active outer sphere), recoveries (runs with a
sample in a recovery shell; mean shell entries per run), arrival time and energy (mean ± SE over
the runs that arrived), the largest command, and the wall time of the batch call.
"""

from __future__ import annotations

import math
import time

import numpy as np

from srhc_drake.analysis.studies.montecarlo import clopper_pearson, summary
from srhc_drake.core.errors import InputError

__all__ = [
    "continuous_exact",
    "DEFAULT_RATES",
    "ledger_bounded",
    "LEDGER_Z",
    "plot_risk",
    "rate_study",
    "risk_lines",
    "risk_statement",
    "risk_study",
    "row_of",
    "sampled_verdicts",
]

DEFAULT_RATES = (20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)


def rate_list(text) -> list[float]:
    try:
        rates = [float(r) for r in str(text).split(",") if r.strip()]
    except ValueError:
        raise InputError("--rates", f"must be a comma list of numbers, got {text!r}") from None
    if not rates or not all(math.isfinite(r) and r > 0 for r in rates):
        raise InputError("--rates", f"must be positive numbers, got {text!r}")
    from srhc_drake.core import limits as L

    if len(rates) > L.MAX_GRID_VALUES:
        raise InputError("--rates", f"at most {L.MAX_GRID_VALUES} rates in one study")
    for r in rates:
        L.check_rate("--rates", r)
    return rates


def _binomial(k: int, n: int) -> dict:
    lo, hi = clopper_pearson(int(k), int(n))
    return {
        "count": int(k),
        "p": k / n,
        "ci95": [lo, hi],
        "upper95_one_sided": clopper_pearson(int(k), int(n), level=0.90)[1],
    }


def _mean(x) -> dict:
    s = summary(x)
    return {"mean": s["mean"], "se": s["se"], "n": s["n"]}


#: the one-sided 95 % normal quantile of the ledger's upper confidence limit (mean + Z · SE)
LEDGER_Z = 1.6448536269514722


def ledger_bounded(ledger) -> dict:
    """ℓ = min(L, 1) + 1{L ≥ 1} per run from the ledgers L (docs/sampled_data.md §5:
    P(collision) ≤ E[ℓ], ℓ ∈ [0, 2]): its mean and the empirical-Bernstein one-sided 95 % upper
    limit of E[ℓ] (``upper``, at most 1)."""
    from srhc_drake.analysis.statistics import empirical_bernstein_upper

    L = np.asarray(ledger, float)
    ell = np.minimum(L, 1.0) + (L >= 1.0)
    up = empirical_bernstein_upper(ell, 2.0, 0.05) if ell.size > 1 else 1.0
    return {"mean": float(np.mean(ell)), "upper": min(1.0, up), "bound": 2.0, "delta": 0.05}


def risk_statement(design, row: dict) -> dict:
    """The risk statement of one design row (docs/sampled_data.md §5), every number a user sees
    beside ``risk_bound``:

    * ``covered``: ``risk_bound`` = K · p_step, proven, bounds P(collision *and every sample
      covered*) only;
    * ``uncovered``: the runs with an uncovered sample (count, p, the two-sided 95 % and the
      one-sided 95 % Clopper–Pearson upper limit);
    * ``total_upper``: min(1, risk_bound + that one-sided upper limit): P(collision) ≤ it with
      confidence ≥ 95 % (P(collision) ≤ risk_bound + P(uncovered));
    * ``ledger``: E[L] ≥ P(collision), L = Σ_k sample_risk(x_k), is proven with no condition; its
      Monte Carlo mean, SE, ``z`` = 1.645 and ``upper`` = mean + z·SE (one-sided ≈ 95 % by the
      normal approximation, which a heavy tail — rare runs with a sample next to an obstacle —
      can make overclaim: reported, not stated);
    * ``ledger_bounded``: P(collision) ≤ E[ℓ], ℓ = min(L, 1) + 1{L ≥ 1} ∈ [0, 2] (stopping the
      sum where it reaches 1; docs/sampled_data.md §5), with its distribution-free one-sided
      95 % upper limit (empirical Bernstein, :func:`srhc_drake.analysis.statistics.empirical_bernstein_upper`);
    * ``lost``: the runs with a sample beyond its recovery ball, with ``proven_mean_bound`` the
      mean ± SE of the visit ledger, whose expectation bounds P(lost) (docs §6);
    * ``collision_upper``: min(total_upper, ledger_bounded upper), an upper limit on P(collision)
      with confidence ≥ 90 % (Bonferroni over the two);
    * ``measured``: the collisions with the one-sided 95 % Clopper–Pearson upper limit.
    """
    unc = row["uncovered"]
    total = min(1.0, design.risk_bound + unc["upper95_one_sided"])
    led = row["ledger"]
    led_up = min(1.0, led["mean"] + LEDGER_Z * led["se"])
    capped = row["ledger_bounded"]
    return {
        "covered": {
            "risk_bound": design.risk_bound,
            "bounds": "P(collision and every sample covered), proven",
        },
        "uncovered": unc,
        "total_upper": total,
        "ledger": {"mean": led["mean"], "se": led["se"], "z": LEDGER_Z, "upper": led_up},
        "ledger_bounded": capped,
        "lost": {**row["lost"], "proven_mean_bound": row["visit_ledger"]},
        "collision_upper": min(total, capped["upper"]),
        "collision_upper_confidence": 0.90,
        "measured": {
            "collisions": row["collisions"],
            "runs": row["runs"],
            "upper95_one_sided": row["collision_upper95"],
        },
    }


def risk_lines(st: dict) -> list[str]:
    """The risk statement of :func:`risk_statement` as printed lines (``srhc montecarlo
    --rate``, ``srhc risk``)."""
    u, led = st["uncovered"], st["ledger"]
    return [
        f"proven: P(collision and every sample covered) ≤ {st['covered']['risk_bound']:.3g}",
        f"uncovered runs: {u['count']}/{st['measured']['runs']} (p = {u['p']:.3g}, Clopper–Pearson "
        f"95% [{u['ci95'][0]:.2g}, {u['ci95'][1]:.2g}], one-sided upper {u['upper95_one_sided']:.3g})"
        f" → P(collision) ≤ {st['total_upper']:.3g} (95%)",
        f"ledger (proven E[Σ sample_risk] ≥ P(collision), every run): {led['mean']:.3g} ± "
        f"{led['se']:.2g}, upper {led['upper']:.3g} (mean + {led['z']:.3f}·SE, normal approx.); "
        f"stopped at 1: E[ℓ] ≤ {st['ledger_bounded']['upper']:.3g} (empirical Bernstein, 95%)",
        f"lost runs {st['lost']['count']}/{st['measured']['runs']}; E[visit ledger] ≥ P(lost) "
        f"(per-visit escape bound, docs §6): {st['lost']['proven_mean_bound']['mean']:.3g} ± "
        f"{st['lost']['proven_mean_bound']['se']:.2g}",
        f"stated: P(collision) ≤ {st['collision_upper']:.3g} (confidence ≥ 90%); measured "
        f"{st['measured']['collisions']}/{st['measured']['runs']} (one-sided 95% upper "
        f"{st['measured']['upper95_one_sided']:.3g})",
    ]


def sampled_verdicts(res, scenario, V) -> dict:
    """The per-run verdicts of ``srhc_drake.planning.verdicts.check_run(..., sampled=True)`` on every path of a
    :class:`~srhc_drake.engine.sampled.SampledBatchResult` (its Markov strings), with ``V`` the
    certificate's (``SampledDesign.value_function``): how many runs pass all, and per check how
    many fail or are not evaluated."""
    from srhc_drake.planning.verdicts import CHECKS, check_run

    fails = dict.fromkeys(CHECKS, 0)
    unchecked = dict.fromkeys(CHECKS, 0)
    ok = 0
    for i in range(res.n_paths):
        v = check_run(res.markov_string(i), scenario=scenario, V=V, sampled=True)
        ok += v.all_hold
        for c in v.failed:
            fails[c] += 1
        for c in v.unchecked:
            unchecked[c] += 1
    return {"runs": res.n_paths, "all_hold": int(ok), "fails": fails, "unchecked": unchecked}


def row_of(res, design=None) -> dict:
    """The statistics of one :class:`~srhc_drake.engine.sampled.SampledBatchResult`."""
    n = res.n_paths
    coll = res.collision
    row = {
        "mode": res.mode,
        "rate_hz": res.rate_hz,
        "runs": n,
        "collisions": int(coll.sum()),
        "collision_ci": list(clopper_pearson(int(coll.sum()), n)),
        "collision_upper95": clopper_pearson(int(coll.sum()), n, level=0.90)[1],
        "goal": _binomial(int(res.goal.sum()), n),
        "timeouts": int(res.timeout.sum()),
        "outer_terminations": int(res.outer.sum()),
        "outer_exits": _binomial(int(res.outer_crossed.sum()), n),
        "recoveries": _binomial(int((res.recovery_episodes > 0).sum()), n),
        "recovery_entries_per_run": float(np.mean(res.recovery_episodes)),
        "lost": _binomial(int(res.lost.sum()), n),
        "uncovered": _binomial(int(res.uncovered.sum()), n),
        "ledger": {
            "mean": float(np.mean(res.ledger)),
            "se": float(np.std(res.ledger) / math.sqrt(n)),
        },
        "ledger_bounded": ledger_bounded(res.ledger),
        # Σ over the shell entries of the per-visit escape bound: E ≥ P(lost) (docs §6)
        "visit_ledger": {
            "mean": float(np.mean(res.visit_ledger)),
            "se": float(np.std(res.visit_ledger) / math.sqrt(n)),
        },
        "arrival_time": _mean(res.arrival_time),
        "energy": _mean(np.where(res.goal, res.energy, np.nan)),
        "u_peak": float(np.max(res.u_peak)),
        "wall_seconds": float(res.wall_seconds),
    }
    if design is not None:
        row.update(
            u_max=design.u_max,
            risk_bound=design.risk_bound,
            step_risk=design.step_risk,
            periods=design.periods,
            buffer=design.buffer,
            buffer_workspace=design.buffer_workspace,
            shell=design.shell,
            feasible=design.feasible,
            domains=len(design.plan.domains),
            M=list(design.M),
        )
        row["risk_statement"] = risk_statement(design, row)
    return row


def continuous_exact(scenario, plan, runs: int, seed: int, t_max: float) -> dict:
    """The continuous-time exact law in the continuous engine: arrival, energy, outer exits."""
    from srhc_drake.engine.api import simulate_scenario

    res = simulate_scenario(scenario, plan, runs, seed, variant="exact", t_max=t_max)
    return {
        "mode": "continuous_exact",
        "runs": runs,
        "goal": _binomial(int(res.goal.sum()), runs),
        "outer_terminations": int(res.outer.sum()),
        "arrival_time": _mean(res.arrival_time),
        "energy": _mean(np.where(res.goal, res.energy, np.nan)),
        "wall_seconds": float(res.wall_seconds),
    }


def rate_study(scenario, rate_hz: float, u_max: float, *, runs: int, seed: int = 0,
               t_max: float = 20.0, risk: float = 1e-3, naive: bool = True, plan=None,
               continuous: bool = True, records: dict | None = None) -> dict:  # fmt: skip
    """Design, sampled runs of the design and of the naive law at one rate, and the continuous
    exact law; returns the JSON document of ``srhc montecarlo --rate``. ``records``: a dict that
    receives the batches themselves (``design``, ``naive``: the
    :class:`~srhc_drake.engine.sampled.SampledBatchResult` of each), for the per-run table."""
    from srhc_drake.engine.sampled import simulate_design
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.sampled.world_design import design_at_rate

    t0 = time.perf_counter()
    plan = plan_scenario(scenario) if plan is None else plan
    # a world scenario: the World design, its runs checked against the true shapes
    design = design_at_rate(scenario, rate_hz, u_max, t_max=t_max, risk=risk)
    res = simulate_design(scenario, design, runs, seed)
    cert = design.certificate(scenario)
    if records is not None:
        records["design"] = res
    doc = {
        "scenario": scenario.name,
        "rate_hz": design.rate_hz,
        "u_max": design.u_max,
        "t_max": t_max,
        "seed": seed,
        "design": design.to_dict(),
        "sampled": row_of(res, design),
        "certificate": {"holds": cert.holds, "conditions": cert.to_dict()},
    }
    s = doc["sampled"]
    s["verdicts"] = sampled_verdicts(res, scenario, design.value_function(scenario))
    doc.update(
        collisions=s["collisions"],
        collision_ci=s["collision_ci"],
        collision_upper95=s["collision_upper95"],
        outer_exits=s["outer_exits"]["count"],
        recoveries=s["recoveries"]["count"],
        risk_bound=design.risk_bound,
        risk_statement=s["risk_statement"],
    )
    if naive:
        res_n = simulate_design(scenario, design, runs, seed, mode="naive", plan=plan)
        doc["naive"] = row_of(res_n)
        if records is not None:
            records["naive"] = res_n
    if continuous:
        doc["continuous_exact"] = continuous_exact(scenario, plan, runs, seed, t_max)
    doc["wall_seconds"] = time.perf_counter() - t0
    return doc


def risk_study(scenario, rates, u_max, *, runs: int, seed: int = 0, t_max: float = 20.0,
               risk: float = 1e-3, progress=None) -> dict:  # fmt: skip
    """The design chart: :func:`rate_study` at every rate, the continuous exact law once.
    ``u_max``: one input bound, or one per rate (a low rate may do better with its own:
    docs/sampled_data.md §7); the document's ``u_max`` is the number when all agree, else the
    list, and ``u_max_per_rate`` always the list."""
    from srhc_drake.planning.plan_selection import plan_scenario

    bounds = [float(u) for u in np.broadcast_to(np.asarray(u_max, float), (len(rates),))]
    plan = plan_scenario(scenario)
    rows, naive = [], []
    for r, u in zip(rates, bounds, strict=True):
        d = rate_study(scenario, r, u, runs=runs, seed=seed, t_max=t_max, risk=risk,
                       plan=plan, continuous=False)  # fmt: skip
        rows.append({"design": {k: v for k, v in d["design"].items() if k != "domains"},
                     "certificate_holds": d["certificate"]["holds"], **d["sampled"]})  # fmt: skip
        naive.append(d["naive"])
        if progress:
            progress(rows[-1], naive[-1])
    return {
        "scenario": scenario.name,
        "u_max": bounds[0] if len(set(bounds)) == 1 else bounds,
        "u_max_per_rate": bounds,
        "t_max": t_max,
        "runs": runs,
        "seed": seed,
        "risk_target": risk,
        "rates": [float(r) for r in rates],
        "sampled": rows,
        "naive": naive,
        "continuous_exact": continuous_exact(scenario, plan, runs, seed, t_max),
    }


def plot_risk(doc: dict, path) -> None:
    """The design chart of :func:`risk_study` (:func:`srhc_drake.analysis.risk_figure.risk_figure`:
    P(collision) with zeros as upper limits and the bounds of :func:`risk_statement`; outer
    exits, recoveries, lost and uncovered runs; arrival time; energy) saved to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srhc_drake.analysis.risk_figure import risk_figure
    from srhc_drake.core.outputs import save_figure

    fig = risk_figure(doc)
    save_figure(fig, path, "--png", dpi=120)
    plt.close(fig)
