"""Batch Monte Carlo engine: many independent runs of the switched closed-loop SDE (numba).

What is simulated
-----------------
Each path follows the Itô SDE of the paper, eq. (1), in closed loop with the exit-time optimal
controller of domain ``D_k = {ε_k < ‖x − x_k‖ < R_k}`` (paper (11); (18) for ``paper``):

    dx = (b(x) + u_k(x)) dt + σ dW,        b(x) = A x + c,  a = σσᵀ (constant, n × m σ),

with its own mode index k. When the path reaches the ε_k-sphere the controller switches to
``u_{k+1}`` (the forced transition of the Markov string, paper Section VI); if the state is then
already inside later ε-balls, every such domain is passed at once (a zero-dwell segment each).
A path stops at the goal (the inner exit of the last domain), at an outer-sphere hit, or at the
time limit ``t_max``. The laws are the kernels of :mod:`srhc_drake.exit_problem`
(``control_row``, the same function the Drake controller calls) for ``exact``, ``paper`` and
``bounded``; the ``numerical`` variant calls ``numerical_exit.numerical_control_kernel`` on
per-domain tables; ``none`` sets u = 0 (the uncontrolled process ζ of paper (10), used to check
the hitting probability g by Monte Carlo).

Scheme (DESIGN.md §3, "Discretisation near the outer sphere")
--------------------------------------------------------------
Heun's predictor–corrector for the drift (Euler–Maruyama predictor x̃ = x + f(x)h + σΔW, then
x₁ = x + ½(f(x) + f(x̃))h + σΔW; weak order 2 for additive noise, Kloeden & Platen §15.1; the
Euler step is kept when x̃ leaves the domain; ``StepControl(scheme="euler")`` for plain
Euler–Maruyama), with a state-dependent step. With r = ‖x − x_k‖, d_in = r − ε, d_out = R − r,
s̄² the largest eigenvalue of a, f = b + u the drift and δ = ``floor`` · ε,

    h = min( dt_max,  c_diff · max(d_in, δ)² / s̄²,  c_drift · max(d_in, δ) / |f|,
             c_out · d_out² / s̄²,  c_drift · d_out / |f|,  t_max − t ),

where, for the laws that repel from the outer sphere (exact, paper, numerical: |u| ~ s²/d_out), the
outer terms have no floor: one step then moves d_out by the factor 1 + c_out + √c_out·Z, so a jump
across needs Z < −(1 + c_out)/√c_out (≈ −7.2 for c_out = 0.02). For ``bounded`` and ``none``, where
the outer sphere is reachable, d_out is floored at δ (with c_diff) like the inner distance, so the
step stays positive; for ``bounded`` the floor is min(δ, d*), d* = e^(−M)/|g'(R)| the distance
from R inside which g < e^(−M): farther in, u_M ≈ s² g'/g repels like the exact law
(|u| ~ s²/d_out) and is resolved as for it, with c_out (a floor δ > d* and c_diff stepped over
that drift and the driftless Brownian bridge then overestimated the outer exits: 19 in 4000 paths
for M = 20 and for M = 200, against an exact expectation of 3·10⁻⁴ and 10⁻⁸²; in 3-D a residual
of 1 in 2000 paths remained for M = 20 with c_out = 0.02, so ``bounded`` uses c_out = 0.01). Crossings between grid points are
detected without bias: besides an end point beyond a sphere, a crossing of the radial distance
y = r − ρ (ρ = ε or R) between two points with y₀, y₁ of the same sign is drawn with the Brownian-bridge probability

    P[cross | y₀, y₁] = exp(−2 y₀ y₁ / (σ_r² h)),        σ_r² = e_rᵀ a e_r.

At a crossing the exit time is t + θh with θ = |y₀| / (|y₀| + |y₁|) and the exit state is the
point x₀ + θ(x₁ − x₀) projected radially onto the sphere; the run continues from there.

The control energy ∫ ½ uᵀ a⁻¹ u dt (Fleming's cost, paper (9)–(11)) is integrated by the
trapezoid rule over each accepted step, which removes the O(h) bias of the left-point rule where
the rate ½ s² (d log g/dr)² varies fastest, at the outer sphere. The partial step θh that ends on
the ε-sphere uses the rate at its start (left-point rule): the rate on the ε-sphere grows like
1/(ε² log²(R/ε)) in 2-D and 1/ε² in 3-D, while a crossing found by the Brownian-bridge test can
start far from the sphere (the radial bridge is a one-dimensional approximation; near the centre
of a small ε-ball its crossing probability exceeds the true one), so the trapezoid rule there added
θh·rate(ε)/2, which made the mean energy diverge as ε/R → 0 (one annulus R = 1, r₀ = 0.5: 1401
against −log g = 2.99 at ε/R = 10⁻⁶). With the rate at the start the mean energy of the exact law
matches −log g(x₀) at ε/R = 10⁻², 10⁻⁴, 10⁻⁶ (tests/test_engine.py). A partial step that ends on
the outer sphere uses the trapezoid rule where the law is finite there (``bounded``, ``none``), the
left-point rule where it is infinite. Only the energy depends on this rule: paths, times and
exits do not.

Kernels
-------
Two compiled kernels run the same scheme: a scalar one for n = 2 and 3 with a = s² I, a square σ
and a closed-form law (or none), which keeps the state in scalars (the arrays padded to three
coordinates; in 2-D the third, which would add exact zeros, is left out), and the general one (any n, any σ, the
numerical law). They perform the same floating-point operations in the same order, so they give
the same paths bit for bit (``kernel="general"`` forces the general one; tested). A step is a
chain of dependent square roots, logarithms and divisions, so the scalar kernel advances four
independent paths side by side (lanes) through each phase of the step, which lets the processor
overlap their chains; a lane whose path ends takes the next one of its block. The law is
``exit_problem.radial_w_sq`` (u = s² w (x − c), w = (1/r) d log g/dr; in 2-D from r² and the
per-domain λ = log R + κ, one logarithm and one division per evaluation); the per-domain constants
(κ, λ, the distance floors) are computed once at each domain entry. The Brownian-bridge test
U < exp(−q) skips the exponential where U·(1 + q + q²/2) > 1 + 10⁻¹² (the same decision; most
tested steps). The clearance is evaluated only where its 1-Lipschitz bound
c(x_ref) − ‖x − x_ref‖ does not already exceed the running minimum (scalar kernel), which leaves
the minimum unchanged.

Random numbers
--------------
Each path has its own xoshiro256** generator, seeded by splitmix64 from (seed, path index), with
normals from the 256-layer ziggurat (Marsaglia & Tsang 2000). A path therefore depends only on (seed, path index): the
same whatever the batch size, the ``first_path`` offset or the number of threads, so chunks of a
study can be run apart and concatenated bit for bit (:meth:`BatchResult.concatenate`).

Output
------
:class:`BatchResult`: per path the termination (goal / outer / timeout), end time, number of
segments and steps, the smallest clearance to the obstacles and the workspace boundary measured at
every grid point (when obstacles are given; a sample of the path, which may come O(√h) closer
between grid points — :meth:`BatchResult.clearance_bound` gives bounds from r_max, or from R_k for
the continuous path, and the clearance of each domain centre), and per segment (shape (paths, segments, ...)) the
domain index, entry/exit times and states, the boundary exited through, the energy and r_max, the
largest ‖x − x_k‖ reached. :meth:`BatchResult.markov_string` converts one path into the
:class:`~srhc_drake.markov.MarkovString` that the Drake diagram also produces.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numba
import numpy as np
from numba import njit, prange

from srhc_drake import exit_problem as ep
from srhc_drake.errors import InputError
from srhc_drake.markov import EXITS, GOAL, MarkovString, Segment

__all__ = [
    "BatchResult",
    "StepControl",
    "simulate_batch",
    "simulate_scenario",
    "ENGINE_VARIANTS",
]

NONE = -1
NUMERICAL = 3
ENGINE_VARIANTS = {"none": NONE, **ep.VARIANTS, "numerical": NUMERICAL}

#: segment exit / path termination codes (index into markov.EXITS: inner, outer, timeout)
EXIT_INNER, EXIT_OUTER, EXIT_TIMEOUT = 0, 1, 2
TERMINATION_NAMES = (GOAL, "outer", "timeout")

_U64 = np.uint64
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_S17 = np.uint64(17)
_R7 = np.uint64(7)
_R45 = np.uint64(45)
_K5 = np.uint64(5)
_K9 = np.uint64(9)
_S64 = np.uint64(64)
_INV53 = 1.0 / 9007199254740992.0  # 2^-53


# ------------------------------------------------------------------------ RNG
@njit(cache=True, inline="always")
def _mix64(z):
    """The splitmix64 finaliser (Steele, Lea, Flood 2014) of a uint64."""
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << k) | (x >> (_S64 - k))


@njit(cache=True, inline="always")
def _seed_state_at(seed, path, st, o):
    """xoshiro256** state of one path in st[o : o + 4]: splitmix64 stream keyed by mix(seed) and
    the path index."""
    key = _mix64(seed + _GOLDEN) ^ _mix64(path * _MIX2 + _MIX1)
    z = key
    for j in range(4):
        z = z + _GOLDEN
        st[o + j] = _mix64(z)


@njit(cache=True)
def _seed_state(seed, path, st):
    """:func:`_seed_state_at` into st[0 : 4]."""
    _seed_state_at(seed, path, st, 0)


@njit(cache=True, inline="always")
def _next_u64_at(st, o):
    """xoshiro256** (Blackman & Vigna 2018) on the state st[o : o + 4]."""
    s0 = st[o]
    s1 = st[o + 1]
    s2 = st[o + 2]
    s3 = st[o + 3]
    result = _rotl(s1 * _K5, _R7) * _K9
    t = s1 << _S17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, _R45)
    st[o] = s0
    st[o + 1] = s1
    st[o + 2] = s2
    st[o + 3] = s3
    return result


@njit(cache=True, inline="always")
def _uniform_at(st, o):
    """A uniform number in (0, 1): 53 random bits plus half an ulp (never 0 or 1)."""
    return (float(_next_u64_at(st, o) >> _S11) + 0.5) * _INV53


@njit(cache=True, inline="always")
def _uniform(st):
    """:func:`_uniform_at` of the generator st[0 : 4]."""
    return _uniform_at(st, 0)


def _ziggurat_tables(layers: int = 256):
    """Tables of the 256-layer ziggurat for N(0, 1) (Marsaglia & Tsang 2000, r = 3.6541528853610088,
    v = 4.92867323399e-3) in the 52-bit form used by NumPy's legacy generator."""
    m1 = 2.0**52
    dn = 3.6541528853610088
    tn = dn
    vn = 4.92867323399e-3
    ki = np.zeros(layers, dtype=np.uint64)
    wi = np.zeros(layers)
    fi = np.zeros(layers)
    q = vn / math.exp(-0.5 * dn * dn)
    ki[0] = np.uint64(int((dn / q) * m1))
    ki[1] = np.uint64(0)
    wi[0] = q / m1
    wi[layers - 1] = dn / m1
    fi[0] = 1.0
    fi[layers - 1] = math.exp(-0.5 * dn * dn)
    for i in range(layers - 2, 0, -1):
        dn = math.sqrt(-2.0 * math.log(vn / dn + math.exp(-0.5 * dn * dn)))
        ki[i + 1] = np.uint64(int((dn / tn) * m1))
        tn = dn
        fi[i] = math.exp(-0.5 * dn * dn)
        wi[i] = dn / m1
    return ki, wi, fi


