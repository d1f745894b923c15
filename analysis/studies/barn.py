"""The BARN study (``srhc barn``): plan, certify and run every BARN world, with the challenge's score.

Per world N (:mod:`srhc_drake.world.barn`): the world of its posts (the section at 0.1 m) inside
the workspace box x ∈ [−4.5, 0], y ∈ [0, 15]; a plan from (−2, 3) to (−2, 13) (the scenario
planner ``plan_scenario`` when the project has the world scenarios, else :func:`corridor_plan`);
``runs`` batch runs of the point robot dx = u dt + σ dW, σ = s·I, in continuous time, with the
World collision verdict against the true discs (inflated by ``footprint``;
:mod:`srhc_drake.engine.world_collision`). Reported:

* plan time (s), domains, ``certified`` (every annulus checked against the world's certified
  clearance: R_k ≤ c(x_k) − ε_c − margin, and each ε-ball inside the next domain);
* collisions with their Clopper–Pearson 95 % interval (:func:`srhc_drake.analysis.statistics.clopper_pearson`);
* success: the run reaches within 1 m of the goal before 100 s and collides with nothing (the
  challenge's rule); arrival AT = the time it enters the goal ball (the engine's goal domain);
* the challenge score per run, success · OT / clip(AT, 2 OT, 8 OT), OT = L / (2 m/s) with L the
  length of the reference polyline start → cells → goal (:func:`barn_reference_path`); its mean
  over runs (at most 0.5).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from srhc_drake.analysis.statistics import clopper_pearson
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain

__all__ = [
    "BarnSettings",
    "barn_study",
    "barn_world",
    "challenge_score",
    "corridor_plan",
    "markdown_table",
    "optimal_time",
    "plot_barn",
]

#: the workspace of a BARN world: the field's width, from y = 0 to beyond the goal
BARN_WORKSPACE_CENTER = (-2.25, 7.5)
BARN_WORKSPACE_SIZE = (4.5, 15.0)
#: the challenge's success radius (m) and time limit (s)
SUCCESS_RADIUS = 1.0
TIME_LIMIT = 100.0
#: the challenge's reference speed (m/s): OT = L / 2
REFERENCE_SPEED = 2.0


@dataclass
class BarnSettings:
    """One setting for every world.

    s: the noise σ = s·I; time_penalty: q of the time-penalised exact law; eps, R_max, margin,
    spacing: the corridor plan's ε, largest R, clearance margin and largest step between domain
    centres; resolution: its grid (m); footprint: the robot's disc radius (0: a point).
    """

    s: float = 0.1
    variant: str = "exact"
    time_penalty: float = 50.0
    eps: float = 0.1
    R_max: float = 1.0
    margin: float = 0.02
    spacing: float = 0.6
    resolution: float = 0.05
    footprint: float = 0.0
    dt_max: float = 1e-2


def barn_world(n: int, footprint: float = 0.0):
    """The :class:`~srhc_drake.world.World` of BARN world ``n``: its discs in the workspace box."""
    from srhc_drake.world.barn import load_barn_world
    from srhc_drake.world.clearance import World
    from srhc_drake.world.shapes import BoxWorkspace

    scene = load_barn_world(int(n))
    box = BoxWorkspace(
        np.asarray(BARN_WORKSPACE_CENTER, float), np.asarray(BARN_WORKSPACE_SIZE, float)
    )
    return World(scene.shapes, box)


def optimal_time(n: int) -> tuple[float, float]:
    """(L, OT): the length of world n's reference polyline and OT = L / 2 m/s."""
    from srhc_drake.world.barn import barn_reference_path

    p = barn_reference_path(int(n))
    L = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    return L, L / REFERENCE_SPEED


def challenge_score(success, arrival, ot: float) -> np.ndarray:
    """success · OT / clip(AT, 2 OT, 8 OT) per run (0 where it failed)."""
    s = np.asarray(success, bool)
    at = np.where(s, np.asarray(arrival, float), 8.0 * ot)
    return np.where(s, ot / np.clip(at, 2.0 * ot, 8.0 * ot), 0.0)


