"""Batch Monte Carlo of sampled-data execution: held commands, exact paths between samples.

What is simulated
-----------------
Each path follows dx = (b(x) + u_k) dt + σ dW with the command u_k computed at the sample
t_k = kΔ and held over [t_k, t_k + Δ) (zero-order hold), Δ = 1/rate. Two controllers:

``design``  the sampled-data design of :mod:`srhc_drake.sampled.design`: at each sample the
            switching rule (``advance``: past every ε-ball the sample lies in; a sample in the
            goal ball ends the run), then the command of ``sampled_control_row`` (the bounded law
            with the domain's M inside the closed outer ball, the pull u_max toward the centre
            beyond it, ‖u‖ ≤ u_max). A sample in the shell is a recovery
            sample; a sample outside the recovery ball marks the run *lost* (it goes on).
``naive``   the continuous-time law (``exact`` by default) evaluated at the sample and held, with
            no buffer and no bound: the reference a new user gets. A sample on or outside the
            active outer sphere, where the law is undefined, ends the run (termination ``outer``).

Between samples (docs/sampled_data.md): for constant b the increment over the period is exactly
N((b + u)Δ, aΔ) and the path is a Brownian bridge between the two samples. For b(x) = A x + c
with A ≠ 0 the period is cut into ``substeps`` pieces, each an exact Gaussian increment with b
frozen at the start of the piece (Euler for the drift, exact for the noise and the held command;
the error of the mean is O(Δ/substeps), measured in tests/test_sampled_engine.py). Crossings
between two states (x, x') of a piece of length h are drawn with the Brownian-bridge probability
of a half-plane, exp(−2 d d'/(σ_e² h)) (d, d' > 0 the distances of x, x' to the plane,
σ_e² = eᵀ a e):

* obstacles (balls, hit from outside) and the active ε-ball: the plane tangent to the ball at its
  point nearest to the chord [x, x']; a chord that meets the ball counts as a hit. The ball lies
  beyond that plane, so this overestimates the hits (conservative for collisions);
* the workspace boundary and the active outer sphere (left from inside): the radial distances
  d = R − ‖x − c‖, d' = R − ‖x' − c‖ (the engine's tangent-plane approximation). The tangent
  half-space lies inside the complement of the ball, so this slightly underestimates the exits,
  by a curvature term of relative order s²h/(R d) (negligible for the workspace, R_W = 10).

A collision (an obstacle hit or a workspace exit of the continuous path) ends the run (termination
``collision``) at t + θh, θ = d/(d + d'). An outer-sphere crossing of the continuous path is
counted (``outer_crossed``), and does not stop the run (the controller only sees samples).

Per path the kernel also accumulates the *ledger* Σ_k sample_risk(x_k) (the per-period bound of
``sampled_design.sample_risk_kernel`` at the sample's distances, with v = ‖b(x_k) + u_k‖), whose
mean estimates a proven bound on P(collision) (docs/sampled_data.md §5), and the control energy
Σ ½ ‖u_k‖²/s² Δ (exact for a held command; for an anisotropic a, ½ uᵀa⁻¹u).

Numba's cache follows every kernel source (:mod:`srhc_drake.core.jit`), so the inlined
``srhc_drake.sampled.commands.sampled_control_row`` is never stale here.

Random numbers: the per-path streams of :mod:`srhc_drake.core.rng` (a path depends only on (seed, path index)).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
import numpy.typing as npt
from numba import prange

from srhc_drake.core.checks import integer, positive
from srhc_drake.core.errors import InputError
from srhc_drake.core.floats import exp_or_zero
from srhc_drake.core.geometry import dist as _dist
from srhc_drake.core.geometry import segment_nearest
from srhc_drake.core.jit import kernel
from srhc_drake.core.markov import (
    EXITS,
    RUN_ENDS,
    TERM_COLLISION,
    TERM_GOAL,
    TERM_OUTER,
    TERM_TIMEOUT,
    MarkovString,
)
from srhc_drake.core.rng import normal, seed_state, uniform
from srhc_drake.engine.results import PathEnds
from srhc_drake.engine.world_collision import piece_hit_bound, world_gaps3
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.sampled import commands as cmd
from srhc_drake.sampled import design as sd

if TYPE_CHECKING:
    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.plan import Plan
    from srhc_drake.sampled.design import SampledDesign
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World

__all__ = [
    "SampledBatchResult",
    "simulate_sampled",
    "simulate_design",
    "simulate_naive",
    "TERMINATIONS",
]

GOAL, OUTER, TIMEOUT, COLLISION = TERM_GOAL, TERM_OUTER, TERM_TIMEOUT, TERM_COLLISION
#: the terminations of markov.TERMINATIONS and a collision (the codes of markov.RUN_ENDS)
TERMINATIONS = RUN_ENDS[: TERM_COLLISION + 1]
DESIGN, NAIVE = 0, 1
MODES = {"design": DESIGN, "naive": NAIVE}


@kernel(inline=True)
def ball_hit_event(x, x1, o, rho, a, iso, s2, h):
    """(probability that the bridge from x to x1 over h enters the ball B(o, ρ), θ of the entry):
    the half-plane tangent at the ball's point nearest to the chord; a chord meeting the ball: 1."""
    n = x.shape[0]
    ts, dd, od, q2 = segment_nearest(x, x1, o)
    q = math.sqrt(q2)
    if q <= rho:
        # first entry: smallest θ in [0, ts] with ‖x + θ(x1 − x) − o‖ = ρ
        c0 = 0.0
        for k in range(n):
            c0 += (x[k] - o[k]) ** 2
        c0 -= rho * rho
        if c0 <= 0.0 or dd == 0.0:
            return 1.0, 0.0
        bq = -od  # ⟨x − o, x1 − x⟩
        disc = max(0.0, bq * bq - dd * c0)
        th = (-bq - math.sqrt(disc)) / dd
        return 1.0, min(max(th, 0.0), 1.0)
    d0 = 0.0
    d1 = 0.0
    for k in range(n):
        e = (x[k] + ts * (x1[k] - x[k]) - o[k]) / q
        d0 += (x[k] - o[k]) * e
        d1 += (x1[k] - o[k]) * e
    d0 -= rho
    d1 -= rho
    var = s2
    if not iso:
        var = 0.0
        for k in range(n):
            for m in range(n):
                var += (
                    (x[k] + ts * (x1[k] - x[k]) - o[k])
                    * a[k, m]
                    * (x[m] + ts * (x1[m] - x[m]) - o[m])
                )
        var /= q2
    return exp_or_zero(-2.0 * d0 * d1 / (var * h)), d0 / (d0 + d1)


