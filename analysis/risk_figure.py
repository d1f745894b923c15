"""The design chart of ``srhc risk`` (:func:`srhc_drake.analysis.studies.sampled.risk_study`).

Four titled panels against the control rate, whose ticks are the rates of the study (20, 50,
100 Hz, not a log axis's 2×10¹, 3×10¹ …):

* P(collision) per run — a measured frequency k/N > 0 as a point with its 95 % Clopper–Pearson
  interval; a count of 0 as an *upper limit* only (a bar at the one-sided 95 % limit
  1 − 0.05^(1/N), the exact Clopper–Pearson limit for 0 of N, with an arrow down), never as a
  point at an arbitrary floor; beside them the proven and stated bounds of
  :func:`~srhc_drake.analysis.studies.sampled.risk_statement` and the design's unconditional
  a-priori bound B (``design.unconditional``, the radial chain; a bound ≤ 0 is not drawn);
* the design's runs that crossed an outer sphere, recovered, were lost or uncovered (zeros as
  upper limits), and the naive runs with a sample outside its domain;
* the arrival time and the control energy (mean ± 2 SE) beside the continuous exact law.

Every legend sits below its panel, outside the data. Artists carry a ``gid`` (``measured``,
``upper_limit``, ``bound``) so that tests can read the chart back.
"""

from __future__ import annotations

import numpy as np

__all__ = ["risk_figure", "u_max_text", "zero_upper_limit"]


def zero_upper_limit(n: int, level: float = 0.95) -> float:
    """The one-sided ``level`` upper limit of a probability after 0 events in ``n`` trials,
    1 − (1 − level)^(1/n) (exact Clopper–Pearson: the p with P(0 of n | p) = 1 − level)."""
    return float(1.0 - (1.0 - level) ** (1.0 / int(n)))


def _rate_axis(a, rates) -> None:
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    a.set_xscale("log")
    a.xaxis.set_major_locator(FixedLocator(list(rates)))
    a.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a.xaxis.set_minor_locator(NullLocator())
    lo, hi = float(min(rates)), float(max(rates))
    a.set_xlim(lo / 1.25, hi * 1.25)
    a.set_xlabel("control rate [Hz]")


def _legend_below(a, ncol: int = 1) -> None:
    a.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol, fontsize=7, frameon=False)


def _frequencies(
    a, rates, counts, runs, ci, upper, color, marker, name, shift: float = 0.0
) -> list[float]:
    """Measured k/N > 0 as points with their interval; k = 0 as an upper limit, both at the
    rates times 1.04^shift (series side by side, not on top of each other). Returns the y values
    drawn (for the limits)."""
    rates = np.asarray(rates, float) * 1.04**shift
    counts = np.asarray(counts, int)
    runs = np.asarray(runs, int)
    p = counts / runs
    hit = counts > 0
    drawn: list[float] = []
    if hit.any():
        lo = np.array([c[0] for c in ci], float)[hit]
        hi = np.array([c[1] for c in ci], float)[hit]
        line = a.errorbar(
            rates[hit], p[hit], yerr=[p[hit] - lo, hi - p[hit]], fmt=marker + "-", color=color,
            ms=5, capsize=3, label=f"{name}: measured, 95% CI",
        )  # fmt: skip
        line[0].set_gid("measured")
        drawn += list(p[hit]) + list(lo[lo > 0]) + list(hi)
    if (~hit).any():
        up = np.asarray(upper, float)[~hit]
        x = rates[~hit]
        (bar,) = a.plot(
            x, up, "_", color=color, ms=12, mew=2, label=f"{name}: 0 seen, 95% upper limit"
        )
        bar.set_gid("upper_limit")
        for xi, ui in zip(x, up):
            a.annotate(
                "", xy=(xi, ui / 4), xytext=(xi, ui),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2},
            )  # fmt: skip
        drawn += list(up) + list(up / 4)
    return drawn


def _bound(a, rates, values, label, **kw) -> list[float]:
    v = np.array([np.nan if (x is None or not x > 0) else float(x) for x in values], float)
    if np.isfinite(v).any():
        (line,) = a.plot(rates, v, label=label, **kw)
        line.set_gid("bound")
    return list(v[np.isfinite(v)])


def _unconditional(row) -> float | None:
    """B of a chart row (``design.unconditional.B``, docs/sampled_data.md §8), None when absent."""
    un = row.get("design", {}).get("unconditional") or {}
    return un.get("B")


def _log_limits(a, values) -> None:
    v = np.asarray([x for x in values if x > 0], float)
    if v.size:
        a.set_ylim(max(v.min() / 3, 1e-12), min(3.0, v.max() * 3) if v.max() < 1 else 3.0)


