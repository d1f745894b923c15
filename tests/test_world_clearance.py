"""Tests of srhc_drake.world: the shapes' validation and the certified clearance.

Every 3-D shape is checked against Drake's ``QueryObject.ComputeSignedDistanceToPoint`` (the
shape registered in a SceneGraph as an anchored proximity geometry; the threshold is infinite, so
every geometry answers) at random points inside and outside, to 1e-9. A 2-D shape is checked
as an extrusion evaluated at z = 0: a disc as a long Cylinder, a box as a tall Box, an ellipse as
a capsule as a Capsule lying in the plane, a half-plane as a
HalfSpace, a polygon as a tall prism (Drake Convex). Polytopes are compared with Drake's Convex
(its point distance is exact for convex polytopes) and a box as a Polytope with Drake's Box.
Drake's ellipsoid distance is not exact (DRAKE_ELLIPSOID_NOTE): ellipsoids and ellipses are
checked against an independent dense-sampling-plus-local-minimisation reference.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import boundary_gaps, radius_rtol
from srhc_drake.world import (
    Ball,
    BallWorkspace,
    Box,
    BoxWorkspace,
    Capsule,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    Polygon,
    PolygonWorkspace,
    Polytope,
    World,
    rotation_2d,
    rotation_rpy,
    signed_distance,
)

TOL = 1e-9


# ---------------------------------------------------------------- Drake reference
def _write_obj(path, V, faces):
    with open(path, "w") as fh:
        for v in V:
            fh.write("v {:.17g} {:.17g} {:.17g}\n".format(*v))
        for f in faces:
            for k in range(1, len(f) - 1):
                fh.write(f"f {f[0] + 1} {f[k] + 1} {f[k + 1] + 1}\n")


def _frame_with_z(axis):
    """A rotation whose third column is the unit vector ``axis``."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(t, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _embed(R2):
    R = np.eye(3)
    R[:2, :2] = R2
    return R


def _drake_geometry(shape, tmp_path, k):
    """(Drake shape, rotation, translation) of a world shape (2-D: extruded along z)."""
    from pydrake.geometry import Box as DBox
    from pydrake.geometry import Capsule as DCapsule
    from pydrake.geometry import Convex as DConvex
    from pydrake.geometry import Cylinder as DCylinder
    from pydrake.geometry import Ellipsoid as DEllipsoid
    from pydrake.geometry import HalfSpace as DHalfSpace
    from pydrake.geometry import Sphere

    n = shape.dim
    pad = (lambda v: np.append(v, 0.0)) if n == 2 else (lambda v: np.asarray(v, float))
    if isinstance(shape, Ball):
        if n == 2:
            return DCylinder(shape.radius, 1e3), np.eye(3), pad(shape.center)
        return Sphere(shape.radius), np.eye(3), shape.center
    if isinstance(shape, Box):
        size = list(shape.size) + ([1e3] if n == 2 else [])
        R = _embed(shape.rotation) if n == 2 else shape.rotation
        return DBox(*size), R, pad(shape.center)
    if isinstance(shape, Cylinder):
        return DCylinder(shape.radius, shape.length), shape.rotation, shape.center
    if isinstance(shape, Capsule):
        a, b = pad(shape.a), pad(shape.b)
        return DCapsule(shape.radius, np.linalg.norm(b - a)), _frame_with_z(b - a), 0.5 * (a + b)
    if isinstance(shape, Ellipsoid):
        if n == 2:
            r = list(shape.radii) + [10.0 * float(np.max(shape.radii))]
            return DEllipsoid(*r), _embed(shape.rotation), pad(shape.center)
        return DEllipsoid(*shape.radii), shape.rotation, shape.center
    if isinstance(shape, HalfSpace):
        nrm = pad(shape.normal)
        return DHalfSpace(), _frame_with_z(nrm), nrm * shape.offset
    if isinstance(shape, (Polygon, Polytope)):
        if n == 2:
            V2 = shape.vertices if isinstance(shape, Polygon) else shape.polygon.vertices
            m = V2.shape[0]
            V = np.vstack(
                [
                    np.column_stack([V2, np.full(m, -500.0)]),
                    np.column_stack([V2, np.full(m, 500.0)]),
                ]
            )
            faces = [list(range(m))[::-1], list(range(m, 2 * m))]
            faces += [[i, (i + 1) % m, m + (i + 1) % m, m + i] for i in range(m)]
        else:
            V, faces = shape.vertices, shape.faces
        path = tmp_path / f"shape{k}.obj"
        _write_obj(path, V, faces)
        return DConvex(str(path)), np.eye(3), np.zeros(3)
    raise AssertionError(type(shape))


