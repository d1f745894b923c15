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
``--json PATH`` writes the table and every detail. The result is
:func:`srhc_drake.analysis.baselines.comparison.baselines_study`'s.
"""

from __future__ import annotations

import argparse
import json


def parents() -> list[argparse.ArgumentParser]:
    """The shared flags of ``srhc baselines`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("runs", "seed", "json", runs="runs per controller (1000)",
                   json="write the comparison as JSON")]  # fmt: skip


def configure(parser: argparse.ArgumentParser) -> None:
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


def run(args: argparse.Namespace) -> int:
    from srhc_drake.analysis.baselines.comparison import baselines_study
    from srhc_drake.core.outputs import write_text
    from srhc_drake.scenario import load_scenario

    result = baselines_study(
        load_scenario(args.scenario), runs=args.runs, seed=args.seed,
        controller=args.controller, gain=args.gain, speed=args.speed, dt=args.dt,
        compensate_drift=args.compensate_drift, milp_waypoints=args.milp_waypoints,
    )  # fmt: skip
    print(result.text())
    if args.json:
        write_text(args.json, json.dumps(result.to_json(), indent=2), "--json")
    return result.exit_status
