"""The plan certificate as the analysis layer shows it: :func:`analyze_plan` and
:func:`analyze_domains` are :func:`srhc_drake.planning.certificate.certify_plan` and
:func:`~srhc_drake.planning.certificate.certify_domains` (conditions (5), (14), (15), (16), (19), the spacing
and the segments, with margins; the definitions and the proof of (19) are documented there, the
certified extrema of V it rests on in :mod:`srhc_drake.planning.certified_extrema`).
There is one certificate: ``srhc plan``, the planner's ``Plan.conditions`` and the Monte Carlo
CLI all compute it through that module.
"""

from __future__ import annotations

from srhc_drake.planning.certificate import (  # noqa: F401  (the certificate's API, for the analysis layer)
    CONDITION_NAMES,
    STATEMENTS,
    TAU_MIN,
    ConditionResult,
    PlanReport,
)
from srhc_drake.planning.certificate import certify_domains as analyze_domains
from srhc_drake.planning.certificate import certify_plan as analyze_plan
from srhc_drake.planning.certified_extrema import (  # noqa: F401  (the extrema (19) rests on)
    MAX_CELLS,
    SphereExtremum,
    navigation_gradient_bound,
    sphere_extremum,
    value_error_bound,
)

__all__ = [
    "ConditionResult",
    "SphereExtremum",
    "analyze_domains",
    "analyze_plan",
    "navigation_gradient_bound",
    "sphere_extremum",
    "value_error_bound",
]
