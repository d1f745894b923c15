"""Certified clearance of a world of shapes: the one home of point-to-obstacle distance.

For a :class:`World` of obstacles O_1, ..., O_m (:mod:`srhc_drake.world.shapes`) and a workspace
W (free space inside), :meth:`World.clearance_parts` returns at each point x

* ``gap_O(x) = min_j φ_j(x)``, φ_j the signed distance to O_j (positive outside, −(distance to
  ∂O_j) inside), ``inf`` with no obstacle;
* ``gap_W(x) = −φ_W(x)``, the signed distance to ∂W (positive inside W), ``inf`` with no workspace;
* the index of the obstacle attaining gap_O (the first on a tie; −1 with none or a NaN point);

and :meth:`World.clearance` their minimum, the signed distance to the complement of the free
space W \\ ∪O_j. Outside every obstacle gap_O is the exact distance to the union (a minimum of
distances); inside one it is negative, −(the largest depth into a single shape), which for
overlapping shapes can be smaller in magnitude than the depth into their union: the sign is
always right and the positive values exact, which is what an annulus domain needs (its ball lies
in free space iff the clearance of its centre exceeds its radius).

Formulas (c the centre, R the rotation, q = Rᵀ(x − c) the local coordinates; all exact in real
arithmetic):

* ball: ‖x − c‖ − r;
* box (half sides h): e_k = |q_k| − h_k, φ = ‖max(e, 0)‖ + min(max_k e_k, 0);
* cylinder (3-D, half length ℓ): e_ρ = ‖(q_1, q_2)‖ − r, e_z = |q_3| − ℓ,
  φ = ‖(max(e_ρ, 0), max(e_z, 0))‖ + min(max(e_ρ, e_z), 0);
* capsule: the distance to the segment, p + s(q − p) with s = clip(⟨x − p, q − p⟩/‖q − p‖², 0,
  1), minus r (:func:`srhc_drake.core.geometry.segment_nearest`);
* half-space {ν·x ≤ β}, ‖ν‖ = 1: ν·x − β;
* convex polygon / polytope with unit outward facet normals a_i and offsets b_i:
  s = max_i (a_i·x − b_i); s ≤ 0: φ = s (inside, the depth is the distance to the nearest facet
  plane; redundant rows are farther and never win); s > 0: φ = min over the edges (2-D) or
  facets (3-D) of the distance to it, a facet's being |a·x − b| when the projection of x falls
  inside it and else the least distance to its edges;
* ellipsoid / ellipse: D. Eberly, "Distance from a Point to an Ellipse, an Ellipsoid, or a
  Hyperellipsoid" (Geometric Tools, 2013, rev. 2020), Section 2–3: reflected into the first
  octant and the radii sorted, the closest point is x_k = r_k y_k / (s̄ + r_k) with s̄ the root of
  the strictly decreasing G(s) = Σ_k (r_k z_k / (s + r_k))² − 1 (z = y/e, r_k = (e_k/e_min)²) in
  the bracket [z_min − 1, ‖r∘z‖ − 1] (G ≥ 0 at its left end, ≤ 0 at its right end; [z_min − 1,
  0] inside), found by bisection until the midpoint rounds to an end point; points on a symmetry
  plane take Eberly's closed forms (the closest point off the plane of the smallest axis, or the
  problem one dimension down).

Error bounds (u = 2⁻⁵³; |φ̂(x) − φ(x)| ≤ u (K ‖x‖ + K M), M the shape's size, for finite x):

====================  ==================================  ===============================
shape                 M                                   K
====================  ==================================  ===============================
ball                  ‖c‖ + r                             16
box                   ‖c‖ + ‖h‖                           32
cylinder              ‖c‖ + r + ℓ                         32
capsule               max(‖p‖, ‖q‖) + r                   32
half-space            |β|                                 8
polygon / polytope    max_v ‖v‖ (vertices)                64, plus the polytope's vertex
                                                          error (:class:`Polytope`)
ellipsoid             ‖c‖ + e_max                         256 (e_max / e_min)²
====================  ==================================  ===============================

The first five follow from the usual model of binary64 (each operation exact to a relative u; a
sum or a dot product of n terms to γ_n = nu/(1 − nu); Higham, *Accuracy and Stability of Numerical
Algorithms*, §3.1) applied to the formulas above: the differences x − c carry u(‖x‖ + ‖c‖), a
rotation R with ‖RᵀR − I‖ ≤ 2nu (stored orthonormalised) and its product 3·nu‖x − c‖, the norm
(n/2 + 1)u, with a factor of at least 2 to spare. The polygon and the polytope add the segment
projection (s is exact to a few u, the nearest point moves by at most that times the edge
length). For the ellipsoid the bisection ends with adjacent floats bracketing the root of the
computed G, whose rounding is a few u relative; the root moves by that over G'(s̄), which the
factor (e_max/e_min)² covers for the closest point (the distance is a stationary function of
it); this bound is not proven, and the tests check it against Drake at radius ratios up to 4.
The minimum over shapes adds nothing (|min a_j − min b_j| ≤ max |a_j − b_j|).
:attr:`World.error_bound` is the bound over the world's extent box and
:meth:`World.error_bound_at` the bound at given points.

Spatial index: the signed distance of a set is 1-Lipschitz, so over a grid cell of half diagonal
δ with centre z, φ_j ∈ [φ_j(z) − δ, φ_j(z) + δ]: an obstacle with φ̂_j(z) > min_k φ̂_k(z) + 2δ + 4ε
(ε the error bound) is nearer to no point of the cell than the nearest one there, and the cell's
candidate list keeps the others (in index order). A point in a cell takes the minimum over its
candidates, one outside the grid over all obstacles: the same values as the brute force, bit for
bit, and the same index (a tied obstacle is a candidate).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError
from srhc_drake.core.jit import kernel, kernel_array
from srhc_drake.world.shapes import (
    Ball,
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    Polygon,
    Polytope,
    Shape,
    Workspace,
)

__all__ = [
    "KINDS",
    "U",
    "ShapeSet",
    "World",
    "nearest_obstacle",
    "shape_signed_distance",
    "signed_distance",
]

U = 2.0**-53

#: kernel codes of the shapes
BALL, BOX, POLYGON, CAPSULE, HALFSPACE, ELLIPSOID, CYLINDER, POLYTOPE = range(8)
KINDS = {
    Ball: BALL,
    Box: BOX,
    Polygon: POLYGON,
    Capsule: CAPSULE,
    HalfSpace: HALFSPACE,
    Ellipsoid: ELLIPSOID,
    Cylinder: CYLINDER,
    Polytope: POLYTOPE,
}
#: the error constant K of each kind (module docstring)
_K = {BALL: 16.0, BOX: 32.0, POLYGON: 64.0, CAPSULE: 32.0, HALFSPACE: 8.0, CYLINDER: 32.0}
_K[POLYTOPE] = _K[POLYGON]
_ELLIPSOID_K = 256.0
_BISECTION_CAP = 1100  # > 53 + 1021 + 3: Eberly's bound on the halvings of a double bracket


# ---------------------------------------------------------------- packing
def _pad3(v: np.ndarray) -> list[float]:
    out = [float(t) for t in v]
    return out + [0.0] * (3 - len(out))


def _rot9(R: np.ndarray | None) -> list[float]:
    assert R is not None  # the shapes' __post_init__ set rotation (identity for None)
    M = np.eye(3)
    n = R.shape[0]
    M[:n, :n] = R
    return [float(t) for t in M.reshape(-1)]


def _polygon_params(V: np.ndarray) -> list[float]:
    m = V.shape[0]
    out = [float(m)]
    for i in range(m):
        p, q = V[i], V[(i + 1) % m]
        e = q - p
        nrm = np.array([e[1], -e[0]]) / math.hypot(e[0], e[1])  # outward for CCW
        out += [float(p[0]), float(p[1]), float(nrm[0]), float(nrm[1]), float(nrm @ p)]
    return out


def _pack(shape: Shape) -> tuple[int, list[float], float]:
    """(kind, parameters, error constant K·M and K) of one shape."""
    if isinstance(shape, Polytope) and shape.dim == 2:
        return _pack(shape.polygon)
    kind = KINDS.get(type(shape))
    if kind is None:
        raise InputError("obstacles", f"unknown shape {type(shape).__name__}")
    # isinstance, not the kind: the same test (KINDS maps each class), and mypy narrows it
    if isinstance(shape, Ball):
        return (
            kind,
            _pad3(shape.center) + [shape.radius],
            float(np.linalg.norm(shape.center) + shape.radius),
        )
    if isinstance(shape, Box):
        h = 0.5 * shape.size
        M = float(np.linalg.norm(shape.center) + np.linalg.norm(h))
        return kind, _pad3(shape.center) + _pad3(h) + _rot9(shape.rotation), M
    if isinstance(shape, Polygon):
        V = shape.vertices
        return kind, _polygon_params(V), float(np.max(np.linalg.norm(V, axis=1)))
    if isinstance(shape, Capsule):
        M = float(max(np.linalg.norm(shape.a), np.linalg.norm(shape.b)) + shape.radius)
        return kind, _pad3(shape.a) + _pad3(shape.b) + [shape.radius], M
    if isinstance(shape, HalfSpace):
        return kind, _pad3(shape.normal) + [shape.offset], abs(shape.offset)
    if isinstance(shape, Ellipsoid):
        M = float(np.linalg.norm(shape.center) + float(np.max(shape.radii)))
        return kind, _pad3(shape.center) + _rot9(shape.rotation) + _pad3(shape.radii), M
    if isinstance(shape, Cylinder):
        M = float(np.linalg.norm(shape.center) + shape.radius + 0.5 * shape.length)
        p = _pad3(shape.center) + _rot9(shape.rotation) + [shape.radius, 0.5 * shape.length]
        return kind, p, M
    assert isinstance(shape, Polytope)  # the last of KINDS
    V = shape.vertices
    out = [float(shape.A.shape[0])]
    for a, b in zip(shape.A, shape.b):
        out += [float(a[0]), float(a[1]), float(a[2]), float(b)]
    out.append(float(len(shape.faces)))
    for face, row in zip(shape.faces, shape.face_rows):
        a = shape.A[row]
        out += [float(a[0]), float(a[1]), float(a[2]), float(shape.b[row]), float(len(face))]
        for k in face:
            out += [float(t) for t in V[k]]
    return kind, out, float(np.max(np.linalg.norm(V, axis=1)))


def _error_constants(shape: Shape) -> tuple[float, float, float]:
    """(K, K·M, additive) of the shape's error bound u(K‖x‖ + K M) + additive."""
    kind, _, M = _pack(shape)
    if isinstance(shape, Polytope) and shape.dim == 2:
        kind = POLYGON
    if isinstance(shape, Ellipsoid):
        K = _ELLIPSOID_K * (float(np.max(shape.radii)) / float(np.min(shape.radii))) ** 2
    else:
        K = _K[kind]
    extra = shape.vertex_error if isinstance(shape, Polytope) else 0.0
    return K, K * float(M), extra


