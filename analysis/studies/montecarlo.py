"""Monte Carlo certification of a scenario: many runs of the closed loop per controller variant.

For one scenario and its plan (:func:`srhc_drake.planning.plan_selection.plan_scenario`) and each controller
variant (``exact``, ``paper``, ``bounded`` with penalty M, ``numerical``), :func:`run_study`
simulates ``runs`` independent runs — with the batch engine (:mod:`srhc_drake.engine.api`, in chunks,
each path reproducible from (seed, path index)) or run by run with the Drake diagram
(:func:`srhc_drake.diagrams.builder.simulate`, run ``i`` seeded with ``seed + i``) — and reports:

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
  :func:`srhc_drake.exitlaw.closed_form.bounded_outer_exit_probability` at the entry states
  (z = (outer − Σp)/√Σp(1 − p)), the mission failure frequency with its Clopper–Pearson interval
  against the theoretical interval ``[1 − Π(1 − p_i(r_i^min)), 1 − Π(1 − p_i(r_i^max))]`` (p_i is
  increasing in the entry radius, which lies in ``[|d_i − ε_{i−1}|, d_i + ε_{i−1}]``), and the
  input bound :func:`srhc_drake.exitlaw.closed_form.bounded_input_bound` (largest over the domains);
* the per-run verdicts of :func:`srhc_drake.planning.verdicts.check_run`, counted over all runs (for the batch
  engine computed by :func:`srhc_drake.planning.verdicts.check_batch`, the same checks vectorized over a chunk).

Segments that ended in a time-out are left out of the per-domain energy statistics (their
energy is truncated) and counted. :func:`bounded_sweep` runs the bounded variant over several M.

Assembly: the runs are simulated in chunks (:func:`compute_chunk`); each chunk is reduced where
it was computed to its digest (:func:`digest_chunk`) and a :class:`StudyAssembler` takes the
digests in any order and computes the statistics at the end. Every statistic depends only on the
multiset of runs: sums are correctly rounded (:func:`fsum`, equal to ``math.fsum`` bit for bit),
counts exact, quantiles, minima and maxima order statistics. So a study is the same, bit for bit,
whatever its chunk size, the order in which the chunks arrive, or where they were computed
(:mod:`srhc_drake.analysis.studies.durable`: durable and distributed studies).
"""

from __future__ import annotations

import json
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.analysis.statistics import QUANTILES, ExactSum, clopper_pearson, fsum, summary  # noqa: F401
from srhc_drake.analysis.statistics import json_value as _json  # noqa: F401
from srhc_drake.analysis.studies.assembly import (  # noqa: F401  (re-exported: the assembly of a study)
    SPILL_SEGMENTS,
    StudyAssembler,
    VariantStudy,
    assemble_study,
    bounded_theory,
    digest_chunk,
)
from srhc_drake.analysis.studies.context import StudyContext
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import EXITS, TERM_GOAL, TERM_OUTER, TERM_TIMEOUT, TERMINATIONS
from srhc_drake.core.progress import progress_bar
from srhc_drake.core.variants import CONTROLLERS
from srhc_drake.exitlaw import closed_form as ep

if TYPE_CHECKING:
    from srhc_drake.core.geometry import Domain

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


def _numerical_tables(scenario, domains):
    from srhc_drake.exitlaw import numerical as ne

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


