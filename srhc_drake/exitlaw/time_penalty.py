"""The time-penalised exit problem: ψ of (L − q)ψ = 0 in the annulus and its law tables.

With a running cost q > 0 (docs/time_penalty.md) the exit problem of :mod:`srhc_drake.exitlaw.closed_form`
becomes (L − q)ψ = 0 in D, ψ = 1 on N, ψ = 0 on N^c, ψ(x) = E^x[e^(−qτ) 1{ζ_τ ∈ N}], and the
optimal law u = a ∇ log ψ. This module holds its closed form in the Bessel basis
(:func:`penalised_terms`: log ψ, d log ψ/dr and ∂_q log ψ of the inner and outer solutions, with
the power series next to the spheres), the bounded ψ_M = ψ_in + e^(−M) ψ_out
(:func:`penalised_radial`), and the law tables that the numba kernels read
(:func:`penalised_table`, :func:`penalised_tables`; :func:`penalised_w`, :func:`control_row_q`).
The public functions of :mod:`srhc_drake.exitlaw.closed_form` (``hitting_probability``, ``control``,
``mean_exit_time``, ``ExitLaw``, …) take ``q`` and call these.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import finite
from srhc_drake.core.errors import InputError
from srhc_drake.core.floats import exp_or_zero
from srhc_drake.core.geometry import law_row_radius, radial_row
from srhc_drake.core.jit import kernel
from srhc_drake.core.variants import BOUNDED

__all__ = [
    "check_time_penalty",
    "control_row_q",
    "FORM_TABLE",
    "penalised_radial",
    "penalised_table",
    "penalised_tables",
    "penalised_terms",
    "penalised_w",
    "penalty_rate",
    "QT_DPSI_R",
    "QT_DR",
    "QT_FORM",
    "QT_HEAD",
    "QT_INVDR",
    "QT_KAPPA",
    "QT_M",
    "QT_NCELL",
    "QT_R0",
    "TABLE_TOLERANCE",
]


# ------------------------------------------------ time penalty q: (L − q)ψ = 0 (docs/time_penalty.md)
#
# With a running cost q ≥ 0 the exit problem is (L − q)ψ = 0 in D, ψ = 1 on N, ψ = 0 on N^c and
# ψ(x) = E^x[e^(−qτ) 1{ζ_τ ∈ N}]; with b = 0, σ = s·I and κ = √(2q)/s its radial solutions are
# r^(−ν)(A I_ν(κr) + B K_ν(κr)), ν = n/2 − 1. With
#     N(r; ρ) = I_ν(κr) K_ν(κρ) − K_ν(κr) I_ν(κρ)
# the inner and outer solutions are
#     ψ_in(r) = (r/ε)^(−ν) N(r; R)/N(ε; R),     ψ_out(r) = (r/R)^(−ν) N(r; ε)/N(R; ε),
# ∂_r log N = ν/r + κ S₁/Ñ and ∂_κ log N = 2ν/κ + (r S₁ − ρ S₂)/Ñ (Bessel recurrences), where
# Ñ, S₁, S₂ are N and its two derivative sums scaled by e^(−|κr − κρ|) (exponentially scaled
# Bessel functions ive/kve, finite for any κr).
def scaled_n(
    nu: float, x: npt.ArrayLike, y: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(log|N|, Ñ, S₁, S₂) of N(x; y) = I_ν(x)K_ν(y) − K_ν(x)I_ν(y), scaled by e^(−|x − y|):
    Ñ = e^(−m) N, S₁ = e^(−m)(I_{ν+1}(x)K_ν(y) + K_{ν+1}(x)I_ν(y)),
    S₂ = e^(−m)(I_ν(x)K_{ν+1}(y) + K_ν(x)I_{ν+1}(y)), m = |x − y| (elementwise; a float64
    ``x`` and ``y`` give float64 scalars)."""
    from scipy.special import ive, kve

    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    m = np.abs(x - y)
    ex = np.exp(x - y - m)  # e^(x−y) e^(−m): 1 or e^(−2m)
    ey = np.exp(y - x - m)
    ix, kx, iy, ky = ive(nu, x), kve(nu, x), ive(nu, y), kve(nu, y)
    ix1, kx1, iy1, ky1 = ive(nu + 1, x), kve(nu + 1, x), ive(nu + 1, y), kve(nu + 1, y)
    nt = ix * ky * ex - kx * iy * ey
    s1 = ix1 * ky * ex + kx1 * iy * ey
    s2 = ix * ky1 * ex + kx * iy1 * ey
    with np.errstate(divide="ignore"):
        return m + np.log(np.abs(nt)), nt, s1, s2


