"""Linear-Gaussian models and their simulation, shared by the baselines.

:class:`LinearGaussianModel` is ``x_{t+1} = A x_t + B u_t + c + w_t``, ``w_t ~ N(0, Q)``, position
``p = C x``, from the exact zero-order-hold discretization (:func:`discretize`, Van Loan) of
``dx = (A_c x + B_c u + c_c) dt + G dW``. :func:`simulate_linear` runs it under the feedback
``u_j = u_ff,j + K (x_ref,j − x_j)`` (K = 0: open loop) with the event checks of
:mod:`srhc_drake.analysis.baselines.tracking` (end points, chords, Brownian-bridge crossings of obstacles,
workspace and goal ball), each run drawing from the batch engine's random stream of its path
(:mod:`srhc_drake.core.rng`). The tracking baseline and the chance-constrained MILP's open-loop Monte
Carlo (:mod:`srhc_drake.analysis.baselines.milp`) both simulate through it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import prange

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import dist, point_segment_distance, radial_variance
from srhc_drake.core.jit import kernel
from srhc_drake.core.rng import normals, seed_state, uniform

__all__ = [
    "LinearGaussianModel",
    "LinearSimResult",
    "discretize",
    "propagate_covariance",
    "simulate_linear",
    "TERMINATIONS",
]

#: termination codes of a run
GOAL, COLLISION, WORKSPACE_EXIT, END = 0, 1, 2, 3
TERMINATIONS = ("goal", "collision", "workspace_exit", "end")


# ------------------------------------------------------------------------------------------ model
@dataclass(frozen=True)
class LinearGaussianModel:
    """``x_{t+1} = A x_t + B u_t + c + w_t``, ``w_t ~ N(0, Q)``, position ``p = C x``; step dt.

    ``continuous`` keeps ``(A_c, B_c, c_c, G)`` so that the model can be re-discretized at a finer
    step for simulation.
    """

    A: np.ndarray
    B: np.ndarray
    c: np.ndarray
    Q: np.ndarray
    C: np.ndarray
    dt: float
    continuous: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

    @property
    def nx(self) -> int:
        return self.A.shape[0]

    @property
    def nu(self) -> int:
        return self.B.shape[1]

    def refine(self, h: float) -> LinearGaussianModel:
        """The same continuous model discretized with step h."""
        return discretize(*self.continuous, self.C, h)


def discretize(
    Ac: np.ndarray, Bc: np.ndarray, cc: np.ndarray, G: np.ndarray, C: np.ndarray, h: float
) -> LinearGaussianModel:
    """Exact zero-order-hold discretization of ``dx = (A_c x + B_c u + c_c) dt + G dW`` (step h).

    ``[A, B, c]`` from ``expm([[A_c, B_c, c_c], [0, 0, 0]] h)``; ``Q`` by Van Loan:
    ``expm([[−A_c, G Gᵀ], [0, A_cᵀ]] h) = [[·, F12], [0, F22]]``, ``A = F22ᵀ``, ``Q = A F12``.
    """
    nx, nu = Bc.shape
    M = np.zeros((nx + nu + 1, nx + nu + 1))
    M[:nx, :nx] = Ac
    M[:nx, nx : nx + nu] = Bc
    M[:nx, -1] = cc
    E = scipy.linalg.expm(M * h)
    A, B, c = E[:nx, :nx], E[:nx, nx : nx + nu], E[:nx, -1]
    V = np.zeros((2 * nx, 2 * nx))
    V[:nx, :nx] = -Ac
    V[:nx, nx:] = G @ G.T
    V[nx:, nx:] = Ac.T
    F = scipy.linalg.expm(V * h)
    Q = A @ F[:nx, nx:]
    Q = 0.5 * (Q + Q.T)
    return LinearGaussianModel(A, B, c, Q, np.asarray(C, float), float(h), (Ac, Bc, cc, G))


def propagate_covariance(model: LinearGaussianModel, n_steps: int) -> np.ndarray:
    """State covariances Σ_0..Σ_N (N+1, nx, nx): ``Σ_0 = 0``, ``Σ_{t+1} = A Σ_t Aᵀ + Q``."""
    S = np.zeros((n_steps + 1, model.nx, model.nx))
    for t in range(n_steps):
        S[t + 1] = model.A @ S[t] @ model.A.T + model.Q
    return S


# ---------------------------------------------------------------------------------- the kernel
@kernel
def _draw_normals(st, z):
    """The engine's normals, compiled once here (not inlined into every caller)."""
    normals(st, z)


