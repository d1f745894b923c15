"""Numerical exit problem on a 2-D annulus with a general drift and diffusion.

What is computed
----------------
For the uncontrolled process ``dζ = b(ζ) dt + σ(ζ) dW`` in the annulus
``D = {ε < ‖x − c‖ < R} ⊂ R²`` this module computes the probability of leaving ``D`` through the
inner sphere,

    g(x) = P^x[ζ(τ_D) ∈ {‖x − c‖ = ε}],

as the solution of the Dirichlet problem of the paper, eq. (3) with the data of eq. (10)/(12):

    L g = b·∇g + ½ Σ_ik a_ik ∂²g/∂x_i∂x_k = 0   in D,        a = σσᵀ   (paper eq. (2)),
    g = 1 on ‖x − c‖ = ε,                       g = 0 on ‖x − c‖ = R,

and from it the exit-time optimal control of the paper's eq. (11), ``u = −a∇I = a ∇log g``, which
the controller evaluates in real time. When ``b = 0`` and ``σ = s·I`` the solution is the harmonic
``g = log(R/r) / log(R/ε)`` of ``srhc_drake.exitlaw.closed_form``; this module exists for the cases
without a closed form (docs/mathematics.md, "General drift and diffusion").

Discretisation
--------------
*Grid.* Polar coordinates ``x = c + r (cos θ, sin θ)`` with ``θ`` periodic on ``n_theta`` uniform
nodes and a graded radial coordinate ``ξ ∈ [0, 1]`` on ``n_r`` uniform nodes (both spheres are grid
lines). With ``t = log(r/ε) / log(R/ε)`` (log-spacing) the map is

    ξ(t) = t + κ sin(2πt) / (2π),     0 ≤ κ < 1  (``grading``, default 0.3),

so ``dξ/dt = 1 + κ cos 2πt`` is largest at both spheres: the radial spacing is log-graded and,
relative to plain log-spacing, a further factor ``(1 − κ)/(1 + κ)`` finer at both boundaries than in
the middle. ``ξ(r)`` is explicit, so the evaluator needs no root finding.

*Operator.* With the polar frame ``e_r, e_θ``, ``A = Qᵀ a Q`` and ``B = Qᵀ b`` (``Q = [e_r e_θ]``),
the Hessian in the polar frame is ``H_rr = g_rr``, ``H_rθ = g_rθ/r − g_θ/r²``,
``H_θθ = g_r/r + g_θθ/r²``, so ``L g = B_r g_r + B_θ g_θ/r + ½(A_rr H_rr + 2A_rθ H_rθ + A_θθ H_θθ)``.
With ``p = dξ/dr`` and ``p₂ = d²ξ/dr²`` (``g_r = p g_ξ``, ``g_rr = p² g_ξξ + p₂ g_ξ``) it reads

    L g = ½A_rr p² g_ξξ + (A_rθ p / r) g_ξθ + (A_θθ / (2r²)) g_θθ
          + (B_r p + ½A_rr p₂ + ½A_θθ p / r) g_ξ + (B_θ / r − A_rθ / r²) g_θ,

the full operator including the mixed derivative of a general ``a(x)``. All derivatives are
second-order central differences on the uniform ``(ξ, θ)`` grid (9-point stencil), so the scheme is
second-order accurate, ``O(h_ξ² + h_θ²)``; the sparse system is solved with
``scipy.sparse.linalg.spsolve`` (SuperLU). Central differences of the first-order terms are free of
oscillations when the cell Péclet numbers ``|c_ξ| h_ξ / c_ξξ`` and ``|c_θ| h_θ / c_θθ`` are below 2;
the largest is reported as ``NumericalExitSolution.max_cell_peclet`` and a ``RuntimeWarning`` is
issued above 2 (refine the grid). A discrete solution that is not positive inside ``D`` is rejected.

What is interpolated, and why
-----------------------------
The control ``u = a ∇g / g`` blows up like ``1/(R − r)`` at the outer sphere, where ``g`` vanishes
linearly; interpolating ``g`` and dividing would destroy the relative accuracy of ``∇log g`` near
``R``. We factor the known singular behaviour out and tabulate the smooth, strictly positive
(Hopf's lemma) function

    q(x) = g(x) / (R − r),          ℓ = log q,

so that ``log g = ℓ + log(R − r)`` and ``∇log g = ∇ℓ − e_r / (R − r)`` — the singular term is
exact and only the smooth ``ℓ`` is interpolated. Nodal ``q`` is ``g/(R − r)`` inside, ``1/(R − ε)``
on the inner sphere and ``−∂g/∂r`` (second-order one-sided difference) on the outer one. ``ℓ`` is
interpolated by the tensor-product cubic spline in ``(ξ, θ)`` (not-a-knot in ``ξ``, periodic in
``θ``), stored as one bicubic patch per cell, so ``ℓ`` is ``C²`` and its gradient is the exact
derivative of the interpolant (interpolation error ``O(h⁴)``, below the ``O(h²)`` of the PDE
solution). Then ``g = e^ℓ (R − r)`` and ``∇g = e^ℓ((R − r)∇ℓ − e_r)``.

*Inside the ε-ball* (an integrator step may overshoot the switching sphere) ``ℓ`` is continued by its
first-order Taylor expansion along the ray, ``ℓ(r, θ) = ℓ(ε, θ) + (r − ε) ∂_rℓ(ε, θ)``, which is
``C¹`` across ``r = ε``; the returned gradient is the exact gradient of this continuation. It is meant
for overshoots ``r ≥ ε/2``; for ``r < ε/2`` the continuation is frozen at ``r = ε/2`` along the ray
(values and polar gradient components of radius ``ε/2``), so everything stays bounded up to the
centre (where ``θ = 0`` is used). The factor ``log(R − r)`` always uses the true ``r``, so ``g`` may
slightly exceed 1 there, like the harmonic continuation of the closed form.

*Outside* (``r ≥ R``) ``g = 0`` and ``log g = −∞``; the Python methods raise ``InputError`` (``x``)
for ``log_g``, ``grad_log_g`` and ``control`` there and for ``g``, ``grad_g`` beyond ``R``; the
numba kernels return ``−inf`` and write ``nan`` (they never raise).

*Diffusion in the controller.* ``u = a(x)∇log g`` needs ``a(x)``. A constant ``σ`` is packed into the
kernel arguments. A state-dependent ``σ(x)`` is tabulated: ``a₁₁, a₁₂, a₂₂`` at the grid nodes are
interpolated with the same bicubic splines (radius clamped to ``[ε, R]``), so the numba kernel and
the Python methods support it too and agree exactly; ``NumericalExitSolution.diffusion(x)`` returns
this ``a``. The exact ``σ`` callable is kept as ``solution.sigma`` for callers who need it.

Accuracy (measured, ``tests/test_numerical_exit.py``)
-----------------------------------------------------
``b = 0, σ = I``, ``ε = 0.1, R = 1``: max |g − log(R/r)/log(R/ε)| = 9.7e-4 (17 x 16 grid),
2.4e-4 (33 x 32), 5.9e-5 (65 x 64), at the nodes and for the interpolant alike; max relative error
of ∇log g 2.9e-3 (33 x 32), 7e-4 (65 x 64), not growing at the outer sphere. (With ``grading = 0``
the harmonic g is linear in ξ and is reproduced to round-off.) Radial drift ``β(x − c)/r²`` and a
state-dependent diffusion, both with closed forms, and manufactured non-radial solutions with an
anisotropic ``a`` (mixed derivative) and a constant drift converge at second order (error ratio ≈ 4
per halving of the cells). Hitting frequencies of a bridge-corrected Euler–Maruyama Monte Carlo with
a constant drift, and with an anisotropic σ plus drift, agree with g within 1.3 standard errors.

Evaluation at a point (the numba kernels, callable from other numba code):
:mod:`srhc_drake.exitlaw.numerical_kernels`.

References
----------
The paper (Shah, Pahlajani, Lacock and Tanner, *Stochastic receding horizon control for robots
with probabilistic state constraints*), Section III (eq. (2), (3)) and Section IV (eq. (10)–(12));
B. Øksendal, *Stochastic Differential Equations*, Ch. 9 (Dirichlet problem and exit distributions);
W. H. Fleming, "Exit probabilities and optimal stochastic control", Appl. Math. Optim. 4 (1978);
R. J. LeVeque, *Finite Difference Methods for ODEs and PDEs*, SIAM 2007, Ch. 2–3 (central
differences, 9-point stencils, second-order convergence); C. de Boor, *A Practical Guide to
Splines* (tensor-product cubic splines).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.interpolate import CubicSpline

from srhc_drake.core.checks import finite
from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw.numerical_kernels import (
    N_PARAMS,
    P_A11,
    P_A12,
    P_A22,
    P_ACONST,
    P_CX,
    P_CY,
    P_EPS,
    P_HTH,
    P_HXI,
    P_INVD,
    P_KAPPA,
    P_LOGEPS,
    P_R,
    TWO_PI,
    batch_eval,
    point_eval,
)
from srhc_drake.exitlaw.time_penalty import check_time_penalty

__all__ = [
    "NumericalExitSolution",
    "solve_annulus_exit_problem",
    "DEFAULT_N_R",
    "DEFAULT_N_THETA",
    "DEFAULT_GRADING",
]


DEFAULT_N_R = 65
DEFAULT_N_THETA = 128
DEFAULT_GRADING = 0.3


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------


def _check_center(center: npt.ArrayLike) -> np.ndarray:
    try:
        c = np.asarray(center, dtype=float)
    except (TypeError, ValueError):
        raise InputError("center", f"must be a 2-vector of numbers, got {center!r}") from None
    if c.shape != (2,):
        raise InputError("center", f"must have shape (2,), got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise InputError("center", f"must be finite, got {c.tolist()}")
    return c


def _check_radii(eps: float, R: float) -> tuple[float, float]:
    e = finite("eps", eps)
    r = finite("R", R)
    if e <= 0.0:
        raise InputError("eps", f"must be positive, got {e}")
    if r <= e:
        raise InputError("R", f"must exceed eps = {e}, got {r}")
    return e, r


def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(name, f"must be an integer, got {value!r}")
    if value < minimum:
        raise InputError(name, f"must be at least {minimum}, got {value}")
    return int(value)


def _check_grading(grading: float) -> float:
    k = finite("grading", grading)
    if not 0.0 <= k < 1.0:
        raise InputError("grading", f"must lie in [0, 1), got {k}")
    return k


def _drift_values(
    drift: Callable[[np.ndarray], np.ndarray] | np.ndarray | None, X: np.ndarray
) -> np.ndarray:
    """b at the points X (N, 2): drift may be None (b = 0), a constant 2-vector or b(X) -> (N, 2)."""
    if drift is None:
        return np.zeros_like(X)
    if callable(drift):
        try:
            B = np.asarray(drift(X), dtype=float)
        except InputError:
            raise
        except Exception as exc:  # the user's callable failed on the grid
            raise InputError("drift", f"b(X) failed on an (N, 2) array: {exc}") from exc
        if B.shape != X.shape:
            raise InputError("drift", f"b(X) must return shape {X.shape}, got {B.shape}")
    else:
        try:
            b = np.asarray(drift, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                "drift", f"must be None, a 2-vector or a callable, got {drift!r}"
            ) from None
        if b.shape != (2,):
            raise InputError("drift", f"a constant drift must have shape (2,), got {b.shape}")
        B = np.broadcast_to(b, X.shape).copy()
    if not np.all(np.isfinite(B)):
        raise InputError("drift", "b(x) must be finite on the annulus")
    return B


def _sigma_spec(sigma):
    """Returns (constant a (2, 2) or None, callable or None, constant σ or None)."""
    if callable(sigma):
        return None, sigma, None
    try:
        S = np.asarray(sigma, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            "sigma", f"must be a number, a (2, m) matrix or a callable, got {sigma!r}"
        ) from None
    if S.ndim == 0:
        S = float(S) * np.eye(2)
    if S.ndim != 2 or S.shape[0] != 2 or S.shape[1] < 1:
        raise InputError("sigma", f"a constant sigma must have shape (2, m), got {S.shape}")
    if not np.all(np.isfinite(S)):
        raise InputError("sigma", "must be finite")
    return S @ S.T, None, S


def _diffusion_values(sigma_fn: Callable[[np.ndarray], np.ndarray], X: np.ndarray) -> np.ndarray:
    try:
        S = np.asarray(sigma_fn(X), dtype=float)
    except InputError:
        raise
    except Exception as exc:
        raise InputError("sigma", f"sigma(X) failed on an (N, 2) array: {exc}") from exc
    if S.ndim != 3 or S.shape[0] != X.shape[0] or S.shape[1] != 2 or S.shape[2] < 1:
        raise InputError("sigma", f"sigma(X) must return shape (N, 2, m), got {S.shape}")
    if not np.all(np.isfinite(S)):
        raise InputError("sigma", "sigma(x) must be finite on the annulus")
    return np.einsum("nik,njk->nij", S, S)


def _check_positive_definite(A: np.ndarray) -> None:
    """A (N, 2, 2) symmetric: smallest eigenvalue must be positive (relative to the trace)."""
    a11, a12, a22 = A[:, 0, 0], 0.5 * (A[:, 0, 1] + A[:, 1, 0]), A[:, 1, 1]
    half_tr = 0.5 * (a11 + a22)
    lam_min = half_tr - np.hypot(0.5 * (a11 - a22), a12)
    bad = ~(lam_min > 1e-12 * np.maximum(np.abs(half_tr), 1e-300))
    if np.any(bad):
        k = int(np.argmax(bad))
        raise InputError(
            "sigma",
            f"a = sigma sigma^T must be positive definite on the annulus; smallest eigenvalue "
            f"{lam_min[k]:.3g} at a grid node",
        )


# --------------------------------------------------------------------------------------------
# grid, assembly, solve
# --------------------------------------------------------------------------------------------


def _t_of_xi(xi: np.ndarray, kappa: float) -> np.ndarray:
    """Inverse of ξ(t) = t + κ sin(2πt)/(2π) by Newton's method (ξ' ≥ 1 − κ > 0)."""
    t = xi.copy()
    for _ in range(60):
        w = TWO_PI * t
        f = t + kappa * np.sin(w) / TWO_PI - xi
        t = t - f / (1.0 + kappa * np.cos(w))
        if np.max(np.abs(f)) < 1e-15:
            break
    t[0], t[-1] = 0.0, 1.0
    return t


@dataclass
class _Grid:
    eps: float
    R: float
    kappa: float
    n_r: int
    n_theta: int
    xi: np.ndarray = field(init=False)
    theta: np.ndarray = field(init=False)
    r: np.ndarray = field(init=False)
    p: np.ndarray = field(init=False)  # dξ/dr at the radial nodes
    p2: np.ndarray = field(init=False)  # d²ξ/dr²

    def __post_init__(self):
        self.xi = np.linspace(0.0, 1.0, self.n_r)
        self.theta = TWO_PI * np.arange(self.n_theta) / self.n_theta
        t = _t_of_xi(self.xi, self.kappa)
        delta = math.log(self.R / self.eps)
        self.r = self.eps * np.exp(delta * t)
        self.r[0], self.r[-1] = self.eps, self.R
        w = TWO_PI * t
        xt = 1.0 + self.kappa * np.cos(w)
        xtt = -TWO_PI * self.kappa * np.sin(w)
        tr = 1.0 / (self.r * delta)
        trr = -1.0 / (self.r**2 * delta)
        self.p = xt * tr
        self.p2 = xtt * tr**2 + xt * trr

    @property
    def h_xi(self) -> float:
        return 1.0 / (self.n_r - 1)

    @property
    def h_theta(self) -> float:
        return TWO_PI / self.n_theta

    def points(self, center: np.ndarray) -> np.ndarray:
        """Cartesian nodes, shape (n_r, n_theta, 2)."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        return center + np.stack(
            [self.r[:, None] * c[None, :], self.r[:, None] * s[None, :]], axis=-1
        )


