"""``srhc montecarlo SCENARIO``: Monte Carlo certification of a scenario (issue 5).

Plans the scenario (:func:`srhc_drake.planning.plan_selection.plan_scenario` with the scenario's seed), checks the
plan's conditions (:func:`srhc_drake.analysis.checks.conditions.analyze_plan`), then runs ``--runs`` runs per
controller variant (:func:`srhc_drake.analysis.studies.montecarlo.run_study`) with the batch engine or the Drake
diagram, and prints the headline table (success probability with its Clopper–Pearson interval,
collisions, outer exits, time-outs, arrival time and energy ± SE, energy over Fleming's I, the
number of runs whose per-run verdicts all hold), the per-domain tables with ``--domains``, the
paper-vs-exact difference and, with ``bounded``, the sweep over ``--M``. ``--json PATH`` writes
everything; ``--png DIR`` the figures of :mod:`srhc_drake.analysis.figures`. ``--seed`` keys the noise: run
``i`` of the batch engine is path ``i`` of the stream ``seed``; Drake run ``i`` uses ``seed + i``.

``--out DIR`` streams each variant's runs to ``DIR/<variant>`` in chunks of ``--chunk`` runs as
they finish (atomic files, a manifest of the study; :mod:`srhc_drake.analysis.studies.durable`): a killed study
loses at most the chunks in flight and ``--resume`` continues it, with statistics equal bit for
bit to an uninterrupted run (the chunk size and the number of workers do not matter).
``--scheduler ADDRESS`` runs the chunks on a Dask distributed cluster (``local``: a local cluster,
one worker process per core); ``--workers N`` a local cluster of N processes. ``--plan PLAN.json``
uses a given plan (``srhc plan --json``, or hand-written ``{"domains": [{center, R, eps}, ...]}``)
instead of planning.

``--rate HZ [--u-max U] [--t-max T] [--risk P]`` (or ``controller.rate_hz`` / ``u_max`` in the
scenario) runs the sampled-data study instead (:func:`srhc_drake.analysis.studies.sampled.rate_study`): the
design for that rate (docs/sampled_data.md), its runs and the naive reference in the batch
engine's sampled mode, and the continuous exact law; the JSON adds ``rate_hz``, ``u_max``,
``collisions``, ``collision_ci``, ``outer_exits``, ``recoveries``, ``risk_bound`` and, because
``risk_bound`` alone only bounds P(collision and every sample covered), ``risk_statement``
(:func:`srhc_drake.analysis.studies.sampled.risk_statement`: the uncovered runs with their Clopper–Pearson
interval and the total, the ledger's unconditional bound with its upper confidence limit, the
stated upper limit on P(collision)); ``certificate`` (the design's plan with (19s)) and the
per-run checks of every sampled run (``sampled.verdicts``). Exit status 1 when the design had a
collision or its certificate fails.

``--table PATH`` writes the per-run table of the study (one row per run: variant, run index,
seed, termination, arrival, energy, collided, domains passed, recoveries, outer exits; CSV or
Parquet by the extension, :mod:`srhc_drake.analysis.studies.run_table`): every variant of the
point robot's study, the design and the naive law at a rate, and a vehicle's runs beside the
point robot's (``variant`` names the group).

The command parses its flags, resolves the control settings once
(:class:`srhc_drake.scenario.settings.ControlSettings`; a flag that does not act in the chosen mode
is refused: ``--u-max``, ``--t-max``, ``--risk`` without a rate, a robot option of another robot),
calls :func:`srhc_drake.analysis.studies.certification.certify` and prints what it returns. Exit
status (one rule for every study, :mod:`srhc_drake.analysis.studies.verdict`): 1 when any judged
run collides, fails a per-run verdict, times out, or leaves through an outer sphere where (7)
promises inner exits (the continuous-time unbounded laws; the bounded law's and a design's outer
exits are recoveries), or a certificate fails; 0 otherwise; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json

from srhc_drake.cli.common import RATE, ROBOT, shared

#: output flags checked by srhc_drake.cli.main before the study (--png is a directory of figures)
OUTPUTS = {"png": ("dir", None), "table": ("file", (".csv", ".parquet"))}


def parents() -> list:
    """The shared flags of ``srhc montecarlo`` (:func:`srhc_drake.cli.common.shared`)."""
    return [
        shared(
            "runs", "seed", "time_penalty", "json", "png", "out", *RATE, *ROBOT,
            runs="runs per variant (default 1000)",
            seed="seed of the noise (default 0)",
            time_penalty="running cost q ≥ 0 per second of the time-penalised law (default: the "
            "scenario's); the paper's law has none and is left out of 'all'",
            json="write the results as JSON",
            png=dict(metavar="DIR", help="write the figures into DIR"),
            out="stream the runs to DIR in chunks as they finish (durable; see --resume)",
        )
    ]  # fmt: skip


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument(
        "--engine",
        choices=("batch", "drake"),
        default="batch",
        help="batch: the compiled batch engine (fast, for statistics); drake: one Drake "
        "diagram run per sample, event-exact and slow (default batch)",
    )
    parser.add_argument(
        "--controller",
        default=None,
        help="exact | paper | bounded | numerical | all, or a comma list "
        "(default: the scenario's variant)",
    )
    parser.add_argument(
        "--M",
        default=None,
        help="penalty of the bounded variant; a comma list sweeps it (default: the scenario's M)",
    )
    parser.add_argument("--chunk", type=int, default=2000, help="paths per batch-engine call")
    parser.add_argument("--domains", action="store_true", help="print the per-domain tables")
    parser.add_argument("--no-verdicts", action="store_true", help="skip the per-run checks")
    parser.add_argument(
        "--quiet",
        action="store_true",
        help="no progress (a bar on a terminal, else a line every 30 s of a long study)",
    )
    parser.add_argument(
        "--plan", metavar="PLAN.json", help="use this plan (srhc plan --json, or hand-written)"
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue the interrupted study in --out DIR"
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the chunks on Dask distributed: a scheduler address (tcp://host:8786) or "
        "'local' (a local cluster, one worker process per core)",
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="local Dask cluster of N worker processes"
    )
    parser.add_argument(
        "--table", metavar="PATH",
        help="write one row per run (seed, arrival, energy, collided, domains passed, "
        "recoveries, termination) as CSV or Parquet, by the extension (.csv, .parquet)",
    )  # fmt: skip
    parser.add_argument(
        "--batch-runs", type=int, default=None, metavar="N",
        help="--robot unicycle --engine drake: batch paths the Drake runs are compared with "
        "(default 10 × --runs, at most 10⁴)",
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from srhc_drake.analysis.studies.certification import MonteCarloOptions, certify
    from srhc_drake.cli.common import settings_from_args
    from srhc_drake.core.errors import InputError
    from srhc_drake.core.outputs import write_text
    from srhc_drake.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    settings = settings_from_args(args, scenario, sampled_only=args.robot == "point")
    if args.table:  # refused before the study runs, not after
        from pathlib import Path

        from srhc_drake.analysis.studies.run_table import TABLE_SUFFIXES

        if Path(args.table).suffix.lower() not in TABLE_SUFFIXES:
            raise InputError("--table", f"the table is .csv or .parquet, got {args.table!r}")
    options = MonteCarloOptions(
        runs=args.runs, seed=args.seed, engine=args.engine, controller=args.controller,
        M=args.M, chunk=args.chunk, progress=not args.quiet, verdicts=not args.no_verdicts,
        domains=args.domains, plan=args.plan, out=args.out, resume=args.resume,
        scheduler=args.scheduler, workers=args.workers, batch_runs=args.batch_runs, png=args.png,
    )  # fmt: skip
    result = certify(scenario, settings, options)
    print(result.text())
    if args.json:
        doc = result.to_json()
        write_text(args.json, json.dumps(doc, indent=2 if settings.robot != "point" else 1,
                                         allow_nan=settings.robot == "point") + "\n", "--json")  # fmt: skip
        print(f"wrote {args.json}")
    if args.table:
        from srhc_drake.analysis.studies.run_table import write_table

        write_table(args.table, result.table())
        print(f"wrote {args.table}")
    return result.exit_status
