"""Design for execution at a control rate: bounded input, buffer, recovery shell, risk bound.

A robot samples its state every Δ = 1/rate seconds, holds the command until the next sample
(zero-order hold) and saturates it at ``u_max``. This module turns a scenario, a rate and an input
bound into a :class:`SampledDesign` whose every number is derived in ``docs/sampled_data.md``:

* the law of each domain is the bounded law of Section VI (``exit_problem``, variant ``bounded``)
  with the penalty ``M_i`` chosen so that sup‖u_M‖ over the closed annulus equals ``u_max``
  (:func:`srhc_drake.sampled.commands.penalty_for_input_bound` inverts
  ``exit_problem.bounded_input_bound``);
* beyond the outer sphere (a sample in the *recovery shell* R_i < ‖x − x_i‖ ≤ R_i + w) the command
  is the strongest pull back toward the domain's centre that the bound allows,
  u = −u_max (x − x_i)/‖x − x_i‖ (:func:`srhc_drake.sampled.runtime.recovery_domain`; not the
  law's value at r = R_i, which is smaller where sup‖u_M‖ lies near ε, in small domains);
* every outer sphere keeps ``buffer + shell`` from every obstacle and ``buffer_workspace + shell``
  from the workspace boundary: the plan is made in the world whose obstacles are inflated and whose
  workspace is shrunk by those amounts (``plan.obstacles`` lists the inflated radii). A sample
  anywhere in the closed recovery ball B(x_i, R_i + w) is therefore at least ``buffer`` from every
  obstacle and ``buffer_workspace`` from the workspace boundary;
* :func:`period_risk` bounds the probability that the continuous path hits an obstacle or leaves
  the workspace within one period from such a sample, for any held command with ‖u‖ ≤ u_max and
  constant drift b (exact Gaussian path): per convex (ball) obstacle the first passage of a 1-D
  Brownian motion with drift over the separating half-plane (:func:`halfspace_passage`, the
  Bachelier–Lévy formula), for the workspace boundary Doob's maximal inequality on
  exp(θ‖W‖²/2) (:func:`ball_exit_bound`);
* the per-run bound is the union over the at most K = ⌈t_max/Δ⌉ periods of a run:
  ``risk_bound = min(1, K · step_risk)``. It bounds P(collision and every sample covered), where
  a sample is *covered* when it keeps ``buffer`` from every obstacle and ``buffer_workspace``
  from the workspace boundary (every sample in a recovery ball is); the runs with an uncovered
  sample (``uncovered``) and those with a sample outside its recovery ball (``lost``) are reported
  beside it by the studies (measured, with their Clopper–Pearson intervals). :func:`sample_risk` is the
  per-period bound at a sample's actual distances; its sum over a run's samples (the *ledger*)
  has an expectation that bounds P(collision) with no condition (docs/sampled_data.md §5).

Public API (stable; used by the Drake sampled-data controller and the batch engine):

``SampledDesign``                      the frozen design (fields below)
``design_for_rate(scenario, rate_hz, u_max, *, plan=None, risk=1e-3, t_max=None, shell=None)``
``design.law_params``                  (D, n + 6) array for ``sampled_control_point`` (numba)
``sample_risk``                        :func:`period_risk` at a sample's actual distances
``period_risk``, ``halfspace_passage``, ``ball_exit_bound`` (re-exported from
:mod:`srhc_drake.sampled.bounds`)
``shell_drift_rate``, ``visit_escape_bound``  the recovery shell's per-visit escape bound (the same)

The held command lives in :mod:`srhc_drake.sampled.commands` (``saturate``,
``penalty_for_input_bound``, ``M_CAP`` and the numba kernels ``sampled_control_row`` /
``sampled_control_row_q`` / ``sampled_control_point``, the single home of the sampled command that
the Drake controller and the batch engine both call); the per-sample rules a controller applies
with a design (``advance``, ``reached_goal``, ``recovery_domain``, ``command``) in
:mod:`srhc_drake.sampled.runtime`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from srhc_drake.core import limits as L
from srhc_drake.core.checks import positive
from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import boundary_gaps
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.planning.certificate import goal_radius_needed
from srhc_drake.sampled.bounds import (  # noqa: F401 (the design's public API re-exports them)
    ball_exit_bound,
    ball_exit_kernel,
    halfspace_passage,
    halfspace_passage_kernel,
    inverse_risk,
    period_risk,
    sample_risk_kernel,
    shell_drift_rate,
    visit_escape_bound,
)
from srhc_drake.sampled.commands import penalty_for_input_bound, sampled_control_point

if TYPE_CHECKING:
    from srhc_drake.planning.certificate import PlanReport
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.planning.plan import Plan
    from srhc_drake.planning.sensing import SensingPlan
    from srhc_drake.sampled.world_design import WorldPlan
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld

__all__ = [
    "SampledDesign",
    "WORLD_DESIGN_REFUSED",
    "WORLD_UNCONDITIONAL_NOT_COMPUTED",
    "design_for_rate",
    "period_risk",
    "sample_risk",
    "halfspace_passage",
    "ball_exit_bound",
    "shell_drift_rate",
    "visit_escape_bound",
]

#: why a World design has no unconditional bound B (``SampledDesign.unconditional``)
WORLD_UNCONDITIONAL_NOT_COMPUTED = (
    "not computed for a world of shapes (the radial chain reads ball distances); the proven "
    "bound is risk_bound, given every sample covered"
)

#: why :func:`design_for_rate` refuses a world scenario: its buffers grow balls and its risk
#: bound counts them; a world of shapes has its own design (srhc_drake.sampled.world_design)
WORLD_DESIGN_REFUSED = (
    "a sampled-data design in a world scenario (shapes, scene file, map) is made by "
    "srhc_drake.sampled.world_design.design_at_rate (what 'srhc plan/run/montecarlo --rate' call); "
    "design_for_rate pads ball worlds only"
)


# --------------------------------------------------------------------- the risk at a sample
def sample_risk(design: SampledDesign, x: npt.ArrayLike) -> float:
    """:func:`period_risk` at the actual distances of the sample x in ``design``'s scenario."""
    x = np.ascontiguousarray(np.asarray(x, float).reshape(design.n))
    g = design.geometry
    return float(
        sample_risk_kernel(x, g[0], g[1], g[2], g[3], design.speed, design.s2, design.period)
    )


