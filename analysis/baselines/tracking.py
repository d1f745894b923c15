r"""Deterministic tracking baseline: the planned path followed by a proportional controller.

What a user tries first: take the same reference path as the exit-time controller
(``Plan.reference_path`` of :func:`srhc_drake.planning.plan_selection.plan_scenario`, the path of the randomized
receding-horizon planner through the waypoints) and track it with a proportional law, with no
exit-time law and no domains. Run under the scenario's noise, it shows what the exit-time
controller buys (collision rate, arrival time, control energy; :func:`compare_on_scenario`).

Reference
---------
The polyline ``q_0 .. q_K`` (length ``L = Σ ‖q_{k+1} − q_k‖``) is parameterized by arc length at
the constant nominal speed ``v`` (default ``DEFAULT_SPEED`` = 1, in workspace units per second: a
user's first try, of the order of the exit-time controller's mean speed on ``paper_fig2``)

    x_ref(t) = q_k + (v t − s_k) (q_{k+1} − q_k)/‖q_{k+1} − q_k‖   for s_k ≤ v t ≤ s_{k+1},
    ẋ_ref(t) = v (q_{k+1} − q_k)/‖q_{k+1} − q_k‖,                  x_ref(t) = goal, ẋ_ref = 0 for t ≥ L/v.

Controller and plant
--------------------
The plant is the scenario's SDE, paper (1) with (13): ``dx = (F x + f + u) dt + σ dW`` (drift
``b(x) = F x + f``, zero on ``paper_fig2``). The tracking law is

    u(t) = ẋ_ref(t) + K (x_ref(t) − x(t))       (gain K = ``DEFAULT_GAIN`` = 1 s⁻¹, time constant 1 s),

optionally ``− b(x)`` (``compensate_drift``). It is a digital controller: u is sampled at
``t_j = j h`` and held over ``[t_j, t_j + h)`` (default ``h = DEFAULT_DT`` = 10⁻³ s, K h = 0.001),
and the plant is integrated exactly for held inputs (zero-order hold, Van Loan,
:func:`srhc_drake.analysis.baselines.linear_gaussian.discretize`),

    x_{j+1} = A_h x_j + B_h u_j + c_h + L_h ξ_j,    L_h L_hᵀ = Q_h = ∫_0^h e^{F s} σσᵀ e^{Fᵀ s} ds,

so there is no discretization error at the grid points; only the between-step checks below
depend on h. Without noise, the tracking error e = x − x_ref obeys ė = −K e (+ the drift), so it
follows the reference exactly from e(0) = 0 (tested). With noise and b = 0, e is an
Ornstein–Uhlenbeck process with stationary covariance σσᵀ/(2K) per coordinate.

The control energy ``∫ ½ uᵀ a⁻¹ u dt`` (a = σσᵀ, Fleming's cost of paper (9), the quantity the
exit-time law minimizes per domain) is ``Σ_j ½ u_jᵀ a⁻¹ u_j h``.

Events: collision, workspace exit, arrival
------------------------------------------
Checked on each step from ``p = C x_j`` to ``p' = C x_{j+1}`` (C selects the position):

* the end point: ``p'`` in a closed obstacle ``‖p' − c_o‖ ≤ r_o``, outside the workspace
  ``‖p' − c_W‖ ≥ R_W``, in the goal ball ``‖p' − goal‖ ≤ goal_tolerance``;
* the chord ``[p, p']`` meeting a closed obstacle (exact segment/disk geometry,
  :mod:`srhc_drake.analysis.baselines.geometry`: ``dist(c_o, [p, p']) ≤ r_o``);
* between the points, the Brownian bridge: for each sphere of radius ρ (obstacle, workspace,
  goal) with signed distances ``y = ‖p − c‖ − ρ`` and ``y'`` of the same sign, a crossing is drawn
  with the probability

      P[cross | y, y'] = exp(−2 y y' / (e_rᵀ P_h e_r)),    P_h = C Q_h Cᵀ,  e_r = (p − c)/‖p − c‖,

  the exact crossing probability of a half-plane by a Brownian bridge with the step's radial
  variance (the same rule as the batch engine's sphere crossings, :mod:`srhc_drake.engine.api`);
  its error for a sphere is of higher order in h. For a double integrator (noise on the
  acceleration) the position is C¹, ``P_h = O(h³)`` and the chord test is what acts.

An obstacle hit or a workspace exit is a *collision*; when it happens in the same step as the
arrival, the collision counts (conservative). The event time is interpolated linearly,
``t_j + θ h`` with θ = |y| / (|y| + |y'|). A run ends at the first collision (``stop_on_collision``),
at the arrival (``stop_at_goal``) or after ``n_steps`` steps (time limit ``t_max``).

Random numbers
--------------
Path i draws its normals ``ξ_j`` and the bridge uniforms from the batch engine's own
generator, :func:`srhc_drake.core.rng.seed_state` (xoshiro256** keyed by
splitmix64 of (seed, i)), ``normals`` and ``uniform``: run i of a baseline uses path i's
stream like the batch engine, and depends only on (seed, i), whatever the batch size, the
``first_path`` offset or the number of threads (the same stream, not the same Brownian path:
the engine's adaptive steps consume it differently).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from srhc_drake.analysis.baselines.linear_gaussian import (  # noqa: F401  (the simulation, re-exported)
    COLLISION,
    END,
    GOAL,
    TERMINATIONS,
    WORKSPACE_EXIT,
    LinearSimResult,
    discretize,
    simulate_linear,
)
from srhc_drake.analysis.studies.montecarlo import clopper_pearson, summary
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError

__all__ = [
    "DEFAULT_DT",
    "DEFAULT_GAIN",
    "DEFAULT_SPEED",
    "Reference",
    "LinearSimResult",
    "TrackingResult",
    "time_parameterize",
    "simulate_linear",
    "simulate_tracking",
    "tracking_summary",
    "compare_on_scenario",
    "format_comparison",
]

DEFAULT_SPEED = 1.0
DEFAULT_GAIN = 1.0
DEFAULT_DT = 1e-3


# ---------------------------------------------------------------------------------- reference
@dataclass(frozen=True)
class Reference:
    """A polyline ``points`` (K+1, n) traversed at constant ``speed``; ``times`` (K+1,)."""

    points: np.ndarray
    times: np.ndarray
    speed: float

    @property
    def duration(self) -> float:
        """L / v, the time at which the reference reaches the goal."""
        return float(self.times[-1])

    @property
    def length(self) -> float:
        return self.duration * self.speed

    def at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """``(x_ref(t), ẋ_ref(t))`` for times t (shape (T,)) as (T, n) arrays (module docstring)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        P = self.points
        x = np.stack([np.interp(t, self.times, P[:, i]) for i in range(P.shape[1])], axis=1)
        seg = np.diff(P, axis=0)
        ln = np.linalg.norm(seg, axis=1)
        tang = np.where(ln[:, None] > 0, seg / np.where(ln > 0, ln, 1.0)[:, None], 0.0)
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(ln) - 1)
        v = self.speed * tang[k]
        v[t >= self.times[-1]] = 0.0
        v[t < 0] = 0.0
        return x, v


