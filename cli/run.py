"""``srhc run SCENARIO``: one run of the Drake navigation diagram, with its report and pictures.

Simulates one seeded run of :func:`srhc_drake.diagrams.builder.simulate` (plant, exit-time controller,
receding-horizon planner, Meshcat visualizer) and writes into ``--out DIR``:

``report.json``
    ``reached_goal``, ``collided`` (the logged path left the free space: smallest clearance ≤ 0),
    ``outer_exits``, ``recoveries``, ``switches``, ``arrival_time``, ``control_energy``
    (∫ ½ uᵀ a⁻¹ u dt over the run), ``min_clearance``, ``max_switch_deviation`` (largest
    |‖x_switch − x_i‖ − ε_i|), the Markov string, the simulation figures (simulated and wall
    seconds, real-time factor) and the per-run verdicts of
    ``srhc_drake.planning.verdicts.check_run`` (with sensing per generation); the document is
    :class:`srhc_drake.analysis.studies.run_report.RunReport`'s;
``trajectory.png``
    the paper's Fig. 2 look: contours of V, obstacles, the ε (red) and R (dashed) circles of the
    domains used, waypoints, the noisy trajectory, start and goal;
``replay.html``
    the Meshcat animation as a self-contained page (``Meshcat.StaticHtml()``).

``--rate HZ`` runs the controller at a control rate instead (zero-order hold, the sampled-data
diagram of :mod:`srhc_drake.diagrams.sampled`): with ``--u-max U`` the sampled-data design of
:mod:`srhc_drake.sampled.design` for that rate and bound (buffered plan, bounded law per domain,
recovery shell), without it the scenario's continuous-time law sampled as it is. The report then
adds ``rate_hz``, ``u_max``, ``samples``, ``lost`` (samples beyond the recovery ball),
``max_u`` and, with a design, ``risk_bound`` (the proven per-run collision bound) and the design
(``design``); ``outer_exits`` counts the domains whose outer sphere the logged path crossed and
``recoveries`` the entries of the samples into a recovery shell. The replay shows the sampled states as points. The
scenario's ``controller.rate_hz`` / ``controller.u_max`` are the defaults of the two flags.

With sensing (``sensing.radius > 0``) a run at a rate needs an input bound: the sampled-data
design with sensing (docs/sensing.md, "At a control rate"), whose controller asks the sensing
receding horizon for the next window at every switch sample; the report adds ``sensing`` and the
per-generation verdicts (``sampled=True``).

``--robot unicycle`` puts the ground robot of docs/robots.md in place of the point
(:mod:`srhc_drake.diagrams.robots`): the controller steers its look-ahead point in the world inflated by
ℓ + r_b (``--look-ahead``, ``--body-radius``; ``--v-max``, ``--omega-max`` its limits, which fix
the largest ``--u-max`` and, with ``--rate`` and no ``--u-max``, the design's bound; at a rate
a unicycle without limits needs ``--u-max``, exit 2 otherwise); the replay
draws the body with its heading, the figure shows the inflated world, and the report adds
``robot``, ``body_min_clearance`` (the body's clearance in the original world, on the logged
poses), ``body_collided`` and ``final_pose``.

``--meshcat`` prints the URL of the live Meshcat page (bound to localhost), keeps it updated while
the run goes, and after the run keeps serving it until Ctrl-C, or for ``--wait SECONDS``. Without
``--meshcat`` no server runs during the run: the drawing is recorded by a
:class:`~srhc_drake.viz.meshcat_view.DeferredMeshcat` and replayed into a Meshcat made only to write
``replay.html`` (no INFO line). Exit status 0 when the run reached the goal without a collision and
every per-run verdict holds; 1 otherwise (a time-out, an outer exit, a failed verdict), with a line
on stderr saying why; 2 on bad input. ``--summary`` prints a few lines with the outcome and the paths of the files
(``make demo``). ``--json PATH`` writes the report there too.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.analysis.studies.run_report import RunReport, run_report
from srhc_drake.core.errors import InputError
from srhc_drake.core.outputs import write_text
from srhc_drake.core.variants import CONTROLLERS, check_time_penalty_law
from srhc_drake.diagrams.robots import robot_from_settings
from srhc_drake.scenario.validation import SENSING_NEEDS_U_MAX

if TYPE_CHECKING:
    from srhc_drake.planning.plan import Plan
    from srhc_drake.scenario import Scenario

VARIANTS = CONTROLLERS


def parents() -> list:
    """The shared flags of ``srhc run`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import ROBOT, shared

    return [
        shared(
            "seed", "out", "controller", "M", "time_penalty", "t_max", "rate", "u_max", *ROBOT,
            "json",
            seed="noise seed (default 0)",
            out=dict(default="out/run", metavar=None, help="output directory (default out/run)"),
            controller=dict(choices=VARIANTS, help="controller variant"),
            t_max="time limit [s]",
            rate="control rate [Hz] (zero-order hold)",
            u_max="input bound ‖u‖ ≤ U (with --rate: the design)",
            json=dict(metavar=None, help="also write the report to this path"),
        )
    ]  # fmt: skip


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument(
        "--meshcat",
        action="store_true",
        help="live Meshcat view on localhost (prints its URL); after the run it keeps serving "
        "until Ctrl-C, or for --wait seconds",
    )
    parser.add_argument(
        "--wait",
        type=float,
        default=None,
        metavar="SECONDS",
        help="with --meshcat: keep serving this many seconds after the run, then exit "
        "(default: until Ctrl-C)",
    )
    parser.add_argument("--summary", action="store_true", help="print a short summary")
    parser.add_argument(
        "--progress",
        choices=("auto", "on", "off"),
        default="auto",
        help="progress of simulated time (auto: a bar on a terminal, else a line every 30 s of a long run; on: always a bar)",
    )


def draw_trajectory_png(
    path: str | Path,
    scenario: Scenario,
    result: Any,
    plan: Plan | None = None,
    *,
    known: np.ndarray | None = None,
) -> Path:
    """Fig. 2 of the paper: ``srhc_drake.viz.scene_figures.draw_scene`` (V contours, obstacles, ε and R
    circles, waypoints, the scenario's start, goal) with the noisy trajectory on top, zoomed to the
    run. The domains the run used that the final plan does not show are labelled for why they
    are there: an earlier plan's (sensing: replaced once a new obstacle was sensed), a replan's
    after a recovery (when the run had one), else "domain used". With sensing (``known``: the
    obstacles sensed by the end) the known and the never-sensed obstacles differ and the view is
    the whole workspace."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srhc_drake.viz import scene_figures
    from srhc_drake.viz.scene_figures import draw_scene

    fig, ax = scene_figures.scene_axes(scenario, figsize=(7.4, 7.4), dpi=120)
    draw_scene(ax, scenario, plan, known=known)
    X = result.x
    scene_figures.plot_path(ax, X, color="tab:blue", lw=0.6, label="trajectory (one run)", zorder=4)
    # domains of the Markov string that the plan does not show (an earlier plan, a recovery)
    shown = {(tuple(np.round(d.center, 9)), d.eps, d.R) for d in getattr(plan, "domains", [])}
    th = np.linspace(0.0, 2.0 * np.pi, 181)
    first = True
    recoveries = int(getattr(result, "recoveries", 0) or 0)
    if not shown:
        what = "domain used"
    elif known is not None:
        what = "domain of an earlier plan (before new obstacles were sensed)"
    elif recoveries:
        what = f"domain of a replan after a recovery ({recoveries} in the run)"
    else:
        what = "domain of an earlier plan"
    for c, eps, R in _domains_used(result):
        if (tuple(np.round(c, 9)), eps, R) not in shown and scenario.n == 2:
            ax.plot(c[0] + R * np.cos(th), c[1] + R * np.sin(th), "--", color="0.4", lw=0.7)
            ax.plot(c[0] + eps * np.cos(th), c[1] + eps * np.sin(th), color="m", lw=1.0,
                    label=what if first else None)  # fmt: skip
            first = False
    doms = _domains_used(result)
    n = min(int(scenario.n), 3)
    if known is not None and n == 2:  # the whole workspace: where the unknown obstacles are
        wc = np.asarray(scenario.workspace.center, float)
        scene_figures.set_view(ax, wc[None, :2], [float(scenario.workspace.radius)], pad=0.02)
    else:
        C = np.array([c[:n] for c, _, _ in doms] + [scenario.start_array[:n]] + list(X[:, :n]))
        R = np.array([r for _, _, r in doms] + [0.0] * (1 + len(X)))
        scene_figures.set_view(ax, C, R)
    sensed = "" if known is None else f"\n{int(np.sum(known))} of {len(known)} obstacles sensed"
    ax.set_title(
        f"{scenario.name}: {result.variant} controller, seed {result.seed}, "
        f"{result.markov.termination} at t = {result.sim_time:.2f} s" + sensed,
        fontsize=9,
    )
    scene_figures.finish_legend(ax)
    fig.tight_layout()
    from srhc_drake.core.outputs import save_figure

    path = Path(path)
    save_figure(fig, path, "--out", bbox_inches="tight")
    plt.close(fig)
    return path


def _domains_used(result):
    seen, out = set(), []
    for s in result.markov.segments:
        key = (tuple(np.round(s.center, 12)), s.eps, s.R)
        if key not in seen:
            seen.add(key)
            out.append((np.asarray(s.center), s.eps, s.R))
    return out


def run(args: argparse.Namespace) -> int:
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.scenario import load_scenario

    if args.seed < 0:
        raise InputError("--seed", f"must be non-negative, got {args.seed}")
    if args.M is not None:
        from srhc_drake.core.limits import check_penalty

        check_penalty("--M", args.M)
    if args.t_max is not None and not (math.isfinite(args.t_max) and args.t_max > 0):
        raise InputError("--t-max", f"must be a positive number of seconds, got {args.t_max}")
    if args.wait is not None:
        if not args.meshcat:
            raise InputError("--wait", "keeps the live Meshcat view: use it with --meshcat")
        if not (math.isfinite(args.wait) and 0 <= args.wait <= 86400):
            raise InputError("--wait", f"must be between 0 and 86400 seconds, got {args.wait}")
    from srhc_drake.cli.common import settings_from_args

    world = load_scenario(args.scenario)
    settings = settings_from_args(args, world)
    world = settings.apply(world)
    robot = robot_from_settings(world, settings)
    scenario = robot.world
    rate, u_max = settings.rate_hz, settings.u_max
    if u_max is not None and rate is None:
        raise InputError("--u-max", "an input bound needs a control rate (--rate)")
    if rate is not None:
        if scenario.sensing.radius > 0:  # the sampled-data design with sensing (docs/sensing.md)
            if u_max is None:
                raise InputError("--u-max", SENSING_NEEDS_U_MAX)
            if args.robot != "point":
                raise InputError(
                    "--robot", "sensing at a control rate is offered for the point robot only"
                )
        return _run_sampled(args, robot, rate, robot.input_bound(u_max))
    # a vehicle that lags the exact law flies the bounded one (docs/robots.md, "Vehicles that lag")
    variant = scenario.check_controller(args.controller or robot.default_controller)
    check_time_penalty_law(variant, scenario.controller.time_penalty, "--time-penalty")
    out = Path(args.out)
    nav, result, build_seconds, meshcat = _build_and_simulate(
        args, scenario, build_navigation_diagram, simulate,
        controller=variant, M=args.M, plant=robot.plant(), body=robot.body,
        u_max=robot.law_bound(variant), plan=robot.plan_source(),
    )  # fmt: skip
    report = run_report(
        result, scenario, nav, build_seconds=build_seconds, vehicle=robot.report(result)
    )
    return _write_outputs(args, out, report, scenario, result, nav, meshcat)


def _build_and_simulate(args, scenario, build, simulate, **build_args):
    """Build the run's diagram, ``build(scenario, meshcat=…, **build_args)`` (Meshcat from
    ``--meshcat``), and simulate it once with ``simulate`` (``--seed``, ``--t-max``,
    ``--progress``, recorded for the replay). Returns ``(diagram, result, build seconds,
    meshcat)``."""
    meshcat = _meshcat(args)
    t0 = time.perf_counter()
    nav = build(scenario, meshcat=meshcat, **build_args)
    build_seconds = time.perf_counter() - t0
    progress = {"on": "bar", "auto": True}.get(args.progress, False)
    result = simulate(
        scenario, args.seed, nav=nav, t_max=args.t_max, progress=progress, record=True
    )
    return nav, result, build_seconds, meshcat


def _run_sampled(args, robot, rate: float, u_max: float | None) -> int:
    """``srhc run --rate``: one run of the sampled-data diagram (module docstring)."""
    from srhc_drake.diagrams.sampled import build_sampled_diagram, simulate_sampled

    scenario = robot.world
    if u_max is not None and args.controller not in (None, "bounded"):
        raise InputError("--controller", "with --u-max the controller is the sampled design's")
    out = Path(args.out)
    nav, result, build_seconds, meshcat = _build_and_simulate(
        args, scenario, build_sampled_diagram, simulate_sampled,
        rate_hz=rate, u_max=u_max, controller=None if u_max is not None else args.controller,
        M=args.M, plant=robot.plant(), body=robot.body,
    )  # fmt: skip
    report = run_report(
        result, scenario, nav, build_seconds=build_seconds, vehicle=robot.report(result),
        rate_hz=rate,
    )  # fmt: skip
    return _write_outputs(args, out, report, scenario, result, nav, meshcat)


def _write_outputs(args, out, report: RunReport, scenario, result, nav, meshcat) -> int:
    """Write a run's ``trajectory.png``, ``replay.html`` and ``report.json`` under ``out`` (made
    only now, so that a refused run leaves nothing behind) and ``--json``; print ``--summary``;
    then :func:`_finish` (the exit status)."""
    out.mkdir(parents=True, exist_ok=True)
    png = draw_trajectory_png(
        out / "trajectory.png", scenario, result, report.plan, known=_known(nav)
    )
    html = nav.visualizer.save_html(out / "replay.html")
    report_path = out / "report.json"
    report.set_files(report=str(report_path), trajectory=str(png), replay=str(html))
    text = json.dumps(report.to_json(), indent=2, allow_nan=False)
    write_text(report_path, text + "\n", "--out")
    if args.json:
        write_text(args.json, text + "\n", "--json")
    if args.summary:
        print(report.text())
    return _finish(args, report, meshcat)


def _known(nav):
    """With sensing, the obstacles the run's planner knew at its end (``Sensing.known``), else
    None."""
    for part in ("planner", "controller"):
        rh = getattr(getattr(getattr(nav, part, None), "source", None), "rh", None)
        sensing = getattr(rh, "sensing", None)
        if getattr(rh, "generations", None) is not None and sensing is not None:
            return np.asarray(sensing.known, bool).copy()
    return None


def _meshcat(args):
    """The live Meshcat (``--meshcat``: localhost, its URL printed), else a
    :class:`~srhc_drake.viz.meshcat_view.DeferredMeshcat` that starts no server while the run goes
    and renders the HTML replay at the end."""
    from srhc_drake.viz.meshcat_view import DeferredMeshcat, quiet_meshcat

    if not args.meshcat:
        return DeferredMeshcat()
    meshcat = quiet_meshcat()
    print(f"Meshcat: {meshcat.web_url()} (live view of the run)", flush=True)
    return meshcat


def _finish(args, report: RunReport, meshcat) -> int:
    """Say why a run failed (exit status 1), then keep the live Meshcat serving if asked."""
    status, why = report.exit_status, "; ".join(report.verdict.reasons)
    if status:
        print(
            f"srhc run: certification failed: {why} (report: {report.doc['files']['report']})",
            file=sys.stderr,
        )
    if args.meshcat:
        url = meshcat.web_url()
        try:
            if args.wait is None:
                print(f"Meshcat keeps serving the run at {url}; press Ctrl-C to stop.", flush=True)
                while True:
                    time.sleep(3600)
            elif args.wait > 0:
                print(
                    f"Meshcat keeps serving the run at {url} for {args.wait:g} s (--wait).",
                    flush=True,
                )
                time.sleep(args.wait)
        except KeyboardInterrupt:
            print("Meshcat stopped.", flush=True)
    return status
