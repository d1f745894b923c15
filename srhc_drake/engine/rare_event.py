"""Rare-event estimation of the outer-exit probability of the ``bounded`` law (issue 24).

What is estimated
-----------------
In an annulus D = {ε < r < R}, r = ‖x − c‖, the ``bounded`` law u_M = s² ∇log g_M,
g_M = e^(−M) + (1 − e^(−M)) g (docs/mathematics.md, "Bounded inputs"), steers
dx = u_M dt + s dW, and leaves D through the outer sphere with the small probability
p_out(x) = e^(−M)(1 − g(x))/g_M(x) (:func:`srhc_drake.exitlaw.closed_form.bounded_outer_exit_probability`).
The estimators here do not use that closed form: they simulate paths and weight them, and the
closed form is what the tests compare them with.

The simulated chain
-------------------
Both the target and the sampling law are simulated by the same Markov chain: Euler–Maruyama
steps x₁ = x + u(x) h + s ΔW with exact Gaussian increments ΔW ~ N(0, h I), the batch engine's
state-dependent step (:mod:`srhc_drake.engine.api`, "Scheme"): with d_in = r − ε, d_out = R − r,
δ = ``floor`` · ε and d* = e^(−M)/|g'(R)|,

    h = min(dt_max, c_diff max(d_in, δ)²/s², c_out max(d_out, min(δ, d*))²/s²,
            c_drift min(max(d_in, δ), max(d_out, min(δ, d*)))/F(x)),

where F(x) = max(‖u_M(x)‖, ‖u_T(x)‖) is the larger of the two drifts (below), so that h is a
function of the state alone, the same whichever law is simulated; and the engine's Brownian-bridge
test for a crossing of either sphere between grid points, P[cross | y₀, y₁] = exp(−2 y₀ y₁/(s² h)),
exit point interpolated and projected onto the sphere. Euler, not the engine's default Heun
corrector: the likelihood ratio of two Euler chains is the ratio of two Gaussian densities, in
closed form.

Importance sampling (``method="is"``)
-------------------------------------
The paths are simulated under the drift u_β = (1 − β) u_M + β u_T, with the tilt
u_T = s² ∇log h_T, h_T = 1 − g (the outer-exit probability of the uncontrolled process: the Doob
h-transform that leaves through the outer sphere; for β = 1 it is the zero-variance change of
measure of the continuous problem, since P_M conditioned on the outer exit is that h-transform).
With Δ = u_β − u_M, the density ratio of one step of the target chain to one step of the
simulated chain, at the simulated end point x₁ = x + u_β h + s ΔW, is

    log w = −(Δ·ΔW)/s − ‖Δ‖² h/(2 s²)            (the discrete Girsanov weight, θ = Δ/s),

and the crossing decisions have the same conditional law in both chains (a Brownian bridge
between the two end points), so W = Π w over a path is exactly the likelihood ratio of the
target chain to the simulated one, and

    p̂ = (1/N) Σ W_i 1{path i left through the outer sphere}

is unbiased for the target chain's outer-exit probability; E_Q[W] = 1 (tested). Its difference from
the closed form is the discretisation bias of the chain (measured, docs in the report of issue 24).

Multilevel splitting (``method="splitting"``)
---------------------------------------------
Fixed-effort splitting (Cérou & Guyader 2007; Glasserman et al. 1999) on the distance to the outer
sphere under the target chain itself: levels d_k = d₀ ρ^k (d₀ = R − r₀) down to d*, N particles per
stage, started from the entrance states of the previous stage drawn uniformly with replacement; a
particle stops on the inner sphere, at the outer sphere, or at the first grid point with
R − r ≤ d_{k+1}. With p̂_k the fraction of stage k that reached its level and o_k its outer exits,

    p̂ = Σ_k (Π_{i<k} p̂_i) o_k / N

is unbiased for the same chain's outer-exit probability (the unnormalised Feynman–Kac particle
measure is unbiased, Del Moral 2004, Thm 7.4.2).

A plan (``plan_outer_exit_probability``)
----------------------------------------
For a chain of domains (the forced switches of the Markov string: inner exit of domain k enters
domain k + 1), P(some domain is left through its outer sphere) = Σ_k E[1{domains < k passed}
p_k(x entering k)] (the events are disjoint: a run stops at its first outer exit). Each path runs
the target chain through the domains; at the entry of every domain it also runs one independent
tilted path from the entry state, whose weighted indicator is a conditionally unbiased estimate of
p_k(entry). The sum over the domains passed is an unbiased estimate per path.

Confidence limits are those of the central limit theorem on the per-path estimates
(:func:`srhc_drake.analysis.studies.rare_event.interval`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from numba import prange

from srhc_drake.core.checks import finite, integer, positive
from srhc_drake.core.errors import InputError
from srhc_drake.core.jit import kernel
from srhc_drake.core.rng import normals, seed_state, uniform
from srhc_drake.exitlaw import closed_form as ep

if TYPE_CHECKING:
    from srhc_drake.core.geometry import Domain
__all__ = [
    "annulus_batch",
    "annulus_run",
    "ChainStep",
    "check_beta",
    "check_confidence",
    "check_penalty",
    "END_INNER",
    "END_LEVEL",
    "END_OUTER",
    "END_STOP",
    "METHODS",
    "PathSample",
    "penalty_for_probability",
    "plan_batch",
    "sample_annulus",
    "sample_plan",
    "split_annulus",
    "splitting_levels",
    "tilt_w",
]

#: end codes of one simulated piece of path
END_INNER, END_OUTER, END_STOP, END_LEVEL = 0, 1, 2, 3

METHODS = ("mc", "is", "splitting")


# ---------------------------------------------------------------- kernels
@kernel(inline=True)
def tilt_w(r, eps, n):
    """(1/r) d log h_T/dr for h_T = 1 − g (exact g), so that u_T = s² tilt_w · (x − c):

    n = 1: 1/(r (r − ε));   n = 2: 1/(r² log(r/ε));   n ≥ 3: (n−2)/(r² ((r/ε)^(n−2) − 1)).
    """
    if n == 1:
        return 1.0 / (r * (r - eps))
    if n == 2:
        return 1.0 / ((r * r) * math.log1p((r - eps) / eps))
    p = n - 2.0
    return p / ((r * r) * math.expm1(p * math.log(r / eps)))


@kernel
def annulus_run(
    x, c, eps, R, s2, M, beta, st, t_stop, d_stop, c_diff, c_out, c_drift, floor, dt_max, max_steps
):
    """Run the chain of the module docstring from x (overwritten with the end state) under the
    drift (1 − β) u_M + β u_T, until the inner sphere (END_INNER), the outer sphere (END_OUTER),
    the time ``t_stop`` or ``max_steps`` steps (END_STOP), or a grid point with R − r ≤ ``d_stop``
    (END_LEVEL; d_stop ≤ 0: never). Returns (end code, log W, t, steps), log W the log-likelihood
    ratio of the target chain (law u_M) to the simulated one."""
    n = x.shape[0]
    s = math.sqrt(s2)
    kappa = ep.law_offset(eps, R, n, ep.BOUNDED, M)
    gp = -ep.radial_terms(R, eps, R, n, ep.EXACT, 0.0)[3]
    delta = floor * eps
    dlo = math.exp(-M) / gp
    if delta < dlo:
        dlo = delta
    cd = c_diff / s2
    co = c_out / s2
    z = np.empty(n)
    x1 = np.empty(n)
    logw = 0.0
    t = 0.0
    steps = 0
    r = 0.0
    for j in range(n):
        r += (x[j] - c[j]) ** 2
    r = math.sqrt(r)
    while True:
        din = r - eps
        dout = R - r
        wm = ep.radial_w(r, R, n, ep.BOUNDED, kappa)
        wt = tilt_w(r, eps, n)
        ws = (1.0 - beta) * wm + beta * wt
        fmax = s2 * r * max(abs(wm), abs(wt))
        di = din if din > delta else delta
        do = dout if dout > dlo else dlo
        h = dt_max
        hh = cd * di * di
        if hh < h:
            h = hh
        hh = co * do * do
        if hh < h:
            h = hh
        dd = c_drift * (di if di < do else do)
        if h * fmax > dd:
            h = dd / fmax
        last = False
        if t + h >= t_stop:
            h = t_stop - t
            last = True
        normals(st, z)
        sh = s * math.sqrt(h)
        dot = 0.0
        r12 = 0.0
        for j in range(n):
            dw = sh * z[j]
            xc = x[j] - c[j]
            dot += xc * dw
            x1[j] = x[j] + s2 * ws * xc * h + dw
            r12 += (x1[j] - c[j]) ** 2
        dlt = ws - wm  # Δ = s² (ws − wm)(x − c)
        logw += -dlt * dot - 0.5 * s2 * dlt * dlt * r * r * h
        steps += 1
        r1 = math.sqrt(r12)
        y1 = r1 - eps
        w1 = R - r1
        hit = -1
        if y1 <= 0.0:
            hit = END_INNER
        elif w1 <= 0.0:
            hit = END_OUTER
        else:
            sr2h = s2 * h
            q = 2.0 * din * y1
            if q < 40.0 * sr2h and uniform(st) < math.exp(-q / sr2h):
                hit = END_INNER
            else:
                q = 2.0 * dout * w1
                if q < 40.0 * sr2h and uniform(st) < math.exp(-q / sr2h):
                    hit = END_OUTER
        if hit >= 0:
            if hit == END_INNER:
                theta = din / (din + abs(y1))
                rho = eps
            else:
                theta = dout / (dout + abs(w1))
                rho = R
            re = 0.0
            for j in range(n):
                x1[j] = x[j] + theta * (x1[j] - x[j])
                re += (x1[j] - c[j]) ** 2
            re = math.sqrt(re)
            for j in range(n):
                x[j] = c[j] + (x1[j] - c[j]) * (rho / re)
            return hit, logw, t + theta * h, steps
        for j in range(n):
            x[j] = x1[j]
        r = r1
        t = t_stop if last else t + h
        if d_stop > 0.0 and w1 <= d_stop:
            return END_LEVEL, logw, t, steps
        if last or steps >= max_steps:
            return END_STOP, logw, t, steps


@kernel(parallel=True)
def annulus_batch(
    X0,
    key,
    seed,
    c,
    eps,
    R,
    s2,
    M,
    beta,
    t_stop,
    d_stop,
    c_diff,
    c_out,
    c_drift,
    floor,
    dt_max,
    max_steps,
    code,
    logw,
    tend,
    nsteps,
    Xend,
):
    """:func:`annulus_run` for every row of X0 (path i keyed by key + i in the generator
    stream of ``seed``), results into the output arrays."""
    for i in prange(X0.shape[0]):
        st = np.empty(4, dtype=np.uint64)
        seed_state(seed, np.uint64(key + i), st)
        x = X0[i].copy()
        k, lw, t, ns = annulus_run(
            x,
            c,
            eps,
            R,
            s2,
            M,
            beta,
            st,
            t_stop,
            d_stop,
            c_diff,
            c_out,
            c_drift,
            floor,
            dt_max,
            max_steps,
        )
        code[i] = k
        logw[i] = lw
        tend[i] = t
        nsteps[i] = ns
        for j in range(x.shape[0]):
            Xend[i, j] = x[j]


@kernel(parallel=True)
def plan_batch(
    n_paths,
    first,
    seed,
    x0,
    centers,
    epss,
    Rs,
    s2,
    M,
    beta,
    t_stop,
    c_diff,
    c_out,
    c_drift,
    floor,
    dt_max,
    max_steps,
    est,
    event,
    stopped,
    nsteps,
):
    """Per path (module docstring, "A plan"): est = Σ over the domains passed of the weighted
    indicator of one tilted path from the entry state; event = 1 when the target path itself left
    a domain through its outer sphere (plain Monte Carlo from the same paths); stopped = 1 when a
    piece ended at t_stop or max_steps (the path then stops)."""
    D = Rs.shape[0]
    n = x0.shape[0]
    for i in prange(n_paths):
        gi = first + i
        st = np.empty(4, dtype=np.uint64)
        x = x0.copy()
        xt = np.empty(n)
        c = np.empty(n)
        e = 0.0
        ev = 0
        sp = 0
        ns = 0
        for k in range(D):
            for j in range(n):
                c[j] = centers[k, j]
            r = 0.0
            for j in range(n):
                r += (x[j] - c[j]) ** 2
            r = math.sqrt(r)
            if r <= epss[k]:  # already in the ε-ball: a zero-dwell segment
                continue
            if r >= Rs[k]:  # entered outside the domain: its outer exit is certain
                e += 1.0
                ev = 1
                break
            kt = END_INNER
            if beta > 0.0:
                for j in range(n):
                    xt[j] = x[j]
                seed_state(seed, np.uint64((gi * D + k) * 2), st)
                kt, lw, _, m1 = annulus_run(
                    xt,
                    c,
                    epss[k],
                    Rs[k],
                    s2,
                    M,
                    beta,
                    st,
                    t_stop,
                    0.0,
                    c_diff,
                    c_out,
                    c_drift,
                    floor,
                    dt_max,
                    max_steps,
                )
                ns += m1
                if kt == END_OUTER:
                    e += math.exp(lw)
            seed_state(seed, np.uint64((gi * D + k) * 2 + 1), st)
            kp, _, _, m2 = annulus_run(
                x,
                c,
                epss[k],
                Rs[k],
                s2,
                M,
                0.0,
                st,
                t_stop,
                0.0,
                c_diff,
                c_out,
                c_drift,
                floor,
                dt_max,
                max_steps,
            )
            ns += m2
            if kp == END_OUTER:
                ev = 1
                break
            if kp == END_STOP or kt == END_STOP:
                sp = 1
                if kp == END_STOP:
                    break
        est[i] = e
        event[i] = ev
        stopped[i] = sp
        nsteps[i] = ns


# ---------------------------------------------------------------- Python API
@dataclass(frozen=True)
class ChainStep:
    """Constants of the chain's step rule (module docstring); the engine's defaults for the
    ``bounded`` law (``batch_result.StepControl``: c_out_bounded = 0.01)."""

    c_diff: float = 0.05
    c_out: float = 0.01
    c_drift: float = 0.1
    floor: float = 0.1
    dt_max: float = 0.01
    t_stop: float = 1e3
    max_steps: int = 10_000_000

    def args(self) -> tuple:
        for name in ("c_diff", "c_out", "c_drift", "floor"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and 0 < v <= 1):
                raise InputError(f"step.{name}", f"must be a number in (0, 1], got {v!r}")
        positive("step.dt_max", self.dt_max)
        positive("step.t_stop", self.t_stop)
        integer("step.max_steps", self.max_steps)
        return (
            float(self.c_diff),
            float(self.c_out),
            float(self.c_drift),
            float(self.floor),
            float(self.dt_max),
            int(self.max_steps),
        )


@dataclass
class PathSample:
    """Per-path output of one batch: the per-path estimates ``values`` (weighted indicators; 0/1
    for plain Monte Carlo) and the diagnostics. ``weights``: W of every path (E = 1), for
    importance sampling on one annulus; ``paths``: simulated pieces of path in all."""

    values: np.ndarray
    paths: int
    steps: int
    weights: np.ndarray | None = None
    stopped: int = 0
    events: np.ndarray | None = None


def check_confidence(confidence: Any) -> float:
    c = finite("confidence", confidence)
    if not 0 < c < 1:
        raise InputError("confidence", f"must lie in (0, 1), got {c}")
    return c


def check_penalty(M: Any) -> float:
    M = finite("M", M)
    if M <= 0:
        raise InputError("M", f"must be positive, got {M}")
    return M


def check_beta(beta: Any) -> float:
    b = finite("beta", beta)
    if not 0 <= b <= 1:
        raise InputError("beta", f"must lie in [0, 1], got {b}")
    return b


def _annulus_args(x0, center, eps, R, M, s):
    c = np.ascontiguousarray(np.asarray(center, dtype=float))
    if c.ndim != 1 or c.size < 1 or not np.all(np.isfinite(c)):
        raise InputError("center", "must be a finite vector")
    x = np.ascontiguousarray(np.asarray(x0, dtype=float))
    if x.shape != c.shape or not np.all(np.isfinite(x)):
        raise InputError("x0", f"must be a finite vector of length {c.size}")
    eps, R = ep.check_radii(eps, R)
    r0 = float(np.linalg.norm(x - c))
    if not eps < r0 < R:
        raise InputError("x0", f"must lie in the open annulus {eps} < ‖x0 − center‖ < {R}")
    return x, c, eps, R, check_penalty(M), positive("s", s) ** 2, r0


def penalty_for_probability(
    p: float, x0: npt.ArrayLike, center: npt.ArrayLike, eps: float, R: float
) -> float:
    """The penalty M at which the closed form p_out(x0) equals p: from
    e^(−M)(1 − g)/(e^(−M)(1 − g) + g) = p, e^(−M) = p g / ((1 − p)(1 − g))."""
    p = finite("p", p)
    if not 0 < p < 1:
        raise InputError("p", f"must lie in (0, 1), got {p}")
    g = float(ep.hitting_probability(np.asarray(x0, float), center, eps, R))
    M = -math.log(p * g / ((1.0 - p) * (1.0 - g)))
    if M <= 0:
        raise InputError("p", f"needs a penalty M > 0; p = {p} is too large at this start")
    return M


def sample_annulus(
    x0: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    M: float,
    *,
    paths: int,
    s: float = 1.0,
    seed: int = 0,
    beta: float = 1.0,
    step: ChainStep | None = None,
) -> PathSample:
    """Per-path weighted outer-exit indicators W·1{outer} on one annulus, simulated under the
    drift (1 − β) u_M + β u_T (β = 0: plain Monte Carlo of the target chain, W = 1)."""
    integer("paths", paths)
    integer("seed", seed, minimum=0)
    x, c, eps, R, M, s2, _ = _annulus_args(x0, center, eps, R, M, s)
    beta = check_beta(beta)
    step = step or ChainStep()
    cdf, cout, cdr, fl, dtm, mx = step.args()
    X0 = np.ascontiguousarray(np.broadcast_to(x, (paths, x.size)))
    code = np.empty(paths, np.int64)
    logw, tend = np.empty(paths), np.empty(paths)
    ns = np.empty(paths, np.int64)
    Xe = np.empty_like(X0)
    annulus_batch(
        X0,
        0,
        np.uint64(seed),
        c,
        eps,
        R,
        s2,
        M,
        beta,
        float(step.t_stop),
        0.0,
        cdf,
        cout,
        cdr,
        fl,
        dtm,
        mx,
        code,
        logw,
        tend,
        ns,
        Xe,
    )
    w = np.exp(logw)
    return PathSample(
        values=np.where(code == END_OUTER, w, 0.0),
        paths=paths,
        steps=int(ns.sum()),
        weights=w,
        stopped=int(np.sum(code == END_STOP)),
    )


def splitting_levels(
    r0: float, eps: float, R: float, M: float, n: int, ratio: float = 0.2
) -> np.ndarray:
    """Distances to the outer sphere d_k = (R − r0) ρ^k, k = 1, 2, …, the last one the first
    below d* = e^(−M)/|g'(R)| (below which g_M is nearly flat)."""
    gp = -ep.radial_terms(R, eps, R, n, ep.EXACT, 0.0)[3]
    dstar = math.exp(-M) / gp
    d0 = R - r0
    k = max(1, math.ceil(math.log(d0 / dstar) / math.log(1.0 / ratio)))
    return d0 * ratio ** np.arange(1, k + 1)


