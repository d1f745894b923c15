"""``srhc tradeoff`` as one call: :func:`run_tradeoff` → :class:`TradeoffResult`.

Checks the study's inputs (the penalties, ``runs`` ≥ 1, ``seed`` ≥ 0, a positive ``t_goal``, the
work of :func:`~srhc_drake.analysis.studies.tradeoff.check_tradeoff_work`; a scene with sensing or
a control rate is refused: the study runs the continuous-time law over the full-knowledge plan),
plans the scenario (:func:`srhc_drake.planning.plan_selection.plan_scenario`) and runs
:func:`srhc_drake.analysis.studies.tradeoff.tradeoff_study` (docs/time_penalty.md). The result
holds the study (``--json``: JSON-ready), the table and the verdict: it fails when a q had a
collision or an outer exit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from srhc_drake.analysis.studies.verdict import Report
from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from srhc_drake.scenario import Scenario

__all__ = ["TradeoffResult", "run_tradeoff"]


@dataclass
class TradeoffResult(Report):
    """The trade-off study: ``study`` (:func:`tradeoff_study`'s dict, for the chart), the JSON
    document, the printed table and line, the reasons it fails."""

    study: dict = field(default_factory=dict)

    def figure(self) -> Figure:
        """The chart of ``--png`` (:func:`srhc_drake.analysis.studies.tradeoff.tradeoff_figure`)."""
        from srhc_drake.analysis.studies.tradeoff import tradeoff_figure

        return tradeoff_figure(self.study)


def run_tradeoff(
    scenario: Scenario,
    q: str,
    *,
    runs: int,
    seed: int,
    controller: str = "exact",
    t_goal: float = 5.0,
    reference: bool = True,
) -> TradeoffResult:
    """The study of the module docstring: ``q`` the comma list of time penalties, ``runs`` per
    point, the law ``controller``, the arrival deadline ``t_goal`` [s] reported, ``reference``
    the paper law's point. The flags' names in the errors are ``srhc tradeoff``'s."""
    from srhc_drake.analysis.statistics import json_value
    from srhc_drake.analysis.studies.tradeoff import (
        check_tradeoff_work,
        format_table,
        parse_penalties,
        tradeoff_study,
    )
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.planning.sensing import refuse_sensing

    qs = parse_penalties(q)
    if runs < 1:
        raise InputError("--runs", f"must be positive, got {runs}")
    if seed < 0:
        raise InputError("--seed", f"must be non-negative, got {seed}")
    if not (math.isfinite(t_goal) and t_goal > 0):
        raise InputError("--t-goal", f"must be a positive number of seconds, got {t_goal}")
    check_tradeoff_work(qs, runs)
    refuse_sensing(scenario, "srhc tradeoff (the continuous-time law over the full plan)")
    if float(scenario.controller.rate_hz or 0) > 0:
        raise InputError(
            "controller.rate_hz",
            "srhc tradeoff runs the continuous-time law; the scenario sets a control rate "
            "(set rate_hz: 0, or study the rate with srhc montecarlo --rate)",
        )
    plan = plan_scenario(scenario)
    study = tradeoff_study(
        scenario, plan, qs, runs=runs, seed=seed, variant=controller, reference=reference,
        t_goal=t_goal,
    )  # fmt: skip
    holds = study["all_zero_collisions"] and study["all_zero_outer_exits"]
    lines = [
        format_table(study),
        f"{'0 collisions and 0 outer exits at every q' if holds else 'COLLISIONS OR OUTER EXITS'}"
        f" ({study['runs']} runs per point, {len(plan.domains)} domains, "
        f"{study['seconds']:.1f} s, seed {seed})",
    ]
    reasons = () if holds else ("collisions or outer exits at some q",)
    return TradeoffResult(doc=json_value(study), lines=lines, reasons=reasons, study=study)
