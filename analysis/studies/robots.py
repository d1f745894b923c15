"""The ground robot's certificate, measured: footprint collisions, arrival, Drake vs batch.

The unicycle's look-ahead point p obeys the point robot's SDE exactly (docs/robots.md §1), and
its body lies in B(p, ℓ + r_b). So the study of the vehicle is the study of the point robot in
the inflated world ``scenario.inflated(ℓ + r_b)``:

* **batch** (:func:`srhc_drake.engine.api.simulate_scenario`): ``runs`` paths of p over the plan of
  the inflated world. A *footprint collision* is counted whenever p's clearance in the inflated
  world, measured along the path, falls to 0 or below (``min_clearance ≤ 0``): by the inflation
  this is necessary for the body to touch an obstacle or the boundary, so the count bounds the
  footprint collisions from above. Reported with its Clopper–Pearson 95 % interval
  (:func:`srhc_drake.analysis.studies.montecarlo.clopper_pearson`), with outer exits and arrival times;
* **point robot**: the same number of runs of the point in the original world over its own plan,
  for the arrival-time ratio (target ≤ 1.3);
* **Drake**: ``drake_runs`` seeded runs of the full vehicle (:class:`~srhc_drake.robots.unicycle.
  UnicycleVehicle` in the navigation diagram, the inflated plan fixed), whose body clearance is
  checked directly on the logged poses in the original world
  (:func:`~srhc_drake.robots.unicycle.footprint_clearance`); their arrival times are compared with the
  batch runs by :func:`srhc_drake.analysis.studies.agreement.compare_samples` (KS p > 0.01, |z| ≤ 3).

**Speed limits** (``v_max``, ``omega_max``, wheel limits: a finite ``params.speed_bound()`` u_b).
The exact law's ‖u‖ diverges at the outer spheres, which a speed-limited vehicle cannot follow
(docs/robots.md, "Vehicles that lag"). The continuous-time rows then run the bounded law
(Section VI) with one penalty for every domain,

    M = min(controller.M, min_i penalty_for_input_bound(ε_i, R_i, u_b)),

(:func:`capped_penalty`; :func:`srhc_drake.sampled.commands.penalty_for_input_bound`, so sup ‖u‖ ≤
u_b on every annulus of the plan and the wheels never saturate, Claim 3), in the batch and in
the fixed-plan Drake runs alike; the point robot runs the same law with its own plan's M. A
bound too small for a domain is refused (``InputError``). ``srhc run`` flies the same law with
the cap per domain (M_i = min(M, M(u_b; ε_i, R_i)) ≥ M).

At a control rate (``rate_hz``) the same three rows run the sampled-data design of
:mod:`srhc_drake.sampled.design` for the inflated world (and, for the point robot, its own design
at the same rate and bound), the batch rows in the engine's sampled mode
(:func:`srhc_drake.engine.sampled.simulate_design`: exact Gaussian periods, collisions of the
continuous path by the Brownian bridge), the Drake row in the sampled diagram with the vehicle.
The input bound is the robot's ``speed_bound()`` (or a smaller ``u_max``), so the wheel commands
never saturate (docs/robots.md Claim 3); ``max_u`` of the Drake row shows it.

``python -m srhc_drake.analysis.studies.robots --runs 10000 --drake-runs 200 [--rate 100 ...] --json P --png P``
writes the record and its figure (ECDF of arrival times: Drake vehicle, batch p, point robot).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.analysis.statistics import standard_error
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.outputs import save_figure, write_text
from srhc_drake.robots.footprint import inflated_for_footprint as _inflated_for_footprint

if TYPE_CHECKING:
    import numpy.typing as npt

    from srhc_drake.core.geometry import Domain
    from srhc_drake.diagrams.builder import SimulationResult
    from srhc_drake.diagrams.sampled import SampledSimulationResult
    from srhc_drake.planning.plan_sources import FixedPlanSource
    from srhc_drake.sampled.design import SampledDesign
    from srhc_drake.scenario import Scenario

__all__ = ["capped_penalty", "ground_robot_study", "vehicle_drake_runs", "plot_study"]


def capped_penalty(scenario, domains, u_max: float) -> float:
    """The bounded law's one penalty M = min(controller.M, min_i M(u_max; ε_i, R_i)) over
    ``domains`` (module docstring), so that sup ‖u‖ ≤ ``u_max`` on every annulus."""
    from srhc_drake.sampled.commands import penalty_for_input_bound

    s = scenario.isotropic_scale()
    if s is None:
        raise InputError("--v-max", "a speed bound needs isotropic noise (σσᵀ = s² I)")
    M = float(scenario.controller.M)
    for d in getattr(domains, "domains", domains):
        try:
            M = min(M, penalty_for_input_bound(d.eps, d.R, scenario.n, s=s, u_max=float(u_max)))
        except InputError as exc:  # name the flags that set the bound (issue 25)
            raise InputError(
                "--v-max",
                f"the speed bound min(v_max, ℓ ω_max) = {float(u_max):.3g} (--v-max, "
                f"--omega-max) is {exc.message}: no bounded law keeps ‖u‖ within it",
            ) from None
    return M


def _mean(a) -> float:
    """The mean of ``a`` (nan when empty: no run reached the goal)."""
    a = np.asarray(a, dtype=float)
    return float(a.mean()) if a.size else math.nan


def _batch_summary(res, scenario_for_clearance=None) -> dict:
    from srhc_drake.analysis.statistics import clopper_pearson

    P = res.n_paths
    coll = int(np.sum(res.min_clearance <= 0.0))
    goal = res.goal
    arr = res.arrival_time[goal]
    lo, hi = clopper_pearson(coll, P)
    return {
        "runs": int(P),
        "goal": int(goal.sum()),
        "outer_exits": int(np.sum(np.where(res.valid(), res.seg_exit == 1, False))),
        "timeouts": int(res.timeout.sum()),
        "collisions": coll,
        "collision_ci": [lo, hi],
        "min_clearance": float(np.nanmin(res.min_clearance)),
        "arrival_mean": _mean(arr),
        "arrival_se": standard_error(arr),
        "energy_mean": _mean(res.energy[goal]),
        "_arrival": arr,
    }


def _sampled_summary(res, design) -> dict:
    """The batch engine's sampled mode (``sampled_engine.SampledBatchResult``) under ``design``:
    collisions of the continuous path (Brownian bridge between samples), outer excursions, lost
    runs, arrival, and the design's risk statement (``srhc_drake.analysis.studies.sampled.risk_statement``).

    The design's ``risk_bound`` bounds P(collision and every sample covered) only
    (docs/sampled_data.md §5), so the collisions are also split by coverage:
    ``collisions_covered`` (no sample of the run came closer than the buffers: the event the
    bound is about, with its Clopper–Pearson interval) and ``collisions_uncovered`` (in the
    ``uncovered`` runs, which only the ledger of the risk statement covers)."""
    from srhc_drake.analysis.statistics import clopper_pearson
    from srhc_drake.analysis.studies.sampled import row_of

    P = res.n_paths
    collided = np.asarray(res.collision, bool)
    coll = int(collided.sum())
    covered = int(np.sum(collided & ~np.asarray(res.uncovered, bool)))
    goal = res.goal
    arr = res.arrival_time[goal]
    lo, hi = clopper_pearson(coll, P)
    row = row_of(res, design)
    return {
        "runs": int(P),
        "goal": int(goal.sum()),
        "outer_exits": int(res.recovery_episodes.sum()),
        "runs_with_outer_exit": int(np.sum(res.recovery_episodes > 0)),
        "lost": row["lost"]["count"],
        "uncovered": row["uncovered"]["count"],
        "timeouts": int(res.timeout.sum()),
        "collisions": coll,
        "collision_ci": [lo, hi],
        "collisions_covered": covered,
        "collisions_covered_ci": list(clopper_pearson(covered, P)),
        "collisions_uncovered": coll - covered,
        "risk_statement": row["risk_statement"],
        "min_clearance": float(np.nanmin(res.min_clearance)),
        "u_peak": float(np.max(res.u_peak)),
        "arrival_mean": _mean(arr),
        "arrival_se": standard_error(arr),
        "energy_mean": _mean(res.energy[goal]),
        "_arrival": arr,
    }


def _design_record(d) -> dict:
    keys = ("rate_hz", "u_max", "buffer", "buffer_workspace", "shell", "shell_default")
    return {k: float(getattr(d, k)) for k in (*keys, "risk_bound", "t_max")} | {
        "shell_shrunk": d.shell_shrunk,
        "feasible": bool(d.feasible),
        "domains": len(d.plan.domains),
    }


def _max_u(r) -> float:
    """The largest ‖u‖ of a Drake run: the sampled diagram's ``max_u``, else over the logged
    commands (their first n = 2 entries: the velocity of the look-ahead point)."""
    if hasattr(r, "max_u"):
        return float(r.max_u)
    u = np.asarray(getattr(r, "u", None), dtype=float)
    return float(np.max(np.linalg.norm(u[..., :2], axis=-1))) if u.size else math.nan


def _ending_at_outer_exit(world: Scenario, domains: list[Domain]) -> FixedPlanSource:
    """The study's fixed plan, whose "recovery" is none: the run ends at the outer exit
    (termination ``outer``), as the batch engine's runs over a fixed plan do."""
    from srhc_drake.core.errors import PlanningError
    from srhc_drake.planning.plan_sources import FixedPlanSource, Horizon

    class EndAtOuterExit(FixedPlanSource):
        def recover(self, h: Horizon, x: npt.ArrayLike) -> Horizon:
            raise PlanningError(
                "the study's fixed plan ends at an outer exit, as its batch runs do"
            )

    goal, tol = world.goal_array, float(world.goal_tolerance)
    return EndAtOuterExit(domains, goal, tol, horizon=world.planner.horizon)