# ---------------------------------------------------------------- kernels
@kernel
def _seg_dist(n3, x0, x1, x2, p0, p1, p2, q0, q1, q2):
    """Distance from x to the segment [p, q] (third coordinates ignored unless n3)."""
    d0 = q0 - p0
    d1 = q1 - p1
    d2 = q2 - p2 if n3 else 0.0
    w0 = x0 - p0
    w1 = x1 - p1
    w2 = x2 - p2 if n3 else 0.0
    dd = d0 * d0 + d1 * d1 + d2 * d2
    s = (w0 * d0 + w1 * d1 + w2 * d2) / dd if dd > 0.0 else 0.0
    if s < 0.0:
        s = 0.0
    elif s > 1.0:
        s = 1.0
    e0 = p0 + s * d0 - x0
    e1 = p1 + s * d1 - x1
    e2 = p2 + s * d2 - x2 if n3 else 0.0
    return math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)


@kernel
def _local(P, o, n3, x0, x1, x2):
    """q = Rᵀ(x − c) for c = P[o:o+3], R = P[o+3:o+12] (row-major)."""
    d0 = x0 - P[o]
    d1 = x1 - P[o + 1]
    d2 = x2 - P[o + 2] if n3 else 0.0
    r = o + 3
    q0 = P[r] * d0 + P[r + 3] * d1 + P[r + 6] * d2
    q1 = P[r + 1] * d0 + P[r + 4] * d1 + P[r + 7] * d2
    q2 = P[r + 2] * d0 + P[r + 5] * d1 + P[r + 8] * d2 if n3 else 0.0
    return q0, q1, q2


