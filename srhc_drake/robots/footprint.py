"""The world of a vehicle's reference point: the scene inflated by the vehicle's footprint margin
(the unicycle's ℓ + r_b), refused with one line naming the flags when nothing is left of it.
A world scenario (shapes, scene file, map) is padded by the margin (``world.pad``: its clearance
less the margin, :mod:`srhc_drake.world.padded`).

:meth:`srhc_drake.scenario.model.Scenario.inflated` grows every obstacle by the margin and shrinks
the workspace by it; a margin at least the workspace radius, or one that covers the start or the
goal, leaves no valid scene, and its own error names an internal field (``workspace_pad``,
``start``). Here it names ``--look-ahead`` / ``--body-radius`` with the margin and the clearances
of the start and the goal in the scene (issue 25: ``--look-ahead 1e300``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario

__all__ = ["inflated_for_footprint"]


def inflated_for_footprint(
    scenario: Scenario, margin: float, flags: str = "--look-ahead + --body-radius"
) -> Scenario:
    """``scenario.inflated(margin)``, or InputError naming ``flags`` when it is not a scene."""
    try:
        return scenario.inflated(float(margin))
    except InputError as exc:
        gaps = []
        for name, x in (("start", scenario.start_array), ("goal", scenario.goal_array)):
            g = float(np.asarray(scenario.clearance(x[None]), float).reshape(-1)[0])
            gaps.append(f"{name} {g:.3g}")
        raise InputError(
            flags.split(" ")[0],
            f"the footprint margin {flags} = {float(margin):.3g} m leaves no valid world for the "
            f"reference point (clearance of the {', '.join(gaps)} m; {exc})",
        ) from None