# ------------------------------------------------------------------------------ the design
@dataclass(frozen=True)
class SampledDesign:
    """Everything a sampled-data controller needs, with the numbers that certify it.

    rate_hz, period: the control rate and Δ = 1/rate. u_max: the input bound, ‖u‖ ≤ u_max.
    buffer: δ, the smallest distance from any point of a recovery ball B(x_i, R_i + shell) to any
    obstacle (the outer sphere keeps buffer + shell + clearance_margin). buffer_workspace: the same
    to the workspace boundary. shell: w, the width of the recovery shell outside each outer sphere.
    M: the bounded law's penalty per domain (sup‖u_M‖ ≤ u_max). plan: the domains (planned in the
    inflated world). step_risk: proven bound on P(collision within one period) from any sample in a
    recovery ball. risk_bound: min(1, periods · step_risk), the proven per-run bound on
    P(collision and every sample covered). periods: K = ⌈t_max/Δ⌉. t_max: the run's time limit.
    outer_exit: the bounded law's exact continuous-time probability of leaving each domain through
    its outer sphere from its entry point (Section VI; a recovery, not a collision).
    risk_target: the per-run bound asked for; feasible: whether the design meets it.
    shell_default: the shell the design asks for, vΔ + max(2s√(nΔ), s² ln(10²)/(2 u_max)) (or the
    ``shell`` given); ``shell`` is smaller when the start or the goal left no room for it
    (docs/sampled_data.md §7): more samples then fall beyond the recovery ball (lost), where
    the proven bound does not reach (§5). ``shell_shrunk`` says so.
    shell_rate: λ_i per domain (:func:`shell_drift_rate`), so that a visit to the shell of domain
    i entered at the outer sphere ends beyond the recovery ball with probability ≤ e^(−λ_i w)
    (``to_dict()["visit_escape"]``, :func:`visit_escape_bound`).
    """

    scenario_name: str
    rate_hz: float
    period: float
    u_max: float
    buffer: float
    buffer_workspace: float
    shell: float
    M: tuple[float, ...]
    plan: Plan | SensingPlan
    step_risk: float
    risk_bound: float
    periods: int
    t_max: float
    s2: float
    drift_speed: float
    outer_exit: tuple[float, ...]
    risk_target: float
    feasible: bool
    law_params: np.ndarray = dataclasses.field(repr=False, compare=False)
    shell_rate: tuple[float, ...] = ()
    geometry: tuple = dataclasses.field(repr=False, compare=False, default=())
    shell_default: float = math.nan
    eps_repaired: tuple = ()
    time_penalty: float = 0.0
    law_tables: np.ndarray | None = dataclasses.field(repr=False, compare=False, default=None)
    #: a World design (srhc_drake.sampled.world_design): the true world its collisions are
    #: checked against (no ball ``geometry``); None for a ball design
    world_shapes: World | MapWorld | None = dataclasses.field(
        repr=False, compare=False, default=None
    )

    @property
    def tables(self) -> np.ndarray:
        """The law tables the command kernels read
        (:func:`~srhc_drake.sampled.commands.sampled_control_row_q`): with a time penalty one
        :func:`~srhc_drake.exitlaw.time_penalty.penalised_table` row per domain (built with its
        M_i), else one zero per domain (the q = 0 law of
        :func:`~srhc_drake.sampled.commands.sampled_control_row`)."""
        if self.law_tables is None:
            return np.zeros((len(self.plan.domains), 1))
        return self.law_tables

    @property
    def point_params(self) -> np.ndarray:
        """Per domain the parameters of :func:`~srhc_drake.sampled.commands.sampled_control_point`:
        the row of :attr:`law_params`, followed with a time penalty by a flag 1 and the domain's
        law table (the Drake sampled controller reads these)."""
        if self.law_tables is None:
            return self.law_params
        D = self.law_params.shape[0]
        return np.ascontiguousarray(np.hstack([self.law_params, np.ones((D, 1)), self.law_tables]))

    @property
    def shell_shrunk(self) -> bool:
        """True when the shell was cut below :attr:`shell_default` for lack of room."""
        return bool(self.shell < self.shell_default * (1 - 1e-12))

    @property
    def n(self) -> int:
        return int(self.plan.n)

    @property
    def domains(self) -> list:
        return list(self.plan.domains)

    @property
    def speed(self) -> float:
        """v = ‖b‖ + u_max, the largest drift of the held dynamics."""
        return self.drift_speed + self.u_max

    @property
    def sensing(self) -> bool:
        """True when the plan is a sensing plan (:class:`srhc_drake.planning.sensing.SensingPlan`: unknown
        obstacles, one ``V`` per generation; docs/sensing.md, "At a control rate")."""
        return hasattr(self.plan, "generations")

    @property
    def sensing_plan(self) -> SensingPlan:
        """The plan of a design with sensing (:attr:`sensing`); InputError for a design with full
        knowledge."""
        from srhc_drake.planning.sensing import SensingPlan

        if not isinstance(self.plan, SensingPlan):
            raise InputError("sensing.radius", "the design has no sensing: its plan is a Plan")
        return self.plan

    @property
    def full_plan(self) -> Plan:
        """The plan of a design with full knowledge; InputError for a design with sensing."""
        from srhc_drake.planning.plan import Plan

        if not isinstance(self.plan, Plan):
            raise InputError("sensing.radius", "the design has sensing: its plan is a SensingPlan")
        return self.plan

    def _single_v(self, what: str) -> None:
        if self.sensing:
            raise InputError(
                "sensing.radius",
                f"{what}: a design with sensing has one V per generation; use "
                "srhc_drake.analysis.studies.sensing.certify_sensing_plan(..., sampled=True)",
            )

    def world(self, scenario: Scenario) -> Scenario:
        """The world the design plans in: ``scenario`` with every obstacle inflated by
        buffer + shell and the workspace shrunk by buffer_workspace + shell (a World design:
        the world padded by one radius, the larger of the two, ``Scenario.inflated``)."""
        if self.world_shapes is not None:
            return scenario.inflated(max(self.buffer, self.buffer_workspace) + self.shell)
        return scenario.inflated(self.buffer + self.shell, self.buffer_workspace + self.shell)

    def value_function(self, scenario: Scenario) -> NavigationFunction:
        """The V of the design's plan: the navigation function of :meth:`world` with the plan's
        k and normalization (``certificate.plan_value_function`` there), the function the planner
        placed the waypoints for. Every ε-ball and the start lie in that world's free space. The
        per-run check ``v_decrease`` of a run of this design must use it."""
        from srhc_drake.planning.certificate import plan_value_function

        self._single_v("value_function")
        return plan_value_function(self.world(scenario), self.plan)

    def certificate(self, scenario: Scenario) -> PlanReport:
        """The certificate of the design's plan: :func:`srhc_drake.planning.certificate.certify_plan`
        against ``scenario`` (its real obstacles and workspace for (5), (14)–(16), the segments)
        with ``V`` = :meth:`value_function` and ``sampled=True``, so (19s), the sampled form of
        (19) over the closed ε-balls the switch samples lie in, is proven beside (19)
        (docs/sampled_data.md §3). A ``PlanReport``."""
        from srhc_drake.planning.certificate import certify_plan

        self._single_v("certificate")
        return certify_plan(scenario, self.plan, V=self.value_function(scenario), sampled=True)

    @functools.cached_property
    def unconditional(self) -> dict:
        """The a-priori unconditional bound B ≥ P(collision), its parts, the lost-sample bound
        and the liveness bound on P(time-out) (:func:`srhc_drake.sampled.radial_chain.run_bound`,
        docs/sampled_data.md §8); computed once, on first use. A World design
        (``world_shapes``): ``{"computed": False, "reason": ...}`` (the radial chain reads the
        ball distances of ``geometry``, which a world of shapes has not)."""
        from srhc_drake.sampled.radial_chain import run_bound

        if self.world_shapes is not None or not self.geometry:
            return {"computed": False, "reason": WORLD_UNCONDITIONAL_NOT_COMPUTED}
        return run_bound(self)

    def to_dict(self) -> dict:
        """The design as JSON-ready numbers (``srhc plan --rate``, the studies)."""
        return {
            "unconditional": self.unconditional,
            "rate_hz": self.rate_hz,
            "time_penalty": self.time_penalty,
            "period": self.period,
            "u_max": self.u_max,
            "buffer": self.buffer,
            "buffer_workspace": self.buffer_workspace,
            "shell": self.shell,
            "shell_default": self.shell_default,
            "shell_shrunk": self.shell_shrunk,
            "eps_repaired": [
                {"domain": int(i), "eps_planned": float(a), "eps": float(b)}
                for i, a, b in self.eps_repaired
            ],
            "M": list(self.M),
            "step_risk": self.step_risk,
            "risk_bound": self.risk_bound,
            "periods": self.periods,
            "t_max": self.t_max,
            # None where not computed (a World design's time-penalised law: NaN)
            "outer_exit_continuous": [p if math.isfinite(p) else None for p in self.outer_exit],
            "shell_rate": list(self.shell_rate),
            "visit_escape": [visit_escape_bound(lam, self.shell) for lam in self.shell_rate],
            "risk_target": self.risk_target,
            "feasible": self.feasible,
            "sensing": self.sensing,
            "domains": [d.to_dict() for d in self.plan.domains],
        }


