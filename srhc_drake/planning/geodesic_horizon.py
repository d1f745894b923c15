"""The receding horizon of a world scenario: windows of the geodesic plan, a fresh one to recover.

For a scenario whose ``planner.method`` resolves to ``geodesic``
(:func:`srhc_drake.planning.plan_selection.plan_method`: every scenario with a ``world`` entry,
i.e. shapes, a scene file, an occupancy map or a BARN world) the navigation function's
:class:`~srhc_drake.planning.receding_horizon.RecedingHorizon` does not apply: its
Rimon–Koditschek V sees only the scenario's balls (none in a world scenario, whose derived
workspace ball is a bound of the world, not its free space), so its domains would cross walls.
:class:`GeodesicRecedingHorizon` has the receding horizon's interface (``start``, ``replan``,
``recover``, ``horizon``, ``first_index``, ``generation``, ``nav``, ``plan``) over the plan of
:func:`srhc_drake.planning.geodesic_plan.plan_geodesic` (docs/geodesic_planner.md):

* ``start(x0)``: the geodesic plan of the scenario (made once and kept: a reused diagram does not
  plan again; or the given ``plan``), its first ``horizon`` domains;
* ``replan(x, i)`` at a switch on ``N_i``: ``domains[i+1 : i+1+horizon]``. The plan is complete
  from the start, and conditions (5)–(19) couple only consecutive domains, so the windows are
  those of the full plan and a nominal run follows :func:`~srhc_drake.planning.plan_selection.plan_scenario`'s
  domains exactly. When ``x`` is not within ``inclusion_margin`` of ``N_i`` (an outer exit of the
  bounded law), :meth:`recover`;
* ``recover(x)``: the geodesic plan of the scenario from ``x`` (a new generation, indices restart
  at 0); its V (``nav``) is that plan's.

``margin``: an extra clearance margin (m) added to ``planner.clearance_margin``: the domains then
satisfy ``R_i ≤ ĉ(x_i) − clearance_margin − margin``, so a body inside ``B(p, margin)`` around a
point ``p`` of a domain stays in the free space (a vehicle's footprint).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, cast

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import Domain

if TYPE_CHECKING:
    from srhc_drake.planning.geodesic import GeodesicValue
    from srhc_drake.planning.plan import Plan
    from srhc_drake.scenario.model import Scenario

__all__ = ["NAVIGATION_IN_WORLD", "GeodesicRecedingHorizon", "resolved_plan_method"]

#: why the navigation function's receding horizon refuses a world scenario
NAVIGATION_IN_WORLD = (
    "this scenario's free space is its world entry (shapes, scene file or map), which the "
    "navigation function's receding horizon cannot see (it plans among balls): it is planned by "
    "the geodesic planner (planner.method geodesic; GeodesicRecedingHorizon)"
)


def resolved_plan_method(scenario: Scenario) -> str:
    """``planner.method`` resolved: ``auto`` is ``navigation`` for a ball scenario and
    ``geodesic`` for a scenario with a ``world`` entry
    (:func:`srhc_drake.scenario.world_settings.has_world`)."""
    from srhc_drake.scenario.world_settings import has_world

    m = getattr(scenario.planner, "method", "auto") or "auto"
    if m == "auto":
        return "geodesic" if has_world(scenario) else "navigation"
    return str(m)


class GeodesicRecedingHorizon:
    """Windows of the geodesic plan of a world scenario (module docstring).

    ``scenario``: a scenario with ``plan_method(scenario) == "geodesic"``; ``seed``: kept for the
    receding horizon's interface (the geodesic plan is deterministic); ``plan``: the plan of the
    first generation (default: :func:`~srhc_drake.planning.geodesic_plan.plan_geodesic` of the
    scenario, made at the first :meth:`start`); ``margin``: see the module docstring.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        seed: int | None = None,
        plan: Plan | None = None,
        margin: float = 0.0,
    ) -> None:
        margin = float(margin)
        if not (np.isfinite(margin) and margin >= 0):
            raise InputError("margin", f"must be a finite number >= 0, got {margin}")
        if margin > 0:
            p = scenario.planner
            scenario = scenario.replace(
                planner=dataclasses.replace(p, clearance_margin=p.clearance_margin + margin)
            )
        self.scenario = scenario
        self.settings = scenario.planner
        self.seed = int(scenario.seed if seed is None else seed)
        self.margin = margin
        self.horizon = int(self.settings.horizon)
        self.inclusion_margin = float(self.settings.inclusion_margin)
        self.goal_tolerance = float(scenario.goal_tolerance)
        self.generation = 0
        self.first_index = 0
        self._first_plan = plan
        self._plan: Plan | None = None
        #: the V of each generation, in order (the run's verdicts check (19) per generation)
        self.values: list[GeodesicValue] = []

    # -- state --------------------------------------------------------------------------------
    def _current(self) -> Plan:
        if self._plan is None:
            raise PlanningError("no plan yet: start (or recover) first", condition="path")
        return self._plan

    @property
    def domains(self) -> list[Domain]:
        """The domains of the current generation's plan (empty before :meth:`start`)."""
        return list(self._plan.domains) if self._plan is not None else []

    @property
    def waypoints(self) -> np.ndarray:
        """The waypoints of the current plan (the start first)."""
        if self._plan is None:
            return np.zeros((0, int(self.scenario.n)))
        return np.asarray(self._plan.waypoints, float)

    @property
    def complete(self) -> bool:
        """True once a plan exists (a geodesic plan reaches the goal)."""
        return self._plan is not None

    @property
    def nav(self) -> GeodesicValue | None:
        """The V of the current plan (the geodesic cost-to-go; None before :meth:`start`)."""
        return None if self._plan is None else cast("GeodesicValue", self._plan.value)

    def _window(self, first: int) -> list[Domain]:
        doms = self._current().domains
        self.first_index = int(first)
        return list(doms[first : first + self.horizon])

    def _plan_from(self, x0: np.ndarray) -> Plan:
        from srhc_drake.planning.geodesic_plan import plan_geodesic

        sc = self.scenario
        if np.array_equal(x0, sc.start_array):
            return plan_geodesic(sc)
        c = float(np.asarray(sc.clearance(x0[None]), float).reshape(-1)[0])
        if not c > 0:
            raise PlanningError(
                f"cannot plan from {np.round(x0, 4).tolist()}: not in the free space",
                waypoint=0,
                condition="(14)",
            )
        return plan_geodesic(sc.replace(start=[float(v) for v in x0]))

    # -- API ----------------------------------------------------------------------------------
    def start(self, x0: npt.ArrayLike | None = None) -> list[Domain]:
        """The first window of the plan from ``x0`` (default: the scenario's start)."""
        sc = self.scenario
        x0 = sc.start_array if x0 is None else np.asarray(x0, float).reshape(int(sc.n))
        self.generation = 0
        if self._first_plan is None or not np.allclose(self._first_plan.start, x0, atol=1e-12):
            self._first_plan = self._plan_from(np.asarray(x0, float))
        self._plan = self._first_plan
        self.values = [cast("GeodesicValue", self._plan.value)]
        return self._window(0)

    def replan(self, x: npt.ArrayLike, index: int | None) -> list[Domain]:
        """The robot reached ``N_index`` at ``x``: ``domains[index+1 : index+1+horizon]``; a
        fresh plan from ``x`` (:meth:`recover`) when ``index`` is None or ``x`` is not within
        ``inclusion_margin`` of ``N_index``."""
        doms = self._current().domains
        x = np.asarray(x, float).reshape(int(self.scenario.n))
        if index is None or not (0 <= index < len(doms)):
            return self.recover(x)
        d = doms[index]
        if np.linalg.norm(x - d.center) > d.eps + self.inclusion_margin:
            return self.recover(x)
        return self._window(index + 1)

    def recover(self, x: npt.ArrayLike) -> list[Domain]:
        """The geodesic plan from an arbitrary free state ``x``; a new generation, indices
        restart at 0."""
        self.generation += 1
        self._plan = self._plan_from(np.asarray(x, float).reshape(int(self.scenario.n)))
        self.values.append(cast("GeodesicValue", self._plan.value))
        return self._window(0)

    def finish(self) -> None:
        """Nothing to do: a geodesic plan is complete when it is made."""
        self._current()

    def plan(self, *, plan_seconds: float = float("nan"), k_cached: bool = False) -> Plan:
        """The current generation's :class:`~srhc_drake.planning.plan.Plan` (``method`` geodesic)."""
        return self._current()
