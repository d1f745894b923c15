"""Worlds as robots meet them: obstacle shapes, scene files read through Drake, occupancy maps.

- :mod:`srhc_drake.world.shapes`: the obstacle shapes (2-D and 3-D, world coordinates);
- :mod:`srhc_drake.world.scene_files`: ``load_scene`` (SDFormat, URDF, Gazebo ``.world``);
- :mod:`srhc_drake.world.barn`: the 30 shipped BARN worlds;
- :mod:`srhc_drake.world.occupancy`: ``load_occupancy_map`` (ROS ``map_server`` YAML + image).

The submodules are imported on use (``from srhc_drake.world.scene_files import load_scene``), so
that importing the package does not import pydrake.
"""