class _ChunkExtras:
    """What :func:`compute_chunk` gathers beside the run columns: the verdict counts per check
    (holds, fails, unchecked), the number of runs all of whose verdicts hold, up to five failing
    runs with their failed checks, and the switch states / trajectories of the first ``fan`` runs."""

    def __init__(self, n_checks: int) -> None:
        self.counts = np.zeros((n_checks, 3), np.int64)  # holds, fails, unchecked
        self.all_hold = 0
        self.ex_run: list[int] = []
        self.ex_failed: list[list[str]] = []
        self.fan_run: list[int] = []
        self.fan_pts: list[np.ndarray] = []
        self.traj: list[np.ndarray] = []

    def tally(self, ms, run_index: int, scenario, nav) -> None:
        """Add the verdicts of :func:`~srhc_drake.planning.verdicts.check_run` on one Markov
        string ``ms`` (run ``run_index``)."""
        from srhc_drake.planning.verdicts import CHECKS, check_run

        v = check_run(ms, scenario=scenario, V=nav)
        for j, c in enumerate(CHECKS):
            ch = v.checks[c]
            self.counts[j, 0 if ch.holds else (2 if ch.holds is None else 1)] += 1
        if v.all_hold:
            self.all_hold += 1
        elif len(self.ex_run) < 5:
            self.ex_run.append(run_index)
            self.ex_failed.append(list(v.failed))

    def columns(self, first: int, count: int, n: int) -> dict:
        """The chunk's extra columns (``first``, ``count``, verdicts, examples, fan, trajectories)."""
        return dict(
            first=np.int64(first),
            count=np.int64(count),
            verdict_counts=self.counts,
            verdict_all_hold=np.int64(self.all_hold),
            example_run=np.array(self.ex_run, np.int64),
            example_failed=np.array(json.dumps(self.ex_failed)),
            fan_run=np.array(self.fan_run, np.int64),
            fan_len=np.array([len(p) for p in self.fan_pts], np.int64),
            fan_pts=np.concatenate(self.fan_pts) if self.fan_pts else np.zeros((0, n)),
            traj_len=np.array([len(t) for t in self.traj], np.int64),
            traj_pts=np.concatenate(self.traj) if self.traj else np.zeros((0, n + 1)),
        )


def _batch_chunk(
    ctx: StudyContext, first: int, count: int, nav, acc: _ChunkExtras
) -> tuple[dict, float]:
    """Runs ``[first, first + count)`` on the batch engine (paths of the noise stream ``seed``):
    their columns and the engine's wall seconds; verdicts by
    :func:`~srhc_drake.planning.verdicts.check_batch` into ``acc``."""
    from srhc_drake.engine.api import simulate_scenario
    from srhc_drake.planning.verdicts import CHECKS

    scenario = ctx.scenario
    te = time.perf_counter()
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
        if len(acc.fan_run) >= ctx.fan:
            break
        if ns:
            acc.fan_run.append(first + p)
            acc.fan_pts.append(np.vstack([res.seg_x_entry[p, :1], res.seg_x_exit[p, :ns]]))
    if ctx.verdicts:  # the verdicts of check_run, vectorized over the chunk (check_batch)
        from srhc_drake.planning.verdicts import check_batch

        bv = check_batch(res, scenario=scenario, V=nav)
        for j, c in enumerate(CHECKS):
            h = bv.holds[c]
            acc.counts[j] += (int(np.sum(h == 1)), int(np.sum(h == 0)), int(np.sum(h == -1)))
        ok = bv.all_hold
        acc.all_hold = int(np.sum(ok))
        for p in np.nonzero(~ok)[0][:5]:
            acc.ex_run.append(first + int(p))
            acc.ex_failed.append(bv.failed(int(p)))
    return cols, engine_seconds


def _drake_diagram(ctx: StudyContext):
    """The study's Drake navigation diagram, built once and kept in ``ctx.cache``."""
    from srhc_drake.diagrams.builder import build_navigation_diagram
    from srhc_drake.planning.receding_horizon import RecedingHorizon

    diagram = ctx.cache.get("diagram")
    if diagram is None:
        from srhc_drake.planning.geodesic_horizon import GeodesicRecedingHorizon
        from srhc_drake.planning.plan import Plan
        from srhc_drake.planning.plan_selection import is_scenario_plan, plan_method

        scenario = ctx.scenario
        # the scenario's own plan (its provenance says so): the receding horizon that
        # reproduces it (and recovers after an outer exit); any other plan (--plan P,
        # hand-built): that fixed sequence
        source: RecedingHorizon | GeodesicRecedingHorizon | list[Domain]
        if isinstance(ctx.plan, Plan) and is_scenario_plan(scenario, ctx.plan):
            source = RecedingHorizon(scenario, seed=ctx.plan.seed)
        elif isinstance(ctx.plan, Plan) and plan_method(scenario) == "geodesic":
            # a world scenario: the plan's domains, a recovery replans geodesically from the
            # exit state (never the navigation function's receding horizon: no walls in it)
            source = GeodesicRecedingHorizon(scenario, plan=ctx.plan)
        else:
            source = list(ctx.domains)
        diagram = build_navigation_diagram(scenario, controller=ctx.variant, M=ctx.M, plan=source)
        ctx.cache["diagram"] = diagram
    return diagram


