"""Durable and distributed Monte Carlo studies (issue 7): a study run in chunks on an executor
(:mod:`srhc_drake.analysis.studies.executors`), streamed to a chunk store (:mod:`srhc_drake.analysis.studies.chunk_store`), resumed
after an interruption, and assembled into the same result whatever the chunking.

A study (:func:`srhc_drake.analysis.studies.montecarlo.run_study`: ``runs`` runs of one controller variant over a
plan) is cut into chunks, each a contiguous block of run indices ``[first, first + count)``.
A chunk is a pure function of (study, first, count) (:func:`srhc_drake.analysis.studies.montecarlo.compute_chunk`:
batch run ``i`` is path ``i`` of the noise stream ``seed``, whatever the chunk). Where the chunk
is computed it is also reduced to its digest (:func:`srhc_drake.analysis.studies.montecarlo.digest_chunk`: per-run
columns, per-domain segment values, tallies), and the digests are assembled as they arrive, in
any order (:class:`srhc_drake.analysis.studies.montecarlo.StudyAssembler`: every statistic depends only on the
multiset of runs — correctly rounded sums, exact counts, order statistics), so the result is the
same, bit for bit, whatever the chunk size, the order in which chunks finish, the number of
workers, or how many times the study was interrupted and resumed. When the last chunk arrives
only the final statistics are left to compute (about 0.1 s for 48000 runs of ``paper_fig2``).

Memory: the assembly keeps a few numbers per run (arrays of the study's length) and the
segments' values per domain — in memory up to :data:`srhc_drake.analysis.studies.assembly.SPILL_SEGMENTS`
segments, beyond that in temporary files, read back one domain at a time; the executors never
hold more than the chunks in flight. A 10⁶-run study stays well under 1 GiB
(``benchmarks/bench_scaling.py``).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from srhc_drake.analysis.studies.chunk_store import (
    ChunkStore,
    atomic_write,
    chunk_ranges,
    study_identity,
    taper_ranges,
)
from srhc_drake.analysis.studies.executors import LocalExecutor
from srhc_drake.core.checks import integer
from srhc_drake.core.progress import progress_bar

__all__ = [
    "run_durable_study",
]


# ------------------------------------------------------------------ the study
def run_durable_study(
    scenario,
    plan,
    variant: str,
    *,
    runs: int,
    out=None,
    resume: bool = False,
    executor=None,
    seed: int = 0,
    engine: str = "batch",
    M: float | None = None,
    chunk: int = 2000,
    verdicts: bool = True,
    fan: int = 40,
    engine_options: dict | None = None,
    progress: bool = False,
    on_chunk=None,
    report=None,
):
    """:func:`srhc_drake.analysis.studies.montecarlo.run_study` in chunks on ``executor`` (default in this process),
    streamed to the chunk store ``out`` (a directory; None: no store, only the digests are kept).

    ``resume``: continue the study already in ``out`` (refused if it is a different study); every
    chunk file there is verified first (:meth:`srhc_drake.analysis.studies.chunk_store.ChunkStore.verify`) and a bad
    one is named through ``report(name, why)`` (default: one line on stderr), set aside and computed again. The
    directory is locked for the whole study (:class:`srhc_drake.analysis.studies.chunk_store.StudyLock`).
    ``on_chunk(first, count)``: called after each chunk is stored. Returns the
    :class:`~srhc_drake.analysis.studies.montecarlo.VariantStudy`, equal (timings aside) to an uninterrupted
    ``run_study`` with the same arguments.
    """
    from srhc_drake.analysis.studies import montecarlo as mc

    integer("chunk", chunk)
    ctx = mc.prepare_study(
        scenario, plan, variant, runs=runs, seed=seed, engine=engine, M=M, verdicts=verdicts,
        fan=fan, engine_options=engine_options,
    )  # fmt: skip
    ident = study_identity(ctx)
    store = ChunkStore(out, ident, resume=resume) if out is not None else None
    try:
        return _run_stored(ctx, ident, store, chunk, executor, engine, progress, on_chunk, report)
    finally:
        if store is not None:
            store.close()


def _bad_chunk_notice(name: str, why: str) -> None:
    print(f"srhc: chunk {name}: {why}; set aside as .bad-{name}, its runs computed again",
          file=sys.stderr)  # fmt: skip


def _run_stored(ctx, ident, store, chunk, executor, engine, progress, on_chunk, report):
    from srhc_drake.analysis.studies import montecarlo as mc

    stored = store.verify(report or _bad_chunk_notice) if store is not None else []
    ranges = store.missing(int(chunk)) if store else chunk_ranges(0, ctx.runs, int(chunk))
    own = executor is None
    executor = executor or LocalExecutor()
    ranges = taper_ranges(ranges, int(getattr(executor, "workers", 1)))
    t0 = time.perf_counter()
    engine_seconds = 0.0
    todo = sum(c for _, c in ranges)
    bar = progress_bar(
        ctx.runs, initial=ctx.runs - todo, unit="runs", desc=f"{engine} {ctx.variant}",
        enabled=progress,
    )  # fmt: skip
    stream = None
    with mc.StudyAssembler(ctx) as asm:
        try:
            # submitted first (Dask), so that the workers compute while the chunks already
            # stored by an interrupted run are read here
            stream = executor.chunks(ctx, ranges, encode=store is not None)
            for _, _, path in stored:
                with np.load(path, allow_pickle=False) as z:
                    asm.add_chunk(z)
            for first, count, data, digest, seconds in stream:
                engine_seconds += seconds
                if store is not None:
                    store.write(first, count, data)
                asm.add(digest)
                bar.update(count)
                if on_chunk is not None:
                    on_chunk(first, count)
        finally:
            if stream is not None:
                stream.close()
            bar.close()
            if own:
                executor.close()
        study = asm.finish(wall=time.perf_counter() - t0, engine_seconds=engine_seconds)
    if store is not None:
        doc = study.to_dict()
        doc["identity"] = ident
        atomic_write(store.dir / "study.json", json.dumps(doc, indent=1).encode())
    return study
