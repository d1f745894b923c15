"""The risk-bound mathematics of the sampled-data design (docs/sampled_data.md §4–§6, §8).

Everything here is a function of numbers (distances, speeds, the noise scale s² = a/I, the period
Δ, the dimension n); nothing reads a scenario or a plan. :mod:`srhc_drake.sampled.design` builds
the design from these bounds, :mod:`srhc_drake.sampled.radial_chain` bounds the per-domain
probabilities of a lost sample and of a stall with certified error.

* :func:`halfspace_passage` — P(sup_{t≤Δ} (vt + sB_t) ≥ D), the Bachelier–Lévy first-passage law
  of a 1-D Brownian motion with drift over a level D (reflection principle and Girsanov); exact
  for a half-plane, conservative for a ball obstacle beyond it.
* :func:`ball_exit_bound` — P(sup_{t≤Δ} ‖vt + sW_t‖ ≥ d) ≤ (e z²/n)^(n/2) e^(−z²/2),
  z = (d − vΔ)/(s√Δ) > √n (Doob's maximal inequality for the submartingale exp(θ‖W_t‖²/2)).
* :func:`period_risk` — the union over the obstacles and the workspace boundary of the two.
* :func:`shell_drift_rate`, :func:`visit_escape_bound` — the recovery shell's exponential
  supermartingale exp(λ r_k) and its per-visit escape bound e^(−λ(R + w − r_0)).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from srhc_drake.core.floats import exp_or_zero
from srhc_drake.core.jit import kernel

__all__ = [
    "halfspace_passage",
    "halfspace_passage_kernel",
    "ball_exit_bound",
    "ball_exit_kernel",
    "sample_risk_kernel",
    "period_risk",
    "shell_drift_rate",
    "visit_escape_bound",
    "inverse_risk",
]


@kernel(inline=True)
def _log_upper_normal(z):
    """log Φ̄(z) = log P(N(0,1) ≥ z), accurate in both tails (z up to ~37 before erfc underflows,
    asymptotic series beyond)."""
    if z < 30.0:
        return math.log(0.5 * math.erfc(z / math.sqrt(2.0)))
    z2 = z * z
    return -0.5 * z2 - math.log(z) - 0.5 * math.log(2.0 * math.pi) + math.log1p(-1.0 / z2)


@kernel
def halfspace_passage_kernel(D, v, s2, dt):
    """P(sup_{0≤t≤Δ} (v t + s B_t) ≥ D) for a standard 1-D Brownian motion B (Bachelier–Lévy):

        Φ̄((D − vΔ)/(s√Δ)) + exp(2vD/s²) Φ̄((D + vΔ)/(s√Δ)),      D > 0;   1 for D ≤ 0.

    Increasing in v, so v = an upper bound of the drift along the normal gives an upper bound.
    """
    if D <= 0.0:
        return 1.0
    sd = math.sqrt(s2 * dt)
    a = _log_upper_normal((D - v * dt) / sd)
    b = 2.0 * v * D / s2 + _log_upper_normal((D + v * dt) / sd)
    p = exp_or_zero(a) + exp_or_zero(b)
    return min(1.0, p)


@kernel
def ball_exit_kernel(d, v, s2, dt, n):
    """Upper bound of P(sup_{0≤t≤Δ} ‖v t + s W_t‖ ≥ d), ‖v‖ ≤ v, W standard n-dimensional:
    with z = (d − vΔ)/(s√Δ) and z² > n, (e z²/n)^(n/2) exp(−z²/2) (Doob's inequality for the
    submartingale exp(θ‖W_t‖²/2) at the optimal θ = (1 − n/z²)/Δ); 1 otherwise."""
    a = d - v * dt
    if a <= 0.0:
        return 1.0
    z2 = a * a / (s2 * dt)
    if z2 <= n:
        return 1.0
    return min(1.0, exp_or_zero(0.5 * n * (1.0 + math.log(z2 / n)) - 0.5 * z2))


@kernel
def sample_risk_kernel(x, obs_c, obs_r, ws_c, ws_r, v, s2, dt):
    """:func:`period_risk` at the actual distances of the sample x: Σ_j halfspace(‖x − o_j‖ − ρ_j)
    + ball_exit(R_W − ‖x − c_W‖) (ws_r ≤ 0: no workspace), at most 1."""
    n = x.shape[0]
    p = 0.0
    for j in range(obs_c.shape[0]):
        q = 0.0
        for k in range(n):
            q += (x[k] - obs_c[j, k]) ** 2
        p += halfspace_passage_kernel(math.sqrt(q) - obs_r[j], v, s2, dt)
    if ws_r > 0.0:
        q = 0.0
        for k in range(n):
            q += (x[k] - ws_c[k]) ** 2
        p += ball_exit_kernel(ws_r - math.sqrt(q), v, s2, dt, n)
    return min(1.0, p)


# ------------------------------------------------------------------------------ public math
def halfspace_passage(D: float, v: float, s2: float, dt: float) -> float:
    """P(a 1-D Brownian motion with drift v and variance s² per unit time, started at 0, reaches D
    within Δ) — the Bachelier–Lévy first-passage law (see :func:`halfspace_passage_kernel`)."""
    return float(halfspace_passage_kernel(float(D), float(v), float(s2), float(dt)))


def ball_exit_bound(d: float, v: float, s2: float, dt: float, n: int) -> float:
    """Doob bound on P(sup_{t≤Δ} ‖vt + sW_t‖ ≥ d) in n dimensions (see :func:`ball_exit_kernel`)."""
    return float(ball_exit_kernel(float(d), float(v), float(s2), float(dt), int(n)))


def period_risk(
    obstacle_gaps: npt.ArrayLike,
    workspace_gap: float | None,
    *,
    v: float,
    s2: float,
    dt: float,
    n: int,
) -> float:
    """Bound on P(collision within one period) from a sample whose distance to obstacle j is at
    least ``obstacle_gaps[j]`` and to the workspace boundary at least ``workspace_gap``
    (``None``: no workspace), for a held command and constant drift with ‖b + u‖ ≤ v:

        p = Σ_j halfspace_passage(gap_j) + ball_exit_bound(workspace_gap),   at most 1.
    """
    p = sum(halfspace_passage(g, v, s2, dt) for g in np.atleast_1d(obstacle_gaps))
    if workspace_gap is not None:
        p += ball_exit_bound(workspace_gap, v, s2, dt, n)
    return float(min(1.0, p))


def shell_drift_rate(R: float, u_R: float, *, s2: float, dt: float, n: int) -> float:
    """λ of the exponential supermartingale exp(λ r_k) of the sampled radial chain in the
    recovery shell (docs/sampled_data.md §6): the largest λ ≥ 0 with

        −λ u_R Δ + λ² s²Δ / (2(1 − 2β)) − (n/2) log(1 − 2β) ≤ 0,   β = λ s²Δ / (2(R − u_R Δ)),

    the log of a bound on E[exp(λ(r_{k+1} − r_k))] for every sample in the shell r_k > R with the
    held pull u = −u_R (x − c)/r (b = 0), from r' ≤ ρ + Z_∥ + ‖Z‖²/(2ρ), ρ = r − u_RΔ ≥ R − u_RΔ,
    Z ~ N(0, s²Δ I). Bisection; 0 when no λ > 0 qualifies (R ≤ u_RΔ or no pull)."""
    rho = float(R) - float(u_R) * dt
    sig2 = float(s2) * dt
    if rho <= 0 or u_R <= 0:
        return 0.0

    def ell(lam):
        beta = lam * sig2 / (2.0 * rho)
        if 2.0 * beta >= 1.0:
            return math.inf
        return (
            -lam * u_R * dt
            + lam * lam * sig2 / (2.0 * (1.0 - 2.0 * beta))
            - 0.5 * n * math.log1p(-2.0 * beta)
        )

    lo, hi = 0.0, rho / sig2  # β < ½ needs λ < ρ/(s²Δ)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if ell(mid) <= 0.0:
            lo = mid
        else:
            hi = mid
    return lo


def visit_escape_bound(lam: float, w: float, r0_minus_R: float = 0.0) -> float:
    """P(a visit to the recovery shell that starts at a sample r_0 = R + r0_minus_R ends beyond
    the recovery ball R + w) ≤ exp(−λ (w − r0_minus_R)) (optional stopping of exp(λ r_k) at the
    first sample back inside or beyond the ball; docs/sampled_data.md §6), at most 1."""
    return float(min(1.0, math.exp(-float(lam) * (float(w) - float(r0_minus_R)))))


def inverse_risk(target: float, fn: Callable[[float], float], hi: float = 100.0) -> float:
    """The smallest d ≥ 0 with fn(d) ≤ target (fn decreasing), by bisection."""
    lo = 0.0
    if fn(hi) > target:
        return math.inf
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if fn(mid) <= target:
            hi = mid
        else:
            lo = mid
    return hi
