"""Rare-event estimation of P(collision) of the sampled-data design (issue 24, item 2).

The chain
---------
The same chain as the design mode of :mod:`srhc_drake.engine.sampled` (zero drift, σ = s·I, as the
design requires): at each sample t_k = kΔ the switching rule, then the held command
u_k = ``srhc_drake.sampled.commands.sampled_control_row`` (bounded law inside the outer ball, the
pull u_max beyond it), the exact Gaussian period X_{k+1} = X_k + u_k Δ + s ΔW_k, and between the two
samples the engine's Brownian-bridge collision test: the period is refined at bridge midpoints
(drawn from the bridge law N((x_a + x_b)/2, s² h/4)) by the engine's own rule (:data:`P_REFINE`,
:data:`P_REFINE_SPHERES`, :data:`REFINE_DEPTH`) and on each leaf the obstacles and the workspace
boundary are crossed independently with their half-plane probabilities P_j (the engine's
``ball_hit_event`` / ``ball_exit_event``). Given the skeleton (the samples and the midpoints) a period is
therefore collision-free with probability

    σ_k = Π_leaves Π_j (1 − P_j)                                   (1)

(0 when a chord meets an obstacle or ends outside the workspace), exactly the probability with
which the plain engine lets the run go on.

Conditioning (a Rao–Blackwellisation)
-------------------------------------
Instead of drawing the crossings, a path keeps its survival S_k = Π_{j<k} σ_j and goes on: with
the skeleton's law unchanged, P(collision in period k) = E[S_k (1 − σ_k)] and
P(collision) = E[Σ_k S_k (1 − σ_k)]. A path stops only when S = 0, at the goal or at K = ⌈t_max/Δ⌉.

Splitting the run by domain visits
----------------------------------
Let τ_i be the sample at which domain i becomes active (the entry of domain i, the start for the
first) and q_i(y, k) = P(collision while domain i is active | domain i entered at y at sample k).
The events "collision while domain i is active" are disjoint, so

    P(collision) = Σ_i E[S_{τ_i} 1{domain i entered} q_i(X_{τ_i}, τ_i)].   (2)

Each path runs the *untilted* chain (1) (the main path; its own collision terms are not counted)
and, at every domain entry, one independent *branch* from (X_{τ_i}, τ_i) that runs domain i under
a tilted law until the active domain changes, the goal, K, or S_b = 0. With W_{k+1} the
likelihood ratio of the target to the tilted law up to the end of period k of the branch and
S_b its own survival, B_i = Σ_k W_{k+1} S_b,k (1 − σ_k) is conditionally unbiased for q_i, and
the per-path value V = Σ_i S_{τ_i} B_i is unbiased for P(collision) of the engine's chain (2):
the same probability that plain Monte Carlo of ``simulate_design`` estimates, with no
discretisation difference between the two.

The tilt and its Girsanov weight
--------------------------------
In a branch the held command is shifted by θ_k, a function of the sample: with n the unit vector
from X_k toward the nearest point of the nearest obstacle (or radially outward, when the
workspace boundary is nearer) and u_n = u_k·n the command's component toward it,

    θ_k = (2κ · max(−u_n, 0) + a_min) · n,

so that a command that pushes away from the nearest obstacle at the speed μ = −u_n is turned
toward it at (2κ − 1)μ + a_min (κ = 1 reverses it: the exponential change of measure that is
optimal for a Brownian motion with constant drift −μ to reach a level, whose weight at the hit is
the constant e^(−2μL/s²); κ = ½ cancels it), plus the constant push a_min toward it. The period's increment is exactly Gaussian under both
laws: target N(u_k Δ, s²Δ I), tilted N((u_k + θ_k)Δ, s²Δ I). At the simulated end point,
ξ = X_{k+1} − X_k − (u_k + θ_k)Δ = s√Δ z the simulated noise, the density ratio is

    log w_k = −[‖ξ + θ_k Δ‖² − ‖ξ‖²]/(2 s² Δ) = −θ_k·ξ/s² − ‖θ_k‖² Δ/(2 s²)

(the discrete Girsanov weight), W_{k+1} = Π_{j ≤ k} w_j. The bridge between the two samples and
its midpoints have the same law under both (a Brownian bridge does not depend on the drift), so
σ_k (1) is the same function of the skeleton under both, and the tilt needs no correction
inside the period. θ_k is computed from the sample only (adapted), so E_Q[W_τ] = 1 for the
branch's end τ ≤ K (tested). κ = a_min = 0 gives the conditioned plain estimator (W = 1).

Random numbers: main path p uses the stream (seed, p(D + 1) + D), its branch of domain i the
stream (seed, p(D + 1) + i) of :mod:`srhc_drake.core.rng` (D domains).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from numba import prange

from srhc_drake.core.checks import finite, integer, positive
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import dist as _dist
from srhc_drake.core.jit import kernel
from srhc_drake.core.rng import normal, seed_state
from srhc_drake.engine.sampled import (
    P_REFINE,
    P_REFINE_SPHERES,
    REFINE_DEPTH,
    ball_exit_event,
    ball_hit_event,
    certain_hit,
)
from srhc_drake.sampled import commands as cmd
from srhc_drake.sampled import design as sd

if TYPE_CHECKING:
    from srhc_drake.core.geometry import Domain
    from srhc_drake.scenario.model import Scenario

__all__ = ["RareSample", "sample_design_risk", "sample_sampled_risk"]

_STACK = REFINE_DEPTH + 2


@kernel(propagate=True)
def _period_survival(
    x, x1, h, st, ci, ei, Ri, obs_c, obs_r, ws_c, ws_r, a, s2, s, sa, sb, sh, sdp, zb
):
    """σ of (1): the probability that the bridge from x to x1 over h hits no obstacle and stays in
    the workspace, on the engine's refinement tree (``engine.sampled._events``: a piece whose
    largest uncertain collision probability exceeds P_REFINE, or outer-sphere/ε-ball probability
    P_REFINE_SPHERES, is split at a bridge midpoint, down to REFINE_DEPTH levels); the leaves'
    crossings are not drawn but multiplied out."""
    n = x.shape[0]
    for q in range(n):
        sa[0, q] = x[q]
        sb[0, q] = x1[q]
    sh[0] = h
    sdp[0] = 0
    top = 1
    J = obs_c.shape[0]
    surv = 1.0
    while top > 0:
        top -= 1
        xa = sa[top]
        xb = sb[top]
        hp = sh[top]
        dp = sdp[top]
        pmax = 0.0
        for j in range(J):
            P, th = ball_hit_event(xa, xb, obs_c[j], obs_r[j], a, True, s2, hp)
            if not (certain_hit(xa, obs_c[j], obs_r[j]) or certain_hit(xb, obs_c[j], obs_r[j])):
                pmax = max(pmax, P)
        if ws_r > 0.0:
            P, th = ball_exit_event(xa, xb, ws_c, ws_r, a, True, s2, hp)
            if P < 1.0:
                pmax = max(pmax, P)
        psph = 0.0
        if _dist(xa, ci) < Ri:
            P, th = ball_exit_event(xa, xb, ci, Ri, a, True, s2, hp)
            if P < 1.0:
                psph = max(psph, P)
        P, th = ball_hit_event(xa, xb, ci, ei, a, True, s2, hp)
        if not (certain_hit(xa, ci, ei) or certain_hit(xb, ci, ei)):
            psph = max(psph, P)
        if (pmax > P_REFINE or psph > P_REFINE_SPHERES) and dp < REFINE_DEPTH:
            sq = s * math.sqrt(0.25 * hp)
            for q in range(n):
                zb[q] = normal(st)
            for q in range(n):
                sb[top + 1, q] = 0.5 * (xa[q] + xb[q]) + zb[q] * sq
            for q in range(n):
                sa[top + 1, q] = sa[top, q]
                sa[top, q] = sb[top + 1, q]
            sh[top] = 0.5 * hp
            sh[top + 1] = 0.5 * hp
            sdp[top] = dp + 1
            sdp[top + 1] = dp + 1
            top += 2
            continue
        for j in range(J):
            P, th = ball_hit_event(xa, xb, obs_c[j], obs_r[j], a, True, s2, hp)
            surv *= 1.0 - min(P, 1.0)
        if ws_r > 0.0:
            P, th = ball_exit_event(xa, xb, ws_c, ws_r, a, True, s2, hp)
            surv *= 1.0 - min(P, 1.0)
        if surv <= 0.0:
            return 0.0
    return surv


@kernel(inline=True)
def _tilt(x, u, obs_c, obs_r, ws_c, ws_r, kappa, a_min, th):
    """θ of the module docstring into th (toward the nearest obstacle or the workspace boundary)."""
    n = x.shape[0]
    best = math.inf
    jb = -2
    for j in range(obs_c.shape[0]):
        g = _dist(x, obs_c[j]) - obs_r[j]
        if g < best:
            best = g
            jb = j
    if ws_r > 0.0:
        g = ws_r - _dist(x, ws_c)
        if g < best:
            best = g
            jb = -1
    for q in range(n):
        th[q] = 0.0
    if jb == -2:
        return
    nn = 0.0
    for q in range(n):
        if jb >= 0:
            th[q] = obs_c[jb, q] - x[q]
        else:
            th[q] = x[q] - ws_c[q]
        nn += th[q] * th[q]
    nn = math.sqrt(nn)
    if nn == 0.0:
        for q in range(n):
            th[q] = 0.0
        return
    un = 0.0
    for q in range(n):
        th[q] /= nn
        un += u[q] * th[q]
    mag = 2.0 * kappa * max(-un, 0.0) + a_min
    for q in range(n):
        th[q] *= mag


@kernel(propagate=True)
def _branch(
    x0,
    i,
    k0,
    K,
    st,
    C,
    E,
    R,
    law,
    s2,
    s,
    dt,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    a,
    kappa,
    a_min,
    u,
    th,
    x,
    x1,
    Xr,
    U,
    sa,
    sb,
    sh,
    sdp,
    zb,
    out,
):
    """A branch of domain i from x0 at sample k0 (module docstring): out = (B_i, W at its end,
    periods simulated)."""
    n = x0.shape[0]
    for q in range(n):
        x[q] = x0[q]
    k = k0
    logw = 0.0
    Sb = 1.0
    B = 0.0
    sq = s * math.sqrt(dt)
    first = True
    periods = 0
    while True:
        if not first:
            if _dist(x, C[i]) <= E[i]:
                break
        first = False
        if k >= K:
            break
        cmd.sampled_control_row(
            Xr, 0, C[i], E[i], R[i], law[i, n + 2], law[i, n + 3], law[i, n + 4], U
        )
        _tilt(x, u, obs_c, obs_r, ws_c, ws_r, kappa, a_min, th)
        dot = 0.0
        tt = 0.0
        for q in range(n):
            xi = sq * normal(st)
            x1[q] = x[q] + (u[q] + th[q]) * dt + xi
            dot += th[q] * xi
            tt += th[q] * th[q]
        logw += -dot / s2 - 0.5 * tt * dt / s2
        sig = _period_survival(
            x, x1, dt, st, C[i], E[i], R[i], obs_c, obs_r, ws_c, ws_r, a, s2, s, sa, sb, sh, sdp, zb
        )
        periods += 1
        B += math.exp(logw) * Sb * (1.0 - sig)
        Sb *= sig
        if Sb <= 0.0:
            break
        for q in range(n):
            x[q] = x1[q]
        k += 1
    out[0] = B
    out[1] = math.exp(logw)
    out[2] = periods


@kernel(parallel=True)
def _rare_batch(
    first,
    P,
    seed,
    x0,
    C,
    E,
    R,
    law,
    s2,
    dt,
    K,
    obs_c,
    obs_r,
    ws_c,
    ws_r,
    kappa,
    a_min,
    value,
    value_first,
    w_first,
    branches,
    periods,
    survival,
):
    """Per path (module docstring): value V = Σ_i S_{τ_i} B_i, value_first = B_0 (the first
    domain's branch), w_first = its W at the end, the branches run, the periods simulated (main
    path and branches), the main path's survival at its end."""
    n = x0.shape[0]
    D = C.shape[0]
    s = math.sqrt(s2)
    a = s2 * np.eye(n)
    for p in prange(P):
        gp = np.uint64(first + p)
        st = np.empty(4, dtype=np.uint64)
        stb = np.empty(4, dtype=np.uint64)
        seed_state(seed, gp * np.uint64(D + 1) + np.uint64(D), st)
        x = x0.copy()
        x1 = np.empty(n)
        xb = np.empty(n)
        xb1 = np.empty(n)
        u = np.empty(n)
        ub = np.empty(n)
        th = np.empty(n)
        U = u.reshape((1, n))
        Xr = x.reshape((1, n))
        Ub = ub.reshape((1, n))
        Xbr = xb.reshape((1, n))
        sa = np.empty((_STACK, n))
        sb = np.empty((_STACK, n))
        sh = np.empty(_STACK)
        sdp = np.empty(_STACK, dtype=np.int64)
        zb = np.empty(n)
        bo = np.empty(3)
        i = 0
        k = 0
        S = 1.0
        V = 0.0
        nb = 0
        per = 0
        entered = True
        sq = s * math.sqrt(dt)
        while True:
            done = False
            while _dist(x, C[i]) <= E[i]:
                if i == D - 1:
                    done = True
                    break
                i += 1
                entered = True
            if done or k >= K:
                break
            if entered:
                seed_state(seed, gp * np.uint64(D + 1) + np.uint64(i), stb)
                _branch(
                    x,
                    i,
                    k,
                    K,
                    stb,
                    C,
                    E,
                    R,
                    law,
                    s2,
                    s,
                    dt,
                    obs_c,
                    obs_r,
                    ws_c,
                    ws_r,
                    a,
                    kappa,
                    a_min,
                    ub,
                    th,
                    xb,
                    xb1,
                    Xbr,
                    Ub,
                    sa,
                    sb,
                    sh,
                    sdp,
                    zb,
                    bo,
                )
                V += S * bo[0]
                if nb == 0:
                    value_first[p] = bo[0]
                    w_first[p] = bo[1]
                nb += 1
                per += int(bo[2])
                entered = False
            cmd.sampled_control_row(
                Xr, 0, C[i], E[i], R[i], law[i, n + 2], law[i, n + 3], law[i, n + 4], U
            )
            for q in range(n):
                x1[q] = x[q] + u[q] * dt + sq * normal(st)
            sig = _period_survival(
                x,
                x1,
                dt,
                st,
                C[i],
                E[i],
                R[i],
                obs_c,
                obs_r,
                ws_c,
                ws_r,
                a,
                s2,
                s,
                sa,
                sb,
                sh,
                sdp,
                zb,
            )
            per += 1
            S *= sig
            if S <= 0.0:
                break
            for q in range(n):
                x[q] = x1[q]
            k += 1
        if nb == 0:
            value_first[p] = 0.0
            w_first[p] = 1.0
        value[p] = V
        branches[p] = nb
        periods[p] = per
        survival[p] = S


