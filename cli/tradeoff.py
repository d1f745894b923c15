"""``srhc tradeoff SCENARIO --q 0,0.1,1,10,100 --runs N``: the energy–time trade-off of the
time-penalised law (:mod:`srhc_drake.analysis.studies.tradeoff`, docs/time_penalty.md).

For each q, N batch runs on the scenario's plan: mean arrival time and mean control energy with
standard errors, the fraction at the goal within ``--t-goal`` seconds, collisions, outer exits and
timeouts (0-collision verdict per q); the paper's law (18) as a reference point. ``--json PATH``
writes the study, ``--png PATH`` the chart. A scene with sensing or a control rate is refused
(the study runs the continuous-time law over the full-knowledge plan). Exit status 0 when every q had no collision and no
outer exit, 1 otherwise, 2 on bad input.

``--robot module:factory`` flies a user's plant instead (docs/robots.md §3): ``--runs`` Drake runs
per q of the navigation diagram with that plant
(:func:`srhc_drake.analysis.studies.user_vehicle.vehicle_tradeoff_study`; at most
``MAX_VEHICLE_RUNS`` in all); with ``--controller bounded`` an outer exit is the law's recovery,
counted but not a failure.
"""

from __future__ import annotations

import json
import math

from srhc_drake.core.errors import STATUS_CERTIFICATION_FAILED, STATUS_OK, InputError
from srhc_drake.core.outputs import save_figure, write_text


def parents() -> list:
    """The shared flags of ``srhc tradeoff`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("runs", "seed", runs="runs per point (default 1000)")]


def configure(parser) -> None:
    from srhc_drake.cli.robot_scope import add_vehicle_argument

    add_vehicle_argument(parser)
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
    from srhc_drake.cli.robot_scope import vehicle_factory

    factory = vehicle_factory(args, "tradeoff")
    from srhc_drake.analysis.statistics import json_value as _json
    from srhc_drake.analysis.studies.tradeoff import (
        format_table,
        parse_penalties,
        tradeoff_figure,
        tradeoff_study,
    )
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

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
    if factory is not None:
        from srhc_drake.analysis.studies.user_vehicle import vehicle_tradeoff_study

        study = vehicle_tradeoff_study(
            scenario, factory, qs, runs=args.runs, seed=args.seed, variant=args.controller,
            reference=not args.no_reference, t_goal=args.t_goal,
        )  # fmt: skip
    else:
        plan = plan_scenario(scenario)
        study = tradeoff_study(
            scenario, plan, qs, runs=args.runs, seed=args.seed, variant=args.controller,
            reference=not args.no_reference, t_goal=args.t_goal,
        )  # fmt: skip
    print(format_table(study))
    if study.get("reference_skipped"):
        print(f"paper law (18) not run with this vehicle: {study['reference_skipped']}")
    recovered = study.get("outer_exits_are_recoveries", False) and study["all_zero_collisions"]
    verdict = study["all_zero_collisions"] and (study["all_zero_outer_exits"] or recovered)
    if not verdict:
        said = "COLLISIONS OR OUTER EXITS"
    elif study["all_zero_outer_exits"]:
        said = "0 collisions and 0 outer exits at every q"
    else:
        n_rec = sum(p["outer_exits"] for p in study["points"])
        said = f"0 collisions at every q ({n_rec} outer exits, recovered by the bounded law)"
    who = f"Drake runs of {study['robot']}" if "robot" in study else "runs"
    print(
        f"{said} ({study['runs']} {who} per point, {study['domains']} domains, "
        f"{study['seconds']:.1f} s, seed {args.seed})"
    )
    if args.json:
        write_text(args.json, json.dumps(_json(study), indent=2), "--json")
    if args.png:
        save_figure(tradeoff_figure(study), args.png, "--png")
    return STATUS_OK if verdict else STATUS_CERTIFICATION_FAILED
