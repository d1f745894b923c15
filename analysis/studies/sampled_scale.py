"""Plain Monte Carlo of the sampled-data design at scale: 10⁷–10⁹ paths on Dask (issue 24, item 3).

A study is ``runs`` runs of one design (:func:`srhc_drake.sampled.design.design_for_rate`) on one
scenario, in the batch engine's design mode (:func:`srhc_drake.engine.sampled.simulate_design`),
the real obstacles optionally grown by ``obstacle_grow``. Run i is path i of the noise stream
``seed`` (its own xoshiro256** generator seeded from (seed, i)), so a chunk [first, first + count)
is a pure function of (study, first, count), whatever the executor.

Memory flat in the number of paths: a chunk is simulated in batches of :data:`BATCH` paths, each
reduced at once to a *tally* (exact integer counts, and correctly rounded sums
(:func:`srhc_drake.analysis.statistics.fsum`) of the arrival time, its square, the energy and the
ledger, the smallest clearance); only tallies travel and are kept. The client adds the tallies of
the chunks as they finish (counts exactly; the sums are added as Python floats, so the reported
means agree to rounding, not bit for bit, across chunkings).

Durability: with ``out`` every finished chunk's tally is written to ``out/chunk-<first>-<count>.json``
atomically (temporary file, fsync, ``os.replace``; :func:`srhc_drake.analysis.studies.chunk_store
.atomic_write`) beside ``out/manifest.json`` (the study's identity: scenario hash, the design's law
table hash, rate, u_max, seed, runs, growth). ``resume=True`` checks the manifest (a different study
is refused with the differing field, exit 2) and simulates only the runs no chunk file covers; a
lost worker's task is re-run by the scheduler (``retries=3``), a lost scheduler or client stops
the study with :class:`srhc_drake.core.errors.ResourceError` (exit 3) and ``resume`` continues it.

Each tally also carries the engine's wall and CPU seconds (``time.process_time`` of the worker
process: on a shared host the wall seconds measure the other users' load too) and the worker's
resident memory (psutil: RSS at the
end of the chunk, and the peak ``ru_maxrss`` of the process), so that the study reports the
throughput per core (paths per engine-second) and the peak memory per worker.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from srhc_drake.sampled.design import SampledDesign
    from srhc_drake.scenario import Scenario

__all__ = ["ScaleContext", "scale_chunk", "run_scale_study", "merge_tallies"]

#: paths per engine call inside a chunk
BATCH = 20_000
#: the smallest chunk a distributed study cuts (issue 24: ≥ 10⁵ paths per task)
MIN_CHUNK = 100_000
_SUMS = ("t_goal", "t_goal2", "energy", "ledger", "ledger2")
_COUNTS = (
    "runs",
    "collisions",
    "goal",
    "timeouts",
    "lost",
    "uncovered",
    "outer_crossed",
    "recovered",
)


@dataclass(frozen=True)
class ScaleContext:
    """What a chunk task needs: the scenario, the design, the seed and the obstacle growth."""

    scenario: Scenario
    design: SampledDesign
    seed: int = 0
    obstacle_grow: float = 0.0
    batch: int = BATCH


def identity(ctx: ScaleContext, runs: int) -> dict:
    """The study's identity (a resume must match it; not the chunk size)."""
    from srhc_drake.analysis.studies.chunk_store import scenario_hash

    law = np.ascontiguousarray(ctx.design.law_params, dtype=np.float64)
    return {
        "format": "srhc-sampled-scale-1",
        "scenario": str(ctx.scenario.name),
        "scenario_hash": scenario_hash(ctx.scenario),
        "law_hash": hashlib.sha256(law.tobytes()).hexdigest(),
        "rate_hz": float(ctx.design.rate_hz),
        "u_max": float(ctx.design.u_max),
        "t_max": float(ctx.design.t_max),
        "seed": int(ctx.seed),
        "runs": int(runs),
        "obstacle_grow": float(ctx.obstacle_grow),
    }


def _memory() -> dict:
    import resource

    import psutil

    return {
        "rss": int(psutil.Process().memory_info().rss),
        "peak_rss": int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024,
    }


