"""Vehicles behind the point plant's ports: the unicycle and the quadrotor (docs/robots.md)."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "AdaptedVehicle": "srhc_drake.robots.vehicles:AdaptedVehicle",
    "LookAheadAdapter": "srhc_drake.robots.unicycle:LookAheadAdapter",
    "QuadrotorVehicle": "srhc_drake.robots.quadrotor:QuadrotorVehicle",
    "UnicyclePlant": "srhc_drake.robots.unicycle:UnicyclePlant",
    "UnicycleVehicle": "srhc_drake.robots.unicycle:UnicycleVehicle",
    "VelocityLQR": "srhc_drake.robots.quadrotor:VelocityLQR",
    "WindQuadrotorPlant": "srhc_drake.robots.quadrotor:WindQuadrotorPlant",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
