"""The report of one Drake run (``srhc run``): :func:`run_report` → :class:`RunReport`.

The document (``report.json``; keys in cli/run.py's docstring and docs/): the outcome of the run
(``reached_goal``, ``collided``: the logged path left the free space, smallest clearance ≤ 0;
``outer_exits``, ``recoveries``, ``switches``, ``arrival_time``, ``control_energy``
∫ ½ uᵀ a⁻¹ u dt, ``min_clearance``, ``max_switch_deviation`` = max |‖x_switch − x_i‖ − ε_i|), the
Markov string, the simulation figures, and the per-run verdicts:
:func:`srhc_drake.planning.verdicts.check_run` against the plan's V or, with sensing, per
generation of the plan (:func:`srhc_drake.analysis.studies.sensing.check_sensing_run`; V changes
when a new obstacle is known). A run at a control rate adds the rate, the samples, the lost
samples, the largest ‖u‖ and, with a design, its proven risk bound and the design; a vehicle adds
its own figures (``vehicle``: the robot's ``report(result)``).

:attr:`RunReport.verdict` fails (exit status 1) unless the run reached the goal without a
collision (of the point or of the robot's body) and, where they were checked, every per-run
verdict holds; :meth:`RunReport.text` is ``srhc run --summary``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from srhc_drake.analysis.studies.verdict import Report, Verdict

if TYPE_CHECKING:
    from srhc_drake.planning.plan import Plan
    from srhc_drake.scenario import Scenario

__all__ = ["RunReport", "run_report"]


def _num(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass
class RunReport(Report):
    """One run's report: the document, the ``plan`` the trajectory figure shows (None: none)."""

    plan: Plan | None = None

    @property
    def verdict(self) -> Verdict:
        r, why = self.doc, []
        if not r["reached_goal"]:
            why.append(f"the run ended by {r['termination']}, not at the goal")
        if r["collided"]:
            why.append("the path left the free space")
        if r.get("body_collided"):
            why.append("the robot's body touched an obstacle")
        v = r.get("verdicts")
        if v is not None and not v.get("all_hold", True):
            why.append(f"verdicts failed: {', '.join(v.get('failed') or []) or '-'}")
        return Verdict(tuple(why))

    def set_files(self, **paths: str) -> None:
        """Name the files written for the run (``files`` of the document: report, trajectory,
        replay)."""
        self.doc["files"] = dict(paths)

    def text(self) -> str:
        """``srhc run --summary``: the outcome, the figures and the files, a few lines."""
        r = self.doc
        v = r.get("verdicts")
        rate = ""
        if "rate_hz" in r:
            bound = f", ‖u‖ ≤ {r['u_max']:g}" if r.get("u_max") else ", no input bound"
            rate = f" at {r['rate_hz']:g} Hz{bound}"
        lines = [
            f"srhc run {r['scenario']} (controller {r['controller']}{rate}, seed {r['seed']}):",
            f"  outcome        {r['termination']}"
            + (f" at t = {r['arrival_time']:.3f} s" if r["arrival_time"] is not None else ""),
            f"  switches       {r['switches']}   outer exits {r['outer_exits']}   "
            f"recoveries {r['recoveries']}",
            f"  energy         {r['control_energy']:.4g}   min clearance {r['min_clearance']:.4g}",
            f"  switch error   {r['max_switch_deviation']:.3g} (largest |‖x − x_i‖ − ε_i| at a "
            "switch)",
            f"  speed          {r['real_time_factor']:.2f} simulated s per wall s",
        ]
        if "rate_hz" in r:
            lines.insert(
                3,
                f"  samples        {r['samples']}   lost {r['lost']}   largest ‖u‖ {r['max_u']:.4g}"
                + (
                    f"   P(collision, every sample covered) ≤ {r['risk_bound']:.3g} (proven; "
                    f"P(collision) itself: {r.get('risk_study', 'srhc montecarlo --rate')})"
                    if "risk_bound" in r
                    else ""
                ),
            )
        if "body_min_clearance" in r:
            lines.append(
                f"  {r['robot']:<14} body clearance {r['body_min_clearance']:.4g} m "
                f"(footprint margin {r['footprint_margin']:g} m), final pose "
                + ", ".join(f"{p:.3g}" for p in r["final_pose"])
            )
        if v is not None:
            verdict = "all hold" if v["all_hold"] else f"failed: {', '.join(v['failed']) or '-'}"
            lines.append(f"  verdicts       {verdict}")
        f = r.get("files", {})
        lines += [
            f"  report         {f.get('report')}",
            f"  trajectory     {f.get('trajectory')}",
            f"  replay         {f.get('replay')}",
        ]
        return "\n".join(lines)