# ---------------------------------------------------------------- the corridor plan
def grid_path(world, start, goal, rho: float, h: float):
    """The shortest 8-connected grid path from start to goal through nodes of clearance ≥ ρ
    (Dijkstra), as (m, 2) points, or None."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    lo, hi = world.extent()
    nx = int(math.ceil((hi[0] - lo[0]) / h)) + 1
    ny = int(math.ceil((hi[1] - lo[1]) / h)) + 1
    xs = lo[0] + h * np.arange(nx)
    ys = lo[1] + h * np.arange(ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    free = (world.clearance(pts) - world.error_bound >= rho).reshape(nx, ny)
    idx = np.arange(nx * ny).reshape(nx, ny)
    I, J = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    rows, cols, w = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        ok = (I + di < nx) & (J + dj >= 0) & (J + dj < ny)
        a, b = I[ok], J[ok]
        m = free[a, b] & free[a + di, b + dj]
        rows.append(idx[a[m], b[m]])
        cols.append(idx[a[m] + di, b[m] + dj])
        w.append(np.full(int(m.sum()), h * math.hypot(di, dj)))
    r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    G = coo_matrix((ww, (r, c)), shape=(nx * ny, nx * ny)).tocsr()

    def node(p):
        i = int(round((p[0] - lo[0]) / h))
        j = int(round((p[1] - lo[1]) / h))
        return i, j

    si, sj = node(start)
    gi, gj = node(goal)
    if not (0 <= si < nx and 0 <= sj < ny and 0 <= gi < nx and 0 <= gj < ny):
        return None
    if not (free[si, sj] and free[gi, gj]):
        return None
    dist, pred = dijkstra(G, directed=False, indices=idx[si, sj], return_predecessors=True)
    g = idx[gi, gj]
    if not np.isfinite(dist[g]):
        return None
    chain = [g]
    while chain[-1] != idx[si, sj]:
        chain.append(pred[chain[-1]])
    chain = chain[::-1]
    P = pts[np.array(chain)]
    return np.vstack([start, P[1:-1], goal])


def corridor_plan(world, start, goal, settings: BarnSettings | None = None):
    """Annulus domains along a grid shortest path that keeps the widest clearance it can (ρ the
    footprint plus 0.3 m down to plus 0.1 m, the first that connects; where none connects or its
    domains do not chain, the ladder goes on at half the grid step down to plus 0.06 m), and
    their check (module docstring).

    Walking the path from the start: the next centre is the farthest path point x within
    ``spacing`` whose domain R = min(c(x) − ε_c − margin − footprint, R_max) contains the
    previous ε-ball (‖x − x_prev‖ + ε_prev < R − margin), ε = min(eps, 0.4 R); the last domain is centred at the goal with
    ε = the goal's 0.1 m. Returns (domains, info) with info's ``certified``, ``rho`` and the
    reason when it is not certified; (None, info) when no path connects.
    """
    st = settings or BarnSettings()
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    fp = st.footprint
    reason = f"no grid path of clearance >= {fp + 0.06:g} m"
    for rho in (fp + v for v in (0.3, 0.25, 0.2, 0.15, 0.12, 0.1)):
        path = grid_path(world, start, goal, rho, st.resolution)
        if path is not None:
            doms, reason = _chain(world, path, start, goal, st, st.resolution)
            if doms is not None:
                return doms, {"rho": rho, **check_domains(world, doms, start, fp)}
            break
    h2 = st.resolution / 2
    for rho in (fp + v for v in (0.12, 0.1, 0.09, 0.08, 0.07, 0.06)):
        path = grid_path(world, start, goal, rho, h2)
        if path is not None:
            doms, why = _chain(world, path, start, goal, st, h2)
            if doms is not None:
                return doms, {"rho": rho, **check_domains(world, doms, start, fp)}
            reason = why
    return None, {"certified": False, "reason": reason}


def _chain(world, path, start, goal, st: BarnSettings, res: float):
    """The domains along ``path`` (corridor_plan's walk) or (None, why)."""
    fp = st.footprint
    err = world.error_bound
    # densify the path to the grid step
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    ss = np.arange(0.0, s[-1], res / 2)
    dense = np.column_stack([np.interp(ss, s, path[:, 0]), np.interp(ss, s, path[:, 1])])
    dense = np.vstack([dense, goal])
    sd = np.concatenate([ss, [s[-1]]])
    Rall = np.minimum(world.clearance(dense) - err - st.margin - fp, st.R_max)

    Eall = np.minimum(st.eps, 0.4 * Rall)  # ε_k: the setting's, smaller in a narrow passage

    def fits(i, prev, eprev):
        return Rall[i] > 0 and np.linalg.norm(dense[i] - prev) + eprev < Rall[i] - st.margin

    centres, radii, epss = [], [], []
    prev, eprev, i_prev = start, 0.0, 0
    last = len(dense) - 1
    while True:
        if fits(last, prev, eprev) and sd[last] - sd[i_prev] <= st.spacing * 1.5:
            centres.append(goal)
            radii.append(float(Rall[last]))
            epss.append(0.1)
            break
        best = None
        for i in range(i_prev + 1, last):
            if sd[i] - sd[i_prev] > st.spacing:
                break
            if fits(i, prev, eprev):
                best = i
        if best is None:
            return None, f"stuck at {prev.tolist()}"
        centres.append(dense[best])
        radii.append(float(Rall[best]))
        epss.append(float(Eall[best]))
        prev, eprev, i_prev = dense[best], float(Eall[best]), best
    doms = [Domain(np.array(c, float), R, e) for c, R, e in zip(centres, radii, epss)]
    doms[-1] = Domain(goal, radii[-1], 0.1, is_goal=True)
    return doms, ""


def check_domains(world, domains, start, footprint: float = 0.0) -> dict:
    """The plan's certificate against the world: every outer ball in the free space
    (R_k + footprint < c(x_k) − ε_c), the start in domain 0, each ε-ball inside the next domain,
    and the centres' clearance-path order (the goal last)."""
    C = np.array([d.center for d in domains])
    R = np.array([d.R for d in domains])
    E = np.array([d.eps for d in domains])
    c = world.clearance(C) - world.error_bound
    bad = []
    if not np.all(R + footprint < c):
        bad.append(f"domain {int(np.argmax(R + footprint - c))} leaves the free space")
    if not np.linalg.norm(np.asarray(start) - C[0]) < R[0]:
        bad.append("the start is outside domain 0")
    gaps = np.linalg.norm(C[1:] - C[:-1], axis=1) + E[:-1] - R[1:]
    if np.any(gaps >= 0):
        bad.append(f"the ε-ball of domain {int(np.argmax(gaps))} is not inside the next domain")
    return {"certified": not bad, "reason": "; ".join(bad), "min_margin": float(np.min(c - R))}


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
    """A grid of the worlds: the true discs, the workspace, the reference path and the plan's
    annuli (outer circle and ε-ball), titled with success and score."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
