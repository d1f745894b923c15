"""Obstacle shapes and workspaces of a world: immutable records, validated on construction.

Every shape lives in n = 2 or 3 coordinates, n read from its centre (or its vertices, its normal,
its end points). Arrays are float64 copies, read-only. Bad input raises
:class:`~srhc_drake.core.errors.InputError` whose field is ``Class.field`` (e.g. ``"Box.size"``); a
scene loader that knows the entry's place re-raises it under its own name
(:func:`srhc_drake.world.spec.parse_obstacles`: ``world.obstacles[3].size``).

Obstacles (closed sets; the robot must stay out of them):

* :class:`Ball` ``(center, radius)`` — a disc in 2-D, a sphere in 3-D;
* :class:`Box` ``(center, size, rotation)`` — ``size`` the full side lengths along the columns
  of ``rotation`` (identity by default): the box ``{c + R q : |q_k| ≤ size_k / 2}``;
  ``Box.planar(center, size, angle)`` builds a 2-D box turned by ``angle`` radians;
* :class:`Polygon` ``(vertices)`` — 2-D, convex; clockwise input is reversed to counter-clockwise;
* :class:`Polytope` ``(A, b)`` — ``{x : A x ≤ b}``, convex, bounded, with an interior (3-D, or
  2-D where it is turned into its vertex polygon);
* :class:`HalfSpace` ``(normal, offset)`` — the obstacle ``{x : normal · x ≤ offset}``: the
  normal points *out of* the obstacle, into free space (Drake's ``HalfSpace`` convention, whose
  obstacle is z ≤ 0 of its frame); the normal is scaled to unit length and the offset with it;
* :class:`Capsule` ``(a, b, radius)`` — the points within ``radius`` of the segment [a, b];
* :class:`Ellipsoid` ``(center, radii, rotation)`` — ``{c + R q : Σ (q_k / radii_k)² ≤ 1}``;
* :class:`Cylinder` ``(center, radius, length, rotation)`` — 3-D, axis the third column of
  ``rotation``, ``length`` the full length along it.

Workspaces (the free space is *inside*): :class:`BallWorkspace`, :class:`BoxWorkspace`,
:class:`PolygonWorkspace`, with the fields of :class:`Ball`, :class:`Box`, :class:`Polygon`.

Rotations: a given matrix must be a rotation to within 10⁻⁶ (‖RᵀR − I‖_max ≤ 10⁻⁶, det R > 0); it
is replaced by the nearest orthogonal matrix U Vᵀ (R = U Σ Vᵀ), so the stored one is orthogonal to
rounding and the shape is a box, a cylinder or an ellipsoid exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from srhc_drake.core.errors import InputError

__all__ = [
    "Ball",
    "Box",
    "Polygon",
    "Polytope",
    "HalfSpace",
    "Capsule",
    "Ellipsoid",
    "Cylinder",
    "BallWorkspace",
    "BoxWorkspace",
    "PolygonWorkspace",
    "Shape",
    "Workspace",
    "rotation_2d",
    "rotation_rpy",
    "ROTATION_TOL",
]

#: the largest ‖RᵀR − I‖_max accepted for a rotation matrix (it is then orthonormalised)
ROTATION_TOL = 1e-6


def rotation_2d(angle: float) -> np.ndarray:
    """The 2-D rotation by ``angle`` radians (counter-clockwise)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def rotation_rpy(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """R = R_z(yaw) R_y(pitch) R_x(roll) (Drake's ``RollPitchYaw`` convention)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


# ---------------------------------------------------------------- validation helpers
def _show(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _array(fld: str, value: Any, shape_desc: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(fld, f"must be {shape_desc} of numbers, got {_show(value)}") from None
    if not np.all(np.isfinite(a)):
        raise InputError(fld, f"must be finite, got {_show(value)}")
    return a


def _vector(fld: str, value: Any, n: int | None = None) -> np.ndarray:
    a = _array(fld, value, "a list")
    if a.ndim != 1 or (n is None and a.shape[0] not in (2, 3)) or (n and a.shape[0] != n):
        want = f"{n}" if n else "2 or 3"
        raise InputError(fld, f"must be a vector of {want} numbers, got {_show(value)}")
    return a


def _scalar(fld: str, value: Any, positive: bool = True) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(fld, f"must be a number, got {_show(value)}") from None
    if not math.isfinite(v):
        raise InputError(fld, f"must be finite, got {_show(value)}")
    if positive and not v > 0.0:
        raise InputError(fld, f"must be positive, got {_show(value)}")
    return v


def _positive_vector(fld: str, value: Any, n: int) -> np.ndarray:
    a = _vector(fld, value, n)
    if not np.all(a > 0.0):
        raise InputError(fld, f"every entry must be positive, got {_show(value)}")
    return a


def _rotation(fld: str, value: Any, n: int) -> np.ndarray:
    if value is None:
        return np.eye(n)
    a = _array(fld, value, "an n x n matrix")
    if a.shape != (n, n):
        raise InputError(fld, f"must be a {n} x {n} matrix, got shape {a.shape}")
    err = float(np.max(np.abs(a.T @ a - np.eye(n))))
    if err > ROTATION_TOL or np.linalg.det(a) <= 0.0:
        raise InputError(
            fld, f"must be a rotation matrix (RᵀR = I within {ROTATION_TOL:g}, det > 0)"
        )
    u, _, vt = np.linalg.svd(a)
    return u @ vt


def _freeze(obj: object, **arrays: np.ndarray) -> None:
    for name, a in arrays.items():
        a = np.ascontiguousarray(a, dtype=float)
        a.setflags(write=False)
        object.__setattr__(obj, name, a)


def _convex_ccw(fld: str, value: Any) -> np.ndarray:
    """The vertices as an (m, 2) array in counter-clockwise order (clockwise input reversed);
    InputError unless they are m ≥ 3 distinct points of a strictly convex polygon (consecutive
    collinear vertices on a straight edge are kept)."""
    v = _array(fld, value, "a list of [x, y] vertices")
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise InputError(fld, f"must be a list of at least 3 [x, y] vertices, got {_show(value)}")
    e = np.roll(v, -1, axis=0) - v
    scale = float(np.max(np.abs(v))) + float(np.max(np.abs(e)))
    if np.any(np.max(np.abs(e), axis=1) <= 1e-12 * scale):
        raise InputError(fld, "has repeated consecutive vertices")
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    if area2 < 0.0:
        v = v[::-1].copy()
        e = np.roll(v, -1, axis=0) - v
    en = np.roll(e, -1, axis=0)
    cross = e[:, 0] * en[:, 1] - e[:, 1] * en[:, 0]
    dot = np.sum(e * en, axis=1)
    lens = np.linalg.norm(e, axis=1) * np.linalg.norm(en, axis=1)
    tol = 1e-12 * lens
    if np.any(cross < -tol) or np.any((np.abs(cross) <= tol) & (dot < 0.0)):
        raise InputError(fld, "must be a convex polygon (a vertex turns the wrong way)")
    turning = float(np.sum(np.arctan2(cross, dot)))
    if abs(turning - 2.0 * math.pi) > 1e-6 or abs(area2) <= 1e-12 * scale * scale:
        raise InputError(fld, "must be a simple convex polygon (it winds more than once)")
    return v


class Shape:
    """Base of the obstacle records: ``dim`` and the axis-aligned bounding box."""

    @property
    def dim(self) -> int:
        raise NotImplementedError

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi), the smallest axis-aligned box holding the shape (±inf where unbounded)."""
        raise NotImplementedError


def _rotated_half_extent(rotation: np.ndarray, half: np.ndarray) -> np.ndarray:
    return np.abs(rotation) @ half


@dataclass(frozen=True, eq=False)
class Ball(Shape):
    """The closed ball (disc in 2-D) B(center, radius)."""

    center: np.ndarray
    radius: float

    def __post_init__(self):
        c = _vector("Ball.center", self.center)
        object.__setattr__(self, "radius", _scalar("Ball.radius", self.radius))
        _freeze(self, center=c)

    @property
    def dim(self) -> int:
        return self.center.shape[0]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        return self.center - self.radius, self.center + self.radius


@dataclass(frozen=True, eq=False)
class Box(Shape):
    """The box {c + R q : |q_k| ≤ size_k / 2}; ``size`` the full side lengths."""

    center: np.ndarray
    size: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self):
        c = _vector("Box.center", self.center)
        n = c.shape[0]
        s = _positive_vector("Box.size", self.size, n)
        _freeze(self, center=c, size=s, rotation=_rotation("Box.rotation", self.rotation, n))

    @classmethod
    def planar(cls, center: np.ndarray, size: np.ndarray, angle: float = 0.0) -> Box:
        """A 2-D box turned by ``angle`` radians about its centre."""
        return cls(center, size, rotation_2d(_scalar("Box.angle", angle, positive=False)))

    @property
    def dim(self) -> int:
        return self.center.shape[0]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        assert self.rotation is not None  # __post_init__ sets the identity for None
        h = _rotated_half_extent(self.rotation, 0.5 * self.size)
        return self.center - h, self.center + h


