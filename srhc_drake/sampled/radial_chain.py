"""The unconditional risk bound and the liveness bound of the sampled-data design, per domain,
from the exact radial Markov chain of the sampled law (docs/sampled_data.md §8).

In domain (c, ε, R) with shell w the held command of a sample at r = ‖x − c‖ is radial and
inward, of size m(r) = min(u_max, ‖u_M(r)‖) for r ≤ R and u_max beyond (the recovery pull), and
b = 0, so the next sample is x' − c = ρ(r) e + sZ√Δ with ρ(r) = r − m(r)Δ, e = (x − c)/r,
Z ~ N(0, I_n). Its radius r' = ‖ρe + s√Δ Z‖ has the non-central chi law,

    P(r' > t | r) = Q_n(ρ(r)², t²)  :=  P(χ'²_n(ρ²/(s²Δ)) > t²/(s²Δ))   (``scipy.stats.ncx2``),

which depends on r only through |ρ(r)| and increases with it (the non-central χ² is
stochastically increasing in its non-centrality). So r_k is a Markov chain on [0, ∞): it is
absorbed at r ≤ ε (the switch, rule 1), it is *lost* beyond the grid's top r_top, and from a
sample at r a collision within the period has probability at most

    c(r) = Σ_j halfspace_passage(g_j − r_max, v=0) + ball_exit_bound(g_W − r_max, v=0),
    r_max = max(r, |ρ(r)|)

(with sensing the obstacle terms are one ball_exit_bound(g_S − r_max, v=0)), g_j = ‖c − o_j‖ − ρ_j,
g_W = R_W − ‖c − c_W‖: the deterministic part c + (r − m t)e, t ∈ [0, Δ], of the path stays
within r_max of c, so only the noise must cover the rest (docs/sampled_data.md §8; each term is
also at most the direction-free one, drift u_max toward the obstacle from radius r).

**The value functions.** With W_t(r) the probability of a collision or a lost sample within t
periods from r (before the switch), the Markov property gives W_{t+1}(r) ≤ min(1, c(r) + E_r
W_t(r')), W_0 = 0. On a grid ε = r_0 < … < r_N = R + w (R a grid point) with cells
C_j = (r_{j−1}, r_j], let H be nondecreasing in j with H(j) ≥ W_t on C_j; then for r ∈ C_j

    c(r) + E_r[W_t(r')] ≤ c_j + E_{ρ̄_j}[H̃(r')],   ρ̄_j ≥ sup_{r ∈ C_j} |ρ(r)|,

c_j = c at r_max = max(r_j, ρ̄_j) (every gap term decreases in r_max),
H̃ = H on the cells, 0 below ε, 1 beyond r_top (nondecreasing, and r' is stochastically largest at
the largest |ρ|), and the running maximum over j keeps the new H nondecreasing. ρ̄_j comes from
interval bounds of m on the cell: with g decreasing and |g'| decreasing in r,
m ∈ [s²|g'(r_j)|/(g(r_{j−1}) + κ), s²|g'(r_{j−1})|/(g(r_j) + κ)] ∩ [0, u_max], κ = 1/expm1(M)
(‖u_M‖ = s²|g'|/(g + κ), docs §1), so |ρ| ≤ max(r_j − Δ m_lo, Δ m_hi − r_{j−1}). Every
probability Q_n is evaluated in floating point; :data:`ETA` per period (summed over the periods
iterated) covers its error (the step's weights are differences of a decreasing sequence, so an
error ≤ η/2 in each Q moves the step by at most η).

Two sequences: from H_0 = 0 (W_t, increasing in t), and from H_0 = 1 (decreasing in t, each
iterate ≥ P(collision or lost within t, or no switch yet after t periods) ≥ P(collision or lost
ever)). P(collision or lost in the domain) ≤ min of the two at the last period iterated (the
first at t = K, the second at any t, so the iteration may stop early: :data:`MAX_ITERATIONS`).
With a time penalty q > 0 the law is that of ψ_M of (L − q)ψ = 0, saturated, and the interval of m
on a cell comes from :func:`srhc_drake.sampled.penalised.command_interval`. With c ≡ 0 the second sequence U_t bounds P(no switch
after t periods, or lost): the **liveness** curve, whose sum over t bounds the expected number of
periods to the switch (lost runs counted as never switching).

**Fine grids** (``step`` > 1, above 100 Hz in :func:`run_bound`): the cell bias (up to one cell
width per period against the pull mΔ) needs more cells as the rate grows; with ρ̂ = running max
of ρ̄, tails evaluated only in a band of a few s√Δ around ρ̂_j and the mass beyond it moved up
(:func:`_banded_ordered`), the rows are stochastically ordered, the step is linear on
nondecreasing vectors, and k = 2^p periods are one product with P^k (:func:`_power_iterate`,
docs/sampled_data.md §8 "Fine grids").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy import stats

from srhc_drake.core.errors import InputError
from srhc_drake.sampled.bounds import ball_exit_bound, halfspace_passage

if TYPE_CHECKING:
    from srhc_drake.sampled.design import SampledDesign

__all__ = ["DomainChain", "domain_chain", "run_bound", "default_cells", "default_step", "ETA"]

#: floating-point allowance per period on the value functions (see the module docstring)
ETA = 1e-12
#: the most periods :func:`run_bound` iterates per domain. Stopping early is valid: the sequence
#: from 1 bounds the risk at every iterate, and the survival curve's last value holds beyond its
#: end (U is nonincreasing); it only loosens the bound where a domain has not converged by then
#: (at 1 kHz on ``paper_fig2`` the iteration would otherwise run K = 2·10⁴ periods per domain)
MAX_ITERATIONS = 6000
#: the most k-step products of the fine-grid computation (``step`` > 1): a product costs N² per
#: column whatever k is, so it may run up to max(MAX_ITERATIONS, MAX_STEPS·k) periods
MAX_STEPS = 800


@dataclass(frozen=True)
class DomainChain:
    """The bounds of one domain from an entry radius (module docstring).

    risk: P(collision or lost sample while the domain is active) ≤ risk. lost: the same with
    c ≡ 0 (P(lost) alone). survival: U_t, t = 0..len − 1 (U_0 = 1): P(no switch after t periods,
    or lost) ≤ U_t; beyond its end the last value holds. periods_bound: Σ_t U_t, a bound on the
    expected number of periods to the switch (lost counting as never switching, truncated at
    the periods iterated). iterations: the periods iterated (a multiple of ``step``, possibly past
    K; the survival curve is then a staircase on the multiples of ``step``). cells: N.
    """

    risk: float
    lost: float
    survival: np.ndarray
    periods_bound: float
    iterations: int
    cells: int

    def timeout(self, periods: int) -> float:
        """U at ``periods`` (the last value beyond the curve)."""
        s = self.survival
        return float(s[min(int(periods), len(s) - 1)])


def _g_and_slope(r, eps, R, n):
    """g(r) (harmonic, 1 at ε, 0 at R) and |g'(r)| for n ≥ 2 (closed_form, docs/mathematics.md)."""
    if n == 2:
        L = math.log(R / eps)
        return np.log(R / r) / L, 1.0 / (r * L)
    p = n - 2.0
    den = eps ** (-p) - R ** (-p)
    return (r ** (-p) - R ** (-p)) / den, p * r ** (-p - 1.0) / den


