"""The sensing study at a control rate: unknown obstacles, sampled-data execution, bounded input.

:func:`sampled_sensing_study` (``srhc sensing SCENE`` when the scene sets ``controller.rate_hz``
and ``controller.u_max``; docs/sensing.md, "At a control rate"):

1. the sampled-data design with sensing (:func:`srhc_drake.sampled.design.design_for_rate`): the
   buffers δ, δ_W and the recovery shell w of docs/sampled_data.md, and the domains of the sensing
   receding horizon replayed in the known world with every obstacle grown by δ + w and the
   workspace shrunk by δ_W + w, every ``B(x_i, R_i + w + δ)`` inside a sensed ball; its certificate
   (:func:`srhc_drake.analysis.studies.sensing.certify_sensing_plan` with ``sampled=True``: (14) against every
   obstacle, known or not, (19) and (19s) per generation, containment in the sensed balls, the
   buffers of every recovery ball);
2. the batch engine's sampled mode (:func:`srhc_drake.engine.sampled.simulate_design`) over that
   sequence of domains — the same for every run: the planner senses with the reached ε-ball and a
   recovery keeps its domain — with the collisions, outer exits, recoveries, lost and uncovered
   runs, time-outs, arrival and energy of :func:`srhc_drake.analysis.studies.sampled.row_of`, the risk statement
   of issue 12 (:func:`srhc_drake.analysis.studies.sampled.risk_statement`), the replans per run and the per-run
   verdicts (:func:`srhc_drake.analysis.studies.sensing.check_sensing_run`, per generation, ``sampled=True``);
3. the same, in the same study (same seed), for the full-knowledge sampled design of the scene
   (``sensing.radius = 0``), or the reason it has none;
4. ``drake_runs`` runs of the Drake sampled-data diagram (:func:`srhc_drake.diagrams.sampled.simulate_sampled`),
   whose controller asks the sensing receding horizon (with the design's pads) for the next
   window at every switch sample: collisions, outer exits, recoveries, lost samples, time-outs,
   arrival, energy, replans, whether each run went through the predicted domains, verdicts;
5. Drake against the batch engine (:func:`srhc_drake.analysis.studies.sensing.drake_vs_batch`: KS test and
   difference of means of the arrival time and the energy of the arrivals).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from srhc_drake.analysis.studies.montecarlo import summary
from srhc_drake.analysis.studies.sensing import (
    agreement_line,
    binomial_rate,
    certify_sensing_plan,
    check_sensing_run,
    drake_vs_batch,
)
from srhc_drake.core.errors import PlanningError
from srhc_drake.scenario import SensingSettings

__all__ = ["sampled_sensing_study", "format_sampled_study", "sampled_drake_records"]


def _navs(sp) -> list:
    return [g.nav for g in sp.generations]


def _replans(res) -> np.ndarray:
    """Per batch run, the plans after the first: one per domain made active after the first
    (the last domain index the run entered; a recovery keeps its domain and plans nothing)."""
    valid = res.seg_domain >= 0
    return np.where(valid, res.seg_domain, 0).max(axis=1).astype(float)


def batch_verdicts(res, scenario, sp) -> dict:
    """:func:`check_sensing_run` (sampled, cut by ``sp.generation``) on every batch path: how
    many runs pass every check, and per check how many fail or are not evaluated."""
    from srhc_drake.planning.verdicts import CHECKS

    fails = dict.fromkeys(CHECKS, 0)
    unchecked = dict.fromkeys(CHECKS, 0)
    ok = 0
    navs = _navs(sp)
    for i in range(res.n_paths):
        v = check_sensing_run(
            res.markov_string(i), scenario, navs, sampled=True, generation=sp.generation
        )
        ok += v["all_hold"]
        for c in v["failed"]:
            fails[c] += 1
        for c in v["unchecked"]:
            unchecked[c] += 1
    return {"runs": res.n_paths, "all_hold": int(ok), "fails": fails, "unchecked": unchecked}


def _batch(scenario, design, runs: int, seed: int, samples: dict | None, sp=None) -> dict:
    from srhc_drake.analysis.studies.sampled import row_of
    from srhc_drake.engine.sampled import simulate_design

    res = simulate_design(scenario, design, int(runs), int(seed))
    row = row_of(res, design)
    row["replans_per_run"] = summary(_replans(res))
    if sp is not None:
        t0 = time.perf_counter()
        row["verdicts"] = batch_verdicts(res, scenario, sp)
        row["verdicts"]["seconds"] = time.perf_counter() - t0
    if samples is not None:  # the arrivals' times and energies, for the Drake comparison
        samples.update(arrival_time=res.arrival_time[res.goal], energy=res.energy[res.goal])
    return row


def sampled_drake_records(scenario, design, seeds) -> list[dict]:
    """One record per Drake run (seeds ``seeds``) of the sampled-data diagram over ``design``
    (a design with sensing: the controller's horizon source is the sensing receding horizon,
    replanning at every switch sample): termination, clearance to every obstacle along the logged
    path, arrival time, energy, replans, shell entries (recoveries), lost samples, domains whose
    outer sphere the path crossed, whether the run went through the predicted domains (a prefix
    of them for a time-out), and the per-run verdicts."""
    from srhc_drake.diagrams.sampled import build_sampled_diagram, simulate_sampled

    nav = build_sampled_diagram(scenario, design=design)
    sp = design.plan
    predicted = np.array([d.center for d in sp.domains])
    navs = _navs(sp)
    out = []
    for seed in seeds:
        r = simulate_sampled(scenario, int(seed), nav=nav)
        W = np.array(r.waypoints).reshape(-1, predicted.shape[1])
        ms = r.markov
        v = check_sensing_run(ms, scenario, navs, sampled=True)
        out.append(
            {
                "seed": int(seed),
                "termination": ms.termination,
                "min_clearance": float(ms.min_clearance),
                "time": float(r.sim_time),
                "energy": float(sum(s.energy for s in ms.segments)),
                "replans": int(r.replans),
                "recoveries": int(r.recoveries),
                "lost": int(r.lost),
                "outer_exits": int(r.outer_exits),
                "predicted_domains": bool(
                    len(W) <= len(predicted) and np.array_equal(W, predicted[: len(W)])
                ),
                "verdicts_hold": bool(v["all_hold"]),
                "verdicts_failed": v["failed"],
            }
        )
    return out


def sampled_drake_summary(records: list[dict]) -> dict:
    """Counts (Clopper–Pearson), arrival time and energy of the arrivals, replans, recoveries."""
    runs = len(records)
    term = np.array([r["termination"] for r in records])
    clear = np.array([r["min_clearance"] for r in records])
    goal = term == "goal"

    def col(k):
        return np.array([r[k] for r in records], float)

    failed = sorted({c for r in records for c in r["verdicts_failed"]})
    return {
        "runs": runs,
        "collisions": binomial_rate(int((clear < 0).sum()), runs),
        "timeouts": binomial_rate(int((term == "timeout").sum()), runs),
        "arrivals": binomial_rate(int(goal.sum()), runs),
        "outer_exits": binomial_rate(int((col("outer_exits") > 0).sum()), runs),
        "recoveries": binomial_rate(int((col("recoveries") > 0).sum()), runs),
        "recovery_entries_per_run": float(np.mean(col("recoveries"))) if runs else float("nan"),
        "lost": binomial_rate(int((col("lost") > 0).sum()), runs),
        "arrival_time": summary(col("time")[goal]),
        "energy": summary(col("energy")[goal]),
        "replans_per_run": summary(col("replans")),
        "runs_through_predicted_domains": int(sum(r["predicted_domains"] for r in records)),
        "verdicts_all_hold": int(sum(r["verdicts_hold"] for r in records)),
        "verdicts_failed": failed,
        "min_clearance": float(np.min(clear)) if runs else float("nan"),
    }


def _plan_doc(scenario, design, cond) -> dict:
    sp = design.plan
    return {
        "domains": len(sp.domains),
        "reached_goal": sp.reached_goal,
        "stop": sp.stop,
        "replans_per_run": sp.replans,
        "new_obstacle_replans_per_run": sp.new_obstacle_replans,
        "generations": len(sp.generations),
        "k": [g.k for g in sp.generations],
        "known_obstacles": int(sp.known_after[-1]),
        "obstacles": len(scenario.obstacles),
        "pad": [sp.pad, sp.pad_workspace],
        "replan_ms_median": float(np.median(sp.replan_seconds) * 1e3),
        "certificate": cond,
        "certified": cond["all_hold"],
    }


def sampled_sensing_study(
    scenario, *, runs: int = 10_000, drake_runs: int = 0, seed: int = 0
) -> dict:
    """The study of the module docstring at the scene's ``controller.rate_hz`` and ``u_max``
    (time limit and the bound's horizon ``simulation.t_max``, risk target 10⁻³)."""
    from srhc_drake.sampled.design import design_for_rate

    t0 = time.perf_counter()
    from srhc_drake.scenario.settings import ControlSettings

    st = ControlSettings.resolve(scenario)  # the scenario's rate and bound, resolved once
    rate, u_max = float(st.rate_hz or 0.0), float(st.u_max or 0.0)
    design = design_for_rate(scenario, rate, u_max)
    cond = certify_sensing_plan(scenario, design.plan, sampled=True)
    out = {
        "scenario": scenario.name,
        "sensing_radius": design.sensing_plan.radius,
        "rate_hz": rate,
        "u_max": u_max,
        "t_max": design.t_max,
        "seed": int(seed),
        "design": {k: v for k, v in design.to_dict().items() if k != "domains"},
        "sensing_plan": _plan_doc(scenario, design, cond),
    }
    samples: dict = {}
    out["sensing_batch"] = _batch(scenario, design, runs, seed, samples, design.plan)
    full_sc = dataclasses.replace(scenario, sensing=SensingSettings(radius=0.0))
    try:
        fd = design_for_rate(full_sc, rate, u_max)
        fc = fd.certificate(full_sc)
        out["full_knowledge_plan"] = {
            "domains": len(fd.plan.domains),
            "k": fd.full_plan.k,
            "certified": bool(fc.holds),
            "buffer": fd.buffer,
            "shell": fd.shell,
            "risk_bound": fd.risk_bound,
        }
        out["full_knowledge_batch"] = _batch(full_sc, fd, runs, seed, None)
    except PlanningError as exc:
        out["full_knowledge_plan"] = {"no_plan": str(exc)}
        out["full_knowledge_batch"] = None
    out["drake"] = None
    out["drake_vs_batch"] = None
    if drake_runs > 0:
        t1 = time.perf_counter()
        records = sampled_drake_records(scenario, design, range(int(seed), int(seed) + drake_runs))
        out["drake"] = sampled_drake_summary(records)
        out["drake"]["seconds"] = time.perf_counter() - t1
        out["drake_vs_batch"] = drake_vs_batch(records, samples)
    out["seconds"] = time.perf_counter() - t0
    return out


def _line(name: str, b: dict | None) -> str:
    if b is None:
        return f"{name:<26} (none)"
    at, en = b["arrival_time"], b["energy"]
    coll = b["collisions"]
    coll = coll["count"] if isinstance(coll, dict) else coll
    goal = b["arrivals"]["count"] if "arrivals" in b else b["goal"]["count"]
    timeouts = b["timeouts"]["count"] if isinstance(b["timeouts"], dict) else b["timeouts"]
    return (
        f"{name:<26} runs {b['runs']:>6}  collisions {coll}  outer-sphere crossed "
        f"{b['outer_exits']['count']}  recovering {b['recoveries']['count']} "
        f"({b['recovery_entries_per_run']:.3g} entries/run)  lost {b['lost']['count']}  "
        f"time-outs {timeouts}  arrived {goal}  T {at['mean']:.4g} ± {at['se']:.2g}  "
        f"energy {en['mean']:.4g} ± {en['se']:.2g}  replans/run {b['replans_per_run']['mean']:.3g}"
    )


def format_sampled_study(out: dict) -> str:
    """A short text report of :func:`sampled_sensing_study`."""
    from srhc_drake.analysis.studies.sampled import risk_lines

    sp, d = out["sensing_plan"], out["design"]
    lines = [
        f"{out['scenario']} at {out['rate_hz']:g} Hz, ‖u‖ ≤ {out['u_max']:g}, t_max "
        f"{out['t_max']:g} s: buffer δ {d['buffer']:.3f} (workspace {d['buffer_workspace']:.3f}), "
        f"shell w {d['shell']:.3f}; sensing radius {out['sensing_radius']:g}; plan with sensing "
        f"{sp['domains']} domains, {sp['replans_per_run']} replans ({sp['generations']} "
        f"generations, k {sp['k']}), {sp['known_obstacles']}/{sp['obstacles']} obstacles known "
        f"at the goal, certified (with (19s), buffers): {sp['certified']}",
    ]
    b = out["sensing_batch"]
    lines.append(_line("batch, sensing", b))
    lines += ["  " + s for s in risk_lines(b["risk_statement"])]
    v = b.get("verdicts")
    if v is not None:
        bad = {k: c for k, c in v["fails"].items() if c}
        lines.append(f"  per-run verdicts: {v['all_hold']}/{v['runs']} pass every check {bad}")
    fk = out["full_knowledge_plan"]
    if "no_plan" in fk:
        lines.append(f"{'full knowledge':<26} no sampled design: {fk['no_plan']}")
    else:
        lines.append(_line(f"batch, full ({fk['domains']} dom.)", out["full_knowledge_batch"]))
    dk = out["drake"]
    if dk is not None:
        lines.append(_line("Drake, sensing", dk))
        lines.append(
            f"{'':<26} through the predicted domains {dk['runs_through_predicted_domains']}/"
            f"{dk['runs']}; verdicts {dk['verdicts_all_hold']}/{dk['runs']}"
        )
    if (line := agreement_line(out.get("drake_vs_batch"))) is not None:
        lines.append(line)
    return "\n".join(lines)
