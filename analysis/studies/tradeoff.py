"""The energy–time trade-off of the time-penalised exit-time law (issue 17, docs/time_penalty.md).

For each running cost q the law u = a ∇log ψ, (L − q)ψ = 0, minimises E[∫ (q + ½ uᵀa⁻¹u) dt]: a
larger q buys a shorter arrival with more control energy, and the controlled process is still the
Doob h-transform of the uncontrolled one (with killing at rate q), so every domain is still left
through its ε-sphere with probability one. :func:`tradeoff_study` runs the batch engine on a
scenario's plan for each q (and for the paper's law (18) as a reference point) and reports, per
point, the mean arrival time and the mean control energy ∫ ½ uᵀa⁻¹u dt of the runs that reached
the goal with their standard errors, the fraction at the goal within ``t_goal`` and the
collision, outer-exit and timeout counts with Clopper–Pearson intervals. :func:`tradeoff_figure`
draws arrival against energy.
"""

from __future__ import annotations

import math
import time

import numpy as np

from srhc_drake.analysis.statistics import clopper_pearson, summary
from srhc_drake.core import limits as L
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError

__all__ = [
    "format_table",
    "parse_penalties",
    "point_row",
    "tradeoff_figure",
    "tradeoff_point",
    "tradeoff_study",
]


def parse_penalties(text) -> list[float]:
    """'0,0.1,1' -> [0.0, 0.1, 1.0]; each finite and ≥ 0 (InputError naming --q otherwise)."""
    out = []
    for t in str(text).split(","):
        t = t.strip()
        if not t:
            continue
        try:
            q = float(t)
        except ValueError:
            raise InputError("--q", f"must be numbers separated by commas, got {text!r}") from None
        if not (math.isfinite(q) and q >= 0):
            raise InputError("--q", f"time penalties must be finite and ≥ 0, got {q}")
        out.append(L.check_float("--q", q, 0.0, L.MAX_TIME_PENALTY, "docs/limits.md"))
        if len(out) > L.MAX_GRID_VALUES:
            raise InputError("--q", f"at most {L.MAX_GRID_VALUES} time penalties in one study")
    if not out:
        raise InputError("--q", "needs at least one time penalty")
    return out


def check_tradeoff_work(qs, runs: int) -> None:
    """Refuse a tradeoff whose q-grid × runs exceeds :data:`~srhc_drake.core.limits.MAX_STUDY_RUNS`
    (the reference point counts as one more q), and its memory (the per-run records)."""
    total = (len(qs) + 1) * int(runs)
    if total > L.MAX_STUDY_RUNS:
        raise InputError(
            "--runs",
            f"{len(qs) + 1} points × {runs} runs = {total:.3g} runs, more than the limit "
            f"{L.MAX_STUDY_RUNS:.0e} of one study",
        )
    L.check_memory("--runs", L.STUDY_BYTES_PER_RUN * float(runs), f"{runs} runs per point")


def _runs(scenario, plan, *, variant, q, runs, seed, chunk):
    """Per-run termination, end time, energy and grid-point clearance, chunk by chunk."""
    from srhc_drake.engine.api import simulate_scenario

    term, t_end, energy, clear = [], [], [], []
    steps = 0
    t0 = time.perf_counter()
    for first in range(0, runs, chunk):
        b = simulate_scenario(
            scenario, plan, min(chunk, runs - first), seed, variant=variant, first_path=first,
            time_penalty=q,
        )  # fmt: skip
        term.append(b.termination)
        t_end.append(b.t_end)
        energy.append(b.energy)
        clear.append(b.min_clearance)
        steps += int(b.n_steps.sum())
    cat = np.concatenate
    return cat(term), cat(t_end), cat(energy), cat(clear), steps, time.perf_counter() - t0


def tradeoff_point(scenario, plan, q, *, variant="exact", runs, seed=0, chunk=5000, t_goal=5.0):
    """One point of the trade-off: ``runs`` batch runs of ``variant`` with time penalty q."""
    term, t_end, energy, clear, steps, wall = _runs(
        scenario, plan, variant=variant, q=q, runs=runs, seed=seed, chunk=chunk
    )
    goal = term == 0
    collisions = int(np.sum(np.isfinite(clear) & (clear <= 0)))
    outer = int(np.sum(term == 1))
    timeouts = int(np.sum(term == 2))
    row = point_row(q, variant, goal, t_end, energy, t_goal, collisions, outer, timeouts)
    return {**row, "path_steps": steps, "wall_seconds": wall}


def point_row(
    q: float,
    variant: str,
    goal: np.ndarray,
    t_end: np.ndarray,
    energy: np.ndarray,
    t_goal: float,
    collisions: int,
    outer: int,
    timeouts: int,
) -> dict:
    """The numbers of one trade-off point from its runs (``goal`` a mask, ``t_end`` and
    ``energy`` per run): arrival, energy and cost q·T + E over the runs at the goal (mean ± SE),
    the fraction at the goal within ``t_goal`` and the collision and outer-exit counts with their
    Clopper–Pearson 95 % intervals. The batch study and a user's vehicle (Drake runs) share it."""

    n = int(goal.size)
    within = int(np.sum(goal & (t_end <= t_goal)))
    return {
        "q": float(q),
        "variant": variant,
        "label": f"{variant}, q = {q:g}" if variant != "paper" else "paper law (18)",
        "runs": n,
        "goal": int(goal.sum()),
        "arrival": summary(t_end[goal]),
        "energy": summary(energy[goal]),
        "cost": summary((q * t_end + energy)[goal]),
        "t_goal": float(t_goal),
        "at_goal_within_t_goal": within / n,
        "at_goal_within_t_goal_ci": clopper_pearson(within, n),
        "collisions": collisions,
        "collisions_ci": clopper_pearson(collisions, n),
        "outer_exits": outer,
        "outer_exits_ci": clopper_pearson(outer, n),
        "timeouts": timeouts,
        "zero_collisions": collisions == 0,
    }


