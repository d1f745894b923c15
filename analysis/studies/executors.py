"""Executors of a durable Monte Carlo study (issue 7): the chunks of a study computed in this
process or on Dask distributed, streamed back as they finish to
:func:`srhc_drake.analysis.studies.durable.run_durable_study`.

Executors
    ``executor.chunks(ctx, ranges, encode)`` yields ``(first, count, bytes, digest, seconds)`` per
    chunk as it finishes (the bytes only with ``encode``, that is with a chunk store).
    :class:`LocalExecutor` runs the chunks in this process (numba uses every core for the paths of
    a chunk). :class:`DaskExecutor` submits one task per chunk to Dask distributed: a scheduler
    address (``tcp://host:8786``) or, by default, a ``LocalCluster`` of processes (one per core,
    ``threads_per_worker=1``, ``NUMBA_NUM_THREADS=1`` in the workers so that N workers use N
    cores; no dashboard, so the workers' statistical profiler is off). The tasks return the chunk
    bytes and the digest to this process, which writes the bytes and adds the digest: the workers
    need no shared file system, and this process — which shares the cores with local workers —
    does little per chunk. The chunks are submitted with one ``client.map``; on several workers
    the last ones are cut smaller (:func:`srhc_drake.analysis.studies.chunk_store.taper_ranges`) so that the workers
    finish together. A worker that dies mid-task (its Nanny restarts it) has its task re-run by
    the scheduler; the chunk is written once, under its deterministic name.
"""

from __future__ import annotations

import os
import re
import time
import uuid
from collections.abc import Iterator
from typing import Any

from srhc_drake.analysis.studies.chunk_store import encode_chunk, study_identity
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError, ResourceError

__all__ = [
    "LocalExecutor",
    "DaskExecutor",
    "make_executor",
]


# ------------------------------------------------------------------ executors
def limit_numba_threads() -> None:
    """Apply NUMBA_NUM_THREADS of the worker's environment even if numba was imported before the
    Nanny set it (numba reads it at import): N single-threaded workers then use N cores."""
    want = os.environ.get("NUMBA_NUM_THREADS")
    if want and want.isdigit() and int(want) >= 1:
        import numba

        if numba.get_num_threads() > int(want):
            numba.set_num_threads(int(want))


def _chunk_task(ctx, first: int, count: int, encode: bool = True):
    """One chunk where it runs (a Dask worker, or this process): ``(bytes, digest, seconds)`` —
    its chunk-file bytes (:func:`srhc_drake.analysis.studies.chunk_store.encode_chunk`; None unless ``encode``), its
    digest for the assembly (:func:`srhc_drake.analysis.studies.montecarlo.digest_chunk`, reduced here so that the
    process that assembles the study does little per chunk) and the engine seconds."""
    from srhc_drake.analysis.studies.montecarlo import compute_chunk, digest_chunk

    limit_numba_threads()
    cols, seconds = compute_chunk(ctx, first, count)
    data = encode_chunk(cols, study_identity(ctx)) if encode else None
    return data, digest_chunk(ctx, cols), seconds


def _identity_task(x):
    return x


class LocalExecutor:
    """Runs the chunks one after another in this process."""

    workers = 1

    def chunks(self, ctx, ranges, encode: bool = True):
        """An iterator of (first, count, bytes, digest, engine seconds) for each (first, count)
        in ``ranges`` (see :func:`_chunk_task`), computed as it is iterated."""
        for first, count in ranges:
            data, digest, seconds = _chunk_task(ctx, first, count, encode)
            yield first, count, data, digest, seconds

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _TaskStream:
    """The chunk tasks of one study on Dask, submitted when it is made; iterating yields
    (first, count, bytes, digest, seconds) as tasks finish, ``close()`` cancels the rest."""

    def __init__(self, client, ctx, ranges, encode: bool):
        from distributed import as_completed

        self.futs: dict = {}
        self.ctx_f = None
        #: (future, result) pairs as tasks finish: a ``distributed.as_completed``
        self._it: Iterator[tuple[Any, Any]] = iter(())
        self.client = client
        ranges = list(ranges)
        if not ranges:
            return
        tag = uuid.uuid4().hex[:10]
        # the context as a task (not scattered data): the scheduler can recompute it if the
        # worker holding it dies
        self.ctx_f = client.submit(_identity_task, ctx, key=f"srhc-context-{tag}", pure=False)
        # one map (one graph update for the scheduler) rather than a submit per chunk: less of
        # the client's and scheduler's CPU, which local workers share
        n = len(ranges)
        futs = client.map(
            _chunk_task, [self.ctx_f] * n, [f for f, _ in ranges], [c for _, c in ranges],
            [encode] * n, key=[f"srhc-chunk-{tag}-{f}-{c}" for f, c in ranges], retries=3,
            pure=False,
        )  # fmt: skip
        self.futs = dict(zip(futs, ranges))
        self._it = as_completed(list(self.futs), with_results=True)

    def __iter__(self):
        return self

    def _wait_for_ready(self) -> None:
        """Block until a task is ready (or none is left), checking every
        :data:`WORKER_POLL_SECONDS` that the cluster still has a worker: with none for
        :data:`WORKERLESS_SECONDS` (every worker killed, issue 25) the study ends with a
        ResourceError (exit 3, resumable) instead of waiting for ever."""
        has_ready = getattr(self._it, "has_ready", None)
        is_empty = getattr(self._it, "is_empty", None)
        if has_ready is None or is_empty is None or self.client is None:
            return
        alone_since, poll = None, 0.0
        while not has_ready() and not is_empty():
            now = time.monotonic()
            if now >= poll:
                poll = now + WORKER_POLL_SECONDS
                try:
                    workers = len(self.client.scheduler_info().get("workers", {}))
                except Exception as exc:  # noqa: BLE001 - the scheduler went away
                    raise lost_scheduler(exc) from None
                if workers:
                    alone_since = None
                elif alone_since is None:
                    alone_since = now
                elif now - alone_since >= WORKERLESS_SECONDS:
                    raise ResourceError(
                        "--scheduler",
                        f"no Dask worker left for {WORKERLESS_SECONDS:g} s; the finished chunks "
                        "are kept: rerun with --resume",
                    )
            time.sleep(0.05)

    def __next__(self):
        try:
            self._wait_for_ready()
            fut, result = next(self._it)
        except StopIteration:
            self.close()
            raise
        except ResourceError:
            raise
        except Exception as exc:  # noqa: BLE001 - the cluster went away under us
            raise lost_scheduler(exc) from None
        if not (isinstance(result, tuple) and len(result) == 3):  # a cancelled future's error
            raise lost_scheduler(result)
        data, digest, seconds = result
        first, count = self.futs.pop(fut)
        fut.release()
        return first, count, data, digest, seconds

    def close(self) -> None:
        for fut in self.futs:
            fut.cancel()
        self.futs = {}
        if self.ctx_f is not None:
            self.ctx_f.release()
            self.ctx_f = None


