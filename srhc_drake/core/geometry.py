"""Euclidean geometry shared by the engine, the planner, the baselines and the analysis.

Rounding of a distance
----------------------
A distance ‖x − c‖ = √(Σᵢ (xᵢ − cᵢ)²) in n coordinates, evaluated in binary64 in any order of the
sum (the kernels' loop, NumPy's ``linalg.norm``, a BLAS dot), has a relative error of at most
(n/2 + 1)·u + O(u²), u = 2⁻⁵³ (n roundings of the differences and squares accumulate to γₙ in the
sum, halved by the square root, plus the root's own rounding; Higham, *Accuracy and Stability of
Numerical Algorithms*, §3.1). Two evaluations therefore agree to the relative tolerance
:func:`radius_rtol` — the one comparisons of radii computed in different places (the engine's
r_max and exit radii against a norm taken afterwards) may use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from srhc_drake.core.jit import kernel, kernel_array

__all__ = [
    "Domain",
    "radius_rtol",
    "dist",
    "dist2",
    "dist3",
    "dist3sq",
    "dist_sq",
    "ball_clearance",
    "ball_clearance3",
    "radial_variance",
    "point_segment_distance",
    "segment_nearest",
    "law_row_radius",
    "radial_row",
    "clearance",
    "boundary_gaps",
    "segment_distance",
]

_U = 2.0**-53


def radius_rtol(n: int) -> float:
    """Relative tolerance (n + 2)·2⁻⁵³ (with a factor 2 for the O(u²) terms) within which two
    binary64 evaluations of a Euclidean distance in n coordinates agree (module docstring)."""
    return 2.0 * (n + 2) * _U


@dataclass(frozen=True)
class Domain:
    """Annulus ``D = {eps < ‖x − center‖ < R}``; ``N = ∂B(center, eps)`` is its target sphere.

    The one domain record of the project (plans, the Drake horizon, the batch engine). ``index`` is
    its global index in a run (−1 outside one) and ``is_goal`` says it is the goal domain (centred
    at the goal with ε = the goal tolerance); both are set by the planner system. Immutable: the
    centre is a read-only copy, so Drake's clone of an abstract value holding it is a reference.
    Equal records describe the same annulus with the same index and goal flag.
    """

    center: np.ndarray
    R: float
    eps: float
    index: int = -1
    is_goal: bool = False

    def __post_init__(self):
        object.__setattr__(self, "center", np.array(self.center, dtype=float, order="C"))
        object.__setattr__(self, "R", float(self.R))
        object.__setattr__(self, "eps", float(self.eps))
        object.__setattr__(self, "index", int(self.index))
        object.__setattr__(self, "is_goal", bool(self.is_goal))
        self.center.setflags(write=False)

    def to_dict(self) -> dict:
        return {"center": self.center.tolist(), "R": self.R, "eps": self.eps}

    @classmethod
    def from_dict(cls, d: dict) -> Domain:
        return cls(center=np.asarray(d["center"], float), R=float(d["R"]), eps=float(d["eps"]))

    def __eq__(self, other):
        if not isinstance(other, Domain):
            return NotImplemented
        return (
            self.R == other.R
            and self.eps == other.eps
            and self.index == other.index
            and self.is_goal == other.is_goal
            and np.array_equal(self.center, other.center)
        )

    def __hash__(self):
        return hash((tuple(self.center.tolist()), self.R, self.eps, self.index, self.is_goal))

    def __deepcopy__(self, memo):
        return self


# ------------------------------------------------------------------ numba kernels
@kernel(inline=True)
def dist2(x, c):
    r2 = 0.0
    for j in range(x.shape[0]):
        d = x[j] - c[j]
        r2 += d * d
    return r2


@kernel(inline=True)
def dist(x, c):
    return math.sqrt(dist2(x, c))


@kernel(inline=True)
def radial_variance(x, c, r, a, iso, s2):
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


@kernel(inline=True)
def ball_clearance(x, obs_c, obs_r, ws_c, ws_r):
    """min(R_W − ‖x − c_W‖, min_j ‖x − c_j‖ − r_j) (ws_r ≤ 0: no workspace term)."""
    n = x.shape[0]
    best = math.inf
    if ws_r > 0.0:
        best = ws_r - dist(x, ws_c)
    for j in range(obs_r.shape[0]):
        d2 = 0.0
        for i in range(n):
            d = x[i] - obs_c[j, i]
            d2 += d * d
        v = math.sqrt(d2) - obs_r[j]
        if v < best:
            best = v
    return best


@kernel(inline=True)
def dist3sq(x0, x1, x2, c0, c1, c2):
    d0 = x0 - c0
    d1 = x1 - c1
    d2 = x2 - c2
    return d0 * d0 + d1 * d1 + d2 * d2


@kernel(inline=True)
def dist_sq(n3, x0, x1, x2, c0, c1, c2):
    """:func:`dist3sq`, without the third coordinate in 2-D (where it adds an exact zero)."""
    d0 = x0 - c0
    d1 = x1 - c1
    if n3:
        d2 = x2 - c2
        return d0 * d0 + d1 * d1 + d2 * d2
    return d0 * d0 + d1 * d1


@kernel(inline=True)
def dist3(x0, x1, x2, c0, c1, c2):
    return math.sqrt(dist3sq(x0, x1, x2, c0, c1, c2))


@kernel(inline=True)
def ball_clearance3(x0, x1, x2, obs_c, obs_r, ws_c, ws_r):
    """:func:`ball_clearance` on scalar coordinates (obs_c, ws_c padded to 3 columns)."""
    best = math.inf
    if ws_r > 0.0:
        best = ws_r - dist3(x0, x1, x2, ws_c[0], ws_c[1], ws_c[2])
    for j in range(obs_r.shape[0]):
        v = dist3(x0, x1, x2, obs_c[j, 0], obs_c[j, 1], obs_c[j, 2]) - obs_r[j]
        if v < best:
            best = v
    return best


@kernel(inline=True)
def law_row_radius(X, i, c, R, closed, U):
    """r = ‖X[i] − c‖ for a radial law u = scale (x − c) written into row i of U: at the centre
    (r = 0, no direction) U[i] = 0 and 0 is returned; outside the ball of radius R (r ≥ R, or
    r > R when ``closed``, where the law is undefined) and for a NaN point U[i] = NaN and NaN is
    returned. Otherwise U[i] is left to the caller (:func:`radial_row`): ``not r > 0`` says it is
    written."""
    r = dist(X[i], c)
    if r == 0.0:
        for k in range(X.shape[1]):
            U[i, k] = 0.0
        return 0.0
    if not (r < R or (closed and r == R)):
        for k in range(X.shape[1]):
            U[i, k] = math.nan
        return math.nan
    return r


@kernel(inline=True)
def radial_row(X, i, c, scale, U):
    """U[i] = scale (X[i] − c): a radial field about c at the point X[i]."""
    for k in range(X.shape[1]):
        U[i, k] = scale * (X[i, k] - c[k])


@kernel(inline=True)
def segment_nearest(p, q, c):
    """``(s, ‖q − p‖², ⟨c − p, q − p⟩, ‖p + s(q − p) − c‖²)``: the point p + s(q − p) of the
    segment [p, q] nearest to the point c, s = clip(⟨c − p, q − p⟩ / ‖q − p‖², 0, 1) (s = 0 for
    a degenerate segment), and its squared distance to c."""
    n = p.shape[0]
    dd = 0.0
    num = 0.0
    for i in range(n):
        di = q[i] - p[i]
        dd += di * di
        num += (c[i] - p[i]) * di
    s = num / dd if dd > 0.0 else 0.0
    if s < 0.0:
        s = 0.0
    elif s > 1.0:
        s = 1.0
    r2 = 0.0
    for i in range(n):
        e = p[i] + s * (q[i] - p[i]) - c[i]
        r2 += e * e
    return s, dd, num, r2


@kernel(inline=True)
def point_segment_distance(p, q, c):
    """Distance from the point c to the segment [p, q]: ‖p + s(q − p) − c‖ with
    s = clip(⟨c − p, q − p⟩ / ‖q − p‖², 0, 1) (s = 0 for a degenerate segment;
    :func:`segment_nearest`)."""
    return math.sqrt(segment_nearest(p, q, c)[3])


@kernel(propagate=True)
def _clearance_rows(X, obs_c, obs_r, ws_c, ws_r, out):
    for p in range(X.shape[0]):
        out[p] = ball_clearance(X[p], obs_c, obs_r, ws_c, ws_r)


@kernel
def _segment_distance_rows(P, Q, C, out):
    for p in range(P.shape[0]):
        out[p] = point_segment_distance(P[p], Q[p], C[p])


def clearance(
    x: npt.ArrayLike,
    obs_c: npt.ArrayLike,
    obs_r: npt.ArrayLike,
    ws_c: npt.ArrayLike | None = None,
    ws_r: float = 0.0,
) -> np.ndarray:
    """:func:`ball_clearance` at the points ``x`` (..., n): the signed distance
    min(R_W − ‖x − c_W‖, min_j ‖x − c_j‖ − r_j) to the complement of the free space (positive in
    W \\ O; no workspace term when ``ws_r`` ≤ 0)."""
    x = np.asarray(x, dtype=float)
    n = x.shape[-1]
    X = kernel_array(x.reshape(-1, n))
    oc = kernel_array(np.asarray(obs_c, dtype=float).reshape(-1, n))
    orad = kernel_array(np.asarray(obs_r, dtype=float).reshape(-1))
    wc = np.zeros(n) if ws_c is None else kernel_array(ws_c)
    out = np.empty(X.shape[0])
    _clearance_rows(X, oc, orad, wc, float(ws_r), out)
    return out.reshape(x.shape[:-1])


def boundary_gaps(
    x: npt.ArrayLike, obs_c: npt.ArrayLike, obs_r: npt.ArrayLike, ws_c: npt.ArrayLike, ws_r: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(gap_O, gap_W)`` at the points ``x`` (..., n): ``gap_O = min_j ‖x − c_j‖ − r_j``, the
    distance to the nearest obstacle (``inf`` when there is none), and ``gap_W = R_W − ‖x − c_W‖``,
    the distance to the workspace boundary ∂W, taken apart (:func:`clearance` is their minimum).
    The buffers of a sampled-data design keep different pads from each (docs/sensing.md,
    Proposition 2)."""
    x = np.asarray(x, dtype=float)
    n = x.shape[-1]
    X = x.reshape(-1, n)
    gw = ws_r - np.linalg.norm(X - np.asarray(ws_c, dtype=float), axis=1)
    oc = np.asarray(obs_c, dtype=float).reshape(-1, n)
    if oc.shape[0]:
        go = np.linalg.norm(X[:, None, :] - oc[None], axis=2)
        go = np.min(go - np.asarray(obs_r, dtype=float).reshape(-1)[None, :], axis=1)
    else:
        go = np.full(X.shape[0], math.inf)
    return go.reshape(x.shape[:-1]), gw.reshape(x.shape[:-1])


def segment_distance(p: npt.ArrayLike, q: npt.ArrayLike, c: npt.ArrayLike) -> np.ndarray:
    """:func:`point_segment_distance` from the points ``c`` to the segments ``[p, q]``, broadcast
    over the leading axes of (..., n) arrays."""
    p, q, c = np.broadcast_arrays(
        np.asarray(p, dtype=float), np.asarray(q, dtype=float), np.asarray(c, dtype=float)
    )
    n = p.shape[-1]
    shape = p.shape[:-1]
    P, Q, C = (np.ascontiguousarray(a.reshape(-1, n)) for a in (p, q, c))
    out = np.empty(P.shape[0])
    _segment_distance_rows(P, Q, C, out)
    return out.reshape(shape)
