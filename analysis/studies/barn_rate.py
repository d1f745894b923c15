"""The BARN study at a control rate (``srhc barn --rate HZ --u-max U [--footprint R]``).

Per world N: for each rate of :data:`LADDER` up to the one asked (and that one), the design's
shell w and buffers δ (obstacles), δ_W (workspace boundary) of
:func:`srhc_drake.sampled.world_design.rate_buffers` (risk limit ``risk`` per run, t_max = the
challenge's 100 s), the corridor plan in the world padded by the footprint plus max(δ, δ_W) + w
(:func:`srhc_drake.analysis.studies.barn_worlds.corridor_plan`) and its check
(:func:`~srhc_drake.sampled.world_design.design_for_world`: every recovery ball keeps δ from the
obstacles inflated by the footprint and δ_W from the shrunk workspace, by the world's certified
clearance). The lowest rate that plans is reported with the numbers that decided each rate
(the pads against the widest passage: a rate fails where footprint + pad + clearance margin
leaves no room for a domain).

At the rate asked, ``runs`` sampled-data runs of the design (:func:`srhc_drake.engine.sampled.
simulate_sampled` on its World path: held commands, exact Gaussian periods, the conservative
Brownian-bridge collision bound against the true discs inflated by the footprint). The robot: the
point dx = u dt + σ dW, σ = s·I, ‖u‖ ≤ u_max; it is also the unicycle's look-ahead point p
(:mod:`srhc_drake.robots.unicycle`: p obeys this SDE exactly for any heading, ‖u‖ ≤ u_max is the
speed bound of the vehicle), whose body lies in the disc of radius ℓ + r_b about p — the
``footprint``. The law: the time-penalised exact law (q = ``time_penalty``) saturated at u_max
(the design's command, :func:`~srhc_drake.sampled.commands.sampled_control_row_q`). Reported per
world: collisions with their Clopper–Pearson 95 % interval, the proven per-run bound ``risk_bound``
(for runs whose samples are all covered) with the runs that had an uncovered or lost sample, success
(the goal ball reached before 100 s, no collision), arrival and the challenge score.
"""

from __future__ import annotations

import math
import time

import numpy as np

from srhc_drake.analysis.statistics import clopper_pearson
from srhc_drake.core.errors import InputError, PlanningError

__all__ = ["LADDER", "barn_rate_study", "rate_markdown_table"]

#: the rates tried for the lowest one that plans (Hz)
LADDER = (20.0, 50.0, 100.0)


def _plan_at(n: int, world, st, rate: float, u_max: float, risk: float, t_max: float):
    """(record, domains, design) of world n at one rate; domains/design None when it does not
    plan."""
    from dataclasses import replace

    from srhc_drake.analysis.studies.barn_worlds import corridor_plan
    from srhc_drake.sampled.world_design import design_for_world, rate_buffers
    from srhc_drake.world.barn import BARN_GOAL, BARN_START

    b = rate_buffers(world, rate_hz=rate, u_max=u_max, s=st.s, t_max=t_max, risk=risk)
    pad = max(b["pad_obstacles"], b["pad_workspace"])
    rec = {
        "rate_hz": rate,
        "shell": b["shell"],
        "buffer": b["buffer"],
        "buffer_workspace": b["buffer_workspace"],
        "pad": pad,
        "needs_clearance": st.footprint + pad + st.margin,
    }
    t0 = time.perf_counter()
    doms, info = corridor_plan(
        world, BARN_START, BARN_GOAL, replace(st, footprint=st.footprint + pad)
    )
    rec["plan_seconds"] = time.perf_counter() - t0
    if doms is None or not info.get("certified"):
        rec.update({"planned": False, "reason": info.get("reason", "")})
        return rec, None, None
    try:
        des = design_for_world(
            world, doms, BARN_START, rate_hz=rate, u_max=u_max, s=st.s, t_max=t_max, risk=risk,
            footprint=st.footprint, time_penalty=st.time_penalty, name=f"barn_{n}",
        )  # fmt: skip
    except (InputError, PlanningError) as exc:
        rec.update({"planned": False, "reason": str(exc)})
        return rec, None, None
    rec.update({"planned": True, "domains": len(doms), "risk_bound": des.risk_bound})
    return rec, doms, des


