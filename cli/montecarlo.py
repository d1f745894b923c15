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

Exit status 0 when the plan's conditions all hold and every variant with unbounded inputs (exact,
paper, numerical) had no collision, no outer exit and all verdicts holding, 1 otherwise, 2 on bad
input.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from srhc_drake.core import variants
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.variants import check_time_penalty_law

CONTROLLERS = (*variants.CONTROLLERS, "all")

#: output flags checked by srhc_drake.cli.main before the study (--png is a directory of figures)
OUTPUTS = {"png": ("dir", None)}


def configure(parser) -> None:
    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument("--runs", type=int, default=1000, help="runs per variant (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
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
    parser.add_argument(
        "--time-penalty",
        type=float,
        default=None,
        metavar="Q",
        help="running cost q ≥ 0 per second of the time-penalised law (default: the scenario's); "
        "the paper's law has none and is left out of 'all'",
    )
    parser.add_argument("--chunk", type=int, default=2000, help="paths per batch-engine call")
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON")
    parser.add_argument("--png", metavar="DIR", help="write the figures into DIR")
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
        "--out",
        metavar="DIR",
        help="stream the runs to DIR in chunks as they finish (durable; see --resume)",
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
    add_rate_arguments(parser)
    from srhc_drake.diagrams.robots import add_robot_arguments

    add_robot_arguments(parser)
    parser.add_argument(
        "--batch-runs", type=int, default=None, metavar="N",
        help="--robot unicycle --engine drake: batch paths the Drake runs are compared with "
        "(default 10 × --runs, at most 10⁴)",
    )  # fmt: skip


def add_rate_arguments(parser, *, rates: bool = False) -> None:
    """``--rate`` (or ``--rates``), ``--u-max``, ``--t-max``, ``--risk`` of the sampled-data mode."""
    if rates:
        parser.add_argument("--rates", default="20,50,100,200,500,1000",
                            help="comma list of control rates [Hz]")  # fmt: skip
    else:
        parser.add_argument(
            "--rate", type=float, default=None,
            help="control rate [Hz]: sampled-data execution (default: controller.rate_hz; "
            "absent = continuous time)",
        )  # fmt: skip
    if rates:
        parser.add_argument("--u-max", default=None,
                            help="input bound, or one per rate as a comma list (default: "
                            "controller.u_max, else 10)")  # fmt: skip
    else:
        parser.add_argument("--u-max", type=float, default=None,
                            help="input bound (default: controller.u_max, else 10)")  # fmt: skip
    parser.add_argument("--t-max", type=float, default=20.0,
                        help="time limit of a sampled run [s] (the bound's horizon; default 20)")  # fmt: skip
    parser.add_argument("--risk", type=float, default=1e-3,
                        help="per-run risk the design aims at (default 1e-3)")  # fmt: skip


def rate_settings(args, scenario) -> tuple[float | None, float]:
    """(rate or None, u_max) from the flags, else the scenario's controller.rate_hz / u_max."""
    rate = getattr(args, "rate", None)
    if rate is None and float(scenario.controller.rate_hz or 0) > 0:
        rate = float(scenario.controller.rate_hz)
    u_max = args.u_max
    if u_max is None:
        u_max = float(scenario.controller.u_max or 0) or 10.0
    for name, v in (("--rate", rate), ("--u-max", u_max), ("--t-max", args.t_max),
                    ("--risk", args.risk)):  # fmt: skip
        if v is not None and not (math.isfinite(v) and v > 0):
            raise InputError(name, f"must be a positive number, got {v}")
    return rate, float(u_max)


def _run_sampled(args, scenario, rate, u_max) -> int:
    """``--rate``: the sampled-data study (srhc_drake.analysis.studies.sampled.rate_study)."""
    from srhc_drake.analysis.studies.sampled import rate_study

    doc = rate_study(scenario, rate, u_max, runs=args.runs, seed=args.seed, t_max=args.t_max,
                     risk=args.risk)  # fmt: skip
    s, d = doc["sampled"], doc["design"]
    print(
        f"scenario {scenario.name} at {rate:g} Hz, u_max = {u_max:g}: {len(d['domains'])} domains, "
        f"buffer {d['buffer']:.3f}, shell {d['shell']:.3f}, proven bound {d['risk_bound']:.3g} "
        f"per run ({d['periods']} periods × {d['step_risk']:.3g})"
        + ("" if d["feasible"] else f" — the target {d['risk_target']:g} does not fit")
    )
    rows = [("design", s)] + ([("naive", doc["naive"])] if "naive" in doc else [])
    print(f"{'':8} {'runs':>6} {'collisions':>10} {'CP upper':>9} {'outer':>7} {'recov.':>7} "
          f"{'lost':>6} {'uncov.':>6} {'arrival [s]':>14} {'energy':>14} {'max |u|':>9}")  # fmt: skip
    for name, r in rows:
        print(
            f"{name:8} {r['runs']:>6} {r['collisions']:>10} {r['collision_upper95']:>9.2g} "
            f"{r['outer_exits']['p']:>7.3f} {r['recoveries']['p']:>7.3f} {r['lost']['p']:>6.3f} "
            f"{r['uncovered']['p']:>6.3f} {r['arrival_time']['mean']:>8.3f} ± {r['arrival_time']['se']:.3f} "
            f"{r['energy']['mean']:>8.3f} ± {r['energy']['se']:.3f} {r['u_peak']:>9.3g}"
        )
    ce = doc["continuous_exact"]
    print(f"continuous exact law: arrival {ce['arrival_time']['mean']:.3f} ± "
          f"{ce['arrival_time']['se']:.3f} s, energy {ce['energy']['mean']:.3f}")  # fmt: skip
    from srhc_drake.analysis.studies.sampled import risk_lines

    for line in risk_lines(s["risk_statement"]):
        print(line)
    c19 = doc["certificate"]["conditions"].get("(19s)", {})
    v = s["verdicts"]
    print(
        f"certificate of the design's plan: {'holds' if doc['certificate']['holds'] else 'FAILS'} "
        f"((19s) margin {c19.get('margin')}); per-run checks (sampled): {v['all_hold']}/{v['runs']} "
        "runs pass all" + "".join(f", {k} fails in {m}" for k, m in v["fails"].items() if m)
    )
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(doc, indent=1), "--json")
        print(f"wrote {args.json}")
    return 0 if s["collisions"] == 0 and doc["certificate"]["holds"] else 1


