"""The bottom layer: errors and exit statuses, argument checks, limits, Markov strings (how a
segment and a run end), geometry, the numba decorator, random streams, controller variants."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "Domain": "srhc_drake.core.geometry:Domain",
    "ExitStatus": "srhc_drake.core.errors:ExitStatus",
    "InputError": "srhc_drake.core.errors:InputError",
    "kernel": "srhc_drake.core.jit:kernel",
    "MarkovString": "srhc_drake.core.markov:MarkovString",
    "PlanningError": "srhc_drake.core.errors:PlanningError",
    "ResourceError": "srhc_drake.core.errors:ResourceError",
    "Segment": "srhc_drake.core.markov:Segment",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