@dataclass(frozen=True)
class RateSetup:
    """The numbers of one rate that every step of :func:`design_for_rate` reads (§§1–4)."""

    rate_hz: float
    u_max: float
    dt: float
    T: float
    K: int
    n: int
    s: float
    s2: float
    b: float
    J: int
    rho: float

    @property
    def v(self) -> float:
        return self.b + self.u_max


def _rate_setup(scenario, rate_hz, u_max, t_max) -> RateSetup:
    """Δ = 1/rate, K = ⌈t_max/Δ⌉, s, ‖b‖, J, the sensing radius ρ; InputError for a scene the
    bounded closed-form law does not cover (drift, anisotropic σ)."""
    T = positive("t_max", scenario.simulation.t_max if t_max is None else t_max)
    rate_hz = L.check_rate("rate_hz", rate_hz, T)  # the documented bounds (docs/limits.md)
    u_max = L.check_float("u_max", u_max, L.MIN_INPUT_BOUND, L.MAX_INPUT_BOUND)
    if scenario.isotropic_scale() is None or scenario.has_drift():
        raise InputError(
            "controller.rate_hz",
            "the sampled-data design uses the bounded closed-form law: it needs zero drift and σ = s·I",
        )
    dt = 1.0 / rate_hz
    s = float(scenario.isotropic_scale())
    return RateSetup(
        rate_hz=rate_hz,
        u_max=u_max,
        dt=dt,
        T=T,
        K=max(1, int(math.ceil(T / dt - 1e-9))),
        n=int(scenario.n),
        s=s,
        s2=s * s,
        b=float(np.linalg.norm(scenario.drift_offset())),
        J=len(scenario.obstacles),
        rho=float(scenario.sensing.radius),
    )