def barn_rate_study(
    ids, *, runs: int, seed: int, settings, rate: float, u_max: float | None, risk: float = 1e-3,
    progress=None,
) -> dict:  # fmt: skip
    """Rows and summary of the BARN worlds ``ids`` at ``rate`` (module docstring)."""
    from srhc_drake.analysis.studies.barn_worlds import (
        SUCCESS_RADIUS,
        TIME_LIMIT,
        barn_world,
        challenge_score,
        optimal_time,
    )
    from srhc_drake.engine.sampled import GOAL, simulate_sampled
    from srhc_drake.sampled.world_design import world_design_dict
    from srhc_drake.world.barn import BARN_GOAL, BARN_START

    st = settings
    rate = float(rate)
    if not (math.isfinite(rate) and rate > 0):
        raise InputError("rate", f"must be a positive number of Hz, got {rate!r}")
    if u_max is None:
        raise InputError("u_max", "a control rate needs --u-max (the input bound, m/s)")
    u_max = float(u_max)
    if not (math.isfinite(u_max) and u_max > 0):
        raise InputError("u_max", f"must be a positive speed, got {u_max!r}")
    rates = sorted({r for r in LADDER if r <= rate} | {rate})
    rows = []
    for n in ids:
        world = barn_world(n)
        L, ot = optimal_time(n)
        ladder = []
        for r in rates:  # ascending, the last is ``rate``: its plan and design are kept
            rec, doms, des = _plan_at(n, world, st, r, u_max, risk, TIME_LIMIT)
            ladder.append(rec)
        lowest = next((x["rate_hz"] for x in ladder if x["planned"]), None)
        row = {
            "world": int(n), "L": L, "OT": ot, "rate_hz": rate, "u_max": u_max,
            "lowest_rate_planned": lowest, "rates": ladder,
            "plan_seconds": ladder[-1]["plan_seconds"],
        }  # fmt: skip
        if des is None:
            row.update({"domains": 0, "runs": 0, "success": 0.0, "score": 0.0,
                        "certified": False, "reason": ladder[-1].get("reason", "")})  # fmt: skip
            rows.append(row)
            continue
        row.update({"domains": len(doms), "certified": True, "design": world_design_dict(des)})
        row["plan"] = [[*map(float, d.center), float(d.R), float(d.eps)] for d in doms]
        t0 = time.process_time()
        res = simulate_sampled(
            des.plan.domains, BARN_START, rate_hz=rate, n_paths=runs, seed=seed + n,
            law=des.law_params, shell=des.shell, s=st.s, t_max=TIME_LIMIT, world=world,
            footprint=st.footprint, cover=(des.buffer, des.buffer_workspace),
            shell_rate=des.shell_rate, law_tables=des.law_tables,
        )  # fmt: skip
        cpu = time.process_time() - t0
        coll = res.collision
        k = int(coll.sum())
        goal = res.termination == GOAL
        end = res.seg_x_exit[np.arange(runs), np.maximum(res.n_segments - 1, 0)]
        near = np.linalg.norm(end - BARN_GOAL, axis=1) <= SUCCESS_RADIUS
        success = goal & near & ~coll & (res.t_end < TIME_LIMIT)
        arrival = np.where(goal, res.t_end, np.nan)
        score = challenge_score(success, arrival, ot)
        lo, hi = clopper_pearson(k, runs)
        row.update({
            "runs": runs,
            "collisions": k,
            "collision_ci95": [lo, hi],
            "risk_bound": des.risk_bound,
            "uncovered": int(res.uncovered.sum()),
            "lost": int(res.lost.sum()),
            "timeouts": int(np.sum(res.termination == 2)),
            "success": float(success.mean()),
            "arrival_mean": float(np.nanmean(arrival)) if goal.any() else math.nan,
            "arrival_max": float(np.nanmax(arrival)) if goal.any() else math.nan,
            "score": float(score.mean()),
            "min_clearance": float(np.min(res.min_clearance)),
            "ledger_mean": float(res.ledger.mean()),
            "samples": int(res.n_samples.sum()),
            "cpu_seconds": cpu,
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
        "rate_hz": rate,
        "u_max": u_max,
        "risk_limit": risk,
        "collisions": int(sum(r["collisions"] for r in ok)),
        "worlds_success_ge_99": sum(1 for r in ok if r["success"] >= 0.99),
        "mean_score": float(np.mean([r["score"] for r in rows])) if rows else math.nan,
        "lowest_rate_counts": {
            str(r): sum(1 for x in rows if x["lowest_rate_planned"] == r) for r in rates
        },
        "plan_seconds_median": float(np.median([r["plan_seconds"] for r in rows])),
        "plan_seconds_max": float(np.max([r["plan_seconds"] for r in rows])),
    }
    return {
        "mode": "rate", "settings": st.__dict__.copy(), "seed": seed, "rows": rows,
        "summary": summary,
    }  # fmt: skip


def _rate_cell(rec: dict) -> str:
    mark = "plans" if rec["planned"] else "no"
    return f"{rec['rate_hz']:g} Hz: w {rec['shell']:.3f}, δ {rec['buffer']:.3f} ({mark})"


def rate_markdown_table(doc: dict) -> str:
    """The per-world table of a rate study and its summary line, in markdown."""
    head = (
        "| world | lowest rate | buffers per rate (shell w, buffer δ) | domains | collisions "
        "(95 % CI) | risk bound | success | mean AT s | score |\n|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in doc["rows"]:
        ci = r.get("collision_ci95", [math.nan, math.nan])
        low = r["lowest_rate_planned"]
        lines.append(
            f"| {r['world']} | {'-' if low is None else f'{low:g} Hz'} | "
            f"{'; '.join(_rate_cell(x) for x in r['rates'])} | {r.get('domains', 0)} | "
            f"{r.get('collisions', '-')} / {r.get('runs', 0)} [{ci[0]:.2g}, {ci[1]:.2g}] | "
            f"{r.get('risk_bound', math.nan):.2g} | {100 * r.get('success', 0):.1f} % | "
            f"{r.get('arrival_mean', math.nan):.2f} | {r.get('score', 0):.3f} |"
        )
    s = doc["summary"]
    lines.append("")
    lines.append(
        f"{s['planned']}/{s['worlds']} planned at {s['rate_hz']:g} Hz (u_max {s['u_max']:g}), "
        f"{s['collisions']} collisions in {s['runs_per_world']} runs per world (risk limit "
        f"{s['risk_limit']:g} per run), {s['worlds_success_ge_99']} worlds with success >= 99 %, "
        f"mean score {s['mean_score']:.3f}; lowest rate that plans: "
        + ", ".join(f"{k} Hz: {v}" for k, v in s["lowest_rate_counts"].items())
    )
    return "\n".join(lines)