@kernel(inline=True)
def ball_exit_event(x, x1, c, R, a, iso, s2, h):
    """(probability that the bridge from x (inside B(c, R)) to x1 over h leaves the ball, θ):
    radial distances, tangent-plane approximation; x1 outside: 1."""
    n = x.shape[0]
    r0 = 0.0
    r1 = 0.0
    for k in range(n):
        r0 += (x[k] - c[k]) ** 2
        r1 += (x1[k] - c[k]) ** 2
    r0 = math.sqrt(r0)
    r1 = math.sqrt(r1)
    y0 = R - r0
    y1 = R - r1
    if y0 <= 0.0:
        return 1.0, 0.0
    if y1 <= 0.0:
        return 1.0, y0 / (y0 - y1)
    var = s2
    if not iso and r0 > 0.0:
        var = 0.0
        for k in range(n):
            for m in range(n):
                var += (x[k] - c[k]) * a[k, m] * (x[m] - c[m])
        var /= r0 * r0
    return exp_or_zero(-2.0 * y0 * y1 / (var * h)), y0 / (y0 + y1)


#: bridge refinement: a piece whose crossing probability (not certain) exceeds P_REFINE is
#: split at a sampled bridge midpoint, down to REFINE_DEPTH halvings
P_REFINE = 1e-3
#: the same for the diagnostic crossings (outer sphere, ε-ball), which are frequent and need less
P_REFINE_SPHERES = 0.05
REFINE_DEPTH = 8
_STACK = REFINE_DEPTH + 2


@kernel(inline=True)
def certain_hit(x, o, rho):
    """True when x is already in the closed ball B(o, ρ) (a hit with probability 1)."""
    return _dist(x, o) <= rho