@dataclass(frozen=True, eq=False)
class Polygon(Shape):
    """A convex polygon (2-D) with counter-clockwise ``vertices`` (m, 2)."""

    vertices: np.ndarray

    def __post_init__(self):
        _freeze(self, vertices=_convex_ccw("Polygon.vertices", self.vertices))

    @property
    def dim(self) -> int:
        return 2

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


@dataclass(frozen=True, eq=False)
class Polytope(Shape):
    """The convex polytope {x : A x ≤ b}, bounded and with an interior.

    On construction the rows are scaled to unit normals (``A``, ``b`` as stored), and the
    vertices and faces are enumerated: a Chebyshev centre by linear programming (HiGHS), the
    vertices by Qhull's half-space intersection, each vertex then re-solved by least squares from
    the constraints active at it, and ``vertex_error``, a bound on the distance of a stored vertex
    from the exact one: ‖A_S⁺‖₂ · ‖A_S v − b_S‖₂ + 8 u ‖v‖ over the active set S (u = 2⁻⁵³).
    ``faces`` holds each facet's vertex indices counter-clockwise about its outward normal
    (``face_rows`` the row of A it lies on). In 2-D the faces are the polygon's edges and the
    shape is measured as its vertex polygon (:attr:`polygon`).
    """

    A: np.ndarray
    b: np.ndarray
    vertices: np.ndarray = field(init=False, repr=False)
    faces: tuple = field(init=False, repr=False)
    face_rows: tuple = field(init=False, repr=False)
    vertex_error: float = field(init=False, repr=False)

    def __post_init__(self):
        A = _array("Polytope.A", self.A, "a matrix")
        if A.ndim != 2 or A.shape[1] not in (2, 3) or A.shape[0] < A.shape[1] + 1:
            raise InputError(
                "Polytope.A", f"must be an m x n matrix, n = 2 or 3, m ≥ n + 1, got {A.shape}"
            )
        b = _array("Polytope.b", self.b, "a list")
        if b.shape != (A.shape[0],):
            raise InputError("Polytope.b", f"must have {A.shape[0]} entries, got {b.shape}")
        norms = np.linalg.norm(A, axis=1)
        if np.any(norms <= 0.0):
            raise InputError("Polytope.A", "has a zero row")
        A = A / norms[:, None]
        b = b / norms
        verts, faces, rows, verr = _enumerate_polytope(A, b)
        _freeze(self, A=A, b=b, vertices=verts)
        object.__setattr__(self, "faces", faces)
        object.__setattr__(self, "face_rows", rows)
        object.__setattr__(self, "vertex_error", verr)

    @property
    def dim(self) -> int:
        return self.A.shape[1]

    @property
    def polygon(self) -> Polygon:
        """The 2-D polytope as its vertex polygon (2-D only)."""
        if self.dim != 2:
            raise InputError("Polytope.A", "polygon is for 2-D polytopes")
        return Polygon(self.vertices[list(self.faces[0])])

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


