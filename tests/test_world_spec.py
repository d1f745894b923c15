"""Tests of srhc_drake.world.spec: scene entries -> shapes, and one-line errors naming the field."""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the field types.

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.world import (
    Ball,
    Box,
    BoxWorkspace,
    Capsule,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    Polygon,
    Polytope,
    World,
    rotation_rpy,
)
from srhc_drake.world.spec import (
    ObstacleSpec,
    parse_obstacle,
    parse_obstacles,
    parse_workspace,
    parse_world,
)

SCENE = """
workspace: {type: box, center: [0, 0], size: [10, 8]}
obstacles:
  - {type: ball, center: [1.0, 2.0], radius: 0.3}
  - {type: box, center: [3.0, 0.0], size: [1.0, 0.5], yaw: 0.3}
  - {type: polygon, vertices: [[0, 0], [1, 0], [0.5, 1]]}
  - {type: polytope, A: [[1, 0], [0, 1], [-1, -1]], b: [1, 1, 1]}
  - {type: halfspace, normal: [0, 1], offset: -3.5}
  - {type: capsule, a: [-3, 0], b: [-2, 1], radius: 0.2}
  - {type: ellipsoid, center: [-2, -2], radii: [1.0, 0.5], yaw: 0.2}
"""


def test_a_yaml_scene_parses_into_the_shapes():
    import yaml

    world = parse_world(yaml.safe_load(SCENE))
    kinds = [type(s) for s in world.obstacles]
    assert kinds == [Ball, Box, Polygon, Polytope, HalfSpace, Capsule, Ellipsoid]
    box = world.obstacles[1]
    assert np.allclose(
        box.rotation, [[math.cos(0.3), -math.sin(0.3)], [math.sin(0.3), math.cos(0.3)]]
    )
    assert isinstance(world.workspace, BoxWorkspace)
    assert world.clearance([[1.0, 2.0]])[0] == pytest.approx(-0.3)


def test_3d_entries_with_angles_and_matrices():
    R = rotation_rpy(0.1, 0.2, 0.3)
    shapes = parse_obstacles(
        [
            {
                "type": "box",
                "center": [0, 0, 1],
                "size": [1, 1, 2],
                "roll": 0.1,
                "pitch": 0.2,
                "yaw": 0.3,
            },
            {
                "type": "cylinder",
                "center": [0, 0, 0],
                "radius": 0.3,
                "length": 2.0,
                "rotation": R.tolist(),
            },
            {"type": "ellipsoid", "center": [1, 1, 1], "radii": [1, 2, 3]},
        ]
    )
    assert np.allclose(shapes[0].rotation, R) and np.allclose(shapes[1].rotation, R)
    assert isinstance(shapes[1], Cylinder) and np.array_equal(shapes[2].rotation, np.eye(3))


def test_drake_typed_loader_records():
    from dataclasses import dataclass, field

    from pydrake.common.yaml import yaml_load_typed

    @dataclass
    class Scene:
        workspace: ObstacleSpec = field(default_factory=ObstacleSpec)
        obstacles: list[ObstacleSpec] = field(default_factory=list)

    scene = yaml_load_typed(schema=Scene, data=SCENE)
    world = parse_world({"workspace": scene.workspace, "obstacles": scene.obstacles})
    ref = parse_world(__import__("yaml").safe_load(SCENE))
    x = np.random.default_rng(0).uniform(-5, 5, size=(200, 2))
    assert np.array_equal(world.clearance(x), ref.clearance(x))
    with pytest.raises(InputError) as err:
        parse_obstacle(ObstacleSpec(type="ball", center=[0.0, 0.0]), "world.obstacles[2]")
    assert err.value.field == "world.obstacles[2].radius"


