"""Tests of the numerical exit-problem solver (srhc_drake/exitlaw/numerical.py).

Exact references: the harmonic g = log(R/r)/log(R/ε) for b = 0, σ = s·I (docs/mathematics.md); radial
closed forms with a radial drift b = β(x − c)/r² and with a state-dependent polar-diagonal
diffusion; manufactured L-harmonic functions (exp(−2bᵀa⁻¹x) for constant b, a; quadratic and
log-quadratic ones for b = 0) through the general-Dirichlet-data solver. Monte Carlo: a
bridge-corrected Euler–Maruyama simulation of dζ = b dt + σ dW with a fixed seed, compared with
k = 4 standard errors plus a stated discretisation allowance.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from numba import njit

from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw.numerical import (
    NumericalExitSolution,
    _solve_dirichlet,
    solve_annulus_exit_problem,
)
from srhc_drake.exitlaw.numerical_kernels import numerical_control_kernel, numerical_log_g_kernel

CENTER = np.array([0.3, -0.2])
EPS, R = 0.1, 1.0


def _ring_points(center, eps, R, n, seed, *, r_min=None, r_max=None):
    rng = np.random.default_rng(seed)
    lo = eps if r_min is None else r_min
    hi = R if r_max is None else r_max
    r = lo + (hi - lo) * rng.random(n)
    th = 2 * np.pi * rng.random(n)
    e_r = np.stack([np.cos(th), np.sin(th)], axis=1)
    return center + r[:, None] * e_r, r, e_r


@pytest.fixture(scope="module")
def harmonic():
    """b = 0, σ = I on a modest 33 x 32 grid (default radial grading)."""
    return solve_annulus_exit_problem(CENTER, EPS, R, None, np.eye(2), n_r=33, n_theta=32)


# ----------------------------------------------------------------------------------------------
# closed form b = 0, σ = s·I
# ----------------------------------------------------------------------------------------------


def test_harmonic_g_max_error_below_1e_3(harmonic):
    exact = np.log(R / harmonic.r_nodes) / np.log(R / EPS)
    node_err = np.max(np.abs(harmonic.g_nodes - exact[:, None]))
    X, r, _ = _ring_points(CENTER, EPS, R, 4000, seed=0)
    interp_err = np.max(np.abs(harmonic.g(X) - np.log(R / r) / np.log(R / EPS)))
    assert node_err <= 1e-3, node_err
    assert interp_err <= 1e-3, interp_err


def test_harmonic_gradients(harmonic):
    """∇g absolute and ∇log g relative error, including points 1e-8 from the outer sphere."""
    X, r, e_r = _ring_points(CENTER, EPS, R, 3000, seed=1)
    d = np.logspace(-8, -1, 40)
    th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    e2 = np.stack([np.cos(th), np.sin(th)], axis=1)
    X = np.vstack([X, CENTER + (R - d)[:, None] * e2])
    r = np.concatenate([r, R - d])
    e_r = np.vstack([e_r, e2])
    L = np.log(R / EPS)
    grad_g_exact = (-1.0 / (r * L))[:, None] * e_r
    grad_log_exact = (-1.0 / (r * np.log(R / r)))[:, None] * e_r
    err_g = np.max(np.linalg.norm(harmonic.grad_g(X) - grad_g_exact, axis=1))
    rel_log = np.linalg.norm(harmonic.grad_log_g(X) - grad_log_exact, axis=1) / np.linalg.norm(
        grad_log_exact, axis=1
    )
    # Second-order gradient error on a 33-node grid; the singular part −e_r/(R − r) is exact, so
    # the relative error of ∇log g does not grow at the outer sphere.
    assert err_g <= 2e-2, err_g
    assert np.max(rel_log) <= 1.5e-2, np.max(rel_log)
    assert np.max(rel_log[-40:]) <= 2e-3, np.max(rel_log[-40:])


def test_plain_log_spacing_is_exact_for_the_harmonic_case():
    """grading = 0: g is linear in the radial coordinate, so the scheme reproduces it exactly."""
    sol = solve_annulus_exit_problem(CENTER, EPS, R, None, 0.7, n_r=17, n_theta=16, grading=0.0)
    exact = np.log(R / sol.r_nodes) / np.log(R / EPS)
    assert np.max(np.abs(sol.g_nodes - exact[:, None])) < 1e-12


def test_isotropic_scale_does_not_change_g(harmonic):
    sol = solve_annulus_exit_problem(CENTER, EPS, R, None, 2.5, n_r=33, n_theta=32)
    np.testing.assert_allclose(sol.g_nodes, harmonic.g_nodes, atol=1e-12)
    X, _, _ = _ring_points(CENTER, EPS, R, 50, seed=2, r_max=0.99)
    # u = a ∇log g scales with s²
    np.testing.assert_allclose(sol.control(X), 6.25 * harmonic.control(X), rtol=1e-10)


# ----------------------------------------------------------------------------------------------
# convergence and exact solutions with drift / state-dependent σ
# ----------------------------------------------------------------------------------------------


def _radial_drift_case(beta, n_r, n_theta=16):
    sol = solve_annulus_exit_problem(
        CENTER,
        EPS,
        R,
        lambda X: beta * (X - CENTER) / np.sum((X - CENTER) ** 2, axis=1)[:, None],
        1.0,
        n_r=n_r,
        n_theta=n_theta,
    )
    # L = ½Δ + β r⁻¹ ∂_r on radial g: g'' + (1 + 2β) g'/r = 0.
    k = -2.0 * beta
    exact = (sol.r_nodes**k - R**k) / (EPS**k - R**k)
    return np.max(np.abs(sol.g_nodes - exact[:, None])), sol


def test_second_order_convergence_radial_drift():
    errs = [_radial_drift_case(1.5, n)[0] for n in (17, 33, 65)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert errs[-1] < 1e-3, errs
    assert all(3.0 < q < 5.5 for q in ratios), (errs, ratios)


def test_second_order_convergence_manufactured_anisotropic_with_drift():
    """Non-radial L-harmonic u = exp(−2bᵀa⁻¹(x − c)) for constant b and a with a12 ≠ 0.

    Exercises every term of the polar operator (mixed derivative included) on refined grids.
    """
    b = np.array([0.6, -0.4])
    S = np.array([[1.1, 0.4], [0.0, 0.7]])
    a = S @ S.T
    w = -2.0 * np.linalg.solve(a, b)

    def u(X):
        return np.exp((X - CENTER) @ w)

    errs = []
    for n_r, n_t in ((17, 16), (33, 32), (65, 64)):
        th = 2 * np.pi * np.arange(n_t) / n_t
        e = np.stack([np.cos(th), np.sin(th)], axis=1)
        grid, G, _ = _solve_dirichlet(
            CENTER,
            EPS,
            R,
            b,
            S,
            u(CENTER + EPS * e),
            u(CENTER + R * e),
            n_r=n_r,
            n_theta=n_t,
            grading=0.3,
        )
        P = grid.points(CENTER)
        errs.append(np.max(np.abs(G - u(P.reshape(-1, 2)).reshape(G.shape))))
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(3.0 < q < 5.5 for q in ratios), (errs, ratios)


def test_manufactured_anisotropic_without_drift():
    """b = 0: u = log((x−c)ᵀa⁻¹(x−c)) + (x−c)ᵀP(x−c) with tr(aP) = 0 is L-harmonic."""
    S = np.array([[1.3, -0.5], [0.2, 0.6]])
    a = S @ S.T
    ainv = np.linalg.inv(a)
    p11, p12 = 1.0, 0.3
    P = np.array([[p11, p12], [p12, -(a[0, 0] * p11 + 2 * a[0, 1] * p12) / a[1, 1]]])
    assert abs(np.trace(a @ P)) < 1e-12

    def u(X):
        Y = X - CENTER
        return np.log(np.einsum("ni,ij,nj->n", Y, ainv, Y)) + np.einsum("ni,ij,nj->n", Y, P, Y)

    errs = []
    for n in (33, 65):
        th = 2 * np.pi * np.arange(n - 1) / (n - 1)
        e = np.stack([np.cos(th), np.sin(th)], axis=1)
        grid, G, _ = _solve_dirichlet(
            CENTER,
            EPS,
            R,
            None,
            S,
            u(CENTER + EPS * e),
            u(CENTER + R * e),
            n_r=n,
            n_theta=n - 1,
            grading=0.3,
        )
        Pts = grid.points(CENTER).reshape(-1, 2)
        errs.append(np.max(np.abs(G - u(Pts).reshape(G.shape))) / np.ptp(G))
    assert errs[1] < 2e-3 and errs[0] / errs[1] > 3.0, errs


def _polar_sigma(kappa, phi):
    """σ(x) with a = α e_α e_αᵀ + κ e_β e_βᵀ, (e_α, e_β) the polar frame rotated by φ."""

    def sigma(X):
        Y = X - CENTER
        th = np.arctan2(Y[:, 1], Y[:, 0]) + phi
        ea = np.stack([np.cos(th), np.sin(th)], axis=1)
        eb = np.stack([-np.sin(th), np.cos(th)], axis=1)
        return np.stack([ea, math.sqrt(kappa) * eb], axis=2)  # columns e_α, √κ e_β

    A_rr = math.cos(phi) ** 2 + kappa * math.sin(phi) ** 2
    A_tt = math.sin(phi) ** 2 + kappa * math.cos(phi) ** 2
    k = 1.0 - A_tt / A_rr  # radial g: A_rr g'' + A_tt g'/r = 0  ⇒  g ∝ r^k + const

    def g_exact(r):
        return (r**k - R**k) / (EPS**k - R**k)

    def dlog_exact(r):
        return k * r ** (k - 1) / (r**k - R**k)

    return sigma, g_exact, dlog_exact


def test_state_dependent_sigma_exact_radial_solution_and_control():
    sigma, g_exact, dlog_exact = _polar_sigma(kappa=0.4, phi=0.5)
    sol = solve_annulus_exit_problem(CENTER, EPS, R, None, sigma, n_r=65, n_theta=64)
    assert sol.a_constant is None
    X, r, e_r = _ring_points(CENTER, EPS, R, 2000, seed=3, r_max=R - 1e-4)
    assert np.max(np.abs(sol.g(X) - g_exact(r))) < 1e-3
    S = sigma(X)
    a = np.einsum("nik,njk->nij", S, S)
    # cubic-spline table of a(θ), made of cos 2θ terms: error ≈ h_θ⁴ · 16 / 384 ≈ 4e-6 here
    np.testing.assert_allclose(sol.diffusion(X), a, atol=1e-5)
    u_exact = np.einsum("nij,nj->ni", a, dlog_exact(r)[:, None] * e_r)
    rel = np.linalg.norm(sol.control(X) - u_exact, axis=1) / np.linalg.norm(u_exact, axis=1)
    assert np.max(rel) < 1e-2, np.max(rel)


# ----------------------------------------------------------------------------------------------
# Monte Carlo hitting frequencies
# ----------------------------------------------------------------------------------------------


@njit(cache=True)
def _mc_inner_hits(x0, c, b, S, eps, R, dt, n_paths, rng, max_steps):
    """Euler–Maruyama for dζ = b dt + σ dW with a Brownian-bridge boundary correction.

    Each step, given both endpoints inside, the path is declared to have crossed a sphere with the
    crossing probability of a Brownian bridge through a flat boundary, exp(−2 d₀d₁/(v dt)), where
    d₀, d₁ are the endpoint distances to that sphere and v = nᵀan the normal variance rate
    (Gobet 2000: removes the O(√dt) bias of plain EM, leaving O(dt)). Returns (inner hits, paths
    still inside after max_steps). ``rng`` is a numpy Generator (fixed seed by the caller).
    """
    a = S @ S.T
    m = S.shape[1]
    sq = math.sqrt(dt)
    hits = 0
    undecided = 0
    dw = np.empty(m)
    for _ in range(n_paths):
        y0 = x0[0]
        y1 = x0[1]
        r = math.hypot(y0 - c[0], y1 - c[1])
        done = False
        for _step in range(max_steps):
            for k in range(m):
                dw[k] = rng.standard_normal() * sq
            z0 = y0 + b[0] * dt
            z1 = y1 + b[1] * dt
            for k in range(m):
                z0 += S[0, k] * dw[k]
                z1 += S[1, k] * dw[k]
            rn = math.hypot(z0 - c[0], z1 - c[1])
            if rn <= eps:
                hits += 1
                done = True
                break
            if rn >= R:
                done = True
                break
            n0 = (y0 - c[0]) / r
            n1 = (y1 - c[1]) / r
            v = a[0, 0] * n0 * n0 + 2 * a[0, 1] * n0 * n1 + a[1, 1] * n1 * n1
            p_in = math.exp(-2.0 * (r - eps) * (rn - eps) / (v * dt))
            p_out = math.exp(-2.0 * (R - r) * (R - rn) / (v * dt))
            U = rng.random()
            if U < p_in:
                hits += 1
                done = True
                break
            if U < p_in + p_out:
                done = True
                break
            y0 = z0
            y1 = z1
            r = rn
        if not done:
            undecided += 1
    return hits, undecided


MC_EPS, MC_R = 0.2, 1.0
MC_DT = 1e-3
MC_PATHS = 20_000
MC_K = 4.0
# Discretisation allowance (absolute, on a probability). Bridge-corrected EM has an O(dt) weak
# error. Measured once offline with 1e5 paths per point on the cases below and on b = 0: the
# deviation from a 257 x 256 PDE reference was ≤ 0.0056 at dt = 4e-3 (anisotropic σ, start point
# near the inner sphere) and ≤ 0.0016 ± 0.0015 at dt = 1e-3, i.e. consistent with ≈ 0.0014 at
# dt = 1e-3 by O(dt) scaling. The PDE error of the 49 x 64 grid used here is ≤ 3e-4 (vs 257 x 256).
# 0.003 covers both with a margin of about 2; it is not a fitted number.
MC_ALLOWANCE = 0.003
MC_STARTS = (np.array([0.45, 0.1]), np.array([-0.5, -0.3]), np.array([0.1, 0.75]))


def _mc_check(drift, S, g_of_x0, seed):
    rows = []
    for k, x0 in enumerate(MC_STARTS):
        hits, undecided = _mc_inner_hits(
            x0,
            np.zeros(2),
            drift,
            S,
            MC_EPS,
            MC_R,
            MC_DT,
            MC_PATHS,
            np.random.default_rng(seed + k),
            10**7,
        )
        assert undecided == 0
        p = hits / MC_PATHS
        se = math.sqrt(max(p * (1 - p), 1e-4) / MC_PATHS)
        rows.append((x0, p, g_of_x0(x0), se))
    for x0, p, g, se in rows:
        assert abs(p - g) <= MC_K * se + MC_ALLOWANCE, (x0.tolist(), p, g, se)
    return rows


def test_monte_carlo_harness_against_closed_form():
    """The MC harness itself, against the exact b = 0 law (same dt, paths and allowance)."""

    def g(x0):
        return math.log(MC_R / np.linalg.norm(x0)) / math.log(MC_R / MC_EPS)

    _mc_check(np.zeros(2), np.eye(2), g, seed=100)


def test_constant_drift_against_monte_carlo():
    b = np.array([1.0, 0.5])
    sol = solve_annulus_exit_problem(np.zeros(2), MC_EPS, MC_R, b, 1.0, n_r=49, n_theta=64)
    rows = _mc_check(b, np.eye(2), sol.g, seed=200)
    # the drift matters: the frequencies are far from the b = 0 law at the first start point
    g0 = math.log(MC_R / np.linalg.norm(MC_STARTS[0])) / math.log(MC_R / MC_EPS)
    assert abs(rows[0][2] - g0) > 0.1


def test_anisotropic_sigma_with_drift_against_monte_carlo():
    b = np.array([-0.8, 0.4])
    S = np.array([[1.2, 0.3], [0.0, 0.6]])
    sol = solve_annulus_exit_problem(np.zeros(2), MC_EPS, MC_R, b, S, n_r=49, n_theta=64)
    _mc_check(b, S, sol.g, seed=300)


def test_anisotropic_rotation_equivariance():
    """σ → Qσ with a rotation Q about the centre rotates the solution: g_Q(c + Q y) = g(c + y)."""
    S = np.array([[1.2, 0.3], [0.0, 0.6]])
    b = np.array([0.5, -0.2])
    phi = 2 * np.pi / 8  # a multiple of the angular cell, so the grids coincide
    Q = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    s1 = solve_annulus_exit_problem(CENTER, EPS, R, b, S, n_r=33, n_theta=32)
    s2 = solve_annulus_exit_problem(CENTER, EPS, R, Q @ b, Q @ S, n_r=33, n_theta=32)
    np.testing.assert_allclose(np.roll(s1.g_nodes, 4, axis=1), s2.g_nodes, atol=1e-10)
    X, _, _ = _ring_points(CENTER, EPS, R, 200, seed=4, r_max=0.99)
    X2 = CENTER + (X - CENTER) @ Q.T
    np.testing.assert_allclose(s2.g(X2), s1.g(X), atol=1e-10)
    np.testing.assert_allclose(s2.control(X2), s1.control(X) @ Q.T, rtol=1e-8, atol=1e-8)


# ----------------------------------------------------------------------------------------------
# evaluator: kernels vs Python, gradients, continuation inside ε, outside R
# ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def drift_solution():
    return solve_annulus_exit_problem(
        CENTER,
        EPS,
        R,
        lambda X: np.stack([0.5 + 0.3 * X[:, 1], -0.4 * X[:, 0] ** 2], axis=1),
        np.array([[0.9, 0.2, 0.1], [0.0, 0.6, -0.2]]),
        n_r=33,
        n_theta=32,
    )


@njit(cache=True)
def _kernel_loop(X, args):
    u = np.empty(2)
    U = np.empty_like(X)
    L = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        L[n] = numerical_control_kernel(X[n], *args, u)
        U[n] = u
    return L, U


@pytest.mark.parametrize("which", ["constant", "state"])
def test_kernel_and_python_agree(which, drift_solution):
    if which == "constant":
        sol = drift_solution
    else:
        sol = solve_annulus_exit_problem(
            CENTER, EPS, R, None, _polar_sigma(0.4, 0.5)[0], n_r=33, n_theta=32
        )
    X, _, _ = _ring_points(CENTER, EPS, R, 300, seed=5, r_min=0.6 * EPS, r_max=R - 1e-6)
    args = sol.kernel_args()
    assert all(isinstance(a, np.ndarray) and a.dtype == np.float64 for a in args)
    L, U = _kernel_loop(X, args)
    np.testing.assert_allclose(L, sol.log_g(X), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(U, sol.control(X), rtol=1e-12, atol=1e-12)
    grad = np.empty(2)
    for x, ln, u in zip(X[:20], L[:20], U[:20]):
        np.testing.assert_allclose(sol.control(x), u, rtol=1e-13)
        assert sol.log_g(x) == pytest.approx(ln, rel=1e-13)
        assert numerical_log_g_kernel(x, *args, grad) == pytest.approx(ln, rel=1e-13)
        np.testing.assert_allclose(grad, sol.grad_log_g(x), rtol=1e-13)
        assert math.log(sol.g(x)) == pytest.approx(ln, rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(
            sol.grad_g(x), sol.g(x) * sol.grad_log_g(x), rtol=1e-9, atol=1e-12
        )


def test_gradients_are_derivatives_of_the_interpolant(drift_solution):
    sol = drift_solution
    X, _, _ = _ring_points(CENTER, EPS, R, 200, seed=6, r_min=0.6 * EPS, r_max=R - 1e-3)
    h = 1e-6
    for f, df in ((sol.g, sol.grad_g), (sol.log_g, sol.grad_log_g)):
        fd = np.stack([(f(X + h * e) - f(X - h * e)) / (2 * h) for e in np.eye(2)], axis=1)
        np.testing.assert_allclose(df(X), fd, rtol=1e-5, atol=1e-6)


def test_continuation_inside_eps_is_c1_and_bounded(drift_solution):
    sol = drift_solution
    th = np.linspace(0, 2 * np.pi, 13)
    e = np.stack([np.cos(th), np.sin(th)], axis=1)
    d = 1e-9
    out, inn = CENTER + (EPS + d) * e, CENTER + (EPS - d) * e
    np.testing.assert_allclose(sol.g(out), 1.0, atol=1e-7)
    np.testing.assert_allclose(sol.g(inn), sol.g(out), atol=1e-7)
    np.testing.assert_allclose(sol.grad_log_g(inn), sol.grad_log_g(out), rtol=1e-5, atol=1e-6)
    deep = np.vstack([CENTER, CENTER + 0.1 * EPS * e, CENTER + 0.5 * EPS * e])
    assert np.all(np.isfinite(sol.control(deep))) and np.all(np.isfinite(sol.log_g(deep)))


def test_outside_outer_sphere(drift_solution):
    sol = drift_solution
    args = sol.kernel_args()
    u = np.empty(2)
    on = CENTER + np.array([R, 0.0])
    assert sol.g(on) == 0.0
    assert sol.grad_g(on)[0] < 0.0  # points inwards: g decreases towards R
    assert numerical_control_kernel(on, *args, u) == -math.inf and np.all(np.isnan(u))
    assert math.isnan(numerical_control_kernel(np.array([math.nan, 0.0]), *args, u))
    for method in (sol.log_g, sol.grad_log_g, sol.control):
        with pytest.raises(InputError) as exc:
            method(on)
        assert exc.value.field == "x"
    with pytest.raises(InputError, match="outside"):
        sol.g(CENTER + np.array([1.01 * R, 0.0]))


# ----------------------------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------------------------


def _solve(**kw):
    args = dict(center=CENTER, eps=EPS, R=R, drift=None, sigma=1.0)
    args.update(kw)
    grid = {k: args.pop(k) for k in ("n_r", "n_theta", "grading") if k in args}
    return solve_annulus_exit_problem(
        args["center"], args["eps"], args["R"], args["drift"], args["sigma"], **grid
    )


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        (dict(eps=0.0), "eps"),
        (dict(eps=-1.0), "eps"),
        (dict(eps=math.nan), "eps"),
        (dict(eps="a"), "eps"),
        (dict(R=0.05), "R"),
        (dict(R=math.inf), "R"),
        (dict(center=[0.0, 0.0, 0.0]), "center"),
        (dict(center=[math.nan, 0.0]), "center"),
        (dict(n_r=4), "n_r"),
        (dict(n_r=10.5), "n_r"),
        (dict(n_theta=4), "n_theta"),
        (dict(n_theta=True), "n_theta"),
        (dict(grading=1.0), "grading"),
        (dict(grading=-0.1), "grading"),
        (dict(drift=np.zeros(3)), "drift"),
        (dict(drift=lambda X: X[:, :1]), "drift"),
        (dict(drift=lambda X: np.full_like(X, math.nan)), "drift"),
        (dict(drift=lambda X: 1 / 0), "drift"),
        (dict(sigma=np.ones((3, 2))), "sigma"),
        (dict(sigma=np.array([[1.0, 0.0], [0.0, 0.0]])), "sigma"),
        (dict(sigma=0.0), "sigma"),
        (dict(sigma=np.array([[1.0, 2.0]]).T), "sigma"),
        (dict(sigma=lambda X: np.ones((X.shape[0], 2, 2))), "sigma"),
        (dict(sigma=lambda X: np.ones((X.shape[0], 2))), "sigma"),
        (dict(sigma="x"), "sigma"),
    ],
)
def test_validation_names_the_argument(kw, field):
    with pytest.raises(InputError) as exc:
        _solve(**kw)
    assert exc.value.field == field
    assert str(exc.value).startswith(field + ":")
    assert isinstance(exc.value, ValueError)


def test_point_validation(harmonic):
    for bad in ([0.1, 0.2, 0.3], np.zeros((3, 3)), [[math.nan, 0.0]], "ab"):
        for method in (harmonic.g, harmonic.control):
            with pytest.raises(InputError) as exc:
                method(bad)
            assert exc.value.field == "x"
    with pytest.raises(InputError) as exc:
        harmonic.control([math.nan, 0.0])
    assert exc.value.field == "x"


def test_coarse_grid_strong_drift_is_flagged():
    """A drift too strong for the grid gives a warning (cell Péclet > 2) and/or a refusal."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        try:
            _solve(drift=np.array([60.0, 0.0]), n_r=9, n_theta=16)
            refused = False
        except InputError as exc:
            assert exc.field == "n_r"
            refused = True
    assert refused or any(issubclass(x.category, RuntimeWarning) for x in w)


