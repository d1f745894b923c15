"""Monte Carlo study of a scene with sensing beside the full-knowledge plan of the same scene.

:func:`sensing_study` (docs/sensing.md):

1. :func:`srhc_drake.planning.sensing.plan_with_sensing` replays the switches with sensing: the sequence of
   domains every run of the exact law goes through (the planner senses with the reached ε-ball,
   so the sequence does not depend on the run), with its replans and generations, and its
   certificate (:func:`certify_sensing_plan`: proven bounds; (14) against every obstacle, known
   or not; (19) per generation; containment in the sensed balls);
2. the batch engine runs ``runs`` paths of the exact law over that sequence, measuring each path's
   clearance to **every** obstacle of the world: collisions (clearance < 0), outer exits,
   time-outs (``t_max``), arrivals, arrival time and control energy of the arrivals;
3. the same, in the same study (same seed), over the full-knowledge plan
   (:func:`srhc_drake.planning.plan_selection.plan_scenario` of the scene with ``sensing.radius = 0``), or the
   reason it has none;
4. ``drake_runs`` runs of the Drake diagram, whose planner replans live at every switch with
   :class:`srhc_drake.planning.sensing.SensingRecedingHorizon`: collisions, outer exits, time-outs,
   arrivals, arrival time, energy, replans, and whether each run went through the predicted
   domains;
5. the agreement of the two simulators (:func:`drake_vs_batch`: KS test and difference of means
   of the arrival time and the energy), and in each simulator the energy minus its exact mean
   given the entry states, Σ_i −log g_i(x_entry,i) (:func:`entry_cost`), a check of the energy
   integration that needs no second simulator (docs/sensing.md, "Drake and the batch engine").

Rates come with Clopper–Pearson 95 % intervals, means with standard errors.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.analysis.studies.montecarlo import clopper_pearson, summary
from srhc_drake.core.errors import PlanningError
from srhc_drake.engine.api import simulate_batch
from srhc_drake.exitlaw.closed_form import radial_hitting_probability
from srhc_drake.planning.sensing import plan_with_sensing
from srhc_drake.scenario import SensingSettings

if TYPE_CHECKING:
    from srhc_drake.core.markov import Segment

__all__ = [
    "sensing_study",
    "format_study",
    "check_sensing_run",
    "certify_sensing_plan",
    "drake_vs_batch",
    "entry_cost",
    "binomial_rate",
]


def binomial_rate(k: int, n: int) -> dict:
    """``{"count": k, "n": n, "rate": k/n, "ci95": [lo, hi]}``: an event seen in k of n runs, with
    its two-sided 95 % Clopper–Pearson interval (nan for n = 0). The sensing studies' rate rows."""
    lo, hi = clopper_pearson(int(k), int(n)) if n > 0 else (float("nan"), float("nan"))
    return {"count": int(k), "n": int(n), "rate": k / n if n else float("nan"), "ci95": [lo, hi]}


def entry_cost(center, eps: float, R: float, x_entry) -> np.ndarray:
    """I(x_entry) = −log g(x_entry) of the domain (center, ε, R) for entry states (..., n): the
    exact mean control energy of the segment given its entry (Doob h-transform: E[∫ ½ uᵀa⁻¹u dt]
    = KL = −log g(x_0) for the exact law, docs/sensing.md "Drake and the batch engine"). The radius
    is clipped to [ε, R] (an entry is on the previous ε-sphere, inside the domain by (15))."""
    x = np.asarray(x_entry, float)
    r = np.clip(np.linalg.norm(x - np.asarray(center, float), axis=-1), eps, R)
    with np.errstate(divide="ignore"):
        return -np.log(radial_hitting_probability(r, eps, R, x.shape[-1]))


def _batch_expected_energy(res) -> np.ndarray:
    """Per path, Σ over its segments of :func:`entry_cost` (the energy it should have on average
    given where it entered each domain)."""
    out = np.zeros(res.n_paths)
    valid = res.valid()
    for s in range(res.seg_domain.shape[1]):
        rows = np.nonzero(valid[:, s])[0]
        for d in np.unique(res.seg_domain[rows, s]):
            sel = rows[res.seg_domain[rows, s] == d]
            out[sel] += entry_cost(res.centers[d], res.eps[d], res.R[d], res.seg_x_entry[sel, s])
    return out