def _controllers(text, scenario) -> list[str]:
    from srhc_drake.analysis.studies.montecarlo import variants_for

    if text is None:
        return [scenario.check_controller(None)]
    names = [t.strip() for t in str(text).split(",") if t.strip()]
    if not names:
        raise InputError("--controller", "needs a variant name")
    out = []
    for name in names:
        if name not in CONTROLLERS:
            raise InputError("--controller", f"unknown variant {name!r}; use one of {CONTROLLERS}")
        vs = variants_for(scenario) if name == "all" else [scenario.check_controller(name)]
        out += [v for v in vs if v not in out]
    return out


def _penalties(text, scenario) -> list[float]:
    if text is None:
        return [float(scenario.controller.M)]
    out = []
    for t in str(text).split(","):
        try:
            m = float(t)
        except ValueError:
            raise InputError("--M", f"must be numbers separated by commas, got {text!r}") from None
        if not (math.isfinite(m) and m > 0):
            raise InputError("--M", f"penalties must be positive, got {m}")
        if m > 700:
            raise InputError("--M", f"penalties must be at most 700 (e^(−M) underflows), got {m:g}")
        out.append(m)
    if len(out) > 100:
        raise InputError("--M", f"at most 100 penalties in a sweep, got {len(out)}")
    return out


def _open_out(args, scenario, plan, variants, Ms):
    """Create (or, with --resume, check) the manifest of the whole study in --out DIR; the
    returned store holds the directory's lock until it is closed."""
    from srhc_drake.analysis.studies import chunk_store as cs

    return cs.ChunkStore(
        args.out,
        {
            "format": cs.FORMAT,
            "scenario": scenario.name,
            "scenario_hash": cs.scenario_hash(scenario),
            "plan_hash": cs.plan_hash(plan),
            "controllers": variants,
            "M": Ms if "bounded" in variants else None,
            "seed": args.seed,
            "runs": args.runs,
            "engine": args.engine,
            "verdicts": not args.no_verdicts,
        },
        resume=args.resume,
    )