def test_solution_repr_and_types(harmonic):
    assert isinstance(harmonic, NumericalExitSolution)
    assert "n_r=33" in repr(harmonic)
    assert isinstance(harmonic.g(CENTER + np.array([0.5, 0.0])), float)
    assert harmonic.control(CENTER + np.array([0.5, 0.0])).shape == (2,)
    assert harmonic.diffusion(CENTER + np.array([0.5, 0.0])).shape == (2, 2)
    assert harmonic.max_cell_peclet < 2.0


# ----------------------------------------------------------------------------------------------
# time penalty: (L − q) ψ = 0 (issue 17)
# ----------------------------------------------------------------------------------------------


def _penalised_case(q, n_r, *, beta=0.0, s=1.0, n_theta=16):
    """b = β(x − c)/r², σ = s·I: ½s²(ψ″ + ψ′/r) + βψ′/r = qψ is the Bessel equation of the
    radial law in dimension n′ = 2 + 2β/s², so time_penalty.penalised_terms(n = n′) is exact."""
    from srhc_drake.exitlaw.time_penalty import penalised_terms

    drift = None
    if beta:

        def drift(X):
            return beta * (X - CENTER) / np.sum((X - CENTER) ** 2, axis=1)[:, None]

    sol = solve_annulus_exit_problem(
        CENTER, EPS, R, drift, s, n_r=n_r, n_theta=n_theta, time_penalty=q
    )
    r = sol.r_nodes[1:-1]
    exact = np.exp(penalised_terms(r, EPS, R, 2 + 2 * beta / s**2, s * s, q)[0])
    return np.max(np.abs(sol.g_nodes[1:-1] - exact[:, None])), sol


