"""The true shapes of a world scenario on Meshcat (issue 23: "the figures and Meshcat draw the
true shapes").

:func:`draw_world_meshcat` draws the obstacles and the workspace of a
:class:`~srhc_drake.world.World` (a world of shapes, the shapes read from a scene file by
:func:`srhc_drake.world.scene_files.load_scene`, a BARN world) or of a
:class:`~srhc_drake.world.map_world.MapWorld` (an occupancy map) under ``root``:

* 2-D (the scene in the world x–z plane, (x₁, x₂) ↦ (x₁, 0, x₂), as
  :mod:`srhc_drake.viz.meshcat_view` draws it): every obstacle ``j`` at ``root/obstacles/j`` as a
  flat triangle mesh (a fan over its outline) of the outline of
  :func:`srhc_drake.viz.world_figures.shape_outline` (a disc, a rotated rectangle, a polygon, a
  stadium, an ellipse, a half-plane clipped to the view box), placed ``DEPTH`` behind the plane
  of the lines; an occupancy map's occupied and unknown cells (its row runs of
  :meth:`~srhc_drake.world.occupancy.OccupancyMap.occupied_boxes`) as one mesh at ``root/map``;
  the workspace outline as a closed line at ``root/workspace``;
* 3-D: a ball as a ``Sphere``, a box as a ``Box``, a cylinder as a ``Cylinder``, a capsule as a
  ``Capsule``, an ellipsoid as an ``Ellipsoid``, each with its pose (``SetTransform``: rotation
  and centre; a capsule's axis from a to b), a polytope as the triangle mesh of its faces, a
  half-space as the polytope of the view box cut by it; a box workspace as its twelve edges (a ball workspace, which surrounds the camera, is not drawn) at
  ``root/workspace`` (``SetLineSegments``).

The view box is :func:`srhc_drake.viz.world_figures.world_view` of the world (its extent padded
by 5 %). :func:`draw_world_meshcat` returns the paths it drew.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

import numpy as np
from pydrake.geometry import Box as DrakeBox
from pydrake.geometry import Capsule as DrakeCapsule
from pydrake.geometry import Cylinder as DrakeCylinder
from pydrake.geometry import Ellipsoid as DrakeEllipsoid
from pydrake.geometry import Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from pydrake.geometry import Meshcat

    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld
    from srhc_drake.world.shapes import Shape

__all__ = ["DEPTH", "draw_world_meshcat", "flat_mesh", "shape_pose"]

#: how far behind the plane of the lines (toward +y, away from the 2-D camera) the 2-D meshes lie
DEPTH = 0.05

_OBSTACLE = Rgba(0.35, 0.35, 0.38, 1.0)
_OBSTACLE_3D = Rgba(0.35, 0.35, 0.38, 0.85)
_WORKSPACE = Rgba(0.15, 0.15, 0.15, 1.0)


def flat_mesh(outlines: list[np.ndarray], depth: float = DEPTH) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices 3×N, faces 3×M)`` of convex 2-D outlines (each (m, 2)) as fans about their
    centroids in the plane y = ``depth`` of the embedding (x₁, x₂) ↦ (x₁, y, x₂)."""
    V, F = [], []
    base = 0
    for P in outlines:
        P = np.asarray(P, float)
        m = len(P)
        if m < 3:
            continue
        c = P.mean(axis=0)
        pts = np.vstack([c, P])
        V.append(np.column_stack([pts[:, 0], np.full(m + 1, depth), pts[:, 1]]))
        i = np.arange(1, m + 1)
        F.append(np.column_stack([np.zeros(m, int), i, np.roll(i, -1)]) + base)
        base += m + 1
    if not V:
        return np.zeros((3, 0)), np.zeros((3, 0), np.int32)
    return (
        np.asfortranarray(np.vstack(V).T),
        np.asfortranarray(np.vstack(F).T.astype(np.int32)),
    )


def _rotation(shape: Shape) -> RotationMatrix:
    R = getattr(shape, "rotation", None)
    return RotationMatrix() if R is None else RotationMatrix(np.asarray(R, float))


def _axis_rotation(d: np.ndarray) -> RotationMatrix:
    """A rotation whose z axis is the unit vector along ``d`` (the identity for d = 0)."""
    n = float(np.linalg.norm(d))
    if n == 0.0:
        return RotationMatrix()
    z = d / n
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RotationMatrix(np.column_stack([x, y, z]))


def shape_pose(shape: Shape) -> tuple[Any, RigidTransform] | None:
    """The Drake primitive of a 3-D shape and its pose in the world (None for a polytope or a
    half-space, drawn as meshes): a ball a ``Sphere`` at its centre; a box, a cylinder (axis the
    rotation's z column), an ellipsoid (semi-axes along the rotation's columns) with their
    rotation and centre; a capsule of length ‖b − a‖ about the midpoint, its z axis along b − a."""
    from srhc_drake.world import shapes as S

    if isinstance(shape, S.Ball):
        return Sphere(float(shape.radius)), RigidTransform(np.asarray(shape.center, float))
    if isinstance(shape, S.Box):
        sx, sy, sz = (float(v) for v in shape.size)
        return DrakeBox(sx, sy, sz), RigidTransform(_rotation(shape), np.asarray(shape.center))
    if isinstance(shape, S.Cylinder):
        geo = DrakeCylinder(float(shape.radius), float(shape.length))
        return geo, RigidTransform(_rotation(shape), np.asarray(shape.center, float))
    if isinstance(shape, S.Ellipsoid):
        ra, rb, rc = (float(v) for v in shape.radii)
        geo = DrakeEllipsoid(ra, rb, rc)
        return geo, RigidTransform(_rotation(shape), np.asarray(shape.center, float))
    if isinstance(shape, S.Capsule):
        pa, pb = np.asarray(shape.a, float), np.asarray(shape.b, float)
        geo = DrakeCapsule(float(shape.radius), float(np.linalg.norm(pb - pa)))
        return geo, RigidTransform(_axis_rotation(pb - pa), 0.5 * (pa + pb))
    return None


