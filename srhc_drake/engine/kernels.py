"""The compiled kernels of the batch engine: the general one (any n, any σ, the numerical law) and
the scalar lane kernel for n = 2, 3 (:mod:`srhc_drake.engine.api` describes the scheme and the energy rule; the public API
and the validation are there, the result type in :mod:`srhc_drake.engine.results`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from srhc_drake.core.geometry import (
    ball_clearance,
    ball_clearance3,
    dist,
    dist2,
    dist3,
    dist3sq,
    dist_sq,
    radial_variance,
)
from srhc_drake.core.jit import kernel
from srhc_drake.core.markov import (
    EXIT_INNER,
    EXIT_OUTER,
    EXIT_TIMEOUT,
    TERM_GOAL,
    TERM_OUTER,
    TERM_TIMEOUT,
)
from srhc_drake.core.rng import normal_at, normals, seed_state, seed_state_at, uniform, uniform_at
from srhc_drake.core.variants import NONE, NUMERICAL
from srhc_drake.engine.world_collision import chord_hit_bound, chord_skips, world_clearance3
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.exitlaw import time_penalty as tp
from srhc_drake.exitlaw.numerical_kernels import numerical_control_kernel

__all__ = [
    "LANES",
    "run_batch",
    "run_batch3",
]

# ------------------------------------------------------------ the general kernel


@kernel
def _law_numerical(x, u, k, ainv, nparams, nell, na):
    """u = a ∇log g from the tabulated solution of domain k; returns ½ uᵀ a⁻¹ u."""
    numerical_control_kernel(x, nparams[k], nell[k], na[k], u)
    n = x.shape[0]
    q = 0.0
    for i in range(n):
        ai = 0.0
        for j in range(n):
            ai += ainv[i, j] * u[j]
        q += u[i] * ai
    return 0.5 * q


@kernel(inline=True)
def _law(x, u, cb, r, r2, R, variant, kappa, lam, s2, qon, qtab, k, eps):
    """Write the closed-form u_k(x) into u; return the energy rate ½ uᵀ a⁻¹ u (NaN outside).

    u = s² w (x − c) with w = (1/r) d log g/dr from ``exit_problem.radial_w_sq`` (r and r² given,
    κ and λ from ``exit_problem.law_offset`` / ``law_log_offset`` of the domain; equal to rounding
    to ``radial_w``, the kernel behind ``control_row``, the law of the Drake controller), rate
    ½ s² (w r)²; with a time penalty (``qon``) w = ``time_penalty.penalised_w`` of row k of the
    law tables ``qtab``; u = 0 at the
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
    if qon:  # time penalty q > 0: the law table of domain k (time_penalty.penalised_w)
        w = tp.penalised_w(r, eps, R, qtab, k)
    else:
        w = ep.radial_w_sq(r, r2, R, n, variant, kappa, lam)
    scale = s2 * w
    for j in range(n):
        u[j] = scale * (x[j] - cb[j])
    dl = w * r
    return 0.5 * s2 * dl * dl


@kernel(inline=True)
def _domain_constants(eps, R, n, variant, M, floor, qon, qtab, k):
    """Per-domain constants of the step loop: κ = ``exit_problem.law_offset``, λ =
    ``exit_problem.law_log_offset``, the floor
    δ = floor·ε of the distances, and the floor of the outer distance, min(δ, d*) for ``bounded``
    with d* = e^(−M)/|g'(R)| (g' of the exact g, ``exit_problem.radial_terms`` at r = R; module
    docstring; |ψ′_in(R)| from the law table with a time penalty), δ otherwise."""
    kappa = ep.law_offset(eps, R, n, variant, M)
    lam = ep.law_log_offset(R, n, variant, kappa)
    delta = floor * eps
    dlo = delta
    if variant == ep.BOUNDED:
        if qon:  # |ψ′_in(R)| of the time-penalised law, from its table
            gp = qtab[k, tp.QT_DPSI_R]
        else:
            gp = -ep.radial_terms(R, eps, R, n, ep.EXACT, 0.0)[3]
        dstar = math.exp(-M) / gp
        if dstar < dlo:
            dlo = dstar
    return kappa, lam, delta, dlo