def _rho_bound(grid, j_R, eps, R, n, s2, M, u_max, dt, q=0.0):
    """ρ̄_j ≥ sup_{r ∈ C_j} |r − m(r)Δ| per cell (interval bounds of m; beyond R, m = u_max).
    With a time penalty q > 0 the bounds of :func:`srhc_drake.sampled.penalised.command_interval`
    (monotone parts of ψ_M), clipped to [−u_max, u_max] (the saturation)."""
    lo, hi = grid[:-1], grid[1:]
    m_lo = np.full(lo.shape, float(u_max))
    m_hi = np.full(lo.shape, float(u_max))
    inside = np.arange(lo.size) < j_R
    if q > 0:
        from srhc_drake.sampled.penalised import command_interval

        a, b = command_interval(lo[inside], hi[inside], eps, R, n, s2, q, M)
        m_lo[inside] = np.clip(a, -u_max, u_max)
        m_hi[inside] = np.clip(b, -u_max, u_max)
        return np.maximum(np.maximum(hi - dt * m_lo, dt * m_hi - lo), 0.0)
    kappa = 1.0 / math.expm1(M) if M < 700 else 0.0
    g_lo, s_lo = _g_and_slope(lo[inside], eps, R, n)
    g_hi, s_hi = _g_and_slope(hi[inside], eps, R, n)
    g_hi = np.maximum(g_hi, 0.0)
    pad = 1e-9  # relative allowance for the rounding of g, g' (and of the engine's law)
    with np.errstate(divide="ignore"):
        m_lo[inside] = np.minimum(u_max, s2 * s_hi / (g_lo + kappa) * (1 - pad))
        m_hi[inside] = np.minimum(u_max, s2 * s_lo / (g_hi + kappa) * (1 + pad))
    return np.maximum(np.maximum(hi - dt * m_lo, dt * m_hi - lo), 0.0)