def shell_default(c: RateSetup) -> float:
    """w = vΔ + max(2s√(nΔ), s² ln(10²)/(2 u_max)) (:func:`design_for_rate`)."""
    return c.v * c.dt + max(
        2.0 * c.s * math.sqrt(c.n * c.dt), c.s2 * math.log(1e2) / (2.0 * c.u_max)
    )


def design_buffers(c: RateSetup, share: float) -> tuple[float, float]:
    """The smallest δ, δ_W whose per-period terms are ≤ ``share`` each (§4): J ·
    halfspace_passage(δ) (with sensing one ball-exit term for every obstacle, known or not) and
    ball_exit_bound(δ_W)."""
    v, s2, dt, n = c.v, c.s2, c.dt, c.n
    if c.rho > 0:
        # sensing: the robot does not know how many obstacles there are, so one term covers
        # them all (every obstacle lies beyond δ from a covered sample: reaching one needs
        # ‖x(t) − x_k‖ ≥ δ, the ball-exit bound; docs/sensing.md, "At a control rate")
        delta = inverse_risk(share, lambda d: ball_exit_bound(d, v, s2, dt, n))
    elif c.J:
        delta = inverse_risk(share, lambda d: c.J * halfspace_passage(d, v, s2, dt))
    else:
        delta = 0.0
    return delta, inverse_risk(share, lambda d: ball_exit_bound(d, v, s2, dt, n))


