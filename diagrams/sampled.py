"""The sampled-data navigation diagram: the plant under a controller that runs at a fixed rate.

Wiring only (the controller is :class:`srhc_drake.systems.sampled_controller.SampledExitTimeController`,
the plant, noise and plan sources those of the continuous diagram, :mod:`srhc_drake.diagrams.builder`)::

    RandomSource(kGaussian, m, h) ─► Gain(1/√h) ─► plant.w
    plant.x ─► controller.x, x logger (every step), sample logger (period Δ), visualizer
    controller.u (held command, discrete state) ─► plant.u, u logger
    controller.plan ─► visualizer

The controller replaces both the continuous exit-time controller and the planner system: it
decides at the samples, so it holds the horizon itself (in its discrete state) and calls the same
horizon source (:func:`srhc_drake.diagrams.builder.make_plan_source`) over a fixed plan — the design's
(with an input bound) or ``plan_scenario``'s (the naive reference). (The receding horizon replans
from switch states on the ε-spheres; sampled switch states lie inside the balls.) There is no
energy integrator: with a held command the energy is a sum over the periods, kept by the
controller.

The noise period h is the scenario's ``simulation.noise_period`` shortened, if needed, to
Δ / ⌈Δ / h⌉ so that it divides the control period Δ = 1/rate: then the command and the noise are
constant on every noise hold, the affine plant advances by exactly u h + σ ξ √h over each, and the
sampled states have the law of the zero-order-hold SDE (docs/sampled_data.md: the path over one period is
Brownian motion with drift). Between samples the path is the Wong–Zakai path of the held noise;
collisions are measured on it at every integrator step (at most h apart).

:func:`simulate_sampled` runs one seeded run and returns a :class:`SampledSimulationResult`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Gain, LogVectorOutput, RandomSource, VectorLogSink

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.diagrams.builder import (
    SimulationResult,
    add_white_noise,
    finish_diagram,
    make_plan_source,
    read_state_logs,
    run_fields,
    run_simulator,
)
from srhc_drake.systems.controller import finalize_markov_string
from srhc_drake.systems.plant import StochasticPlant
from srhc_drake.systems.sampled_controller import SampledExitTimeController

if TYPE_CHECKING:
    from pydrake.geometry import Meshcat

    from srhc_drake.planning.plan import Plan
    from srhc_drake.planning.plan_sources import PlanArgument
    from srhc_drake.planning.sensing import SensingPlan
    from srhc_drake.robots.bodies import QuadrotorBody, UnicycleBody
    from srhc_drake.robots.vehicles import AdaptedVehicle
    from srhc_drake.sampled.design import SampledDesign
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.viz.meshcat_view import NavigationVisualizer

__all__ = [
    "SampledDiagram",
    "SampledSimulationResult",
    "build_sampled_diagram",
    "sampled_noise_period",
    "simulate_sampled",
]


def sampled_noise_period(period: float, h: float) -> float:
    """The largest h' ≤ h that divides the control period Δ: Δ / ⌈Δ/h⌉ (module docstring)."""
    if not (math.isfinite(h) and h > 0):
        raise InputError("noise_period", f"must be positive, got {h}")
    return period / max(1, math.ceil(period / h - 1e-9))


@dataclass
class SampledDiagram:
    """The built sampled-data diagram and its named subsystems; ``design``: the sampled-data
    design (None for the naive law), ``plan``: the plan the controller runs over."""

    diagram: Diagram
    plant: StochasticPlant
    controller: SampledExitTimeController
    noise: RandomSource
    noise_gain: Gain
    x_logger: VectorLogSink
    u_logger: VectorLogSink
    sample_logger: VectorLogSink
    visualizer: NavigationVisualizer | None
    scenario: Scenario
    variant: str
    noise_period: float
    rate_hz: float
    u_max: float
    design: SampledDesign | None = None
    plan: PlanArgument = None  # the plan given to build_sampled_diagram (None: the design's)
    pose_logger: VectorLogSink | None = None


