"""The time penalty at a control rate: the bounded law of (L − q)ψ = 0 in the sampled design
(issue 24, item 5; docs/sampled_data.md §10, docs/time_penalty.md §6).

With a running cost q > 0 the sampled design holds, in domain (c, ε, R), the command of the
bounded time-penalised law

    u_M = s² ∇ log ψ_M,   ψ_M = ψ_in + e^(−M) ψ_out,   (L − q)ψ_in = (L − q)ψ_out = 0,

ψ_in = 1 on the ε-sphere and 0 on the outer one, ψ_out the reverse (docs/time_penalty.md §4, §6:
the Bessel closed form of :mod:`srhc_drake.exitlaw.time_penalty`, evaluated in the kernels from
its law table, :func:`~srhc_drake.exitlaw.time_penalty.penalised_w`). This module chooses M and
bounds the command on an interval of radii, for the radial chain of the unconditional bound
(:mod:`srhc_drake.sampled.radial_chain`).

**Monotonicity.** Radially ψ″ + (n − 1)ψ′/r = κ²ψ, κ = √(2q)/s, so (r^(n−1) ψ′)′ = κ² r^(n−1) ψ > 0
for ψ > 0: r^(n−1) ψ′ increases. Hence ψ′_in < 0 and ψ′_out > 0 on [ε, R] (they are so at R and
at ε), r^(n−1)|ψ′_in| decreases and r^(n−1)ψ′_out increases, which on a cell [a, b] gives

    |ψ′_in(b)| ≤ |ψ′_in(r)| ≤ |ψ′_in(a)|,     (a/b)^(n−1) ψ′_out(a) ≤ ψ′_out(r) ≤ (b/a)^(n−1) ψ′_out(b),
    ψ_in(b) ≤ ψ_in(r) ≤ ψ_in(a),              ψ_out(a) ≤ ψ_out(r) ≤ ψ_out(b),

and the inward size of the command, m(r) = s² (|ψ′_in| − e^(−M) ψ′_out)/(ψ_in + e^(−M) ψ_out), lies
in the interval of those bounds (:func:`command_interval`).

**Inward everywhere.** With the same inequalities, |ψ′_in(r)| − e^(−M) ψ′_out(r) ≥
(R/r)^(n−1) (|ψ′_in(R)| − e^(−M) ψ′_out(R)): the law points inward on the whole annulus iff it
does at R, i.e. iff M > M_in = log(ψ′_out(R)/|ψ′_in(R)|) (≈ κ(R − ε), :func:`inward_penalty`).
Below M_in the outer exit is cheaper than the way to ε near R and the law pushes samples into
the recovery shell (docs/time_penalty.md §6).

**The penalty.** Without a time penalty the design takes the M with sup ‖u_M‖ = u_max, so that
the saturation never acts. With q > 0 that M is small (the law at R is
s²(e^M |ψ′_in(R)| − ψ′_out(R)), and |ψ′_in(R)| ≈ κ e^(−κ(R − ε))), the pull in the bulk stays
≈ s²κ and the runs are slow: on ``paper_fig2`` at 100 Hz, u_max 10, q = 3 the mean arrival was
2.36 s, with continuous outer-exit probabilities up to 0.88. So the time-penalised design holds
the *saturated* law: :func:`time_penalty_M` = :data:`M_CAP` (e^(−M) below every ψ_in that matters:
the exact law of (L − q)ψ = 0, kept finite on r = R), its command radially projected onto
‖u‖ ≤ u_max (``commands._held_row``). The radial chain of the unconditional bound covers the
saturation (m clipped to [−u_max, u_max]); the continuous-time outer-exit probability that the
design reports (``outer_exit``) is then that of the unsaturated law, for information.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw.time_penalty import penalised_terms, penalty_rate, scaled_n
from srhc_drake.sampled.commands import M_CAP

__all__ = ["time_penalty_M", "inward_penalty", "command_interval", "endpoint_logs"]


def endpoint_logs(
    r: npt.ArrayLike, eps: float, R: float, n: int, s2: float, q: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(log ψ_in, log|ψ′_in|, log ψ_out, log ψ′_out) at radii r in [ε, R] (arrays), with the
    spheres exact: ψ_in(ε) = ψ_out(R) = 1, ψ_in(R) = ψ_out(ε) = 0 and, by the Wronskian
    I_ν K′_ν − I′_ν K_ν = −1/x, |ψ′_in(R)| = (R/ε)^(−ν)/(R |N(ε; R)|),
    ψ′_out(ε) = (ε/R)^(−ν)/(ε |N(R; ε)|) (docs/time_penalty.md §4)."""
    r = np.asarray(r, dtype=float)
    kap = penalty_rate(q, s2)
    nu = n / 2.0 - 1.0
    rr = np.clip(r, eps, R)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_in, dl_in, _, log_out, dl_out, _ = penalised_terms(rr, eps, R, n, s2, q)
        lin_d = log_in + np.log(np.abs(dl_in))
        lout_d = log_out + np.log(np.abs(dl_out))
    le = float(scaled_n(nu, np.float64(kap * eps), np.float64(kap * R))[0])
    lr = float(scaled_n(nu, np.float64(kap * R), np.float64(kap * eps))[0])
    at_R, at_e = rr >= R, rr <= eps
    log_in = np.where(at_R, -np.inf, np.where(at_e, 0.0, log_in))
    lin_d = np.where(at_R, -nu * math.log(R / eps) - math.log(R) - le, lin_d)
    log_out = np.where(at_e, -np.inf, np.where(at_R, 0.0, log_out))
    lout_d = np.where(at_e, -nu * math.log(eps / R) - math.log(eps) - lr, lout_d)
    return log_in, lin_d, log_out, lout_d