def _tails(rho, grid, s2dt, n):
    """Q[j, m] = P(‖ρ_j e + √(s²Δ) Z‖ > grid[m]) (non-central χ²_n survival)."""
    x, nc = np.broadcast_arrays((grid[None, :] ** 2) / s2dt, (rho[:, None] ** 2) / s2dt)
    out = np.empty(x.shape)
    zero = nc < 1e-300
    out[zero] = stats.chi2.sf(x[zero], n)
    out[~zero] = stats.ncx2.sf(x[~zero], n, nc[~zero])
    return np.clip(out, 0.0, 1.0)


def _cost(grid, rho, gaps, ws_gap, sense_gap, n, s2, dt, u_max, radial=True):
    """c_j ≥ P(collision within the period | a sample in C_j), per cell (docs/sampled_data.md §8).

    The deterministic part of the path from a sample at r ∈ C_j stays within radius
    r_max = max(r, |ρ(r)|) ≤ max(r_j, ρ̄_j) of c (the held command is radial), so obstacle j,
    inside the half-space n_j·(y − c) ≥ g_j, needs the driftless passage
    halfspace_passage(g_j − r_max, v = 0) and the workspace (and, with sensing, the sensed ball)
    ball_exit_bound(g − r_max, v = 0); each term is also bounded by the old, direction-free term
    at the cell's top (drift u_max toward the obstacle from radius r_j), and the smaller is
    taken. At most 1. ``radial=False``: the direction-free term alone (the bound before issue 24,
    kept for comparison)."""
    v = float(u_max)
    top = grid[1:]
    reach = np.maximum(top, rho) if radial else np.full(top.shape, np.inf)
    c = np.empty(top.size)
    for k in range(top.size):
        r, a = float(top[k]), float(reach[k])
        p = sum(
            min(halfspace_passage(g - a, 0.0, s2, dt), halfspace_passage(g - r, v, s2, dt))
            for g in gaps
        )
        for g in (ws_gap, sense_gap):
            if g is not None:
                p += min(
                    ball_exit_bound(g - a, 0.0, s2, dt, n), ball_exit_bound(g - r, v, s2, dt, n)
                )
        c[k] = min(1.0, p)
    return c


def _banded_ordered(rho, grid, s2dt, n, width=9.0):
    """Q̃ ≥ Q, with rows stochastically ordered, from the band of a few s√Δ around ρ̂_j only
    (docs/sampled_data.md §8, "Fine grids"). ρ̂ = running maximum of ρ̄ (still ≥ sup |ρ| on
    C_j), band [ρ̂_j − 9σ, ρ̂_j + σ√(χ²_n upper 10⁻¹⁸ point)], σ = s√Δ. Outside it the mass is
    moved up: Q̃_{j,m} = 1 below the band (the mass under it goes to the band's lowest cell) and
    the floor T_j = max_{i≤j} Q_{i,hi_i} above it (the tail beyond the band goes to 1), also
    inside the band (Q̃ = max(Q, T_j)). Then Q̃ ≥ Q, nonincreasing in m, nondecreasing in j."""
    rho = np.maximum.accumulate(rho)
    sd = math.sqrt(s2dt)
    up = sd * math.sqrt(stats.chi2.isf(1e-18, n))
    N = rho.size
    lo = np.searchsorted(grid, rho - width * sd, side="right") - 1  # r_lo ≤ ρ̂ − 9σ (or 0)
    lo = np.clip(lo, 0, N)
    hi = np.clip(np.searchsorted(grid, rho + up, side="left"), 0, N)  # r_hi ≥ ρ̂ + up (or N)
    hi = np.maximum(hi, lo)
    counts = hi - lo + 1
    rows = np.repeat(np.arange(N), counts)
    cols = np.concatenate([np.arange(a, b + 1) for a, b in zip(lo, hi, strict=True)])
    x = grid[cols] ** 2 / s2dt
    nc = rho[rows] ** 2 / s2dt
    q = np.empty(x.shape)
    zero = nc < 1e-300
    q[zero] = stats.chi2.sf(x[zero], n)
    q[~zero] = stats.ncx2.sf(x[~zero], n, nc[~zero])
    q = np.clip(q, 0.0, 1.0)
    ends = np.cumsum(counts) - 1
    T = np.maximum.accumulate(q[ends])
    Qt = np.ones((N, N + 1))
    Qt[rows, cols] = np.maximum(q, T[rows])
    above = np.arange(N + 1)[None, :] > hi[:, None]
    Qt = np.where(above, T[:, None], Qt)
    # nonincreasing in m, then nondecreasing in j (both only raise Q̃ beyond rounding)
    return np.maximum.accumulate(np.minimum.accumulate(Qt, axis=1), axis=0)


