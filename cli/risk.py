"""``srhc risk SCENARIO --rates 20,50,100,200,500,1000 [--u-max U | --u-max U1,…,U6] --runs N
--json P --png P`` (one input bound, or one per rate).

The design chart of sampled-data execution (:func:`srhc_drake.analysis.studies.sampled.risk_study`): at each
rate the design of :func:`srhc_drake.sampled.design.design_for_rate` and, in the same run and with
the same seed, the naive reference (the continuous exact law held at the rate, no buffer, no
bound), both in the batch engine's sampled mode; the continuous exact law once. Prints one row per
rate and controller — beside the proven ``risk_bound`` (which bounds P(collision and every sample
covered) only) the one-sided upper limit of P(uncovered), their total, the ledger's upper limit
and the stated upper limit on P(collision) (:func:`srhc_drake.analysis.studies.sampled.risk_statement`);
``--json`` writes every number, ``--png`` the chart
(:func:`srhc_drake.analysis.studies.sampled.plot_risk`). Exit status 1 when a design run collided.
"""

from __future__ import annotations

import argparse
import json
import math

from srhc_drake.core.checks import integer
from srhc_drake.core.outputs import FIGURE_SUFFIXES

OUTPUTS = {"png": ("file", FIGURE_SUFFIXES)}


def parents() -> list:
    """The shared flags of ``srhc risk`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [
        shared(
            "runs", "seed", "json", "png", "rate", "u_max", "t_max", "risk",
            runs="runs per rate and controller",
            json="write the chart's numbers as JSON",
            png="draw the chart",
            u_max=dict(type=None, help="input bound, or one per rate as a comma list (default: "
                       "controller.u_max, else 10)"),
            rate=dict(type=float, default=None,
                      help="with --method: P(collision) of the sampled-data design at this "
                      "control rate [Hz] (srhc_drake.analysis.studies.sampled_rare_event)"),
        )
    ]  # fmt: skip


def configure(parser: argparse.ArgumentParser) -> None:
    from srhc_drake.cli.robot_scope import add_point_robot_argument

    add_point_robot_argument(parser)
    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument("--rates", default="20,50,100,200,500,1000",
                        help="comma list of control rates [Hz]")  # fmt: skip
    parser.add_argument("--method", choices=["mc", "is", "splitting"], default=None,
                        help="instead of the rate chart: P(some outer exit) of the bounded law "
                        "along the plan, by plain Monte Carlo or importance sampling "
                        "(srhc_drake.analysis.studies.rare_event; --runs paths)")  # fmt: skip
    parser.add_argument("--target", type=float, default=None,
                        help="with --method: the risk to certify (exit 1 when the 95%% upper "
                        "limit exceeds it)")  # fmt: skip
    parser.add_argument(
        "--M", type=float, default=None, help="with --method: the penalty M (default: controller.M)"
    )
    parser.add_argument("--grow", type=float, default=0.0,
                        help="with --rate --method: grow the real obstacles by this much [m] "
                        "(a deliberately riskier world, every buffer cut by it; default 0)")  # fmt: skip
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="with --rate --method mc: stream the chunks' tallies to DIR "
                        "(durable; see --resume)")  # fmt: skip
    parser.add_argument(
        "--resume",
        action="store_true",
        help="with --rate --method mc: continue the study in --out DIR",
    )
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="with --rate --method mc: run the chunks on Dask (tcp://host:8786 "
                        "or 'local')")  # fmt: skip
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="with --rate --method mc: a local Dask cluster of N processes",
    )
    parser.add_argument("--chunk", type=int, default=None,
                        help="with --rate --method mc: paths per chunk (default 10⁵ on Dask or "
                        "with --out, else 2·10⁴)")  # fmt: skip
    parser.add_argument("--confidence", type=float, default=0.95,
                        help="with --rate --method: confidence of the one-sided upper limit "
                        "(default 0.95)")  # fmt: skip


def _line(name, r) -> str:
    st = r.get("risk_statement")
    nan = float("nan")
    return (
        f"{r['rate_hz']:>7g} {name:6} {r['collisions']:>6} {r['collision_upper95']:>9.2g} "
        f"{r.get('risk_bound', nan):>9.2g} {st['uncovered']['upper95_one_sided'] if st else nan:>9.2g} "
        f"{st['total_upper'] if st else nan:>9.2g} "
        f"{st['ledger']['upper'] if st else r['ledger']['mean']:>9.2g} "
        f"{st['ledger_bounded']['upper'] if st else nan:>9.2g} "
        f"{st['collision_upper'] if st else nan:>9.2g} "
        f"{r['outer_exits']['p']:>6.3f} {r['recoveries']['p']:>6.3f} {r['lost']['p']:>6.3f} "
        f"{r['arrival_time']['mean']:>7.3f} {r['energy']['mean']:>8.3f} {r['wall_seconds']:>6.2f} "
        f"{(r.get('design', {}).get('unconditional') or {}).get('B', nan):>9.2g}"
    )


HEADER = (
    f"{'rate':>7} {'':6} {'coll.':>6} {'CP upper':>9} {'covered':>9} {'uncov.up':>9} "
    f"{'total':>9} {'ledger up':>9} {'ℓ upper':>9} {'stated':>9} {'outer':>6} {'recov':>6} {'lost':>6} "
    f"{'arrival':>7} {'energy':>8} {'wall':>6} {'B':>9}"
)
LEGEND = (
    "covered: proven bound on P(collision and every sample covered); uncov.up: one-sided 95% "
    "Clopper–Pearson upper limit of P(uncovered); total = covered + uncov.up (P(collision), "
    "95%); ledger up: the ledger's mean + 1.645 SE (its mean is a proven bound on P(collision), "
    "no condition; normal approximation, reported only); ℓ upper: the ledger stopped at 1, "
    "E[ℓ] ≥ P(collision), empirical-Bernstein 95% upper limit; stated = min(total, ℓ upper) "
    "(confidence ≥ 90%); B: the unconditional a-priori bound on P(collision) (radial chain, "
    "docs/sampled_data.md §8); naive rows: no bound"
)


def _u_max_list(args, scenario, count: int):
    """``--u-max``: one bound, or one per rate (a comma list of ``count`` positive numbers);
    without it the scenario's ``controller.u_max``, else 10 (``ControlSettings.design_u_max``)."""
    from srhc_drake.core.errors import InputError
    from srhc_drake.scenario.settings import ControlSettings

    text = args.u_max
    if text is None:
        return ControlSettings.resolve(scenario).design_u_max
    try:
        vals = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise InputError("--u-max", f"must be a number or a comma list, got {text!r}") from None
    if len(vals) not in (1, count) or not all(math.isfinite(v) and v > 0 for v in vals):
        raise InputError(
            "--u-max", f"must be one positive number or {count} (one per rate), got {text!r}"
        )
    return vals[0] if len(vals) == 1 else vals


