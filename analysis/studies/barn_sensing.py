"""The BARN study with sensing (``srhc barn --sensing R``): the posts are unknown until sensed.

The sensing model of :mod:`srhc_drake.planning.world_sensing` (a shape is known once any part of
it is within the sensing radius ρ of a sensed point; at a switch the sensed ball is
``B(x_i, ρ − ε_i)``, what every point of the reached ε-sphere senses). The receding horizon,
replayed once per world (the domain sequence is the same for every run of the exact law, which
never leaves through an outer sphere; :func:`srhc_drake.planning.sensing.plan_with_sensing` has
the argument): from the start (and later from the last reached ε-ball) a grid shortest path to
the goal in the *known* world (the unknown space counted free; the corridor plan's ladder of
clearances), then domains along it as in the corridor plan with

    R_i = min(c_K(x_i) − ε_c − margin − ρ_f, reach(x_i) − margin − ρ_f, R_max)

(c_K the known world's certified clearance, reach the sensed-ball rule, ρ_f the footprint), each
containing the previous ε-ball, until the sensed region ends (a *window*); the ε-balls of the
window are sensed and the next window is planned from its last one. Every domain meets no post,
known or not (Proposition 1 of docs/sensing.md). The runs: the continuous-time batch engine on the
World path against the true discs (inflated by the footprint), the exact law with the time
penalty, as the full-knowledge study.
"""

from __future__ import annotations

import math
import time

import numpy as np

from srhc_drake.analysis.statistics import clopper_pearson
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain

__all__ = ["barn_sensing_study", "sensing_plan", "sensing_markdown_table"]

#: the goal ball's radius (the engine's goal domain ε)
GOAL_EPS = 0.1
#: the most windows (replans) before a world is reported as not reaching the goal
MAX_WINDOWS = 400


def _window(known, sen, prev, eprev, goal, st):
    """The domains of one window from the ε-ball (prev, eprev) (module docstring); [] if none."""
    from srhc_drake.analysis.studies.barn_worlds import grid_path

    fp = st.footprint
    h2 = st.resolution / 2
    ladder = [(st.resolution, fp + v) for v in (0.3, 0.2, 0.12)]
    ladder += [(h2, fp + v) for v in (0.1, 0.08, 0.06, 0.05, 0.04)]
    for res, rho in ladder:
        path = grid_path(known, prev, goal, rho, res)
        if path is None:
            continue
        doms = _chain_known(known, sen, path, prev, eprev, goal, st, res)
        if doms:
            return doms
    return []


def _chain_known(known, sen, path, prev, eprev, goal, st, res):
    fp = st.footprint
    err = known.error_bound
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    ss = np.arange(0.0, s[-1], res / 2)
    dense = np.vstack([np.column_stack([np.interp(ss, s, path[:, 0]),
                                        np.interp(ss, s, path[:, 1])]), goal])  # fmt: skip
    sd = np.concatenate([ss, [s[-1]]])
    Rall = np.minimum(
        np.minimum(known.clearance(dense) - err, sen.reach(dense)) - st.margin - fp, st.R_max
    )
    Eall = np.minimum(st.eps, 0.4 * Rall)
    last = len(dense) - 1

    def fits(i, p, e):
        return Rall[i] > 0 and np.linalg.norm(dense[i] - p) + e < Rall[i] - st.margin

    out = []
    p, e, i_prev = np.asarray(prev, float), float(eprev), 0
    while True:
        goal_fits = fits(last, p, e) and Rall[last] > GOAL_EPS + st.margin
        if goal_fits and sd[last] - sd[i_prev] <= st.spacing * 1.5:
            out.append(Domain(np.asarray(goal, float), float(Rall[last]), GOAL_EPS, is_goal=True))
            return out
        best = None
        for i in range(i_prev + 1, last):
            if sd[i] - sd[i_prev] > st.spacing:
                break
            if fits(i, p, e):
                best = i
        if best is None:
            return out
        out.append(Domain(dense[best].copy(), float(Rall[best]), float(Eall[best])))
        p, e, i_prev = dense[best], float(Eall[best]), best


def sensing_plan(world, start, goal, st, radius: float) -> tuple[list, dict]:
    """(domains, info): the replayed sensing receding horizon of one world (module docstring);
    info has ``reached_goal``, ``windows``, ``known`` (shapes known at the end) and ``reason``."""
    from srhc_drake.analysis.studies.barn_worlds import check_domains
    from srhc_drake.planning.world_sensing import WorldSensing

    sen = WorldSensing(world, radius)
    sen.sense(start, 0.0)
    doms: list = []
    prev, eprev = np.asarray(start, float), 0.0
    reason = ""
    for w in range(MAX_WINDOWS):
        win = _window(sen.known_world(), sen, prev, eprev, goal, st)
        if not win:
            reason = f"no domain from the ε-ball at {np.round(prev, 3).tolist()}"
            break
        for d in win:
            doms.append(d)
            if not d.is_goal:
                sen.sense(d.center, d.eps)
        if doms[-1].is_goal:
            info = check_domains(world, doms, start, st.footprint)
            info.update({"reached_goal": True, "windows": w + 1, "known": int(sen.known.sum())})
            return doms, info
        prev, eprev = doms[-1].center, doms[-1].eps
    else:
        reason = f"no goal after {MAX_WINDOWS} windows"
    return doms, {"reached_goal": False, "certified": False, "reason": reason,
                  "windows": MAX_WINDOWS, "known": int(sen.known.sum())}  # fmt: skip