@kernel(inline=True)
def _drift(u, x, A, bc, has_drift, out):
    """out = u + b(x) with b(x) = A x + bc when ``has_drift`` (else out = u), summed in that order
    (``out`` may be ``u``); returns ‖out‖²."""
    n = u.shape[0]
    fn2 = 0.0
    for i in range(n):
        v = u[i]
        if has_drift:
            v += bc[i]
            for j in range(n):
                v += A[i, j] * x[j]
        out[i] = v
        fn2 += v * v
    return fn2


@kernel(inline=True)
def _affine3(g0, g1, g2, x0, x1, x2, b0, b1, b2, a00, a01, a02, a10, a11, a12, a20, a21, a22):
    """:func:`_drift` on scalar coordinates: g + bc + A x, term by term in the same order."""
    g0 = g0 + b0
    g0 = g0 + a00 * x0
    g0 = g0 + a01 * x1
    g0 = g0 + a02 * x2
    g1 = g1 + b1
    g1 = g1 + a10 * x0
    g1 = g1 + a11 * x1
    g1 = g1 + a12 * x2
    g2 = g2 + b2
    g2 = g2 + a20 * x0
    g2 = g2 + a21 * x1
    g2 = g2 + a22 * x2
    return g0, g1, g2


@kernel(inline=True)
def _step_size(din, dout, delta, dlo, dt_max, cd, co, variant, repel, c_drift, fn2):
    """The step h of the module docstring at inner/outer distances ``din``, ``dout``:
    min(dt_max, cd max(din, δ)², c_out′ max(dout, d_lo)², c_drift min(…)/|f|), ``fn2`` = |f|²
    (c_out′ = co for the bounded law or a repelling outer sphere, cd otherwise)."""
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
    return h


@kernel(inline=True)
def _below_exp(U, x):
    """U < exp(−x) for x > 0 (the Brownian-bridge crossing test), the same decision bit for bit
    but without the exponential where U·(1 + x + x²/2) > 1 + 10⁻¹²: as e^x ≥ 1 + x + x²/2, U then
    exceeds e^(−x) by more than the rounding of either side (a few 10⁻¹⁶ relative)."""
    if U * (1.0 + x * (1.0 + 0.5 * x)) > 1.0 + 1e-12:
        return False
    return U < math.exp(-x)


