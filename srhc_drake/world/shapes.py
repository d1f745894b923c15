"""Obstacle shapes of a world, in world coordinates (placeholder definitions).

These are only the agreed class definitions (names and fields) so that the scene-file and
occupancy-map loaders of :mod:`srhc_drake.world` can produce shapes before the ``shapes`` branch
lands; that branch owns this module and its signed distances (``srhc_drake.world.clearance``).

Every field is a numpy float array (or a float). A rotation is a 2x2 (planar) or 3x3 rotation
matrix whose columns are the shape's axes in world coordinates; ``None`` means the identity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "Box",
    "Capsule",
    "Cylinder",
    "Disc",
    "Ellipsoid",
    "HalfSpace",
    "Polygon",
    "Polytope",
    "Sphere",
]


def _arr(x) -> np.ndarray:
    a = np.array(x, dtype=float)
    a.setflags(write=False)
    return a


def _rot(rotation, n: int) -> np.ndarray:
    return _arr(np.eye(n) if rotation is None else rotation)


@dataclass(frozen=True, eq=False)
class Disc:
    """The closed disc ``{x in R^2: |x - center| <= radius}``."""

    center: np.ndarray
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", _arr(self.center))
        object.__setattr__(self, "radius", float(self.radius))


@dataclass(frozen=True, eq=False)
class Sphere:
    """The closed ball ``{x in R^3: |x - center| <= radius}``."""

    center: np.ndarray
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", _arr(self.center))
        object.__setattr__(self, "radius", float(self.radius))


@dataclass(frozen=True, eq=False)
class Box:
    """``{center + rotation @ u: |u_i| <= size_i / 2}`` (size = full side lengths), 2-D or 3-D."""

    center: np.ndarray
    size: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "center", _arr(self.center))
        object.__setattr__(self, "size", _arr(self.size))
        object.__setattr__(self, "rotation", _rot(self.rotation, len(self.center)))


@dataclass(frozen=True, eq=False)
class Polygon:
    """The convex polygon with these vertices ((k, 2), counter-clockwise)."""

    vertices: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "vertices", _arr(self.vertices))


@dataclass(frozen=True, eq=False)
class HalfSpace:
    """The obstacle ``{x: normal . x <= offset}`` (``normal`` a unit vector), 2-D or 3-D."""

    normal: np.ndarray
    offset: float

    def __post_init__(self):
        object.__setattr__(self, "normal", _arr(self.normal))
        object.__setattr__(self, "offset", float(self.offset))


@dataclass(frozen=True, eq=False)
class Capsule:
    """The points within ``radius`` of the segment ``[a, b]``, 2-D or 3-D."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "a", _arr(self.a))
        object.__setattr__(self, "b", _arr(self.b))
        object.__setattr__(self, "radius", float(self.radius))


@dataclass(frozen=True, eq=False)
class Ellipsoid:
    """``{center + rotation @ u: sum (u_i / radii_i)^2 <= 1}``, 2-D (an ellipse) or 3-D."""

    center: np.ndarray
    radii: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "center", _arr(self.center))
        object.__setattr__(self, "radii", _arr(self.radii))
        object.__setattr__(self, "rotation", _rot(self.rotation, len(self.center)))


@dataclass(frozen=True, eq=False)
class Cylinder:
    """A solid cylinder in 3-D: axis ``rotation[:, 2]`` through ``center``, full ``length``."""

    center: np.ndarray
    radius: float
    length: float
    rotation: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "center", _arr(self.center))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "length", float(self.length))
        object.__setattr__(self, "rotation", _rot(self.rotation, 3))


@dataclass(frozen=True, eq=False)
class Polytope:
    """The convex polytope ``{x in R^3: A x <= b}`` (rows of ``A`` unit outward normals)."""

    A: np.ndarray
    b: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "A", _arr(self.A))
        object.__setattr__(self, "b", _arr(self.b))
