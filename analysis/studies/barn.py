"""The BARN study (``srhc barn``): plan, certify and run every BARN world, with the challenge's score.

Per world N (:mod:`srhc_drake.world.barn`): the world of its posts (the section at 0.1 m) inside
the workspace box x ∈ [−4.5, 0], y ∈ [0, 15]; a plan from (−2, 3) to (−2, 13) (the scenario
planner ``plan_scenario`` when the project has the world scenarios, else
:func:`~srhc_drake.analysis.studies.barn_worlds.corridor_plan`);
``runs`` batch runs of the point robot dx = u dt + σ dW, σ = s·I, in continuous time, with the
World collision verdict against the true discs (inflated by ``footprint``;
:mod:`srhc_drake.engine.world_collision`). Reported:

* plan time (s), domains, ``certified`` (every annulus checked against the world's certified
  clearance: R_k ≤ c(x_k) − ε_c − margin, and each ε-ball inside the next domain);
* collisions with their Clopper–Pearson 95 % interval (:func:`srhc_drake.analysis.statistics.clopper_pearson`);
* success: the run reaches within 1 m of the goal before 100 s and collides with nothing (the
  challenge's rule); arrival AT = the time it enters the goal ball (the engine's goal domain);
* the challenge score per run, success · OT / clip(AT, 2 OT, 8 OT), OT = L / (2 m/s) with L the
  length of the reference polyline start → cells → goal
  (:func:`~srhc_drake.world.barn.barn_reference_path`); its mean over runs (at most 0.5).

The world, the score and the corridor plan are :mod:`srhc_drake.analysis.studies.barn_worlds`'s,
shared with the sampled-data and sensing variants (:mod:`~srhc_drake.analysis.studies.barn_rate`,
:mod:`~srhc_drake.analysis.studies.barn_sensing`).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.analysis.statistics import clopper_pearson
from srhc_drake.analysis.studies.barn_worlds import (
    BARN_WORKSPACE_CENTER,
    BARN_WORKSPACE_SIZE,
    SUCCESS_RADIUS,
    TIME_LIMIT,
    BarnSettings,
    barn_world,
    challenge_score,
    check_domains,
    corridor_plan,
    optimal_time,
)
from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "barn_study",
    "markdown_table",
    "plot_barn",
]


# ---------------------------------------------------------------- the plan
def barn_plan(n: int, world, st: BarnSettings):
    """(domains, info, method): the project's scenario planner when it plans BARN worlds, else the
    corridor plan."""
    from srhc_drake.core.errors import PlanningError
    from srhc_drake.world.barn import BARN_GOAL, BARN_START

    t0 = time.perf_counter()
    note = None
    try:
        plan = _scenario_plan(n, st)
    except (InputError, PlanningError) as exc:  # reported; the corridor plan runs instead
        plan, note = None, f"plan_scenario: {exc}"
    if plan is not None:
        doms = list(plan.domains)
        info = check_domains(world, doms, BARN_START, st.footprint)
        method = "plan_scenario"
    else:
        doms, info = corridor_plan(world, BARN_START, BARN_GOAL, st)
        method = "corridor"
    info["plan_seconds"] = time.perf_counter() - t0
    if note:
        info["scenario_plan_error"] = note
    return doms, info, method


def _scenario_plan(n: int, st: BarnSettings):
    """The plan of the shipped scenario machinery for BARN world n, or None where this project
    has no world scenarios yet."""
    try:
        from srhc_drake.scenario import world_settings  # noqa: F401
    except ImportError:
        return None
    import yaml

    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import scenario_from_yaml

    sc = scenario_from_yaml(yaml.safe_dump(_scenario_dict(n, st)))
    return plan_scenario(sc, seed=0)


def _scenario_dict(n: int, st: BarnSettings) -> dict:
    return {
        "name": f"barn_{n}",
        "n": 2,
        "world": {"barn": int(n)},
        "start": [-2.0, 3.0],
        "goal": [-2.0, 13.0],
        "goal_tolerance": 0.1,
        "drift": {"kind": "zero"},
        "diffusion": {"kind": "scalar", "scale": st.s},
        "planner": {"spacing": 0.5, "eps_max": st.eps, "R_max": st.R_max},
        "controller": {"variant": st.variant, "time_penalty": st.time_penalty},
        "simulation": {"t_max": TIME_LIMIT},
    }


# ---------------------------------------------------------------- the study
def barn_study(
    worlds=None,
    *,
    runs: int = 1000,
    seed: int = 0,
    settings: BarnSettings | None = None,
    rate: float | None = None,
    u_max: float | None = None,
    sensing: float | None = None,
    progress=None,
) -> dict:
    """Plan and run every world of ``worlds`` (ids; default all shipped) with one setting; the
    per-world rows and the summary (module docstring) as a JSON-ready dict."""
    from srhc_drake.engine.api import simulate_batch
    from srhc_drake.world.barn import BARN_GOAL, BARN_START, BARN_WORLD_IDS

    st = settings or BarnSettings()
    ids = list(BARN_WORLD_IDS if worlds is None else worlds)
    if sensing is not None:
        from srhc_drake.analysis.studies.barn_sensing import barn_sensing_study

        return barn_sensing_study(
            ids, runs=runs, seed=seed, settings=st, radius=sensing, rate=rate, u_max=u_max,
            progress=progress,
        )  # fmt: skip
    if rate is not None or u_max is not None:
        from srhc_drake.analysis.studies.barn_rate import barn_rate_study

        if rate is None:
            raise InputError("rate", "--u-max needs --rate (the control rate, Hz)")
        return barn_rate_study(
            ids, runs=runs, seed=seed, settings=st, rate=rate, u_max=u_max, progress=progress
        )
    rows = []
    for n in ids:
        world = barn_world(n)
        L, ot = optimal_time(n)
        doms, info, method = barn_plan(n, world, st)
        row = {"world": int(n), "L": L, "OT": ot, "plan_method": method, **info}
        if doms is None:
            row.update({"domains": 0, "runs": 0, "success": 0.0, "score": 0.0})
            rows.append(row)
            continue
        row["domains"] = len(doms)
        row["plan"] = [[*map(float, d.center), float(d.R), float(d.eps)] for d in doms]
        t0 = time.process_time()
        res = simulate_batch(
            doms, BARN_START, n_paths=runs, seed=seed + n, variant=st.variant, s=st.s,
            t_max=TIME_LIMIT, dt_max=st.dt_max, world=world, footprint=st.footprint,
            time_penalty=st.time_penalty,
        )  # fmt: skip
        cpu = time.process_time() - t0
        coll = res.collided
        if coll is None:  # simulate_batch(world=...) records the collisions with the world
            raise RuntimeError("the batch run of a BARN world has no world collisions")
        k = int(coll.sum())
        end = res.seg_x_exit[np.arange(runs), np.maximum(res.n_segments - 1, 0)]
        near = np.linalg.norm(end - BARN_GOAL, axis=1) <= SUCCESS_RADIUS
        goal = (res.termination == 0) & near
        arrival = np.where(goal, res.t_end, np.nan)
        success = goal & ~coll & (res.t_end < TIME_LIMIT)
        score = challenge_score(success, arrival, ot)
        lo, hi = clopper_pearson(k, runs)
        row.update({
            "runs": runs,
            "collisions": k,
            "collision_ci95": [lo, hi],
            "outer_exits": int(np.sum(res.termination == 1)),
            "timeouts": int(np.sum(res.termination == 2)),
            "success": float(success.mean()),
            "arrival_mean": float(np.nanmean(arrival)) if goal.any() else math.nan,
            "arrival_max": float(np.nanmax(arrival)) if goal.any() else math.nan,
            "score": float(score.mean()),
            "min_clearance": float(np.min(res.min_clearance)),
            "path_steps": int(res.n_steps.sum()),
            "cpu_seconds": cpu,
            "steps_per_cpu_second": float(res.n_steps.sum() / cpu) if cpu > 0 else math.nan,
            "arrival_sample": [float(a) for a in arrival[:200]],
        })  # fmt: skip
        rows.append(row)
        if progress is not None:
            progress(row)
    ok = [r for r in rows if r.get("runs", 0)]
    summary = {
        "worlds": len(rows),
        "planned": sum(1 for r in rows if r.get("domains", 0)),
        "certified": sum(1 for r in rows if r.get("certified")),
        "runs_per_world": runs,
        "collisions": int(sum(r["collisions"] for r in ok)),
        "worlds_success_ge_99": sum(1 for r in ok if r["success"] >= 0.99),
        "mean_score": float(np.mean([r["score"] for r in rows])) if rows else math.nan,
        "plan_seconds_median": float(np.median([r["plan_seconds"] for r in rows])),
        "plan_seconds_max": float(np.max([r["plan_seconds"] for r in rows])),
        "steps_per_cpu_second": (
            float(sum(r["path_steps"] for r in ok) / sum(r["cpu_seconds"] for r in ok))
            if ok else math.nan
        ),
    }  # fmt: skip
    return {"settings": st.__dict__.copy(), "seed": seed, "rows": rows, "summary": summary}


def markdown_table(doc: dict) -> str:
    """The per-world table and the summary line, in markdown."""
    if doc.get("mode") == "rate":
        from srhc_drake.analysis.studies.barn_rate import rate_markdown_table

        return rate_markdown_table(doc)
    if doc.get("mode") == "sensing":
        from srhc_drake.analysis.studies.barn_sensing import sensing_markdown_table

        return sensing_markdown_table(doc)
    head = (
        "| world | plan s | domains | certified | collisions (95 % CI) | success | "
        "mean AT s | OT s | score |\n|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in doc["rows"]:
        ci = r.get("collision_ci95", [math.nan, math.nan])
        lines.append(
            f"| {r['world']} | {r['plan_seconds']:.2f} | {r.get('domains', 0)} | "
            f"{'yes' if r.get('certified') else 'no'} | {r.get('collisions', '-')} / "
            f"{r.get('runs', 0)} [{ci[0]:.2g}, {ci[1]:.2g}] | {100 * r.get('success', 0):.1f} % | "
            f"{r.get('arrival_mean', math.nan):.2f} | {r['OT']:.2f} | {r.get('score', 0):.3f} |"
        )
    s = doc["summary"]
    lines.append("")
    lines.append(
        f"{s['planned']}/{s['worlds']} planned, {s['certified']} certified, "
        f"{s['collisions']} collisions in {s['runs_per_world']} runs per world, "
        f"{s['worlds_success_ge_99']} worlds with success >= 99 %, mean score "
        f"{s['mean_score']:.3f}, plan median {s['plan_seconds_median']:.2f} s / max "
        f"{s['plan_seconds_max']:.2f} s, {s['steps_per_cpu_second']:.3g} path-steps per CPU s"
    )
    return "\n".join(lines)


def plot_barn(doc: dict, path: str, *, columns: int = 6) -> None:
    """Save :func:`barn_figure` of ``doc`` to ``path`` (PNG at 110 dpi, legend included)."""
    import matplotlib.pyplot as plt

    from srhc_drake.core.outputs import save_figure

    fig = barn_figure(doc, columns=columns)
    save_figure(fig, path, "--png", dpi=110, bbox_inches="tight")
    plt.close(fig)


def barn_figure(doc: dict, *, columns: int = 6) -> Figure:
    """A grid of the worlds: the true discs, the workspace, the reference path and the plan's
    annuli (outer circle and ε-ball), titled with success and score; one legend for the grid,
    below it (outside every panel). Returns the figure."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from srhc_drake.viz.world_figures import draw_world
    from srhc_drake.world.barn import BARN_GOAL, BARN_START, barn_reference_path

    rows = doc["rows"]
    nc = min(columns, len(rows))
    nr = -(-len(rows) // nc)
    fig, axes = plt.subplots(nr, nc, figsize=(2.0 * nc, 4.6 * nr), squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, r in zip(axes.ravel(), rows):
        world = barn_world(r["world"])
        ax.set_axis_on()
        cx, cy = BARN_WORKSPACE_CENTER
        sx, sy = BARN_WORKSPACE_SIZE
        view = (np.array([cx - sx / 2 - 0.2, cy - sy / 2 - 0.2]),
                np.array([cx + sx / 2 + 0.2, cy + sy / 2 + 0.2]))  # fmt: skip
        draw_world(ax, world, view=view, color="0.25")
        ref = barn_reference_path(r["world"])
        ax.plot(ref[:, 0], ref[:, 1], color="tab:orange", lw=0.8, ls="--")
        for c0, c1, R, e in r.get("plan", []):
            ax.add_patch(Circle((c0, c1), R, fill=False, color="tab:blue", lw=0.5, alpha=0.7))
            ax.add_patch(Circle((c0, c1), e, color="tab:green", lw=0))
        ax.plot(*BARN_START, "o", color="tab:red", ms=3)
        ax.plot(*BARN_GOAL, "*", color="tab:green", ms=6)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(
            f"world {r['world']}: {100 * r.get('success', 0):.0f} %, {r.get('score', 0):.2f}",
            fontsize=7,
        )
    # proxies in the panels' styles: the panels are too narrow for a legend each
    dot: dict[str, Any] = dict(ls="", marker="o")
    styles: list[tuple[str, dict[str, Any]]] = [
        ("post (true size)", dict(dot, ms=4, color="0.25")),
        ("workspace box", dict(color="k", lw=0.8)),
        ("plan: outer circle R_i", dict(dot, ms=8, mfc="none", mec="tab:blue", mew=0.6)),
        ("plan: target ball ε_i", dict(dot, ms=5, color="tab:green")),
        ("BARN reference path (published, not flown)", dict(color="tab:orange", lw=0.8, ls="--")),
        ("start", dict(dot, ms=4, color="tab:red")),
        ("goal", dict(ls="", marker="*", ms=7, color="tab:green")),
    ]
    handles = [Line2D([], [], label=label, **kw) for label, kw in styles]
    fig.tight_layout()
    fig.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=min(max(nc, 2), 4),
        fontsize=7,
        frameon=False,
    )
    return fig