def tradeoff_study(
    scenario, plan, qs, *, runs, seed=0, variant="exact", reference=True, chunk=5000, t_goal=5.0
) -> dict:
    """The trade-off points for each q in ``qs`` and, with ``reference``, the paper's law (18)
    (q = 0) when the scenario admits it."""
    integer("--runs", runs)
    qs = [float(q) for q in qs]
    variant = scenario.check_controller(variant)
    if variant not in ("exact", "bounded"):
        raise InputError("--controller", "the trade-off is for the exact and bounded laws")
    t0 = time.perf_counter()
    kw = dict(runs=int(runs), seed=int(seed), chunk=int(chunk), t_goal=float(t_goal))
    points = [tradeoff_point(scenario, plan, q, variant=variant, **kw) for q in qs]
    ref = None
    if reference:
        try:
            scenario.check_controller("paper")
        except InputError:
            ref = None
        else:
            ref = tradeoff_point(scenario, plan, 0.0, variant="paper", **kw)
    return {
        "scenario": scenario.name,
        "variant": variant,
        "M": float(scenario.controller.M) if variant == "bounded" else None,
        "runs": int(runs),
        "seed": int(seed),
        "domains": len(plan.domains),
        "q": qs,
        "points": points,
        "reference": ref,
        "all_zero_collisions": all(p["zero_collisions"] for p in points),
        "all_zero_outer_exits": all(p["outer_exits"] == 0 for p in points),
        "seconds": time.perf_counter() - t0,
    }


def format_table(study: dict) -> str:
    head = (
        f"{'law':<22} {'arrival [s]':>16} {'energy':>18} {'≤ t_goal':>8} "
        f"{'collisions':>10} {'outer':>6} {'timeouts':>8}"
    )
    lines = [head, "-" * len(head)]
    rows = list(study["points"]) + ([study["reference"]] if study.get("reference") else [])
    for p in rows:
        a, e = p["arrival"], p["energy"]
        lines.append(
            f"{p['label']:<22} {a['mean']:>9.4g} ± {a['se']:<5.2g} {e['mean']:>10.4g} ± "
            f"{e['se']:<5.2g} {p['at_goal_within_t_goal']:>8.2%} {p['collisions']:>10} "
            f"{p['outer_exits']:>6} {p['timeouts']:>8}"
        )
    return "\n".join(lines)


def tradeoff_figure(study: dict, path=None):
    """Mean arrival time against mean control energy, with 95 % error bars (1.96 SE), one point
    per q (labelled), the paper's law as a reference; written to ``path`` when given."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    pts = study["points"]
    x = [p["energy"]["mean"] for p in pts]
    y = [p["arrival"]["mean"] for p in pts]
    ax.errorbar(
        x, y, xerr=[1.96 * p["energy"]["se"] for p in pts],
        yerr=[1.96 * p["arrival"]["se"] for p in pts], fmt="o-", color="C0", capsize=3,
        label=f"{study['variant']} law with time penalty q",
    )  # fmt: skip
    for j, (p, xi, yi) in enumerate(zip(pts, x, y)):
        recovered = study.get("outer_exits_are_recoveries", False)
        mark = (
            " (collisions!)" if not p["zero_collisions"]
            else " (outer exits!)" if p["outer_exits"] and not recovered
            else ""
        )  # fmt: skip
        # neighbouring q lie close together: their labels alternate above and below the curve
        off = (6, 6) if j % 2 == 0 else (6, -14)
        ax.annotate(f"q = {p['q']:g}{mark}", (xi, yi), textcoords="offset points", xytext=off)
    ref = study.get("reference")
    if ref:
        ax.errorbar(
            [ref["energy"]["mean"]], [ref["arrival"]["mean"]],
            xerr=[1.96 * ref["energy"]["se"]], yerr=[1.96 * ref["arrival"]["se"]],
            fmt="s", color="C3", capsize=3, label="paper law (18)",
        )  # fmt: skip
    from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

    ax.set_xscale("log")
    # ticks written as plain numbers (not 2×10¹): at 1, 2, 5 × 10^k, or evenly spaced round
    # numbers when the energies span less than a decade (8 to 16 would otherwise show "10" alone)
    pos = [v for v in x if v > 0]
    if pos and max(pos) / min(pos) < 10.0:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))
    else:
        ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("mean control energy ∫ ½ uᵀa⁻¹u dt (runs at the goal)")
    ax.set_ylabel("mean arrival time [s]")
    ok = (
        "0 collisions, 0 outer exits at every q"
        if (study["all_zero_collisions"] and study["all_zero_outer_exits"])
        else "0 collisions at every q, outer exits recovered"
        if study["all_zero_collisions"] and study.get("outer_exits_are_recoveries", False)
        else "collisions or outer exits at some q"
    )
    who = f"{study['runs']} runs per point"
    if "robot" in study:  # a user's vehicle (srhc_drake.analysis.studies.user_vehicle)
        who = f"{ok}\n{study['robot'].rsplit('/', 1)[-1]}, {study['runs']} Drake runs per point"
        ok = ""
    ax.set_title(f"{study['scenario']}: {who}" + (f"; {ok}" if ok else ""), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=9)
    fig.tight_layout()
    if path is not None:
        from srhc_drake.core.outputs import save_figure

        save_figure(fig, path, "--png", dpi=130)
        plt.close(fig)
    return fig