@kernel
def _ellipse_root(r0, z0, z1, g):
    n0 = r0 * z0
    s0 = z1 - 1.0
    s1 = 0.0 if g < 0.0 else math.sqrt(n0 * n0 + z1 * z1) - 1.0
    s = 0.0
    for _ in range(_BISECTION_CAP):
        s = 0.5 * (s0 + s1)
        if s == s0 or s == s1:
            break
        a = n0 / (s + r0)
        b = z1 / (s + 1.0)
        gs = a * a + b * b - 1.0
        if gs > 0.0:
            s0 = s
        elif gs < 0.0:
            s1 = s
        else:
            break
    return s


@kernel
def _ellipse_dist(e0, e1, y0, y1):
    """Eberly's distance from (y0, y1) ≥ 0 to the ellipse with half axes e0 ≥ e1 > 0."""
    if y1 > 0.0:
        if y0 > 0.0:
            z0 = y0 / e0
            z1 = y1 / e1
            g = z0 * z0 + z1 * z1 - 1.0
            if g == 0.0:
                return 0.0
            r0 = (e0 / e1) * (e0 / e1)
            s = _ellipse_root(r0, z0, z1, g)
            x0 = r0 * y0 / (s + r0)
            x1 = y1 / (s + 1.0)
            return math.sqrt((x0 - y0) * (x0 - y0) + (x1 - y1) * (x1 - y1))
        return abs(y1 - e1)
    numer0 = e0 * y0
    denom0 = e0 * e0 - e1 * e1
    if numer0 < denom0:
        xde0 = numer0 / denom0
        x0 = e0 * xde0
        x1 = e1 * math.sqrt(1.0 - xde0 * xde0)
        return math.sqrt((x0 - y0) * (x0 - y0) + x1 * x1)
    return abs(y0 - e0)