def _power_iterate(P, base, j0, periods, stop, step, tol):
    """The four sequences of :func:`domain_chain` advanced ``step`` = 2^k periods at a time:
    with P mapping nondecreasing vectors to nondecreasing ones and ``base`` nondecreasing, the
    per-period step H ↦ base + P H needs no running maximum, so ``step`` periods are
    H ↦ b_k + P^k H, b_k = Σ_{i<k} P^i base (by squaring); after each k-step min(1, running
    max) (both only raise H, and keep it nondecreasing). Floating point: an error ≤ η/2 in every
    Q̃ moves each of the k periods by at most η (the vectors it acts on lie in [0, 1] and are
    nondecreasing, and P^i is substochastic), so kη (:data:`ETA`) is added per k-step; nonnegative
    products of length N err by at most γ_N = N·2⁻⁵³/(1 − N·2⁻⁵³) relative, so P^k and b_k by
    (k − 1)γ_N and the k-step by γ_N more (H ≤ 1, rows of P^k ≤ 1): 2kγ_N is added too. Returns
    (H, survival at every period as a staircase, periods iterated)."""
    N = P.shape[0]
    A, b = P.copy(), base.copy()
    k = 1
    while k < step:
        b = b + A @ b
        A = A @ A
        k *= 2
    u = N * 2.0**-53
    fp = k * ETA + 2.0 * k * u / (1.0 - u)
    H = np.zeros((N, 4))
    H[:, 1] = H[:, 3] = 1.0
    surv = [1.0]
    t = 0
    while t < stop:
        H = np.minimum(1.0, np.maximum.accumulate(b + fp + A @ H, axis=0))
        t += k
        lo_r, hi_r, lo_l, hi_l = H[j0]
        surv.extend([surv[-1]] * (k - 1) + [hi_l])  # U is nonincreasing: U_{t−k} bounds U_{t−k+i}
        if hi_r - lo_r <= tol * lo_r and hi_l - lo_l <= tol * max(lo_l, 1e-300):
            break
    return H, np.asarray(surv[: max(t, 0) + 1]), t


def _period_iterate(rho, grid, s2, dt, n, cost, j0, periods, stop, tol):
    """The four sequences of :func:`domain_chain`, one matrix product per period: risk from 0
    and from 1, lost only (c ≡ 0) from 0 and from 1. Returns (H, survival, periods iterated)."""
    N = rho.size
    Q = _tails(rho, grid, s2 * dt, n)  # (N, N + 1)
    P = np.clip(Q[:, :-1] - Q[:, 1:], 0.0, 1.0)  # into cell m
    lost = Q[:, -1]

    base = np.stack([cost, cost, np.zeros(N), np.zeros(N)], axis=1) + lost[:, None] + ETA
    H = np.zeros((N, 4))
    H[:, 1] = H[:, 3] = 1.0
    surv = np.empty(periods + 1)
    surv[0] = 1.0
    t = 0
    while t < stop:
        H = np.minimum(1.0, np.maximum.accumulate(base + P @ H, axis=0))
        t += 1
        lo_r, hi_r, lo_l, hi_l = H[j0]
        surv[t] = hi_l
        if hi_r - lo_r <= tol * lo_r and hi_l - lo_l <= tol * max(lo_l, 1e-300):
            break
    return H, surv[: t + 1], t


