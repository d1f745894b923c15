"""Time-penalised exit problem (issue 17): (L − q)ψ = 0, u = a ∇log ψ, J* = −log ψ
(srhc_drake.exitlaw.closed_form)."""

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.exitlaw import time_penalty as tp

CASES = [
    (0.05, 0.5, 0.1, 10.0),
    (0.2, 2.0, 1.0, 1.0),
    (0.05, 0.5, 0.1, 100.0),
    (0.2, 2.0, 1.0, 0.01),
]


def _psi(x, c, eps, R, s, q, variant="exact", M=None):
    return float(ep.hitting_probability(x, c, eps, R, variant=variant, M=M, q=q, s=s)[()])


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("variant", ["exact", "bounded"])
def test_psi_solves_the_penalised_equation_with_its_boundary_values(n, variant):
    """½ s² Δψ − q ψ = 0 by central differences in x; ψ = 1 on N, 0 (e^(−M)) on N^c."""
    rng = np.random.default_rng(n)
    eps, R, s, q = 0.2, 2.0, 1.0, 1.5
    M = 3.0 if variant == "bounded" else None
    c = rng.normal(size=n)
    for _ in range(5):
        d = rng.normal(size=n)
        x = c + d / np.linalg.norm(d) * rng.uniform(eps + 0.2, R - 0.2)
        p0 = _psi(x, c, eps, R, s, q, variant, M)

        def lap(h, x=x, p0=p0):
            return (
                sum(
                    _psi(x + h * e, c, eps, R, s, q, variant, M)
                    - 2 * p0
                    + _psi(x - h * e, c, eps, R, s, q, variant, M)
                    for e in np.eye(n)
                )
                / h**2
            )

        lap_x = (4 * lap(1e-3) - lap(2e-3)) / 3  # Richardson: O(h⁴) truncation
        assert abs(0.5 * s * s * lap_x - q * p0) < 1e-6 * q * p0
    e1 = np.eye(n)[0]
    assert _psi(c + eps * e1, c, eps, R, s, q, variant, M) == pytest.approx(1.0, abs=1e-12)
    out = math.exp(-M) if M else 0.0
    assert _psi(c + R * e1, c, eps, R, s, q, variant, M) == pytest.approx(out, abs=1e-12)


@pytest.mark.parametrize("eps,R,s,q", CASES + [(0.05, 0.5, 0.1, 5000.0)])
def test_bessel_form_in_3d_equals_the_elementary_one(eps, R, s, q):
    """n = 3: ψ = ε sinh(κ(R − r))/(r sinh(κ(R − ε))), E_h[τ] = ((R−ε)coth(κ(R−ε)) −
    (R−r)coth(κ(R−r)))/(s²κ); the Bessel form with ν = 1/2 must agree (κR up to 10³)."""
    s2 = s * s
    kap = math.sqrt(2 * q) / s
    r = np.linspace(eps, R, 41)[1:-1]
    log_in, dl_in, dq_in = tp.penalised_terms(r, eps, R, 3, s2, q)[:3]
    lsh = tp._log_abs_sinh
    log_ex = math.log(eps) - np.log(r) + lsh(kap * (R - r)) - lsh(kap * (R - eps))
    np.testing.assert_allclose(log_in, log_ex, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dl_in, -1 / r - kap / np.tanh(kap * (R - r)), rtol=1e-9)
    t_ex = ((R - eps) / np.tanh(kap * (R - eps)) - (R - r) / np.tanh(kap * (R - r))) / (s2 * kap)
    np.testing.assert_allclose(-dq_in, t_ex, rtol=1e-9, atol=1e-14)
    x = np.stack([r, 0 * r, 0 * r], axis=1)
    np.testing.assert_allclose(
        ep.mean_exit_time(x, np.zeros(3), eps, R, s=s, q=q), t_ex, rtol=1e-9, atol=1e-14
    )


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_mean_exit_time_is_minus_dq_log_psi(n):
    """E_h[τ] = −∂_q log ψ against a central difference in q (exact and bounded)."""
    eps, R, s, q = 0.05, 0.5, 0.1, 10.0
    c = np.zeros(n)
    x = np.zeros((4, n))
    x[:, 0] = [0.06, 0.2, 0.4, 0.49]
    for variant, M in (("exact", None), ("bounded", 4.0)):
        t = ep.mean_exit_time(x, c, eps, R, s=s, q=q, variant=variant, M=M)
        h = 1e-5 * q
        lp = [
            -ep.cost_to_go(x, c, eps, R, s=s, q=qq, variant=variant, M=M) for qq in (q + h, q - h)
        ]
        np.testing.assert_allclose(t, -(lp[0] - lp[1]) / (2 * h), rtol=1e-6)
    assert ep.mean_exit_time(np.eye(n)[:1] * eps, c, eps, R, s=s, q=q)[0] == 0.0