def outcome(result: Any, scenario: Scenario) -> dict:
    """The outcome of one :class:`~srhc_drake.diagrams.builder.SimulationResult` (or a sampled
    one) and its Markov string (module docstring)."""
    ms = result.markov
    outer = getattr(result, "outer_exits", None)
    if outer is None:
        outer = sum(1 for s in ms.segments if s.exit == "outer")
    return {
        "scenario": scenario.name,
        "seed": result.seed,
        "controller": result.variant,
        "reached_goal": ms.termination == "goal",
        "collided": bool(ms.min_clearance <= 0.0),
        "termination": ms.termination,
        "outer_exits": outer,
        "recoveries": int(result.recoveries),
        "switches": int(ms.switches),
        "arrival_time": _num(ms.arrival_time),
        "control_energy": _num(ms.energy),
        "min_clearance": _num(ms.min_clearance),
        "max_switch_deviation": _num(result.max_switch_deviation),
        "replans": int(result.replans),
        "sim_seconds": _num(result.sim_time),
        "wall_seconds": _num(result.wall_time),
        "real_time_factor": _num(result.real_time_factor),
        "samples": len(result.t),
        "markov_string": ms.to_dict(),
    }


def _sensing(doc: dict, result: Any, scenario: Scenario, rh: Any, *, sampled: bool) -> None:
    """With sensing: replans, generations and known obstacles; the verdicts per generation."""
    from srhc_drake.analysis.studies.sensing import check_sensing_run

    doc["sensing"] = {
        "radius": rh.sensing.radius,
        "replans": rh.replans,
        "new_obstacle_replans": rh.new_obstacle_replans,
        "generations": len(rh.generations),
        "k": [g.k for g in rh.generations],
        "known_obstacles": int(rh.sensing.known.sum()),
        "obstacles": len(scenario.obstacles),
    }
    navs = [g.nav for g in rh.generations]
    doc["verdicts"] = check_sensing_run(result.markov, scenario, navs, sampled=sampled)


def _verdicts(result: Any, scenario: Scenario, V: Any, *, sampled: bool) -> dict:
    from srhc_drake.planning.verdicts import check_run

    return check_run(
        result.markov, scenario=scenario, V=V, sphere_tol=1e-6, sampled=sampled
    ).to_dict()


def run_report(
    result: Any,
    scenario: Scenario,
    nav: Any,
    *,
    build_seconds: float,
    vehicle: dict,
    rate_hz: float | None = None,
) -> RunReport:
    """The report of one run (module docstring) of the diagram ``nav`` (a
    :class:`~srhc_drake.diagrams.builder.NavigationDiagram`, or with ``rate_hz`` a
    :class:`~srhc_drake.diagrams.sampled.SampledDiagram`) whose simulation gave ``result``;
    ``vehicle``: the robot's own figures; ``build_seconds``: the time to build the diagram."""
    if rate_hz is None:
        return _continuous(result, scenario, nav, build_seconds, vehicle)
    return _sampled(result, scenario, nav, build_seconds, vehicle, float(rate_hz))


def _continuous(
    result: Any, scenario: Scenario, nav: Any, build_seconds: float, vehicle: dict
) -> RunReport:
    rh = getattr(nav.planner.source, "rh", None)
    doc = outcome(result, scenario)
    V = getattr(rh, "nav", None)
    values = getattr(rh, "values", None)  # a geodesic horizon: one V per generation
    if values and len(values) == 1 + int(getattr(result, "recoveries", -1)):
        V = list(values)
    doc["verdicts"] = _verdicts(result, scenario, V, sampled=False)
    doc["build_seconds"] = build_seconds
    if getattr(rh, "generations", None) is not None:  # sensing (docs/sensing.md)
        _sensing(doc, result, scenario, rh, sampled=False)
    doc.update(vehicle)
    return RunReport(doc=doc, plan=rh.plan() if rh is not None else None)


def _sampled(
    result: Any, scenario: Scenario, nav: Any, build_seconds: float, vehicle: dict, rate: float
) -> RunReport:
    from srhc_drake.planning.certificate import plan_value_function

    design, plan = nav.design, nav.plan
    plan = plan if hasattr(plan, "navigation_function") else None
    # a sampled switch state lies in the closed ε-ball (checked with sampled=True), and the V of
    # the check is the design's, for which its certificate proves (19s) (docs/sampled_data.md §3)
    doc = outcome(result, scenario)
    if design is not None and design.sensing:  # verdicts per generation (docs/sensing.md)
        _sensing(doc, result, scenario, getattr(nav.controller.source, "rh", None), sampled=True)
    else:
        if design is not None:
            V = design.value_function(scenario)
        else:
            V = plan_value_function(scenario, plan) if plan is not None else None
        doc["verdicts"] = _verdicts(result, scenario, V, sampled=True)
    doc["build_seconds"] = build_seconds
    doc.update(vehicle)
    doc.update(
        rate_hz=rate,
        u_max=_num(result.u_max) if math.isfinite(result.u_max) else None,
        samples=int(result.samples),
        lost=int(result.lost),
        max_u=_num(result.max_u),
        noise_period=float(nav.noise_period),
    )
    if design is not None:
        study = (
            "'srhc sensing SCENARIO'" if design.sensing else "'srhc montecarlo SCENARIO --rate HZ'"
        )
        doc["risk_bound"] = float(design.risk_bound)
        doc["risk_bound_meaning"] = (
            "P(collision and every sample covered); P(collision) ≤ risk_bound + P(uncovered) and "
            "≤ E[ledger]: measured by " + study
        )
        doc["risk_study"] = "srhc sensing" if design.sensing else "srhc montecarlo --rate"
        doc["design"] = {k: v for k, v in design.to_dict().items() if k != "domains"}
    return RunReport(doc=doc, plan=plan)