def _durable(args, scenario, plan, variants, Ms, kw):
    """The studies through srhc_drake.analysis.studies.durable: chunks streamed to ``--out DIR/<variant>`` (with
    ``--resume``), on a Dask cluster with ``--scheduler`` / ``--workers``."""
    from srhc_drake.analysis.studies import chunk_store as cs
    from srhc_drake.analysis.studies import durable as st
    from srhc_drake.analysis.studies import executors

    jobs = [("bounded", m) for m in Ms] if "bounded" in variants else []
    jobs = [(v, None) for v in variants if v != "bounded"] + jobs
    jobs.sort(key=lambda j: variants.index(j[0]))
    out = Path(args.out) if args.out else None
    studies, sweep = [], []
    with executors.make_executor(args.scheduler, args.workers) as ex:
        for v, m in jobs:
            label = v if m is None else f"bounded-M{m:g}"
            s = st.run_durable_study(
                scenario, plan, v, out=None if out is None else out / label,
                resume=args.resume and out is not None and (out / label / cs.MANIFEST).exists(),
                executor=ex, M=m, **kw,
            )  # fmt: skip
            studies.append(s)
            if v == "bounded":
                sweep.append(s)
    return studies, sweep


def run(args) -> int:
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario.model import load_scenario

    integer("--runs", args.runs)
    integer("--seed", args.seed, minimum=0)
    integer("--chunk", args.chunk)
    if args.workers is not None:
        integer("--workers", args.workers)
    from srhc_drake.core import limits as L

    L.check_int("--runs", args.runs, 1, 10**12)
    if args.workers is not None:
        import os

        cap = 4 * (os.cpu_count() or 1)
        L.check_int("--workers", args.workers, 1, cap, "4 processes per core of this machine")
    L.check_memory(
        "--runs", L.STUDY_BYTES_PER_RUN * args.runs,
        f"{args.runs} runs ({L.STUDY_BYTES_PER_RUN} B of records per run)",
    )  # fmt: skip
    if args.engine == "drake" and args.seed + args.runs - 1 > L.MAX_SEED:
        raise InputError("--runs", f"Drake run i uses seed + i, which must stay ≤ {L.MAX_SEED}")
    if args.resume and not args.out:
        raise InputError("--resume", "needs --out DIR, the directory of the study to continue")
    distributed = args.scheduler is not None or args.workers is not None
    if distributed and args.engine != "batch":
        raise InputError("--scheduler", "distributed studies use the batch engine")
    scenario = load_scenario(args.scenario)
    if args.time_penalty is not None:
        scenario = scenario.with_time_penalty(args.time_penalty, "--time-penalty")
    from srhc_drake.planning.sensing import refuse_sensing

    refuse_sensing(scenario, "srhc montecarlo")
    if getattr(args, "robot", "point") != "point":
        return _run_robot(args, scenario)
    rate, u_max = rate_settings(args, scenario)
    if rate is not None:
        if scenario.controller.time_penalty > 0:
            raise InputError(
                "--time-penalty",
                "the sampled-data design does not take a time penalty yet (docs/time_penalty.md)",
            )
        if args.engine != "batch" or args.out or distributed or args.plan:
            raise InputError(
                "--rate", "the sampled-data study runs the batch engine, in one process"
            )
        return _run_sampled(args, scenario, rate, u_max)
    variants = _controllers(args.controller, scenario)
    if scenario.controller.time_penalty > 0 and "paper" in variants:
        if args.controller is not None and "all" not in str(args.controller):
            check_time_penalty_law("paper", scenario.controller.time_penalty, "--time-penalty")
        variants = [v for v in variants if v != "paper"]
    Ms = _penalties(args.M, scenario)
    L.check_memory(
        "--chunk", L.CHUNK_BYTES_PER_SEGMENT * min(args.chunk, args.runs) * 64,
        f"chunks of {args.chunk} runs (of up to 64 segments, {L.CHUNK_BYTES_PER_SEGMENT} B each)",
    )  # fmt: skip
    if args.plan:
        from srhc_drake.analysis.studies.plan_file import load_plan

        plan = load_plan(args.plan, scenario)
    else:
        plan = plan_scenario(scenario)
    top = _open_out(args, scenario, plan, variants, Ms) if args.out else None
    try:
        return _study(args, scenario, plan, variants, Ms)
    finally:
        if top is not None:
            top.close()