def check_time_penalty(q: Any, field: str = "q") -> float:
    """Validate the running cost q ≥ 0 (finite) and return it as a float (errors name ``field``)."""
    from srhc_drake.core.limits import MAX_TIME_PENALTY

    q = finite(field, q)
    if q < 0:
        raise InputError(field, f"must be non-negative, got {q}")
    if q > MAX_TIME_PENALTY:
        raise InputError(
            field,
            f"must be at most {MAX_TIME_PENALTY:g} (the law's table needs 2κ(R − ε) cells, "
            f"κ = √(2q)/s; docs/limits.md), got {q:g}",
        )
    return q


def penalty_rate(q: float, s2: float) -> float:
    """κ = √(2q)/s (s² = ``s2``): the decay rate of the radial solutions of (L − q)ψ = 0."""
    return math.sqrt(2.0 * q / s2)


def penalised_terms(
    r: npt.ArrayLike, eps: float, R: float, n: int, s2: float, q: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form radial terms of the time-penalised exit problem at radii r (array), q > 0:

    (log ψ_in, d log ψ_in/dr, ∂_q log ψ_in, log ψ_out, d log ψ_out/dr, ∂_q log ψ_out).

    ψ_in(r) = E[e^(−qτ); inner exit] = (r/ε)^(−ν) N(r; R)/N(ε; R) and
    ψ_out(r) = E[e^(−qτ); outer exit] = (r/R)^(−ν) N(r; ε)/N(R; ε) (module comment above);
    d log N/dr = ν/r + κ S₁/Ñ, so d log ψ/dr = κ S₁/Ñ (the ν/r cancel), and
    ∂_q = (1/(s²κ)) ∂_κ with ∂_κ log N = 2ν/κ + (r S₁ − ρ S₂)/Ñ. Evaluated with exponentially
    scaled Bessel functions, finite for κR up to 10³ and beyond.
    """
    kap = penalty_rate(q, s2)
    nu = n / 2.0 - 1.0
    r = np.asarray(r, dtype=float)
    x, a, b = kap * r, kap * eps, kap * R
    dq = 1.0 / (s2 * kap)
    # inner solution: N(·; R), normalised at ε
    lr, nr, s1r, s2r = scaled_n(nu, x, b)
    le, ne, s1e, s2e = scaled_n(nu, np.float64(a), np.float64(b))
    with np.errstate(divide="ignore", invalid="ignore"):
        log_in = -nu * np.log(r / eps) + lr - le
        dl_in = kap * s1r / nr
        dk_in = (r * s1r - R * s2r) / nr - (eps * s1e - R * s2e) / ne
        # outer solution: N(·; ε), normalised at R
        lo, no, s1o, s2o = scaled_n(nu, x, np.float64(a))
        lR, nR, s1R, s2R = scaled_n(nu, np.float64(b), np.float64(a))
        log_out = -nu * np.log(r / R) + lo - lR
        dl_out = kap * s1o / no
        dk_out = (r * s1o - eps * s2o) / no - (R * s1R - eps * s2R) / nR
    return log_in, dl_in, dq * dk_in, log_out, dl_out, dq * dk_out


def _log_abs_sinh(x):
    """log|sinh x| = |x| + log((1 − e^(−2|x|))/2), finite for any |x| > 0."""
    ax = np.abs(x)
    return ax + np.log(-0.5 * np.expm1(-2.0 * ax))


# layout of a law-table row (``penalised_table``), read by the numba kernels below
QT_KAPPA, QT_FORM, QT_M, QT_R0, QT_INVDR, QT_DR, QT_NCELL, QT_DPSI_R = range(8)
QT_HEAD = 9  # (one spare)
FORM_TABLE = 2.0
#: largest relative error of the law-table splines at their cell midpoints (checked on build)
TABLE_TOLERANCE = 1e-9


def _coth_minus_inv(x):
    """coth x − 1/x, by its Taylor series Σ 2^(2k) B_2k x^(2k−1)/(2k)! for |x| < 1/2."""
    x = np.asarray(x, dtype=float)
    x2 = x * x
    series = x * (
        1 / 3
        + x2
        * (-1 / 45 + x2 * (2 / 945 + x2 * (-1 / 4725 + x2 * (2 / 93555 - x2 * 1382 / 638512875))))
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        direct = 1.0 / np.tanh(x) - 1.0 / x
    return np.where(np.abs(x) < 0.5, series, direct)


def _sphere_series(rho, n, kap, sign, z, terms=64):
    """(S′/S, log S) of ψ = z S(z), the solution of ψ″ + (n − 1)/r ψ′ = κ² ψ that vanishes at the
    sphere r = ρ, with z = r − ρ (sign = +1) or z = ρ − r (sign = −1) and S(0) = 1: from
    (ρ + sign·z) ψ_zz + sign (n − 1) ψ_z − κ² (ρ + sign·z) ψ = 0, the coefficients of ψ = Σ a_k z^k
    obey a_(j+2) = (−sign (j+1)(j+n−1) a_(j+1) + κ² ρ a_j + sign κ² a_(j−1)) / (ρ (j+2)(j+1))."""
    a = np.zeros(terms + 1)
    a[1] = 1.0
    k2 = kap * kap
    for j in range(terms - 1):
        prev = a[j - 1] if j >= 1 else 0.0
        a[j + 2] = (
            -sign * (j + 1) * (j + n - 1) * a[j + 1] + k2 * rho * a[j] + sign * k2 * prev
        ) / (rho * (j + 2) * (j + 1))
    sv = np.zeros_like(z)
    dv = np.zeros_like(z)
    for k in range(terms, 0, -1):  # S = Σ a_k z^(k−1), S′ = Σ (k−1) a_k z^(k−2)
        sv = sv * z + a[k]
        if k >= 2:
            dv = dv * z + (k - 1) * a[k]
    return dv / sv, np.log(sv)


def _smooth_parts(r, eps, R, n, s2, q):
    """P′, Q′ and Q − P at radii r, where ψ_in = sinh(κ(R − r)) e^P and ψ_out = sinh(κ(r − ε)) e^Q:
    P′ = d log ψ_in/dr + κ coth(κ(R − r)), Q′ = d log ψ_out/dr − κ coth(κ(r − ε)) (smooth through
    both spheres: the 1-D factor carries the boundary layers of width 1/κ).

    Next to a sphere the Bessel form loses digits (ψ is a difference of two terms that agree to
    κ·distance), so there the power series of ψ about the sphere (:func:`_sphere_series`) is used:
    ψ_in = |ψ′_in(R)| d S(d), d = R − r, gives P′ = −S′/S + κ (coth κd − 1/(κd)) and
    P = log|ψ′_in(R)| + log S + log(κd/sinh κd) − log κ; likewise about ε for ψ_out."""
    shape = np.shape(r)
    r = np.atleast_1d(np.asarray(r, dtype=float)).reshape(-1)
    kap = penalty_rate(q, s2)
    nu = n / 2.0 - 1.0
    log_in, dl_in, _, log_out, dl_out, _ = penalised_terms(r, eps, R, n, s2, q)
    d, e = R - r, r - eps
    with np.errstate(divide="ignore", invalid="ignore"):
        p1 = dl_in + kap / np.tanh(kap * d)
        q1 = dl_out - kap / np.tanh(kap * e)
        p0 = log_in - _log_abs_sinh(kap * d)
        q0 = log_out - _log_abs_sinh(kap * e)
    near_r, near_e = _near_spheres(d, e, eps, R, kap)
    le = scaled_n(nu, np.float64(kap * eps), np.float64(kap * R))[0]
    lr = scaled_n(nu, np.float64(kap * R), np.float64(kap * eps))[0]
    if np.any(near_r):
        z = d[near_r]
        ds, ls = _sphere_series(R, n, kap, -1.0, z)
        p1[near_r] = -ds + kap * _coth_minus_inv(kap * z)
        log_a = -nu * math.log(R / eps) - math.log(R) - le  # log|ψ′_in(R)|
        p0[near_r] = log_a + ls + _log_x_over_sinh(kap * z) - math.log(kap)
    if np.any(near_e):
        z = e[near_e]
        ds, ls = _sphere_series(eps, n, kap, 1.0, z)
        q1[near_e] = ds - kap * _coth_minus_inv(kap * z)
        log_b = -nu * math.log(eps / R) - math.log(eps) - lr  # log ψ′_out(ε)
        q0[near_e] = log_b + ls + _log_x_over_sinh(kap * z) - math.log(kap)
    return p1.reshape(shape), q1.reshape(shape), (q0 - p0).reshape(shape)


def _near_spheres(d, e, eps, R, kap):
    """The radii where the Bessel form has lost more than ~1e-11 relative (1e-16 R/(κ d²) >
    1e-11): within min(0.3 R, 1/κ, √(10⁻⁵ R/κ)) of R (d = R − r) and min(ε/2, 1/κ, √(10⁻⁵ ε/κ))
    of ε (e = r − ε); there the power series about the sphere is used."""
    near_r = np.abs(d) < min(0.3 * R, 1.0 / kap, math.sqrt(1e-5 * R / kap))
    near_e = np.abs(e) < min(0.5 * eps, 1.0 / kap, math.sqrt(1e-5 * eps / kap))
    return near_r, near_e


def _sphere_logs(r, eps, R, n, s2, q, log_in, log_out):
    """log ψ_in and log ψ_out of :func:`penalised_terms` with the cancellation next to the sphere
    where each vanishes removed (issue 25 item 12: at d/R = 10⁻⁹ the Bessel difference N(r; R)
    kept ~10⁻⁷ relative). There the power series of :func:`_sphere_series` about the sphere
    gives ψ without a difference: ψ_in = |ψ′_in(R)| d S(d), d = R − r, with
    |ψ′_in(R)| = (R/ε)^(−ν)/(R |N(ε; R)|) (the Wronskian, :func:`penalised_table`), and
    ψ_out = ψ′_out(ε) e S(e), e = r − ε, ψ′_out(ε) = (ε/R)^(−ν)/(ε |N(R; ε)|); elsewhere the
    Bessel form is kept bit for bit."""
    kap = penalty_rate(q, s2)
    nu = n / 2.0 - 1.0
    r = np.asarray(r, dtype=float)
    log_in = np.array(log_in, dtype=float, copy=True)
    log_out = np.array(log_out, dtype=float, copy=True)
    d, e = R - r, r - eps
    near_r, near_e = _near_spheres(d, e, eps, R, kap)
    near_r &= d > 0
    near_e &= e > 0
    if np.any(near_r):
        le = scaled_n(nu, np.float64(kap * eps), np.float64(kap * R))[0]
        z = d[near_r]
        ls = _sphere_series(R, n, kap, -1.0, z)[1]
        log_in[near_r] = -nu * math.log(R / eps) - math.log(R) - le + ls + np.log(z)
    if np.any(near_e):
        lr = scaled_n(nu, np.float64(kap * R), np.float64(kap * eps))[0]
        z = e[near_e]
        ls = _sphere_series(eps, n, kap, 1.0, z)[1]
        log_out[near_e] = -nu * math.log(eps / R) - math.log(eps) - lr + ls + np.log(z)
    return log_in, log_out


def _log_x_over_sinh(x):
    """log(x/sinh x) (= 0 at x = 0), for |x| small or large."""
    x = np.abs(np.asarray(x, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.log(np.where(x > 0, x / np.sinh(np.minimum(x, 700.0)), 1.0))
        large = np.log(x) - _log_abs_sinh(x)
    return np.where(x < 1.0, small, large)


def _table_parts(
    r: npt.ArrayLike, eps: float, R: float, n: int, s2: float, q: float, bounded: bool
) -> tuple[np.ndarray, ...]:
    """The tabulated functions: F = d log ψ_in/dr + 1/(R − r) = P′ − κ (coth κd − 1/(κd)) for the
    exact law; P′, Q′, Q − P for the bounded one (:func:`_smooth_parts`)."""
    pp, qp, qmp = _smooth_parts(r, eps, R, n, s2, q)
    if bounded:
        return pp, qp, qmp
    kap = penalty_rate(q, s2)
    return (pp - kap * _coth_minus_inv(kap * (R - np.asarray(r, dtype=float))),)


def penalised_table(
    eps: float, R: float, n: int, s2: float, q: float, M: float | None = None
) -> np.ndarray:
    """The law-table row of one domain for the numba kernels (:func:`penalised_w`), q > 0.

    Header (``QT_*``): κ, the form (splines), M (0 for the exact law), the spline grid (first
    node, 1/Δ, Δ, cells) and |dψ_in/dr| at R. Blocks of 4 polynomial coefficients per cell follow:
    for the exact law one, F = d log ψ_in/dr + 1/(R − r) (smooth through R: the singular −1/(R − r)
    is exact in the kernel, the boundary layer of width 1/κ is resolved by the grid); for the
    bounded law three, P′, Q′ and Q − P of :func:`_smooth_parts`. Not-a-knot cubic splines on a
    uniform grid from ε/4 to R + 2Δ with ε and R half-way between nodes, refined until the error at
    0.3 and 0.7 of every cell in [ε/2, R + Δ] is below ``TABLE_TOLERANCE`` relative to the scale
    κ + n/r; below ε/4 the values are frozen, where only a predictor of the integrator can land
    (as in :mod:`srhc_drake.exitlaw.numerical`).
    """
    from scipy.interpolate import CubicSpline

    q = check_time_penalty(q)
    if q <= 0:
        raise InputError("q", "a law table is for q > 0 (q = 0 is the harmonic law)")
    kap = penalty_rate(q, s2)
    em = 0.0 if M is None else float(M)
    bounded = em > 0
    # |ψ_in′(R)| = (R/ε)^(−ν) |∂_r N(R; R)|/|N(ε; R)| with ∂_r N(R; R) = κ W(κR) = 1/R
    # (Wronskian I_ν K_ν′ − I_ν′ K_ν = −1/x)
    nu = n / 2.0 - 1.0
    le = scaled_n(nu, np.float64(kap * eps), np.float64(kap * R))[0]
    dpsi_r = float(np.exp(-nu * math.log(R / eps) - math.log(R) - le))
    head = np.zeros(QT_HEAD)
    head[QT_KAPPA], head[QT_M], head[QT_DPSI_R] = kap, em, dpsi_r
    head[QT_FORM] = FORM_TABLE
    # Δ ≤ ε/8 (the first node lies in [ε/4, ε/2)) and Δ ≤ 1/(2κ) (the boundary layer)
    need = max(8 * (R - eps) / eps, 2 * kap * (R - eps))
    if not need <= 1 << 18:  # more cells than the refinement below may reach (NaN, inf included)
        raise InputError(
            "q",
            f"the law table would need {need:.3g} cells (κ(R − ε) = {kap * (R - eps):.3g}), "
            "more than 2^18: q too large for this domain",
        )
    cells = max(256, math.ceil(8 * (R - eps) / eps), math.ceil(2 * kap * (R - eps)))
    while True:
        dr = (R - eps) / cells
        j0 = math.floor(0.75 * eps / dr + 0.5)
        j1 = cells + 3
        nodes = eps + (np.arange(-j0, j1) + 0.5) * dr
        vals = _table_parts(nodes, eps, R, n, s2, q, bounded)
        splines = [CubicSpline(nodes, v, bc_type="not-a-knot") for v in vals]
        mids = np.concatenate([nodes[:-1] + 0.3 * dr, nodes[:-1] + 0.7 * dr])
        mids = mids[(mids >= 0.5 * eps) & (mids <= R + dr)]
        exact = _table_parts(mids, eps, R, n, s2, q, bounded)
        scale = kap + n / mids
        err = max(float(np.max(np.abs(sp(mids) - ex) / scale)) for sp, ex in zip(splines, exact))
        if err <= TABLE_TOLERANCE or cells >= 1 << 18:
            break
        cells *= 2
    if not err <= TABLE_TOLERANCE:
        raise InputError("q", f"law table not resolved (midpoint error {err:.2g}); q too large")
    head[QT_R0], head[QT_DR], head[QT_INVDR] = nodes[0], dr, 1.0 / dr
    head[QT_NCELL] = nodes.size - 1
    blocks = [np.ascontiguousarray(sp.c.T).reshape(-1) for sp in splines]
    return np.concatenate([head, *blocks])


@kernel(inline=True)
def _table_value(tab, k, block, r):
    """The cubic spline ``block`` of law table ``tab[k]`` at r (frozen below the first node)."""
    x = (r - tab[k, QT_R0]) * tab[k, QT_INVDR]
    nc = int(tab[k, QT_NCELL])
    if x <= 0.0:
        i = 0
        dx = 0.0
    else:
        i = int(x)
        if i >= nc:
            i = nc - 1
        dx = r - (tab[k, QT_R0] + i * tab[k, QT_DR])
    o = QT_HEAD + 4 * (block * nc + i)
    return ((tab[k, o] * dx + tab[k, o + 1]) * dx + tab[k, o + 2]) * dx + tab[k, o + 3]


@kernel(inline=True)
def penalised_w(r, eps, R, tab, k):
    """w = (1/r) d log ψ/dr of the time-penalised law (q > 0) from row k of the law tables
    ``tab`` (2-D: one :func:`penalised_table` row per domain, padded; indexed, never sliced, so
    that the engine's threads share it without reference counting).

    exact (tab[QT_M] = 0): d log ψ_in/dr = F(r) − 1/d, d = R − r, F the spline, so
    w = (F d − 1)/(d r): one spline and one division (no transcendental function).

    bounded (M > 0): ψ_M = ψ_in + e^(−M) ψ_out = e^(κd + P) sh_d + e^(−M) e^(κ|e| + Q) sh_e with
    e = r − ε, sh_x = sinh(κx) e^(−κ|x|), ch_x = cosh(κx) e^(−κ|x|), so with
    λ = κ(|e| − d) + (Q − P) − M (one of the two terms factored out, whichever is larger)

        d log ψ_M/dr = (−κ ch_d + P′ sh_d + e^λ (κ ch_e + Q′ sh_e)) / (sh_d + e^λ sh_e)

    (splines P′, Q′, Q − P; two expm1 and one exp).
    """
    d = R - r
    M = tab[k, QT_M]
    if M == 0.0:
        return (_table_value(tab, k, 0, r) * d - 1.0) / (d * r)
    kap = tab[k, QT_KAPPA]
    pp = _table_value(tab, k, 0, r)
    e = r - eps
    ae = abs(e)
    e1 = math.expm1(-2.0 * kap * d)
    shd = -0.5 * e1
    chd = 1.0 + 0.5 * e1
    e2 = math.expm1(-2.0 * kap * ae)
    she = -0.5 * e2 if e >= 0.0 else 0.5 * e2
    che = 1.0 + 0.5 * e2
    qp = _table_value(tab, k, 1, r)
    lam = kap * (ae - d) + _table_value(tab, k, 2, r) - M
    a_in = pp * shd - kap * chd
    a_out = kap * che + qp * she
    if lam <= 0.0:
        y = exp_or_zero(lam)
        return (a_in + y * a_out) / ((shd + y * she) * r)
    z = exp_or_zero(-lam)
    return (z * a_in + a_out) / ((z * shd + she) * r)


@kernel(inline=True)
def control_row_q(X, i, c, eps, R, s2, tab, k, U):
    """:func:`srhc_drake.exitlaw.closed_form.control_row` for the time-penalised law of row k of the law tables ``tab`` (q > 0):
    u = s² w (x − c)
    with w from :func:`penalised_w`; returns d log ψ/dr (0 at the centre, NaN outside; the bounded
    law is defined on r = R)."""
    r = law_row_radius(X, i, c, R, tab[k, QT_M] > 0.0, U)
    if not r > 0.0:  # the centre (0) or outside (NaN): U[i] written
        return r
    w = penalised_w(r, eps, R, tab, k)
    radial_row(X, i, c, s2 * w, U)
    return w * r


def penalised_radial(
    r: npt.ArrayLike, eps: float, R: float, n: int, s2: float, q: float, code: int, M: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(log ψ, d log ψ/dr, ∂_q log ψ) at radii r for q > 0: ψ = ψ_in (exact) or
    ψ_M = ψ_in + e^(−M) ψ_out (bounded). d log ψ/dr is the formula of :func:`penalised_w` on the
    smooth parts of :func:`_smooth_parts` (accurate next to both spheres), log ψ_in and log ψ_out
    from :func:`penalised_terms` with the series next to the sphere where each vanishes
    (:func:`_sphere_logs`), ∂_q log ψ from :func:`penalised_terms`."""
    r = np.asarray(r, dtype=float)
    log_in, _, dq_in, log_out, _, dq_out = penalised_terms(r, eps, R, n, s2, q)
    log_in, log_out = _sphere_logs(r, eps, R, n, s2, q, log_in, log_out)
    pp, qp, qmp = _smooth_parts(r, eps, R, n, s2, q)
    kap = penalty_rate(q, s2)
    d = R - r
    e1 = np.expm1(-2.0 * kap * d)
    with np.errstate(divide="ignore", invalid="ignore"):
        if code != BOUNDED:
            return log_in, pp + kap * (2.0 + e1) / e1, dq_in
        e = r - eps
        ae = np.abs(e)
        e2 = np.expm1(-2.0 * kap * ae)
        shd, chd = -0.5 * e1, 1.0 + 0.5 * e1
        she, che = np.where(e >= 0, -0.5 * e2, 0.5 * e2), 1.0 + 0.5 * e2
        lam = kap * (ae - d) + qmp - M
        a_in, a_out = pp * shd - kap * chd, kap * che + qp * she
        y = np.exp(np.minimum(lam, 0.0))
        z = np.exp(-np.maximum(lam, 0.0))
        dl = np.where(
            lam <= 0, (a_in + y * a_out) / (shd + y * she), (z * a_in + a_out) / (z * shd + she)
        )
        log_m = np.logaddexp(log_in, -M + log_out)
        w_in = np.exp(log_in - log_m)
        w_out = np.exp(-M + log_out - log_m)
        dq = w_in * dq_in + np.where(w_out > 0, w_out * dq_out, 0.0)
    return log_m, dl, dq


@functools.lru_cache(maxsize=256)
def _cached_table(eps: float, R: float, n: int, s2: float, q: float, M: float | None) -> np.ndarray:
    t = penalised_table(eps, R, n, s2, q, M)
    t.setflags(write=False)
    return t


def penalised_tables(
    eps: float | Sequence[float],
    R: float | Sequence[float],
    n: int,
    s2: float,
    q: float,
    M: float | None = None,
) -> np.ndarray:
    """The law tables of several domains (radii ``eps``, ``R``), one :func:`penalised_table` row
    each, zero-padded to one 2-D array for the kernels (each row is read through its own header);
    tables are cached per (ε, R, n, s², q, M)."""
    rows = [
        _cached_table(
            float(e), float(r), int(n), float(s2), float(q), None if M is None else float(M)
        )
        for e, r in zip(np.atleast_1d(eps), np.atleast_1d(R))
    ]
    out = np.zeros((len(rows), max(r.size for r in rows)))
    for i, r in enumerate(rows):
        out[i, : r.size] = r
    return out