def _enumerate_polytope(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, tuple, tuple, float]:
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    m, n = A.shape
    # boundedness: bounded along ±e_k for every k  <=>  inside a box  <=>  bounded
    for k in range(n):
        for sgn in (1.0, -1.0):
            c = np.zeros(n)
            c[k] = -sgn
            res = linprog(c, A_ub=A, b_ub=b, bounds=[(None, None)] * n, method="highs")
            if res.status == 2:
                raise InputError("Polytope.A", "the set {x : A x <= b} is empty")
            if res.status == 3:
                raise InputError("Polytope.A", "the set {x : A x <= b} is unbounded")
            if res.status != 0:
                raise InputError("Polytope.A", f"linear programme failed: {res.message}")
    # Chebyshev centre: max t s.t. a_i·x + t <= b_i (unit rows)
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = linprog(
        c,
        A_ub=np.hstack([A, np.ones((m, 1))]),
        b_ub=b,
        bounds=[(None, None)] * n + [(None, None)],
        method="highs",
    )
    scale = float(np.max(np.abs(b))) + 1.0
    if res.status != 0 or res.x is None or res.x[-1] <= 1e-9 * scale:
        raise InputError("Polytope.A", "the set {x : A x <= b} has no interior")
    centre = res.x[:n]
    hs = HalfspaceIntersection(np.hstack([A, -b[:, None]]), centre)
    pts = hs.intersections
    hull = ConvexHull(pts)
    pts = pts[hull.vertices]
    span = float(np.max(np.ptp(pts, axis=0)))
    tol = 1e-9 * (span + float(np.max(np.abs(pts))))
    # merge duplicates, refine each vertex from its active constraints
    verts: list[np.ndarray] = []
    verr = 0.0
    for p in pts:
        if any(np.max(np.abs(p - q)) <= tol for q in verts):
            continue
        act = np.abs(A @ p - b) <= tol
        As, bs = A[act], b[act]
        if As.shape[0] >= n and np.linalg.matrix_rank(As) == n:
            p = np.linalg.lstsq(As, bs, rcond=None)[0]
            sv = np.linalg.svd(As, compute_uv=False)
            err = np.linalg.norm(As @ p - bs) / sv[-1]
        else:  # not expected for a vertex of a Qhull intersection; keep Qhull's point
            err = tol
        verr = max(verr, float(err) + 8.0 * 2.0**-53 * float(np.linalg.norm(p)))
        verts.append(p)
    V = np.array(verts)
    faces, rows, seen = [], [], set()
    for i in range(m if n == 3 else 0):
        on = np.nonzero(np.abs(V @ A[i] - b[i]) <= tol)[0]
        if on.shape[0] < n:
            continue
        key = tuple(on.tolist())
        if key in seen:
            continue
        seen.add(key)
        faces.append(_order_face(V, on, A[i]))
        rows.append(i)
    if n == 2:  # the polygon: all vertices counter-clockwise (edges are its "faces")
        cen = V.mean(axis=0)
        ang = np.arctan2(V[:, 1] - cen[1], V[:, 0] - cen[0])
        return V, (tuple(int(k) for k in np.argsort(ang)),), tuple(rows), verr
    return V, tuple(faces), tuple(rows), verr


