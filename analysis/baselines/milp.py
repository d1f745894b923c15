r"""Chance-constrained MILP path planner: the baseline of the paper's reference [6].

Blackmore, Ono and Williams, "Chance-constrained optimal path planning with obstacles", IEEE T-RO
27(6), 2011. The paper (Section V.A) reports for this method on the ``paper_fig2`` scene: an
8-waypoint path in 1.19 s, a 20-waypoint path in 70.0 s, "that path intersected with obstacles".
This module rebuilds the method so that the comparison can be measured on this machine.

Model (open loop, linear Gaussian, discrete time)
--------------------------------------------------
The continuous-time model ``dx = (A_c x + B_c u + c_c) dt + G dW`` is discretized exactly for inputs
held over ``[tΔt, (t+1)Δt)`` (zero-order hold, Van Loan):

    x_{t+1} = A x_t + B u_t + c + w_t,     w_t ~ N(0, Q),
    A = e^{A_c Δt},  [B c] = ∫_0^Δt e^{A_c s} ds [B_c c_c],  Q = ∫_0^Δt e^{A_c s} G Gᵀ e^{A_cᵀ s} ds.

* ``model="point"``: the paper's robot (13) with the scenario's drift ``b(x) = F x + f`` (zero for
  ``paper_fig2``): state = position p ∈ R^n, ``A_c = F``, ``B_c = I``, ``c_c = f``, ``G = σ``.
  Without drift this is ``x_{t+1} = x_t + u_t Δt + w_t`` with ``Q = σσᵀ Δt``.
* ``model="double_integrator"``: state (p, v) ∈ R^{2n}, ``ṗ = v``, ``dv = u dt + σ dW`` (noise on
  the acceleration), so ``A = [[I, Δt I], [0, I]]``, ``B = [[Δt²/2 I], [Δt I]]`` and
  ``Q = σσᵀ ⊗ [[Δt³/3, Δt²/2], [Δt²/2, Δt]]``; starts at rest.

The inputs are open loop (a fixed sequence, no feedback), so the state is Gaussian with mean
``μ_t`` (affine in the inputs, a decision variable) and a covariance computed offline,

    Σ_0 = 0,    Σ_{t+1} = A Σ_t Aᵀ + Q          (point robot: Σ_t = t Δt σσᵀ),

and the position covariance is ``P_t = C Σ_t Cᵀ`` with ``C`` the position selector.

Obstacles: circumscribing polygons and tightened faces
-------------------------------------------------------
Obstacle o, the closed disk ``B̄(c_o, r_o)`` (2-D), is replaced by the regular K-gon that contains
it, with outward unit normals ``a_j = (cos 2πj/K, sin 2πj/K)`` and tangent faces,

    Π_o = {p : a_jᵀ p ≤ b_{o,j}, j = 1..K},   b_{o,j} = a_jᵀ c_o + r_o,   B̄(c_o, r_o) ⊂ Π_o.

Since {p_t ∈ B̄_o} ⊂ {p_t ∈ Π_o} ⊂ {a_jᵀ p_t ≤ b_{o,j}} for every face j, and a_jᵀ p_t is Gaussian,

    P(p_t ∈ B̄_o) ≤ δ_{t,o}   ⇐   ∃ j:  a_jᵀ μ_t ≥ b_{o,j} + m_{t,o,j},
    m_{t,o,j} = Φ⁻¹(1 − δ_{t,o}) · sqrt(a_jᵀ P_t a_j)                  (tightened margin)

(Blackmore et al., eqs. (14)-(18)). The disjunction "at least one face" is written with binaries
``z_{t,o,j}`` and a big-M that is exact for the position box (below):

    a_jᵀ μ_t + M_{t,o,j} z_{t,o,j} ≥ b_{o,j} + m_{t,o,j},     Σ_j z_{t,o,j} ≤ K − 1.

Joint risk bound and its allocation
-----------------------------------
By Boole's inequality the probability that any waypoint p_t (t = 1..N) lies in any obstacle is at
most ``Σ_{t,o} δ_{t,o}``; the planner keeps ``Σ_{t,o} δ_{t,o} = Δ`` (default Δ = 0.05):

* ``risk_allocation="uniform"`` (fixed): ``δ_{t,o} = Δ / (N · n_obstacles)``.
* ``risk_allocation="iterative"``: iterative risk allocation (Ono and Williams, 2008). After each
  solve, for each (t, o) the risk actually taken is ``ρ_{t,o} = min_j Φ(−(a_jᵀμ_t − b_{o,j}) /
  sqrt(a_jᵀP_t a_j))``. Inactive constraints (best-face slack > 0) are shrunk to
  ``δ ← α δ + (1 − α) ρ`` and the freed risk ``Δ − Σ δ`` is shared equally by the active ones; the
  previous plan stays feasible, so the cost does not increase. Stops when nothing is active, all
  are active, the relative cost decrease is below ``ira_tol``, or after ``ira_iterations`` solves.

This bound is on the *waypoints only*, as in [6]: the segments between waypoints and the
continuous path between sampling times are not constrained, which is why such a plan can cut
obstacle corners (checked by :func:`segment_intersects_obstacles` and, for the executed
stochastic path, by :func:`open_loop_collision_rate`).

Cost, goal and bounds
---------------------
L1 input cost ``J = Δt Σ_t ‖u_t‖_1`` with auxiliary ``s_t ≥ ±u_t``, ``J = Δt Σ_t 1ᵀ s_t``;
terminal goal ``μ_N[p] = goal`` (equality, default) or ``‖μ_N[p] − goal‖_∞ ≤ goal_tolerance``
(box), and ``μ_N[v] = 0`` for the double integrator; input bounds ``‖u_t‖_∞ ≤ u_max``; mean
positions in the box around the workspace ball and in the regular 16-gon inscribed in it (a
deterministic constraint on the mean; the risk of leaving the workspace B(0, 10) of ``paper_fig2``
is negligible, the largest position standard deviation being sqrt(T)).

For the point robot without drift ``J = Σ_t ‖μ_{t+1} − μ_t‖_1 ≥ ‖goal − start‖_1`` (= 6 on
``paper_fig2``), with equality for every path that is monotone in each coordinate: the optimum is
degenerate and equals the LP-relaxation bound, so HiGHS stops at the first such feasible path and
which of them it returns is arbitrary. (The double integrator's cost is not degenerate.)

Time grid
---------
The horizon T is fixed and ``Δt = T / n_steps``; the waypoints are μ_0 = start, μ_1..μ_N = goal.
Default ``T = 0.5`` s: with σ = I the terminal constraint and the tightened face of the obstacle
at (−2, −2) (2.63 from the goal) are compatible only for ``Φ⁻¹(1−δ) sqrt(T) < 2.63``, i.e.
T < 0.93 s (N = 8) and T < 0.76 s (N = 20) with the uniform allocation of Δ = 0.05; T = 0.5 leaves
room for both, and ``u_max = 30`` lets the robot cover the ~5 m detour in that time. For the
double integrator the position standard deviation is ``sqrt(T³/3)`` and the default is T = 1 s
(rest to rest over ~5 m needs an acceleration of about 4 d / T² ≈ 20 < u_max).

Solver
------
``scipy.optimize.milp`` (HiGHS branch and cut) with ``time_limit`` and ``mip_rel_gap`` options. A
time limit with an incumbent returns that plan (status ``"time_limit"``); without one, or when the
problem is infeasible, :class:`~srhc_drake.core.errors.PlanningError` is raised.

Open-loop execution
-------------------
:func:`open_loop_collision_rate` executes the planned inputs (held over each Δt) on the
continuous-time SDE with ``substeps`` exact sub-steps per Δt, through the simulator of the
tracking baseline (:func:`srhc_drake.analysis.baselines.linear_gaussian.simulate_linear` with feedback K = 0; run i
uses the batch engine's random stream of path i), and counts a run as colliding when the path
meets a closed obstacle: a sub-step end point inside, the straight chord between two sub-step
positions meeting it (exact geometry), or a Brownian-bridge crossing drawn between them. It also
reports the waypoint-time collision frequency, which the chance constraints bound by Δ, per (t, o)
the frequency of ``a_{j*}ᵀ p_t ≤ b_{o,j*}`` for the best face j*, whose exact value is
``Φ(−slack/std) ≤ δ_{t,o}``, and the runs that enter the goal ball within the horizon.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.stats import norm

from srhc_drake.analysis.baselines.geometry import (
    as_disks,
    segment_intersects_obstacles,
)
from srhc_drake.analysis.baselines.linear_gaussian import (  # noqa: F401  (the model, re-exported)
    LinearGaussianModel,
    discretize,
    propagate_covariance,
    simulate_linear,
)
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError, PlanningError

__all__ = [
    "MODELS",
    "CcMilpProblem",
    "LinearGaussianModel",
    "MilpResult",
    "OpenLoopStats",
    "circumscribing_polygon",
    "discretize",
    "from_scenario",
    "linear_model",
    "open_loop_collision_rate",
    "propagate_covariance",
    "solve_cc_milp",
    "segment_intersects_obstacles",
]

MODELS = ("point", "double_integrator")
RISK_ALLOCATIONS = ("uniform", "iterative")
DEFAULT_HORIZON = {"point": 0.5, "double_integrator": 1.0}
_WORKSPACE_FACES = 16


# ---------------------------------------------------------------------------------------- problem
@dataclass(frozen=True)
class CcMilpProblem:
    """A chance-constrained planning problem in plain arrays (2-D positions).

    start, goal: (n,) positions. obstacle_centers (k, n), obstacle_radii (k,): closed disks.
    sigma: (n, m) diffusion σ of ``dx = ... dt + σ dW``. workspace_center (n,), workspace_radius.
    horizon: T [s] (None: ``DEFAULT_HORIZON[model]``). model: ``"point"`` or
    ``"double_integrator"``. risk_bound: Δ. n_faces: K.
    u_max: bound on ‖u_t‖_∞ (speed for the point robot, acceleration for the double integrator);
    None leaves the inputs unbounded. goal_tolerance: None for the equality terminal constraint,
    else the half-width of the terminal box. drift_matrix (n, n), drift_offset (n,): linear drift
    ``b(x) = F x + f`` of the point robot (None = zero).
    """

    start: np.ndarray
    goal: np.ndarray
    obstacle_centers: np.ndarray
    obstacle_radii: np.ndarray
    sigma: np.ndarray
    workspace_center: np.ndarray
    workspace_radius: float
    horizon: float | None = None
    model: str = "point"
    risk_bound: float = 0.05
    n_faces: int = 8
    u_max: float | None = 30.0
    goal_tolerance: float | None = None
    drift_matrix: np.ndarray | None = None
    drift_offset: np.ndarray | None = None

    def __post_init__(self) -> None:
        def arr(name: str, shape_ndim: int) -> np.ndarray:
            a = np.array(getattr(self, name), dtype=float)
            if a.ndim != shape_ndim or not np.all(np.isfinite(a)):
                raise InputError(name, f"must be a finite {shape_ndim}-D array, got {a.shape}")
            object.__setattr__(self, name, a)
            return a

        start = arr("start", 1)
        n = start.shape[0]
        if n != 2:
            raise InputError("start", f"the polygonal obstacle model is 2-D, got n = {n}")
        if arr("goal", 1).shape != (n,):
            raise InputError("goal", f"must have {n} numbers")
        centers, radii = as_disks(self.obstacle_centers, self.obstacle_radii)
        if centers.shape[1] != n:
            raise InputError("obstacle_centers", f"must be (k, {n})")
        object.__setattr__(self, "obstacle_centers", centers)
        object.__setattr__(self, "obstacle_radii", radii)
        if np.any(radii <= 0):
            raise InputError("obstacle_radii", "must be positive")
        sigma = arr("sigma", 2)
        if sigma.shape[0] != n:
            raise InputError("sigma", f"must have {n} rows, got {sigma.shape}")
        if arr("workspace_center", 1).shape != (n,):
            raise InputError("workspace_center", f"must have {n} numbers")
        if self.model not in MODELS:
            raise InputError("model", f"unknown model {self.model!r}; use one of {MODELS}")
        if self.horizon is None:
            object.__setattr__(self, "horizon", DEFAULT_HORIZON[self.model])
        for name in ("workspace_radius", "horizon"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise InputError(name, f"must be positive, got {v}")
            object.__setattr__(self, name, v)
        if not (0.0 < float(self.risk_bound) < 1.0):
            raise InputError("risk_bound", f"must be in (0, 1), got {self.risk_bound}")
        if int(self.n_faces) != self.n_faces or self.n_faces < 3:
            raise InputError("n_faces", f"must be an integer ≥ 3, got {self.n_faces}")
        if self.u_max is not None and not (math.isfinite(self.u_max) and self.u_max > 0):
            raise InputError("u_max", f"must be positive or None, got {self.u_max}")
        if self.goal_tolerance is not None and not self.goal_tolerance >= 0:
            raise InputError("goal_tolerance", f"must be ≥ 0 or None, got {self.goal_tolerance}")
        for name, shape in (("drift_matrix", (n, n)), ("drift_offset", (n,))):
            v = getattr(self, name)
            if v is not None:
                a = np.array(v, dtype=float)
                if a.shape != shape or not np.all(np.isfinite(a)):
                    raise InputError(name, f"must be a finite array of shape {shape}")
                object.__setattr__(self, name, a)
                if np.any(a) and self.model != "point":
                    raise InputError(name, "drift is only modelled for the point robot")
        for name in ("start", "goal"):
            p = getattr(self, name)
            if np.linalg.norm(p - self.workspace_center) >= self.workspace_radius:
                raise InputError(name, "is outside the workspace")
            if np.any(np.linalg.norm(centers - p, axis=1) <= radii):
                raise InputError(name, "is inside an obstacle")

    @property
    def n(self) -> int:
        return self.start.shape[0]

    @property
    def horizon_seconds(self) -> float:
        """The horizon T [s]: ``horizon``, which ``__post_init__`` resolves from the model."""
        if self.horizon is None:
            raise InputError("horizon", "unresolved")  # pragma: no cover - set in __post_init__
        return float(self.horizon)

    @property
    def obstacles(self) -> list[tuple[np.ndarray, float]]:
        """The obstacles as (center, radius) pairs (for the geometry functions)."""
        return [(c, float(r)) for c, r in zip(self.obstacle_centers, self.obstacle_radii)]


def from_scenario(scenario: Any, **options: Any) -> CcMilpProblem:
    """The :class:`CcMilpProblem` of a loaded scenario (``srhc_drake.scenario.model.Scenario``).

    Takes start, goal, obstacles, workspace, σ (``scenario.sigma_matrix()``) and, for the point
    robot, the linear drift of the scenario; ``options`` set the remaining fields (horizon, model,
    risk_bound, n_faces, u_max, goal_tolerance).
    """
    if isinstance(scenario, str):
        from srhc_drake.scenario import load_scenario

        scenario = load_scenario(scenario)
    centers, radii = as_disks(scenario.obstacles)
    drift: dict[str, Any] = {}
    if hasattr(scenario, "drift_matrix"):
        F, f = np.asarray(scenario.drift_matrix()), np.asarray(scenario.drift_offset())
        if np.any(F) or np.any(f):
            drift = {"drift_matrix": F, "drift_offset": f}
    return CcMilpProblem(
        start=np.asarray(scenario.start, dtype=float),
        goal=np.asarray(scenario.goal, dtype=float),
        obstacle_centers=centers,
        obstacle_radii=radii,
        sigma=np.asarray(scenario.sigma_matrix(), dtype=float),
        workspace_center=np.asarray(scenario.workspace.center, dtype=float),
        workspace_radius=float(scenario.workspace.radius),
        **drift,
        **options,
    )


def linear_model(problem: CcMilpProblem, dt: float) -> LinearGaussianModel:
    """The discrete model of ``problem.model`` with step dt (formulas in the module docstring)."""
    n = problem.n
    sigma = problem.sigma
    I, Z = np.eye(n), np.zeros((n, n))
    if problem.model == "point":
        Ac = np.zeros((n, n)) if problem.drift_matrix is None else problem.drift_matrix
        cc = np.zeros(n) if problem.drift_offset is None else problem.drift_offset
        return discretize(Ac, I, cc, sigma, I, dt)
    Ac = np.block([[Z, I], [Z, Z]])
    Bc = np.vstack([Z, I])
    G = np.vstack([np.zeros_like(sigma), sigma])
    return discretize(Ac, Bc, np.zeros(2 * n), G, np.hstack([I, Z]), dt)


def circumscribing_polygon(
    center: np.ndarray, radius: float, n_faces: int
) -> tuple[np.ndarray, np.ndarray]:
    """Regular K-gon containing the disk: normals ``a_j`` (K, 2), offsets ``b_j = a_jᵀc + r`` (K,).

    The polygon is ``{p : a_j · p ≤ b_j for all j}``; every face is tangent to the circle.
    """
    theta = 2.0 * np.pi * np.arange(n_faces) / n_faces
    a = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    return a, a @ np.asarray(center, float) + float(radius)


# ----------------------------------------------------------------------------------------- result
@dataclass
class MilpResult:
    """A plan of :func:`solve_cc_milp`.

    waypoints (N+1, n): mean positions μ_0 = start .. μ_N. inputs (N, nu). states (N+1, nx) means.
    times (N+1,). dt. solve_seconds: HiGHS wall time summed over all solves (``solve_history``
    per solve). status: ``"optimal"`` or ``"time_limit"`` (incumbent, gap ``mip_gap``).
    objective: J = Δt Σ‖u_t‖_1. risk_allocation (N, k): δ_{t,o}, Σ = Δ. margins (N, k, K): the
    tightened margins m_{t,o,j}. face_normals (K, 2), face_offsets (k, K). position_std (N, k, K):
    sqrt(a_jᵀ P_t a_j). chosen_faces (N, k): the face of largest normalized slack. slack (N, k):
    its normalized slack ``(a_jᵀ μ_t − b_j) / std`` (≥ Φ⁻¹(1−δ)). achieved_risk (N, k): Φ(−slack).
    covariances (N+1, nx, nx). model: the :class:`LinearGaussianModel`.
    """

    problem: CcMilpProblem
    n_steps: int
    dt: float
    waypoints: np.ndarray
    inputs: np.ndarray
    states: np.ndarray
    times: np.ndarray
    solve_seconds: float
    build_seconds: float
    status: str
    objective: float
    mip_gap: float
    risk_allocation: np.ndarray
    margins: np.ndarray
    face_normals: np.ndarray
    face_offsets: np.ndarray
    position_std: np.ndarray
    chosen_faces: np.ndarray
    slack: np.ndarray
    achieved_risk: np.ndarray
    covariances: np.ndarray
    model: LinearGaussianModel
    risk_method: str = "uniform"
    solve_history: list[dict] = field(default_factory=list)

    @property
    def segments_intersect(self) -> bool:
        """Whether a straight segment between consecutive waypoints meets a closed obstacle."""
        return segment_intersects_obstacles(self.waypoints, self.problem.obstacles)

    def summary(self) -> dict:
        """JSON-ready figures of the plan."""
        return {
            "n_steps": self.n_steps,
            "dt": self.dt,
            "horizon": self.problem.horizon,
            "model": self.problem.model,
            "status": self.status,
            "objective": self.objective,
            "mip_gap": self.mip_gap,
            "solve_seconds": self.solve_seconds,
            "build_seconds": self.build_seconds,
            "n_solves": len(self.solve_history),
            "risk_method": self.risk_method,
            "risk_bound": self.problem.risk_bound,
            "risk_used": float(self.risk_allocation.sum()),
            "risk_achieved_bound": float(self.achieved_risk.sum()),
            "segments_intersect": self.segments_intersect,
            "waypoints": self.waypoints.tolist(),
        }


# ------------------------------------------------------------------------------------------ solve
class _SparseRows:
    """Row-by-row builder of the sparse constraint matrix lo ≤ A v ≤ hi (COO triplets)."""

    def __init__(self) -> None:
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.r = 0

    def add(self, entries: list[tuple[int, float]], lb: float, ub: float) -> None:
        """Append the row lb ≤ Σ v[c]·value ≤ ub over ``entries`` = [(column c, value)]."""
        for c_, v_ in entries:
            self.rows.append(self.r)
            self.cols.append(c_)
            self.vals.append(v_)
        self.lo.append(lb)
        self.hi.append(ub)
        self.r += 1

    def matrix(self, nvar: int) -> sp.csr_array:
        """The (rows, nvar) CSR matrix of the rows added so far."""
        return sp.csr_array((self.vals, (self.rows, self.cols)), shape=(self.r, nvar))


@dataclass(frozen=True)
class _Layout:
    """Variable layout of the MILP: x_0..x_N | u_0..u_{N-1} | s_0..s_{N-1} | z_{t=1..N, o, j}."""

    N: int
    nx: int
    nu: int
    k: int
    K: int

    @property
    def ix(self) -> int:
        return 0

    @property
    def iu(self) -> int:
        return self.ix + (self.N + 1) * self.nx

    @property
    def i_s(self) -> int:
        return self.iu + self.N * self.nu

    @property
    def iz(self) -> int:
        return self.i_s + self.N * self.nu

    @property
    def nvar(self) -> int:
        return self.iz + self.N * self.k * self.K

    def xi(self, t: int) -> int:
        """Column of the first coordinate of x_t."""
        return self.ix + t * self.nx


def _workspace_polygon(problem: CcMilpProblem) -> tuple[np.ndarray, np.ndarray]:
    """The workspace disc's inscribed regular polygon a_f·p ≤ b_f (f < _WORKSPACE_FACES)."""
    wc, wr = problem.workspace_center, problem.workspace_radius
    th = 2.0 * np.pi * (np.arange(_WORKSPACE_FACES) + 0.5) / _WORKSPACE_FACES
    wa = np.stack([np.cos(th), np.sin(th)], axis=1)
    wb = wa @ wc + wr * math.cos(math.pi / _WORKSPACE_FACES)
    return wa, wb