_ZIG_K, _ZIG_W, _ZIG_F = _ziggurat_tables()
_ZIG_R = 3.6541528853610088
_ZIG_INV_R = 1.0 / _ZIG_R
_MASK8 = np.uint64(0xFF)
_MASK52 = np.uint64(0x000FFFFFFFFFFFFF)
_S8 = np.uint64(8)
_S1 = np.uint64(1)
_ONE = np.uint64(1)


@njit(cache=True, inline="always")
def _normal_at(st, o):
    """One N(0, 1) sample from the generator st[o : o + 4] by the ziggurat method (Marsaglia &
    Tsang 2000): one 64-bit draw (8 bits layer, 1 bit sign, 52 bits abscissa) in ~99 % of the
    calls; exact wedge and tail rejection otherwise."""
    while True:
        r = _next_u64_at(st, o)
        idx = r & _MASK8
        r = r >> _S8
        sign = r & _ONE
        rabs = (r >> _S1) & _MASK52
        x = float(rabs) * _ZIG_W[idx]
        if sign == _ONE:
            x = -x
        if rabs < _ZIG_K[idx]:
            return x
        if idx == 0:
            while True:
                xx = -_ZIG_INV_R * math.log(_uniform_at(st, o))
                yy = -math.log(_uniform_at(st, o))
                if yy + yy > xx * xx:
                    return -(_ZIG_R + xx) if ((rabs >> _S8) & _ONE) == _ONE else _ZIG_R + xx
        else:
            fl = _ZIG_F[idx - 1]
            fh = _ZIG_F[idx]
            if (fl - fh) * _uniform_at(st, o) + fh < math.exp(-0.5 * x * x):
                return x


@njit(cache=True, inline="always")
def _normal(st):
    """:func:`_normal_at` of the generator st[0 : 4]."""
    return _normal_at(st, 0)


@njit(cache=True, inline="always")
def _normals(st, out):
    """Fill ``out`` with independent N(0, 1) samples (:func:`_normal`)."""
    for j in range(out.shape[0]):
        out[j] = _normal(st)


@njit(cache=True)
def _uniform_stream(seed, path, k):
    """First k uniforms of a path's stream (for tests of the generator)."""
    st = np.empty(4, dtype=np.uint64)
    _seed_state(seed, path, st)
    out = np.empty(k)
    for j in range(k):
        out[j] = _uniform(st)
    return out


@njit(cache=True)
def _normal_stream(seed, path, k):
    st = np.empty(4, dtype=np.uint64)
    _seed_state(seed, path, st)
    out = np.empty(k)
    _normals(st, out)
    return out


# ---------------------------------------------------------------- the kernel
try:  # the numerical exit problem (issue 2), written alongside this module
    from srhc_drake.numerical_exit import numerical_control_kernel as _numerical_control_kernel
except ImportError:  # pragma: no cover - only while numerical_exit.py is missing

    @njit(cache=True)
    def _numerical_control_kernel(x, params, ell, a, u):
        for j in range(u.shape[0]):
            u[j] = math.nan
        return math.nan


@njit(cache=True, error_model="numpy")
def _law_numerical(x, u, k, ainv, nparams, nell, na):
    """u = a ∇log g from the tabulated solution of domain k; returns ½ uᵀ a⁻¹ u."""
    _numerical_control_kernel(x, nparams[k], nell[k], na[k], u)
    n = x.shape[0]
    q = 0.0
    for i in range(n):
        ai = 0.0
        for j in range(n):
            ai += ainv[i, j] * u[j]
        q += u[i] * ai
    return 0.5 * q


@njit(cache=True, error_model="numpy", inline="always")
def _law(x, u, cb, r, r2, R, variant, kappa, lam, s2):
    """Write the closed-form u_k(x) into u; return the energy rate ½ uᵀ a⁻¹ u (NaN outside).

    u = s² w (x − c) with w = (1/r) d log g/dr from ``exit_problem.radial_w_sq`` (r and r² given,
    κ and λ from ``exit_problem.law_offset`` / ``law_log_offset`` of the domain; equal to rounding
    to ``radial_w``, the kernel behind ``control_row``, the law of the Drake controller), rate
    ½ s² (w r)²; u = 0 at the
    centre and for ``none``. (Only per-path buffers and scalars are passed: shared arrays would
    have their reference counts updated atomically at every call, contended between threads.)
    """
    n = x.shape[0]
    if variant == NONE or r == 0.0:
        for j in range(n):
            u[j] = 0.0
        return 0.0
    if r >= R and not (variant == ep.BOUNDED and r == R):
        for j in range(n):
            u[j] = math.nan
        return math.nan
    w = ep.radial_w_sq(r, r2, R, n, variant, kappa, lam)
    scale = s2 * w
    for j in range(n):
        u[j] = scale * (x[j] - cb[j])
    dl = w * r
    return 0.5 * s2 * dl * dl


@njit(cache=True, error_model="numpy", inline="always")
def _domain_constants(eps, R, n, variant, M, floor):
    """Per-domain constants of the step loop: κ = ``exit_problem.law_offset``, λ =
    ``exit_problem.law_log_offset``, the floor
    δ = floor·ε of the distances, and the floor of the outer distance, min(δ, d*) for ``bounded``
    with d* = e^(−M)/|g'(R)| (g' of the exact g, ``exit_problem.radial_terms`` at r = R; module
    docstring), δ otherwise."""
    kappa = ep.law_offset(eps, R, n, variant, M)
    lam = ep.law_log_offset(R, n, variant, kappa)
    delta = floor * eps
    dlo = delta
    if variant == ep.BOUNDED:
        gp = -ep.radial_terms(R, eps, R, n, ep.EXACT, 0.0)[3]
        dstar = math.exp(-M) / gp
        if dstar < dlo:
            dlo = dstar
    return kappa, lam, delta, dlo


@njit(cache=True, error_model="numpy", inline="always")
def _dist2(x, c):
    r2 = 0.0
    for j in range(x.shape[0]):
        d = x[j] - c[j]
        r2 += d * d
    return r2


@njit(cache=True, error_model="numpy", inline="always")
def _dist(x, c):
    return math.sqrt(_dist2(x, c))


@njit(cache=True, error_model="numpy", inline="always")
def _below_exp(U, x):
    """U < exp(−x) for x > 0 (the Brownian-bridge crossing test), the same decision bit for bit
    but without the exponential where U·(1 + x + x²/2) > 1 + 10⁻¹²: as e^x ≥ 1 + x + x²/2, U then
    exceeds e^(−x) by more than the rounding of either side (a few 10⁻¹⁶ relative)."""
    if U * (1.0 + x * (1.0 + 0.5 * x)) > 1.0 + 1e-12:
        return False
    return U < math.exp(-x)


@njit(cache=True, error_model="numpy", inline="always")
def _radial_variance(x, c, r, a, iso, s2):
    """σ_r² = e_rᵀ a e_r at x (e_r the unit vector from c); s² when a = s² I."""
    if iso or r == 0.0:
        return s2 if iso else a[0, 0]
    n = x.shape[0]
    q = 0.0
    for i in range(n):
        ai = 0.0
        for j in range(n):
            ai += a[i, j] * (x[j] - c[j])
        q += (x[i] - c[i]) * ai
    return q / (r * r)