def domain_chain(
    *,
    eps: float,
    R: float,
    n: int,
    s2: float,
    M: float,
    u_max: float,
    dt: float,
    entry: float,
    periods: int,
    obstacle_gaps: npt.ArrayLike = (),
    workspace_gap: float | None = None,
    sensing_gap: float | None = None,
    reach: float | None = None,
    cells: int = 240,
    tol: float = 1e-3,
    q: float = 0.0,
    max_iterations: int | None = None,
    step: int = 1,
) -> DomainChain:
    """The bounds of the module docstring for one domain (centre c, ε, R, penalty M) entered at
    radius ``entry``, over at most ``periods`` periods (K), on about ``cells`` cells.

    ``obstacle_gaps``: ‖c − o_j‖ − ρ_j per known obstacle (a point at radius r keeps g_j − r
    from obstacle j); ``workspace_gap``: R_W − ‖c − c_W‖; ``sensing_gap``: with unknown obstacles,
    a distance from c within which there is none (one ball-exit term covers them all). The grid
    runs from ε to r_top = min(every gap, R + ``reach``), beyond which the value is 1. The
    iteration stops early where the two sequences agree within ``tol`` relative (the upper one is
    then stated, which is valid at every horizon). ``step`` > 1 (a power of 2): the fine-grid
    computation, banded ordered tails and ``step`` periods per product
    (:func:`_banded_ordered`, :func:`_power_iterate`; the survival curve is then a staircase)."""
    if not (0 < eps < R and n >= 2 and s2 > 0 and dt > 0 and u_max > 0):
        raise InputError("domain", f"needs 0 < ε < R and n ≥ 2 (ε={eps}, R={R}, n={n})")
    gaps = [float(g) for g in np.atleast_1d(np.asarray(obstacle_gaps, float))]
    tops = gaps + [g for g in (workspace_gap, sensing_gap) if g is not None]
    r_top = min(tops) if tops else math.inf
    if reach is not None:
        r_top = min(r_top, R + float(reach))
    if not math.isfinite(r_top):
        raise InputError("reach", "needs a finite reach when nothing bounds the domain")
    if entry <= eps:
        return DomainChain(0.0, 0.0, np.array([0.0]), 0.0, 0, 0)
    if entry > r_top or r_top <= R:
        return DomainChain(1.0, 1.0, np.array([1.0]), math.inf, 0, 0)
    n_in = max(8, int(round(cells * (R - eps) / (r_top - eps))))
    n_out = max(4, cells - n_in)
    grid = np.concatenate([np.linspace(eps, R, n_in + 1), np.linspace(R, r_top, n_out + 1)[1:]])
    N = grid.size - 1
    rho = _rho_bound(grid, n_in, eps, R, n, s2, M, u_max, dt, q)
    j0 = int(np.searchsorted(grid, entry, side="left")) - 1  # cell holding entry
    j0 = min(max(j0, 0), N - 1)
    stop = periods if max_iterations is None else min(periods, int(max_iterations))
    cost = _cost(grid, rho, gaps, workspace_gap, sensing_gap, n, s2, dt, u_max)
    if step > 1:
        Q = _banded_ordered(rho, grid, s2 * dt, n)
        P = np.clip(Q[:, :-1] - Q[:, 1:], 0.0, 1.0)
        cost = np.maximum.accumulate(cost)
        base = np.stack([cost, cost, np.zeros(N), np.zeros(N)], axis=1) + Q[:, -1:] + ETA
        H, surv, t = _power_iterate(P, base, j0, periods, stop, int(step), tol)
    else:
        H, surv, t = _period_iterate(rho, grid, s2, dt, n, cost, j0, periods, stop, tol)
    lo_r, hi_r, lo_l, hi_l = H[:, 0], H[:, 1], H[:, 2], H[:, 3]
    risk = float(lo_r[j0] if t >= periods else hi_r[j0])
    lost_b = float(lo_l[j0] if t >= periods else hi_l[j0])
    survival = surv
    return DomainChain(
        risk=min(1.0, risk),
        lost=min(1.0, lost_b),
        survival=survival,
        periods_bound=float(survival.sum()),
        iterations=t,
        cells=N,
    )