def _coefficients(
    grid: _Grid, B: np.ndarray, A: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients of g_ξξ, g_ξθ, g_θθ, g_ξ, g_θ at all nodes (see module docstring)."""
    c, s = np.cos(grid.theta)[None, :], np.sin(grid.theta)[None, :]
    a11, a12, a22 = A[..., 0, 0], 0.5 * (A[..., 0, 1] + A[..., 1, 0]), A[..., 1, 1]
    A_rr = a11 * c * c + 2 * a12 * c * s + a22 * s * s
    A_rt = (a22 - a11) * c * s + a12 * (c * c - s * s)
    A_tt = a11 * s * s - 2 * a12 * c * s + a22 * c * c
    B_r = B[..., 0] * c + B[..., 1] * s
    B_t = -B[..., 0] * s + B[..., 1] * c
    r = grid.r[:, None]
    p = grid.p[:, None]
    p2 = grid.p2[:, None]
    c_xx = 0.5 * A_rr * p * p
    c_xt = A_rt * p / r
    c_tt = 0.5 * A_tt / (r * r)
    c_x = B_r * p + 0.5 * A_rr * p2 + 0.5 * A_tt * p / r
    c_t = B_t / r - A_rt / (r * r)
    return c_xx, c_xt, c_tt, c_x, c_t


def _assemble_and_solve(
    grid: _Grid,
    coeffs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    inner: np.ndarray,
    outer: np.ndarray,
    q: float = 0.0,
) -> tuple[np.ndarray, float]:
    """Solve the 9-point discretisation of (L − q) g = 0 with g = inner at ξ=0, g = outer at ξ=1
    (q ≥ 0, the time penalty: −q on the diagonal).

    Returns the nodal solution (n_r, n_theta) and the largest cell Péclet number.
    """
    c_xx, c_xt, c_tt, c_x, c_t = (cf[1:-1] for cf in coeffs)
    nr, nt = grid.n_r, grid.n_theta
    h, k = grid.h_xi, grid.h_theta
    ni = nr - 2
    I, J = np.meshgrid(np.arange(1, nr - 1), np.arange(nt), indexing="ij")
    row = ((I - 1) * nt + J).ravel()
    w_c = -2 * c_xx / h**2 - 2 * c_tt / k**2
    if q > 0:
        w_c = w_c - q
    w_ip = c_xx / h**2 + c_x / (2 * h)
    w_im = c_xx / h**2 - c_x / (2 * h)
    w_jp = c_tt / k**2 + c_t / (2 * k)
    w_jm = c_tt / k**2 - c_t / (2 * k)
    w_x = c_xt / (4 * h * k)
    stencil = [
        (0, 0, w_c),
        (1, 0, w_ip),
        (-1, 0, w_im),
        (0, 1, w_jp),
        (0, -1, w_jm),
        (1, 1, w_x),
        (-1, -1, w_x),
        (1, -1, -w_x),
        (-1, 1, -w_x),
    ]
    rows, cols, vals = [], [], []
    rhs = np.zeros(ni * nt)
    for di, dj, w in stencil:
        Ii = I + di
        Jj = (J + dj) % nt
        wf = w.ravel()
        Iif = Ii.ravel()
        Jjf = Jj.ravel()
        interior = (Iif >= 1) & (Iif <= nr - 2)
        rows.append(row[interior])
        cols.append((Iif[interior] - 1) * nt + Jjf[interior])
        vals.append(wf[interior])
        at_in = Iif == 0
        at_out = Iif == nr - 1
        np.subtract.at(rhs, row[at_in], wf[at_in] * inner[Jjf[at_in]])
        np.subtract.at(rhs, row[at_out], wf[at_out] * outer[Jjf[at_out]])
    M = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(ni * nt,) * 2
    )
    sol = spla.spsolve(M, rhs)
    G = np.empty((nr, nt))
    G[0] = inner
    G[-1] = outer
    G[1:-1] = sol.reshape(ni, nt)
    with np.errstate(divide="ignore", invalid="ignore"):
        pe_x = np.abs(c_x) * h / c_xx
        pe_t = np.abs(c_t) * k / c_tt
    peclet = float(max(np.max(pe_x), np.max(pe_t)))
    return G, peclet


def _prepare(center, eps, R, drift, sigma, n_r, n_theta, grading):
    c = _check_center(center)
    eps, R = _check_radii(eps, R)
    n_r = _check_int("n_r", n_r, 5)
    n_theta = _check_int("n_theta", n_theta, 8)
    kappa = _check_grading(grading)
    if drift is not None and not callable(drift):
        _drift_values(drift, np.zeros((1, 2)))  # validates shape early
    a_const, sigma_fn, sigma_const = _sigma_spec(sigma)
    grid = _Grid(eps, R, kappa, n_r, n_theta)
    X = grid.points(c).reshape(-1, 2)
    B = _drift_values(drift, X).reshape(n_r, n_theta, 2)
    if a_const is not None:
        A = np.broadcast_to(a_const, (n_r * n_theta, 2, 2))
        _check_positive_definite(a_const[None])
    else:
        A = _diffusion_values(sigma_fn, X)
        _check_positive_definite(A)
    A = np.ascontiguousarray(A).reshape(n_r, n_theta, 2, 2)
    return c, eps, R, grid, B, A, a_const, sigma_fn, sigma_const


def _solve_dirichlet(
    center, eps, R, drift, sigma, inner, outer, *, n_r, n_theta, grading, time_penalty=0.0
):
    """General Dirichlet data (arrays of shape (n_theta,) on the grid's θ nodes) — for tests.

    Returns (grid, nodal solution (n_r, n_theta), max cell Péclet number).
    """
    c, eps, R, grid, B, A, *_ = _prepare(center, eps, R, drift, sigma, n_r, n_theta, grading)
    coeffs = _coefficients(grid, B, A)
    G, pe = _assemble_and_solve(
        grid,
        coeffs,
        np.asarray(inner, dtype=float),
        np.asarray(outer, dtype=float),
        check_time_penalty(time_penalty, "time_penalty"),
    )
    return grid, G, pe


# --------------------------------------------------------------------------------------------
# interpolation tables
# --------------------------------------------------------------------------------------------

_HERMITE = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [-3, 3, -2, -1], [2, -2, 1, 1]])


def _bicubic_coefficients(F: np.ndarray, grid: _Grid) -> np.ndarray:
    """Tensor cubic spline of nodal F (n_r, n_theta) as bicubic patches (n_r-1, n_theta, 4, 4).

    Not-a-knot in ξ, periodic in θ; patch (i, j) is ``Σ c_ab u^a v^b`` with ``u = ξ/h_ξ − i``,
    ``v = θ/h_θ − j``.
    """
    h, k = grid.h_xi, grid.h_theta
    nt = grid.n_theta
    Fx = CubicSpline(grid.xi, F, axis=0, bc_type="not-a-knot")(grid.xi, 1)
    th_ext = np.append(grid.theta, TWO_PI)

    def d_theta(Z):
        Z_ext = np.concatenate([Z, Z[:, :1]], axis=1)
        return CubicSpline(th_ext, Z_ext, axis=1, bc_type="periodic")(grid.theta, 1)

    Fy = d_theta(F)
    Fxy = d_theta(Fx)
    jp = (np.arange(nt) + 1) % nt

    def corners(Z):
        # (cells_i, cells_j, 2 (u=0/1), 2 (v=0/1))
        z00, z01 = Z[:-1, :], Z[:-1, jp]
        z10, z11 = Z[1:, :], Z[1:, jp]
        return np.stack([np.stack([z00, z01], -1), np.stack([z10, z11], -1)], -2)

    f, fu, fv, fuv = corners(F), corners(Fx) * h, corners(Fy) * k, corners(Fxy) * h * k
    Fm = np.empty(f.shape[:2] + (4, 4))
    Fm[..., :2, :2] = f
    Fm[..., :2, 2:] = fv
    Fm[..., 2:, :2] = fu
    Fm[..., 2:, 2:] = fuv
    return np.ascontiguousarray(np.einsum("ab,ijbc,dc->ijad", _HERMITE, Fm, _HERMITE))


# --------------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------------


class NumericalExitSolution:
    """Tabulated solution of the annulus exit problem (see module docstring).

    Methods ``g``, ``grad_g``, ``log_g``, ``grad_log_g``, ``control`` and ``diffusion`` take one
    point (shape (2,)) or a batch (shape (N, 2)). Attributes: ``center``, ``eps``, ``R``,
    ``n_r``, ``n_theta``, ``grading``, ``r_nodes``, ``theta_nodes``, ``g_nodes`` (nodal solution),
    ``max_cell_peclet``, ``solve_seconds``, ``drift``, ``sigma`` (as given), ``a_constant``
    ((2, 2) or None), ``time_penalty`` (q of ``(L − q) ψ = 0``; 0 for the exit probability).
    """

    def __init__(
        self,
        *,
        center: np.ndarray,
        grid: _Grid,
        G: np.ndarray,
        ell_coef: np.ndarray,
        a_coef: np.ndarray,
        a_constant: np.ndarray | None,
        drift: Callable[[np.ndarray], np.ndarray] | np.ndarray | None,
        sigma: npt.ArrayLike | Callable[[np.ndarray], np.ndarray],
        peclet: float,
        solve_seconds: float,
    ):
        self.center = center
        self.eps = grid.eps
        self.R = grid.R
        self.n_r = grid.n_r
        self.n_theta = grid.n_theta
        self.grading = grid.kappa
        self.r_nodes = grid.r
        self.theta_nodes = grid.theta
        self.g_nodes = G
        self.max_cell_peclet = peclet
        self.solve_seconds = solve_seconds
        self.drift = drift
        self.sigma = sigma
        self.a_constant = a_constant
        params = np.zeros(N_PARAMS)
        params[P_CX], params[P_CY] = center
        params[P_EPS], params[P_R] = grid.eps, grid.R
        params[P_LOGEPS] = math.log(grid.eps)
        params[P_INVD] = 1.0 / math.log(grid.R / grid.eps)
        params[P_KAPPA] = grid.kappa
        params[P_HXI], params[P_HTH] = grid.h_xi, grid.h_theta
        if a_constant is not None:
            params[P_ACONST] = 1.0
            params[P_A11] = a_constant[0, 0]
            params[P_A12] = 0.5 * (a_constant[0, 1] + a_constant[1, 0])
            params[P_A22] = a_constant[1, 1]
        self._params = params
        self._ell = ell_coef
        self._a = a_coef
        self.time_penalty = 0.0

    def __repr__(self) -> str:
        return (
            f"NumericalExitSolution(center={self.center.tolist()}, eps={self.eps}, R={self.R}, "
            f"n_r={self.n_r}, n_theta={self.n_theta})"
        )

    def kernel_args(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(params, ell_coef, a_coef)`` for ``numerical_control_kernel(x, *args, u_out)``.

        ``params`` (13,) holds the centre, radii, radial map, cell sizes and the constant ``a``
        (with a flag); ``ell_coef`` (n_r−1, n_theta, 4, 4) the bicubic patches of ℓ = log(g/(R−r));
        ``a_coef`` (3, n_r−1, n_theta, 4, 4) those of a₁₁, a₁₂, a₂₂ for a state-dependent σ
        (a (3, 1, 1, 4, 4) zero placeholder when σ is constant).
        """
        return self._params, self._ell, self._a

    # -- argument handling ------------------------------------------------------------------
    def _points(self, x: npt.ArrayLike, open_outer: bool) -> tuple[np.ndarray, bool]:
        if type(x) is np.ndarray and x.dtype == np.float64:
            X = x
        else:
            try:
                X = np.asarray(x, dtype=float)
            except (TypeError, ValueError):
                raise InputError("x", f"must be an array of numbers, got {x!r}") from None
        if X.shape == (2,):
            return X, True
        if X.ndim != 2 or X.shape[1] != 2:
            raise InputError("x", f"must have shape (2,) or (N, 2), got {X.shape}")
        if not np.all(np.isfinite(X)):
            raise InputError("x", "must be finite")
        r = np.hypot(X[:, 0] - self.center[0], X[:, 1] - self.center[1])
        self._check_r(r, open_outer)
        return np.ascontiguousarray(X), False

    def _check_r(self, r: np.ndarray, open_outer: bool) -> None:
        if open_outer:
            if np.any(r >= self.R):
                raise InputError(
                    "x", f"lies on or outside the outer sphere: ‖x − center‖ ≥ R = {self.R}"
                )
        elif np.any(r > self.R):
            raise InputError("x", f"lies outside the domain: ‖x − center‖ > R = {self.R}")

    def _single(self, X: np.ndarray, what: int, open_outer: bool) -> np.ndarray:
        res = np.empty(2)
        r = point_eval(X, self._params, self._ell, self._a, what, res)
        if not (r < self.R if open_outer else r <= self.R):
            if r != r:
                raise InputError("x", "must be finite")
            self._check_r(np.array([r]), open_outer)
        return res

    def _batch(self, X: np.ndarray, with_a: bool = False) -> np.ndarray:
        res = np.empty((X.shape[0], 9 if with_a else 6))
        batch_eval(X, self._params, self._ell, self._a, with_a, res)
        return res

    # -- evaluation -------------------------------------------------------------------------
    def g(self, x: npt.ArrayLike) -> float | np.ndarray:
        """g(x) = P^x[exit through the inner sphere] = e^ℓ (R − r); float or (N,)."""
        X, single = self._points(x, open_outer=False)
        if single:
            return float(self._single(X, 0, False)[0])
        res = self._batch(X)
        return np.exp(res[:, 0]) * (self.R - res[:, 3])

    def grad_g(self, x: npt.ArrayLike) -> np.ndarray:
        """∇g(x) = e^ℓ((R − r)∇ℓ − e_r); shape (2,) or (N, 2)."""
        X, single = self._points(x, open_outer=False)
        if single:
            return self._single(X, 1, False)
        res = self._batch(X)
        q = np.exp(res[:, 0])[:, None]
        return q * ((self.R - res[:, 3])[:, None] * res[:, 1:3] - res[:, 4:6])

    def log_g(self, x: npt.ArrayLike) -> float | np.ndarray:
        """log g(x) = ℓ + log(R − r) = −I(x); float or (N,). Requires ‖x − c‖ < R."""
        X, single = self._points(x, open_outer=True)
        if single:
            return float(self._single(X, 2, True)[0])
        res = self._batch(X)
        return res[:, 0] + np.log(self.R - res[:, 3])

    def grad_log_g(self, x: npt.ArrayLike) -> np.ndarray:
        """∇log g(x) = ∇ℓ − e_r/(R − r); shape (2,) or (N, 2). Requires ‖x − c‖ < R."""
        X, single = self._points(x, open_outer=True)
        if single:
            return self._single(X, 3, True)
        res = self._batch(X)
        return res[:, 1:3] - res[:, 4:6] / (self.R - res[:, 3])[:, None]

    def control(self, x: npt.ArrayLike) -> np.ndarray:
        """u(x) = a(x)∇log g(x) (paper eq. (11)); shape (2,) or (N, 2). Requires ‖x − c‖ < R.

        ``a`` is the packed constant or, for a state-dependent σ, its bicubic table (as in the
        numba kernel, so both agree exactly).
        """
        X, single = self._points(x, open_outer=True)
        if single:
            return self._single(X, 4, True)
        res = self._batch(X, with_a=True)
        gl = res[:, 1:3] - res[:, 4:6] / (self.R - res[:, 3])[:, None]
        return np.stack(
            [
                res[:, 6] * gl[:, 0] + res[:, 7] * gl[:, 1],
                res[:, 7] * gl[:, 0] + res[:, 8] * gl[:, 1],
            ],
            axis=1,
        )

    def diffusion(self, x: npt.ArrayLike) -> np.ndarray:
        """a(x) used by ``control``: shape (2, 2) or (N, 2, 2)."""
        X, single = self._points(x, open_outer=False)
        res = self._batch(X[None] if single else X, with_a=True)
        a = np.empty((res.shape[0], 2, 2))
        a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1] = res[:, 6], res[:, 7], res[:, 7], res[:, 8]
        return a[0] if single else a


def solve_annulus_exit_problem(
    center: npt.ArrayLike,
    eps: float,
    R: float,
    drift: Callable[[np.ndarray], np.ndarray] | np.ndarray | None,
    sigma: npt.ArrayLike | Callable[[np.ndarray], np.ndarray],
    *,
    n_r: int = DEFAULT_N_R,
    n_theta: int = DEFAULT_N_THETA,
    grading: float = DEFAULT_GRADING,
    time_penalty: float = 0.0,
) -> NumericalExitSolution:
    """Solve ``L g = 0`` in ``{ε < ‖x − center‖ < R}``, ``g = 1`` at ``ε``, ``g = 0`` at ``R``.

    ``g(x)`` is the probability that ``dζ = b dt + σ dW`` started at ``x`` leaves the annulus
    through the inner sphere (paper eq. (3), (10), (12)); second-order finite differences on a
    graded polar grid (module docstring). With a time penalty ``q`` = ``time_penalty`` > 0 it
    solves ``(L − q) ψ = 0`` with the same data: ``ψ(x) = E^x[e^(−qτ) 1{inner exit}]``, and the law
    ``u = a ∇log ψ`` minimises ``E[∫ (q + ½ uᵀa⁻¹u) dt]`` (docs/time_penalty.md); the factor
    ``ψ/(R − r)`` stays smooth and positive, so the tables and kernels are unchanged.

    Parameters
    ----------
    center : (2,) centre ``x_i`` of the annulus.
    eps, R : radii, ``0 < eps < R``.
    drift : ``b(X) -> (N, 2)`` vectorized over ``X`` of shape (N, 2), a constant (2,) vector, or
        ``None`` for ``b = 0``.
    sigma : a number ``s`` (``σ = s·I``), a constant (2, m) matrix, or a callable
        ``σ(X) -> (N, 2, m)``; ``a = σσᵀ`` must be positive definite on the grid.
    n_r, n_theta : radial nodes (both spheres included, ≥ 5) and angular nodes (≥ 8).
    grading : κ in ``[0, 1)`` of the radial map (0: plain log-spacing).

    Raises
    ------
    InputError
        naming the argument, for invalid input, or ``n_r`` when the grid is too coarse for the
        drift (discrete solution not positive).
    """
    t0 = time.perf_counter()
    c, eps, R, grid, B, A, a_const, sigma_fn, _ = _prepare(
        center, eps, R, drift, sigma, n_r, n_theta, grading
    )
    coeffs = _coefficients(grid, B, A)
    nt = grid.n_theta
    q = check_time_penalty(time_penalty, "time_penalty")
    G, peclet = _assemble_and_solve(grid, coeffs, np.ones(nt), np.zeros(nt), q)
    if not np.all(np.isfinite(G)):
        raise InputError("n_r", "the discrete system is singular or ill-conditioned")
    if peclet > 2.0:
        warnings.warn(
            f"largest cell Péclet number {peclet:.3g} > 2: central differences may oscillate; "
            "refine the grid (n_r, n_theta)",
            RuntimeWarning,
            stacklevel=2,
        )
    interior = G[1:-1]
    # The exact g lies in (0, 1); a discrete maximum-principle violation beyond round-off means
    # the grid does not resolve the drift (oscillating central differences).
    if np.any(interior <= 0.0) or np.any(interior > 1.0 + 1e-9):
        raise InputError(
            "n_r",
            f"grid ({grid.n_r} x {grid.n_theta}) too coarse for the drift: the discrete solution "
            f"leaves (0, 1) (min {interior.min():.3g}, max {interior.max():.3g}, cell Péclet "
            f"{peclet:.3g})",
        )
    # q = g / (R − r): inner 1/(R − ε), interior g/(R − r), outer −∂g/∂r (one-sided, 2nd order).
    Q = np.empty_like(G)
    Q[:-1] = G[:-1] / (R - grid.r[:-1, None])
    h = grid.h_xi
    g_xi_R = (3 * G[-1] - 4 * G[-2] + G[-3]) / (2 * h)
    Q[-1] = -grid.p[-1] * g_xi_R
    if np.any(Q[-1] <= 0.0):
        raise InputError("n_r", "grid too coarse: outward derivative of g at R is not negative")
    ell_coef = _bicubic_coefficients(np.log(Q), grid)
    if a_const is not None:
        a_coef = np.zeros((3, 1, 1, 4, 4))
    else:
        a12 = 0.5 * (A[..., 0, 1] + A[..., 1, 0])
        a_coef = np.ascontiguousarray(
            np.stack([_bicubic_coefficients(Z, grid) for Z in (A[..., 0, 0], a12, A[..., 1, 1])])
        )
    sol = NumericalExitSolution(
        center=c,
        grid=grid,
        G=G,
        ell_coef=ell_coef,
        a_coef=a_coef,
        a_constant=a_const,
        drift=drift,
        sigma=sigma,
        peclet=peclet,
        solve_seconds=time.perf_counter() - t0,
    )
    sol.time_penalty = q
    return sol