def scale_chunk(ctx: ScaleContext, first: int, count: int) -> dict:
    """The tally of runs [first, first + count) (module docstring)."""
    from srhc_drake.analysis.statistics import fsum
    from srhc_drake.analysis.studies.executors import limit_numba_threads
    from srhc_drake.engine.sampled import COLLISION, GOAL, TIMEOUT, simulate_design

    limit_numba_threads()
    sc, d = ctx.scenario, ctx.design
    obs = (sc.obstacle_centers, sc.obstacle_radii + float(ctx.obstacle_grow))
    tal: dict[str, Any] = {k: 0 for k in _COUNTS}
    parts: dict[str, list[float]] = {k: [] for k in _SUMS}
    mc, seconds, cpu = math.inf, 0.0, 0.0
    for f in range(first, first + count, ctx.batch):
        m = min(ctx.batch, first + count - f)
        c0 = time.process_time()
        r = simulate_design(sc, d, m, ctx.seed, first_path=f, obstacles=obs)
        cpu += time.process_time() - c0
        seconds += r.wall_seconds
        term = r.termination
        g = term == GOAL
        tal["runs"] += m
        tal["collisions"] += int(np.sum(term == COLLISION))
        tal["goal"] += int(g.sum())
        tal["timeouts"] += int(np.sum(term == TIMEOUT))
        tal["lost"] += int(r.lost.sum())
        tal["uncovered"] += int(r.uncovered.sum())
        tal["outer_crossed"] += int(r.outer_crossed.sum())
        tal["recovered"] += int(np.sum(r.recovery_episodes > 0))
        tg = r.t_end[g]
        parts["t_goal"].append(fsum(tg))
        parts["t_goal2"].append(fsum(tg * tg))
        parts["energy"].append(fsum(r.energy))
        parts["ledger"].append(fsum(r.ledger))
        parts["ledger2"].append(fsum(r.ledger * r.ledger))
        mc = min(mc, float(r.min_clearance.min()))
        del r, term, g, tg
    tal.update({k: math.fsum(v) for k, v in parts.items()})
    tal.update(
        first=int(first),
        count=int(count),
        min_clearance=mc,
        seconds=seconds,
        cpu=cpu,
        pid=os.getpid(),
        **_memory(),
    )
    return tal


def merge_tallies(tallies) -> dict:
    """Counts added exactly, sums with ``math.fsum``, the smallest clearance; per-worker peak
    memory and engine seconds."""
    tallies = list(tallies)
    out: dict[str, Any] = {k: sum(int(t[k]) for t in tallies) for k in _COUNTS}
    out.update({k: math.fsum(float(t[k]) for t in tallies) for k in _SUMS})
    out["min_clearance"] = min((float(t["min_clearance"]) for t in tallies), default=math.inf)
    out["engine_seconds"] = math.fsum(float(t["seconds"]) for t in tallies)
    out["engine_cpu_seconds"] = math.fsum(float(t.get("cpu", math.nan)) for t in tallies)
    peak: dict = {}
    for t in tallies:
        peak[t["pid"]] = max(peak.get(t["pid"], 0), int(t["peak_rss"]))
    out["peak_rss_per_worker"] = peak
    return out


def summarise(tot: dict, confidence: float = 0.95) -> dict:
    """P(collision) with its Clopper–Pearson interval and one-sided upper limit, the arrival time
    of the runs that arrived (mean ± SE), the other frequencies, throughput and memory."""
    from srhc_drake.analysis.statistics import clopper_pearson

    N, k, g = tot["runs"], tot["collisions"], tot["goal"]
    mean_t = tot["t_goal"] / g if g else math.nan
    var_t = (tot["t_goal2"] / g - mean_t * mean_t) * g / (g - 1) if g > 1 else math.nan
    lm = tot["ledger"] / N
    peak = max(tot["peak_rss_per_worker"].values(), default=0)
    return {
        "runs": N,
        "collisions": k,
        "p_collision": k / N,
        "collision_ci": clopper_pearson(k, N, confidence),
        "collision_upper": clopper_pearson(k, N, 2 * confidence - 1)[1],
        "confidence": confidence,
        "goal": g,
        "timeouts": tot["timeouts"],
        "lost": tot["lost"],
        "uncovered": tot["uncovered"],
        "outer_crossed": tot["outer_crossed"],
        "recovered": tot["recovered"],
        "arrival_time": {
            "mean": mean_t,
            "se": math.sqrt(max(var_t, 0.0) / g) if g > 1 else math.nan,
        },
        "energy_mean": tot["energy"] / N,
        "ledger": {
            "mean": lm,
            "se": math.sqrt(max(tot["ledger2"] / N - lm * lm, 0.0) / max(N - 1, 1)),
        },
        "min_clearance": tot["min_clearance"],
        "engine_seconds": tot["engine_seconds"],
        "paths_per_engine_second": N / tot["engine_seconds"] if tot["engine_seconds"] else math.nan,
        "engine_cpu_seconds": tot["engine_cpu_seconds"],
        "paths_per_cpu_second": N / tot["engine_cpu_seconds"]
        if tot["engine_cpu_seconds"]
        else math.nan,
        "peak_rss_per_worker_bytes": peak,
        "workers_seen": len(tot["peak_rss_per_worker"]),
    }