def _drake_chunk(
    ctx: StudyContext, first: int, count: int, nav, acc: _ChunkExtras
) -> tuple[dict, float]:
    """Runs ``[first, first + count)`` on the Drake diagram (run ``i`` seeded ``seed + i``):
    their columns and the engine's wall seconds; fan, trajectories and verdicts into ``acc``."""
    from srhc_drake.diagrams.builder import simulate

    scenario = ctx.scenario
    diagram = _drake_diagram(ctx)
    strings, engine_seconds = [], 0.0
    for i in range(first, first + count):
        te = time.perf_counter()
        r = simulate(scenario, ctx.seed + i, controller=ctx.variant, M=ctx.M, nav=diagram)
        engine_seconds += time.perf_counter() - te
        ms = r.markov
        strings.append(ms)
        if len(acc.fan_run) < ctx.fan and ms.segments:
            acc.fan_run.append(i)
            acc.fan_pts.append(np.array([ms.segments[0].x_entry] + [s.x_exit for s in ms.segments]))
        if len(acc.traj) < ctx.fan:
            step = max(1, r.x.shape[0] // 2000)
            acc.traj.append(np.ascontiguousarray(r.x[::step]))
        if ctx.verdicts:
            acc.tally(ms, i, scenario, nav)
    return _string_columns(strings, scenario, _domain_key(ctx.domains)), engine_seconds


def compute_chunk(ctx: StudyContext, first: int, count: int) -> tuple[dict, float]:
    """Simulate runs ``[first, first + count)`` of the study and return their columns
    (:data:`RUN_COLUMNS`, :data:`SEGMENT_COLUMNS`, per-run verdict counts, the switch states of
    the chunk's first ``fan`` runs) and the engine's wall seconds. Batch run ``i`` is path ``i`` of
    the noise stream ``seed``; Drake run ``i`` is seeded with ``seed + i``. The columns depend only
    on (context, first, count)."""
    from srhc_drake.planning.verdicts import CHECKS

    first, count = int(first), int(count)
    if first < 0 or count < 1 or first + count > ctx.runs:
        raise InputError("chunk", f"runs [{first}, {first + count}) not inside [0, {ctx.runs})")
    acc = _ChunkExtras(len(CHECKS))
    nav = ctx.navigation() if ctx.verdicts else None
    chunk = _batch_chunk if ctx.engine == "batch" else _drake_chunk
    cols, engine_seconds = chunk(ctx, first, count, nav, acc)
    q = float(getattr(ctx.scenario.controller, "time_penalty", 0.0))
    s = ctx.scenario.isotropic_scale() if q > 0 else None
    _derive(cols, count, ctx.domains, ctx.variant, ctx.M, ctx.tables, q, s)
    cols.update(acc.columns(first, count, int(ctx.scenario.n)))
    return cols, engine_seconds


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
    of :func:`srhc_drake.planning.verdicts.check_run`. ``fan``: how many runs keep their switch states (and, with
    Drake, their logged trajectory) for the plots. ``engine_options``: extra keyword arguments of
    :func:`srhc_drake.engine.api.simulate_scenario`.

    The runs are simulated in chunks (:func:`compute_chunk`), each reduced at once to its digest
    (:func:`digest_chunk`) and fed to a :class:`StudyAssembler`, whose statistics use correctly
    rounded sums, so the result does not depend on ``chunk``; :mod:`srhc_drake.analysis.studies.durable` runs the
    same chunks durably (to disk, with resume) or on Dask workers.
    """
    ctx = prepare_study(
        scenario, plan, variant, runs=runs, seed=seed, engine=engine, M=M, verdicts=verdicts,
        fan=fan, nav=nav, engine_options=engine_options,
    )  # fmt: skip
    integer("chunk", chunk)
    t0 = time.perf_counter()
    engine_seconds = 0.0
    bar = progress_bar(runs, unit="runs", desc=f"{engine} {ctx.variant}", enabled=progress)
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
        if b is None:
            raise InputError("M", f"the sweep is of the bounded law; {s.label} is not")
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
    out: dict[str, Any] = {"a": a.label, "b": b.label}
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