@kernel(propagate=True)
def _run_path(
    path, seed, mode, x0, C, E, R, law, shell, s2, iso, sig, a, ainv, A, bc, has_drift, dt, sub,
    t_max, obs_c, obs_r, ws_c, ws_r, u_max_naive, cover_obs, cover_ws, lam,
    term, t_end, energy, n_samples, rec_samples, rec_episodes, lost, outer_crossed, outer_first,
    ledger, u_peak, min_clear, eps_touch, goal_touch, coll_obj, uncovered, nseg, seg_dom, seg_t, seg_x,
    seg_exit, seg_en, visit_led, use_world, J_w, s2w, wk, wst, wP, wall, wsk, wsP, glo, gh, gdims,
    cst, cit, wgrid, werr, wfaces, wsmode, wball, wlogm, wfp, qtab,
):  # fmt: skip
    """One path (module docstring); writes row ``path − first`` of the outputs (caller indexes).

    This kernel is compiled with ``propagate=True`` (:mod:`srhc_drake.core.jit`), which removes
    the ``NRT_incref``/``decref`` pairs of its inlined helpers' array arguments.

    **Events** of the Brownian bridge from x to x1 over a piece of length h (written out in the
    period loop): ev = (time of the first collision (inf if none), its object (obstacle j,
    −1 workspace, −3 World), outer sphere (C_i, R_i) crossed, ε-ball (C_i, ε_i) touched, time of
    the first touch). Depth-first over pieces in time order: a piece whose largest uncertain collision
    probability exceeds :data:`P_REFINE` (or outer-sphere/ε-ball crossing probability
    :data:`P_REFINE_SPHERES`) is split at its midpoint, drawn exactly from the bridge law
    N((x_a + x_b)/2, (h/4) a), down to :data:`REFINE_DEPTH` levels; on the other pieces each
    crossing is drawn with its half-plane probability (module docstring). Splitting keeps the law
    of the path and shrinks the curvature error of the tangent planes (a factor ~2 per level).
    With a World the collisions are those of ``world_collision.piece_hit_bound`` (the true shapes
    inflated by the footprint, the skip test through the last sample xr of footprint-reduced
    clearance ``cref``, s2w the largest eigenvalue of a); its bound enters the refinement like an
    obstacle's and a drawn hit ends the piece (object −3, time: the piece's end).

    Speed (benchmarks/bench_sampled_world.py): the events were a kernel of their own, whose call
    increfed and decrefed each of its ~25 array arguments once per period (a third of the time of
    a BARN run); a call with more than 30 arguments cannot be inlined (CPython passes them as
    ``*args``), so they are written out here. The active centre C_i and the pieces' end points
    (pa, pb) are arrays of their own, copied, not views (a view costs a reference-count pair per
    use), and the outer-sphere and ε-ball probabilities of a piece are computed once, for the
    refinement test and the leaf's draw."""
    n = x0.shape[0]
    D = C.shape[0]
    m = sig.shape[1]
    st = np.empty(4, dtype=np.uint64)
    seed_state(seed, path, st)
    x = x0.copy()
    x1 = np.empty(n)
    u = np.empty(n)
    bv = np.empty(n)
    z = np.empty(m)
    U = u.reshape((1, n))
    Xr = x.reshape((1, n))
    i = 0
    t = 0.0
    k = 0
    en = 0.0
    e_entry = 0.0
    led = 0.0
    vis = 0.0
    peak = 0.0
    mc = math.inf
    prev_code = 0
    ns = 0
    h = dt / sub
    sq = math.sqrt(h)
    result = TIMEOUT
    tend = t_max
    gt = math.nan
    cobj = -2
    nrs = 0
    nre = 0
    is_lost = False
    crossed = False
    first_cross = -1
    touches = 0
    unc = False
    K = int(math.ceil(t_max / dt - 1e-9))
    sa = np.empty((_STACK, n))
    sb = np.empty((_STACK, n))
    sh = np.empty(_STACK)
    st0 = np.empty(_STACK)
    sdp = np.empty(_STACK, dtype=np.int64)
    ev = np.empty(5)
    zb = np.empty(m)
    n3 = n == 3
    xr = np.zeros(n)
    cref = 0.0
    go = math.inf
    gw = math.inf
    # the active centre C[i] and the pieces' end points of _events, held in arrays of their own
    # (a view C[i] per use costs an atomic reference-count pair)
    ci = np.empty(n)
    for q in range(n):
        ci[q] = C[0, q]
    pa = np.empty(n)
    pb = np.empty(n)
    while True:
        # ---- the sample at t_k: switching, goal
        done = False
        while True:
            r = _dist(x, ci)
            if r <= E[i]:
                if i == D - 1:
                    done = True
                    break
                seg_dom[ns] = i
                seg_t[ns] = t
                for q in range(n):
                    seg_x[ns, q] = x[q]
                seg_exit[ns] = 0
                seg_en[ns] = en - e_entry
                e_entry = en
                ns += 1
                i += 1
                for q in range(n):
                    ci[q] = C[i, q]
                continue
            break
        if done:
            result = GOAL
            tend = t
            break
        if k >= K:
            break
        # ---- the command
        if mode == DESIGN:
            # the design's law, q-aware (an all-zero table row: the q = 0 law, bit for bit)
            code = cmd.sampled_control_row_q(
                Xr, 0, ci, E[i], R[i], law[i, n + 2], law[i, n + 3], law[i, n + 4], qtab, i, U
            )
            if code == 1:
                nrs += 1
                if prev_code == 0:
                    nre += 1
                    # the per-visit escape bound from the entry sample (sampled_design
                    # .visit_escape_bound): e^(−λ_i (R_i + w − r)), 1 beyond the ball or for λ = 0
                    gap = R[i] + shell - r
                    vis += math.exp(-lam[i] * gap) if (gap > 0.0 and lam[i] > 0.0) else 1.0
                if r > R[i] + shell:
                    is_lost = True
            prev_code = code
        else:
            if r >= R[i]:
                result = OUTER
                tend = t
                break
            ep.control_row(Xr, 0, ci, E[i], R[i], s2, int(law[i, n + 3]), law[i, n + 4], U)
            if u_max_naive > 0.0:
                cmd.saturate_row(U, 0, u_max_naive)
        uu = 0.0
        for q in range(n):
            uu += u[q] * u[q]
        un = math.sqrt(uu)
        peak = max(peak, un)
        # ---- bookkeeping at the sample: clearance, ledger
        cl = math.inf
        if use_world:  # the World's gaps less the footprint; the sample is the skip reference
            go, gw = world_gaps3(
                n3, x[0], x[1], x[2] if n3 else 0.0, wk, wst, wP, wall, wsk, wsP, glo, gh, gdims,
                cst, cit, wgrid, wfp,
            )  # fmt: skip
            cl = min(go, gw)
            if go < cover_obs or gw < cover_ws:
                unc = True
            cref = cl
            for q in range(n):
                xr[q] = x[q]
        for j in range(obs_c.shape[0]):
            gj = _dist(x, obs_c[j]) - obs_r[j]
            cl = min(cl, gj)
            if gj < cover_obs:
                unc = True
        if ws_r > 0.0:
            gw = ws_r - _dist(x, ws_c)
            cl = min(cl, gw)
            if gw < cover_ws:
                unc = True
        mc = min(mc, cl)
        bn = 0.0
        if has_drift:
            for q in range(n):
                bq = bc[q]
                for p in range(n):
                    bq += A[q, p] * x[p]
                bn += (bq + u[q]) ** 2
            bn = math.sqrt(bn)
        else:
            for q in range(n):
                bn += (bc[q] + u[q]) ** 2
            bn = math.sqrt(bn)
        if use_world:
            led += world_sample_risk(go, gw, J_w, bn, s2, dt, n)
        else:
            led += sd.sample_risk_kernel(x, obs_c, obs_r, ws_c, ws_r, bn, s2, dt)
        # ---- the period: `sub` exact Gaussian pieces with the command held
        ended = False
        for _ in range(sub):
            for q in range(n):
                bq = bc[q]
                if has_drift:
                    for p in range(n):
                        bq += A[q, p] * x[p]
                bv[q] = bq
            for p in range(m):
                z[p] = normal(st)
            for q in range(n):
                w = 0.0
                for p in range(m):
                    w += sig[q, p] * z[p]
                x1[q] = x[q] + (bv[q] + u[q]) * h + w * sq
            # ---- events of the continuous path over the piece (the docstring's "Events"):
            # bridge tests, refined near the spheres
            ei = E[i]
            Ri = R[i]
            ev[0] = math.inf
            ev[1] = -2.0
            ev[2] = 0.0
            ev[3] = 0.0
            ev[4] = math.nan
            for q in range(n):
                sa[0, q] = x[q]
                sb[0, q] = x1[q]
            sh[0] = h
            st0[0] = 0.0
            sdp[0] = 0
            top = 1
            J = obs_c.shape[0]
            while top > 0:
                top -= 1
                for q in range(n):
                    pa[q] = sa[top, q]
                    pb[q] = sb[top, q]
                hp = sh[top]
                tp = st0[top]
                dp = sdp[top]
                pmax = 0.0
                for j in range(J):
                    P, th = ball_hit_event(pa, pb, obs_c[j], obs_r[j], a, iso, s2, hp)
                    if not (
                        certain_hit(pa, obs_c[j], obs_r[j]) or certain_hit(pb, obs_c[j], obs_r[j])
                    ):
                        pmax = max(pmax, P)
                if ws_r > 0.0:
                    P, th = ball_exit_event(pa, pb, ws_c, ws_r, a, iso, s2, hp)
                    if P < 1.0:
                        pmax = max(pmax, P)
                pw = 0.0
                if use_world:
                    pw = piece_hit_bound(
                        pa, pb, s2w * hp, xr, cref, wk, wst, wP, wsk, wsP, werr, wfaces, wsmode,
                        wball, wlogm, wfp,
                    )  # fmt: skip
                    if pw < 1.0:
                        pmax = max(pmax, pw)
                inside = _dist(pa, ci) < Ri
                psph = 0.0
                p_out = 0.0
                if inside:
                    p_out, th = ball_exit_event(pa, pb, ci, Ri, a, iso, s2, hp)
                    if p_out < 1.0:
                        psph = max(psph, p_out)
                p_eps, th_eps = ball_hit_event(pa, pb, ci, ei, a, iso, s2, hp)
                if not (certain_hit(pa, ci, ei) or certain_hit(pb, ci, ei)):
                    psph = max(psph, p_eps)
                if (pmax > P_REFINE or psph > P_REFINE_SPHERES) and dp < REFINE_DEPTH:
                    # split at a bridge midpoint xm: the right piece (xm, pb) goes to slot
                    # `top`, the left one (pa, xm) to `top + 1`, which is popped first
                    sqm = math.sqrt(0.25 * hp)
                    for p in range(m):
                        zb[p] = normal(st)
                    for q in range(n):
                        w = 0.0
                        for p in range(m):
                            w += sig[q, p] * zb[p]
                        sb[top + 1, q] = 0.5 * (pa[q] + pb[q]) + w * sqm
                    for q in range(n):
                        sa[top + 1, q] = sa[top, q]
                        sa[top, q] = sb[top + 1, q]
                    sh[top] = 0.5 * hp
                    sh[top + 1] = 0.5 * hp
                    st0[top] = tp + 0.5 * hp
                    st0[top + 1] = tp
                    sdp[top] = dp + 1
                    sdp[top + 1] = dp + 1
                    top += 2
                    continue
                # a leaf: draw the crossings
                th_c = 2.0
                for j in range(J):
                    P, th = ball_hit_event(pa, pb, obs_c[j], obs_r[j], a, iso, s2, hp)
                    if P >= 1.0 or (P > 0.0 and uniform(st) < P):
                        if th < th_c:
                            th_c = th
                            ev[1] = j
                if ws_r > 0.0:
                    P, th = ball_exit_event(pa, pb, ws_c, ws_r, a, iso, s2, hp)
                    if P >= 1.0 or (P > 0.0 and uniform(st) < P):
                        if th < th_c:
                            th_c = th
                            ev[1] = -1.0
                if use_world and (pw >= 1.0 or (pw > 0.0 and uniform(st) < pw)):
                    if th_c > 1.0:
                        th_c = 1.0
                        ev[1] = -3.0
                if inside:
                    if p_out >= 1.0 or (p_out > 0.0 and uniform(st) < p_out):
                        ev[2] = 1.0
                if p_eps >= 1.0 or (p_eps > 0.0 and uniform(st) < p_eps):
                    if ev[3] == 0.0:
                        ev[4] = tp + th_eps * hp
                    ev[3] = 1.0
                if th_c <= 1.0:
                    ev[0] = tp + th_c * hp
                    break
            if ev[2] != 0.0:
                if not crossed:
                    first_cross = i
                crossed = True
            if ev[3] != 0.0:
                touches += 1
                if i == D - 1 and gt != gt:
                    gt = t + ev[4]
            if ev[0] <= h:
                result = COLLISION
                cobj = int(ev[1])
                tend = t + ev[0]
                en += 0.5 * _quad(u, ainv, iso, s2) * ev[0]
                ended = True
                break
            en += 0.5 * _quad(u, ainv, iso, s2) * h
            for q in range(n):
                x[q] = x1[q]
            t += h
        if ended:
            break
        k += 1
        t = k * dt
    term[0] = result
    t_end[0] = tend
    energy[0] = en
    n_samples[0] = k + (1 if result == GOAL else 0)
    rec_samples[0] = nrs
    rec_episodes[0] = nre
    lost[0] = is_lost
    outer_crossed[0] = crossed
    outer_first[0] = first_cross
    ledger[0] = led
    visit_led[0] = vis
    u_peak[0] = peak
    min_clear[0] = mc
    eps_touch[0] = touches
    goal_touch[0] = gt
    coll_obj[0] = cobj if result == COLLISION else -2
    uncovered[0] = unc
    # the last segment: goal (inner), outer, timeout or collision
    seg_dom[ns] = i
    seg_t[ns] = tend
    for q in range(n):
        seg_x[ns, q] = x[q]
    seg_exit[ns] = (
        0 if result == GOAL else (1 if result == OUTER else (2 if result == TIMEOUT else 3))
    )
    seg_en[ns] = en - e_entry
    nseg[0] = ns + 1


