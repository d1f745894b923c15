"""The scenario's ``simulator:`` settings are Drake's SimulatorConfig (same fields and defaults),
applied with ApplySimulatorConfig; the context's accuracy stays ``simulation.accuracy``."""

from __future__ import annotations

import dataclasses

import pytest
from pydrake.systems.analysis import GetIntegrationSchemes, Simulator, SimulatorConfig

from srhc_drake.core.errors import InputError
from srhc_drake.diagrams.builder import (
    INITIAL_STEP_TARGET,
    apply_simulator_settings,
    simulator_config,
)
from srhc_drake.scenario import SimulatorSettings, load_scenario
from srhc_drake.scenario.validation import INTEGRATION_SCHEMES


def test_the_settings_are_drakes_simulator_config():
    drake = {f.name for f in SimulatorConfig.__fields__} - {"start_time"}
    ours = {f.name for f in dataclasses.fields(SimulatorSettings)}
    assert ours == drake
    default = SimulatorConfig()
    for name in ours:
        assert getattr(SimulatorSettings(), name) == getattr(default, name), name
    assert sorted(INTEGRATION_SCHEMES) == sorted(GetIntegrationSchemes())


def test_the_defaults_are_a_plain_simulator():
    sc = load_scenario("paper_fig2")
    plain = Simulator(_diagram(sc))
    ours = Simulator(_diagram(sc))
    apply_simulator_settings(ours, sc)
    a, b = plain.get_integrator(), ours.get_integrator()
    assert type(a) is type(b)
    for get in ("get_target_accuracy", "get_maximum_step_size", "get_fixed_step_mode",
                "get_initial_step_size_target", "get_requested_minimum_step_size"):  # fmt: skip
        assert getattr(a, get)() == getattr(b, get)(), get
    assert b.get_initial_step_size_target() == INITIAL_STEP_TARGET
    assert plain.get_target_realtime_rate() == ours.get_target_realtime_rate() == 0.0


def test_a_scenario_sets_the_integrator():
    sc = load_scenario("paper_fig2")
    sc = dataclasses.replace(
        sc,
        simulator=SimulatorSettings(
            integration_scheme="runge_kutta2", max_step_size=1e-3, use_error_control=False
        ),
    ).validate()
    sim = Simulator(_diagram(sc))
    apply_simulator_settings(sim, sc)
    it = sim.get_integrator()
    assert type(it).__name__ == "RungeKutta2Integrator"
    assert it.get_maximum_step_size() == 1e-3 and it.get_fixed_step_mode()
    assert simulator_config(sc).integration_scheme == "runge_kutta2"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("integration_scheme", "rk45"),
        ("max_step_size", 0.0),
        ("accuracy", 2.0),
        ("target_realtime_rate", -1.0),
    ],
)
def test_bad_settings_name_the_field(field, value):
    sc = load_scenario("paper_fig2")
    bad = dataclasses.replace(SimulatorSettings(), **{field: value})
    with pytest.raises(InputError) as err:
        dataclasses.replace(sc, simulator=bad).validate()
    assert err.value.field == f"simulator.{field}"


def _diagram(sc):
    """A small diagram to hold a simulator (a ConstantVectorSource into an Integrator)."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, Integrator

    b = DiagramBuilder()
    i = b.AddSystem(Integrator(sc.n))
    c = b.AddSystem(ConstantVectorSource([1.0] * sc.n))
    b.Connect(c.get_output_port(), i.get_input_port())
    return b.Build()