@njit(cache=True, error_model="numpy", inline="always")
def _clearance(x, obs_c, obs_r, ws_c, ws_r):
    """min(R_W − ‖x − c_W‖, min_j ‖x − c_j‖ − r_j) (ws_r ≤ 0: no workspace term)."""
    n = x.shape[0]
    best = math.inf
    if ws_r > 0.0:
        best = ws_r - _dist(x, ws_c)
    for j in range(obs_r.shape[0]):
        d2 = 0.0
        for i in range(n):
            d = x[i] - obs_c[j, i]
            d2 += d * d
        v = math.sqrt(d2) - obs_r[j]
        if v < best:
            best = v
    return best


@njit(cache=True, error_model="numpy")
def _run_path(
    gidx, row, seed, x0, centers, epss, Rs, variant, M, s2, s2max, iso, sig, a, ainv, A, bc,
    has_drift, nparams, nell, na, t_max, dt_max, c_diff, c_out, c_drift, floor, repel, heun,
    max_steps, do_clear, obs_c, obs_r, ws_c, ws_r,
    term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg,
):  # fmt: skip
    """Simulate path ``gidx`` (global index) and write its record into row ``row`` of the outputs.

    The hot loop touches only per-path buffers (no array views or calls with shared arrays,
    whose reference counts would be contended between threads).
    """
    n = x0.shape[0]
    m = sig.shape[1]
    D = Rs.shape[0]
    st = np.empty(4, dtype=np.uint64)
    _seed_state(seed, np.uint64(gidx), st)
    z = np.empty(m)
    x = np.empty(n)
    x1 = np.empty(n)
    u = np.empty(n)
    f = np.empty(n)
    cb = np.empty(n)
    up = np.empty(n)
    dw = np.empty(n)
    for j in range(n):
        x[j] = x0[j]
    t = 0.0
    k = 0
    seg = 0
    steps = 0
    cmin = _clearance(x, obs_c, obs_r, ws_c, ws_r) if do_clear else math.nan
    status = -1
    entering = True
    rate0 = 0.0
    energy = 0.0
    mart = 0.0
    rmax = 0.0
    eps = 0.0
    R = 0.0
    rc = 0.0
    kappa = 0.0
    lam = 0.0
    delta = 0.0
    dlo = 0.0
    inv_s2 = 1.0 / s2
    cd = c_diff / s2max
    co = c_out / s2max
    while True:
        if entering:  # enter domain k; pass at once every ε-ball the state is already in
            entering = False
            for j in range(n):
                cb[j] = centers[k, j]
            eps = epss[k]
            R = Rs[k]
            kappa, lam, delta, dlo = _domain_constants(eps, R, n, variant, M, floor)
            s_dom[row, seg] = k
            s_t0[row, seg] = t
            for j in range(n):
                s_x0[row, seg, j] = x[j]
            energy = 0.0
            mart = 0.0
            r2 = _dist2(x, cb)
            r = math.sqrt(r2)
            rmax = r
            if r <= eps or r >= R:
                code = EXIT_INNER if r <= eps else EXIT_OUTER
                s_t1[row, seg] = t
                for j in range(n):
                    s_x1[row, seg, j] = x[j]
                s_exit[row, seg] = code
                s_en[row, seg] = 0.0
                s_rmax[row, seg] = r
                s_mg[row, seg] = 0.0
                seg += 1
                if code == EXIT_OUTER:
                    status = 1
                    break
                if k == D - 1:
                    status = 0
                    break
                k += 1
                entering = True
                continue
            if variant == NUMERICAL:
                rate0 = _law_numerical(x, u, k, ainv, nparams, nell, na)
            else:
                rate0 = _law(x, u, cb, r, r2, R, variant, kappa, lam, s2)
            rc = r
        r = rc
        din = r - eps
        dout = R - r
        # drift f = b + u and the step size (module docstring)
        fn2 = 0.0
        for i in range(n):
            v = u[i]
            if has_drift:
                v += bc[i]
                for j in range(n):
                    v += A[i, j] * x[j]
            f[i] = v
            fn2 += v * v
        di = din if din > delta else delta
        h = dt_max
        hh = cd * di * di
        if hh < h:
            h = hh
        if repel:
            do = dout
            hh = co * do * do
        else:
            do = dout if dout > dlo else dlo
            hh = (co if variant == ep.BOUNDED else cd) * do * do
        if hh < h:
            h = hh
        dd = c_drift * (di if di < do else do)
        if h * h * fn2 > dd * dd:  # h |f| > dd without a square root on the common path
            h = dd / math.sqrt(fn2)
        last = False
        if t + h >= t_max:
            h = t_max - t
            last = True
        # Euler–Maruyama predictor; Heun corrector of the drift (weak order 2 for additive noise)
        _normals(st, z)
        sh = math.sqrt(h)
        for i in range(n):
            v = 0.0
            for j in range(m):
                v += sig[i, j] * z[j]
            dw[i] = v * sh
            x1[i] = x[i] + f[i] * h + dw[i]
        steps += 1
        if variant != NONE:  # Σ ∇log g(x)·σΔW = Σ (a⁻¹u)·ΔW: zero-mean control variate
            for i in range(n):
                if iso:
                    mart += u[i] * dw[i] * inv_s2
                else:
                    v = 0.0
                    for j in range(n):
                        v += ainv[i, j] * u[j]
                    mart += v * dw[i]
        if heun and (fn2 > 0.0 or has_drift):
            rp2 = _dist2(x1, cb)
            rp = math.sqrt(rp2)
            if rp < R and rp > 0.0:
                if variant == NUMERICAL:
                    _law_numerical(x1, up, k, ainv, nparams, nell, na)
                else:
                    _law(x1, up, cb, rp, rp2, R, variant, kappa, lam, s2)
                for i in range(n):
                    v = up[i]
                    if has_drift:
                        v += bc[i]
                        for j in range(n):
                            v += A[i, j] * x1[j]
                    up[i] = v
                for i in range(n):
                    x1[i] = x[i] + 0.5 * (f[i] + up[i]) * h + dw[i]
        r12 = _dist2(x1, cb)
        r1 = math.sqrt(r12)
        y1 = r1 - eps
        w1 = R - r1
        hit = -1
        if y1 <= 0.0:
            hit = EXIT_INNER
        elif w1 <= 0.0:
            hit = EXIT_OUTER
        else:  # Brownian-bridge crossing between the two grid points
            sr2h = _radial_variance(x, cb, r, a, iso, s2) * h
            q = 2.0 * din * y1
            if q < 40.0 * sr2h and _below_exp(_uniform(st), q / sr2h):
                hit = EXIT_INNER
            else:
                q = 2.0 * dout * w1
                if q < 40.0 * sr2h and _below_exp(_uniform(st), q / sr2h):
                    hit = EXIT_OUTER
        if hit >= 0:
            if hit == EXIT_INNER:
                theta = din / (din + abs(y1))
                rho = eps
            else:
                theta = dout / (dout + abs(w1))
                rho = R
            for i in range(n):
                x1[i] = x[i] + theta * (x1[i] - x[i])
            re = _dist(x1, cb)
            for i in range(n):
                x1[i] = cb[i] + (x1[i] - cb[i]) * (rho / re)
            if hit == EXIT_INNER or not repel:
                if variant == NUMERICAL:
                    rate1 = _law_numerical(x1, u, k, ainv, nparams, nell, na)
                else:
                    rate1 = _law(x1, u, cb, rho, rho * rho, R, variant, kappa, lam, s2)
                if rate1 != rate1:  # undefined on the sphere: left-point rule
                    rate1 = rate0
                if hit == EXIT_INNER:  # left-point rule into the ε-sphere (module docstring)
                    energy += theta * h * rate0
                else:
                    energy += 0.5 * theta * h * (rate0 + rate1)
            else:  # the law is infinite on the outer sphere: left-point rule
                energy += theta * h * rate0
            t += theta * h
            for i in range(n):
                x[i] = x1[i]
            if rho > rmax:
                rmax = rho
            if do_clear:
                cc = _clearance(x, obs_c, obs_r, ws_c, ws_r)
                if cc < cmin:
                    cmin = cc
            s_t1[row, seg] = t
            for j in range(n):
                s_x1[row, seg, j] = x[j]
            s_exit[row, seg] = hit
            s_en[row, seg] = energy
            s_rmax[row, seg] = rmax
            s_mg[row, seg] = mart
            seg += 1
            if hit == EXIT_OUTER:
                status = 1
                break
            if k == D - 1:
                status = 0
                break
            k += 1
            entering = True
            continue
        # no crossing: accept the step (trapezoid rule for the energy)
        if variant == NUMERICAL:
            rate1 = _law_numerical(x1, u, k, ainv, nparams, nell, na)
        else:
            rate1 = _law(x1, u, cb, r1, r12, R, variant, kappa, lam, s2)
        energy += 0.5 * h * (rate0 + rate1)
        rate0 = rate1
        t = t_max if last else t + h
        rc = r1
        for i in range(n):
            x[i] = x1[i]
        if r1 > rmax:
            rmax = r1
        if do_clear:
            cc = _clearance(x, obs_c, obs_r, ws_c, ws_r)
            if cc < cmin:
                cmin = cc
        if last or steps >= max_steps:
            s_t1[row, seg] = t
            for j in range(n):
                s_x1[row, seg, j] = x[j]
            s_exit[row, seg] = EXIT_TIMEOUT
            s_en[row, seg] = energy
            s_rmax[row, seg] = rmax
            s_mg[row, seg] = mart
            seg += 1
            status = 2
            break
    term[row] = status
    t_end[row] = t
    nseg[row] = seg
    nsteps[row] = steps
    clear[row] = cmin


