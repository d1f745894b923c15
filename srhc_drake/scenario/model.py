"""Scenarios: the robot's world, its stochastic dynamics and the settings of every stage.

A scenario is a dataclass tree loaded from YAML with Drake's typed loader
(``pydrake.common.yaml.yaml_load_typed``), which rejects unknown keys and wrong types. After
loading, :meth:`Scenario.validate` checks the geometry and the numbers and raises
:class:`~srhc_drake.core.errors.InputError` naming the field.

The dynamics are the Itô SDE of the paper, eq. (1),

    dx = b(x) dt + u dt + σ dW,        a = σ σᵀ,

with a drift model ``b`` (``zero``; ``constant``: b = velocity; ``linear``: b = matrix · x + velocity)
and a constant diffusion ``σ`` (``scalar``: σ = scale · I_n; ``diagonal``: σ = diag(diagonal);
``full``: σ = matrix, n × m). The free workspace is P = W \\ O, W = B(workspace.center,
workspace.radius) and O the union of the closed obstacle balls (paper Section II).

Shipped scenarios live in ``srhc_drake/scenario/scenarios/NAME.yaml`` and are found by name.
This module is the schema (the dataclasses and what is derived from them);
:mod:`srhc_drake.scenario.loader` reads YAML and :mod:`srhc_drake.scenario.validation` checks it.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the field types.
import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from srhc_drake.core.checks import shown
from srhc_drake.core.errors import InputError
from srhc_drake.core.variants import check_time_penalty_law, isotropic_variance
from srhc_drake.scenario.validation import (
    CONTROLLER_VARIANTS,
    validate_scenario,
)
from srhc_drake.scenario.world_settings import WorldSettings, has_world

__all__ = [
    "SCENARIO_DIR",
    "Ball",
    "ControllerSettings",
    "DiffusionModel",
    "DriftModel",
    "PlannerSettings",
    "Scenario",
    "SensingSettings",
    "SimulationSettings",
    "SimulatorSettings",
]

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"


@dataclass
class Ball:
    """A ball B(center, radius): the workspace or a spherical obstacle."""

    center: list[float] = field(default_factory=list)
    radius: float = 1.0


@dataclass
class DriftModel:
    """Drift b(x): ``zero``, ``constant`` (b = velocity) or ``linear`` (b = matrix · x + velocity)."""

    kind: str = "zero"
    velocity: list[float] = field(default_factory=list)
    matrix: list[list[float]] = field(default_factory=list)


@dataclass
class DiffusionModel:
    """Constant diffusion σ: ``scalar`` (scale · I), ``diagonal`` (diag) or ``full`` (n × m)."""

    kind: str = "scalar"
    scale: float = 1.0
    diagonal: list[float] = field(default_factory=list)
    matrix: list[list[float]] = field(default_factory=list)


@dataclass
class PlannerSettings:
    """Settings of the deterministic planner and of the waypoint/domain construction.

    Attributes
    ----------
    spacing
        d, the largest distance between consecutive waypoints (paper Section II); 0 (the
        default) scales it with the workspace, d = min(1, R_W/10) (R_W the workspace radius).
    horizon
        Number of waypoints planned ahead at each receding-horizon step (Section IV).
    samples
        Candidate trajectories per randomized planning step ([16]).
    horizon_time, dt
        Length and time step of each sampled candidate trajectory.
    k
        Navigation-function exponent; 0 chooses it automatically: the smallest k for which a
        numerical search finds no spurious minimum, then, along the ladder k, ⌈1.5k⌉, ..., the
        first k whose plan meets every condition (``k_rule: smallest``) or the one whose plan
        has the fewest domains (``k_rule: fewest_domains``); see srhc_drake.planning.plan_selection.
    gamma_slope
        Class-K function γ(r) = gamma_slope · r of condition (19).
    eps_max, R_max
        Upper bounds on ε_i and R_i (Section V: "an arbitrary upper bound").
    clearance_margin
        Distance kept between the ball B(x_i, R_i) and every obstacle (14).
    inclusion_margin
        m, the extra margin of the inclusions (15)/(16): every entry point into D_{i+1} (a point
        of N_i) is at least m from its outer sphere, ε_i + ‖x_i − x_{i+1}‖ ≤ R_{i+1} − m, and
        the ε-ball stays m inside the inner sphere of D_{i+1}, ‖x_i − x_{i+1}‖ − ε_i − ε_{i+1}
        ≥ m (srhc_drake.planning.domains; the first domain around a point start with little clearance
        c_0 uses min(m, c_0/2), c_0 its clearance less clearance_margin). docs/sensing.md says
        why a sampled simulation wants m of a few σ√h.
    method
        ``auto`` (navigation function for a ball scenario, geodesic for a ``world`` scenario),
        ``navigation`` or ``geodesic`` (srhc_drake.planning.geodesic, docs/geodesic_planner.md).
    resolution
        Grid step h of the geodesic planner; 0 chooses it (at most 1.2·10⁵ nodes in 2-D,
        1.5·10⁵ in 3-D, and not below spacing/20).
    path_clearance
        ρ, the clearance the geodesic reference path keeps; 0 chooses
        min(clearance_margin + spacing/2, 0.6 ρ*), ρ* the widest path's clearance.

    The units, defaults and bounds of every field are in docs/scenario_reference.md.
    """

    spacing: float = 0.0
    horizon: int = 3
    samples: int = 64
    horizon_time: float = 1.0
    dt: float = 0.05
    k: int = 0
    k_rule: str = "smallest"
    gamma_slope: float = 1e-3
    eps_max: float = 0.25
    R_max: float = 3.0
    clearance_margin: float = 0.02
    inclusion_margin: float = 0.01
    method: str = "auto"
    resolution: float = 0.0
    path_clearance: float = 0.0


@dataclass
class ControllerSettings:
    """The exit-time controller: ``variant`` (exact | paper | bounded | numerical), penalty ``M``
    of the bounded variant (Section VI), the grid of the numerical exit-problem solver, and the
    execution: ``rate_hz`` the control rate of a sampled-data controller (zero-order hold; 0 =
    continuous time) and ``u_max`` its input bound ‖u‖ ≤ u_max (0 = none). ``time_penalty`` is the
    running cost q ≥ 0 per second of the time-penalised law (docs/time_penalty.md): the law
    minimises E[∫ (q + ½ uᵀa⁻¹u) dt] (0: energy alone, the paper's exit-time law).
    ``rate_time_penalty`` > 0 is the q of the sampled-data design at a control rate instead
    (:attr:`sampled_time_penalty`; continuous time keeps ``time_penalty``): a scene whose
    energy-optimal sampled design is not live at the design's horizon names the q that makes it
    live (docs/sampled_data.md §9)."""

    variant: str = "exact"
    M: float = 5.0
    grid_r: int = 48
    grid_theta: int = 96
    rate_hz: float = 0.0
    u_max: float = 0.0
    time_penalty: float = 0.0
    rate_time_penalty: float = 0.0

    @property
    def sampled_time_penalty(self) -> float:
        """The time penalty q of a sampled-data design: ``rate_time_penalty`` when > 0, else
        ``time_penalty``."""
        return float(self.rate_time_penalty if self.rate_time_penalty > 0 else self.time_penalty)


@dataclass
class SensingSettings:
    """What the robot knows of the obstacles (srhc_drake/planning/sensing.py, docs/sensing.md).

    radius: ρ. 0 (the default, or no ``sensing`` key) = every obstacle is known from the start;
        ρ > 0 = an obstacle becomes known once part of it lies within ρ of the robot at a switch
        (the planner uses the ball of radius ρ − ε_i around the reached ε-ball's centre, which
        every switch point of that ball senses), and every domain is kept inside a sensed ball.
    """

    radius: float = 0.0


@dataclass
class SimulationSettings:
    """Simulation settings shared by the Drake diagram and the batch engine.

    t_max: time limit of one run [s]. accuracy: set on the Drake diagram's context, where it
    sets the witness isolation window (0.01 · accuracy seconds); the integrator's own target
    accuracy is ``simulator.accuracy`` (:class:`SimulatorSettings`, default 1e-4).
    noise_period: h, the hold time of Drake's RandomSource (white noise is w/√h, docs/drake.md).
    dt_max: largest step of the batch engine.
    """

    t_max: float = 200.0
    accuracy: float = 1e-8
    noise_period: float = 1e-3
    dt_max: float = 1e-2


@dataclass
class SimulatorSettings:
    """Drake's ``SimulatorConfig`` (``pydrake.systems.analysis``), the same fields and defaults,
    applied to the diagram's ``Simulator`` with ``ApplySimulatorConfig`` (docs/drake.md,
    "Simulator settings"): the integrator and its error control.

    integration_scheme: one of Drake's ``GetIntegrationSchemes()``. accuracy: the integrator's
    target accuracy (its error control; not ``simulation.accuracy``, the context's accuracy that
    sets the witness isolation). max_step_size [s]: its largest step. use_error_control: False
    runs fixed steps of ``max_step_size``. target_realtime_rate: 0 runs as fast as possible, 1 in
    real time. publish_every_time_step: publish (e.g. Meshcat) at every integrator step.
    """

    integration_scheme: str = "runge_kutta3"
    max_step_size: float = 0.1
    accuracy: float = 1e-4
    use_error_control: bool = True
    target_realtime_rate: float = 0.0
    publish_every_time_step: bool = False


@dataclass
class Scenario:
    """A complete navigation problem (paper Section II) with the settings of every stage."""

    name: str = ""
    n: int = 2
    workspace: Ball = field(default_factory=Ball)
    obstacles: list[Ball] = field(default_factory=list)
    start: list[float] = field(default_factory=list)
    goal: list[float] = field(default_factory=list)
    goal_tolerance: float = 0.1
    drift: DriftModel = field(default_factory=DriftModel)
    diffusion: DiffusionModel = field(default_factory=DiffusionModel)
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    simulator: SimulatorSettings = field(default_factory=SimulatorSettings)
    sensing: SensingSettings = field(default_factory=SensingSettings)
    world: WorldSettings = field(default_factory=WorldSettings)
    seed: int = 0

    # ----------------------------------------------------------------- arrays
    @property
    def start_array(self) -> np.ndarray:
        return np.asarray(self.start, dtype=float)

    @property
    def goal_array(self) -> np.ndarray:
        return np.asarray(self.goal, dtype=float)

    @property
    def workspace_center(self) -> np.ndarray:
        return np.asarray(self.workspace.center, dtype=float)

    @property
    def obstacle_centers(self) -> np.ndarray:
        """Obstacle centres as an (n_obstacles, n) array."""
        return np.asarray([o.center for o in self.obstacles], dtype=float).reshape(-1, self.n)

    @property
    def obstacle_radii(self) -> np.ndarray:
        return np.asarray([o.radius for o in self.obstacles], dtype=float)

    # --------------------------------------------------------------- dynamics
    def sigma_matrix(self) -> np.ndarray:
        """σ as an (n, m) array."""
        d = self.diffusion
        if d.kind == "scalar":
            return d.scale * np.eye(self.n)
        if d.kind == "diagonal":
            return np.diag(np.asarray(d.diagonal, dtype=float))
        return np.asarray(d.matrix, dtype=float)

    def a_matrix(self) -> np.ndarray:
        """a = σ σᵀ (paper Section II), an (n, n) positive definite array."""
        s = self.sigma_matrix()
        return s @ s.T

    def isotropic_scale(self) -> float | None:
        """s if σσᵀ = s² I (the closed-form laws apply), else None."""
        s2 = isotropic_variance(self.a_matrix())
        return None if s2 is None else math.sqrt(s2)

    def drift_matrix(self) -> np.ndarray:
        """A of b(x) = A x + c, an (n, n) array (zero for the zero and constant models)."""
        if self.drift.kind == "linear":
            return np.asarray(self.drift.matrix, dtype=float)
        return np.zeros((self.n, self.n))

    def drift_offset(self) -> np.ndarray:
        """c of b(x) = A x + c, an (n,) array."""
        if self.drift.kind in ("constant", "linear") and self.drift.velocity:
            return np.asarray(self.drift.velocity, dtype=float)
        return np.zeros(self.n)

    def has_drift(self) -> bool:
        return bool(np.any(self.drift_matrix()) or np.any(self.drift_offset()))

    def drift_function(self, x: np.ndarray) -> np.ndarray:
        """b(x) = A x + c, vectorized over points in the last axis: (..., n) -> (..., n)."""
        x = np.asarray(x, dtype=float)
        return x @ self.drift_matrix().T + self.drift_offset()

    def closed_form_available(self) -> bool:
        """True when b = 0 and σ = s·I, the case of the closed-form exit laws (docs/mathematics.md)."""
        return not self.has_drift() and self.isotropic_scale() is not None

    def check_controller(self, variant: str | None = None) -> str:
        """Return the controller variant to use, or raise InputError when the scenario can't use it.

        The closed-form variants (exact, paper, bounded) need b = 0 and σ = s·I; ``numerical``
        solves the exit problem in 2-D only.
        """
        variant = self.controller.variant if variant is None else variant
        if variant not in CONTROLLER_VARIANTS:
            raise InputError(
                "controller.variant",
                f"unknown variant {shown(variant)}; use one of {CONTROLLER_VARIANTS}",
            )
        if variant != "numerical" and not self.closed_form_available():
            raise InputError(
                "controller.variant",
                f"{shown(variant)} needs zero drift and σ = s·I; this scenario has "
                f"{'a drift' if self.has_drift() else 'an anisotropic σ'}: use 'numerical'",
            )
        if variant == "numerical" and self.n != 2:
            raise InputError(
                "controller.variant", "'numerical' solves the exit problem in 2-D only"
            )
        return variant

    def clearance(self, x: np.ndarray) -> np.ndarray:
        """Signed distance from x to the complement of the free workspace, (..., n) -> (...).

        min( R_W − ‖x − c_W‖ , min_j ‖x − c_j‖ − r_j ); positive in P = W \\ O. For a world
        scenario the clearance of its world (srhc_drake.scenario.world_settings.scenario_world).
        """
        if has_world(self):
            from srhc_drake.scenario.world_settings import scenario_world

            x = np.asarray(x, dtype=float)
            return np.asarray(scenario_world(self).clearance(x.reshape(-1, self.n))).reshape(
                x.shape[:-1]
            )
        from srhc_drake.core.geometry import clearance  # numba: imported when first needed

        return clearance(
            x, self.obstacle_centers, self.obstacle_radii, self.workspace_center,
            self.workspace.radius,
        )  # fmt: skip

    # ------------------------------------------------------------- validation
    def validate(self) -> "Scenario":
        """Check every field; raise InputError naming the first bad one. Returns self
        (:func:`srhc_drake.scenario.validation.validate_scenario`)."""
        return validate_scenario(self)

    def inflated(self, obstacle_pad: float, workspace_pad: float | None = None) -> "Scenario":
        """The world of a point that stands for a body: every obstacle radius grown by
        ``obstacle_pad`` and the workspace radius shrunk by ``workspace_pad`` (default the same).
        A world scenario (``world`` entry) is padded by one radius: ``world.pad`` grows by
        ``obstacle_pad`` (its clearance is then the world's less the pad, exactly:
        :mod:`srhc_drake.world.padded`; ``workspace_pad`` must then be the same).

        A body contained in B(p, ρ) is in the free space of this scenario's world whenever p is
        in the free space of ``inflated(ρ)`` (clearance(p) ≥ 0 there ⇒ B(p, ρ) ∩ O = ∅ and
        B(p, ρ) ⊂ W here). Validated (raises InputError if start or goal are no longer free)."""
        wpad = obstacle_pad if workspace_pad is None else workspace_pad
        for name, v in (("obstacle_pad", obstacle_pad), ("workspace_pad", wpad)):
            if not (math.isfinite(v) and v >= 0):
                raise InputError(name, f"must be a finite non-negative number, got {v}")
        if has_world(self):  # the world grown by a ball: its clearance less the pad, exactly
            if wpad != obstacle_pad:
                raise InputError(
                    "workspace_pad",
                    "a world scenario is padded by one radius (world.pad: its obstacles grown "
                    "and its workspace shrunk by the same r)",
                )
            w = dataclasses.replace(self.world, pad=float(self.world.pad) + float(obstacle_pad))
            return dataclasses.replace(self, world=w).validate()
        obs = [
            Ball(center=list(o.center), radius=float(o.radius) + obstacle_pad)
            for o in self.obstacles
        ]
        ws = Ball(center=list(self.workspace.center), radius=float(self.workspace.radius) - wpad)
        if ws.radius <= 0:
            raise InputError("workspace_pad", "the shrunk workspace is empty")
        return dataclasses.replace(self, obstacles=obs, workspace=ws).validate()

    def replace(self, **changes: typing.Any) -> "Scenario":
        """A validated copy with top-level fields replaced."""
        return dataclasses.replace(self, **changes).validate()

    def with_time_penalty(self, q: float, field: str = "controller.time_penalty") -> "Scenario":
        """A validated copy whose controller has the time penalty q ≥ 0, in continuous time and
        at a rate (``rate_time_penalty`` cleared); InputError naming ``field``, e.g. a
        command-line flag, otherwise."""
        try:
            q = float(q)
        except (TypeError, ValueError):
            raise InputError(field, f"must be a number, got {q!r}") from None
        if not (math.isfinite(q) and q >= 0):
            raise InputError(field, f"must be 0 (none) or positive, got {q}")
        from srhc_drake.core import limits as L

        L.check_float(field, q, 0.0, L.MAX_TIME_PENALTY, "the law table's 2κ(R − ε) cells")
        check_time_penalty_law(self.controller.variant, q, field)
        ctrl = dataclasses.replace(self.controller, time_penalty=q, rate_time_penalty=0.0)
        return self.replace(controller=ctrl)