def drake_signed_distances(shapes, points, tmp_path):
    """(P, m): Drake's signed distance from each point (padded with z = 0 in 2-D) to each shape."""
    from pydrake.geometry import GeometryInstance, ProximityProperties, SceneGraph
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    sg = builder.AddSystem(SceneGraph())
    src = sg.RegisterSource("test")
    ids = {}
    for k, s in enumerate(shapes):
        g, R, p = _drake_geometry(s, tmp_path, k)
        pose = RigidTransform(RotationMatrix(np.asarray(R)), np.asarray(p, float))
        gid = sg.RegisterAnchoredGeometry(src, GeometryInstance(pose, g, f"s{k}"))
        sg.AssignRole(src, gid, ProximityProperties())
        ids[gid] = k
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    q = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(ctx))
    P = np.asarray(points, float)
    out = np.full((P.shape[0], len(shapes)), np.nan)
    for i, x in enumerate(P):
        x3 = np.append(x, 0.0) if x.shape[0] == 2 else x
        for r in q.ComputeSignedDistanceToPoint(x3, threshold=math.inf):
            out[i, ids[r.id_G]] = r.distance
    return out


def _surface_gap(p, r, q):
    """‖x(θ, φ) − q‖² and its gradient, x = r ∘ (sin θ cos φ, sin θ sin φ, cos θ)."""
    st, ct, sp, cp = math.sin(p[0]), math.cos(p[0]), math.sin(p[1]), math.cos(p[1])
    d = r * np.array([st * cp, st * sp, ct]) - q
    dt = r * np.array([ct * cp, ct * sp, -st])
    dp = r * np.array([-st * sp, st * cp, 0.0])
    return float(d @ d), np.array([2.0 * d @ dt, 2.0 * d @ dp])


def ellipsoid_reference(e, points):
    """The signed distance to an ellipsoid by an independent method: the surface x(θ, φ) =
    c + R diag(radii) (sin θ cos φ, sin θ sin φ, cos θ) (2-D: c + R diag(radii) (cos θ, sin θ))
    sampled densely, the best samples refined by a local minimisation of ‖x(θ, φ) − y‖² (near a
    minimum the distance is second order in the parameters' error, so a parameter error of 1e-7
    leaves < 1e-13 in the distance); the sign from Σ (q_k / radii_k)² < 1."""
    from scipy.optimize import minimize, minimize_scalar

    n = e.dim
    if n == 2:
        t = np.linspace(-math.pi, math.pi, 4001)
        grid = np.column_stack([t])
        surf = lambda p: np.stack([np.cos(p[..., 0]), np.sin(p[..., 0])], -1)  # noqa: E731
    else:
        th, ph = np.meshgrid(np.linspace(0, math.pi, 121), np.linspace(-math.pi, math.pi, 241))
        grid = np.column_stack([th.ravel(), ph.ravel()])
        surf = lambda p: np.stack(  # noqa: E731
            [
                np.sin(p[..., 0]) * np.cos(p[..., 1]),
                np.sin(p[..., 0]) * np.sin(p[..., 1]),
                np.cos(p[..., 0]),
            ],
            -1,
        )
    out = np.empty(len(points))
    for i, y in enumerate(np.asarray(points, float)):
        q = e.rotation.T @ (y - e.center)
        S = surf(grid) * e.radii
        d2 = np.sum((S - q) ** 2, axis=1)
        best = math.inf
        for k in np.argsort(d2)[:3]:
            if n == 2:
                h = 2.0 * (t[1] - t[0])
                res = minimize_scalar(
                    lambda a, q=q: float(np.sum((surf(np.array([a])) * e.radii - q) ** 2)),
                    bounds=(grid[k, 0] - h, grid[k, 0] + h),
                    method="bounded",
                    options={"xatol": 1e-12},
                )
                best = min(best, res.fun)
                continue
            res = minimize(
                _surface_gap,
                grid[k],
                args=(e.radii, q),
                jac=True,
                method="BFGS",
                options={"gtol": 1e-15, "maxiter": 500},
            )
            best = min(best, res.fun)
        d = math.sqrt(best)
        out[i] = -d if np.sum((q / e.radii) ** 2) < 1.0 else d
    return out