@njit(cache=True, error_model="numpy", parallel=True)
def _run_batch(
    first, n_paths, seed, x0, centers, epss, Rs, variant, M, s2, s2max, iso, sig, a, ainv, A, bc,
    has_drift, nparams, nell, na, t_max, dt_max, c_diff, c_out, c_drift, floor, repel, heun,
    max_steps, do_clear, obs_c, obs_r, ws_c, ws_r,
    term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg,
):  # fmt: skip
    for i in prange(n_paths):
        _run_path(
            first + np.int64(i), np.int64(i), seed, x0, centers, epss, Rs, variant, M, s2, s2max, iso, sig, a, ainv,
            A, bc, has_drift, nparams, nell, na, t_max, dt_max, c_diff, c_out, c_drift, floor,
            repel, heun, max_steps, do_clear, obs_c, obs_r, ws_c, ws_r,
            term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg,
        )  # fmt: skip


# ------------------------------------------------ the kernel, scalar form for n = 2, 3
@njit(cache=True, error_model="numpy", inline="always")
def _law3(x0, x1, x2, c0, c1, c2, r, r2, R, n, variant, kappa, lam, s2):
    """:func:`_law` on scalar coordinates (x2 = c2 = 0 in 2-D): (u0, u1, u2, rate)."""
    if variant == NONE or r == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    if r >= R and not (variant == ep.BOUNDED and r == R):
        return math.nan, math.nan, math.nan, math.nan
    w = ep.radial_w_sq(r, r2, R, n, variant, kappa, lam)
    scale = s2 * w
    dl = w * r
    return scale * (x0 - c0), scale * (x1 - c1), scale * (x2 - c2), 0.5 * s2 * dl * dl


@njit(cache=True, error_model="numpy", inline="always")
def _dist3sq(x0, x1, x2, c0, c1, c2):
    d0 = x0 - c0
    d1 = x1 - c1
    d2 = x2 - c2
    return d0 * d0 + d1 * d1 + d2 * d2


@njit(cache=True, error_model="numpy", inline="always")
def _dist_sq(n3, x0, x1, x2, c0, c1, c2):
    """:func:`_dist3sq`, without the third coordinate in 2-D (where it adds an exact zero)."""
    d0 = x0 - c0
    d1 = x1 - c1
    if n3:
        d2 = x2 - c2
        return d0 * d0 + d1 * d1 + d2 * d2
    return d0 * d0 + d1 * d1


@njit(cache=True, error_model="numpy", inline="always")
def _dist3(x0, x1, x2, c0, c1, c2):
    return math.sqrt(_dist3sq(x0, x1, x2, c0, c1, c2))


@njit(cache=True, error_model="numpy", inline="always")
def _clearance3(x0, x1, x2, obs_c, obs_r, ws_c, ws_r):
    """:func:`_clearance` on scalar coordinates (obs_c, ws_c padded to 3 columns)."""
    best = math.inf
    if ws_r > 0.0:
        best = ws_r - _dist3(x0, x1, x2, ws_c[0], ws_c[1], ws_c[2])
    for j in range(obs_r.shape[0]):
        v = _dist3(x0, x1, x2, obs_c[j, 0], obs_c[j, 1], obs_c[j, 2]) - obs_r[j]
        if v < best:
            best = v
    return best


@njit(cache=True, error_model="numpy", inline="always")
def _close_segment3(rec, i, sg, n3, x0, x1, x2, t, code, energy, rmax, mart, k, D):
    """Record the end of segment ``sg`` of row ``i`` (``rec`` = the exit-time, exit-state, exit,
    energy, r_max and control-variate arrays) through exit ``code`` in domain ``k`` of ``D``;
    return what follows, (status, k, entering): the outer sphere ends the run (1), so does the
    time limit (2) and the last domain's ε-ball (0, the goal); otherwise the next domain."""
    s_t1, s_x1, s_exit, s_en, s_rmax, s_mg = rec
    s_t1[i, sg] = t
    s_x1[i, sg, 0] = x0
    s_x1[i, sg, 1] = x1
    if n3:
        s_x1[i, sg, 2] = x2
    s_exit[i, sg] = code
    s_en[i, sg] = energy
    s_rmax[i, sg] = rmax
    s_mg[i, sg] = mart
    if code == EXIT_OUTER:
        return 1, k, 0
    if code == EXIT_TIMEOUT:
        return 2, k, 0
    if k == D - 1:
        return 0, k, 0
    return -1, k + 1, 1


#: paths advanced side by side by one thread of the scalar kernel (module docstring, "Kernels")
_LANES = 4
# rows of the lane state: floats F[_F*, lane], integers I[_I*, lane]
(_FXA, _FXB, _FXC, _FC0, _FC1, _FC2, _FU0, _FU1, _FU2, _FT, _FCMIN, _FXRA, _FXRB, _FXRC, _FCREF,
 _FRATE0, _FEN, _FMART, _FRMAX, _FEPS, _FR, _FRC, _FKAPPA, _FLAM, _FDELTA, _FDLO,
 _FF0, _FF1, _FF2, _FFN2, _FH, _FW0, _FW1, _FW2, _FYA, _FYB, _FYC) = range(37)  # fmt: skip
(_IROW, _IK, _ISEG, _ISTEPS, _ISTATUS, _IENTER, _IHIT, _ICLEAR, _ILAST) = range(9)


