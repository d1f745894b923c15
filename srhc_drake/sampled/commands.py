"""The held command of a sampled-data design: the bounded law inside the outer sphere, the
recovery pull beyond it, saturated at ``u_max`` (docs/sampled_data.md §1–§2, §10).

A robot samples its state every Δ seconds and holds the command until the next sample. At a
sample x in domain (c, ε, R) with penalty M:

* r = ‖x − c‖ ≤ R: u = u_M(x) = s² w(r) (x − c), the bounded law of Section VI
  (``exit_problem``, variant ``bounded``; with a time penalty q the law ψ_M of (L − q)ψ = 0,
  docs/time_penalty.md);
* r > R (the recovery shell and beyond): u = −u_max (x − c)/r, the strongest pull back toward c
  that the bound allows;
* then ‖u‖ ≤ u_max by radial projection (:func:`saturate`, :func:`saturate_row`).

:func:`penalty_for_input_bound` chooses M so that sup‖u_M‖ over the closed annulus equals
``u_max`` (it inverts ``exit_problem.bounded_input_bound``). The numba kernels
:func:`sampled_control_row` / :func:`sampled_control_row_q` / :func:`sampled_control_point` are the
single home of the sampled command; the Drake sampled-data controller, the batch engine and the
design (:mod:`srhc_drake.sampled.design`) all call them.

Public API: ``M_CAP``, ``saturate(u, u_max)``, ``penalty_for_input_bound(eps, R, n, *, s, u_max)``,
``saturate_row``, ``sampled_control_row``, ``sampled_control_row_q``, ``sampled_control_point``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import positive
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import law_row_radius, radial_row
from srhc_drake.core.jit import kernel
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.exitlaw.time_penalty import QT_KAPPA, penalised_w

__all__ = [
    "M_CAP",
    "saturate",
    "penalty_for_input_bound",
    "saturate_row",
    "sampled_control_row",
    "sampled_control_row_q",
    "sampled_control_point",
]

#: the largest penalty used (e^(−M) is then below the rounding of g_M)
M_CAP = 700.0


# ------------------------------------------------------------------------------- kernels
@kernel(inline=True)
def saturate_row(U, i, u_max):
    n = U.shape[1]
    q = 0.0
    for k in range(n):
        q += U[i, k] * U[i, k]
    if q > u_max * u_max:
        f = u_max / math.sqrt(q)
        for k in range(n):
            U[i, k] *= f


@kernel(inline=True)
def sampled_control_row(X, i, c, eps, R, s2, M, u_max, U):
    """Write the sampled-data command for x = X[i] in domain (c, ε, R) with penalty M into U[i];
    return 0 inside the closed outer ball, 1 beyond it (r > R: the recovery pull).

    r ≤ R:  u = u_M(x) = s² w(r) (x − c)  (the bounded law, ``exit_problem.radial_w``);
    r > R:  u = −u_max (x − c)/r           (the strongest pull toward c the bound allows);
    then ‖u‖ ≤ u_max by radial projection (only rounding can make it act: M is chosen so that
    sup‖u_M‖ ≤ u_max), decided on the size |scale|·r first, so that a size that would overflow
    when squared (M = :data:`M_CAP` at r = R) gives the pull u_max, not 0. r = 0 gives u = 0.

    The shell's pull is u_max, not the law's value at the outer sphere ‖u_M(R)‖: the two agree
    when sup‖u_M‖ is attained at R, but in a small domain the supremum lies near ε and
    ‖u_M(R)‖ < u_max (on the inflated ``paper_fig2`` at u_max = 5 the first domain pulled at
    3.5), while the shell w is sized for a path pulled back at u_max (s² ln(10²)/(2 u_max),
    :func:`~srhc_drake.sampled.design.design_for_rate`).
    """
    r = law_row_radius(X, i, c, math.inf, True, U)
    if r == 0.0:  # the centre: U[i] = 0
        return 0
    n = X.shape[1]
    out = 0
    if r <= R:
        kappa = ep.law_offset(eps, R, n, ep.BOUNDED, M)
        scale = s2 * ep.radial_w(r, R, n, ep.BOUNDED, kappa)
    else:
        scale = -u_max / r
        out = 1
    return _held_row(X, i, c, r, scale, out, u_max, U)


@kernel(inline=True)
def _held_row(X, i, c, r, scale, out, u_max, U):
    """U[i] = scale (X[i] − c), saturated at u_max (the last step of both command kernels); a
    NaN scale (a law table read outside its range) gives the recovery pull −u_max (x − c)/r."""
    if scale != scale:
        scale = -u_max / r
    elif not abs(scale) * r <= 2.0 * u_max:
        # saturate on the size |scale| r, not on its square: at M = M_CAP the law at r = R is
        # s²|g'|/(g + κ) with g + κ ≈ 1e-304, whose square overflows (the projection then gave
        # u = 0); a size beyond 2 u_max is only that, the pull of size u_max toward c
        scale = math.copysign(u_max / r, scale)
    radial_row(X, i, c, scale, U)
    saturate_row(U, i, u_max)
    return out


@kernel(inline=True)
def sampled_control_row_q(X, i, c, eps, R, s2, M, u_max, tab, k, U):
    """:func:`sampled_control_row` with a time penalty (docs/sampled_data.md §10): row k of the
    law tables ``tab`` (2-D, one :func:`srhc_drake.exitlaw.time_penalty.penalised_table` row per
    domain, built with the domain's penalty M, so ``tab[k, QT_M]`` = M) holds the bounded law
    ψ_M = ψ_in + e^(−M) ψ_out of (L − q)ψ = 0. Where ``tab[k, QT_KAPPA]`` = 0 (q = 0, an empty
    row) this is :func:`sampled_control_row` itself, bit for bit.

    * r ≤ R: u = s² w(r) (x − c), w = (1/r) d log ψ_M/dr
      (:func:`~srhc_drake.exitlaw.time_penalty.penalised_w`, the continuous-time engine's kernel
      of the same law);
    * r > R: u = −u_max (x − c)/r (the recovery pull); then the saturation of :func:`_held_row`.
    """
    if tab[k, QT_KAPPA] == 0.0:
        return sampled_control_row(X, i, c, eps, R, s2, M, u_max, U)
    r = law_row_radius(X, i, c, math.inf, True, U)
    if r == 0.0:
        return 0
    out = 0
    if r <= R:
        scale = s2 * penalised_w(r, eps, R, tab, k)
    else:
        scale = -u_max / r
        out = 1
    return _held_row(X, i, c, r, scale, out, u_max, U)


@kernel
def sampled_control_point(x, params, u_out):
    """The command of :func:`sampled_control_row` for one point x (contiguous, length n) written
    into ``u_out``; ``params`` = (c_1..c_n, ε, R, s², M, u_max, R + w) (one row of
    :attr:`~srhc_drake.sampled.design.SampledDesign.law_params`), followed with a time penalty by
    a flag 1 and the domain's law-table row (:func:`sampled_control_row_q`; one row of
    :attr:`~srhc_drake.sampled.design.SampledDesign.point_params`). Returns 0 (inside), 1
    (recovery shell) or 2 (lost: beyond the recovery ball; the recovery command is still
    written)."""
    n = x.shape[0]
    q = params[n:]
    if q.shape[0] > 7 and q[6] > 0.0:  # time penalty: a flag 1 and the law-table row follow
        tab = q[7:]
        code = sampled_control_row_q(
            x.reshape((1, n)), 0, params[:n], q[0], q[1], q[2], q[3], q[4],
            tab.reshape((1, tab.size)), 0, u_out.reshape((1, n)),
        )  # fmt: skip
    else:
        code = sampled_control_row(
            x.reshape((1, n)), 0, params[:n], q[0], q[1], q[2], q[3], q[4], u_out.reshape((1, n))
        )
    if code == 1:
        r2 = 0.0
        for k in range(n):
            r2 += (x[k] - params[k]) ** 2
        if r2 > q[5] * q[5]:
            return 2
    return code


# ------------------------------------------------------------------------------ public math
def saturate(u: npt.ArrayLike, u_max: float) -> np.ndarray:
    """u scaled onto the ball ‖u‖ ≤ u_max (radial projection, direction kept); u: (..., n)."""
    u_max = positive("u_max", u_max)
    u = np.asarray(u, dtype=float)
    norm = np.linalg.norm(u, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(norm > u_max, u_max / norm, 1.0)
    return u * f


def penalty_for_input_bound(eps: float, R: float, n: int, *, s: float, u_max: float) -> float:
    """The penalty M with sup‖u_M‖ = u_max over the closed annulus (Section VI), by bisection on
    ``exit_problem.bounded_input_bound``, which increases with M (‖u_M(r)‖ = s²|g'|/(g + 1/expm1(M))).

    Returns the largest M on the bisection grid whose bound is ≤ u_max (so the bound holds), or
    :data:`M_CAP` when even that penalty stays below u_max.
    """
    u_max = positive("u_max", u_max)
    if ep.bounded_input_bound(eps, R, n, s=s, M=M_CAP) <= u_max:
        return M_CAP
    lo, hi = 0.0, M_CAP
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if mid <= 0.0:
            break
        if ep.bounded_input_bound(eps, R, n, s=s, M=mid) <= u_max:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-10 * max(1.0, hi):
            break
    if lo <= 0.0:
        raise InputError("u_max", f"too small for the domain (ε = {eps:g}, R = {R:g})")
    return lo
