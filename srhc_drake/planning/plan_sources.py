"""Plan sources of the planner system: what the horizon is at the start and after each switch.

A plan source has ``start(x0)``, ``next(horizon, x)`` (at a nominal switch on N_i) and
``recover(horizon, x)`` (at an outer exit with bounded inputs), each returning the
:class:`Horizon` that :class:`srhc_drake.systems.controller.RecedingHorizonPlanner` publishes on its ``plan``
port: :class:`FixedPlanSource` walks a precomputed plan, :class:`RecedingHorizonSource` replans
through :class:`srhc_drake.planning.receding_horizon.RecedingHorizon` (paper Section IV: plan a few waypoints ahead,
execute to the first, replan).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain
from srhc_drake.planning.geodesic_horizon import GeodesicRecedingHorizon
from srhc_drake.planning.plan import Plan
from srhc_drake.planning.receding_horizon import RecedingHorizon
from srhc_drake.planning.sensing import SensingPlan, SensingRecedingHorizon

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario


class DomainLike(Protocol):
    """What :func:`horizon_domain` reads: a domain's centre, ε and R (a Domain, a Segment)."""

    @property
    def center(self) -> np.ndarray: ...

    @property
    def eps(self) -> float: ...

    @property
    def R(self) -> float: ...


__all__ = [
    "FixedPlanSource",
    "Horizon",
    "PlanArgument",
    "PlanSource",
    "RecedingHorizonSource",
    "WORLD_SENSING_REFUSED",
    "horizon_domain",
    "plan_source",
]

#: a plan domain is the goal domain when its centre and ε match the goal ball to this
_GOAL_MATCH = 1e-9


def horizon_domain(index: int, d: DomainLike, goal: np.ndarray, goal_tolerance: float) -> Domain:
    """The :class:`~srhc_drake.core.geometry.Domain` of global index ``index`` from any object with ``center``, ``eps``, ``R``; ``is_goal`` when
    it is the goal domain (centred at the goal with ε = goal_tolerance)."""
    c = np.ascontiguousarray(np.asarray(d.center, dtype=float))
    eps, R = float(d.eps), float(d.R)
    if not (0.0 < eps < R) or not np.all(np.isfinite(c)):
        raise InputError("plan", f"domain {index}: needs 0 < ε < R and a finite centre")
    is_goal = bool(
        abs(eps - goal_tolerance) <= _GOAL_MATCH and np.max(np.abs(c - goal)) <= _GOAL_MATCH
    )
    return Domain(c, R, eps, index=int(index), is_goal=is_goal)


@dataclass(frozen=True)
class Horizon:
    """What the planner system publishes on its ``plan`` port.

    ``domains``: the current horizon, the active domain first; ``goal``, ``goal_tolerance``: the
    goal ball (the ε-ball of the last domain); ``replans``: the plans made after the first one
    (one at every switch, one at every recovery; the plan at the start is not counted — the one
    count of replans of the project, docs/sensing.md);
    ``recoveries``: outer exits after which the planner replanned (bounded inputs);
    ``history``: every domain made active so far (for drawing); ``skipped``: domains whose ε-ball
    the state was already in when they became active (passed at once, recorded by the controller
    as zero-dwell segments); ``payload``: the plan source's own state (opaque here; the receding
    horizon's generation); ``failure``: why planning stopped, or "".
    """

    domains: tuple[Domain, ...]
    goal: np.ndarray
    goal_tolerance: float
    replans: int = 0
    recoveries: int = 0
    history: tuple[Domain, ...] = ()
    skipped: tuple[Domain, ...] = ()
    payload: object = None
    failure: str = ""

    def __deepcopy__(self, memo):
        return self

    @property
    def active(self) -> Domain:
        return self.domains[0]

    @property
    def active_is_goal(self) -> bool:
        return self.domains[0].is_goal