@pytest.mark.parametrize("n", [2, 3])
def test_small_q_tends_to_the_harmonic_law(n):
    eps, R = 0.2, 2.0
    x = np.array([[0.5] + [0.0] * (n - 1), [1.7] + [0.3] * (n - 1)])
    c = np.zeros(n)
    for q in (1e-6, 1e-9):
        np.testing.assert_allclose(
            ep.cost_to_go(x, c, eps, R, q=q, s=1.0), ep.cost_to_go(x, c, eps, R), rtol=20 * q**0.5
        )
        np.testing.assert_allclose(
            ep.control(x, c, eps, R, q=q, s=1.0), ep.control(x, c, eps, R), rtol=20 * q**0.5
        )


def test_large_kappa_is_finite_in_log_space():
    """κR = 10³ (n = 2): −log ψ is finite, positive and ≈ κ(r − ε) + ½ log(r/ε) far from both
    spheres (the WKB form of K₀: ψ ≈ (ε/r)^(1/2) e^(−κ(r − ε)))."""
    eps, R, s = 0.05, 0.5, 0.1
    q = 0.5 * (1000 / R * s) ** 2
    kap = math.sqrt(2 * q) / s
    r = np.array([0.1, 0.2, 0.3])
    j = ep.cost_to_go(np.stack([r, 0 * r], 1), np.zeros(2), eps, R, q=q, s=s)
    assert np.all(np.isfinite(j)) and np.all(j > 0)
    np.testing.assert_allclose(j, kap * (r - eps) + 0.5 * np.log(r / eps), rtol=1e-3)


def test_series_next_to_the_spheres_matches_the_bessel_form():
    """Where both are accurate (κ·distance ~ 10⁻²), the power series about each sphere
    (used next to it) and the Bessel form give the same smooth parts."""
    eps, R, s2, q = 0.2, 2.0, 1.0, 2.0
    kap = math.sqrt(2 * q)
    for n in (2, 4):
        for z in (0.02, 0.05):
            ds, _ = tp._sphere_series(R, n, kap, -1.0, np.array([z]))
            p1 = tp._smooth_parts(np.array([R - z]), eps, R, n, s2, q)[0]
            # _smooth_parts uses Bessel here (z above its cut-over); compare with the series
            assert -ds[0] + kap * tp._coth_minus_inv(kap * z) == pytest.approx(p1[0], rel=1e-9)
            ds, _ = tp._sphere_series(eps, n, kap, 1.0, np.array([z / 10]))
            q1 = tp._smooth_parts(np.array([eps + z / 10]), eps, R, n, s2, q)[1]
            assert ds[0] - kap * tp._coth_minus_inv(kap * z / 10) == pytest.approx(q1[0], rel=1e-8)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("variant", ["exact", "bounded"])
@pytest.mark.parametrize("eps,R,s,q", CASES)
def test_law_table_kernel_matches_the_closed_form(n, variant, eps, R, s, q):
    """The kernel law (ExitLaw.control: law table, the engine's kernel) against the Bessel
    closed form (exit_problem.control), through the annulus, next to R (down to 10⁻⁹ of the
    width) and inside the ε-ball down to ε/2: relative error ≤ 10⁻⁸."""
    rng = np.random.default_rng(n)
    M = 5.0 if variant == "bounded" else None
    c = rng.normal(size=n)
    law = ep.ExitLaw(c, eps, R, s=s, variant=variant, M=M, q=q)
    d = rng.normal(size=(300, n))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    rr = np.concatenate(
        [
            rng.uniform(eps, R, 150),
            R - (R - eps) * np.logspace(-9, -1, 100),
            rng.uniform(0.5, 1, 50) * eps,
        ]
    )
    X = c + d * rr[:, None]
    U = ep.control(X, c, eps, R, s=s, variant=variant, M=M, q=q, inner=True)
    Ut = np.array([law.control(np.ascontiguousarray(x)) for x in X])
    err = np.linalg.norm(U - Ut, axis=1) / np.linalg.norm(U, axis=1)
    assert err.max() < 1e-8


