"""Liveness repair of a sampled-data plan: enlarge the ε-balls that are small against one
period's noise, re-proving (19s) for the balls used (issue 24, item 4; docs/sampled_data.md §9).

Why. A sampled-data run switches at the first *sample* in the closed ball B̄(x_i, ε_i). A sample
lands at x' = x − mΔ e + s√Δ Z (held command of size m ≤ u_max, Z ~ N(0, I_n)), so from any
point the chance of landing in the ball within one period is at most about
P(‖Z‖ ≤ ε_i/(s√Δ)) · (its density factor): for ε_i ≪ s√Δ it is of order (ε_i/(s√Δ))^n. The
bounded law's penalty M_i (sup‖u_M‖ = u_max) also falls with ε_i (the exact law's gradient near
the sphere is ≈ s²(n − 2)/ε_i or s²/(ε_i log(R_i/ε_i))), so the pull in the bulk weakens and the
run circles: on ``sphere_world_3d`` at 100 Hz, u_max = 10, two domains with ε = 0.033, 0.036 m
against s√Δ = 0.07 m (M = 1.0, 1.2) held 994 of 1000 runs until the time-out.

The repair. For each domain i < N (the goal ball is the task's and is kept) with ε_i below the
target ε* (:func:`target_eps`), the largest ε'_i ≤ ε* is taken that keeps every closed-form
condition of the plan with the planner's inclusion margin m (module
:mod:`srhc_drake.planning.certificate`; d_i = ‖x_{i−1} − x_i‖):

    (15)/(16) at i:     ε'_i ≤ d_i − ε_{i−1} − m          (the previous ball outside ε'_i),
    (15)/(16) at i + 1: ε'_i ≤ R_{i+1} − d_{i+1} − m        (the ball inside the next domain),
    (5) at i + 1:       ε'_i ≤ d_{i+1} − ε_{i+1} − m        (disjoint from the next ball),

((14), the annulus against the obstacles and the workspace: an ε-ball grows inward of the
domain, so the outer ball is unchanged and an obstacle wholly inside the hole only gains), and
for which (19s) is *proven* at waypoints i and i + 1 by the certificate's branch and bound
(:func:`srhc_drake.planning.certified_extrema.ball_extremum`, certified bounds):

    max_{B̄(x_i, ε'_i)} V − min_{B̄(x_{i−1}, ε'_{i−1})} V ≤ −γ(‖x_{i−1} − goal‖),  and at i + 1.

When (19s) is not proven at ε*, the candidate is halved toward ε_i (at most
:data:`BISECTIONS` times); if none is proven the domain keeps ε_i. The domains are processed in
order, each with its neighbours' current radii, so the conditions between consecutive balls
hold for the radii returned. The certificate of the repaired design (``SampledDesign
.certificate``) re-proves every condition of the whole plan (tests/test_sampled_liveness.py).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from srhc_drake.planning.certified_extrema import MAX_CELLS, ball_extremum

if TYPE_CHECKING:
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.planning.plan import Plan

__all__ = ["target_eps", "enlarge_eps", "BISECTIONS", "TARGET_FACTOR"]

#: halvings of the candidate toward the planned ε when (19s) is not proven at the target
BISECTIONS = 4
#: ε* = TARGET_FACTOR · s√(nΔ) (the radius of one period's noise, :func:`target_eps`)
TARGET_FACTOR = 1.0


def target_eps(s2: float, dt: float, n: int, factor: float = TARGET_FACTOR) -> float:
    """ε* = factor · s√(nΔ): the root-mean-square length of one period's noise s√Δ Z, Z ~ N(0, I_n)
    (E‖Z‖² = n)."""
    return float(factor * math.sqrt(s2 * dt * n))


def _margin19s(V, ca, ea, cb, eb, gam, max_cells) -> float:
    """A certified lower bound of −γ − (max_{B̄(cb, eb)} V − min_{B̄(ca, ea)} V) (≥ 0: (19s)
    proven), refining τ as :func:`srhc_drake.planning.certificate._condition19` does while the
    sign is undecided; −inf where a bound is not proven."""
    tau = 1e-3
    while True:
        a = ball_extremum(V, cb, eb, "max", tau=tau, max_cells=max_cells)
        b = ball_extremum(V, ca, ea, "min", tau=tau, max_cells=max_cells)
        if not (a.proven and b.proven):
            return -math.inf
        cert = -gam - (a.bound - b.bound)
        est = -gam - (a.found - b.found)
        if cert >= 0 or est < 0 or tau <= 1e-9:
            return float(cert)
        tau = max(1e-9, min(tau / 2, 0.05 * abs(est)))


def enlarge_eps(
    plan: Plan, V: NavigationFunction, target: float, *, margin: float, max_cells: int = MAX_CELLS
) -> tuple[Plan, list[tuple[int, float, float]]]:
    """(plan', changes): ``plan`` with ε_i raised toward ``target`` where ε_i < target (module
    docstring), and per changed domain (index, old ε, new ε). ``V`` is the design's value
    function (the navigation function of the world the plan was made in); ``margin`` the
    planner's inclusion margin m. ``plan`` itself is returned when nothing changes."""
    doms = list(plan.domains)
    D = len(doms)
    start = np.asarray(plan.start, float)
    goal = np.asarray(plan.goal, float)
    gs = float(plan.gamma_slope)
    centres = [start] + [d.center for d in doms]
    eps = [0.0] + [float(d.eps) for d in doms]  # eps[0]: the start point
    changes = []
    for i in range(1, D):  # domain i (1-based), not the goal domain D
        if eps[i] >= target:
            continue
        d_i = float(np.linalg.norm(centres[i] - centres[i - 1]))
        d_n = float(np.linalg.norm(centres[i + 1] - centres[i]))
        hi = min(
            target,
            d_i - eps[i - 1] - margin,
            doms[i].R - d_n - margin,  # doms[i] is domain i + 1 (0-based list)
            d_n - eps[i + 1] - margin,
        )
        if not hi > eps[i]:
            continue
        gam_i = gs * float(np.linalg.norm(centres[i - 1] - goal))
        gam_n = gs * float(np.linalg.norm(centres[i] - goal))
        cand = hi
        for _ in range(BISECTIONS + 1):
            ok = _margin19s(V, centres[i - 1], eps[i - 1], centres[i], cand, gam_i, max_cells) >= 0
            ok = (
                ok
                and _margin19s(V, centres[i], cand, centres[i + 1], eps[i + 1], gam_n, max_cells)
                >= 0
            )
            if ok:
                break
            cand = 0.5 * (cand + eps[i])
        else:
            continue
        changes.append((i - 1, eps[i], float(cand)))
        eps[i] = float(cand)
    if not changes:
        return plan, []
    new = [dataclasses.replace(d, eps=e) for d, e in zip(doms, eps[1:], strict=True)]
    return dataclasses.replace(plan, domains=new), changes