def _add_motion_rows(
    rows: _SparseRows, lay: _Layout, model: LinearGaussianModel, problem: CcMilpProblem
) -> None:
    """Dynamics x_{t+1} − A x_t − B u_t = c, |u| ≤ s and the workspace polygon on the mean."""
    N, nx, nu, iu, i_s = lay.N, lay.nx, lay.nu, lay.iu, lay.i_s
    for t in range(N):
        for i in range(nx):
            e = [(lay.xi(t + 1) + i, 1.0)]
            e += [(lay.xi(t) + j, -model.A[i, j]) for j in range(nx) if model.A[i, j] != 0.0]
            e += [(iu + t * nu + j, -model.B[i, j]) for j in range(nu) if model.B[i, j] != 0.0]
            rows.add(e, model.c[i], model.c[i])
    for t in range(N):
        for j in range(nu):
            rows.add([(i_s + t * nu + j, 1.0), (iu + t * nu + j, -1.0)], 0.0, np.inf)
            rows.add([(i_s + t * nu + j, 1.0), (iu + t * nu + j, 1.0)], 0.0, np.inf)
    wa, wb = _workspace_polygon(problem)
    for t in range(1, N + 1):
        for f in range(_WORKSPACE_FACES):
            coef = wa[f] @ model.C
            rows.add(
                [(lay.xi(t) + j, coef[j]) for j in range(nx) if coef[j] != 0.0], -np.inf, wb[f]
            )


