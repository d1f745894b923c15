"""srhc-drake: stochastic receding-horizon control with exit-time optimal controllers, on Drake.

What a user imports (each name is imported lazily, at its first use: ``import srhc_drake`` loads
neither pydrake nor numba nor the upper layers)::

    from srhc_drake import load_scenario, plan_scenario, simulate

    scenario = load_scenario("paper_fig2")        # a shipped scenario, or a YAML path
    plan = plan_scenario(scenario)                # the receding-horizon plan (a Plan)
    run = simulate(scenario, seed=0)              # one seeded run of the Drake diagram
    print(run.markov.termination)

The sub-packages, bottom up: ``core`` (errors, checks, Markov strings, geometry, numba), ``scenario``
(schema, loading, validation), ``exitlaw`` (the exit-time laws), ``planning`` (navigation function,
domains, receding horizon, certificate, verdicts), ``sampled`` (sampled-data design), ``robots``,
``engine`` (batch Monte Carlo) and ``systems`` (Drake leaf systems), ``viz``; above them
``diagrams`` (wiring), ``analysis`` (studies, checks, baselines) and ``cli`` (DEVELOPING.md).
"""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "build_navigation_diagram": "srhc_drake.diagrams.builder:build_navigation_diagram",
    "build_sampled_diagram": "srhc_drake.diagrams.sampled:build_sampled_diagram",
    "certify_plan": "srhc_drake.planning.certificate:certify_plan",
    "check_run": "srhc_drake.planning.verdicts:check_run",
    "ExitLaw": "srhc_drake.exitlaw.closed_form:ExitLaw",
    "ExitTimeController": "srhc_drake.systems.controller:ExitTimeController",
    "InputError": "srhc_drake.core.errors:InputError",
    "list_scenarios": "srhc_drake.scenario.loader:list_scenarios",
    "load_scenario": "srhc_drake.scenario.loader:load_scenario",
    "Plan": "srhc_drake.planning.plan:Plan",
    "plan_scenario": "srhc_drake.planning.plan_selection:plan_scenario",
    "PlanningError": "srhc_drake.core.errors:PlanningError",
    "RecedingHorizon": "srhc_drake.planning.receding_horizon:RecedingHorizon",
    "RecedingHorizonPlanner": "srhc_drake.systems.controller:RecedingHorizonPlanner",
    "ResourceError": "srhc_drake.core.errors:ResourceError",
    "run_study": "srhc_drake.analysis.studies.montecarlo:run_study",
    "SampledExitTimeController": "srhc_drake.systems.sampled_controller:SampledExitTimeController",
    "Scenario": "srhc_drake.scenario.model:Scenario",
    "scenario_from_yaml": "srhc_drake.scenario.loader:scenario_from_yaml",
    "simulate": "srhc_drake.diagrams.builder:simulate",
    "simulate_batch": "srhc_drake.engine.api:simulate_batch",
    "simulate_scenario": "srhc_drake.engine.api:simulate_scenario",
    "StochasticPlant": "srhc_drake.systems.plant:StochasticPlant",
    "SwitchRestartedNoise": "srhc_drake.systems.white_noise:SwitchRestartedNoise",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