def _study(args, scenario, plan, variants, Ms) -> int:
    from srhc_drake.analysis.checks.conditions import analyze_plan
    from srhc_drake.analysis.studies import montecarlo as mc

    report = analyze_plan(scenario, plan)
    print(
        f"scenario {scenario.name}: {len(plan.domains)} domains, k = {plan.k:g}; "
        f"plan conditions {'all hold' if report.holds else 'DO NOT all hold'}"
    )
    if not report.holds:
        print(report.table())
    kw = dict(
        runs=args.runs,
        seed=args.seed,
        engine=args.engine,
        chunk=args.chunk,
        progress=not args.quiet,
        verdicts=not args.no_verdicts,
    )
    studies, sweep = [], []
    if args.out or args.scheduler is not None or args.workers is not None:
        studies, sweep = _durable(args, scenario, plan, variants, Ms, kw)
    else:
        for v in variants:
            if v == "bounded":
                sweep = mc.bounded_sweep(scenario, plan, Ms, **kw)
                studies += sweep
            else:
                studies.append(mc.run_study(scenario, plan, v, **kw))
    print(mc.format_table(studies))
    if args.domains:
        for s in studies:
            print()
            print(mc.format_domains(s))
    by = {s.label: s for s in studies}
    paper_vs_exact = (
        mc.compare(by["exact"], by["paper"]) if "exact" in by and "paper" in by else None
    )
    if paper_vs_exact:
        a, e = paper_vs_exact["arrival_time"], paper_vs_exact["energy"]
        print(
            f"\npaper − exact: arrival time {a['difference']:+.3f} ± {a['se']:.3f} s "
            f"(×{a['ratio']:.3f}), energy {e['difference']:+.3f} ± {e['se']:.3f} (×{e['ratio']:.3f})"
        )
    rows = mc.sweep_table(sweep) if sweep else []
    if rows:
        print("\nbounded inputs (Section VI): " + sweep[0].bounded["recovery"])
        print(mc.format_sweep(rows))
    figures = []
    if args.png:
        from srhc_drake.analysis.figures import save_all

        figures = save_all(args.png, scenario, plan, studies, rows)
        print("figures: " + ", ".join(figures))
    if args.json:
        doc = {
            "scenario": scenario.name,
            "engine": args.engine,
            "seed": args.seed,
            "runs": args.runs,
            "controllers": variants,
            "M": Ms,
            "plan": {
                "domains": [d.to_dict() for d in plan.domains],
                "k": plan.k,
                "seed": plan.seed,
                "conditions": report.to_dict(),
            },
            "table": mc._json([s.row() for s in studies]),
            "studies": {s.label: s.to_dict() for s in studies},
            "paper_vs_exact": paper_vs_exact,
            "bounded_sweep": rows,
            "figures": figures,
        }
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(doc, indent=1), "--json")
        print(f"wrote {args.json}")
    ok = report.holds and all(
        s.collisions == 0
        and s.outer_exits == 0
        and (s.verdicts.get("all_hold") in (None, s.runs) or not s.verdicts["checked"])
        for s in studies
        if s.variant != "bounded"
    )
    return 0 if ok else 1


