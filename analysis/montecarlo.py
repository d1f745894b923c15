"""Monte Carlo certification of a scenario: many runs of the closed loop per controller variant.

For one scenario and its plan (:func:`srhc_drake.domains.plan_scenario`) and each controller
variant (``exact``, ``paper``, ``bounded`` with penalty M, ``numerical``), :func:`run_study`
simulates ``runs`` independent runs — with the batch engine (:mod:`srhc_drake.engine`, in chunks,
each path reproducible from (seed, path index)) or run by run with the Drake diagram
(:func:`diagrams.builder.simulate`, run ``i`` seeded with ``seed + i``) — and reports:

* counts: runs, successes, collisions (a measured clearance ≤ 0 along the path), outer exits
  (runs that ended at an outer sphere), time-outs, recoveries (Drake only: replans after an outer
  exit). A run is a success when it reached the goal with no collision and no outer exit (a run
  that recovered from one is not); ``outcomes`` partitions the runs into ``success``,
  ``goal_with_collision``, ``goal_after_outer_exit``, ``outer_exit`` and ``timeout``;
* the success probability with the Clopper–Pearson interval
  ``[B(α/2; k, n − k + 1), B(1 − α/2; k + 1, n − k)]`` (``B`` the beta quantile, α = 0.05);
* arrival time and total control energy ``∫ ½ uᵀ a⁻¹ u dt`` of the successful runs (their number
  is the summaries' ``n``): mean, standard error ``s/√n``, quantiles;
* per domain ``D_i``: entries, mean exit time ``E[τ_i]``, mean energy against Fleming's optimal
  cost ``I(x_entry) = −log g(x_entry)`` (paper (9)–(12)) evaluated at each segment's entry state,
  as a paired difference ``energy − I(x_entry)`` with its standard error and z-score. By the
  logarithmic transform, for the ``exact`` law ``E[energy | x_entry] = I(x_entry)``; for
  ``bounded`` the cost is ``energy + M·1{outer exit}`` and the theory ``I_M = −log g_M``; for
  ``paper`` the energy is compared with the exact (optimal) ``I``, which it cannot beat, and with
  the paper's own ``−log g_paper``; for ``numerical`` with ``−log g`` of the numerical solution;
* for ``bounded``: per domain the measured outer-exit frequency against
  :func:`srhc_drake.exit_problem.bounded_outer_exit_probability` at the entry states
  (z = (outer − Σp)/√Σp(1 − p)), the mission failure frequency with its Clopper–Pearson interval
  against the theoretical interval ``[1 − Π(1 − p_i(r_i^min)), 1 − Π(1 − p_i(r_i^max))]`` (p_i is
  increasing in the entry radius, which lies in ``[|d_i − ε_{i−1}|, d_i + ε_{i−1}]``), and the
  input bound :func:`srhc_drake.exit_problem.bounded_input_bound` (largest over the domains);
* the per-run verdicts of :func:`analysis.runs.check_run`, counted over all runs (for the batch
  engine computed by :func:`analysis.runs.check_batch`, the same checks vectorized over a chunk).

Segments that ended in a time-out are left out of the per-domain energy statistics (their
energy is truncated) and counted. :func:`bounded_sweep` runs the bounded variant over several M.

Assembly: the runs are simulated in chunks (:func:`compute_chunk`); each chunk is reduced where
it was computed to its digest (:func:`digest_chunk`) and a :class:`StudyAssembler` takes the
digests in any order and computes the statistics at the end. Every statistic depends only on the
multiset of runs: sums are correctly rounded (:func:`fsum`, equal to ``math.fsum`` bit for bit),
counts exact, quantiles, minima and maxima order statistics. So a study is the same, bit for bit,
whatever its chunk size, the order in which the chunks arrive, or where they were computed
(:mod:`analysis.studies`: durable and distributed studies).
"""

from __future__ import annotations

import bisect
import copy
import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from analysis.statistics import QUANTILES, ExactSum, clopper_pearson, fsum, summary  # noqa: F401
from analysis.statistics import json_value as _json  # noqa: F401
from srhc_drake import exit_problem as ep
from srhc_drake.checks import integer
from srhc_drake.errors import InputError, PlanningError
from srhc_drake.markov import EXITS, TERM_GOAL, TERM_OUTER, TERM_TIMEOUT, TERMINATIONS
from srhc_drake.variants import CONTROLLERS

__all__ = [
    "VariantStudy",
    "clopper_pearson",
    "summary",
    "fsum",
    "run_study",
    "prepare_study",
    "compute_chunk",
    "assemble_study",
    "digest_chunk",
    "StudyAssembler",
    "StudyContext",
    "bounded_sweep",
    "compare",
    "variants_for",
    "ENGINES",
]

ENGINES = ("batch", "drake")
GOAL, OUTER, TIMEOUT = TERM_GOAL, TERM_OUTER, TERM_TIMEOUT
TERMINATION_CODES = {name: code for code, name in enumerate(TERMINATIONS)}
EXIT_CODES = {name: code for code, name in enumerate(EXITS)}


# ------------------------------------------------------------------ per-chunk records
#: per-run columns of a chunk of runs ``[first, first + count)`` (row p is run ``first + p``)
RUN_COLUMNS = (
    "termination", "t_end", "energy", "min_clearance", "clearance_bound", "switches",
    "recoveries", "run_theory", "run_exact", "run_outer", "run_unmatched",
)  # fmt: skip
#: per-segment columns of a chunk: its runs' segments in path order (``seg_run`` local to the chunk)
SEGMENT_COLUMNS = (
    "seg_run", "seg_domain", "seg_dwell", "seg_x_entry", "seg_exit", "seg_energy", "seg_theory",
    "seg_exact", "seg_p_out",
)  # fmt: skip


def _domain_key(plan_domains) -> dict:
    return {
        (tuple(np.round(np.asarray(d.center, float), 12).tolist()), round(float(d.R), 12)): i
        for i, d in enumerate(plan_domains)
    }


def _batch_columns(res, scenario) -> dict:
    """Per-run and per-segment columns of one BatchResult (row p is chunk run p)."""
    P = res.n_paths
    valid = res.valid()
    clear_c = scenario.clearance(res.centers)  # (D,)
    b = np.where(valid, clear_c[np.maximum(res.seg_domain, 0)] - res.seg_r_max, np.inf)
    rows, cols = np.nonzero(valid)
    return {
        "termination": res.termination.astype(np.int8),
        "t_end": np.asarray(res.t_end, float),
        "energy": np.asarray(res.energy, float),
        "min_clearance": np.asarray(res.min_clearance, float),
        "clearance_bound": b.min(axis=1),
        "switches": np.sum(valid & (res.seg_exit == 0), axis=1).astype(np.int64),
        "recoveries": np.zeros(P, np.int64),
        "seg_run": rows.astype(np.int64),
        "seg_domain": res.seg_domain[rows, cols].astype(np.int64),
        "seg_dwell": res.seg_t_exit[rows, cols] - res.seg_t_entry[rows, cols],
        "seg_x_entry": np.ascontiguousarray(res.seg_x_entry[rows, cols]),
        "seg_exit": res.seg_exit[rows, cols].astype(np.int8),
        "seg_energy": res.seg_energy[rows, cols],
    }


