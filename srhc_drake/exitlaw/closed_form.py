"""Closed-form exit problem of an annulus domain and the exit-time optimal control law.

For the auxiliary (uncontrolled) process dζ = σ dW with σ = s·I and b = 0 (paper Section III) in the
annulus D = {ε < r < R}, r = ‖x − c‖, the generator is L = (s²/2) Δ and the probability of exiting
through the inner sphere N = {r = ε} before the outer sphere N^c = {r = R},

    g(x) = P^x[ζ(τ_D) ∈ N],        L g = 0 in D,  g = 1 on N,  g = 0 on N^c      (paper (10), (12))

is the radial harmonic function (docs/mathematics.md)

    n = 1:   g(r) = (R − r) / (R − ε)
    n = 2:   g(r) = log(R/r) / log(R/ε)
    n ≥ 3:   g(r) = (r^(2−n) − R^(2−n)) / (ε^(2−n) − R^(2−n)).

Fleming's logarithmic transform (paper (9)–(11), refs [9], [10]) gives the optimal cost
I = −log g and the optimal feedback

    u(x) = −a ∇I(x) = a ∇ log g(x) = s² (d log g/dr) (x − c)/r,        a = σσᵀ = s² I,

which is the Doob h-transform with h = g: the controlled process exits through N with probability
one and E^x[∫ ½ uᵀ a⁻¹ u dt] = I(x).

Variants, selected by name (``VARIANTS``):

``exact``
    the harmonic g above (the default).
``paper``
    the expression printed in the paper's Section V, g = (R − r)/(R − ε) in every dimension,
    with its law (18), u = −a (x − c)/((R − r) r). It is harmonic only for n = 1; in 2-D it is
    not the exit probability and (18) is not optimal (docs/paper_corrections.md). Kept to
    reproduce the paper and measure the difference.
``bounded``
    Section VI: a finite penalty Φ = M on N^c, g_M = e^(−M) + (1 − e^(−M)) g, which is still
    L-harmonic, so u_M = a ∇ log g_M is the optimal law for that penalty. It is bounded
    (:func:`bounded_input_bound`) and exits through N^c with probability
    :func:`bounded_outer_exit_probability`,

        p_out(x) = e^(−M) (1 − g(x)) / g_M(x),

    from the h-transform with h = g_M: P_h^x[exit in B] = E^x[h(ζ_τ); B] / h(x).

Every public function validates its arguments and raises :class:`~srhc_drake.core.errors.InputError`
(a ``ValueError``) naming the argument. The numba kernels (``radial_terms``, ``radial_dlogg``,
``law_offset`` with ``radial_w`` (the cheap scalar form of the law: one division and at most one
logarithm), ``law_log_offset`` with ``radial_w_sq`` (its form from r², used by the batch engine),
``control_row``, ``control_point``) are the single home of these formulas: the Drake controller,
the batch engine and the analysis all call them.

With a running cost q > 0 (docs/time_penalty.md) the public functions take ``q``: ψ of
(L − q)ψ = 0, its law u = a ∇ log ψ and its law tables for the kernels are in
:mod:`srhc_drake.exitlaw.time_penalty`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import finite, integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import law_row_radius, radial_row
from srhc_drake.core.jit import kernel
from srhc_drake.core.variants import BOUNDED, EXACT, PAPER, isotropic_variance
from srhc_drake.core.variants import CLOSED_FORM as VARIANTS
from srhc_drake.exitlaw.time_penalty import (
    check_time_penalty,
    control_row_q,
    penalised_radial,
    penalised_table,
    penalised_terms,
)

__all__ = [
    "bounded_input_bound",
    "bounded_outer_exit_probability",
    "bounded_penalty_for_input_bound",
    "check_dimension",
    "check_noise",
    "check_radii",
    "check_variant",
    "control",
    "control_params",
    "control_point",
    "control_row",
    "cost_to_go",
    "ExitLaw",
    "grad_log_g",
    "hitting_probability",
    "law_log_offset",
    "law_offset",
    "mean_exit_time",
    "mission_failure_probability",
    "radial_dlogg",
    "radial_hitting_probability",
    "radial_terms",
    "radial_w",
    "radial_w_sq",
]


# ---------------------------------------------------------------- kernels
@kernel
def radial_terms(r, eps, R, n, variant, M):
    """(log g, d log g/dr, g, dg/dr) at radius r for the chosen variant.

    Valid for 0 < r < R (and r ≥ R for ``bounded`` while g_M > 0); inside the ε-ball the harmonic
    expression is continued (g > 1 there). Returns NaNs where g ≤ 0.
    """
    if variant == PAPER or n == 1:
        d = R - r
        g = d / (R - eps)
        dg = -1.0 / (R - eps)
        dl = -1.0 / d
    elif n == 2:
        big_l = math.log(R / eps)
        lr = math.log1p((R - r) / r)  # log(R/r), accurate near r = R
        g = lr / big_l
        dg = -1.0 / (r * big_l)
        dl = -1.0 / (r * lr)
    else:
        p = n - 2.0
        num = -math.expm1(p * math.log(r / R)) * r ** (-p)  # r^(2−n) − R^(2−n)
        den = -math.expm1(p * math.log(eps / R)) * eps ** (-p)  # ε^(2−n) − R^(2−n)
        g = num / den
        dg = -p * r ** (-p - 1.0) / den
        dl = -p / (r * (-math.expm1(p * math.log(r / R))))
    if variant == BOUNDED:
        em = math.exp(-M)
        g = em + (1.0 - em) * g
        dg = (1.0 - em) * dg
        dl = dg / g
    if g <= 0.0:
        return math.nan, math.nan, g, dg
    return math.log(g), dl, g, dg


@kernel
def radial_dlogg(r, eps, R, n, variant, M):
    """d log g/dr at radius r, the only radial quantity the control law needs.

    exact: n = 1: −1/(R − r); n = 2: −1/(r log(R/r)); n ≥ 3: −(n−2)/(r (1 − (r/R)^(n−2))).
    paper: −1/(R − r) in every dimension. bounded: (1 − e^(−M)) g'(r) / g_M(r).
    """
    if variant == PAPER or (n == 1 and variant == EXACT):
        return -1.0 / (R - r)
    if variant == EXACT:
        if n == 2:
            return -1.0 / (r * math.log1p((R - r) / r))
        p = n - 2.0
        return -p / (r * (-math.expm1(p * math.log(r / R))))
    return radial_terms(r, eps, R, n, variant, M)[1]


@kernel(inline=True)
def law_offset(eps, R, n, variant, M):
    """The per-domain constant κ of :func:`radial_w`: 0 for ``exact`` and ``paper``; for
    ``bounded`` (g_M = e^(−M) + (1 − e^(−M)) g, so d log g_M/dr = g'/(g + 1/(e^M − 1)))

        n = 1: κ = (R − ε)/expm1(M);   n = 2: κ = log(R/ε)/expm1(M);
        n ≥ 3: κ = (ε^(2−n) − R^(2−n)) R^(n−2)/expm1(M) = ((R/ε)^(n−2) − 1)/expm1(M),

    i.e. the denominator of g (in the normalisation used by :func:`radial_w`) over e^M − 1.
    """
    if variant != BOUNDED:
        return 0.0
    if n == 1:
        return (R - eps) / math.expm1(M)
    if n == 2:
        return math.log(R / eps) / math.expm1(M)
    p = n - 2.0
    return math.expm1(p * math.log(R / eps)) / math.expm1(M)


@kernel(inline=True)
def radial_w(r, R, n, variant, kappa):
    """w = (1/r) d log g/dr, so that ∇ log g(x) = w (x − c) and u = s² w (x − c); for 0 < r < R
    (and r = R for ``bounded``), κ = :func:`law_offset` (ε enters only through κ).

    The cheap form of :func:`radial_dlogg` (same values to rounding; tested against it), with
    one division and at most one logarithm per call:

        paper, and n = 1:   w = −1/(r (R − r + κ))
        n = 2:              w = −1/(r² (log(R/r) + κ)),   log(R/r) by log1p((R − r)/r) for r ≥ 7R/8
        n = 3:              w = −R/(r² (R − r + κ r))
        n ≥ 4:              w = −(n−2)/(r² (1 − (r/R)^(n−2) + κ (r/R)^(n−2)))

    (for ``bounded``, g_M' / g_M = g'/(g + 1/(e^M − 1)); κ = 0 gives the exact law.)
    """
    if variant == PAPER or n == 1:
        return -1.0 / (r * ((R - r) + kappa))
    if n == 2:
        if r < 0.875 * R:  # log(R/r) ≥ 0.13: relative rounding error ≤ 1e-15
            lr = math.log(R / r)
        else:
            lr = math.log1p((R - r) / r)
        return -1.0 / ((r * r) * (lr + kappa))
    if n == 3:
        return -R / ((r * r) * ((R - r) + kappa * r))
    p = n - 2.0
    q = p * math.log(r / R)
    return -p / ((r * r) * (-math.expm1(q) + kappa * math.exp(q)))


@kernel(inline=True)
def law_log_offset(R, n, variant, kappa):
    """λ = log R + κ, the second per-domain constant of :func:`radial_w_sq` (n = 2, exact and
    bounded; 0 otherwise)."""
    if n == 2 and variant != PAPER:
        return math.log(R) + kappa
    return 0.0


@kernel(inline=True)
def radial_w_sq(r, r2, R, n, variant, kappa, lam):
    """:func:`radial_w` given r and r² (= r·r, computed apart), with λ = :func:`law_log_offset`:
    for n = 2 (exact, bounded) its value needs r² only,

        w = −1/(r² (λ − ½ log r²))                        for r < 7R/8,
        w = −1/(r² (½ log1p((R² − r²)/r²) + κ))           for r ≥ 7R/8,

    without the division R/r (and without waiting for the square root r = √r²: r only selects
    the branch). Other cases are :func:`radial_w`. Same values to rounding (tested)."""
    if n == 2 and variant != PAPER:
        if r < 0.875 * R:
            return -1.0 / (r2 * (lam - 0.5 * math.log(r2)))
        return -1.0 / (r2 * (0.5 * math.log1p((R * R - r2) / r2) + kappa))
    return radial_w(r, R, n, variant, kappa)


@kernel(inline=True)
def control_row(X, i, c, eps, R, s2, variant, M, U):
    """Write u = s² (d log g/dr)(x − c)/r = s² w (x − c) (w from :func:`radial_w`) for x = X[i]
    into U[i]; return d log g/dr = w r.

    At the centre (r = 0) the direction is undefined and u = 0 (returns 0). Outside the outer
    sphere, where the law is undefined, U[i] is NaN and the return value is NaN.
    """
    r = law_row_radius(X, i, c, R, variant == BOUNDED, U)
    if not r > 0.0:  # the centre (0) or outside (NaN): U[i] written
        return r
    n = X.shape[1]
    w = radial_w(r, R, n, variant, law_offset(eps, R, n, variant, M))
    radial_row(X, i, c, s2 * w, U)
    return w * r


@kernel
def control_point(x, params, u_out):
    """Write u(x) for one point x (a contiguous length-n array) into ``u_out``; return
    d log g/dr (NaN outside the outer sphere).

    ``params`` packs (c_1..c_n, ε, R, s², variant code, M) in one array (see
    :attr:`ExitLaw.params`), followed for a time penalty q > 0 by a flag 1 and the law-table row
    (:func:`~srhc_drake.exitlaw.time_penalty.penalised_table`, evaluated by
    :func:`~srhc_drake.exitlaw.time_penalty.control_row_q`). Writing into a caller's buffer avoids numba's
    slow boxing of a new array, which costs more than the law itself.
    """
    n = x.shape[0]
    q = params[n:]
    if q.shape[0] > 5 and q[5] > 0.0:  # time penalty: the law-table row follows (ExitLaw)
        tab = q[6:]
        return control_row_q(
            x.reshape((1, n)),
            0,
            params[:n],
            q[0],
            q[1],
            q[2],
            tab.reshape((1, tab.size)),
            0,
            u_out.reshape((1, n)),
        )
    return control_row(
        x.reshape((1, n)), 0, params[:n], q[0], q[1], q[2], int(q[3]), q[4], u_out.reshape((1, n))
    )


@kernel
def _batch_radial(r, eps, R, n, variant, M, out_logg, out_dl, out_g):
    for i in range(r.shape[0]):
        lg, dl, g, _ = radial_terms(r[i], eps, R, n, variant, M)
        out_logg[i] = lg
        out_dl[i] = dl
        out_g[i] = g


@kernel
def _batch_control(X, c, eps, R, s2, variant, M, U):
    """Fill U; return the number of points outside the domain (NaN rows) and inside the ε-ball."""
    outside = 0
    inside = 0
    for i in range(X.shape[0]):
        dl = control_row(X, i, c, eps, R, s2, variant, M, U)
        if dl != dl:
            outside += 1
        else:
            r2 = 0.0
            for k in range(X.shape[1]):
                r2 += (X[i, k] - c[k]) ** 2
            if r2 < eps * eps * (1.0 - 1e-12):
                inside += 1
    return outside, inside


@kernel
def control_params(X, i, params, U):
    """u at X[i] into U[i] from an :attr:`ExitLaw.params` array: (c_1..c_n, ε, R, s², variant
    code, M) for q = 0 (:func:`control_row`), followed by a flag 1 and the law-table row for a
    time penalty q > 0 (:func:`~srhc_drake.exitlaw.time_penalty.control_row_q`); returns d log g/dr (d log ψ/dr)."""
    n = X.shape[1]
    p = params[n:]
    if p.shape[0] > 5 and p[5] > 0.0:
        tab = p[6:]
        return control_row_q(X, i, params[:n], p[0], p[1], p[2], tab.reshape((1, tab.size)), 0, U)
    return control_row(X, i, params[:n], p[0], p[1], p[2], int(p[3]), p[4], U)


# ------------------------------------------------------------- validation
def check_radii(eps: float, R: float) -> tuple[float, float]:
    """Validate 0 < ε < R (finite) and return them as floats."""
    eps = finite("eps", eps)
    R = finite("R", R)
    if eps <= 0:
        raise InputError("eps", f"must be positive, got {eps}")
    if not eps < R:
        raise InputError("eps", f"must be smaller than R = {R}, got {eps}")
    return eps, R


def check_variant(variant: str, M: float | None) -> tuple[int, float]:
    """Validate the variant name and, for ``bounded``, the penalty M > 0."""
    if variant not in VARIANTS:
        raise InputError("variant", f"unknown variant {variant!r}; use one of {sorted(VARIANTS)}")
    code = VARIANTS[variant]
    if code == BOUNDED:
        if M is None:
            raise InputError("M", "the bounded variant needs a penalty M")
        M = finite("M", M)
        if M <= 0:
            raise InputError("M", f"must be positive, got {M}")
        return code, M
    return code, 0.0


def check_dimension(n: int) -> int:
    integer("n", n)
    return int(n)


def check_noise(
    s: float | None = None, a: npt.ArrayLike | None = None, n: int | None = None
) -> float:
    """Return s² from a scale ``s`` > 0 or from a = s² I (positive definite, isotropic)."""
    if a is None:
        s = finite("s", 1.0 if s is None else s)
        if s <= 0:
            raise InputError("s", f"must be positive, got {s}")
        return s * s
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        a = a * np.eye(n or 1)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or (n is not None and a.shape[0] != n):
        raise InputError("a", f"must be an {n}×{n} matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError("a", "must be finite")
    if not np.allclose(a, a.T):
        raise InputError("a", "must be symmetric")
    eig = np.linalg.eigvalsh(a)
    if eig.min() <= 0:
        raise InputError("a", "must be positive definite")
    s2 = isotropic_variance(a)
    if s2 is None:
        raise InputError("a", "closed-form laws need a = s²·I; use srhc_drake.exitlaw.numerical")
    return s2


def _points(
    x: npt.ArrayLike, center: npt.ArrayLike, n_name: str = "x"
) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    c = np.asarray(center, dtype=float)
    if c.ndim != 1 or c.size < 1:
        raise InputError("center", f"must be a vector, got shape {c.shape}")
    if not np.all(np.isfinite(c)):
        raise InputError("center", "must be finite")
    if x.shape[-1:] != c.shape:
        raise InputError(n_name, f"must have {c.size} coordinates in its last axis, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(n_name, "must be finite")
    return x, c


# ------------------------------------------------------------- public API
def _check_q_variant(q: float, code: int) -> float:
    q = check_time_penalty(q)
    if q > 0 and code == PAPER:
        raise InputError("q", "the time penalty applies to the exact and bounded laws, not 'paper'")
    return q


def radial_hitting_probability(
    r: npt.ArrayLike,
    eps: float,
    R: float,
    n: int,
    *,
    variant: str = "exact",
    M: float | None = None,
    q: float = 0.0,
    s: float | None = None,
    a: npt.ArrayLike | None = None,
) -> np.ndarray:
    """g(r) for ε ≤ r ≤ R (see the module docstring for the formulas); with a time penalty
    q > 0, ψ(r) = E[e^(−qτ); inner exit] (+ e^(−M) E[e^(−qτ); outer exit] for ``bounded``), which
    depends on the noise s (σ = s·I, or a = s²·I) through κ = √(2q)/s."""
    eps, R = check_radii(eps, R)
    n = check_dimension(n)
    code, M = check_variant(variant, M)
    q = _check_q_variant(q, code)
    r = np.asarray(r, dtype=float)
    if not np.all(np.isfinite(r)):
        raise InputError("r", "must be finite")
    if np.any(r < eps * (1 - 1e-12)) or np.any(r > R):
        raise InputError("r", f"must lie in [ε, R] = [{eps}, {R}]")
    if q > 0:
        s2 = check_noise(s, a, n)
        lg = penalised_radial(np.maximum(r, eps), eps, R, n, s2, q, code, M)[0]
        return np.exp(lg)
    flat = np.ascontiguousarray(r.reshape(-1))
    lg, dl, g = (np.empty_like(flat) for _ in range(3))
    _batch_radial(flat, eps, R, n, code, M, lg, dl, g)
    g = np.where(flat >= R, (math.exp(-M) if code == BOUNDED else 0.0), g)
    return g.reshape(r.shape)


def hitting_probability(
    x: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    *,
    variant: str = "exact",
    M: float | None = None,
    q: float = 0.0,
    s: float | None = None,
    a: npt.ArrayLike | None = None,
) -> np.ndarray:
    """g(x) = P^x[ζ exits D through the inner sphere] (or g_M for ``bounded``); x: (..., n).
    With q > 0: ψ(x) = E^x[e^(−qτ) 1{inner exit}] (ψ_M for ``bounded``)."""
    x, c = _points(x, center)
    r = np.linalg.norm(x - c, axis=-1)
    return radial_hitting_probability(r, eps, R, c.size, variant=variant, M=M, q=q, s=s, a=a)


def cost_to_go(
    x: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    *,
    variant: str = "exact",
    M: float | None = None,
    q: float = 0.0,
    s: float | None = None,
    a: npt.ArrayLike | None = None,
) -> np.ndarray:
    """Fleming's optimal cost I(x) = −log g(x) (paper, after (12)); x: (..., n). With a running
    cost q > 0: J*(x) = −log ψ(x) = min E[∫ (q + ½ uᵀa⁻¹u) dt] (docs/time_penalty.md), computed in
    log space (finite for κR up to 10³ and beyond)."""
    q = check_time_penalty(q)
    if q > 0:
        x, c = _points(x, center)
        eps, R = check_radii(eps, R)
        code, M = check_variant(variant, M)
        _check_q_variant(q, code)
        s2 = check_noise(s, a, c.size)
        r = np.linalg.norm(x - c, axis=-1)
        if np.any(r < eps * (1 - 1e-12)) or np.any(r > R):
            raise InputError("x", f"must lie in the closed annulus ε ≤ ‖x − center‖ ≤ R = {R}")
        with np.errstate(divide="ignore"):
            lg = penalised_radial(np.maximum(r, eps), eps, R, c.size, s2, q, code, M)[0]
        return -np.where(r >= R, -np.inf if code != BOUNDED else lg, lg)
    with np.errstate(divide="ignore"):
        return -np.log(hitting_probability(x, center, eps, R, variant=variant, M=M))


def grad_log_g(
    x: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    *,
    variant: str = "exact",
    M: float | None = None,
    inner: bool = False,
    q: float = 0.0,
    s: float | None = None,
) -> np.ndarray:
    """∇ log g(x) = (d log g/dr)(x − c)/r for ε ≤ r < R; x: (..., n) (∇ log ψ with q > 0, which
    needs the noise scale s).

    With ``inner=True`` points inside the ε-ball are allowed (harmonic continuation).
    """
    s = 1.0 if s is None else s
    u = control(x, center, eps, R, s=s, variant=variant, M=M, inner=inner, q=q)
    return u / check_noise(s)


def control(
    x: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    *,
    s: float | None = None,
    a: npt.ArrayLike | None = None,
    variant: str = "exact",
    M: float | None = None,
    inner: bool = False,
    q: float = 0.0,
) -> np.ndarray:
    """Exit-time optimal control u = a ∇ log g = −a ∇I (paper (11); (18) for ``paper``); x: (..., n).

    The noise is given by its scale ``s`` (σ = s·I) or by ``a`` = σσᵀ = s²·I. With a time
    penalty q > 0, u = a ∇ log ψ (ψ of :func:`hitting_probability`), from the Bessel closed form.
    """
    x, c = _points(x, center)
    eps, R = check_radii(eps, R)
    code, M = check_variant(variant, M)
    q = _check_q_variant(q, code)
    s2 = check_noise(s, a, c.size)
    flat = np.ascontiguousarray(x.reshape(-1, c.size))
    u = np.empty_like(flat)
    outside, inside = _batch_control(flat, c, eps, R, s2, code, M, u)
    if outside:
        raise InputError("x", f"lies outside the domain: ‖x − center‖ ≥ R = {R}")
    if inside and not inner:
        raise InputError("x", f"lies inside the ε-ball (‖x − center‖ < ε = {eps})")
    if q > 0:
        d = flat - c
        r = np.linalg.norm(d, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            dl = penalised_radial(r, eps, R, c.size, s2, q, code, M)[1]
            u = np.where(r[:, None] > 0, s2 * (dl / r)[:, None] * d, 0.0)
    return u.reshape(x.shape)


def mean_exit_time(
    x: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    *,
    s: float | None = None,
    a: npt.ArrayLike | None = None,
    variant: str = "exact",
    M: float | None = None,
    q: float,
) -> np.ndarray:
    """E^x[τ] of the controlled process (the h-transform with h = ψ, killed at rate q), q > 0:

        E_h^x[τ] = E^x[τ e^(−qτ) h_b(ζ_τ)]/ψ(x) = −∂_q log ψ(x),

    h_b = 1 on N (and e^(−M) on N^c for ``bounded``), from the closed form ∂_q log ψ of
    :func:`~srhc_drake.exitlaw.time_penalty.penalised_terms` (docs/time_penalty.md); x: (..., n) in the closed annulus.
    """
    x, c = _points(x, center)
    eps, R = check_radii(eps, R)
    code, M = check_variant(variant, M)
    q = _check_q_variant(q, code)
    if q <= 0:
        raise InputError("q", "the closed form of E[τ] is for q > 0")
    s2 = check_noise(s, a, c.size)
    r = np.linalg.norm(x - c, axis=-1)
    if np.any(r < eps * (1 - 1e-12)) or np.any(r >= R):
        raise InputError("x", f"must lie in ε ≤ ‖x − center‖ < R = {R}")
    r = np.maximum(r, eps)
    dq = penalised_radial(r, eps, R, c.size, s2, q, code, M)[2]
    return np.where(r <= eps, 0.0, -dq)


def bounded_outer_exit_probability(
    x: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    M: float,
    *,
    q: float = 0.0,
    s: float | None = None,
    a: npt.ArrayLike | None = None,
) -> np.ndarray:
    """Probability that the ``bounded`` law exits through the outer sphere (paper Section VI).

    p_out(x) = e^(−M)(1 − g(x)) / (e^(−M) + (1 − e^(−M)) g(x)), with g the exact g; x: (..., n).
    With a time penalty q > 0 (the h-transform with h = ψ_M killed at rate q):
    p_out(x) = e^(−M) ψ_out(x)/ψ_M(x), ψ_M = ψ_in + e^(−M) ψ_out.
    """
    q = check_time_penalty(q)
    if q > 0:
        x, c = _points(x, center)
        eps, R = check_radii(eps, R)
        _, M = check_variant("bounded", M)
        s2 = check_noise(s, a, c.size)
        r = np.linalg.norm(x - c, axis=-1)
        if np.any(r < eps * (1 - 1e-12)) or np.any(r > R):
            raise InputError("x", f"must lie in the closed annulus ε ≤ ‖x − center‖ ≤ R = {R}")
        r = np.maximum(r, eps)
        log_in, _, _, log_out, _, _ = penalised_terms(r, eps, R, c.size, s2, q)
        with np.errstate(divide="ignore"):
            return np.exp(-M + log_out - np.logaddexp(log_in, -M + log_out))
    g = hitting_probability(x, center, eps, R, variant="exact")
    _, M = check_variant("bounded", M)
    em = math.exp(-M)
    return em * (1.0 - g) / (em + (1.0 - em) * g)


def bounded_input_bound(
    eps: float,
    R: float,
    n: int,
    *,
    s: float | None = None,
    a: npt.ArrayLike | None = None,
    M: float,
    q: float = 0.0,
) -> float:
    """sup over the closed annulus of ‖u_M‖ = s² (1 − e^(−M)) |g'(r)| / g_M(r) (Section VI).

    Computed by a bounded scalar search on [ε, R] and compared with both end points. With a time
    penalty q > 0, ‖u_M‖ = s² |ψ′_M(r)|/ψ_M(r) (closed form), searched on a grid dense in
    log(R − r) and refined around its largest value.
    """
    from scipy.optimize import minimize_scalar

    eps, R = check_radii(eps, R)
    n = check_dimension(n)
    _, M = check_variant("bounded", M)
    q = check_time_penalty(q)
    s2 = check_noise(s, a, n)

    if q > 0:

        def norm_u_penalised(r):
            r = np.clip(np.asarray(r, dtype=float), eps, R)
            return s2 * np.abs(penalised_radial(r, eps, R, n, s2, q, BOUNDED, M)[1])

        d = np.concatenate([(R - eps) * np.logspace(-14, 0, 2001), np.linspace(0, R - eps, 2001)])
        grid = R - np.clip(d, 0.0, R - eps)
        vals = norm_u_penalised(grid)
        i = int(np.argmax(vals))
        lo, hi = max(eps, grid[i] - 1e-3 * (R - eps)), min(R, grid[i] + 1e-3 * (R - eps))
        res = minimize_scalar(
            lambda r: -float(norm_u_penalised(r)), bounds=(lo, hi), method="bounded"
        )
        return float(max(vals.max(), -res.fun))

    def norm_u(r: float) -> float:
        _, _, gm, dgm = radial_terms(min(max(r, eps), R), eps, R, n, BOUNDED, M)
        return s2 * abs(dgm) / gm

    res = minimize_scalar(lambda r: -norm_u(r), bounds=(eps, R), method="bounded")
    return float(max(norm_u(eps), norm_u(R), -res.fun))


def bounded_penalty_for_input_bound(
    eps: float, R: float, n: int, *, s: float, u_max: float, q: float = 0.0, M_max: float = 700.0
) -> float:
    """The largest penalty M ≤ ``M_max`` of the bounded law whose input bound
    :func:`bounded_input_bound` (with time penalty ``q``) is ≤ ``u_max`` (Section VI;
    docs/time_penalty.md).

    With q > 0 the law u_M = s² ψ′_M/ψ_M points *outwards* near R while M is below the time cost
    of reaching the inner sphere (≈ q (R − ε)/(s √(2q))): exiting through the outer sphere
    (cost M) is then cheaper (measured: ε = 0.1, R = 1, s = 0.1, q = 50, M = 5: u > 0 for
    r > 0.5). As M grows the outward speed at R falls through 0 and the law's pull at R then grows
    without bound, so the radial u_M(R) decreases with M: the bisection on u_M(R) ≥ −u_max finds
    the largest M whose pull at the outer sphere stays within u_max, and the full bound
    (:func:`bounded_input_bound`, its sup over the annulus) is checked at the result (halving M
    until it holds). With q = 0 the sup is ``bounded_input_bound``'s bisection itself.
    """
    eps, R = check_radii(eps, R)
    q = check_time_penalty(q)
    s2 = finite("s", s) ** 2
    u_max = finite("u_max", u_max)
    if not u_max > 0:
        raise InputError("u_max", f"must be positive, got {u_max}")

    if q > 0:

        def ok(M: float) -> bool:
            ur = s2 * float(penalised_radial(np.array([R]), eps, R, n, s2, q, BOUNDED, M)[1][0])
            return ur >= -u_max

    else:

        def ok(M: float) -> bool:
            return bounded_input_bound(eps, R, n, s=math.sqrt(s2), M=M) <= u_max

    if ok(M_max):
        lo = M_max
    else:
        lo, hi = 0.0, M_max
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if ok(mid):
                lo = mid
            else:
                hi = mid
            if hi - lo < 1e-6 * max(1.0, hi):
                break
    for _ in range(20):  # the sup over the annulus, not only at R
        if lo > 0 and bounded_input_bound(eps, R, n, s=math.sqrt(s2), M=lo, q=q) <= u_max:
            return lo
        lo *= 0.5
    raise InputError("u_max", f"too small for the domain (ε = {eps:g}, R = {R:g})")


def mission_failure_probability(per_domain: Iterable[float]) -> float:
    """1 − Π (1 − p_i): the probability that at least one domain is left through its outer sphere,
    given per-domain outer-exit probabilities p_i (independent by the strong Markov property)."""
    p = np.asarray(per_domain, dtype=float)
    if np.any(~np.isfinite(p)) or np.any((p < 0) | (p > 1)):
        raise InputError("per_domain", "probabilities must lie in [0, 1]")
    return float(-np.expm1(np.sum(np.log1p(-p))))


class ExitLaw:
    """The exit-time law of one annulus domain, validated once, fast to evaluate.

    ``law.control(x)`` evaluates u for one point (a length-n array) in about a microsecond; it
    is what the Drake controller calls. ``law.g``, ``law.cost`` are the vectorized functions above.
    With a time penalty ``q`` > 0 the law is u = a ∇ log ψ ((L − q)ψ = 0), evaluated from its
    law table (:func:`~srhc_drake.exitlaw.time_penalty.penalised_table`, the same kernel as the batch engine's).
    """

    def __init__(
        self,
        center: npt.ArrayLike,
        eps: float,
        R: float,
        *,
        s: float | None = None,
        a: npt.ArrayLike | None = None,
        variant: str = "exact",
        M: float | None = None,
        q: float = 0.0,
    ):
        c = np.asarray(center, dtype=float)
        if c.ndim != 1 or not np.all(np.isfinite(c)):
            raise InputError("center", "must be a finite vector")
        self.center = np.ascontiguousarray(c)
        self.eps, self.R = check_radii(eps, R)
        self.variant = variant
        self.code, self.M = check_variant(variant, M)
        self.q = _check_q_variant(q, self.code)
        self.s2 = check_noise(s, a, c.size)
        head = [self.eps, self.R, self.s2, float(self.code), self.M]
        if self.q > 0:
            table = penalised_table(
                self.eps, self.R, c.size, self.s2, self.q, self.M if self.code == BOUNDED else None
            )
            self.params = np.concatenate([self.center, head, [1.0], table])
        else:
            self.params = np.concatenate([self.center, head])

    @property
    def n(self) -> int:
        return self.center.size

    def control(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """u(x) for one point (contiguous float array); written into ``out`` when given.

        Raises InputError if x lies on or outside the outer sphere.
        """
        u = np.empty(self.center.size) if out is None else out
        dl = control_point(x, self.params, u)
        if dl != dl:
            raise InputError("x", f"lies outside the domain: ‖x − center‖ ≥ R = {self.R}")
        return u

    def _kw(self) -> dict:
        return dict(variant=self.variant, M=self.M or None, q=self.q, a=self.s2 * np.eye(self.n))

    def g(self, x: npt.ArrayLike) -> np.ndarray:
        if self.q > 0:
            return hitting_probability(x, self.center, self.eps, self.R, **self._kw())
        return hitting_probability(
            x, self.center, self.eps, self.R, variant=self.variant, M=self.M or None
        )

    def cost(self, x: npt.ArrayLike) -> np.ndarray:
        if self.q > 0:
            return cost_to_go(x, self.center, self.eps, self.R, **self._kw())
        return cost_to_go(x, self.center, self.eps, self.R, variant=self.variant, M=self.M or None)
