"""``srhc baselines SCENARIO``: what the exit-time controller buys, against the baselines (issue 6).

Plans the scenario (:func:`srhc_drake.planning.plan_selection.plan_scenario`, the scenario's seed) and runs
``--runs`` runs of each controller with the noise keyed by ``--seed`` (run i = path i of the
batch engine's stream), by :func:`srhc_drake.analysis.baselines.tracking.compare_on_scenario`:

* the exit-time controller (the scenario's variant, batch engine);
* the deterministic tracking baseline: the same reference path, u = ẋ_ref + K (x_ref − x)
  (``--gain`` K, ``--speed`` v, step ``--dt``; ``--compensate-drift`` adds −b(x));
* the chance-constrained MILP of [6] (``--milp-waypoints``, 0 to skip; 2-D only) executed open
  loop over its horizon.

Prints the table: collisions, collision rate with its Clopper–Pearson 95 % interval, arrival rate,
arrival time (mean ± SE, quantiles) and control energy ∫ ½ uᵀ a⁻¹ u dt of the arrived runs.
``--json PATH`` writes the table and every detail.
"""

from __future__ import annotations

import json

from srhc_drake.core.checks import integer


def parents() -> list:
    """The shared flags of ``srhc baselines`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("runs", "seed", "json", runs="runs per controller (1000)",
                   json="write the comparison as JSON")]  # fmt: skip


def configure(parser) -> None:
    from srhc_drake.analysis.baselines.tracking import DEFAULT_DT, DEFAULT_GAIN, DEFAULT_SPEED

    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument("--controller", default=None, help="exit-time variant (scenario's)")
    parser.add_argument("--gain", type=float, default=DEFAULT_GAIN, help="tracking gain K [1/s]")
    parser.add_argument("--speed", type=float, default=DEFAULT_SPEED, help="reference speed v")
    parser.add_argument("--dt", type=float, default=DEFAULT_DT, help="tracking step h [s]")
    parser.add_argument(
        "--compensate-drift", action="store_true", help="tracking law also cancels b(x)"
    )
    parser.add_argument(
        "--milp-waypoints", type=int, default=8, help="MILP waypoints (0: no MILP; default 8)"
    )


def run(args) -> int:
    from srhc_drake.analysis.baselines.tracking import compare_on_scenario, format_comparison
    from srhc_drake.analysis.studies.montecarlo import _json
    from srhc_drake.scenario.model import load_scenario

    integer("--runs", args.runs)
    integer("--seed", args.seed, minimum=0)
    integer("--milp-waypoints", args.milp_waypoints, minimum=0)
    from srhc_drake.core import limits as L

    # the MILP has O(waypoints × obstacles) binaries; beyond 64 waypoints no solver finishes
    L.check_int("--milp-waypoints", args.milp_waypoints, 0, 64, "MILP size")
    L.check_memory(
        "--runs", L.STUDY_BYTES_PER_RUN * 4 * args.runs,
        f"{args.runs} runs of each controller",
    )  # fmt: skip
    for flag, v in (("--dt", args.dt), ("--gain", args.gain), ("--speed", args.speed)):
        L.check_float(flag, v, 1e-6, 1e6, "docs/limits.md")
    sc = load_scenario(args.scenario)
    from srhc_drake.planning.sensing import refuse_sensing

    refuse_sensing(sc, "srhc baselines")
    result = compare_on_scenario(
        sc,
        runs=args.runs,
        seed=args.seed,
        variant=args.controller,
        speed=args.speed,
        gain=args.gain,
        dt=args.dt,
        compensate_drift=args.compensate_drift,
        milp_waypoints=args.milp_waypoints or None,
    )
    print(format_comparison(result))
    milp = result["details"].get("milp", {})
    if "skipped" in milp or "error" in milp:
        print(f"MILP [6]: {milp.get('skipped') or milp.get('error')}")
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(_json(result), indent=2), "--json")
    return 0
