"""``srhc plan SCENARIO``: plan waypoints and annulus domains and report every condition.

Runs :func:`srhc_drake.planning.plan_selection.plan_scenario` (navigation function with automatic k, randomized
receding-horizon path, waypoints and radii), then replays the receding horizon
(:class:`~srhc_drake.planning.domains.RecedingHorizon`: ``start`` and one ``replan`` per nominal switch,
from a point on each reached ε-sphere) to time the replans and to check that they reproduce the
full plan. Prints the waypoints, radii and the smallest margin of each condition (5), (14), (15),
(16), (19) per domain; ``--json PATH`` writes the plan document (``waypoints``, ``domains``,
``goal``, ``obstacles``, ``k``, ``conditions``, ``plan_seconds``, ``replan_seconds_median`` and
more), ``--png PATH`` the figure (:func:`srhc_drake.viz.scene_figures.plot_plan`). With ``--rate HZ [--u-max U]``
(or ``controller.rate_hz`` in the scenario) it also prints the sampled-data design
(:func:`srhc_drake.sampled.design.design_for_rate`: buffer, shell, M per domain), its proven
bound on P(collision and every sample covered) — said to be conditional, beside where the
unconditional statement is measured — and the certificate of the design's plan against the real
scene with (19s), the sampled form of (19) (``SampledDesign.certificate``); the JSON adds
``sampled_design`` (with its ``conditions``); exit status 1 when either certificate fails or
the design is not live (docs/sampled_data.md §8).

The per-waypoint margins and the ``conditions`` of the JSON are the certificate of
:func:`srhc_drake.planning.certificate.certify_plan` (through ``srhc_drake.analysis.checks.conditions``; exact ball geometry for (5), (14)–(16); a proven bound
over the whole ε-spheres for (19)), not the planner's own sampled estimate. The command lives in
``analysis/`` because it shows that report; it exits 1 when a condition fails.

With ``sensing.radius > 0`` (docs/sensing.md) it prints the plan of the sensing receding horizon
instead (the domains every run of the exact law goes through, certified against every obstacle,
known or not) and the full-knowledge plan's size beside it. With sensing and a rate (``--rate``
or ``controller.rate_hz``, with ``--u-max`` or ``controller.u_max``) it prints the sampled-data
design with sensing (buffers and shell; domains of the sensing receding horizon in the known world
padded by δ + w, inside the sensed balls), its certificate with (19s) and the buffers of every
recovery ball, and the full-knowledge sampled design beside it; the design's horizon is then the
scenario's ``simulation.t_max`` (the time limit ``srhc sensing`` and ``srhc run`` use).
"""

from __future__ import annotations

import json
import time

import numpy as np

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import PlanningError
from srhc_drake.core.outputs import FIGURE_SUFFIXES

CONDS = ("(5)", "(14)", "(15)", "(16)", "(19)")

#: output flags checked by srhc_drake.cli.main before planning (--png: a figure format)
OUTPUTS = {"png": ("file", FIGURE_SUFFIXES)}