BAD = [
    ({"type": "box", "center": [0, 0], "size": [1, 0]}, "world.obstacles[3].size"),
    ({"type": "box", "center": [0, 0], "size": [1, 1], "color": "red"}, "world.obstacles[3].color"),
    ({"type": "box", "center": [0, 0], "size": [1, 1], "roll": 0.1}, "world.obstacles[3].roll"),
    ({"type": "box", "center": [0, 0], "size": [1, 1], "yaw": "a"}, "world.obstacles[3].yaw"),
    (
        {"type": "box", "center": [0, 0], "size": [1, 1], "yaw": 0.1, "rotation": [[1, 0], [0, 1]]},
        "world.obstacles[3].rotation",
    ),
    (
        {
            "type": "box",
            "center": [0, 0, 0],
            "size": [1, 1, 1],
            "rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]],
        },
        "world.obstacles[3].rotation",
    ),
    ({"type": "box", "size": [1, 1]}, "world.obstacles[3].center"),
    ({"type": "blob", "center": [0, 0]}, "world.obstacles[3].type"),
    ({"center": [0, 0]}, "world.obstacles[3].type"),
    ({"type": "ball", "center": [0, 0], "radius": -1}, "world.obstacles[3].radius"),
    (
        {"type": "polygon", "vertices": [[0, 0], [2, 0], [1, 0.2], [1, 2]]},
        "world.obstacles[3].vertices",
    ),
    ({"type": "polytope", "A": [[1, 0], [0, 1]], "b": [1, 1]}, "world.obstacles[3].A"),
    ({"type": "halfspace", "normal": [0, 0]}, "world.obstacles[3].normal"),
    ({"type": "capsule", "a": [0, 0], "b": [1, 0, 0], "radius": 1}, "world.obstacles[3].b"),
    ({"type": "cylinder", "center": [0, 0], "radius": 1, "length": 1}, "world.obstacles[3].center"),
    ({"type": "ellipsoid", "center": [0, 0], "radii": [1, math.nan]}, "world.obstacles[3].radii"),
    ("ball", "world.obstacles[3]"),
]


@pytest.mark.parametrize("entry, fld", BAD)
def test_bad_entries_name_the_field(entry, fld):
    with pytest.raises(InputError) as err:
        parse_obstacle(entry, "world.obstacles[3]")
    assert err.value.field == fld
    assert "\n" not in str(err.value)


def test_bad_worlds_name_the_field():
    cases = [
        (
            {
                "obstacles": [
                    {"type": "ball", "center": [0, 0], "radius": 1},
                    {"type": "ball", "center": [0, 0, 0], "radius": 1},
                ]
            },
            "world.obstacles[1]",
        ),
        (
            {
                "workspace": {"type": "ball", "center": [0, 0, 0], "radius": 5},
                "obstacles": [{"type": "ball", "center": [0, 0], "radius": 1}],
            },
            "world.obstacles[0]",
        ),
        (
            {"workspace": {"type": "capsule", "a": [0, 0], "b": [1, 1], "radius": 1}},
            "world.workspace.type",
        ),
        ({"workspace": {"type": "box", "center": [0, 0], "size": [1, -1]}}, "world.workspace.size"),
        ({"obstacles": {"type": "ball"}}, "world.obstacles"),
        ({"walls": []}, "world.walls"),
        ({}, "world"),
    ]
    for mapping, fld in cases:
        with pytest.raises(InputError) as err:
            parse_world(mapping)
        assert err.value.field == fld, (mapping, str(err.value))


def test_workspace_entries():
    ws = parse_workspace({"type": "polygon", "vertices": [[0, 0], [4, 0], [4, 3], [0, 3]]})
    assert World((), ws).clearance([[1.0, 1.0]])[0] == pytest.approx(1.0)
    ws = parse_workspace({"type": "ball", "center": [0, 0, 0], "radius": 2})
    assert World((), ws).clearance([[0.5, 0.0, 0.0]])[0] == pytest.approx(1.5)


def test_world_from_a_ball_scenario_matches_its_clearance():
    from srhc_drake.scenario.model import load_scenario
    from srhc_drake.world.spec import world_from_scenario

    scen = load_scenario("paper_fig2")
    world = world_from_scenario(scen)
    assert len(world.obstacles) == len(scen.obstacles)
    x = np.random.default_rng(3).uniform(-10, 10, size=(2000, scen.n))
    assert np.allclose(world.clearance(x), scen.clearance(x), rtol=0, atol=1e-13)