def _run_quadrotor(args, robot) -> int:
    """``srhc montecarlo SCENE --robot quadrotor``: ``--runs`` paths of the batch simulator
    (:func:`srhc_drake.engine.aerial.simulate_aerial_batch`: the Drake diagram's quadrotor,
    velocity loop ``--q-v``, wind ``--wind-sigma``, in the world inflated by the footprint margin;
    law ``--controller``, default bounded, whose outer exits are recovered by a replan) until the
    goal or ``--t-max``, and the point robot through the same simulator on the same noise. The
    figures of each (``srhc_drake.analysis.studies.aerial.batch_summary``): collisions with the Clopper–Pearson
    interval, outer exits, recoveries, failed recoveries, losses of control, arrival, energy."""
    import json

    from srhc_drake.analysis.studies.aerial import batch_summary
    from srhc_drake.analysis.studies.robots import public
    from srhc_drake.engine.aerial import simulate_aerial_batch
    from srhc_drake.planning.domains import RecedingHorizon

    if args.engine != "batch":
        raise InputError(
            "--engine", "the quadrotor's study runs on the batch simulator (python -m "
            "srhc_drake.analysis.studies.aerial for Drake runs beside it)"
        )  # fmt: skip
    for flag, value in (("--rate", args.rate), ("--u-max", args.u_max),
                        ("--batch-runs", args.batch_runs)):  # fmt: skip
        if value is not None:
            raise InputError(flag, "not a quadrotor option (its law runs in continuous time)")
    veh = robot.params
    if not (math.isfinite(veh.q_v) and veh.q_v > 0):
        raise InputError("--q-v", f"must be a positive number, got {veh.q_v:g}")
    if not (math.isfinite(veh.wind_sigma) and veh.wind_sigma >= 0):
        raise InputError("--wind-sigma", f"must be a non-negative number, got {veh.wind_sigma:g}")
    from srhc_drake.core import limits as L
    from srhc_drake.core.checks import positive

    runs = integer("--runs", args.runs)
    # two simulations of the runs' records (events 64 × 9 B, state and counters): ≤ 2 kB a run
    L.check_memory("--runs", 4096 * runs, f"{runs} quadrotor and point runs (≤ 4 kB each)")
    t_max = positive("--t-max", args.t_max)
    M = None if args.M is None else positive("--M", args.M)
    world = robot.world
    variant = args.controller or "bounded"
    if variant not in ("exact", "paper", "bounded"):
        raise InputError(
            "--controller", f"the quadrotor flies exact, paper or bounded, not {variant!r}"
        )
    rh = RecedingHorizon(world)
    kw = dict(variant=variant, M=M, t_max=t_max, planner=rh)
    b = simulate_aerial_batch(world, runs, args.seed, q_v=veh.q_v, wind_sigma=veh.wind_sigma,
                              **kw)  # fmt: skip
    pb = simulate_aerial_batch(world, runs, args.seed, vehicle="point", **kw)
    doc = {
        "scenario": robot.scenario.name,
        "robot": "quadrotor",
        "robot_params": {
            "q_v": veh.q_v,
            "wind_sigma": veh.wind_sigma,
            "v_error_max": b.meta["v_error_max"],
            "bandwidth": b.meta["bandwidth"],
        },  # fmt: skip
        "footprint_margin": robot.scenario.workspace.radius - world.workspace.radius,
        "controller": variant,
        "M": b.meta["M"],
        "seed": int(args.seed),
        "t_max": t_max,
        "quadrotor": batch_summary(b),
        "point_robot": batch_summary(pb),
    }
    print(f"quadrotor on {doc['scenario']} ({variant} law, q_v = {veh.q_v:g}: bandwidth "
          f"{b.meta['bandwidth']:.3g} 1/s, σ_w = {veh.wind_sigma:g}), t_max = {t_max:g} s")  # fmt: skip
    for name in ("quadrotor", "point_robot"):
        r = doc[name]
        lo, hi = r["collision_ci"]
        print(f"  {name:<12} {r['runs']} runs, collisions {r['collisions']} [{lo:.2g}, {hi:.2g}], "
              f"outer exits {r['outer_exits']} ({r['recoveries_per_run']:.2f} recoveries per run, "
              f"{r['failed_recoveries']} failed), lost {r['lost_control']}, goal {r['goal']}, "
              f"arrival {r['arrival_mean']:.3f} s, energy {r['energy_mean']:.3g}")  # fmt: skip
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(public(doc), indent=2, allow_nan=False) + "\n", "--json")
    return 0


