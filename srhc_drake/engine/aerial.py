"""Batch simulator of the aerial robot: many runs of the quadrotor behind its velocity loop, steered
by the exit-time law through the receding-horizon plan with recoveries (numba; docs/robots.md §2).

What is simulated is the Drake diagram of ``srhc run SCENE --robot quadrotor``
(:class:`srhc_drake.robots.quadrotor.QuadrotorVehicle` in ``build_navigation_diagram``), run by run:

* **dynamics and inner loop**: :func:`srhc_drake.robots.quadrotor_kernels.quadrotor_derivatives` and
  :func:`~srhc_drake.robots.quadrotor_kernels.velocity_loop` (the kernels the Drake ``LeafSystem`` s call),
  the loop evaluated continuously (at every stage of the integrator), rotor commands clipped to
  [0, thrust_max];
* **wind**: the diagram's white noise (:class:`srhc_drake.systems.white_noise.SwitchRestartedNoise`):
  holds on the grid [k h, (k + 1) h), h = ``simulation.noise_period``, cut at every switch (a
  fresh hold from the switch to the next grid time), w = η_j/√δ_j on hold j of length δ_j, η_j the
  first three normals of the :mod:`srhc_drake.core.rng` stream (s, j) of the run's seed s; the wind
  acceleration is σ_w w (force m σ_w w). Batch path p of stream ``seed`` has the run seed
  s = seed + p (:func:`drake_seed`), so it *is* the Drake run of that seed, up to the integrators'
  error (tested: switch times within 10⁻⁵ s);
* **law and switching**: the command of the active domain is the Drake controller's own
  ``systems.closed_form_command`` (``exit_problem.control_params`` on ``ExitLaw.params``; the bounded
  law continued radially beyond R), energy ∫ ½ |u|²/s² dt integrated with the state. The
  centre of mass crossing the ε-sphere switches to the next domain (the goal ball ends the run);
  crossing the outer sphere is an outer exit: with the bounded law a **recovery** replans from the
  exit state (:meth:`srhc_drake.planning.receding_horizon.RecedingHorizon.recover`, generation j at the j-th
  recovery, as the diagram's planner does), with the other laws the run ends. Domains whose ε-ball
  already holds the state are passed at once (the planner's "advance past every ball reached");
* **events**: as the diagram's directional witness functions, a crossing counts when the
  witness (r − ε, R − r) is positive at a step's start and not at its end; a recovery plan may put
  the exit state on its first domain's outer sphere (forced when the state lies on the planner's
  clearance-margin layer), and a vehicle still moving outwards then flies on outside the domain
  under the law continued from R, without an event, until it re-enters (docs/robots.md §2);
* **integration**: classical RK4, one step per noise hold (the right-hand side is smooth within a
  hold), a step that crosses a sphere is cut at the crossing (regula falsi on the radius over
  RK4 sub-steps from the step's start, to 10⁻¹⁰ of the step) and continued after the switch: the
  batch analogue of Drake's witness functions with the RK3 error-controlled integrator;
* **loss of control**: a run whose vehicle tilts past ``tilt_lost`` (default 90°: upside down) is
  stopped as *lost* (Drake's RPY state is singular at pitch ±90°, where its integrator gives up).

The **point robot** (``vehicle="point"``) runs through the same kernel with ẋ = u + σ w,
σ = the scenario's noise (the law's design model; the Drake point plant), the same w (path p of the
point and of the quadrotor see the same η_j on the same grid, cut at their own switches) and the
same recoveries: the reference the aerial robot is compared with. Correspondence of the noises:
the quadrotor's wind acceleration σ_w w acts on the velocity; behind an ideal first-order velocity
loop of bandwidth λ it displaces the centre of mass at low frequencies like the velocity
disturbance (σ_w/λ) w, so σ_w = λσ is the wind whose low-frequency effect equals the point
robot's noise (:func:`equivalent_wind`).

Per path: termination (goal, timeout, outer = failed or unrecoverable outer exit, lost), arrival
time, energy, outer exits (= recoveries with the bounded law), smallest clearance of the centre of
mass in the planning world along the grid (a collision of the body when ≤ 0), largest tilt, the
first ``n_events`` switch times with their kind, and the failure message of a failed recovery.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from numba import prange

from srhc_drake.core.checks import integer, positive
from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import ball_clearance
from srhc_drake.core.jit import kernel
from srhc_drake.core.markov import RUN_ENDS, TERM_GOAL, TERM_LOST, TERM_OUTER, TERM_TIMEOUT
from srhc_drake.core.rng import normal_at, seed_state_at
from srhc_drake.exitlaw.commands import closed_form_command
from srhc_drake.robots.quadrotor_kernels import quadrotor_derivatives, tilt_cosine, velocity_loop

if TYPE_CHECKING:
    from collections.abc import Sequence

    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.planning.receding_horizon import RecedingHorizon
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "QuadrotorBatchResult",
    "TERMINATIONS",
    "drake_seed",
    "equivalent_wind",
    "simulate_aerial_batch",
]

#: a path's status: a termination code of markov.RUN_ENDS, or one of two internal states, RUNNING
#: and RECOVER (paused for a replan), negative so that they are no termination code
GOAL, OUTER, TIMEOUT, LOST = TERM_GOAL, TERM_OUTER, TERM_TIMEOUT, TERM_LOST
RUNNING, RECOVER = -1, -2
#: a switch closer than this fraction of h to the next grid time starts no hold of its own
#: (as ``white_noise._MIN_HOLD``)
MIN_HOLD = 1e-9
#: termination codes of :class:`QuadrotorBatchResult` (``RECOVER`` is internal: paused for a replan)
TERMINATIONS = {code: RUN_ENDS[code] for code in (GOAL, TIMEOUT, OUTER, LOST)}
EV_INNER, EV_OUTER = 1, 2
#: a run whose recoveries follow each other within ZENO_DT seconds ZENO_COUNT times in a row is a
#: failed recovery (a Zeno cascade: the exit state lies on each new domain's outer sphere)
ZENO_DT, ZENO_COUNT = 1e-6, 20
_LAW = 8  # columns of a domain's law row: ExitLaw.params (c₁ c₂ c₃ ε R s² code M)


@kernel
def _rhs(quad, s, lp, inv_s2, bounded, K, u_hover, u_max, e_max, v_max, prm, noise, cmd, rot, ds):
    """ds = the closed loop's right-hand side (13: state and energy rate) at s."""
    closed_form_command(s[:3], lp, bounded, inv_s2, cmd)
    if quad:
        velocity_loop(s, cmd, K, u_hover, u_max, e_max, v_max, rot)
        quadrotor_derivatives(s, rot, noise, prm, ds)
        ds[12] = cmd[3]
    else:
        for k in range(3):
            ds[k] = cmd[k] + noise[k]
        ds[3] = cmd[3]


