"""The batch Monte Carlo engine: continuous (:func:`simulate_scenario`), at a control rate
(:func:`simulate_sampled`), the aerial robot (:func:`simulate_aerial_batch`)."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "BatchResult": "srhc_drake.engine.results:BatchResult",
    "simulate_aerial_batch": "srhc_drake.engine.aerial:simulate_aerial_batch",
    "simulate_batch": "srhc_drake.engine.api:simulate_batch",
    "simulate_design": "srhc_drake.engine.sampled:simulate_design",
    "simulate_sampled": "srhc_drake.engine.sampled:simulate_sampled",
    "simulate_scenario": "srhc_drake.engine.api:simulate_scenario",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
