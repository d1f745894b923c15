"""Worlds of obstacles of any shape and their certified clearance (issue 23).

:mod:`srhc_drake.world.shapes` holds the shape and workspace records, :mod:`.clearance` the one
home of point-to-obstacle distance (:class:`World`), :mod:`.spec` the parser of scenario
``obstacles`` entries; :mod:`.scene_files` reads SDFormat, URDF and Gazebo ``.world`` files through
Drake (``load_scene``), :mod:`.barn` the shipped BARN worlds, :mod:`.occupancy` ROS ``map_server``
occupancy maps. The names below are imported on use (:func:`srhc_drake.core.exports.lazy_exports`),
so that importing the package (or a scenario) imports neither pydrake nor numba.
"""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "Ball": "srhc_drake.world.shapes:Ball",
    "BallWorkspace": "srhc_drake.world.shapes:BallWorkspace",
    "Box": "srhc_drake.world.shapes:Box",
    "BoxWorkspace": "srhc_drake.world.shapes:BoxWorkspace",
    "Capsule": "srhc_drake.world.shapes:Capsule",
    "Cylinder": "srhc_drake.world.shapes:Cylinder",
    "Ellipsoid": "srhc_drake.world.shapes:Ellipsoid",
    "HalfSpace": "srhc_drake.world.shapes:HalfSpace",
    "Polygon": "srhc_drake.world.shapes:Polygon",
    "PolygonWorkspace": "srhc_drake.world.shapes:PolygonWorkspace",
    "Polytope": "srhc_drake.world.shapes:Polytope",
    "rotation_2d": "srhc_drake.world.shapes:rotation_2d",
    "rotation_rpy": "srhc_drake.world.shapes:rotation_rpy",
    "Shape": "srhc_drake.world.shapes:Shape",
    "ShapeSet": "srhc_drake.world.clearance:ShapeSet",
    "signed_distance": "srhc_drake.world.clearance:signed_distance",
    "Workspace": "srhc_drake.world.shapes:Workspace",
    "World": "srhc_drake.world.clearance:World",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
