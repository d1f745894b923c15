"""Worlds of obstacles of any shape and their certified clearance (issue 23).

:mod:`srhc_drake.world.shapes` holds the shape and workspace records, :mod:`.clearance` the one
home of point-to-obstacle distance (:class:`World`), :mod:`.spec` the parser of scenario
``obstacles`` entries; :mod:`.scene_files` reads SDFormat, URDF and Gazebo ``.world`` files through
Drake (``load_scene``), :mod:`.barn` the shipped BARN worlds, :mod:`.occupancy` ROS ``map_server``
occupancy maps. Those three are imported on use, so that importing the package does not import
pydrake.
"""

from srhc_drake.world.clearance import ShapeSet, World, signed_distance
from srhc_drake.world.shapes import (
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
    Shape,
    Workspace,
    rotation_2d,
    rotation_rpy,
)

__all__ = [
    "Ball",
    "BallWorkspace",
    "Box",
    "BoxWorkspace",
    "Capsule",
    "Cylinder",
    "Ellipsoid",
    "HalfSpace",
    "Polygon",
    "PolygonWorkspace",
    "Polytope",
    "Shape",
    "ShapeSet",
    "Workspace",
    "World",
    "rotation_2d",
    "rotation_rpy",
    "signed_distance",
]