#: the answer to a cluster flag without the optional packages of the cluster mode
CLUSTER_EXTRA = "the cluster mode needs dask and distributed: pip install 'srhc-drake[cluster]'"


def _distributed(field: str):
    """``(Client, LocalCluster)`` of ``distributed``, imported now: the cluster mode's packages
    (dask, distributed) are the optional extra ``[cluster]``; without them an InputError naming
    the flag ``field`` (one line, exit status 2)."""
    try:
        import dask  # noqa: F401
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(field, CLUSTER_EXTRA) from None
    return Client, LocalCluster


#: a cluster without a worker for this long ends the study (exit 3, resumable); polled this often
WORKERLESS_SECONDS = 20.0
WORKER_POLL_SECONDS = 2.0

#: distributed's loggers whose tracebacks reach stderr when the scheduler is lost (a 33-line
#: "distributed.client - ERROR" before the one-line message, issue 25): only CRITICAL passes
QUIET_LOGGERS = ("distributed", "distributed.client", "distributed.core", "distributed.comm",
                 "distributed.batched", "distributed.utils", "distributed.worker",
                 "distributed.nanny", "distributed.scheduler", "tornado", "tornado.application",
                 "asyncio")  # fmt: skip


def quiet_dask_logs() -> None:
    """Raise the level of :data:`QUIET_LOGGERS` to CRITICAL: a lost scheduler or worker is told in
    the study's one line (:func:`lost_scheduler`), not in distributed's tracebacks."""
    import logging

    for name in QUIET_LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL)


def lost_scheduler(what) -> ResourceError:
    """The ResourceError (exit 3, resumable) of a lost Dask scheduler or its workers."""
    return ResourceError(
        "--scheduler",
        f"lost the Dask scheduler or its workers ({type(what).__name__}); the finished chunks "
        "are kept: rerun with --resume",
    )


class DaskExecutor:
    """Runs the chunks as tasks on Dask distributed.

    ``scheduler``: the address of a running scheduler (``tcp://host:8786``), or ``None`` /
    ``"local"`` for a ``LocalCluster`` of ``workers`` processes (default: one per core),
    ``threads_per_worker=1``, ``NUMBA_NUM_THREADS=1``. ``client``: an existing
    ``distributed.Client`` to use instead (not closed here).
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None, client=None):
        Client, LocalCluster = _distributed("--scheduler" if workers is None else "--workers")

        self.cluster = None
        self._own_client = client is None
        quiet_dask_logs()
        if client is not None:
            self.client = client
        elif scheduler in (None, "local"):
            n = int(workers or os.cpu_count() or 1)
            import logging

            import dask

            # no dashboard, so no use for the workers' statistical profiler: it would take the
            # GIL every 10 ms from the chunk in flight (about 1 % of each worker's core)
            with dask.config.set({"distributed.worker.profile.enabled": False}):
                self.cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                    env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
                )
            self.client = Client(self.cluster)
        else:
            if not re.match(r"^(tcp|tls|inproc|ws|wss|ucx)://[^\s]+$|^[\w.-]+:\d+$", scheduler):
                raise InputError(
                    "--scheduler",
                    f"not a scheduler address: {scheduler[:80]!r} (tcp://host:8786 or 'local')",
                )
            try:
                self.client = Client(scheduler, timeout=10)
            except (OSError, ValueError, TypeError) as exc:
                raise InputError("--scheduler", f"cannot reach {scheduler[:80]}: {exc}") from None
        self.workers = len(self.client.scheduler_info().get("workers", {})) or int(workers or 1)
        quiet_dask_logs()  # again: a LocalCluster's silence_logs resets the levels

    def chunks(self, ctx, ranges, encode: bool = True) -> _TaskStream:
        """Submit one task per range now; the returned iterator yields (first, count, bytes,
        digest, seconds) as they finish (see :func:`_chunk_task`)."""
        return _TaskStream(self.client, ctx, ranges, encode)

    def close(self) -> None:
        if self._own_client:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def make_executor(scheduler: str | None = None, workers: int | None = None):
    """:class:`LocalExecutor` without scheduler and workers, else a :class:`DaskExecutor`."""
    if workers is not None:
        integer("--workers", workers)
    if scheduler is None and workers is None:
        return LocalExecutor()
    if scheduler is not None and not isinstance(scheduler, str):
        raise InputError("--scheduler", f"must be an address or 'local', got {scheduler!r}")
    return DaskExecutor(scheduler, workers)
