"""Validation of a :class:`~srhc_drake.scenario.model.Scenario`: every field checked, the first bad
one raised as :class:`~srhc_drake.core.errors.InputError` naming it (the CLI prints one line and
exits with status 2).

:func:`check_limits` comes first: the documented bounds of :mod:`srhc_drake.core.limits`
(docs/limits.md) on sizes and magnitudes, before anything uses the numbers. Then
:func:`validate_scenario` checks the geometry (start, goal and obstacles inside the workspace W, the
points in the free space P = W \\ O), the drift and diffusion models (σσᵀ positive definite: the
exit problem needs an elliptic generator), the planner, the controller, sensing and simulation.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from srhc_drake.core import limits as L
from srhc_drake.core.checks import integer, is_number, shown
from srhc_drake.core.errors import InputError
from srhc_drake.core.variants import CONTROLLERS, check_time_penalty_law
from srhc_drake.scenario.world_settings import has_world

if TYPE_CHECKING:  # the schema imports this module (Scenario.validate)
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "CONTROLLER_VARIANTS",
    "DIFFUSION_KINDS",
    "DRIFT_KINDS",
    "INTEGRATION_SCHEMES",
    "K_RULES",
    "PLAN_METHODS",
    "SENSING_NEEDS_U_MAX",
    "check_limits",
    "default_spacing",
    "validate_scenario",
]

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


def default_spacing(workspace_radius: float) -> float:
    """The waypoint spacing d used when ``planner.spacing`` is 0: min(1, R_W/10), so that a
    small workspace gets waypoints (and domains) in proportion (1 in the 10-unit scenes)."""
    return min(1.0, 0.1 * float(workspace_radius))


#: Drake's integration schemes (``pydrake.systems.analysis.GetIntegrationSchemes()``, Drake 1.51;
#: tests/test_scenario.py checks the list against the installed Drake)
INTEGRATION_SCHEMES = (
    "bogacki_shampine3",
    "cenic",
    "explicit_euler",
    "implicit_euler",
    "radau1",
    "radau3",
    "runge_kutta2",
    "runge_kutta3",
    "runge_kutta5",
    "semi_explicit_euler",
    "velocity_implicit_euler",
)


def validate_scenario(scenario: Scenario) -> Scenario:
    """Check every field of ``scenario``; raise InputError naming the first bad one. Returns it
    (the planner's ``spacing: 0`` is replaced by :func:`default_spacing` of the workspace)."""
    integer("n", scenario.n)
    check_limits(scenario)
    _check_geometry(scenario)
    _check_dynamics(scenario)
    _check_planner(scenario)
    _check_controller(scenario)
    _check_sensing_and_simulation(scenario)
    _check_simulator(scenario)
    return scenario


def _vec(name: str, value, length: int) -> np.ndarray:
    """``value`` as a finite vector of ``length`` numbers."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (length,):
        raise InputError(name, f"must have {length} numbers, got {len(value)}")
    if not np.all(np.isfinite(arr)):
        raise InputError(name, "must be finite numbers (no NaN or infinity)")
    return arr


def _positive(name: str, value: float) -> None:
    """Raise unless ``value`` is a finite number > 0."""
    if not math.isfinite(value):
        raise InputError(name, "must be a finite number")
    if value <= 0:
        raise InputError(name, f"must be positive, got {value}")


def _matrix(name: str, value, shape: tuple[int, int] | None) -> np.ndarray:
    """``value`` as a finite 2-D array (of ``shape`` when given)."""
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


def _check_geometry(scenario: Scenario) -> None:
    """Workspace, obstacles inside it, start and goal in the free space."""
    n = scenario.n
    world_scenario = has_world(scenario)
    if world_scenario:
        from srhc_drake.scenario.world_settings import validate_world

        validate_world(scenario)  # the world, start and goal; sets the derived workspace ball
    elif float(getattr(getattr(scenario, "world", None), "pad", 0.0) or 0.0) != 0.0:
        raise InputError("world.pad", "pads a world entry (shapes, file, map, barn); none is given")
    wc = _vec("workspace.center", scenario.workspace.center, n)
    _positive("workspace.radius", scenario.workspace.radius)
    wr = scenario.workspace.radius
    for j, o in enumerate(scenario.obstacles):
        c = _vec(f"obstacles[{j}].center", o.center, n)
        _positive(f"obstacles[{j}].radius", o.radius)
        if np.linalg.norm(c - wc) + o.radius >= wr:
            raise InputError(f"obstacles[{j}]", "obstacle is not inside the workspace")
    _positive("goal_tolerance", scenario.goal_tolerance)
    for name in () if world_scenario else ("start", "goal"):
        p = _vec(name, getattr(scenario, name), n)
        if np.linalg.norm(p - wc) >= wr:
            raise InputError(name, "is outside the workspace")
        for j, o in enumerate(scenario.obstacles):
            if np.linalg.norm(p - np.asarray(o.center)) <= o.radius:
                raise InputError(name, f"is inside obstacle {j}")


def _check_dynamics(scenario: Scenario) -> None:
    """The drift model b and the diffusion σ, with σσᵀ positive definite."""
    n = scenario.n
    d = scenario.drift
    if d.kind not in DRIFT_KINDS:
        raise InputError(
            "drift.kind", f"unknown drift model {shown(d.kind)}; use one of {DRIFT_KINDS}"
        )
    if d.kind == "zero" and (d.velocity or d.matrix):
        raise InputError("drift", "the zero drift model takes no velocity or matrix")
    if d.kind in ("constant", "linear") and d.velocity:
        _vec("drift.velocity", d.velocity, n)
    if d.kind == "constant" and not d.velocity:
        raise InputError("drift.velocity", "the constant drift model needs a velocity")
    if d.kind == "constant" and d.matrix:
        raise InputError("drift.matrix", "the constant drift model takes no matrix")
    if d.kind == "linear":
        if not d.matrix:
            raise InputError("drift.matrix", "the linear drift model needs a matrix")
        _matrix("drift.matrix", d.matrix, (n, n))

    s = scenario.diffusion
    if s.kind not in DIFFUSION_KINDS:
        raise InputError(
            "diffusion.kind",
            f"unknown diffusion model {shown(s.kind)}; use one of {DIFFUSION_KINDS}",
        )
    if s.kind == "scalar":
        _positive("diffusion.scale", s.scale)
    elif s.kind == "diagonal":
        diag = _vec("diffusion.diagonal", s.diagonal, n)
        if np.any(diag == 0):
            raise InputError("diffusion.diagonal", "σσᵀ is singular (a zero entry)")
    else:
        if not s.matrix:
            raise InputError("diffusion.matrix", "the full diffusion model needs a matrix")
        m = _matrix("diffusion.matrix", s.matrix, None)
        if m.shape[0] != n:
            raise InputError("diffusion.matrix", f"must have {n} rows, got {m.shape[0]}")
    a = scenario.a_matrix()
    eig = np.linalg.eigvalsh(a)
    if eig.min() <= 1e-12 * max(1.0, eig.max()):
        raise InputError("diffusion", "σσᵀ is singular (the exit problem needs it elliptic)")


def _check_planner(scenario: Scenario) -> None:
    """The receding-horizon planner's settings."""
    p = scenario.planner
    if isinstance(p.spacing, int | float) and p.spacing == 0:  # scale with the workspace
        p.spacing = default_spacing(scenario.workspace.radius)
    for name in ("spacing", "horizon_time", "dt", "eps_max", "R_max"):
        _positive(f"planner.{name}", float(getattr(p, name)))
    if p.horizon < 1:
        raise InputError("planner.horizon", f"must be at least 1, got {p.horizon}")
    if p.samples < 1:
        raise InputError("planner.samples", f"must be at least 1, got {p.samples}")
    if p.k_rule not in K_RULES:
        raise InputError("planner.k_rule", f"unknown rule {shown(p.k_rule)}; use one of {K_RULES}")
    if p.k < 0:
        raise InputError("planner.k", f"must be 0 (automatic) or positive, got {p.k}")
    if not (math.isfinite(p.gamma_slope) and p.gamma_slope >= 0):
        raise InputError("planner.gamma_slope", "must be a finite non-negative number")
    if not (math.isfinite(p.clearance_margin) and p.clearance_margin >= 0):
        raise InputError("planner.clearance_margin", "must be a finite non-negative number")
    _positive("planner.inclusion_margin", float(p.inclusion_margin))
    if p.method not in PLAN_METHODS:
        raise InputError(
            "planner.method", f"unknown method {shown(p.method)}; use one of {PLAN_METHODS}"
        )
    if p.method == "navigation" and has_world(scenario):
        raise InputError(
            "planner.method",
            "the navigation function needs a ball world; a world scenario uses geodesic",
        )
    for name in ("resolution", "path_clearance"):
        v = float(getattr(p, name))
        if not (math.isfinite(v) and v >= 0):
            raise InputError(f"planner.{name}", f"must be 0 (automatic) or positive, got {v}")
    if scenario.goal_tolerance >= p.R_max:
        raise InputError("goal_tolerance", "must be smaller than planner.R_max")


def _check_controller(scenario: Scenario) -> None:
    """The controller's variant, penalty M, rate, input bound and time penalty."""
    c = scenario.controller
    if c.variant not in CONTROLLER_VARIANTS:
        raise InputError(
            "controller.variant",
            f"unknown variant {shown(c.variant)}; use one of {CONTROLLER_VARIANTS}",
        )
    _positive("controller.M", c.M)
    for name in ("rate_hz", "u_max"):
        v = float(getattr(c, name))
        if not (math.isfinite(v) and v >= 0):
            raise InputError(f"controller.{name}", f"must be 0 (none) or positive, got {v}")
    if c.u_max > 0 and not c.rate_hz > 0:
        raise InputError("controller.u_max", "an input bound needs a control rate (rate_hz)")
    if c.rate_hz > 0:
        L.check_rate("controller.rate_hz", c.rate_hz)
    if c.u_max > 0:
        L.check_float("controller.u_max", c.u_max, L.MIN_INPUT_BOUND, L.MAX_INPUT_BOUND)
    for name in ("time_penalty", "rate_time_penalty"):
        q = float(getattr(c, name))
        if not (math.isfinite(q) and q >= 0):
            raise InputError(f"controller.{name}", f"must be 0 (none) or positive, got {q}")
        L.check_float(
            f"controller.{name}", q, 0.0, L.MAX_TIME_PENALTY, "the law table's 2κ(R − ε) cells"
        )
        check_time_penalty_law(c.variant, q, f"controller.{name}")
    for name in ("grid_r", "grid_theta"):
        if getattr(c, name) < 8:
            raise InputError(f"controller.{name}", "numerical grid needs at least 8 points")
    scenario.check_controller(c.variant)


def _check_sensing_and_simulation(scenario: Scenario) -> None:
    """The sensing radius (with the rate and input bound it needs), simulation and seed."""
    rho = scenario.sensing.radius
    if not (math.isfinite(rho) and rho >= 0):
        raise InputError("sensing.radius", "must be a finite non-negative number (0: all known)")
    if 0 < rho <= scenario.goal_tolerance:
        raise InputError("sensing.radius", "must exceed goal_tolerance (or be 0: all known)")
    if rho > 0 and scenario.controller.rate_hz > 0 and not scenario.controller.u_max > 0:
        raise InputError("controller.u_max", SENSING_NEEDS_U_MAX)
    sim = scenario.simulation
    for name in ("t_max", "accuracy", "noise_period", "dt_max"):
        _positive(f"simulation.{name}", float(getattr(sim, name)))
    integer("seed", scenario.seed, minimum=0)


def _check_simulator(scenario: Scenario) -> None:
    """Drake's SimulatorConfig fields: a known scheme, positive step and accuracy (≤ 1), a finite
    non-negative real-time rate."""
    sim = scenario.simulator
    if sim.integration_scheme not in INTEGRATION_SCHEMES:
        raise InputError(
            "simulator.integration_scheme",
            f"unknown scheme {shown(sim.integration_scheme)}; use one of {INTEGRATION_SCHEMES}",
        )
    _positive("simulator.max_step_size", float(sim.max_step_size))
    _positive("simulator.accuracy", float(sim.accuracy))
    if sim.accuracy > 1:
        raise InputError("simulator.accuracy", f"must be at most 1, got {sim.accuracy:g}")
    rate = float(sim.target_realtime_rate)
    if not (math.isfinite(rate) and rate >= 0):
        raise InputError(
            "simulator.target_realtime_rate",
            f"must be 0 (as fast as possible) or positive, got {rate}",
        )


def check_limits(scenario: Scenario) -> None:
    """The documented bounds of srhc_drake.core.limits (docs/limits.md), checked before anything
    else uses the numbers; a field that is not a number is left to the checks that follow."""
    W = _num(scenario.workspace.radius)
    small = L.MIN_RELATIVE_LENGTH * W if W else 0.0
    _check_world_limits(scenario, small)
    _check_settings_limits(scenario, small)


_LENGTH = "docs/limits.md: lengths up to 1e6"
_REL = "1e-6 × workspace.radius, docs/limits.md"
_COEF = "docs/limits.md: coefficients up to 1e6"


def _num(v) -> float | None:
    """``v`` as a float when it is a finite number, else None (left to the later checks)."""
    return float(v) if is_number(v) and math.isfinite(float(v)) else None


def _nums(v) -> list[float]:
    """The finite numbers of a (nested) list, flattened."""
    flat: list[float] = []
    for x in v if isinstance(v, list) else []:
        if isinstance(x, list):
            flat += _nums(x)
        elif (y := _num(x)) is not None:
            flat.append(y)
    return flat


def _at_most(name: str, v: float | None, hi: float, why: str = "") -> None:
    """Raise unless |v| ≤ hi (None passes)."""
    if v is not None and abs(v) > hi:
        raise InputError(
            name,
            f"|value| must be at most {hi:g}{' (' + why + ')' if why else ''}, got {v:g}",
        )


def _at_least(name: str, v: float | None, lo: float, why: str = "") -> None:
    """Raise when 0 < v < lo (None, 0 and negatives are left to the later checks)."""
    if v is not None and 0 < v < lo:
        raise InputError(
            name, f"must be at least {lo:.3g}{' (' + why + ')' if why else ''}, got {v:g}"
        )


def _check_world_limits(scenario: Scenario, small: float) -> None:
    """Bounds on the world and the dynamics (``small``: the least length, 1e-6 × W)."""
    if scenario.n > L.MAX_DIMENSION:
        raise InputError(
            "n",
            f"must be at most {L.MAX_DIMENSION}: the plan certificate proves (19) in n ≤ 3 "
            f"only, got {scenario.n}",
        )
    W = _num(scenario.workspace.radius)
    _at_most("workspace.radius", W, L.MAX_LENGTH, _LENGTH)
    for x in _nums(scenario.workspace.center):
        _at_most("workspace.center", x, L.MAX_LENGTH, _LENGTH)
    if len(scenario.obstacles) > L.MAX_OBSTACLES:
        raise InputError(
            "obstacles", f"at most {L.MAX_OBSTACLES} obstacles, got {len(scenario.obstacles)}"
        )
    for j, o in enumerate(scenario.obstacles):
        for x in _nums(o.center):
            _at_most(f"obstacles[{j}].center", x, L.MAX_LENGTH, _LENGTH)
        _at_most(f"obstacles[{j}].radius", _num(o.radius), L.MAX_LENGTH, _LENGTH)
        _at_least(f"obstacles[{j}].radius", _num(o.radius), small, _REL)
    for name in ("start", "goal"):
        for x in _nums(getattr(scenario, name)):
            _at_most(name, x, L.MAX_LENGTH, _LENGTH)
    _at_least("goal_tolerance", _num(scenario.goal_tolerance), small, _REL)
    d, s = scenario.drift, scenario.diffusion
    for x in _nums(d.velocity) + _nums(d.matrix):
        _at_most("drift", x, L.MAX_COEFFICIENT, _COEF)
    _at_most("diffusion.scale", _num(s.scale), L.MAX_COEFFICIENT, _COEF)
    _at_least("diffusion.scale", _num(s.scale), 1.0 / L.MAX_COEFFICIENT, _COEF)
    for name in ("diagonal", "matrix"):
        for x in _nums(getattr(s, name)):
            _at_most(f"diffusion.{name}", x, L.MAX_COEFFICIENT, _COEF)


def _check_settings_limits(scenario: Scenario, small: float) -> None:
    """Bounds on the planner, controller, simulation settings and the seed."""
    p = scenario.planner
    for name in ("spacing", "eps_max", "R_max", "clearance_margin", "inclusion_margin"):
        _at_most(f"planner.{name}", _num(getattr(p, name)), L.MAX_LENGTH, _LENGTH)
    _at_least("planner.eps_max", _num(p.eps_max), small, _REL)
    _at_least("planner.spacing", _num(p.spacing), small, _REL)
    # the inclusion margin is also the tolerance of the planner's switch test ‖x − x_i‖ ≤ ε_i + m
    # (RecedingHorizon.replan): at rounding size a switch point on N_i fails it and replans
    _at_least("planner.inclusion_margin", _num(p.inclusion_margin), small, _REL)
    _at_most("planner.gamma_slope", _num(p.gamma_slope), L.MAX_COEFFICIENT, _COEF)
    if isinstance(p.samples, int) and p.samples > L.MAX_PLANNER_SAMPLES:
        raise InputError(
            "planner.samples",
            f"must be at most {L.MAX_PLANNER_SAMPLES}, got {shown(p.samples)}",
        )
    if isinstance(p.horizon, int) and p.horizon > L.MAX_HORIZON:
        raise InputError(
            "planner.horizon", f"must be at most {L.MAX_HORIZON}, got {shown(p.horizon)}"
        )
    if isinstance(p.k, int) and p.k > L.MAX_K:
        raise InputError(
            "planner.k",
            f"must be at most {L.MAX_K} (the top of the automatic ladder), got {shown(p.k)}",
        )
    T, dt = _num(p.horizon_time), _num(p.dt)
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
                "planner.samples", 32.0 * p.samples * steps * scenario.n,
                f"{p.samples} candidates of {steps:.0f} steps",
            )  # fmt: skip
    c = scenario.controller
    M = _num(c.M)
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
    sim = scenario.simulation
    t_max = _num(sim.t_max)
    for name in ("dt_max", "noise_period"):
        h = _num(getattr(sim, name))
        if t_max and h and t_max > 0 and h > 0 and t_max / h > L.MAX_STEPS_PER_RUN:
            raise InputError(
                f"simulation.{name}",
                f"t_max / {name} = {t_max / h:.3g} steps per run, more than "
                f"{L.MAX_STEPS_PER_RUN:.0e}",
            )
    acc = _num(sim.accuracy)
    if acc is not None and acc > 0 and not (L.MIN_ACCURACY <= acc <= 1.0):
        raise InputError("simulation.accuracy", f"must be in [1e-14, 1], got {acc:g}")
    if isinstance(scenario.seed, int) and scenario.seed > L.MAX_SEED:
        L.check_seed("seed", scenario.seed)