def test_bounded_law_is_defined_on_the_outer_sphere():
    eps, R, s, q, M = 0.05, 0.5, 0.1, 10.0, 5.0
    law = ep.ExitLaw(np.zeros(2), eps, R, s=s, variant="bounded", M=M, q=q)
    x = np.array([R, 0.0])
    u = law.control(x)
    # here e^(−M) ψ′_out(R) > |ψ′_in(R)|: near R the outer exit (cost M) is cheaper than the
    # time to reach ε, and the law points outwards
    np.testing.assert_allclose(
        u, ep.control(x, np.zeros(2), eps, R, s=s, variant="bounded", M=M, q=q), rtol=1e-9
    )
    with pytest.raises(InputError):
        ep.ExitLaw(np.zeros(2), eps, R, s=s, q=q).control(np.array([R, 0.0]))


@pytest.mark.parametrize("n", [2, 3])
def test_bounded_outer_exit_probability(n):
    """p_out = e^(−M) ψ_out/ψ_M: 0 on N, 1 on N^c, p_in + p_out = 1 with p_in = ψ_in/ψ_M, and the
    q = 0 formula as q → 0."""
    eps, R, s, M = 0.2, 2.0, 1.0, 3.0
    c = np.zeros(n)
    x = np.zeros((5, n))
    x[:, 0] = [eps, 0.5, 1.0, 1.9, R]
    p = ep.bounded_outer_exit_probability(x, c, eps, R, M, q=2.0, s=s)
    assert p[0] == pytest.approx(0.0, abs=1e-15) and p[-1] == pytest.approx(1.0, rel=1e-12)
    psi_in = ep.hitting_probability(x, c, eps, R, q=2.0, s=s)
    psi_m = ep.hitting_probability(x, c, eps, R, q=2.0, s=s, variant="bounded", M=M)
    np.testing.assert_allclose(psi_in / psi_m + p, 1.0, rtol=1e-12)
    assert np.all(np.diff(p) > 0)
    np.testing.assert_allclose(
        ep.bounded_outer_exit_probability(x, c, eps, R, M, q=1e-10, s=s),
        ep.bounded_outer_exit_probability(x, c, eps, R, M),
        rtol=1e-4,
        atol=1e-12,
    )


@pytest.mark.parametrize("n", [2, 3])
def test_bounded_input_bound_with_q(n):
    """The bound is at least ‖u_M‖ everywhere on a fine radial grid and attained within 10⁻⁶."""
    eps, R, s, q, M = 0.05, 0.5, 0.1, 10.0, 6.0
    b = ep.bounded_input_bound(eps, R, n, s=s, M=M, q=q)
    r = np.concatenate([np.linspace(eps, R, 20001), R - (R - eps) * np.logspace(-12, -2, 2000)])
    x = np.zeros((r.size, n))
    x[:, 0] = r
    u = np.linalg.norm(ep.control(x, np.zeros(n), eps, R, s=s, variant="bounded", M=M, q=q), axis=1)
    assert u.max() <= b * (1 + 1e-9)
    assert u.max() >= b * (1 - 1e-6)


def test_q_zero_keeps_todays_law_bit_for_bit():
    """q = 0 takes the harmonic code path: same params layout and the same bits."""
    rng = np.random.default_rng(3)
    for n in (2, 3):
        c = rng.normal(size=n)
        X = c + rng.normal(size=(50, n)) * 0.5
        X = X[(np.linalg.norm(X - c, axis=1) > 0.2) & (np.linalg.norm(X - c, axis=1) < 2.0)]
        for variant, M in (("exact", None), ("bounded", 4.0)):
            a = ep.ExitLaw(c, 0.2, 2.0, s=0.7, variant=variant, M=M)
            b = ep.ExitLaw(c, 0.2, 2.0, s=0.7, variant=variant, M=M, q=0.0)
            assert np.array_equal(a.params, b.params) and a.params.size == n + 5
            ua = ep.control(X, c, 0.2, 2.0, s=0.7, variant=variant, M=M)
            ub = ep.control(X, c, 0.2, 2.0, s=0.7, variant=variant, M=M, q=0.0)
            assert np.array_equal(ua, ub)
            assert np.array_equal(
                np.array([a.control(np.ascontiguousarray(x)) for x in X]),
                np.array([b.control(np.ascontiguousarray(x)) for x in X]),
            )