@kernel(propagate=True)
def _run_path(
    gidx,
    row,
    seed,
    x0,
    centers,
    epss,
    Rs,
    variant,
    M,
    s2,
    s2max,
    iso,
    sig,
    a,
    ainv,
    A,
    bc,
    has_drift,
    qon,
    qtab,
    nparams,
    nell,
    na,
    t_max,
    dt_max,
    c_diff,
    c_out,
    c_drift,
    floor,
    repel,
    heun,
    max_steps,
    do_clear,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    term,
    t_end,
    nseg,
    nsteps,
    clear,
    s_dom,
    s_t0,
    s_t1,
    s_x0,
    s_x1,
    s_exit,
    s_en,
    s_rmax,
    s_mg,
):
    """Simulate path ``gidx`` (global index) and write its record into row ``row`` of the outputs.

    The hot loop touches only per-path buffers (no array views or calls with shared arrays,
    whose reference counts would be contended between threads). Compiled with
    ``propagate=True`` (:mod:`srhc_drake.core.jit`): the inlined helpers' array arguments then cost no
    ``NRT_incref``/``decref`` pair per call (7.0 increfs per path step before, none after).
    """
    n = x0.shape[0]
    m = sig.shape[1]
    D = Rs.shape[0]
    st = np.empty(4, dtype=np.uint64)
    seed_state(seed, np.uint64(gidx), st)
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
    cmin = ball_clearance(x, obs_c, obs_r, ws_c, ws_r) if do_clear else math.nan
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
            kappa, lam, delta, dlo = _domain_constants(eps, R, n, variant, M, floor, qon, qtab, k)
            s_dom[row, seg] = k
            s_t0[row, seg] = t
            for j in range(n):
                s_x0[row, seg, j] = x[j]
            energy = 0.0
            mart = 0.0
            r2 = dist2(x, cb)
            r = math.sqrt(r2)
            rmax = r
            if r <= eps or r >= R:
                code = EXIT_INNER if r <= eps else EXIT_OUTER
                for j in range(n):
                    s_x1[row, seg, j] = x[j]
                status, k, ent = _close_segment(
                    s_t1, s_exit, s_en, s_rmax, s_mg, row, seg, t, code, 0.0, r, 0.0, k, D
                )
                seg += 1
                if status >= 0:
                    break
                entering = ent == 1
                continue
            if variant == NUMERICAL:
                rate0 = _law_numerical(x, u, k, ainv, nparams, nell, na)
            else:
                rate0 = _law(x, u, cb, r, r2, R, variant, kappa, lam, s2, qon, qtab, k, eps)
            rc = r
        r = rc
        din = r - eps
        dout = R - r
        # drift f = b + u and the step size (module docstring)
        fn2 = _drift(u, x, A, bc, has_drift, f)
        h = _step_size(din, dout, delta, dlo, dt_max, cd, co, variant, repel, c_drift, fn2)
        last = False
        if t + h >= t_max:
            h = t_max - t
            last = True
        # Euler–Maruyama predictor; Heun corrector of the drift (weak order 2 for additive noise)
        normals(st, z)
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
            rp2 = dist2(x1, cb)
            rp = math.sqrt(rp2)
            if rp < R and rp > 0.0:
                if variant == NUMERICAL:
                    _law_numerical(x1, up, k, ainv, nparams, nell, na)
                else:
                    _law(x1, up, cb, rp, rp2, R, variant, kappa, lam, s2, qon, qtab, k, eps)
                _drift(up, x1, A, bc, has_drift, up)
                for i in range(n):
                    x1[i] = x[i] + 0.5 * (f[i] + up[i]) * h + dw[i]
        r12 = dist2(x1, cb)
        r1 = math.sqrt(r12)
        y1 = r1 - eps
        w1 = R - r1
        hit = -1
        if y1 <= 0.0:
            hit = EXIT_INNER
        elif w1 <= 0.0:
            hit = EXIT_OUTER
        else:  # Brownian-bridge crossing between the two grid points
            sr2h = radial_variance(x, cb, r, a, iso, s2) * h
            q = 2.0 * din * y1
            if q < 40.0 * sr2h and _below_exp(uniform(st), q / sr2h):
                hit = EXIT_INNER
            else:
                q = 2.0 * dout * w1
                if q < 40.0 * sr2h and _below_exp(uniform(st), q / sr2h):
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
            re = dist(x1, cb)
            for i in range(n):
                x1[i] = cb[i] + (x1[i] - cb[i]) * (rho / re)
            if hit == EXIT_INNER or not repel:
                if variant == NUMERICAL:
                    rate1 = _law_numerical(x1, u, k, ainv, nparams, nell, na)
                else:
                    rate1 = _law(
                        x1, u, cb, rho, rho * rho, R, variant, kappa, lam, s2, qon, qtab, k, eps
                    )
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
                cc = ball_clearance(x, obs_c, obs_r, ws_c, ws_r)
                if cc < cmin:
                    cmin = cc
            for j in range(n):
                s_x1[row, seg, j] = x[j]
            status, k, ent = _close_segment(
                s_t1, s_exit, s_en, s_rmax, s_mg, row, seg, t, hit, energy, rmax, mart, k, D
            )
            seg += 1
            if status >= 0:
                break
            entering = ent == 1
            continue
        # no crossing: accept the step (trapezoid rule for the energy)
        if variant == NUMERICAL:
            rate1 = _law_numerical(x1, u, k, ainv, nparams, nell, na)
        else:
            rate1 = _law(x1, u, cb, r1, r12, R, variant, kappa, lam, s2, qon, qtab, k, eps)
        energy += 0.5 * h * (rate0 + rate1)
        rate0 = rate1
        t = t_max if last else t + h
        rc = r1
        for i in range(n):
            x[i] = x1[i]
        if r1 > rmax:
            rmax = r1
        if do_clear:
            cc = ball_clearance(x, obs_c, obs_r, ws_c, ws_r)
            if cc < cmin:
                cmin = cc
        if last or steps >= max_steps:
            for j in range(n):
                s_x1[row, seg, j] = x[j]
            status, k, ent = _close_segment(
                s_t1,
                s_exit,
                s_en,
                s_rmax,
                s_mg,
                row,
                seg,
                t,
                EXIT_TIMEOUT,
                energy,
                rmax,
                mart,
                k,
                D,
            )
            seg += 1
            break
    term[row] = status
    t_end[row] = t
    nseg[row] = seg
    nsteps[row] = steps
    clear[row] = cmin


