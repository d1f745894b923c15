"""``srhc sensing SCENARIO``: Monte Carlo study of a scene with sensing (unknown obstacles).

Runs :func:`srhc_drake.analysis.studies.sensing.sensing_study`: the domains of the sensing receding horizon
(replayed switches, certified against every obstacle), ``--runs`` batch runs of the exact law over
them beside the full-knowledge plan of the same scene (same seed), and ``--drake-runs`` runs of the
Drake diagram that replans live. ``--json PATH`` writes the whole result. Exit status 0 when the
sensing plan is certified and no batch or Drake run collides, times out or leaves through an outer
sphere, 1 otherwise, 2 on bad input (:mod:`srhc_drake.analysis.studies.sensing_result`).

A scene with ``controller.rate_hz`` (and ``controller.u_max``) runs the study at that rate
instead (:func:`srhc_drake.analysis.studies.sensing_rate.sampled_sensing_study`: the sampled-data design with
sensing, the batch engine's sampled mode beside the full-knowledge sampled design, the Drake
sampled-data diagram replanning at switch samples, the risk statement of docs/sampled_data.md).
There an outer sphere crossed is a recovery, not a failure: exit status 0 when the plan is
certified (with (19s) and the buffers) and no batch or Drake run collides or times out.
"""

from __future__ import annotations

import argparse
import json

from srhc_drake.core.errors import InputError
from srhc_drake.core.outputs import FIGURE_SUFFIXES

#: output flags checked by srhc_drake.cli.main before the study (--png: a figure format)
OUTPUTS = {"png": ("file", FIGURE_SUFFIXES)}


def parents() -> list:
    """The shared flags of ``srhc sensing`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("runs", "seed", "json", runs=dict(default=10_000, help="batch runs (default 10000)"),
                   json="write the study as JSON")]  # fmt: skip


def configure(parser: argparse.ArgumentParser) -> None:
    from srhc_drake.cli.robot_scope import add_point_robot_argument

    add_point_robot_argument(parser)
    parser.add_argument("scenario", help="shipped scenario name or YAML path (with sensing)")
    parser.add_argument("--drake-runs", type=int, default=0, help="Drake runs (default 0)")
    parser.add_argument(
        "--png",
        metavar="PATH",
        help="draw the sensing plan: its domains, known and never-sensed obstacles",
    )


def run(args: argparse.Namespace) -> int:
    from srhc_drake.cli.robot_scope import refuse_vehicle

    refuse_vehicle(args, "sensing")
    from srhc_drake.analysis.studies.sensing_result import sensing_certification
    from srhc_drake.scenario import load_scenario

    if args.runs < 1:
        raise InputError("--runs", f"must be at least 1, got {args.runs}")
    if args.drake_runs < 0:
        raise InputError("--drake-runs", f"must be non-negative, got {args.drake_runs}")
    from srhc_drake.core import limits as L

    L.check_memory(
        "--runs", L.STUDY_BYTES_PER_RUN * 2 * args.runs, f"{args.runs} runs (two studies)"
    )
    if args.seed + args.drake_runs > L.MAX_SEED:
        raise InputError(
            "--drake-runs", f"Drake run i uses seed + i, which must stay ≤ {L.MAX_SEED}"
        )
    if args.seed < 0:
        raise InputError("--seed", f"must be non-negative, got {args.seed}")
    sc = load_scenario(args.scenario)
    if not sc.sensing.radius > 0:
        raise InputError("sensing.radius", "the scenario has no sensing (radius 0: all known)")
    result = sensing_certification(sc, runs=args.runs, drake_runs=args.drake_runs, seed=args.seed)
    print(result.text())
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(result.to_json(), indent=2, default=float), "--json")
    if args.png:
        _figure(args.png, sc, result.doc, result.sampled)
    return result.exit_status


def _figure(path, sc, out: dict, sampled: bool) -> None:
    """``--png``: the sensing plan (:func:`srhc_drake.viz.sensing_figures.plot_sensing_plan`;
    at a rate the design's) with the batch's outcome in the title."""
    import matplotlib.pyplot as plt

    from srhc_drake.viz.sensing_figures import plot_sensing_plan

    if sampled:
        from srhc_drake.sampled.design import design_for_rate

        sp = design_for_rate(sc, sc.controller.rate_hz, sc.controller.u_max).sensing_plan
    else:
        from srhc_drake.planning.sensing import plan_with_sensing

        sp = plan_with_sensing(sc)
    fig = plot_sensing_plan(sc, sp)
    b = out.get("sensing_batch") or {}
    coll = b.get("collisions")
    if coll is not None:
        k = coll["count"] if isinstance(coll, dict) else coll
        ax = fig.axes[0]
        ax.set_title(ax.get_title() + f"\n{b.get('runs')} batch runs: {k} collisions", fontsize=9)
    from srhc_drake.core.outputs import save_figure

    save_figure(fig, path, "--png", dpi=130, bbox_inches="tight")
    plt.close(fig)