def _batch(scenario, domains, runs: int, seed: int, samples: dict | None = None) -> dict:
    truth = (scenario.obstacle_centers, scenario.obstacle_radii)
    s = scenario.isotropic_scale()
    t0 = time.perf_counter()
    res = simulate_batch(
        domains,
        scenario.start_array,
        n_paths=int(runs),
        seed=int(seed),
        variant="exact",
        s=s,
        t_max=float(scenario.simulation.t_max),
        dt_max=float(scenario.simulation.dt_max),
        obstacles=truth,
        workspace=(scenario.workspace_center, float(scenario.workspace.radius)),
    )
    goal = res.goal
    collide = res.min_clearance < 0
    if samples is not None:  # the arrivals' times and energies, for the Drake comparison
        samples.update(arrival_time=res.arrival_time[goal], energy=res.energy[goal])
    return {
        "runs": int(runs),
        "domains": len(domains),
        "collisions": binomial_rate(int(collide.sum()), runs),
        "outer_exits": binomial_rate(int(res.outer.sum()), runs),
        "timeouts": binomial_rate(int(res.timeout.sum()), runs),
        "arrivals": binomial_rate(int(goal.sum()), runs),
        "arrival_time": summary(res.arrival_time[goal]),
        "energy": summary(res.energy[goal]),
        "energy_minus_expected": summary((res.energy - _batch_expected_energy(res))[goal]),
        "min_clearance": float(np.min(res.min_clearance)),
        "seconds": time.perf_counter() - t0,
    }


def drake_records(scenario, sp, seeds, nav=None) -> list[dict]:
    """One record per Drake run (seeds ``seeds``) of the diagram that replans live with sensing:
    termination, measured clearance to every obstacle, arrival time, energy, replans, whether it
    went through the domains of ``sp`` (the :class:`~srhc_drake.planning.sensing.SensingPlan`)."""
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate

    if nav is None:
        nav = build_navigation_diagram(scenario, controller="exact")
    predicted = np.array([d.center for d in sp.domains])
    out = []
    for seed in seeds:
        r = simulate(scenario, int(seed), nav=nav)
        W = np.array(r.waypoints)
        segs = r.markov.segments
        out.append(
            {
                "seed": int(seed),
                "termination": r.termination,
                "min_clearance": float(r.markov.min_clearance),
                "time": float(r.sim_time),
                "energy": float(sum(s.energy for s in segs)),
                "expected_energy": float(
                    sum(entry_cost(s.center, s.eps, s.R, s.x_entry) for s in segs)
                ),
                "replans": int(r.replans),
                "predicted_domains": bool(
                    W.shape == predicted.shape and np.array_equal(W, predicted)
                ),
                "failure": r.failure,
            }
        )
    return out


def drake_summary(records: list[dict]) -> dict:
    """Counts (Clopper–Pearson), arrival time and energy of the arrivals, replans per run."""
    runs = len(records)
    term = np.array([r["termination"] for r in records])
    clear = np.array([r["min_clearance"] for r in records])
    goal = term == "goal"
    return {
        "runs": runs,
        "collisions": binomial_rate(int((clear < 0).sum()), runs),
        "outer_exits": binomial_rate(int((term == "outer").sum()), runs),
        "timeouts": binomial_rate(int((term == "timeout").sum()), runs),
        "arrivals": binomial_rate(int(goal.sum()), runs),
        "arrival_time": summary(np.array([r["time"] for r in records])[goal]),
        "energy": summary(np.array([r["energy"] for r in records])[goal]),
        "energy_minus_expected": summary(
            np.array([r["energy"] - r["expected_energy"] for r in records])[goal]
        ),
        "replans_per_run": summary(np.array([r["replans"] for r in records], float)),
        "runs_through_predicted_domains": int(sum(r["predicted_domains"] for r in records)),
        "failures": sorted({r["failure"] for r in records if r["failure"]}),
        "min_clearance": float(np.min(clear)) if runs else float("nan"),
    }


def _drake(scenario, sp, runs: int, seed: int, records: list) -> dict:
    t0 = time.perf_counter()
    records.extend(drake_records(scenario, sp, range(int(seed), int(seed) + int(runs))))
    out = drake_summary(records)
    out["seconds"] = time.perf_counter() - t0
    return out