def inward_penalty(eps: float, R: float, n: int, s2: float, q: float) -> float:
    """M_in = log(ψ′_out(R)/|ψ′_in(R)|): the law of ψ_M points inward on the whole annulus iff
    M > M_in (module docstring)."""
    _, lin_d, _, lout_d = endpoint_logs(np.array([R]), eps, R, n, s2, q)
    return float(lout_d[0] - lin_d[0])


def time_penalty_M(eps: float, R: float, n: int, s2: float, q: float) -> float:
    """The penalty of the time-penalised sampled law (module docstring): :data:`M_CAP`, checked to
    exceed M_in (the law then points inward on the whole annulus)."""
    m_in = inward_penalty(eps, R, n, s2, q)
    if not m_in < M_CAP - 1.0:
        raise InputError(
            "q", f"the law of the domain (ε = {eps:g}, R = {R:g}) would point outward near R "
            f"(M_in = {m_in:.4g}): q too large for this domain"
        )  # fmt: skip
    return M_CAP


def command_interval(
    lo: npt.ArrayLike,
    hi: npt.ArrayLike,
    eps: float,
    R: float,
    n: int,
    s2: float,
    q: float,
    M: float,
    pad: float = 1e-7,
) -> tuple[np.ndarray, np.ndarray]:
    """(m_lo, m_hi) with m_lo ≤ m(r) ≤ m_hi for r in each cell [lo_j, hi_j] ⊂ [ε, R], m the
    inward size of u_M (module docstring; unsaturated), widened by ``pad`` relative (the rounding
    of the closed form and of the kernel's law table, ``TABLE_TOLERANCE`` = 1e-9)."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    la = endpoint_logs(lo, eps, R, n, s2, q)
    lb = endpoint_logs(hi, eps, R, n, s2, q)
    n1 = (n - 1.0) * np.log(hi / lo)
    # logs of A = |ψ′_in| ∈ [A_lo, A_hi], B = e^(−M) ψ′_out ∈ [B_lo, B_hi], D = ψ_in + e^(−M) ψ_out
    a_lo, a_hi = lb[1], la[1]
    b_lo, b_hi = -M + la[3] - n1, -M + lb[3] + n1
    d_lo_in, d_lo_out = lb[0], -M + la[2]
    d_hi_in, d_hi_out = la[0], -M + lb[2]
    S = np.max(np.stack([a_hi, b_hi, d_hi_in, d_hi_out]), axis=0)
    with np.errstate(over="ignore", invalid="ignore"):
        A_lo, A_hi = np.exp(a_lo - S), np.exp(a_hi - S)
        B_lo, B_hi = np.exp(b_lo - S), np.exp(b_hi - S)
        D_lo = np.exp(d_lo_in - S) + np.exp(d_lo_out - S)
        D_hi = np.exp(d_hi_in - S) + np.exp(d_hi_out - S)
        N_lo = A_lo * (1 - pad) - B_hi * (1 + pad)
        N_hi = A_hi * (1 + pad) - B_lo * (1 - pad)
        D_lo, D_hi = D_lo * (1 - pad), D_hi * (1 + pad)
        m_hi = s2 * np.where(N_hi >= 0, N_hi / D_lo, N_hi / D_hi)
        m_lo = s2 * np.where(N_lo >= 0, N_lo / D_hi, N_lo / D_lo)
    if not (np.all(np.isfinite(m_lo)) and np.all(np.isfinite(m_hi))):
        raise InputError("q", "the time-penalised law could not be bounded on the chain's grid")
    return m_lo, m_hi
