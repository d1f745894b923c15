"""``srhc risk SCENARIO --rate HZ [--u-max U] --method mc|is [--target P] [--runs N]
[--grow G] [--confidence C] [--json PATH]``: P(collision) of the sampled-data design.

The design of :func:`srhc_drake.sampled.design.design_for_rate` at the rate and input bound, then
:func:`srhc_drake.analysis.studies.sampled_rare_event.design_risk`: ``is`` the conditioned
importance-sampling estimator with Girsanov weights (``--runs`` weighted paths), ``mc`` plain
Monte Carlo of the batch engine (``--runs`` runs); ``splitting`` is refused for the sampled design
(exit 2). Prints the estimate ± SE, the one-sided upper limit at ``--confidence``, the paths and
periods used and the plain-MC paths needed for the same limit. ``--grow G`` grows the real
obstacles by G (a deliberately riskier world for cross-checks). Exit status 1 when ``--target``
is given and the upper limit exceeds it, else 0; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math


def run_sampled(args: argparse.Namespace) -> int:
    from srhc_drake.analysis.studies.sampled_rare_event import design_risk
    from srhc_drake.core.checks import positive
    from srhc_drake.core.errors import InputError
    from srhc_drake.planning.sensing import refuse_sensing
    from srhc_drake.sampled.design import design_for_rate
    from srhc_drake.scenario import load_scenario
    from srhc_drake.scenario.settings import ControlSettings

    if args.method == "splitting":
        raise InputError(
            "--method", "splitting is not implemented for the sampled design; use is or mc"
        )
    from srhc_drake.core import limits as L
    from srhc_drake.scenario.settings import DESIGN_T_MAX

    rate = positive("--rate", args.rate)
    horizon = DESIGN_T_MAX if args.t_max is None else args.t_max
    L.check_rate("--rate", rate, horizon)
    if args.scheduler is None and args.workers is None:  # this process: a study that ends
        L.check_study_periods("--runs", args.runs, rate, horizon)
    target = args.target
    if target is not None and not (math.isfinite(target) and 0 < target < 1):
        raise InputError("--target", f"must lie in (0, 1), got {target}")
    c = args.confidence
    if not (math.isfinite(c) and 0 < c < 1):
        raise InputError("--confidence", f"must lie in (0, 1), got {c}")
    if not (math.isfinite(args.grow) and args.grow >= 0):
        raise InputError("--grow", f"must be a number ≥ 0, got {args.grow}")
    if args.M is not None:
        raise InputError("--M", "the sampled design chooses M per domain from --u-max")
    scenario = load_scenario(args.scenario)
    refuse_sensing(scenario, "srhc risk --rate (the sampled-data design)")
    if args.u_max is None:
        u_max = ControlSettings.resolve(scenario).design_u_max
    else:
        try:
            u_max = float(args.u_max)
        except ValueError:
            raise InputError("--u-max", f"must be a number, got {args.u_max!r}") from None
        if not (math.isfinite(u_max) and u_max > 0):
            raise InputError("--u-max", f"must be a positive number, got {args.u_max!r}")
    st = ControlSettings.resolve(scenario, t_max=args.t_max, risk=args.risk)
    design = design_for_rate(scenario, rate, u_max, t_max=st.design_t_max, risk=st.risk)
    scale = (args.out, args.scheduler, args.workers, args.chunk)
    if args.method == "mc" and (args.resume or any(v is not None for v in scale)):
        return _scale(args, scenario, design, rate, u_max, target)
    r = design_risk(
        scenario,
        design,
        method=args.method,
        paths=args.runs,
        seed=args.seed,
        confidence=c,
        obstacle_grow=args.grow,
    )
    pct = f"{100 * c:g}%"
    grow = f", obstacles grown by {args.grow:g} m" if args.grow else ""
    print(
        f"P(collision), sampled design at {rate:g} Hz, u_max {u_max:g}{grow}, "
        f"{args.method}: {r['estimate']:.3g} ± {r['se']:.2g}"
    )
    what = "CLT, one-sided" if args.method == "is" else "Clopper–Pearson, one-sided"
    print(
        f"{pct} upper limit {r['upper']:.3g} ({what}); paths used {r['paths']}, periods "
        f"{r['periods']}, {r['wall_seconds']:.1f} s; plain MC needs {r['mc_paths_needed']} "
        f"paths with no collision for it"
    )
    if args.method == "is":
        print(
            f"weights: mean W of the first branch {r['weight_mean']:.3f} ± {r['weight_se']:.3f} "
            f"(1 expected), largest share of the sum {r['max_share']:.2g}, ESS {r['ess']:.0f}"
        )
    r["design_risk_bound"] = design.risk_bound
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(r, indent=1), "--json")
    if target is None:
        return 0
    ok = r["upper"] <= target
    print(f"target {target:g}: {'certified' if ok else 'NOT certified'} at {pct}")
    return 0 if ok else 1


def _scale(args, scenario, design, rate, u_max, target) -> int:
    """``--method mc`` with ``--out``/``--scheduler``/``--workers``/``--chunk``: the durable,
    distributed plain Monte Carlo study (:mod:`srhc_drake.analysis.studies.sampled_scale`)."""
    from srhc_drake.analysis.studies.sampled_scale import BATCH, MIN_CHUNK, run_scale_study
    from srhc_drake.core.checks import integer

    dist = args.scheduler is not None or args.workers is not None
    chunk = args.chunk if args.chunk is not None else (MIN_CHUNK if dist or args.out else BATCH)
    integer("--chunk", chunk)
    if args.workers is not None:
        integer("--workers", args.workers)

    def progress(done, total):
        print(f"  {done}/{total} paths", flush=True)

    r = run_scale_study(
        scenario,
        design,
        runs=args.runs,
        chunk=chunk,
        seed=args.seed,
        obstacle_grow=args.grow,
        out=args.out,
        resume=args.resume,
        scheduler=args.scheduler,
        workers=args.workers,
        confidence=args.confidence,
        progress=progress,
    )
    pct = f"{100 * args.confidence:g}%"
    print(
        f"P(collision), sampled design at {rate:g} Hz, u_max {u_max:g}, plain MC: "
        f"{r['collisions']} collisions in {r['runs']} runs; {pct} upper limit "
        f"{r['collision_upper']:.3g} (Clopper–Pearson, one-sided)"
    )
    print(
        f"arrival {r['arrival_time']['mean']:.3f} ± {r['arrival_time']['se']:.3f} s, "
        f"time-outs {r['timeouts']}; {r['chunks']} chunks on {r['workers']} worker(s), "
        f"{r['wall_seconds']:.0f} s wall, {r['paths_per_engine_second']:.0f} paths per "
        f"engine-second, peak RSS per worker {r['peak_rss_per_worker_bytes'] / 2**20:.0f} MiB"
    )
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(r, indent=1), "--json")
    if target is None:
        return 0
    ok = r["collision_upper"] <= target
    print(f"target {target:g}: {'certified' if ok else 'NOT certified'} at {pct}")
    return 0 if ok else 1