def _monitoring_model(scenario, sp, runs: int, seed: int, records: list[dict]) -> dict:
    """The batch engine over the sensing domains with every ε-sphere shrunk by 0.5826 σ √h
    (:func:`srhc_drake.analysis.studies.agreement.discrete_monitoring_model`: a first passage seen late on a path
    that is smooth between noise samples), seed ``seed + 1``; its arrival time beside Drake's."""
    from srhc_drake.analysis.studies.agreement import compare_samples, discrete_monitoring_model

    h = float(scenario.simulation.noise_period)
    m = discrete_monitoring_model(scenario, sp, runs, int(seed) + 1, h, "exact")
    a = np.array([r["time"] for r in records if r["termination"] == "goal"], float)
    model = m.pop("_arrival")
    if a.size >= 2 and model.size >= 2:
        m["arrival_time_drake_vs_model"] = compare_samples(a, model)
    return m


def drake_vs_batch(records: list[dict], batch: dict) -> dict:
    """The two simulators on the same domains: arrival time and energy of the arrivals, Drake
    against the batch engine, by :func:`srhc_drake.analysis.studies.agreement.compare_samples` (two-sample KS test,
    p > 0.01, and the difference of means within 3 standard errors)."""
    from srhc_drake.analysis.studies.agreement import compare_samples

    goal = np.array([r["termination"] == "goal" for r in records], bool)
    if goal.sum() < 2 or batch["energy"].size < 2:
        return {"arrival_time": None, "energy": None, "agrees": None}  # too few to compare
    out: dict[str, Any] = {}
    for key, col in (("arrival_time", "time"), ("energy", "energy")):
        a = np.array([r[col] for r in records], float)[goal]
        out[key] = compare_samples(a, batch[key])
    out["agrees"] = all(v["agrees"] for v in out.values())
    return out


def sensing_study(scenario, *, runs: int = 10_000, drake_runs: int = 0, seed: int = 0) -> dict:
    """The study of the module docstring; ``scenario.sensing.radius`` must be positive."""
    t0 = time.perf_counter()
    sp = plan_with_sensing(scenario)
    cond = certify_sensing_plan(scenario, sp)
    out = {
        "scenario": scenario.name,
        "sensing_radius": sp.radius,
        "seed": int(seed),
        "sensing_plan": {
            "domains": len(sp.domains),
            "reached_goal": sp.reached_goal,
            "stop": sp.stop,
            "replans_per_run": sp.replans,
            "new_obstacle_replans_per_run": sp.new_obstacle_replans,
            "generations": len(sp.generations),
            "k": [g.k for g in sp.generations],
            "known_obstacles": int(sp.known_after[-1]),
            "obstacles": len(scenario.obstacles),
            "replan_ms_median": float(np.median(sp.replan_seconds) * 1e3),
            "certificate": cond,
            "certified": cond["all_hold"],
        },
    }
    batch_samples: dict = {}
    out["sensing_batch"] = (
        _batch(scenario, sp.domains, runs, seed, batch_samples) if sp.reached_goal else None
    )
    full_sc = dataclasses.replace(scenario, sensing=SensingSettings(radius=0.0))
    try:
        from srhc_drake.planning.plan_selection import plan_scenario

        plan = plan_scenario(full_sc)
        fc = plan.conditions(full_sc)
        out["full_knowledge_plan"] = {
            "domains": len(plan.domains),
            "k": plan.k,
            "certified": all(v["holds"] for v in fc.values()),
        }
        out["full_knowledge_batch"] = _batch(full_sc, plan.domains, runs, seed)
    except PlanningError as exc:
        out["full_knowledge_plan"] = {"no_plan": str(exc)}
        out["full_knowledge_batch"] = None
    out["drake"] = None
    out["drake_vs_batch"] = None
    if drake_runs > 0:
        records: list[dict] = []
        out["drake"] = _drake(scenario, sp, drake_runs, seed, records)
        if batch_samples:
            out["drake_vs_batch"] = drake_vs_batch(records, batch_samples)
            out["discrete_monitoring_model"] = _monitoring_model(scenario, sp, runs, seed, records)
    out["seconds"] = time.perf_counter() - t0
    return out


def _line(name: str, b: dict | None) -> str:
    if b is None:
        return f"{name:<24} (none)"
    at, en = b["arrival_time"], b["energy"]
    return (
        f"{name:<24} runs {b['runs']:>6}  collisions {b['collisions']['count']}  "
        f"outer {b['outer_exits']['count']}  timeouts {b['timeouts']['count']}  "
        f"arrived {b['arrivals']['count']}  T {at['mean']:.3g} ± {at['se']:.2g}  "
        f"energy {en['mean']:.3g} ± {en['se']:.2g}"
    )