@kernel
def _draw_uniform(st):
    """The engine's uniform in (0, 1), compiled once here."""
    return uniform(st)


@kernel
def _bridge(st, y0, y1, var):
    """Brownian-bridge crossing between y0, y1 > 0 of radial variance var (module docstring)."""
    if var <= 0.0:
        return False
    q = 2.0 * y0 * y1 / var
    return q < 40.0 and _draw_uniform(st) < math.exp(-q)


@kernel(inline=True)
def _observe(C, x, p):
    """p = C x (the position of state x), summed over j in order."""
    for i in range(C.shape[0]):
        v = 0.0
        for j in range(C.shape[1]):
            v += C[i, j] * x[j]
        p[i] = v


@kernel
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
    seed_state(seed, np.uint64(gidx), st)
    z = np.empty(m)
    x = np.empty(nx)
    x1 = np.empty(nx)
    u = np.empty(nu)
    p = np.empty(n)
    p1 = np.empty(n)
    cj = np.empty(n)
    for i in range(nx):
        x[i] = x0[i]
    _observe(C, x, p)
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
        cmin = ws_r - dist(p, ws_c)
        if cmin <= 0.0:
            exited = True
            collided = True
            tc = 0.0
    for o in range(J):
        for i in range(n):
            cj[i] = obs_c[o, i]
        d = dist(p, cj) - obs_r[o]
        if d < cmin:
            cmin = d
        if d <= 0.0:
            hit[row, o] = True
            if not collided:
                collided = True
                tc = 0.0
    if goal_tol >= 0.0 and dist(p, goal) <= goal_tol and not collided:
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
        _observe(C, x1, p1)
        # events between p and p1
        theta_c = 2.0
        for o in range(J):
            if hit[row, o]:
                continue
            for i in range(n):
                cj[i] = obs_c[o, i]
            r = obs_r[o]
            d0 = dist(p, cj)
            y0 = d0 - r
            y1 = dist(p1, cj) - r
            if y1 < cmin:
                cmin = y1
            inside = y1 <= 0.0
            if not inside:
                inside = point_segment_distance(p, p1, cj) <= r
            if not inside:
                inside = _bridge(st, y0, y1, radial_variance(p, cj, d0, Pq, False, 0.0))
            if inside:
                hit[row, o] = True
                th = y0 / (y0 + abs(y1)) if y0 + abs(y1) > 0.0 else 0.0
                if th < theta_c:
                    theta_c = th
        if ws_on and not exited:
            d0 = dist(p, ws_c)
            y0 = ws_r - d0
            y1 = ws_r - dist(p1, ws_c)
            if y1 < cmin:
                cmin = y1
            out = y1 <= 0.0
            if not out and d0 > 0.0:
                out = _bridge(st, y0, y1, radial_variance(p, ws_c, d0, Pq, False, 0.0))
            if out:
                exited = True
                th = y0 / (y0 + abs(y1)) if y0 + abs(y1) > 0.0 else 0.0
                if th < theta_c:
                    theta_c = th
        if theta_c <= 1.0 and not collided:
            collided = True
            tc = t + theta_c * h
        if goal_tol >= 0.0 and not arrived and not collided:
            d0 = dist(p, goal)
            y0 = d0 - goal_tol
            y1 = dist(p1, goal) - goal_tol
            reach = y1 <= 0.0
            if not reach and d0 > 0.0:
                reach = _bridge(st, y0, y1, radial_variance(p, goal, d0, Pq, False, 0.0))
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


@kernel(parallel=True)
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

    ``model``: a :class:`srhc_drake.analysis.baselines.milp.LinearGaussianModel` at the simulation step h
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
    P = integer("n_runs", n_runs)
    N = integer("n_steps", n_steps)
    first_path = integer("first_path", first_path, 0)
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