def _string_columns(strings, scenario, keys: dict) -> dict:
    """Columns of runs given as MarkovStrings (Drake); domains matched to the plan by geometry."""
    n = int(scenario.n)
    term, tend, en, mc, cb, sw, recv = [], [], [], [], [], [], []
    sr, sd, sdw, sx, se, sen, sgeo = [], [], [], [], [], [], []
    for j, ms in enumerate(strings):
        segs = ms.segments
        term.append(TERMINATION_CODES.get(ms.termination, TIMEOUT))
        tend.append(segs[-1].t_exit if segs else math.nan)
        en.append(ms.energy)
        mc.append(ms.min_clearance)
        if segs:
            C = np.array([s.center for s in segs])
            r = np.array([s.r_max if math.isfinite(s.r_max) else s.R for s in segs])
            cb.append(float(np.min(scenario.clearance(C) - r)))
        else:
            cb.append(math.nan)
        sw.append(ms.switches)
        recv.append(ms.recoveries)
        for s in segs:
            key = (tuple(np.round(np.asarray(s.center, float), 12).tolist()), round(float(s.R), 12))
            sr.append(j)
            sd.append(keys.get(key, -1))
            sdw.append(s.dwell)
            sx.append(np.asarray(s.x_entry, float))
            se.append(EXIT_CODES.get(s.exit, 2))
            sen.append(s.energy)
            sgeo.append([*np.asarray(s.center, float), float(s.eps), float(s.R)])
    return {
        "termination": np.array(term, np.int8),
        "t_end": np.array(tend, float),
        "energy": np.array(en, float),
        "min_clearance": np.array(mc, float),
        "clearance_bound": np.array(cb, float),
        "switches": np.array(sw, np.int64),
        "recoveries": np.array(recv, np.int64),
        "seg_run": np.array(sr, np.int64),
        "seg_domain": np.array(sd, np.int64),
        "seg_dwell": np.array(sdw, float),
        "seg_x_entry": np.array(sx, float).reshape(-1, n),
        "seg_exit": np.array(se, np.int8),
        "seg_energy": np.array(sen, float),
        # (center, ε, R) of each segment's own domain: the theory of segments whose domain is not
        # in the plan (after a recovery the Drake planner plans new domains)
        "seg_geometry": np.array(sgeo, float).reshape(-1, n + 2),
    }


def _derive(cols: dict, P: int, domains, variant: str, M, tables, q=0.0, s=None) -> dict:
    """Add the theory columns: per segment (not timed out) the theory cost and the exact-law cost
    at the entry state (:func:`_theory`), for ``bounded`` the outer-exit probability at the entry;
    per run Σ theory, Σ exact cost (summed domain by domain, in segment order), the number of outer
    exits and whether a segment matched no plan domain. Each run's values depend on that run only,
    so a chunk's columns do not depend on how the study is cut into chunks."""
    sd, sx, sexit, srun = cols["seg_domain"], cols["seg_x_entry"], cols["seg_exit"], cols["seg_run"]
    K = sd.size
    th_all, ex_all, p_all = np.full(K, math.nan), np.full(K, math.nan), np.full(K, math.nan)
    run_theory, run_exact = np.zeros(P), np.zeros(P)
    for i, d in enumerate(domains):
        m = sd == i
        if not m.any():
            continue
        done = m & (sexit != 2)
        if done.any():
            th, ex = _theory(
                variant, M, sx[done], d.center, d.eps, d.R, tables[i] if tables else None, q, s
            )
            th_all[done], ex_all[done] = th, ex
            np.add.at(run_theory, srun[done], th)
            np.add.at(run_exact, srun[done], ex)
        if variant == "bounded":
            p_all[m] = ep.bounded_outer_exit_probability(sx[m], d.center, d.eps, d.R, M, q=q, s=s)
    geo = cols.get("seg_geometry")
    if geo is not None and variant != "numerical":
        n = sx.shape[1]
        for j in np.nonzero(sd < 0)[0]:  # segments of recovery domains: their own (center, ε, R)
            c, e, r = geo[j, :n], float(geo[j, n]), float(geo[j, n + 1])
            if sexit[j] != 2:
                th, ex = _theory(variant, M, sx[j : j + 1], c, e, r, q=q, s=s)
                th_all[j], ex_all[j] = th[0], ex[0]
                run_theory[srun[j]] += th[0]
                run_exact[srun[j]] += ex[0]
            if variant == "bounded":
                p_all[j] = ep.bounded_outer_exit_probability(sx[j : j + 1], c, e, r, M, q=q, s=s)[0]
    cols.update(
        seg_theory=th_all,
        seg_exact=ex_all,
        seg_p_out=p_all,
        run_theory=run_theory,
        run_exact=run_exact,
        run_outer=np.bincount(srun[sexit == 1], minlength=P).astype(np.int64),
        run_unmatched=np.bincount(srun[sd < 0], minlength=P) > 0,
    )
    return cols


# ------------------------------------------------------------------ the study
@dataclass
class VariantStudy:
    """The Monte Carlo study of one controller variant (see the module docstring)."""

    scenario: str
    variant: str
    M: float | None
    engine: str
    seed: int
    runs: int
    successes: int
    collisions: int
    outer_exits: int
    timeouts: int
    recoveries: int
    success_probability: float
    success_ci: tuple[float, float]
    outcomes: dict
    arrival_time: dict
    energy: dict
    switches: dict
    min_clearance: float
    clearance_bound: float
    per_domain: list[dict]
    fleming: dict
    verdicts: dict
    wall_seconds: float
    engine_seconds: float
    bounded: dict | None = None
    samples: dict = field(default_factory=dict, repr=False)

    @property
    def label(self) -> str:
        return f"bounded(M={self.M:g})" if self.variant == "bounded" else self.variant

    def to_dict(self) -> dict:
        d = {k: v for k, v in self.__dict__.items() if k != "samples"}
        d["label"] = self.label
        return _json(d)

    def row(self) -> dict:
        """The headline numbers (one table row)."""
        return {
            "variant": self.label,
            "runs": self.runs,
            "successes": self.successes,
            "p_success": self.success_probability,
            "ci95": self.success_ci,
            "collisions": self.collisions,
            "outer_exits": self.outer_exits,
            "timeouts": self.timeouts,
            "outcomes": self.outcomes,
            "statistics_over": self.arrival_time.get("n"),
            "arrival_mean": self.arrival_time.get("mean"),
            "arrival_se": self.arrival_time.get("se"),
            "energy_mean": self.energy.get("mean"),
            "energy_se": self.energy.get("se"),
            "energy_over_I": self.fleming.get("ratio"),
            "all_verdicts_hold": self.verdicts.get("all_hold"),
        }


def variants_for(scenario) -> list[str]:
    """The controller variants a scenario admits (``Scenario.check_controller``)."""
    out = []
    for v in CONTROLLERS:
        try:
            scenario.check_controller(v)
        except InputError:
            continue
        out.append(v)
    return out