@dataclass
class RareSample:
    """Per-path output of :func:`sample_sampled_risk`: ``values`` V (mean = P(collision) of the
    engine's chain), ``value_first`` B_0 and ``w_first`` W at the end of the first branch (its
    mean is 1), ``branches``, ``periods`` (simulated periods, main path and branches), the main
    path's ``survival``, and the tilt (κ, a_min)."""

    values: np.ndarray
    value_first: np.ndarray
    w_first: np.ndarray
    branches: np.ndarray
    periods: np.ndarray
    survival: np.ndarray
    kappa: float
    a_min: float
    wall_seconds: float = math.nan
    meta: dict = field(default_factory=dict)


def sample_sampled_risk(
    domains: Sequence[Domain],
    x0: npt.ArrayLike,
    *,
    law: npt.ArrayLike,
    rate_hz: float,
    n_paths: int,
    s: float,
    seed: int = 0,
    t_max: float = 20.0,
    obstacles: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    workspace: tuple[npt.ArrayLike, float] | None = None,
    kappa: float = 1.0,
    a_min: float = 0.0,
    first_path: int = 0,
) -> RareSample:
    """Per-path estimates V of P(collision) of the design-mode chain of
    :func:`srhc_drake.engine.sampled.simulate_sampled` (same arguments: ``law`` =
    ``SampledDesign.law_params``, σ = s·I, no drift) under the tilt (κ, a_min) of the module
    docstring (κ = a_min = 0: no tilt, the conditioned plain estimator)."""
    from srhc_drake.engine.arguments import domains_arrays, vector

    C, R, E = domains_arrays(domains)
    D, n = C.shape
    x0 = vector("x0", x0, n)
    rate_hz = positive("rate_hz", rate_hz)
    t_max = positive("t_max", t_max)
    n_paths = integer("n_paths", n_paths)
    s = positive("s", s)
    integer("first_path", first_path, minimum=0)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**63:
        raise InputError("seed", f"must be an integer in [0, 2^63), got {seed!r}")
    kappa = finite("kappa", kappa)
    a_min = finite("a_min", a_min)
    if kappa < 0 or a_min < 0:
        raise InputError("kappa", f"κ and a_min must be ≥ 0, got {kappa}, {a_min}")
    law = np.ascontiguousarray(np.asarray(law, float))
    if law.shape != (D, n + 6):
        raise InputError("law", f"must have shape ({D}, {n + 6}), got {law.shape}")
    if obstacles is not None:
        oc = np.ascontiguousarray(np.asarray(obstacles[0], float).reshape(-1, n))
        orad = np.ascontiguousarray(np.asarray(obstacles[1], float).reshape(-1))
    else:
        oc, orad = np.zeros((0, n)), np.zeros(0)
    if workspace is not None:
        wc, wr = vector("workspace", workspace[0], n), positive("workspace", workspace[1])
    else:
        wc, wr = np.zeros(n), 0.0
    dt = 1.0 / rate_hz
    K = int(math.ceil(t_max / dt - 1e-9))
    P = n_paths
    val, vf, wf = np.empty(P), np.empty(P), np.empty(P)
    nb, per = np.empty(P, np.int64), np.empty(P, np.int64)
    surv = np.empty(P)
    t0 = time.perf_counter()
    _rare_batch(
        np.int64(first_path),
        np.int64(P),
        np.uint64(seed),
        x0,
        C,
        E,
        R,
        law,
        float(s * s),
        dt,
        np.int64(K),
        oc,
        orad,
        wc,
        float(wr),
        float(kappa),
        float(a_min),
        val,
        vf,
        wf,
        nb,
        per,
        surv,
    )
    return RareSample(
        values=val,
        value_first=vf,
        w_first=wf,
        branches=nb,
        periods=per,
        survival=surv,
        kappa=kappa,
        a_min=a_min,
        wall_seconds=time.perf_counter() - t0,
    )