@kernel(inline=True)
def world_sample_risk(go, gw, J, v, s2, dt, n):
    """The per-period bound at a sample of a World: J · halfspace_passage(gap_O) +
    ball_exit(gap_W), at most 1. Every obstacle j is convex with φ_j(x) ≥ gap_O (the obstacle
    part of the clearance, less the footprint), so its term of ``sample_risk_kernel``,
    halfspace_passage(φ_j), is at most halfspace_passage(gap_O) (decreasing in the distance):
    the sum over the J obstacles is at most J times it (an upper bound of the ball scenes' ledger
    term, the same proof, docs/sampled_data.md §5). The workspace term is the Doob bound of the
    distance to its boundary, valid for any workspace shape."""
    p = 0.0
    if J > 0.0:
        p += J * sd.halfspace_passage_kernel(go, v, s2, dt)
    if gw < math.inf:
        p += sd.ball_exit_kernel(gw, v, s2, dt, n)
    return min(1.0, p)


@kernel(inline=True)
def _quad(u, ainv, iso, s2):
    """uᵀ a⁻¹ u."""
    n = u.shape[0]
    if iso:
        s = 0.0
        for k in range(n):
            s += u[k] * u[k]
        return s / s2
    s = 0.0
    for k in range(n):
        for m in range(n):
            s += u[k] * ainv[k, m] * u[m]
    return s


