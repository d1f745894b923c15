"""Randomized receding-horizon planner of the reference path (paper Sections IV–V, ref. [16]).

The deterministic first stage of the method plans a continuous collision-free path for the nominal
dynamics ``ẋ = b(x) + u`` (paper eq. (1) without noise), in the spirit of H. G. Tanner and
J. L. Piovesan, "Randomized receding horizon navigation", IEEE Trans. Automatic Control 55(11),
2010 (the paper's ref. [16]): at the current point ``p`` of the path,

1. sample ``S = planner.samples`` candidate control sequences over the horizon
   ``T = planner.horizon_time``, piecewise constant in ``pieces`` pieces. The first piece points
   along ``−∇φ(p)`` perturbed by Gaussian noise (half of the samples) or in a uniformly random
   direction (the other half); later pieces turn by a smaller random amount; speeds are uniform in
   ``[0.5, 1] · v`` with ``v = speed`` (default ``planner.spacing / planner.horizon_time``, so that
   one horizon covers about one waypoint spacing);
2. integrate the nominal dynamics ``x_{k+1} = x_k + dt (b(x_k) + u_k)`` with ``dt = planner.dt``;
3. discard a candidate if any of its points comes closer than ``c_p + ℓ / 2`` to an obstacle or
   to the workspace boundary (``c_p = path_clearance``, default ``planner.clearance_margin +
   planner.spacing / 4``, so that the path leaves room for the annulus domains around it; ``ℓ`` the
   largest step, so that the straight pieces between the points are clear too), if ``φ`` does not decrease strictly
   at every step of the part that will be executed, or if ``φ(x_T) ≥ φ(p)``;
4. score the rest by path cost plus terminal navigation function,

       J = φ(x_T) / φ(p) + λ ∫_0^T ‖u‖² dt / (v² T) + λ_x mean_j ‖x_j − x_d‖ / ‖p − x_d‖,

   ``λ = path_weight`` (default 0.05), ``λ_x = goal_weight`` (default 0): the paper's
   ``Σ L(x_k) + V(x_n)`` with a control-energy (and optionally a distance-to-goal) running cost
   and ``V = φ`` scaled by its current value, so that the trade-off does not vanish near the goal
   where ``φ → 0``;
5. append the first ``execute_fraction · T`` of the best candidate to the path and repeat from
   its end. When no candidate survives step 3 the planner falls back to the normalized
   negative-gradient flow ``ẋ = −v ∇φ / ‖∇φ‖`` (control ``u = −b + ẋ``) for the same time, with
   the step halved until ``φ`` decreases; so ``φ`` decreases strictly along the whole path.

Once the goal is within ``v T`` of ``p`` and the straight segment to it is collision-free with
``φ`` decreasing along it, the segment is appended and the path ends at the goal.

The planner is deterministic given its ``numpy.random.Generator``; it keeps its state between
calls, so the path can be extended lazily (``extend_to``) by the receding-horizon waypoint
construction in :mod:`srhc_drake.planning.domains` and the result does not depend on how the extension is
chunked.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import PlanningError
from srhc_drake.core.jit import kernel
from srhc_drake.planning.navigation import NavigationFunction, clearance_point, nav_point

__all__ = ["PathPlanner"]


@kernel(inline=True)
def _normalize(u, n):
    """u ← u/‖u‖ (0 when u = 0)."""
    nu = 0.0
    for i in range(n):
        nu += u[i] * u[i]
    nu = np.sqrt(nu)
    for i in range(n):
        u[i] = u[i] / nu if nu > 0 else 0.0


@kernel(inline=True)
def _control(Z, speeds, g, s_, piece, n, u):
    """Control of candidate s_ in a piece: direction built from the normals Z (see docstring)."""
    # piece 0: g + 0.6 z (first half of the candidates) or z (second half); then d + 0.5 z
    S = Z.shape[0]
    for i in range(n):
        u[i] = (g[i] + 0.6 * Z[s_, 0, i]) if s_ < S // 2 else Z[s_, 0, i]
    _normalize(u, n)
    for q in range(1, piece + 1):
        for i in range(n):
            u[i] += 0.5 * Z[s_, q, i]
        _normalize(u, n)
    for i in range(n):
        u[i] *= speeds[s_]


@kernel(propagate=True)
def plan_step(
    p,
    logphi_p,
    Z,
    speeds,
    K,
    A,
    c,
    dt,
    goal,
    Q,
    r2,
    sign,
    k,
    logc,
    q0,
    rho0,
    Qo,
    ro,
    point_margin,
    n_exec,
    lam,
    lam_x,
    speed,
    Xbest,
    LPbest,
):
    """One iteration of the randomized planner from p; returns the best candidate or −1.

    Candidate s has ``P = Z.shape[1]`` constant pieces over ``K`` steps (piece of step j:
    ``⌊j P / K⌋``); the direction of piece 0 is ``normalize(−∇log φ(p)/‖·‖ + 0.6 z)`` for the
    first half of the candidates and ``normalize(z)`` for the others, piece q turns it to
    ``normalize(d_{q−1} + 0.5 z)``; the speed is ``speeds[s]``. Rollout
    ``x_{j+1} = x_j + dt (A x_j + c + u_j)``; admissible when every point has clearance
    > ``point_margin``, ``log φ`` decreases strictly over the first ``n_exec`` points and
    ``log φ(x_K) < log φ(p)``; score ``exp(log φ(x_K) − log φ(p)) + lam Σ‖u‖² / (v² K)
    + lam_x Σ‖x_j − goal‖ / (K ‖p − goal‖)``. The
    executed part of the best candidate (its first ``n_exec`` points and their ``log φ``, kept
    while the candidates are rolled out) is written into Xbest (n_exec, n), LPbest (n_exec,).
    """
    S, P, n = Z.shape
    g = np.empty(n)
    nav_point(p, goal, Q, r2, sign, k, logc, g, True)
    dist_p = 0.0
    for i in range(n):
        dist_p += (p[i] - goal[i]) ** 2
    dist_p = max(np.sqrt(dist_p), 1e-300)
    gn = 0.0
    for i in range(n):
        gn += g[i] * g[i]
    gn = np.sqrt(gn)
    for i in range(n):
        g[i] = -g[i] / gn if gn > 0 else 0.0
    empty = np.empty(0)
    best = -1
    best_J = np.inf
    x = np.empty(n)
    xn = np.empty(n)
    u = np.empty(n)
    Xs = np.empty((n_exec, n))  # the executed part of candidate s_ and its log φ
    LPs = np.empty(n_exec)
    for s_ in range(S):
        for i in range(n):
            x[i] = p[i]
        prev = logphi_p
        ok = True
        energy = 0.0
        dist_sum = 0.0
        piece = -1
        lp = logphi_p
        # the step is written out, not an inline helper: numba's IR inlining increfs and decrefs
        # every array argument at each call, which doubled this kernel's time (DEVELOPING.md)
        for j in range(K):
            q = (j * P) // K
            if q != piece:
                piece = q
                _control(Z, speeds, g, s_, piece, n, u)
            for i in range(n):  # xn = x + dt (A x + c + u)
                bi = c[i]
                for m in range(n):
                    bi += A[i, m] * x[m]
                xn[i] = x[i] + dt * (bi + u[i])
                energy += u[i] * u[i]
            dg = 0.0
            for i in range(n):
                dg += (x[i] - goal[i]) ** 2
            dist_sum += np.sqrt(dg)
            for i in range(n):
                x[i] = xn[i]
            if clearance_point(x, q0, rho0, Qo, ro) <= point_margin:
                ok = False
                break
            if j < n_exec or j == K - 1:  # φ is needed on the executed part and at the end only
                lp, _ = nav_point(x, goal, Q, r2, sign, k, logc, empty, False)
                if j < n_exec:
                    if not lp < prev:
                        ok = False
                        break
                    prev = lp
                    for i in range(n):
                        Xs[j, i] = x[i]
                    LPs[j] = lp
        if not ok or not lp < logphi_p:
            continue
        J = (
            np.exp(lp - logphi_p)
            + lam * energy / (speed * speed * K)
            + lam_x * dist_sum / (K * dist_p)
        )
        if J < best_J:  # keep its executed part
            best_J = J
            best = s_
            for j in range(n_exec):
                for i in range(n):
                    Xbest[j, i] = Xs[j, i]
                LPbest[j] = LPs[j]
    return best


class PathPlanner:
    """Randomized receding-horizon path planner (see module docstring).

    Parameters
    ----------
    nav: the navigation function ``φ`` (with its sphere world).
    x0: start point of the path.
    rng: the random generator (the planner's only source of randomness).
    drift_matrix, drift_offset: the nominal drift ``b(x) = A x + c`` (None: zero).
    samples, horizon_time, dt, spacing, clearance_margin: the planner settings of the scenario.
    speed: ``v``; default ``spacing / horizon_time``.
    pieces: number of constant pieces of each candidate control.
    execute_fraction: part of the horizon executed per iteration.
    path_weight, goal_weight: ``λ`` and ``λ_x`` of the score.
    max_iterations: raises ``PlanningError`` when the goal is not reached within this many steps.
    """

    def __init__(
        self,
        nav: NavigationFunction,
        x0: npt.ArrayLike,
        rng: np.random.Generator,
        *,
        drift_matrix: np.ndarray | None = None,
        drift_offset: np.ndarray | None = None,
        samples: int = 64,
        horizon_time: float = 1.0,
        dt: float = 0.05,
        spacing: float = 1.0,
        clearance_margin: float = 0.02,
        path_clearance: float | None = None,
        speed: float | None = None,
        pieces: int = 2,
        execute_fraction: float = 0.25,
        path_weight: float = 0.05,
        goal_weight: float = 0.0,
        max_iterations: int | None = None,
    ):
        self.nav = nav
        self.world = nav.world
        n = self.world.n
        self.rng = rng
        self._A = np.zeros((n, n)) if drift_matrix is None else np.asarray(drift_matrix, float)
        self._c = np.zeros(n) if drift_offset is None else np.asarray(drift_offset, float)
        self.samples = int(samples)
        self.dt = float(dt)
        self.steps = max(2, int(round(horizon_time / dt)))
        self.pieces = max(1, min(int(pieces), self.steps))
        self.speed = float(spacing / horizon_time if speed is None else speed)
        self.exec_steps = max(1, min(self.steps, int(round(execute_fraction * self.steps))))
        self.path_weight = float(path_weight)
        self.goal_weight = float(goal_weight)
        self.margin = float(clearance_margin)
        # a point with clearance > margin + ℓ/2 makes the pieces of length ℓ next to it clear by
        # margin; ℓ ≤ dt (v + ‖b‖) on the path (bounded here by the drift at the start point)
        bmax = float(np.linalg.norm(self._c))
        if np.any(self._A):
            bmax += 2 * self.world.workspace_radius * float(np.linalg.norm(self._A, 2))
        if path_clearance is None:
            path_clearance = self.margin + 0.25 * float(spacing)
        self.path_clearance = float(path_clearance)
        self.point_margin = self.path_clearance + 0.5 * self.dt * (self.speed + bmax)
        if max_iterations is None:
            diam = 2 * self.world.workspace_radius
            max_iterations = int(40 * diam / (self.speed * self.exec_steps * self.dt)) + 100
        self.max_iterations = max_iterations
        x0 = np.asarray(x0, float).reshape(n)
        if self.world.clearance(x0) <= 0:
            raise PlanningError("the start of the path is not in the free space", condition="path")
        self._pts = [x0[None, :]]
        self._lp = [np.atleast_1d(nav.log_value(x0[None, :]))]
        self._arc = [np.zeros(1)]
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.iterations = 0
        self.fallbacks = 0
        self.done = bool(np.linalg.norm(x0 - self.world.goal) == 0)

    # -- path access ------------------------------------------------------------------------
    def _flush(self):
        if self._cache is None:
            self._cache = (
                np.concatenate(self._pts),
                np.concatenate(self._lp),
                np.concatenate(self._arc),
            )
            self._pts, self._lp, self._arc = [self._cache[0]], [self._cache[1]], [self._cache[2]]
        return self._cache

    @property
    def points(self) -> np.ndarray:
        """The path so far, (P, n)."""
        return self._flush()[0]

    @property
    def log_phi(self) -> np.ndarray:
        """``log φ`` at the path points, strictly decreasing (``−inf`` at the goal)."""
        return self._flush()[1]

    @property
    def phi(self) -> np.ndarray:
        """``φ`` at the path points."""
        return np.exp(self.log_phi)

    @property
    def arc(self) -> np.ndarray:
        """Arc length at the path points."""
        return self._flush()[2]

    @property
    def arc_length(self) -> float:
        return float(self._arc[-1][-1])

    def _append(self, pts: np.ndarray, lp: np.ndarray) -> None:
        last = self._pts[-1][-1]
        d = np.empty_like(pts)
        d[0] = pts[0] - last
        d[1:] = pts[1:] - pts[:-1]
        seg = np.sqrt(np.add.reduce(d * d, axis=1))  # as np.linalg.norm(d, axis=1)
        self._pts.append(pts)
        self._lp.append(lp)
        self._arc.append(self.arc_length + np.cumsum(seg))
        self._cache = None

    # -- one planning iteration -------------------------------------------------------------
    def _try_goal(self, p: np.ndarray, lp_p: float) -> bool:
        goal = self.world.goal
        dg = goal - p
        dist = math.sqrt(float(dg.dot(dg)))
        if dist > self.speed * self.steps * self.dt:
            return False
        if self.world.segment_clearance(p, goal) < min(
            self.path_clearance, self.world.clearance(p)
        ):
            return False
        m = max(2, int(np.ceil(dist / (self.speed * self.dt))))
        t = (np.arange(1, m + 1) / m)[:, None]
        pts = p + t * (goal - p)
        pts[-1] = goal
        lp = self.nav.log_value(pts)
        if not np.all(np.diff(np.concatenate([[lp_p], lp])) < 0):
            return False
        self._append(pts, lp)
        self.done = True
        return True

    def _gradient_flow(self, p: np.ndarray, lp_p: float) -> None:
        pts, lps = [], []
        x, fx = p, lp_p
        h = self.speed * self.dt
        for _ in range(self.exec_steps):
            _, g = self.nav.log_value_and_gradient(x[None, :])
            g = g[0]
            gn = float(np.linalg.norm(g))
            if not gn > 0:
                break
            for _ in range(40):
                xn = x - h * g / gn
                fn = float(self.nav.log_value(xn[None, :])[0])
                # collision-free step, and no closer to the obstacles than the path clearance or
                # (when already closer than that, e.g. at a recovery) than now
                c = float(self.world.clearance(xn))
                c_now = float(self.world.clearance(x))
                if (
                    fn < fx
                    and c > self.margin + 0.5 * h
                    and c >= min(self.path_clearance, c_now) - 0.25 * h
                ):
                    break
                h *= 0.5
            else:
                break
            pts.append(xn)
            lps.append(fn)
            x, fx = xn, fn
        if not pts:
            _, g = self.nav.log_value_and_gradient(p[None, :])
            gn = float(np.linalg.norm(g[0]))
            c = float(self.world.clearance(p))
            dg = float(np.linalg.norm(p - self.world.goal))
            if gn * max(dg, 1e-12) < 1e-6:  # ∇log φ ≈ 0 on the scale of the distance to the goal
                why = f"a critical point of the navigation function (‖∇log φ‖ = {gn:.3g})"
            else:
                why = (
                    f"‖∇log φ‖ = {gn:.3g} is not small: every descent step of φ comes closer to an "
                    f"obstacle or the boundary than the path clearance {self.path_clearance:.4g} "
                    f"(clearance_margin {self.margin:g} + spacing/4) allows; the clearance here is "
                    f"{c:.4g}, {dg:.4g} from the goal"
                )
            raise PlanningError(
                f"the reference path is stuck at {np.round(p, 4).tolist()}: {why}",
                condition="path",
            )
        self._append(np.array(pts), np.array(lps))

    def _escape(self, p: np.ndarray, lp_p: float) -> bool:
        """From a start closer than the path clearance to an obstacle (a recovery), move straight
        away from the nearest obstacle (or the boundary) while ``φ`` decreases, up to the path
        clearance; the first annulus domain can then contain the start. True if it moved."""
        w = self.world
        x = p.copy()
        h = self.speed * self.dt
        d0 = np.linalg.norm(x - w.obstacle_centers, axis=1) - w.obstacle_radii
        j = int(np.argmin(d0)) if d0.size else -1
        if j >= 0 and d0[j] <= w.clearance_workspace(x):
            n = x - w.obstacle_centers[j]
        else:
            n = w.workspace_center - x
        nn = np.linalg.norm(n)
        if nn == 0:
            return False
        n = n / nn
        c0 = float(w.clearance(x))
        steps = int(np.ceil(max(self.path_clearance - c0, 0.0) / h)) + 1
        pts = x + h * np.arange(1, steps + 1)[:, None] * n
        lp = self.nav.log_value(pts)
        dec = np.diff(np.concatenate([[lp_p], lp])) < 0
        good = np.cumprod(dec & (w.clearance(pts) > c0)).astype(bool)
        m = int(good.sum())
        if m == 0:
            return False
        self._append(pts[:m].copy(), lp[:m].copy())
        return True

    def step(self) -> None:
        """One receding-horizon iteration (see module docstring)."""
        if self.done:
            return
        if self.iterations >= self.max_iterations:
            raise PlanningError(
                f"the reference path did not reach the goal in {self.max_iterations} iterations",
                condition="path",
            )
        self.iterations += 1
        p = self._pts[-1][-1]
        lp_p = float(self._lp[-1][-1])
        if self._try_goal(p, lp_p):
            return
        if self.iterations == 1 and self.world.clearance(p) < self.path_clearance:
            if self._escape(p, lp_p):
                return
        rng = self.rng
        Z = rng.standard_normal((self.samples, self.pieces, self.world.n))
        speeds = self.speed * rng.uniform(0.5, 1.0, size=self.samples)
        e = self.exec_steps
        Xb = np.empty((e, self.world.n))
        LPb = np.empty(e)
        w = self.world
        # below the path clearance (a recovery next to an obstacle): do not get any closer
        h = 0.5 * (self.point_margin - self.path_clearance)
        pm = min(self.point_margin, max(float(w.clearance(p)) - 1e-9, self.margin + h))
        best = plan_step(
            p,
            lp_p,
            Z,
            speeds,
            self.steps,
            self._A,
            self._c,
            self.dt,
            *self.nav.params,
            w.workspace_center,
            w.workspace_radius,
            w.obstacle_centers,
            w.obstacle_radii,
            pm,
            e,
            self.path_weight,
            self.goal_weight,
            self.speed,
            Xb,
            LPb,
        )
        if best >= 0:
            self._append(Xb, LPb)
            return
        self.fallbacks += 1
        self._gradient_flow(p, lp_p)

    def extend_to(self, arc_length: float) -> None:
        """Run iterations until the path is at least ``arc_length`` long or reaches the goal."""
        while not self.done and self.arc_length < arc_length:
            self.step()

    def run(self) -> np.ndarray:
        """Plan to the goal; returns the whole path (P, n)."""
        while not self.done:
            self.step()
        return self.points