@pytest.mark.parametrize("beta", [0.0, 1.5])
def test_time_penalty_converges_to_the_bessel_closed_form(beta):
    errs = [_penalised_case(2.0, n, beta=beta)[0] for n in (17, 33, 65)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert errs[-1] < 1e-3, errs
    assert all(3.0 < q < 5.5 for q in ratios), (errs, ratios)


def test_time_penalty_control_against_the_closed_form():
    """u = a∇log ψ of the tables (kernel) against exit_problem.control with q (b = 0, σ = s·I)."""
    from srhc_drake.exitlaw.closed_form import control

    s, q = 0.5, 3.0
    _, sol = _penalised_case(q, 65, s=s, n_theta=64)
    X, _, _ = _ring_points(CENTER, EPS, R, 200, 7, r_min=EPS * 1.05, r_max=R * 0.999)
    U = sol.control(X)
    Ue = control(X, CENTER, EPS, R, s=s, q=q)
    rel = np.linalg.norm(U - Ue, axis=1) / np.linalg.norm(Ue, axis=1)
    assert sol.time_penalty == q
    assert rel.max() < 1e-2, rel.max()


def test_time_penalty_with_anisotropic_sigma_manufactured():
    """ψ = exp(kᵀ(x − c)) solves (L − q)ψ = 0 for b = 0 when ½ kᵀ a k = q; general Dirichlet data
    on both spheres, a with a12 ≠ 0 (mixed derivative): second-order convergence."""
    sig = np.array([[0.8, 0.3], [-0.1, 0.6]])
    a = sig @ sig.T
    k = np.array([1.2, -0.7])
    q = 0.5 * k @ a @ k
    errs = []
    for n in (17, 33, 65):
        th = 2 * np.pi * np.arange(2 * n) / (2 * n)
        e = np.stack([np.cos(th), np.sin(th)], 1)
        inner, outer = np.exp(EPS * e @ k), np.exp(R * e @ k)
        grid, G, _ = _solve_dirichlet(
            CENTER,
            EPS,
            R,
            None,
            sig,
            inner,
            outer,
            n_r=n,
            n_theta=2 * n,
            grading=0.3,
            time_penalty=q,
        )
        P = grid.points(CENTER) - CENTER
        errs.append(np.max(np.abs(G - np.exp(P @ k))))
    assert errs[-1] < 1e-3, errs
    assert 3.0 < errs[1] / errs[2] < 5.5, errs


def test_time_penalty_validation():
    with pytest.raises(InputError, match="time_penalty"):
        solve_annulus_exit_problem(CENTER, EPS, R, None, 1.0, n_r=9, n_theta=8, time_penalty=-1)
