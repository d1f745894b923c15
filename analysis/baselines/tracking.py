r"""Deterministic tracking baseline: the planned path followed by a proportional controller.

What a user tries first: take the same reference path as the exit-time controller
(``Plan.reference_path`` of :func:`srhc_drake.domains.plan_scenario`, the path of the randomized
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
:func:`analysis.baselines.milp.discretize`),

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
  :mod:`analysis.baselines.geometry`: ``dist(c_o, [p, p']) ≤ r_o``);
* between the points, the Brownian bridge: for each sphere of radius ρ (obstacle, workspace,
  goal) with signed distances ``y = ‖p − c‖ − ρ`` and ``y'`` of the same sign, a crossing is drawn
  with the probability

      P[cross | y, y'] = exp(−2 y y' / (e_rᵀ P_h e_r)),    P_h = C Q_h Cᵀ,  e_r = (p − c)/‖p − c‖,

  the exact crossing probability of a half-plane by a Brownian bridge with the step's radial
  variance (the same rule as the batch engine's sphere crossings, :mod:`srhc_drake.engine`);
  its error for a sphere is of higher order in h. For a double integrator (noise on the
  acceleration) the position is C¹, ``P_h = O(h³)`` and the chord test is what acts.

An obstacle hit or a workspace exit is a *collision*; when it happens in the same step as the
arrival, the collision counts (conservative). The event time is interpolated linearly,
``t_j + θ h`` with θ = |y| / (|y| + |y'|). A run ends at the first collision (``stop_on_collision``),
at the arrival (``stop_at_goal``) or after ``n_steps`` steps (time limit ``t_max``).

Random numbers
--------------
Path i draws its normals ``ξ_j`` and the bridge uniforms from the batch engine's own
generator, :func:`srhc_drake.engine._seed_state` (xoshiro256** keyed by
splitmix64 of (seed, i)), ``_normals`` and ``_uniform``: run i of a baseline uses path i's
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
from numba import njit, prange

from analysis.montecarlo import clopper_pearson, summary
from srhc_drake.engine import _normals, _seed_state, _uniform
from srhc_drake.errors import InputError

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

#: termination codes of a run
GOAL, COLLISION, WORKSPACE_EXIT, END = 0, 1, 2, 3
TERMINATIONS = ("goal", "collision", "workspace_exit", "end")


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


# ---------------------------------------------------------------------------------- the kernel
@njit(cache=True)
def _draw_normals(st, z):
    """The engine's normals, compiled once here (not inlined into every caller)."""
    _normals(st, z)


@njit(cache=True)
def _draw_uniform(st):
    """The engine's uniform in (0, 1), compiled once here."""
    return _uniform(st)


@njit(cache=True, error_model="numpy")
def _radial_var(p, c, d, Pq):
    """e_rᵀ P_h e_r with e_r = (p − c)/d."""
    n = p.shape[0]
    q = 0.0
    for i in range(n):
        ai = 0.0
        for j in range(n):
            ai += Pq[i, j] * (p[j] - c[j])
        q += (p[i] - c[i]) * ai
    return q / (d * d)


@njit(cache=True, error_model="numpy")
def _seg_dist(p, q, c):
    """Distance from c to the segment [p, q]: the formula of
    :func:`analysis.baselines.geometry.segment_point_distance`, one point in a numba kernel
    (tested equal)."""
    n = p.shape[0]
    dd = 0.0
    num = 0.0
    for i in range(n):
        di = q[i] - p[i]
        dd += di * di
        num += (c[i] - p[i]) * di
    s = num / dd if dd > 0.0 else 0.0
    if s < 0.0:
        s = 0.0
    elif s > 1.0:
        s = 1.0
    r2 = 0.0
    for i in range(n):
        e = p[i] + s * (q[i] - p[i]) - c[i]
        r2 += e * e
    return math.sqrt(r2)


@njit(cache=True, error_model="numpy")
def _norm_diff(p, c):
    r2 = 0.0
    for i in range(p.shape[0]):
        d = p[i] - c[i]
        r2 += d * d
    return math.sqrt(r2)


@njit(cache=True, error_model="numpy")
def _bridge(st, y0, y1, var):
    """Brownian-bridge crossing between y0, y1 > 0 of radial variance var (module docstring)."""
    if var <= 0.0:
        return False
    q = 2.0 * y0 * y1 / var
    return q < 40.0 and _draw_uniform(st) < math.exp(-q)