def sample_design_risk(
    scenario: Scenario,
    design: sd.SampledDesign,
    n_paths: int,
    seed: int,
    *,
    obstacle_grow: float = 0.0,
    **kw: Any,
) -> RareSample:
    """:func:`sample_sampled_risk` for ``design`` on the scenario's real obstacles and workspace
    (as :func:`srhc_drake.engine.sampled.simulate_design`), the obstacles grown by
    ``obstacle_grow`` (a deliberately riskier world: every buffer cut by that much)."""
    s = scenario.isotropic_scale()
    if s is None or scenario.has_drift():
        raise InputError("scenario", "the sampled design needs σ = s·I and no drift")
    g = finite("obstacle_grow", obstacle_grow)
    tables = getattr(design, "law_tables", None)
    if tables is not None and np.any(np.asarray(tables)):
        raise InputError(
            "design",
            "the rare-event estimator simulates the q = 0 law; this design has a time penalty",
        )
    return sample_sampled_risk(
        design.plan.domains,
        scenario.start_array,
        law=design.law_params,
        rate_hz=design.rate_hz,
        n_paths=n_paths,
        s=float(s),
        seed=seed,
        t_max=design.t_max,
        obstacles=(scenario.obstacle_centers, scenario.obstacle_radii + g),
        workspace=(scenario.workspace_center, scenario.workspace.radius),
        **kw,
    )