def run(args: argparse.Namespace) -> int:
    from srhc_drake.cli.robot_scope import refuse_vehicle

    refuse_vehicle(args, "risk")
    from srhc_drake.analysis.studies.sampled import plot_risk, rate_list, risk_study
    from srhc_drake.scenario import load_scenario
    from srhc_drake.scenario.settings import ControlSettings

    integer("--runs", args.runs)
    integer("--seed", args.seed, minimum=0)
    from srhc_drake.core.errors import InputError

    if args.rate is not None and args.method is None:
        raise InputError("--rate", "acts only with --method (the rate chart takes --rates)")
    if args.rate is None and (args.grow != 0.0 or args.confidence != 0.95):
        raise InputError("--grow" if args.grow != 0.0 else "--confidence",
                         "acts only with --rate and --method")  # fmt: skip
    scale = {"--out": args.out, "--resume": args.resume or None, "--scheduler": args.scheduler,
             "--workers": args.workers, "--chunk": args.chunk}  # fmt: skip
    for flag, value in scale.items():
        if value is not None and (args.rate is None or args.method != "mc"):
            raise InputError(flag, "acts only with --rate and --method mc")
    if args.method is not None and args.rate is not None:
        from srhc_drake.cli.risk_sampled import run_sampled

        return run_sampled(args)
    if args.method is not None:
        return _rare_event(args)
    rates = rate_list(args.rates)
    from srhc_drake.core import limits as L

    for r in rates:  # every rate's periods, and the whole study's, before any work
        L.check_rate("--rates", r, args.t_max)
    from srhc_drake.scenario.settings import DESIGN_T_MAX

    # design + naive, over the design's horizon (without --t-max it is DESIGN_T_MAX: before, a
    # chart without --t-max failed in float(None))
    horizon = DESIGN_T_MAX if args.t_max is None else args.t_max
    L.check_study_periods("--runs", 2 * args.runs, sum(rates), horizon)
    scenario = load_scenario(args.scenario)
    from srhc_drake.planning.sensing import refuse_sensing

    refuse_sensing(scenario, "srhc risk (the sampled-data design)")
    u_max = _u_max_list(args, scenario, len(rates))
    print(LEGEND)
    print(HEADER)

    def progress(row, naive):
        print(_line("design", row))
        print(_line("naive", naive), flush=True)

    st = ControlSettings.resolve(scenario, t_max=args.t_max, risk=args.risk)
    doc = risk_study(scenario, rates, u_max, runs=args.runs, seed=args.seed,
                     t_max=st.design_t_max, risk=st.risk, progress=progress)  # fmt: skip
    ce = doc["continuous_exact"]
    print(f"continuous exact law: arrival {ce['arrival_time']['mean']:.3f} ± "
          f"{ce['arrival_time']['se']:.3f} s, energy {ce['energy']['mean']:.3f}")  # fmt: skip
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(doc, indent=1), "--json")
        print(f"wrote {args.json}")
    if args.png:
        plot_risk(doc, args.png)
        print(f"wrote {args.png}")
    return 0 if all(r["collisions"] == 0 for r in doc["sampled"]) else 1


def _rare_event(args) -> int:
    """``--method``: the rare-event estimate of P(some outer exit) (srhc_drake.analysis.studies.rare_event)."""
    from srhc_drake.analysis.studies.rare_event import scenario_risk
    from srhc_drake.core.errors import InputError
    from srhc_drake.scenario import load_scenario

    if args.method == "splitting":
        raise InputError("--method", "splitting is implemented for one annulus; use is or mc")
    target = args.target
    if target is not None and not (math.isfinite(target) and 0 < target < 1):
        raise InputError("--target", f"must lie in (0, 1), got {target}")
    scenario = load_scenario(args.scenario)
    r = scenario_risk(scenario, method=args.method, paths=args.runs, seed=args.seed, M=args.M)
    lo, hi = r["theory"]
    print(f"P(some outer exit), {args.method}, M = {r['M']:g}, {r['domains']} domains: "
          f"{r['estimate']:.3g} ± {r['se']:.2g} (closed-form range {lo:.3g}–{hi:.3g})")  # fmt: skip
    print(f"95% upper limit {r['upper']:.3g} (CLT, one-sided); paths used {r['paths']}, "
          f"steps {r['steps']}; plain MC needs {r['mc_paths_needed']} paths for it")  # fmt: skip
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(r, indent=1), "--json")
    if target is None:
        return 0
    ok = r["upper"] <= target
    print(f"target {target:g}: {'certified' if ok else 'NOT certified'}")
    return 0 if ok else 1