def agreement_line(ag: dict | None) -> str | None:
    """The line of :func:`drake_vs_batch` (KS p and z of the arrival time and the energy), or
    None when there was nothing to compare."""
    if ag is None or ag["agrees"] is None:
        return None
    return (
        "Drake vs batch: "
        + "; ".join(
            f"{k} KS p {ag[k]['ks_pvalue']:.3g}, z {ag[k]['z']:.2f}"
            for k in ("arrival_time", "energy")
        )
        + f" — {'agree' if ag['agrees'] else 'DISAGREE'}"
    )


def format_study(out: dict) -> str:
    """A short text report of :func:`sensing_study`."""
    sp = out["sensing_plan"]
    lines = [
        f"{out['scenario']}: sensing radius {out['sensing_radius']:g}; plan with sensing "
        f"{sp['domains']} domains, {sp['replans_per_run']} replans per run "
        f"({sp['new_obstacle_replans_per_run']} after a new obstacle, {sp['generations']} "
        f"generations, k {sp['k']}), {sp['known_obstacles']}/{sp['obstacles']} obstacles known "
        + (
            f"at the goal, certified: {sp['certified']}"
            if sp["reached_goal"]
            else f"at the end; NOT certified: the plan does not reach the goal ({sp['stop']})"
        ),
        _line("batch, sensing", out["sensing_batch"]),
    ]
    fk = out["full_knowledge_plan"]
    if "no_plan" in fk:
        lines.append(f"{'full knowledge':<24} no plan: {fk['no_plan']}")
    else:
        lines.append(_line(f"batch, full ({fk['domains']} dom.)", out["full_knowledge_batch"]))
    d = out["drake"]
    if d is not None:
        lines.append(_line("Drake, sensing", d))
        lines.append(
            f"{'':<24} replans per run {d['replans_per_run']['mean']:.3g}; runs through the "
            f"predicted domains {d['runs_through_predicted_domains']}/{d['runs']}"
        )
    for name, b in (("batch", out["sensing_batch"]), ("Drake", d)):
        if b is not None and b["energy_minus_expected"]["n"]:
            m = b["energy_minus_expected"]
            lines.append(
                f"{name + ', energy − Σ −log g(entry)':<24} {m['mean']:.3g} ± {m['se']:.2g}"
            )
    if (line := agreement_line(out.get("drake_vs_batch"))) is not None:
        lines.append(line)
    dm = out.get("discrete_monitoring_model")
    if dm is not None and "arrival_time_drake_vs_model" in dm:
        c = dm["arrival_time_drake_vs_model"]
        lines.append(
            f"late-crossing model (ε-spheres − {dm['sphere_shift']:.3g}): arrival "
            f"{dm['arrival_time_mean']:.4g} ± {dm['arrival_time_se']:.2g}; Drake vs model KS p "
            f"{c['ks_pvalue']:.3g}, z {c['z']:.2f}"
        )
    return "\n".join(lines)


def check_sensing_run(ms, scenario, navs, *, sampled: bool = False, generation=None) -> dict:
    """Per-run verdicts of a run with sensing (:func:`srhc_drake.planning.verdicts.check_run` per generation).

    The Markov string is cut where a new generation starts (docs/sensing.md): where the domain
    indices restart (the live planner's indices, per generation), or, with ``generation`` (the
    generation of each domain index: ``SensingPlan.generation``, for a batch run whose indices
    run over the replayed sequence), where that changes. Each piece is checked with its
    generation's ``V`` (``navs[j]``), since (19) holds within a generation and not across.
    ``reached_goal`` is the last piece's, ``collision_free`` the whole run's; every other check
    must hold in every piece. ``sampled``: a run of the sampled-data controller (switch states in
    the closed ε-balls, (19s); ``check_run(sampled=True)``). Returns ``to_dict()``-like verdicts
    plus ``per_generation``.
    """
    import copy

    from srhc_drake.core.markov import INNER
    from srhc_drake.planning.verdicts import CHECKS, check_run

    pieces: list[list[Segment]] = []
    cur: list[Segment] = []
    gens: list[int] = []
    last: int | None = None
    for s in ms.segments:
        if generation is not None:
            g = int(generation[s.domain])
            new = bool(cur) and g != gens[-1]
        else:
            g = None
            new = bool(cur) and s.domain <= last
        if new:
            pieces.append(cur)
            cur = []
        if not cur:
            gens.append(g if g is not None else len(gens))
        cur.append(s)
        last = s.domain
    if cur:
        pieces.append(cur)
    whole = check_run(ms, scenario=scenario, V=None, sampled=sampled)
    per = []
    for j, seg in enumerate(pieces):
        piece = copy.copy(ms)
        piece.segments = list(seg)
        final = j == len(pieces) - 1
        if not final:  # the piece ended at a switch into the next generation
            piece.termination = INNER
        gj = gens[j]
        nav = navs[gj] if gj < len(navs) else None
        per.append(check_run(piece, scenario=scenario, V=nav, sampled=sampled))
    checks = {}
    for c in CHECKS:
        if c == "reached_goal":
            checks[c] = per[-1].checks[c].holds if per else False
        elif c == "collision_free":
            checks[c] = whole.checks[c].holds
        else:
            checks[c] = all(p.checks[c].holds for p in per)
    return {
        "all_hold": all(v is True for v in checks.values()),
        "failed": [k for k, v in checks.items() if v is False],
        "unchecked": [k for k, v in checks.items() if v is None],
        "generations": len(pieces),
        "checks": checks,
        "rule": "each check within every generation with that generation's V (docs/sensing.md)",
        "per_generation": [p.to_dict() for p in per],
    }


