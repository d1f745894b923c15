"""The switching rule of the receding horizon, written once for every controller.

The witness values of the active domain D_i = {ε_i < ‖x − x_i‖ < R_i} (the Drake controller's
and the planner's witness functions, the held white noise's restart) and the advance past every
ε-ball the state already lies in (sampled execution, hand-made plans). Pure functions of a
:class:`~srhc_drake.planning.plan_sources.Horizon` and a state; no Drake.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from srhc_drake.core.geometry import Domain, dist
from srhc_drake.planning.plan_sources import Horizon

if TYPE_CHECKING:
    from srhc_drake.planning.plan_sources import FixedPlanSource, RecedingHorizonSource

__all__ = [
    "advance_horizon",
    "in_goal_ball",
    "inner_witness_value",
    "switch_witness_values",
]


def _norm(x: np.ndarray) -> float:
    return math.sqrt(x.dot(x))


def inner_witness_value(h: Horizon, x: np.ndarray) -> float:
    """‖x − x_i‖ − ε_i for the active domain; +1 (disabled) when it is the goal domain, whose
    ε-ball is the goal ball of the ``goal`` witness."""
    d = h.domains[0]
    if d.is_goal:
        return 1.0
    return _norm(x - d.center) - d.eps


def switch_witness_values(h: Horizon, x: np.ndarray) -> tuple[float, float]:
    """(w_in, w_out) of the active domain D_i from one distance r = ‖x − x_i‖: w_in = r − ε_i
    (in the goal domain the goal witness ‖x − goal‖ − goal_tolerance), w_out = R_i − r.

    The controller's and the planner's witness function is min(w_in, w_out) (one Python call per
    evaluation instead of one per sphere): it changes sign from positive to non-positive exactly
    when the path enters the ε-ball (goal ball) or reaches the outer sphere, and at the event the
    crossed sphere is the one with the smaller value (≈ 0; the other is ≥ R_i − ε_i − |that|).
    """
    d = h.domains[0]
    r = dist(x, d.center)
    w_in = dist(x, h.goal) - h.goal_tolerance if d.is_goal else r - d.eps
    return w_in, d.R - r


def in_goal_ball(h: Horizon, x: np.ndarray) -> bool:
    """‖x − goal‖ ≤ goal_tolerance: an outer exit (a recovery) from such a state ends the run at
    the goal, as in the batch engines (there is nothing left to plan)."""
    return dist(x, h.goal) <= h.goal_tolerance


def advance_horizon(
    source: FixedPlanSource | RecedingHorizonSource, h: Horizon, x: np.ndarray
) -> Horizon:
    """Advance past every ε-ball the state is already in (docs/drake.md); the domains passed are
    listed in ``Horizon.skipped`` (the controllers record them as zero-dwell segments).

    ``source`` is the horizon source (``next(h, x)``). A plan that satisfies (15)–(16) never
    needs this (the switch state lies in D_{i+1}); it guards hand-made plans and sampled
    execution, where a sample can land inside the next ε-ball. The goal domain stops the advance
    (reaching the goal ball is the controller's decision)."""
    skipped: list[Domain] = []
    for _ in range(10_000):
        if h.active_is_goal or inner_witness_value(h, x) > 0.0:
            return replace(h, skipped=tuple(skipped))
        skipped.append(h.active)
        h = source.next(h, x)
    raise RuntimeError("the planner did not leave the ε-balls")