@kernel(parallel=True)
def _run_batch(
    first, P, seed, mode, x0, C, E, R, law, shell, s2, iso, sig, a, ainv, A, bc, has_drift, dt, sub,
    t_max, obs_c, obs_r, ws_c, ws_r, u_max_naive, cover_obs, cover_ws, lam,
    term, t_end, energy, n_samples, rec_samples, rec_episodes, lost, outer_crossed, outer_first,
    ledger, u_peak, min_clear, eps_touch, goal_touch, coll_obj, uncovered, nseg, seg_dom, seg_t, seg_x,
    seg_exit, seg_en, visit_led, use_world, J_w, s2w, wk, wst, wP, wall, wsk, wsP, glo, gh, gdims,
    cst, cit, wgrid, werr, wfaces, wsmode, wball, wlogm, wfp, qtab,
):  # fmt: skip
    for p in prange(P):
        _run_path(
            np.uint64(first + p), seed, mode, x0, C, E, R, law, shell, s2, iso, sig, a, ainv, A, bc,
            has_drift, dt, sub, t_max, obs_c, obs_r, ws_c, ws_r, u_max_naive, cover_obs, cover_ws, lam,
            term[p:p + 1], t_end[p:p + 1], energy[p:p + 1], n_samples[p:p + 1],
            rec_samples[p:p + 1], rec_episodes[p:p + 1], lost[p:p + 1], outer_crossed[p:p + 1],
            outer_first[p:p + 1], ledger[p:p + 1], u_peak[p:p + 1], min_clear[p:p + 1],
            eps_touch[p:p + 1], goal_touch[p:p + 1], coll_obj[p:p + 1], uncovered[p:p + 1], nseg[p:p + 1], seg_dom[p],
            seg_t[p], seg_x[p], seg_exit[p], seg_en[p], visit_led[p:p + 1], use_world, J_w, s2w,
            wk, wst, wP, wall, wsk, wsP, glo, gh, gdims, cst, cit, wgrid, werr, wfaces, wsmode,
            wball, wlogm, wfp, qtab,
        )  # fmt: skip


@dataclass
class SampledBatchResult(PathEnds):
    """Records of ``n_paths`` sampled-data runs (module docstring). Per path: ``termination``
    (index into ``TERMINATIONS``), ``t_end`` (arrival: the sample time in the goal ball),
    ``energy``, ``n_samples``, ``recovery_samples`` (samples in a recovery shell),
    ``recovery_episodes`` (entries into a shell), ``lost`` (a sample outside the recovery ball),
    ``outer_crossed`` (the continuous path crossed an active outer sphere), ``ledger``
    (Σ per-period risk bounds), ``visit_ledger`` (Σ over the run's entries into a recovery shell
    of the per-visit escape bound e^(−λ_i (R_i + w − r_entry)), 1 for an entry beyond the ball:
    its mean bounds P(lost), docs/sampled_data.md §6; 1 per entry without ``shell_rate``),
    ``u_peak`` (largest ‖u_k‖), ``min_clearance`` (at the samples),
    ``eps_touches`` (periods whose path touched the active ε-ball), ``goal_touch`` (first entry of
    the continuous path into the goal ball while the goal domain was active; NaN if none),
    ``collision_object`` (obstacle index, −1 workspace, −2 none); per segment (P, S): the domain,
    exit time and state, exit code (0 inner, 1 outer, 2 timeout, 3 collision), energy
    (``seg_energy``); the domains (``centers``, ``R``, ``eps``) and the start ``x0``."""

    mode: str
    rate_hz: float
    seed: int
    first_path: int
    termination: np.ndarray
    t_end: np.ndarray
    energy: np.ndarray
    n_samples: np.ndarray
    recovery_samples: np.ndarray
    recovery_episodes: np.ndarray
    lost: np.ndarray
    outer_crossed: np.ndarray
    outer_first: np.ndarray
    ledger: np.ndarray
    u_peak: np.ndarray
    min_clearance: np.ndarray
    eps_touches: np.ndarray
    goal_touch: np.ndarray
    collision_object: np.ndarray
    uncovered: np.ndarray
    n_segments: np.ndarray
    seg_domain: np.ndarray
    seg_t_exit: np.ndarray
    seg_x_exit: np.ndarray
    seg_exit: np.ndarray
    seg_energy: np.ndarray
    visit_ledger: np.ndarray
    centers: np.ndarray
    R: np.ndarray
    eps: np.ndarray
    x0: np.ndarray
    wall_seconds: float = math.nan
    meta: dict = field(default_factory=dict)

    @property
    def collision(self) -> np.ndarray:
        return self.termination == COLLISION

    def markov_string(self, i: int) -> MarkovString:
        """Path ``i`` (0-based row) as a :class:`~srhc_drake.core.markov.MarkovString`, the record
        ``srhc_drake.planning.verdicts.check_run(..., sampled=True)`` checks: one segment per domain visited
        (entry = the previous switch sample, the start for the first; exit = the switch sample,
        in the closed ε-ball, or the end of the run: ``timeout``, ``outer`` (naive law) or
        ``collision`` at the crossing time), its energy; ``r_max`` is not recorded (NaN: the
        path between samples is not stored) and ``min_clearance`` neither; ``collision_free`` is
        the engine's verdict from its bridge crossing tests (termination ``collision``: the path
        hit an obstacle or left the workspace)."""
        i = self._check_row(i)
        names = (*EXITS, RUN_ENDS[TERM_COLLISION])
        segs, t, x = [], 0.0, self.x0
        for s in range(int(self.n_segments[i])):
            segs.append(self._segment(i, s, t, x, names))
            t, x = segs[-1].t_exit, segs[-1].x_exit
        return MarkovString(
            segments=segs,
            termination=TERMINATIONS[int(self.termination[i])],
            recoveries=int(self.recovery_episodes[i]),
            collision_free=not bool(self.collision[i]),
        )