def _room(scenario, c: RateSetup, w: float) -> tuple[float, float, float]:
    """(room for δ, room for δ_W, what the goal needs) with the shell w (§7): the start is a
    point the first domain must contain, the goal domain must contain the previous ε-ball
    (R_N > goal_tolerance + 2 × inclusion margin); with sensing only what is known before the run:
    the obstacles sensed at the start (none within ρ: room ρ), the workspace, and nothing of the
    obstacles near the goal (the planner finds out there)."""
    c_start_obs, c_start_ws = map(float, _gaps(scenario, scenario.start_array))
    c_goal_obs, c_goal_ws = map(float, _gaps(scenario, scenario.goal_array))
    if c.rho > 0:
        c_start_obs, c_goal_obs = min(c_start_obs, c.rho), math.inf
    m = float(scenario.planner.clearance_margin)
    im = float(scenario.planner.inclusion_margin)  # 0.05 at the default 0.01, as before
    # (15) at the goal, with room for ε_{N−1} = 0.015 and at least 0.05 beyond the tolerance
    need_goal = goal_radius_needed(float(scenario.goal_tolerance), im, eps=0.015, floor=0.05) + m
    room_obs = min(c_start_obs - m - 0.02, c_goal_obs - need_goal) - w
    room_ws = min(c_start_ws - m - 0.02, c_goal_ws - need_goal) - w
    return room_obs, room_ws, need_goal


def _fit_room(scenario, c: RateSetup, w, delta, delta_w, *, fixed: bool, shrink: bool):
    """(w, δ, δ_W, fits): when the start or the goal cannot keep the buffers, the shell first
    shrinks (``shrink``) down to vΔ + s√(nΔ), then the buffers are cut to what fits (§7).
    ``fixed``: a plan was given (its domains are checked instead)."""
    room_obs, room_ws, need_goal = _room(scenario, c, w)
    if fixed:
        return w, delta, delta_w, True
    if shrink and (delta > room_obs or delta_w > room_ws):
        w_min = float(c.v * c.dt + c.s * math.sqrt(c.n * c.dt))
        w_new = max(w_min, w - max(delta - room_obs, delta_w - room_ws, 0.0))
        room_obs += w - w_new
        room_ws += w - w_new
        w = w_new
    if not (delta > room_obs or delta_w > room_ws):
        return w, delta, delta_w, True
    if min(room_obs, room_ws) + w <= 0:  # no room even without shell and buffers: any rate
        raise PlanningError(_no_room_at_any_rate(scenario, c, need_goal), condition="(14)")
    if room_obs <= 0 or room_ws <= 0:
        raise PlanningError(
            f"at {c.rate_hz:g} Hz the recovery shell w = {w:.3g} leaves no room for a buffer "
            f"at the start or the goal (room to the obstacles {room_obs + w:.3g}, to the "
            f"workspace boundary {room_ws + w:.3g}; the goal needs goal_tolerance + "
            f"max(0.05, 2 × planner.inclusion_margin + 0.03) + clearance_margin = "
            f"{need_goal:.3g} from both)",
            condition="(14)",
        )
    delta = min(delta, room_obs) if c.J or c.rho > 0 else 0.0
    return w, delta, min(delta_w, room_ws), False


def _no_room_at_any_rate(scenario, c: RateSetup, need_goal: float) -> str:
    """Why no rate fits (issue 25 item 11): the start or the goal lies closer to an obstacle or
    to ∂W than the design needs *before* any shell or buffer (start: clearance_margin + 0.02;
    goal: ``need_goal`` of :func:`_room`), so neither a higher rate nor a smaller shell helps."""
    m = float(scenario.planner.clearance_margin)
    points = (
        ("goal", scenario.goal_array, need_goal,
         "goal_tolerance + max(0.05, 2 × planner.inclusion_margin + 0.03) + clearance_margin"),
        ("start", scenario.start_array, m + 0.02, "clearance_margin + 0.02"),
    )  # fmt: skip
    for name, x, need, how in points:
        g_obs, g_ws = map(float, _gaps(scenario, x))
        if name == "start" and c.rho > 0:
            g_obs = min(g_obs, c.rho)
        for what, g in (("the obstacles", g_obs), ("the workspace boundary", g_ws)):
            if g <= need:
                return (
                    f"the {name} is {g:.3g} from {what}, and a sampled-data design needs more "
                    f"than {need:.3g} there before any recovery shell or buffer ({how}): no "
                    f"control rate fits this scene; move the {name} inward, lower "
                    f"goal_tolerance or the planner's margins, or run in continuous time"
                )
    return "the start or the goal has no room for the design at any rate"


