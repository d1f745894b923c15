"""The check of ``srhc plan SCENARIO``: a scenario's plan with every condition, as one result.

:func:`check_plan` runs :func:`srhc_drake.planning.plan_selection.plan_scenario` (navigation
function with automatic k, randomized receding-horizon path, waypoints and radii), replays the
receding horizon (:func:`replay_receding_horizon`: ``start`` and one ``replan`` per nominal
switch, from a point on each reached ε-sphere) to time the replans and to check that they
reproduce the full plan, and certifies the plan (:func:`srhc_drake.analysis.checks.conditions.
analyze_plan`: the margins of (5), (14), (15), (16), (19) per domain). With a control rate (the
resolved ``ControlSettings.rate_hz``) it adds the sampled-data design
(:func:`srhc_drake.sampled.design.design_for_rate`) and its certificate against the real scene
with (19s) (``SampledDesign.certificate``).

With sensing (``sensing.radius > 0``, docs/sensing.md) :func:`check_sensing_plan` checks the plan
of the sensing receding horizon instead (or, with a rate, the sampled-data design with sensing),
its certificate against every obstacle (:func:`srhc_drake.analysis.studies.sensing.
certify_sensing_plan`) and the full-knowledge plan's size beside it.

Each returns a :class:`PlanResult`: ``to_json()`` (the ``--json`` document: the plan's
``to_json_dict`` with ``conditions``, ``sampled_design``, ...), ``text()`` (the printed report),
``verdict`` and ``exit_status``: 1 when a condition fails, when a design's certificate fails or
the design is not live (docs/sampled_data.md §8), or when a sensing plan stops short of the goal.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from srhc_drake.analysis.studies.verdict import Report
from srhc_drake.core.errors import PlanningError

if TYPE_CHECKING:
    from srhc_drake.planning.plan import Plan
    from srhc_drake.planning.sensing import SensingPlan
    from srhc_drake.sampled.design import SampledDesign
    from srhc_drake.scenario import Scenario
    from srhc_drake.scenario.settings import ControlSettings

__all__ = [
    "CONDS",
    "PlanResult",
    "check_plan",
    "check_sensing_plan",
    "design_lines",
    "replay_receding_horizon",
]

#: the conditions whose per-domain margins the report tabulates
CONDS = ("(5)", "(14)", "(15)", "(16)", "(19)")


@dataclass
class PlanResult(Report):
    """The checked plan: ``plan`` (a :class:`~srhc_drake.planning.plan.Plan` or, with sensing, a
    :class:`~srhc_drake.planning.sensing.SensingPlan`), the sampled-data ``design`` (None
    without a control rate), the ``scenario`` planned (with the planner's seed), the document,
    the printed lines and the reasons it fails."""

    scenario: Scenario | None = None
    plan: Plan | SensingPlan | None = None
    design: SampledDesign | None = None


def design_lines(design: SampledDesign) -> list[str]:
    """The sampled-data design: buffers, shell, M per domain and the proven risk bound."""
    d = design
    lines = [
        f"\nsampled-data design at {d.rate_hz:g} Hz (Δ = {d.period:g} s), ‖u‖ ≤ {d.u_max:g}: "
        f"{len(d.plan.domains)} domains planned with buffer {d.buffer:.4f} (workspace "
        f"{d.buffer_workspace:.4f}) + recovery shell {d.shell:.4f} outside every outer sphere",
        f"{'i':>3} {'centre':>24} {'R':>7} {'eps':>7} {'M':>7} {'p_out':>7}",
    ]
    for i, (dom, M, p) in enumerate(zip(d.plan.domains, d.M, d.outer_exit, strict=True)):
        ctr = np.array2string(dom.center, precision=3, separator=", ")
        lines.append(f"{i + 1:>3} {ctr:>24} {dom.R:>7.3f} {dom.eps:>7.3f} {M:>7.3f} {p:>7.3f}")
    lines.append(
        f"proven bound: P(collision within one period) ≤ {d.step_risk:.3g}; per run of at most "
        f"{d.t_max:g} s ({d.periods} periods): P(collision, every sample covered) ≤ "
        f"{d.risk_bound:.3g}" + ("" if d.feasible else f" (target {d.risk_target:g} does not fit)")
    )
    lines.append(
        "this is not P(collision): P(collision) ≤ that bound + P(a sample uncovered), and the "
        "unconditional ledger bound E[Σ sample_risk] — both measured by "
        + ("'srhc sensing SCENARIO'" if d.sensing else "'srhc montecarlo SCENARIO --rate HZ'")
        + " (docs/sampled_data.md §5)"
    )
    ub = d.unconditional
    qs = f", time penalty q = {d.time_penalty:g} (§10)" if d.time_penalty else ""
    if not ub.get("computed", True):
        lines.append(f"unconditional (a priori, §8): {ub['reason']}")
        return lines
    lines.append(
        f"unconditional (a priori, no coverage condition, §8{qs}): P(collision) ≤ B = {ub['B']:.3g} "
        f"(lost samples {ub['lost']:.3g}); liveness: P(time-out before {d.t_max:g} s) ≤ "
        f"{ub['timeout']:.3g}, mean arrival ≤ {ub['mean_arrival_bound']:.3g} s"
        + ("" if ub["live"] else f" — NOT LIVE (target {ub['liveness_target']:g}): not certified")
    )
    return lines


def replay_receding_horizon(
    scenario: Scenario, plan: Plan, *, seed: int | None = None
) -> tuple[list[float], list]:
    """Replay start/replan at every nominal switch; returns (replan seconds list, domains).

    The state passed to ``replan`` is a point on the reached ε-sphere (not its centre).
    """
    from srhc_drake.planning.receding_horizon import RecedingHorizon

    rh = RecedingHorizon(
        scenario,
        seed=plan.seed if seed is None else seed,
        nav=plan.navigation_function(),
        nav_evidence=plan.navigation,
    )
    domains = list(rh.start(plan.start))
    times = []
    e = np.zeros(plan.n)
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


def check_plan(
    scenario: Scenario, settings: ControlSettings, seed: int | None = None
) -> PlanResult:
    """The plan of ``scenario`` (planner ``seed``, default the scenario's), its replayed receding
    horizon and certificate, and at a control rate (``settings``) the sampled-data design with
    its certificate (module docstring). PlanningError when the replans do not reproduce the plan."""
    from srhc_drake.analysis.checks.conditions import analyze_plan
    from srhc_drake.planning.plan_selection import plan_scenario

    plan = plan_scenario(scenario, seed=seed)
    # a geodesic plan is computed whole (its windows are slices of it): nothing to replay
    geodesic = plan.method == "geodesic"
    times, replayed = (
        ([], list(plan.domains)) if geodesic else replay_receding_horizon(scenario, plan, seed=seed)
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
    lines = [
        f"scenario {plan.scenario_name}: {len(plan.domains)} domains, {v_text}, seed "
        f"{plan.seed}, path length {plan.stats.get('path_length', float('nan')):.3f}",
        f"plan {plan.plan_seconds * 1e3:.2f} ms"
        + ("" if geodesic else " (k cached)" if plan.k_cached else " (including the choice of k)")
        + (f", replan median {plan.replan_seconds_median * 1e3:.3f} ms" if times else ""),
        f"{'i':>3} {'waypoint':>24} {'R':>7} {'eps':>7} " + " ".join(f"{c:>9}" for c in CONDS),
        f"{0:>3} {np.array2string(np.asarray(plan.start), precision=3, separator=', '):>24} "
        f"{'start':>7}",
    ]
    for i, d in enumerate(plan.domains):
        cells = " ".join(f"{report.conditions[c].margins[i]:>9.4f}" for c in CONDS)
        ctr = np.array2string(d.center, precision=3, separator=", ")
        lines.append(f"{i + 1:>3} {ctr:>24} {d.R:>7.3f} {d.eps:>7.3f} {cells}")
    lines.append(report.table())
    reasons = [f"condition {c} fails" for c in summary if not summary[c]["holds"]]
    doc = plan.to_json_dict(conditions=summary)

    design = None
    if settings.rate_hz is not None:
        from srhc_drake.sampled.world_design import design_at_rate

        design = design_at_rate(scenario, settings.rate_hz, settings.design_u_max,
                                t_max=settings.design_t_max, risk=settings.risk, seed=seed)  # fmt: skip
        lines += design_lines(design)
        dcert = design.certificate(scenario)
        lines.append(
            "certificate of the design's plan (the real scene; (19s): the closed ε-balls):"
        )
        lines.append(dcert.table())
        summary_design = dcert.to_dict()
        doc["sampled_design"] = design.to_dict() | {"conditions": summary_design}
        # a design that cannot guarantee progress is never certified
        reasons += [
            f"the design's condition {c} fails"
            for c in summary_design
            if not summary_design[c]["holds"]
        ]
        if not design.unconditional.get("live", True):  # a World design has no radial chain
            reasons.append("the design is not live")
    return PlanResult(
        doc=doc, lines=lines, reasons=tuple(reasons), scenario=scenario, plan=plan, design=design
    )


def check_sensing_plan(
    scenario: Scenario, settings: ControlSettings, seed: int | None = None
) -> PlanResult:
    """A scene with sensing (docs/sensing.md): the domains of the sensing receding horizon
    (switches replayed) or, at a control rate (``settings``), the sampled-data design with
    sensing; their certificate against every obstacle; and the full-knowledge plan's size for
    comparison (or why it has none). ``seed``: the planner's (default the scenario's)."""
    from srhc_drake.analysis.studies.sensing import certify_sensing_plan
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.planning.sensing import plan_with_sensing
    from srhc_drake.sampled.design import design_for_rate
    from srhc_drake.scenario import SensingSettings

    sc = scenario if seed is None else dataclasses.replace(scenario, seed=seed)
    settings.refuse("t_max", why="with sensing the design's horizon is simulation.t_max")
    rate, u_max, risk = settings.rate_hz, settings.design_u_max, settings.risk
    lines: list[str] = []
    design = None
    if rate is not None:  # the sampled-data design with sensing (docs/sensing.md)
        design = design_for_rate(sc, rate, u_max, risk=risk)
        sp = design.sensing_plan
        lines += [*design_lines(design), ""]
    else:
        sp = plan_with_sensing(sc)
    doc = sp.to_json_dict()
    lines.append(
        f"scenario {scenario.name}: sensing radius {sp.radius:g}; {len(sp.domains)} domains, "
        f"{sp.replans} replans ({sp.new_obstacle_replans} after a new obstacle), "
        f"{len(sp.generations)} plans, k {[g.k for g in sp.generations]}, "
        f"{int(sp.known_after[-1])}/{len(scenario.obstacles)} obstacles known at the end"
        + ("" if sp.reached_goal else f"; {sp.stop}")
    )
    if sp.replan_seconds:
        lines.append(f"replan median {np.median(sp.replan_seconds) * 1e3:.3f} ms")
    cert = certify_sensing_plan(sc, sp, sampled=design is not None)
    doc["conditions"] = cert
    conds = {c: v for c, v in cert.items() if c != "all_hold"}
    lines.append(
        "certificate (proven bounds; (14) against every obstacle; (19)"
        + (", (19s)" if design is not None else "")
        + " per plan"
        + ("; buffers: every recovery ball keeps δ, δ_W" if design is not None else "")
        + "):"
    )
    for c, v in conds.items():
        lines.append(
            f"  {c:<9} {'holds' if v['holds'] else 'FAILS'}  smallest margin {v['margin']:.4g}"
        )
    full_sc = dataclasses.replace(sc, sensing=SensingSettings(radius=0.0))
    try:
        if design is not None:
            assert rate is not None  # a design is made at a rate
            fd = design_for_rate(full_sc, rate, u_max, risk=risk)
            full = fd.full_plan
            doc["sampled_design"] = {k: v for k, v in design.to_dict().items() if k != "domains"}
            doc["full_knowledge_sampled_design"] = fd.to_dict() | {
                "certified": fd.certificate(full_sc).holds
            }
        else:
            full = plan_scenario(full_sc)
        doc["full_knowledge"] = {"domains": len(full.domains), "k": full.k}
        lines.append(
            f"with full knowledge{' (sampled-data design)' if design is not None else ''}: "
            f"{len(full.domains)} domains, k = {full.k:g}"
        )
    except PlanningError as exc:
        doc["full_knowledge"] = {"no_plan": str(exc)}
        lines.append(f"with full knowledge: no plan ({exc})")
    reasons = [] if sp.reached_goal else [f"the sensing plan stops short of the goal ({sp.stop})"]
    reasons += [f"condition {c} fails" for c, v in conds.items() if not v["holds"]]
    return PlanResult(
        doc=doc, lines=lines, reasons=tuple(reasons), scenario=sc, plan=sp, design=design
    )
