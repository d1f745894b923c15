"""The plan certificate: conditions (5), (14), (15), (16) and (19) of the paper, with margins.

The one function that certifies a plan: :func:`certify_plan` (``srhc plan``, ``Plan.conditions``,
``analysis.conditions`` and the Monte Carlo CLI call it). The plan is checked against the
*scenario* (its obstacles and workspace, never the plan file's own copy of them), with the plan's
``k``, normalization ``beta_scale`` and class-K slope ``gamma_slope``.

A plan is a start point ``x_0`` and domains ``D_i = {ε_i < ‖x − x_i‖ < R_i}``, ``i = 1..N`` (the last
one centred at the goal with ``ε_N`` = the goal tolerance). ``N_i = ∂B(x_i, ε_i)`` is the inner
sphere of ``D_i``; the run starts at ``x_0``, so ``N_0 = {x_0}`` (a sphere of radius 0). ``O`` is the
union of the closed obstacle balls ``B̄(q_j, r_j)``, ``W = B(c_W, R_W)`` the open workspace ball.
Every condition is reported per waypoint ``i = 1..N`` with a *margin*: a number that is ``≥ 0``
(``> 0`` for the strict ones) exactly when the condition holds at that waypoint, in units of
length (of ``V`` for (19)). The reading of each condition, as checked here:

(14)  ``B(x_i, R_i) ∩ O = ∅`` and ``B(x_i, R_i) ⊂ W``. For the open ball and the closed obstacle
      ball this is exact ball geometry:
      ``margin_i = min( min_j ‖x_i − q_j‖ − r_j − R_i ,  R_W − ‖x_i − c_W‖ − R_i ) ≥ 0``.

(15)  ``B(x_{i−1}, ε_{i−1}) ⊂ B(x_i, R_i) \\ B̄(x_i, ε_i)`` (the previous open ε-ball lies in the
      open annulus): with ``d_i = ‖x_{i−1} − x_i‖``,
      ``margin_i = min( R_i − d_i − ε_{i−1} ,  d_i − ε_{i−1} − ε_i ) ≥ 0``.
      For ``i = 1`` (``ε_0 = 0``, the start point) it reads ``x_0 ∈ B̄(x_1, R_1) \\ B(x_1, ε_1)``;
      the strict ``x_0 ∈ D_1`` is part of (16).

(5)   ``D_i ∩ O = ∅``, ``D_i ⊂ W`` (so that ``D_i`` lies in the free space ``P``),
      ``N_{i−1} ⊂ D_i`` and ``N_{i−1} ∩ N_i = ∅``. The distances from ``x_i`` to the points of the
      sphere ``N_{i−1}`` fill ``[|d_i − ε_{i−1}|, d_i + ε_{i−1}]``, so ``N_{i−1} ⊂ D_i`` iff
      ``ε_i < |d_i − ε_{i−1}|`` and ``d_i + ε_{i−1} < R_i`` (strict: ``D_i`` is open); two spheres are
      disjoint iff ``d_i > ε_{i−1} + ε_i`` or ``d_i < |ε_{i−1} − ε_i|``; the annulus misses the closed
      ball ``B̄(q_j, r_j)`` iff ``‖x_i − q_j‖ ≥ R_i + r_j`` or ``‖x_i − q_j‖ + r_j ≤ ε_i``, and lies in the
      open workspace iff ``‖x_i − c_W‖ + R_i ≤ R_W``. The margin is the smallest of the four parts
      (each reported); the two parts of the annulus against O and W hold at ``≥ 0`` (an open
      annulus tangent to a closed obstacle is disjoint from it: ``clearance_margin: 0``), the two
      parts of the spheres at ``> 0``.

(16)  ``ε_i < ‖x_i − x(t)‖ < R_i`` for ``t ∈ [t_{i−1}, t_i)`` is a statement about the run (checked
      per run in :mod:`analysis.runs`). Read as a plan condition, it is the nesting that makes it
      possible: every state the run can switch at, ``x(t_{i−1}) ∈ N_{i−1}``, lies in the open
      annulus ``D_i`` (then the exit-time law keeps ``x(t)`` in ``D_i`` until it reaches ``N_i``, with
      probability one); for ``i = 1``, ``x_0 ∈ D_1``. ``margin_i = min(|d_i − ε_{i−1}| − ε_i,
      R_i − d_i − ε_{i−1}) > 0``.

(19)  ``max_{y ∈ N_i} V(y) − min_{z ∈ N_{i−1}} V(z) ≤ −γ(‖x_{i−1} − x_goal‖)`` with the class-K
      ``γ(r) = gamma_slope · r`` (``x_{i−1}`` is the previous waypoint, ``x_0`` the start; the paper's
      origin is the goal). ``margin_i = −γ(‖x_{i−1} − x_goal‖) − (max_{N_i} V − min_{N_{i−1}} V)``.

(19s)  the same with the closed ε-balls in place of the spheres, for sampled execution
      (``certify_domains(sampled=True)``; ``srhc plan --rate``):
      ``max_{B̄(x_i, ε_i)} V − min_{B̄(x_{i−1}, ε_{i−1})} V ≤ −γ(‖x_{i−1} − x_goal‖)``
      (``B̄(x_0, 0) = {x_0}``). A sampled-data controller switches at the first *sample* that lies
      in the closed ball B̄(x_i, ε_i) of its active domain (``sampled_design.advance``), so its
      switch states lie in those balls, not on N_i; (19s) is what makes
      ``V(x(t_i)) − V(x(t_{i−1})) ≤ −γ(‖x_{i−1} − x_goal‖)`` true at consecutive sampled switches
      (docs/sampled_data.md §3). It implies (19) (the spheres lie in the balls) and, with γ > 0,
      that consecutive closed balls are disjoint (a common point y would give
      ``V(y) − V(y) = 0 > −γ``), so one sample never passes two consecutive balls.

``spacing`` ``‖x_{i−1} − x_i‖ ≤ d`` (Section V, beside (19)): ``margin_i = d − d_i ≥ 0``.

``segments`` Section IV: the straight segments between consecutive waypoints do not meet ``O``
      and stay in ``W``: ``margin_i = min( min_j dist(q_j, [x_{i−1}, x_i]) − r_j ,
      R_W − max(‖x_{i−1} − c_W‖, ‖x_i − c_W‖) ) > 0`` (the ball ``W`` is convex).

How (19) is proven
------------------
The extrema of ``V`` over a sphere are bounded by branch and bound over a cover of the sphere by
cells (2-D: arcs of angle ``2δ``; 3-D: the spherical triangles of a subdivided icosahedron, split
into four at the great-circle midpoints of their edges; 1-D: the two points, exactly). A cell with
sample point ``s`` lies in the closed ball ``B̄(s, h)`` (2-D: ``h = 2ε sin(δ/2)``; 3-D: ``h`` = the
largest distance from ``s`` to the cell's vertices, valid because a spherical triangle lies in every
cap smaller than a hemisphere that holds its vertices), and on that ball

    |V(y) − V(s)| ≤ L(s, h) · h,        L(s, h) ≥ sup_{x ∈ B̄(s, h)} ‖∇V(x)‖,

by the mean-value theorem along the segment ``[s, y] ⊂ B̄(s, h)``. :func:`navigation_gradient_bound`
gives ``L`` for the navigation function ``V = φ = γ/(γ^k + β)^(1/k)`` from the form
``∇φ = (1 − w)(s ∇γ − φ ∇β/(kβ))`` by the triangle inequality and the exact ranges of
``‖x − x_goal‖`` and ``‖x − q_j‖`` on the ball (each factor is monotone in those distances). Cells whose
bound could still exceed the best value found by more than a tolerance ``τ`` are split; the result is
a value attained on the sphere (``found``, a point that witnesses it) and a certified bound
(``bound``) with ``|bound − found| ≤ τ`` unless the cell budget runs out. The best sample is then
polished by a local optimisation on the sphere (2-D: bounded scalar search in the angle; 3-D:
Nelder–Mead in tangent coordinates), which can only improve ``found``.

(19) is *proven* at waypoint ``i`` when the certified margin
``−γ − (bound_max(N_i) − bound_min(N_{i−1}))`` is ``≥ 0``, *violated* when the margin computed from
attained values is ``< 0`` (the witnesses are points of ``N_i`` and ``N_{i−1}``), and *undecided*
otherwise (the true margin lies between the two). ``τ`` starts at ``1e-3`` and is shrunk,
``τ ← max(TAU_MIN, min(τ/2, |attained margin|/20))``, until the status is decided *and* the
certified margin is within 20 % of the attained one, or ``τ`` reaches ``TAU_MIN`` or the cell
budget runs out. ``holds`` means proven at every waypoint. The cost grows like ``L/√τ`` cells per
circle in 2-D and ``L²/τ`` per sphere in 3-D (first-order bound).

How (19s) is proven: the extrema over a closed ball B̄(c, ε) (:func:`ball_extremum`) by the same
branch and bound over *polar* cells ``{c + ρ v : ρ ∈ [a, b], v ∈ A}`` (A an arc of half-angle δ in
2-D, a spherical triangle in 3-D; 1-D: sub-intervals of [c − ε, c + ε]), with the same gradient
bound ``L`` and the same rounding allowance. The sample point of a cell is
``s = c + ρ_m u`` (ρ_m = (a + b)/2, u the centre direction of A); for a point ``y = c + ρ v`` of the
cell, ``‖y − s‖² = (ρ_m − ρ)² + ρ_m ρ ‖u − v‖²`` (law of cosines), convex in ρ and increasing in
``‖u − v‖`` ≤ q (2-D: ``q = 2 sin(δ/2)``; 3-D: the largest chord from u to the triangle's
vertices, by the cap argument above), so the cell lies in ``B̄(s, h)`` with
``h = max_{ρ ∈ {a, b}} √((ρ_m − ρ)² + ρ_m ρ q²)`` (inflated by a relative 1e-12; the form has no
cancellation). A cell is split across its longer side (radially in two, or angularly). The best
value starts at the polished extremum over the sphere ∂B(c, ε) (a point of the ball), which is
where the extremum of a navigation function over a ball away from the goal lies.

What is proven and what is assumed: the bound on ``‖∇φ‖`` and the cover are exact mathematics; the
bound ``L`` is inflated by a relative ``1e-9`` for its own rounding. The floating-point value of
``φ`` at a sample point is off from ``φ`` by at most :func:`value_error_bound` at that point,
which is added to every certified bound (and to the best value found).

Rounding of φ (:func:`value_error_bound`)
------------------------------------------
``φ`` is evaluated (:func:`srhc_drake.navigation.nav_point`) as ``γ · exp(−L/k)`` with
``L = logaddexp(k log γ, log β)`` and ``log β = log c + log Π_j β_j``. With ``u = 2⁻⁵³``, first
order in ``u`` and counting each ``log``, ``exp``, ``log1p`` as at most 2 ulps:

* ``γ = Σ (x_i − g_i)²`` and ``‖x − q_j‖²`` have relative errors ≤ (n + 2)u (n differences and
  squares, n − 1 additions), so ``β_j = ±(‖x − q_j‖² − ρ_j²)`` has
  ``|δβ_j| ≤ (n + 2)u ‖x − q_j‖² + u ρ_j² + u |β_j|`` — relative ``e_j = |δβ_j| / β_j``, which grows
  like ``(n + 2)u ρ_j / (2 dist(x, ∂B_j))`` next to an obstacle surface (the cancellation in
  ``‖x − q_j‖² − ρ_j²``: about 10⁻⁷ at 10⁻⁹ from a unit sphere);
* ``δ log γ ≤ (n + 2)u + 2u |log γ|``, ``δ log β ≤ Σ_j e_j/(1 − e_j) + (J + 1)u + 4u (Σ_j |log β_j| +
  |log c|)``;
* ``δL ≤ w (k δ log γ + u k|log γ|) + (1 − w) δ log β + 6u (|L| + 1)`` (w = γ^k/(γ^k + β), the
  weights of the two arguments of logaddexp), so ``δs/s ≤ δL/k + u|L|/k + 2u`` for
  ``s = exp(−L/k)``, and ``δφ/φ ≤ (n + 2)u + δs/s + u``.

:func:`value_error_bound` returns twice this first-order bound (for the higher-order terms) plus
4u, and +inf where a ``β_j`` is not resolved (``e_j ≥ 1/2``) or the point is outside the free
space. Near an obstacle surface at large k the term ``(1 − w) Σ e_j / k`` dominates: the 1e-12 that
was assumed before is exceeded there by the actual error (2.9e-9 at 10⁻⁹ from an obstacle of
``sphere_world_3d`` with k = 12, against 80-digit arithmetic); the bound covers it
(tests/test_certificate.py). The certificate is for ``V`` = the
navigation function with the plan's ``k``; for dimensions ``n ≥ 4`` (no cell cover implemented) the
extrema are sampled only and (19) is reported unproven. The ball conditions are closed-form
inequalities evaluated in floating point; a margin within ``1e-12`` of zero is reported as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from srhc_drake.errors import InputError
from srhc_drake.geometry import segment_distance

__all__ = [
    "CONDITION_NAMES",
    "ConditionResult",
    "PlanReport",
    "SphereExtremum",
    "SAMPLED_CONDITIONS",
    "ball_conditions",
    "ball_extremum",
    "certify_domains",
    "certify_plan",
    "navigation_gradient_bound",
    "plan_value_function",
    "sphere_extremum",
    "value_error_bound",
]

_U = 2.0**-53
#: cell budget of one branch-and-bound run
MAX_CELLS = 400_000
#: smallest tolerance the (19) refinement goes down to
TAU_MIN = 1e-11

CONDITION_NAMES = ("(5)", "(14)", "(15)", "(16)", "(19)", "spacing", "segments")
#: the condition a plan for sampled execution adds (``certify_domains(sampled=True)``)
SAMPLED_CONDITIONS = ("(19s)",)

STATEMENTS = {
    "(5)": "D_i ∩ O = ∅, D_i ⊂ W, N_{i−1} ⊂ D_i, N_{i−1} ∩ N_i = ∅",
    "(14)": "B(x_i, R_i) ∩ O = ∅ and B(x_i, R_i) ⊂ W",
    "(15)": "B(x_{i−1}, ε_{i−1}) ⊂ B(x_i, R_i) \\ B̄(x_i, ε_i)",
    "(16)": "every switch state x(t_{i−1}) ∈ N_{i−1} lies in D_i (x_0 ∈ D_1)",
    "(19)": "max_{N_i} V − min_{N_{i−1}} V ≤ −γ(‖x_{i−1} − goal‖)",
    "(19s)": "max_{B̄(x_i, ε_i)} V − min_{B̄(x_{i−1}, ε_{i−1})} V ≤ −γ(‖x_{i−1} − goal‖)",
    "spacing": "‖x_{i−1} − x_i‖ ≤ d",
    "segments": "[x_{i−1}, x_i] ∩ O = ∅ and [x_{i−1}, x_i] ⊂ W",
}


# ------------------------------------------------------------------ rounding of φ
def value_error_bound(nav, x) -> np.ndarray:
    """Upper bound of ``|fl(φ)(x) − φ(x)|`` for ``nav.value`` at the points ``x`` (..., n): the
    error of the floating-point evaluation against φ of the same (floating-point) data, derived
    from the log-space evaluation (module docstring, "Rounding of φ"). +inf outside the free
    space and where an obstacle function is not resolved."""
    goal, Q, r2, sign, k, logc = nav.params
    x = np.asarray(x, float)
    shape = x.shape[:-1]
    X = x.reshape(-1, x.shape[-1])
    n = X.shape[1]
    u = _U
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        gam = np.sum((X - goal) ** 2, axis=1)
        dd = np.sum((X[:, None, :] - Q[None, :, :]) ** 2, axis=2)  # (P, J)
        bj = sign * (dd - r2)
        free = np.all(bj > 0, axis=1)
        babs = np.where(bj > 0, bj, 1.0)
        e = ((n + 2) * u * dd + u * r2 + u * babs) / babs
        ok = free & np.all(e < 0.5, axis=1)
        lbj = np.log(babs)
        logb = logc + np.sum(lbj, axis=1)
        d_logb = (
            np.sum(e / (1.0 - np.minimum(e, 0.5)), axis=1)
            + (Q.shape[0] + 1) * u
            + 4 * u * (np.sum(np.abs(lbj), axis=1) + abs(logc))
        )
        lg = np.log(gam)
        d_lg = (n + 2) * u + 2 * u * np.abs(lg)
        a = k * lg
        L = np.logaddexp(a, logb)
        w = np.where(np.isfinite(a), np.exp(a - L), 0.0)
        omw = np.exp(logb - L)
        d_a = np.where(np.isfinite(a), k * d_lg + u * np.abs(a), 0.0)
        d_L = w * d_a + omw * d_logb + 6 * u * (np.abs(L) + 1.0)
        e_s = d_L / k + u * np.abs(L) / k + 2 * u
        phi = np.where(gam > 0, gam * np.exp(-L / k), 0.0)
        e_phi = (n + 2) * u + e_s + u
        bound = 2.0 * phi * e_phi + 4 * u
    return np.where(ok & np.isfinite(bound), bound, np.inf).reshape(shape)


# ------------------------------------------------------------------ rigorous gradient bound
def navigation_gradient_bound(nav, centers, h) -> np.ndarray:
    """Upper bound of ``sup_{x ∈ B̄(s, h)} ‖∇φ(x)‖`` for each ball ``B̄(s, h)``; ``+inf`` where the
    ball leaves the free space.

    With ``γ = ‖x − x_d‖²``, ``β = c Π_j β_j`` (``β_0 = ρ_0² − ‖x − q_0‖²``, ``β_j = ‖x − q_j‖² − ρ_j²``,
    ``c = nav.beta_scale``, which leaves ``∇β/β`` unchanged),
    ``s = (γ^k + β)^(−1/k)``, ``φ = γ s``, ``1 − w = β/(γ^k + β)``:

        ‖∇φ‖ ≤ (1 − w) ( 2 s ‖x − x_d‖ + (φ/k) Σ_j 2 ‖x − q_j‖ / β_j ).

    On the ball, ``‖x − p‖ ∈ [max(‖s − p‖ − h, 0), ‖s − p‖ + h]`` for every point ``p``, which bounds
    ``γ`` and every ``β_j`` (positive factors); then ``1 − w = 1/(1 + γ^k/β)`` is largest at
    (γ_lo, β_hi), ``s`` at (γ_lo, β_lo), ``φ = (1 + β/γ^k)^(−1/k)`` at (γ_hi, β_lo). Evaluated in
    log space (no overflow for large k). ``nav`` is a
    :class:`srhc_drake.navigation.NavigationFunction` (uses ``nav.world`` and ``nav.k``).
    """
    w = nav.world
    k = float(nav.k)
    logc = math.log(float(getattr(nav, "beta_scale", 1.0)))
    s = np.atleast_2d(np.asarray(centers, float))
    h = np.broadcast_to(np.asarray(h, float), s.shape[:1])
    with np.errstate(divide="ignore", invalid="ignore"):
        dg = np.linalg.norm(s - w.goal, axis=1)
        dg_lo = np.maximum(dg - h, 0.0)
        dg_hi = dg + h
        d0 = np.linalg.norm(s - w.workspace_center, axis=1)
        d0_hi = d0 + h
        d0_lo = np.maximum(d0 - h, 0.0)
        b0_lo = w.workspace_radius**2 - d0_hi**2
        b0_hi = w.workspace_radius**2 - d0_lo**2
        valid = b0_lo > 0
        logb_lo = np.log(np.where(valid, b0_lo, 1.0)) + logc
        logb_hi = np.log(np.where(valid, b0_hi, 1.0)) + logc
        S = 2.0 * d0_hi / np.where(valid, b0_lo, 1.0)
        if w.obstacle_radii.size:
            dj = np.linalg.norm(s[:, None, :] - w.obstacle_centers[None, :, :], axis=2)
            dj_lo = dj - h[:, None]
            dj_hi = dj + h[:, None]
            ok = dj_lo > w.obstacle_radii
            valid &= np.all(ok, axis=1)
            bj_lo = np.where(ok, dj_lo**2 - w.obstacle_radii**2, 1.0)
            bj_hi = np.where(ok, dj_hi**2 - w.obstacle_radii**2, 1.0)
            logb_lo = logb_lo + np.sum(np.log(bj_lo), axis=1)
            logb_hi = logb_hi + np.sum(np.log(bj_hi), axis=1)
            S = S + np.sum(2.0 * dj_hi / bj_lo, axis=1)
        lg_lo = 2.0 * np.log(dg_lo)  # −inf when the ball holds the goal
        lg_hi = 2.0 * np.log(dg_hi)
        log_s_hi = -np.logaddexp(k * lg_lo, logb_lo) / k
        log_phi_hi = -np.logaddexp(0.0, logb_lo - k * lg_hi) / k
        log_1mw_hi = -np.logaddexp(0.0, k * lg_lo - logb_hi)
        L = np.exp(log_1mw_hi) * (2.0 * np.exp(log_s_hi) * dg_hi + np.exp(log_phi_hi) / k * S)
    L = L * (1.0 + 1e-9)
    return np.where(valid & np.isfinite(L), L, np.inf)


# ------------------------------------------------------------------ sphere cells
_ICO_CACHE: dict[int, np.ndarray] = {}


def _icosahedron() -> np.ndarray:
    """The 20 faces of the unit icosahedron as a (20, 3, 3) array of unit vertices."""
    p = (1 + 5**0.5) / 2
    v = np.array(
        [[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0], [0, -1, p], [0, 1, p],
         [0, -1, -p], [0, 1, -p], [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]],
        float,
    )  # fmt: skip
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    f = [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
        [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
        [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ]  # fmt: skip
    return v[np.array(f)]


def _split_triangles(T: np.ndarray) -> np.ndarray:
    """Split spherical triangles (m, 3, 3) into four at the normalized edge midpoints."""
    a, b, c = T[:, 0], T[:, 1], T[:, 2]

    def mid(p, q):
        m = p + q
        return m / np.linalg.norm(m, axis=1, keepdims=True)

    ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
    out = np.stack(
        [
            np.stack([a, ab, ca], 1),
            np.stack([ab, b, bc], 1),
            np.stack([ca, bc, c], 1),
            np.stack([ab, bc, ca], 1),
        ],
        1,
    )
    return out.reshape(-1, 3, 3)


def _triangle_cells(T: np.ndarray, center: np.ndarray, radius: float):
    """(sample points, covering radii) of spherical triangle cells on the sphere ∂B(center, radius)."""
    u = T.sum(axis=1)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    h = radius * np.max(np.linalg.norm(T - u[:, None, :], axis=2), axis=1)
    return center + radius * u, h * (1 + 1e-12)


@dataclass
class SphereExtremum:
    """Extremum of V over a sphere: ``found`` (attained at ``point``) and the certified ``bound``.

    For ``kind="max"``: ``found ≤ max V ≤ bound``; for ``kind="min"``: ``bound ≤ min V ≤ found``.
    ``proven`` is False when no certified cover exists (n ≥ 4) or the cell budget ran out before
    the bound was finite; ``cells`` counts the cells evaluated.
    """

    kind: str
    found: float
    bound: float
    point: np.ndarray
    cells: int
    proven: bool

    @property
    def gap(self) -> float:
        return abs(self.bound - self.found)


def _bnb_loop(V, Lfun, Efun, sign, tau, max_cells, cells, geometry, refine, fan,
              best=-np.inf, best_pt=None, count=0):  # fmt: skip
    """The branch-and-bound loop shared by every cover (module docstring): ``geometry(cells)``
    gives the sample points and covering radii of the cells, each cell's bound is
    ``sign · V(s) + L(s, h) · h + rounding``; cells whose bound exceeds the best value by more
    than ``tau`` are refined (``refine(cells, split)``, at most ``fan`` children each) until none
    is left or the budget ``max_cells`` would be passed (the bounds of the cells not refined are
    then kept: ``frozen``). Returns (best, best point, frozen, cells evaluated)."""
    frozen = -np.inf
    while True:
        pts, h = geometry(cells)
        if not pts.shape[0]:
            break
        f = sign * V(pts)
        ub = f + Lfun(pts, h) * h + Efun(pts)
        count += pts.shape[0]
        j = int(np.argmax(f))
        if f[j] > best:
            best, best_pt = float(f[j]), pts[j].copy()
        split = ub > best + tau
        if count + fan * int(split.sum()) > max_cells:
            frozen = max(frozen, float(np.max(ub)))
            break
        if np.any(~split):
            frozen = max(frozen, float(np.max(ub[~split])))
        cells = refine(cells, split)
    return best, best_pt, frozen, count


def _bnb_circle(V, Lfun, Efun, center, radius, sign, tau, max_cells):
    """Branch and bound of max(sign · V) over a circle; returns (found, bound, point, cells)."""
    m = 64
    arcs = ((np.arange(m) + 0.5) * (2 * np.pi / m), np.full(m, np.pi / m))

    def geometry(arcs):
        theta, half = arcs
        pts = center + radius * np.stack([np.cos(theta), np.sin(theta)], 1)
        return pts, 2.0 * radius * np.sin(half / 2.0) * (1 + 1e-12)

    def refine(arcs, split):
        theta, half = arcs[0][split], arcs[1][split] / 2.0
        return np.concatenate([theta - half, theta + half]), np.concatenate([half, half])

    best, best_pt, frozen, cells = _bnb_loop(
        V, Lfun, Efun, sign, tau, max_cells, arcs, geometry, refine, 2
    )
    # polish: bounded scalar search in the angle around the best sample
    from scipy.optimize import minimize_scalar

    c = np.asarray(center, float)
    t0 = math.atan2(best_pt[1] - c[1], best_pt[0] - c[0])
    d = 4 * np.pi / 64 / max(1.0, math.sqrt(cells / 64))

    def negf(t):
        p = c + radius * np.array([math.cos(t), math.sin(t)])
        return -sign * float(V(p[None, :])[0])

    res = minimize_scalar(negf, bounds=(t0 - d, t0 + d), method="bounded", options={"xatol": 1e-12})
    if -res.fun > best:
        best = float(-res.fun)
        best_pt = c + radius * np.array([math.cos(res.x), math.sin(res.x)])
    bound = max(frozen, best + float(Efun(best_pt[None, :])[0]))
    return best, bound, best_pt, cells


def _bnb_sphere3(V, Lfun, Efun, center, radius, sign, tau, max_cells):
    """Branch and bound of max(sign · V) over a 2-sphere in R^3."""
    if 2 not in _ICO_CACHE:
        _ICO_CACHE[2] = _split_triangles(_split_triangles(_icosahedron()))  # 320 cells
    best, best_pt, frozen, cells = _bnb_loop(
        V, Lfun, Efun, sign, tau, max_cells, _ICO_CACHE[2],
        lambda T: _triangle_cells(T, center, radius), lambda T, split: _split_triangles(T[split]), 4,
    )  # fmt: skip
    # polish: Nelder–Mead in tangent coordinates at the best point
    from scipy.optimize import minimize

    c = np.asarray(center, float)
    u = (best_pt - c) / radius
    a = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(u, a)

    def onsphere(z):
        v = u + z[0] * a + z[1] * b
        return c + radius * v / np.linalg.norm(v)

    res = minimize(
        lambda z: -sign * float(V(onsphere(z)[None, :])[0]),
        np.zeros(2),
        method="Nelder-Mead",
        options={"xatol": 1e-12, "fatol": 1e-15, "initial_simplex": 1e-3 * np.eye(3, 2)},
    )
    if -res.fun > best:
        best, best_pt = float(-res.fun), onsphere(res.x)
    bound = max(frozen, best + float(Efun(best_pt[None, :])[0]))
    return best, bound, best_pt, cells


def _extremum_problem(nav, center, radius, kind):
    """(sign, centre, radius, (V, L, rounding)) of an extremum of ``nav.value`` over a sphere or
    ball, the arguments checked: sign = +1 for ``"max"``, −1 for ``"min"``; V(x) the values,
    L(x, h) :func:`navigation_gradient_bound`, rounding(x) :func:`value_error_bound`."""
    if kind not in ("max", "min"):
        raise InputError("kind", f"must be 'max' or 'min', got {kind!r}")
    c = np.asarray(center, float).reshape(-1)
    radius = float(radius)
    if not (math.isfinite(radius) and radius >= 0):
        raise InputError("radius", f"must be a finite non-negative number, got {radius}")
    fns = (
        lambda x: np.asarray(nav.value(x), float).reshape(-1),
        lambda x, h: navigation_gradient_bound(nav, x, h),
        lambda x: value_error_bound(nav, x),
    )
    return (1.0 if kind == "max" else -1.0), c, radius, fns


def sphere_extremum(
    nav, center, radius, kind: str = "max", *, tau: float = 1e-6, max_cells: int = MAX_CELLS
) -> SphereExtremum:
    """Certified extremum of ``V = nav.value`` over the sphere ``∂B(center, radius)``.

    ``kind`` is ``"max"`` or ``"min"``; ``tau`` the target gap between the certified bound and the
    attained value (see the module docstring for the method). ``radius = 0`` is the point itself.
    """
    sign, c, radius, (V, Lfun, Efun) = _extremum_problem(nav, center, radius, kind)
    n = c.size
    if radius == 0.0 or n == 1:
        pts = c[None, :] if radius == 0.0 else np.array([c - radius, c + radius])
        f = sign * V(pts)
        j = int(np.argmax(f))
        found, pt, cells = float(f[j]), pts[j], pts.shape[0]
        bound = found + float(np.max(Efun(pts)))
        proven = math.isfinite(bound)
    elif n == 2:
        found, bound, pt, cells = _bnb_circle(V, Lfun, Efun, c, radius, sign, tau, max_cells)
        proven = math.isfinite(bound)
    elif n == 3:
        found, bound, pt, cells = _bnb_sphere3(V, Lfun, Efun, c, radius, sign, tau, max_cells)
        proven = math.isfinite(bound)
    else:  # sampled only: Gaussian directions, no certificate
        g = np.random.default_rng(0).standard_normal((20000, n))
        pts = c + radius * g / np.linalg.norm(g, axis=1, keepdims=True)
        f = sign * V(pts)
        j = int(np.argmax(f))
        found, pt, cells, bound, proven = float(f[j]), pts[j], pts.shape[0], math.inf, False
    return SphereExtremum(
        kind=kind,
        found=sign * found,
        bound=sign * bound,
        point=np.asarray(pt, float),
        cells=int(cells),
        proven=bool(proven),
    )


def _ball_cells(center, rm, ang, n):
    """Sample points and covering radii of the polar cells {ρ u : ρ ∈ [a, b], u ∈ cell} of a ball.

    ``rm`` = (a, b) arrays; ``ang`` the angular cells (2-D: (θ, half-angle); 3-D: (m, 3, 3)
    spherical triangles). The sample point is s = c + ρ_m u_c (ρ_m = (a + b)/2, u_c the cell's
    centre direction); every point y = c + ρ v of the cell has
    ‖y − s‖² = (ρ_m − ρ)² + ρ_m ρ ‖u_c − v‖², convex in ρ (largest at ρ ∈ {a, b}) and increasing
    in ‖u_c − v‖, which is at most q = the largest chord from u_c to the cell's vertices (2-D:
    2 sin(half/2); 3-D: the cap argument of the sphere cells). So h = max_{ρ ∈ {a, b}}
    √((ρ_m − ρ)² + ρ_m ρ q²), written without the cancellation of the law of cosines."""
    a, b = rm
    if n == 2:
        theta, half = ang
        u = np.stack([np.cos(theta), np.sin(theta)], 1)
        q = 2.0 * np.sin(half / 2.0)
    else:
        u = ang.sum(axis=1)
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        q = np.max(np.linalg.norm(ang - u[:, None, :], axis=2), axis=1)
    r = 0.5 * (a + b)
    h = np.sqrt(np.maximum((r - a) ** 2 + r * a * q**2, (b - r) ** 2 + r * b * q**2))
    return center + r[:, None] * u, h * (1 + 1e-12), q


def _bnb_interval(V, Lfun, Efun, center, radius, sign, tau, max_cells):
    """Branch and bound of max(sign · V) over the interval [c − r, c + r] (1-D closed ball):
    cells [a, b] with sample point (a + b)/2 and covering radius (b − a)/2, split in halves."""
    ends = center[None, :] + np.array([[-radius], [radius]])
    f = sign * V(ends)
    j = int(np.argmax(f))
    a = center[0] + radius * (np.arange(64) / 32.0 - 1.0)

    def refine(ab, split):
        a, b = ab[0][split], ab[1][split]
        mid = 0.5 * (a + b)
        return np.concatenate([a, mid]), np.concatenate([mid, b])

    best, best_pt, frozen, cells = _bnb_loop(
        V, Lfun, Efun, sign, tau, max_cells, (a, a + radius / 32.0),
        lambda ab: ((0.5 * (ab[0] + ab[1]))[:, None], 0.5 * (ab[1] - ab[0]) * (1 + 1e-12)),
        refine, 2, float(f[j]), ends[j].copy(), 2,
    )  # fmt: skip
    bound = max(frozen, best + float(Efun(best_pt[None, :])[0]))
    return best, bound, best_pt, cells


def _bnb_ball(V, Lfun, Efun, center, radius, sign, tau, max_cells, start=None):
    """Branch and bound of max(sign · V) over the closed ball B̄(center, radius) in R² or R³,
    over polar cells (:func:`_ball_cells`); a cell is split across its longer side (radially in
    two, or angularly: 2-D in two arcs, 3-D in four triangles). Returns (found, bound, point,
    cells); ``found`` is attained at ``point`` (a point of the ball). ``start`` = (sign · V(p), p)
    for a point p of the ball already known."""
    n = center.size
    if n == 1:
        return _bnb_interval(V, Lfun, Efun, center, radius, sign, tau, max_cells)
    if n == 2:
        m = 64
        ang = ((np.arange(m) + 0.5) * (2 * np.pi / m), np.full(m, np.pi / m))
        boundary = center + radius * np.stack([np.cos(ang[0]), np.sin(ang[0])], 1)
    else:
        if 2 not in _ICO_CACHE:
            _ICO_CACHE[2] = _split_triangles(_split_triangles(_icosahedron()))
        ang = _ICO_CACHE[2]
        m = ang.shape[0]
        boundary = _triangle_cells(ang, center, radius)[0]
    # the sphere's sample points (and the polished extremum on the sphere, ``start``) start the
    # best value: the extremum of V over a ball usually lies on its sphere
    f = sign * V(boundary)
    j = int(np.argmax(f))
    best, best_pt, cells = float(f[j]), boundary[j].copy(), m
    if start is not None and start[0] > best:
        best, best_pt = float(start[0]), np.asarray(start[1], float).copy()
    shells = 4
    a = np.repeat(np.arange(shells) / shells * radius, m)
    b = np.repeat((np.arange(shells) + 1) / shells * radius, m)
    b[-m:] = radius
    if n == 2:
        ang = (np.tile(ang[0], shells), np.tile(ang[1], shells))
    else:
        ang = np.tile(ang, (shells, 1, 1))

    def geometry(cells):
        pts, h, _ = _ball_cells(center, cells[:2], cells[2], n)
        return pts, h

    def refine(cells, split):
        a, b = cells[0][split], cells[1][split]
        ang = (cells[2][0][split], cells[2][1][split]) if n == 2 else cells[2][split]
        q = _ball_cells(center, (a, b), ang, n)[2]
        ra = (b - a) >= b * q  # radial split: [a, mid], [mid, b] with the same angular cell
        rb = ~ra
        mid = 0.5 * (a + b)
        na, nb = [a[ra], mid[ra]], [mid[ra], b[ra]]
        if n == 2:
            th, hf = ang
            nth = [th[ra], th[ra], th[rb] - hf[rb] / 2, th[rb] + hf[rb] / 2]
            nhf = [hf[ra], hf[ra], hf[rb] / 2, hf[rb] / 2]
            na += [a[rb], a[rb]]
            nb += [b[rb], b[rb]]
            ang = (np.concatenate(nth), np.concatenate(nhf))
        else:
            na.append(np.repeat(a[rb], 4))
            nb.append(np.repeat(b[rb], 4))
            ang = np.concatenate([ang[ra], ang[ra], _split_triangles(ang[rb])])
        return np.concatenate(na), np.concatenate(nb), ang

    best, best_pt, frozen, cells = _bnb_loop(
        V, Lfun, Efun, sign, tau, max_cells, (a, b, ang), geometry, refine, 4, best, best_pt, cells
    )
    bound = max(frozen, best + float(Efun(best_pt[None, :])[0]))
    return best, bound, best_pt, cells


def ball_extremum(
    nav, center, radius, kind: str = "max", *, tau: float = 1e-6, max_cells: int = MAX_CELLS
) -> SphereExtremum:
    """Certified extremum of ``V = nav.value`` over the closed ball ``B̄(center, radius)`` (the
    set a sampled switch state lies in): branch and bound over polar cells with the same
    gradient bound and rounding allowance as :func:`sphere_extremum` (module docstring,
    "How (19s) is proven"). ``radius = 0`` is the point itself; 1-D: the interval, by the same
    branch and bound over sub-intervals (sample point the midpoint, covering radius the
    half-width); n ≥ 4: sampled only, not proven."""
    sign, c, radius, (V, Lfun, Efun) = _extremum_problem(nav, center, radius, kind)
    n = c.size
    if radius == 0.0:
        return sphere_extremum(nav, c, 0.0, kind, tau=tau, max_cells=max_cells)
    if n > 3:
        g = np.random.default_rng(0).standard_normal((20000, n))
        rr = radius * np.random.default_rng(1).uniform(0, 1, 20000) ** (1 / n)
        pts = c + rr[:, None] * g / np.linalg.norm(g, axis=1, keepdims=True)
        f = sign * V(pts)
        j = int(np.argmax(f))
        return SphereExtremum(kind, sign * float(f[j]), sign * math.inf, pts[j], 20000, False)
    on_sphere = sphere_extremum(nav, c, radius, kind, tau=tau, max_cells=max_cells)
    found, bound, pt, cells = _bnb_ball(
        V, Lfun, Efun, c, radius, sign, tau, max_cells,
        start=(sign * on_sphere.found, on_sphere.point),
    )  # fmt: skip
    cells += on_sphere.cells
    proven = bool(math.isfinite(bound))
    return SphereExtremum(kind, sign * found, sign * bound, np.asarray(pt, float), cells, proven)


# ------------------------------------------------------------------ report objects
@dataclass
class ConditionResult:
    """One condition over all waypoints: ``margins[i − 1]`` belongs to waypoint ``i``.

    ``holds`` is True when every margin is ``≥ 0`` (``> 0`` when ``strict``) and, for (19), every
    waypoint is proven. ``details`` carries the parts of each margin (per waypoint dicts).
    """

    name: str
    statement: str
    strict: bool
    margins: list[float]
    details: list[dict] = field(default_factory=list)
    proven: list[bool] | None = None
    #: per waypoint, whether it holds, where the condition mixes strict and non-strict parts (5)
    holds_at: list[bool] | None = None

    def _ok(self, m: float, i: int | None = None) -> bool:
        if self.holds_at is not None and i is not None:
            return bool(self.holds_at[i])
        return bool(m > 0) if self.strict else bool(m >= 0)

    @property
    def holds(self) -> bool:
        ok = all(self._ok(m, i) for i, m in enumerate(self.margins))
        if self.proven is not None:
            ok = ok and all(self.proven)
        return ok

    @property
    def margin(self) -> float:
        return float(min(self.margins)) if self.margins else math.inf

    @property
    def worst_waypoint(self) -> int | None:
        return int(np.argmin(self.margins)) + 1 if self.margins else None

    @property
    def failing_waypoints(self) -> list[int]:
        out = []
        for i, m in enumerate(self.margins):
            bad = not self._ok(m, i) or (self.proven is not None and not self.proven[i])
            if bad:
                out.append(i + 1)
        return out

    def to_dict(self, per_waypoint: bool = False) -> dict:
        d = {
            "holds": self.holds,
            "margin": _num(self.margin),
            "worst_waypoint": self.worst_waypoint,
            "strict": self.strict,
            "statement": self.statement,
        }
        if per_waypoint:
            d["margins"] = [_num(m) for m in self.margins]
            d["details"] = self.details
        return d


def _num(x: float):
    x = float(x)
    return x if math.isfinite(x) else (None if math.isnan(x) else ("inf" if x > 0 else "-inf"))


@dataclass
class PlanReport:
    """Conditions (5), (14), (15), (16), (19) and the spacing of a plan, with per-waypoint margins.

    ``report.table()`` is a readable table; ``report.to_dict()`` the ``conditions`` object of
    ``srhc plan --json`` (``{"(5)": {"holds", "margin", "worst_waypoint", ...}, ...}``);
    ``report.to_dict(per_waypoint=True)`` adds the margins and their parts per waypoint.
    """

    conditions: dict[str, ConditionResult]
    n_waypoints: int
    seconds: float = math.nan

    @property
    def holds(self) -> bool:
        return all(c.holds for c in self.conditions.values())

    def __getitem__(self, name: str) -> ConditionResult:
        return self.conditions[name]

    def to_dict(self, per_waypoint: bool = False) -> dict:
        return {k: c.to_dict(per_waypoint) for k, c in self.conditions.items()}

    def table(self) -> str:
        rows = [("condition", "holds", "margin", "worst", "statement")]
        for name, c in self.conditions.items():
            rows.append(
                (
                    name,
                    "yes" if c.holds else "NO",
                    f"{c.margin:.4g}",
                    str(c.worst_waypoint),
                    c.statement,
                )
            )
        w = [max(len(r[j]) for r in rows) for j in range(4)]
        lines = ["  ".join(r[j].ljust(w[j]) for j in range(4)) + "  " + r[4] for r in rows]
        lines.insert(1, "-" * len(lines[0]))
        bad = {k: c.failing_waypoints for k, c in self.conditions.items() if not c.holds}
        for k, ws in bad.items():
            lines.append(f"{k} fails at waypoint(s) {ws}")
        return "\n".join(lines)

    def waypoint_table(self) -> str:
        """Margins of every condition per waypoint (one row per waypoint)."""
        names = list(self.conditions)
        lines = ["wp  " + "  ".join(f"{k:>11}" for k in names)]
        for i in range(self.n_waypoints):
            lines.append(
                f"{i + 1:<3} " + "  ".join(f"{self.conditions[k].margins[i]:>11.4g}" for k in names)
            )
        return "\n".join(lines)


# ------------------------------------------------------------------ the analysis
def _domain_arrays(domains, n: int):
    C, R, E = [], [], []
    for j, d in enumerate(domains):
        c = np.asarray(
            getattr(d, "center", None) if not isinstance(d, dict) else d["center"], float
        )
        r = float(d.R if not isinstance(d, dict) else d["R"])
        e = float(d.eps if not isinstance(d, dict) else d["eps"])
        if c.shape != (n,) or not np.all(np.isfinite(c)):
            raise InputError(f"domains[{j}].center", f"must be {n} finite numbers")
        if not (math.isfinite(r) and math.isfinite(e) and 0 < e < r):
            raise InputError(f"domains[{j}]", f"needs 0 < eps < R, got eps={e}, R={r}")
        C.append(c)
        R.append(r)
        E.append(e)
    if not C:
        raise InputError("domains", "the plan has no domains")
    return np.array(C), np.array(R), np.array(E)


def ball_conditions(C, R, E, prev_c, prev_e, qc, qr, wc, wr) -> dict:
    """The closed-form parts of the certificate for domains (centres C (N, n), radii R, ε E) after
    the previous centres ``prev_c`` with ε ``prev_e`` (ε_0 = 0 for a point start), against closed
    obstacle balls (qc, qr) and the open workspace ball (wc, wr); module docstring for each
    reading. Arrays (N,): ``"(14)"``, ``"(15)"``, ``"(16)"``, ``"(5)"`` (the margins),
    ``"holds5"`` (the annulus parts hold at ≥ 0, the sphere parts at > 0), ``"segments"``, and
    their parts (``obstacles14``, ``workspace``, ``nearest_obstacle``, ``outer15``, ``inner15``,
    ``in_inner``, ``in_outer``, ``disjoint``, ``annulus_obstacles``, ``segment_obstacles``,
    ``segment_workspace``). The planner's own check (:func:`srhc_drake.domains.condition_margins`)
    and :func:`certify_domains` both use it."""
    C, R, E = np.asarray(C, float), np.asarray(R, float), np.asarray(E, float)
    prev_c, prev_e = np.asarray(prev_c, float), np.asarray(prev_e, float)
    qc = np.asarray(qc, float).reshape(-1, C.shape[1])
    qr = np.asarray(qr, float).reshape(-1)
    wc = np.asarray(wc, float)
    N = C.shape[0]
    d = np.linalg.norm(C - prev_c, axis=1)
    # (14): open ball B(x_i, R_i) against closed obstacles and inside the open workspace
    ws = wr - np.linalg.norm(C - wc, axis=1) - R
    if qr.size:
        dq = np.linalg.norm(C[:, None, :] - qc[None], axis=2)
        obs14 = np.min(dq - qr - R[:, None], axis=1)
        # annulus misses the obstacle: outside B(x_i, R_i) or wholly inside the ε-ball
        ann = np.maximum(dq - qr - R[:, None], E[:, None] - dq - qr)
        obs5 = np.min(ann, axis=1)
        worst_obs = np.argmin(dq - qr - R[:, None], axis=1)
    else:
        obs14 = obs5 = np.full(N, np.inf)
        worst_obs = np.full(N, -1)
    m14 = np.minimum(obs14, ws)

    # (15)
    outer15 = R - d - prev_e
    inner15 = d - prev_e - E
    m15 = np.minimum(outer15, inner15)

    # (16)/(5): the sphere N_{i−1} (or the point x_0) inside the open annulus D_i
    in_inner = np.abs(d - prev_e) - E
    in_outer = R - d - prev_e
    m16 = np.minimum(in_inner, in_outer)
    disjoint = np.maximum(d - prev_e - E, np.abs(prev_e - E) - d)
    m5 = np.minimum.reduce([obs5, ws, m16, disjoint])
    # the open annulus may touch a closed obstacle or the workspace boundary (≥ 0); the closed
    # sphere N_{i−1} must lie strictly inside it and miss N_i (> 0)
    holds5 = (obs5 >= 0) & (ws >= 0) & (m16 > 0) & (disjoint > 0)

    # segments: dist(q_j, [x_{i−1}, x_i]) − r_j and R_W − max of the end points' ‖x − c_W‖
    mseg_ws = wr - np.maximum(np.linalg.norm(prev_c - wc, axis=1), np.linalg.norm(C - wc, axis=1))
    if qr.size:
        dseg = segment_distance(prev_c[:, None, :], C[:, None, :], qc[None])
        mseg_obs = np.min(dseg - qr, axis=1)
    else:
        mseg_obs = np.full(N, np.inf)
    mseg = np.minimum(mseg_ws, mseg_obs)
    return {
        "(14)": m14, "(15)": m15, "(16)": m16, "(5)": m5, "holds5": holds5, "segments": mseg,
        "obstacles14": obs14, "workspace": ws, "nearest_obstacle": worst_obs,
        "outer15": outer15, "inner15": inner15, "in_inner": in_inner, "in_outer": in_outer,
        "disjoint": disjoint, "annulus_obstacles": obs5,
        "segment_obstacles": mseg_obs, "segment_workspace": mseg_ws,
    }  # fmt: skip


def certify_domains(
    scenario,
    domains,
    *,
    k: float | None = None,
    beta_scale: float | None = None,
    V=None,
    start=None,
    gamma_slope: float | None = None,
    spacing: float | None = None,
    start_eps: float = 0.0,
    max_cells: int = MAX_CELLS,
    sampled: bool = False,
) -> PlanReport:
    """Check (5), (14), (15), (16), (19), the spacing and the segments for a list of domains
    (``Domain`` objects or dicts with ``center``, ``R``, ``eps``) against ``scenario``'s obstacles
    and workspace, starting from ``start`` (default the scenario's start). ``V`` is a
    :class:`~srhc_drake.navigation.NavigationFunction` (default: the one of the scenario's sphere
    world with exponent ``k`` and normalization ``beta_scale``). γ(r) = ``gamma_slope`` · r,
    d = ``spacing`` (defaults from ``scenario.planner``). ``start_eps``: ε_0, the radius of the
    sphere N_0 the run starts on (0: the point start; a plan made at a switch starts on the
    reached ε-sphere). ``sampled``: also (19s), the condition of sampled execution (its switch
    states lie in the closed ε-balls, module docstring)."""
    import time

    t0 = time.perf_counter()
    n = int(scenario.n)
    C, R, E = _domain_arrays(domains, n)
    x0 = scenario.start_array if start is None else np.asarray(start, float).reshape(n)
    goal = scenario.goal_array
    if V is None:
        V = value_function(scenario, k, beta_scale)
    gs = float(scenario.planner.gamma_slope if gamma_slope is None else gamma_slope)
    dmax = float(scenario.planner.spacing if spacing is None else spacing)
    N = C.shape[0]
    prev_c = np.vstack([x0[None, :], C[:-1]])
    prev_e = np.concatenate([[float(start_eps)], E[:-1]])
    d = np.linalg.norm(C - prev_c, axis=1)

    b = ball_conditions(
        C, R, E, prev_c, prev_e, scenario.obstacle_centers, scenario.obstacle_radii,
        scenario.workspace_center, scenario.workspace.radius,
    )  # fmt: skip
    m14, m15, m16, m5, holds5, mseg = (
        b["(14)"],
        b["(15)"],
        b["(16)"],
        b["(5)"],
        b["holds5"],
        b["segments"],
    )
    det14 = [
        {
            "obstacles": float(b["obstacles14"][i]),
            "workspace": float(b["workspace"][i]),
            "nearest_obstacle": int(b["nearest_obstacle"][i]),
        }
        for i in range(N)
    ]
    det15 = [{"outer": float(b["outer15"][i]), "inner": float(b["inner15"][i])} for i in range(N)]
    det5 = [
        {
            "annulus_obstacles": float(b["annulus_obstacles"][i]),
            "annulus_workspace": float(b["workspace"][i]),
            "previous_sphere_in_domain": float(m16[i]),
            "spheres_disjoint": float(b["disjoint"][i]),
        }
        for i in range(N)
    ]
    det16 = [{"inner": float(b["in_inner"][i]), "outer": float(b["in_outer"][i])} for i in range(N)]
    detseg = [
        {
            "obstacles": float(b["segment_obstacles"][i]),
            "workspace": float(b["segment_workspace"][i]),
        }
        for i in range(N)
    ]

    # spacing
    msp = dmax - d

    # (19)
    m19, det19, proven19 = _condition19(V, x0, C, E, goal, gs, max_cells)

    conds = {
        "(5)": ConditionResult(
            "(5)",
            STATEMENTS["(5)"],
            True,
            list(map(float, m5)),
            det5,
            holds_at=[bool(h) for h in holds5],
        ),  # fmt: skip
        "(14)": ConditionResult("(14)", STATEMENTS["(14)"], False, list(map(float, m14)), det14),
        "(15)": ConditionResult("(15)", STATEMENTS["(15)"], False, list(map(float, m15)), det15),
        "(16)": ConditionResult("(16)", STATEMENTS["(16)"], True, list(map(float, m16)), det16),
        "(19)": ConditionResult("(19)", STATEMENTS["(19)"], False, m19, det19, proven19),
        "spacing": ConditionResult("spacing", STATEMENTS["spacing"], False, list(map(float, msp))),
        "segments": ConditionResult(
            "segments", STATEMENTS["segments"], True, list(map(float, mseg)), detseg
        ),
    }
    if sampled:
        m19s, det19s, proven19s = _condition19(V, x0, C, E, goal, gs, max_cells, closed_balls=True)
        conds["(19s)"] = ConditionResult(
            "(19s)", STATEMENTS["(19s)"], False, m19s, det19s, proven19s
        )
    return PlanReport(conds, N, time.perf_counter() - t0)


def _condition19(V, x0, C, E, goal, gs, max_cells, closed_balls: bool = False):
    """Per-waypoint certified margins of (19) with the attained-value estimates in the details;
    ``closed_balls``: of (19s), the extrema over the closed ε-balls (:func:`ball_extremum`)
    instead of the spheres N_i."""
    extremum = ball_extremum if closed_balls else sphere_extremum
    what = "ball_" if closed_balls else "N_"
    N = C.shape[0]
    centers = np.vstack([x0[None, :], C])
    radii = np.concatenate([[0.0], E])
    gam = gs * np.linalg.norm(centers[:-1] - goal, axis=1)  # γ(‖x_{i−1} − goal‖), i = 1..N
    tau0 = 1e-3
    mx = [None] + [extremum(V, centers[i], radii[i], "max", tau=tau0, max_cells=max_cells) for i in range(1, N + 1)]  # fmt: skip
    mn = [extremum(V, centers[i], radii[i], "min", tau=tau0, max_cells=max_cells) for i in range(N)]  # fmt: skip
    margins, details, proven = [], [], []
    for i in range(1, N + 1):
        a, b = mx[i], mn[i - 1]
        tau = tau0
        while True:
            cert = -gam[i - 1] - (a.bound - b.bound)
            est = -gam[i - 1] - (a.found - b.found)
            # decided, with the certified margin within 20 % of the attained one
            decided = (cert >= 0 or est < 0) and est - cert <= 0.2 * abs(est)
            if decided or tau <= TAU_MIN or not (a.proven and b.proven):
                break
            tau = max(TAU_MIN, min(tau / 2, 0.05 * abs(est)))
            a = extremum(V, centers[i], radii[i], "max", tau=tau, max_cells=max_cells)
            b = extremum(V, centers[i - 1], radii[i - 1], "min", tau=tau, max_cells=max_cells)
        status = (
            "proven"
            if cert >= 0 and a.proven and b.proven
            else ("violated" if est < 0 else "undecided")
        )
        margins.append(float(cert))
        proven.append(status == "proven")
        details.append(
            {
                "status": status,
                "margin_certified": float(cert),
                "margin_attained": float(est),
                "gamma": float(gam[i - 1]),
                f"max_V_{what}i": {"found": a.found, "bound": a.bound, "point": a.point.tolist()},
                f"min_V_{what}prev": {
                    "found": b.found,
                    "bound": b.bound,
                    "point": b.point.tolist(),
                },
                "cells": a.cells + b.cells,
            }
        )
    return margins, details, proven


def value_function(scenario, k, beta_scale=None):
    """The V the certificate proves (19)/(19s) for: the navigation function of ``scenario``'s
    sphere world with exponent ``k`` and normalization ``beta_scale``."""
    from srhc_drake.navigation import NavigationFunction, SphereWorld

    if k is None or not k > 0:
        raise InputError("k", "the navigation-function exponent k of the plan is needed")
    return NavigationFunction(SphereWorld.from_scenario(scenario), k, beta_scale=beta_scale)


def plan_value_function(scenario, plan):
    """:func:`value_function` with the plan's ``k`` and ``beta_scale``: the V of
    :func:`certify_plan`, which the per-run checks of a run over ``plan`` must use
    (``analysis.runs.check_run(V=...)``) for its verdict to rest on (19)/(19s)."""
    return value_function(scenario, getattr(plan, "k", None), getattr(plan, "beta_scale", None))


def certify_plan(
    scenario, plan, *, V=None, max_cells: int = MAX_CELLS, sampled: bool = False
) -> PlanReport:
    """The certificate of ``plan`` (a :class:`srhc_drake.domains.Plan`, also one read from a plan
    file) for ``scenario`` (module docstring): its domains and start, checked against the
    scenario's obstacles and workspace; ``V`` = the navigation function of the scenario's sphere
    world with the plan's ``k`` and ``beta_scale`` (``V`` overrides it); γ(r) = the plan's
    ``gamma_slope`` · r; the spacing d of ``scenario.planner``; ``sampled``: add (19s) (a plan
    executed at a control rate: :func:`srhc_drake.sampled_design.design_for_rate`)."""
    return certify_domains(
        scenario,
        list(plan.domains),
        k=getattr(plan, "k", None),
        beta_scale=getattr(plan, "beta_scale", None),
        V=V,
        start=getattr(plan, "start", None),
        gamma_slope=getattr(plan, "gamma_slope", None),
        max_cells=max_cells,
        sampled=sampled,
    )