def _drake_chunk(args) -> list[dict]:
    scenario, params, plan, seeds, t_max, law = args
    from srhc_drake.robots.unicycle import UnicycleVehicle, footprint_clearance

    world = _inflated_for_footprint(scenario, params.footprint_margin)
    vehicle = UnicycleVehicle.from_scenario(world, params)
    if hasattr(plan, "rate_hz"):  # a sampled-data design
        from srhc_drake.diagrams.sampled import build_sampled_diagram, simulate_sampled

        sampled_nav = build_sampled_diagram(world, design=plan, plant=vehicle)

        def run(seed: int) -> SimulationResult | SampledSimulationResult:
            return simulate_sampled(world, seed, nav=sampled_nav, t_max=t_max)

    else:
        from srhc_drake.diagrams.builder import build_navigation_diagram, simulate

        # with the bounded law an outer exit ends the run, as in the batch
        bounded = law.get("controller") == "bounded"
        fixed = _ending_at_outer_exit(world, list(plan)) if bounded else list(plan)
        nav = build_navigation_diagram(world, plan=fixed, plant=vehicle, **law)

        def run(seed: int) -> SimulationResult | SampledSimulationResult:
            return simulate(world, seed, nav=nav, t_max=t_max)

    out = []
    for seed in seeds:
        r = run(int(seed))
        if r.pose is None:  # a run with a vehicle plant logs its poses
            raise RuntimeError("the unicycle's run logged no poses")
        body = footprint_clearance(scenario, r.pose, params.body_radius)
        out.append(
            {
                "seed": int(seed),
                "max_u": _max_u(r),
                "termination": r.termination,
                "arrival_time": float(r.markov.arrival_time),
                "energy": float(r.markov.energy),
                "switches": int(r.markov.switches),
                "recoveries": int(getattr(r, "recoveries", 0)),
                "body_min_clearance": float(body.min()),
                "point_min_clearance_inflated": float(r.markov.min_clearance),
                "sim_seconds": float(r.sim_time),
                "wall_seconds": float(r.wall_time),
            }
        )
    return out