def _design_plan(scenario, c: RateSetup, plan, pad_obs: float, pad_ws: float, seed):
    """The design's plan: in the world padded by δ + w and δ_W + w (with sensing the sensing
    receding horizon with those pads), or ``plan`` checked against the pads."""
    from srhc_drake.planning.plan_selection import plan_scenario

    if plan is not None:
        _check_plan_buffers(scenario, plan, pad_obs, pad_ws)
        return plan
    if c.rho > 0:
        return _sensing_plan(scenario, pad_obs, pad_ws)
    try:
        world = scenario.inflated(pad_obs, pad_ws)
    except InputError as exc:  # e.g. a grown obstacle no longer inside the shrunk workspace
        raise PlanningError(
            f"at {c.rate_hz:g} Hz with ‖u‖ ≤ {c.u_max:g} the design's world (obstacles grown by "
            f"δ + w = {pad_obs:.3g}, workspace shrunk by δ_W + w = {pad_ws:.3g}) is "
            f"not a valid scene: {exc}",
            condition="(14)",
        ) from None
    try:
        return plan_scenario(world, seed=seed)
    except PlanningError as exc:
        raise _in_design_world(scenario, world, c, pad_obs, pad_ws, exc) from None


def _in_design_world(scenario, world, c: RateSetup, pad_obs, pad_ws, exc) -> PlanningError:
    """``exc`` (no plan in the design's world) restated for the user's scene (issue 25 item
    12): the goal's clearance in the scene itself first, the design's padded world second, and
    the planner's numbers named as those of the padded world."""
    real = float(min(_gaps(scenario, scenario.goal_array)))
    padded = float(min(_gaps(world, world.goal_array)))
    msg = str(exc).replace(
        "Near the goal: its clearance is", "Near the goal, in the design's world: its clearance is"
    )
    return PlanningError(
        f"at {c.rate_hz:g} Hz with ‖u‖ ≤ {c.u_max:g} the design plans in a world whose obstacles "
        f"are grown by δ + w = {pad_obs:.3g} and whose workspace is shrunk by δ_W + w = "
        f"{pad_ws:.3g}: the goal's clearance is {real:.3g} in the scene, {padded:.3g} in the "
        f"design's world (a higher rate or a lower --u-max shrinks the shell w). {msg}",
        waypoint=exc.waypoint,
        condition=exc.condition,
    )


def step_risk(c: RateSetup, delta: float, delta_w: float) -> float:
    """p_step (§4): with sensing ball_exit_bound(δ) + ball_exit_bound(δ_W) (every obstacle,
    known or not, beyond δ), else :func:`period_risk` with J gaps δ and δ_W."""
    v, s2, dt, n = c.v, c.s2, c.dt, c.n
    if c.rho > 0:
        return min(
            1.0, ball_exit_bound(delta, v, s2, dt, n) + ball_exit_bound(delta_w, v, s2, dt, n)
        )
    return period_risk([delta] * c.J, delta_w, v=v, s2=s2, dt=dt, n=n)


def domain_laws(
    plan: Plan | SensingPlan | WorldPlan, c: RateSetup, w: float, q: float = 0.0
) -> tuple[list[float], list[float], list[list[float]], list[float], np.ndarray | None]:
    """Per domain: M_i (:func:`~srhc_drake.sampled.commands.penalty_for_input_bound`, with a time
    penalty q > 0 :func:`srhc_drake.sampled.penalised.penalty_for_input_bound_q`), the continuous
    outer-exit probability from the entry point, the row of ``law_params``, the shell rate λ_i,
    and the law tables (q > 0, else None)."""
    from srhc_drake.exitlaw.time_penalty import penalised_tables
    from srhc_drake.sampled.penalised import time_penalty_M

    n, s2, u_max = c.n, c.s2, c.u_max
    Ms, pout, rows, lams = [], [], [], []
    prev = np.asarray(plan.start, float)
    e1 = np.r_[1.0, np.zeros(n - 1)]
    for d in plan.domains:
        if q > 0:
            Mi = time_penalty_M(d.eps, d.R, n, s2, q)
        else:
            Mi = penalty_for_input_bound(d.eps, d.R, n, s=c.s, u_max=u_max)
        Ms.append(float(Mi))
        x_entry = prev if np.linalg.norm(prev - d.center) > d.eps else d.center + d.eps * e1
        pout.append(
            float(
                ep.bounded_outer_exit_probability(
                    np.atleast_1d(x_entry), d.center, d.eps, d.R, Mi, q=q, s=c.s
                )
            )
        )
        rows.append([*d.center.tolist(), d.eps, d.R, s2, Mi, u_max, d.R + w])
        prev = d.center + d.eps * e1
    tables = None
    if q > 0:
        # one table per domain with its own M_i (cached per (ε, R, n, s², q, M))
        parts = [penalised_tables([d.eps], [d.R], n, s2, q, M)[0] for d, M in zip(plan.domains, Ms)]
        tables = np.zeros((len(parts), max(t.size for t in parts)))
        for k, t in enumerate(parts):
            tables[k, : t.size] = t
    for k, d in enumerate(plan.domains):
        row = np.array(rows[k])
        if tables is not None:
            row = np.concatenate([row, [1.0], tables[k]])
        u_R = np.empty(n)
        sampled_control_point(d.center + d.R * (1 + 1e-12) * e1, row, u_R)
        lams.append(shell_drift_rate(d.R, float(np.linalg.norm(u_R)), s2=s2, dt=c.dt, n=n))
    return Ms, pout, rows, lams, tables