def _following(
    prev: Horizon | None,
    doms: tuple[Domain, ...],
    goal: np.ndarray,
    goal_tolerance: float,
    recoveries: int,
    payload: object = None,
) -> Horizon:
    """The horizon over ``doms`` that follows ``prev`` (None: the first): one more replan, the
    active domain appended to the history."""
    hist = (prev.history if prev is not None else ()) + (doms[0],)
    return Horizon(
        doms,
        goal,
        goal_tolerance,
        replans=(prev.replans + 1) if prev is not None else 0,
        recoveries=recoveries,
        history=hist,
        payload=payload,
    )


class FixedPlanSource:
    """A horizon source over a fixed sequence of domains (no replanning).

    ``domains``: objects with ``center``, ``eps``, ``R`` (e.g. ``srhc_drake.planning.domains.Domain``); the
    last must be the goal domain. ``horizon``: how many are published ahead.
    """

    def __init__(
        self, domains: Sequence, goal: npt.ArrayLike, goal_tolerance: float, horizon: int = 3
    ):
        self.goal = np.asarray(goal, dtype=float)
        self.goal_tolerance = float(goal_tolerance)
        self.domains = tuple(
            horizon_domain(i, d, self.goal, self.goal_tolerance) for i, d in enumerate(domains)
        )
        if not self.domains:
            raise InputError("plan", "has no domains")
        if not self.domains[-1].is_goal:
            raise InputError(
                "plan", "the last domain must be centred at the goal with ε = goal_tolerance"
            )
        self.horizon = max(1, int(horizon))

    def _at(self, i: int, prev: Horizon | None, recoveries: int = 0) -> Horizon:
        i = min(i, len(self.domains) - 1)
        doms = self.domains[i : i + self.horizon]
        return _following(prev, doms, self.goal, self.goal_tolerance, recoveries)

    def start(self, x0: npt.ArrayLike) -> Horizon:
        return self._at(0, None)

    def next(self, h: Horizon, x: npt.ArrayLike) -> Horizon:
        return self._at(h.active.index + 1, h, h.recoveries)

    def recover(self, h: Horizon, x: npt.ArrayLike) -> Horizon:
        raise InputError("plan", "a fixed plan cannot recover from an outer exit; use a planner")


class RecedingHorizonSource:
    """A horizon source over :class:`srhc_drake.planning.receding_horizon.RecedingHorizon`.

    ``start(x0)`` plans the first window; at a switch on N_i, ``replan(x, i)`` returns the next
    window D_{i+1..i+H} (paper Section IV); at an outer exit ``recover(x)`` plans a fresh path
    from x (a new generation, indices restart at 0). Domain indices in the :class:`Horizon` are
    those of the receding horizon's current generation (``first_index`` after each call).
    """

    def __init__(
        self,
        receding_horizon: RecedingHorizon | GeodesicRecedingHorizon,
        goal: npt.ArrayLike,
        goal_tolerance: float,
    ):
        self.rh = receding_horizon
        self.goal = np.asarray(goal, dtype=float)
        self.goal_tolerance = float(goal_tolerance)

    @property
    def horizon(self) -> int:
        """How many domains a window holds at most (the receding horizon's ``horizon``; 0 if it
        has none): the sampled controller sizes its window group by it, so that the published
        plan is the whole window, not its first domain only."""
        return int(self.rh.horizon)

    def _wrap(self, window: Sequence[Domain], prev: Horizon | None, recoveries: int) -> Horizon:
        first = int(self.rh.first_index)
        doms = tuple(
            horizon_domain(first + k, d, self.goal, self.goal_tolerance)
            for k, d in enumerate(window)
        )
        if not doms:
            raise InputError("plan", "the receding horizon returned no domains")
        generation = int(self.rh.generation)
        return _following(prev, doms, self.goal, self.goal_tolerance, recoveries, generation)

    def start(self, x0: npt.ArrayLike) -> Horizon:
        return self._wrap(self.rh.start(np.asarray(x0, dtype=float)), None, 0)

    def next(self, h: Horizon, x: npt.ArrayLike) -> Horizon:
        window = self.rh.replan(np.asarray(x, dtype=float), h.active.index)
        return self._wrap(window, h, h.recoveries)

    def recover(self, h: Horizon, x: npt.ArrayLike) -> Horizon:
        window = self.rh.recover(np.asarray(x, dtype=float))
        return self._wrap(window, h, h.recoveries + 1)


