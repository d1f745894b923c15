"""Monte Carlo certification of a scenario: many runs of the closed loop per controller variant.

For one scenario and its plan (:func:`srhc_drake.domains.plan_scenario`) and each controller
variant (``exact``, ``paper``, ``bounded`` with penalty M, ``numerical``), :func:`run_study`
simulates ``runs`` independent runs — with the batch engine (:mod:`srhc_drake.engine`, in chunks,
each path reproducible from (seed, path index)) or run by run with the Drake diagram
(:func:`diagrams.navigation.simulate`, run ``i`` seeded with ``seed + i``) — and reports:

* counts: runs, successes (goal reached), collisions (a measured clearance ≤ 0 along the path),
  outer exits, time-outs, recoveries (Drake only: replans after an outer exit);
* the success probability with the Clopper–Pearson interval
  ``[B(α/2; k, n − k + 1), B(1 − α/2; k + 1, n − k)]`` (``B`` the beta quantile, α = 0.05);
* arrival time and total control energy ``∫ ½ uᵀ a⁻¹ u dt`` of the successful runs: mean,
  standard error ``s/√n``, quantiles;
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
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from srhc_drake import exit_problem as ep
from srhc_drake.errors import InputError

__all__ = [
    "VariantStudy",
    "clopper_pearson",
    "summary",
    "run_study",
    "prepare_study",
    "compute_chunk",
    "assemble_study",
    "StudyContext",
    "bounded_sweep",
    "compare",
    "variants_for",
    "ENGINES",
]

ENGINES = ("batch", "drake")
GOAL, OUTER, TIMEOUT = 0, 1, 2
TERMINATION_CODES = {"goal": GOAL, "outer": OUTER, "timeout": TIMEOUT}
EXIT_CODES = {"inner": 0, "outer": 1, "timeout": 2}


# ------------------------------------------------------------------ statistics
def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval for p from k successes in n trials (Clopper–Pearson)."""
    from scipy.stats import beta

    if n <= 0 or not 0 <= k <= n:
        raise InputError("k", f"needs 0 ≤ k ≤ n and n > 0, got k={k}, n={n}")
    a = 1.0 - level
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def summary(x) -> dict:
    """n, mean, standard error s/√n, standard deviation, min, max and quantiles of finite x.

    The mean Σx/n and s² = Σ(x − mean)²/(n − 1) use correctly rounded sums (math.fsum).
    """
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "se": math.nan, "std": math.nan}
    mean = math.fsum(x.tolist()) / n  # correctly rounded: independent of the order of x
    sd = math.sqrt(math.fsum(((x - mean) ** 2).tolist()) / (n - 1)) if n > 1 else math.nan
    q = np.quantile(x, QUANTILES)
    return {
        "n": n,
        "mean": mean,
        "se": sd / math.sqrt(n) if n > 1 else math.nan,
        "std": sd,
        "min": float(np.min(x)),
        "max": float(np.max(x)),
        "quantiles": {f"q{int(round(100 * p)):02d}": float(v) for p, v in zip(QUANTILES, q)},
    }


def _json(v):
    if isinstance(v, dict):
        return {str(k): _json(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json(x) for x in v]
    if isinstance(v, np.ndarray):
        return _json(v.tolist())
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        v = float(v)
        return v if math.isfinite(v) else (None if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, np.bool_):
        return bool(v)
    return v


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


def _derive(cols: dict, P: int, domains, variant: str, M, tables) -> dict:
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
                variant, M, sx[done], d.center, d.eps, d.R, tables[i] if tables else None
            )
            th_all[done], ex_all[done] = th, ex
            np.add.at(run_theory, srun[done], th)
            np.add.at(run_exact, srun[done], ex)
        if variant == "bounded":
            p_all[m] = ep.bounded_outer_exit_probability(sx[m], d.center, d.eps, d.R, M)
    geo = cols.get("seg_geometry")
    if geo is not None and variant != "numerical":
        n = sx.shape[1]
        for j in np.nonzero(sd < 0)[0]:  # segments of recovery domains: their own (center, ε, R)
            c, e, r = geo[j, :n], float(geo[j, n]), float(geo[j, n + 1])
            if sexit[j] != 2:
                th, ex = _theory(variant, M, sx[j : j + 1], c, e, r)
                th_all[j], ex_all[j] = th[0], ex[0]
                run_theory[srun[j]] += th[0]
                run_exact[srun[j]] += ex[0]
            if variant == "bounded":
                p_all[j] = ep.bounded_outer_exit_probability(sx[j : j + 1], c, e, r, M)[0]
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
    for v in ("exact", "paper", "bounded", "numerical"):
        try:
            scenario.check_controller(v)
        except InputError:
            continue
        out.append(v)
    return out


