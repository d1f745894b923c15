"""The aerial robot, measured: what survives of the guarantee as bandwidth and wind vary.

For each inner-loop weight q_v (bandwidth :meth:`srhc_drake.quadrotor.VelocityLQR.bandwidth`) and
wind intensity σ_w, ``runs`` seeded Drake runs of :class:`srhc_drake.quadrotor.QuadrotorVehicle`
in ``scenario.inflated(QUADROTOR_MARGIN)`` under the bounded law with the receding-horizon planner
(recovery replans after an outer exit), each until the goal, a failed recovery or ``t_max``.
Per cell: collisions (the centre of mass closer than the margin to an obstacle or the boundary of
the *original* world, on the logged path) with the Clopper–Pearson 95 % interval, runs reaching
the goal, outer exits (recoveries) per run, failed recoveries, mean arrival and energy of the runs
that arrive. Beside it the point robot (batch engine, same inflated world, same law and plan,
noise σ of the scenario): its outer-exit rate and arrival, the reference the vehicle is compared
with. The point robot's noise is a velocity disturbance σ dW; the quadrotor's is a wind force
m σ_w dW: the same scene, not the same noise model (docs/robots.md §2).

``python -m analysis.aerial --runs N --json P --png P`` writes the record and its chart.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from analysis.robots import public
from srhc_drake.outputs import save_figure, write_text

__all__ = ["aerial_study", "plot_aerial"]


def aerial_study(scenario, *, q_vs=(1.0, 10.0, 100.0), winds=(0.5, 2.0), runs=5, t_max=15.0,
                 batch_runs=2000, seed=0) -> dict:  # fmt: skip
    """The study of the module docstring; a JSON-ready dict."""
    from analysis.statistics import clopper_pearson
    from diagrams.builder import build_navigation_diagram, simulate
    from diagrams.robots import QUADROTOR_MARGIN
    from srhc_drake.engine import simulate_scenario
    from srhc_drake.plan_selection import plan_scenario
    from srhc_drake.quadrotor import QuadrotorVehicle

    world = scenario.inflated(QUADROTOR_MARGIN)
    t0 = time.perf_counter()
    plan = plan_scenario(world)
    b = simulate_scenario(world, plan, batch_runs, seed, "bounded", t_max=t_max)
    outer_b = np.where(b.valid(), b.seg_exit == 1, False).sum(axis=1)
    point = {
        "runs": int(b.n_paths),
        "goal": int(b.goal.sum()),
        "outer_exits_per_run": float(outer_b.mean()),
        "collisions": int(np.sum(b.min_clearance <= 0)),
        "arrival_mean": float(b.arrival_time[b.goal].mean()) if b.goal.any() else math.nan,
        "energy_mean": float(b.energy[b.goal].mean()) if b.goal.any() else math.nan,
    }
    cells = []
    for q_v in q_vs:
        for w in winds:
            veh = QuadrotorVehicle(q_v=q_v, wind_sigma=w)
            plant = veh.build(world)
            nav = build_navigation_diagram(world, controller="bounded", plant=plant)
            rs = []
            for s in range(runs):
                try:
                    r = simulate(world, s, nav=nav, t_max=t_max)
                except RuntimeError as exc:  # the integrator gave up (the vehicle diverged)
                    rs.append({"termination": "diverged", "error": str(exc)[:120]})
                    continue
                body = scenario.clearance(r.x) - QUADROTOR_MARGIN
                rs.append(
                    {
                        "termination": r.termination,
                        "collided": bool(body.min() <= 0),
                        "min_clearance": float(body.min()),
                        "recoveries": int(r.recoveries),
                        "failed_recovery": bool(r.failure),
                        "arrival": float(r.markov.arrival_time),
                        "energy": float(r.markov.energy),
                        "sim_seconds": float(r.sim_time),
                        "wall_seconds": float(r.wall_time),
                    }
                )
            ok = [x for x in rs if "collided" in x]
            coll = sum(x["collided"] for x in ok) + sum(x["termination"] == "diverged" for x in rs)
            lo, hi = clopper_pearson(coll, len(rs))
            goal = [x for x in ok if x["termination"] == "goal"]
            cells.append(
                {
                    "q_v": q_v,
                    "bandwidth": plant.loop.bandwidth(),
                    "wind_sigma": w,
                    "runs": len(rs),
                    "collisions": int(coll),
                    "collision_ci": [lo, hi],
                    "goal": len(goal),
                    "recoveries_per_run": float(np.mean([x["recoveries"] for x in ok]))
                    if ok
                    else math.nan,
                    "failed_recoveries": int(sum(x["failed_recovery"] for x in ok)),
                    "diverged": int(sum(x["termination"] == "diverged" for x in rs)),
                    "arrival_mean": float(np.mean([x["arrival"] for x in goal]))
                    if goal
                    else math.nan,
                    "energy_mean": float(np.mean([x["energy"] for x in goal]))
                    if goal
                    else math.nan,
                    "runs_detail": rs,
                }
            )
    return {
        "scenario": scenario.name,
        "margin": QUADROTOR_MARGIN,
        "controller": "bounded",
        "M": float(scenario.controller.M),
        "t_max": t_max,
        "point_robot_batch": point,
        "cells": cells,
        "seconds": time.perf_counter() - t0,
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }


def plot_aerial(study: dict, path) -> Path:
    """Collision rate (with its Clopper–Pearson interval) and goal fraction against the loop's
    bandwidth, one line per wind intensity; the point robot's goal fraction as a reference."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6), dpi=120)
    for w in sorted({c["wind_sigma"] for c in study["cells"]}):
        cs = [c for c in study["cells"] if c["wind_sigma"] == w]
        bw = [c["bandwidth"] for c in cs]
        rate = [c["collisions"] / c["runs"] for c in cs]
        err = [[r - c["collision_ci"][0] for r, c in zip(rate, cs, strict=True)],
               [c["collision_ci"][1] - r for r, c in zip(rate, cs, strict=True)]]  # fmt: skip
        a1.errorbar(bw, rate, yerr=err, marker="o", capsize=3, label=f"σ_w = {w:g}")
        a2.plot(bw, [c["goal"] / c["runs"] for c in cs], "o-", label=f"σ_w = {w:g}")
    p = study["point_robot_batch"]
    a2.axhline(p["goal"] / p["runs"], color="0.4", ls="--", label="point robot (batch)")
    for a, t in ((a1, "collision rate (95 % CI)"), (a2, "fraction reaching the goal")):
        a.set_xscale("log")
        a.set_xlabel("velocity-loop bandwidth [1/s]")
        a.set_title(t, fontsize=9)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    n = study["cells"][0]["runs"]
    fig.suptitle(f"quadrotor on {study['scenario']}, {n} Drake runs per point", fontsize=9)
    fig.tight_layout()
    path = save_figure(fig, path)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    from srhc_drake.scenario import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="sphere_world_3d")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--t-max", type=float, default=15.0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--png", default=None)
    a = ap.parse_args(argv)
    st = aerial_study(load_scenario(a.scenario), runs=a.runs, t_max=a.t_max)
    if a.png:
        plot_aerial(st, a.png)
    text = json.dumps(public(st), indent=1, allow_nan=False)
    if a.json:
        write_text(a.json, text + "\n", "--json")
    for c in st["cells"]:
        print({k: v for k, v in c.items() if k != "runs_detail"})
    print(st["point_robot_batch"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
