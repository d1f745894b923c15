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

import argparse
import json

from srhc_drake.core.outputs import save_figure, write_text


def parents() -> list:
    """The shared flags of ``srhc tradeoff`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("runs", "seed", runs="runs per point (default 1000)")]


def configure(parser: argparse.ArgumentParser) -> None:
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


def run(args: argparse.Namespace) -> int:
    from srhc_drake.cli.robot_scope import refuse_vehicle

    refuse_vehicle(args, "tradeoff")
    from srhc_drake.analysis.studies.tradeoff_run import run_tradeoff
    from srhc_drake.scenario import load_scenario

    result = run_tradeoff(
        load_scenario(args.scenario), args.q, runs=args.runs, seed=args.seed,
        controller=args.controller, t_goal=args.t_goal, reference=not args.no_reference,
    )  # fmt: skip
    print(result.text())
    if args.json:
        write_text(args.json, json.dumps(result.to_json(), indent=2), "--json")
    if args.png:
        save_figure(result.figure(), args.png, "--png")
    return result.exit_status
