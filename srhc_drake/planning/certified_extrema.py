"""Certified extrema of the navigation function over spheres and closed balls: the bounds that
conditions (19) and (19s) of the plan certificate (:mod:`srhc_drake.planning.certificate`) rest on.

The paper's (19), ``max_{y ∈ N_i} V(y) − min_{z ∈ N_{i−1}} V(z) ≤ −γ(‖x_{i−1} − x_goal‖)``, and its
sampled form (19s) over the closed ε-balls need the extrema of ``V = φ = γ/(γ^k + β)^(1/k)`` (the
navigation function, :mod:`srhc_drake.planning.navigation`) over a set, with a bound that is proven and not
sampled. :func:`sphere_extremum` bounds ``max`` or ``min`` of ``V`` over a sphere ``∂B(c, ε)`` (the
``N_i`` of (19)), :func:`ball_extremum` over a closed ball ``B̄(c, ε)`` (the set a sampled switch
state lies in, (19s)); each returns a :class:`SphereExtremum`: a value attained at a point of the
set (``found``, the witness ``point``) and a certified bound (``bound``) with
``found ≤ max V ≤ bound`` (``bound ≤ min V ≤ found``) and ``|bound − found| ≤ τ`` unless the cell
budget :data:`MAX_CELLS` runs out. :func:`navigation_gradient_bound` is the rigorous bound on
``‖∇φ‖`` over a ball, :func:`value_error_bound` the rounding allowance of the floating-point ``φ``.

Extrema over a sphere (the bounds of (19))
------------------------------------------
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
Nelder–Mead in tangent coordinates), which can only improve ``found``. The cost grows like
``L/√τ`` cells per circle in 2-D and ``L²/τ`` per sphere in 3-D (first-order bound).

Extrema over a closed ball (the bounds of (19s))
------------------------------------------------
The extrema over a closed ball B̄(c, ε) (:func:`ball_extremum`) are bounded by the same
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
which is added to every certified bound (and to the best value found). For dimensions ``n ≥ 4``
(no cell cover implemented) the extrema are sampled only and reported unproven.

Rounding of φ (:func:`value_error_bound`)
------------------------------------------
``φ`` is evaluated (:func:`srhc_drake.planning.navigation.nav_point`) as ``γ · exp(−L/k)`` with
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
(tests/test_certificate.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from srhc_drake.planning.navigation import NavigationFunction

__all__ = [
    "MAX_CELLS",
    "SphereExtremum",
    "ball_extremum",
    "navigation_gradient_bound",
    "sphere_extremum",
    "value_error_bound",
]

_U = 2.0**-53
#: cell budget of one branch-and-bound run
MAX_CELLS = 400_000


# ------------------------------------------------------------------ rounding of φ
def value_error_bound(nav: NavigationFunction, x: npt.ArrayLike) -> np.ndarray:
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
def navigation_gradient_bound(
    nav: NavigationFunction, centers: npt.ArrayLike, h: npt.ArrayLike
) -> np.ndarray:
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
    :class:`srhc_drake.planning.navigation.NavigationFunction` (uses ``nav.world`` and ``nav.k``).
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
    # fmt: skip on the two tables below: ruff would put one vertex / face per line (32 lines)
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


def _triangle_cells(
    T: np.ndarray, center: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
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


def _bnb_loop(
    V,
    Lfun,
    Efun,
    sign,
    tau,
    max_cells,
    cells,
    geometry,
    refine,
    fan,
    best=-np.inf,
    best_pt=None,
    count=0,
):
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
        V,
        Lfun,
        Efun,
        sign,
        tau,
        max_cells,
        _ICO_CACHE[2],
        lambda T: _triangle_cells(T, center, radius),
        lambda T, split: _split_triangles(T[split]),
        4,
    )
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

    def objective(z: np.ndarray) -> float:
        return -sign * float(V(onsphere(z)[None, :])[0])

    res = minimize(
        objective,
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
    nav: NavigationFunction,
    center: npt.ArrayLike,
    radius: float,
    kind: str = "max",
    *,
    tau: float = 1e-6,
    max_cells: int = MAX_CELLS,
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
        V,
        Lfun,
        Efun,
        sign,
        tau,
        max_cells,
        (a, a + radius / 32.0),
        lambda ab: ((0.5 * (ab[0] + ab[1]))[:, None], 0.5 * (ab[1] - ab[0]) * (1 + 1e-12)),
        refine,
        2,
        float(f[j]),
        ends[j].copy(),
        2,
    )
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
        ang: tuple[np.ndarray, np.ndarray] | np.ndarray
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
    nav: NavigationFunction,
    center: npt.ArrayLike,
    radius: float,
    kind: str = "max",
    *,
    tau: float = 1e-6,
    max_cells: int = MAX_CELLS,
) -> SphereExtremum:
    """Certified extremum of ``V = nav.value`` over the closed ball ``B̄(center, radius)`` (the
    set a sampled switch state lies in): branch and bound over polar cells with the same
    gradient bound and rounding allowance as :func:`sphere_extremum` (module docstring,
    "Extrema over a closed ball"). ``radius = 0`` is the point itself; 1-D: the interval, by the
    same branch and bound over sub-intervals (sample point the midpoint, covering radius the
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
        V,
        Lfun,
        Efun,
        c,
        radius,
        sign,
        tau,
        max_cells,
        start=(sign * on_sphere.found, on_sphere.point),
    )
    cells += on_sphere.cells
    proven = bool(math.isfinite(bound))
    return SphereExtremum(kind, sign * found, sign * bound, np.asarray(pt, float), cells, proven)