def vehicle_drake_runs(
    scenario, params, plan, n_runs: int, *, workers=1, t_max=None, law: dict | None = None
):
    """``n_runs`` seeded Drake runs (seeds 0 …) of the unicycle in the inflated world: over the
    fixed domains ``plan`` (continuous time, the law ``law``: keyword arguments ``controller``,
    ``M`` of ``build_navigation_diagram``, default the scenario's), or under the sampled-data
    design ``plan`` (``sampled_design.SampledDesign``: the sampled diagram), on ``workers``
    processes."""
    law = dict(law or {})
    integer("drake_runs", n_runs)
    seeds = list(range(n_runs))
    workers = max(1, min(int(workers), n_runs))
    if workers == 1:
        return _drake_chunk((scenario, params, plan, seeds, t_max, law))
    chunks = [seeds[i::workers] for i in range(workers)]
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as ex:
        parts = list(
            ex.map(_drake_chunk, [(scenario, params, plan, c, t_max, law) for c in chunks])
        )
    return sorted((r for p in parts for r in p), key=lambda r: r["seed"])


def _sampled_batches(
    scenario,
    world: Any,
    params: Any,
    rate_hz: float,
    u_max: float | None,
    runs: int,
    seed: int,
    t_max: float | None,
) -> tuple[Any, Any, dict, dict, dict, SampledDesign]:
    """The sampled-data batch side of :func:`ground_robot_study`: the designs at ``rate_hz`` for
    u = min(``u_max``, the robot's speed bound) in the inflated ``world`` (vehicle) and in
    ``scenario`` (point), each run ``runs`` times by the batch engine's sampled mode. Returns
    (vehicle plan, point plan, vehicle summary, point summary, design records, vehicle design)."""
    from srhc_drake.analysis.studies import run_table
    from srhc_drake.engine import sampled as se
    from srhc_drake.sampled.design import design_for_rate

    bound = params.speed_bound()
    u = bound if u_max is None else min(float(u_max), bound)
    if not math.isfinite(u):
        raise InputError("u_max", "a sampled design needs a finite bound (or robot limits)")
    dv = design_for_rate(world, rate_hz, u, t_max=t_max)
    dp = design_for_rate(scenario, rate_hz, u, t_max=t_max)
    designs = {"design_vehicle": _design_record(dv), "design_point": _design_record(dp)}
    sres_v = se.simulate_design(world, dv, runs, seed)
    sres_p = se.simulate_design(scenario, dp, runs, seed + 1)
    vehicle, point = _sampled_summary(sres_v, dv), _sampled_summary(sres_p, dp)
    vehicle["_runs"] = run_table.sampled_columns("vehicle_batch", sres_v, seed)
    point["_runs"] = run_table.sampled_columns("point_batch", sres_p, seed + 1)
    return dv.full_plan, dp.full_plan, vehicle, point, designs, dv


