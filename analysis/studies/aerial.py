"""The aerial robot, measured: what survives of the guarantee as bandwidth and wind vary.

The quadrotor (:class:`srhc_drake.robots.quadrotor.QuadrotorVehicle`: Drake's quadrotor dynamics with a
wind force, the LQR velocity loop with its velocity-error (tilt) limit) flies the bounded law's
receding-horizon plan with recoveries in ``scenario.inflated(QUADROTOR_MARGIN)``. Per cell of the
grid inner-loop weight q_v (bandwidth :meth:`~srhc_drake.robots.quadrotor.VelocityLQR.bandwidth`) × wind
intensity σ_w:

* **batch** (:func:`srhc_drake.engine.aerial.simulate_aerial_batch`, ``runs`` paths of the
  stream ``seed``): collisions (the centre of mass within the margin of an obstacle or of the
  workspace boundary of the original world at a grid point, i.e. clearance ≤ 0 in the inflated
  world) with the Clopper–Pearson 95 % interval, outer exits and recoveries per run, failed
  recoveries, losses of control, runs reaching the goal within ``t_max``, arrival time and energy
  ∫ ½ |u|²/s² dt of the runs that arrive, largest tilt;
* **point robot**: the same simulator with the point plant ẋ = u + σ ξ_k/√h (σ of the scenario,
  the law's design model) driven by the same samples ξ_k as the wind of each quadrotor path
  (wind acceleration σ_w ξ_k/√h), the same plan and recoveries: the reference. Path i of the
  point and path i of every cell see the same ξ;
* **Drake cross-check**: the first ``drake_runs`` paths of each cell re-run in the Drake diagram
  (``build_navigation_diagram(..., plant=QuadrotorVehicle(...).build(world))``, seed
  ``drake_seed(seed, p)``: the same noise), compared run by run (termination, arrival, outer
  exits, energy, first switch times);
* **validation** (``validate_runs`` > 0, on the cell ``validate_cell``): that many Drake runs of
  the paths after the batch sample (seeds ``drake_seed(seed, runs + i)``: independent of it),
  their arrival times against the batch cell's by :func:`srhc_drake.analysis.studies.agreement.compare_samples`
  (KS p > 0.01, |z| ≤ 3), and the fraction reaching the goal against the batch's
  (two-proportion z).

``t_max`` must let the point robot arrive: the record gives the point's largest arrival time and
how many of its runs time out.

``python -m srhc_drake.analysis.studies.aerial --runs N --drake-runs K --validate-runs V --json P --png P`` writes
the record and its chart.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

from srhc_drake.analysis.studies.robots import public
from srhc_drake.core.checks import integer
from srhc_drake.core.markov import GOAL
from srhc_drake.core.outputs import save_figure, write_text

__all__ = ["aerial_study", "batch_summary", "drake_aerial_runs", "plot_aerial"]

QS = (1.0, 10.0, 100.0)
WINDS = (1.0, 4.0)


def batch_summary(b) -> dict:
    """The figures of one :class:`~srhc_drake.engine.aerial.QuadrotorBatchResult` (JSON-ready;
    ``_arrival`` holds the arrival sample)."""
    from srhc_drake.analysis.statistics import clopper_pearson
    from srhc_drake.analysis.studies.run_table import quadrotor_columns

    P = b.n_paths
    coll = int(np.sum(b.min_clearance <= 0.0))
    lo, hi = clopper_pearson(coll, P)
    arr = b.t_end[b.goal]
    en = b.energy[b.goal]
    return {
        "runs": int(P),
        "goal": int(b.goal.sum()),
        "timeouts": b.count("timeout"),
        "outer_ended": b.count("outer"),
        "lost_control": b.count("lost"),
        "collisions": coll,
        "collision_ci": [lo, hi],
        "min_clearance": float(np.min(b.min_clearance)),
        "outer_exits": int(b.outer_exits.sum()),
        "outer_exits_per_run": float(b.outer_exits.mean()),
        "recoveries_per_run": float(b.recoveries.mean()),
        "runs_with_outer_exit": int(np.sum(b.outer_exits > 0)),
        "failed_recoveries": int(b.failed_recovery.sum()),
        "failure_kinds": _failure_kinds(b.failures),
        "arrival_mean": float(arr.mean()) if arr.size else math.nan,
        "arrival_se": float(arr.std(ddof=1) / math.sqrt(arr.size)) if arr.size > 1 else math.nan,
        "arrival_max": float(arr.max()) if arr.size else math.nan,
        "energy_mean": float(en.mean()) if en.size else math.nan,
        "energy_median": float(np.median(en)) if en.size else math.nan,
        "tilt_max_deg": float(np.degrees(b.tilt_max.max())),
        "tilt_p99_deg": float(np.degrees(np.quantile(b.tilt_max, 0.99))),
        "wall_seconds": float(b.wall_seconds),
        "sim_seconds": float(b.t_end.sum()),
        "arrival_times": [round(float(t), 5) for t in arr],
        "_arrival": arr,
        # the per-run rows of ``srhc montecarlo --table`` (private: dropped from the JSON)
        "_runs": quadrotor_columns(b.vehicle, b, b.seed),
    }


def _failure_kinds(failures: dict) -> dict:
    out: dict[str, int] = {}
    for msg in failures.values():
        key = "recovery cascade" if msg.startswith("recovery cascade") else msg.split(":")[0]
        if "condition" in msg:
            key = "replan failed: " + msg[msg.index("condition") :].split(")")[0] + ")"
        elif "stuck" in msg:
            key = "replan failed: reference path stuck"
        out[key] = out.get(key, 0) + 1
    return out


def drake_aerial_runs(
    world, q_v, wind, seeds, *, t_max, v_error_max=None, plan=None, u_max=None
) -> list[dict]:
    """Drake runs of the quadrotor in the navigation diagram, one per seed (the diagram's noise
    with seed s is batch path s of stream 0: ``quadrotor_batch.drake_seed``). Per run:
    termination (``lost`` when the integrator gave up), arrival, energy, outer exits,
    recoveries, clearance in the planning world, largest tilt, first switch times, times.
    ``plan`` (a receding horizon, default the builder's) and ``u_max`` (the bounded law's cap):
    ``srhc run``'s setup, as :func:`aerial_study` passes them."""
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.robots.quadrotor import V_ERROR_MAX, QuadrotorVehicle

    e = V_ERROR_MAX if v_error_max is None else v_error_max
    veh = QuadrotorVehicle(q_v=q_v, wind_sigma=wind, v_error_max=e)
    out = []
    # one diagram for all runs: each run starts the receding horizon afresh (its navigation
    # function included, which a recovery may move up the k ladder), so run s is the run of a
    # fresh diagram with seed s (tests/test_diagram.py)
    nav = build_navigation_diagram(
        world, controller="bounded", plant=veh.build(world), plan=plan, u_max=u_max
    )
    for s in seeds:
        t0 = time.perf_counter()
        try:
            r = simulate(world, int(s), nav=nav, t_max=t_max)
        except RuntimeError as exc:  # the integrator gave up (RPY singularity: the vehicle flipped)
            out.append({"seed": int(s), "termination": "lost", "error": str(exc)[:160],
                        "wall_seconds": time.perf_counter() - t0})  # fmt: skip
            continue
        segs = r.markov.segments
        if r.pose is None:  # a run with the quadrotor plant logs its poses
            raise RuntimeError("the quadrotor's run logged no poses")
        cos_tilt = np.cos(r.pose[:, 3]) * np.cos(r.pose[:, 4])
        out.append(
            {
                "seed": int(s),
                "termination": r.termination,
                "arrival": float(r.sim_time) if r.termination == GOAL else None,
                "energy": float(r.markov.energy),
                "outer_exits": int(sum(g.exit == "outer" for g in segs)),
                "recoveries": int(r.recoveries),
                "failed_recovery": bool(r.failure),
                "min_clearance": float(world.clearance(r.x).min()),
                "tilt_max_deg": float(np.degrees(np.arccos(np.clip(cos_tilt, -1, 1)).max())),
                "switch_times": [float(g.t_exit) for g in segs[:8]],
                "sim_seconds": float(r.sim_time),
                "wall_seconds": float(r.wall_time),
            }
        )
    return out