def _order_face(V: np.ndarray, idx: np.ndarray, normal: np.ndarray) -> tuple:
    """The vertex indices ``idx`` of a planar face sorted counter-clockwise about ``normal``."""
    P = V[idx]
    cen = P.mean(axis=0)
    e1 = P[0] - cen
    e1 = e1 - normal * (normal @ e1)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    ang = np.arctan2((P - cen) @ e2, (P - cen) @ e1)
    return tuple(int(k) for k in idx[np.argsort(ang)])


@dataclass(frozen=True, eq=False)
class HalfSpace(Shape):
    """The obstacle {x : normal · x ≤ offset}: free space is on the side the normal points to.

    Stored with a unit normal (``normal`` and ``offset`` divided by ‖normal‖); the signed distance
    of x is normal · x − offset."""

    normal: np.ndarray
    offset: float = 0.0

    def __post_init__(self):
        nrm = _vector("HalfSpace.normal", self.normal)
        length = float(np.linalg.norm(nrm))
        if not length > 0.0:
            raise InputError("HalfSpace.normal", "must be non-zero")
        off = _scalar("HalfSpace.offset", self.offset, positive=False)
        object.__setattr__(self, "offset", off / length)
        _freeze(self, normal=nrm / length)

    @property
    def dim(self) -> int:
        return self.normal.shape[0]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.dim
        lo, hi = np.full(n, -math.inf), np.full(n, math.inf)
        for k in range(n):  # an axis-aligned half-space is bounded on one side
            if abs(self.normal[k]) == 1.0:
                if self.normal[k] > 0:
                    hi[k] = self.offset
                else:
                    lo[k] = -self.offset
        return lo, hi


