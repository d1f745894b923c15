"""ψ of the time-penalised exit problem next to the spheres (issue 25 item 12), against an
independent high-precision computation (mpmath, 40 digits) of the closed form of
docs/time_penalty.md: ψ_in(r) = (r/ε)^(−ν) N(r; R)/N(ε; R), ψ_out(r) = (r/R)^(−ν) N(r; ε)/N(R; ε),
N(x; y) = I_ν(κx)K_ν(κy) − K_ν(κx)I_ν(κy), κ = √(2q)/s, ν = n/2 − 1.

The Bessel difference N(r; R) cancels as r → R: before the series form it kept only ~10⁻⁷
relative at d/R = 10⁻⁹ (1.5·10⁻⁸ … 7.6·10⁻⁸ measured, 3·10⁻⁴ at 10⁻¹²). The tolerance 10⁻¹²
leaves four digits above the ~10⁻¹⁵ the series gives and is four digits below the old error.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

from srhc_drake.exitlaw import closed_form as cf
from srhc_drake.exitlaw import time_penalty as tp

CASES = [  # (eps, R, s, q): κR from 1.8 to 60
    (0.2, 1.3, 1.0, 1.0),
    (0.25, 2.0, 0.5, 3.0),
    (0.05, 0.8, 0.1, 0.5),
    (0.3, 3.0, 1.0, 200.0),
]
RELS = np.geomspace(1e-13, 0.3, 12)
TOL = 1e-12


def _n(nu, kap, x, y):
    ix, kx = mp.besseli(nu, kap * x), mp.besselk(nu, kap * x)
    return ix * mp.besselk(nu, kap * y) - kx * mp.besseli(nu, kap * y)


def _reference(r, eps, R, n, s, q):
    with mp.workdps(40):
        kap = mp.sqrt(2 * mp.mpf(q)) / mp.mpf(s)
        nu = mp.mpf(n) / 2 - 1
        r, eps, R = mp.mpf(r), mp.mpf(eps), mp.mpf(R)
        psi_in = (r / eps) ** (-nu) * _n(nu, kap, r, R) / _n(nu, kap, eps, R)
        psi_out = (r / R) ** (-nu) * _n(nu, kap, r, eps) / _n(nu, kap, R, eps)
        return psi_in, psi_out


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("case", CASES)
def test_psi_next_to_the_outer_sphere(n, case):
    eps, R, s, q = case
    r = R * (1.0 - RELS)
    got = cf.radial_hitting_probability(r, eps, R, n, q=q, s=s)
    ref = [_reference(x, eps, R, n, s, q)[0] for x in r]
    err = max(float(abs(mp.mpf(g) / w - 1)) for g, w in zip(got, ref))
    assert err < TOL, err


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("case", CASES)
def test_psi_out_next_to_the_inner_sphere(n, case):
    eps, R, s, q = case
    r = eps * (1.0 + RELS * min(1.0, (R - eps) / eps / 2))
    log_in, _, _, log_out, _, _ = tp.penalised_terms(r, eps, R, n, s * s, q)
    _, log_out = tp._sphere_logs(r, eps, R, n, s * s, q, log_in, log_out)
    ref = [_reference(x, eps, R, n, s, q)[1] for x in r]
    err = max(float(abs(mp.exp(mp.mpf(g)) / w - 1)) for g, w in zip(log_out, ref))
    assert err < TOL, err


def test_bessel_form_kept_away_from_the_spheres():
    """Away from both spheres the values are those of the Bessel form, unchanged."""
    eps, R, s, q = CASES[0]
    r = np.linspace(0.4, 1.0, 7)
    log_in, _, _, log_out, _, _ = tp.penalised_terms(r, eps, R, 2, s * s, q)
    a, b = tp._sphere_logs(r, eps, R, 2, s * s, q, log_in, log_out)
    assert np.array_equal(a, log_in) and np.array_equal(b, log_out)
