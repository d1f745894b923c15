"""Meshcat drawings of the vehicles, for :class:`srhc_drake.viz.meshcat_view.NavigationVisualizer`.

A drawing has ``size`` (the length of the pose vector it reads), ``draw(meshcat, path)`` (sets the
geometry once, under ``path``, in the vehicle's frame) and ``transform(pose)`` (the
``RigidTransform`` of that frame in the world); the visualizer moves the frame at every publish,
also into a recording, so the HTML replay shows the vehicle.

:class:`UnicycleBody`: the body disc of radius r_b about the axle, a heading bar from the axle
forward, and the look-ahead point ℓ ahead (the point the exit-time law steers). The 2-D scene lies
in the world x–z plane, (x₁, x₂) ↦ (x₁, 0, x₂), so the heading θ is a rotation by −θ about the
world y axis.

:class:`QuadrotorBody`: a simple body (no mesh of Drake's quadrotor ships with the wheel used
here): two crossed arms of length 2L and four rotor discs, in the frame of the state's position
and roll–pitch–yaw (3-D scenes are drawn as they are).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pydrake.geometry import Box, Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

if TYPE_CHECKING:
    import numpy as np
    from pydrake.geometry import Meshcat

    from srhc_drake.robots.unicycle import UnicycleParams

__all__ = ["QuadrotorBody", "UnicycleBody"]

_BODY = Rgba(0.95, 0.6, 0.1, 0.85)
_HEADING = Rgba(0.2, 0.2, 0.2, 1.0)
_POINT = Rgba(0.05, 0.25, 0.85, 1.0)


class UnicycleBody:
    """The unicycle's body, heading and look-ahead point; pose q = (x, y, θ)."""

    size = 3

    def __init__(self, params: UnicycleParams):
        self.params = params

    def draw(self, meshcat: Meshcat, path: str) -> None:
        r, ell = float(self.params.body_radius), float(self.params.look_ahead)
        disk = RollPitchYaw(math.pi / 2, 0.0, 0.0)
        meshcat.SetObject(f"{path}/body", Cylinder(max(r, 1e-3), 0.01), _BODY)
        meshcat.SetTransform(f"{path}/body", RigidTransform(disk, [0.0, 0.02, 0.0]))
        length = max(r, ell)
        meshcat.SetObject(f"{path}/heading", Box(length, 0.012, 0.25 * max(r, 0.02)), _HEADING)
        meshcat.SetTransform(f"{path}/heading", RigidTransform([0.5 * length, 0.0, 0.0]))
        meshcat.SetObject(f"{path}/look_ahead", Sphere(0.12 * max(r, 0.05)), _POINT)
        meshcat.SetTransform(f"{path}/look_ahead", RigidTransform([ell, -0.01, 0.0]))

    def transform(self, q: np.ndarray) -> RigidTransform:
        return RigidTransform(RotationMatrix.MakeYRotation(-float(q[2])), [q[0], 0.0, q[1]])


class QuadrotorBody:
    """The quadrotor's arms and rotors; pose = the 12-state (position, roll–pitch–yaw, rates)."""

    size = 12

    def __init__(self, arm_length: float = 0.15, rotor_radius: float = 0.08):
        self.L, self.r = float(arm_length), float(rotor_radius)

    def draw(self, meshcat: Meshcat, path: str) -> None:
        L, r = self.L, self.r
        meshcat.SetObject(f"{path}/arm_x", Box(2 * L, 0.02, 0.02), _HEADING)
        meshcat.SetObject(f"{path}/arm_y", Box(0.02, 2 * L, 0.02), _HEADING)
        for k, (x, y) in enumerate(((L, 0), (0, L), (-L, 0), (0, -L))):
            meshcat.SetObject(f"{path}/rotor{k}", Cylinder(r, 0.01), _BODY)
            meshcat.SetTransform(f"{path}/rotor{k}", RigidTransform([x, y, 0.02]))

    def transform(self, s: np.ndarray) -> RigidTransform:
        return RigidTransform(RollPitchYaw(s[3], s[4], s[5]), [s[0], s[1], s[2]])
