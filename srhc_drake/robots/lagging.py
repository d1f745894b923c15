"""Vehicles that lag the exit-time law: why the exact law fails them, the diagnosis, the recovery.

**Why the exact law fails a lagging vehicle** (docs/robots.md, "Vehicles that lag"). The exact
law's command u = s² ∂_r log g (x − x_i)/r diverges at the outer sphere: g vanishes linearly
there, so ‖u‖ ≈ s²/(R − r). The point robot follows it (ẋ = u + σw: the h-transformed process
never reaches R). A vehicle does not: its steered point moves with the vehicle's velocity, which
follows u through a loop of finite bandwidth or a saturation (the quadrotor's tilt-limited
velocity loop, the unicycle's speed limits), so it reaches R − r → 0 at a finite speed. There the
closed loop has a finite-time singularity: the energy state of the diagram,
∫ ½ ‖u‖²/s² dt ≈ ∫ s²/(2 (R − r)²) dt, grows like 1/(R − r), and (for the unicycle) the heading
rate ω = u_⊥/ℓ makes the loop stiff at rate ‖u‖/ℓ. RK3's error control shrinks the step with
R − r (measured: step 3.6·10⁻⁵ s at R − r = 10⁻², 7·10⁻¹³ s at 10⁻⁸) until it is below Drake's
minimum (10⁻¹⁴ · t), before the outer-sphere witness at R − r = 0 is reached: "Error control
wants to select step smaller than minimum allowed".

The remedy is the bounded law (Section VI): ‖u‖ stays finite, and an outer exit is a recovery.
:func:`lag_diagnosis` turns the integrator's error into that one-line advice;
:class:`LagTolerantRecedingHorizon` is the recovery a vehicle with momentum needs: a recovery
domain that keeps the exit state strictly inside (by ``room``), planned with a smaller clearance
margin than the domains of the plan, so that the vehicle, which crosses an outer sphere still
moving outwards, has room to turn inside the recovery domain instead of leaving it at once (a
cascade of recoveries into the clearance-margin layer, where no domain can be planned: the failed
recoveries of docs/robots.md §2).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.planning.geodesic_horizon import GeodesicRecedingHorizon
from srhc_drake.planning.receding_horizon import RecedingHorizon

if TYPE_CHECKING:
    from pydrake.systems.framework import Context

    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.geodesic import GeodesicValue
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "LagTolerantGeodesicHorizon",
    "LagTolerantRecedingHorizon",
    "VehicleLagError",
    "lag_diagnosis",
]

#: the message of Drake's error control when the step falls below its minimum
STEP_COLLAPSE = "Error control wants to select step smaller than minimum allowed"

#: R − r below which a step collapse is blamed on the exit law's singularity at the outer sphere,
#: relative to R (the witness isolates crossings to far less; the collapse starts at ~10⁻⁶ R)
NEAR_OUTER = 1e-3


class VehicleLagError(InputError):
    """The vehicle cannot follow the unbounded exit law near an outer sphere (module docstring):
    an :class:`~srhc_drake.core.errors.InputError` of ``controller.variant`` (one line, exit 2)."""


def lag_diagnosis(nav: Any, context: Context, exc: BaseException) -> VehicleLagError | None:
    """The one-line diagnosis of a step collapse ``exc`` of the navigation diagram ``nav`` at
    ``context`` (the simulator's, at the last accepted step), or None when it is not the exact
    law's singularity: an unbounded law (exact, paper, numerical) whose steered point is within
    :data:`NEAR_OUTER` · R of the active domain's outer sphere."""
    if STEP_COLLAPSE not in str(exc):
        return None
    ctrl, planner, plant = (getattr(nav, k, None) for k in ("controller", "planner", "plant"))
    if ctrl is None or getattr(ctrl, "bounded", True) or planner is None or plant is None:
        return None
    if not hasattr(planner, "horizon"):
        return None
    h = planner.horizon(planner.GetMyContextFromRoot(context))
    d = h.domains[0]
    x = np.asarray(plant.x_port.Eval(plant.GetMyContextFromRoot(context)), dtype=float)
    gap = float(d.R - np.linalg.norm(x - d.center))
    if not (math.isfinite(gap) and gap < NEAR_OUTER * d.R):
        return None
    u = np.asarray(ctrl.command_port.Eval(ctrl.GetMyContextFromRoot(context)))[:-1]
    return VehicleLagError(
        "controller.variant",
        f"the vehicle lags the {nav.variant} law near the outer sphere of domain {d.index} "
        f"(t = {context.get_time():.6g} s, R − ‖x − x_i‖ = {gap:.2g} m, ‖u‖ = "
        f"{float(np.linalg.norm(u)):.2g}: the law's u ≈ s²/(R − r) diverges there and the "
        "integrator's step collapses); use controller.variant: bounded (--controller bounded)",
    )


class LagTolerantRecedingHorizon(RecedingHorizon):
    """:class:`~srhc_drake.planning.receding_horizon.RecedingHorizon` whose recovery (``recover``) plans its first
    domain with clearance margin ``recovery_margin`` (instead of the scenario's
    ``planner.clearance_margin``) and keeps the exit state at least ``room`` inside it (the
    inclusion margin of that domain, still at most half the exit state's clearance beyond the
    margin, as for any first domain). The plan's other domains are unchanged: the scenario's
    larger margin then leaves a layer beyond every outer sphere where recovery domains fit
    (module docstring)."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        recovery_margin: float,
        room: float,
        seed: int | None = None,
        clearance_fraction: float | None = None,
    ):
        super().__init__(scenario, seed=seed)
        if clearance_fraction is not None and not (0 < clearance_fraction < 1):
            raise InputError("clearance_fraction", f"must be in (0, 1), got {clearance_fraction}")
        self.clearance_fraction = clearance_fraction
        for name, v in (("recovery_margin", recovery_margin), ("room", room)):
            if not (math.isfinite(v) and v >= 0):
                raise InputError(name, f"must be a finite non-negative number, got {v}")
        self.recovery_margin = float(recovery_margin)
        self.room = float(room)
        self._recovering = False
        self._margin_now = self.recovery_margin

    def recovery_margin_at(self, x: npt.ArrayLike) -> float:
        """The clearance margin of a recovery from ``x``: ``recovery_margin``, or with
        ``clearance_fraction`` f the smaller min(recovery_margin, f c(x)), so that a state that
        an outer exit left inside the margin layer (c(x) < recovery_margin) still gets a
        reference path and a first domain (module docstring)."""
        m = self.recovery_margin
        if self.clearance_fraction is not None:
            c = float(self.nav.world.clearance(np.asarray(x, float)[None])[0])
            m = min(m, self.clearance_fraction * max(c, 0.0))
        return m

    def recover(self, x: npt.ArrayLike) -> list[Domain]:
        self._recovering = True
        self._margin_now = self.recovery_margin_at(x)
        try:
            return super().recover(x)
        finally:
            self._recovering = False

    def _new(self, x0, eps0: float = 0.0) -> None:
        if not (self._recovering and self.clearance_fraction is not None):
            return super()._new(x0, eps0)
        keep = self.settings  # the recovery's reference path keeps the recovery's margin
        self.settings = dataclasses.replace(keep, clearance_margin=self._margin_now)
        try:
            super()._new(x0, eps0)
        finally:
            self.settings = keep

    def finish(self) -> None:
        if self._recovering and not self.builder.domains:  # the recovery's first domain
            keep, im = self.settings, self.inclusion_margin
            self.settings = dataclasses.replace(keep, clearance_margin=self._margin_now)
            self.inclusion_margin = max(im, self.room)
            try:
                self.builder.place_next()
            finally:
                self.settings, self.inclusion_margin = keep, im
        super().finish()


class LagTolerantGeodesicHorizon(GeodesicRecedingHorizon):
    """The lag-tolerant recovery of :class:`LagTolerantRecedingHorizon` in a world scenario (its
    geodesic plan, :class:`~srhc_drake.planning.geodesic_horizon.GeodesicRecedingHorizon`): the
    plan's windows as there; a recovery from ``x`` is the geodesic plan from ``x`` with clearance
    margin ``recovery_margin`` (or min(recovery_margin, f c(x)) with ``clearance_fraction`` f, c
    the clearance of the scenario's world: the padded world of the vehicle's reference point)
    whose first domain keeps ``x`` at least ``room`` inside (its inclusion margin, at most half
    the clearance beyond that margin; halved down to ``planner.inclusion_margin`` where the
    reference path leaves no first domain with that room). The recovery plan's later domains keep the same margin
    (a geodesic plan is one V from its start to the goal)."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        recovery_margin: float,
        room: float,
        seed: int | None = None,
        clearance_fraction: float | None = None,
    ):
        super().__init__(scenario, seed=seed)
        if clearance_fraction is not None and not (0 < clearance_fraction < 1):
            raise InputError("clearance_fraction", f"must be in (0, 1), got {clearance_fraction}")
        for name, v in (("recovery_margin", recovery_margin), ("room", room)):
            if not (math.isfinite(v) and v >= 0):
                raise InputError(name, f"must be a finite non-negative number, got {v}")
        self.clearance_fraction = clearance_fraction
        self.recovery_margin = float(recovery_margin)
        self.room = float(room)

    def recovery_margin_at(self, x: npt.ArrayLike) -> float:
        """``recovery_margin``, or min(recovery_margin, f c(x)) (class docstring)."""
        m = self.recovery_margin
        if self.clearance_fraction is not None:
            c = float(np.asarray(self.scenario.clearance(np.asarray(x, float)[None])).ravel()[0])
            m = min(m, self.clearance_fraction * max(c, 0.0))
        return m

    def recover(self, x: npt.ArrayLike) -> list[Domain]:
        from srhc_drake.planning.geodesic_plan import plan_geodesic

        sc = self.scenario
        x = np.asarray(x, float).reshape(int(sc.n))
        c = float(np.asarray(sc.clearance(x[None]), float).reshape(-1)[0])
        if not c > 0:
            raise PlanningError(
                f"cannot recover from {np.round(x, 4).tolist()}: not in the free space of the "
                f"vehicle's reference point (clearance {c:.3g})",
                waypoint=0,
                condition="(14)",
            )
        m = self.recovery_margin_at(x)
        planner = dataclasses.replace(sc.planner, clearance_margin=m)
        rec = sc.replace(start=[float(v) for v in x], planner=planner)
        im0 = float(self.inclusion_margin)
        im = max(im0, self.room)
        while True:  # the room halved down to the plan's own margin where the path has none
            try:
                plan = plan_geodesic(rec, first_inclusion_margin=im)
                break
            except PlanningError:
                if im <= im0:
                    raise
                im = max(im0, 0.5 * im) if im > 2 * im0 else im0
        self.generation += 1
        self._plan = plan
        self.values.append(cast("GeodesicValue", plan.value))
        return self._window(0)
