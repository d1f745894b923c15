"""Assembly of a Monte Carlo study from its chunks: digests, the incremental assembler, the result.

Each chunk of runs is reduced where it was computed to its digest (:func:`digest_chunk`: the
per-run and per-segment values the statistics need, sums kept exact); a :class:`StudyAssembler`
takes the digests in any order, holds at most :data:`SPILL_SEGMENTS` segments' values in memory
(spilling the rest to files) and computes the statistics of the :class:`VariantStudy` at the end.
Every statistic depends only on the multiset of runs (correctly rounded sums,
:func:`srhc_drake.analysis.statistics.fsum`; exact counts; order statistics), so a study is the same, bit for
bit, whatever its chunk size, the order in which the chunks arrive, or where they were computed.
:func:`bounded_theory` is the theory the ``bounded`` study is compared with. The chunks themselves
are computed by :mod:`srhc_drake.analysis.studies.montecarlo`.
"""

from __future__ import annotations

import bisect
import copy
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.analysis.statistics import ExactSum, clopper_pearson, fsum, summary
from srhc_drake.analysis.statistics import json_value as _json
from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import TERM_GOAL as GOAL
from srhc_drake.core.markov import TERM_OUTER as OUTER
from srhc_drake.core.markov import TERM_TIMEOUT as TIMEOUT
from srhc_drake.exitlaw import closed_form as ep

if TYPE_CHECKING:
    from srhc_drake.analysis.studies.context import StudyContext

__all__ = [
    "SPILL_SEGMENTS",
    "StudyAssembler",
    "VariantStudy",
    "assemble_study",
    "bounded_theory",
    "digest_chunk",
]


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


#: the assembly holds at most this many segments' values in memory; beyond, it spills them to
#: files in a temporary directory (bounded memory for any number of runs)
SPILL_SEGMENTS = 2_000_000


def open_chunks(chunks):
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
    out: dict[str, Any] = {"first": first, "count": count}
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


#: the per-run columns of a study's ``samples["runs"]`` (for a per-run table), in run order
_RUN_TABLE_KEYS = (
    "termination",
    "t_end",
    "energy",
    "min_clearance",
    "switches",
    "recoveries",
    "run_outer",
)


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
        self.vcounts: np.ndarray | None = None
        self.examples: dict[int, list] = {}
        self.fan: dict[int, list] = {}
        self.traj: dict[int, list] = {}
        self.p_extra = ExactSum()
        self.limit = SPILL_SEGMENTS if spill_segments is None else int(spill_segments)
        self.held: dict[int, dict] = {}  # first -> the chunk's segment arrays, in memory
        self.held_segments = 0
        self.spill: tempfile.TemporaryDirectory[str] | None = None  # once segments go to files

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
        if self.spill is None:
            raise RuntimeError("no segment has been spilled to files yet")
        return os.path.join(self.spill.name, f"d{i:06d}-{key}.bin")

    def _spill_held(self) -> None:
        """Append the held chunks' segment values to the per-(domain, column) files."""
        if self.spill is None:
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
    def _domain_row(self, i: int, d: Any, q: float, p_total: ExactSum) -> dict:
        """Domain ``i``'s row of ``per_domain``: entries and exits by kind; with entries the
        summaries of dwell, energy, cost (energy + M·1{outer} for ``bounded``, + q·dwell with a time
        penalty) against the theory I and the exact I, their z and relative error; for
        ``bounded`` the measured vs predicted outer-exit probability (its segments' p_out are
        added to ``p_total``)."""
        variant, M = self.ctx.variant, self.ctx.M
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
        return row

    def _fleming(self, per_domain: list[dict], q: float) -> dict:
        """The run-level Fleming comparison: per run Σ of the segments' cost (energy, + M·outer
        exits for ``bounded``, + q·t_end with a time penalty) against Σ of the theory I over the
        runs that reached the goal (``bounded``: that did not time out) with a finite theory."""
        A, variant, M = self.run, self.ctx.variant, self.ctx.M
        term = A["termination"]
        goal = term == GOAL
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
        return {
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

    def _verdicts(self) -> dict:
        """The verdict record: per check of :data:`~srhc_drake.planning.verdicts.CHECKS` the runs
        where it holds, fails, is unchecked; the runs all of whose verdicts hold; the first five
        failed examples in run order."""
        from srhc_drake.planning.verdicts import CHECKS

        ctx = self.ctx
        vd: dict[str, Any] = {"checked": bool(ctx.verdicts)}
        if ctx.verdicts:
            vc = self.vcounts if self.vcounts is not None else np.zeros((len(CHECKS), 3), int)
            counts = {
                c: {"holds": int(vc[j, 0]), "fails": int(vc[j, 1]), "unchecked": int(vc[j, 2])}
                for j, c in enumerate(CHECKS)
            }
            examples = [e for k in sorted(self.examples) for e in self.examples[k]][:5]
            vd.update(counts=counts, all_hold=int(self.all_hold), examples=examples)
        return vd

    def _bounded(self, p_total: ExactSum, outer: int) -> dict:
        """The ``bounded`` variant's record: :func:`bounded_theory` with the measured mission
        failures (outer exits, Clopper-Pearson interval) and Σ p_out over every segment
        (``p_total`` of the plan's domains merged with the recovery domains')."""
        ctx = self.ctx
        scenario, domains, M, runs = ctx.scenario, ctx.domains, ctx.M, ctx.runs
        assert M is not None  # prepare_study resolves the bounded variant's M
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
        return bounded

    def finish(self, *, wall: float, engine_seconds: float) -> VariantStudy:
        """The :class:`VariantStudy` of the chunks added, which must cover runs ``[0, runs)``."""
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
        p_total = ExactSum()
        per_domain = [self._domain_row(i, d, q, p_total) for i, d in enumerate(domains)]
        fleming = self._fleming(per_domain, q)
        vd = self._verdicts()
        bounded = self._bounded(p_total, outer) if variant == "bounded" else None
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
                # the per-run columns in run order (RUN_KEEP), for a per-run table
                "runs": {k: A[k] for k in _RUN_TABLE_KEYS},
            },
        )


def assemble_study(ctx: StudyContext, chunks, *, wall: float, engine_seconds: float):
    """The :class:`VariantStudy` of chunks covering runs ``[0, ctx.runs)``, each once, in any order.

    ``chunks``: the columns of :func:`compute_chunk` (dicts) or paths of ``.npz`` files holding
    them, each read once and reduced to its digest (:func:`digest_chunk`) for a
    :class:`StudyAssembler`; the result depends on the runs only, not on the chunks or their order.
    """
    with StudyAssembler(ctx) as asm:
        for z in open_chunks(chunks):
            asm.add_chunk(z)
        return asm.finish(wall=wall, engine_seconds=engine_seconds)
