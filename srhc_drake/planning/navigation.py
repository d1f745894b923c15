"""Rimon–Koditschek navigation function for sphere worlds, in log space, and the choice of k.

Sphere world
------------
The workspace is the ball ``W = B(q_0, ρ_0)`` and the obstacles are closed balls ``B̄(q_j, ρ_j)``,
``j = 1..M``, inside it. The free space is ``P = W \\ ∪_j B̄(q_j, ρ_j)`` (paper Section II).
The obstacle functions are

    β_0(x) = ρ_0² − ‖x − q_0‖²,        β_j(x) = ‖x − q_j‖² − ρ_j²   (j ≥ 1),

positive exactly on the free space, and ``β = ∏_{j=0}^{M} β_j``.

Navigation function
-------------------
With the goal ``x_d`` and ``γ(x) = ‖x − x_d‖²`` (E. Rimon and D. E. Koditschek, "Exact robot
navigation using artificial potential functions", IEEE Trans. Robotics and Automation 8(5), 1992):

    φ(x) = γ(x) / (γ(x)^k + β(x))^(1/k).

``φ`` is 0 at the goal, tends to 1 on the boundary of the free space and, for k large enough, has
a unique minimum (the goal); Morse theory forces one saddle per obstacle, which attract only a set
of measure zero. It is the function ``V`` of the paper's condition (19) (Sections V and VII).

Far from the goal and for large k, ``φ`` is very close to 1 and ``γ^k`` overflows, so everything is
computed in log space:

    L(x) = log(γ^k + β) = logaddexp(k log γ, log β),      log φ = log γ − L / k,

and, with ``1 − w = β / (γ^k + β) = exp(log β − L)`` and ``s = φ / γ = exp(−L / k)``,

    ∇ log φ = (1 − w) (∇γ / γ − ∇β / (k β)),
    ∇φ      = (1 − w) (s ∇γ − φ ∇β / (k β)),      ∇β / β = Σ_j ∇β_j / β_j,

with ``∇γ = 2 (x − x_d)``, ``∇β_0 = −2 (x − q_0)``, ``∇β_j = 2 (x − q_j)``. The form for ``∇φ`` is
finite at the goal (where ``∇φ = 0``). Outside the free space ``φ`` is defined as 1 and its
gradient as 0.

Normalization of β
------------------
Scaling β by a constant ``c > 0`` changes neither the critical points of ``φ`` nor the direction
of its gradient: in ``∇ log φ = (1 − w)(∇γ/γ − ∇β/(kβ))`` only the positive factor
``1 − w = cβ/(γ^k + cβ)`` depends on ``c``. It does change how the values of ``φ`` are spread
between start and goal: with many obstacles ``β`` is huge and ``φ`` is nearly 0 everywhere; for
large k ``φ`` is nearly 1 far from the goal. Either way the decrease of ``V = φ`` between waypoints
becomes too small for condition (19) with a fixed class-K ``γ``. By default
(:func:`navigation_for_scenario`) ``c = γ(x_0)^k / β(x_0)`` at the start ``x_0``, so that
``γ^k = cβ`` there (``φ(x_0) = 2^(−1/k)``) and ``φ`` falls roughly like ``(r / r_0)²`` towards
the goal. ``c`` is part of the plan output (``beta_scale``).

Choice of k
-----------
Rimon and Koditschek prove that a finite k exists beyond which ``φ`` is a navigation function, but
their bound is far too large in practice. Two tools are provided here.

*Goal dominance* (:func:`goal_dominance`, the rule used by the planner). At a free point ``x``,
with ``κ(x) = ‖x − x_d‖ ‖∇β(x)/β(x)‖ / 2``,

    ⟨∇ log φ(x), x − x_d⟩ = (1 − w) (2 − ⟨∇β/β, x − x_d⟩ / k) ≥ 2 (1 − w) (1 − κ(x)/k),

so wherever ``k > κ(x)`` the straight direction to the goal is a strict descent direction of
``φ`` and ``x`` is not a critical point: every critical point other than the goal lies on the set
``κ = k`` (which shrinks onto the obstacle boundaries as k grows, Rimon–Koditschek's mechanism).
:func:`k_start` is the largest exponent of the ladder ``1, 2, 3, 5, 8, …`` not above
``max κ`` over the straight segment from the start to the goal, leaving out the points closer than
the path clearance to an obstacle (there ``κ → ∞``). It costs one vectorized evaluation.
:func:`srhc_drake.planning.plan_selection.select_navigation` starts there and moves along the ladder until the
receding-horizon plan satisfies every condition. That plan is then certified by (5), (14)–(16),
(19) with this k whatever the critical points of ``φ`` are: the choice of k affects whether a plan
is found, never the proof.

*Spurious-minimum search* (:func:`choose_k`, evidence only, not on the planning path): the
smallest integer ``k ≥ k_min`` for which a numerical search finds no local minimum of ``φ`` in the
free space other than the goal. The search, for each k:

1. seeds: a stratified (Halton) sample of the free space plus, around every obstacle, rings of
   points at distances ``ρ_j (1 + s)`` (spurious minima appear just behind obstacles, on the side
   away from the goal);
2. normalized gradient descent on ``log φ`` from every seed, vectorized, with a per-seed step that
   grows by 1.5 on a successful (decreasing, collision-free) step and halves otherwise;
3. seeds that stall away from the goal are polished by Newton's method on ``∇ log φ = 0``
   (Hessian by central differences of the analytic gradient) and classified by the eigenvalues of
   the Hessian: a polished point with a positive-definite Hessian is a spurious minimum. A k is
   accepted only if no spurious minimum is found *and* every stalled seed was resolved into a
   critical point (an unresolved seed counts against k).

The search takes 10 ms to 1 s per k (measured in ``benchmarks/bench_planning.py``), which is why
the planner no longer runs it. A small k yields a valid navigation function whose gradient far
from the obstacles is dominated by their repulsion ``∇β/(kβ)`` (``∇β_j/β_j ≈ 2/‖x − q_j‖``
whatever the obstacle's size), so that the path wanders and condition (19) cannot be met; a very
large k makes ``φ`` flat near the start, with the same effect: hence the ladder.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import ball_clearance, clearance, dist2, point_segment_distance
from srhc_drake.core.jit import kernel, kernel_array

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "SphereWorld",
    "NavigationFunction",
    "K_LADDER",
    "choose_k",
    "goal_dominance",
    "k_start",
    "beta_scale_for",
    "default_sphere_samples",
    "nav_point",
    "navigation_for_scenario",
    "sampled_directions",
    "sphere_directions",
]

#: Exponents tried for k: 1, then ⌈1.5 k⌉ up to 100.
K_LADDER = (1, 2, 3, 5, 8, 12, 18, 27, 41, 62, 93, 100)


# ---------------------------------------------------------------------------------------------
# numba kernels (one point at a time; the classes below vectorize over points)
# ---------------------------------------------------------------------------------------------
@kernel(inline=True)
def _logaddexp(a, b):
    m = max(a, b)
    if m == -np.inf:
        return -np.inf
    return m + np.log1p(np.exp(-abs(a - b)))


@kernel(inline=True)
def nav_point(x, goal, Q, r2, sign, k, logc, grad, log_grad):
    """``(log φ, φ)`` at one point (n,).

    When ``grad.size > 0`` writes ``∇φ`` into it, or ``∇ log φ`` if ``log_grad``. ``Q, r2, sign``:
    centres, squared radii and signs of the obstacle functions ``β_j = sign_j (‖x − Q_j‖² − r2_j)``
    (workspace first, sign −1); ``logc``: log of the normalization ``c`` of β (see
    :class:`NavigationFunction`). Outside the free space returns ``(0, 1)`` and a zero gradient.
    """
    n = x.shape[0]
    gam = 0.0
    for i in range(n):
        d = x[i] - goal[i]
        gam += d * d
    logb = 0.0
    prod = 1.0
    free = True
    for j in range(Q.shape[0]):
        dd = 0.0
        for i in range(n):
            d = x[i] - Q[j, i]
            dd += d * d
        bj = sign[j] * (dd - r2[j])
        if bj <= 0.0:
            free = False
            break
        prod *= bj
        if prod > 1e250 or prod < 1e-250:  # keep the running product in range
            logb += np.log(prod)
            prod = 1.0
    logb += np.log(prod) + logc
    want = grad.shape[0] > 0
    if not free:
        if want:
            for i in range(n):
                grad[i] = 0.0
        return 0.0, 1.0
    lg = np.log(gam) if gam > 0 else -np.inf
    L = _logaddexp(k * lg, logb)
    # log φ = log γ − L/k without cancellation where γ^k ≫ β (φ ≈ 1)
    if k * lg >= logb:
        logphi = -np.log1p(np.exp(logb - k * lg)) / k
    else:
        logphi = lg - (logb + np.log1p(np.exp(k * lg - logb))) / k
    s = np.exp(-L / k)
    phi = gam * s
    if want:
        omw = np.exp(logb - L)  # 1 − w = β / (γ^k + β)
        # a = coefficient of ∇γ/2 = (x − goal), c_j = coefficient of (x − Q_j)
        if log_grad:
            a = 2.0 / gam if gam > 0 else np.inf
            f = 1.0
        else:
            a = 2.0 * s
            f = phi
        for i in range(n):
            grad[i] = a * (x[i] - goal[i])
        for j in range(Q.shape[0]):
            dd = 0.0
            for i in range(n):
                d = x[i] - Q[j, i]
                dd += d * d
            c = f / k * 2.0 / (dd - r2[j])  # = f/k · 2 sign_j / β_j
            for i in range(n):
                grad[i] -= c * (x[i] - Q[j, i])
        for i in range(n):
            grad[i] *= omw
    return logphi, phi


@kernel(propagate=True)
def nav_batch(X, goal, Q, r2, sign, k, logc, logphi, phi, grad, log_grad):
    """Vectorized :func:`nav_point` over the rows of X (N, n); ``grad`` (N, n) or (0, n)."""
    empty = np.empty(0)
    want = grad.shape[0] > 0
    for p in range(X.shape[0]):
        if want:
            lp, ph = nav_point(X[p], goal, Q, r2, sign, k, logc, grad[p], log_grad)
        else:
            lp, ph = nav_point(X[p], goal, Q, r2, sign, k, logc, empty, False)
        logphi[p] = lp
        phi[p] = ph


@kernel(inline=True)
def clearance_point(x, q0, rho0, Qo, ro):
    """Signed distance to the boundary of the free space at one point:
    :func:`srhc_drake.core.geometry.ball_clearance` with the workspace ball (q0, ρ0)."""
    return ball_clearance(x, Qo, ro, q0, rho0)


@kernel(propagate=True)
def segment_clearance_batch(A, B, q0, rho0, Qo, ro, out):
    """Smallest signed distance of the segments ``[A_p, B_p]`` to the obstacles and the boundary.

    Obstacle ball: ``dist(q_j, [a, b]) − ρ_j`` (:func:`srhc_drake.core.geometry.point_segment_distance`);
    workspace ball (convex): ``ρ_0 − max ‖end − q_0‖``.
    """
    for p in range(A.shape[0]):
        a = A[p]
        b = B[p]
        c = rho0 - np.sqrt(max(dist2(a, q0), dist2(b, q0)))
        for j in range(Qo.shape[0]):
            cj = point_segment_distance(a, b, Qo[j]) - ro[j]
            if cj < c:
                c = cj
        out[p] = c


@dataclass(frozen=True)
class SphereWorld:
    """Workspace ball, obstacle balls and goal: the geometry of a sphere world.

    Parameters
    ----------
    goal: (n,) goal point ``x_d``.
    workspace_center, workspace_radius: the workspace ball ``B(q_0, ρ_0)``.
    obstacle_centers: (M, n) obstacle centres ``q_j``; obstacle_radii: (M,) radii ``ρ_j``.
    reference: optional point (the scenario's start) where :class:`NavigationFunction` puts
        ``w = 1/2`` by default (normalization of β, see the module docstring); it does not enter
        :attr:`key` (the critical points do not depend on it).
    """

    goal: np.ndarray
    workspace_center: np.ndarray
    workspace_radius: float
    obstacle_centers: np.ndarray
    obstacle_radii: np.ndarray
    reference: np.ndarray | None = None
    _key: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        goal = np.asarray(self.goal, dtype=float).reshape(-1)
        n = goal.size
        q0 = np.asarray(self.workspace_center, dtype=float).reshape(n)
        qc = np.asarray(self.obstacle_centers, dtype=float).reshape(-1, n)
        qr = np.asarray(self.obstacle_radii, dtype=float).reshape(-1)
        if qr.size != qc.shape[0]:
            raise InputError("obstacles", "need one radius per obstacle centre")
        if not float(self.workspace_radius) > 0:
            raise InputError("workspace.radius", "must be positive")
        for name, arr in (("goal", goal), ("workspace.center", q0), ("obstacles", qc)):
            if not np.all(np.isfinite(arr)):
                raise InputError(name, "must be finite")
        object.__setattr__(self, "goal", goal)
        object.__setattr__(self, "workspace_center", q0)
        object.__setattr__(self, "workspace_radius", float(self.workspace_radius))
        object.__setattr__(self, "obstacle_centers", qc)
        object.__setattr__(self, "obstacle_radii", qr)
        if self.reference is not None:
            object.__setattr__(self, "reference", np.asarray(self.reference, float).reshape(n))
        key = (
            tuple(goal.tolist()),
            tuple(q0.tolist()),
            float(self.workspace_radius),
            tuple(map(tuple, qc.tolist())),
            tuple(qr.tolist()),
        )
        object.__setattr__(self, "_key", key)

    @property
    def n(self) -> int:
        return self.goal.size

    @property
    def key(self) -> tuple:
        """Hashable description of the geometry (used to cache the choice of k)."""
        return self._key

    @classmethod
    def from_scenario(cls, scenario: Scenario, goal: npt.ArrayLike | None = None) -> SphereWorld:
        """Geometry of a :class:`srhc_drake.scenario.model.Scenario` (optionally with another goal)."""
        obs = list(scenario.obstacles)
        n = int(scenario.n)
        centers = np.array([np.asarray(o.center, float) for o in obs]).reshape(-1, n)
        radii = np.array([float(o.radius) for o in obs])
        return cls(
            goal=np.asarray(scenario.goal if goal is None else goal, float),
            workspace_center=np.asarray(scenario.workspace.center, float),
            workspace_radius=float(scenario.workspace.radius),
            obstacle_centers=centers,
            obstacle_radii=radii,
            reference=np.asarray(scenario.start, float),
        )

    def clearance(self, x: npt.ArrayLike) -> np.ndarray:
        """Signed distance from ``x`` (..., n) to the boundary of the free space.

        ``c(x) = min(ρ_0 − ‖x − q_0‖, min_j ‖x − q_j‖ − ρ_j)``; positive in the free space. The open
        ball ``B(x, R)`` lies in the free space iff ``R ≤ c(x)`` (condition (14)).
        """
        x = np.asarray(x, float)
        return clearance(
            x,
            self.obstacle_centers,
            self.obstacle_radii,
            self.workspace_center,
            self.workspace_radius,
        )

    def segment_clearance(self, a: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
        """Smallest signed distance from the segments ``[a, b]`` (..., n) to the obstacles/boundary.

        For an obstacle ball it is ``dist(q_j, [a, b]) − ρ_j``; for the (convex) workspace ball the
        segment is inside iff both ends are, so the end points give ``ρ_0 − max ‖end − q_0‖``.
        """
        a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
        shape = a.shape[:-1]
        A = kernel_array(a.reshape(-1, self.n))
        B = kernel_array(b.reshape(-1, self.n))
        out = np.empty(A.shape[0])
        segment_clearance_batch(
            A,
            B,
            self.workspace_center,
            self.workspace_radius,
            self.obstacle_centers,
            self.obstacle_radii,
            out,
        )
        return out.reshape(shape)

    def clearance_workspace(self, x: npt.ArrayLike) -> np.ndarray:
        """``ρ_0 − ‖x − q_0‖``: distance to the workspace boundary."""
        return self.workspace_radius - np.linalg.norm(
            np.asarray(x, float) - self.workspace_center, axis=-1
        )


class NavigationFunction:
    """``φ = γ / (γ^k + c β)^(1/k)`` on a :class:`SphereWorld`, evaluated in log space.

    ``c = beta_scale``; by default :func:`beta_scale_for` at ``world.reference`` (the scenario's
    start when the world comes from :meth:`SphereWorld.from_scenario`), else 1. All methods are
    vectorized over points ``x`` of shape (N, n) (or a single point (n,)).
    """

    def __init__(self, world: SphereWorld, k: float, beta_scale: float | None = None):
        if not (np.isfinite(k) and k > 0):
            raise InputError("planner.k", f"must be positive, got {k}")
        if beta_scale is None:
            ref = world.reference
            beta_scale = 1.0 if ref is None else beta_scale_for(world, k, ref)
        if not (np.isfinite(beta_scale) and beta_scale > 0):
            raise InputError("beta_scale", f"must be positive, got {beta_scale}")
        self.world = world
        self.k = float(k)
        self.beta_scale = float(beta_scale)
        # All obstacle functions as one set of centres with signs: β_j = s_j (‖x−q_j‖² − ρ_j²).
        self._q = np.vstack([world.workspace_center[None, :], world.obstacle_centers])
        self._r2 = np.concatenate([[world.workspace_radius**2], world.obstacle_radii**2])
        self._sign = np.concatenate([[-1.0], np.ones(world.obstacle_radii.size)])

    # -- evaluation (numba kernels) --------------------------------------------------------
    @property
    def params(self) -> tuple:
        """``(goal, Q, r2, sign, k, log c)``: the arguments of the numba kernels."""
        return (self.world.goal, self._q, self._r2, self._sign, self.k, np.log(self.beta_scale))

    def _eval(
        self, x: npt.ArrayLike, want_grad: bool, log_grad: bool = False
    ) -> tuple[tuple[int, ...], np.ndarray, np.ndarray, np.ndarray]:
        x = np.asarray(x, float)
        shape = x.shape[:-1]
        X = kernel_array(x.reshape(-1, self.world.n))
        N = X.shape[0]
        lp = np.empty(N)
        ph = np.empty(N)
        g = np.empty((N, self.world.n) if want_grad else (0, self.world.n))
        nav_batch(X, *self.params, lp, ph, g, log_grad)
        return shape, lp, ph, g

    def value(self, x: npt.ArrayLike) -> np.ndarray:
        """``φ(x)`` (1 outside the free space)."""
        shape, lp, ph, _ = self._eval(x, False)
        return ph.reshape(shape)

    def log_value(self, x: npt.ArrayLike) -> np.ndarray:
        """``log φ(x)``, accurate where ``φ ≈ 1`` (``−inf`` at the goal, 0 outside)."""
        shape, lp, ph, _ = self._eval(x, False)
        return lp.reshape(shape)

    def value_and_gradient(self, x: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(φ, ∇φ)`` with ``∇φ = (1 − w)(s ∇γ − φ ∇β/(kβ))`` (finite at the goal)."""
        shape, lp, ph, g = self._eval(x, True)
        return ph.reshape(shape), g.reshape(shape + (self.world.n,))

    def gradient(self, x: npt.ArrayLike) -> np.ndarray:
        """``∇φ(x)`` (0 outside the free space)."""
        return self.value_and_gradient(x)[1]

    def log_value_and_gradient(self, x: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(log φ, ∇ log φ)``; ``∇ log φ = (1 − w)(∇γ/γ − ∇β/(kβ))`` (not finite at the goal)."""
        shape, lp, ph, g = self._eval(x, True, True)
        return lp.reshape(shape), g.reshape(shape + (self.world.n,))

    def log_hessian(self, x: npt.ArrayLike, h: float | None = None) -> np.ndarray:
        """Hessian of ``log φ`` (N, n, n) by central differences of the analytic gradient."""
        x = np.atleast_2d(np.asarray(x, float))
        n = x.shape[1]
        if h is None:
            h = 1e-5 * max(1.0, self.world.workspace_radius)
        H = np.empty((x.shape[0], n, n))
        for i in range(n):
            e = np.zeros(n)
            e[i] = h
            gp = self.log_value_and_gradient(x + e)[1]
            gm = self.log_value_and_gradient(x - e)[1]
            H[:, :, i] = (gp - gm) / (2 * h)
        return 0.5 * (H + np.transpose(H, (0, 2, 1)))

    # -- constructors -----------------------------------------------------------------------
    @classmethod
    def from_scenario(
        cls, scenario: Scenario, k: float | None = None, goal: npt.ArrayLike | None = None
    ) -> NavigationFunction:
        """Navigation function of a scenario; ``k = scenario.planner.k`` unless given, 0 = automatic."""
        return navigation_for_scenario(scenario, k=k, goal=goal)[0]

    choose_k = staticmethod(lambda world, **kw: choose_k(world, **kw))


# ---------------------------------------------------------------------------------------------
# Critical-point search and the choice of k
# ---------------------------------------------------------------------------------------------
def _halton(count: int, dim: int) -> np.ndarray:
    primes = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29][:dim]
    out = np.empty((count, dim))
    idx = np.arange(1, count + 1)
    for d, p in enumerate(primes):
        f = np.ones(count)
        r = np.zeros(count)
        i = idx.copy()
        while np.any(i > 0):
            f = f / p
            r = r + f * (i % p)
            i = i // p
        out[:, d] = r
    return out


def sphere_directions(count: int, dim: int) -> np.ndarray:
    """Deterministic, roughly uniform unit vectors in R^dim."""
    if dim == 1:
        return np.array([[1.0], [-1.0]])
    if dim == 2:
        t = 2 * np.pi * (np.arange(count) + 0.5) / count
        return np.stack([np.cos(t), np.sin(t)], axis=1)
    if dim == 3:
        i = np.arange(count) + 0.5
        z = 1 - 2 * i / count
        r = np.sqrt(1 - z * z)
        t = np.pi * (1 + 5**0.5) * i
        return np.stack([r * np.cos(t), r * np.sin(t), z], axis=1)
    g = np.random.default_rng(12345).standard_normal((count, dim))
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def _seeds(world: SphereWorld, n_free: int) -> np.ndarray:
    n = world.n
    # Stratified sample of the workspace ball: Halton in the cube, mapped radially to the ball.
    u = _halton(n_free * 2, n) * 2 - 1
    u = u[np.linalg.norm(u, axis=1) < 1][:n_free]
    pts = [world.workspace_center + 0.995 * world.workspace_radius * u]
    dirs = sphere_directions(12 if n == 2 else 26, n)
    for q, r in zip(world.obstacle_centers, world.obstacle_radii):
        for s in (0.05, 0.3, 1.0):
            pts.append(q + r * (1 + s) * dirs)
    x = np.vstack(pts)
    return x[world.clearance(x) > 1e-9 * world.workspace_radius]


def _descend(
    nav: NavigationFunction, x: np.ndarray, iters: int, goal_tol: float, h_min: float
) -> tuple[np.ndarray, np.ndarray]:
    """Normalized gradient descent on log φ; returns (final points, reached-goal mask)."""
    x = x.copy()
    h = np.full(x.shape[0], 0.05 * nav.world.workspace_radius)
    active = np.arange(x.shape[0])
    reached = np.zeros(x.shape[0], bool)
    lp, g = nav.log_value_and_gradient(x)
    xa, lpa, ga, ha = x, lp, g, h
    for _ in range(iters):
        gn = np.linalg.norm(ga, axis=1)
        step = ha / np.maximum(gn, 1e-300)
        xn = xa - step[:, None] * ga
        lpn, gnew = nav.log_value_and_gradient(xn)
        ok = (lpn < lpa) & (nav.world.clearance(xn) > 0)
        xa = np.where(ok[:, None], xn, xa)
        lpa = np.where(ok, lpn, lpa)
        ga = np.where(ok[:, None], gnew, ga)
        ha = np.where(ok, ha * 1.5, ha * 0.5)
        at_goal = np.linalg.norm(xa - nav.world.goal, axis=1) < goal_tol
        stalled = ha < h_min
        done = at_goal | stalled
        if np.any(done):
            x[active[done]] = xa[done]
            reached[active[done & at_goal]] = True
            keep = ~done
            active, xa, lpa, ga, ha = active[keep], xa[keep], lpa[keep], ga[keep], ha[keep]
            if active.size == 0:
                break
    x[active] = xa
    return x, reached


def _polish(
    nav: NavigationFunction, x: np.ndarray, iters: int = 20
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton's method on ∇ log φ = 0; returns (points, gradient norms, Hessian eigenvalues)."""
    x = x.copy()
    for _ in range(iters):
        _, g = nav.log_value_and_gradient(x)
        H = nav.log_hessian(x)
        try:
            dx = np.linalg.solve(H, g[..., None])[..., 0]
        except np.linalg.LinAlgError:
            break
        # limit the step to a fraction of the clearance so that the iterate stays free
        c = nav.world.clearance(x)
        nrm = np.linalg.norm(dx, axis=1)
        scale = np.minimum(1.0, 0.5 * c / np.maximum(nrm, 1e-300))
        x = x - scale[:, None] * dx
    _, g = nav.log_value_and_gradient(x)
    eig = np.linalg.eigvalsh(nav.log_hessian(x))
    return x, np.linalg.norm(g, axis=1), eig


def _unique(points: np.ndarray, tol: float) -> np.ndarray:
    out: list[np.ndarray] = []
    for p in points:
        if all(np.linalg.norm(p - q) > tol for q in out):
            out.append(p)
    return np.array(out).reshape(-1, points.shape[1] if points.ndim == 2 else 0)


def find_spurious_minima(
    nav: NavigationFunction, *, n_free: int | None = None, iters: int = 1000
) -> dict:
    """Search the free space for local minima of ``φ`` other than the goal (see module docstring).

    Returns a dict with ``starts``, ``reached_goal``, ``stalled`` and ``minima`` (list of points).
    """
    world = nav.world
    n = world.n
    if n_free is None:
        n_free = {1: 32, 2: 160, 3: 400}.get(n, 600)
    scale = world.workspace_radius
    seeds = _seeds(world, n_free)
    x, reached = _descend(nav, seeds, iters, goal_tol=1e-4 * scale, h_min=1e-9 * scale)
    stalled = x[~reached]
    minima = np.zeros((0, n))
    if stalled.size:
        cand = _unique(stalled, 1e-3 * scale)
        px, gn, eig = _polish(nav, cand)
        far = np.linalg.norm(px - world.goal, axis=1) > 1e-3 * scale
        critical = (gn * scale < 1e-7) & (world.clearance(px) > 0) & np.all(np.isfinite(px), 1)
        is_min = far & critical & (eig[:, 0] > 0)
        minima = _unique(px[is_min], 1e-3 * scale)
        unresolved = int(np.sum(far & ~critical))
    else:
        unresolved = 0
    return {
        "starts": int(seeds.shape[0]),
        "reached_goal": int(reached.sum()),
        "stalled": int((~reached).sum()),
        "unresolved": unresolved,
        "minima": minima.tolist(),
    }


def find_saddles(nav: NavigationFunction) -> list[list[float]]:
    """Critical points of ``φ`` near the obstacles found by Newton's method (evidence only)."""
    world = nav.world
    if world.obstacle_radii.size == 0:
        return []
    dirs = sphere_directions(8 if world.n == 2 else 14, world.n)
    pts = [
        q + r * s * dirs
        for q, r in zip(world.obstacle_centers, world.obstacle_radii)
        for s in (1.1, 1.5, 3.0)
    ]
    # saddles also sit in the "shadow" of an obstacle (or of a group of them), behind it on the ray
    # from the goal: seed along those rays up to the workspace boundary
    for q, r in zip(world.obstacle_centers, world.obstacle_radii):
        u = q - world.goal
        nu = np.linalg.norm(u)
        if nu > 0:
            t = np.geomspace(1.05 * r, 2 * world.workspace_radius, 24)
            pts.append(q + (u / nu) * t[:, None])
    seeds = np.vstack(pts)
    seeds = seeds[world.clearance(seeds) > 0]
    px, gn, eig = _polish(nav, seeds, iters=30)
    ok = (
        (world.clearance(px) > 0)
        & np.all(np.isfinite(px), axis=1)
        & (gn * world.workspace_radius < 1e-7)
        & (eig[:, 0] < 0)
        & (eig[:, -1] > 0)
    )
    return _unique(px[ok], 1e-3 * world.workspace_radius).tolist()


@functools.lru_cache(maxsize=64)
def _choose_k_cached(key: tuple, k_min: int, k_max: int) -> tuple[int, dict]:
    goal, q0, r0, qc, qr = key
    world = SphereWorld(
        goal=np.array(goal),
        workspace_center=np.array(q0),
        workspace_radius=r0,
        obstacle_centers=np.array(qc).reshape(-1, len(goal)),
        obstacle_radii=np.array(qr),
    )
    tried = []
    for k in range(k_min, k_max + 1):
        res = find_spurious_minima(NavigationFunction(world, k))
        tried.append({"k": k, **res})
        if not res["minima"] and not res["unresolved"]:
            saddles = find_saddles(NavigationFunction(world, k))
            return k, {
                "method": "normalized gradient descent on log phi from Halton + obstacle-ring "
                "seeds, Newton polish, Hessian classification",
                "tried": tried,
                "saddles": saddles,
            }
    from srhc_drake.core.errors import PlanningError

    raise PlanningError(
        f"no k in [{k_min}, {k_max}] gives a navigation function without spurious minima "
        f"(last minima at {tried[-1]['minima'][:3]})",
        condition="navigation",
    )


def choose_k(world: SphereWorld, *, k_min: int = 1, k_max: int = 40) -> tuple[int, dict]:
    """Smallest integer ``k ≥ k_min`` for which no spurious minimum of ``φ`` is found.

    Returns ``(k, evidence)``; cached per geometry (goal, workspace, obstacles). Raises
    ``PlanningError`` if every ``k ≤ k_max`` shows a spurious minimum.
    """
    k, ev = _choose_k_cached(world.key, int(k_min), int(k_max))
    return k, ev


def beta_scale_for(world: SphereWorld, k: float, x_ref: npt.ArrayLike) -> float:
    """``c = γ(x_ref)^k / β(x_ref)``: the normalization that puts ``w = 1/2`` at ``x_ref``."""
    x = np.asarray(x_ref, float).reshape(world.n)
    gam = float(np.sum((x - world.goal) ** 2))
    if gam <= 0 or world.clearance(x) <= 0:
        return 1.0
    b0 = world.workspace_radius**2 - float(np.sum((x - world.workspace_center) ** 2))
    bj = np.sum((x - world.obstacle_centers) ** 2, axis=1) - world.obstacle_radii**2
    logb = np.log(b0) + float(np.sum(np.log(bj)))
    logc = k * np.log(gam) - logb
    if not -700.0 < logc < 700.0:  # c = e^(log c) is not a positive finite float
        raise InputError(
            "obstacles",
            f"the navigation function's normalization c = γ^k/β at the start is e^{logc:.4g}, "
            f"outside the floating-point range: {world.obstacle_radii.size} obstacles in a "
            f"workspace of radius {world.workspace_radius:g} (k = {k:g}) are too many or too "
            "spread out; use fewer obstacles or a smaller scale",
        )
    return float(np.exp(logc))


def navigation_for_scenario(
    scenario: Scenario,
    k: float | None = None,
    goal: npt.ArrayLike | None = None,
    *,
    normalize: bool = True,
) -> tuple[NavigationFunction, dict]:
    """``(NavigationFunction, evidence)`` for a scenario; k from the argument or the planner setting.

    ``k = 0`` (the default setting) means automatic: :func:`choose_k`. A fixed k gives
    ``{"method": "fixed"}`` plus the spurious-minimum search for that k as evidence. With
    ``normalize`` the obstacle function is scaled by :func:`beta_scale_for` at the scenario's start.
    """
    world = SphereWorld.from_scenario(scenario, goal=goal)
    if k is None:
        k = float(getattr(scenario.planner, "k", 0) or 0)
    ev: dict[str, Any]
    if k and k > 0:
        ev = {"method": "fixed", "tried": [{"k": k, **_cached_search(world.key, float(k))}]}
    else:
        k, ev = choose_k(world)
    nav = NavigationFunction(world, k, beta_scale=None if normalize else 1.0)
    ev = {**ev, "beta_scale": nav.beta_scale}
    return nav, ev


@functools.lru_cache(maxsize=64)
def _cached_search(key: tuple, k: float) -> dict:
    goal, q0, r0, qc, qr = key
    world = SphereWorld(np.array(goal), np.array(q0), r0, np.array(qc).reshape(-1, len(goal)), qr)
    return find_spurious_minima(NavigationFunction(world, k))


def goal_dominance(world: SphereWorld, x: npt.ArrayLike) -> np.ndarray:
    """``κ(x) = ‖x − x_d‖ ‖∇β(x)/β(x)‖ / 2`` at free points ``x`` (..., n) (module docstring).

    ``∇β/β = Σ_j ∇β_j/β_j`` with ``∇β_0/β_0 = −2 (x − q_0)/β_0`` and ``∇β_j/β_j = 2 (x − q_j)/β_j``;
    for ``k > κ(x)`` the direction to the goal strictly decreases ``φ`` at ``x``. ``inf`` outside
    the free space.
    """
    x = np.asarray(x, float)
    shape = x.shape[:-1]
    X = x.reshape(-1, world.n)
    Q = np.vstack([world.workspace_center[None, :], world.obstacle_centers])
    r2 = np.concatenate([[world.workspace_radius**2], world.obstacle_radii**2])
    sign = np.concatenate([[-1.0], np.ones(world.obstacle_radii.size)])
    diff = X[:, None, :] - Q[None, :, :]
    beta = sign * (np.einsum("pjn,pjn->pj", diff, diff) - r2)
    with np.errstate(divide="ignore", invalid="ignore"):
        gb = np.einsum("pj,pjn->pn", 2.0 * sign / beta, diff)
        kap = 0.5 * np.linalg.norm(X - world.goal, axis=1) * np.linalg.norm(gb, axis=1)
    kap = np.where(np.all(beta > 0, axis=1), kap, np.inf)
    return kap.reshape(shape)


def k_start(
    world: SphereWorld, start: npt.ArrayLike, clearance: float, *, points: int = 256
) -> tuple[int, float]:
    """``(k, κ_max)``: the largest exponent of :data:`K_LADDER` not above ``max(κ_max, 1)``.

    ``κ_max`` is the largest :func:`goal_dominance` over ``points`` points of the segment from
    ``start`` to the goal whose clearance is at least ``clearance`` (1 if there are none).
    """
    a = np.asarray(start, float).reshape(world.n)
    t = np.linspace(0.0, 1.0, int(points))[:, None]
    X = a + t * (world.goal - a)
    keep = world.clearance(X) >= clearance
    kap = goal_dominance(world, X[keep]) if np.any(keep) else np.zeros(0)
    kap = kap[np.isfinite(kap)]
    kmax = float(kap.max()) if kap.size else 1.0
    k = max([k for k in K_LADDER if k <= max(kmax, 1.0)])
    return int(k), kmax


@functools.lru_cache(maxsize=16)
def sampled_directions(n: int, m: int) -> tuple[np.ndarray, float]:
    """Sample directions on the unit sphere and their measured covering radius."""
    D = np.ascontiguousarray(sphere_directions(m, n))
    if n == 1:
        return D, 0.0
    if n == 2:
        return D, float(2 * np.sin(np.pi / (2 * D.shape[0])))
    test = np.random.default_rng(7).standard_normal((20000, n))
    test /= np.linalg.norm(test, axis=1, keepdims=True)
    dist = np.sqrt(np.maximum(0, 2 - 2 * np.max(test @ D.T, axis=1)))
    return D, float(1.1 * dist.max())


def default_sphere_samples(n: int) -> int:
    """The number of directions sampled on a sphere in R^n (2, 48, 160, 400 for n = 1, 2, 3, more)."""
    return {1: 2, 2: 48, 3: 160}.get(n, 400)
