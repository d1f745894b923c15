"""The Drake leaf systems of the loop: the plant, the exit-time controller, the planner system,
the held white noise and the sampled-data controller."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "ExitTimeController": "srhc_drake.systems.controller:ExitTimeController",
    "ItoPlant": "srhc_drake.systems.plant:ItoPlant",
    "RecedingHorizonPlanner": "srhc_drake.systems.controller:RecedingHorizonPlanner",
    "SampledExitTimeController": "srhc_drake.systems.sampled_controller:SampledExitTimeController",
    "StochasticPlant": "srhc_drake.systems.plant:StochasticPlant",
    "SwitchRestartedNoise": "srhc_drake.systems.white_noise:SwitchRestartedNoise",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
