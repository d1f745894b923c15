"""Unit tests of the closed-form exit problem (srhc_drake.exitlaw.closed_form)."""

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw import closed_form as ep

EPS, R = 0.2, 2.0


def _laplacian(f, x, h=1e-4):
    n = x.size
    return sum((f(x + h * e) - 2 * f(x) + f(x - h * e)) / h**2 for e in np.eye(n))


def _points(n, rng, k=8):
    """Random points in the annulus EPS < r < R, away from both spheres."""
    d = rng.normal(size=(k, n))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = rng.uniform(EPS + 0.1, R - 0.1, size=(k, 1))
    return d * r


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_exact_g_is_harmonic_with_dirichlet_data(n):
    rng = np.random.default_rng(n)
    c = np.zeros(n)

    def g(x):
        return float(ep.hitting_probability(x, c, EPS, R)[()])

    for x in _points(n, rng):
        assert abs(_laplacian(g, x)) < 1e-4
    e1 = np.eye(n)[0]
    assert ep.hitting_probability(EPS * e1, c, EPS, R) == pytest.approx(1.0, abs=1e-12)
    assert ep.radial_hitting_probability(R, EPS, R, n) == pytest.approx(0.0, abs=1e-12)


def test_paper_expression_is_not_harmonic_in_2d():
    """docs/mathematics.md: ½Δ of (R − r)/(R − ε) is −1/(2 r (R − ε)) in 2-D, not zero."""
    c = np.zeros(2)
    x = np.array([0.7, -0.4])
    r = np.linalg.norm(x)

    def g(y):
        return float(ep.hitting_probability(y, c, EPS, R, variant="paper")[()])

    half_lap = 0.5 * _laplacian(g, x)
    assert half_lap == pytest.approx(-1.0 / (2 * r * (R - EPS)), rel=1e-4)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("variant", ["exact", "paper", "bounded"])
def test_control_is_a_grad_log_g_by_finite_differences(n, variant):
    rng = np.random.default_rng(10 + n)
    c = rng.normal(size=n)
    s = 0.7

    def logg(y):
        return float(np.log(ep.hitting_probability(y, c, EPS, R, variant=variant, M=3.0))[()])

    for x in _points(n, rng) + c:
        u = ep.control(x, c, EPS, R, s=s, variant=variant, M=3.0)
        h = 1e-6
        fd = np.array([(logg(x + h * e) - logg(x - h * e)) / (2 * h) for e in np.eye(n)])
        np.testing.assert_allclose(u, s**2 * fd, rtol=1e-6, atol=1e-8)


def test_bounded_g_is_harmonic_and_between_exp_minus_m_and_one():
    c = np.zeros(2)
    M = 4.0

    def gm(y):
        return float(ep.hitting_probability(y, c, EPS, R, variant="bounded", M=M)[()])

    for x in _points(2, np.random.default_rng(3)):
        assert abs(_laplacian(gm, x)) < 1e-4
    r = np.linspace(EPS, R, 101)
    g = ep.radial_hitting_probability(r, EPS, R, 2, variant="bounded", M=M)
    assert g.min() == pytest.approx(math.exp(-M))
    assert g.max() == pytest.approx(1.0)


def test_bounded_outer_exit_probability_boundary_values_and_monotone():
    c = np.zeros(3)
    r = np.linspace(EPS, R, 50)
    x = np.outer(r, np.eye(3)[1])
    p = ep.bounded_outer_exit_probability(x, c, EPS, R, M=2.0)
    assert p[0] == pytest.approx(0.0, abs=1e-12)
    assert p[-1] == pytest.approx(1.0)
    assert np.all(np.diff(p) > 0)
    # larger penalties make outer exits rarer at every interior point
    p5 = ep.bounded_outer_exit_probability(x[1:-1], c, EPS, R, M=5.0)
    assert np.all(p5 < p[1:-1])


@pytest.mark.parametrize("n", [1, 2, 3])
def test_bounded_input_bound_dominates_a_dense_evaluation(n):
    M, s = 3.0, 1.3
    c = np.zeros(n)
    r = np.linspace(EPS, R, 20001)
    x = np.outer(r, np.eye(n)[0])
    dense = np.linalg.norm(ep.control(x, c, EPS, R, s=s, variant="bounded", M=M), axis=1).max()
    bound = ep.bounded_input_bound(EPS, R, n, s=s, M=M)
    assert bound >= dense * (1 - 1e-9)
    assert bound <= dense * (1 + 1e-6)


def test_unbounded_control_grows_like_inverse_distance_to_outer_sphere():
    c = np.zeros(2)
    for d in (1e-3, 1e-6, 1e-9):
        u = ep.control(np.array([R - d, 0.0]), c, EPS, R)
        assert np.isfinite(u).all()
        assert -u[0] * d == pytest.approx(1.0, rel=1e-2)


