"""``srhc montecarlo SCENARIO``: Monte Carlo certification of a scenario (issue 5).

Plans the scenario (:func:`srhc_drake.domains.plan_scenario` with the scenario's seed), checks the
plan's conditions (:func:`analysis.conditions.analyze_plan`), then runs ``--runs`` runs per
controller variant (:func:`analysis.montecarlo.run_study`) with the batch engine or the Drake
diagram, and prints the headline table (success probability with its Clopper–Pearson interval,
collisions, outer exits, time-outs, arrival time and energy ± SE, energy over Fleming's I, the
number of runs whose per-run verdicts all hold), the per-domain tables with ``--domains``, the
paper-vs-exact difference and, with ``bounded``, the sweep over ``--M``. ``--json PATH`` writes
everything; ``--png DIR`` the figures of :mod:`analysis.figures`. ``--seed`` keys the noise: run
``i`` of the batch engine is path ``i`` of the stream ``seed``; Drake run ``i`` uses ``seed + i``.

Exit status 0 when every variant with unbounded inputs (exact, paper, numerical) had no collision,
no outer exit and all verdicts holding, 1 otherwise, 2 on bad input.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from srhc_drake.errors import InputError

CONTROLLERS = ("exact", "paper", "bounded", "numerical", "all")


def configure(parser) -> None:
    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument("--runs", type=int, default=1000, help="runs per variant (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    parser.add_argument("--engine", choices=("batch", "drake"), default="batch")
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
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON")
    parser.add_argument("--png", metavar="DIR", help="write the figures into DIR")
    parser.add_argument("--domains", action="store_true", help="print the per-domain tables")
    parser.add_argument("--no-verdicts", action="store_true", help="skip the per-run checks")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _controllers(text, scenario) -> list[str]:
    from analysis.montecarlo import variants_for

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
        out.append(m)
    return out


def run(args) -> int:
    from analysis import montecarlo as mc
    from analysis.conditions import analyze_plan
    from srhc_drake.domains import plan_scenario
    from srhc_drake.scenario import load_scenario

    if args.runs < 1:
        raise InputError("--runs", f"must be a positive integer, got {args.runs}")
    if args.seed < 0:
        raise InputError("--seed", f"must be a non-negative integer, got {args.seed}")
    if args.chunk < 1:
        raise InputError("--chunk", f"must be a positive integer, got {args.chunk}")
    scenario = load_scenario(args.scenario)
    variants = _controllers(args.controller, scenario)
    Ms = _penalties(args.M, scenario)
    plan = plan_scenario(scenario)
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
        progress=not args.quiet and sys.stderr.isatty(),
        verdicts=not args.no_verdicts,
    )
    studies, sweep = [], []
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
        from analysis.figures import save_all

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
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(doc, indent=1))
        print(f"wrote {args.json}")
    ok = all(
        s.collisions == 0
        and s.outer_exits == 0
        and (s.verdicts.get("all_hold") in (None, s.runs) or not s.verdicts["checked"])
        for s in studies
        if s.variant != "bounded"
    )
    return 0 if ok else 1