def _theory(variant: str, M, x, center, eps, R, table=None, q=0.0, s=None):
    """(theory cost at the entry states, cost of the exact law) for one domain's segments; with a
    time penalty q > 0 the costs are J* = −log ψ of the time-penalised laws (their Monte Carlo
    counterpart is E[qτ + energy], docs/time_penalty.md)."""
    if q > 0:
        exact = ep.cost_to_go(x, center, eps, R, variant="exact", q=q, s=s)
        if variant == "exact":
            return exact, exact
        if variant == "bounded":
            return ep.cost_to_go(x, center, eps, R, variant="bounded", M=M, q=q, s=s), exact
        if variant == "numerical" and table is not None:
            return -np.asarray(table.log_g(x), float), exact
        return np.full(len(x), math.nan), exact
    exact = ep.cost_to_go(x, center, eps, R, variant="exact")
    if variant == "exact":
        return exact, exact
    if variant == "paper":
        return ep.cost_to_go(x, center, eps, R, variant="paper"), exact
    if variant == "bounded":
        return ep.cost_to_go(x, center, eps, R, variant="bounded", M=M), exact
    if variant == "numerical" and table is not None:
        return -np.asarray(table.log_g(x), float), exact
    return np.full(len(x), math.nan), exact


def _entry_radius_range(scenario, domains) -> tuple[np.ndarray, np.ndarray]:
    """Range of the entry radius ‖x(t_{i−1}) − x_i‖ over N_{i−1}: [|d_i − ε_{i−1}|, d_i + ε_{i−1}]."""
    C = np.array([d.center for d in domains])
    E = np.array([d.eps for d in domains])
    prev = np.vstack([scenario.start_array[None], C[:-1]])
    eprev = np.concatenate([[0.0], E[:-1]])
    dist = np.linalg.norm(C - prev, axis=1)
    return np.abs(dist - eprev), dist + eprev


def bounded_theory(scenario, domains, M: float) -> dict:
    """Per-domain outer-exit probability range, mission failure interval and input bound for M."""
    rmin, rmax = _entry_radius_range(scenario, domains)
    s = scenario.isotropic_scale()
    q = float(getattr(scenario.controller, "time_penalty", 0.0))  # the time-penalised ψ_M
    pmin, pmax, ub = [], [], []
    for d, a, b in zip(domains, rmin, rmax):
        ctr = np.asarray(d.center, float)
        e1 = np.zeros_like(ctr)
        e1[0] = 1.0
        ra, rb = min(max(a, d.eps), d.R), min(max(b, d.eps), d.R)
        pa = ep.bounded_outer_exit_probability(ctr + ra * e1, ctr, d.eps, d.R, M, q=q, s=s)
        pb = ep.bounded_outer_exit_probability(ctr + rb * e1, ctr, d.eps, d.R, M, q=q, s=s)
        pmin.append(float(min(pa, pb)))  # p_out grows with r for q = 0; with q take both ends
        pmax.append(float(max(pa, pb)))
        ub.append(ep.bounded_input_bound(d.eps, d.R, int(scenario.n), s=s, M=M, q=q))
    return {
        "M": float(M),
        "p_out_min": pmin,
        "p_out_max": pmax,
        "mission_failure_interval": (
            ep.mission_failure_probability(pmin),
            ep.mission_failure_probability(pmax),
        ),
        "input_bound_per_domain": ub,
        "input_bound": float(max(ub)),
    }


def _numerical_tables(scenario, domains):
    from srhc_drake import numerical_exit as ne

    drift = None
    if scenario.has_drift():
        A, c = scenario.drift_matrix(), scenario.drift_offset()

        def drift(X):
            return X @ A.T + c

    grid = dict(n_r=scenario.controller.grid_r, n_theta=scenario.controller.grid_theta)
    sig = scenario.sigma_matrix()
    return [
        ne.solve_annulus_exit_problem(
            d.center,
            d.eps,
            d.R,
            drift,
            sig,
            **grid,
            time_penalty=float(getattr(scenario.controller, "time_penalty", 0.0)),
        )  # fmt: skip
        for d in domains
    ]


@dataclass
class StudyContext:
    """Everything a chunk of a study needs: the validated arguments of :func:`run_study`, the plan's
    domains, the numerical tables (``numerical``) and the navigation function of the verdicts.

    A chunk of runs ``[first, first + count)`` is a pure function of (context, first, count)
    (:func:`compute_chunk`); the context pickles without its caches (the Drake diagram, the
    navigation function, which a worker process rebuilds from the plan), so that it can be sent to
    other processes (:mod:`analysis.studies`)."""

    scenario: object
    plan: object
    domains: list
    variant: str
    M: float | None
    engine: str
    seed: int
    runs: int
    verdicts: bool
    fan: int
    engine_options: dict
    tables: list | None = None
    nav: object = None
    cache: dict = field(default_factory=dict, repr=False)

    def __getstate__(self):
        d = dict(self.__dict__)
        d["cache"] = {}
        plan = d["plan"]
        if dataclasses.is_dataclass(plan) and hasattr(plan, "navigation_function"):
            d["plan"] = dataclasses.replace(plan, nav=None)
            d["nav"] = None
        return d

    def navigation(self):
        if self.nav is None and self.verdicts and hasattr(self.plan, "navigation_function"):
            self.nav = self.plan.navigation_function()
        return self.nav


def prepare_study(
    scenario,
    plan,
    variant: str,
    *,
    runs: int,
    seed: int = 0,
    engine: str = "batch",
    M: float | None = None,
    verdicts: bool = True,
    fan: int = 40,
    nav=None,
    engine_options: dict | None = None,
) -> StudyContext:
    """Validate the arguments of :func:`run_study` and build its :class:`StudyContext`."""
    if engine not in ENGINES:
        raise InputError("engine", f"unknown engine {engine!r}; use one of {ENGINES}")
    variant = scenario.check_controller(variant)
    integer("runs", runs)
    integer("seed", seed, minimum=0)
    integer("fan", fan, minimum=0)
    if variant == "bounded":
        M = float(scenario.controller.M if M is None else M)
        if not (math.isfinite(M) and M > 0):
            raise InputError("M", f"must be positive, got {M}")
    else:
        M = None
    domains = list(plan.domains)
    if not domains:
        raise InputError("plan.domains", "the plan has no domains")
    tables = _numerical_tables(scenario, domains) if variant == "numerical" else None
    return StudyContext(
        scenario=scenario, plan=plan, domains=domains, variant=variant, M=M, engine=engine,
        seed=int(seed), runs=int(runs), verdicts=bool(verdicts), fan=int(fan),
        engine_options=dict(engine_options or {}), tables=tables, nav=nav,
    )  # fmt: skip


def _is_own_plan(scenario, plan) -> bool:
    """True when the scenario's planner, with the plan's seed, plans exactly ``plan.domains``
    (then the Drake diagram's receding horizon reproduces them); False for any other plan, such
    as one given with ``--plan``, which the diagram must then follow as a fixed sequence."""
    from srhc_drake.domains import plan_scenario

    try:
        own = plan_scenario(scenario, seed=plan.seed)
    except PlanningError:
        return False
    return len(own.domains) == len(plan.domains) and all(
        a.to_dict() == b.to_dict() for a, b in zip(own.domains, plan.domains)
    )