def time_parameterize(path: Any, speed: float = DEFAULT_SPEED) -> Reference:
    """The reference of the module docstring: arc length ``s = v t`` along the polyline ``path``."""
    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[0] < 1 or not np.all(np.isfinite(P)):
        raise InputError("reference_path", f"must be a finite (K+1, n) array, got {P.shape}")
    try:
        v = float(speed)
    except (TypeError, ValueError):
        raise InputError("speed", f"must be a number, got {speed!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError("speed", f"must be positive, got {speed!r}")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(P, axis=0), axis=1) > 0])
    P = P[keep]
    if P.shape[0] == 1:
        P = np.vstack([P, P])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    return Reference(points=P, times=s / v, speed=v)


# ---------------------------------------------------------------------------------- tracking
@dataclass
class TrackingResult:
    """A Monte Carlo of the tracking baseline: the simulation plus its settings."""

    sim: LinearSimResult
    reference: Reference
    gain: float
    dt: float
    t_max: float
    compensate_drift: bool
    scenario: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def n_runs(self) -> int:
        return self.sim.n_runs

    def summary(self, level: float = 0.95) -> dict:
        """:func:`tracking_summary` of this result."""
        return tracking_summary(self, level=level)


def _scenario(scenario):
    if isinstance(scenario, str):
        from srhc_drake.scenario import load_scenario

        return load_scenario(scenario)
    return scenario


def simulate_tracking(
    scenario,
    plan=None,
    *,
    runs: int,
    seed: int = 0,
    first_path: int = 0,
    speed: float = DEFAULT_SPEED,
    gain: float = DEFAULT_GAIN,
    dt: float = DEFAULT_DT,
    t_max: float | None = None,
    compensate_drift: bool = False,
    noise_scale: float = 1.0,
    reference=None,
) -> TrackingResult:
    """Runs ``first_path … first_path + runs − 1`` of the tracking baseline on a scenario.

    ``plan``: a :class:`srhc_drake.planning.plan.Plan` (None: ``plan_scenario(scenario,
    seed=scenario.seed)``); its ``reference_path`` is tracked, unless ``reference`` (a polyline or
    a :class:`Reference`) is given. ``speed`` v, ``gain`` K, step ``dt`` = h and ``t_max``
    (default the scenario's ``simulation.t_max``) as in the module docstring. ``noise_scale``
    multiplies σ (0: the deterministic closed loop; the energy then uses the scenario's a⁻¹).
    """

    sc = _scenario(scenario)
    n = int(sc.n)
    if reference is None:
        if plan is None:
            from srhc_drake.planning.plan_selection import plan_scenario

            plan = plan_scenario(sc, seed=sc.seed)
        reference = plan.reference_path
    ref = reference if isinstance(reference, Reference) else time_parameterize(reference, speed)
    if ref.points.shape[1] != n:
        raise InputError("reference_path", f"must have {n} columns, got {ref.points.shape[1]}")
    K = float(gain)
    if not (math.isfinite(K) and K >= 0):
        raise InputError("gain", f"must be a non-negative number, got {gain!r}")
    h = float(dt)
    if not (math.isfinite(h) and h > 0):
        raise InputError("dt", f"must be positive, got {dt!r}")
    T = float(sc.simulation.t_max if t_max is None else t_max)
    if not (math.isfinite(T) and T > 0):
        raise InputError("t_max", f"must be positive, got {t_max!r}")
    ns = float(noise_scale)
    if not (math.isfinite(ns) and ns >= 0):
        raise InputError("noise_scale", f"must be ≥ 0, got {noise_scale!r}")
    N = max(1, int(math.ceil(T / h - 1e-9)))
    sigma = np.asarray(sc.sigma_matrix(), float)
    F, f = np.asarray(sc.drift_matrix(), float), np.asarray(sc.drift_offset(), float)
    I = np.eye(n)
    model = discretize(F, I, f, ns * sigma, I, h)
    # schedule: uff_j = ẋ_ref(t_j) + K x_ref(t_j) (− f), K_x = K I (+ F); one hold row at the end
    S = int(math.ceil(ref.duration / h)) + 1
    tj = h * np.arange(S + 1)
    xr, vr = ref.at(tj)
    uff = vr + K * xr
    Kx = K * I
    if compensate_drift:
        uff = uff - f
        Kx = Kx + F
    a_inv = np.linalg.inv(sigma @ sigma.T)
    sim = simulate_linear(
        model,
        np.asarray(sc.start_array, float),
        uff,
        n_runs=runs,
        n_steps=N,
        seed=seed,
        first_path=first_path,
        feedback=Kx,
        energy_weight=a_inv,
        obstacles=(sc.obstacle_centers, sc.obstacle_radii),
        workspace=(sc.workspace_center, sc.workspace.radius),
        goal=sc.goal_array,
        goal_tolerance=sc.goal_tolerance,
        stop_at_goal=True,
        stop_on_collision=True,
    )
    return TrackingResult(
        sim=sim,
        reference=ref,
        gain=K,
        dt=h,
        t_max=T,
        compensate_drift=bool(compensate_drift),
        scenario=str(getattr(sc, "name", "")),
        meta={"noise_scale": ns, "threads": numba.get_num_threads()},
    )


def _rates(sim: LinearSimResult, level: float, arrival_mask=None) -> dict:
    P = sim.n_runs
    coll = sim.collided
    k = int(coll.sum())
    arr = sim.arrived if arrival_mask is None else arrival_mask
    return {
        "runs": P,
        "collisions": k,
        "collision_rate": k / P,
        "collision_ci": clopper_pearson(k, P, level),
        "obstacle_hits": int(sim.obstacle_hit.any(axis=1).sum()),
        "workspace_exits": int(sim.workspace_exit.sum()),
        "arrivals": int(arr.sum()),
        "arrival_rate": float(arr.mean()),
        "arrival_ci": clopper_pearson(int(arr.sum()), P, level),
        "arrival_time": summary(np.where(arr, sim.t_goal, np.nan)),
        "energy": summary(np.where(arr, sim.energy, np.nan)),
        "min_clearance": float(np.min(sim.min_clearance)),
        "engine_seconds": sim.wall_seconds,
    }


def tracking_summary(result: TrackingResult, level: float = 0.95) -> dict:
    """Collision rate with its Clopper–Pearson interval, arrival rate, arrival time and energy of
    the arrived runs (n, mean, SE s/√n, quantiles; :func:`srhc_drake.analysis.studies.montecarlo.summary`)."""
    out = {
        "controller": f"P tracking (K = {result.gain:g}/s, v = {result.reference.speed:g})",
        "gain": result.gain,
        "speed": result.reference.speed,
        "reference_duration": result.reference.duration,
        "dt": result.dt,
        "t_max": result.t_max,
        "seed": result.sim.seed,
        "first_path": result.sim.first_path,
    }
    out.update(_rates(result.sim, level))
    out["timeouts"] = int(np.sum(result.sim.termination == END))
    return out


# ---------------------------------------------------------------------------------- comparison
def _exit_time_summary(sc, plan, variant: str, runs: int, seed: int, level: float) -> dict:
    """The exit-time controller's row of :func:`compare_on_scenario`: a batch-engine
    :func:`~srhc_drake.analysis.studies.montecarlo.run_study` of ``runs`` runs, collisions with a
    Clopper-Pearson interval at ``level``."""
    from srhc_drake.analysis.studies.montecarlo import run_study

    t0 = time.perf_counter()
    study = run_study(sc, plan, variant, runs=runs, seed=seed, verdicts=False, fan=0)
    return {
        "controller": f"exit-time ({study.label})",
        "runs": runs,
        "collisions": study.collisions,
        "collision_rate": study.collisions / runs,
        "collision_ci": clopper_pearson(study.collisions, runs, level),
        "arrivals": study.successes,
        "arrival_rate": study.success_probability,
        "arrival_time": study.arrival_time,
        "energy": study.energy,
        "outer_exits": study.outer_exits,
        "min_clearance": study.min_clearance,
        "clearance_bound": study.clearance_bound,
        "seconds": time.perf_counter() - t0,
    }


def _milp_summary(
    sc, runs: int, seed: int, level: float, waypoints: int, substeps: int, time_limit: float
) -> dict:
    """The MILP [6] row of :func:`compare_on_scenario`: the plan with ``waypoints`` waypoints
    run open loop ``runs`` times (``substeps`` per segment); ``{"error": ...}`` when HiGHS
    finds no plan."""
    from srhc_drake.analysis.baselines.milp import (
        from_scenario,
        open_loop_collision_rate,
        solve_cc_milp,
    )
    from srhc_drake.core.errors import PlanningError

    t0 = time.perf_counter()
    try:
        res = solve_cc_milp(from_scenario(sc), waypoints, time_limit=time_limit)
    except PlanningError as exc:
        return {"error": str(exc)}
    ol = open_loop_collision_rate(
        res,
        n_runs=runs,
        seed=seed,
        substeps=substeps,
        goal_tolerance=sc.goal_tolerance,
    )
    return {
        "controller": f"MILP [6] open loop ({waypoints} wp, T = {res.problem.horizon:g} s)",
        "runs": runs,
        "collisions": ol.collisions,
        "collision_rate": ol.collision_rate,
        "collision_ci": clopper_pearson(ol.collisions, runs, level),
        "arrivals": ol.arrivals,
        "arrival_rate": ol.arrivals / runs,
        "arrival_time": ol.arrival_time,
        "energy": {"mean": math.nan, "se": math.nan},
        "solve_seconds": res.solve_seconds,
        "segments_intersect": res.segments_intersect,
        "waypoint_collision_rate": ol.waypoint_collision_rate,
        "seconds": time.perf_counter() - t0,
    }


def compare_on_scenario(
    scenario,
    *,
    runs: int,
    seed: int = 0,
    plan=None,
    variant: str | None = None,
    speed: float = DEFAULT_SPEED,
    gain: float = DEFAULT_GAIN,
    dt: float = DEFAULT_DT,
    compensate_drift: bool = False,
    milp_waypoints: int | None = 8,
    milp_substeps: int = 50,
    milp_time_limit: float = 60.0,
    level: float = 0.95,
) -> dict:
    """The exit-time controller vs the tracking baseline vs the MILP [6] plan run open loop.

    Same scenario, same reference path, ``runs`` runs each, run i keyed by (seed, i):

    * exit-time controller: :func:`srhc_drake.analysis.studies.montecarlo.run_study` with the batch engine (variant:
      the scenario's); a collision is a measured clearance ≤ 0 at the engine's grid points;
      ``clearance_bound`` > 0 (each segment stays in B(x_k, r_max)) certifies every run's
      continuous path;
    * tracking: :func:`simulate_tracking` (``speed``, ``gain``, ``dt``, ``compensate_drift``);
    * MILP: :func:`srhc_drake.analysis.baselines.milp.solve_cc_milp` with ``milp_waypoints`` waypoints
      (2-D only; None skips it), executed open loop by :func:`~srhc_drake.analysis.baselines.milp.
      open_loop_collision_rate` over its horizon T; arrival = entering the goal ball within T.

    Returns ``{"scenario", "runs", "seed", "rows": [...], "details": {...}}``; each row has
    controller, runs, collisions, collision_rate, collision_ci, arrivals, arrival_rate,
    arrival_mean, arrival_se, arrival_q05/q50/q95, energy_mean, energy_se, seconds.
    """
    sc = _scenario(scenario)
    runs = integer("runs", runs)
    if plan is None:
        from srhc_drake.planning.plan_selection import plan_scenario

        plan = plan_scenario(sc, seed=sc.seed)
    variant = sc.check_controller(variant)
    rows, details = [], {}

    et = _exit_time_summary(sc, plan, variant, runs, seed, level)
    rows.append(_row(et))
    details["exit_time"] = et

    t0 = time.perf_counter()
    tr = simulate_tracking(
        sc, plan, runs=runs, seed=seed, speed=speed, gain=gain, dt=dt,
        compensate_drift=compensate_drift,
    )  # fmt: skip
    ts = tracking_summary(tr, level)
    ts["seconds"] = time.perf_counter() - t0
    rows.append(_row(ts))
    details["tracking"] = ts

    if milp_waypoints is not None and int(sc.n) == 2:
        ms = _milp_summary(sc, runs, seed, level, milp_waypoints, milp_substeps, milp_time_limit)
        if "error" not in ms:
            rows.append(_row(ms))
        details["milp"] = ms
    elif milp_waypoints is not None:
        details["milp"] = {"skipped": "the MILP's polygonal obstacle model is 2-D"}
    return {
        "scenario": str(getattr(sc, "name", "")),
        "runs": runs,
        "seed": int(seed),
        "level": level,
        "rows": rows,
        "details": details,
    }


def _row(d: dict) -> dict:
    at = d.get("arrival_time") or {}
    q = at.get("quantiles", {})
    en = d.get("energy") or {}
    return {
        "controller": d["controller"],
        "runs": d["runs"],
        "collisions": d["collisions"],
        "collision_rate": d["collision_rate"],
        "collision_ci": tuple(d["collision_ci"]),
        "arrivals": d["arrivals"],
        "arrival_rate": d["arrival_rate"],
        "arrival_mean": at.get("mean", math.nan),
        "arrival_se": at.get("se", math.nan),
        "arrival_q05": q.get("q05", math.nan),
        "arrival_q50": q.get("q50", math.nan),
        "arrival_q95": q.get("q95", math.nan),
        "energy_mean": en.get("mean", math.nan),
        "energy_se": en.get("se", math.nan),
        "seconds": d.get("seconds", math.nan),
    }


def format_comparison(result: dict) -> str:
    """The comparison of :func:`compare_on_scenario` as a fixed-width text table."""

    def missing(v) -> bool:
        return v is None or (isinstance(v, float) and not math.isfinite(v))

    def f(v, spec):
        return "n/a" if missing(v) else format(v, spec)

    def pm(mean, se, spec):
        if missing(mean):
            return "n/a"
        return f(mean, spec) + ("" if missing(se) else "±" + f(se, spec))

    head = (
        f"{'controller':<44} {'runs':>6} {'coll':>6} {'rate':>8} {'95% CI':>17} {'arrived':>8} "
        f"{'arrival ± SE':>15} {'q05':>6} {'q50':>6} {'q95':>6} {'energy ± SE':>15}"
    )
    lines = [f"{result['scenario']}: {result['runs']} runs per controller, seed {result['seed']}",
             head, "-" * len(head)]  # fmt: skip
    for r in result["rows"]:
        lo, hi = r["collision_ci"]
        lines.append(
            f"{r['controller']:<44} {r['runs']:>6} {r['collisions']:>6} "
            f"{r['collision_rate']:>8.4f} {f'[{lo:.4f},{hi:.4f}]':>17} {r['arrival_rate']:>8.4f} "
            f"{pm(r['arrival_mean'], r['arrival_se'], '.3f'):>15} "
            f"{f(r['arrival_q05'], '.2f'):>6} {f(r['arrival_q50'], '.2f'):>6} "
            f"{f(r['arrival_q95'], '.2f'):>6} "
            f"{pm(r['energy_mean'], r['energy_se'], '.3f'):>15}"
        )
    lines += ["", *COLUMNS_LEGEND]
    return "\n".join(lines)


#: What the columns of :func:`format_comparison` mean (printed under the table).
COLUMNS_LEGEND = (
    "coll: runs that touched an obstacle; rate, 95% CI: their fraction with its Clopper–Pearson "
    "interval.",
    "arrived: fraction of runs that entered the goal ball without a collision before; the MILP "
    "plan is executed open loop for its horizon T only, so a run arrives only if the plan's "
    "path and its noise pass through the goal ball by then.",
    "arrival ± SE, q05 q50 q95: time to the goal ball [s] over the arrived runs (mean ± standard "
    "error, quantiles).",
    "energy ± SE: control energy ∫ ½ uᵀa⁻¹u dt over the arrived runs; n/a for the MILP, whose "
    "cost is the L1 norm of its planned inputs, not this energy.",
)