@kernel
def _ellipsoid_root(r0, r1, z0, z1, z2, g):
    n0 = r0 * z0
    n1 = r1 * z1
    s0 = z2 - 1.0
    s1 = 0.0 if g < 0.0 else math.sqrt(n0 * n0 + n1 * n1 + z2 * z2) - 1.0
    s = 0.0
    for _ in range(_BISECTION_CAP):
        s = 0.5 * (s0 + s1)
        if s == s0 or s == s1:
            break
        a = n0 / (s + r0)
        b = n1 / (s + r1)
        c = z2 / (s + 1.0)
        gs = a * a + b * b + c * c - 1.0
        if gs > 0.0:
            s0 = s
        elif gs < 0.0:
            s1 = s
        else:
            break
    return s


@kernel
def _ellipsoid_dist(e0, e1, e2, y0, y1, y2):
    """Eberly's distance from y ≥ 0 to the ellipsoid with half axes e0 ≥ e1 ≥ e2 > 0."""
    if y2 > 0.0:
        if y1 > 0.0:
            if y0 > 0.0:
                z0 = y0 / e0
                z1 = y1 / e1
                z2 = y2 / e2
                g = z0 * z0 + z1 * z1 + z2 * z2 - 1.0
                if g == 0.0:
                    return 0.0
                r0 = (e0 / e2) * (e0 / e2)
                r1 = (e1 / e2) * (e1 / e2)
                s = _ellipsoid_root(r0, r1, z0, z1, z2, g)
                x0 = r0 * y0 / (s + r0)
                x1 = r1 * y1 / (s + r1)
                x2 = y2 / (s + 1.0)
                return math.sqrt(
                    (x0 - y0) * (x0 - y0) + (x1 - y1) * (x1 - y1) + (x2 - y2) * (x2 - y2)
                )
            return _ellipse_dist(e1, e2, y1, y2)
        if y0 > 0.0:
            return _ellipse_dist(e0, e2, y0, y2)
        return abs(y2 - e2)
    denom0 = e0 * e0 - e2 * e2
    denom1 = e1 * e1 - e2 * e2
    numer0 = e0 * y0
    numer1 = e1 * y1
    if numer0 < denom0 and numer1 < denom1:
        xde0 = numer0 / denom0
        xde1 = numer1 / denom1
        discr = 1.0 - xde0 * xde0 - xde1 * xde1
        if discr > 0.0:
            x0 = e0 * xde0
            x1 = e1 * xde1
            x2 = e2 * math.sqrt(discr)
            return math.sqrt((x0 - y0) * (x0 - y0) + (x1 - y1) * (x1 - y1) + x2 * x2)
    return _ellipse_dist(e0, e1, y0, y1)


@kernel
def _ellipsoid_sd(P, o, n3, x0, x1, x2):
    q0, q1, q2 = _local(P, o, n3, x0, x1, x2)
    a0 = P[o + 12]
    a1 = P[o + 13]
    y0 = abs(q0)
    y1 = abs(q1)
    if n3:
        a2 = P[o + 14]
        y2 = abs(q2)
        g = (y0 / a0) * (y0 / a0) + (y1 / a1) * (y1 / a1) + (y2 / a2) * (y2 / a2)
        # sort (radius, coordinate) pairs by decreasing radius
        if a0 < a1:
            a0, a1 = a1, a0
            y0, y1 = y1, y0
        if a1 < a2:
            a1, a2 = a2, a1
            y1, y2 = y2, y1
        if a0 < a1:
            a0, a1 = a1, a0
            y0, y1 = y1, y0
        d = _ellipsoid_dist(a0, a1, a2, y0, y1, y2)
    else:
        g = (y0 / a0) * (y0 / a0) + (y1 / a1) * (y1 / a1)
        if a0 < a1:
            a0, a1 = a1, a0
            y0, y1 = y1, y0
        d = _ellipse_dist(a0, a1, y0, y1)
    return -d if g < 1.0 else d


