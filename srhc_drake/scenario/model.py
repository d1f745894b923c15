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
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the field types.
import dataclasses
import math
import os
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import clearance
from srhc_drake.core.variants import CONTROLLERS, check_time_penalty_law, isotropic_variance
from srhc_drake.scenario.world_settings import WorldSettings, has_world, resolve_paths

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"

DRIFT_KINDS = ("zero", "constant", "linear")
DIFFUSION_KINDS = ("scalar", "diagonal", "full")
CONTROLLER_VARIANTS = CONTROLLERS
K_RULES = ("smallest", "fewest_domains")
#: planner.method: the navigation function (separated-ball worlds), the geodesic grid planner
#: (any world), or auto (navigation for a ball scenario, geodesic for a world scenario)
PLAN_METHODS = ("auto", "navigation", "geodesic")
#: the refusal of sensing at a control rate without an input bound (scenario field and CLI flag)
SENSING_NEEDS_U_MAX = (
    "sensing at a control rate runs the sampled-data design, which needs an input bound (the "
    "continuous law sampled as it is is not offered with sensing)"
)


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


def default_spacing(workspace_radius: float) -> float:
    """The waypoint spacing d used when ``planner.spacing`` is 0: min(1, R_W/10), so that a
    small workspace gets waypoints (and domains) in proportion (1 in the 10-unit scenes)."""
    return min(1.0, 0.1 * float(workspace_radius))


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
    minimises E[∫ (q + ½ uᵀa⁻¹u) dt] (0: energy alone, the paper's exit-time law)."""

    variant: str = "exact"
    M: float = 5.0
    grid_r: int = 48
    grid_theta: int = 96
    rate_hz: float = 0.0
    u_max: float = 0.0
    time_penalty: float = 0.0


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
    sets the witness isolation window (the RK3 integrator keeps its target accuracy 1e-4).
    noise_period: h, the hold time of Drake's RandomSource (white noise is w/√h, docs/drake.md).
    dt_max: largest step of the batch engine.
    """

    t_max: float = 200.0
    accuracy: float = 1e-8
    noise_period: float = 1e-3
    dt_max: float = 1e-2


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
                f"unknown variant {_show(variant)}; use one of {CONTROLLER_VARIANTS}",
            )
        if variant != "numerical" and not self.closed_form_available():
            raise InputError(
                "controller.variant",
                f"{_show(variant)} needs zero drift and σ = s·I; this scenario has "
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
        return clearance(
            x,
            self.obstacle_centers,
            self.obstacle_radii,
            self.workspace_center,
            self.workspace.radius,
        )

    # ------------------------------------------------------------- validation
    def validate(self) -> "Scenario":
        """Check every field; raise InputError naming the first bad one. Returns self."""
        n = self.n
        integer("n", n)
        self._check_limits()

        def vec(name: str, value: typing.Any, length: int = n) -> np.ndarray:
            arr = np.asarray(value, dtype=float)
            if arr.shape != (length,):
                raise InputError(name, f"must have {length} numbers, got {len(value)}")
            if not np.all(np.isfinite(arr)):
                raise InputError(name, "must be finite numbers (no NaN or infinity)")
            return arr

        def positive(name: str, value: float) -> None:
            if not math.isfinite(value):
                raise InputError(name, "must be a finite number")
            if value <= 0:
                raise InputError(name, f"must be positive, got {value}")

        def matrix(name: str, value: typing.Any, shape: tuple[int, int] | None) -> np.ndarray:
            try:
                arr = np.asarray(value, dtype=float)
            except ValueError:
                raise InputError(name, "rows must all have the same length") from None
            if arr.ndim != 2 or (shape is not None and arr.shape != shape):
                want = f"{shape[0]}×{shape[1]}" if shape else "a matrix"
                raise InputError(name, f"must be {want}, got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise InputError(name, "must be finite numbers (no NaN or infinity)")
            return arr

        world_scenario = has_world(self)
        if world_scenario:
            from srhc_drake.scenario.world_settings import validate_world

            validate_world(self)  # the world, start and goal; sets the derived workspace ball
        wc = vec("workspace.center", self.workspace.center)
        positive("workspace.radius", self.workspace.radius)
        wr = self.workspace.radius
        for j, o in enumerate(self.obstacles):
            oc = vec(f"obstacles[{j}].center", o.center)
            positive(f"obstacles[{j}].radius", o.radius)
            if np.linalg.norm(oc - wc) + o.radius >= wr:
                raise InputError(f"obstacles[{j}]", "obstacle is not inside the workspace")
        positive("goal_tolerance", self.goal_tolerance)
        for name in () if world_scenario else ("start", "goal"):
            pt = vec(name, getattr(self, name))
            if np.linalg.norm(pt - wc) >= wr:
                raise InputError(name, "is outside the workspace")
            for j, o in enumerate(self.obstacles):
                if np.linalg.norm(pt - np.asarray(o.center)) <= o.radius:
                    raise InputError(name, f"is inside obstacle {j}")

        d = self.drift
        if d.kind not in DRIFT_KINDS:
            raise InputError(
                "drift.kind", f"unknown drift model {_show(d.kind)}; use one of {DRIFT_KINDS}"
            )
        if d.kind == "zero" and (d.velocity or d.matrix):
            raise InputError("drift", "the zero drift model takes no velocity or matrix")
        if d.kind in ("constant", "linear") and d.velocity:
            vec("drift.velocity", d.velocity)
        if d.kind == "constant" and not d.velocity:
            raise InputError("drift.velocity", "the constant drift model needs a velocity")
        if d.kind == "constant" and d.matrix:
            raise InputError("drift.matrix", "the constant drift model takes no matrix")
        if d.kind == "linear":
            if not d.matrix:
                raise InputError("drift.matrix", "the linear drift model needs a matrix")
            matrix("drift.matrix", d.matrix, (n, n))

        s = self.diffusion
        if s.kind not in DIFFUSION_KINDS:
            raise InputError(
                "diffusion.kind",
                f"unknown diffusion model {_show(s.kind)}; use one of {DIFFUSION_KINDS}",
            )
        if s.kind == "scalar":
            positive("diffusion.scale", s.scale)
        elif s.kind == "diagonal":
            diag = vec("diffusion.diagonal", s.diagonal)
            if np.any(diag == 0):
                raise InputError("diffusion.diagonal", "σσᵀ is singular (a zero entry)")
        else:
            if not s.matrix:
                raise InputError("diffusion.matrix", "the full diffusion model needs a matrix")
            m = matrix("diffusion.matrix", s.matrix, None)
            if m.shape[0] != n:
                raise InputError("diffusion.matrix", f"must have {n} rows, got {m.shape[0]}")
        a = self.a_matrix()
        eig = np.linalg.eigvalsh(a)
        if eig.min() <= 1e-12 * max(1.0, eig.max()):
            raise InputError("diffusion", "σσᵀ is singular (the exit problem needs it elliptic)")

        p = self.planner
        if isinstance(p.spacing, int | float) and p.spacing == 0:  # scale with the workspace
            p.spacing = default_spacing(self.workspace.radius)
        for name in ("spacing", "horizon_time", "dt", "eps_max", "R_max"):
            positive(f"planner.{name}", float(getattr(p, name)))
        if p.horizon < 1:
            raise InputError("planner.horizon", f"must be at least 1, got {p.horizon}")
        if p.samples < 1:
            raise InputError("planner.samples", f"must be at least 1, got {p.samples}")
        if p.k_rule not in K_RULES:
            raise InputError(
                "planner.k_rule", f"unknown rule {_show(p.k_rule)}; use one of {K_RULES}"
            )
        if p.k < 0:
            raise InputError("planner.k", f"must be 0 (automatic) or positive, got {p.k}")
        if not (math.isfinite(p.gamma_slope) and p.gamma_slope >= 0):
            raise InputError("planner.gamma_slope", "must be a finite non-negative number")
        if not (math.isfinite(p.clearance_margin) and p.clearance_margin >= 0):
            raise InputError("planner.clearance_margin", "must be a finite non-negative number")
        positive("planner.inclusion_margin", float(p.inclusion_margin))
        if p.method not in PLAN_METHODS:
            raise InputError(
                "planner.method", f"unknown method {_show(p.method)}; use one of {PLAN_METHODS}"
            )
        if p.method == "navigation" and world_scenario:
            raise InputError(
                "planner.method",
                "the navigation function needs a ball world; a world scenario uses geodesic",
            )
        for name in ("resolution", "path_clearance"):
            v = float(getattr(p, name))
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"planner.{name}", f"must be 0 (automatic) or positive, got {v}")
        if self.goal_tolerance >= p.R_max:
            raise InputError("goal_tolerance", "must be smaller than planner.R_max")

        c = self.controller
        if c.variant not in CONTROLLER_VARIANTS:
            raise InputError(
                "controller.variant",
                f"unknown variant {_show(c.variant)}; use one of {CONTROLLER_VARIANTS}",
            )
        positive("controller.M", c.M)
        for name in ("rate_hz", "u_max"):
            v = float(getattr(c, name))
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"controller.{name}", f"must be 0 (none) or positive, got {v}")
        if c.u_max > 0 and not c.rate_hz > 0:
            raise InputError("controller.u_max", "an input bound needs a control rate (rate_hz)")
        if c.rate_hz > 0 or c.u_max > 0:
            from srhc_drake.core import limits as L

            if c.rate_hz > 0:
                L.check_rate("controller.rate_hz", c.rate_hz)
            if c.u_max > 0:
                L.check_float("controller.u_max", c.u_max, L.MIN_INPUT_BOUND, L.MAX_INPUT_BOUND)
        q = float(c.time_penalty)
        if not (math.isfinite(q) and q >= 0):
            raise InputError("controller.time_penalty", f"must be 0 (none) or positive, got {q}")
        from srhc_drake.core import limits as L

        L.check_float(
            "controller.time_penalty", q, 0.0, L.MAX_TIME_PENALTY, "the law table's 2κ(R − ε) cells"
        )
        check_time_penalty_law(c.variant, q, "controller.time_penalty")
        for name in ("grid_r", "grid_theta"):
            if getattr(c, name) < 8:
                raise InputError(f"controller.{name}", "numerical grid needs at least 8 points")
        self.check_controller(c.variant)

        rho = self.sensing.radius
        if not (math.isfinite(rho) and rho >= 0):
            raise InputError(
                "sensing.radius", "must be a finite non-negative number (0: all known)"
            )
        if 0 < rho <= self.goal_tolerance:
            raise InputError("sensing.radius", "must exceed goal_tolerance (or be 0: all known)")
        if rho > 0 and self.controller.rate_hz > 0 and not self.controller.u_max > 0:
            raise InputError("controller.u_max", SENSING_NEEDS_U_MAX)
        sim = self.simulation
        for name in ("t_max", "accuracy", "noise_period", "dt_max"):
            positive(f"simulation.{name}", float(getattr(sim, name)))
        integer("seed", self.seed, minimum=0)
        return self

    def _check_limits(self) -> None:
        """The documented bounds of srhc_drake.core.limits (docs/limits.md), checked before anything
        else uses the numbers; a field that is not a number is left to the checks that follow."""
        from srhc_drake.core import limits as L

        def num(v: typing.Any) -> float | None:
            return float(v) if _is_number(v) and math.isfinite(float(v)) else None

        def nums(v: object) -> list[float]:
            flat: list[float] = []
            for x in v if isinstance(v, list) else []:
                flat += (
                    nums(x) if isinstance(x, list) else ([y] if (y := num(x)) is not None else [])
                )
            return flat

        def at_most(name, v, hi, why=""):
            if v is not None and abs(v) > hi:
                raise InputError(
                    name,
                    f"|value| must be at most {hi:g}{' (' + why + ')' if why else ''}, got {v:g}",
                )

        def at_least(name, v, lo, why=""):
            if v is not None and 0 < v < lo:
                raise InputError(
                    name, f"must be at least {lo:.3g}{' (' + why + ')' if why else ''}, got {v:g}"
                )

        if self.n > L.MAX_DIMENSION:
            raise InputError(
                "n",
                f"must be at most {L.MAX_DIMENSION}: the plan certificate proves (19) in n ≤ 3 "
                f"only, got {self.n}",
            )
        length = "docs/limits.md: lengths up to 1e6"
        W = num(self.workspace.radius)
        at_most("workspace.radius", W, L.MAX_LENGTH, length)
        for x in nums(self.workspace.center):
            at_most("workspace.center", x, L.MAX_LENGTH, length)
        if len(self.obstacles) > L.MAX_OBSTACLES:
            raise InputError(
                "obstacles", f"at most {L.MAX_OBSTACLES} obstacles, got {len(self.obstacles)}"
            )
        small = L.MIN_RELATIVE_LENGTH * W if W else 0.0
        rel = "1e-6 × workspace.radius, docs/limits.md"
        for j, o in enumerate(self.obstacles):
            for x in nums(o.center):
                at_most(f"obstacles[{j}].center", x, L.MAX_LENGTH, length)
            at_most(f"obstacles[{j}].radius", num(o.radius), L.MAX_LENGTH, length)
            at_least(f"obstacles[{j}].radius", num(o.radius), small, rel)
        for name in ("start", "goal"):
            for x in nums(getattr(self, name)):
                at_most(name, x, L.MAX_LENGTH, length)
        at_least("goal_tolerance", num(self.goal_tolerance), small, rel)
        coef = "docs/limits.md: coefficients up to 1e6"
        d, s = self.drift, self.diffusion
        for x in nums(d.velocity) + nums(d.matrix):
            at_most("drift", x, L.MAX_COEFFICIENT, coef)
        at_most("diffusion.scale", num(s.scale), L.MAX_COEFFICIENT, coef)
        at_least("diffusion.scale", num(s.scale), 1.0 / L.MAX_COEFFICIENT, coef)
        for name in ("diagonal", "matrix"):
            for x in nums(getattr(s, name)):
                at_most(f"diffusion.{name}", x, L.MAX_COEFFICIENT, coef)
        p = self.planner
        for name in ("spacing", "eps_max", "R_max", "clearance_margin", "inclusion_margin"):
            at_most(f"planner.{name}", num(getattr(p, name)), L.MAX_LENGTH, length)
        at_least("planner.eps_max", num(p.eps_max), small, rel)
        at_least("planner.spacing", num(p.spacing), small, rel)
        # the inclusion margin is also the tolerance of the planner's switch test ‖x − x_i‖ ≤ ε_i + m
        # (RecedingHorizon.replan): at rounding size a switch point on N_i fails it and replans
        at_least("planner.inclusion_margin", num(p.inclusion_margin), small, rel)
        at_most("planner.gamma_slope", num(p.gamma_slope), L.MAX_COEFFICIENT, coef)
        if isinstance(p.samples, int) and p.samples > L.MAX_PLANNER_SAMPLES:
            raise InputError(
                "planner.samples",
                f"must be at most {L.MAX_PLANNER_SAMPLES}, got {_show(p.samples)}",
            )
        if isinstance(p.horizon, int) and p.horizon > L.MAX_HORIZON:
            raise InputError(
                "planner.horizon", f"must be at most {L.MAX_HORIZON}, got {_show(p.horizon)}"
            )
        if isinstance(p.k, int) and p.k > L.MAX_K:
            raise InputError(
                "planner.k",
                f"must be at most {L.MAX_K} (the top of the automatic ladder), got {_show(p.k)}",
            )
        T, dt = num(p.horizon_time), num(p.dt)
        if T and dt and T > 0 and dt > 0:
            steps = T / dt
            if steps > L.MAX_PLANNER_STEPS:
                raise InputError(
                    "planner.dt",
                    f"horizon_time / dt = {steps:.3g} steps per candidate, more than "
                    f"{L.MAX_PLANNER_STEPS}",
                )
            if isinstance(p.samples, int) and p.samples > 0:
                L.check_memory(
                    "planner.samples",
                    32.0 * p.samples * steps * self.n,
                    f"{p.samples} candidates of {steps:.0f} steps",
                )
        c = self.controller
        M = num(c.M)
        if M is not None and M > L.MAX_PENALTY:
            raise InputError(
                "controller.M",
                f"must be at most {L.MAX_PENALTY:g} (e^(−M) underflows near 745), got {M:g}",
            )
        if isinstance(c.grid_r, int) and isinstance(c.grid_theta, int):
            if c.grid_r * c.grid_theta > L.MAX_GRID_NODES:
                raise InputError(
                    "controller.grid_theta",
                    f"grid_r × grid_theta = {c.grid_r * c.grid_theta} nodes, more than "
                    f"{L.MAX_GRID_NODES}",
                )
        sim = self.simulation
        t_max = num(sim.t_max)
        for name in ("dt_max", "noise_period"):
            h = num(getattr(sim, name))
            if t_max and h and t_max > 0 and h > 0 and t_max / h > L.MAX_STEPS_PER_RUN:
                raise InputError(
                    f"simulation.{name}",
                    f"t_max / {name} = {t_max / h:.3g} steps per run, more than "
                    f"{L.MAX_STEPS_PER_RUN:.0e}",
                )
        acc = num(sim.accuracy)
        if acc is not None and acc > 0 and not (L.MIN_ACCURACY <= acc <= 1.0):
            raise InputError("simulation.accuracy", f"must be in [1e-14, 1], got {acc:g}")
        if isinstance(self.seed, int) and self.seed > L.MAX_SEED:
            L.check_seed("seed", self.seed)

    def inflated(self, obstacle_pad: float, workspace_pad: float | None = None) -> "Scenario":
        """The world of a point that stands for a body: every obstacle radius grown by
        ``obstacle_pad`` and the workspace radius shrunk by ``workspace_pad`` (default the same).

        A body contained in B(p, ρ) is in the free space of this scenario's world whenever p is
        in the free space of ``inflated(ρ)`` (clearance(p) ≥ 0 there ⇒ B(p, ρ) ∩ O = ∅ and
        B(p, ρ) ⊂ W here). Validated (raises InputError if start or goal are no longer free)."""
        wpad = obstacle_pad if workspace_pad is None else workspace_pad
        for name, v in (("obstacle_pad", obstacle_pad), ("workspace_pad", wpad)):
            if not (math.isfinite(v) and v >= 0):
                raise InputError(name, f"must be a finite non-negative number, got {v}")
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
        """A validated copy whose controller has the time penalty q ≥ 0 (InputError naming
        ``field``, e.g. a command-line flag, otherwise)."""
        try:
            q = float(q)
        except (TypeError, ValueError):
            raise InputError(field, f"must be a number, got {q!r}") from None
        if not (math.isfinite(q) and q >= 0):
            raise InputError(field, f"must be 0 (none) or positive, got {q}")
        from srhc_drake.core import limits as L

        L.check_float(field, q, 0.0, L.MAX_TIME_PENALTY, "the law table's 2κ(R − ε) cells")
        check_time_penalty_law(self.controller.variant, q, field)
        return self.replace(controller=dataclasses.replace(self.controller, time_penalty=q))


# ------------------------------------------------------------------ loading
def list_scenarios() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _check_types(
    raw: object, schema: typing.Any, prefix: str = "", text: str | None = None, path: tuple = ()
) -> None:
    """Check the raw YAML mapping against the dataclass ``schema`` before Drake's loader builds it,
    so that an unknown key or a wrongly typed value is reported with its full dotted field name
    (Drake's own error names neither). An unknown key gets its line in ``text`` and the nearest
    valid key (:func:`srhc_drake.scenario.yaml_marks.unknown_key_message`)."""
    where = prefix.rstrip(".") or "scenario"
    if not isinstance(raw, dict):
        raise InputError(where, f"must be a mapping, got {type(raw).__name__}")
    hints = typing.get_type_hints(schema)
    for key, value in raw.items():
        name = f"{prefix}{key}"
        if key not in hints:
            from srhc_drake.scenario.yaml_marks import unknown_key_message

            raise InputError(name, unknown_key_message(key, hints, text, (*path, key)))
        t = hints[key]
        if dataclasses.is_dataclass(t):
            _check_types(value, t, name + ".", text, (*path, key))
        elif t is float:
            if not _is_number(value):
                raise InputError(name, f"must be a number, got {_show(value)}")
        elif t is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise InputError(name, f"must be an integer, got {_show(value)}")
        elif t is str:
            if not isinstance(value, str):
                raise InputError(name, f"must be a string, got {_show(value)}")
        elif typing.get_origin(t) is list:
            if not isinstance(value, list):
                raise InputError(name, f"must be a list, got {_show(value)}")
            (item,) = typing.get_args(t)
            for j, v in enumerate(value):
                if dataclasses.is_dataclass(item):
                    _check_types(v, item, f"{name}[{j}].", text, (*path, key, j))
                elif item is float and not _is_number(v):
                    raise InputError(f"{name}[{j}]", f"must be a number, got {_show(v)}")
                elif typing.get_origin(item) is list:
                    if not isinstance(v, list) or not all(_is_number(e) for e in v):
                        raise InputError(
                            f"{name}[{j}]", f"must be a list of numbers, got {_show(v)}"
                        )


#: the largest scenario file or text read (a scenario is a few hundred bytes; 10⁴ obstacles fit)
MAX_SCENARIO_BYTES = 4 * 2**20


def _show(value: object, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters (an error message never prints a huge value)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


_YAML12_FLOAT = re.compile(
    r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
    |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


def _strict_yaml(text: str) -> typing.Any:
    """Parse YAML with ``yaml.SafeLoader`` (no code-execution tags), refusing what makes a scenario
    ambiguous or unbounded: a duplicate key (the last one would silently win), an anchor, an
    alias or a merge key ``<<`` (an alias bomb expands a few hundred bytes into gigabytes; the
    refusal comes at the first anchor, before anything is expanded)."""
    import yaml

    class Loader(yaml.SafeLoader):
        def compose_node(self, parent, index):
            event = self.peek_event()
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                line = event.start_mark.line + 1
                raise InputError(
                    "scenario", f"YAML anchors and aliases are not accepted (line {line})"
                )
            return super().compose_node(parent, index)

        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                line = key_node.start_mark.line + 1
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise InputError(
                        "scenario", f"YAML merge keys '<<' are not accepted (line {line})"
                    )
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                    seen.add(key)
                except TypeError:
                    raise InputError(
                        "scenario", f"a mapping key must be a name (line {line})"
                    ) from None
                if dup:
                    raise InputError(str(key), f"duplicate key (line {line})")
            return super().construct_mapping(node, deep=deep)

    # floats as YAML 1.2 writes them (Drake's loader): 1.0e308 and 1e5 too, not only 1.0e+308
    Loader.yaml_implicit_resolvers = {
        k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _YAML12_FLOAT, list("-+0123456789."))
    return yaml.load(text, Loader=Loader)  # noqa: S506 - a SafeLoader subclass


def read_text_file(path: str | os.PathLike, field: str, limit: int = MAX_SCENARIO_BYTES) -> str:
    """The UTF-8 text of an input file (a scenario, a ``--plan``), with one-line answers naming
    ``field`` for what is not a readable regular file of at most ``limit`` bytes (a directory, a
    FIFO or device such as /dev/null, a missing file, a path too long, unreadable bytes)."""
    import stat

    text = str(path)
    path = Path(text)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError(field, f"file not found: {_show(text)}") from None
    except OSError as exc:
        raise InputError(field, f"cannot read {_show(text)}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(field, f"{_show(text)} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(field, f"{_show(text)} is not a regular file (a FIFO or device)")
    if st.st_size > limit:
        raise InputError(field, f"file is {st.st_size} bytes, more than the limit {limit}")
    try:
        return path.read_text()
    except UnicodeDecodeError:
        raise InputError(field, f"{_show(text)} is not UTF-8 text") from None
    except OSError as exc:
        raise InputError(field, f"cannot read {_show(text)}: {exc.strerror}") from None


def _read_scenario_file(path: Path, text: str) -> str:
    """The text of a scenario file (:func:`read_text_file`, field ``scenario``)."""
    return read_text_file(text, "scenario")


def _load_typed(*, data: str | None = None, filename: str | None = None) -> Scenario:
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    if filename is not None:
        data = _read_scenario_file(Path(filename), filename)
    if data is None:
        raise TypeError("_load_typed needs data or filename")
    if len(data) > MAX_SCENARIO_BYTES:
        raise InputError("scenario", f"more than {MAX_SCENARIO_BYTES} bytes of YAML")
    try:
        raw = _strict_yaml(data)
        if raw is None or (isinstance(raw, dict) and not raw):
            # an empty file (or only comments): Drake's loader fails with a TypeError about
            # NoneType (issue 25, item 6)
            raise InputError("scenario", "the scenario file is empty (no YAML mapping)")
        if not isinstance(raw, dict):
            raise InputError(
                "scenario",
                f"the file's top level must be a mapping of fields, not a {type(raw).__name__}",
            )
        _check_types(raw, Scenario, text=data)
        return yaml_load_typed(schema=Scenario, data=data)
    except InputError:
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise InputError("scenario", f"YAML syntax error{where}: {problem}") from None
    except RuntimeError as exc:  # Drake's loader reports unknown keys and wrong types
        msg = " ".join(str(exc).split())
        unknown = re.search(r"The fields \[(.*?)\] were unknown", msg)
        if unknown:
            raise InputError(unknown.group(1).replace("'", ""), "unknown key") from None
        raise InputError("scenario", msg) from None
    except (TypeError, ValueError, AssertionError, KeyError) as exc:
        raise InputError("scenario", " ".join(str(exc).split())) from None


def is_scenario_path(text: str) -> bool:
    """True when ``text`` names a file: it contains a path separator or ends in .yaml / .yml.
    Anything else is a scenario name (one of :func:`list_scenarios`), never a path."""
    return "/" in text or "\\" in text or text.endswith((".yaml", ".yml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario by shipped name (``paper_fig2``, one of
    :func:`list_scenarios`) or by an explicit YAML path (with a ``/`` or a ``.yaml`` / ``.yml``
    suffix); a name is never resolved as a path."""
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or is_scenario_path(text):
        path = Path(text)
        scenario = _load_typed(filename=str(path))
        resolve_paths(scenario.world, path.resolve().parent)
        if not scenario.name:
            scenario.name = path.stem
    else:
        if text not in list_scenarios():
            raise InputError(
                "scenario",
                f"unknown scenario {_show(text)}; shipped: {', '.join(list_scenarios())} "
                "(a file needs a path with '/' or a .yaml suffix)",
            )
        scenario = _load_typed(filename=str(SCENARIO_DIR / f"{text}.yaml"))
        resolve_paths(scenario.world, SCENARIO_DIR)
        if not scenario.name:
            scenario.name = text
    return scenario.validate()


def scenario_from_yaml(text: str) -> Scenario:
    """Load and validate a scenario from YAML text."""
    return _load_typed(data=text).validate()