def certify_sensing_plan(scenario, sp, *, sampled: bool = False) -> dict:
    """The certificate of a :class:`srhc_drake.planning.sensing.SensingPlan` with the proven bounds of
    :func:`srhc_drake.analysis.checks.conditions.analyze_domains` (exact ball geometry for (5), (14)–(16); a proven
    bound over the whole ε-spheres for (19)).

    Every domain is checked against **every** obstacle of ``scenario`` (known or not). (19) of a
    domain uses the ``V`` of the generation that placed it: a generation ``g ≥ 1`` is checked
    together with the domain before it (so that its first domain is paired with the reached
    ε-ball it starts from), and that leading domain's margins are dropped. Returns
    ``{cond: {"holds", "margin", "proven"}}`` plus ``sensed`` (containment, from
    :meth:`SensingPlan.margins`), ``goal`` (the plan reaches the goal: one that stops before it,
    a goal walled off or a livelock, is not certified; margin −‖x_N − goal‖) and ``all_hold``.
    ``sampled``: also (19s) per generation (a
    plan executed at a control rate); a plan with pads (a sampled-data design) adds ``buffers``
    (:meth:`SensingPlan.buffer_margins`: every recovery ball keeps δ from every obstacle, known or
    not, and δ_W from ∂W).
    """
    from srhc_drake.analysis.checks.conditions import analyze_domains

    N = len(sp.domains)
    W = sp.waypoints
    margins: dict[str, np.ndarray] = {}
    proven: dict[str, np.ndarray] = {}
    for g in range(len(sp.generations)):
        sel = np.nonzero(sp.generation == g)[0]
        lead = 1 if sel[0] > 0 else 0
        first = sel[0] - lead
        doms = [sp.domains[i] for i in range(first, sel[-1] + 1)]
        rep = analyze_domains(
            scenario, doms, V=sp.generations[g].nav, start=W[first], sampled=sampled
        )
        for c, res in rep.conditions.items():
            m = np.asarray(res.margins, float)[lead:]
            margins.setdefault(c, np.full(N, np.nan))[sel] = m
            if res.proven is not None:
                proven.setdefault(c, np.ones(N, bool))[sel] &= np.asarray(res.proven, bool)[lead:]
    strict = {"(5)", "(16)"}
    out: dict[str, Any] = {}
    for c, m in margins.items():
        mn = float(np.nanmin(m))
        holds = bool(np.all(m > 0)) if c in strict else bool(np.all(m >= 0))
        if c in proven:
            holds &= bool(proven[c].all())
        out[c] = {"holds": holds, "margin": mn}
    pm = sp.margins()
    for key in ("sensed", "buffers"):
        if key in pm:
            out[key] = {"holds": bool(np.all(pm[key] >= 0)), "margin": float(pm[key].min())}
    # a plan that stops before the goal (a goal walled off, a livelock) certifies nothing,
    # however well its domains chain (issue 25 item 12): margin −‖x_N − goal‖ (0 at the goal)
    gap = float(np.linalg.norm(np.asarray(sp.domains[-1].center, float) - np.asarray(sp.goal)))
    out["goal"] = {"holds": bool(sp.reached_goal), "margin": 0.0 if sp.reached_goal else -gap}
    out["all_hold"] = all(v["holds"] for v in out.values())
    return out
