"""Meshcat draws the true shapes of a world scenario (srhc_drake/viz/meshcat_world.py; issue 23):
read back from a headless ``pydrake.geometry.Meshcat`` (its packed scene objects and transforms,
no browser): the objects exist at their paths, with the geometry and pose of each shape."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams

from srhc_drake.scenario import load_scenario
from srhc_drake.scenario.world_settings import scenario_world
from srhc_drake.viz.meshcat_view import ROOT, NavigationVisualizer
from srhc_drake.viz.meshcat_world import DEPTH, draw_world_meshcat
from srhc_drake.viz.world_figures import shape_outline, world_view
from srhc_drake.world import shapes as S
from srhc_drake.world.clearance import World

msgpack = pytest.importorskip("msgpack")


@pytest.fixture(scope="module")
def mc():
    return Meshcat(MeshcatParams(host="localhost", port=None))


def _object(mc, path):
    return msgpack.unpackb(mc._GetPackedObject(path), raw=False, strict_map_key=False)


def _matrix(mc, path) -> np.ndarray:
    """The 4 × 4 transform set at ``path`` (column-major in the message)."""
    t = msgpack.unpackb(mc._GetPackedTransform(path), raw=False)
    return np.array(t["matrix"], float).reshape(4, 4).T


def _positions(obj) -> np.ndarray:
    """The (N, 3) vertex positions of a triangle-mesh object."""
    arr = obj["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    return np.frombuffer(arr.data, dtype=np.float32).reshape(-1, 3).astype(float)


def test_office_shapes_are_drawn_as_their_outlines(mc):
    """office_2d through the run's visualizer: every obstacle j at /srhc/obstacles/j, a flat mesh
    whose vertices are the shape's outline (the rotated meeting table's four corners, the
    ellipse, the triangle) embedded as (x₁, DEPTH, x₂); the box workspace's outline."""
    sc = load_scenario("office_2d")
    NavigationVisualizer(sc, mc)
    world = scenario_world(sc)
    view = world_view(world)
    for j, shape in enumerate(world.obstacles):
        P = _positions(_object(mc, f"{ROOT}/obstacles/{j}"))
        want = shape_outline(shape, view)
        np.testing.assert_allclose(P[1:, [0, 2]], want, atol=1e-5)
        np.testing.assert_allclose(P[:, 1], DEPTH, atol=1e-7)
    table = world.obstacles[8]  # the meeting table, yaw 0.4
    assert isinstance(table, S.Box)
    P = _positions(_object(mc, f"{ROOT}/obstacles/8"))[1:, [0, 2]]
    c, s = np.cos(0.4), np.sin(0.4)
    corner = np.array([6.0, 4.0]) + np.array([[c, -s], [s, c]]) @ np.array([0.6, 1.0])
    assert np.min(np.linalg.norm(P - corner, axis=1)) < 1e-5
    assert mc.HasPath(f"{ROOT}/workspace") and not mc.HasPath(f"{ROOT}/obstacles/14")


def test_map_cells_are_one_mesh(mc):
    """two_rooms_map: the occupied and unknown cells (row runs) as one mesh at /srhc/map, with
    every run's four corners and its centre."""
    sc = load_scenario("two_rooms_map")
    NavigationVisualizer(sc, mc)
    world = scenario_world(sc)
    P = _positions(_object(mc, f"{ROOT}/map"))
    assert P.shape[0] == 5 * len(world.obstacles)
    box = world.obstacles[0]
    np.testing.assert_allclose(P[1:5, [0, 2]], shape_outline(box), atol=1e-5)
    assert not mc.HasPath(f"{ROOT}/obstacles/0")


def test_scene_file_world_in_3d(mc):
    """forest_room_3d (an SDFormat file read through Drake): each cylinder, box, ... of the file
    at its path with its pose; the room's box workspace as its 12 edges."""
    sc = load_scenario("forest_room_3d")
    NavigationVisualizer(sc, mc)
    world = scenario_world(sc)
    for j, shape in enumerate(world.obstacles):
        path = f"{ROOT}/obstacles/{j}"
        geo = _object(mc, path)["object"]["geometries"][0]
        if isinstance(shape, S.Cylinder):
            assert geo["type"] == "CylinderGeometry"
            assert abs(geo["radiusTop"] - shape.radius) < 1e-12
            assert abs(geo["height"] - shape.length) < 1e-12
        X = _matrix(mc, path)
        np.testing.assert_allclose(X[:3, 3], shape.center, atol=1e-12)
        np.testing.assert_allclose(X[:3, :3], shape.rotation, atol=1e-12)
    assert mc.HasPath(f"{ROOT}/workspace")