@kernel(parallel=True)
def run_batch(
    first,
    n_paths,
    seed,
    x0,
    centers,
    epss,
    Rs,
    variant,
    M,
    s2,
    s2max,
    iso,
    sig,
    a,
    ainv,
    A,
    bc,
    has_drift,
    qon,
    qtab,
    nparams,
    nell,
    na,
    t_max,
    dt_max,
    c_diff,
    c_out,
    c_drift,
    floor,
    repel,
    heun,
    max_steps,
    do_clear,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    term,
    t_end,
    nseg,
    nsteps,
    clear,
    s_dom,
    s_t0,
    s_t1,
    s_x0,
    s_x1,
    s_exit,
    s_en,
    s_rmax,
    s_mg,
):
    for i in prange(n_paths):
        _run_path(
            first + np.int64(i),
            np.int64(i),
            seed,
            x0,
            centers,
            epss,
            Rs,
            variant,
            M,
            s2,
            s2max,
            iso,
            sig,
            a,
            ainv,
            A,
            bc,
            has_drift,
            qon,
            qtab,
            nparams,
            nell,
            na,
            t_max,
            dt_max,
            c_diff,
            c_out,
            c_drift,
            floor,
            repel,
            heun,
            max_steps,
            do_clear,
            obs_c,
            obs_r,
            ws_c,
            ws_r,
            term,
            t_end,
            nseg,
            nsteps,
            clear,
            s_dom,
            s_t0,
            s_t1,
            s_x0,
            s_x1,
            s_exit,
            s_en,
            s_rmax,
            s_mg,
        )


# ------------------------------------------------ the kernel, scalar form for n = 2, 3
@kernel(inline=True)
def _law3(x0, x1, x2, c0, c1, c2, r, r2, R, n, variant, kappa, lam, s2, qon, qtab, k, eps):
    """:func:`_law` on scalar coordinates (x2 = c2 = 0 in 2-D): (u0, u1, u2, rate)."""
    if variant == NONE or r == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    if r >= R and not (variant == ep.BOUNDED and r == R):
        return math.nan, math.nan, math.nan, math.nan
    if qon:  # time penalty q > 0: the law table of domain k (time_penalty.penalised_w)
        w = tp.penalised_w(r, eps, R, qtab, k)
    else:
        w = ep.radial_w_sq(r, r2, R, n, variant, kappa, lam)
    scale = s2 * w
    dl = w * r
    return scale * (x0 - c0), scale * (x1 - c1), scale * (x2 - c2), 0.5 * s2 * dl * dl


@kernel(inline=True)
def _close_segment(s_t1, s_exit, s_en, s_rmax, s_mg, i, sg, t, code, energy, rmax, mart, k, D):
    """Record the end of segment ``sg`` of row ``i`` in the exit-time, exit, energy, r_max and
    control-variate arrays (the caller writes the exit state; the arrays are passed one by one,
    not in a tuple, for ``propagate=True``: :mod:`srhc_drake.core.jit`) through exit
    ``code`` in domain ``k`` of ``D``; return what follows, (status, k, entering): the outer
    sphere ends the run (``TERM_OUTER``), so does the time limit (``TERM_TIMEOUT``) and the last
    domain's ε-ball (``TERM_GOAL``); otherwise (status −1) the next domain is entered."""
    s_t1[i, sg] = t
    s_exit[i, sg] = code
    s_en[i, sg] = energy
    s_rmax[i, sg] = rmax
    s_mg[i, sg] = mart
    if code == EXIT_OUTER:
        return TERM_OUTER, k, 0
    if code == EXIT_TIMEOUT:
        return TERM_TIMEOUT, k, 0
    if k == D - 1:
        return TERM_GOAL, k, 0
    return -1, k + 1, 1


@kernel(inline=True)
def _close_segment3(rec, i, sg, n3, x0, x1, x2, t, code, energy, rmax, mart, k, D):
    """:func:`_close_segment` with the exit state (x0, x1, x2) written (x2 only in 3-D); ``rec`` =
    the exit-time, exit-state, exit, energy, r_max and control-variate arrays."""
    s_x1 = rec[1]
    s_x1[i, sg, 0] = x0
    s_x1[i, sg, 1] = x1
    if n3:
        s_x1[i, sg, 2] = x2
    s_t1, _, s_exit, s_en, s_rmax, s_mg = rec
    return _close_segment(
        s_t1, s_exit, s_en, s_rmax, s_mg, i, sg, t, code, energy, rmax, mart, k, D
    )


