"""The navigation diagram: white noise → plant ↔ exit-time controller ↔ receding-horizon planner.

Wiring only (the systems are in :mod:`srhc_drake.systems.controller`, the mathematics in
:mod:`srhc_drake.exitlaw.closed_form`, :mod:`srhc_drake.exitlaw.numerical` and :mod:`srhc_drake.planning.domains`)::

    SwitchRestartedNoise(m, h) ─► plant.w      (or RandomSource(kGaussian, m, h) ─► Gain(1/√h))
    plant.x ─► controller.x, planner.x, noise.x, x logger, visualizer
    planner.plan ─► controller.plan, noise.plan, visualizer
    controller.command = [u, ½ uᵀ a⁻¹ u] ─► Demultiplexer ─► u: plant.u (, logger)
                                                      └► Integrator (energy) ─► controller.energy

The noise holds N(0, 1) samples η on intervals of at most h = ``scenario.simulation.noise_period``
seconds, w = η/√δ on a hold of length δ, white noise of unit intensity (docs/mathematics.md); by
default (:class:`srhc_drake.systems.white_noise.SwitchRestartedNoise`) a fresh hold starts at every switch,
so that the noise after a switch is independent of the crossing (docs/drake.md). :func:`simulate`
runs one seeded run (``diagram.SetRandomContext(context, RandomGenerator(seed))`` and the noise
system's seed) with the integrator of ``scenario.simulator`` (Drake's ``SimulatorConfig``, applied
with ``ApplySimulatorConfig``; default the RK3 error-controlled integrator at its target accuracy
10⁻⁴) and ``context.SetAccuracy(scenario.simulation.accuracy)``: the context's accuracy sets the
witness isolation window (0.01 · accuracy seconds, docs/drake.md), so every recorded switch state
lies on its ε-sphere to within |ẋ| · 0.01 · accuracy; it does not reach the integrator's error
control (docs/drake.md, "Simulator settings").
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer,
    Gain,
    Integrator,
    LogVectorOutput,
    RandomSource,
    VectorLogSink,
)

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import INNER, MarkovString
from srhc_drake.core.progress import progress_bar
from srhc_drake.planning.plan_sources import (
    FixedPlanSource,
    PlanArgument,
    RecedingHorizonSource,
    plan_source,
)
from srhc_drake.systems.controller import (
    ExitTimeController,
    RecedingHorizonPlanner,
    finalize_markov_string,
)
from srhc_drake.systems.plant import StochasticPlant
from srhc_drake.systems.white_noise import SwitchRestartedNoise

if TYPE_CHECKING:
    from pydrake.geometry import Meshcat
    from pydrake.systems.framework import Context, OutputPort

    from srhc_drake.diagrams.sampled import SampledDiagram
    from srhc_drake.robots.bodies import QuadrotorBody, UnicycleBody
    from srhc_drake.robots.vehicles import AdaptedVehicle
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.viz.meshcat_view import NavigationVisualizer
    from srhc_drake.world.clearance import World

__all__ = [
    "NavigationDiagram",
    "SimulationResult",
    "add_white_noise",
    "apply_simulator_settings",
    "advance",
    "build_navigation_diagram",
    "finish_diagram",
    "make_plan_source",
    "read_state_logs",
    "run_fields",
    "run_simulator",
    "simulator_config",
    "simulate",
]


def add_white_noise(
    builder: DiagramBuilder, m: int, h: float, name: str = "noise"
) -> tuple[RandomSource, Gain]:
    """Add RandomSource(kGaussian, m, h) followed by Gain(1/√h): unit-intensity white noise.

    Returns (source, gain); the gain's output port is the noise w.
    """
    if not (math.isfinite(h) and h > 0):
        raise InputError("noise_period", f"must be positive, got {h}")
    src = builder.AddNamedSystem(name, RandomSource(RandomDistribution.kGaussian, m, h))
    gain = builder.AddNamedSystem(name + "_scale", Gain(1.0 / math.sqrt(h), m))
    builder.Connect(src.get_output_port(0), gain.get_input_port())
    return src, gain


def make_plan_source(
    scenario: Scenario, plan: PlanArgument = None, seed: int | None = None
) -> FixedPlanSource | RecedingHorizonSource:
    """The planner system's horizon source:
    :func:`srhc_drake.planning.plan_sources.plan_source` (``plan=None``: the scenario's receding
    horizon; a ``RecedingHorizon``: that one; a ``Plan`` or a list of domains: the fixed
    sequence)."""
    return plan_source(scenario, plan, seed)


@dataclass
class NavigationDiagram:
    """The built diagram and its named subsystems."""

    diagram: Diagram
    plant: StochasticPlant
    controller: ExitTimeController
    planner: RecedingHorizonPlanner
    energy: Integrator
    noise: RandomSource
    noise_gain: Gain
    x_logger: VectorLogSink
    u_logger: VectorLogSink | None
    visualizer: NavigationVisualizer | None
    scenario: Scenario
    variant: str
    noise_period: float
    pose_logger: VectorLogSink | None = None


def build_navigation_diagram(
    scenario: Scenario,
    *,
    controller: str | None = None,
    M: float | None = None,
    meshcat: Meshcat | None = None,
    plan: PlanArgument = None,
    noise_period: float | None = None,
    plan_seed: int | None = None,
    log_controls: bool = False,
    plant: StochasticPlant | AdaptedVehicle | None = None,
    body: UnicycleBody | QuadrotorBody | None = None,
    restart_noise: bool = True,
    u_max: float | None = None,
) -> NavigationDiagram:
    """Wire noise → plant ↔ controller ↔ planner (+ logger of x, + Meshcat visualizer).

    ``controller``: exact | paper | bounded | numerical (None, the default: the scenario's own
    ``controller.variant``, as :func:`simulate` uses);
    ``M``: the bounded penalty (default ``scenario.controller.M``); ``meshcat``: a
    ``pydrake.geometry.Meshcat`` to draw on (None: no visualizer); ``plan``: see
    :func:`make_plan_source`; ``noise_period``: h (default ``scenario.simulation.noise_period``);
    ``log_controls``: also log u at every step (``u_logger``). Without it :func:`simulate`
    evaluates u at the logged states after the run (:meth:`ExitTimeController.controls`, the
    same values): a logger of u costs one more Python call of the controller per step, since
    the noise update between two steps invalidates the cached command.

    ``plant``: a vehicle in place of the point plant, any system with input ports ``u`` (n, the
    velocity command of the steered point) and ``w`` (m, unit white noise) and output port ``x``
    (n, the steered point) kept as ``.u_port``, ``.w_port``, ``.x_port`` (docs/robots.md §3,
    e.g. :class:`srhc_drake.robots.unicycle.UnicycleVehicle`). If it also has ``.q_port`` (the
    vehicle's full state or pose) that port is logged (``pose_logger``) and, with Meshcat and a
    ``body`` (a :mod:`srhc_drake.robots.bodies` drawing), drives the drawn body.

    ``restart_noise``: the noise is :class:`srhc_drake.systems.white_noise.SwitchRestartedNoise`, whose
    hold restarts with a fresh sample at every switch (default; docs/drake.md, "White noise"); False:
    Drake's ``RandomSource`` held on the fixed grid of period h (:func:`add_white_noise`), whose
    sample at a switch carries the correlation of the crossing into the next domain (kept to show
    the difference).

    ``u_max``: with ``bounded``, an input bound: each domain's penalty is capped so that its law
    stays within it (:class:`~srhc_drake.systems.controller.ExitTimeController`; a vehicle with actuator
    limits, docs/robots.md).
    """
    variant = scenario.check_controller(controller)
    h = float(scenario.simulation.noise_period if noise_period is None else noise_period)
    builder = DiagramBuilder()
    # the noise first: Diagram.SetRandomContext seeds the subsystems in the order they were added,
    # and the plant's C++ AffineSystem draws its (zero-covariance) random initial state from the
    # same generator; a source added after it would get another stream for the same seed
    m = scenario.sigma_matrix().shape[1]
    if restart_noise:
        noise = gain = builder.AddNamedSystem("noise", SwitchRestartedNoise(m, h, scenario.n))
    else:
        noise, gain = add_white_noise(builder, m, h)
    if plant is None:
        plant = StochasticPlant.from_scenario(scenario)
    plant = builder.AddNamedSystem("plant", plant)
    ctrl = builder.AddNamedSystem(
        "controller", ExitTimeController.from_scenario(scenario, variant, M, u_max=u_max)
    )
    source = make_plan_source(scenario, plan, plan_seed)
    planner = builder.AddNamedSystem(
        "planner",
        RecedingHorizonPlanner(
            scenario.n, source, scenario.start_array, recover=(variant == "bounded")
        ),
    )
    ctrl.prepare(planner.initial_horizon)
    split = builder.AddNamedSystem("command_split", Demultiplexer([scenario.n, 1]))
    builder.Connect(ctrl.command_port, split.get_input_port())
    u_out = split.get_output_port(0)
    energy = builder.AddNamedSystem("energy", Integrator(1))
    builder.Connect(split.get_output_port(1), energy.get_input_port())
    builder.Connect(energy.get_output_port(), ctrl.energy_port)
    builder.Connect(gain.get_output_port(0), plant.w_port)
    builder.Connect(u_out, plant.u_port)
    builder.Connect(plant.x_port, ctrl.x_port)
    builder.Connect(plant.x_port, planner.x_port)
    builder.Connect(planner.plan_port, ctrl.plan_port)
    if restart_noise:
        builder.Connect(plant.x_port, noise.x_port)
        builder.Connect(planner.plan_port, noise.plan_port)
    x_log = LogVectorOutput(plant.x_port, builder)
    x_log.set_name("x_logger")
    u_log = None
    if log_controls:
        u_log = LogVectorOutput(u_out, builder)
        u_log.set_name("u_logger")
    q_log, vis, diagram = finish_diagram(
        builder, scenario, plant, planner.plan_port, meshcat, body, "navigation"
    )
    return NavigationDiagram(
        diagram,
        plant,
        ctrl,
        planner,
        energy,
        noise,
        gain,
        x_log,
        u_log,
        vis,
        scenario,
        variant,
        h,
        pose_logger=q_log,
    )


def add_pose_logger(
    builder: DiagramBuilder, plant: StochasticPlant | AdaptedVehicle
) -> VectorLogSink | None:
    """A logger of the vehicle's ``q`` port (every step) when the plant has one, else None."""
    q_port = getattr(plant, "q_port", None)
    if q_port is None:
        return None
    q_log = LogVectorOutput(q_port, builder)
    q_log.set_name("pose_logger")
    return q_log


def add_visualizer(
    builder: DiagramBuilder,
    scenario: Scenario,
    meshcat: Meshcat,
    plant: StochasticPlant | AdaptedVehicle,
    plan_port: OutputPort,
    body: UnicycleBody | QuadrotorBody | None = None,
) -> NavigationVisualizer:
    """The Meshcat visualizer fed by the steered point ``plant.x``, the ``plan`` and, with a
    ``body`` drawing and a plant that has ``q_port``, the vehicle's pose."""
    from srhc_drake.viz.meshcat_view import NavigationVisualizer

    q_port = getattr(plant, "q_port", None)
    body = body if q_port is not None else None
    vis = builder.AddNamedSystem("visualizer", NavigationVisualizer(scenario, meshcat, body=body))
    builder.Connect(plant.x_port, vis.x_port)
    builder.Connect(plan_port, vis.plan_port)
    if body is not None:
        builder.Connect(q_port, vis.pose_port)
    return vis


def finish_diagram(
    builder: DiagramBuilder,
    scenario: Scenario,
    plant: StochasticPlant | AdaptedVehicle,
    plan_port: OutputPort,
    meshcat: Meshcat | None,
    body: UnicycleBody | QuadrotorBody | None,
    kind: str,
) -> tuple[VectorLogSink | None, NavigationVisualizer | None, Diagram]:
    """The common end of a run diagram: the pose logger (:func:`add_pose_logger`), the Meshcat
    visualizer when ``meshcat`` is given (:func:`add_visualizer`), then ``Build()``, named
    ``srhc_{kind}_{scenario name}``. Returns ``(pose logger or None, visualizer or None,
    diagram)``."""
    q_log = add_pose_logger(builder, plant)
    vis = None
    if meshcat is not None:
        vis = add_visualizer(builder, scenario, meshcat, plant, plan_port, body)
    diagram = builder.Build()
    diagram.set_name(f"srhc_{kind}_{scenario.name or 'scenario'}")
    return q_log, vis, diagram


@dataclass
class SimulationResult:
    """One run: logged samples, the Markov string and how it ended.

    ``t`` (N,), ``x`` (N, n): the logged samples (one per simulator step); ``u`` (N, n): the
    control at them (logged, or evaluated after the run with the laws the controller used);
    ``markov``: the Markov string (r_max and min_clearance filled from the log);
    ``termination``: goal | outer | timeout; ``max_switch_deviation``: the largest
    |‖x_switch − x_i‖ − ε_i| over the recorded inner exits; ``wall_time``: seconds of
    ``AdvanceTo`` and reading the logs; ``sim_time``: simulated seconds; ``replans``: the plans after the first one (one per switch,
    one per recovery); ``recoveries``: outer exits the planner recovered from;
    ``waypoints``: centres of every domain that was active; ``failure``: why a recovery replan
    was impossible (bounded inputs), else empty; ``pose`` (N, k): the vehicle's logged ``q``
    at the same steps (None for the point plant).
    """

    seed: int
    variant: str
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    markov: MarkovString
    termination: str
    max_switch_deviation: float
    wall_time: float
    sim_time: float
    replans: int = 0
    recoveries: int = 0
    waypoints: list = field(default_factory=list)
    failure: str = ""
    pose: np.ndarray | None = None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf


def switch_deviation(markov: MarkovString) -> float:
    """max over inner exits of |‖x_exit − center‖ − ε| (0 when there are none)."""
    devs = [
        abs(float(np.linalg.norm(s.x_exit - s.center)) - s.eps)
        for s in markov.segments
        if s.exit == INNER
    ]
    return max(devs) if devs else 0.0


def advance(sim: Simulator, t_max: float, h: float, progress: bool | str = False) -> None:
    """``sim.AdvanceTo(t_max)``, or with ``progress`` the progress of simulated time
    (:func:`srhc_drake.core.progress.progress_bar`: a tqdm bar on a terminal or with ``"bar"``, a
    heartbeat line otherwise) over chunks of a whole number of noise periods ``h`` (so that the
    chunk ends fall on the noise update times where the integrator stops anyway: the run is the
    same without it); stops at a termination event."""
    if not progress:
        sim.AdvanceTo(t_max)
        return
    context = sim.get_context()
    chunk = h * max(1, math.ceil(max(t_max / 100.0, 0.5) / h))
    fmt = "{l_bar}{bar}| {n:.1f}/{total:.1f} sim-s [{elapsed}<{remaining}]"
    with progress_bar(
        t_max,
        desc="simulating",
        unit="sim-s",
        enabled=True,
        force_bar=progress == "bar",
        bar_format=fmt,
    ) as bar:
        k = 0
        while context.get_time() < t_max:
            k += 1
            before = context.get_time()
            status = sim.AdvanceTo(min(t_max, k * chunk))
            bar.update(context.get_time() - before)
            if status.reason() == status.ReturnReason.kReachedTerminationCondition:
                break


def simulator_config(scenario: Scenario) -> SimulatorConfig:
    """Drake's ``SimulatorConfig`` of ``scenario.simulator`` (the integrator, its target accuracy
    and largest step, real-time rate, publishing), which :func:`run_simulator` applies with
    ``ApplySimulatorConfig``; the defaults are those of a plain ``Simulator`` (RK3 with error
    control at target accuracy 1e-4, steps of at most 0.1 s). The context's accuracy
    (``simulation.accuracy``, the witness isolation) is set separately."""
    return SimulatorConfig(**dataclasses.asdict(scenario.simulator))


#: the first step's target of a plain ``Simulator``'s integrator (Drake's default), which
#: ``ApplySimulatorConfig`` leaves unset (then the first step is max_step_size / 10)
INITIAL_STEP_TARGET = 1e-4


def apply_simulator_settings(sim: Simulator, scenario: Scenario) -> None:
    """Apply ``scenario.simulator`` to ``sim`` with ``ApplySimulatorConfig``
    (:func:`simulator_config`), then give an error-controlled integrator a plain ``Simulator``'s
    first-step target :data:`INITIAL_STEP_TARGET`, which the config does not carry: with the
    default settings a run is the run of a plain ``Simulator``, bit for bit."""
    config = simulator_config(scenario)
    ApplySimulatorConfig(config, sim)
    if config.use_error_control:
        sim.get_mutable_integrator().request_initial_step_size_target(INITIAL_STEP_TARGET)


def run_simulator(
    nav: NavigationDiagram | SampledDiagram,
    scenario: Scenario,
    seed: int,
    t_max: float | None,
    accuracy: float,
    progress: bool | str,
    record: bool,
) -> tuple[Simulator, Context, float]:
    """Run the diagram ``nav.diagram`` (a continuous or a sampled one) for one seeded run:
    ``t_max`` checked (default ``scenario.simulation.t_max``), a ``Simulator`` at ``accuracy``
    with the random context of ``seed``, Meshcat recording started with ``record``, then
    :func:`advance` until ``t_max`` or a termination. Returns ``(simulator, context, t0)``,
    ``t0`` the ``perf_counter`` before the advance (the start of the run's wall time)."""
    t_max = float(scenario.simulation.t_max if t_max is None else t_max)
    if not (math.isfinite(t_max) and t_max > 0):
        raise InputError("t_max", f"must be positive, got {t_max}")
    sim = Simulator(nav.diagram)
    apply_simulator_settings(sim, scenario)
    context = sim.get_mutable_context()
    context.SetAccuracy(accuracy)
    nav.diagram.SetRandomContext(context, RandomGenerator(int(seed)))
    if isinstance(nav.noise, SwitchRestartedNoise):
        nav.noise.set_seed(nav.noise.GetMyMutableContextFromRoot(context), int(seed))
    if nav.visualizer is not None and record:
        nav.visualizer.start_recording()
    sim.Initialize()
    t0 = time.perf_counter()
    try:
        advance(sim, t_max, nav.noise_period, progress)
    except RuntimeError as exc:  # the exact law's singularity under a lagging vehicle
        from srhc_drake.robots.lagging import lag_diagnosis

        diagnosis = lag_diagnosis(nav, context, exc)
        if diagnosis is None:
            raise
        raise diagnosis from exc
    return sim, context, t0


def read_state_logs(
    nav: NavigationDiagram | SampledDiagram, context: Context
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(t, X, Q)`` of a finished run: the logged times (N,) and states (N, n), and the logged
    vehicle poses (None without a pose logger)."""
    xl = nav.x_logger.FindLog(context)
    t = xl.sample_times().copy()
    X = xl.data().T.copy()
    Q = None if nav.pose_logger is None else nav.pose_logger.FindLog(context).data().T.copy()
    return t, X, Q


def run_fields(
    nav: NavigationDiagram | SampledDiagram,
    context: Context,
    seed: int,
    t: np.ndarray,
    X: np.ndarray,
    U: np.ndarray,
    ms: MarkovString,
    wall: float,
) -> dict:
    """The fields of :class:`SimulationResult` that every run fills the same way."""
    return dict(
        seed=int(seed),
        variant=nav.variant,
        t=t,
        x=X,
        u=U,
        markov=ms,
        termination=ms.termination,
        max_switch_deviation=switch_deviation(ms),
        wall_time=wall,
        sim_time=float(context.get_time()),
    )


def _run_clearance(scenario, world, footprint: float):
    """The clearance function of a run: the scenario's, or the World's (less ε_c and the
    footprint)."""
    if world is None:
        return scenario.clearance
    fp = float(footprint)

    def clearance(X):
        X = np.asarray(X, float)
        return world.clearance(X) - world.error_bound_at(X) - fp

    return clearance


def simulate(
    scenario: Scenario,
    seed: int,
    *,
    controller: str | None = None,
    M: float | None = None,
    plan: PlanArgument = None,
    meshcat: Meshcat | None = None,
    t_max: float | None = None,
    progress: bool = False,
    accuracy: float | None = None,
    noise_period: float | None = None,
    nav: NavigationDiagram | None = None,
    record: bool = False,
    log_controls: bool = False,
    world: World | None = None,
    footprint: float = 0.0,
) -> SimulationResult:
    """Simulate one seeded run of the navigation diagram until the goal, an outer exit with
    unbounded inputs, or ``t_max`` (default ``scenario.simulation.t_max``).

    ``nav``: reuse an already built diagram (its plan source is restarted). ``progress``: a tqdm
    bar of simulated time. ``record``: with Meshcat, record the animation for a replay.
    ``log_controls``: see :func:`build_navigation_diagram` (ignored with ``nav``).
    ``wall_time`` covers ``AdvanceTo`` and reading the logs (u included).
    ``world``: a :class:`~srhc_drake.world.World` of any shapes: the run's clearance (its
    ``min_clearance`` over the logged path, which the per-run verdict ``collision_free`` of
    :mod:`srhc_drake.planning.verdicts` reads) is the World's certified clearance less its error
    bound and the ``footprint`` radius, in place of the scenario's balls.
    """
    integer("seed", seed, minimum=0)
    if nav is not None:
        if controller is not None and scenario.check_controller(controller) != nav.variant:
            raise InputError(
                "controller", f"{controller!r} differs from the reused diagram's {nav.variant!r}"
            )
        nav.planner.reset()
    else:
        nav = build_navigation_diagram(
            scenario,
            controller=controller,
            M=M,
            meshcat=meshcat,
            plan=plan,
            noise_period=noise_period,
            log_controls=log_controls,
        )
    acc = float(scenario.simulation.accuracy if accuracy is None else accuracy)
    sim, context, t0 = run_simulator(nav, scenario, seed, t_max, acc, progress, record)
    h = nav.planner.horizon(nav.planner.GetMyContextFromRoot(context))
    ms = nav.controller.final_markov_string(
        nav.controller.GetMyContextFromRoot(context), failed=bool(h.failure)
    )
    t, X, Q = read_state_logs(nav, context)
    if nav.u_logger is not None:
        U = nav.u_logger.FindLog(context).data().T.copy()
    else:
        U = nav.controller.controls(ms.segments, t, X)
    wall = time.perf_counter() - t0
    if nav.visualizer is not None and record:
        nav.visualizer.stop_recording(X, t, Q)
    ms = finalize_markov_string(ms, t, X, _run_clearance(scenario, world, footprint))
    ms.recoveries = h.recoveries
    return SimulationResult(
        **run_fields(nav, context, seed, t, X, U, ms, wall),
        replans=h.replans,
        recoveries=h.recoveries,
        waypoints=[d.center.copy() for d in h.history],
        failure=h.failure,
        pose=Q,
    )
