"""The comparison of ``srhc baselines SCENARIO`` (issue 6) as one result: :func:`baselines_study`.

The checked sizes of the study (``runs`` per controller within the memory limit, the MILP's
``milp_waypoints`` ≤ 64, the tracking step, gain and speed within [1e-6, 1e6], docs/limits.md),
then :func:`srhc_drake.analysis.baselines.tracking.compare_on_scenario`: the exit-time controller,
the deterministic tracking baseline u = ẋ_ref + K (x_ref − x) and the chance-constrained MILP of
[6] on the same noise. :class:`BaselinesResult` holds its document (``--json``: the table and
every detail, JSON-ready) and the printed table; the comparison reports and does not judge (exit
status 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from srhc_drake.analysis.studies.verdict import Report
from srhc_drake.core.checks import integer

if TYPE_CHECKING:
    from srhc_drake.scenario import Scenario

__all__ = ["BaselinesResult", "baselines_study"]


@dataclass
class BaselinesResult(Report):
    """The comparison's document (:func:`compare_on_scenario`'s, JSON-ready) and its table."""


def baselines_study(
    scenario: Scenario,
    *,
    runs: int,
    seed: int,
    controller: str | None,
    gain: float,
    speed: float,
    dt: float,
    compensate_drift: bool,
    milp_waypoints: int,
) -> BaselinesResult:
    """The comparison of the module docstring (``milp_waypoints`` 0: no MILP); the flags' names
    in the errors are ``srhc baselines``'."""
    from srhc_drake.analysis.baselines.tracking import compare_on_scenario, format_comparison
    from srhc_drake.analysis.statistics import json_value
    from srhc_drake.core import limits as L
    from srhc_drake.planning.sensing import refuse_sensing

    integer("--runs", runs)
    integer("--seed", seed, minimum=0)
    integer("--milp-waypoints", milp_waypoints, minimum=0)
    # the MILP has O(waypoints × obstacles) binaries; beyond 64 waypoints no solver finishes
    L.check_int("--milp-waypoints", milp_waypoints, 0, 64, "MILP size")
    L.check_memory(
        "--runs", L.STUDY_BYTES_PER_RUN * 4 * runs, f"{runs} runs of each controller"
    )  # fmt: skip
    for flag, v in (("--dt", dt), ("--gain", gain), ("--speed", speed)):
        L.check_float(flag, v, 1e-6, 1e6, "docs/limits.md")
    refuse_sensing(scenario, "srhc baselines")
    result = compare_on_scenario(
        scenario,
        runs=runs,
        seed=seed,
        variant=controller,
        speed=speed,
        gain=gain,
        dt=dt,
        compensate_drift=compensate_drift,
        milp_waypoints=milp_waypoints or None,
    )
    lines = [format_comparison(result)]
    milp = result["details"].get("milp", {})
    if "skipped" in milp or "error" in milp:
        lines.append(f"MILP [6]: {milp.get('skipped') or milp.get('error')}")
    return BaselinesResult(doc=json_value(result), lines=lines)