def simulate_sampled(
    domains: Sequence[Domain],
    x0: npt.ArrayLike,
    *,
    rate_hz: float,
    n_paths: int,
    seed: int = 0,
    mode: str = "design",
    law: npt.ArrayLike | None = None,
    shell: float = 0.0,
    s: float | None = None,
    sigma: npt.ArrayLike | None = None,
    drift: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    substeps: int = 1,
    t_max: float = 20.0,
    obstacles: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    workspace: tuple[npt.ArrayLike, float] | None = None,
    variant: str = "exact",
    u_max: float | None = None,
    cover: tuple[float, float] = (0.0, 0.0),
    first_path: int = 0,
    shell_rate: npt.ArrayLike | None = None,
    world: World | None = None,
    footprint: float = 0.0,
    law_tables: npt.ArrayLike | None = None,
) -> SampledBatchResult:
    """Simulate ``n_paths`` sampled-data runs over ``domains`` from ``x0`` at ``rate_hz``.

    mode ``design``: ``law`` is ``SampledDesign.law_params`` (per domain (c, ε, R, s², M, u_max,
    R + w)), ``shell`` its w, ``shell_rate`` its λ_i (``SampledDesign.shell_rate``, for the
    ``visit_ledger``) and ``law_tables`` its time-penalised law tables (``SampledDesign.tables``,
    one row per domain, a World design's too; None: q = 0). mode ``naive``: the continuous law ``variant`` (exact | paper |
    bounded with the M column of ``law`` when given) held, optionally saturated at ``u_max``.
    σ = s·I or ``sigma`` (n × m); ``drift`` = (A, c) for b = A x + c (``substeps`` pieces per period
    when A ≠ 0); ``obstacles`` = (centers, radii) and ``workspace`` = (center, radius) define the
    collisions (the real scene, not the inflated one the design planned in).

    ``world`` (a :class:`~srhc_drake.world.World` or a map world; instead of ``obstacles`` and
    ``workspace``): the collisions are those of the continuous path with its true shapes inflated
    by the ``footprint`` radius (the conservative bridge bound of
    :mod:`srhc_drake.engine.world_collision`, the continuous engine's), the clearance, the cover
    test and the ledger those of the World less the footprint (:func:`world_sample_risk`);
    ``collision_object`` is −3 for a World collision.
    """
    from srhc_drake.engine.arguments import (
        clearance_arrays,
        domains_arrays,
        drift_arrays,
        noise_matrix,
        seed_value,
        vector,
    )

    C, R, E = domains_arrays(domains)
    D, n = C.shape
    x0 = vector("x0", x0, n)
    from srhc_drake.core import limits as L

    t_max = positive("t_max", t_max)
    rate_hz = L.check_rate("rate_hz", rate_hz, t_max)
    n_paths = integer("n_paths", n_paths)
    substeps = integer("substeps", substeps)
    if mode not in MODES:
        raise InputError("mode", f"must be one of {sorted(MODES)}, got {mode!r}")
    seed_value(seed)
    integer("first_path", first_path, minimum=0)
    sig = np.ascontiguousarray(noise_matrix(s, sigma, n))
    a = sig @ sig.T
    s2 = float(a[0, 0])
    iso = bool(np.allclose(a, s2 * np.eye(n), rtol=1e-12, atol=1e-14))
    ainv = np.linalg.inv(a)
    A, bc, _ = drift_arrays(drift, n)
    has_drift = bool(np.any(A))  # b = A x + c; a constant c needs no substeps
    code = MODES[mode]
    law = _law_rows(code, law, variant, D, n, iso)
    oc, orad, wc, wr, _ = clearance_arrays(obstacles, workspace, n)
    wa, J_w = _world_arrays(world, obstacles, workspace, footprint, n)
    s2w = float(np.max(np.linalg.eigvalsh(a)))
    qtab, lam = _tables_and_rates(code, law_tables, shell_rate, D)
    dt = 1.0 / rate_hz
    P = n_paths
    out = _sampled_outputs(P, D + 1, n)
    t0 = time.perf_counter()
    # the paths in slices of at most limits.SLICE_PERIODS periods of work per kernel call: Python
    # sees a SIGINT / SIGTERM only between calls (issue 25, item 7); path p depends only on
    # (seed, first_path + p), so the slices give the same records bit for bit
    from srhc_drake.core.slices import path_slices

    per_path = float(t_max) * rate_hz * max(1, int(substeps))
    arrays = list(out.values())
    for lo, hi in path_slices(P, per_path, L.SLICE_PERIODS, numba.get_num_threads()):
        _run_batch(
            np.int64(first_path + lo), np.int64(hi - lo), np.uint64(seed), np.int64(code), x0, C, E,
            R, law, float(shell), s2, iso, sig, a, ainv, A, bc, has_drift, dt, np.int64(substeps),
            t_max, oc, orad, wc, float(wr), float(u_max or 0.0), float(cover[0]), float(cover[1]),
            lam, *[v[lo:hi] for v in arrays], world is not None, J_w, s2w, *wa.args(), qtab,
        )  # fmt: skip
    wall = time.perf_counter() - t0
    meta = {"threads": numba.get_num_threads(), "substeps": substeps, "t_max": t_max}
    return _sampled_result(mode, rate_hz, seed, first_path, out, C, R, E, x0, wall, meta)