#: Drake computes an ellipsoid's point distance by FCL's GJK/EPA with distance_tolerance 1e-6
#: (geometry/proximity/distance_to_point_callback.cc), not exactly: at seed 2303 below it is off
#: by 0.17 at one point (0.326 against 0.158, which the independent minimisation confirms) and
#: by 1e-5 to 3e-4 at many. Ellipsoids are therefore checked against ellipsoid_reference.
DRAKE_ELLIPSOID_NOTE = "GJK/EPA to 1e-6, not exact"


def _random_rotation(rng, n):
    Q, R = np.linalg.qr(rng.normal(size=(n, n)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


def _points_around(shape, rng, count):
    """Uniform points in the shape's bounding box grown by a fifth of its size, the half-space's
    in a box about its plane, and a tenth as many near the centre (inside a thin rotated box)."""
    lo, hi = shape.bounding_box()
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        c = shape.normal * shape.offset
        lo, hi = c - 2.0, c + 2.0
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    if isinstance(shape, (Polygon, Polytope)):
        mid = shape.vertices.mean(axis=0)
    near = mid + rng.uniform(-0.02, 0.02, size=(count // 10, lo.shape[0])) * half  # inside
    return np.vstack([mid + rng.uniform(-1.2, 1.2, size=(count, lo.shape[0])) * half, near])


def _shapes_3d(rng):
    shapes = []
    for _ in range(3):
        R = _random_rotation(rng, 3)
        c = rng.uniform(-2, 2, 3)
        shapes.append(Ball(c, rng.uniform(0.2, 1.5)))
        shapes.append(Box(c, rng.uniform(0.2, 2.0, 3), R))
        shapes.append(Cylinder(c, rng.uniform(0.2, 1.0), rng.uniform(0.3, 2.0), R))
        shapes.append(Capsule(c, c + rng.normal(size=3), rng.uniform(0.1, 0.8)))
        shapes.append(Ellipsoid(c, rng.uniform(0.25, 1.0, 3), R))
        shapes.append(HalfSpace(rng.normal(size=3), rng.uniform(-1, 1)))
        # a random polytope: the hull of random points, as A x <= b
        from scipy.spatial import ConvexHull

        hull = ConvexHull(c + rng.normal(size=(12, 3)))
        eq = hull.equations  # a·x + d <= 0
        shapes.append(Polytope(eq[:, :3], -eq[:, 3]))
    # a box as a polytope: compared with Drake's Box below as well
    return shapes


def _shapes_2d(rng):
    shapes = []
    for _ in range(3):
        c = rng.uniform(-2, 2, 2)
        ang = rng.uniform(-math.pi, math.pi)
        shapes.append(Ball(c, rng.uniform(0.2, 1.5)))
        shapes.append(Box.planar(c, rng.uniform(0.2, 2.0, 2), ang))
        shapes.append(Capsule(c, c + rng.normal(size=2), rng.uniform(0.1, 0.8)))
        shapes.append(Ellipsoid(c, rng.uniform(0.25, 1.0, 2), rotation_2d(ang)))
        shapes.append(HalfSpace(rng.normal(size=2), rng.uniform(-1, 1)))
        t = np.sort(rng.uniform(0, 2 * math.pi, 7))
        shapes.append(Polygon(c + np.column_stack([np.cos(t), np.sin(t)]) * rng.uniform(0.3, 2)))
        t = np.arange(7) * 2 * math.pi / 7 + rng.uniform(0, 0.5, 7)  # no gap of π: bounded
        A = np.column_stack([np.cos(t), np.sin(t)])
        shapes.append(Polytope(A, A @ c + rng.uniform(0.2, 1.0, 7)))
    return shapes


@pytest.mark.parametrize("dim", [2, 3])
def test_every_shape_agrees_with_drake_inside_and_outside(dim, tmp_path):
    rng = np.random.default_rng(2300 + dim)
    shapes = _shapes_3d(rng) if dim == 3 else _shapes_2d(rng)
    for k, s in enumerate(shapes):
        pts = _points_around(s, rng, 300)
        ours = signed_distance(s, pts)
        ref = drake_signed_distances([s], pts, tmp_path)[:, 0]
        assert np.all(np.isfinite(ref))
        if isinstance(s, Ellipsoid):  # Drake: GJK, not exact (DRAKE_ELLIPSOID_NOTE)
            pts = pts[:60]
            ours, ref = ours[:60], ellipsoid_reference(s, pts)
        least = 5
        assert np.sum(ref < 0) >= least and np.sum(ref > 0) >= least, (k, type(s).__name__)
        err = np.abs(ours - ref)
        assert np.max(err) <= TOL, (k, type(s).__name__, np.max(err))
        # the stated bound, taken twice: ours and the reference's own rounding (Drake evaluates
        # the same closed forms; the minimisation is exact to < 1e-15 here)
        assert np.all(err <= 2.0 * World([s]).error_bound_at(pts)), (k, type(s).__name__)


def test_box_as_polytope_agrees_with_drake_box(tmp_path):
    rng = np.random.default_rng(7)
    R = _random_rotation(rng, 3)
    c, size = np.array([0.3, -0.2, 1.0]), np.array([1.0, 0.4, 2.5])
    A = np.vstack([R.T, -R.T])
    b = np.concatenate([R.T @ c + size / 2, -(R.T @ c) + size / 2])
    poly, box = Polytope(A, b), Box(c, size, R)
    pts = _points_around(box, rng, 400)
    ref = drake_signed_distances([box], pts, tmp_path)[:, 0]
    assert np.max(np.abs(signed_distance(poly, pts) - ref)) <= TOL
    assert np.max(np.abs(signed_distance(box, pts) - ref)) <= TOL
    assert poly.vertices.shape == (8, 3) and len(poly.faces) == 6


def test_ellipsoid_on_its_symmetry_planes_and_centre():
    """Eberly's special branches: points with zero local coordinates (the closest point off the
    plane of the smallest axis, or the lower-dimensional problem), the centre, a sphere."""
    e = Ellipsoid([0.0, 0.0, 0.0], [1.0, 2.0, 3.0])
    rng = np.random.default_rng(3)
    pts = rng.uniform(-4, 4, size=(240, 3))
    for k in range(3):
        pts[80 * k : 80 * k + 40, k] = 0.0
    pts[80 * k + 40 : 80 * k + 80, [k, (k + 1) % 3]] = 0.0
    pts = np.vstack([pts, np.zeros(3), 0.2 * pts[:60]])
    ours = signed_distance(e, pts)
    sub = np.r_[0:240:6, 240:301:3]
    assert np.max(np.abs(ours[sub] - ellipsoid_reference(e, pts[sub]))) <= TOL
    assert signed_distance(e, [0.0, 0.0, 0.0]) == -1.0
    sphere_like = Ellipsoid([1.0, 2.0, 3.0], [0.7, 0.7, 0.7])
    x = rng.normal(size=(50, 3))
    assert (
        np.max(np.abs(signed_distance(sphere_like, x) - signed_distance(Ball([1, 2, 3], 0.7), x)))
        <= 1e-14
    )


@pytest.mark.parametrize("dim", [2, 3])
def test_world_is_the_minimum_over_shapes_and_the_workspace_gap(dim, tmp_path):
    rng = np.random.default_rng(40 + dim)
    shapes = (_shapes_3d(rng) if dim == 3 else _shapes_2d(rng))[:7]
    shapes = [s for s in shapes if not isinstance(s, (HalfSpace, Ellipsoid))]  # Drake: GJK
    ws = BoxWorkspace(np.zeros(dim), np.full(dim, 8.0))
    world = World(shapes, ws)
    pts = rng.uniform(-4.5, 4.5, size=(500, dim))
    ref = drake_signed_distances(shapes, pts, tmp_path)
    go, gw, idx = world.clearance_parts(pts)
    assert np.max(np.abs(go - ref.min(axis=1))) <= TOL
    assert np.array_equal(idx, np.argmin(world.signed_distances(pts), axis=1))
    wref = -drake_signed_distances([ws.as_shape()], pts, tmp_path)[:, 0]
    assert np.max(np.abs(gw - wref)) <= TOL
    assert np.any(gw < 0) and np.any(gw > 0)
    assert np.array_equal(world.clearance(pts), np.minimum(go, gw))


def test_workspaces_ball_and_polygon():
    ws = BallWorkspace([1.0, 2.0], 3.0)
    x = np.array([[1.0, 2.0], [4.0, 2.0], [6.0, 2.0]])
    assert World((), ws).clearance(x) == pytest.approx([3.0, 0.0, -2.0], abs=1e-15)
    sq = PolygonWorkspace([[0, 0], [0, 2], [2, 2], [2, 0]])  # clockwise: reversed
    assert np.allclose(sq.vertices, [[2, 0], [2, 2], [0, 2], [0, 0]])
    got = World((), sq).clearance([[1.0, 1.0], [1.5, 1.0], [3.0, 1.0], [3.0, 3.0]])
    assert got == pytest.approx([1.0, 0.5, -1.0, -math.sqrt(2.0)], abs=1e-15)


def test_ball_world_agrees_with_the_existing_ball_clearance():
    """The disc world of srhc_drake.core.geometry: the same parts to radius_rtol."""
    rng = np.random.default_rng(5)
    oc, orad = rng.uniform(-4, 4, size=(30, 2)), rng.uniform(0.1, 0.5, 30)
    world = World([Ball(c, r) for c, r in zip(oc, orad)], BallWorkspace([0.0, 0.0], 6.0))
    x = rng.uniform(-6, 6, size=(1000, 2))
    go, gw, _ = world.clearance_parts(x)
    ro, rw = boundary_gaps(x, oc, orad, [0.0, 0.0], 6.0)
    assert np.allclose(go, ro, rtol=0, atol=10 * radius_rtol(2) * 10)
    assert np.allclose(gw, rw, rtol=0, atol=10 * radius_rtol(2) * 10)


def barn_world(count=250, seed=0):
    rng = np.random.default_rng(seed)
    xs, ys = np.arange(-4.5, 1e-9, 0.15), np.arange(0.0, 9.6 + 1e-9, 0.15)
    grid = np.array([(x, y) for x in xs for y in ys])
    pick = grid[rng.choice(grid.shape[0], size=count, replace=False)]
    ws = BoxWorkspace([-2.25, 4.8], [4.5, 9.6])
    return World([Ball(c, 0.075) for c in pick], ws)


def test_spatial_index_gives_the_brute_force_values_bit_for_bit():
    world = barn_world()
    assert world.index_stats["cells"] > 0
    rng = np.random.default_rng(11)
    x = np.vstack(
        [
            rng.uniform([-4.6, -0.1], [0.1, 9.7], size=(20000, 2)),  # some outside the grid
            np.round(rng.uniform([-4.5, 0.0], [0.0, 9.6], size=(2000, 2)) / 0.15)
            * 0.15,  # cells' edges
        ]
    )
    a = world.clearance_parts(x)
    b = world.clearance_parts(x, use_index=False)
    for u, v in zip(a, b):
        assert np.array_equal(u, v)
    # a mixed 2-D world and a 3-D one
    rng = np.random.default_rng(12)
    for dim in (2, 3):
        shapes = _shapes_2d(rng) if dim == 2 else _shapes_3d(rng)
        shapes = [s for s in shapes if not isinstance(s, HalfSpace)] + [
            HalfSpace(np.eye(dim)[0], -3.5)
        ]
        world = World(shapes, BoxWorkspace(np.zeros(dim), np.full(dim, 8.0)))
        assert world.index_stats["cells"] > 0
        x = rng.uniform(-4.2, 4.2, size=(5000, dim))
        for u, v in zip(world.clearance_parts(x), world.clearance_parts(x, use_index=False)):
            assert np.array_equal(u, v)


def test_error_bound_and_nan_points():
    world = barn_world()
    assert 0.0 < world.error_bound < 1e-12
    go, gw, idx = world.clearance_parts([[math.nan, 1.0], [-2.0, 4.0]])
    assert math.isnan(go[0]) and math.isnan(gw[0]) and idx[0] == -1 and idx[1] >= 0
    assert World([HalfSpace([1.0, 0.0], 0.0)]).error_bound == math.inf
    empty = World((), dim=3)
    go, gw, idx = empty.clearance_parts(np.zeros((2, 3)))
    assert np.all(np.isinf(go)) and np.all(np.isinf(gw)) and np.all(idx == -1)


def test_half_space_sign_convention():
    """The obstacle is {x : normal·x ≤ offset}; the normal is made unit."""
    h = HalfSpace([0.0, 2.0], 2.0)  # the obstacle y <= 1
    assert h.offset == 1.0 and np.array_equal(h.normal, [0.0, 1.0])
    assert signed_distance(h, [[0.0, 3.0], [0.0, 0.0]]) == pytest.approx([2.0, -1.0])


def test_rotation_helpers():
    assert np.allclose(rotation_2d(math.pi / 2) @ [1.0, 0.0], [0.0, 1.0])
    assert np.allclose(rotation_rpy(yaw=math.pi / 2) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    b = Box.planar([0.0, 0.0], [2.0, 1.0], math.pi / 2)
    assert signed_distance(b, [[0.0, 1.5], [1.0, 0.0]]) == pytest.approx([0.5, 0.5])


BAD = [
    (lambda: Ball([0.0, 0.0], 0.0), "Ball.radius"),
    (lambda: Ball([0.0, 0.0], -1.0), "Ball.radius"),
    (lambda: Ball([0.0, math.nan], 1.0), "Ball.center"),
    (lambda: Ball([0.0, 0.0, 0.0, 0.0], 1.0), "Ball.center"),
    (lambda: Ball([0.0, 0.0], math.inf), "Ball.radius"),
    (lambda: Box([0.0, 0.0], [1.0, 0.0]), "Box.size"),
    (lambda: Box([0.0, 0.0], [1.0, 1.0, 1.0]), "Box.size"),
    (lambda: Box([0.0, 0.0], [1.0, 1.0], [[1.0, 0.1], [0.0, 1.0]]), "Box.rotation"),
    (lambda: Box([0.0, 0.0], [1.0, 1.0], [[-1.0, 0.0], [0.0, 1.0]]), "Box.rotation"),
    (lambda: Box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], np.eye(2)), "Box.rotation"),
    (lambda: Polygon([[0, 0], [2, 0], [1, 0.2], [1, 2]]), "Polygon.vertices"),  # not convex
    (lambda: Polygon([[0, 0], [1, 0]]), "Polygon.vertices"),
    (lambda: Polygon([[0, 0], [1, 0], [1, 0], [0, 1]]), "Polygon.vertices"),
    (lambda: Polygon([[0, 0], [1, 0], [2, 0]]), "Polygon.vertices"),
    (
        lambda: Polygon([[math.cos(t), math.sin(t)] for t in np.arange(5) * 4 * math.pi / 5]),
        "Polygon.vertices",
    ),  # a pentagram winds twice
    (lambda: Polytope(np.eye(3), [1.0, 1.0, 1.0]), "Polytope.A"),  # too few rows
    (lambda: Polytope(np.vstack([np.eye(3), [[-1.0, 0.0, 0.0]]]), [1, 1, 1, 1]), "Polytope.A"),
    (lambda: Polytope(np.vstack([np.eye(3), -np.eye(3)]), [1, 1, 1, -2, 1, 1]), "Polytope.A"),
    (lambda: Polytope(np.vstack([np.eye(3), -np.eye(3)]), [1, 1, 0, 1, 1, 0]), "Polytope.A"),
    (lambda: Polytope(np.vstack([np.eye(3), -np.eye(3)]), [1, 1, 1]), "Polytope.b"),
    (lambda: HalfSpace([0.0, 0.0], 1.0), "HalfSpace.normal"),
    (lambda: HalfSpace([1.0, 0.0], math.nan), "HalfSpace.offset"),
    (lambda: Capsule([0.0, 0.0], [1.0, 0.0, 0.0], 0.5), "Capsule.b"),
    (lambda: Capsule([0.0, 0.0], [1.0, 0.0], 0.0), "Capsule.radius"),
    (lambda: Ellipsoid([0.0, 0.0, 0.0], [1.0, -1.0, 1.0]), "Ellipsoid.radii"),
    (lambda: Cylinder([0.0, 0.0], 1.0, 1.0), "Cylinder.center"),
    (lambda: Cylinder([0.0, 0.0, 0.0], 1.0, 0.0), "Cylinder.length"),
    (lambda: BoxWorkspace([0.0, 0.0], [1.0, -1.0]), "BoxWorkspace.size"),
    (lambda: BallWorkspace([0.0, 0.0], "big"), "BallWorkspace.radius"),
    (lambda: PolygonWorkspace([[0, 0], [1, 1]]), "PolygonWorkspace.vertices"),
    (lambda: World([Ball([0.0, 0.0], 1.0), Ball([0.0, 0.0, 0.0], 1.0)]), "obstacles"),
    (lambda: World([Ball([0.0, 0.0], 1.0)], BallWorkspace([0.0, 0.0, 0.0], 5.0)), "obstacles"),
    (lambda: World(["ball"]), "obstacles[0]"),
    (lambda: World([Ball([0.0, 0.0], 1.0)]).clearance([[0.0, 0.0, 0.0]]), "points"),
]


@pytest.mark.parametrize("make, fld", BAD)
def test_bad_input_names_the_field(make, fld):
    with pytest.raises(InputError) as err:
        make()
    assert err.value.field == fld
    assert "\n" not in str(err.value)


def test_records_are_immutable_and_normalised():
    b = Box([0.0, 0.0, 0.0], [1.0, 2.0, 3.0], rotation_rpy(0.1, 0.2, 0.3) * (1 + 1e-9))
    assert np.max(np.abs(b.rotation.T @ b.rotation - np.eye(3))) < 1e-15
    with pytest.raises(ValueError):
        b.center[0] = 1.0
    with pytest.raises(AttributeError):
        b.size = np.ones(3)
    cw = Polygon([[0, 0], [0, 1], [1, 0]])
    assert np.allclose(cw.vertices, [[1, 0], [0, 1], [0, 0]])


def _exact_sd(shape, x):
    """The signed distance in 40-digit arithmetic (mpmath) from the stored float parameters:
    the closed forms of srhc_drake.world.clearance, exact up to 1e-40 relative."""
    import mpmath as mp

    mp.mp.dps = 40
    X = [mp.mpf(float(t)) for t in x]

    def local(c, R):
        d = [X[i] - mp.mpf(float(c[i])) for i in range(len(X))]
        return [
            mp.fsum(mp.mpf(float(R[i, j])) * d[i] for i in range(len(X))) for j in range(len(X))
        ]

    def seg(p, q):
        P = [mp.mpf(float(t)) for t in p]
        D = [mp.mpf(float(q[i])) - P[i] for i in range(len(P))]
        dd = mp.fsum(t * t for t in D)
        s = mp.fsum((X[i] - P[i]) * D[i] for i in range(len(P))) / dd
        s = min(max(s, mp.mpf(0)), mp.mpf(1))
        return mp.sqrt(mp.fsum((P[i] + s * D[i] - X[i]) ** 2 for i in range(len(P))))

    if isinstance(shape, Ball):
        return mp.sqrt(
            mp.fsum((X[i] - float(shape.center[i])) ** 2 for i in range(len(X)))
        ) - float(shape.radius)
    if isinstance(shape, Box):
        q = local(shape.center, shape.rotation)
        e = [abs(q[k]) - mp.mpf(float(shape.size[k])) / 2 for k in range(len(q))]
        return mp.sqrt(mp.fsum(max(t, 0) ** 2 for t in e)) + min(max(e), 0)
    if isinstance(shape, Cylinder):
        q = local(shape.center, shape.rotation)
        er = mp.sqrt(q[0] ** 2 + q[1] ** 2) - float(shape.radius)
        ez = abs(q[2]) - mp.mpf(float(shape.length)) / 2
        return mp.sqrt(max(er, 0) ** 2 + max(ez, 0) ** 2) + min(max(er, ez), 0)
    if isinstance(shape, Capsule):
        return seg(shape.a, shape.b) - float(shape.radius)
    if isinstance(shape, HalfSpace):
        return mp.fsum(float(shape.normal[i]) * X[i] for i in range(len(X))) - float(shape.offset)
    V = shape.vertices
    m = V.shape[0]
    s = max(
        mp.fsum(
            [
                (float(V[(i + 1) % m, 1]) - float(V[i, 1])) * (X[0] - float(V[i, 0])),
                -(float(V[(i + 1) % m, 0]) - float(V[i, 0])) * (X[1] - float(V[i, 1])),
            ]
        )
        for i in range(m)
    )
    if s > 0:
        return min(seg(V[i], V[(i + 1) % m]) for i in range(m))
    return max(  # inside: the largest (negative) distance to an edge's line
        mp.fsum(
            [
                (float(V[(i + 1) % m, 1]) - float(V[i, 1])) * (X[0] - float(V[i, 0])),
                -(float(V[(i + 1) % m, 0]) - float(V[i, 0])) * (X[1] - float(V[i, 1])),
            ]
        )
        / mp.sqrt(
            (float(V[(i + 1) % m, 0]) - float(V[i, 0])) ** 2
            + (float(V[(i + 1) % m, 1]) - float(V[i, 1])) ** 2
        )
        for i in range(m)
    )


def test_error_bound_holds_against_40_digit_arithmetic():
    """|φ̂ − φ| ≤ error_bound_at for the closed-form shapes, φ evaluated with mpmath at 40 digits
    from the same stored parameters, at random points about the shapes (inside and outside)."""
    rng = np.random.default_rng(99)
    shapes = [
        s
        for s in _shapes_3d(rng) + _shapes_2d(rng)
        if isinstance(s, (Ball, Box, Cylinder, Capsule, HalfSpace, Polygon))
    ]
    worst = 0.0
    for s in shapes:
        pts = _points_around(s, rng, 25)
        ours = signed_distance(s, pts)
        bound = World([s]).error_bound_at(pts)
        for x, v, b in zip(pts, ours, bound):
            err = abs(float(_exact_sd(s, x)) - v)
            worst = max(worst, err / b)
            assert err <= b, (type(s).__name__, x, err, b)
    assert worst < 1.0
    print(f"largest error / bound: {worst:.3f}")