def _theory(variant: str, M, x, center, eps, R, table=None):
    """(theory cost at the entry states, cost of the exact law) for one domain's segments."""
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
    pmin, pmax, ub = [], [], []
    for d, a, b in zip(domains, rmin, rmax):
        ctr = np.asarray(d.center, float)
        e1 = np.zeros_like(ctr)
        e1[0] = 1.0
        ra, rb = min(max(a, d.eps), d.R), min(max(b, d.eps), d.R)
        pmin.append(float(ep.bounded_outer_exit_probability(ctr + ra * e1, ctr, d.eps, d.R, M)))
        pmax.append(float(ep.bounded_outer_exit_probability(ctr + rb * e1, ctr, d.eps, d.R, M)))
        ub.append(ep.bounded_input_bound(d.eps, d.R, int(scenario.n), s=s, M=M))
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
        ne.solve_annulus_exit_problem(d.center, d.eps, d.R, drift, sig, **grid) for d in domains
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
    if isinstance(runs, bool) or not isinstance(runs, int | np.integer) or runs < 1:
        raise InputError("runs", f"must be a positive integer, got {runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError("seed", f"must be a non-negative integer, got {seed!r}")
    if isinstance(fan, bool) or not isinstance(fan, int | np.integer) or fan < 0:
        raise InputError("fan", f"must be a non-negative integer, got {fan!r}")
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
        from diagrams.navigation import build_navigation_diagram, simulate
        from srhc_drake.domains import RecedingHorizon

        diagram = ctx.cache.get("diagram")
        if diagram is None:
            from srhc_drake.domains import Plan

            # a planned Plan: the receding horizon that reproduces it (and recovers after an
            # outer exit); any other domain list: that fixed sequence
            if isinstance(ctx.plan, Plan):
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
    _derive(cols, count, ctx.domains, ctx.variant, ctx.M, ctx.tables)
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


#: above this many (runs × domains) run_study keeps its chunks on disk while it runs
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

    The runs are simulated in chunks (:func:`compute_chunk`) and the statistics assembled from the
    chunks in path order (:func:`assemble_study`) with correctly rounded sums, so the result does
    not depend on ``chunk``; :mod:`analysis.studies` runs the same chunks durably (to disk, with
    resume) or on Dask workers.
    """
    ctx = prepare_study(
        scenario, plan, variant, runs=runs, seed=seed, engine=engine, M=M, verdicts=verdicts,
        fan=fan, nav=nav, engine_options=engine_options,
    )  # fmt: skip
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise InputError("chunk", f"must be a positive integer, got {chunk!r}")
    from tqdm import tqdm

    t0 = time.perf_counter()
    engine_seconds = 0.0
    chunks = []
    # large studies keep their chunks in a temporary directory, not in memory (bounded RSS)
    spill = None
    if runs * len(ctx.domains) > SPILL_SEGMENTS:
        import tempfile

        from analysis.studies import encode_chunk

        spill = tempfile.TemporaryDirectory(prefix="srhc-study-")
    bar = tqdm(
        total=runs, unit="run", desc=f"{engine} {ctx.variant}", disable=not progress, leave=False
    )
    try:
        for first in range(0, runs, int(chunk)):
            m = min(int(chunk), runs - first)
            cols, es = compute_chunk(ctx, first, m)
            engine_seconds += es
            if spill is not None:
                path = os.path.join(spill.name, f"chunk-{first:012d}.npz")
                with open(path, "wb") as f:
                    f.write(encode_chunk(cols))
                chunks.append(path)
            else:
                chunks.append(cols)
            bar.update(m)
        bar.close()
        return assemble_study(
            ctx, chunks, wall=time.perf_counter() - t0, engine_seconds=engine_seconds
        )
    finally:
        bar.close()
        if spill is not None:
            spill.cleanup()


def _open_chunks(chunks):
    """Yield each chunk's columns (a dict, or an ``.npz`` path opened lazily) in the given order."""
    for c in chunks:
        if isinstance(c, str | os.PathLike):
            with np.load(c, allow_pickle=False) as z:
                yield z
        else:
            yield c


def _fsum_mean(v) -> float:
    """Correctly rounded mean of v (math.fsum): the same whatever order the values came in."""
    v = np.asarray(v, float)
    if v.size == 0:
        return math.nan
    try:
        return math.fsum(v.tolist()) / v.size
    except ValueError:  # inf − inf
        return math.nan


def assemble_study(ctx: StudyContext, chunks, *, wall: float, engine_seconds: float):
    """The :class:`VariantStudy` of chunks covering runs ``[0, ctx.runs)`` in path order.

    ``chunks``: the columns of :func:`compute_chunk` (dicts) or paths of ``.npz`` files holding
    them. Streams: one pass keeps the per-run columns (a few float64 per run) and the integer
    tallies, then one pass per domain gathers that domain's segments; per-segment arrays of the
    whole study are never held at once. Sums are correctly rounded (math.fsum), counts exact,
    quantiles from the gathered arrays, so the result depends on the runs only, not on the chunks.
    """
    from analysis.runs import CHECKS

    scenario, domains, variant, M, runs = ctx.scenario, ctx.domains, ctx.variant, ctx.M, ctx.runs
    D = len(domains)
    cols = {k: [] for k in RUN_COLUMNS}
    vcounts = np.zeros((len(CHECKS), 3), np.int64)
    all_hold = 0
    failed_examples: list[dict] = []
    fan_paths: list[np.ndarray] = []
    fan_traj: list[np.ndarray] = []
    tallies = np.zeros((D, 3), np.int64)  # per domain: inner, outer, timeout exits
    outer_total = unmatched = 0
    nxt = 0
    for z in _open_chunks(chunks):
        first, count = int(z["first"]), int(z["count"])
        if first != nxt:
            raise InputError("chunks", f"runs [{nxt}, {first}) are missing or overlap")
        nxt = first + count
        for k in RUN_COLUMNS:
            cols[k].append(np.asarray(z[k]))
        sd, sexit = np.asarray(z["seg_domain"]), np.asarray(z["seg_exit"])
        ok = sd >= 0
        for e in range(3):
            tallies[:, e] += np.bincount(sd[ok & (sexit == e)], minlength=D)[:D]
        outer_total += int(np.sum(sexit == 1))
        unmatched += int(np.sum(~ok))
        vcounts += np.asarray(z["verdict_counts"])
        all_hold += int(z["verdict_all_hold"])
        for r, f in zip(
            np.asarray(z["example_run"]).tolist(), json.loads(str(z["example_failed"]))
        ):
            if len(failed_examples) < 5:
                failed_examples.append({"run": int(r), "failed": f})
        pts, lens = np.asarray(z["fan_pts"]), np.asarray(z["fan_len"])
        for a, b in zip(np.cumsum(lens) - lens, np.cumsum(lens)):
            if len(fan_paths) < ctx.fan:
                fan_paths.append(pts[a:b])
        pts, lens = np.asarray(z["traj_pts"]), np.asarray(z["traj_len"])
        for a, b in zip(np.cumsum(lens) - lens, np.cumsum(lens)):
            if len(fan_traj) < ctx.fan:
                fan_traj.append(pts[a:b])
    if nxt != runs:
        raise InputError("chunks", f"cover runs [0, {nxt}), the study has {runs}")
    A = {k: np.concatenate(v) for k, v in cols.items()}
    term = A["termination"]
    goal = term == GOAL
    successes = int(goal.sum())
    mc = A["min_clearance"]
    collisions = int(np.sum(np.isfinite(mc) & (mc <= 0)))
    outer = int(np.sum(term == OUTER))
    timeouts = int(np.sum(term == TIMEOUT))
    arrival = np.where(goal, A["t_end"], np.nan)
    energy_ok = np.where(goal, A["energy"], np.nan)

    # per domain: one streaming pass over the chunks for each domain
    per_domain = []
    for i, d in enumerate(domains):
        inner_i, outer_i, to_i = (int(v) for v in tallies[i])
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
            g = {k: [] for k in ("dwell", "energy", "exit", "theory", "exact", "p")}
            for z in _open_chunks(chunks):
                sd, sexit = np.asarray(z["seg_domain"]), np.asarray(z["seg_exit"])
                m = sd == i
                done = m & (sexit != 2)
                g["dwell"].append(np.asarray(z["seg_dwell"])[done])
                g["energy"].append(np.asarray(z["seg_energy"])[done])
                g["exit"].append(sexit[done])
                g["theory"].append(np.asarray(z["seg_theory"])[done])
                g["exact"].append(np.asarray(z["seg_exact"])[done])
                if variant == "bounded":
                    g["p"].append(np.asarray(z["seg_p_out"])[m])
            g = {k: np.concatenate(v) if v else np.zeros(0) for k, v in g.items()}
            th, ex, en = g["theory"], g["exact"], g["energy"]
            cost = en + (M * (g["exit"] == 1) if variant == "bounded" else 0.0)
            diff = summary(cost - th)
            mean_cost, mean_th, mean_ex = _fsum_mean(cost), _fsum_mean(th), _fsum_mean(ex)
            row.update(
                exit_time=summary(g["dwell"]),
                energy=summary(en),
                cost=summary(cost),
                theory_I=summary(th),
                exact_I=summary(ex),
                difference=diff,
                z=diff["mean"] / diff["se"] if diff.get("se") and diff["se"] > 0 else math.nan,
                relative_error=(mean_cost / mean_th - 1) if mean_th > 0 else math.nan,
                energy_over_exact_I=(_fsum_mean(en) / mean_ex) if mean_ex > 0 else math.nan,
            )
            if variant == "bounded":
                p = g["p"]
                sp, vp = math.fsum(p.tolist()), math.fsum((p * (1 - p)).tolist())
                row.update(
                    p_out_measured=row["outer"] / entries,
                    p_out_theory=sp / entries,
                    z_out=(row["outer"] - sp) / math.sqrt(vp) if vp > 0 else math.nan,
                )
        per_domain.append(row)

    # run-level Fleming comparison: Σ over the run's segments of cost vs Σ theory, goal runs
    cost_run = A["energy"] + (M * A["run_outer"] if variant == "bounded" else 0.0)
    full = goal if variant != "bounded" else (term != TIMEOUT)
    full = full & np.isfinite(A["run_theory"])  # recovery domains carry their own theory
    run_theory, run_exact = A["run_theory"], A["run_exact"]
    diff = summary((cost_run - run_theory)[full])
    dex = summary((A["energy"] - run_exact)[full])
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
        "z_to_exact_I": dex["mean"] / dex["se"] if dex.get("se") and dex["se"] > 0 else math.nan,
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
        counts = {
            c: {"holds": int(vcounts[j, 0]), "fails": int(vcounts[j, 1]),
                "unchecked": int(vcounts[j, 2])}
            for j, c in enumerate(CHECKS)
        }  # fmt: skip
        vd.update(counts=counts, all_hold=int(all_hold), examples=failed_examples)
    bounded = None
    if variant == "bounded":
        bounded = bounded_theory(scenario, domains, M)
        k_fail = outer
        bounded.update(
            mission_failures=k_fail,
            mission_failure_frequency=k_fail / runs,
            mission_failure_ci=clopper_pearson(k_fail, runs),
            recovery=(
                "the batch engine has no recovery: an outer exit ends the run"
                if ctx.engine == "batch"
                else "the Drake planner replans after an outer exit"
            ),
            outer_exits_total=int(outer_total),
            # Σ p_out(x_entry) over every segment (recovery domains with their own geometry)
            p_out_theory_total=math.fsum(
                v
                for z in _open_chunks(chunks)
                for v in np.asarray(z["seg_p_out"]).tolist()
                if v == v
            ),
        )
        if unmatched:
            bounded["mission_failure_interval_note"] = (
                "the theoretical interval assumes no recovery (an outer exit ends the run)"
            )
    ci = clopper_pearson(successes, runs)
    finite_cb = A["clearance_bound"][np.isfinite(A["clearance_bound"])]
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
            "unmatched_segments": unmatched,
        },
    )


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
        f"{'t/o':>5} {'arrival ± SE':>16} {'energy ± SE':>16} {'E/I':>7} {'verdicts':>9}"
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
            f"{s.fleming.get('ratio', math.nan):>7.4f} {vs:>9}"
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