def _drake_vehicle_records(rs: list[dict], vehicle: dict, workers: int, t1: float) -> dict:
    """The Drake side of :func:`ground_robot_study` from its runs ``rs``: ``drake_vehicle``
    (goal count, body collisions with a Clopper-Pearson interval, arrival mean, real-time
    factor; ``seconds`` since ``t1``), ``agreement_arrival`` against the batch vehicle's
    arrival sample (two or more arrivals) and the per-run ``drake_runs``."""
    from srhc_drake.analysis.statistics import clopper_pearson
    from srhc_drake.analysis.studies import run_table
    from srhc_drake.analysis.studies.agreement import compare_samples

    out: dict[str, Any] = {}
    goal = np.array([r["termination"] == "goal" for r in rs])
    arr = np.array([r["arrival_time"] for r in rs])[goal]
    coll = int(sum(r["body_min_clearance"] <= 0.0 for r in rs))
    lo, hi = clopper_pearson(coll, len(rs))
    wall = sum(r["wall_seconds"] for r in rs)
    out["drake_vehicle"] = {
        "runs": len(rs),
        "goal": int(goal.sum()),
        "body_collisions": coll,
        "body_collision_ci": [lo, hi],
        "body_min_clearance": float(min(r["body_min_clearance"] for r in rs)),
        "max_u": float(max(r["max_u"] for r in rs)),
        "arrival_mean": _mean(arr),
        "real_time_factor_mean": sum(r["sim_seconds"] for r in rs) / wall,
        "seconds": time.perf_counter() - t1,
        "workers": workers,
        "_arrival": arr,
        "_runs": run_table.record_columns("vehicle_drake", rs, "body_min_clearance"),
    }
    if arr.size >= 2:
        out["agreement_arrival"] = compare_samples(arr, vehicle["_arrival"])
    out["drake_runs"] = [
        {k: r[k] for k in ("seed", "termination", "arrival_time", "body_min_clearance")} for r in rs
    ]
    return out


