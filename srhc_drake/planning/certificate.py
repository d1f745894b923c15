"""The plan certificate: conditions (5), (14), (15), (16) and (19) of the paper, with margins.

The one function that certifies a plan: :func:`certify_plan` (``srhc plan``, ``Plan.conditions``,
``srhc_drake.analysis.checks.conditions`` and the Monte Carlo CLI call it). The plan is checked against the
*scenario* (its obstacles and workspace, never the plan file's own copy of them), with the plan's
``k``, normalization ``beta_scale`` and class-K slope ``gamma_slope``.

A plan is a start point ``x_0`` and domains ``D_i = {ε_i < ‖x − x_i‖ < R_i}``, ``i = 1..N`` (the last
one centred at the goal with ``ε_N`` = the goal tolerance). ``N_i = ∂B(x_i, ε_i)`` is the inner
sphere of ``D_i``; the run starts at ``x_0``, so ``N_0 = {x_0}`` (a sphere of radius 0). ``O`` is the
union of the closed obstacle balls ``B̄(q_j, r_j)``, ``W = B(c_W, R_W)`` the open workspace ball.
Every condition is reported per waypoint ``i = 1..N`` with a *margin*: a number that is ``≥ 0``
(``> 0`` for the strict ones) exactly when the condition holds at that waypoint, in units of
length (of ``V`` for (19)). The reading of each condition, as checked here:

(14)  ``B(x_i, R_i) ∩ O = ∅`` and ``B(x_i, R_i) ⊂ W``. For the open ball and the closed obstacle
      ball this is exact ball geometry:
      ``margin_i = min( min_j ‖x_i − q_j‖ − r_j − R_i ,  R_W − ‖x_i − c_W‖ − R_i ) ≥ 0``.

(15)  ``B(x_{i−1}, ε_{i−1}) ⊂ B(x_i, R_i) \\ B̄(x_i, ε_i)`` (the previous open ε-ball lies in the
      open annulus): with ``d_i = ‖x_{i−1} − x_i‖``,
      ``margin_i = min( R_i − d_i − ε_{i−1} ,  d_i − ε_{i−1} − ε_i ) ≥ 0``.
      For ``i = 1`` (``ε_0 = 0``, the start point) it reads ``x_0 ∈ B̄(x_1, R_1) \\ B(x_1, ε_1)``;
      the strict ``x_0 ∈ D_1`` is part of (16).

(5)   ``D_i ∩ O = ∅``, ``D_i ⊂ W`` (so that ``D_i`` lies in the free space ``P``),
      ``N_{i−1} ⊂ D_i`` and ``N_{i−1} ∩ N_i = ∅``. The distances from ``x_i`` to the points of the
      sphere ``N_{i−1}`` fill ``[|d_i − ε_{i−1}|, d_i + ε_{i−1}]``, so ``N_{i−1} ⊂ D_i`` iff
      ``ε_i < |d_i − ε_{i−1}|`` and ``d_i + ε_{i−1} < R_i`` (strict: ``D_i`` is open); two spheres are
      disjoint iff ``d_i > ε_{i−1} + ε_i`` or ``d_i < |ε_{i−1} − ε_i|``; the annulus misses the closed
      ball ``B̄(q_j, r_j)`` iff ``‖x_i − q_j‖ ≥ R_i + r_j`` or ``‖x_i − q_j‖ + r_j ≤ ε_i``, and lies in the
      open workspace iff ``‖x_i − c_W‖ + R_i ≤ R_W``. The margin is the smallest of the four parts
      (each reported); the two parts of the annulus against O and W hold at ``≥ 0`` (an open
      annulus tangent to a closed obstacle is disjoint from it: ``clearance_margin: 0``), the two
      parts of the spheres at ``> 0``.

(16)  ``ε_i < ‖x_i − x(t)‖ < R_i`` for ``t ∈ [t_{i−1}, t_i)`` is a statement about the run (checked
      per run in :mod:`srhc_drake.planning.verdicts`). Read as a plan condition, it is the nesting that makes it
      possible: every state the run can switch at, ``x(t_{i−1}) ∈ N_{i−1}``, lies in the open
      annulus ``D_i`` (then the exit-time law keeps ``x(t)`` in ``D_i`` until it reaches ``N_i``, with
      probability one); for ``i = 1``, ``x_0 ∈ D_1``. ``margin_i = min(|d_i − ε_{i−1}| − ε_i,
      R_i − d_i − ε_{i−1}) > 0``.

(19)  ``max_{y ∈ N_i} V(y) − min_{z ∈ N_{i−1}} V(z) ≤ −γ(‖x_{i−1} − x_goal‖)`` with the class-K
      ``γ(r) = gamma_slope · r`` (``x_{i−1}`` is the previous waypoint, ``x_0`` the start; the paper's
      origin is the goal). ``margin_i = −γ(‖x_{i−1} − x_goal‖) − (max_{N_i} V − min_{N_{i−1}} V)``.

(19s)  the same with the closed ε-balls in place of the spheres, for sampled execution
      (``certify_domains(sampled=True)``; ``srhc plan --rate``):
      ``max_{B̄(x_i, ε_i)} V − min_{B̄(x_{i−1}, ε_{i−1})} V ≤ −γ(‖x_{i−1} − x_goal‖)``
      (``B̄(x_0, 0) = {x_0}``). A sampled-data controller switches at the first *sample* that lies
      in the closed ball B̄(x_i, ε_i) of its active domain (``srhc_drake.sampled.runtime.advance``),
      so its switch states lie in those balls, not on N_i; (19s) is what makes
      ``V(x(t_i)) − V(x(t_{i−1})) ≤ −γ(‖x_{i−1} − x_goal‖)`` true at consecutive sampled switches
      (docs/sampled_data.md §3). It implies (19) (the spheres lie in the balls) and, with γ > 0,
      that consecutive closed balls are disjoint (a common point y would give
      ``V(y) − V(y) = 0 > −γ``), so one sample never passes two consecutive balls.

``spacing`` ``‖x_{i−1} − x_i‖ ≤ d`` (Section V, beside (19)): ``margin_i = d − d_i ≥ 0``.

``segments`` Section IV: the straight segments between consecutive waypoints do not meet ``O``
      and stay in ``W``: ``margin_i = min( min_j dist(q_j, [x_{i−1}, x_i]) − r_j ,
      R_W − max(‖x_{i−1} − c_W‖, ‖x_i − c_W‖) ) > 0`` (the ball ``W`` is convex).

How (19) and (19s) are proven
-----------------------------
The extrema of ``V`` over the spheres ``N_i`` (for (19s): over the closed ε-balls) are bounded by
:mod:`srhc_drake.planning.certified_extrema` (branch and bound over a cover by cells, with the rigorous
bound on ``‖∇φ‖`` and the rounding allowance of the floating-point ``φ``; the formulas are there):
each is a value attained on the set (``found``, a point that witnesses it) and a certified bound
(``bound``) with ``|bound − found| ≤ τ`` unless the cell budget runs out.

(19) is *proven* at waypoint ``i`` when the certified margin
``−γ − (bound_max(N_i) − bound_min(N_{i−1}))`` is ``≥ 0``, *violated* when the margin computed from
attained values is ``< 0`` (the witnesses are points of ``N_i`` and ``N_{i−1}``), and *undecided*
otherwise (the true margin lies between the two). ``τ`` starts at ``1e-3`` and is shrunk,
``τ ← max(TAU_MIN, min(τ/2, |attained margin|/20))``, until the status is decided *and* the
certified margin is within 20 % of the attained one, or ``τ`` reaches ``TAU_MIN`` or the cell
budget runs out. ``holds`` means proven at every waypoint; (19s) likewise with the balls.

Worlds of any shape. For a scenario with a ``world`` entry, or when a ``world`` is given, (5),
(14)–(16) and the segments are read through the world's certified clearance
(:func:`srhc_drake.planning.clearance_conditions.clearance_conditions`). A ``V`` with the methods
``sphere_max(c, ε, ball=False)`` and ``sphere_min(c, ε, ball=False)`` — each ``(bound, found,
point)``: a certified bound, an attained value and its point — is certified through them
(the geodesic V of :mod:`srhc_drake.planning.geodesic`, whose bounds are closed-form,
docs/geodesic_planner.md): proven when the certified margin is ``≥ 0``, violated when the
attained one is ``< 0``, else undecided.

The certificate is for ``V`` = the navigation function with the plan's ``k``; for dimensions
``n ≥ 4`` (no cell cover implemented) the extrema are sampled only and (19) is reported unproven.
The ball conditions are closed-form inequalities evaluated in floating point; a margin within
``1e-12`` of zero is reported as it is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import segment_distance
from srhc_drake.planning.certified_extrema import (  # noqa: F401  (re-exported: their old import path)
    MAX_CELLS,
    SphereExtremum,
    ball_extremum,
    navigation_gradient_bound,
    sphere_extremum,
    value_error_bound,
)

if TYPE_CHECKING:
    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.planning.plan import Plan
    from srhc_drake.planning.sensing import SensingPlan
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld

__all__ = [
    "CONDITION_NAMES",
    "ConditionResult",
    "PlanReport",
    "SAMPLED_CONDITIONS",
    "ball_conditions",
    "goal_radius_needed",
    "certify_domains",
    "certify_plan",
    "plan_value_function",
]

#: smallest tolerance the (19) refinement goes down to
TAU_MIN = 1e-11

CONDITION_NAMES = ("(5)", "(14)", "(15)", "(16)", "(19)", "spacing", "segments")
#: the condition a plan for sampled execution adds (``certify_domains(sampled=True)``)
SAMPLED_CONDITIONS = ("(19s)",)

STATEMENTS = {
    "(5)": "D_i ∩ O = ∅, D_i ⊂ W, N_{i−1} ⊂ D_i, N_{i−1} ∩ N_i = ∅",
    "(14)": "B(x_i, R_i) ∩ O = ∅ and B(x_i, R_i) ⊂ W",
    "(15)": "B(x_{i−1}, ε_{i−1}) ⊂ B(x_i, R_i) \\ B̄(x_i, ε_i)",
    "(16)": "every switch state x(t_{i−1}) ∈ N_{i−1} lies in D_i (x_0 ∈ D_1)",
    "(19)": "max_{N_i} V − min_{N_{i−1}} V ≤ −γ(‖x_{i−1} − goal‖)",
    "(19s)": "max_{B̄(x_i, ε_i)} V − min_{B̄(x_{i−1}, ε_{i−1})} V ≤ −γ(‖x_{i−1} − goal‖)",
    "spacing": "‖x_{i−1} − x_i‖ ≤ d",
    "segments": "[x_{i−1}, x_i] ∩ O = ∅ and [x_{i−1}, x_i] ⊂ W",
}


# ------------------------------------------------------------------ report objects
@dataclass
class ConditionResult:
    """One condition over all waypoints: ``margins[i − 1]`` belongs to waypoint ``i``.

    ``holds`` is True when every margin is ``≥ 0`` (``> 0`` when ``strict``) and, for (19), every
    waypoint is proven. ``details`` carries the parts of each margin (per waypoint dicts).
    """

    name: str
    statement: str
    strict: bool
    margins: list[float]
    details: list[dict] = field(default_factory=list)
    proven: list[bool] | None = None
    #: per waypoint, whether it holds, where the condition mixes strict and non-strict parts (5)
    holds_at: list[bool] | None = None

    def _ok(self, m: float, i: int | None = None) -> bool:
        if self.holds_at is not None and i is not None:
            return bool(self.holds_at[i])
        return bool(m > 0) if self.strict else bool(m >= 0)

    @property
    def holds(self) -> bool:
        ok = all(self._ok(m, i) for i, m in enumerate(self.margins))
        if self.proven is not None:
            ok = ok and all(self.proven)
        return ok

    @property
    def margin(self) -> float:
        return float(min(self.margins)) if self.margins else math.inf

    @property
    def worst_waypoint(self) -> int | None:
        return int(np.argmin(self.margins)) + 1 if self.margins else None

    @property
    def failing_waypoints(self) -> list[int]:
        out = []
        for i, m in enumerate(self.margins):
            bad = not self._ok(m, i) or (self.proven is not None and not self.proven[i])
            if bad:
                out.append(i + 1)
        return out

    def to_dict(self, per_waypoint: bool = False) -> dict:
        d: dict[str, Any] = {
            "holds": self.holds,
            "margin": _num(self.margin),
            "worst_waypoint": self.worst_waypoint,
            "strict": self.strict,
            "statement": self.statement,
        }
        if per_waypoint:
            d["margins"] = [_num(m) for m in self.margins]
            d["details"] = self.details
        return d


def _num(x: float) -> float | str | None:
    x = float(x)
    return x if math.isfinite(x) else (None if math.isnan(x) else ("inf" if x > 0 else "-inf"))


@dataclass
class PlanReport:
    """Conditions (5), (14), (15), (16), (19) and the spacing of a plan, with per-waypoint margins.

    ``report.table()`` is a readable table; ``report.to_dict()`` the ``conditions`` object of
    ``srhc plan --json`` (``{"(5)": {"holds", "margin", "worst_waypoint", ...}, ...}``);
    ``report.to_dict(per_waypoint=True)`` adds the margins and their parts per waypoint.
    """

    conditions: dict[str, ConditionResult]
    n_waypoints: int
    seconds: float = math.nan

    @property
    def holds(self) -> bool:
        return all(c.holds for c in self.conditions.values())

    def __getitem__(self, name: str) -> ConditionResult:
        return self.conditions[name]

    def to_dict(self, per_waypoint: bool = False) -> dict:
        return {k: c.to_dict(per_waypoint) for k, c in self.conditions.items()}

    def table(self) -> str:
        rows = [("condition", "holds", "margin", "worst", "statement")]
        for name, c in self.conditions.items():
            rows.append(
                (
                    name,
                    "yes" if c.holds else "NO",
                    f"{c.margin:.4g}",
                    str(c.worst_waypoint),
                    c.statement,
                )
            )
        w = [max(len(r[j]) for r in rows) for j in range(4)]
        lines = ["  ".join(r[j].ljust(w[j]) for j in range(4)) + "  " + r[4] for r in rows]
        lines.insert(1, "-" * len(lines[0]))
        bad = {k: c.failing_waypoints for k, c in self.conditions.items() if not c.holds}
        for k, ws in bad.items():
            lines.append(f"{k} fails at waypoint(s) {ws}")
        return "\n".join(lines)

    def waypoint_table(self) -> str:
        """Margins of every condition per waypoint (one row per waypoint)."""
        names = list(self.conditions)
        lines = ["wp  " + "  ".join(f"{k:>11}" for k in names)]
        for i in range(self.n_waypoints):
            lines.append(
                f"{i + 1:<3} " + "  ".join(f"{self.conditions[k].margins[i]:>11.4g}" for k in names)
            )
        return "\n".join(lines)


# ------------------------------------------------------------------ the analysis
def _domain_arrays(domains: Sequence[Domain], n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    C, R, E = [], [], []
    for j, d in enumerate(domains):
        c = np.asarray(
            getattr(d, "center", None) if not isinstance(d, dict) else d["center"], float
        )
        r = float(d.R if not isinstance(d, dict) else d["R"])
        e = float(d.eps if not isinstance(d, dict) else d["eps"])
        if c.shape != (n,) or not np.all(np.isfinite(c)):
            raise InputError(f"domains[{j}].center", f"must be {n} finite numbers")
        if not (math.isfinite(r) and math.isfinite(e) and 0 < e < r):
            raise InputError(f"domains[{j}]", f"needs 0 < eps < R, got eps={e}, R={r}")
        C.append(c)
        R.append(r)
        E.append(e)
    if not C:
        raise InputError("domains", "the plan has no domains")
    return np.array(C), np.array(R), np.array(E)


def goal_radius_needed(
    goal_tolerance: float, inclusion_margin: float, eps: float = 0.0, floor: float = 0.0
) -> float:
    """The least radius ``R_N`` of the goal domain that condition (15) admits at the goal with
    the inclusion margin m: the previous ball ``B(x_{N−1}, ε_{N−1})`` must lie, m inside, in the
    annulus ``B(x_N, R_N) \\ B̄(x_N, goal_tolerance)``, whose width ``R_N − goal_tolerance`` must
    hold its diameter and both margins:

        R_N ≥ goal_tolerance + max(floor, 2 (ε_{N−1} + m)),

    equivalently ``ε_{N−1} ≤ (R_N − goal_tolerance)/2 − m``. ``eps = 0`` (the default) is the
    rule for any ε-ball at all (``RecedingHorizon``'s early failure); the sampled-data design asks
    for room for ``ε_{N−1} = 0.015`` and at least ``floor = 0.05`` (``design_for_rate``); the
    plan selection's diagnosis asks for ``ε_{N−1} = eps_max/4``."""
    return goal_tolerance + max(floor, 2.0 * (eps + inclusion_margin))


def ball_conditions(
    C: np.ndarray,
    R: np.ndarray,
    E: np.ndarray,
    prev_c: np.ndarray,
    prev_e: np.ndarray,
    qc: np.ndarray,
    qr: np.ndarray,
    wc: np.ndarray,
    wr: float,
) -> dict:
    """The closed-form parts of the certificate for domains (centres C (N, n), radii R, ε E) after
    the previous centres ``prev_c`` with ε ``prev_e`` (ε_0 = 0 for a point start), against closed
    obstacle balls (qc, qr) and the open workspace ball (wc, wr); module docstring for each
    reading. Arrays (N,): ``"(14)"``, ``"(15)"``, ``"(16)"``, ``"(5)"`` (the margins),
    ``"holds5"`` (the annulus parts hold at ≥ 0, the sphere parts at > 0), ``"segments"``, and
    their parts (``obstacles14``, ``workspace``, ``nearest_obstacle``, ``outer15``, ``inner15``,
    ``in_inner``, ``in_outer``, ``disjoint``, ``annulus_obstacles``, ``segment_obstacles``,
    ``segment_workspace``). The planner's own check (:func:`srhc_drake.planning.domains.condition_margins`)
    and :func:`certify_domains` both use it."""
    C, R, E = np.asarray(C, float), np.asarray(R, float), np.asarray(E, float)
    prev_c, prev_e = np.asarray(prev_c, float), np.asarray(prev_e, float)
    qc = np.asarray(qc, float).reshape(-1, C.shape[1])
    qr = np.asarray(qr, float).reshape(-1)
    wc = np.asarray(wc, float)
    N = C.shape[0]
    d = np.linalg.norm(C - prev_c, axis=1)
    # (14): open ball B(x_i, R_i) against closed obstacles and inside the open workspace
    ws = wr - np.linalg.norm(C - wc, axis=1) - R
    if qr.size:
        dq = np.linalg.norm(C[:, None, :] - qc[None], axis=2)
        obs14 = np.min(dq - qr - R[:, None], axis=1)
        # annulus misses the obstacle: outside B(x_i, R_i) or wholly inside the ε-ball
        ann = np.maximum(dq - qr - R[:, None], E[:, None] - dq - qr)
        obs5 = np.min(ann, axis=1)
        worst_obs = np.argmin(dq - qr - R[:, None], axis=1)
    else:
        obs14 = obs5 = np.full(N, np.inf)
        worst_obs = np.full(N, -1)
    m14 = np.minimum(obs14, ws)

    # (15)
    outer15 = R - d - prev_e
    inner15 = d - prev_e - E
    m15 = np.minimum(outer15, inner15)

    # (16)/(5): the sphere N_{i−1} (or the point x_0) inside the open annulus D_i
    in_inner = np.abs(d - prev_e) - E
    in_outer = R - d - prev_e
    m16 = np.minimum(in_inner, in_outer)
    disjoint = np.maximum(d - prev_e - E, np.abs(prev_e - E) - d)
    m5 = np.minimum.reduce([obs5, ws, m16, disjoint])
    # the open annulus may touch a closed obstacle or the workspace boundary (≥ 0); the closed
    # sphere N_{i−1} must lie strictly inside it and miss N_i (> 0)
    holds5 = (obs5 >= 0) & (ws >= 0) & (m16 > 0) & (disjoint > 0)

    # segments: dist(q_j, [x_{i−1}, x_i]) − r_j and R_W − max of the end points' ‖x − c_W‖
    mseg_ws = wr - np.maximum(np.linalg.norm(prev_c - wc, axis=1), np.linalg.norm(C - wc, axis=1))
    if qr.size:
        dseg = segment_distance(prev_c[:, None, :], C[:, None, :], qc[None])
        mseg_obs = np.min(dseg - qr, axis=1)
    else:
        mseg_obs = np.full(N, np.inf)
    mseg = np.minimum(mseg_ws, mseg_obs)
    return {
        "(14)": m14,
        "(15)": m15,
        "(16)": m16,
        "(5)": m5,
        "holds5": holds5,
        "segments": mseg,
        "obstacles14": obs14,
        "workspace": ws,
        "nearest_obstacle": worst_obs,
        "outer15": outer15,
        "inner15": inner15,
        "in_inner": in_inner,
        "in_outer": in_outer,
        "disjoint": disjoint,
        "annulus_obstacles": obs5,
        "segment_obstacles": mseg_obs,
        "segment_workspace": mseg_ws,
    }


def certify_domains(
    scenario: Scenario,
    domains: Sequence[Domain],
    *,
    k: float | None = None,
    beta_scale: float | None = None,
    V: NavigationFunction | None = None,
    start: npt.ArrayLike | None = None,
    gamma_slope: float | None = None,
    spacing: float | None = None,
    start_eps: float = 0.0,
    max_cells: int = MAX_CELLS,
    sampled: bool = False,
    world: World | MapWorld | None = None,
) -> PlanReport:
    """Check (5), (14), (15), (16), (19), the spacing and the segments for a list of domains
    (``Domain`` objects or dicts with ``center``, ``R``, ``eps``) against ``scenario``'s obstacles
    and workspace, starting from ``start`` (default the scenario's start). ``V`` is a
    :class:`~srhc_drake.planning.navigation.NavigationFunction` (default: the one of the scenario's sphere
    world with exponent ``k`` and normalization ``beta_scale``). γ(r) = ``gamma_slope`` · r,
    d = ``spacing`` (defaults from ``scenario.planner``). ``start_eps``: ε_0, the radius of the
    sphere N_0 the run starts on (0: the point start; a plan made at a switch starts on the
    reached ε-sphere). ``sampled``: also (19s), the condition of sampled execution (its switch
    states lie in the closed ε-balls, module docstring). ``world``: read (5), (14)–(16) and the
    segments through its certified clearance (default: the scenario's world when it has a
    ``world`` entry, else its balls in closed form)."""
    import time

    from srhc_drake.scenario.world_settings import has_world, scenario_world

    t0 = time.perf_counter()
    n = int(scenario.n)
    C, R, E = _domain_arrays(domains, n)
    x0 = scenario.start_array if start is None else np.asarray(start, float).reshape(n)
    goal = scenario.goal_array
    if V is None:
        V = value_function(scenario, k, beta_scale)
    gs = float(scenario.planner.gamma_slope if gamma_slope is None else gamma_slope)
    dmax = float(scenario.planner.spacing if spacing is None else spacing)
    N = C.shape[0]
    prev_c = np.vstack([x0[None, :], C[:-1]])
    prev_e = np.concatenate([[float(start_eps)], E[:-1]])
    d = np.linalg.norm(C - prev_c, axis=1)

    if world is None and has_world(scenario):
        world = scenario_world(scenario)
    b = _clearance_margins(scenario, C, R, E, prev_c, prev_e, world)
    cl = _clearance_results(b, N)
    m19, det19, proven19 = _condition19(V, x0, C, E, goal, gs, max_cells)
    msp = dmax - d
    conds = {
        **{name: cl[name] for name in ("(5)", "(14)", "(15)", "(16)")},
        "(19)": ConditionResult("(19)", STATEMENTS["(19)"], False, m19, det19, proven19),
        "spacing": ConditionResult("spacing", STATEMENTS["spacing"], False, list(map(float, msp))),
        "segments": cl["segments"],
    }
    if sampled:
        m19s, det19s, proven19s = _condition19(V, x0, C, E, goal, gs, max_cells, closed_balls=True)
        conds["(19s)"] = ConditionResult(
            "(19s)", STATEMENTS["(19s)"], False, m19s, det19s, proven19s
        )
    return PlanReport(conds, N, time.perf_counter() - t0)


def _clearance_margins(
    scenario: Scenario,
    C: np.ndarray,
    R: np.ndarray,
    E: np.ndarray,
    prev_c: np.ndarray,
    prev_e: np.ndarray,
    world: World | MapWorld | None,
) -> dict[str, np.ndarray]:
    """The margins of (5), (14), (15), (16) and the segments with their parts, read through the
    certified clearance of ``world`` (:func:`~srhc_drake.planning.clearance_conditions.
    clearance_conditions`), or in closed form for the scenario's balls
    (:func:`ball_conditions`) when ``world`` is None."""
    if world is not None:
        from srhc_drake.planning.clearance_conditions import clearance_conditions

        return clearance_conditions(C, R, E, prev_c, prev_e, world)
    return ball_conditions(
        C,
        R,
        E,
        prev_c,
        prev_e,
        scenario.obstacle_centers,
        scenario.obstacle_radii,
        scenario.workspace_center,
        scenario.workspace.radius,
    )


def _clearance_results(b: dict[str, np.ndarray], N: int) -> dict[str, ConditionResult]:
    """The :class:`ConditionResult` of (5), (14), (15), (16) and the segments of the margins
    ``b`` of ``N`` domains (:func:`_clearance_margins`), each with its parts per waypoint."""
    m14, m15, m16, m5, holds5, mseg = (
        b["(14)"],
        b["(15)"],
        b["(16)"],
        b["(5)"],
        b["holds5"],
        b["segments"],
    )
    det14 = [
        {
            "obstacles": float(b["obstacles14"][i]),
            "workspace": float(b["workspace"][i]),
            "nearest_obstacle": int(b["nearest_obstacle"][i]),
        }
        for i in range(N)
    ]
    det15 = [{"outer": float(b["outer15"][i]), "inner": float(b["inner15"][i])} for i in range(N)]
    det5 = [
        {
            "annulus_obstacles": float(b["annulus_obstacles"][i]),
            "annulus_workspace": float(b["workspace"][i]),
            "previous_sphere_in_domain": float(m16[i]),
            "spheres_disjoint": float(b["disjoint"][i]),
        }
        for i in range(N)
    ]
    det16 = [{"inner": float(b["in_inner"][i]), "outer": float(b["in_outer"][i])} for i in range(N)]
    detseg = [
        {
            "obstacles": float(b["segment_obstacles"][i]),
            "workspace": float(b["segment_workspace"][i]),
        }
        for i in range(N)
    ]

    return {
        "(5)": ConditionResult(
            "(5)",
            STATEMENTS["(5)"],
            True,
            list(map(float, m5)),
            det5,
            holds_at=[bool(h) for h in holds5],
        ),
        "(14)": ConditionResult("(14)", STATEMENTS["(14)"], False, list(map(float, m14)), det14),
        "(15)": ConditionResult("(15)", STATEMENTS["(15)"], False, list(map(float, m15)), det15),
        "(16)": ConditionResult("(16)", STATEMENTS["(16)"], True, list(map(float, m16)), det16),
        "segments": ConditionResult(
            "segments", STATEMENTS["segments"], True, list(map(float, mseg)), detseg
        ),
    }


def _condition19(
    V: NavigationFunction,
    x0: np.ndarray,
    C: np.ndarray,
    E: np.ndarray,
    goal: np.ndarray,
    gs: float,
    max_cells: int,
    closed_balls: bool = False,
) -> tuple[list[float], list[dict], list[bool]]:
    """Per-waypoint certified margins of (19) with the attained-value estimates in the details;
    ``closed_balls``: of (19s), the extrema over the closed ε-balls
    (:func:`srhc_drake.planning.certified_extrema.ball_extremum`) instead of the spheres N_i."""
    if hasattr(V, "sphere_max") and hasattr(V, "sphere_min"):
        return _condition19_bounds(V, x0, C, E, goal, gs, closed_balls)
    extremum = ball_extremum if closed_balls else sphere_extremum
    what = "ball_" if closed_balls else "N_"
    N = C.shape[0]
    centers = np.vstack([x0[None, :], C])
    radii = np.concatenate([[0.0], E])
    gam = gs * np.linalg.norm(centers[:-1] - goal, axis=1)  # γ(‖x_{i−1} − goal‖), i = 1..N
    tau0 = 1e-3
    # mx[i - 1]: the max of V over N_i (i = 1..N); mn[i]: the min over N_i (i = 0..N-1)
    mx = [
        extremum(V, centers[i], radii[i], "max", tau=tau0, max_cells=max_cells)
        for i in range(1, N + 1)
    ]
    mn = [extremum(V, centers[i], radii[i], "min", tau=tau0, max_cells=max_cells) for i in range(N)]
    margins, details, proven = [], [], []
    for i in range(1, N + 1):
        a, b = mx[i - 1], mn[i - 1]
        tau = tau0
        while True:
            cert = -gam[i - 1] - (a.bound - b.bound)
            est = -gam[i - 1] - (a.found - b.found)
            # decided, with the certified margin within 20 % of the attained one
            decided = (cert >= 0 or est < 0) and est - cert <= 0.2 * abs(est)
            if decided or tau <= TAU_MIN or not (a.proven and b.proven):
                break
            tau = max(TAU_MIN, min(tau / 2, 0.05 * abs(est)))
            a = extremum(V, centers[i], radii[i], "max", tau=tau, max_cells=max_cells)
            b = extremum(V, centers[i - 1], radii[i - 1], "min", tau=tau, max_cells=max_cells)
        status = (
            "proven"
            if cert >= 0 and a.proven and b.proven
            else ("violated" if est < 0 else "undecided")
        )
        margins.append(float(cert))
        proven.append(status == "proven")
        details.append(
            {
                "status": status,
                "margin_certified": float(cert),
                "margin_attained": float(est),
                "gamma": float(gam[i - 1]),
                f"max_V_{what}i": {"found": a.found, "bound": a.bound, "point": a.point.tolist()},
                f"min_V_{what}prev": {
                    "found": b.found,
                    "bound": b.bound,
                    "point": b.point.tolist(),
                },
                "cells": a.cells + b.cells,
            }
        )
    return margins, details, proven


def _condition19_bounds(V, x0, C, E, goal, gs, closed_balls: bool = False):
    """(19)/(19s) with a V that bounds its own extrema (``sphere_max``/``sphere_min``)."""
    what = "ball_" if closed_balls else "N_"
    N = C.shape[0]
    centers = np.vstack([x0[None, :], C])
    radii = np.concatenate([[0.0], E])
    gam = gs * np.linalg.norm(centers[:-1] - goal, axis=1)
    margins, details, proven = [], [], []
    for i in range(1, N + 1):
        ub, fmax, pmax = V.sphere_max(centers[i], radii[i], ball=closed_balls)
        lb, fmin, pmin = V.sphere_min(centers[i - 1], radii[i - 1], ball=closed_balls)
        cert = -gam[i - 1] - (ub - lb)
        est = -gam[i - 1] - (fmax - fmin)
        status = "proven" if cert >= 0 else ("violated" if est < 0 else "undecided")
        margins.append(float(cert))
        proven.append(status == "proven")
        details.append(
            {
                "status": status,
                "margin_certified": float(cert),
                "margin_attained": float(est),
                "gamma": float(gam[i - 1]),
                f"max_V_{what}i": {"found": fmax, "bound": ub, "point": np.asarray(pmax).tolist()},
                f"min_V_{what}prev": {
                    "found": fmin,
                    "bound": lb,
                    "point": np.asarray(pmin).tolist(),
                },
                "cells": 0,
            }
        )
    return margins, details, proven


def value_function(
    scenario: Scenario, k: float | None, beta_scale: float | None = None
) -> NavigationFunction:
    """The V the certificate proves (19)/(19s) for: the navigation function of ``scenario``'s
    sphere world with exponent ``k`` and normalization ``beta_scale``."""
    from srhc_drake.planning.navigation import NavigationFunction, SphereWorld

    if k is None or not k > 0:
        raise InputError("k", "the navigation-function exponent k of the plan is needed")
    return NavigationFunction(SphereWorld.from_scenario(scenario), k, beta_scale=beta_scale)


def plan_value_function(scenario: Scenario, plan: Plan | SensingPlan) -> NavigationFunction:
    """:func:`value_function` with the plan's ``k`` and ``beta_scale``: the V of
    :func:`certify_plan`, which the per-run checks of a run over ``plan`` must use
    (``srhc_drake.planning.verdicts.check_run(V=...)``) for its verdict to rest on (19)/(19s).
    For a geodesic plan, its :class:`~srhc_drake.planning.geodesic.GeodesicValue`."""
    if getattr(plan, "method", "navigation") == "geodesic":
        return cast("Plan", plan).value_function(scenario)  # a SensingPlan is never geodesic
    return value_function(scenario, getattr(plan, "k", None), getattr(plan, "beta_scale", None))


def certify_plan(
    scenario: Scenario,
    plan: Plan | SensingPlan,
    *,
    V: NavigationFunction | None = None,
    max_cells: int = MAX_CELLS,
    sampled: bool = False,
) -> PlanReport:
    """The certificate of ``plan`` (a :class:`srhc_drake.planning.plan.Plan`, also one read from a plan
    file) for ``scenario`` (module docstring): its domains and start, checked against the
    scenario's obstacles and workspace; ``V`` = the navigation function of the scenario's sphere
    world with the plan's ``k`` and ``beta_scale`` (``V`` overrides it); γ(r) = the plan's
    ``gamma_slope`` · r; the spacing d of ``scenario.planner``; ``sampled``: add (19s) (a plan
    executed at a control rate: :func:`srhc_drake.sampled.design.design_for_rate`). A geodesic
    plan (``plan.method``) is certified with its V (:meth:`Plan.value_function`)."""
    if V is None and getattr(plan, "method", "navigation") == "geodesic":
        V = cast("Plan", plan).value_function(scenario)  # a SensingPlan is never geodesic
    return certify_domains(
        scenario,
        list(plan.domains),
        k=getattr(plan, "k", None),
        beta_scale=getattr(plan, "beta_scale", None),
        V=V,
        start=getattr(plan, "start", None),
        gamma_slope=getattr(plan, "gamma_slope", None),
        max_cells=max_cells,
        sampled=sampled,
    )