@njit(cache=True, error_model="numpy")
def _sim_path(
    gidx, row, seed, x0, Ad, Bd, cd, Ld, C, Pq, uff, Kx, W, h, n_steps, goal, goal_tol,
    stop_goal, stop_coll, obs_c, obs_r, ws_c, ws_r, rec_idx,
    status, t_end, t_goal, t_coll, hit, ws_exit, clear, energy, x_end, rec, nsteps,
):  # fmt: skip
    """One run (global index ``gidx``) written into row ``row`` of the outputs."""
    nx = x0.shape[0]
    nu = Bd.shape[1]
    m = Ld.shape[1]
    n = C.shape[0]
    J = obs_r.shape[0]
    S = uff.shape[0]
    st = np.empty(4, dtype=np.uint64)
    _seed_state(seed, np.uint64(gidx), st)
    z = np.empty(m)
    x = np.empty(nx)
    x1 = np.empty(nx)
    u = np.empty(nu)
    p = np.empty(n)
    p1 = np.empty(n)
    cj = np.empty(n)
    for i in range(nx):
        x[i] = x0[i]
    for i in range(n):
        v = 0.0
        for j in range(nx):
            v += C[i, j] * x[j]
        p[i] = v
    t = 0.0
    en = 0.0
    tg = math.nan
    tc = math.nan
    collided = False
    exited = False
    arrived = False
    ws_on = ws_r > 0.0
    cmin = math.inf
    # the start itself
    if ws_on:
        cmin = ws_r - _norm_diff(p, ws_c)
        if cmin <= 0.0:
            exited = True
            collided = True
            tc = 0.0
    for o in range(J):
        for i in range(n):
            cj[i] = obs_c[o, i]
        d = _norm_diff(p, cj) - obs_r[o]
        if d < cmin:
            cmin = d
        if d <= 0.0:
            hit[row, o] = True
            if not collided:
                collided = True
                tc = 0.0
    if goal_tol >= 0.0 and _norm_diff(p, goal) <= goal_tol and not collided:
        arrived = True
        tg = 0.0
    k_rec = 0
    steps = 0
    done = (collided and stop_coll) or (arrived and stop_goal)
    while not done and steps < n_steps:
        s = steps if steps < S else S - 1
        # sampled-and-held law u = uff − Kx x, energy ½ uᵀ W u h
        for i in range(nu):
            v = uff[s, i]
            for j in range(nx):
                v -= Kx[i, j] * x[j]
            u[i] = v
        q = 0.0
        for i in range(nu):
            wi = 0.0
            for j in range(nu):
                wi += W[i, j] * u[j]
            q += u[i] * wi
        en += 0.5 * q * h
        # exact step of the linear-Gaussian plant
        _draw_normals(st, z)
        for i in range(nx):
            v = cd[i]
            for j in range(nx):
                v += Ad[i, j] * x[j]
            for j in range(nu):
                v += Bd[i, j] * u[j]
            for j in range(m):
                v += Ld[i, j] * z[j]
            x1[i] = v
        for i in range(n):
            v = 0.0
            for j in range(nx):
                v += C[i, j] * x1[j]
            p1[i] = v
        # events between p and p1
        theta_c = 2.0
        for o in range(J):
            if hit[row, o]:
                continue
            for i in range(n):
                cj[i] = obs_c[o, i]
            r = obs_r[o]
            d0 = _norm_diff(p, cj)
            y0 = d0 - r
            y1 = _norm_diff(p1, cj) - r
            if y1 < cmin:
                cmin = y1
            inside = y1 <= 0.0
            if not inside:
                inside = _seg_dist(p, p1, cj) <= r
            if not inside:
                inside = _bridge(st, y0, y1, _radial_var(p, cj, d0, Pq))
            if inside:
                hit[row, o] = True
                th = y0 / (y0 + abs(y1)) if y0 + abs(y1) > 0.0 else 0.0
                if th < theta_c:
                    theta_c = th
        if ws_on and not exited:
            d0 = _norm_diff(p, ws_c)
            y0 = ws_r - d0
            y1 = ws_r - _norm_diff(p1, ws_c)
            if y1 < cmin:
                cmin = y1
            out = y1 <= 0.0
            if not out and d0 > 0.0:
                out = _bridge(st, y0, y1, _radial_var(p, ws_c, d0, Pq))
            if out:
                exited = True
                th = y0 / (y0 + abs(y1)) if y0 + abs(y1) > 0.0 else 0.0
                if th < theta_c:
                    theta_c = th
        if theta_c <= 1.0 and not collided:
            collided = True
            tc = t + theta_c * h
        if goal_tol >= 0.0 and not arrived and not collided:
            d0 = _norm_diff(p, goal)
            y0 = d0 - goal_tol
            y1 = _norm_diff(p1, goal) - goal_tol
            reach = y1 <= 0.0
            if not reach and d0 > 0.0:
                reach = _bridge(st, y0, y1, _radial_var(p, goal, d0, Pq))
            if reach:
                arrived = True
                th = y0 / (y0 + abs(y1)) if y0 + abs(y1) > 0.0 else 0.0
                tg = t + th * h
        steps += 1
        t = steps * h
        for i in range(nx):
            x[i] = x1[i]
        for i in range(n):
            p[i] = p1[i]
        while k_rec < rec_idx.shape[0] and rec_idx[k_rec] == steps:
            for i in range(n):
                rec[row, k_rec, i] = p[i]
            k_rec += 1
        done = (collided and stop_coll) or (arrived and stop_goal)
    if collided and stop_coll:
        status[row] = WORKSPACE_EXIT if (exited and not np.any(hit[row])) else COLLISION
        t_end[row] = tc
    elif arrived and stop_goal:
        status[row] = GOAL
        t_end[row] = tg
    else:
        status[row] = END
        t_end[row] = t
    t_goal[row] = tg
    t_coll[row] = tc
    ws_exit[row] = exited
    clear[row] = cmin
    energy[row] = en
    for i in range(nx):
        x_end[row, i] = x[i]
    nsteps[row] = steps


