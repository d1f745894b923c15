"""Scenarios: the schema (:mod:`.model`), YAML loading (:mod:`.loader`), validation
(:mod:`.validation`) and the field reference (:mod:`.reference`, docs/scenario_reference.md).

>>> from srhc_drake.scenario import load_scenario
>>> load_scenario("paper_fig2").n
2
"""

from srhc_drake.scenario.loader import (
    is_scenario_path,
    list_scenarios,
    load_scenario,
    read_text_file,
    scenario_from_yaml,
)
from srhc_drake.scenario.model import (
    SCENARIO_DIR,
    Ball,
    ControllerSettings,
    DiffusionModel,
    DriftModel,
    PlannerSettings,
    Scenario,
    SensingSettings,
    SimulationSettings,
    SimulatorSettings,
)
from srhc_drake.scenario.validation import validate_scenario

__all__ = [
    "SCENARIO_DIR",
    "Ball",
    "ControllerSettings",
    "DiffusionModel",
    "DriftModel",
    "PlannerSettings",
    "Scenario",
    "SensingSettings",
    "SimulationSettings",
    "SimulatorSettings",
    "is_scenario_path",
    "list_scenarios",
    "load_scenario",
    "read_text_file",
    "scenario_from_yaml",
    "validate_scenario",
]