def split_annulus(
    x0: npt.ArrayLike,
    center: npt.ArrayLike,
    eps: float,
    R: float,
    M: float,
    *,
    paths: int,
    s: float = 1.0,
    seed: int = 0,
    ratio: float = 0.2,
    step: ChainStep | None = None,
) -> dict:
    """Fixed-effort multilevel splitting (module docstring) with ``paths`` particles per stage;
    one run gives one estimate. Returns the estimate, the stage fractions p̂_k, the outer exits
    o_k per stage, the levels and the paths and steps used."""
    integer("paths", paths)
    integer("seed", seed, minimum=0)
    x, c, eps, R, M, s2, r0 = _annulus_args(x0, center, eps, R, M, s)
    ratio = finite("ratio", ratio)
    if not 0 < ratio < 1:
        raise InputError("ratio", f"must lie in (0, 1), got {ratio}")
    step = step or ChainStep()
    cdf, cout, cdr, fl, dtm, mx = step.args()
    levels = splitting_levels(r0, eps, R, M, x.size, ratio)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 24]))
    X = np.ascontiguousarray(np.broadcast_to(x, (paths, x.size)))
    prod, est, steps = 1.0, 0.0, 0
    fracs, outs = [], []
    for k in range(levels.size + 1):
        d_stop = float(levels[k]) if k < levels.size else 0.0
        code = np.empty(paths, np.int64)
        logw, tend = np.empty(paths), np.empty(paths)
        ns = np.empty(paths, np.int64)
        Xe = np.empty_like(X)
        annulus_batch(
            X,
            k * paths,
            np.uint64(seed),
            c,
            eps,
            R,
            s2,
            M,
            0.0,
            float(step.t_stop),
            d_stop,
            cdf,
            cout,
            cdr,
            fl,
            dtm,
            mx,
            code,
            logw,
            tend,
            ns,
            Xe,
        )
        steps += int(ns.sum())
        o = int(np.sum(code == END_OUTER))
        est += prod * o / paths
        outs.append(o)
        up = np.flatnonzero(code == END_LEVEL)
        if k == levels.size:
            break
        fracs.append(up.size / paths)
        prod *= up.size / paths
        if up.size == 0:
            break
        X = np.ascontiguousarray(Xe[rng.choice(up, size=paths, replace=True)])
    return dict(
        estimate=est,
        fractions=fracs,
        outer=outs,
        levels=levels.tolist(),
        paths=paths * len(outs),
        steps=steps,
    )