#: paths advanced side by side by one thread of the scalar kernel (module docstring, "Kernels")
LANES = 4
# rows of the lane state: floats F[_F*, lane], integers I[_I*, lane]
(
    _FXA,
    _FXB,
    _FXC,
    _FC0,
    _FC1,
    _FC2,
    _FU0,
    _FU1,
    _FU2,
    _FT,
    _FCMIN,
    _FXRA,
    _FXRB,
    _FXRC,
    _FCREF,
    _FRATE0,
    _FEN,
    _FMART,
    _FRMAX,
    _FEPS,
    _FR,
    _FRC,
    _FKAPPA,
    _FLAM,
    _FDELTA,
    _FDLO,
    _FF0,
    _FF1,
    _FF2,
    _FFN2,
    _FH,
    _FW0,
    _FW1,
    _FW2,
    _FYA,
    _FYB,
    _FYC,
) = range(37)
(_IROW, _IK, _ISEG, _ISTEPS, _ISTATUS, _IENTER, _IHIT, _ICLEAR, _ILAST) = range(9)


@kernel(inline=True)
def _clear3(
    use_world,
    n3,
    x0,
    x1,
    x2,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    wk,
    wst,
    wP,
    wall,
    wsk,
    wsP,
    glo,
    gh,
    gdims,
    cst,
    cit,
    wgrid,
    wfp,
):
    """The clearance at x: of the balls (``ball_clearance3``, the ball path as it was) or of the
    World (``world_collision.world_clearance3``, less the footprint radius)."""
    if use_world:
        return world_clearance3(
            n3, x0, x1, x2, wk, wst, wP, wall, wsk, wsP, glo, gh, gdims, cst, cit, wgrid, wfp
        )
    return ball_clearance3(x0, x1, x2, obs_c, obs_r, ws_c, ws_r)


@kernel
def _world_step(
    j,
    n3,
    xa,
    xb,
    xc,
    y0,
    y1,
    y2,
    s2h,
    xra,
    xrb,
    xrc,
    cref,
    cmin,
    st,
    wk,
    wst,
    wP,
    wall,
    wsk,
    wsP,
    glo,
    gh,
    gdims,
    cst,
    cit,
    wgrid,
    werr,
    wfaces,
    wsmode,
    wball,
    wlogm,
    wfp,
):
    """The World collision draw of lane j's chord [x, y] (s2h = s² h) after the caller's skip
    test (``chord_skips`` through the reference point) failed, engine.world_collision: the
    reference point moves to x (its clearance also lowers the running minimum) and, failing the
    skip again, one uniform against ``chord_hit_bound``. True on a collision."""
    x0, x1, x2 = xa[j], xb[j], xc[j]
    cc = world_clearance3(
        n3, x0, x1, x2, wk, wst, wP, wall, wsk, wsP, glo, gh, gdims, cst, cit, wgrid, wfp
    )
    xra[j], xrb[j], xrc[j], cref[j] = x0, x1, x2, cc
    if cc < cmin[j]:
        cmin[j] = cc
    if chord_skips(cc, werr, wlogm, n3, x0, x1, x2, y0, y1, y2, x0, x1, x2, s2h):
        return False
    pb = chord_hit_bound(
        n3, x0, x1, x2, y0, y1, y2, s2h, wk, wst, wP, wsk, wsP, werr, wfaces, wsmode, wball, wfp
    )
    return pb >= 1.0 or uniform_at(st, 4 * j) < pb