def _law_rows(
    code: int, law: npt.ArrayLike | None, variant: str, D: int, n: int, iso: bool
) -> np.ndarray:
    """The kernel's per-domain law rows (D, n + 6): the design's ``law`` (``SampledDesign.
    law_params``) in mode ``design``; in mode ``naive`` zeros with the continuous law's code and M
    (the bounded law's M from the M column of ``law`` when given). InputError on a missing or
    misshapen design law, or a noise with σσᵀ ≠ s²·I."""
    if code == DESIGN:
        if law is None:
            raise InputError("law", "the design mode needs SampledDesign.law_params")
        law = np.ascontiguousarray(np.asarray(law, float))
        if law.shape != (D, n + 6):
            raise InputError("law", f"must have shape ({D}, {n + 6}), got {law.shape}")
        if not iso:
            raise InputError("sigma", "the design's bounded law needs σσᵀ = s²·I")
        return law
    # bounded: M from the law's M column when given (else check_variant asks for M)
    bounded = variant == "bounded" and law is not None
    M_law = float(np.asarray(law, float)[0, n + 3]) if bounded else None
    vcode, Mv = ep.check_variant(variant, M_law)
    rows = np.zeros((D, n + 6))
    rows[:, n + 3] = vcode
    rows[:, n + 4] = Mv
    if not iso:
        raise InputError("sigma", f"the {variant!r} law needs σσᵀ = s²·I")
    return rows


def _world_arrays(
    world: World | None,
    obstacles: tuple[npt.ArrayLike, npt.ArrayLike] | None,
    workspace: tuple[npt.ArrayLike, float] | None,
    footprint: float,
    n: int,
) -> tuple[Any, float]:
    """``(arrays, J)``: the World collision arrays of ``world`` inflated by ``footprint``
    (:mod:`srhc_drake.engine.world_collision`) and its number of obstacles, or the ball path's
    placeholders and 0 when ``world`` is None. InputError on a world given with obstacles or a
    workspace, a negative footprint, a footprint without a world, or a world of another
    dimension."""
    from srhc_drake.engine.world_collision import no_world_arrays, world_arrays

    if world is None:
        if footprint:
            raise InputError("footprint", "needs a world (the ball path has no footprint)")
        return no_world_arrays(), 0.0
    if obstacles is not None or workspace is not None:
        raise InputError("world", "give either a world or obstacles/workspace, not both")
    fp = float(footprint)
    if not (math.isfinite(fp) and fp >= 0.0):
        raise InputError("footprint", f"must be a number >= 0, got {footprint!r}")
    wa = world_arrays(world, fp)
    if wa.world.dim != n:
        raise InputError("world", f"is {wa.world.dim}-D, the domains are {n}-D")
    return wa, float(len(wa.world.obstacles))