def build_sampled_diagram(
    scenario: Scenario,
    *,
    rate_hz: float | None = None,
    u_max: float | None = None,
    design: SampledDesign | None = None,
    controller: str | None = None,
    M: float | None = None,
    meshcat: Meshcat | None = None,
    plan: PlanArgument = None,
    noise_period: float | None = None,
    capacity: int = 64,
    plant: StochasticPlant | AdaptedVehicle | None = None,
    body: UnicycleBody | QuadrotorBody | None = None,
) -> SampledDiagram:
    """Wire noise → plant ↔ sampled controller (+ loggers, + Meshcat visualizer).

    ``rate_hz``, ``u_max``: the control rate and input bound (default the scenario's
    ``controller.rate_hz`` / ``controller.u_max``; a rate is required). With an input bound the
    controller runs the sampled-data design ``design`` (default
    ``sampled_design.design_for_rate(scenario, rate_hz, u_max, plan=plan)``) over the design's
    plan; without one, the continuous-time law ``controller`` (exact | paper | bounded with
    ``M``; None: the scenario's variant) sampled as it is over ``plan`` (default
    ``plan_selection.plan_scenario(scenario)``): the naive reference. ``noise_period``: h before it is
    fitted to Δ (:func:`sampled_noise_period`). ``plant``, ``body``: a vehicle in place of the
    point plant and its Meshcat drawing, as in :func:`srhc_drake.diagrams.builder.build_navigation_diagram`
    (the vehicle's adapter runs continuously between samples; its pose is logged).
    """
    rate_hz = _scenario_setting(scenario, "rate_hz", rate_hz)
    if design is not None:
        rate_hz = design.rate_hz if rate_hz is None else rate_hz
        u_max = design.u_max if u_max is None else u_max
    if rate_hz is None:
        raise InputError("rate_hz", "a sampled diagram needs a control rate")
    u_max = _scenario_setting(scenario, "u_max", u_max)
    if u_max is not None and design is None:
        from srhc_drake.sampled.world_design import design_at_rate

        # the design reads a Plan's (or SensingPlan's) domains, k and beta_scale (a world
        # scenario: the World design, planned geodesically in the world padded by its buffers)
        design = design_at_rate(
            scenario, rate_hz, u_max, plan=cast("Plan | SensingPlan | None", plan)
        )
    if design is not None:
        assert u_max is not None  # the design's, when not given
        if abs(float(u_max) - design.u_max) > 1e-12 * design.u_max:
            raise InputError("u_max", f"{u_max} differs from the design's {design.u_max}")
        plan = design.plan
        source = make_plan_source(scenario, _design_horizon(scenario, design))
        variant = "bounded"
        capacity = max(capacity, 2 * len(design.plan.domains) + 8)
    else:
        variant = scenario.check_controller(controller)
        if plan is None:
            from srhc_drake.planning.plan_selection import plan_scenario

            plan = plan_scenario(scenario)
        source = make_plan_source(scenario, plan)
    period = 1.0 / float(rate_hz)
    h0 = float(scenario.simulation.noise_period if noise_period is None else noise_period)
    h = sampled_noise_period(period, h0)
    builder = DiagramBuilder()
    # the noise first, as in the continuous diagram (same noise stream for a seed)
    noise, gain = add_white_noise(builder, scenario.sigma_matrix().shape[1], h)
    if plant is None:
        plant = StochasticPlant.from_scenario(scenario)
    plant = builder.AddNamedSystem("plant", plant)
    ctrl = builder.AddNamedSystem(
        "controller",
        SampledExitTimeController.from_scenario(
            scenario,
            source,
            rate_hz=rate_hz,
            design=design,
            variant=variant,
            M=M,
            capacity=capacity,
        ),
    )
    builder.Connect(gain.get_output_port(), plant.w_port)
    builder.Connect(ctrl.u_port, plant.u_port)
    builder.Connect(plant.x_port, ctrl.x_port)
    x_log = LogVectorOutput(plant.x_port, builder)
    x_log.set_name("x_logger")
    u_log = LogVectorOutput(ctrl.u_port, builder)
    u_log.set_name("u_logger")
    s_log = LogVectorOutput(plant.x_port, builder, publish_period=period)
    s_log.set_name("sample_logger")
    q_log, vis, diagram = finish_diagram(
        builder, scenario, plant, ctrl.plan_port, meshcat, body, "sampled"
    )
    return SampledDiagram(
        diagram,
        plant,
        ctrl,
        noise,
        gain,
        x_log,
        u_log,
        s_log,
        vis,
        scenario,
        variant,
        h,
        float(rate_hz),
        ctrl.u_max,
        design,
        plan,
        pose_logger=q_log,
    )


def _design_horizon(scenario, design):
    """What the controller's horizon source runs over: the design's plan, or, for a design with
    sensing, the sensing receding horizon with the design's pads (δ + w, δ_W + w), which senses
    and replans live at every switch sample (docs/sensing.md, "At a control rate"; it makes the
    design's replayed domains, which the controller's law rows are looked up by)."""
    if not design.sensing:
        return design.plan
    from srhc_drake.planning.sensing import SensingRecedingHorizon

    sp = design.plan
    return SensingRecedingHorizon(scenario, radius=sp.radius, pad=(sp.pad, sp.pad_workspace))