@kernel
def _run_lanes3(
    first,
    lo,
    hi,
    seed,
    n,
    x0,
    centers,
    epss,
    Rs,
    variant,
    M,
    s2,
    s2max,
    sig,
    A,
    bc,
    has_drift,
    qon,
    qtab,
    t_max,
    dt_max,
    c_diff,
    c_out,
    c_drift,
    floor,
    repel,
    heun,
    max_steps,
    do_clear,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    term,
    t_end,
    nseg,
    nsteps,
    clear,
    s_dom,
    s_t0,
    s_t1,
    s_x0,
    s_x1,
    s_exit,
    s_en,
    s_rmax,
    s_mg,
    use_world,
    wk,
    wst,
    wP,
    wall,
    wsk,
    wsP,
    glo,
    gh,
    gdims,
    cst,
    cit,
    wgrid,
    werr,
    wfaces,
    wsmode,
    wball,
    wlogm,
    wfp,
    coll,
):
    """Rows ``lo … hi − 1`` (paths ``first + row``) for n = 2 or 3 with a = s² I, a square σ and a
    closed-form law (or none), ``LANES`` paths at a time (x2 = 0 in 2-D; the arrays are padded
    to 3 columns).

    A step of one path is a chain of dependent square roots, logarithms and divisions; the lanes
    are independent paths (each its own generator) that go through each phase of the step
    together — step size, noise and predictor; corrector; crossing test and acceptance — so that the
    processor overlaps their chains. A lane whose path ends takes the next row. The arithmetic
    of each path is that of :func:`_run_path` operation for operation (in 2-D without the third
    coordinate's terms, exact zeros), so the paths are the same bit for bit whatever the lane or
    the block (tested against the general kernel).
    """
    L = LANES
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
    tcol = np.full(L, math.nan)  # World path: the time of the first collision (NaN: none)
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
                    cc = _clear3(
                        use_world,
                        n3,
                        xa[j],
                        xb[j],
                        xc[j],
                        obs_c,
                        obs_r,
                        ws_c,
                        ws_r,
                        wk,
                        wst,
                        wP,
                        wall,
                        wsk,
                        wsP,
                        glo,
                        gh,
                        gdims,
                        cst,
                        cit,
                        wgrid,
                        wfp,
                    )
                    xra[j], xrb[j], xrc[j], cref[j] = xa[j], xb[j], xc[j], cc
                    if cc < cmin[j]:
                        cmin[j] = cc
                code = hit[j]
                if code >= 0:  # the segment ended through ``code``
                    hit[j] = -1
                    status[j], k[j], entering[j] = _close_segment3(
                        rec,
                        row[j],
                        seg[j],
                        n3,
                        xa[j],
                        xb[j],
                        xc[j],
                        t[j],
                        code,
                        energy[j],
                        rmax[j],
                        mart[j],
                        k[j],
                        D,
                    )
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
                            if use_world:
                                coll[i] = tcol[j]
                            live -= 1
                        if nxt >= hi:
                            row[j] = -1
                            break
                        row[j] = nxt  # a new path starts in this lane at x0, t = 0, domain 0
                        nxt += 1
                        live += 1
                        seed_state_at(seed, np.uint64(first + row[j]), st, 4 * j)
                        xa[j], xb[j], xc[j] = x0[0], x0[1], x0[2]
                        cc = (
                            _clear3(
                                use_world,
                                n3,
                                xa[j],
                                xb[j],
                                xc[j],
                                obs_c,
                                obs_r,
                                ws_c,
                                ws_r,
                                wk,
                                wst,
                                wP,
                                wall,
                                wsk,
                                wsP,
                                glo,
                                gh,
                                gdims,
                                cst,
                                cit,
                                wgrid,
                                wfp,
                            )
                            if do_clear
                            else math.nan
                        )
                        tcol[j] = math.nan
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
                            eps[j], R[j], n, variant, M, floor, qon, qtab, kk
                        )
                        s_dom[i, sg] = kk
                        s_t0[i, sg] = t[j]
                        s_x0[i, sg, 0] = xa[j]
                        s_x0[i, sg, 1] = xb[j]
                        if n3:
                            s_x0[i, sg, 2] = xc[j]
                        energy[j] = 0.0
                        mart[j] = 0.0
                        r2 = dist3sq(xa[j], xb[j], xc[j], c0[j], c1[j], c2[j])
                        r = math.sqrt(r2)
                        rmax[j] = r
                        if r <= eps[j] or r >= R[j]:
                            zd = EXIT_INNER if r <= eps[j] else EXIT_OUTER
                            status[j], k[j], entering[j] = _close_segment3(
                                rec,
                                i,
                                sg,
                                n3,
                                xa[j],
                                xb[j],
                                xc[j],
                                t[j],
                                zd,
                                0.0,
                                r,
                                0.0,
                                kk,
                                D,
                            )
                            seg[j] = sg + 1
                            continue
                        u0[j], u1[j], u2[j], rate0[j] = _law3(
                            xa[j],
                            xb[j],
                            xc[j],
                            c0[j],
                            c1[j],
                            c2[j],
                            r,
                            r2,
                            R[j],
                            n,
                            variant,
                            kappa[j],
                            lam[j],
                            s2,
                            qon,
                            qtab,
                            k[j],
                            eps[j],
                        )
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
                g0, g1, g2 = _affine3(
                    g0,
                    g1,
                    g2,
                    xa[j],
                    xb[j],
                    xc[j],
                    b0,
                    b1,
                    b2,
                    a00,
                    a01,
                    a02,
                    a10,
                    a11,
                    a12,
                    a20,
                    a21,
                    a22,
                )
            f0[j], f1[j], f2[j] = g0, g1, g2
            gn2 = g0 * g0 + g1 * g1 + g2 * g2 if n3 else g0 * g0 + g1 * g1
            fn2[j] = gn2
            hj = _step_size(
                din, dout, delta[j], dlo[j], dt_max, cd, co, variant, repel, c_drift, gn2
            )
            last[j] = 0
            if t[j] + hj >= t_max:
                hj = t_max - t[j]
                last[j] = 1
            h[j] = hj
            # Euler–Maruyama predictor; Heun corrector of the drift (weak order 2, additive noise)
            o = 4 * j
            z0 = normal_at(st, o)
            z1 = normal_at(st, o)
            z2 = normal_at(st, o) if n3 else 0.0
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
                rp2 = dist_sq(n3, p_0, p_1, p_2, c0[j], c1[j], c2[j])
                rp = math.sqrt(rp2)
                if rp < R[j] and rp > 0.0:
                    p0, p1, p2, _ = _law3(
                        p_0,
                        p_1,
                        p_2,
                        c0[j],
                        c1[j],
                        c2[j],
                        rp,
                        rp2,
                        R[j],
                        n,
                        variant,
                        kappa[j],
                        lam[j],
                        s2,
                        qon,
                        qtab,
                        k[j],
                        eps[j],
                    )
                    if has_drift:
                        p0, p1, p2 = _affine3(
                            p0,
                            p1,
                            p2,
                            p_0,
                            p_1,
                            p_2,
                            b0,
                            b1,
                            b2,
                            a00,
                            a01,
                            a02,
                            a10,
                            a11,
                            a12,
                            a20,
                            a21,
                            a22,
                        )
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
            r12 = dist_sq(n3, y_0, y_1, y_2, c0[j], c1[j], c2[j])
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
                if q < 40.0 * sr2h and _below_exp(uniform_at(st, 4 * j), q / sr2h):
                    hj_ = EXIT_INNER
                else:
                    q = 2.0 * dout * w1_
                    if q < 40.0 * sr2h and _below_exp(uniform_at(st, 4 * j), q / sr2h):
                        hj_ = EXIT_OUTER
            if hj_ < 0:
                if (
                    use_world
                    and tcol[j] != tcol[j]
                    and not chord_skips(
                        cref[j],
                        werr,
                        wlogm,
                        n3,
                        xa[j],
                        xb[j],
                        xc[j],
                        y_0,
                        y_1,
                        y_2,
                        xra[j],
                        xrb[j],
                        xrc[j],
                        s2 * hj,
                    )
                ):
                    if _world_step(
                        j,
                        n3,
                        xa,
                        xb,
                        xc,
                        y_0,
                        y_1,
                        y_2,
                        s2 * hj,
                        xra,
                        xrb,
                        xrc,
                        cref,
                        cmin,
                        st,
                        wk,
                        wst,
                        wP,
                        wall,
                        wsk,
                        wsP,
                        glo,
                        gh,
                        gdims,
                        cst,
                        cit,
                        wgrid,
                        werr,
                        wfaces,
                        wsmode,
                        wball,
                        wlogm,
                        wfp,
                    ):
                        tcol[j] = t[j] + hj
                v0, v1, v2, rate1 = _law3(
                    y_0,
                    y_1,
                    y_2,
                    c0[j],
                    c1[j],
                    c2[j],
                    r1,
                    r12,
                    Rj,
                    n,
                    variant,
                    kappa[j],
                    lam[j],
                    s2,
                    qon,
                    qtab,
                    k[j],
                    eps[j],
                )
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
                    if gap <= 0.0 or (dist3sq(y_0, y_1, y_2, xra[j], xrb[j], xrc[j]) >= gap * gap):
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
            re = dist3(y_0, y_1, y_2, c0[j], c1[j], c2[j])
            y_0 = c0[j] + (y_0 - c0[j]) * (rho / re)
            y_1 = c1[j] + (y_1 - c1[j]) * (rho / re)
            y_2 = c2[j] + (y_2 - c2[j]) * (rho / re)
            if hj_ == EXIT_INNER or not repel:
                v0, v1, v2, rate1 = _law3(
                    y_0,
                    y_1,
                    y_2,
                    c0[j],
                    c1[j],
                    c2[j],
                    rho,
                    rho * rho,
                    Rj,
                    n,
                    variant,
                    kappa[j],
                    lam[j],
                    s2,
                    qon,
                    qtab,
                    k[j],
                    eps[j],
                )
                u0[j], u1[j], u2[j] = v0, v1, v2
                if rate1 != rate1:  # undefined on the sphere: left-point rule
                    rate1 = rate0[j]
                if hj_ == EXIT_INNER:  # left-point rule into the ε-sphere (module docstring)
                    energy[j] += theta * hj * rate0[j]
                else:
                    energy[j] += 0.5 * theta * hj * (rate0[j] + rate1)
            else:  # the law is infinite on the outer sphere: left-point rule
                energy[j] += theta * hj * rate0[j]
            if (
                use_world
                and tcol[j] != tcol[j]
                and theta > 0.0
                and not chord_skips(
                    cref[j],
                    werr,
                    wlogm,
                    n3,
                    xa[j],
                    xb[j],
                    xc[j],
                    y_0,
                    y_1,
                    y_2,
                    xra[j],
                    xrb[j],
                    xrc[j],
                    s2 * theta * hj,
                )
            ):
                if _world_step(
                    j,
                    n3,
                    xa,
                    xb,
                    xc,
                    y_0,
                    y_1,
                    y_2,
                    s2 * theta * hj,
                    xra,
                    xrb,
                    xrc,
                    cref,
                    cmin,
                    st,
                    wk,
                    wst,
                    wP,
                    wall,
                    wsk,
                    wsP,
                    glo,
                    gh,
                    gdims,
                    cst,
                    cit,
                    wgrid,
                    werr,
                    wfaces,
                    wsmode,
                    wball,
                    wlogm,
                    wfp,
                ):
                    tcol[j] = t[j] + theta * hj
            t[j] += theta * hj
            xa[j], xb[j], xc[j] = y_0, y_1, y_2
            if rho > rmax[j]:
                rmax[j] = rho
            if do_clear:
                clr[j] = 1
            hit[j] = hj_
            events = True