@njit(cache=True, error_model="numpy", parallel=True)
def _sim_batch(
    first, P, seed, x0, Ad, Bd, cd, Ld, C, Pq, uff, Kx, W, h, n_steps, goal, goal_tol,
    stop_goal, stop_coll, obs_c, obs_r, ws_c, ws_r, rec_idx,
    status, t_end, t_goal, t_coll, hit, ws_exit, clear, energy, x_end, rec, nsteps,
):  # fmt: skip
    for i in prange(P):
        _sim_path(
            first + i, i, seed, x0, Ad, Bd, cd, Ld, C, Pq, uff, Kx, W, h, n_steps, goal,
            goal_tol, stop_goal, stop_coll, obs_c, obs_r, ws_c, ws_r, rec_idx,
            status, t_end, t_goal, t_coll, hit, ws_exit, clear, energy, x_end, rec, nsteps,
        )  # fmt: skip


# ---------------------------------------------------------------------------------- results
@dataclass
class LinearSimResult:
    """Per-run records of :func:`simulate_linear` (runs ``first_path`` … + n_runs − 1).

    termination (P,) codes ``TERMINATIONS`` (goal, collision, workspace_exit, end); t_end: time
    of that event (end: the last grid time); t_goal / t_collision: first arrival / collision time
    (NaN if none); obstacle_hit (P, J); workspace_exit (P,); min_clearance (P,): smallest signed
    distance to the obstacles and the workspace boundary at the grid points (lower bound of the
    obstacle distance at the end points checked); energy (P,) ``Σ ½ uᵀ W u h``; x_end (P, nx);
    recorded (P, R, n): positions at the steps ``record_steps`` (NaN if the run stopped before);
    n_steps (P,).
    """

    first_path: int
    seed: int
    dt: float
    termination: np.ndarray
    t_end: np.ndarray
    t_goal: np.ndarray
    t_collision: np.ndarray
    obstacle_hit: np.ndarray
    workspace_exit: np.ndarray
    min_clearance: np.ndarray
    energy: np.ndarray
    x_end: np.ndarray
    recorded: np.ndarray
    n_steps: np.ndarray
    wall_seconds: float = math.nan

    @property
    def n_runs(self) -> int:
        return int(self.termination.shape[0])

    @property
    def collided(self) -> np.ndarray:
        """An obstacle hit or a workspace exit."""
        return self.obstacle_hit.any(axis=1) | self.workspace_exit

    @property
    def arrived(self) -> np.ndarray:
        """Reached the goal ball without a collision before."""
        return np.isfinite(self.t_goal)


def _matrix(name, value, shape) -> np.ndarray:
    a = np.ascontiguousarray(np.asarray(value, dtype=float))
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise InputError(name, f"must be a finite array of shape {shape}, got {a.shape}")
    return a