def _add_obstacle_rows(
    rows: _SparseRows,
    lay: _Layout,
    C: np.ndarray,
    normals: np.ndarray,
    offsets: np.ndarray,
    margins: np.ndarray,
    plo: np.ndarray,
    phi: np.ndarray,
) -> None:
    """Obstacle disjunctions a_j·C x_t + M z ≥ b_oj + margin, Σ_j z ≤ K − 1, with the exact
    big-M over the position box [plo, phi]."""
    N, nx, k, K = lay.N, lay.nx, lay.k, lay.K
    for t in range(1, N + 1):
        for o in range(k):
            zs = []
            for j in range(K):
                a = normals[j]
                coef = a @ C
                rhs = offsets[o, j] + margins[t - 1, o, j]
                amin = float(np.sum(np.minimum(a * plo, a * phi)))
                big_m = max(rhs - amin, 0.0) + 1.0
                zcol = lay.iz + ((t - 1) * k + o) * K + j
                zs.append(zcol)
                e = [(lay.xi(t) + q, coef[q]) for q in range(nx) if coef[q] != 0.0]
                rows.add(e + [(zcol, big_m)], rhs, np.inf)
            rows.add([(zc, 1.0) for zc in zs], -np.inf, K - 1)


def _variable_bounds(
    problem: CcMilpProblem, lay: _Layout, C: np.ndarray, plo: np.ndarray, phi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds: fixed start, position box, goal box (± goal_tolerance), terminal rest (double
    integrator), |u| ≤ u_max, s ≥ 0 and binaries in [0, 1]."""
    N, nx, n = lay.N, lay.nx, problem.n
    xi, iu, i_s, iz = lay.xi, lay.iu, lay.i_s, lay.iz
    pos_rows = [C[i] for i in range(n)]
    lb = np.full(lay.nvar, -np.inf)
    ub = np.full(lay.nvar, np.inf)
    x0 = np.zeros(nx)
    x0[:n] = problem.start
    lb[xi(0) : xi(0) + nx] = x0
    ub[xi(0) : xi(0) + nx] = x0
    for t in range(1, N + 1):
        for i, row in enumerate(pos_rows):
            q = int(np.argmax(row))  # C selects coordinates
            lb[xi(t) + q], ub[xi(t) + q] = plo[i], phi[i]
    tol = 0.0 if problem.goal_tolerance is None else float(problem.goal_tolerance)
    for i, row in enumerate(pos_rows):
        q = int(np.argmax(row))
        lb[xi(N) + q] = max(problem.goal[i] - tol, plo[i])
        ub[xi(N) + q] = min(problem.goal[i] + tol, phi[i])
    if problem.model == "double_integrator":  # terminal rest
        lb[xi(N) + n : xi(N) + 2 * n] = 0.0
        ub[xi(N) + n : xi(N) + 2 * n] = 0.0
    if problem.u_max is not None:
        lb[iu:i_s] = -problem.u_max
        ub[iu:i_s] = problem.u_max
    lb[i_s:iz] = 0.0
    lb[iz:] = 0.0
    ub[iz:] = 1.0
    return lb, ub


def _build_and_solve(
    problem: CcMilpProblem,
    model: LinearGaussianModel,
    n_steps: int,
    delta: np.ndarray,
    normals: np.ndarray,
    offsets: np.ndarray,
    pos_std: np.ndarray,
    time_limit: float,
    mip_rel_gap: float,
    presolve: bool,
) -> dict:
    """One MILP solve for a fixed risk allocation δ (N, k). Returns the raw solution."""
    t0 = time.perf_counter()
    k, K = offsets.shape
    lay = _Layout(N=n_steps, nx=model.nx, nu=model.nu, k=k, K=K)
    N, nx, nu, nvar = lay.N, lay.nx, lay.nu, lay.nvar
    rows = _SparseRows()
    _add_motion_rows(rows, lay, model, problem)
    # obstacle disjunctions with exact big-M over the position box (bounds below)
    wc, wr = problem.workspace_center, problem.workspace_radius
    plo, phi = wc - wr, wc + wr
    margins = norm.ppf(1.0 - delta)[:, :, None] * pos_std  # (N, k, K)
    _add_obstacle_rows(rows, lay, model.C, normals, offsets, margins, plo, phi)
    A = rows.matrix(nvar)
    lb, ub = _variable_bounds(problem, lay, model.C, plo, phi)
    cost = np.zeros(nvar)
    cost[lay.i_s : lay.iz] = model.dt
    integrality = np.zeros(nvar, dtype=np.uint8)
    integrality[lay.iz :] = 1
    build = time.perf_counter() - t0

    t1 = time.perf_counter()
    res = milp(
        cost,
        integrality=integrality,
        bounds=Bounds(lb, ub),
        constraints=LinearConstraint(A, np.asarray(rows.lo), np.asarray(rows.hi)),
        # scipy's default presolve is True
        options={
            "time_limit": float(time_limit),
            "mip_rel_gap": float(mip_rel_gap),
            "presolve": bool(presolve),
        },
    )
    seconds = time.perf_counter() - t1
    out = {
        "seconds": seconds,
        "build_seconds": build,
        "status_code": int(res.status),
        "message": str(res.message),
        "x": None if res.x is None else np.asarray(res.x),
        "objective": None if res.x is None else float(res.fun),
        "mip_gap": float(getattr(res, "mip_gap", np.nan) or 0.0),
        "n_variables": nvar,
        "n_binaries": N * k * K,
        "n_constraints": rows.r,
        "margins": margins,
    }
    if res.x is not None:
        x = np.asarray(res.x)
        out["states"] = x[lay.ix : lay.iu].reshape(N + 1, nx)
        out["inputs"] = x[lay.iu : lay.i_s].reshape(N, nu)
    return out


def _achieved(states, C, normals, offsets, pos_std):
    """Best face per (t, o): index, normalized slack, Φ(−slack)."""
    mu = states[1:] @ C.T  # (N, n)
    s = (mu @ normals.T)[:, None, :] - offsets[None, :, :]  # (N, k, K)
    z = s / pos_std
    j = np.argmax(z, axis=2)
    zbest = np.take_along_axis(z, j[..., None], axis=2)[..., 0]
    return j, zbest, norm.sf(zbest)


#: The per-solve fields of :func:`_build_and_solve`'s result kept in ``MilpResult.solve_history``.
_HISTORY_KEYS = (
    "seconds",
    "build_seconds",
    "status_code",
    "message",
    "objective",
    "mip_gap",
    "n_variables",
    "n_binaries",
    "n_constraints",
)


def _face_geometry(
    problem: CcMilpProblem, model: LinearGaussianModel, cov: np.ndarray, N: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Face normals a_j (K, 2), obstacle face offsets b_oj (k, K) of the circumscribing polygons
    and the position standard deviations √(a_jᵀ C Σ_t Cᵀ a_j) broadcast to (N, k, K)."""
    P = np.einsum("ij,tjk,lk->til", model.C, cov, model.C)  # (N+1, n, n)
    normals, _ = circumscribing_polygon(np.zeros(2), 0.0, problem.n_faces)
    offsets = np.stack(
        [circumscribing_polygon(c, r, problem.n_faces)[1] for c, r in problem.obstacles]
    ).reshape(len(problem.obstacles), problem.n_faces)
    k = offsets.shape[0]
    pos_std = np.sqrt(np.einsum("ji,tik,jk->tj", normals, P[1:], normals))  # (N, K)
    pos_std = np.broadcast_to(pos_std[:, None, :], (N, k, problem.n_faces)).copy()
    pos_std = np.maximum(pos_std, 1e-300)
    return normals, offsets, pos_std


def _reallocate_risk(
    delta: np.ndarray, zbest: np.ndarray, rho: np.ndarray, risk_bound: float, alpha: float
) -> np.ndarray | None:
    """One step of iterative risk allocation (Ono & Williams 2008): inactive constraints' risk
    δ ← α δ + (1 − α) ρ (ρ the achieved risk), the freed risk shared equally by the active
    ones. None when all or none are active (nothing to move)."""
    active = zbest <= norm.isf(delta) + 1e-5
    if not active.any() or active.all():
        return None
    new = delta.copy()
    new[~active] = alpha * delta[~active] + (1 - alpha) * rho[~active]
    residual = risk_bound - new.sum()
    new[active] += residual / active.sum()
    return new


def solve_cc_milp(
    problem: CcMilpProblem,
    n_steps: int = 8,
    *,
    risk_allocation: str = "uniform",
    time_limit: float = 120.0,
    mip_rel_gap: float = 1e-4,
    ira_iterations: int = 5,
    ira_alpha: float = 0.7,
    ira_tol: float = 1e-3,
    presolve: bool = True,
) -> MilpResult:
    """Solve the chance-constrained MILP of [6] with ``n_steps`` waypoints after the start.

    Δt = problem.horizon / n_steps. Formulation in the module docstring. ``time_limit`` [s] and
    ``mip_rel_gap`` go to HiGHS (per solve; the iterative allocation does up to ``ira_iterations``
    solves). Raises PlanningError when HiGHS proves infeasibility or finds no plan in time.
    """
    integer("n_steps", n_steps)
    if risk_allocation not in RISK_ALLOCATIONS:
        raise InputError("risk_allocation", f"use one of {RISK_ALLOCATIONS}")
    if not (time_limit > 0):
        raise InputError("time_limit", f"must be positive, got {time_limit}")
    if not (0 < ira_alpha < 1):
        raise InputError("ira_alpha", f"must be in (0, 1), got {ira_alpha}")
    N = int(n_steps)
    dt = problem.horizon_seconds / N
    model = linear_model(problem, dt)
    cov = propagate_covariance(model, N)
    normals, offsets, pos_std = _face_geometry(problem, model, cov, N)
    k = offsets.shape[0]

    delta = np.full((N, k), problem.risk_bound / max(N * k, 1))
    history: list[dict] = []
    best = None
    best_delta = delta
    n_solves = ira_iterations if risk_allocation == "iterative" else 1
    for it in range(n_solves):
        sol = _build_and_solve(
            problem, model, N, delta, normals, offsets, pos_std, time_limit, mip_rel_gap, presolve
        )
        history.append({key: sol[key] for key in _HISTORY_KEYS})
        if sol["x"] is None:
            if best is not None:
                break
            what = "infeasible" if sol["status_code"] == 2 else "no plan found"
            raise PlanningError(
                f"chance-constrained MILP ({N} steps): {what} after {sol['seconds']:.2f} s "
                f"(HiGHS: {sol['message']})",
                condition="chance constraints",
            )
        improved = best is None or sol["objective"] < best["objective"] * (1 - ira_tol)
        if best is None or sol["objective"] <= best["objective"]:
            best, best_delta = sol, delta.copy()
        if it > 0 and not improved:
            break
        if it == n_solves - 1 or k == 0:
            break
        _, zbest, rho = _achieved(sol["states"], model.C, normals, offsets, pos_std)
        new = _reallocate_risk(delta, zbest, rho, problem.risk_bound, ira_alpha)
        if new is None:
            break
        delta = new

    assert best is not None  # the first solve found a plan, or raised PlanningError
    states = best["states"]
    j, zbest, rho = _achieved(states, model.C, normals, offsets, pos_std)
    status = "optimal" if best["status_code"] == 0 else "time_limit"
    return MilpResult(
        problem=problem,
        n_steps=N,
        dt=dt,
        waypoints=states @ model.C.T,
        inputs=best["inputs"],
        states=states,
        times=dt * np.arange(N + 1),
        solve_seconds=float(sum(h["seconds"] for h in history)),
        build_seconds=float(sum(h["build_seconds"] for h in history)),
        status=status,
        objective=float(best["objective"]),
        mip_gap=float(best["mip_gap"]),
        risk_allocation=best_delta,
        margins=norm.ppf(1.0 - best_delta)[:, :, None] * pos_std,
        face_normals=normals,
        face_offsets=offsets,
        position_std=pos_std,
        chosen_faces=j,
        slack=zbest,
        achieved_risk=rho,
        covariances=cov,
        model=model,
        risk_method=risk_allocation,
        solve_history=history,
    )


# ------------------------------------------------------------------------------ open-loop Monte Carlo
@dataclass
class OpenLoopStats:
    """Open-loop execution statistics of a plan (see :func:`open_loop_collision_rate`).

    collisions / collision_rate: runs whose continuous path meets an obstacle (end points, chords
    and Brownian-bridge crossings between sub-steps); collision_se sqrt(p(1−p)/n).
    waypoint_collision_rate: fraction with some waypoint-time position p_t (t = 1..N) inside an
    obstacle (bounded by Δ). face_violation (N, k): frequency of ``a_{j*}ᵀ p_t ≤ b_{o,j*}``;
    predicted (N, k): its exact value Φ(−slack). workspace_exit_rate: runs that leave the workspace
    ball. arrivals: runs that enter the goal ball (radius ``goal_tolerance``) within the horizon
    without a collision before, arrival_time their entry times (:func:`srhc_drake.analysis.studies.montecarlo.
    summary`). final_error_mean: E‖p_N − goal‖. final_mean (n,), final_cov (n, n): sample mean and
    covariance of p_N (exact: μ_N, C Σ_N Cᵀ).
    """

    n_runs: int
    seed: int
    substeps: int
    collision_rate: float
    collision_se: float
    waypoint_collision_rate: float
    waypoint_collision_se: float
    per_obstacle_rate: np.ndarray
    face_violation: np.ndarray
    predicted: np.ndarray
    workspace_exit_rate: float
    final_error_mean: float
    final_mean: np.ndarray
    final_cov: np.ndarray
    seconds: float
    collisions: int = 0
    arrivals: int = 0
    goal_tolerance: float = math.nan
    arrival_time: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return {
            "n_runs": self.n_runs,
            "seed": self.seed,
            "substeps": self.substeps,
            "collisions": self.collisions,
            "collision_rate": self.collision_rate,
            "collision_se": self.collision_se,
            "waypoint_collision_rate": self.waypoint_collision_rate,
            "waypoint_collision_se": self.waypoint_collision_se,
            "per_obstacle_rate": self.per_obstacle_rate.tolist(),
            "workspace_exit_rate": self.workspace_exit_rate,
            "arrivals": self.arrivals,
            "goal_tolerance": self.goal_tolerance,
            "arrival_time": self.arrival_time,
            "final_error_mean": self.final_error_mean,
            "seconds": self.seconds,
        }


def open_loop_collision_rate(
    result: MilpResult,
    n_runs: int = 2000,
    seed: int = 0,
    *,
    substeps: int = 50,
    goal_tolerance: float | None = None,
    first_path: int = 0,
) -> OpenLoopStats:
    """Execute ``result.inputs`` open loop on the SDE and estimate the collision rate.

    Each Δt is split into ``substeps`` exact steps of ``h = Δt / substeps`` of the model of
    :func:`discretize` (``x ← A_h x + B_h u_t + c_h + L_h ξ``, ``L_h L_hᵀ = Q_h``), simulated by
    :func:`srhc_drake.analysis.baselines.linear_gaussian.simulate_linear` with no feedback (K = 0): run i draws ξ
    from the batch engine's stream of path ``first_path + i`` keyed by ``seed``. A run collides
    when a sub-step end point lies in a closed obstacle, the chord between consecutive sub-step
    positions meets one (exact geometry, :mod:`srhc_drake.analysis.baselines.geometry`), or a Brownian-bridge
    crossing is drawn between them (the tracking module's docstring); the run goes on to the end
    of the horizon so that the waypoint and terminal statistics use every run. ``goal_tolerance``
    (default: the problem's, else 0.2) is the radius of the goal ball for the arrival count.
    """
    integer("n_runs", n_runs)
    integer("substeps", substeps)
    t0 = time.perf_counter()
    prob = result.problem
    fine = result.model.refine(result.dt / substeps)
    N = result.n_steps
    tol = goal_tolerance if goal_tolerance is not None else prob.goal_tolerance
    tol = 0.2 if tol is None else float(tol)
    sim = simulate_linear(
        fine,
        result.states[0],
        np.repeat(np.asarray(result.inputs, float), int(substeps), axis=0),
        n_runs=int(n_runs),
        n_steps=N * int(substeps),
        seed=int(seed),
        first_path=int(first_path),
        obstacles=(prob.obstacle_centers, prob.obstacle_radii),
        workspace=(prob.workspace_center, prob.workspace_radius),
        goal=prob.goal,
        goal_tolerance=tol,
        stop_at_goal=False,
        stop_on_collision=False,
        record_steps=int(substeps) * np.arange(1, N + 1),
    )
    from srhc_drake.analysis.studies.montecarlo import summary as _summary

    hit = sim.obstacle_hit
    wp = sim.recorded  # (n_runs, N, n): p_1 .. p_N
    inside = np.sum((wp[:, :, None, :] - prob.obstacle_centers[None, None]) ** 2, axis=3) <= (
        prob.obstacle_radii**2
    )
    wp_hit = inside.any(axis=(1, 2))
    nrm = result.face_normals[result.chosen_faces]  # (N, k, 2)
    off = np.take_along_axis(result.face_offsets[None], result.chosen_faces[..., None], axis=2)[
        ..., 0
    ]
    face_viol = np.mean(np.einsum("tki,rti->rtk", nrm, wp) <= off[None], axis=0)
    coll = hit.any(axis=1)
    rate = float(coll.mean())
    wrate = float(wp_hit.mean())
    arrived = np.isfinite(sim.t_goal) & ~(coll & (sim.t_collision <= sim.t_goal))
    p = sim.x_end @ fine.C.T
    return OpenLoopStats(
        n_runs=int(n_runs),
        seed=int(seed),
        substeps=int(substeps),
        collision_rate=rate,
        collision_se=math.sqrt(rate * (1 - rate) / n_runs),
        waypoint_collision_rate=wrate,
        waypoint_collision_se=math.sqrt(wrate * (1 - wrate) / n_runs),
        per_obstacle_rate=hit.mean(axis=0),
        face_violation=face_viol,
        predicted=result.achieved_risk.copy(),
        workspace_exit_rate=float(sim.workspace_exit.mean()),
        final_error_mean=float(np.mean(np.linalg.norm(p - prob.goal, axis=1))),
        final_mean=p.mean(axis=0),
        final_cov=np.cov(p, rowvar=False).reshape(p.shape[1], p.shape[1]),
        seconds=time.perf_counter() - t0,
        collisions=int(coll.sum()),
        arrivals=int(arrived.sum()),
        goal_tolerance=tol,
        arrival_time=_summary(np.where(arrived, sim.t_goal, np.nan)),
    )