@kernel
def _face_dist(P, o, x0, x1, x2):
    """Distance from x to a planar convex face stored at P[o:] as (a, b, k, k vertices)."""
    a0 = P[o]
    a1 = P[o + 1]
    a2 = P[o + 2]
    h = a0 * x0 + a1 * x1 + a2 * x2 - P[o + 3]
    k = int(P[o + 4])
    v = o + 5
    inside = True
    best = math.inf
    for j in range(k):
        p = v + 3 * j
        q = v + 3 * ((j + 1) % k)
        e0 = P[q] - P[p]
        e1 = P[q + 1] - P[p + 1]
        e2 = P[q + 2] - P[p + 2]
        # outward in-plane normal e × a
        m0 = e1 * a2 - e2 * a1
        m1 = e2 * a0 - e0 * a2
        m2 = e0 * a1 - e1 * a0
        if m0 * (x0 - P[p]) + m1 * (x1 - P[p + 1]) + m2 * (x2 - P[p + 2]) > 0.0:
            inside = False
        dseg = _seg_dist(True, x0, x1, x2, P[p], P[p + 1], P[p + 2], P[q], P[q + 1], P[q + 2])
        if dseg < best:
            best = dseg
    if inside:
        return abs(h)
    return best


@kernel(inline=True)
def _ball_sd(P, o, n3, x0, x1, x2):
    d0 = x0 - P[o]
    d1 = x1 - P[o + 1]
    d2 = x2 - P[o + 2] if n3 else 0.0
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - P[o + 3]


@kernel(inline=True)
def _box_sd(P, o, n3, x0, x1, x2):
    d0 = x0 - P[o]
    d1 = x1 - P[o + 1]
    d2 = x2 - P[o + 2] if n3 else 0.0
    r = o + 6
    q0 = P[r] * d0 + P[r + 3] * d1 + P[r + 6] * d2
    q1 = P[r + 1] * d0 + P[r + 4] * d1 + P[r + 7] * d2
    e0 = abs(q0) - P[o + 3]
    e1 = abs(q1) - P[o + 4]
    mx = max(e0, e1)
    o0 = max(e0, 0.0)
    o1 = max(e1, 0.0)
    out2 = o0 * o0 + o1 * o1
    if n3:
        q2 = P[r + 2] * d0 + P[r + 5] * d1 + P[r + 8] * d2
        e2 = abs(q2) - P[o + 5]
        mx = max(mx, e2)
        o2 = max(e2, 0.0)
        out2 += o2 * o2
    return math.sqrt(out2) + min(mx, 0.0)


@kernel(inline=True)
def _polygon_sd(P, o, x0, x1):
    m = int(P[o])
    s = -math.inf
    for i in range(m):
        b = o + 1 + 5 * i
        v = P[b + 2] * x0 + P[b + 3] * x1 - P[b + 4]
        if v > s:
            s = v
    if s <= 0.0:
        return s
    best = math.inf
    for i in range(m):
        b = o + 1 + 5 * i
        c = o + 1 + 5 * ((i + 1) % m)
        d = _seg_dist(False, x0, x1, 0.0, P[b], P[b + 1], 0.0, P[c], P[c + 1], 0.0)
        if d < best:
            best = d
    return best


@kernel(inline=True)
def _capsule_sd(P, o, n3, x0, x1, x2):
    d = _seg_dist(n3, x0, x1, x2, P[o], P[o + 1], P[o + 2], P[o + 3], P[o + 4], P[o + 5])
    return d - P[o + 6]


@kernel(inline=True)
def _hot_sd(kind, P, o, n3, x0, x1, x2):
    """The hot shapes (ball, box, polygon, capsule; kind 0–3) inlined into the caller's loop;
    other kinds through the call of :func:`shape_signed_distance`. The same operations either way."""
    if kind == 0:
        return _ball_sd(P, o, n3, x0, x1, x2)
    if kind == 1:
        return _box_sd(P, o, n3, x0, x1, x2)
    if kind == 2:
        return _polygon_sd(P, o, x0, x1)
    if kind == 3:
        return _capsule_sd(P, o, n3, x0, x1, x2)
    return shape_signed_distance(kind, P, o, n3, x0, x1, x2)


