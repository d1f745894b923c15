"""Analysis: Monte Carlo studies, formal checks, baselines, statistics and figures."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "prepare_study": "srhc_drake.analysis.studies.montecarlo:prepare_study",
    "run_study": "srhc_drake.analysis.studies.montecarlo:run_study",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
