"""Drake diagrams (wiring only): the continuous navigation diagram and the sampled-data one."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "build_navigation_diagram": "srhc_drake.diagrams.builder:build_navigation_diagram",
    "build_sampled_diagram": "srhc_drake.diagrams.sampled:build_sampled_diagram",
    "NavigationDiagram": "srhc_drake.diagrams.builder:NavigationDiagram",
    "simulate": "srhc_drake.diagrams.builder:simulate",
    "simulate_sampled": "srhc_drake.diagrams.sampled:simulate_sampled",
    "SimulationResult": "srhc_drake.diagrams.builder:SimulationResult",
    "simulator_config": "srhc_drake.diagrams.builder:simulator_config",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