@njit(cache=True, error_model="numpy")
def _run_lanes3(
    first, lo, hi, seed, n, x0, centers, epss, Rs, variant, M, s2, s2max, sig, A, bc,
    has_drift, t_max, dt_max, c_diff, c_out, c_drift, floor, repel, heun,
    max_steps, do_clear, obs_c, obs_r, ws_c, ws_r,
    term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg,
):  # fmt: skip
    """Rows ``lo … hi − 1`` (paths ``first + row``) for n = 2 or 3 with a = s² I, a square σ and a
    closed-form law (or none), ``_LANES`` paths at a time (x2 = 0 in 2-D; the arrays are padded
    to 3 columns).

    A step of one path is a chain of dependent square roots, logarithms and divisions; the lanes
    are independent paths (each its own generator) that go through each phase of the step
    together — step size, noise and predictor; corrector; crossing test and acceptance — so that the
    processor overlaps their chains. A lane whose path ends takes the next row. The arithmetic
    of each path is that of :func:`_run_path` operation for operation (in 2-D without the third
    coordinate's terms, exact zeros), so the paths are the same bit for bit whatever the lane or
    the block (tested against the general kernel).
    """
    L = _LANES
    D = Rs.shape[0]
    n3 = n == 3
    s00, s01, s02 = sig[0, 0], sig[0, 1], sig[0, 2]
    s10, s11, s12 = sig[1, 0], sig[1, 1], sig[1, 2]
    s20, s21, s22 = sig[2, 0], sig[2, 1], sig[2, 2]
    a00, a01, a02 = A[0, 0], A[0, 1], A[0, 2]
    a10, a11, a12 = A[1, 0], A[1, 1], A[1, 2]
    a20, a21, a22 = A[2, 0], A[2, 1], A[2, 2]
    b0, b1, b2 = bc[0], bc[1], bc[2]
    inv_s2 = 1.0 / s2
    cd = c_diff / s2max
    co = c_out / s2max
    st = np.empty(4 * L, dtype=np.uint64)
    F = np.zeros((37, L))
    I = np.zeros((9, L), dtype=np.int64)
    xa, xb, xc, c0, c1, c2 = F[_FXA], F[_FXB], F[_FXC], F[_FC0], F[_FC1], F[_FC2]
    u0, u1, u2, t, rate0, energy = F[_FU0], F[_FU1], F[_FU2], F[_FT], F[_FRATE0], F[_FEN]
    mart, rmax, eps, R, rc = F[_FMART], F[_FRMAX], F[_FEPS], F[_FR], F[_FRC]
    kappa, lam, delta, dlo = F[_FKAPPA], F[_FLAM], F[_FDELTA], F[_FDLO]
    cmin, xra, xrb, xrc, cref = F[_FCMIN], F[_FXRA], F[_FXRB], F[_FXRC], F[_FCREF]
    f0, f1, f2, fn2, h = F[_FF0], F[_FF1], F[_FF2], F[_FFN2], F[_FH]
    w0, w1, w2, ya, yb, yc = F[_FW0], F[_FW1], F[_FW2], F[_FYA], F[_FYB], F[_FYC]
    row, k, seg, steps, status = I[_IROW], I[_IK], I[_ISEG], I[_ISTEPS], I[_ISTATUS]
    entering, hit, clr, last = I[_IENTER], I[_IHIT], I[_ICLEAR], I[_ILAST]
    rec = (s_t1, s_x1, s_exit, s_en, s_rmax, s_mg)
    nxt = lo
    live = 0
    for j in range(L):
        row[j] = -1
        status[j] = 0
        hit[j] = -1
    events = True  # lanes to serve: fill every lane first
    while True:
        if events:  # segment records, terminations, new paths, domain entries
            for j in range(L):
                if clr[j] == 1:
                    clr[j] = 0
                    cc = _clearance3(xa[j], xb[j], xc[j], obs_c, obs_r, ws_c, ws_r)
                    xra[j], xrb[j], xrc[j], cref[j] = xa[j], xb[j], xc[j], cc
                    if cc < cmin[j]:
                        cmin[j] = cc
                code = hit[j]
                if code >= 0:  # the segment ended through ``code``
                    hit[j] = -1
                    status[j], k[j], entering[j] = _close_segment3(
                        rec, row[j], seg[j], n3, xa[j], xb[j], xc[j], t[j], code, energy[j],
                        rmax[j], mart[j], k[j], D,
                    )  # fmt: skip
                    seg[j] += 1
                while True:
                    if status[j] >= 0:  # the lane's path is over (or the lane is empty)
                        i = row[j]
                        if i >= 0:
                            term[i] = status[j]
                            t_end[i] = t[j]
                            nseg[i] = seg[j]
                            nsteps[i] = steps[j]
                            clear[i] = cmin[j]
                            live -= 1
                        if nxt >= hi:
                            row[j] = -1
                            break
                        row[j] = nxt  # a new path starts in this lane at x0, t = 0, domain 0
                        nxt += 1
                        live += 1
                        _seed_state_at(seed, np.uint64(first + row[j]), st, 4 * j)
                        xa[j], xb[j], xc[j] = x0[0], x0[1], x0[2]
                        cc = (
                            _clearance3(xa[j], xb[j], xc[j], obs_c, obs_r, ws_c, ws_r)
                            if do_clear
                            else math.nan
                        )
                        cmin[j] = cc
                        xra[j], xrb[j], xrc[j], cref[j] = xa[j], xb[j], xc[j], cc
                        t[j] = 0.0
                        k[j] = 0
                        seg[j] = 0
                        steps[j] = 0
                        status[j] = -1
                        entering[j] = 1
                    if entering[j] == 1:  # enter domain k; pass every ε-ball it is already in
                        entering[j] = 0
                        i, kk, sg = row[j], k[j], seg[j]
                        c0[j], c1[j], c2[j] = centers[kk, 0], centers[kk, 1], centers[kk, 2]
                        eps[j] = epss[kk]
                        R[j] = Rs[kk]
                        kappa[j], lam[j], delta[j], dlo[j] = _domain_constants(
                            eps[j], R[j], n, variant, M, floor
                        )
                        s_dom[i, sg] = kk
                        s_t0[i, sg] = t[j]
                        s_x0[i, sg, 0] = xa[j]
                        s_x0[i, sg, 1] = xb[j]
                        if n3:
                            s_x0[i, sg, 2] = xc[j]
                        energy[j] = 0.0
                        mart[j] = 0.0
                        r2 = _dist3sq(xa[j], xb[j], xc[j], c0[j], c1[j], c2[j])
                        r = math.sqrt(r2)
                        rmax[j] = r
                        if r <= eps[j] or r >= R[j]:
                            zd = EXIT_INNER if r <= eps[j] else EXIT_OUTER
                            status[j], k[j], entering[j] = _close_segment3(
                                rec, i, sg, n3, xa[j], xb[j], xc[j], t[j], zd, 0.0, r, 0.0, kk,
                                D,
                            )  # fmt: skip
                            seg[j] = sg + 1
                            continue
                        u0[j], u1[j], u2[j], rate0[j] = _law3(
                            xa[j], xb[j], xc[j], c0[j], c1[j], c2[j], r, r2, R[j], n, variant,
                            kappa[j], lam[j], s2,
                        )  # fmt: skip
                        rc[j] = r
                    break
            events = False
            if live == 0:
                break
        # drift f = b + u and the step size (module docstring)
        for j in range(L):
            if row[j] < 0:
                continue
            r = rc[j]
            din = r - eps[j]
            dout = R[j] - r
            g0, g1, g2 = u0[j], u1[j], u2[j]
            if has_drift:
                x_0, x_1, x_2 = xa[j], xb[j], xc[j]
                g0 = g0 + b0
                g0 = g0 + a00 * x_0
                g0 = g0 + a01 * x_1
                g0 = g0 + a02 * x_2
                g1 = g1 + b1
                g1 = g1 + a10 * x_0
                g1 = g1 + a11 * x_1
                g1 = g1 + a12 * x_2
                g2 = g2 + b2
                g2 = g2 + a20 * x_0
                g2 = g2 + a21 * x_1
                g2 = g2 + a22 * x_2
            f0[j], f1[j], f2[j] = g0, g1, g2
            gn2 = g0 * g0 + g1 * g1 + g2 * g2 if n3 else g0 * g0 + g1 * g1
            fn2[j] = gn2
            di = din if din > delta[j] else delta[j]
            hj = dt_max
            hh = cd * di * di
            if hh < hj:
                hj = hh
            if repel:
                do = dout
                hh = co * do * do
            else:
                do = dout if dout > dlo[j] else dlo[j]
                hh = (co if variant == ep.BOUNDED else cd) * do * do
            if hh < hj:
                hj = hh
            dd = c_drift * (di if di < do else do)
            if hj * hj * gn2 > dd * dd:  # h |f| > dd without a square root on the common path
                hj = dd / math.sqrt(gn2)
            last[j] = 0
            if t[j] + hj >= t_max:
                hj = t_max - t[j]
                last[j] = 1
            h[j] = hj
            # Euler–Maruyama predictor; Heun corrector of the drift (weak order 2, additive noise)
            o = 4 * j
            z0 = _normal_at(st, o)
            z1 = _normal_at(st, o)
            z2 = _normal_at(st, o) if n3 else 0.0
            hj = h[j]
            sh = math.sqrt(hj)
            if n3:
                v0 = (s00 * z0 + s01 * z1 + s02 * z2) * sh
                v1 = (s10 * z0 + s11 * z1 + s12 * z2) * sh
                v2 = (s20 * z0 + s21 * z1 + s22 * z2) * sh
                yc[j] = xc[j] + f2[j] * hj + v2
            else:  # the third coordinate stays an exact zero
                v0 = (s00 * z0 + s01 * z1) * sh
                v1 = (s10 * z0 + s11 * z1) * sh
                v2 = 0.0
            w0[j], w1[j], w2[j] = v0, v1, v2
            ya[j] = xa[j] + f0[j] * hj + v0
            yb[j] = xb[j] + f1[j] * hj + v1
            steps[j] += 1
            if variant != NONE:  # Σ ∇log g(x)·σΔW = Σ (a⁻¹u)·ΔW: zero-mean control variate
                m = mart[j]
                m += u0[j] * v0 * inv_s2
                m += u1[j] * v1 * inv_s2
                if n3:
                    m += u2[j] * v2 * inv_s2
                mart[j] = m
        if heun:
            for j in range(L):
                if row[j] < 0 or not (fn2[j] > 0.0 or has_drift):
                    continue
                p_0, p_1, p_2 = ya[j], yb[j], yc[j]
                rp2 = _dist_sq(n3, p_0, p_1, p_2, c0[j], c1[j], c2[j])
                rp = math.sqrt(rp2)
                if rp < R[j] and rp > 0.0:
                    p0, p1, p2, _ = _law3(
                        p_0, p_1, p_2, c0[j], c1[j], c2[j], rp, rp2, R[j], n, variant,
                        kappa[j], lam[j], s2,
                    )  # fmt: skip
                    if has_drift:
                        p0 = p0 + b0
                        p0 = p0 + a00 * p_0
                        p0 = p0 + a01 * p_1
                        p0 = p0 + a02 * p_2
                        p1 = p1 + b1
                        p1 = p1 + a10 * p_0
                        p1 = p1 + a11 * p_1
                        p1 = p1 + a12 * p_2
                        p2 = p2 + b2
                        p2 = p2 + a20 * p_0
                        p2 = p2 + a21 * p_1
                        p2 = p2 + a22 * p_2
                    hj = h[j]
                    ya[j] = xa[j] + 0.5 * (f0[j] + p0) * hj + w0[j]
                    yb[j] = xb[j] + 0.5 * (f1[j] + p1) * hj + w1[j]
                    if n3:
                        yc[j] = xc[j] + 0.5 * (f2[j] + p2) * hj + w2[j]
        # the end point: a crossing, or the accepted step (trapezoid rule for the energy)
        for j in range(L):
            if row[j] < 0:
                continue
            y_0, y_1, y_2 = ya[j], yb[j], yc[j]
            ej, Rj, hj = eps[j], R[j], h[j]
            r12 = _dist_sq(n3, y_0, y_1, y_2, c0[j], c1[j], c2[j])
            r1 = math.sqrt(r12)
            y1 = r1 - ej
            w1_ = Rj - r1
            din = rc[j] - ej
            dout = Rj - rc[j]
            hj_ = -1
            if y1 <= 0.0:
                hj_ = EXIT_INNER
            elif w1_ <= 0.0:
                hj_ = EXIT_OUTER
            else:  # Brownian-bridge crossing between the two grid points
                sr2h = s2 * hj
                q = 2.0 * din * y1
                if q < 40.0 * sr2h and _below_exp(_uniform_at(st, 4 * j), q / sr2h):
                    hj_ = EXIT_INNER
                else:
                    q = 2.0 * dout * w1_
                    if q < 40.0 * sr2h and _below_exp(_uniform_at(st, 4 * j), q / sr2h):
                        hj_ = EXIT_OUTER
            if hj_ < 0:
                v0, v1, v2, rate1 = _law3(
                    y_0, y_1, y_2, c0[j], c1[j], c2[j], r1, r12, Rj, n, variant, kappa[j],
                    lam[j], s2,
                )  # fmt: skip
                u0[j], u1[j], u2[j] = v0, v1, v2
                energy[j] += 0.5 * hj * (rate0[j] + rate1)
                rate0[j] = rate1
                t[j] = t_max if last[j] == 1 else t[j] + hj
                rc[j] = r1
                xa[j], xb[j], xc[j] = y_0, y_1, y_2
                if r1 > rmax[j]:
                    rmax[j] = r1
                if do_clear:
                    gap = (cref[j] - cmin[j]) * (1.0 - 1e-6) - 1e-9
                    if gap <= 0.0 or (_dist3sq(y_0, y_1, y_2, xra[j], xrb[j], xrc[j]) >= gap * gap):
                        clr[j] = 1
                        events = True
                if last[j] == 1 or steps[j] >= max_steps:
                    hit[j] = EXIT_TIMEOUT
                    events = True
                continue
            # a crossing: exit time t + θh, exit state projected radially onto the sphere
            if hj_ == EXIT_INNER:
                theta = din / (din + abs(y1))
                rho = ej
            else:
                theta = dout / (dout + abs(w1_))
                rho = Rj
            x_0, x_1, x_2 = xa[j], xb[j], xc[j]
            y_0 = x_0 + theta * (y_0 - x_0)
            y_1 = x_1 + theta * (y_1 - x_1)
            y_2 = x_2 + theta * (y_2 - x_2)
            re = _dist3(y_0, y_1, y_2, c0[j], c1[j], c2[j])
            y_0 = c0[j] + (y_0 - c0[j]) * (rho / re)
            y_1 = c1[j] + (y_1 - c1[j]) * (rho / re)
            y_2 = c2[j] + (y_2 - c2[j]) * (rho / re)
            if hj_ == EXIT_INNER or not repel:
                v0, v1, v2, rate1 = _law3(
                    y_0, y_1, y_2, c0[j], c1[j], c2[j], rho, rho * rho, Rj, n, variant,
                    kappa[j], lam[j], s2,
                )  # fmt: skip
                u0[j], u1[j], u2[j] = v0, v1, v2
                if rate1 != rate1:  # undefined on the sphere: left-point rule
                    rate1 = rate0[j]
                if hj_ == EXIT_INNER:  # left-point rule into the ε-sphere (module docstring)
                    energy[j] += theta * hj * rate0[j]
                else:
                    energy[j] += 0.5 * theta * hj * (rate0[j] + rate1)
            else:  # the law is infinite on the outer sphere: left-point rule
                energy[j] += theta * hj * rate0[j]
            t[j] += theta * hj
            xa[j], xb[j], xc[j] = y_0, y_1, y_2
            if rho > rmax[j]:
                rmax[j] = rho
            if do_clear:
                clr[j] = 1
            hit[j] = hj_
            events = True