def _per_run(batch, runs: list[dict]) -> list[dict]:
    """Drake run of seed ``seed + p`` against batch path p (the same noise)."""
    from srhc_drake.engine.aerial import TERMINATIONS

    rows = []
    for d in runs:
        p = d["seed"] - batch.seed - batch.first_path
        term = TERMINATIONS[int(batch.termination[p])]
        ev = [float(t) for t in batch.events_t[p, :8] if np.isfinite(t)]
        n = min(len(ev), len(d.get("switch_times", [])))
        rows.append(
            {
                "path": int(p),
                "termination": [d["termination"], term],
                "arrival": [d.get("arrival"), float(batch.t_end[p]) if term == "goal" else None],
                "outer_exits": [d.get("outer_exits"), int(batch.outer_exits[p])],
                "energy": [d.get("energy"), float(batch.energy[p])],
                "first_switches_max_dt": max(
                    (abs(a - b) for a, b in zip(d["switch_times"][:n], ev[:n], strict=True)),
                    default=None,
                ),
            }
        )
    return rows


def validate_cell_runs(world, cell: dict, n: int, *, seed: int, t_max: float,
                       v_error_max=None) -> dict:  # fmt: skip
    """``n`` Drake runs of the cell's vehicle on the paths after its batch sample (seeds
    ``drake_seed(seed, cell["runs"] + i)``: independent of it), against the batch cell: arrival
    times (:func:`srhc_drake.analysis.studies.agreement.compare_samples`: KS p > 0.01, |z| ≤ 3), the fraction reaching
    the goal (two-proportion z), outer exits per run, losses of control, collisions."""
    from srhc_drake.analysis.studies.agreement import compare_samples
    from srhc_drake.engine.aerial import drake_seed

    seeds = [drake_seed(seed, cell["runs"] + i) for i in range(n)]
    from srhc_drake.diagrams.robots import QUADROTOR_U_MAX, Robot

    plan = Robot("quadrotor", world, world).plan_source()  # srhc run's plan (aerial_study)
    dv = drake_aerial_runs(world, cell["q_v"], cell["wind_sigma"], seeds, t_max=t_max,
                           v_error_max=v_error_max, plan=plan, u_max=QUADROTOR_U_MAX)  # fmt: skip
    arr = np.array([d["arrival"] for d in dv if d.get("arrival") is not None])
    batch_arr = np.asarray(cell["arrival_times"], dtype=float)
    k_d, n_d = int(arr.size), len(dv)
    p_d, p_b = k_d / n_d, cell["goal"] / cell["runs"]
    pool = (k_d + cell["goal"]) / (n_d + cell["runs"])
    se = math.sqrt(max(pool * (1 - pool), 1e-300) * (1 / n_d + 1 / cell["runs"]))
    out_d = np.array([d.get("outer_exits", 0) for d in dv], dtype=float)
    return {
        "drake_runs": n_d,
        "drake_seeds": [seeds[0], seeds[-1]],
        "goal_drake": k_d,
        "goal_fraction_z": (p_d - p_b) / se,
        "outer_exits_per_run_drake": float(out_d.mean()),
        "outer_exits_per_run_drake_se": float(out_d.std(ddof=1) / math.sqrt(n_d))
        if n_d > 1
        else None,
        "failed_recoveries_drake": int(sum(bool(d.get("failed_recovery")) for d in dv)),
        "lost_drake": int(sum(d["termination"] == "lost" for d in dv)),
        "goal_ball_at_recovery_drake": int(
            sum(d["termination"] == "goal ball at a recovery" for d in dv)
        ),
        "collisions_drake": int(sum(d.get("min_clearance", 1.0) <= 0 for d in dv)),
        "tilt_max_deg_drake": float(max(d.get("tilt_max_deg", 0.0) for d in dv)),
        "arrival": compare_samples(arr, batch_arr) if arr.size >= 2 else None,
        "drake_wall_seconds": float(sum(d["wall_seconds"] for d in dv)),
        "drake_sim_seconds": float(sum(d.get("sim_seconds", 0.0) for d in dv)),
        "runs_detail": [
            {
                k: d.get(k)
                for k in (
                    "seed",
                    "termination",
                    "arrival",
                    "outer_exits",
                    "recoveries",
                    "energy",
                    "error",
                )
            }
            for d in dv
        ],  # fmt: skip
    }