@kernel(parallel=True)
def run_batch3(
    first,
    n_paths,
    block,
    seed,
    n,
    x0,
    centers,
    epss,
    Rs,
    variant,
    M,
    s2,
    s2max,
    sig,
    A,
    bc,
    has_drift,
    qon,
    qtab,
    t_max,
    dt_max,
    c_diff,
    c_out,
    c_drift,
    floor,
    repel,
    heun,
    max_steps,
    do_clear,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    term,
    t_end,
    nseg,
    nsteps,
    clear,
    s_dom,
    s_t0,
    s_t1,
    s_x0,
    s_x1,
    s_exit,
    s_en,
    s_rmax,
    s_mg,
    use_world,
    wk,
    wst,
    wP,
    wall,
    wsk,
    wsP,
    glo,
    gh,
    gdims,
    cst,
    cit,
    wgrid,
    werr,
    wfaces,
    wsmode,
    wball,
    wlogm,
    wfp,
    coll,
):
    """All paths in blocks of ``block`` rows (:func:`_run_lanes3`), the blocks spread over the
    threads."""
    for b in prange((n_paths + block - 1) // block):
        lo = np.int64(b) * block
        hi = min(lo + block, n_paths)
        _run_lanes3(
            first,
            lo,
            hi,
            seed,
            n,
            x0,
            centers,
            epss,
            Rs,
            variant,
            M,
            s2,
            s2max,
            sig,
            A,
            bc,
            has_drift,
            qon,
            qtab,
            t_max,
            dt_max,
            c_diff,
            c_out,
            c_drift,
            floor,
            repel,
            heun,
            max_steps,
            do_clear,
            obs_c,
            obs_r,
            ws_c,
            ws_r,
            term,
            t_end,
            nseg,
            nsteps,
            clear,
            s_dom,
            s_t0,
            s_t1,
            s_x0,
            s_x1,
            s_exit,
            s_en,
            s_rmax,
            s_mg,
            use_world,
            wk,
            wst,
            wP,
            wall,
            wsk,
            wsP,
            glo,
            gh,
            gdims,
            cst,
            cit,
            wgrid,
            werr,
            wfaces,
            wsmode,
            wball,
            wlogm,
            wfp,
            coll,
        )