def design_for_rate(
    scenario: Scenario,
    rate_hz: float,
    u_max: float,
    *,
    plan: Plan | SensingPlan | None = None,
    risk: float = 1e-3,
    t_max: float | None = None,
    shell: float | None = None,
    seed: int | None = None,
    repair: bool = True,
    q: float | None = None,
) -> SampledDesign:
    """The sampled-data design of ``scenario`` at ``rate_hz`` with ‖u‖ ≤ ``u_max``.

    Steps (docs/sampled_data.md): Δ = 1/rate, v = ‖b‖ + u_max, K = ⌈t_max/Δ⌉ (t_max defaults to
    ``scenario.simulation.t_max``); the shell w defaults to vΔ + max(2s√(nΔ), s² ln(10²)/(2 u_max))
    (the reach of one period, or the depth past the outer sphere that a path pulled back at u_max
    exceeds with probability 10⁻², the larger); the buffers are the smallest δ, δ_W with
    J · halfspace_passage(δ) ≤ ½ risk/K and ball_exit_bound(δ_W) ≤ ½ risk/K (J obstacles). When
    the start or the goal cannot keep those buffers (their distance to the obstacles, less the
    clearance margin and the shell), the shell first shrinks down to vΔ + s√(nΔ), then the
    buffers are cut to what fits (``feasible`` is then False and the bound is the one of the
    smaller buffers). The plan is :func:`srhc_drake.planning.plan_selection.plan_scenario` in the
    world with obstacles inflated by δ + w and the workspace shrunk by δ_W + w (or ``plan`` when
    given: its domains are checked against the buffers). With sensing
    (``scenario.sensing.radius > 0``) it is the sensing receding horizon replayed with those
    pads, every ``B(x_i, R_i + w + δ)`` inside a sensed ball (:func:`_sensing_plan`,
    docs/sensing.md Proposition 2), and nothing the robot does not know enters the design: δ is
    the smallest with ball_exit_bound(δ) ≤ ½ risk/K (one term for all obstacles, whose number is
    not known; the step bound is ball_exit_bound(δ) + ball_exit_bound(δ_W)), and the room at the
    start counts only the obstacles sensed there (none within ρ: ρ) and none at the goal. M_i
    from :func:`~srhc_drake.sampled.commands.penalty_for_input_bound`. ``repair`` (a plan made
    here, without sensing): the ε-balls smaller than one period's noise s√(nΔ) are enlarged
    where (15), (16), (5) and (19s) allow (:func:`srhc_drake.sampled.liveness.enlarge_eps`,
    ``eps_repaired``), so that the design does not stall (issue 24, docs/sampled_data.md §9). ``q``:
    the time penalty (default ``scenario.controller.sampled_time_penalty``:
    ``rate_time_penalty`` when > 0, else ``time_penalty``); q > 0 holds the bounded law of
    (L − q)ψ = 0 with M_i from :func:`srhc_drake.sampled.penalised.penalty_for_input_bound_q`
    (docs/sampled_data.md §10).
    """
    from srhc_drake.exitlaw.time_penalty import check_time_penalty
    from srhc_drake.scenario.world_settings import has_world

    if has_world(scenario):  # its buffers pad balls; a world's shapes: sampled.world_design
        raise InputError("u_max", WORLD_DESIGN_REFUSED)
    if q is None:  # the scene's q at a rate: controller.rate_time_penalty, else time_penalty
        ctrl = scenario.controller
        q = getattr(ctrl, "sampled_time_penalty", getattr(ctrl, "time_penalty", 0.0))
    q = check_time_penalty(q, "time_penalty")
    c = _rate_setup(scenario, rate_hz, u_max, t_max)
    risk = positive("risk", risk)
    if risk >= L.MAX_RISK:
        raise InputError("risk", f"must be below 1 (a probability per run), got {risk:g}")
    # the reach of one period, or (at high rates, where the samples follow the path) the held
    # displacement plus the depth past the outer sphere that a path pulled back at u_max exceeds
    # with probability 10⁻² (exp(−2 u_max y/s²) for a drifted Brownian motion), the larger
    w_default = shell_default(c)
    w = float(w_default) if shell is None else float(shell)
    w_asked = w
    if not (math.isfinite(w) and w >= 0):
        raise InputError("shell", f"must be a non-negative number, got {shell}")
    delta, delta_w = design_buffers(c, 0.5 * risk / c.K)
    w, delta, delta_w, feasible = _fit_room(
        scenario, c, w, delta, delta_w, fixed=plan is not None, shrink=shell is None
    )
    planned_here = plan is None
    plan = _design_plan(scenario, c, plan, delta + w, delta_w + w, seed)
    repaired = ()
    if repair and planned_here and c.rho == 0:
        plan, repaired = _repair_plan(scenario, c, plan, delta + w, delta_w + w)
    step = step_risk(c, delta, delta_w)
    bound = float(min(1.0, c.K * step))
    feasible = feasible and bound <= risk * (1 + 1e-9)
    Ms, pout, rows, lams, tables = domain_laws(plan, c, w, q)
    geometry = (
        np.ascontiguousarray(scenario.obstacle_centers.reshape(-1, c.n)),
        np.ascontiguousarray(scenario.obstacle_radii),
        np.ascontiguousarray(scenario.workspace_center),
        float(scenario.workspace.radius),
    )
    return SampledDesign(
        scenario_name=str(scenario.name),
        rate_hz=c.rate_hz,
        period=c.dt,
        u_max=c.u_max,
        buffer=float(delta),
        buffer_workspace=float(delta_w),
        shell=w,
        M=tuple(Ms),
        plan=plan,
        step_risk=float(step),
        risk_bound=bound,
        periods=c.K,
        t_max=c.T,
        s2=c.s2,
        drift_speed=c.b,
        outer_exit=tuple(pout),
        shell_rate=tuple(lams),
        risk_target=risk,
        feasible=bool(feasible),
        geometry=geometry,
        law_params=np.ascontiguousarray(np.array(rows, float)),
        shell_default=w_asked,
        eps_repaired=tuple(repaired),
        time_penalty=q,
        law_tables=tables,
    )