@kernel
def shape_signed_distance(kind, P, o, n3, x0, x1, x2):
    """Signed distance from x to the shape of ``kind`` whose parameters start at P[o]."""
    if kind == 0:
        return _ball_sd(P, o, n3, x0, x1, x2)
    if kind == 1:
        return _box_sd(P, o, n3, x0, x1, x2)
    if kind == 2:
        return _polygon_sd(P, o, x0, x1)
    if kind == 3:
        return _capsule_sd(P, o, n3, x0, x1, x2)
    if kind == 4:  # half-space
        v = P[o] * x0 + P[o + 1] * x1 - P[o + 3]
        if n3:
            v += P[o + 2] * x2
        return v
    if kind == 5:  # ellipsoid
        return _ellipsoid_sd(P, o, n3, x0, x1, x2)
    if kind == 6:  # cylinder (3-D)
        q0, q1, q2 = _local(P, o, True, x0, x1, x2)
        er = math.sqrt(q0 * q0 + q1 * q1) - P[o + 12]
        ez = abs(q2) - P[o + 13]
        a = max(er, 0.0)
        b = max(ez, 0.0)
        return math.sqrt(a * a + b * b) + min(max(er, ez), 0.0)
    # kind == 7: convex polytope (3-D)
    m = int(P[o])
    s = -math.inf
    for i in range(m):
        b = o + 1 + 4 * i
        v = P[b] * x0 + P[b + 1] * x1 + P[b + 2] * x2 - P[b + 3]
        if v > s:
            s = v
    if s <= 0.0:
        return s
    f = o + 1 + 4 * m
    nf = int(P[f])
    f += 1
    best = math.inf
    for _ in range(nf):
        d = _face_dist(P, f, x0, x1, x2)
        if d < best:
            best = d
        f += 5 + 3 * int(P[f + 4])
    return best


@kernel(propagate=True)
def nearest_obstacle(kinds, starts, P, items, lo, hi, n3, x0, x1, x2):
    """(min over the obstacles items[lo:hi] of their signed distance, the first index there)."""
    best = math.inf
    arg = -1
    for t in range(lo, hi):
        j = items[t]
        v = _hot_sd(kinds[j], P, starts[j], n3, x0, x1, x2)
        if v < best:
            best = v
            arg = j
    return best, arg


@kernel
def _parts_rows(
    X,
    n3,
    kinds,
    starts,
    P,
    all_items,
    ws_kind,
    ws_P,
    glo,
    gh,
    gdims,
    cstart,
    citems,
    use_grid,
    out_o,
    out_w,
    out_i,
):
    for p in range(X.shape[0]):
        x0 = X[p, 0]
        x1 = X[p, 1]
        x2 = X[p, 2] if n3 else 0.0
        if x0 != x0 or x1 != x1 or x2 != x2:
            out_o[p] = math.nan
            out_w[p] = math.nan
            out_i[p] = -1
            continue
        if ws_kind >= 0:
            out_w[p] = -shape_signed_distance(ws_kind, ws_P, 0, n3, x0, x1, x2)
        else:
            out_w[p] = math.inf
        cell = -1
        if use_grid:
            k0 = np.floor((x0 - glo[0]) / gh[0])
            k1 = np.floor((x1 - glo[1]) / gh[1])
            k2 = np.floor((x2 - glo[2]) / gh[2]) if n3 else 0.0
            if 0.0 <= k0 < gdims[0] and 0.0 <= k1 < gdims[1] and 0.0 <= k2 < gdims[2]:
                cell = (int(k0) * gdims[1] + int(k1)) * gdims[2] + int(k2)
        if cell >= 0:
            v, j = nearest_obstacle(
                kinds, starts, P, citems, cstart[cell], cstart[cell + 1], n3, x0, x1, x2
            )
        else:
            v, j = nearest_obstacle(
                kinds, starts, P, all_items, 0, all_items.shape[0], n3, x0, x1, x2
            )
        out_o[p] = v
        out_i[p] = j


@kernel
def _all_rows(X, n3, kinds, starts, P, out):
    """out[p, j] = the signed distance from X[p] to obstacle j."""
    for p in range(X.shape[0]):
        x0 = X[p, 0]
        x1 = X[p, 1]
        x2 = X[p, 2] if n3 else 0.0
        for j in range(kinds.shape[0]):
            out[p, j] = shape_signed_distance(kinds[j], P, starts[j], n3, x0, x1, x2)


@kernel
def _cell_candidates(centres, n3, kinds, starts, P, reach, cstart):
    """The candidates of every cell c, the j with φ̂_j(z_c) ≤ min_k φ̂_k(z_c) + reach in index
    order, concatenated (returned; cstart[c]:cstart[c+1] are cell c's), in one pass over the
    cells × obstacles with a buffer that doubles when full."""
    m = kinds.shape[0]
    vals = np.empty(m)
    items = np.empty(max(16, 4 * centres.shape[0]), dtype=np.int64)
    t = 0
    for c in range(centres.shape[0]):
        best = math.inf
        for j in range(m):
            v = shape_signed_distance(
                kinds[j], P, starts[j], n3, centres[c, 0], centres[c, 1], centres[c, 2]
            )
            vals[j] = v
            if v < best:
                best = v
        cstart[c] = t
        for j in range(m):
            if vals[j] <= best + reach:
                if t == items.shape[0]:
                    grown = np.empty(2 * items.shape[0], dtype=np.int64)
                    grown[:t] = items[:t]
                    items = grown
                items[t] = j
                t += 1
    cstart[centres.shape[0]] = t
    return items[:t].copy()