class PlanSource(Protocol):
    """What the planner system runs over: the horizon at the start, after a nominal switch and
    after an outer exit (:class:`FixedPlanSource`, :class:`RecedingHorizonSource`)."""

    def start(self, x0: npt.ArrayLike) -> Horizon: ...

    def next(self, h: Horizon, x: npt.ArrayLike) -> Horizon: ...

    def recover(self, h: Horizon, x: npt.ArrayLike) -> Horizon: ...


#: what a diagram builder takes as its ``plan`` (:func:`plan_source` turns it into the one type
#: the diagram sees, a :class:`PlanSource`): None (the scenario's receding horizon), a plan source,
#: a receding horizon, a :class:`~srhc_drake.planning.plan.Plan` or a sensing plan (their domains,
#: fixed), or a sequence of domains (fixed)
PlanArgument = (
    FixedPlanSource
    | RecedingHorizonSource
    | RecedingHorizon
    | GeodesicRecedingHorizon
    | Plan
    | SensingPlan
    | Sequence
    | None
)

#: why the Drake diagram refuses sensing in a world scenario (its sensing planner's V is the
#: navigation function of the sensed balls)
WORLD_SENSING_REFUSED = (
    "sensing in a world scenario (shapes, scene file, map) is run by 'srhc barn --sensing'; the "
    "Drake diagram's sensing planner plans in ball worlds only"
)


def plan_source(
    scenario: Scenario, plan: PlanArgument = None, seed: int | None = None
) -> FixedPlanSource | RecedingHorizonSource:
    """The :class:`PlanSource` of ``plan`` for ``scenario`` (see :data:`PlanArgument`).

    ``None``: the receding horizon of the scenario (replans at every switch; with
    ``sensing.radius > 0`` the sensing one of :mod:`srhc_drake.planning.sensing`), seeded by
    ``seed`` (default ``scenario.seed``); for a scenario whose plan method is ``geodesic``
    (:func:`srhc_drake.planning.plan_selection.plan_method`: a world scenario) the windows of its
    geodesic plan, :class:`~srhc_drake.planning.geodesic_horizon.GeodesicRecedingHorizon`
    (sensing there: InputError, :data:`WORLD_SENSING_REFUSED`). A receding horizon: that one. A plan, a sensing plan or a
    sequence of domains: the fixed sequence, no replanning, ``planner.horizon`` domains ahead.
    """
    goal, tol = scenario.goal_array, scenario.goal_tolerance
    if isinstance(plan, FixedPlanSource | RecedingHorizonSource):
        return plan
    if plan is None:
        from srhc_drake.planning.plan_selection import plan_method

        if plan_method(scenario) == "geodesic":  # a world scenario: never the ball planner
            if scenario.sensing.radius > 0:
                raise InputError("sensing.radius", WORLD_SENSING_REFUSED)
            plan = GeodesicRecedingHorizon(scenario, seed=seed)
        elif scenario.sensing.radius > 0:  # unknown obstacles (docs/sensing.md)
            plan = SensingRecedingHorizon(scenario, seed=seed)
        else:
            plan = RecedingHorizon(scenario, seed=seed)
    if isinstance(plan, RecedingHorizon | GeodesicRecedingHorizon):
        return RecedingHorizonSource(plan, goal, tol)
    if isinstance(plan, Plan | SensingPlan):
        domains = list(plan.domains)
    elif isinstance(plan, Sequence) and not isinstance(plan, str | bytes):
        domains = list(plan)
    else:
        raise InputError(
            "plan",
            f"must be None, a RecedingHorizon, a Plan or a list of domains, got "
            f"{type(plan).__name__}",
        )
    return FixedPlanSource(domains, goal, tol, horizon=scenario.planner.horizon)