def _run_robot(args, scenario) -> int:
    """``srhc montecarlo --robot unicycle``: :func:`srhc_drake.analysis.studies.robots.ground_robot_study` — the
    batch engine on the look-ahead point in the inflated world (``--engine batch``, ``--runs``
    paths) beside the point robot, and with ``--engine drake`` also ``--runs`` Drake runs of the
    full vehicle (against ``--batch-runs`` batch paths, default 10 × as many, at most 10⁴) with
    the KS comparison. With ``--rate`` the sampled-data design bounded by the robot's speed bound
    (``--u-max`` caps it); the batch lines then split the collisions by coverage (the design's
    bound is about the covered runs) and give the ledger bound (docs/sampled_data.md §5)."""
    import json
    from pathlib import Path

    from srhc_drake.analysis.studies.robots import ground_robot_study, plot_study, public
    from srhc_drake.diagrams.robots import robot_from_args

    robot = robot_from_args(scenario, args)
    if args.out or args.plan or args.scheduler is not None or args.workers is not None:
        raise InputError("--robot", "the vehicle study runs in one process, without --out/--plan")
    if robot.name == "quadrotor":
        return _run_quadrotor(args, robot)
    if robot.name == "custom":
        return _run_user_vehicle(args, robot)
    rate = args.rate if args.rate is not None else (scenario.controller.rate_hz or None)
    u_max = None if args.u_max is None else robot.input_bound(float(args.u_max))
    drake = args.runs if args.engine == "drake" else 0
    batch = min(10 * args.runs, 10_000) if drake else args.runs
    if args.batch_runs is not None:
        if not drake:
            raise InputError("--batch-runs", "only with --engine drake (else --runs is the batch)")
        batch = integer("--batch-runs", args.batch_runs)
    st = ground_robot_study(
        scenario, robot.params, runs=batch, seed=args.seed, drake_runs=drake,
        rate_hz=rate, u_max=u_max, t_max=args.t_max if rate is not None else None,
    )  # fmt: skip
    v, p = st["batch_vehicle"], st["batch_point"]
    print(f"unicycle on {scenario.name} (ℓ + r_b = {st['params']['footprint_margin']:g} m)"
          + (f" at {rate:g} Hz, ‖u‖ ≤ {st['design_vehicle']['u_max']:g}" if rate else ""))  # fmt: skip
    rows = (
        ("look-ahead point, batch", v, "design_vehicle"),
        ("point robot, batch", p, "design_point"),
    )
    for name, r, design in rows:
        lo, hi = r["collision_ci"]
        print(f"  {name:<26} {r['runs']} runs, collisions {r['collisions']} [{lo:.2g}, {hi:.2g}],"
              f" outer exits {r['outer_exits']}, arrival {r['arrival_mean']:.3f} s")  # fmt: skip
        if "risk_statement" in r:
            led = r["risk_statement"]["ledger"]
            print(f"  {'':<26} runs with an uncovered sample {r['uncovered']}, collisions in "
                  f"covered runs {r['collisions_covered']} (bound {st[design]['risk_bound']:.2g} "
                  f"per run), ledger {led['mean']:.2g} ± {led['se']:.1g}, stated P(collision) ≤ "
                  f"{r['risk_statement']['collision_upper']:.2g}")  # fmt: skip
    print(f"  arrival ratio {st['arrival_ratio']:.3f}")
    if "drake_vehicle" in st:
        d = st["drake_vehicle"]
        ag = st.get("agreement_arrival") or {}
        print(f"  Drake vehicle {d['runs']} runs, body collisions {d['body_collisions']}, arrival "
              f"{d['arrival_mean']:.3f} s, KS p = {ag.get('ks_pvalue', float('nan')):.3g}")  # fmt: skip
    if args.png:
        plot_study(st, Path(args.png) / "robots.png")
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(public(st), indent=2, allow_nan=False) + "\n", "--json")
    return 0


def _run_user_vehicle(args, robot) -> int:
    """``srhc montecarlo SCENE --robot module:factory --engine drake``: ``--runs`` Drake runs of
    the user's plant beside the point robot on the same seeds
    (:func:`srhc_drake.analysis.studies.user_vehicle.user_vehicle_study`). Exit status 1 when a
    run of the vehicle collided."""
    import json

    from srhc_drake.analysis.studies.user_vehicle import user_vehicle_study

    if args.engine != "drake":
        raise InputError("--engine", "a user's vehicle is a Drake system: use --engine drake")
    if args.rate is not None:
        raise InputError("--rate", "a user's vehicle runs in continuous time here")
    sc = robot.world
    ctl = getattr(args, "controller", None)
    if ctl is not None and ("," in ctl or ctl == "all"):
        raise InputError("--controller", "a user's vehicle study runs one variant")
    st = user_vehicle_study(sc, robot.params, runs=integer("--runs", args.runs), seed=args.seed,
                            controller=ctl)  # fmt: skip
    for name in ("vehicle", "point_robot"):
        r = st[name]
        at = r["arrival_time"]
        print(f"{name:<12} {r['runs']} Drake runs ({st['controller']}): arrived {r['arrived']}, "
              f"collisions {r['collisions']}, arrival "
              + (f"{at['mean']:.3f} ± {at['se']:.3f} s" if at else "-")
              + f", min clearance {r['min_clearance']:.3g}")  # fmt: skip
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(st, indent=2, default=float) + "\n", "--json")
    return 0 if st["vehicle"]["collisions"] == 0 else 1