def _entry_radii(design) -> list[float]:
    """Per domain, a radius about its centre that its entry sample cannot exceed: ‖x_0 − c_1‖
    for the first, ‖c_{i−1} − c_i‖ + ε_{i−1} after a switch (the switch sample lies in
    B̄(c_{i−1}, ε_{i−1}); rule 1, docs/sampled_data.md §3)."""
    doms = design.plan.domains
    out = [float(np.linalg.norm(np.asarray(design.plan.start, float) - doms[0].center))]
    for a, b in zip(doms[:-1], doms[1:], strict=True):
        out.append(float(np.linalg.norm(a.center - b.center) + a.eps))
    return out


@dataclass(frozen=True)
class _Curve:
    """A survival curve alone (what :func:`_sum_tail` reads of a :class:`DomainChain`)."""

    survival: np.ndarray


def _split_periods(parts, K: int) -> np.ndarray:
    """T_i with Σ T_i ≤ K that makes Σ_i U_i(T_i) small: the Lagrangian split
    T_i(λ) = argmin_t U_i(t) + λ t (the points of the lower convex hull of each curve), with the
    smallest λ on a bisection in log λ whose Σ T_i(λ) ≤ K, then the periods left over in chunks
    to the domain whose U drops most. Any split gives a valid bound (every domain switches
    within its T_i, or one of the U_i events happened)."""
    D = len(parts)
    curves = [np.asarray(p.survival, float) for p in parts]
    ts = [np.arange(c.size, dtype=float) for c in curves]

    def split(lam):
        return np.array([int(np.argmin(c + lam * t)) for c, t in zip(curves, ts, strict=True)])

    lo, hi = -40.0, 2.0  # log10 λ: at 10² every T_i = 0 (U ≤ 1)
    T = split(10.0**hi)
    if split(10.0**lo).sum() <= K:
        T = split(10.0**lo)
    else:
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            Tm = split(10.0**mid)
            if Tm.sum() <= K:
                hi, T = mid, Tm
            else:
                lo = mid
    chunk = max(1, K // (50 * D))
    for _ in range((K - int(T.sum())) // chunk):
        gain = [p.timeout(t) - p.timeout(t + chunk) for p, t in zip(parts, T, strict=True)]
        if max(gain) <= 0:
            break
        T[int(np.argmax(gain))] += chunk
    return T


def _sum_tail(parts, K: int, step: int = 1) -> float:
    """P(Y_1 + … + Y_D > K) for independent Y_i with P(Y_i > t) = U_i(t) (the survival curves;
    beyond a curve's end its last value is mass at +∞), by convolving the laws on 0..K.

    This bounds P(time-out): a run times out iff the periods τ_i spent in the domains sum past
    K, and at each switch sample, given the past, P(τ_{i+1} > t | past) ≤ U_{i+1}(t) (the chain's
    bound holds from every entry radius up to the domain's, the strong Markov property of the
    sampled chain), so (τ_i) is stochastically dominated by independent Y_i with those tails and
    Σ τ_i by Σ Y_i. Tighter than the union over a split of K (:func:`_split_periods`), which
    asks every domain to finish in its own share. The convolution is direct (``np.convolve``)
    and its rounding is covered by ``1e-12`` per domain. ``step`` = k > 1: every curve is a
    staircase on the multiples of k (:func:`_power_iterate`), so every Y_i is a multiple of k and
    P(ΣY_i > K) = P(Σ Y_i/k > ⌊K/k⌋): the same convolution on the lattice kℕ (k² cheaper)."""
    if step > 1:
        parts = [_Curve(np.asarray(p.survival, float)[::step]) for p in parts]
        K = K // step
    acc = np.zeros(K + 1)
    acc[0] = 1.0
    for p in parts:
        u = np.asarray(p.survival, float)
        L = min(u.size, K + 1)
        pmf = np.zeros(L)
        pmf[1:L] = np.clip(u[: L - 1] - u[1:L], 0.0, None)  # P(Y = t), t = 1..L−1 (U_0 = 1)
        acc = np.convolve(acc, pmf)[: K + 1]
    return float(min(1.0, max(0.0, 1.0 - float(acc.sum())) + 1e-12 * len(parts)))


def default_cells(rate_hz: float) -> int:
    """The grid of :func:`run_bound`: 240 cells up to 100 Hz, 480 for (100, 250] Hz, 1440 above
    (the cell bias, up to one cell width per period, grows against the pull m(r)Δ as Δ falls;
    above 100 Hz the fine-grid computation of :func:`default_step` keeps the cost down;
    docs/sampled_data.md §8)."""
    r = float(rate_hz)
    return 240 if r <= 100.0 else (480 if r <= 250.0 else 1440)


def default_step(rate_hz: float) -> int:
    """Periods per product of :func:`run_bound`: 1 (the per-period iteration) up to 100 Hz,
    else the power of 2 nearest rate/16 (16 at 200 Hz, 32 at 500 Hz, 64 at 1 kHz): the banded,
    ordered tails and k-step products of :func:`_power_iterate`."""
    r = float(rate_hz)
    return 1 if r <= 100.0 else int(2 ** round(math.log2(r / 16.0)))


def run_bound(
    design: SampledDesign,
    *,
    liveness: float = 1e-3,
    cells: int | None = None,
    step: int | None = None,
) -> dict:
    """The design's a-priori, unconditional statements (docs/sampled_data.md §8).

    ``B`` = Σ_i risk_i ≥ P(collision) (no coverage condition: a run that collides does so while
    some domain is active, and each domain's term bounds P(collision or a lost sample while it
    is active), union over the domains); ``lost`` = Σ_i lost_i ≥ P(a sample reaches an
    obstacle's or the boundary's distance, the grid's top); ``timeout`` = Σ_i U_i(T_i) ≥
    P(time-out before t_max), the smaller of the tail of the sum of the domains' periods
    (:func:`_sum_tail`) and ``timeout_union``, the union over a split of the K periods
    (:func:`_split_periods`; the per-domain ``timeout`` entries are that split's); ``mean_periods`` = Σ_i
    periods_bound_i, a bound on the expected number of periods to the goal counting a lost run
    as never arriving (truncated at the periods iterated); ``live``: timeout ≤ ``liveness``."""
    g = design.geometry
    n, K = design.n, design.periods
    cells = default_cells(design.rate_hz) if cells is None else int(cells)
    step = default_step(design.rate_hz) if step is None else int(step)
    parts = []
    for dom, M, e in zip(design.plan.domains, design.M, _entry_radii(design), strict=True):
        if design.sensing:  # unknown obstacles: none within R + δ + w of the centre
            og, sg = (), dom.R + design.buffer + design.shell
        else:
            og = np.linalg.norm(g[0].reshape(-1, n) - dom.center, axis=1) - g[1]
            sg = None
        wg = float(g[3] - np.linalg.norm(dom.center - g[2])) if g[3] > 0 else None
        parts.append(
            domain_chain(
                eps=dom.eps,
                R=dom.R,
                n=n,
                s2=design.s2,
                M=M,
                u_max=design.u_max,
                dt=design.period,
                entry=e,
                periods=K,
                obstacle_gaps=og,
                workspace_gap=wg,
                sensing_gap=sg,
                reach=3.0 * (design.buffer + design.shell),
                cells=cells,
                q=float(getattr(design, "time_penalty", 0.0)),
                max_iterations=max(MAX_ITERATIONS, MAX_STEPS * step if step > 1 else 0),
                step=step,
            )
        )
    E = np.array([p.periods_bound for p in parts])
    T = _split_periods(parts, K)
    timeout_union = float(min(1.0, sum(p.timeout(t) for p, t in zip(parts, T, strict=True))))
    timeout = min(timeout_union, _sum_tail(parts, K, step))
    B = float(min(1.0, sum(p.risk for p in parts)))
    return {
        "B": B,
        "lost": float(min(1.0, sum(p.lost for p in parts))),
        "timeout": timeout,
        "timeout_union": timeout_union,
        "live": bool(timeout <= liveness),
        "liveness_target": float(liveness),
        "mean_periods": float(E.sum()),
        "mean_arrival_bound": float(E.sum() * design.period),
        "domains": [
            {
                "risk": p.risk,
                "lost": p.lost,
                "periods_bound": p.periods_bound,
                "timeout_budget": int(t),
                "timeout": p.timeout(t),
                "iterations": p.iterations,
                "cells": p.cells,
            }
            for p, t in zip(parts, T, strict=True)
        ],
        "method": "radial Markov chain of the sampled law, monotone upper bounds on "
        f"{cells} cells, floating-point allowance {ETA:g} per period (docs/sampled_data.md §8)",
    }