def _tables_and_rates(
    code: int, law_tables: npt.ArrayLike | None, shell_rate: npt.ArrayLike | None, D: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(qtab, λ)``: the design's time-penalised law tables (one row per domain; a zero column
    when None) and its shell rates λ_i (zeros when None), checked."""
    qtab = np.zeros((D, 1)) if law_tables is None else np.ascontiguousarray(law_tables, float)
    if qtab.ndim != 2 or qtab.shape[0] != D or not np.all(np.isfinite(qtab)):
        raise InputError("law_tables", f"must be a finite array with {D} rows (one per domain)")
    if code != DESIGN and np.any(qtab):
        raise InputError("law_tables", "the naive mode runs the continuous law without tables")
    lam = np.zeros(D) if shell_rate is None else np.ascontiguousarray(shell_rate, dtype=float)
    if lam.shape != (D,) or not np.all(np.isfinite(lam)) or np.any(lam < 0):
        raise InputError("shell_rate", f"must be {D} finite numbers ≥ 0 (one λ per domain)")
    return qtab, lam


def _sampled_outputs(P: int, S: int, n: int) -> dict[str, np.ndarray]:
    """The kernel's output arrays for ``P`` paths of at most ``S`` segments in R^n, in the order
    :func:`_run_batch` takes them (unwritten segment entries NaN / −1)."""
    return dict(
        term=np.empty(P, np.int8),
        t_end=np.empty(P),
        energy=np.empty(P),
        n_samples=np.empty(P, np.int64),
        rec_samples=np.empty(P, np.int64),
        rec_episodes=np.empty(P, np.int64),
        lost=np.empty(P, np.bool_),
        outer_crossed=np.empty(P, np.bool_),
        outer_first=np.empty(P, np.int32),
        ledger=np.empty(P),
        u_peak=np.empty(P),
        min_clear=np.empty(P),
        eps_touch=np.empty(P, np.int64),
        goal_touch=np.empty(P),
        coll_obj=np.empty(P, np.int32),
        uncovered=np.empty(P, np.bool_),
        nseg=np.empty(P, np.int32),
        seg_dom=np.full((P, S), -1, np.int32),
        seg_t=np.full((P, S), np.nan),
        seg_x=np.full((P, S, n), np.nan),
        seg_exit=np.full((P, S), -1, np.int8),
        seg_en=np.full((P, S), np.nan),
        visit_led=np.zeros(P),
    )


def _sampled_result(
    mode: str,
    rate_hz: float,
    seed: int,
    first_path: int,
    out: dict[str, np.ndarray],
    C: np.ndarray,
    R: np.ndarray,
    E: np.ndarray,
    x0: np.ndarray,
    wall: float,
    meta: dict[str, Any],
) -> SampledBatchResult:
    """The :class:`SampledBatchResult` of the kernel's output arrays ``out``
    (:func:`_sampled_outputs`) over the domains (C, R, E) from ``x0``."""
    return SampledBatchResult(
        mode=mode,
        rate_hz=rate_hz,
        seed=int(seed),
        first_path=int(first_path),
        termination=out["term"],
        t_end=out["t_end"],
        energy=out["energy"],
        n_samples=out["n_samples"],
        recovery_samples=out["rec_samples"],
        recovery_episodes=out["rec_episodes"],
        lost=out["lost"],
        outer_crossed=out["outer_crossed"],
        outer_first=out["outer_first"],
        ledger=out["ledger"],
        u_peak=out["u_peak"],
        min_clearance=out["min_clear"],
        eps_touches=out["eps_touch"],
        goal_touch=out["goal_touch"],
        collision_object=out["coll_obj"],
        uncovered=out["uncovered"],
        n_segments=out["nseg"],
        seg_domain=out["seg_dom"],
        seg_t_exit=out["seg_t"],
        seg_x_exit=out["seg_x"],
        seg_exit=out["seg_exit"],
        seg_energy=out["seg_en"],
        visit_ledger=out["visit_led"],
        centers=C,
        R=R,
        eps=E,
        x0=x0,
        wall_seconds=wall,
        meta=meta,
    )


def simulate_design(
    scenario: Scenario,
    design: SampledDesign,
    n_paths: int,
    seed: int,
    *,
    mode: str = "design",
    plan: Plan | None = None,
    **kw: Any,
) -> SampledBatchResult:
    """:func:`simulate_sampled` with the scenario's start, σ, drift and real obstacles/workspace.

    mode ``design`` runs ``design`` (its plan, law and shell, t_max); mode ``naive`` runs the
    continuous exact law over ``plan`` (the continuous-time plan) at the design's rate, no bound.
    """
    opts = _scenario_options(scenario, design.rate_hz, design.t_max)
    if mode == "design":
        opts.update(
            law=design.law_params,
            shell=design.shell,
            cover=(design.buffer, design.buffer_workspace),
            shell_rate=design.shell_rate or None,
            law_tables=design.law_tables,
        )
        doms = design.plan.domains
    else:
        if plan is None:
            raise InputError("plan", "the naive mode needs the continuous-time plan")
        doms = plan.domains
    opts.update(kw)
    return simulate_sampled(
        doms, scenario.start_array, n_paths=n_paths, seed=seed, mode=mode, **opts
    )


def simulate_naive(
    scenario: Scenario,
    plan: Plan,
    n_paths: int,
    seed: int,
    *,
    rate_hz: float,
    t_max: float | None = None,
    **kw: Any,
) -> SampledBatchResult:
    """The naive mode of :func:`simulate_design` without a design: the continuous-time law over
    ``plan`` held for 1/``rate_hz`` per sample, no input bound, up to ``t_max`` (default the
    scenario's ``simulation.t_max``)."""
    T = float(scenario.simulation.t_max if t_max is None else t_max)
    opts = _scenario_options(scenario, float(rate_hz), T)
    opts.update(kw)
    return simulate_sampled(
        plan.domains, scenario.start_array, n_paths=n_paths, seed=seed, mode="naive", **opts
    )


def _scenario_options(scenario: Scenario, rate_hz: float, t_max: float) -> dict[str, Any]:
    """The options of :func:`simulate_sampled` that the scenario fixes (σ, drift, obstacles,
    workspace) with the rate and the time limit. A world scenario (shapes, scene file, map):
    ``world`` = its true world (``scenario_world``, grown by its own ``world.pad``), so the
    collisions are those of the true shapes, never of its (empty) derived ball world."""
    from srhc_drake.scenario.world_settings import has_world, scenario_world

    opts: dict[str, Any] = dict(
        rate_hz=rate_hz,
        sigma=scenario.sigma_matrix(),
        drift=(scenario.drift_matrix(), scenario.drift_offset()) if scenario.has_drift() else None,
        t_max=t_max,
    )
    if has_world(scenario):
        opts["world"] = scenario_world(scenario)
    else:
        opts["obstacles"] = (scenario.obstacle_centers, scenario.obstacle_radii)
        opts["workspace"] = (scenario.workspace_center, scenario.workspace.radius)
    return opts