# ---------------------------------------------------------------- the world
class World:
    """Obstacles and a workspace, with the batched certified clearance (module docstring).

    Parameters
    ----------
    obstacles:
        Shapes of :mod:`srhc_drake.world.shapes` (any mix, overlapping or touching), all of one
        dimension.
    workspace:
        A :class:`~srhc_drake.world.shapes.Workspace` (free space inside) or None (unbounded).
    dim:
        The dimension, needed only with neither obstacles nor a workspace.
    cells:
        The target number of grid cells of the spatial index (default 16 per obstacle, at most
        65536 in 2-D and 32768 in 3-D); 0 turns the index off (every query is brute force).
    """

    def __init__(
        self,
        obstacles: Sequence[Shape] = (),
        workspace: Workspace | None = None,
        *,
        dim: int | None = None,
        cells: int | None = None,
    ):
        obstacles = tuple(obstacles)
        for i, s in enumerate(obstacles):
            if not isinstance(s, Shape):
                raise InputError(f"obstacles[{i}]", f"is not a shape: {type(s).__name__}")
        if workspace is not None and not isinstance(workspace, Workspace):
            raise InputError("workspace", f"is not a workspace: {type(workspace).__name__}")
        dims = {s.dim for s in obstacles} | ({workspace.dim} if workspace is not None else set())
        if dim is not None:
            dims.add(int(dim))
        if len(dims) != 1 or next(iter(dims)) not in (2, 3):
            raise InputError("obstacles", f"shapes must share one dimension, 2 or 3; got {dims}")
        self.dim = next(iter(dims))
        for i, s in enumerate(obstacles):
            if isinstance(s, Cylinder) and self.dim != 3:
                raise InputError(f"obstacles[{i}]", "a cylinder is 3-D")
        self.obstacles = obstacles
        self.workspace = workspace
        kinds: list[int] = []
        starts: list[int] = []
        params: list[float] = []
        kk, km, extra = [0.0], [0.0], [0.0]
        for s in obstacles:
            kind, p, _ = _pack(s)
            K, KM, e = _error_constants(s)
            kinds.append(kind)
            starts.append(len(params))
            params.extend(p)
            kk.append(K)
            km.append(KM)
            extra.append(e)
        self._kinds = np.array(kinds, dtype=np.int64)
        self._starts = np.array(starts, dtype=np.int64)
        self._P = np.array(params + [0.0], dtype=float)
        self._all = np.arange(len(obstacles), dtype=np.int64)
        if workspace is not None:
            wshape = workspace.as_shape()
            kind, p, _ = _pack(wshape)
            K, KM, e = _error_constants(wshape)
            self._ws_kind, self._ws_P = kind, np.array(p, dtype=float)
            kk.append(K)
            km.append(KM)
            extra.append(e)
        else:
            self._ws_kind, self._ws_P = -1, np.zeros(1)
        self._Kmax, self._KMmax, self._extra = max(kk), max(km), max(extra)
        self._build_grid(cells)

    # ------------------------------------------------------------ extent and error bound
    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """The world's box: the workspace's bounding box, else that of the bounded obstacles."""
        if self.workspace is not None:
            return self.workspace.bounding_box()
        lo, hi = np.full(self.dim, math.inf), np.full(self.dim, -math.inf)
        for s in self.obstacles:
            a, b = s.bounding_box()
            if np.all(np.isfinite(a)) and np.all(np.isfinite(b)):
                lo, hi = np.minimum(lo, a), np.maximum(hi, b)
        if not np.all(lo <= hi):
            return lo, hi
        pad = 0.1 * (hi - lo) + 1e-3 * (1.0 + np.abs(hi) + np.abs(lo))
        return lo - pad, hi + pad

    def error_bound_at(self, points: npt.ArrayLike) -> np.ndarray:
        """The bound u(K_max ‖x‖ + max_j K_j M_j) + (polytope vertex error) on the error of the
        clearance and of each part at the points (module docstring)."""
        x = np.asarray(points, dtype=float)
        r = np.linalg.norm(x, axis=-1)
        return U * (self._Kmax * r + self._KMmax) + self._extra

    @property
    def error_bound(self) -> float:
        """:meth:`error_bound_at` over the world's extent box (at its farthest corner from 0);
        inf when the box is unbounded."""
        lo, hi = self.extent()
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            return math.inf
        corner = np.maximum(np.abs(lo), np.abs(hi))
        return float(self.error_bound_at(corner))

    # ------------------------------------------------------------ spatial index
    def _build_grid(self, cells):
        n = self.dim
        m = len(self.obstacles)
        self._glo = np.zeros(3)
        self._gh = np.ones(3)
        self._gdims = np.ones(3, dtype=np.int64)
        self._cstart = np.zeros(2, dtype=np.int64)
        self._citems = np.zeros(0, dtype=np.int64)
        self._use_grid = False
        if cells is None:
            cells = min(16 * m, 65536 if n == 2 else 32768)
        lo, hi = self.extent()
        if cells <= 1 or m < 4 or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            return
        span = hi - lo
        h = float((np.prod(span) / cells) ** (1.0 / n))
        dims = np.maximum(1, np.ceil(span / h).astype(np.int64))
        gh = span / dims
        k = np.stack(np.meshgrid(*[np.arange(d) for d in dims], indexing="ij"), -1).reshape(-1, n)
        centres = np.zeros((k.shape[0], 3))
        centres[:, :n] = lo + (k + 0.5) * gh
        half_diag = 0.5 * float(np.linalg.norm(gh))
        L = float(np.max(np.maximum(np.abs(lo), np.abs(hi))))
        eps = float(self.error_bound_at(np.array([L + float(np.linalg.norm(gh))])))
        reach = 2.0 * half_diag * (1.0 + 1e-9) + 4.0 * eps + 1e-12 * (L + 1.0)
        cstart = np.zeros(centres.shape[0] + 1, dtype=np.int64)
        items = _cell_candidates(centres, n == 3, self._kinds, self._starts, self._P, reach, cstart)
        self._glo[:n] = lo
        self._gh[:n] = gh
        self._gdims[:n] = dims
        self._cstart, self._citems = cstart, items
        self._use_grid = True

    @property
    def index_stats(self) -> dict:
        """The grid's shape and its candidate counts (mean and max per cell)."""
        if not self._use_grid:
            return {"cells": 0}
        c = np.diff(self._cstart)
        return {
            "cells": int(c.shape[0]),
            "dims": self._gdims[: self.dim].tolist(),
            "mean_candidates": float(c.mean()),
            "max_candidates": int(c.max()),
        }

    # ------------------------------------------------------------ queries
    def _points(self, points: npt.ArrayLike) -> tuple[np.ndarray, tuple]:
        x = np.asarray(points, dtype=float)
        if x.ndim == 0 or x.shape[-1] != self.dim:
            raise InputError("points", f"must have last axis {self.dim}, got shape {x.shape}")
        return kernel_array(x.reshape(-1, self.dim)), x.shape[:-1]

    def clearance_parts(
        self, points: npt.ArrayLike, *, use_index: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(gap_O, gap_W, nearest)`` at the points (..., n) (module docstring): the obstacle
        part (inf with no obstacle), the workspace part (inf with no workspace) and the index of
        the nearest obstacle (−1 with none). NaN points give NaN, NaN, −1. ``use_index=False``
        answers by brute force (the same values, bit for bit)."""
        X, shape = self._points(points)
        N = X.shape[0]
        out_o = np.empty(N)
        out_w = np.empty(N)
        out_i = np.empty(N, dtype=np.int64)
        _parts_rows(
            X,
            self.dim == 3,
            self._kinds,
            self._starts,
            self._P,
            self._all,
            self._ws_kind,
            self._ws_P,
            self._glo,
            self._gh,
            self._gdims,
            self._cstart,
            self._citems,
            self._use_grid and use_index,
            out_o,
            out_w,
            out_i,
        )
        return out_o.reshape(shape), out_w.reshape(shape), out_i.reshape(shape)

    def clearance(self, points: npt.ArrayLike, *, use_index: bool = True) -> np.ndarray:
        """min(gap_O, gap_W) at the points (..., n): the signed distance to the complement of the
        free space, positive in it (module docstring); error ≤ :meth:`error_bound_at`."""
        go, gw, _ = self.clearance_parts(points, use_index=use_index)
        return np.minimum(go, gw)

    def signed_distances(self, points: npt.ArrayLike) -> np.ndarray:
        """(..., m): the signed distance from each point to each obstacle."""
        X, shape = self._points(points)
        out = np.empty((X.shape[0], len(self.obstacles)))
        _all_rows(X, self.dim == 3, self._kinds, self._starts, self._P, out)
        return out.reshape(shape + (len(self.obstacles),))

    def __repr__(self) -> str:
        return (
            f"World(dim={self.dim}, obstacles={len(self.obstacles)}, workspace={self.workspace!r})"
        )


#: the same class under the name of the issue
ShapeSet = World


def signed_distance(shape: Shape, points: npt.ArrayLike) -> np.ndarray:
    """The signed distance from the points (..., n) to one shape (positive outside), or for a
    workspace to its boundary (positive inside)."""
    if isinstance(shape, Workspace):
        return World((), shape).clearance_parts(points)[1]
    return World((shape,)).signed_distances(points)[..., 0]