@dataclass(frozen=True, eq=False)
class Capsule(Shape):
    """The points within ``radius`` of the segment [a, b] (a stadium in 2-D)."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    def __post_init__(self):
        a = _vector("Capsule.a", self.a)
        b = _vector("Capsule.b", self.b, a.shape[0])
        object.__setattr__(self, "radius", _scalar("Capsule.radius", self.radius))
        _freeze(self, a=a, b=b)

    @property
    def dim(self) -> int:
        return self.a.shape[0]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        return np.minimum(self.a, self.b) - self.radius, np.maximum(self.a, self.b) + self.radius


@dataclass(frozen=True, eq=False)
class Ellipsoid(Shape):
    """{c + R q : Σ_k (q_k / radii_k)² ≤ 1} (an ellipse in 2-D)."""

    center: np.ndarray
    radii: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self):
        c = _vector("Ellipsoid.center", self.center)
        n = c.shape[0]
        r = _positive_vector("Ellipsoid.radii", self.radii, n)
        rot = _rotation("Ellipsoid.rotation", self.rotation, n)
        _freeze(self, center=c, radii=r, rotation=rot)

    @property
    def dim(self) -> int:
        return self.center.shape[0]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        # exact: the support of the ellipsoid along e_k is sqrt(Σ_j (R_kj r_j)²)
        assert self.rotation is not None  # __post_init__ sets the identity for None
        h = np.sqrt(((self.rotation * self.radii[None, :]) ** 2).sum(axis=1))
        return self.center - h, self.center + h


@dataclass(frozen=True, eq=False)
class Cylinder(Shape):
    """A 3-D solid cylinder: axis through ``center`` along the third column of ``rotation``,
    ``length`` its full length, ``radius`` its radius."""

    center: np.ndarray
    radius: float
    length: float
    rotation: np.ndarray | None = None

    def __post_init__(self):
        c = _vector("Cylinder.center", self.center, 3)
        object.__setattr__(self, "radius", _scalar("Cylinder.radius", self.radius))
        object.__setattr__(self, "length", _scalar("Cylinder.length", self.length))
        _freeze(self, center=c, rotation=_rotation("Cylinder.rotation", self.rotation, 3))

    @property
    def dim(self) -> int:
        return 3

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        assert self.rotation is not None  # __post_init__ sets the identity for None
        ax = self.rotation[:, 2]
        h = 0.5 * self.length * np.abs(ax) + self.radius * np.sqrt(np.maximum(1.0 - ax**2, 0.0))
        return self.center - h, self.center + h


class Workspace:
    """Base of the workspaces: the free space is inside; :meth:`as_shape` the same set as an
    obstacle record (its signed distance negated is the workspace's boundary gap)."""

    def as_shape(self) -> Shape:
        raise NotImplementedError

    @property
    def dim(self) -> int:
        return self.as_shape().dim

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        return self.as_shape().bounding_box()


def _renamed(exc: InputError, cls: str) -> InputError:
    return InputError(cls + "." + exc.field.split(".", 1)[-1], exc.message)


@dataclass(frozen=True, eq=False)
class BallWorkspace(Workspace):
    """The workspace B(center, radius)."""

    center: np.ndarray
    radius: float
    _shape: Ball = field(init=False, repr=False)

    def __post_init__(self):
        try:
            s = Ball(self.center, self.radius)
        except InputError as exc:
            raise _renamed(exc, "BallWorkspace") from None
        object.__setattr__(self, "center", s.center)
        object.__setattr__(self, "radius", s.radius)
        object.__setattr__(self, "_shape", s)

    def as_shape(self) -> Ball:
        return self._shape


@dataclass(frozen=True, eq=False)
class BoxWorkspace(Workspace):
    """The workspace {c + R q : |q_k| ≤ size_k / 2}."""

    center: np.ndarray
    size: np.ndarray
    rotation: np.ndarray | None = None
    _shape: Box = field(init=False, repr=False)

    def __post_init__(self):
        try:
            s = Box(self.center, self.size, self.rotation)
        except InputError as exc:
            raise _renamed(exc, "BoxWorkspace") from None
        for name in ("center", "size", "rotation"):
            object.__setattr__(self, name, getattr(s, name))
        object.__setattr__(self, "_shape", s)

    def as_shape(self) -> Box:
        return self._shape


@dataclass(frozen=True, eq=False)
class PolygonWorkspace(Workspace):
    """The workspace inside a convex polygon (2-D)."""

    vertices: np.ndarray
    _shape: Polygon = field(init=False, repr=False)

    def __post_init__(self):
        try:
            s = Polygon(self.vertices)
        except InputError as exc:
            raise _renamed(exc, "PolygonWorkspace") from None
        object.__setattr__(self, "vertices", s.vertices)
        object.__setattr__(self, "_shape", s)

    def as_shape(self) -> Polygon:
        return self._shape
