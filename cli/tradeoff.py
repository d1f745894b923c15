"""``srhc tradeoff SCENARIO --q 0,0.1,1,10,100 --runs N``: the energy–time trade-off of the
time-penalised law (:mod:`srhc_drake.analysis.studies.tradeoff`, docs/time_penalty.md).

For each q, N batch runs on the scenario's plan: mean arrival time and mean control energy with
standard errors, the fraction at the goal within ``--t-goal`` seconds, collisions, outer exits and
timeouts (0-collision verdict per q); the paper's law (18) as a reference point. ``--json PATH``
writes the study, ``--png PATH`` the chart. A scene with sensing or a control rate is refused
(the study runs the continuous-time law over the full-knowledge plan). Exit status 0 when every q had no collision and no
outer exit, 1 otherwise, 2 on bad input.
"""

from __future__ import annotations

import json
import math

from srhc_drake.core.errors import EXIT_CERTIFICATION_FAILED, EXIT_OK, InputError
from srhc_drake.core.outputs import save_figure, write_text


def parents() -> list:
    """The shared flags of ``srhc tradeoff`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("runs", "seed", runs="runs per point (default 1000)")]


def configure(parser) -> None:
    from srhc_drake.cli.robot_scope import add_point_robot_argument

    add_point_robot_argument(parser)
    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument(
        "--q",
        default="0,0.1,1,10,100",
        help="time penalties, comma separated (default 0,0.1,1,10,100)",
    )
    parser.add_argument(
        "--controller", choices=("exact", "bounded"), default="exact", help="law (default exact)"
    )
    parser.add_argument("--t-goal", type=float, default=5.0, help="arrival deadline reported [s]")
    parser.add_argument("--no-reference", action="store_true", help="skip the paper-law point")
    parser.add_argument("--json", metavar="PATH", help="write the study as JSON")
    parser.add_argument("--png", metavar="PATH", help="write the chart")


def run(args) -> int:
    from srhc_drake.cli.robot_scope import refuse_vehicle

    refuse_vehicle(args, "tradeoff")
    from srhc_drake.analysis.statistics import json_value as _json
    from srhc_drake.analysis.studies.tradeoff import (
        format_table,
        parse_penalties,
        tradeoff_figure,
        tradeoff_study,
    )
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario.model import load_scenario

    qs = parse_penalties(args.q)
    if args.runs < 1:
        raise InputError("--runs", f"must be positive, got {args.runs}")
    if args.seed < 0:
        raise InputError("--seed", f"must be non-negative, got {args.seed}")
    if not (math.isfinite(args.t_goal) and args.t_goal > 0):
        raise InputError("--t-goal", f"must be a positive number of seconds, got {args.t_goal}")
    from srhc_drake.analysis.studies.tradeoff import check_tradeoff_work

    check_tradeoff_work(qs, args.runs)
    scenario = load_scenario(args.scenario)
    from srhc_drake.planning.sensing import refuse_sensing

    refuse_sensing(scenario, "srhc tradeoff (the continuous-time law over the full plan)")
    if float(scenario.controller.rate_hz or 0) > 0:
        raise InputError(
            "controller.rate_hz",
            "srhc tradeoff runs the continuous-time law; the scenario sets a control rate "
            "(set rate_hz: 0, or study the rate with srhc montecarlo --rate)",
        )
    plan = plan_scenario(scenario)
    study = tradeoff_study(
        scenario, plan, qs, runs=args.runs, seed=args.seed, variant=args.controller,
        reference=not args.no_reference, t_goal=args.t_goal,
    )  # fmt: skip
    print(format_table(study))
    verdict = study["all_zero_collisions"] and study["all_zero_outer_exits"]
    print(
        f"{'0 collisions and 0 outer exits at every q' if verdict else 'COLLISIONS OR OUTER EXITS'}"
        f" ({study['runs']} runs per point, {len(plan.domains)} domains, "
        f"{study['seconds']:.1f} s, seed {args.seed})"
    )
    if args.json:
        write_text(args.json, json.dumps(_json(study), indent=2), "--json")
    if args.png:
        save_figure(tradeoff_figure(study), args.png, "--png")
    return EXIT_OK if verdict else EXIT_CERTIFICATION_FAILED