def barn_sensing_study(ids, *, runs: int, seed: int, settings, radius: float, rate=None,
                       u_max=None, progress=None) -> dict:  # fmt: skip
    """Rows and summary of the BARN worlds ``ids`` with sensing radius ``radius`` (module
    docstring); continuous time only."""
    from srhc_drake.analysis.studies.barn_worlds import (
        SUCCESS_RADIUS,
        TIME_LIMIT,
        barn_world,
        challenge_score,
        optimal_time,
    )
    from srhc_drake.engine.api import simulate_batch
    from srhc_drake.world.barn import BARN_GOAL, BARN_START

    if rate is not None or u_max is not None:
        raise InputError(
            "sensing", "the BARN sensing study runs in continuous time; --rate with --sensing "
            "in a World is not implemented"
        )  # fmt: skip
    radius = float(radius)
    if not (math.isfinite(radius) and radius > 0):
        raise InputError("sensing", f"must be a positive radius (m), got {radius!r}")
    st = settings
    rows = []
    for n in ids:
        world = barn_world(n)
        L, ot = optimal_time(n)
        t0 = time.perf_counter()
        doms, info = sensing_plan(world, BARN_START, BARN_GOAL, st, radius)
        row = {"world": int(n), "L": L, "OT": ot, "sensing_radius": radius,
               "plan_seconds": time.perf_counter() - t0, **info}  # fmt: skip
        row["domains"] = len(doms)
        row["plan"] = [[*map(float, d.center), float(d.R), float(d.eps)] for d in doms]
        if not info["reached_goal"] or not info.get("certified"):
            row.update({"runs": 0, "success": 0.0, "score": 0.0})
            rows.append(row)
            continue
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
        goal = (res.termination == 0) & (np.linalg.norm(end - BARN_GOAL, axis=1) <= SUCCESS_RADIUS)
        arrival = np.where(goal, res.t_end, np.nan)
        success = goal & ~coll & (res.t_end < TIME_LIMIT)
        lo, hi = clopper_pearson(k, runs)
        row.update({
            "runs": runs, "collisions": k, "collision_ci95": [lo, hi],
            "timeouts": int(np.sum(res.termination == 2)),
            "success": float(success.mean()),
            "arrival_mean": float(np.nanmean(arrival)) if goal.any() else math.nan,
            "score": float(challenge_score(success, arrival, ot).mean()),
            "min_clearance": float(np.min(res.min_clearance)), "cpu_seconds": cpu,
            "arrival_sample": [float(a) for a in arrival[:200]],
        })  # fmt: skip
        rows.append(row)
        if progress is not None:
            progress(row)
    ok = [r for r in rows if r.get("runs", 0)]
    summary = {
        "worlds": len(rows),
        "planned": sum(1 for r in rows if r.get("reached_goal")),
        "certified": sum(1 for r in rows if r.get("certified")),
        "runs_per_world": runs,
        "sensing_radius": radius,
        "collisions": int(sum(r["collisions"] for r in ok)),
        "worlds_success_ge_99": sum(1 for r in ok if r["success"] >= 0.99),
        "mean_score": float(np.mean([r["score"] for r in rows])) if rows else math.nan,
        "plan_seconds_median": float(np.median([r["plan_seconds"] for r in rows])),
        "plan_seconds_max": float(np.max([r["plan_seconds"] for r in rows])),
    }
    return {"mode": "sensing", "settings": st.__dict__.copy(), "seed": seed, "rows": rows,
            "summary": summary}  # fmt: skip


def sensing_markdown_table(doc: dict) -> str:
    """The per-world table of a sensing study and its summary line, in markdown."""
    head = (
        "| world | plan s | windows | domains | known posts | collisions (95 % CI) | success | "
        "mean AT s | score |\n|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in doc["rows"]:
        ci = r.get("collision_ci95", [math.nan, math.nan])
        lines.append(
            f"| {r['world']} | {r['plan_seconds']:.2f} | {r.get('windows', 0)} | "
            f"{r.get('domains', 0)} | {r.get('known', 0)} | {r.get('collisions', '-')} / "
            f"{r.get('runs', 0)} [{ci[0]:.2g}, {ci[1]:.2g}] | {100 * r.get('success', 0):.1f} % | "
            f"{r.get('arrival_mean', math.nan):.2f} | {r.get('score', 0):.3f} |"
            + ("" if r.get("reached_goal") else f" {r.get('reason', '')}")
        )
    s = doc["summary"]
    lines.append("")
    lines.append(
        f"sensing radius {s['sensing_radius']:g} m: {s['planned']}/{s['worlds']} reach the goal "
        f"in the replay, {s['collisions']} collisions in {s['runs_per_world']} runs per world, "
        f"{s['worlds_success_ge_99']} worlds with success >= 99 %, mean score "
        f"{s['mean_score']:.3f}, plan median {s['plan_seconds_median']:.2f} s / max "
        f"{s['plan_seconds_max']:.2f} s"
    )
    return "\n".join(lines)
