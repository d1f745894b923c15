"""Planning: the navigation function, the domains and their waypoint builder, the receding
horizon, the full plan (:func:`plan_scenario`), its certificate, sensing and the per-run verdicts."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "certify_plan": "srhc_drake.planning.certificate:certify_plan",
    "check_batch": "srhc_drake.planning.verdicts:check_batch",
    "check_run": "srhc_drake.planning.verdicts:check_run",
    "Horizon": "srhc_drake.planning.plan_sources:Horizon",
    "is_scenario_plan": "srhc_drake.planning.plan_selection:is_scenario_plan",
    "NavigationFunction": "srhc_drake.planning.navigation:NavigationFunction",
    "Plan": "srhc_drake.planning.plan:Plan",
    "plan_scenario": "srhc_drake.planning.plan_selection:plan_scenario",
    "plan_source": "srhc_drake.planning.plan_sources:plan_source",
    "plan_with_sensing": "srhc_drake.planning.sensing:plan_with_sensing",
    "RecedingHorizon": "srhc_drake.planning.receding_horizon:RecedingHorizon",
    "select_navigation": "srhc_drake.planning.plan_selection:select_navigation",
    "SensingRecedingHorizon": "srhc_drake.planning.sensing:SensingRecedingHorizon",
    "SphereWorld": "srhc_drake.planning.navigation:SphereWorld",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