@kernel
def _rk4(
    quad,
    ns,
    s,
    dt,
    lp,
    inv_s2,
    bounded,
    K,
    u_hover,
    u_max,
    e_max,
    v_max,
    prm,
    noise,
    cmd,
    rot,
    k1,
    k2,
    k3,
    k4,
    tmp,
    out,
):
    """One classical RK4 step of length dt from s into out (ns = state size incl. energy)."""
    _rhs(quad, s, lp, inv_s2, bounded, K, u_hover, u_max, e_max, v_max, prm, noise, cmd, rot, k1)
    for j in range(ns):
        tmp[j] = s[j] + 0.5 * dt * k1[j]
    _rhs(quad, tmp, lp, inv_s2, bounded, K, u_hover, u_max, e_max, v_max, prm, noise, cmd, rot, k2)
    for j in range(ns):
        tmp[j] = s[j] + 0.5 * dt * k2[j]
    _rhs(quad, tmp, lp, inv_s2, bounded, K, u_hover, u_max, e_max, v_max, prm, noise, cmd, rot, k3)
    for j in range(ns):
        tmp[j] = s[j] + dt * k3[j]
    _rhs(quad, tmp, lp, inv_s2, bounded, K, u_hover, u_max, e_max, v_max, prm, noise, cmd, rot, k4)
    for j in range(ns):
        out[j] = s[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@kernel(inline=True)
def _radius(s, lp):
    d0 = s[0] - lp[0]
    d1 = s[1] - lp[1]
    d2 = s[2] - lp[2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@kernel
def _advance_path(
    p,
    quad,
    S,
    T,
    KH,
    XI,
    SEED,
    J,
    status,
    dom,
    pid,
    plan_law,
    plan_len,
    n_out,
    n_ev,
    ev_t,
    ev_k,
    clear,
    tilt_max,
    h,
    t_max,
    noise_scale,
    inv_s2,
    bounded,
    K,
    u_hover,
    u_max,
    e_max,
    v_max,
    prm,
    cos_lost,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    goal_last,
):
    """Advance path p (status RUNNING) until it ends or pauses for a recovery (RECOVER).

    S (P, ns): state and energy; T: time; KH: index of the current grid interval of the noise;
    XI (P, 3): the held noise w; SEED: the path's run seed, J: its hold counter; dom, pid: active domain of plan pid; plan_law
    (plans, D, 8), plan_len: the plans' law rows; the rest are outputs (module docstring)."""
    ns = S.shape[1]
    nev = ev_t.shape[1]
    st = np.empty(4, dtype=np.uint64)
    s = S[p].copy()
    s1 = np.empty(ns)
    s2 = np.empty(ns)
    k1 = np.empty(ns)
    k2 = np.empty(ns)
    k3 = np.empty(ns)
    k4 = np.empty(ns)
    tmp = np.empty(ns)
    cmd = np.empty(4)
    rot = np.empty(4)
    noise = np.empty(3)
    x3 = np.empty(3)
    t = T[p]
    kh = KH[p]
    jh = J[p]
    q = pid[p]
    d = dom[p]
    while True:
        t_next = min((kh + 1) * h, t_max)
        dt = t_next - t
        for k in range(3):
            noise[k] = noise_scale * XI[p, k]
        lp = plan_law[q, d]
        eps, R = lp[3], lp[4]
        _rk4(
            quad,
            ns,
            s,
            dt,
            lp,
            inv_s2,
            bounded,
            K,
            u_hover,
            u_max,
            e_max,
            v_max,
            prm,
            noise,
            cmd,
            rot,
            k1,
            k2,
            k3,
            k4,
            tmp,
            s1,
        )
        r0 = _radius(s, lp)
        r1 = _radius(s1, lp)
        event = 0  # a sign change of the witness from positive (as Drake's directional one)
        if r1 <= eps < r0:
            event = EV_INNER
        elif r0 < R <= r1:
            event = EV_OUTER
        if event != 0:  # cut the step at the crossing: Illinois regula falsi on θ ∈ (0, 1]
            rho = eps if event == EV_INNER else R
            fa = r0 - rho
            fb = r1 - rho
            a, b = 0.0, 1.0
            th = 1.0
            side = 0
            for _ in range(60):
                th = a + (b - a) * fa / (fa - fb) if fa != fb else 0.5 * (a + b)
                _rk4(
                    quad,
                    ns,
                    s,
                    th * dt,
                    lp,
                    inv_s2,
                    bounded,
                    K,
                    u_hover,
                    u_max,
                    e_max,
                    v_max,
                    prm,
                    noise,
                    cmd,
                    rot,
                    k1,
                    k2,
                    k3,
                    k4,
                    tmp,
                    s2,
                )
                fm = _radius(s2, lp) - rho
                if abs(fm) < 1e-12 or b - a < 1e-12:
                    break
                if (fm > 0.0) == (fa > 0.0):
                    a, fa = th, fm
                    if side == -1:
                        fb *= 0.5
                    side = -1
                else:
                    b, fb = th, fm
                    if side == 1:
                        fa *= 0.5
                    side = 1
            for j in range(ns):
                s1[j] = s2[j]
            t = t + th * dt
        else:
            t = t_next
        for j in range(ns):
            s[j] = s1[j]
        for k in range(3):
            x3[k] = s[k]
        c = ball_clearance(x3, obs_c, obs_r, ws_c, ws_r)
        if c < clear[p]:
            clear[p] = c
        if quad:
            ct = tilt_cosine(s)
            tl = math.acos(min(1.0, max(-1.0, ct)))
            if tl > tilt_max[p]:
                tilt_max[p] = tl
            if ct < cos_lost or abs(math.cos(s[4])) < 1e-6:
                status[p] = LOST
                break
        if event != 0:  # a fresh hold from the switch to the next grid time (SwitchRestartedNoise)
            nxt = (math.floor(t / h) + 1.0) * h
            delta = nxt - t
            if MIN_HOLD * h <= delta <= h:
                jh += 1
                _hold(SEED[p], jh, delta, XI, p, st)
        if event == EV_OUTER:
            n_out[p] += 1
        if event != 0 and n_ev[p] < nev:
            ev_t[p, n_ev[p]] = t
            ev_k[p, n_ev[p]] = event
            n_ev[p] += 1
        if event == EV_OUTER:
            status[p] = RECOVER if bounded else OUTER
            break
        if event == EV_INNER:
            # next domain; pass at once those whose ε-ball already holds the state
            while True:
                if d == plan_len[q] - 1 and goal_last:
                    status[p] = GOAL
                    break
                d += 1
                lpn = plan_law[q, d]
                if _radius(s, lpn) > lpn[3]:
                    break
            if status[p] == GOAL:
                break
        if t >= t_max:
            status[p] = TIMEOUT
            break
        if t >= (kh + 1) * h:  # a grid time: a new hold of length h
            kh += 1
            jh += 1
            _hold(SEED[p], jh, h, XI, p, st)
    S[p] = s
    T[p] = t
    KH[p] = kh
    J[p] = jh
    dom[p] = d


@kernel(parallel=True)
def _advance(
    quad,
    S,
    T,
    KH,
    XI,
    SEED,
    J,
    status,
    dom,
    pid,
    plan_law,
    plan_len,
    n_out,
    n_ev,
    ev_t,
    ev_k,
    clear,
    tilt_max,
    h,
    t_max,
    noise_scale,
    inv_s2,
    bounded,
    K,
    u_hover,
    u_max,
    e_max,
    v_max,
    prm,
    cos_lost,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    goal_last,
):
    """:func:`_advance_path` for every path with status RUNNING, in parallel."""
    for p in prange(S.shape[0]):
        if status[p] == RUNNING:
            _advance_path(
                p,
                quad,
                S,
                T,
                KH,
                XI,
                SEED,
                J,
                status,
                dom,
                pid,
                plan_law,
                plan_len,
                n_out,
                n_ev,
                ev_t,
                ev_k,
                clear,
                tilt_max,
                h,
                t_max,
                noise_scale,
                inv_s2,
                bounded,
                K,
                u_hover,
                u_max,
                e_max,
                v_max,
                prm,
                cos_lost,
                obs_c,
                obs_r,
                ws_c,
                ws_r,
                goal_last,
            )


@kernel(inline=True)
def _hold(seed, j, delta, XI, p, st):
    """XI[p] = η/√δ, η the first three normals of the stream (seed, j): hold j of the run."""
    seed_state_at(seed, np.uint64(j), st, 0)
    f = 1.0 / math.sqrt(delta)
    for k in range(3):
        XI[p, k] = normal_at(st, 0) * f


@kernel(parallel=True)
def _seed(SEED, h, XI):
    """Hold 0 ([0, h)) of every path."""
    for i in prange(SEED.shape[0]):
        st = np.empty(4, dtype=np.uint64)
        _hold(SEED[i], 0, h, XI, i, st)


def drake_seed(seed: int, path: int) -> int:
    """The seed of the Drake run whose noise is batch path ``path`` of stream ``seed``: seed + path
    (the diagram's :class:`~srhc_drake.systems.white_noise.SwitchRestartedNoise` of a run with seed s
    draws hold j from the stream (s, j), as the batch path does)."""
    return int(seed) + int(path)


def equivalent_wind(sigma: float, bandwidth: float) -> float:
    """σ_w = λ σ: the wind acceleration intensity whose low-frequency displacement behind an ideal
    first-order velocity loop of bandwidth λ equals a velocity noise σ (module docstring)."""
    return float(sigma) * float(bandwidth)


@dataclass
class QuadrotorBatchResult:
    """Per path (arrays of length P): ``termination`` (codes of :data:`TERMINATIONS`), ``t_end``,
    ``energy`` (∫ ½ |u|²/s² dt), ``outer_exits``, ``recoveries`` (outer exits after which the run
    went on), ``failed_recovery`` (a recovery replan was impossible), ``min_clearance`` (of the
    centre of mass in the planning world, at the grid points), ``tilt_max`` [rad] (0 for the point),
    ``events_t``/``events_kind`` (P, n_events: the first switch times, 1 inner, 2 outer, 0 none);
    ``failures``: {path: message}; ``meta``: the settings."""

    vehicle: str
    seed: int
    first_path: int
    termination: np.ndarray
    t_end: np.ndarray
    energy: np.ndarray
    outer_exits: np.ndarray
    recoveries: np.ndarray
    failed_recovery: np.ndarray
    min_clearance: np.ndarray
    tilt_max: np.ndarray
    events_t: np.ndarray
    events_kind: np.ndarray
    failures: dict = field(default_factory=dict)
    wall_seconds: float = 0.0
    meta: dict = field(default_factory=dict)

    @property
    def n_paths(self) -> int:
        return int(self.termination.size)

    @property
    def goal(self) -> np.ndarray:
        return self.termination == GOAL

    @property
    def arrival_time(self) -> np.ndarray:
        """t_end where the goal was reached, NaN elsewhere."""
        return np.where(self.goal, self.t_end, np.nan)

    def count(self, name: str) -> int:
        code = {v: k for k, v in TERMINATIONS.items()}[name]
        return int(np.sum(self.termination == code))


class _PlanPool:
    """The law rows of every plan the runs use: plan 0 the start plan, one more per recovery."""

    def __init__(self, world, variant, M, sigma, capacity_domains=32, u_cap=None):
        self.world, self.variant, self.M, self.sigma = world, variant, M, sigma
        self.u_cap = u_cap
        self.rows: list[np.ndarray] = []
        self.D = capacity_domains

    def add(self, domains: Sequence[Domain]) -> int:
        from srhc_drake.exitlaw.closed_form import ExitLaw

        rows = np.array(
            [
                ExitLaw(
                    d.center, d.eps, d.R, s=self.sigma, variant=self.variant, M=self.penalty(d)
                ).params[:_LAW]
                for d in domains
            ]
        )
        self.rows.append(rows)
        self.D = max(self.D, rows.shape[0])
        return len(self.rows) - 1

    def penalty(self, d) -> float:
        """M of domain ``d``'s law: M, or with the cap ``u_cap`` of the bounded law
        min(M, penalty_for_input_bound(ε, R, u_cap)), as ``ExitTimeController(u_max=…)``."""
        if self.u_cap is None or self.variant != "bounded":
            return self.M
        from srhc_drake.sampled.commands import penalty_for_input_bound

        Mu = penalty_for_input_bound(d.eps, d.R, 3, s=self.sigma, u_max=self.u_cap)
        return min(float(self.M), Mu)

    def arrays(self):
        law = np.zeros((len(self.rows), self.D, _LAW))
        ln = np.zeros(len(self.rows), dtype=np.int64)
        for i, r in enumerate(self.rows):
            law[i, : r.shape[0]] = r
            ln[i] = r.shape[0]
        return law, ln


def simulate_aerial_batch(
    world: Scenario,
    n_paths: int,
    seed: int = 0,
    *,
    vehicle: str = "quadrotor",
    q_v: float = 10.0,
    wind_sigma: float = 1.0,
    v_error_max: float | None = None,
    v_command_max: float | None = None,
    thrust_max: float | None = None,
    variant: str = "bounded",
    M: float | None = None,
    t_max: float | None = None,
    first_path: int = 0,
    tilt_lost: float = math.pi / 2,
    n_events: int = 64,
    max_recoveries: int = 1000,
    planner: RecedingHorizon | None = None,
    u_max: float | None = None,
) -> QuadrotorBatchResult:
    """``n_paths`` runs (paths ``first_path …`` of the stream ``seed``) of the aerial robot
    (``vehicle="quadrotor"``, loop weight ``q_v``, wind σ_w = ``wind_sigma``, velocity-error limit
    ``v_error_max``, speed limit ``v_command_max``, default
    ``V_COMMAND_MAX``) or of the point robot (``vehicle="point"``) in the planning world ``world``
    (a 3-D scenario with a = s² I; the quadrotor's is ``scenario.inflated(QUADROTOR_MARGIN)``)
    under the law ``variant`` (penalty ``M``, default the scenario's) over the receding-horizon
    plan with recoveries (module docstring), until the goal, an unrecoverable outer exit, a loss
    of control or ``t_max`` (default ``world.simulation.t_max``). ``planner``: a
    :class:`~srhc_drake.planning.receding_horizon.RecedingHorizon` of ``world`` to reuse (its navigation function);
    a new one otherwise. A run stops (termination ``outer``, a failed recovery) at its
    ``max_recoveries``-th outer exit, or after a cascade of :data:`ZENO_COUNT` recoveries each
    within :data:`ZENO_DT` s of the last (Drake's diagram runs such a cascade on, a few 10⁻¹⁰ s per
    recovery, until a replan fails). ``u_max``: with ``bounded``, the cap of ``srhc run``'s
    law: each domain's penalty is min(M, penalty_for_input_bound(ε_i, R_i, u_max)), so sup ‖u‖
    ≤ u_max on every annulus (the Drake controller's ``u_max``)."""
    from srhc_drake.exitlaw import closed_form as ep
    from srhc_drake.planning.receding_horizon import RecedingHorizon

    variant, code, Mv, sigma = _check_aerial(
        world, vehicle, n_paths, first_path, n_events, max_recoveries, seed, variant, M, u_max
    )
    u_cap = u_max  # the law's cap (the flight's u_max is the rotors' thrust limit)
    t_max = positive("t_max", world.simulation.t_max if t_max is None else t_max)
    h = float(world.simulation.noise_period)
    quad = vehicle == "quadrotor"
    fl = _flight(quad, sigma, q_v, wind_sigma, thrust_max, v_error_max, v_command_max)

    rh = RecedingHorizon(world) if planner is None else planner
    base_nav = rh.nav
    t0 = time.perf_counter()
    rh.start()
    rh.finish()
    pool = _PlanPool(world, variant, Mv, sigma, u_cap=u_cap)
    pool.add(rh.domains)
    goal_last = bool(np.allclose(rh.domains[-1].center, world.goal_array))
    paths = _AerialPaths.start(world, int(n_paths), fl.ns, seed, first_path, h, n_events, pool)
    oc = np.ascontiguousarray(world.obstacle_centers, dtype=float).reshape(-1, 3)
    orad = np.asarray(world.obstacle_radii, dtype=float)
    wc = np.asarray(world.workspace_center, dtype=float)
    obstacles = (oc, orad, wc, float(world.workspace.radius))
    limits = (h, t_max, sigma, code == ep.BOUNDED, math.cos(tilt_lost))
    while np.any(paths.status == RUNNING):
        law, ln = pool.arrays()
        _advance_paths(paths, quad, fl, law, ln, limits, obstacles, goal_last)
        for p in np.flatnonzero(paths.status == RECOVER):
            _recover_path(paths, int(p), rh, pool, base_nav, max_recoveries)
    rh.nav = base_nav
    wall = time.perf_counter() - t0
    S = paths.S
    return QuadrotorBatchResult(
        vehicle=vehicle,
        seed=int(seed),
        first_path=int(first_path),
        termination=paths.status.copy(),
        t_end=paths.T,
        energy=S[:, fl.ns - 1].copy(),
        outer_exits=paths.n_out,
        recoveries=paths.recov,
        failed_recovery=paths.failed,
        min_clearance=paths.clear,
        tilt_max=paths.tilt,
        events_t=paths.ev_t,
        events_kind=paths.ev_k,
        failures=paths.failures,
        wall_seconds=wall,
        meta={
            "variant": variant,
            "M": float(Mv),
            "u_max": None if u_cap is None else float(u_cap),
            "sigma": sigma,
            "q_v": float(q_v) if quad else None,
            "bandwidth": float(fl.bandwidth) if quad else None,
            "wind_sigma": float(wind_sigma) if quad else None,
            "v_error_max": float(fl.e_max) if quad else None,
            "v_command_max": (float(fl.v_max) if math.isfinite(fl.v_max) else None)
            if quad
            else None,
            "noise_period": h,
            "t_max": float(t_max),
            "plans": len(pool.rows),
            "threads": numba.get_num_threads(),
        },
    )


def _check_aerial(
    world: Scenario,
    vehicle: str,
    n_paths: int,
    first_path: int,
    n_events: int,
    max_recoveries: int,
    seed: int,
    variant: str,
    M: float | None,
    u_max: float | None,
) -> tuple[str, int, float, float]:
    """The checked arguments of :func:`simulate_aerial_batch`: ``(variant, law code, M, s)``;
    InputError on another vehicle, a scenario not in 3-D, with drift or σ ≠ s·I, a bad count or
    seed, a law that is not a closed form, or a cap ``u_max`` of another law than ``bounded``."""
    from srhc_drake.exitlaw import closed_form as ep

    if vehicle not in ("quadrotor", "point"):
        raise InputError("vehicle", f"must be 'quadrotor' or 'point', got {vehicle!r}")
    if world.n != 3:
        raise InputError("scenario", "the aerial simulator flies in a 3-D scenario (n = 3)")
    integer("n_paths", n_paths)
    integer("first_path", first_path, minimum=0)
    integer("n_events", n_events, minimum=1)
    integer("max_recoveries", max_recoveries, minimum=0)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**52:
        raise InputError("seed", f"must be an integer in [0, 2^52), got {seed!r}")
    if seed + first_path + n_paths > 2**53:
        raise InputError("seed", "seed + paths must stay below 2^53 (the Drake runs' seeds)")
    variant = world.check_controller(variant)
    if variant not in ("exact", "paper", "bounded"):
        raise InputError(
            "controller", f"the aerial simulator needs a closed-form law, not {variant!r}"
        )
    code, Mv = ep.check_variant(variant, world.controller.M if M is None else M)
    u_cap = u_max
    if u_cap is not None and not (variant == "bounded" and math.isfinite(u_cap) and u_cap > 0):
        raise InputError("u_max", f"a positive input bound of the bounded law, got {u_cap}")
    sig = np.asarray(world.sigma_matrix(), dtype=float)
    if sig.shape != (3, 3) or not np.allclose(sig, sig[0, 0] * np.eye(3)):
        raise InputError("diffusion", "the aerial simulator needs σ = s·I")
    if world.has_drift():
        raise InputError("drift", "the aerial simulator has no drift model (b = 0)")
    return variant, code, Mv, float(sig[0, 0])


@dataclass(frozen=True)
class _Flight:
    """The vehicle's constants as the kernel takes them: the velocity loop's gain ``K``, hover
    thrust, thrust limit ``u_max``, velocity-error limit ``e_max`` and speed limit ``v_max`` (the
    velocity command's saturation; ∞ for the point), the plant's parameters
    ``prm``, the noise scale (σ_w, or s for the point), the state size ``ns`` (with the energy
    last) and the loop's bandwidth (∞ for the point)."""

    K: np.ndarray
    u_hover: float
    u_max: float
    e_max: float
    v_max: float
    prm: np.ndarray
    noise_scale: float
    ns: int
    bandwidth: float


def _flight(
    quad: bool,
    sigma: float,
    q_v: float,
    wind_sigma: float,
    thrust_max: float | None,
    v_error_max: float | None,
    v_command_max: float | None,
) -> _Flight:
    """The :class:`_Flight` of the quadrotor (its wind plant and velocity LQR, loop weight ``q_v``)
    or, when not ``quad``, of the point robot (no loop, noise s)."""
    if not quad:
        return _Flight(np.zeros((4, 12)), 0.0, 0.0, 1.0, math.inf, np.zeros(23), sigma, 4, math.inf)
    from srhc_drake.robots.quadrotor import (
        V_COMMAND_MAX,
        V_ERROR_MAX,
        VelocityLQR,
        WindQuadrotorPlant,
    )

    plant = WindQuadrotorPlant(wind_sigma=positive_or_zero("wind_sigma", wind_sigma))
    e_lim = V_ERROR_MAX if v_error_max is None else v_error_max
    v_lim = V_COMMAND_MAX if v_command_max is None else v_command_max
    loop = VelocityLQR(
        plant, q_v=q_v, thrust_max=thrust_max, v_error_max=e_lim, v_command_max=v_lim
    )
    return _Flight(
        loop.K,
        float(loop.u_hover[0]),
        loop.thrust_max,
        loop.v_error_max,
        loop.v_command_max,
        plant.params,
        float(wind_sigma),
        13,
        loop.bandwidth(),
    )


@dataclass
class _AerialPaths:
    """The state of every path of an aerial batch between kernel calls: ``S`` (P, ns) the robot's
    state with its energy last, ``T`` the time, ``KH``/``XI``/``SEED``/``J`` the held wind noise
    (hold index, value, stream), ``status``, ``dom``/``pid`` the domain and plan, the outer exits
    and switch events, clearance and tilt, and the recoveries (their count, failures, the cascade
    counter ``zeno`` with the last recovery's time, and each path's own navigation function)."""

    S: np.ndarray
    T: np.ndarray
    KH: np.ndarray
    XI: np.ndarray
    SEED: np.ndarray
    J: np.ndarray
    status: np.ndarray
    dom: np.ndarray
    pid: np.ndarray
    n_out: np.ndarray
    n_ev: np.ndarray
    ev_t: np.ndarray
    ev_k: np.ndarray
    clear: np.ndarray
    tilt: np.ndarray
    recov: np.ndarray
    failed: np.ndarray
    zeno: np.ndarray
    t_rec: np.ndarray
    failures: dict[int, str] = field(default_factory=dict)
    navs: dict[int, NavigationFunction] = field(default_factory=dict)

    @classmethod
    def start(
        cls,
        world: Scenario,
        P: int,
        ns: int,
        seed: int,
        first_path: int,
        h: float,
        n_events: int,
        pool: _PlanPool,
    ) -> _AerialPaths:
        """``P`` paths at the start of ``world``, paths ``first_path …`` of the stream ``seed``,
        with their first wind hold drawn; the start passes the ε-balls of the start plan (plan 0
        of ``pool``) that already hold it (the planner's advance)."""
        S = np.zeros((P, ns))
        S[:, :3] = world.start_array
        XI = np.zeros((P, 3))
        SEED = np.arange(P, dtype=np.uint64) + np.uint64(seed + first_path)
        _seed(SEED, h, XI)
        paths = cls(
            S=S,
            T=np.zeros(P),
            KH=np.zeros(P, dtype=np.int64),
            XI=XI,
            SEED=SEED,
            J=np.zeros(P, dtype=np.int64),
            status=np.full(P, RUNNING, dtype=np.int8),
            dom=np.zeros(P, dtype=np.int64),
            pid=np.zeros(P, dtype=np.int64),
            n_out=np.zeros(P, dtype=np.int64),
            n_ev=np.zeros(P, dtype=np.int64),
            ev_t=np.full((P, n_events), np.nan),
            ev_k=np.zeros((P, n_events), dtype=np.int8),
            clear=np.full(P, np.inf),
            tilt=np.zeros(P),
            recov=np.zeros(P, dtype=np.int64),
            failed=np.zeros(P, dtype=bool),
            zeno=np.zeros(P, dtype=np.int64),
            t_rec=np.full(P, -np.inf),
        )
        law, ln = pool.arrays()
        for d in range(ln[0] - 1):
            if np.linalg.norm(world.start_array - law[0, d, :3]) > law[0, d, 3]:
                break
            paths.dom[:] = d + 1
        return paths


def _advance_paths(
    paths: _AerialPaths,
    quad: bool,
    fl: _Flight,
    law: np.ndarray,
    ln: np.ndarray,
    limits: tuple[float, float, float, bool, float],
    obstacles: tuple[np.ndarray, np.ndarray, np.ndarray, float],
    goal_last: bool,
) -> None:
    """One call of the kernel :func:`_advance`: every running path on until it ends or needs a
    recovery (status RECOVER), over the plans' law rows ``law`` (lengths ``ln``); ``limits`` =
    (hold period h, t_max, s, bounded law, cos of the tilt of a lost control), ``obstacles`` =
    (centres, radii, workspace centre, workspace radius) for the clearance."""
    p = paths
    h, t_max, sigma, bounded, cos_lost = limits
    oc, orad, wc, wr = obstacles
    _advance(
        quad,
        p.S,
        p.T,
        p.KH,
        p.XI,
        p.SEED,
        p.J,
        p.status,
        p.dom,
        p.pid,
        law,
        ln,
        p.n_out,
        p.n_ev,
        p.ev_t,
        p.ev_k,
        p.clear,
        p.tilt,
        h,
        t_max,
        fl.noise_scale,
        1.0 / sigma**2,
        bounded,
        fl.K,
        fl.u_hover,
        fl.u_max,
        fl.e_max,
        fl.v_max,
        fl.prm,
        cos_lost,
        oc,
        orad,
        wc,
        wr,
        goal_last,
    )


def _fail(paths: _AerialPaths, p: int, message: str) -> None:
    """Path ``p`` ends at an outer exit whose recovery failed, for the reason ``message``."""
    paths.status[p] = OUTER
    paths.failed[p] = True
    paths.failures[p] = message


def _recover_path(
    paths: _AerialPaths,
    p: int,
    rh: RecedingHorizon,
    pool: _PlanPool,
    base_nav: NavigationFunction,
    max_recoveries: int,
) -> None:
    """The recovery of path ``p`` after an outer exit: a replan from its exit state (with the
    path's own navigation function, ``rh.recover``) whose plan joins ``pool``, the path going on
    in the first domain that does not hold it in its ε-ball; the path fails at its
    ``max_recoveries``-th recovery, in a cascade of :data:`ZENO_COUNT` recoveries each within
    :data:`ZENO_DT` s of the last, or when the replan fails, and reaches the goal when the exit
    state lies in the goal ball."""
    if paths.recov[p] >= max_recoveries:
        _fail(paths, p, f"more than {max_recoveries} recoveries")
        return
    paths.zeno[p] = paths.zeno[p] + 1 if paths.T[p] - paths.t_rec[p] < ZENO_DT else 0
    paths.t_rec[p] = paths.T[p]
    if paths.zeno[p] >= ZENO_COUNT:
        _fail(
            paths,
            p,
            f"recovery cascade: {ZENO_COUNT} recoveries within {ZENO_DT:g} s each "
            "(the exit state lies on the outer sphere of every new domain)",
        )
        return
    rh.generation = int(paths.recov[p])  # recover() makes generation recov + 1
    rh.nav = paths.navs.get(p, base_nav)
    try:
        rh.recover(paths.S[p, :3].copy())
    except PlanningError as exc:
        _fail(paths, p, f"recovery replan failed: {exc}")
        return
    if rh.nav is not base_nav:
        paths.navs[p] = rh.nav
    paths.recov[p] += 1
    if not rh.domains:  # the exit state lies in the goal ball: nothing left to plan
        paths.status[p] = GOAL
        return
    paths.pid[p] = pool.add(rh.domains)
    rows = pool.rows[paths.pid[p]]
    d = 0
    while d < rows.shape[0] - 1 and np.linalg.norm(paths.S[p, :3] - rows[d, :3]) <= rows[d, 3]:
        d += 1
    paths.dom[p] = d
    paths.status[p] = RUNNING


def positive_or_zero(name: str, value: Any) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise InputError(name, f"must be a non-negative number, got {value}")
    return v