def parents() -> list:
    """The shared flags of ``srhc plan`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import RATE, shared

    return [
        shared(
            "json", "png", "seed", *RATE,
            json="write the plan as JSON",
            png="draw the scene and the plan",
            seed=dict(default=None, help="planner seed (default: scenario)"),
        )
    ]  # fmt: skip


def configure(parser) -> None:
    parser.add_argument("scenario", help="shipped scenario name (e.g. paper_fig2) or YAML path")


def print_design(design) -> None:
    """The sampled-data design: buffers, shell, M per domain and the proven risk bound."""
    d = design
    print(
        f"\nsampled-data design at {d.rate_hz:g} Hz (Δ = {d.period:g} s), ‖u‖ ≤ {d.u_max:g}: "
        f"{len(d.plan.domains)} domains planned with buffer {d.buffer:.4f} (workspace "
        f"{d.buffer_workspace:.4f}) + recovery shell {d.shell:.4f} outside every outer sphere"
    )
    print(f"{'i':>3} {'centre':>24} {'R':>7} {'eps':>7} {'M':>7} {'p_out':>7}")
    for i, (dom, M, p) in enumerate(zip(d.plan.domains, d.M, d.outer_exit, strict=True)):
        ctr = np.array2string(dom.center, precision=3, separator=", ")
        print(f"{i + 1:>3} {ctr:>24} {dom.R:>7.3f} {dom.eps:>7.3f} {M:>7.3f} {p:>7.3f}")
    print(
        f"proven bound: P(collision within one period) ≤ {d.step_risk:.3g}; per run of at most "
        f"{d.t_max:g} s ({d.periods} periods): P(collision, every sample covered) ≤ "
        f"{d.risk_bound:.3g}" + ("" if d.feasible else f" (target {d.risk_target:g} does not fit)")
    )
    print(
        "this is not P(collision): P(collision) ≤ that bound + P(a sample uncovered), and the "
        "unconditional ledger bound E[Σ sample_risk] — both measured by "
        + ("'srhc sensing SCENARIO'" if d.sensing else "'srhc montecarlo SCENARIO --rate HZ'")
        + " (docs/sampled_data.md §5)"
    )
    ub = d.unconditional
    print(
        f"unconditional (a priori, no coverage condition, §8): P(collision) ≤ B = {ub['B']:.3g} "
        f"(lost samples {ub['lost']:.3g}); liveness: P(time-out before {d.t_max:g} s) ≤ "
        f"{ub['timeout']:.3g}, mean arrival ≤ {ub['mean_arrival_bound']:.3g} s"
        + ("" if ub["live"] else f" — NOT LIVE (target {ub['liveness_target']:g}): not certified")
    )


def replay_receding_horizon(scenario, plan, *, seed=None):
    """Replay start/replan at every nominal switch; returns (replan seconds list, domains).

    The state passed to ``replan`` is a point on the reached ε-sphere (not its centre).
    """
    from srhc_drake.planning.domains import RecedingHorizon

    rh = RecedingHorizon(
        scenario,
        seed=plan.seed if seed is None else seed,
        nav=plan.navigation_function(),
        nav_evidence=plan.navigation,
    )
    domains = list(rh.start(plan.start))
    times = []
    n = plan.n
    e = np.zeros(n)
    e[0] = 1.0
    got = list(domains[:1])
    index = 0
    while index < len(plan.domains) - 1:
        d = rh.domains[index]
        x = d.center + d.eps * e
        t0 = time.perf_counter()
        window = rh.replan(x, index)
        times.append(time.perf_counter() - t0)
        if not window:
            break
        got.append(window[0])
        index += 1
    return times, got


def _run_sensing(args, scenario) -> int:
    """A scene with sensing (docs/sensing.md): the domains of the sensing receding horizon
    (switches replayed), their certificate against every obstacle, and the full-knowledge plan's
    size for comparison (or why it has none). Exit 1 when a condition fails."""
    import dataclasses

    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.planning.sensing import plan_with_sensing
    from srhc_drake.scenario.model import SensingSettings

    sc = scenario if args.seed is None else dataclasses.replace(scenario, seed=args.seed)
    from srhc_drake.cli.common import settings_from_args
    from srhc_drake.sampled.design import design_for_rate

    settings = settings_from_args(args, sc, sampled_only=True)
    settings.refuse("t_max", why="with sensing the design's horizon is simulation.t_max")
    rate, u_max = settings.rate_hz, settings.design_u_max
    args.risk = settings.risk
    design = None
    if rate is not None:  # the sampled-data design with sensing (docs/sensing.md)
        design = design_for_rate(sc, rate, u_max, risk=args.risk)
        sp = design.plan
        print_design(design)
        print()
    else:
        sp = plan_with_sensing(sc)
    doc = sp.to_json_dict()
    print(
        f"scenario {scenario.name}: sensing radius {sp.radius:g}; {len(sp.domains)} domains, "
        f"{sp.replans} replans ({sp.new_obstacle_replans} after a new obstacle), "
        f"{len(sp.generations)} plans, k {[g.k for g in sp.generations]}, "
        f"{int(sp.known_after[-1])}/{len(scenario.obstacles)} obstacles known at the end"
        + ("" if sp.reached_goal else f"; {sp.stop}")
    )
    if sp.replan_seconds:
        print(f"replan median {np.median(sp.replan_seconds) * 1e3:.3f} ms")
    from srhc_drake.analysis.studies.sensing import certify_sensing_plan

    cert = certify_sensing_plan(sc, sp, sampled=design is not None)
    doc["conditions"] = cert
    conds = {c: v for c, v in cert.items() if c != "all_hold"}
    print(
        "certificate (proven bounds; (14) against every obstacle; (19)"
        + (", (19s)" if design is not None else "")
        + " per plan"
        + ("; buffers: every recovery ball keeps δ, δ_W" if design is not None else "")
        + "):"
    )
    for c, v in conds.items():
        print(f"  {c:<9} {'holds' if v['holds'] else 'FAILS'}  smallest margin {v['margin']:.4g}")
    full_sc = dataclasses.replace(sc, sensing=SensingSettings(radius=0.0))
    try:
        if design is not None:
            fd = design_for_rate(full_sc, rate, u_max, risk=args.risk)
            full = fd.plan
            doc["sampled_design"] = {k: v for k, v in design.to_dict().items() if k != "domains"}
            doc["full_knowledge_sampled_design"] = fd.to_dict() | {
                "certified": fd.certificate(full_sc).holds
            }
        else:
            full = plan_scenario(full_sc)
        doc["full_knowledge"] = {"domains": len(full.domains), "k": full.k}
        print(
            f"with full knowledge{' (sampled-data design)' if design is not None else ''}: "
            f"{len(full.domains)} domains, k = {full.k:g}"
        )
    except PlanningError as exc:
        doc["full_knowledge"] = {"no_plan": str(exc)}
        print(f"with full knowledge: no plan ({exc})")
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(doc, indent=1, default=float), "--json")
    if args.png:  # the sensing plan: known and never-sensed obstacles, the whole workspace
        from srhc_drake.viz.sensing_figures import plot_sensing_plan

        plot_sensing_plan(sc, sp, args.png)
    ok = sp.reached_goal and all(v["holds"] for v in conds.values())
    return 0 if ok else 1


def run(args) -> int:
    from srhc_drake.analysis.checks.conditions import analyze_plan
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario.model import load_scenario

    if args.seed is not None:
        integer("--seed", args.seed, minimum=0)
    scenario = load_scenario(args.scenario)
    if scenario.sensing.radius > 0:
        return _run_sensing(args, scenario)
    from srhc_drake.cli.common import settings_from_args

    settings = settings_from_args(args, scenario, sampled_only=True)
    rate, u_max = settings.rate_hz, settings.design_u_max
    plan = plan_scenario(scenario, seed=args.seed)
    # a geodesic plan is computed whole (its windows are slices of it): nothing to replay
    geodesic = plan.method == "geodesic"
    times, replayed = (
        ([], list(plan.domains))
        if geodesic
        else replay_receding_horizon(scenario, plan, seed=args.seed)
    )
    if replayed != list(plan.domains):
        raise PlanningError(
            "replanning at the switches did not reproduce the full plan", condition="horizon"
        )
    if times:
        plan.replan_seconds_median = float(np.median(times))
    report = analyze_plan(scenario, plan)
    summary = report.to_dict()

    v_text = (
        f"geodesic V (grid {plan.navigation['resolution']:.3g}, path clearance "
        f"{plan.navigation['path_clearance']:.3g})"
        if geodesic
        else f"k = {plan.k:g} (beta scale {plan.beta_scale:.3g})"
    )
    print(
        f"scenario {plan.scenario_name}: {len(plan.domains)} domains, {v_text}, seed "
        f"{plan.seed}, path length {plan.stats.get('path_length', float('nan')):.3f}"
    )
    print(
        f"plan {plan.plan_seconds * 1e3:.2f} ms"
        + ("" if geodesic else " (k cached)" if plan.k_cached else " (including the choice of k)")
        + (f", replan median {plan.replan_seconds_median * 1e3:.3f} ms" if times else "")
    )
    head = f"{'i':>3} {'waypoint':>24} {'R':>7} {'eps':>7} " + " ".join(f"{c:>9}" for c in CONDS)
    print(head)
    s = np.asarray(plan.start)
    print(f"{0:>3} {np.array2string(s, precision=3, separator=', '):>24} {'start':>7}")
    for i, d in enumerate(plan.domains):
        cells = " ".join(f"{report.conditions[c].margins[i]:>9.4f}" for c in CONDS)
        ctr = np.array2string(d.center, precision=3, separator=", ")
        print(f"{i + 1:>3} {ctr:>24} {d.R:>7.3f} {d.eps:>7.3f} {cells}")
    print(report.table())

    design = None
    if rate is not None:
        from srhc_drake.sampled.design import design_for_rate

        design = design_for_rate(scenario, rate, u_max, t_max=settings.design_t_max,
                                 risk=settings.risk, seed=args.seed)  # fmt: skip
        print_design(design)
        dcert = design.certificate(scenario)
        print("certificate of the design's plan (the real scene; (19s): the closed ε-balls):")
        print(dcert.table())
        summary_design = dcert.to_dict()
    if args.json:
        doc = plan.to_json_dict(conditions=summary)
        if design is not None:
            doc["sampled_design"] = design.to_dict() | {"conditions": summary_design}
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(doc, indent=1), "--json")
    if args.png:
        from srhc_drake.viz.scene_figures import plot_plan

        plot_plan(scenario, plan, args.png, design=design)  # at a rate: the design's figure
    ok = all(summary[c]["holds"] for c in summary)
    if design is not None:  # a design that cannot guarantee progress is never certified
        ok = ok and all(summary_design[c]["holds"] for c in summary_design)
        ok = ok and design.unconditional["live"]
    return 0 if ok else 1