class _Store:
    """``out/manifest.json`` and one tally file per finished chunk (module docstring)."""

    def __init__(self, directory, ident: dict, resume: bool):
        self.dir = Path(directory)
        man = self.dir / "manifest.json"
        if man.exists():
            old = json.loads(man.read_text())
            if not resume:
                raise InputError("--out", f"{self.dir} already holds a study; add --resume")
            for key, v in ident.items():
                if old.get(key) != v:
                    raise InputError(
                        "--resume",
                        f"the study in {self.dir} differs in {key}: "
                        f"{old.get(key)!r} there, {v!r} now",
                    )
        else:
            if resume and self.dir.exists() and any(self.dir.iterdir()):
                raise InputError("--resume", f"{self.dir} holds no manifest.json")
            self.dir.mkdir(parents=True, exist_ok=True)
            from srhc_drake.analysis.studies.chunk_store import atomic_write

            atomic_write(man, json.dumps(ident, indent=1, sort_keys=True).encode())
        for tmp in self.dir.glob(".chunk-*.tmp-*"):
            tmp.unlink(missing_ok=True)

    def tallies(self) -> list[dict]:
        out = []
        for p in sorted(self.dir.glob("chunk-*-*.json")):
            try:
                out.append(json.loads(p.read_text()))
            except (OSError, ValueError):  # a torn file cannot exist (atomic), but be safe
                p.unlink(missing_ok=True)
        return out

    def write(self, tal: dict) -> None:
        from srhc_drake.analysis.studies.chunk_store import atomic_write

        name = f"chunk-{tal['first']}-{tal['count']}.json"
        atomic_write(self.dir / name, json.dumps(tal, sort_keys=True).encode())


def _missing(done: list[dict], runs: int, chunk: int) -> list[tuple[int, int]]:
    """The runs of [0, runs) no finished chunk covers, cut into chunks of at most ``chunk``."""
    from srhc_drake.analysis.studies.chunk_store import chunk_ranges

    cov = sorted((int(t["first"]), int(t["first"]) + int(t["count"])) for t in done)
    out, at = [], 0
    for a, b in cov:
        if a > at:
            out += chunk_ranges(at, a, chunk)
        at = max(at, b)
    if at < runs:
        out += chunk_ranges(at, runs, chunk)
    return out


def run_scale_study(
    scenario,
    design,
    *,
    runs: int,
    chunk: int = MIN_CHUNK,
    seed: int = 0,
    obstacle_grow: float = 0.0,
    out=None,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    client=None,
    confidence: float = 0.95,
    progress=None,
    batch: int = BATCH,
) -> dict:
    """Plain Monte Carlo of ``design``: ``runs`` runs in chunks of ``chunk`` on this process
    (no ``scheduler``/``workers``/``client``) or on Dask (module docstring); returns
    :func:`summarise` of all the finished chunks plus the wall time and the chunk count.
    ``progress(done, runs)`` after each chunk."""
    from srhc_drake.analysis.studies.executors import DaskExecutor, lost_scheduler

    runs = integer("--runs", runs)
    chunk = integer("--chunk", chunk)
    integer("--seed", seed, minimum=0)
    batch = integer("batch", batch)
    if resume and out is None:
        raise InputError("--resume", "needs --out DIR (the study to continue)")
    ctx = ScaleContext(scenario, design, int(seed), float(obstacle_grow), min(batch, chunk))
    store = _Store(out, identity(ctx, runs), resume) if out is not None else None
    done = store.tallies() if store else []
    todo = _missing(done, runs, chunk)
    t0 = time.perf_counter()
    n_done = sum(int(t["count"]) for t in done)
    dist = scheduler is not None or workers is not None or client is not None
    if not dist:
        for first, count in todo:
            tal = scale_chunk(ctx, first, count)
            if store:
                store.write(tal)
            done.append(tal)
            n_done += count
            if progress:
                progress(n_done, runs)
        n_workers = 1
    else:
        from distributed import as_completed

        ex = DaskExecutor(scheduler, workers, client=client)
        n_workers = ex.workers
        try:
            cf = ex.client.submit(lambda c: c, ctx, pure=False)
            futs = ex.client.map(
                scale_chunk,
                [cf] * len(todo),
                [f for f, _ in todo],
                [c for _, c in todo],
                retries=3,
                pure=False,
            )
            try:
                for fut, tal in as_completed(futs, with_results=True):
                    if store:
                        store.write(tal)
                    done.append(tal)
                    n_done += int(tal["count"])
                    fut.release()
                    if progress:
                        progress(n_done, runs)
            except Exception as exc:  # noqa: BLE001 - the cluster went away under us
                raise lost_scheduler(exc) from None
        finally:
            ex.close()
    res = summarise(merge_tallies(done), confidence)
    res.update(
        wall_seconds=time.perf_counter() - t0,
        chunks=len(done),
        chunk=chunk,
        workers=n_workers,
        rate_hz=design.rate_hz,
        u_max=design.u_max,
        obstacle_grow=float(obstacle_grow),
        seed=int(seed),
    )
    return res
