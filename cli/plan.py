"""``srhc plan SCENARIO``: plan waypoints and annulus domains and report every condition.

Runs :func:`srhc_drake.planning.plan_selection.plan_scenario` (navigation function with automatic k, randomized
receding-horizon path, waypoints and radii), then replays the receding horizon
(:class:`~srhc_drake.planning.receding_horizon.RecedingHorizon`: ``start`` and one ``replan`` per nominal switch,
from a point on each reached ε-sphere) to time the replans and to check that they reproduce the
full plan. Prints the waypoints, radii and the smallest margin of each condition (5), (14), (15),
(16), (19) per domain; ``--json PATH`` writes the plan document (``waypoints``, ``domains``,
``goal``, ``obstacles``, ``k``, ``conditions``, ``plan_seconds``, ``replan_seconds_median`` and
more), ``--png PATH`` the figure (:func:`srhc_drake.viz.scene_figures.plot_plan`). With ``--rate HZ [--u-max U]``
(or ``controller.rate_hz`` in the scenario) it also prints the sampled-data design
(:func:`srhc_drake.sampled.design.design_for_rate`: buffer, shell, M per domain), its proven
bound on P(collision and every sample covered) — said to be conditional, beside where the
unconditional statement is measured — and the certificate of the design's plan against the real
scene with (19s), the sampled form of (19) (``SampledDesign.certificate``); the JSON adds
``sampled_design`` (with its ``conditions``); exit status 1 when either certificate fails or
the design is not live (docs/sampled_data.md §8).

The per-waypoint margins and the ``conditions`` of the JSON are the certificate of
:func:`srhc_drake.planning.certificate.certify_plan` (through ``srhc_drake.analysis.checks.conditions``; exact ball geometry for (5), (14)–(16); a proven bound
over the whole ε-spheres for (19)), not the planner's own sampled estimate. The command lives in
``analysis/`` because it shows that report; it exits 1 when a condition fails. The check is
:mod:`srhc_drake.analysis.checks.plan_check` (its :class:`~srhc_drake.analysis.checks.plan_check.
PlanResult` holds the document, the printed lines and the verdict); this module parses, prints and
writes.

With ``sensing.radius > 0`` (docs/sensing.md) it prints the plan of the sensing receding horizon
instead (the domains every run of the exact law goes through, certified against every obstacle,
known or not) and the full-knowledge plan's size beside it. With sensing and a rate (``--rate``
or ``controller.rate_hz``, with ``--u-max`` or ``controller.u_max``) it prints the sampled-data
design with sensing (buffers and shell; domains of the sensing receding horizon in the known world
padded by δ + w, inside the sensed balls), its certificate with (19s) and the buffers of every
recovery ball, and the full-knowledge sampled design beside it; the design's horizon is then the
scenario's ``simulation.t_max`` (the time limit ``srhc sensing`` and ``srhc run`` use).
"""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from srhc_drake.analysis.checks.plan_check import (  # noqa: F401  (the names earlier code used)
    CONDS,
    design_lines,
    replay_receding_horizon,
)
from srhc_drake.core.checks import integer
from srhc_drake.core.outputs import FIGURE_SUFFIXES

if TYPE_CHECKING:
    from srhc_drake.analysis.checks.plan_check import PlanResult
    from srhc_drake.sampled.design import SampledDesign

#: output flags checked by srhc_drake.cli.main before planning (--png: a figure format)
OUTPUTS = {"png": ("file", FIGURE_SUFFIXES)}


def parents() -> list[argparse.ArgumentParser]:
    """The shared flags of ``srhc plan`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import RATE, shared

    return [
        shared(
            "json", "png", "seed", *RATE,
            json="write the plan as JSON",
            png="draw the scene and the plan",
            seed=dict(default=None, help="planner seed (default: scenario)"),
        )
    ]  # fmt: skip


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="shipped scenario name (e.g. paper_fig2) or YAML path")


def print_design(design: SampledDesign) -> None:
    """Print the sampled-data design (:func:`~srhc_drake.analysis.checks.plan_check.design_lines`)."""
    print("\n".join(design_lines(design)))


def run(args: argparse.Namespace) -> int:
    from srhc_drake.analysis.checks.plan_check import check_plan, check_sensing_plan
    from srhc_drake.cli.common import settings_from_args
    from srhc_drake.core.outputs import write_text
    from srhc_drake.scenario import load_scenario

    if args.seed is not None:
        integer("--seed", args.seed, minimum=0)
    scenario = load_scenario(args.scenario)
    settings = settings_from_args(args, scenario, sampled_only=True)
    sensing = scenario.sensing.radius > 0
    check = check_sensing_plan if sensing else check_plan
    result = check(scenario, settings, args.seed)
    print(result.text())
    if args.json:
        text = json.dumps(result.to_json(), indent=1, default=float if sensing else None)
        write_text(args.json, text, "--json")
    if args.png:
        _draw(args.png, result)
    return result.exit_status


def _draw(path: str, result: PlanResult) -> None:
    """The figure of ``--png``: with sensing the sensing plan (known and never-sensed obstacles,
    the whole workspace), else the scene and the plan (at a rate: the design's figure)."""
    from srhc_drake.planning.sensing import SensingPlan

    if result.scenario is None or result.plan is None:
        return
    if isinstance(result.plan, SensingPlan):
        from srhc_drake.viz.sensing_figures import plot_sensing_plan

        plot_sensing_plan(result.scenario, result.plan, path)
    else:
        from srhc_drake.viz.scene_figures import plot_plan

        plot_plan(result.scenario, result.plan, path, design=result.design)