def compute_chunk(ctx: StudyContext, first: int, count: int) -> tuple[dict, float]:
    """Simulate runs ``[first, first + count)`` of the study and return their columns
    (:data:`RUN_COLUMNS`, :data:`SEGMENT_COLUMNS`, per-run verdict counts, the switch states of
    the chunk's first ``fan`` runs) and the engine's wall seconds. Batch run ``i`` is path ``i`` of
    the noise stream ``seed``; Drake run ``i`` is seeded with ``seed + i``. The columns depend only
    on (context, first, count)."""
    from analysis.runs import CHECKS, check_run

    first, count = int(first), int(count)
    if first < 0 or count < 1 or first + count > ctx.runs:
        raise InputError("chunk", f"runs [{first}, {first + count}) not inside [0, {ctx.runs})")
    scenario = ctx.scenario
    counts = np.zeros((len(CHECKS), 3), np.int64)  # holds, fails, unchecked
    all_hold = 0
    ex_run, ex_failed = [], []
    fan_run, fan_pts, traj = [], [], []
    nav = ctx.navigation() if ctx.verdicts else None

    def tally(ms, run_index):
        nonlocal all_hold
        v = check_run(ms, scenario=scenario, V=nav)
        for j, c in enumerate(CHECKS):
            ch = v.checks[c]
            counts[j, 0 if ch.holds else (2 if ch.holds is None else 1)] += 1
        if v.all_hold:
            all_hold += 1
        elif len(ex_run) < 5:
            ex_run.append(run_index)
            ex_failed.append(list(v.failed))

    te = time.perf_counter()
    if ctx.engine == "batch":
        from srhc_drake.engine import simulate_scenario

        kw = dict(ctx.engine_options)
        if ctx.variant == "bounded":
            kw["M"] = ctx.M
        if ctx.tables is not None:
            kw["tables"] = ctx.tables
        res = simulate_scenario(
            scenario, ctx.domains, count, seed=ctx.seed, variant=ctx.variant, first_path=first,
            **kw,
        )  # fmt: skip
        engine_seconds = time.perf_counter() - te
        cols = _batch_columns(res, scenario)
        for p in range(count):
            ns = int(res.n_segments[p])
            if len(fan_run) >= ctx.fan:
                break
            if ns:
                fan_run.append(first + p)
                fan_pts.append(np.vstack([res.seg_x_entry[p, :1], res.seg_x_exit[p, :ns]]))
        if ctx.verdicts:  # the verdicts of check_run, vectorized over the chunk (check_batch)
            from analysis.runs import check_batch

            bv = check_batch(res, scenario=scenario, V=nav)
            for j, c in enumerate(CHECKS):
                h = bv.holds[c]
                counts[j] += (int(np.sum(h == 1)), int(np.sum(h == 0)), int(np.sum(h == -1)))
            ok = bv.all_hold
            all_hold = int(np.sum(ok))
            for p in np.nonzero(~ok)[0][:5]:
                ex_run.append(first + int(p))
                ex_failed.append(bv.failed(int(p)))
    else:
        from diagrams.builder import build_navigation_diagram, simulate
        from srhc_drake.domains import RecedingHorizon

        diagram = ctx.cache.get("diagram")
        if diagram is None:
            from srhc_drake.domains import Plan

            # the scenario's own plan: the receding horizon that reproduces it (and recovers
            # after an outer exit); any other plan (--plan P, hand-built): that fixed sequence
            if isinstance(ctx.plan, Plan) and _is_own_plan(scenario, ctx.plan):
                source = RecedingHorizon(scenario, seed=ctx.plan.seed)
            else:
                source = list(ctx.domains)
            diagram = build_navigation_diagram(
                scenario, controller=ctx.variant, M=ctx.M, plan=source
            )
            ctx.cache["diagram"] = diagram
        strings, engine_seconds = [], 0.0
        for i in range(first, first + count):
            te = time.perf_counter()
            r = simulate(scenario, ctx.seed + i, controller=ctx.variant, M=ctx.M, nav=diagram)
            engine_seconds += time.perf_counter() - te
            ms = r.markov
            strings.append(ms)
            if len(fan_run) < ctx.fan and ms.segments:
                fan_run.append(i)
                fan_pts.append(np.array([ms.segments[0].x_entry] + [s.x_exit for s in ms.segments]))
            if len(traj) < ctx.fan:
                step = max(1, r.x.shape[0] // 2000)
                traj.append(np.ascontiguousarray(r.x[::step]))
            if ctx.verdicts:
                tally(ms, i)
        cols = _string_columns(strings, scenario, _domain_key(ctx.domains))
    q = float(getattr(ctx.scenario.controller, "time_penalty", 0.0))
    s = ctx.scenario.isotropic_scale() if q > 0 else None
    _derive(cols, count, ctx.domains, ctx.variant, ctx.M, ctx.tables, q, s)
    n = int(scenario.n)
    cols.update(
        first=np.int64(first),
        count=np.int64(count),
        verdict_counts=counts,
        verdict_all_hold=np.int64(all_hold),
        example_run=np.array(ex_run, np.int64),
        example_failed=np.array(json.dumps(ex_failed)),
        fan_run=np.array(fan_run, np.int64),
        fan_len=np.array([len(p) for p in fan_pts], np.int64),
        fan_pts=np.concatenate(fan_pts) if fan_pts else np.zeros((0, n)),
        traj_len=np.array([len(t) for t in traj], np.int64),
        traj_pts=np.concatenate(traj) if traj else np.zeros((0, n + 1)),
    )
    return cols, engine_seconds


#: the assembly holds at most this many segments' values in memory; beyond, it spills them to
#: files in a temporary directory (bounded memory for any number of runs)
SPILL_SEGMENTS = 2_000_000


def run_study(
    scenario,
    plan,
    variant: str,
    *,
    runs: int,
    seed: int = 0,
    engine: str = "batch",
    M: float | None = None,
    chunk: int = 2000,
    progress: bool = False,
    verdicts: bool = True,
    fan: int = 40,
    nav=None,
    engine_options: dict | None = None,
) -> VariantStudy:
    """Simulate ``runs`` runs of ``variant`` over ``plan`` and return their :class:`VariantStudy`.

    ``engine``: ``batch`` (numba engine, chunks of ``chunk`` paths) or ``drake`` (the Drake
    diagram, run by run, the receding horizon replanning and recovering). ``M``: penalty of the
    bounded variant (default ``scenario.controller.M``). ``verdicts``: count the per-run verdicts
    of :func:`analysis.runs.check_run`. ``fan``: how many runs keep their switch states (and, with
    Drake, their logged trajectory) for the plots. ``engine_options``: extra keyword arguments of
    :func:`srhc_drake.engine.simulate_scenario`.

    The runs are simulated in chunks (:func:`compute_chunk`), each reduced at once to its digest
    (:func:`digest_chunk`) and fed to a :class:`StudyAssembler`, whose statistics use correctly
    rounded sums, so the result does not depend on ``chunk``; :mod:`analysis.studies` runs the
    same chunks durably (to disk, with resume) or on Dask workers.
    """
    ctx = prepare_study(
        scenario, plan, variant, runs=runs, seed=seed, engine=engine, M=M, verdicts=verdicts,
        fan=fan, nav=nav, engine_options=engine_options,
    )  # fmt: skip
    integer("chunk", chunk)
    from tqdm import tqdm

    t0 = time.perf_counter()
    engine_seconds = 0.0
    bar = tqdm(
        total=runs, unit="run", desc=f"{engine} {ctx.variant}", disable=not progress, leave=False
    )
    with StudyAssembler(ctx) as asm:
        try:
            for first in range(0, runs, int(chunk)):
                m = min(int(chunk), runs - first)
                cols, es = compute_chunk(ctx, first, m)
                engine_seconds += es
                asm.add(digest_chunk(ctx, cols))
                bar.update(m)
        finally:
            bar.close()
        return asm.finish(wall=time.perf_counter() - t0, engine_seconds=engine_seconds)


def _open_chunks(chunks):
    """Yield each chunk's columns (a dict, or an ``.npz`` path opened lazily) in the given order."""
    for c in chunks:
        if isinstance(c, str | os.PathLike):
            with np.load(c, allow_pickle=False) as z:
                yield z
        else:
            yield c


def _fsum_mean(v) -> float:
    """Correctly rounded mean of v (:func:`fsum`): the same whatever order the values came in."""
    v = np.asarray(v, float)
    if v.size == 0:
        return math.nan
    try:
        return fsum(v) / v.size
    except ValueError:  # inf − inf
        return math.nan


#: the per-run columns the assembly keeps (a few per run), with their dtypes
RUN_KEEP = {
    "termination": np.int8, "t_end": np.float64, "energy": np.float64,
    "min_clearance": np.float64, "clearance_bound": np.float64, "switches": np.int64,
    "recoveries": np.int64, "run_theory": np.float64, "run_exact": np.float64,
    "run_outer": np.int64,
}  # fmt: skip
#: per domain, the values of its segments that did not time out (``outer``: exit was outer)
SEG_KEEP = {
    "dwell": np.float64, "energy": np.float64, "outer": np.bool_, "theory": np.float64,
    "exact": np.float64,
}  # fmt: skip


def digest_chunk(ctx: StudyContext, cols) -> dict:
    """The compact reduction of one chunk's columns (:func:`compute_chunk`) that
    :class:`StudyAssembler` needs — computed where the chunk is (a Dask worker), so the process
    that assembles the study does little per chunk.

    Holds: ``first``, ``count``; the per-run columns :data:`RUN_KEEP`; the segments grouped by plan
    domain (stable: in path order within a domain), those that did not time out with their
    :data:`SEG_KEEP` values (``seg_*``, domain i at ``seg_offsets[i]:seg_offsets[i + 1]``) and, for
    ``bounded``, every segment's outer-exit probability ``p_out`` (at ``p_offsets``); the
    non-NaN ``p_out`` of segments outside the plan's domains (``p_extra``: Drake recoveries); per
    domain the inner/outer/time-out exit counts (``tallies``), the outer exits and unmatched
    segments; the verdict counts, failed examples, switch states and trajectories of the chunk.
    ``cols``: a dict or an open ``.npz`` file (each member is read once)."""
    D = len(ctx.domains)
    first, count = int(cols["first"]), int(cols["count"])
    out = {"first": first, "count": count}
    for k, dt in RUN_KEEP.items():
        v = np.asarray(cols[k])
        if v.shape != (count,):
            raise InputError("chunks", f"column {k} of the chunk at {first} has shape {v.shape}")
        out[k] = v.astype(dt, copy=False)
    sd, sexit = np.asarray(cols["seg_domain"]), np.asarray(cols["seg_exit"])
    ok = (sd >= 0) & (sd < D)
    idx = np.nonzero(ok)[0]
    idx = idx[np.argsort(sd[idx], kind="stable")]
    bounds = np.arange(D + 1)
    done = idx[sexit[idx] != 2]
    out["seg_offsets"] = np.searchsorted(sd[done], bounds).astype(np.int64)
    out["seg_dwell"] = np.asarray(cols["seg_dwell"], float)[done]
    out["seg_energy"] = np.asarray(cols["seg_energy"], float)[done]
    out["seg_outer"] = sexit[done] == 1
    out["seg_theory"] = np.asarray(cols["seg_theory"], float)[done]
    out["seg_exact"] = np.asarray(cols["seg_exact"], float)[done]
    if ctx.variant == "bounded":
        p = np.asarray(cols["seg_p_out"], float)
        out["p_offsets"] = np.searchsorted(sd[idx], bounds).astype(np.int64)
        out["p_out"] = p[idx]
        extra = p[~ok]
        out["p_extra"] = extra[~np.isnan(extra)]
    tallies = np.zeros((D, 3), np.int64)
    for e in range(3):
        tallies[:, e] = np.bincount(sd[ok & (sexit == e)], minlength=D)[:D]
    out.update(
        tallies=tallies,
        outer_total=int(np.sum(sexit == 1)),
        unmatched=int(np.sum(sd < 0)),
        verdict_counts=np.asarray(cols["verdict_counts"], np.int64),
        verdict_all_hold=int(cols["verdict_all_hold"]),
        example_run=np.asarray(cols["example_run"], np.int64),
        example_failed=str(cols["example_failed"]),
    )
    for k in ("fan_len", "fan_pts", "traj_len", "traj_pts"):
        out[k] = np.asarray(cols[k])
    return out


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two float64 arrays hold the same values bit for bit (−0.0 ≠ 0.0)."""
    a, b = np.ascontiguousarray(a, np.float64), np.ascontiguousarray(b, np.float64)
    return a.shape == b.shape and bool(np.array_equal(a.view(np.int64), b.view(np.int64)))


def _split(pts: np.ndarray, lens: np.ndarray) -> list[np.ndarray]:
    ends = np.cumsum(lens)
    return [pts[a:b] for a, b in zip((ends - lens).tolist(), ends.tolist())]


def _keep_leading(items: dict, limit: int) -> None:
    """Of per-chunk lists keyed by first run, drop those that cannot be among the first ``limit``
    items in path order: the chunks already present before them hold ``limit`` items."""
    held = 0
    for k in sorted(items):
        if held >= limit:
            del items[k]
        else:
            held += len(items[k])


class StudyAssembler:
    """Incremental assembly of a :class:`VariantStudy` from chunk digests (:func:`digest_chunk`)
    that arrive in any order, each chunk once (an overlap is refused).

    Each :meth:`add` writes the chunk's per-run columns into arrays of the study's length at their
    run indices, adds its integer tallies, keeps what can still be among the first ``fan`` switch
    states / trajectories and 5 failed examples in path order, and stores its per-domain segment
    values: in memory while at most :data:`SPILL_SEGMENTS` segments are held, otherwise appended
    to one file per (domain, column) in a temporary directory. :meth:`finish` computes the
    statistics of the module docstring domain by domain (one domain's values in memory at a
    time). Every statistic depends only on the multiset of runs — sums are correctly rounded
    (:func:`fsum`), counts exact, quantiles, minima and maxima order statistics — so the study is
    the same, bit for bit, whatever the chunk size, the arrival order, memory or spill."""

    def __init__(self, ctx: StudyContext, *, spill_segments: int | None = None):
        self.ctx = ctx
        R, D = int(ctx.runs), len(ctx.domains)
        self.run = {k: np.empty(R, dt) for k, dt in RUN_KEEP.items()}
        self.spans: list[tuple[int, int]] = []  # (first, count), sorted
        self.done_runs = 0
        self.tallies = np.zeros((D, 3), np.int64)
        self.outer_total = self.unmatched = self.all_hold = 0
        self.vcounts = None
        self.examples: dict[int, list] = {}
        self.fan: dict[int, list] = {}
        self.traj: dict[int, list] = {}
        self.p_extra = ExactSum()
        self.limit = SPILL_SEGMENTS if spill_segments is None else int(spill_segments)
        self.held: dict[int, dict] = {}  # first -> the chunk's segment arrays, in memory
        self.held_segments = 0
        self.spill = None  # TemporaryDirectory once the segments go to files

    # -------------------------------------------------------------- feeding
    def _claim(self, first: int, count: int) -> None:
        if first < 0 or count < 1 or first + count > self.ctx.runs:
            raise InputError(
                "chunks", f"runs [{first}, {first + count}) not inside [0, {self.ctx.runs})"
            )
        j = bisect.bisect_left(self.spans, (first, count))
        prev_end = self.spans[j - 1][0] + self.spans[j - 1][1] if j else 0
        next_first = self.spans[j][0] if j < len(self.spans) else self.ctx.runs
        if first < prev_end or first + count > next_first:
            raise InputError("chunks", f"runs [{first}, {first + count}) overlap another chunk")
        self.spans.insert(j, (first, count))
        self.done_runs += count

    def add(self, dig: dict) -> None:
        """Take one chunk's digest (see the class docstring)."""
        first, count = int(dig["first"]), int(dig["count"])
        self._claim(first, count)
        for k in RUN_KEEP:
            self.run[k][first : first + count] = dig[k]
        self.tallies += dig["tallies"]
        self.outer_total += int(dig["outer_total"])
        self.unmatched += int(dig["unmatched"])
        vc = np.asarray(dig["verdict_counts"], np.int64)
        self.vcounts = vc.copy() if self.vcounts is None else self.vcounts + vc
        self.all_hold += int(dig["verdict_all_hold"])
        runs_failed = np.asarray(dig["example_run"]).tolist()
        if runs_failed:
            failed = json.loads(dig["example_failed"])
            self.examples[first] = [
                {"run": int(r), "failed": f} for r, f in zip(runs_failed, failed)
            ]
            _keep_leading(self.examples, 5)
        for key, store in (("fan", self.fan), ("traj", self.traj)):
            lens = np.asarray(dig[f"{key}_len"])
            if lens.size:
                store[first] = [a.copy() for a in _split(np.asarray(dig[f"{key}_pts"]), lens)]
                _keep_leading(store, self.ctx.fan)
        if "p_extra" in dig:
            self.p_extra.add(dig["p_extra"])
        seg = {f"seg_{k}": np.asarray(dig[f"seg_{k}"]) for k in SEG_KEEP}
        seg["seg_offsets"] = np.asarray(dig["seg_offsets"])
        if "p_offsets" in dig:
            seg["p_offsets"], seg["p_out"] = np.asarray(dig["p_offsets"]), np.asarray(dig["p_out"])
        self.held[first] = seg
        self.held_segments += int(seg["seg_offsets"][-1])
        if self.held_segments > self.limit:
            self._spill_held()

    def add_chunk(self, cols) -> None:
        """:meth:`add` of the digest of a chunk's columns (a dict or an open ``.npz``)."""
        self.add(digest_chunk(self.ctx, cols))

    # -------------------------------------------------------------- segments
    def _spill_path(self, i: int, key: str) -> str:
        return os.path.join(self.spill.name, f"d{i:06d}-{key}.bin")

    def _spill_held(self) -> None:
        """Append the held chunks' segment values to the per-(domain, column) files."""
        if self.spill is None:
            import tempfile

            self.spill = tempfile.TemporaryDirectory(prefix="srhc-assembly-")
        for first in sorted(self.held):
            seg = self.held.pop(first)
            for i in range(len(self.ctx.domains)):
                for off, keys in self._groups(seg):
                    a, b = int(off[i]), int(off[i + 1])
                    if a == b:
                        continue
                    for k in keys:
                        with open(self._spill_path(i, k), "ab") as f:
                            f.write(np.ascontiguousarray(seg[k][a:b]).tobytes())
        self.held_segments = 0

    @staticmethod
    def _groups(seg: dict):
        yield seg["seg_offsets"], [f"seg_{k}" for k in SEG_KEEP]
        if "p_offsets" in seg:
            yield seg["p_offsets"], ["p_out"]

    def _domain(self, i: int) -> dict:
        """Domain i's segment values of all chunks: ``dwell``, ``energy``, ``outer``, ``theory``,
        ``exact`` (segments that did not time out) and, for ``bounded``, ``p`` (all segments)."""
        dtypes = {f"seg_{k}": dt for k, dt in SEG_KEEP.items()} | {"p_out": np.float64}
        got: dict[str, list] = {k: [] for k in dtypes}
        for first in sorted(self.held):
            seg = self.held[first]
            for off, keys in self._groups(seg):
                a, b = int(off[i]), int(off[i + 1])
                for k in keys:
                    got[k].append(seg[k][a:b])
        if self.spill is not None:
            for k, dt in dtypes.items():
                path = self._spill_path(i, k)
                if os.path.exists(path):
                    got[k].append(np.fromfile(path, dtype=dt))
        out = {k: np.concatenate(v) if v else np.zeros(0, dtypes[k]) for k, v in got.items()}
        res = {k: out[f"seg_{k}"] for k in SEG_KEEP}
        res["p"] = out["p_out"]
        return res

    def close(self) -> None:
        self.held.clear()
        if self.spill is not None:
            self.spill.cleanup()
            self.spill = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -------------------------------------------------------------- statistics
    def finish(self, *, wall: float, engine_seconds: float) -> VariantStudy:
        """The :class:`VariantStudy` of the chunks added, which must cover runs ``[0, runs)``."""
        from analysis.runs import CHECKS

        ctx = self.ctx
        scenario, domains, variant, M, runs = (
            ctx.scenario, ctx.domains, ctx.variant, ctx.M, ctx.runs
        )  # fmt: skip
        q = float(getattr(scenario.controller, "time_penalty", 0.0))
        if self.done_runs != runs:
            raise InputError(
                "chunks",
                f"{len(self.spans)} chunks cover {self.done_runs} runs, the study has {runs}",
            )
        A = self.run
        term = A["termination"]
        goal = term == GOAL
        mc = A["min_clearance"]
        collided = np.isfinite(mc) & (mc <= 0)
        exited = A["run_outer"] > 0
        # success: reached the goal with no collision and no outer exit (a recovered one included)
        ok = goal & ~collided & ~exited
        successes = int(ok.sum())
        collisions = int(np.sum(collided))
        outer = int(np.sum(term == OUTER))
        timeouts = int(np.sum(term == TIMEOUT))
        outcomes = {
            "success": successes,
            "goal_with_collision": int(np.sum(goal & collided)),
            "goal_after_outer_exit": int(np.sum(goal & ~collided & exited)),
            "outer_exit": outer,
            "timeout": timeouts,
        }
        arrival = np.where(ok, A["t_end"], np.nan)
        energy_ok = np.where(ok, A["energy"], np.nan)

        # per domain: that domain's segment values, one domain at a time
        per_domain = []
        p_total = ExactSum()
        for i, d in enumerate(domains):
            inner_i, outer_i, to_i = (int(v) for v in self.tallies[i])
            entries = inner_i + outer_i + to_i
            row = {
                "domain": i + 1,
                "center": np.asarray(d.center, float).tolist(),
                "R": float(d.R),
                "eps": float(d.eps),
                "entries": entries,
                "inner": inner_i,
                "outer": outer_i,
                "timeouts": to_i,
            }
            if entries:
                g = self._domain(i)
                th, ex, en = g["theory"], g["exact"], g["energy"]
                cost = en + (M * g["outer"] if variant == "bounded" else 0.0)
                if q > 0:  # the running cost of the time-penalised law
                    cost = cost + q * g["dwell"]
                diff = summary(cost - th)
                mean_cost, mean_th, mean_ex = _fsum_mean(cost), _fsum_mean(th), _fsum_mean(ex)
                s_en, s_th = summary(en), summary(th)
                row.update(
                    exit_time=summary(g["dwell"]),
                    energy=s_en,
                    # the same bits give the same summary (cost = energy unless bounded; the
                    # theory is the exact cost for the exact law)
                    cost=copy.deepcopy(s_en) if _same_bits(cost, en) else summary(cost),
                    theory_I=s_th,
                    exact_I=copy.deepcopy(s_th) if _same_bits(ex, th) else summary(ex),
                    difference=diff,
                    z=diff["mean"] / diff["se"] if diff.get("se") and diff["se"] > 0 else math.nan,
                    relative_error=(mean_cost / mean_th - 1) if mean_th > 0 else math.nan,
                    energy_over_exact_I=(_fsum_mean(en) / mean_ex) if mean_ex > 0 else math.nan,
                )
                if variant == "bounded":
                    p = g["p"]
                    p_total.add(p[~np.isnan(p)])
                    sp, vp = fsum(p), fsum(p * (1 - p))
                    row.update(
                        p_out_measured=row["outer"] / entries,
                        p_out_theory=sp / entries,
                        z_out=(row["outer"] - sp) / math.sqrt(vp) if vp > 0 else math.nan,
                    )
                del g
            per_domain.append(row)

        # run-level Fleming comparison: Σ over the run's segments of cost vs Σ theory, goal runs
        cost_run = A["energy"] + (M * A["run_outer"] if variant == "bounded" else 0.0)
        if q > 0:
            cost_run = cost_run + q * A["t_end"]
        full = goal if variant != "bounded" else (term != TIMEOUT)
        full = full & np.isfinite(A["run_theory"])  # recovery domains carry their own theory
        run_theory, run_exact = A["run_theory"], A["run_exact"]
        diff = summary((cost_run - run_theory)[full])
        cost_exact = A["energy"] + q * A["t_end"] if q > 0 else A["energy"]
        dex = summary((cost_exact - run_exact)[full])
        ratio_den = _fsum_mean(run_theory[full])
        cost_mean = _fsum_mean(cost_run[full])
        fleming = {
            "runs": int(np.sum(full)),
            "cost_mean": cost_mean,
            "theory_mean": ratio_den,
            "exact_I_mean": _fsum_mean(run_exact[full]),
            "difference": diff,
            "z": diff["mean"] / diff["se"] if diff.get("se") and diff["se"] > 0 else math.nan,
            "ratio": (cost_mean / ratio_den) if ratio_den > 0 else math.nan,
            # energy against the optimal (exact-law) cost at the same entry states: ≥ 0 in mean
            "difference_to_exact_I": dex,
            "z_to_exact_I": dex["mean"] / dex["se"]
            if dex.get("se") and dex["se"] > 0
            else math.nan,
            "max_abs_relative_error_per_domain": max(
                (abs(r["relative_error"]) for r in per_domain if "relative_error" in r),
                default=math.nan,
            ),
            "theory": {
                "exact": "I = −log g (harmonic g)",
                "paper": "−log g_paper, g_paper = (R − r)/(R − ε)",
                "bounded": "I_M = −log g_M (cost = energy + M·1{outer})",
                "numerical": "−log g of the numerical solution",
            }[variant],
        }

        vd = {"checked": bool(ctx.verdicts)}
        if ctx.verdicts:
            vc = self.vcounts if self.vcounts is not None else np.zeros((len(CHECKS), 3), int)
            counts = {
                c: {"holds": int(vc[j, 0]), "fails": int(vc[j, 1]), "unchecked": int(vc[j, 2])}
                for j, c in enumerate(CHECKS)
            }
            examples = [e for k in sorted(self.examples) for e in self.examples[k]][:5]
            vd.update(counts=counts, all_hold=int(self.all_hold), examples=examples)
        bounded = None
        if variant == "bounded":
            bounded = bounded_theory(scenario, domains, M)
            k_fail = outer
            p_total.merge(self.p_extra)
            bounded.update(
                mission_failures=k_fail,
                mission_failure_frequency=k_fail / runs,
                mission_failure_ci=clopper_pearson(k_fail, runs),
                recovery=(
                    "the batch engine has no recovery: an outer exit ends the run"
                    if ctx.engine == "batch"
                    else "the Drake planner replans after an outer exit"
                ),
                outer_exits_total=int(self.outer_total),
                # Σ p_out(x_entry) over every segment (recovery domains with their own geometry)
                p_out_theory_total=p_total.value(),
            )
            if self.unmatched:
                bounded["mission_failure_interval_note"] = (
                    "the theoretical interval assumes no recovery (an outer exit ends the run)"
                )
        ci = clopper_pearson(successes, runs)
        finite_cb = A["clearance_bound"][np.isfinite(A["clearance_bound"])]
        fan_paths = [a for k in sorted(self.fan) for a in self.fan[k]][: ctx.fan]
        fan_traj = [a for k in sorted(self.traj) for a in self.traj[k]][: ctx.fan]
        return VariantStudy(
            scenario=str(getattr(scenario, "name", "")),
            variant=variant,
            M=M,
            engine=ctx.engine,
            seed=int(ctx.seed),
            runs=int(runs),
            successes=successes,
            collisions=collisions,
            outer_exits=outer,
            timeouts=timeouts,
            recoveries=int(np.sum(A["recoveries"])),
            success_probability=successes / runs,
            success_ci=ci,
            outcomes=outcomes,
            arrival_time=summary(arrival),
            energy=summary(energy_ok),
            switches=summary(A["switches"].astype(float)),
            min_clearance=float(np.nanmin(mc)) if np.any(np.isfinite(mc)) else math.nan,
            clearance_bound=float(finite_cb.min()) if finite_cb.size else math.nan,
            per_domain=per_domain,
            fleming=fleming,
            verdicts=vd,
            wall_seconds=float(wall),
            engine_seconds=float(engine_seconds),
            bounded=bounded,
            samples={
                "arrival_time": arrival[np.isfinite(arrival)],
                "energy": energy_ok[np.isfinite(energy_ok)],
                "switch_states": fan_paths,
                "trajectories": fan_traj,
                "unmatched_segments": self.unmatched,
            },
        )


def assemble_study(ctx: StudyContext, chunks, *, wall: float, engine_seconds: float):
    """The :class:`VariantStudy` of chunks covering runs ``[0, ctx.runs)``, each once, in any order.

    ``chunks``: the columns of :func:`compute_chunk` (dicts) or paths of ``.npz`` files holding
    them, each read once and reduced to its digest (:func:`digest_chunk`) for a
    :class:`StudyAssembler`; the result depends on the runs only, not on the chunks or their order.
    """
    with StudyAssembler(ctx) as asm:
        for z in _open_chunks(chunks):
            asm.add_chunk(z)
        return asm.finish(wall=wall, engine_seconds=engine_seconds)


def bounded_sweep(scenario, plan, Ms, *, runs: int, seed: int = 0, **kw) -> list[VariantStudy]:
    """:func:`run_study` of the bounded variant for each penalty M in ``Ms``."""
    Ms = [float(m) for m in Ms]
    if not Ms:
        raise InputError("M", "needs at least one penalty")
    return [run_study(scenario, plan, "bounded", runs=runs, seed=seed, M=m, **kw) for m in Ms]


def sweep_table(studies: list[VariantStudy]) -> list[dict]:
    """Rows of the M trade-off (paper Section VI): measured vs exact outer-exit numbers, mission
    failure with its interval, input bound, arrival time and energy."""
    rows = []
    for s in studies:
        b = s.bounded
        rows.append(
            {
                "M": s.M,
                "outer_exits": b["outer_exits_total"],
                "outer_exits_theory": b["p_out_theory_total"],
                "mission_failure": b["mission_failure_frequency"],
                "mission_failure_ci": b["mission_failure_ci"],
                "mission_failure_theory": b["mission_failure_interval"],
                "input_bound": b["input_bound"],
                "recoveries": s.recoveries,
                "collisions": s.collisions,
                "arrival_mean": s.arrival_time.get("mean"),
                "energy_mean": s.energy.get("mean"),
                "per_domain_p_out": [
                    (r.get("p_out_measured"), r.get("p_out_theory"), r.get("z_out"))
                    for r in s.per_domain
                ],
            }
        )
    return _json(rows)


def compare(a: VariantStudy, b: VariantStudy) -> dict:
    """Difference b − a of the mean arrival time and energy, with SE √(se_a² + se_b²)."""
    out = {"a": a.label, "b": b.label}
    for key in ("arrival_time", "energy"):
        ma, mb = a.__dict__[key], b.__dict__[key]
        d = mb["mean"] - ma["mean"]
        se = math.sqrt(ma["se"] ** 2 + mb["se"] ** 2)
        out[key] = {
            "difference": d,
            "se": se,
            "z": d / se if se > 0 else math.nan,
            "ratio": mb["mean"] / ma["mean"],
        }
    return _json(out)


def format_table(studies: list[VariantStudy]) -> str:
    """Headline table of a list of studies."""
    head = (
        f"{'variant':<14} {'runs':>7} {'success':>8} {'95% CI':>17} {'coll':>5} {'outer':>6} "
        f"{'t/o':>5} {'arrival ± SE':>16} {'energy ± SE':>16} {'over':>7} {'E/I':>7} "
        f"{'verdicts':>9}"
    )
    lines = [head, "-" * len(head)]
    for s in studies:
        ci = f"[{s.success_ci[0]:.4f},{s.success_ci[1]:.4f}]"
        arr = f"{s.arrival_time.get('mean', math.nan):.3f}±{s.arrival_time.get('se', math.nan):.3f}"
        en = f"{s.energy.get('mean', math.nan):.3f}±{s.energy.get('se', math.nan):.3f}"
        vh = s.verdicts.get("all_hold")
        vs = "n/a" if vh is None else f"{vh}/{s.runs}"
        lines.append(
            f"{s.label:<14} {s.runs:>7} {s.success_probability:>8.4f} {ci:>17} {s.collisions:>5} "
            f"{s.outer_exits:>6} {s.timeouts:>5} {arr:>16} {en:>16} "
            f"{s.arrival_time.get('n', 0):>7} {s.fleming.get('ratio', math.nan):>7.4f} {vs:>9}"
        )
    lines.append(
        "success: reached the goal with no collision and no outer exit; arrival time and energy "
        "over the successful runs ('over' of them)"
    )
    odd = [s for s in studies if s.outcomes["success"] < s.runs]
    for s in odd:
        o = s.outcomes
        lines.append(
            f"{s.label}: {o['success']} successes, {o['goal_with_collision']} reached the goal "
            f"after a collision, {o['goal_after_outer_exit']} after an outer exit, "
            f"{o['outer_exit']} ended at an outer sphere, {o['timeout']} timed out"
        )
    return "\n".join(lines)


def format_domains(s: VariantStudy) -> str:
    """Per-domain table: entries, mean exit time, energy vs theory (paired z), outer exits."""
    lines = [
        f"{s.label}: per domain (energy vs {s.fleming['theory']})",
        f"{'D_i':>4} {'entries':>8} {'E[τ]':>8} {'cost' if s.variant == 'bounded' else 'energy':>9} "
        f"{'theory':>9} {'diff ± SE':>20} "
        f"{'z':>6} {'outer':>6}"
        + (f" {'p_out':>9} {'theory':>9} {'z_out':>6}" if s.variant == "bounded" else ""),
    ]
    for r in s.per_domain:
        if not r["entries"]:
            lines.append(f"{r['domain']:>4} {0:>8}")
            continue
        d = r["difference"]
        extra = (
            f" {r['p_out_measured']:>9.2e} {r['p_out_theory']:>9.2e} {r['z_out']:>6.2f}"
            if s.variant == "bounded"
            else ""
        )
        lines.append(
            f"{r['domain']:>4} {r['entries']:>8} {r['exit_time']['mean']:>8.4f} "
            f"{r['cost']['mean']:>9.4f} {r['theory_I']['mean']:>9.4f} "
            f"{d['mean']:>+10.4f}±{d['se']:<9.4f} {r['z']:>6.2f} {r['outer']:>6}{extra}"
        )
    return "\n".join(lines)


def format_sweep(rows: list[dict]) -> str:
    head = (
        f"{'M':>6} {'outer':>7} {'theory':>9} {'mission fail':>13} {'95% CI':>19} "
        f"{'theory interval':>21} {'sup|u|':>9} {'arrival':>8} {'energy':>8}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        ci, th = r["mission_failure_ci"], r["mission_failure_theory"]
        lines.append(
            f"{r['M']:>6g} {r['outer_exits']:>7} {r['outer_exits_theory']:>9.2f} "
            f"{r['mission_failure']:>13.5f} {f'[{ci[0]:.5f},{ci[1]:.5f}]':>19} "
            f"{f'[{th[0]:.5f},{th[1]:.5f}]':>21} {r['input_bound']:>9.3f} "
            f"{(r['arrival_mean'] or math.nan):>8.3f} {(r['energy_mean'] or math.nan):>8.3f}"
        )
    return "\n".join(lines)
