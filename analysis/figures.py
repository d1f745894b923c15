"""Figures of the Monte Carlo certification (matplotlib, Agg backend when saving).

* :func:`fan_figure` — the scene (:func:`srhc_drake.viz.scene_figures.draw_scene`: V contours, obstacles,
  ε- and R-circles, waypoints) with a fan of runs per variant: the logged trajectories when the
  study has them (Drake engine), otherwise the switch states ``x(t_i)`` of each run (the batch
  engine records only the Markov string), joined by thin straight lines — the label says which.
* :func:`histogram_figure` — histograms of the arrival time and of the control energy per variant.
* :func:`domain_energy_figure` — per domain: mean energy (± 2 SE) against the mean of Fleming's
  ``I(x_entry)`` over the same segments, and the exit-time mean.
* :func:`bounded_figure` — the M trade-off of Section VI: measured outer exits against the exact
  expectation, the mission failure frequency (95 % Clopper–Pearson interval) against the
  theoretical interval, and the input bound sup‖u_M‖ on a second axis.
* :func:`save_all` — all of the above into a folder; returns the paths.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = [
    "fan_figure",
    "histogram_figure",
    "domain_energy_figure",
    "bounded_figure",
    "save_all",
]

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _plt():
    import matplotlib

    backend = matplotlib.get_backend().lower()
    if backend != "agg" and "inline" not in backend:  # Jupyter's is "inline" (matplotlib ≥ 3.9)
        try:
            matplotlib.use("Agg")
        except Exception:  # noqa: BLE001 - an interactive backend already in use is fine
            pass
    import matplotlib.pyplot as plt

    return plt


def fan_figure(scenario, plan, studies, *, max_runs: int = 40):
    """One panel per study: the scene and up to ``max_runs`` runs on top."""
    from srhc_drake.viz import scene_figures
    from srhc_drake.viz.scene_figures import draw_scene

    plt = _plt()
    k = len(studies)
    ncol = min(3, k)
    nrow = -(-k // ncol)
    fig = plt.figure(figsize=(6.0 * ncol, 6.4 * nrow))
    n = min(int(scenario.n), 3)
    C = np.array([d.center[:n] for d in plan.domains] + [np.asarray(plan.start)[:n]])
    R = np.array([d.R for d in plan.domains] + [0.0])
    for idx, (s, col) in enumerate(zip(studies, COLORS * 4)):
        _, ax = scene_figures.scene_axes(scenario, fig=fig, position=(nrow, ncol, idx + 1))
        draw_scene(ax, scenario, plan, contours=True, colorbar=idx == k - 1)
        traj = s.samples.get("trajectories") or []
        if traj:
            for r, X in enumerate(traj[:max_runs]):
                lab = {"label": f"runs ({s.label})"} if r == 0 else {}
                scene_figures.plot_path(ax, X, color=col, lw=0.4, alpha=0.5, **lab)
            what = "trajectories"
        else:
            for r, P in enumerate(s.samples.get("switch_states", [])[:max_runs]):
                lab = {"label": f"switch states x(t_i) of a run ({s.label})"} if r == 0 else {}
                scene_figures.plot_path(
                    ax, P, color=col, lw=0.4, alpha=0.35, marker=".", ms=2.5, **lab
                )
            what = "switch states x(t_i)"
        scene_figures.set_view(ax, C, R)
        scene_figures.finish_legend(ax, fontsize=6)
        ax.set_title(
            f"{s.label}: {min(max_runs, s.runs)} of {s.runs} runs ({what})\n"
            f"success {s.success_probability:.4f}, collisions {s.collisions}, "
            f"outer exits {s.outer_exits}",
            fontsize=8,
        )
    fig.tight_layout()
    return fig


def histogram_figure(studies):
    """Histograms of arrival time and energy (successful runs) per variant."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for key, ax, xl in (
        ("arrival_time", axes[0], "time to reach the goal [s]"),
        ("energy", axes[1], "control energy of a run, ∫ ½ uᵀa⁻¹u dt"),
    ):
        data = [np.asarray(s.samples.get(key, []), float) for s in studies]
        allv = np.concatenate([d for d in data if d.size]) if any(d.size for d in data) else None
        if allv is None:
            continue
        bins = np.linspace(np.quantile(allv, 0.0), np.quantile(allv, 0.995), 60)
        for s, d, col in zip(studies, data, COLORS):
            if d.size:
                m = s.__dict__[key]
                ax.hist(
                    d,
                    bins=bins,
                    histtype="step",
                    density=True,
                    color=col,
                    label=f"{s.label}: mean {m['mean']:.3f} ± {m['se']:.3f}",
                )
        ax.set_xlabel(xl)
        ax.set_ylabel("share of runs (density)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def domain_energy_figure(studies):
    """Per-domain mean energy (cost for bounded) ± 2 SE against the theory, and E[τ_i]."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    w = 0.8 / max(1, len(studies))
    bounded_note = False
    for j, (s, col) in enumerate(zip(studies, COLORS)):
        rows = [r for r in s.per_domain if r["entries"] and "cost" in r]
        if not rows:
            continue
        i = np.array([r["domain"] for r in rows], float) + (j - (len(studies) - 1) / 2) * w
        c = np.array([r["cost"]["mean"] for r in rows])
        se = np.array([r["cost"]["se"] for r in rows])
        th = np.array([r["theory_I"]["mean"] for r in rows])
        axes[0].errorbar(i, c, yerr=2 * se, fmt="o", ms=3, color=col, label=f"{s.label}: measured")
        axes[0].plot(i, th, "_", ms=10, mew=2, color=col, label=f"{s.label}: theory −log g")
        if any("bounded" in str(s.label) for s in studies):
            bounded_note = True
        et = np.array([r["exit_time"]["mean"] for r in rows])
        ets = np.array([r["exit_time"]["se"] for r in rows])
        axes[1].errorbar(i, et, yerr=2 * ets, fmt="o", ms=3, color=col, label=s.label)
    axes[0].set_xlabel("domain i (in the order the robot visits them)")
    axes[0].set_ylabel("mean control energy spent in the domain")
    title = "energy per domain against the optimal cost −log g at entry (bars: ± 2 SE)"
    if bounded_note:
        title += "\nbounded law: a run that leaves through the outer circle also pays M"
    axes[0].set_title(title, fontsize=9)
    # the legends below the axes: inside, they covered the points of the first domains
    below = dict(loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    axes[0].legend(fontsize=6, ncol=2, **below)
    axes[1].set_xlabel("domain i (in the order the robot visits them)")
    axes[1].set_ylabel("mean time spent in the domain [s]")
    axes[1].legend(fontsize=7, ncol=3, **below)
    fig.tight_layout()
    return fig


def bounded_figure(rows):
    """The M trade-off from :func:`srhc_drake.analysis.studies.montecarlo.sweep_table` rows."""
    plt = _plt()
    M = np.array([r["M"] for r in rows], float)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    ax = axes[0]
    meas = np.array([r["mission_failure"] for r in rows])
    ci = np.array([r["mission_failure_ci"] for r in rows])
    th = np.array([r["mission_failure_theory"] for r in rows])
    if len(M) > 1:
        ax.fill_between(M, th[:, 0], th[:, 1], color="0.85")
    # the theory interval at each M as a grey bar: visible with one M as with many
    ax.vlines(
        M, th[:, 0], th[:, 1], color="0.55", lw=6, label="theory (interval over entry points)"
    )
    ax.errorbar(
        M,
        meas,
        yerr=[meas - ci[:, 0], ci[:, 1] - meas],
        fmt="o-" if len(M) > 1 else "o",
        color="tab:red",
        ms=4,
        capsize=3,
        label="measured (95% CI)",
    )
    ax.set_yscale("log")
    ax.set_xlabel("penalty M for reaching an outer circle")
    ax.set_ylabel("probability that a run fails (leaves a domain)")
    ax2 = ax.twinx()
    ax2.semilogy(
        M,
        [r["input_bound"] for r in rows],
        "s--" if len(M) > 1 else "s",
        color="tab:blue",
        ms=5,
        label="input bound: largest ‖u‖ the law asks for (right axis)",
    )
    ax2.set_ylabel("largest control input sup‖u_M‖", color="tab:blue")
    from matplotlib.ticker import FuncFormatter

    for a in (ax2.yaxis,):  # plain numbers (2, 3, 10, 60), not "2×10⁰, 6×10¹"
        a.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        a.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    if len(M) == 1:  # a readable axis around a single M
        ax.set_xlim(max(0.0, M[0] - 2.0), M[0] + 2.0)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(
        h1 + h2,
        l1 + l2,
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=1,
        frameon=False,
    )
    ax.set_title("Section VI trade-off: failure probability against input bound", fontsize=9)
    ax = axes[1]
    for r, col in zip(rows, COLORS * 4):
        p = np.array(
            [
                (a if a is not None else np.nan, b if b is not None else np.nan)
                for a, b, _ in r["per_domain_p_out"]
            ]
        )
        if p.size:
            ax.plot(p[:, 1], p[:, 0], "o", color=col, ms=3, label=f"M = {r['M']:g}")
    vals = [
        v
        for r in rows
        for a, b, _ in r["per_domain_p_out"]
        for v in (a, b)
        if v is not None and v > 0
    ]
    lo = 0.5 * min(vals) if vals else 1e-4
    ax.plot([lo, 1], [lo, 1], "k:", lw=0.8, label="measured = exact")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, 1.25)  # room above 1: a domain every run leaves sits at (p, 1), not on the edge
    ax.set_ylim(lo, 1.25)
    ax.set_title("each domain: measured outer exits against the exact probability", fontsize=9)
    ax.set_xlabel("exact probability of leaving the domain through its outer circle")
    ax.set_ylabel("measured frequency of such exits")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def save_all(folder, scenario, plan, studies, sweep_rows=None) -> list[str]:
    """Write fan.png, histograms.png, domain_energy.png (and bounded.png) into ``folder``."""
    from srhc_drake.core.outputs import save_figure

    plt = _plt()
    out = Path(folder)
    paths = []
    for name, fig in (
        ("fan.png", fan_figure(scenario, plan, studies)),
        ("histograms.png", histogram_figure(studies)),
        ("domain_energy.png", domain_energy_figure(studies)),
    ):
        save_figure(fig, out / name, "--png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        paths.append(str(out / name))
    if sweep_rows:
        fig = bounded_figure(sweep_rows)
        save_figure(fig, out / "bounded.png", "--png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        paths.append(str(out / "bounded.png"))
    return paths