def _polytope_mesh(vertices: np.ndarray, faces: Any) -> tuple[np.ndarray, np.ndarray]:
    tri = [(f[0], f[k], f[k + 1]) for f in faces for k in range(1, len(f) - 1)]
    return (
        np.asfortranarray(np.asarray(vertices, float).T),
        np.asfortranarray(np.array(tri, np.int32).T),
    )


def _clipped_box(lo: np.ndarray, hi: np.ndarray, normal: np.ndarray, offset: float):
    """The polytope view box ∩ {ν·x ≤ β} (None when it has no interior)."""
    from srhc_drake.world.shapes import Polytope

    n = len(lo)
    eye = np.eye(n)
    A = np.vstack([eye, -eye, np.asarray(normal, float)[None]])
    b = np.concatenate([hi, -lo, [float(offset)]])
    try:
        return Polytope(A, b)
    except InputError:
        return None


def _box_edges(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array(list(itertools.product(*zip(lo, hi, strict=True))), float)
    start, end = [], []
    for i, j in itertools.combinations(range(8), 2):
        if np.count_nonzero(corners[i] != corners[j]) == 1:
            start.append(corners[i])
            end.append(corners[j])
    return np.asfortranarray(np.array(start).T), np.asfortranarray(np.array(end).T)


def draw_world_meshcat(
    meshcat: Meshcat,
    world: World | MapWorld,
    root: str,
    *,
    color: Rgba | None = None,
    workspace: bool = True,
) -> list[str]:
    """Draw ``world``'s true shapes under ``root`` (module docstring); returns the paths drawn."""
    from srhc_drake.viz.world_figures import shape_outline, world_view

    n = int(getattr(world, "dim", 2))
    lo, hi = world_view(world)
    paths: list[str] = []
    occ = getattr(world, "map", None)
    if n == 2:
        col = _OBSTACLE if color is None else color
        if occ is not None:
            outlines = [shape_outline(s) for s in world.obstacles]
            V, F = flat_mesh(outlines)
            if F.shape[1]:
                meshcat.SetTriangleMesh(f"{root}/map", V, F, col)
                paths.append(f"{root}/map")
        else:
            for j, s in enumerate(world.obstacles):
                V, F = flat_mesh([shape_outline(s, (lo, hi))])
                if not F.shape[1]:
                    continue  # a half-plane outside the view
                meshcat.SetTriangleMesh(f"{root}/obstacles/{j}", V, F, col)
                paths.append(f"{root}/obstacles/{j}")
        ws = getattr(world, "workspace", None)
        if workspace and ws is not None:
            P = shape_outline(ws.as_shape(), (lo, hi), k=256)
            P = np.vstack([P, P[:1]])
            line = np.asfortranarray(np.column_stack([P[:, 0], np.zeros(len(P)), P[:, 1]]).T)
            meshcat.SetLine(f"{root}/workspace", line, 3.0, _WORKSPACE)
            paths.append(f"{root}/workspace")
        return paths
    from srhc_drake.world import shapes as S

    col = _OBSTACLE_3D if color is None else color
    for j, s in enumerate(world.obstacles):
        p = f"{root}/obstacles/{j}"
        prim = shape_pose(s)
        if prim is not None:
            meshcat.SetObject(p, prim[0], col)
            meshcat.SetTransform(p, prim[1])
        elif isinstance(s, S.Polytope):
            meshcat.SetTriangleMesh(p, *_polytope_mesh(s.vertices, s.faces), col)
        elif isinstance(s, S.HalfSpace):
            cut = _clipped_box(lo, hi, s.normal, s.offset)
            if cut is None:
                continue
            meshcat.SetTriangleMesh(p, *_polytope_mesh(cut.vertices, cut.faces), col)
        else:
            raise TypeError(f"cannot draw {type(s).__name__} on Meshcat")
        paths.append(p)
    ws = getattr(world, "workspace", None)
    box = None if ws is None else ws.as_shape()
    if workspace and isinstance(box, S.Box):  # a ball workspace surrounds the camera: not drawn
        h = 0.5 * np.asarray(box.size, float)
        st, en = _box_edges(-h, h)
        R = np.eye(3) if box.rotation is None else np.asarray(box.rotation, float)
        c = np.asarray(box.center, float)[:, None]
        st, en = np.asfortranarray(R @ st + c), np.asfortranarray(R @ en + c)
        meshcat.SetLineSegments(f"{root}/workspace", st, en, 2.0, _WORKSPACE)
        paths.append(f"{root}/workspace")
    return paths