def ground_robot_study(
    scenario,
    params=None,
    *,
    runs: int = 10_000,
    seed: int = 0,
    drake_runs: int = 0,
    workers: int = 1,
    t_max: float | None = None,
    rate_hz: float | None = None,
    u_max: float | None = None,
) -> dict:
    """The study of the module docstring; returns a JSON-ready dict (private ``_`` keys hold the
    arrival samples for :func:`plot_study`).

    ``rate_hz``: the sampled-data version: the design ``design_for_rate(world, rate_hz, u_max,
    t_max=t_max)`` with u_max = ``params.speed_bound()`` (or ``u_max`` when smaller: the
    actuators then never saturate, docs/robots.md Claim 3), run by the batch engine's sampled
    mode (collisions of the continuous path between samples) and by the sampled Drake diagram
    with the vehicle; the point robot gets its own design at the same rate and bound."""
    from srhc_drake.analysis.studies import run_table
    from srhc_drake.engine.api import simulate_scenario
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.robots.unicycle import UnicycleParams

    params = UnicycleParams() if params is None else params
    world = _inflated_for_footprint(scenario, params.footprint_margin)
    kw: dict[str, Any] = {} if t_max is None else {"t_max": float(t_max)}
    t0 = time.perf_counter()
    designs = {}
    law: dict[str, Any] = {}
    variant = scenario.controller.variant
    drake_plan: list[Domain] | SampledDesign
    if rate_hz is None:
        plan_v = plan_scenario(world)
        plan_p = plan_scenario(scenario)
        law_p: dict[str, Any] = {}
        bound = params.speed_bound()
        if math.isfinite(bound):  # the speed-limited vehicle flies the capped bounded law
            variant = "bounded"
            law = {"controller": variant, "M": capped_penalty(world, plan_v, bound)}
            law_p = {"controller": variant, "M": capped_penalty(scenario, plan_p, bound)}
            designs = {"law": {"variant": variant, "u_max": bound, "M_vehicle": law["M"],
                               "M_point": law_p["M"]}}  # fmt: skip

        def batch_law(d: dict[str, Any]) -> dict[str, Any]:
            return {"variant": d["controller"], "M": d["M"]} if d else {}

        res_v = simulate_scenario(world, plan_v, runs, seed, **kw, **batch_law(law))
        res_p = simulate_scenario(scenario, plan_p, runs, seed + 1, **kw, **batch_law(law_p))
        vehicle, point = _batch_summary(res_v), _batch_summary(res_p)
        # the per-run rows of ``srhc montecarlo --table`` (private: public() drops them)
        vehicle["_runs"] = run_table.batch_columns("vehicle_batch", res_v, seed)
        point["_runs"] = run_table.batch_columns("point_batch", res_p, seed + 1)
        drake_plan = plan_v.domains
    else:
        plan_v, plan_p, vehicle, point, designs, drake_plan = _sampled_batches(
            scenario, world, params, rate_hz, u_max, runs, seed, t_max
        )
    t1 = time.perf_counter()
    out = {
        "scenario": scenario.name,
        "robot": "unicycle",
        "controller": variant if rate_hz is None else "sampled design",
        "rate_hz": None if rate_hz is None else float(rate_hz),
        "params": {
            "look_ahead": params.look_ahead,
            "body_radius": params.body_radius,
            "footprint_margin": params.footprint_margin,
            "speed_bound": params.speed_bound(),
        },
        "inflated_world": {
            "workspace_radius": world.workspace.radius,
            "obstacle_radii": world.obstacle_radii.tolist(),
        },
        **designs,
        "domains_vehicle": len(plan_v.domains),
        "domains_point": len(plan_p.domains),
        "batch_vehicle": vehicle,
        "batch_point": point,
        "arrival_ratio": vehicle["arrival_mean"] / point["arrival_mean"],
        "batch_seconds": t1 - t0,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    if drake_runs:
        rs = vehicle_drake_runs(
            scenario, params, drake_plan, drake_runs, workers=workers, t_max=t_max, law=law
        )
        out.update(_drake_vehicle_records(rs, vehicle, workers, t1))
    return out


def plot_study(study: dict, path) -> Path:
    """ECDF of arrival times: the Drake vehicle, the batch look-ahead point, the point robot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    rows = [
        ("batch_vehicle", "unicycle, batch (p in the inflated world)", "tab:blue"),
        ("batch_point", "point robot, batch (original world)", "0.5"),
        ("drake_vehicle", "unicycle, Drake (full vehicle)", "tab:orange"),
    ]
    for key, label, color in rows:
        if key not in study:
            continue
        a = np.sort(study[key]["_arrival"])
        ax.step(a, np.arange(1, a.size + 1) / a.size, where="post", color=color,
                label=f"{label}, n = {a.size}, mean {a.mean():.2f} s")  # fmt: skip
    ag = study.get("agreement_arrival")
    title = f"{study['scenario']}: arrival, ratio {study['arrival_ratio']:.3f}"
    if ag:
        title += f"; Drake vs batch KS p = {ag['ks_pvalue']:.3g}"
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("arrival time [s]")
    ax.set_ylabel("fraction of runs")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = save_figure(fig, path)
    plt.close(fig)
    return path


def public(study: dict) -> dict:
    """The study without its private sample arrays, non-finite numbers as None (JSON-ready)."""
    if isinstance(study, dict):
        return {k: public(v) for k, v in study.items() if not k.startswith("_")}
    if isinstance(study, list | tuple):
        return [public(v) for v in study]
    if isinstance(study, float) and not math.isfinite(study):
        return None
    return study


def main(argv=None) -> int:
    from srhc_drake.robots.unicycle import UnicycleParams
    from srhc_drake.scenario import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper_fig2")
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--drake-runs", type=int, default=200)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--look-ahead", type=float, default=UnicycleParams.look_ahead)
    ap.add_argument("--body-radius", type=float, default=UnicycleParams.body_radius)
    ap.add_argument("--rate", type=float, default=None, help="control rate [Hz]")
    ap.add_argument("--u-max", type=float, default=None)
    ap.add_argument("--t-max", type=float, default=None)
    ap.add_argument("--v-max", type=float, default=math.inf)
    ap.add_argument("--omega-max", type=float, default=math.inf)
    ap.add_argument("--json", default=None)
    ap.add_argument("--png", default=None)
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario)
    params = UnicycleParams(
        look_ahead=a.look_ahead, body_radius=a.body_radius, v_max=a.v_max, omega_max=a.omega_max
    )
    st = ground_robot_study(
        sc, params, runs=a.runs, seed=a.seed, drake_runs=a.drake_runs, workers=a.workers,
        t_max=a.t_max, rate_hz=a.rate, u_max=a.u_max,
    )  # fmt: skip
    if a.png:
        plot_study(st, a.png)
    text = json.dumps(public(st), indent=2, allow_nan=False)
    if a.json:
        write_text(a.json, text + "\n", "--json")
    print(json.dumps({k: v for k, v in public(st).items() if k != "drake_runs"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