def test_every_3d_shape_type(mc):
    """A 3-D world of every type: primitives with their poses (a yawed box, a capsule whose z
    axis runs from a to b, an ellipsoid, a ball), a polytope's mesh on its vertices, and a
    half-space cut to the view box (all its vertices in the box and on the obstacle side)."""
    from srhc_drake.world.shapes import rotation_rpy

    R = rotation_rpy(0.1, 0.2, 0.7)
    shapes = [
        S.Box(np.array([1.0, 1.0, 1.0]), np.array([0.4, 0.6, 0.8]), R),
        S.Capsule(np.array([3.0, 1.0, 0.5]), np.array([3.0, 2.0, 1.5]), 0.2),
        S.Ellipsoid(np.array([1.0, 3.0, 1.0]), np.array([0.3, 0.2, 0.5]), R),
        S.Ball(np.array([3.0, 3.0, 2.0]), 0.3),
        S.Polytope(
            np.vstack([np.eye(3), -np.ones((1, 3))]), np.array([3.5, 2.5, 2.5, -7.0])
        ),  # fmt: skip
        S.HalfSpace(np.array([0.0, 0.0, 1.0]), 0.2),
    ]
    ws = S.BoxWorkspace(np.array([2.0, 2.0, 1.5]), np.array([4.0, 4.0, 3.0]))
    world = World(shapes, ws, dim=3)
    root = "/test3d"
    paths = draw_world_meshcat(mc, world, root)
    assert paths == [f"{root}/obstacles/{j}" for j in range(6)] + [f"{root}/workspace"]
    X = _matrix(mc, f"{root}/obstacles/0")
    np.testing.assert_allclose(X[:3, :3], R, atol=1e-12)
    np.testing.assert_allclose(X[:3, 3], [1.0, 1.0, 1.0], atol=1e-12)
    X = _matrix(mc, f"{root}/obstacles/1")
    np.testing.assert_allclose(X[:3, 2], np.array([0.0, 1.0, 1.0]) / np.sqrt(2), atol=1e-12)
    np.testing.assert_allclose(X[:3, 3], [3.0, 1.5, 1.0], atol=1e-12)
    cap = _object(mc, f"{root}/obstacles/1")["object"]["geometries"][0]
    assert cap["type"] == "CapsuleGeometry" and abs(cap["radius"] - 0.2) < 1e-12
    assert abs(cap["height"] - np.sqrt(2.0)) < 1e-12
    P = _positions(_object(mc, f"{root}/obstacles/4"))
    np.testing.assert_allclose(np.sort(P, axis=0), np.sort(shapes[4].vertices, axis=0), atol=1e-5)
    lo, hi = world_view(world)
    H = _positions(_object(mc, f"{root}/obstacles/5"))
    assert np.all(H >= lo - 1e-5) and np.all(H <= hi + 1e-5) and np.all(H[:, 2] <= 0.2 + 1e-5)
    assert np.isclose(H[:, 2].max(), 0.2, atol=1e-5) and np.isclose(H[:, 2].min(), lo[2], atol=1e-5)


def test_half_plane_is_clipped_to_the_view_2d(mc):
    """A 2-D half-plane: its mesh is the view box cut by it."""
    world = World(
        [S.HalfSpace(np.array([1.0, 1.0]), 1.0), S.Ball(np.array([2.0, 2.0]), 0.3)],
        S.BoxWorkspace(np.array([1.5, 1.5]), np.array([3.0, 3.0])),
        dim=2,
    )
    draw_world_meshcat(mc, world, "/test2d")
    lo, hi = world_view(world)
    P = _positions(_object(mc, "/test2d/obstacles/0"))[:, [0, 2]]
    assert np.all(P >= lo - 1e-5) and np.all(P <= hi + 1e-5)
    assert np.all(P @ np.array([1.0, 1.0]) <= 1.0 + 1e-5)
    assert mc.HasPath("/test2d/obstacles/1") and mc.HasPath("/test2d/workspace")