def sample_plan(
    domains: Sequence[Domain],
    x0: npt.ArrayLike,
    M: float,
    *,
    paths: int,
    s: float = 1.0,
    seed: int = 0,
    beta: float = 1.0,
    step: ChainStep | None = None,
    first_path: int = 0,
) -> PathSample:
    """Per-path estimates of P(some domain of the chain is left through its outer sphere), the
    bounded law with penalty M in every domain (module docstring, "A plan"); ``events``: the plain
    Monte Carlo indicators of the same target paths. β = 0 gives plain Monte Carlo in both."""
    integer("paths", paths)
    integer("seed", seed, minimum=0)
    integer("first_path", first_path, minimum=0)
    M = check_penalty(M)
    beta = check_beta(beta)
    s2 = positive("s", s) ** 2
    doms = list(getattr(domains, "domains", domains))
    if not doms:
        raise InputError("domains", "must contain at least one domain")
    centers = np.ascontiguousarray(np.array([np.asarray(d.center, float) for d in doms]))
    Rs = np.array([float(d.R) for d in doms])
    epss = np.array([float(d.eps) for d in doms])
    for k in range(len(doms)):
        ep.check_radii(epss[k], Rs[k])
    x = np.ascontiguousarray(np.asarray(x0, dtype=float))
    if x.shape != centers.shape[1:] or not np.all(np.isfinite(x)):
        raise InputError("x0", f"must be a finite vector of length {centers.shape[1]}")
    step = step or ChainStep()
    cdf, cout, cdr, fl, dtm, mx = step.args()
    est = np.empty(paths)
    ev, sp, ns = (np.empty(paths, np.int64) for _ in range(3))
    plan_batch(
        paths,
        first_path,
        np.uint64(seed),
        x,
        centers,
        epss,
        Rs,
        s2,
        M,
        beta,
        float(step.t_stop),
        cdf,
        cout,
        cdr,
        fl,
        dtm,
        mx,
        est,
        ev,
        sp,
        ns,
    )
    if beta == 0.0:
        est = ev.astype(float)
    return PathSample(
        values=est,
        paths=2 * paths * len(doms) if beta else paths * len(doms),
        steps=int(ns.sum()),
        stopped=int(sp.sum()),
        events=ev,
    )