def test_exit_law_matches_vectorized_control_and_writes_into_buffer():
    law = ep.ExitLaw([1.0, -2.0, 0.5], EPS, R, s=0.5, variant="bounded", M=2.0)
    x = np.array([1.5, -1.2, 0.9])
    out = np.empty(3)
    u = law.control(x, out)
    assert u is out
    np.testing.assert_allclose(
        u, ep.control(x, law.center, EPS, R, s=0.5, variant="bounded", M=2.0), rtol=1e-14
    )
    np.testing.assert_allclose(law.cost(x), -np.log(law.g(x)))
    np.testing.assert_allclose(law.control(law.center), 0.0)


def test_mission_failure_probability():
    assert ep.mission_failure_probability([0.0, 0.0]) == 0.0
    assert ep.mission_failure_probability([0.1, 0.2]) == pytest.approx(1 - 0.9 * 0.8)
    with pytest.raises(InputError, match="per_domain"):
        ep.mission_failure_probability([1.5])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"eps": 2.0}, "eps"),
        ({"eps": -0.1}, "eps"),
        ({"eps": float("nan")}, "eps"),
        ({"R": float("inf")}, "R"),
        ({"x": [5.0, 0.0]}, "x"),
        ({"x": [0.05, 0.0]}, "x"),
        ({"x": [float("nan"), 0.0]}, "x"),
        ({"x": [1.0, 0.0, 0.0]}, "x"),
        ({"variant": "optimal"}, "variant"),
        ({"variant": "bounded", "M": None}, "M"),
        ({"variant": "bounded", "M": -1.0}, "M"),
        ({"a": [[1.0, 0.0], [0.0, -1.0]]}, "a"),
        ({"a": [[1.0, 0.0], [0.0, 2.0]]}, "a"),
        ({"s": 0.0}, "s"),
    ],
)
def test_validation_names_the_argument(kwargs, field):
    args = {"x": [1.0, 0.0], "center": [0.0, 0.0], "eps": EPS, "R": R}
    args.update(kwargs)
    x, c, e, rr = (args.pop(k) for k in ("x", "center", "eps", "R"))
    with pytest.raises(InputError) as info:
        ep.control(x, c, e, rr, **args)
    assert info.value.field == field
    assert isinstance(info.value, ValueError)


def test_exit_law_rejects_points_outside():
    law = ep.ExitLaw([0.0, 0.0], EPS, R)
    with pytest.raises(InputError, match="outside"):
        law.control(np.array([3.0, 0.0]))


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("variant", ["exact", "paper", "bounded"])
def test_radial_w_is_dlogg_over_r(n, variant):
    """The cheap kernel w = (1/r) d log g/dr (with its per-domain κ) against radial_dlogg, from
    ε/4 to the outer sphere (down to 10⁻¹² below R, and at R for bounded), M small to large."""
    code = ep.VARIANTS[variant]
    r = np.concatenate([np.linspace(EPS / 4, R, 500)[:-1], R - np.logspace(-12, -1, 40)])
    for M in (0.01, 2.0, 50.0):
        kappa = ep.law_offset(EPS, R, n, code, M)
        if variant != "bounded":
            assert kappa == 0.0
        w = np.array([ep.radial_w(x, R, n, code, kappa) for x in r])
        dl = np.array([ep.radial_dlogg(x, EPS, R, n, code, M) for x in r])
        np.testing.assert_allclose(w * r, dl, rtol=1e-12)
        if variant == "bounded":  # finite at r = R: d log g_M/dr = (1 − e^−M) g'(R) / e^−M
            gp = ep.radial_terms(R, EPS, R, n, ep.EXACT, 0.0)[3]
            expect = -math.expm1(-M) * gp / math.exp(-M)
            assert ep.radial_w(R, R, n, code, kappa) * R == pytest.approx(expect, rel=1e-12)


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("variant", ["exact", "paper", "bounded"])
def test_radial_w_sq_is_radial_w(n, variant):
    """The engine's form from r² against radial_dlogg/r: to 1e-12 where R − r ≥ 10⁻⁴; closer to R
    within the conditioning of R² − r² (the rounding of r², 2⁻⁵³ R²/(R² − r²) relative, which r =
    √r² carries into R − r too)."""
    code = ep.VARIANTS[variant]
    r = np.concatenate([np.linspace(EPS / 4, R, 500)[:-1], R - np.logspace(-12, -1, 40)])
    for M in (0.01, 2.0, 50.0):
        kappa = ep.law_offset(EPS, R, n, code, M)
        lam = ep.law_log_offset(R, n, code, kappa)
        w = np.array([ep.radial_w_sq(x, x * x, R, n, code, kappa, lam) for x in r])
        dl = np.array([ep.radial_dlogg(x, EPS, R, n, code, M) for x in r])
        tol = np.maximum(1e-12, 8 * 2.0**-53 * R * R / (R * R - r * r))
        assert np.all(np.abs(w * r / dl - 1) <= tol)
        if variant == "bounded":
            assert math.isfinite(ep.radial_w_sq(R, R * R, R, n, code, kappa, lam))