@njit(cache=True, error_model="numpy", parallel=True)
def _run_batch3(
    first, n_paths, block, seed, n, x0, centers, epss, Rs, variant, M, s2, s2max, sig, A, bc,
    has_drift, t_max, dt_max, c_diff, c_out, c_drift, floor, repel, heun,
    max_steps, do_clear, obs_c, obs_r, ws_c, ws_r,
    term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg,
):  # fmt: skip
    """All paths in blocks of ``block`` rows (:func:`_run_lanes3`), the blocks spread over the
    threads."""
    for b in prange((n_paths + block - 1) // block):
        lo = np.int64(b) * block
        hi = min(lo + block, n_paths)
        _run_lanes3(
            first, lo, hi, seed, n, x0, centers, epss, Rs, variant, M, s2, s2max, sig, A, bc,
            has_drift, t_max, dt_max, c_diff, c_out, c_drift, floor, repel, heun,
            max_steps, do_clear, obs_c, obs_r, ws_c, ws_r,
            term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg,
        )  # fmt: skip


# ------------------------------------------------------------------ results
@dataclass
class StepControl:
    """Constants of the step-size rule (module docstring).

    c_diff: diffusive step near a sphere, h ≤ c_diff · d² / s̄²; c_out: the same at the outer sphere
    for laws that repel from it (no floor there); c_out_bounded: c_out for the ``bounded`` law,
    finer because its repelling zone next to R ends at d* (3-D, M = 20, 8000 paths: 1 spurious
    outer exit with 0.02, none with 0.01); c_drift: h ≤ c_drift · d / |b + u|;
    floor: δ = floor · ε, the distance below which the step stops shrinking (Brownian-bridge
    crossing handles the rest); max_steps: a safety limit per path (reported as a timeout).
    """

    c_diff: float = 0.05
    c_out: float = 0.02
    c_out_bounded: float = 0.01
    c_drift: float = 0.1
    floor: float = 0.1
    scheme: str = "heun"
    max_steps: int = 50_000_000

    def validate(self) -> StepControl:
        for name in ("c_diff", "c_out", "c_out_bounded", "c_drift", "floor"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and 0 < v <= 1):
                raise InputError(f"step.{name}", f"must be a number in (0, 1], got {v!r}")
        if self.scheme not in ("heun", "euler"):
            raise InputError("step.scheme", f"must be 'heun' or 'euler', got {self.scheme!r}")
        if not isinstance(self.max_steps, int | np.integer) or self.max_steps < 1:
            raise InputError(
                "step.max_steps", f"must be a positive integer, got {self.max_steps!r}"
            )
        return self


@dataclass
class BatchResult:
    """Records of ``n_paths`` runs (paths ``first_path`` … ``first_path + n_paths − 1``).

    Per path (shape (P,)): ``termination`` (0 goal, 1 outer, 2 timeout; names in
    ``TERMINATION_NAMES``), ``t_end``, ``n_segments``, ``n_steps``, ``min_clearance`` (NaN when no
    obstacles were given). Per segment (shape (P, S) or (P, S, n), S = number of domains, valid for
    segment index < n_segments): ``seg_domain``, ``seg_t_entry``, ``seg_t_exit``, ``seg_x_entry``,
    ``seg_x_exit``, ``seg_exit`` (0 inner, 1 outer, 2 timeout), ``seg_energy``, ``seg_r_max``,
    ``seg_martingale``.

    ``seg_martingale`` is Σ_steps ∇log g(x_j)·σΔW_j = Σ (a⁻¹u(x_j))·σΔW_j over the segment's steps,
    with ∇log g at the left point and the full increment of the step that ends the segment: a
    stopped discrete martingale with mean exactly zero whatever the law (optional stopping; ΔW_j
    is independent of x_j). ``seg_energy + seg_martingale`` is therefore an estimator of the mean
    energy with the same expectation and, for the optimal law, a much smaller variance (Itô:
    d log g(x) = ½|σᵀ∇log g|² dt + ∇log g·σ dW along the controlled path, so energy + martingale ≈
    I(x_entry) − I(x_exit) path by path). Zero for ``none``.
    """

    first_path: int
    seed: int
    variant: str
    centers: np.ndarray
    R: np.ndarray
    eps: np.ndarray
    termination: np.ndarray
    t_end: np.ndarray
    n_segments: np.ndarray
    n_steps: np.ndarray
    min_clearance: np.ndarray
    seg_domain: np.ndarray
    seg_t_entry: np.ndarray
    seg_t_exit: np.ndarray
    seg_x_entry: np.ndarray
    seg_x_exit: np.ndarray
    seg_exit: np.ndarray
    seg_energy: np.ndarray
    seg_r_max: np.ndarray
    seg_martingale: np.ndarray
    wall_seconds: float = math.nan
    meta: dict = field(default_factory=dict)

    @property
    def n_paths(self) -> int:
        return int(self.termination.shape[0])

    @property
    def goal(self) -> np.ndarray:
        return self.termination == 0

    @property
    def outer(self) -> np.ndarray:
        return self.termination == 1

    @property
    def timeout(self) -> np.ndarray:
        return self.termination == 2

    @property
    def arrival_time(self) -> np.ndarray:
        """t at which the goal ball was entered; NaN for runs that did not reach it."""
        return np.where(self.goal, self.t_end, np.nan)

    def valid(self) -> np.ndarray:
        """(P, S) mask of the recorded segments."""
        return np.arange(self.seg_domain.shape[1])[None, :] < self.n_segments[:, None]

    @property
    def energy(self) -> np.ndarray:
        """Total control energy of each run, Σ over its segments."""
        return np.where(self.valid(), self.seg_energy, 0.0).sum(axis=1)

    def markov_string(self, i: int) -> MarkovString:
        """Path ``i`` (0-based row of this batch) as a :class:`~srhc_drake.markov.MarkovString`."""
        if not isinstance(i, int | np.integer) or not 0 <= i < self.n_paths:
            raise InputError("i", f"must be a path row in [0, {self.n_paths}), got {i!r}")
        segs = []
        for s in range(int(self.n_segments[i])):
            d = int(self.seg_domain[i, s])
            segs.append(
                Segment(
                    domain=d,
                    center=self.centers[d].copy(),
                    R=float(self.R[d]),
                    eps=float(self.eps[d]),
                    t_entry=float(self.seg_t_entry[i, s]),
                    t_exit=float(self.seg_t_exit[i, s]),
                    x_entry=self.seg_x_entry[i, s].copy(),
                    x_exit=self.seg_x_exit[i, s].copy(),
                    exit=EXITS[int(self.seg_exit[i, s])],
                    energy=float(self.seg_energy[i, s]),
                    r_max=float(self.seg_r_max[i, s]),
                )
            )
        return MarkovString(
            segments=segs,
            termination=TERMINATION_NAMES[int(self.termination[i])],
            min_clearance=float(self.min_clearance[i]),
        )

    def clearance_bound(
        self, obstacle_centers, obstacle_radii, *, use_R: bool = False
    ) -> np.ndarray:
        """Per path, min over its segments of min_j (‖x_k − c_j‖ − r_j) − ρ_k, the clearance of the
        ball B(x_k, ρ_k) around each visited domain centre.

        ρ_k = r_max (the largest distance reached at the grid points, so a bound for the sampled
        path), or with ``use_R`` ρ_k = R_k, a bound for the continuous path of every segment that
        did not exit through its outer sphere (the path stays in B(x_k, R_k) until it exits).
        """
        oc = np.asarray(obstacle_centers, dtype=float).reshape(-1, self.centers.shape[1])
        orad = np.asarray(obstacle_radii, dtype=float).reshape(-1)
        if orad.size == 0:
            return np.full(self.n_paths, np.inf)
        dc = np.linalg.norm(self.centers[:, None, :] - oc[None], axis=-1) - orad  # (D, J)
        per_dom = dc.min(axis=1)  # (D,)
        dom = np.maximum(self.seg_domain, 0)
        rho = self.R[dom] if use_R else self.seg_r_max
        b = per_dom[dom] - rho
        return np.where(self.valid(), b, np.inf).min(axis=1)

    @classmethod
    def concatenate(cls, parts: Sequence[BatchResult]) -> BatchResult:
        """Join consecutive chunks (``first_path`` contiguous, same seed and domains)."""
        parts = list(parts)
        if not parts:
            raise InputError("parts", "needs at least one BatchResult")
        p0 = parts[0]
        nxt = p0.first_path
        for p in parts:
            if p.first_path != nxt or p.seed != p0.seed or p.variant != p0.variant:
                raise InputError("parts", "chunks must be consecutive, with one seed and variant")
            if not (np.array_equal(p.centers, p0.centers) and np.array_equal(p.R, p0.R)):
                raise InputError("parts", "chunks must share the domains")
            nxt += p.n_paths
        arrays = {}
        for name in cls.__dataclass_fields__:
            v = getattr(p0, name)
            if isinstance(v, np.ndarray) and name not in ("centers", "R", "eps"):
                arrays[name] = np.concatenate([getattr(p, name) for p in parts])
        return cls(
            first_path=p0.first_path,
            seed=p0.seed,
            variant=p0.variant,
            centers=p0.centers,
            R=p0.R,
            eps=p0.eps,
            wall_seconds=float(sum(p.wall_seconds for p in parts)),
            meta=dict(p0.meta),
            **arrays,
        )


# --------------------------------------------------------------- validation
def _vector(name, value, n=None) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, f"must be an array of numbers, got {value!r}") from None
    if v.ndim != 1 or (n is not None and v.shape[0] != n):
        raise InputError(name, f"must be a vector of length {n}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(name, "must be finite")
    return v


def _positive(name, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(name, f"must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(name, f"must be a positive finite number, got {value!r}")
    return v


def _domains_arrays(domains):
    if domains is None or isinstance(domains, str | bytes):
        raise InputError("domains", "must be a sequence of domains with .center, .R, .eps")
    try:
        items = list(domains)
    except TypeError:
        raise InputError(
            "domains", "must be a sequence of domains with .center, .R, .eps"
        ) from None
    if not items:
        raise InputError("domains", "must contain at least one domain")
    centers, R, eps = [], [], []
    for i, d in enumerate(items):
        try:
            c, r_, e_ = d.center, d.R, d.eps
        except AttributeError:
            raise InputError(f"domains[{i}]", "needs attributes center, R and eps") from None
        centers.append(_vector(f"domains[{i}].center", c))
        e_, r_ = _positive(f"domains[{i}].eps", e_), _positive(f"domains[{i}].R", r_)
        if not e_ < r_:
            raise InputError(f"domains[{i}].eps", f"must be smaller than R = {r_}, got {e_}")
        R.append(r_)
        eps.append(e_)
    n = centers[0].shape[0]
    for i, c in enumerate(centers):
        if c.shape[0] != n:
            raise InputError(f"domains[{i}].center", f"must have {n} coordinates like domain 0")
    return np.ascontiguousarray(np.array(centers)), np.array(R), np.array(eps)


@dataclass
class _Domain:
    center: np.ndarray
    R: float
    eps: float


def _noise(s, sigma, n):
    if s is not None and sigma is not None:
        raise InputError("sigma", "give either s or sigma, not both")
    if sigma is None:
        s = 1.0 if s is None else _positive("s", s)
        return s * np.eye(n)
    sig = np.asarray(sigma, dtype=float)
    if sig.ndim == 0:
        return _positive("sigma", float(sig)) * np.eye(n)
    if sig.ndim == 1:
        sig = np.diag(sig)
    if sig.ndim != 2 or sig.shape[0] != n:
        raise InputError("sigma", f"must be an {n} × m matrix, got shape {sig.shape}")
    if not np.all(np.isfinite(sig)):
        raise InputError("sigma", "must be finite")
    a = sig @ sig.T
    eig = np.linalg.eigvalsh(a)
    if eig.min() <= 1e-12 * max(1.0, eig.max()):
        raise InputError("sigma", "σσᵀ must be positive definite")
    return sig


def _drift(drift, n):
    if drift is None:
        return np.zeros((n, n)), np.zeros(n), False
    try:
        A, c = drift
    except (TypeError, ValueError):
        raise InputError("drift", "must be a pair (A, c) for b(x) = A x + c, or None") from None
    A = np.zeros((n, n)) if A is None else np.asarray(A, dtype=float)
    if A.shape != (n, n) or not np.all(np.isfinite(A)):
        raise InputError("drift", f"A must be a finite {n} × {n} matrix, got shape {A.shape}")
    c = np.zeros(n) if c is None else _vector("drift", c, n)
    return np.ascontiguousarray(A), c, bool(np.any(A) or np.any(c))


def _numerical_tables(tables, centers, R, eps, drift_fn, sig, grid):
    try:
        from srhc_drake import numerical_exit as ne
    except ImportError:  # pragma: no cover
        raise InputError("variant", "'numerical' needs srhc_drake.numerical_exit") from None
    D, n = centers.shape
    if n != 2:
        raise InputError("variant", "'numerical' solves the exit problem in 2-D only")
    if tables is None:
        n_r, n_theta = grid if grid is not None else (ne.DEFAULT_N_R, ne.DEFAULT_N_THETA)
        tables = [
            ne.solve_annulus_exit_problem(
                centers[k], eps[k], R[k], drift_fn, sig, n_r=n_r, n_theta=n_theta
            )
            for k in range(D)
        ]
    tables = list(tables)
    if len(tables) != D:
        raise InputError("tables", f"needs one table per domain ({D}), got {len(tables)}")
    args = [t.kernel_args() for t in tables]
    for k, t in enumerate(tables):
        if not (np.allclose(t.center, centers[k]) and np.isclose(t.R, R[k])):
            raise InputError(f"tables[{k}]", "was solved for another domain")
        if t.a_constant is None:
            raise InputError(f"tables[{k}]", "the engine needs a table with a constant σ")
    shapes = {a[1].shape for a in args}
    if len(shapes) != 1:
        raise InputError("tables", "all tables must use the same grid (n_r, n_theta)")
    nparams = np.ascontiguousarray(np.stack([a[0] for a in args]))
    nell = np.ascontiguousarray(np.stack([a[1] for a in args]))
    na = np.ascontiguousarray(np.stack([a[2] for a in args]))
    return nparams, nell, na


# ------------------------------------------------------------------ public API
def simulate_batch(
    domains,
    x0,
    *,
    n_paths: int,
    seed: int = 0,
    variant: str = "exact",
    M: float | None = None,
    s: float | None = None,
    sigma=None,
    drift=None,
    t_max: float = 200.0,
    dt_max: float = 1e-2,
    first_path: int = 0,
    obstacles=None,
    workspace=None,
    tables=None,
    grid: tuple[int, int] | None = None,
    step: StepControl | None = None,
    kernel: str = "auto",
) -> BatchResult:
    """Simulate ``n_paths`` runs of the switched closed-loop SDE from ``x0`` over ``domains``.

    Parameters
    ----------
    domains : sequence of objects with ``.center`` (n,), ``.R``, ``.eps`` (e.g. ``domains.Domain``);
        the last one is the goal domain (its ε-ball is the goal ball).
    x0 : (n,) start, inside the first domain (or inside its ε-ball: then it is passed at once).
    n_paths, seed, first_path : paths ``first_path … first_path + n_paths − 1`` of the study keyed
        by ``seed`` (0 ≤ seed < 2⁶⁴); each path depends only on (seed, path index).
    variant : ``exact`` | ``paper`` | ``bounded`` (needs ``M``) | ``numerical`` | ``none`` (u = 0).
    s, sigma : σ = s·I, or a constant σ (n × m; a scalar or a diagonal vector also accepted).
        Closed-form variants need a = σσᵀ = s²·I.
    drift : (A, c) for b(x) = A x + c, or None (b = 0).
    t_max, dt_max : time limit of a run and largest step.
    obstacles : (centers (J, n), radii (J,)) to measure the clearance along each path; with
        ``workspace`` = (center, radius) the distance to the workspace boundary is included.
    tables : for ``numerical``, one ``NumericalExitSolution`` per domain (solved here when None,
        on ``grid`` = (n_r, n_theta)).
    step : :class:`StepControl` constants.
    kernel : ``auto`` (the scalar kernel for n = 2, 3 with a = s² I, a square σ and a closed-form
        law or none; the general one otherwise) or ``general`` (always the general one; the two
        give the same paths bit for bit, a check of the scalar one).
    """
    centers, R, eps = _domains_arrays(domains)
    D, n = centers.shape
    x0 = _vector("x0", x0, n)
    if variant not in ENGINE_VARIANTS:
        raise InputError(
            "variant", f"unknown variant {variant!r}; use one of {sorted(ENGINE_VARIANTS)}"
        )
    code = ENGINE_VARIANTS[variant]
    if code == ep.BOUNDED:
        _, Mv = ep.check_variant("bounded", M)
    else:
        Mv = 0.0
    if isinstance(n_paths, bool) or not isinstance(n_paths, int | np.integer) or n_paths < 1:
        raise InputError("n_paths", f"must be a positive integer, got {n_paths!r}")
    if (
        isinstance(first_path, bool)
        or not isinstance(first_path, int | np.integer)
        or first_path < 0
    ):
        raise InputError("first_path", f"must be a non-negative integer, got {first_path!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**64:
        raise InputError("seed", f"must be an integer in [0, 2^64), got {seed!r}")
    t_max = _positive("t_max", t_max)
    dt_max = _positive("dt_max", dt_max)
    step = (step or StepControl()).validate()
    if kernel not in ("auto", "general"):
        raise InputError("kernel", f"must be 'auto' or 'general', got {kernel!r}")
    sig = np.ascontiguousarray(_noise(s, sigma, n))
    a = sig @ sig.T
    ainv = np.linalg.inv(a)
    s2max = float(np.linalg.eigvalsh(a).max())
    s2 = float(a[0, 0])
    iso = bool(np.allclose(a, s2 * np.eye(n), rtol=1e-12, atol=1e-14))
    if code in (ep.EXACT, ep.PAPER, ep.BOUNDED) and not iso:
        raise InputError("sigma", f"the {variant!r} law needs σσᵀ = s²·I; use 'numerical'")
    A, bc, has_drift = _drift(drift, n)
    if code == NUMERICAL:

        def drift_fn(X):
            return X @ A.T + bc

        nparams, nell, na = _numerical_tables(
            tables, centers, R, eps, drift_fn if has_drift else None, sig, grid
        )
    else:
        nparams = np.zeros((1, 13))
        nell = np.zeros((1, 1, 1, 4, 4))
        na = np.zeros((1, 3, 1, 1, 4, 4))
    if obstacles is not None:
        try:
            oc, orad = obstacles
        except (TypeError, ValueError):
            raise InputError("obstacles", "must be a pair (centers, radii)") from None
        oc = np.ascontiguousarray(np.asarray(oc, dtype=float).reshape(-1, n))
        orad = np.asarray(orad, dtype=float).reshape(-1)
        if oc.shape[0] != orad.shape[0] or not (np.all(np.isfinite(oc)) and np.all(orad >= 0)):
            raise InputError("obstacles", "needs J finite centres and J non-negative radii")
        do_clear = True
    else:
        oc, orad, do_clear = np.zeros((0, n)), np.zeros(0), False
    if workspace is not None:
        try:
            wc, wr = workspace
        except (TypeError, ValueError):
            raise InputError("workspace", "must be a pair (center, radius)") from None
        wc, wr = _vector("workspace", wc, n), _positive("workspace", wr)
        do_clear = True
    else:
        wc, wr = np.zeros(n), 0.0

    P, S = int(n_paths), D
    term = np.empty(P, dtype=np.int8)
    t_end = np.empty(P)
    nseg = np.empty(P, dtype=np.int32)
    nsteps = np.empty(P, dtype=np.int64)
    clear = np.empty(P)
    s_dom = np.full((P, S), -1, dtype=np.int32)
    s_t0 = np.full((P, S), np.nan)
    s_t1 = np.full((P, S), np.nan)
    s_x0 = np.full((P, S, n), np.nan)
    s_x1 = np.full((P, S, n), np.nan)
    s_exit = np.full((P, S), -1, dtype=np.int8)
    s_en = np.full((P, S), np.nan)
    s_rmax = np.full((P, S), np.nan)
    s_mg = np.full((P, S), np.nan)
    import time

    c_out = float(step.c_out_bounded if code == ep.BOUNDED else step.c_out)
    t0 = time.perf_counter()
    scalar = (
        kernel != "general" and n in (2, 3) and sig.shape[1] == n and iso
        and code in (NONE, ep.EXACT, ep.PAPER, ep.BOUNDED)
    )  # fmt: skip
    if scalar:

        def pad(v):  # the last axis padded with zeros to 3
            v = np.asarray(v, dtype=float)
            out = np.zeros(v.shape[:-1] + (3,))
            out[..., :n] = v
            return np.ascontiguousarray(out)

        sig3 = np.zeros((3, 3))
        sig3[:n, :n] = sig
        A3 = np.zeros((3, 3))
        A3[:n, :n] = A
        block = max(_LANES, min(256, -(-P // (4 * numba.get_num_threads()))))
        _run_batch3(
            np.int64(first_path), np.int64(P), np.int64(block), np.uint64(seed), np.int64(n), pad(x0), pad(centers),
            eps, R, np.int64(code), float(Mv), s2, s2max, sig3, A3, pad(bc), has_drift, t_max,
            dt_max, float(step.c_diff), c_out, float(step.c_drift), float(step.floor),
            code in (ep.EXACT, ep.PAPER), step.scheme == "heun", np.int64(step.max_steps),
            do_clear, pad(oc), orad, pad(wc), float(wr),
            term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax,
            s_mg,
        )  # fmt: skip
    else:
        _run_batch(
            np.int64(first_path), np.int64(P), np.uint64(seed), x0, centers, eps, R, np.int64(code),
            float(Mv), s2, s2max, iso, sig, a, ainv, A, bc, has_drift, nparams, nell, na, t_max, dt_max,
            float(step.c_diff), c_out, float(step.c_drift), float(step.floor),
            code in (ep.EXACT, ep.PAPER, NUMERICAL), step.scheme == "heun", np.int64(step.max_steps), do_clear, oc, orad,
            wc, float(wr),
            term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg,
        )  # fmt: skip
    wall = time.perf_counter() - t0
    return BatchResult(
        first_path=int(first_path),
        seed=int(seed),
        variant=variant,
        centers=centers,
        R=R,
        eps=eps,
        termination=term,
        t_end=t_end,
        n_segments=nseg,
        n_steps=nsteps,
        min_clearance=clear if do_clear else np.full(P, np.nan),
        seg_domain=s_dom,
        seg_t_entry=s_t0,
        seg_t_exit=s_t1,
        seg_x_entry=s_x0,
        seg_x_exit=s_x1,
        seg_exit=s_exit,
        seg_energy=s_en,
        seg_r_max=s_rmax,
        seg_martingale=s_mg,
        wall_seconds=wall,
        meta={
            "M": Mv,
            "t_max": t_max,
            "dt_max": dt_max,
            "threads": numba.get_num_threads(),
            "step": step.__dict__.copy(),
        },
    )


def simulate_scenario(scenario, plan, n_paths: int, seed: int, variant: str | None = None, **kw):
    """:func:`simulate_batch` with everything taken from a Scenario and a Plan.

    Uses ``plan.domains`` (or ``plan`` itself if it is a sequence of domains), the scenario's start,
    drift b = A x + c, σ, controller variant (checked by ``Scenario.check_controller``) and penalty
    M, ``simulation.t_max`` / ``dt_max``, the numerical grid, and its obstacles and workspace for
    the clearance. Keyword arguments override these.
    """
    variant = scenario.check_controller(variant)
    doms = getattr(plan, "domains", plan)
    opts = dict(
        variant=variant,
        M=scenario.controller.M if variant == "bounded" else None,
        sigma=scenario.sigma_matrix(),
        drift=(scenario.drift_matrix(), scenario.drift_offset()) if scenario.has_drift() else None,
        t_max=scenario.simulation.t_max,
        dt_max=scenario.simulation.dt_max,
        obstacles=(scenario.obstacle_centers, scenario.obstacle_radii),
        workspace=(scenario.workspace_center, scenario.workspace.radius),
        grid=(scenario.controller.grid_r, scenario.controller.grid_theta),
    )
    opts.update(kw)
    x0 = opts.pop("x0", scenario.start_array)
    return simulate_batch(doms, x0, n_paths=n_paths, seed=seed, **opts)


def make_domain(center, R, eps) -> _Domain:
    """A plain (center, R, eps) record for callers without ``srhc_drake.domains``."""
    return _Domain(np.asarray(center, dtype=float), float(R), float(eps))