def _sqrtm_psd(Q: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    return np.ascontiguousarray(V * np.sqrt(np.clip(w, 0.0, None)))


def _count(name, value, minimum=1) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise InputError(name, f"must be an integer ≥ {minimum}, got {value!r}")
    return int(value)


def simulate_linear(
    model,
    x0,
    feedforward,
    *,
    n_runs: int,
    n_steps: int,
    seed: int = 0,
    first_path: int = 0,
    feedback=None,
    energy_weight=None,
    obstacles=None,
    workspace=None,
    goal=None,
    goal_tolerance: float | None = None,
    stop_at_goal: bool = True,
    stop_on_collision: bool = True,
    record_steps=None,
) -> LinearSimResult:
    """Monte Carlo of ``x_{j+1} = A x_j + B u_j + c + L ξ_j`` with ``u_j = uff_j − K_x x_j``.

    ``model``: a :class:`analysis.baselines.milp.LinearGaussianModel` at the simulation step h
    (``A, B, c, Q, C, dt``; L L ᵀ = Q). ``feedforward`` (S, nu): ``uff_j`` for step j (row
    ``min(j, S − 1)`` beyond the end). ``feedback`` (nu, nx): K_x (None: open loop). Events and
    random numbers as in the module docstring; ``goal`` None disables the arrival test.
    ``record_steps``: step indices j ≥ 1 at which to record the position ``C x_j``.
    """
    A = np.ascontiguousarray(np.asarray(model.A, float))
    nx = A.shape[0]
    B = _matrix("model.B", model.B, (nx, np.asarray(model.B).shape[1]))
    nu = B.shape[1]
    C = _matrix("model.C", model.C, (np.asarray(model.C).shape[0], nx))
    n = C.shape[0]
    c = _matrix("model.c", model.c, (nx,))
    Q = _matrix("model.Q", model.Q, (nx, nx))
    L = _sqrtm_psd(Q)
    Pq = np.ascontiguousarray(C @ Q @ C.T)
    h = float(model.dt)
    x0 = _matrix("x0", x0, (nx,))
    uff = np.asarray(feedforward, dtype=float)
    if uff.ndim != 2 or uff.shape[1] != nu or uff.shape[0] < 1 or not np.all(np.isfinite(uff)):
        raise InputError("feedforward", f"must be a finite (S, {nu}) array, got {uff.shape}")
    uff = np.ascontiguousarray(uff)
    Kx = np.zeros((nu, nx)) if feedback is None else _matrix("feedback", feedback, (nu, nx))
    W = np.zeros((nu, nu)) if energy_weight is None else _matrix("energy_weight", energy_weight,
                                                                  (nu, nu))  # fmt: skip
    P = _count("n_runs", n_runs)
    N = _count("n_steps", n_steps)
    first_path = _count("first_path", first_path, 0)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**64:
        raise InputError("seed", f"must be an integer in [0, 2^64), got {seed!r}")
    if obstacles is not None:
        oc, orad = obstacles
        oc = np.ascontiguousarray(np.asarray(oc, dtype=float).reshape(-1, n))
        orad = np.ascontiguousarray(np.asarray(orad, dtype=float).reshape(-1))
        if oc.shape[0] != orad.shape[0]:
            raise InputError("obstacles", "needs as many radii as centres")
    else:
        oc, orad = np.zeros((0, n)), np.zeros(0)
    if workspace is not None:
        wc, wr = np.asarray(workspace[0], dtype=float).reshape(n), float(workspace[1])
    else:
        wc, wr = np.zeros(n), 0.0
    if goal is None:
        g, gt = np.zeros(n), -1.0
    else:
        g = _matrix("goal", goal, (n,))
        gt = float(goal_tolerance if goal_tolerance is not None else 0.0)
        if not (math.isfinite(gt) and gt >= 0):
            raise InputError("goal_tolerance", f"must be ≥ 0, got {goal_tolerance!r}")
    rec_idx = np.zeros(0, np.int64) if record_steps is None else np.asarray(record_steps, np.int64)
    if rec_idx.size and (np.any(np.diff(rec_idx) < 0) or rec_idx[0] < 1):
        raise InputError("record_steps", "must be increasing step indices ≥ 1")
    J, R = orad.shape[0], rec_idx.shape[0]
    status = np.empty(P, np.int8)
    t_end = np.empty(P)
    t_goal = np.empty(P)
    t_coll = np.empty(P)
    hit = np.zeros((P, J), np.bool_)
    ws_exit = np.zeros(P, np.bool_)
    clear = np.empty(P)
    energy = np.empty(P)
    x_end = np.empty((P, nx))
    rec = np.full((P, R, n), np.nan)
    nsteps = np.empty(P, np.int64)
    t0 = time.perf_counter()
    _sim_batch(
        np.int64(first_path), np.int64(P), np.uint64(seed), x0, A, B, c, L, C, Pq, uff, Kx, W, h,
        np.int64(N), g, gt, bool(stop_at_goal), bool(stop_on_collision), oc, orad, wc, wr, rec_idx,
        status, t_end, t_goal, t_coll, hit, ws_exit, clear, energy, x_end, rec, nsteps,
    )  # fmt: skip
    return LinearSimResult(
        first_path=first_path,
        seed=int(seed),
        dt=h,
        termination=status,
        t_end=t_end,
        t_goal=t_goal,
        t_collision=t_coll,
        obstacle_hit=hit,
        workspace_exit=ws_exit,
        min_clearance=clear,
        energy=energy,
        x_end=x_end,
        recorded=rec,
        n_steps=nsteps,
        wall_seconds=time.perf_counter() - t0,
    )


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

    ``plan``: a :class:`srhc_drake.domains.Plan` (None: ``plan_scenario(scenario,
    seed=scenario.seed)``); its ``reference_path`` is tracked, unless ``reference`` (a polyline or
    a :class:`Reference`) is given. ``speed`` v, ``gain`` K, step ``dt`` = h and ``t_max``
    (default the scenario's ``simulation.t_max``) as in the module docstring. ``noise_scale``
    multiplies σ (0: the deterministic closed loop; the energy then uses the scenario's a⁻¹).
    """
    from analysis.baselines.milp import discretize

    sc = _scenario(scenario)
    n = int(sc.n)
    if reference is None:
        if plan is None:
            from srhc_drake.domains import plan_scenario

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
    the arrived runs (n, mean, SE s/√n, quantiles; :func:`analysis.montecarlo.summary`)."""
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

    * exit-time controller: :func:`analysis.montecarlo.run_study` with the batch engine (variant:
      the scenario's); a collision is a measured clearance ≤ 0 at the engine's grid points;
      ``clearance_bound`` > 0 (each segment stays in B(x_k, r_max)) certifies every run's
      continuous path;
    * tracking: :func:`simulate_tracking` (``speed``, ``gain``, ``dt``, ``compensate_drift``);
    * MILP: :func:`analysis.baselines.milp.solve_cc_milp` with ``milp_waypoints`` waypoints
      (2-D only; None skips it), executed open loop by :func:`~analysis.baselines.milp.
      open_loop_collision_rate` over its horizon T; arrival = entering the goal ball within T.

    Returns ``{"scenario", "runs", "seed", "rows": [...], "details": {...}}``; each row has
    controller, runs, collisions, collision_rate, collision_ci, arrivals, arrival_rate,
    arrival_mean, arrival_se, arrival_q05/q50/q95, energy_mean, energy_se, seconds.
    """
    from analysis.montecarlo import run_study

    sc = _scenario(scenario)
    runs = _count("runs", runs)
    if plan is None:
        from srhc_drake.domains import plan_scenario

        plan = plan_scenario(sc, seed=sc.seed)
    variant = sc.check_controller(variant)
    rows, details = [], {}

    t0 = time.perf_counter()
    study = run_study(sc, plan, variant, runs=runs, seed=seed, verdicts=False, fan=0)
    et = {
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
        from analysis.baselines.milp import from_scenario, open_loop_collision_rate, solve_cc_milp
        from srhc_drake.errors import PlanningError

        t0 = time.perf_counter()
        try:
            res = solve_cc_milp(from_scenario(sc), milp_waypoints, time_limit=milp_time_limit)
        except PlanningError as exc:
            details["milp"] = {"error": str(exc)}
        else:
            ol = open_loop_collision_rate(
                res,
                n_runs=runs,
                seed=seed,
                substeps=milp_substeps,
                goal_tolerance=sc.goal_tolerance,
            )
            ms = {
                "controller": f"MILP [6] open loop ({milp_waypoints} wp, T = {res.problem.horizon:g} s)",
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

    def f(v, spec):
        return (
            "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)
        )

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
            f"{f(r['arrival_mean'], '.3f') + '±' + f(r['arrival_se'], '.3f'):>15} "
            f"{f(r['arrival_q05'], '.2f'):>6} {f(r['arrival_q50'], '.2f'):>6} "
            f"{f(r['arrival_q95'], '.2f'):>6} "
            f"{f(r['energy_mean'], '.3f') + '±' + f(r['energy_se'], '.3f'):>15}"
        )
    return "\n".join(lines)
