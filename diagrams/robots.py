"""The robots the command line can put into the navigation diagrams (``--robot``).

``quadrotor`` (3-D scenes): :class:`srhc_drake.robots.quadrotor.QuadrotorVehicle` (LQR velocity loop
of weight ``--q-v``, wind σ_w ``--wind-sigma``) in the world inflated by ``QUADROTOR_MARGIN``;
its guarantee is measured, not proven (docs/robots.md §2).

:func:`make_robot` returns a :class:`Robot`: the world the controller plans in (the scenario
itself for the point; for the unicycle ``scenario.inflated(ℓ + r_b)``, docs/robots.md §1; in a
world scenario the world padded by the margin, ``world.pad``, srhc_drake/world/padded.py), a fresh
vehicle system for each diagram (``plant()``: None for the point, whose plant the builders make),
its Meshcat drawing (``body``) and :meth:`Robot.report`, the vehicle's own figures for a run (the
body's clearance in the original world, measured on the logged poses).

A robot with actuator limits fixes the input bound of a sampled design: :meth:`Robot.input_bound`
is ``UnicycleParams.speed_bound()`` (the largest ‖u‖ whose wheel command meets the limits at every
heading, Claim 3), and a larger ``--u-max`` is refused (the actuators would saturate); a unicycle
without limits at a rate needs ``--u-max`` (refused otherwise: the sampled exact law's ‖u‖
reached 20–35 at 100 Hz, issue 25).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

from srhc_drake.core.errors import InputError
from srhc_drake.robots.footprint import inflated_for_footprint as _inflated_for_footprint

if TYPE_CHECKING:
    import argparse

    from srhc_drake.diagrams.builder import SimulationResult
    from srhc_drake.diagrams.sampled import SampledSimulationResult
    from srhc_drake.robots.lagging import LagTolerantGeodesicHorizon, LagTolerantRecedingHorizon
    from srhc_drake.robots.quadrotor import QuadrotorVehicle
    from srhc_drake.robots.unicycle import UnicycleParams
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.scenario.settings import ControlSettings

__all__ = [
    "CUSTOM",
    "ROBOTS",
    "Robot",
    "add_robot_arguments",
    "load_factory",
    "make_robot",
    "robot_from_args",
    "VehicleFactory",
    "robot_from_settings",
]

ROBOTS = ("point", "unicycle", "quadrotor")

#: ``--robot module:factory``: a user's vehicle (:func:`load_factory`, docs/robots.md §3)
CUSTOM = "custom"

#: the quadrotor's footprint: arm length of Drake's QuadrotorPlant (0.15 m) plus a rotor radius
QUADROTOR_MARGIN = 0.25

#: the quadrotor's law in ``srhc run`` (docs/robots.md, "Vehicles that lag"): bounded, each
#: domain's penalty capped so that ‖u‖ ≤ QUADROTOR_U_MAX [m/s]; its plan keeps
#: QUADROTOR_LAG_MARGIN [m] between the outer spheres and the inflated obstacles, and a recovery
#: domain (clearance margin the scenario's own) keeps the exit state QUADROTOR_RECOVERY_ROOM [m]
#: inside (srhc_drake.robots.lagging.LagTolerantRecedingHorizon)
QUADROTOR_U_MAX = 4.0
QUADROTOR_LAG_MARGIN = 0.2
QUADROTOR_RECOVERY_ROOM = 0.1
QUADROTOR_RECOVERY_FRACTION = 0.5
#: the quadrotor's lag margin in a world scenario (its geodesic plan): the reference path needs a
#: clearance of margin + h√3 (h the planner's grid step, ≈ 0.1 m over forest_room_3d), and the
#: widest path of forest_room_3d padded by QUADROTOR_MARGIN keeps 0.256 m, so 0.2 m leaves no
#: plan there; 0.08 m does (68 domains, measured)
QUADROTOR_WORLD_LAG_MARGIN = 0.08
#: the quadrotor's velocity-loop weight q_v in a world scenario (``--q-v`` still sets it): the
#: steered point trails its command by about v/λ (λ the loop's bandwidth,
#: ``VelocityLQR.bandwidth``), which must fit in the lag margin at the speed limit:
#: V_COMMAND_MAX/λ ≤ QUADROTOR_WORLD_LAG_MARGIN. q_v = 10 (the ball worlds') has λ = 8.2 1/s,
#: 2/8.2 = 0.24 m; q_v = 100 has λ = 25.8 1/s, 0.078 m. Measured (forest_room_3d, seed 0): with
#: q_v = 10 the recoveries cascade at outward speeds ≈ 1 m/s into the margin layer until the
#: geodesic recovery finds no path (≈ 46 recoveries); with q_v = 100 the run reaches the goal
QUADROTOR_WORLD_Q_V = 100.0
#: the quadrotor's speed limit in a world scenario [m/s] (its ``v_command_max``; V_COMMAND_MAX = 2
#: in the ball worlds): the steered point must stop within the lag margin. Simulated stop of the
#: q_v = 100 loop (tilt limit V_ERROR_MAX) from speed v under a zero command: 0.059 m at 0.5 m/s,
#: 0.075 m at 0.6, 0.094 m at 0.7, 0.17 m at 1, 0.54 m at 2 (the q_v = 10 loop: 0.27 m at 1,
#: 0.89 m at 2); 0.6 m/s keeps it within QUADROTOR_WORLD_LAG_MARGIN
QUADROTOR_WORLD_V_MAX = 0.6

#: why ``--robot unicycle --rate`` without a limit is refused (:meth:`Robot.input_bound`)
UNICYCLE_NEEDS_BOUND = (
    "the unicycle at a control rate needs an input bound: give --u-max, or its limits --v-max / "
    "--omega-max (their speed bound is then the default); without one the sampled law is the "
    "unbounded exact law"
)


#: the speed-limited unicycle's recovery in ``srhc run`` (docs/robots.md, "Vehicles that lag"):
#: under the capped bounded law (‖u‖ ≤ its speed bound) an outer exit near an obstacle can leave
#: the look-ahead point inside the clearance-margin layer; its recovery then plans with margin
#: min(scenario margin, UNICYCLE_RECOVERY_FRACTION · c(x)) and keeps the exit state
#: UNICYCLE_RECOVERY_ROOM [m] inside (at most half its room to that margin)
UNICYCLE_RECOVERY_FRACTION = 0.5
UNICYCLE_RECOVERY_ROOM = 0.1


@dataclass
class Robot:
    """A robot for the diagrams (module docstring)."""

    name: str
    scenario: Scenario
    world: Scenario
    #: UnicycleParams for "unicycle", QuadrotorVehicle for "quadrotor", a VehicleFactory for
    #: CUSTOM, None for "point" (make_robot builds them together)
    params: UnicycleParams | QuadrotorVehicle | VehicleFactory | None = None

    @property
    def _wheels(self) -> UnicycleParams:
        return cast("UnicycleParams", self.params)

    @property
    def _air(self) -> QuadrotorVehicle:
        return cast("QuadrotorVehicle", self.params)

    @property
    def _factory(self) -> VehicleFactory:
        return cast("VehicleFactory", self.params)

    @property
    def body(self) -> Any:
        """The Meshcat drawing of the vehicle (a UnicycleBody, a QuadrotorBody, a user's, or
        None)."""
        if self.name == CUSTOM:
            return self._factory.body
        if self.name == "unicycle":
            from srhc_drake.robots.bodies import UnicycleBody

            return UnicycleBody(self._wheels)
        if self.name == "quadrotor":
            from srhc_drake.robots.bodies import QuadrotorBody

            return QuadrotorBody()
        return None

    def plant(self) -> Any:
        """A new vehicle system for one diagram (None: the point plant)."""
        if self.name == CUSTOM:
            return self._factory(self.world)
        if self.name == "unicycle":
            from srhc_drake.robots.unicycle import UnicycleVehicle

            return UnicycleVehicle.from_scenario(self.world, self._wheels)
        if self.name == "quadrotor":
            return self._air.build(self.world)
        return None

    @property
    def default_controller(self) -> str | None:
        """The law of a continuous-time run when none is asked for: ``bounded`` for a vehicle
        that lags the exact law (the quadrotor; the unicycle with speed limits, whose actuators
        would saturate), None (the scenario's) otherwise (docs/robots.md, "Vehicles that lag")."""
        if self.name == "quadrotor":
            return "bounded"
        if self.name == "unicycle" and math.isfinite(self._wheels.speed_bound()):
            return "bounded"
        return None

    def law_bound(self, variant: str) -> float | None:
        """The input bound of the continuous bounded law (None: the scenario's M alone): the
        unicycle's speed bound (its actuators never saturate, Claim 3), the quadrotor's
        :data:`QUADROTOR_U_MAX`."""
        if variant != "bounded":
            return None
        if self.name == "quadrotor":
            return QUADROTOR_U_MAX
        if self.name == "unicycle" and math.isfinite(self._wheels.speed_bound()):
            return self._wheels.speed_bound()
        return None

    def plan_source(
        self, seed: int | None = None
    ) -> LagTolerantRecedingHorizon | LagTolerantGeodesicHorizon | None:
        """The receding horizon of a continuous-time run (None: the builder's default): for the
        quadrotor a :class:`~srhc_drake.robots.lagging.LagTolerantRecedingHorizon` over the world with
        clearance margin :data:`QUADROTOR_LAG_MARGIN` (:data:`QUADROTOR_WORLD_LAG_MARGIN` in a
        world scenario), recovering with the scenario's own margin
        and :data:`QUADROTOR_RECOVERY_ROOM`; for the unicycle with a finite speed bound one over
        the world itself, recovering with margin min(m, :data:`UNICYCLE_RECOVERY_FRACTION` c(x))
        and :data:`UNICYCLE_RECOVERY_ROOM`. In a world scenario (shapes, scene file, map) the
        same recoveries over its geodesic plan in the padded world
        (:class:`~srhc_drake.robots.lagging.LagTolerantGeodesicHorizon`)."""
        import dataclasses

        from srhc_drake.robots.lagging import LagTolerantGeodesicHorizon, LagTolerantRecedingHorizon
        from srhc_drake.scenario.world_settings import has_world

        w = self.world
        horizon = LagTolerantGeodesicHorizon if has_world(w) else LagTolerantRecedingHorizon
        if self.name == "unicycle" and math.isfinite(self._wheels.speed_bound()):
            return horizon(
                w,
                recovery_margin=w.planner.clearance_margin,
                room=UNICYCLE_RECOVERY_ROOM,
                seed=seed,
                clearance_fraction=UNICYCLE_RECOVERY_FRACTION,
            )
        if self.name != "quadrotor":
            return None
        lag = QUADROTOR_WORLD_LAG_MARGIN if has_world(w) else QUADROTOR_LAG_MARGIN
        margin = max(w.planner.clearance_margin, lag)
        planned = dataclasses.replace(
            w, planner=dataclasses.replace(w.planner, clearance_margin=margin)
        )
        return horizon(
            planned,
            recovery_margin=margin,
            room=QUADROTOR_RECOVERY_ROOM,
            seed=seed,
            clearance_fraction=QUADROTOR_RECOVERY_FRACTION,
        )

    def input_bound(self, u_max: float | None) -> float | None:
        """The design's input bound: ``u_max`` checked against the robot's limits, or the
        robot's bound when ``u_max`` is None (None: no bound; for the unicycle without limits an
        ``InputError``: its sampled law would be the unbounded exact law, module docstring)."""
        if self.name != "unicycle":
            return u_max  # the quadrotor's (and a user's) loop takes any velocity command (measured, not proven)
        bound = self._wheels.speed_bound()
        if u_max is None:
            if not math.isfinite(bound):  # the sampled exact law: ‖u‖ 20–35 measured at 100 Hz
                raise InputError("--u-max", UNICYCLE_NEEDS_BOUND)
            return bound
        if u_max > bound * (1 + 1e-12):
            raise InputError(
                "--u-max",
                f"{u_max:g} exceeds the unicycle's speed bound {bound:g} "
                "(min(v_max, ℓ ω_max, wheel bound)): its actuators would saturate",
            )
        return u_max

    def report(self, result: SimulationResult | SampledSimulationResult) -> dict:
        """The robot's figures of one run (empty for the point)."""
        if self.name == "point":
            return {"robot": "point"}
        if self.name == CUSTOM:
            return {"robot": self._factory.spec}
        if result.pose is None:
            raise ValueError(f"a {self.name} run records its pose (build it with robot.plant())")
        if self.name == "quadrotor":
            body = self.scenario.clearance(result.x) - QUADROTOR_MARGIN
            return {
                "robot": "quadrotor",
                "robot_params": {
                    "q_v": self._air.q_v,
                    "wind_sigma": self._air.wind_sigma,
                    "v_error_max": self._air.v_error_max,
                },
                "footprint_margin": QUADROTOR_MARGIN,
                "body_min_clearance": float(body.min()),
                "body_collided": bool(body.min() <= 0.0),
                "final_pose": [float(v) for v in result.pose[-1][:6]],
            }
        from srhc_drake.robots.unicycle import footprint_clearance

        P = self._wheels
        body = footprint_clearance(self.scenario, result.pose, P.body_radius)
        return {
            "robot": "unicycle",
            "robot_params": {
                "look_ahead": P.look_ahead,
                "body_radius": P.body_radius,
                "v_max": P.v_max if math.isfinite(P.v_max) else None,
                "omega_max": P.omega_max if math.isfinite(P.omega_max) else None,
                "speed_bound": P.speed_bound() if math.isfinite(P.speed_bound()) else None,
            },
            "footprint_margin": P.footprint_margin,
            "body_min_clearance": float(body.min()),
            "body_collided": bool(body.min() <= 0.0),
            "final_pose": [float(v) for v in result.pose[-1]],
        }


def make_robot(
    scenario: Scenario,
    name: str = "point",
    *,
    look_ahead: float | None = None,
    body_radius: float | None = None,
    v_max: float | None = None,
    omega_max: float | None = None,
    q_v: float | None = None,
    wind_sigma: float | None = None,
) -> Robot:
    """The robot ``name`` (``point`` | ``unicycle``) in ``scenario``; the unicycle's parameters
    default to :class:`~srhc_drake.robots.unicycle.UnicycleParams`' (no limits); the quadrotor's
    q_v to 10, and in a world scenario to :data:`QUADROTOR_WORLD_Q_V` with the speed limit
    :data:`QUADROTOR_WORLD_V_MAX` (docs/robots.md, "Vehicles in world scenarios")."""
    if ":" in str(name):
        if any(v is not None for v in (look_ahead, body_radius, v_max, omega_max, q_v, wind_sigma)):
            raise InputError("--robot", "a user's vehicle takes no unicycle/quadrotor parameters")
        return Robot(CUSTOM, scenario, scenario, load_factory(str(name)))
    if name not in ROBOTS:
        raise InputError(
            "--robot", f"unknown robot {name!r}; use one of {ROBOTS} or module:factory"
        )
    wheel = [v for v in (look_ahead, body_radius, v_max, omega_max) if v is not None]
    air = [v for v in (q_v, wind_sigma) if v is not None]
    if name == "point" and (wheel or air):
        raise InputError("--robot", "the vehicle parameters need --robot unicycle or quadrotor")
    if name == "point":
        return Robot("point", scenario, scenario)
    if name == "quadrotor":
        from srhc_drake.robots.quadrotor import QuadrotorVehicle

        if wheel:
            raise InputError(
                "--robot", "--look-ahead, --body-radius, --v-max, --omega-max: unicycle"
            )
        if scenario.n != 3:
            raise InputError("--robot", "the quadrotor flies in a 3-D scenario (n = 3)")
        from srhc_drake.scenario.world_settings import has_world

        in_world = has_world(scenario)
        q_v_default = QUADROTOR_WORLD_Q_V if in_world else 10.0
        quad = QuadrotorVehicle(
            q_v=q_v_default if q_v is None else float(q_v),
            wind_sigma=1.0 if wind_sigma is None else float(wind_sigma),
            **({"v_command_max": QUADROTOR_WORLD_V_MAX} if in_world else {}),
        )
        world = _inflated_for_footprint(scenario, QUADROTOR_MARGIN, "--robot quadrotor")
        return Robot("quadrotor", scenario, world, quad)
    if air:
        raise InputError("--robot", "--q-v and --wind-sigma are the quadrotor's")
    from srhc_drake.robots.unicycle import UnicycleParams

    if scenario.n != 2:
        raise InputError("--robot", "the unicycle drives in a 2-D scenario (n = 2)")
    d = UnicycleParams()
    params = UnicycleParams(
        look_ahead=d.look_ahead if look_ahead is None else float(look_ahead),
        body_radius=d.body_radius if body_radius is None else float(body_radius),
        v_max=d.v_max if v_max is None else float(v_max),
        omega_max=d.omega_max if omega_max is None else float(omega_max),
    )
    return Robot(
        "unicycle", scenario, _inflated_for_footprint(scenario, params.footprint_margin), params
    )


@dataclass
class VehicleFactory:
    """A user's ``--robot module:factory`` (:func:`load_factory`): called with the world, the
    factory's plant, checked for the point plant's ports; ``spec`` the text, ``body`` the
    factory's ``body`` attribute (a Meshcat drawing, or None)."""

    spec: str
    factory: Callable[[Scenario], Any]
    body: Any = None

    def __call__(self, scenario: Scenario) -> Any:
        plant = self.factory(scenario)
        for port in ("u_port", "w_port", "x_port"):
            if not hasattr(plant, port):
                raise InputError(
                    "--robot",
                    f"{self.spec} returned a system without {port} (the point plant's ports u, "
                    "w, x; srhc_drake.robots.port_map.PortMappedVehicle maps them)",
                )
        return plant


def load_factory(spec: str) -> VehicleFactory:
    """The factory of ``--robot module:factory``: ``module`` imported (a dotted name on the
    Python path, or a ``.py`` file), ``factory`` a callable ``factory(scenario) -> plant`` (a
    Drake system with the point plant's ports ``u``, ``w``, ``x`` kept as ``u_port``,
    ``w_port``, ``x_port``, e.g. a :class:`srhc_drake.robots.port_map.PortMappedVehicle`; docs/
    robots.md §3), called once per diagram. Returned with ``.spec`` (the text) and ``.body``
    (the factory's ``body`` attribute, a Meshcat drawing, or None)."""
    import importlib
    import importlib.util
    from pathlib import Path

    module_name, _, attr = spec.rpartition(":")
    if not module_name or not attr:
        raise InputError("--robot", f"a user's vehicle is module:factory, got {spec!r}")
    try:
        if module_name.endswith(".py"):
            path = Path(module_name)
            if not path.is_file():
                raise InputError("--robot", f"file not found: {module_name}")
            mspec = importlib.util.spec_from_file_location(path.stem, path)
            if mspec is None or mspec.loader is None:
                raise InputError("--robot", f"cannot load {module_name} as a module")
            module = importlib.util.module_from_spec(mspec)
            mspec.loader.exec_module(module)
        else:
            module = importlib.import_module(module_name)
    except ImportError as exc:
        raise InputError("--robot", f"cannot import {module_name!r}: {exc}") from None
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise InputError("--robot", f"{module_name} has no callable {attr!r}")

    return VehicleFactory(spec, factory, getattr(factory, "body", None))


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """``--robot`` and the unicycle's ``--look-ahead``, ``--body-radius``, ``--v-max``,
    ``--omega-max`` (``srhc run``, ``srhc montecarlo``)."""
    parser.add_argument(
        "--robot",
        default="point",
        metavar="{point,unicycle,quadrotor,module:factory}",
        help="the vehicle (default point); module:factory runs a user's plant (docs/robots.md §3)",
    )
    parser.add_argument("--look-ahead", type=float, default=None, help="unicycle: ℓ [m]")
    parser.add_argument("--body-radius", type=float, default=None, help="unicycle: r_b [m]")
    parser.add_argument("--v-max", type=float, default=None, help="unicycle: |v| limit [m/s]")
    parser.add_argument("--omega-max", type=float, default=None, help="unicycle: |ω| limit [rad/s]")
    parser.add_argument("--q-v", type=float, default=None, help="quadrotor: velocity-loop weight")
    parser.add_argument("--wind-sigma", type=float, default=None, help="quadrotor: wind σ_w")


def robot_from_args(scenario: Scenario, args: argparse.Namespace) -> Robot:
    """:func:`make_robot` from the flags of :func:`add_robot_arguments`."""
    return make_robot(
        scenario,
        args.robot,
        look_ahead=args.look_ahead,
        body_radius=args.body_radius,
        v_max=args.v_max,
        omega_max=args.omega_max,
        q_v=args.q_v,
        wind_sigma=args.wind_sigma,
    )


def robot_from_settings(scenario: Scenario, settings: ControlSettings) -> Robot:
    """:func:`make_robot` from resolved control settings
    (:class:`srhc_drake.scenario.settings.ControlSettings`: the robot and its options)."""
    return make_robot(scenario, settings.robot, **settings.robot_options())
