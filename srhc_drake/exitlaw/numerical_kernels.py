"""Numba kernels that evaluate a tabulated numerical exit solution at a point: the
bicubic patches of ℓ = log g (and of the diffusion a) on the graded (ξ, θ) grid of
:class:`srhc_drake.exitlaw.numerical.NumericalExitSolution`, the control u = a ∇log g and ∇log g,
one point or a batch, callable from other numba code.

Real-time evaluation
--------------------
``NumericalExitSolution.kernel_args()`` returns ``(params, ell_coef, a_coef)`` (float64 arrays), and
the module-level numba kernels (``@kernel``) ``numerical_control_kernel(x, params, ell_coef, a_coef, u_out)``
(writes ``u``, returns ``log g``) and ``numerical_log_g_kernel(x, params, ell_coef, a_coef,
grad_out)`` (writes ``∇log g``, returns ``log g``) can be called from other numba code, e.g.
``numerical_control_kernel(x, *args, u_out)``. A single-point Python call costs a few microseconds
(``benchmarks/bench_numerical_exit.py``).
"""

from __future__ import annotations

import math

from srhc_drake.core.jit import kernel

__all__ = [
    "N_PARAMS",
    "TWO_PI",
    "batch_eval",
    "numerical_control_kernel",
    "numerical_log_g_kernel",
    "point_eval",
]

TWO_PI = 2.0 * math.pi

#: Layout of the ``params`` kernel argument (the P_* indices; N_PARAMS entries), packed by
#: :mod:`srhc_drake.exitlaw.numerical`.
P_CX, P_CY, P_EPS, P_R, P_LOGEPS, P_INVD, P_KAPPA, P_HXI, P_HTH = range(9)
P_ACONST, P_A11, P_A12, P_A22 = 9, 10, 11, 12
N_PARAMS = 13


# --------------------------------------------------------------------------------------------
# numba kernels
# --------------------------------------------------------------------------------------------


@kernel(inline=True)
def _xi_of_t(t, kappa):
    """ξ(t) = t + κ sin(2πt)/(2π) and dξ/dt = 1 + κ cos(2πt)."""
    w = TWO_PI * t
    return t + kappa * math.sin(w) / TWO_PI, 1.0 + kappa * math.cos(w)


@kernel(inline=True)
def _patch(coef, i, j, u, v):
    """Bicubic patch ``p(u, v) = Σ c_ab u^a v^b`` of cell (i, j): returns (p, p_u, p_v, p_uv)."""
    p = 0.0
    pu = 0.0
    pv = 0.0
    puv = 0.0
    for a in range(3, -1, -1):
        c0 = coef[i, j, a, 0]
        c1 = coef[i, j, a, 1]
        c2 = coef[i, j, a, 2]
        c3 = coef[i, j, a, 3]
        s = c0 + v * (c1 + v * (c2 + v * c3))
        sv = c1 + v * (2.0 * c2 + 3.0 * v * c3)
        # Horner in u for the value and the v-derivative; the u-derivatives alongside.
        pu = pu * u + p
        puv = puv * u + pv
        p = p * u + s
        pv = pv * u + sv
    return p, pu, pv, puv


@kernel(inline=True)
def _cell(t, h, n):
    """Cell index and local coordinate of t ∈ [0, n h] on n cells of size h."""
    ut = t / h
    i = int(ut)
    if i >= n:
        i = n - 1
    elif i < 0:
        i = 0
    return i, ut - i


@kernel(inline=True)
def _ell_eval(x0, x1, params, coef):
    """ℓ = log(g/(R − r)) and its Cartesian gradient at (x0, x1).

    Returns ``(ℓ, ∂ℓ/∂x, ∂ℓ/∂y, r, e_r,x, e_r,y, ξ, θ)``. Inside the ε-ball: the C¹ Taylor
    continuation along the ray (frozen below ε/2); beyond R: clamped to the outer sphere.
    """
    dx = x0 - params[P_CX]
    dy = x1 - params[P_CY]
    r = math.sqrt(dx * dx + dy * dy)
    eps = params[P_EPS]
    R = params[P_R]
    if r > 0.0:
        c = dx / r
        s = dy / r
    else:
        c = 1.0
        s = 0.0
    theta = math.atan2(s, c)
    if theta < 0.0:
        theta += TWO_PI
    hxi = params[P_HXI]
    hth = params[P_HTH]
    j, v = _cell(theta, hth, coef.shape[1])
    kappa = params[P_KAPPA]
    invd = params[P_INVD]
    inner = r < eps
    if inner:
        t = 0.0
        r_eval = eps
    elif r >= R:
        t = 1.0
        r_eval = R
    else:
        t = (math.log(r) - params[P_LOGEPS]) * invd
        r_eval = r
    w = TWO_PI * t
    xi = t + kappa * math.sin(w) / TWO_PI
    p_r = (1.0 + kappa * math.cos(w)) * invd / r_eval  # dξ/dr
    i, u = _cell(xi, hxi, coef.shape[0])
    ell, lu, lv, luv = _patch(coef, i, j, u, v)
    ell_r = lu / hxi * p_r
    ell_th = lv / hth
    if inner:
        rho = r
        if rho < 0.5 * eps:
            rho = 0.5 * eps
        ell = ell + (rho - eps) * ell_r
        ell_th = ell_th + (rho - eps) * (luv / (hxi * hth) * p_r)
        r_eval = rho
    gt = ell_th / r_eval
    return ell, ell_r * c - gt * s, ell_r * s + gt * c, r, c, s, xi, theta