def _repair_plan(scenario, c: RateSetup, plan, pad_obs: float, pad_ws: float):
    """(plan, changes): :func:`srhc_drake.sampled.liveness.enlarge_eps` toward
    ε* = s√(nΔ), with V of the design's world (the one the plan was made in)."""
    from srhc_drake.planning.certificate import plan_value_function
    from srhc_drake.sampled.liveness import enlarge_eps, target_eps

    target = target_eps(c.s2, c.dt, c.n)
    if all(d.eps >= target for d in plan.domains[:-1]):
        return plan, ()
    V = plan_value_function(scenario.inflated(pad_obs, pad_ws), plan)
    m = float(scenario.planner.inclusion_margin)
    new, changes = enlarge_eps(plan, V, target, margin=m)
    return new, tuple(changes)


def _sensing_plan(scenario: Scenario, pad_obs: float, pad_ws: float) -> SensingPlan:
    """The domains of a design with sensing (docs/sensing.md, "At a control rate"): the sensing
    receding horizon replayed (:func:`srhc_drake.planning.sensing.plan_with_sensing`) in the known world
    with the obstacles inflated by ``pad_obs`` = δ + w and the workspace shrunk by ``pad_ws`` =
    δ_W + w, every ``B(x_i, R_i + pad_obs)`` inside a sensed ball. The recovery ball
    ``B̄(x_i, R_i + w)`` then keeps δ from every obstacle, known or not, and δ_W from ∂W. A
    :class:`~srhc_drake.planning.sensing.SensingPlan`; PlanningError if it does not reach the goal."""
    from srhc_drake.planning.sensing import plan_with_sensing

    what = (
        f"the sampled-data design with sensing (obstacles padded by δ + w = {pad_obs:.3g}, "
        f"workspace by δ_W + w = {pad_ws:.3g})"
    )
    try:
        sp = plan_with_sensing(scenario, pad=(pad_obs, pad_ws))
    except PlanningError as exc:
        raise PlanningError(
            f"{what}: {exc}", waypoint=exc.waypoint, condition=exc.condition
        ) from None
    if not sp.reached_goal:
        raise PlanningError(f"{what}: {sp.stop}", condition="sensing")
    return sp


def _gaps(scenario, x):
    """:func:`~srhc_drake.core.geometry.boundary_gaps` (to the obstacles, to ∂W) of the scenario at the
    points x (..., n)."""
    return boundary_gaps(
        x,
        scenario.obstacle_centers,
        scenario.obstacle_radii,
        scenario.workspace_center,
        scenario.workspace.radius,
    )


def _check_plan_buffers(
    scenario: Scenario, plan: Plan | SensingPlan, pad_obs: float, pad_ws: float
) -> None:
    G = _gaps(scenario, np.array([d.center for d in plan.domains]))
    for i, (d, go, gw) in enumerate(zip(plan.domains, *G, strict=True)):
        if go - d.R < pad_obs - 1e-12 or gw - d.R < pad_ws - 1e-12:
            raise InputError(
                "plan",
                f"domain {i + 1} keeps {min(go, gw) - d.R:.4g} from the obstacles/workspace; the "
                f"design needs {pad_obs:.4g} (buffer + shell) — plan with design_for_rate(plan=None)",
            )