def aerial_study(scenario, *, q_vs=QS, winds=WINDS, runs=1000, seed=0, t_max=60.0,
                 drake_runs=3, validate_runs=0, validate_cell=(10.0, 1.0),
                 v_error_max=None, on_cell=None) -> dict:  # fmt: skip
    """The study of the module docstring; a JSON-ready dict (``_`` keys: samples for the chart).
    The cells run in the order of ``q_vs`` × ``winds``; ``on_cell(study so far)`` is called after
    each (a partial record: a long study keeps what it has measured)."""
    from srhc_drake.diagrams.robots import QUADROTOR_MARGIN, QUADROTOR_U_MAX, make_robot
    from srhc_drake.engine.aerial import drake_seed, equivalent_wind, simulate_aerial_batch

    integer("runs", runs)
    integer("drake_runs", drake_runs, minimum=0)
    integer("validate_runs", validate_runs, minimum=0)
    world = scenario.inflated(QUADROTOR_MARGIN)
    t0 = time.perf_counter()
    # srhc run's setup (docs/robots.md, "Vehicles that lag"): the plan with the 0.2 m margin and
    # the lag-tolerant recovery, the bounded law capped at ‖u‖ ≤ QUADROTOR_U_MAX
    from srhc_drake.robots.lagging import LagTolerantRecedingHorizon

    robot = make_robot(scenario, "quadrotor")
    rh = robot.plan_source()
    if not isinstance(rh, LagTolerantRecedingHorizon):  # a ball world's lag-tolerant horizon
        raise RuntimeError("the quadrotor's batch runs in a ball world (no lag-tolerant horizon)")
    sigma = float(world.sigma_matrix()[0, 0])
    pb = simulate_aerial_batch(world, runs, seed, vehicle="point", t_max=t_max, planner=rh,
                               u_max=QUADROTOR_U_MAX)  # fmt: skip
    point = batch_summary(pb)
    cells: list[dict] = []
    study = {
        "scenario": scenario.name,
        "margin": QUADROTOR_MARGIN,
        "controller": "bounded",
        "M": float(world.controller.M),
        "u_max": QUADROTOR_U_MAX,
        "clearance_margin": rh.settings.clearance_margin,
        "sigma": sigma,
        "noise_period": float(world.simulation.noise_period),
        "t_max": float(t_max),
        "seed": int(seed),
        "noise_correspondence": (
            "batch path p of every cell and of the point robot is the Drake run of seed seed + p: "
            "the same holds w_j = eta_j/sqrt(delta_j) (SwitchRestartedNoise, cut at each run's own "
            "switches); quadrotor wind acceleration sigma_w*w, point velocity noise sigma*w; "
            "wind_over_equivalent = sigma_w/(bandwidth*sigma)"
        ),
        "point_robot": point,
        "cells": cells,
    }
    for q_v in q_vs:
        for w in winds:
            print(f"aerial: cell q_v = {q_v:g}, σ_w = {w:g}", flush=True)
            b = simulate_aerial_batch(
                world, runs, seed, q_v=q_v, wind_sigma=w, t_max=t_max, planner=rh,
                v_error_max=v_error_max, u_max=QUADROTOR_U_MAX,
            )  # fmt: skip
            cell = {
                "q_v": float(q_v),
                "bandwidth": b.meta["bandwidth"],
                "wind_sigma": float(w),
                "wind_over_equivalent": float(w) / equivalent_wind(sigma, b.meta["bandwidth"]),
                "v_error_max": b.meta["v_error_max"],
                **batch_summary(b),
            }
            if drake_runs:
                seeds = [drake_seed(seed, p) for p in range(min(drake_runs, runs))]
                dr = drake_aerial_runs(world, q_v, w, seeds, t_max=t_max, v_error_max=v_error_max,
                                       plan=robot.plan_source(), u_max=QUADROTOR_U_MAX)  # fmt: skip
                cell["drake_same_noise"] = _per_run(b, dr)
            if validate_runs and (float(q_v), float(w)) == tuple(map(float, validate_cell)):
                cell["validation"] = validate_cell_runs(world, cell, validate_runs, seed=seed,
                                                        t_max=t_max, v_error_max=v_error_max)  # fmt: skip
            cells.append(cell)
            study["seconds"] = time.perf_counter() - t0
            if on_cell is not None:
                on_cell(study)
    return study | {
        "seconds": time.perf_counter() - t0,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }


def plot_aerial(study: dict, path) -> Path:
    """Four panels against the loop's bandwidth, one line per wind intensity, the point robot as a
    dashed reference: collision rate (Clopper–Pearson 95 %), outer exits per run, fraction reaching
    the goal within t_max, mean arrival time of the runs that arrive."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(14, 3.6), dpi=110)
    p = study["point_robot"]
    for w in sorted({c["wind_sigma"] for c in study["cells"]}):
        cs = sorted(
            (c for c in study["cells"] if c["wind_sigma"] == w), key=lambda c: c["bandwidth"]
        )
        bw = [c["bandwidth"] for c in cs]
        rate = [c["collisions"] / c["runs"] for c in cs]
        err = [[r - c["collision_ci"][0] for r, c in zip(rate, cs, strict=True)],
               [c["collision_ci"][1] - r for r, c in zip(rate, cs, strict=True)]]  # fmt: skip
        lab = f"quadrotor, σ_w = {w:g}"
        axes[0].errorbar(bw, rate, yerr=err, marker="o", capsize=3, label=lab)
        axes[1].plot(bw, [c["outer_exits_per_run"] for c in cs], "o-", label=lab)
        axes[2].plot(bw, [c["goal"] / c["runs"] for c in cs], "o-", label=lab)
        axes[3].plot(bw, [c["arrival_mean"] for c in cs], "o-", label=lab)
    refs = (p["collisions"] / p["runs"], p["outer_exits_per_run"], p["goal"] / p["runs"],
            p["arrival_mean"])  # fmt: skip
    titles = ("collision rate (95 % CI)", "outer exits per run", "fraction reaching the goal",
              "mean arrival time [s]")  # fmt: skip
    bws = [c["bandwidth"] for c in study["cells"]]
    for a, ref, t in zip(axes, refs, titles, strict=True):
        if ref is not None and math.isfinite(ref):
            a.axhline(ref, color="0.4", ls="--", label=f"point robot (σ = {study['sigma']:g})")
        a.set_xscale("log")
        a.set_xlim(min(bws) / 1.5, max(bws) * 1.5)
        a.minorticks_off()
        a.set_xticks(sorted(set(bws)), [f"{b:.3g}" for b in sorted(set(bws))])
        a.set_xlabel("velocity-loop bandwidth [1/s]")
        a.set_title(t, fontsize=9)
        a.grid(alpha=0.3)
    axes[1].set_yscale("symlog", linthresh=0.1)
    axes[0].legend(fontsize=7)
    n = study["cells"][0]["runs"]
    fig.suptitle(f"quadrotor on {study['scenario']} (world inflated by {study['margin']} m), "
                 f"{n} batch runs per point, t_max = {study['t_max']:g} s", fontsize=9)  # fmt: skip
    fig.tight_layout()
    path = save_figure(fig, path)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    from srhc_drake.scenario import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="sphere_world_3d")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--drake-runs", type=int, default=3)
    ap.add_argument("--validate-runs", type=int, default=0)
    ap.add_argument("--t-max", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--q-v", default=",".join(f"{q:g}" for q in QS), help="comma list")
    ap.add_argument("--winds", default=",".join(f"{w:g}" for w in WINDS), help="comma list")
    ap.add_argument(
        "--validate-from",
        default=None,
        metavar="JSON",
        help="add --validate-runs Drake runs to the first cell of a saved record",
    )
    ap.add_argument("--json", default=None)
    ap.add_argument("--png", default=None)
    a = ap.parse_args(argv)

    if a.validate_from:
        from srhc_drake.diagrams.robots import QUADROTOR_MARGIN

        rec = json.loads(Path(a.validate_from).read_text(encoding="utf-8"))
        world = load_scenario(rec["scenario"]).inflated(QUADROTOR_MARGIN)
        cell = rec["cells"][0]
        cell["validation"] = validate_cell_runs(world, cell, integer("--validate-runs", a.validate_runs),
                                                seed=rec["seed"], t_max=rec["t_max"])  # fmt: skip
        write_text(a.json or a.validate_from, json.dumps(rec, indent=1, allow_nan=False) + "\n")
        print({k: v for k, v in cell["validation"].items() if k != "runs_detail"})
        return 0

    def partial(study):  # the record so far, after every cell
        if a.json:
            write_text(a.json, json.dumps(public(study), indent=1, allow_nan=False) + "\n")

    q_vs = [float(v) for v in a.q_v.split(",")]
    winds = [float(v) for v in a.winds.split(",")]
    st = aerial_study(load_scenario(a.scenario), runs=a.runs, t_max=a.t_max, seed=a.seed,
                      q_vs=q_vs, winds=winds, drake_runs=a.drake_runs,
                      validate_runs=a.validate_runs, validate_cell=(q_vs[0], winds[0]),
                      on_cell=partial)  # fmt: skip
    if a.png:
        plot_aerial(st, a.png)
    text = json.dumps(public(st), indent=1, allow_nan=False)
    if a.json:
        write_text(a.json, text + "\n", "--json")
    for c in public(st)["cells"]:
        print({k: v for k, v in c.items() if k not in ("drake_same_noise", "failure_kinds")})
    print(public(st)["point_robot"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