@kernel
def _a_eval(params, a_coef, xi, theta):
    """a = σσᵀ at (ξ, θ) as (a11, a12, a22): the packed constant, or the bicubic tables."""
    if params[P_ACONST] != 0.0:
        return params[P_A11], params[P_A12], params[P_A22]
    xi = min(max(xi, 0.0), 1.0)
    i, u = _cell(xi, params[P_HXI], a_coef.shape[1])
    j, v = _cell(theta, params[P_HTH], a_coef.shape[2])
    a11 = _patch(a_coef[0], i, j, u, v)[0]
    a12 = _patch(a_coef[1], i, j, u, v)[0]
    a22 = _patch(a_coef[2], i, j, u, v)[0]
    return a11, a12, a22


@kernel(inline=True)
def _log_g_gradient(x, params, ell_coef, out):
    """(ok, log g, ∂₁ log g, ∂₂ log g, ξ, θ) at x, with ∇log g = ∇ℓ − e_r/(R − r) and log g =
    ℓ + log(R − r). For a non-finite x (log g NaN) or ‖x − c‖ ≥ R (log g = −inf) ok is False and
    NaN is written into out[0], out[1]."""
    x0 = x[0]
    x1 = x[1]
    if not (math.isfinite(x0) and math.isfinite(x1)):
        out[0] = math.nan
        out[1] = math.nan
        return False, math.nan, 0.0, 0.0, 0.0, 0.0
    ell, lx, ly, r, c, s, xi, theta = _ell_eval(x0, x1, params, ell_coef)
    d = params[P_R] - r
    if d <= 0.0:
        out[0] = math.nan
        out[1] = math.nan
        return False, -math.inf, 0.0, 0.0, 0.0, 0.0
    return True, ell + math.log(d), lx - c / d, ly - s / d, xi, theta


@kernel
def numerical_log_g_kernel(x, params, ell_coef, a_coef, grad_out):
    """log g(x); writes ∇log g(x) = ∇ℓ − e_r/(R − r) into ``grad_out`` (shape (2,)).

    Returns −inf and writes nan for ‖x − c‖ ≥ R; nan everywhere for a non-finite x.
    ``a_coef`` is unused (same argument list as ``numerical_control_kernel``).
    """
    ok, lg, g0, g1, _, _ = _log_g_gradient(x, params, ell_coef, grad_out)
    if ok:
        grad_out[0] = g0
        grad_out[1] = g1
    return lg


@kernel
def numerical_control_kernel(x, params, ell_coef, a_coef, u_out):
    """Exit-time optimal control u = a(x) ∇log g(x) (paper eq. (11)) written into ``u_out``.

    ``params, ell_coef, a_coef`` are ``NumericalExitSolution.kernel_args()``. Returns log g(x).
    For ‖x − c‖ ≥ R returns −inf and writes nan; for non-finite x returns and writes nan.
    """
    ok, lg, g0, g1, xi, theta = _log_g_gradient(x, params, ell_coef, u_out)
    if ok:
        a11, a12, a22 = _a_eval(params, a_coef, xi, theta)
        u_out[0] = a11 * g0 + a12 * g1
        u_out[1] = a12 * g0 + a22 * g1
    return lg


@kernel
def batch_eval(X, params, ell_coef, a_coef, with_a, res):
    """Rows of ``res``: [ℓ, ∂ℓ/∂x, ∂ℓ/∂y, r, e_rx, e_ry, (a11, a12, a22 if with_a)]."""
    for n in range(X.shape[0]):
        ell, lx, ly, r, c, s, xi, theta = _ell_eval(X[n, 0], X[n, 1], params, ell_coef)
        res[n, 0] = ell
        res[n, 1] = lx
        res[n, 2] = ly
        res[n, 3] = r
        res[n, 4] = c
        res[n, 5] = s
        if with_a:
            a11, a12, a22 = _a_eval(params, a_coef, xi, theta)
            res[n, 6] = a11
            res[n, 7] = a12
            res[n, 8] = a22


@kernel
def point_eval(x, params, ell_coef, a_coef, what, res):
    """Single point: what = 0 g, 1 ∇g, 2 log g, 3 ∇log g, 4 u = a∇log g (into res). Returns r."""
    ell, lx, ly, r, c, s, xi, theta = _ell_eval(x[0], x[1], params, ell_coef)
    d = params[P_R] - r
    if what == 0:
        res[0] = math.exp(ell) * d
    elif what == 1:
        q = math.exp(ell)
        res[0] = q * (d * lx - c)
        res[1] = q * (d * ly - s)
    elif what == 2:
        res[0] = ell + math.log(d)
    else:
        g0 = lx - c / d
        g1 = ly - s / d
        if what == 3:
            res[0] = g0
            res[1] = g1
        else:
            a11, a12, a22 = _a_eval(params, a_coef, xi, theta)
            res[0] = a11 * g0 + a12 * g1
            res[1] = a12 * g0 + a22 * g1
    return r