def test_bad_time_penalty_is_an_input_error():
    with pytest.raises(InputError, match="q"):
        ep.ExitLaw(np.zeros(2), 0.2, 2.0, s=1.0, q=-1.0)
    with pytest.raises(InputError, match="q"):
        ep.ExitLaw(np.zeros(2), 0.2, 2.0, s=1.0, q=float("nan"))
    with pytest.raises(InputError, match="q"):
        ep.control(np.array([1.0, 0]), np.zeros(2), 0.2, 2.0, s=1.0, variant="paper", q=1.0)
    with pytest.raises(InputError, match="q"):
        ep.mean_exit_time(np.array([1.0, 0]), np.zeros(2), 0.2, 2.0, s=1.0, q=0.0)


@pytest.mark.parametrize("n", [2, 3])
def test_mean_exit_time_solves_the_h_transform_ode(n):
    """E_h[τ] = T with w = ψ T solving (L − q) w = −ψ, w(ε) = w(R) = 0 (the h-transform's
    L_h T = −1 multiplied by ψ): second-order finite differences on 4001 nodes, independent of
    the closed form −∂_q log ψ."""
    from scipy.sparse import diags
    from scipy.sparse.linalg import spsolve

    eps, R, s, q = 0.25, 3.0, 1.0, 2.0
    r = np.linspace(eps, R, 4001)
    h = r[1] - r[0]
    ri = r[1:-1]
    psi = np.exp(tp.penalised_terms(ri, eps, R, n, s * s, q)[0])
    a = 0.5 * s * s
    lo = a * (1 / h**2 - (n - 1) / (2 * h * ri[1:]))
    di = a * (-2 / h**2) - q + 0 * ri
    up = a * (1 / h**2 + (n - 1) / (2 * h * ri[:-1]))
    w = spsolve(diags([lo, di, up], [-1, 0, 1], format="csc"), -psi)
    sel = (ri > 0.5) & (ri < 2.8)
    x = np.zeros((sel.sum(), n))
    x[:, 0] = ri[sel]
    t = ep.mean_exit_time(x, np.zeros(n), eps, R, s=s, q=q)
    np.testing.assert_allclose(w[sel] / psi[sel], t, rtol=1e-4)


def test_drake_controller_command_uses_the_time_penalised_law():
    """The Drake controller's command kernel (systems.closed_form_command on ExitLaw.params)
    gives u = a ∇log ψ and the rate ½ uᵀa⁻¹u of the law with q."""
    from srhc_drake.exitlaw.commands import closed_form_command
    from srhc_drake.systems.controller import ExitTimeController

    s, q = 0.1, 10.0
    ctrl = ExitTimeController(2, s * s * np.eye(2), time_penalty=q)
    assert ctrl.time_penalty == q
    law = ep.ExitLaw(np.zeros(2), 0.05, 0.5, a=s * s * np.eye(2), q=q)
    cmd = np.zeros(3)
    for x in (np.array([0.3, 0.1]), np.array([0.499, 0.0])):
        closed_form_command(x, law.params, False, 1.0 / (s * s), cmd)
        u = ep.control(x, np.zeros(2), 0.05, 0.5, s=s, q=q)
        np.testing.assert_allclose(cmd[:2], u, rtol=1e-8)
        assert cmd[2] == pytest.approx(0.5 * u @ u / (s * s), rel=1e-8)
    with pytest.raises(InputError, match="time_penalty"):
        ExitTimeController(2, np.eye(2), variant="paper", time_penalty=1.0)


def test_cli_time_penalty_flags(capsys):
    from srhc_drake.cli.main import main

    assert main(["run", "keep_in_disc", "--time-penalty", "-1"]) == 2
    assert "--time-penalty" in capsys.readouterr().err
    rc = main(
        [
            "montecarlo",
            "keep_in_disc",
            "--time-penalty",
            "10",
            "--runs",
            "200",
            "--controller",
            "exact",
            "--quiet",
            "--no-verdicts",
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0 and "exact" in out