def _scenario_setting(scenario: Scenario, name: str, value: float | None) -> float | None:
    """``value``, else the scenario's ``controller.<name>`` when it sets one (> 0): the default of
    :class:`srhc_drake.scenario.settings.ControlSettings`."""
    if value is not None:
        return value
    from srhc_drake.scenario.settings import ControlSettings

    return getattr(ControlSettings.resolve(scenario), name)


@dataclass
class SampledSimulationResult(SimulationResult):
    """A :class:`~srhc_drake.diagrams.builder.SimulationResult` of a sampled run (``u[j]`` is the held
    command applied over the step (t[j−1], t[j]], as logged at the step's end), plus the sampled
    states (``sample_t`` (K,), ``sample_x`` (K, n): the state at every control sample), the
    controller's counters (``samples``, ``recoveries`` (inherited): entries of the samples into a
    recovery shell, ``lost``: samples beyond the recovery ball, ``at_bound``: samples with
    ‖u‖ = u_max), ``outer_exits``: the domains whose outer sphere the logged continuous path
    crossed (a segment's r_max > R, at the integrator steps: the batch engine's
    ``outer_crossed`` counts the bridge between samples too), ``rate_hz``, ``u_max`` and
    ``max_u`` (largest ‖u‖ applied)."""

    rate_hz: float = math.nan
    u_max: float = math.inf
    sample_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sample_x: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    samples: int = 0
    outer_exits: int = 0
    lost: int = 0
    at_bound: int = 0
    max_u: float = 0.0


def simulate_sampled(
    scenario: Scenario,
    seed: int,
    *,
    nav: SampledDiagram | None = None,
    t_max: float | None = None,
    progress: bool = False,
    record: bool = False,
    **build: Any,
) -> SampledSimulationResult:
    """One seeded run of the sampled diagram until the goal, a terminal outer exit or ``t_max``
    (default ``scenario.simulation.t_max``).

    ``nav``: reuse a built diagram (its horizon source is restarted); otherwise ``build`` holds
    the arguments of :func:`build_sampled_diagram`. ``record``: with Meshcat, record the run for
    the HTML replay (the sampled states are drawn as points). ``wall_time`` covers ``AdvanceTo``
    and reading the logs.
    """
    integer("seed", seed, minimum=0)
    if nav is not None:
        if build:
            raise InputError("nav", f"a reused diagram takes no build arguments {sorted(build)}")
        nav.controller.reset()
    else:
        nav = build_sampled_diagram(scenario, **build)
    acc = float(scenario.simulation.accuracy)
    sim, context, t0 = run_simulator(nav, scenario, seed, t_max, acc, progress, record)
    cctx = nav.controller.GetMyContextFromRoot(context)
    t, X, Q = read_state_logs(nav, context)
    U = nav.u_logger.FindLog(context).data().T.copy()
    sl = nav.sample_logger.FindLog(context)
    st, SX = sl.sample_times().copy(), sl.data().T.copy()
    ms = nav.controller.final_markov_string(cctx, X[-1])
    counters = nav.controller.mode(cctx)
    wall = time.perf_counter() - t0
    if nav.visualizer is not None:
        nav.visualizer.draw_points("samples", SX)
        if record:
            nav.visualizer.stop_recording(X, t, Q)
    ms = finalize_markov_string(ms, t, X, scenario.clearance)
    waypoints, seen = [], set()
    for s in ms.segments:
        key = (s.center.tobytes(), s.eps, s.R)
        if key not in seen:
            seen.add(key)
            waypoints.append(s.center.copy())
    return SampledSimulationResult(
        **run_fields(nav, context, seed, t, X, U, ms, wall),
        replans=int(getattr(getattr(nav.controller.source, "rh", None), "replans", 0)),
        recoveries=counters["recoveries"],
        waypoints=waypoints,
        rate_hz=nav.rate_hz,
        u_max=nav.u_max,
        sample_t=st,
        sample_x=SX,
        samples=counters["samples"],
        outer_exits=sum(1 for s in ms.segments if s.r_max > s.R),
        lost=counters["lost"],
        at_bound=counters["at_bound"],
        max_u=float(np.max(np.linalg.norm(U, axis=1))) if len(U) else 0.0,
        pose=Q,
    )