def risk_figure(doc: dict):
    """The chart of ``doc`` (the JSON of ``srhc risk``); returns the matplotlib figure."""
    import matplotlib.pyplot as plt

    rates = np.array(doc["rates"], float)
    S, N = doc["sampled"], doc["naive"]
    fig, ax = plt.subplots(2, 2, figsize=(12, 11), layout="constrained")
    a = ax[0, 0]
    drawn: list[float] = []
    for rows, name, col, sh in (
        (S, "design", "C0", -0.5),
        (N, "naive (exact law, held)", "C3", 0.5),
    ):
        drawn += _frequencies(
            a, rates, [r["collisions"] for r in rows], [r["runs"] for r in rows],
            [r["collision_ci"] for r in rows], [r["collision_upper95"] for r in rows],
            col, "o", f"{name}: collisions", sh,
        )  # fmt: skip
    st = [r["risk_statement"] for r in S]
    drawn += _bound(a, rates, [r["risk_bound"] for r in S], "proven: P(collision, every sample covered)", ls="--", color="k")  # fmt: skip
    drawn += _bound(a, rates, [s["total_upper"] for s in st], "proven + P(uncovered) 95% upper = total", ls="--", color="C2")  # fmt: skip
    _bound(a, rates, [s["ledger"]["mean"] for s in st], "ledger mean, E[ledger] ≥ P(collision) (proven; may lie below the axis)", ls=":", color="k")  # fmt: skip
    drawn += _bound(a, rates, [s["ledger_bounded"]["upper"] for s in st], "ledger stopped at 1: empirical-Bernstein 95% upper", ls=":", color="C4")  # fmt: skip
    drawn += _bound(a, rates, [s["collision_upper"] for s in st], "stated: min(total, stopped-ledger upper), ≥ 90%", color="k", lw=2.5, alpha=0.5)  # fmt: skip
    drawn += _bound(a, rates, [_unconditional(r) for r in S], "unconditional B, a priori (radial chain, no coverage condition)", color="C1", lw=2.5, marker="s", ms=5)  # fmt: skip
    a.set_yscale("log")
    _log_limits(a, drawn)
    _rate_axis(a, rates)
    a.set_ylabel("P(collision) per run")
    a.set_title(
        f"collisions: {doc['scenario']}, u_max = {u_max_text(doc)}, {doc['runs']} runs per point",
        fontsize=9,
    )
    _legend_below(a)

    a = ax[0, 1]
    drawn = []
    for sh, (key, marker, col, name) in enumerate(
        (
            ("outer_exits", "o", "C0", "design: outer sphere crossed"),
            ("recoveries", "s", "C1", "design: recovery (a sample in the shell)"),
            ("lost", "^", "C2", "design: lost (a sample beyond its recovery ball)"),
            ("uncovered", "v", "C4", "design: uncovered (a sample closer than the buffer)"),
        )
    ):
        drawn += _frequencies(
            a, rates, [r[key]["count"] for r in S], [r["runs"] for r in S],
            [r[key]["ci95"] for r in S], [r[key]["upper95_one_sided"] for r in S],
            col, marker, name, sh - 2.0,
        )  # fmt: skip
    from srhc_drake.analysis.statistics import clopper_pearson

    k = [int(r["outer_terminations"]) for r in N]
    n = [int(r["runs"]) for r in N]
    drawn += _frequencies(
        a, rates, k, n, [clopper_pearson(ki, ni) for ki, ni in zip(k, n)],
        [zero_upper_limit(ni) for ni in n], "C3", "D", "naive: a sample outside its domain", 2.0,
    )  # fmt: skip
    a.set_yscale("log")
    _log_limits(a, drawn)
    _rate_axis(a, rates)
    a.set_ylabel("fraction of runs")
    a.set_title("what the runs did: outer crossings, recoveries, lost and uncovered", fontsize=9)
    _legend_below(a)

    ce = doc["continuous_exact"]
    for j, (key, lab, title) in enumerate(
        (
            ("arrival_time", "arrival time [s]", "time to reach the goal (mean ± 2 SE)"),
            ("energy", "control energy ∫ ½ uᵀa⁻¹u dt", "control energy (mean ± 2 SE)"),
        )
    ):
        a = ax[1, j]
        for rows, name, col in ((S, "design", "C0"), (N, "naive", "C3")):
            m = np.array([r[key]["mean"] for r in rows])
            se = np.array([r[key]["se"] for r in rows])
            a.errorbar(rates, m, yerr=2 * se, fmt="o-", color=col, label=name, capsize=3)
        a.axhline(ce[key]["mean"], color="k", ls="--", label="continuous exact law")
        _rate_axis(a, rates)
        a.set_ylabel(lab)
        a.set_title(title, fontsize=9)
        _legend_below(a, ncol=3)
    return fig


def u_max_text(doc) -> str:
    """``u_max`` of a risk-study document as text: one number, or one per rate."""
    u = doc["u_max"]
    return f"{u:g}" if not isinstance(u, list) else ", ".join(f"{v:g}" for v in u) + " (per rate)"
