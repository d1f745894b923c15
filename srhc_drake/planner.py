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

       J = φ(x_T) / φ(p) + λ ∫_0^T ‖u‖² dt / (v² T),        λ = ``path_weight``,

   (the paper's ``Σ L(x_k) + V(x_n)`` with ``V = φ`` scaled by its current value, so that the
   trade-off does not vanish near the goal where ``φ → 0``);
5. append the first ``execute_fraction · T`` of the best candidate to the path and repeat from
   its end. When no candidate survives step 3 the planner falls back to the normalized
   negative-gradient flow ``ẋ = −v ∇φ / ‖∇φ‖`` (control ``u = −b + ẋ``) for the same time, with
   the step halved until ``φ`` decreases; so ``φ`` decreases strictly along the whole path.

Once the goal is within ``v T`` of ``p`` and the straight segment to it is collision-free with
``φ`` decreasing along it, the segment is appended and the path ends at the goal.

The planner is deterministic given its ``numpy.random.Generator``; it keeps its state between
calls, so the path can be extended lazily (``extend_to``) by the receding-horizon waypoint
construction in :mod:`srhc_drake.domains` and the result does not depend on how the extension is
chunked.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from srhc_drake.errors import PlanningError
from srhc_drake.navigation import NavigationFunction, clearance_point, nav_point

__all__ = ["PathPlanner"]


@njit(cache=True, error_model="numpy")
def evaluate_candidates(
    p,
    logphi_p,
    U,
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
    speed,
    X,
    LP,
):
    """Roll out, check and score the candidates U (S, K, n) from p; returns the best index or −1.

    ``x_{j+1} = x_j + dt (A x_j + c + u_j)``; a candidate is admissible when every point has
    clearance > ``point_margin``, ``log φ`` decreases strictly over the first ``n_exec`` points and
    ``log φ(x_K) < log φ(p)``; its score is ``exp(log φ(x_K) − log φ(p)) + lam Σ‖u‖² dt/(v² K dt)``.
    Writes the rollouts into X (S, K, n) and ``log φ`` into LP (S, K).
    """
    S, K, n = U.shape
    empty = np.empty(0)
    best = -1
    best_J = np.inf
    x = np.empty(n)
    for s_ in range(S):
        for i in range(n):
            x[i] = p[i]
        prev = logphi_p
        ok = True
        energy = 0.0
        for j in range(K):
            for i in range(n):
                bi = c[i]
                for m in range(n):
                    bi += A[i, m] * x[m]
                X[s_, j, i] = x[i] + dt * (bi + U[s_, j, i])
            for i in range(n):
                x[i] = X[s_, j, i]
                energy += U[s_, j, i] * U[s_, j, i]
            if clearance_point(x, q0, rho0, Qo, ro) <= point_margin:
                ok = False
                break
            lp, _ = nav_point(x, goal, Q, r2, sign, k, logc, empty, False)
            LP[s_, j] = lp
            if j < n_exec:
                if not lp < prev:
                    ok = False
                    break
                prev = lp
        if not ok or not LP[s_, K - 1] < logphi_p:
            continue
        J = np.exp(LP[s_, K - 1] - logphi_p) + lam * energy / (speed * speed * K)
        if J < best_J:
            best_J = J
            best = s_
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
    path_weight: ``λ`` of the score.
    max_iterations: raises ``PlanningError`` when the goal is not reached within this many steps.
    """

    def __init__(
        self,
        nav: NavigationFunction,
        x0,
        rng: np.random.Generator,
        *,
        drift_matrix=None,
        drift_offset=None,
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
        self.margin = float(clearance_margin)
        # a point with clearance > margin + ℓ/2 makes the pieces of length ℓ next to it clear by
        # margin; ℓ ≤ dt (v + ‖b‖) on the path (bounded here by the drift at the start point)
        bmax = float(np.linalg.norm(self._c)) + 2 * self.world.workspace_radius * float(
            np.linalg.norm(self._A, 2)
        )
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
        self._cache = None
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

    def _append(self, pts: np.ndarray, lp: np.ndarray):
        last = self._pts[-1][-1]
        seg = np.linalg.norm(np.diff(np.vstack([last[None], pts]), axis=0), axis=1)
        self._pts.append(pts)
        self._lp.append(lp)
        self._arc.append(self.arc_length + np.cumsum(seg))
        self._cache = None

    # -- one planning iteration -------------------------------------------------------------
    def _sample_controls(self, p: np.ndarray) -> np.ndarray:
        n = self.world.n
        S, P = self.samples, self.pieces
        rng = self.rng
        _, g = self.nav.log_value_and_gradient(p[None, :])
        g = -g[0]
        gn = np.linalg.norm(g)
        g = g / gn if gn > 0 else np.zeros(n)
        half = S // 2
        d0 = np.empty((S, n))
        d0[:half] = g + 0.6 * rng.standard_normal((half, n))
        d0[half:] = rng.standard_normal((S - half, n))
        dirs = [d0 / np.maximum(np.linalg.norm(d0, axis=1, keepdims=True), 1e-300)]
        for _ in range(1, P):
            d = dirs[-1] + 0.5 * rng.standard_normal((S, n))
            dirs.append(d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300))
        speed = self.speed * rng.uniform(0.5, 1.0, size=(S, 1))
        D = np.stack(dirs, axis=1) * speed[:, None, :]  # (S, P, n)
        reps = np.diff(np.linspace(0, self.steps, P + 1).round().astype(int))
        return np.ascontiguousarray(np.repeat(D, reps, axis=1))  # (S, steps, n)

    def _try_goal(self, p: np.ndarray, lp_p: float) -> bool:
        goal = self.world.goal
        dist = float(np.linalg.norm(goal - p))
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

    def _gradient_flow(self, p: np.ndarray, lp_p: float):
        pts, lps = [], []
        x, fx = p, lp_p
        h = self.speed * self.dt
        for _ in range(self.exec_steps):
            _, g = self.nav.log_value_and_gradient(x[None, :])
            g = g[0]
            gn = np.linalg.norm(g)
            if not gn > 0:
                break
            for _ in range(40):
                xn = x - h * g / gn
                fn = float(self.nav.log_value(xn[None, :])[0])
                c = self.world.clearance(xn)
                if fn < fx and c > min(self.path_clearance, self.world.clearance(x)) + 0.5 * h:
                    break
                h *= 0.5
            else:
                break
            pts.append(xn)
            lps.append(fn)
            x, fx = xn, fn
        if not pts:
            raise PlanningError(
                f"the reference path is stuck at {np.round(p, 4).tolist()} "
                "(a critical point of the navigation function)",
                condition="path",
            )
        self._append(np.array(pts), np.array(lps))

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
        U = self._sample_controls(p)
        S, K, n = U.shape
        X = np.empty_like(U)
        LP = np.empty((S, K))
        w = self.world
        best = evaluate_candidates(
            p, lp_p, U, self._A, self._c, self.dt, *self.nav.params,
            w.workspace_center, w.workspace_radius, w.obstacle_centers, w.obstacle_radii,
            self.point_margin, self.exec_steps, self.path_weight, self.speed, X, LP,
        )  # fmt: skip
        if best >= 0:
            e = self.exec_steps
            self._append(X[best, :e].copy(), LP[best, :e].copy())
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
