"""Durable and distributed Monte Carlo studies: chunk store, manifest, resume, executors (issue 7).

A study (:func:`analysis.montecarlo.run_study`: ``runs`` runs of one controller variant over a
plan) is cut into chunks, each a contiguous block of run indices ``[first, first + count)``.
A chunk is a pure function of (study, first, count) (:func:`analysis.montecarlo.compute_chunk`:
batch run ``i`` is path ``i`` of the noise stream ``seed``, whatever the chunk). Where the chunk
is computed it is also reduced to its digest (:func:`analysis.montecarlo.digest_chunk`: per-run
columns, per-domain segment values, tallies), and the digests are assembled as they arrive, in
any order (:class:`analysis.montecarlo.StudyAssembler`: every statistic depends only on the
multiset of runs — correctly rounded sums, exact counts, order statistics), so the result is the
same, bit for bit, whatever the chunk size, the order in which chunks finish, the number of
workers, or how many times the study was interrupted and resumed. When the last chunk arrives
only the final statistics are left to compute (about 0.1 s for 48000 runs of ``paper_fig2``).

Chunk store (``--out DIR``)
    ``DIR/manifest.json`` holds the study's identity (:func:`study_identity`: scenario hash, plan
    hash, variant, M, seed, runs, engine, verdicts, fan, engine options — not the chunk size) and
    each finished chunk is one file ``chunk-FFFFFFFFFFFF-CCCCCCCCC.npz`` (first run, count) with
    its per-run and per-segment columns, written atomically: to a temporary file in DIR, flushed
    and fsync'ed, then ``os.replace`` d into place. A kill (SIGINT, SIGKILL, a lost worker) loses
    at most the chunks in flight; a stale temporary file is ignored and removed on resume.
    ``resume=True`` checks the manifest against the new request (a different study is refused
    with an ``InputError`` naming the field) and computes only the runs no chunk file covers, cut
    into chunks of the current size; the chunk files already there are read and digested while
    the executor computes the missing ones. The chunk files are byte-for-byte reproducible
    (:func:`encode_chunk`: a stored zip with fixed member order and dates), so a chunk recomputed
    elsewhere — a task of a killed Dask worker re-run on another — gives the same bytes.

Chunk integrity and the writer's lock
    Each chunk file also holds ``_identity`` (the study identity and the chunk's range, JSON) and
    ``_sha256`` (the SHA-256 of every other member's name and bytes). On resume every chunk file is
    checked (:func:`verify_chunk`): a truncated file, an edited value (even with the zip CRC
    recomputed), a chunk of another study under the same name, one whose range is not its name's,
    or one that overlaps another is named (one line on stderr), set aside as ``.bad-NAME`` and its
    runs computed again. ``DIR/lock`` (:class:`StudyLock`, ``fcntl.flock``) keeps a second writer
    out while a study runs; the kernel drops the lock when its holder dies, so a lock file left by
    a killed writer is stale and taken over. A lost Dask scheduler ends the study with a
    :class:`~srhc_drake.errors.ResourceError` (exit status 3): the chunks stored so far are kept
    and ``--resume`` continues.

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
    the last ones are cut smaller (:func:`taper_ranges`) so that the workers finish together. A worker that dies mid-task (its Nanny restarts it) has its task re-run
    by the scheduler; the chunk is written once, under its deterministic name.

Memory: the assembly keeps a few numbers per run (arrays of the study's length) and the
segments' values per domain — in memory up to :data:`analysis.assembly.SPILL_SEGMENTS`
segments, beyond that in temporary files, read back one domain at a time; the executors never
hold more than the chunks in flight. A 10⁶-run study stays well under 1 GiB
(``benchmarks/bench_scaling.py``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import math
import os
import re
import sys
import time
import uuid
import zipfile
from pathlib import Path

import numpy as np

from srhc_drake.checks import integer
from srhc_drake.errors import InputError, ResourceError
from srhc_drake.progress import progress_bar

__all__ = [
    "ChunkStore",
    "LocalExecutor",
    "DaskExecutor",
    "make_executor",
    "encode_chunk",
    "decode_chunk",
    "study_identity",
    "scenario_hash",
    "plan_hash",
    "run_durable_study",
    "chunk_ranges",
    "taper_ranges",
    "load_plan",
]

MANIFEST = "manifest.json"
LOCK = "lock"
#: 2: each chunk file holds its study identity and range (``_identity``) and a content hash
#: (``_sha256``); format-1 studies are refused on resume (their chunks carry neither)
FORMAT = 2
CHUNK_RE = re.compile(r"^chunk-(\d{12})-(\d{9})\.npz$")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


# ------------------------------------------------------------------ identity
def _canonical(v):
    """JSON-able canonical form; floats as their exact hex so that equal means bit-equal."""
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: _canonical(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, dict):
        return {str(k): _canonical(x) for k, x in sorted(v.items(), key=lambda kv: str(kv[0]))}
    if isinstance(v, list | tuple):
        return [_canonical(x) for x in v]
    if isinstance(v, np.ndarray):
        return _canonical(v.tolist())
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        return float(v).hex()
    return v if v is None or isinstance(v, str) else repr(v)


def _sha(doc) -> str:
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def scenario_hash(scenario) -> str:
    """SHA-256 of every field of the scenario except its name (exact float bits)."""
    doc = _canonical(scenario)
    if isinstance(doc, dict):
        doc.pop("name", None)
    return _sha(doc)


def plan_hash(plan) -> str:
    """SHA-256 of the plan's domains (centre, R, ε; exact float bits) and start."""
    doms = [(d.center, d.R, d.eps) for d in plan.domains]
    return _sha(_canonical({"domains": doms, "start": getattr(plan, "start", None)}))


def study_identity(ctx) -> dict:
    """What makes two studies the same (a resume must match it): not the chunk size."""
    return {
        "format": FORMAT,
        "scenario": str(getattr(ctx.scenario, "name", "")),
        "scenario_hash": scenario_hash(ctx.scenario),
        "plan_hash": plan_hash(ctx.plan),
        "variant": ctx.variant,
        "M": ctx.M,
        "seed": int(ctx.seed),
        "runs": int(ctx.runs),
        "engine": ctx.engine,
        "verdicts": bool(ctx.verdicts),
        "fan": int(ctx.fan),
        "engine_options": _canonical(ctx.engine_options),
    }


# ------------------------------------------------------------------ chunk files
#: members of a chunk file that are not columns: the study identity and range, the content hash
CHUNK_META = ("_identity", "_sha256")


def _chunk_identity(identity: dict, first: int, count: int) -> str:
    return json.dumps({"study": identity, "first": int(first), "count": int(count)}, sort_keys=True)


def _content_hash(members: list[tuple[str, bytes]]) -> str:
    """SHA-256 over the (name, bytes) of every member but ``_sha256``, in name order."""
    h = hashlib.sha256()
    for name, data in sorted(members):
        if name != "_sha256.npy":
            h.update(name.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def encode_chunk(cols: dict, identity: dict | None = None) -> bytes:
    """The ``.npz`` bytes of a chunk's columns: a stored zip, members in name order, fixed dates
    (numpy's own savez stamps the current time), so equal columns give equal bytes. With
    ``identity`` (:func:`study_identity`) the file also holds ``_identity`` (the identity and the
    chunk's range, JSON) and ``_sha256`` (:func:`_content_hash` of every other member), which
    :func:`verify_chunk` checks."""
    members = []
    cols = dict(cols)
    if identity is not None:
        cols["_identity"] = np.array(
            _chunk_identity(identity, int(cols["first"]), int(cols["count"]))
        )
    for name in sorted(cols):
        arr = np.asarray(cols[name])
        if arr.dtype == object:
            raise InputError(f"chunk.{name}", "object arrays cannot be stored")
        member = io.BytesIO()
        np.lib.format.write_array(member, arr, allow_pickle=False)
        members.append((name + ".npy", member.getvalue()))
    if identity is not None:
        member = io.BytesIO()
        np.lib.format.write_array(member, np.array(_content_hash(members)), allow_pickle=False)
        members.append(("_sha256.npy", member.getvalue()))
        members.sort()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, data in members:
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.external_attr = 0o600 << 16
            zf.writestr(info, data)
    return buf.getvalue()


def verify_chunk(data: bytes, identity: dict, first: int, count: int) -> str | None:
    """None when ``data`` is an intact chunk file of the study ``identity`` covering runs
    ``[first, first + count)``; otherwise what is wrong with it (truncated, not a chunk file, no
    content hash, content edited, another study, another range)."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            members = [(info.filename, zf.read(info)) for info in zf.infolist()]
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        return f"truncated or not a chunk file ({exc})"
    except Exception as exc:  # noqa: BLE001 - any failure to read is a bad chunk
        return f"unreadable ({type(exc).__name__}: {exc})"
    names = dict(members)
    if "_sha256.npy" not in names or "_identity.npy" not in names:
        return "no study identity or content hash (not written by this study)"

    def text(name):
        return str(np.lib.format.read_array(io.BytesIO(names[name]), allow_pickle=False))

    try:
        stored, ident = text("_sha256.npy"), text("_identity.npy")
    except Exception as exc:  # noqa: BLE001
        return f"unreadable identity or hash ({type(exc).__name__})"
    if _content_hash(members) != stored:
        return "content hash mismatch (edited or damaged)"
    try:
        doc = json.loads(ident)
    except ValueError:
        return "unreadable identity"
    want = json.loads(json.dumps(identity, sort_keys=True))
    if doc.get("study") != want:
        other = doc.get("study") if isinstance(doc.get("study"), dict) else {}
        keys = sorted(k for k in set(other) | set(want) if other.get(k) != want.get(k))
        return f"belongs to another study (differs in {', '.join(keys) or 'identity'})"
    if (doc.get("first"), doc.get("count")) != (int(first), int(count)):
        return f"holds runs [{doc.get('first')}, +{doc.get('count')}), not its file name's"
    return None


def decode_chunk(data: bytes) -> dict:
    """The columns of :func:`encode_chunk` bytes (without the identity and hash members)."""
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files if k not in CHUNK_META}


def _atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: temporary file, flush, fsync, os.replace."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:  # pragma: no cover - platforms without directory fsync
        pass


def chunk_ranges(start: int, stop: int, chunk: int) -> list[tuple[int, int]]:
    """``[start, stop)`` cut into (first, count) blocks of at most ``chunk`` runs."""
    return [(f, min(chunk, stop - f)) for f in range(start, stop, chunk)]


#: the last chunks of a study on several workers are cut into this many pieces
TAPER = 4


def taper_ranges(ranges: list[tuple[int, int]], workers: int) -> list[tuple[int, int]]:
    """``ranges`` with each of its last ``workers`` blocks cut into :data:`TAPER` pieces, so that
    several workers finish at nearly the same time: otherwise at the end one worker idles while
    the other finishes its last chunk (on average half a chunk's time). The study does not
    depend on how it is cut."""
    if workers < 2 or not ranges:
        return list(ranges)
    k = min(len(ranges), int(workers))
    out = list(ranges[:-k])
    for first, count in ranges[-k:]:
        out += chunk_ranges(first, first + count, -(-count // TAPER))
    return out


class StudyLock:
    """The writer's lock of a study directory: ``DIR/lock``, held with ``fcntl.flock`` for as long
    as the study runs, and holding the writer's host, pid and start time.

    Stale-lock rule: the lock is the kernel's ``flock`` on the file, not the file's existence. The
    kernel releases it when its holder exits, however it exits (SIGKILL included), so a lock file
    left behind by a dead writer is stale by definition and is taken over silently; a live
    writer's lock is refused with its host and pid named. (``flock`` does not reach across hosts
    on every network file system: run one writer per study directory.)"""

    def __init__(self, directory, field: str = "--out"):
        import fcntl

        self.path = Path(directory) / LOCK
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.pread(self.fd, 512, 0).decode(errors="replace").strip()
            except OSError:
                holder = ""
            os.close(self.fd)
            self.fd = None
            raise InputError(
                field,
                f"{Path(directory)} is in use by another writer ({holder or 'unknown'}); "
                "wait for it to finish",
            ) from None
        import socket

        info = f"host {socket.gethostname()} pid {os.getpid()} since {time.strftime('%FT%TZ', time.gmtime())}"
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, info.encode(), 0)

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the flock
            self.fd = None

    def __del__(self):
        self.release()


class ChunkStore:
    """A study's directory: the manifest, the writer's :class:`StudyLock` and one atomically
    written, self-verifying file per finished chunk (:func:`encode_chunk`, :func:`verify_chunk`).
    """

    def __init__(self, directory, identity: dict, *, resume: bool = False, field: str = "--out"):
        self.dir = Path(directory)
        self.identity = dict(identity)
        self.field = field
        self.lock = None
        self.bad: list[tuple[str, str]] = []
        man = self.dir / MANIFEST
        if self.dir.exists() and not self.dir.is_dir():
            raise InputError(field, f"{self.dir} exists and is not a directory")
        if self.dir.is_dir():
            self.lock = StudyLock(self.dir, field)
        try:
            self._open(man, resume, field)
        except BaseException:
            self.close()
            raise

    def _open(self, man: Path, resume: bool, field: str) -> None:
        if man.exists():
            if not resume:
                raise InputError(
                    field,
                    f"{self.dir} already holds a study; continue it with --resume "
                    "or choose another directory",
                )
            try:
                old = json.loads(man.read_text())
            except (OSError, ValueError) as exc:
                raise InputError("--resume", f"cannot read {man}: {exc}") from None
            for key in sorted(set(old) | set(self.identity)):
                if old.get(key) != self.identity.get(key):
                    raise InputError(
                        "--resume",
                        f"the study in {self.dir} differs in {key}: it has {old.get(key)!r}, "
                        f"this run asks for {self.identity.get(key)!r}",
                    )
        else:
            if resume:
                raise InputError("--resume", f"no study to resume in {self.dir}")
            self.dir.mkdir(parents=True, exist_ok=True)
            if self.lock is None:
                self.lock = StudyLock(self.dir, field)
            _atomic_write(man, json.dumps(self.identity, indent=1, sort_keys=True).encode())
        for stale in self.dir.glob(".chunk-*.tmp-*"):  # left by a killed writer
            stale.unlink(missing_ok=True)

    def close(self) -> None:
        """Release the writer's lock."""
        if self.lock is not None:
            self.lock.release()
            self.lock = None

    def _set_aside(self, path: Path, why: str) -> None:
        """Move a bad or redundant chunk file out of the study (``.bad-NAME``, kept to inspect)."""
        self.bad.append((path.name, why))
        os.replace(path, path.with_name(f".bad-{path.name}"))

    def verify(self, report=None) -> list[tuple[int, int, Path]]:
        """Check every chunk file (:func:`verify_chunk` against this study's identity and the range
        of its name); set aside each bad one — truncated, edited, foreign, mislabelled — naming it
        through ``report(name, why)``, and, of chunks that overlap (two writers with different
        chunk sizes), keep a non-overlapping set. Returns the good chunks; the runs of the others
        are computed again (:meth:`missing`)."""
        found = []
        for p in self.dir.iterdir():
            m = CHUNK_RE.match(p.name)
            if m:
                found.append((int(m.group(1)), int(m.group(2)), p))
        found.sort(key=lambda c: (c[0], -c[1]))
        good, end = [], 0
        for first, count, p in found:
            why = None
            if count < 1 or first + count > self.runs:
                why = f"runs [{first}, {first + count}) outside the study's [0, {self.runs})"
            elif first < end:
                why = "overlaps another chunk"
            else:
                try:
                    why = verify_chunk(p.read_bytes(), self.identity, first, count)
                except OSError as exc:
                    why = f"unreadable ({exc.strerror})"
            if why is None:
                good.append((first, count, p))
                end = first + count
            else:
                self._set_aside(p, why)
                if report is not None:
                    report(p.name, why)
        return good

    @property
    def runs(self) -> int:
        return int(self.identity["runs"])

    def chunks(self) -> list[tuple[int, int, Path]]:
        """The finished chunks (first, count, path) in path order; overlaps are refused."""
        out = []
        for p in self.dir.iterdir():
            m = CHUNK_RE.match(p.name)
            if m:
                out.append((int(m.group(1)), int(m.group(2)), p))
        out.sort()
        end = 0
        for first, count, p in out:
            if first < end or first + count > self.runs or count < 1:
                raise InputError(self.field, f"chunk file {p.name} overlaps another or the end")
            end = first + count
        return out

    def missing(self, chunk: int) -> list[tuple[int, int]]:
        """The runs no chunk file covers, as (first, count) blocks of at most ``chunk`` runs."""
        gaps, pos = [], 0
        for first, count, _ in self.chunks():
            gaps += chunk_ranges(pos, first, chunk)
            pos = first + count
        return gaps + chunk_ranges(pos, self.runs, chunk)

    def done(self) -> int:
        return sum(c for _, c, _ in self.chunks())

    def path(self, first: int, count: int) -> Path:
        return self.dir / f"chunk-{int(first):012d}-{int(count):09d}.npz"

    def write(self, first: int, count: int, data: bytes) -> Path:
        """Write one chunk atomically (idempotent: the same chunk gives the same bytes)."""
        p = self.path(first, count)
        _atomic_write(p, data)
        return p

    def paths(self) -> list[Path]:
        return [p for _, _, p in self.chunks()]


# ------------------------------------------------------------------ executors
def _limit_numba_threads() -> None:
    """Apply NUMBA_NUM_THREADS of the worker's environment even if numba was imported before the
    Nanny set it (numba reads it at import): N single-threaded workers then use N cores."""
    want = os.environ.get("NUMBA_NUM_THREADS")
    if want and want.isdigit() and int(want) >= 1:
        import numba

        if numba.get_num_threads() > int(want):
            numba.set_num_threads(int(want))


def _chunk_task(ctx, first: int, count: int, encode: bool = True):
    """One chunk where it runs (a Dask worker, or this process): ``(bytes, digest, seconds)`` —
    its chunk-file bytes (:func:`encode_chunk`; None unless ``encode``), its digest for the
    assembly (:func:`analysis.montecarlo.digest_chunk`, reduced here so that the process that
    assembles the study does little per chunk) and the engine seconds."""
    from analysis.montecarlo import compute_chunk, digest_chunk

    _limit_numba_threads()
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

        self.futs, self.ctx_f, self._it = {}, None, iter(())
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

    def __next__(self):
        try:
            fut, result = next(self._it)
        except StopIteration:
            self.close()
            raise
        except Exception as exc:  # noqa: BLE001 - the cluster went away under us
            raise _lost(exc) from None
        if not (isinstance(result, tuple) and len(result) == 3):  # a cancelled future's error
            raise _lost(result)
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


def _lost(what) -> ResourceError:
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
        from distributed import Client, LocalCluster

        self.cluster = None
        self._own_client = client is None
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
    """:func:`analysis.montecarlo.run_study` in chunks on ``executor`` (default in this process),
    streamed to the chunk store ``out`` (a directory; None: no store, only the digests are kept).

    ``resume``: continue the study already in ``out`` (refused if it is a different study); every
    chunk file there is verified first (:meth:`ChunkStore.verify`) and a bad one is named through
    ``report(name, why)`` (default: one line on stderr), set aside and computed again. The
    directory is locked for the whole study (:class:`StudyLock`).
    ``on_chunk(first, count)``: called after each chunk is stored. Returns the
    :class:`~analysis.montecarlo.VariantStudy`, equal (timings aside) to an uninterrupted
    ``run_study`` with the same arguments.
    """
    from analysis import montecarlo as mc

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
    from analysis import montecarlo as mc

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
        _atomic_write(store.dir / "study.json", json.dumps(doc, indent=1).encode())
    return study


# ------------------------------------------------------------------ hand-written plans
def _plan_number(field: str, v, *, positive: bool) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InputError(field, f"must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise InputError(field, "must be finite (no NaN or infinity)")
    if positive and v <= 0:
        raise InputError(field, f"must be positive, got {v:g}")
    return v


def load_plan(path, scenario):
    """A plan from a JSON file: the ``srhc plan --json`` document or a hand-written one with at
    least ``{"domains": [{"center": [...], "R": ..., "eps": ...}, ...]}`` (the last domain is the
    goal domain). Each domain is checked — n finite coordinates, 0 < ε < R finite — with an
    :class:`InputError` naming it (``plan.domains[3].eps``); the scenario fills in what a
    hand-written plan leaves out (start, goal, workspace, obstacles, the navigation function's k
    for the per-run verdicts)."""
    from srhc_drake.domains import Plan
    from srhc_drake.scenario import read_text_file

    text = read_text_file(path, "--plan", limit=64 * 2**20)
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise InputError("--plan", f"not valid JSON: {exc}") from None
    except RecursionError:
        raise InputError("--plan", "JSON nested too deeply") from None
    if (
        isinstance(doc, dict)
        and isinstance(doc.get("domains"), list)
        and len(doc["domains"]) > 10**5
    ):
        raise InputError("plan.domains", f"at most 100000 domains, got {len(doc['domains'])}")
    if not isinstance(doc, dict):
        raise InputError("plan", "must be a JSON object with a 'domains' list")
    doms = doc.get("domains")
    if not isinstance(doms, list) or not doms:
        raise InputError("plan.domains", "must be a non-empty list of {center, R, eps}")
    n = int(scenario.n)
    for i, d in enumerate(doms):
        f = f"plan.domains[{i}]"
        if not isinstance(d, dict):
            raise InputError(f, "must be an object {center, R, eps}")
        unknown = sorted(set(d) - {"center", "R", "eps"})
        if unknown:
            raise InputError(f"{f}.{unknown[0]}", "unknown key")
        for key in ("center", "R", "eps"):
            if key not in d:
                raise InputError(f"{f}.{key}", "is missing")
        c = d["center"]
        if not isinstance(c, list) or len(c) != n:
            raise InputError(f"{f}.center", f"must have {n} numbers, got {c!r}")
        for j, x in enumerate(c):
            _plan_number(f"{f}.center[{j}]", x, positive=False)
        R = _plan_number(f"{f}.R", d["R"], positive=True)
        eps = _plan_number(f"{f}.eps", d["eps"], positive=True)
        if not eps < R:
            raise InputError(f"{f}.eps", f"must be smaller than R = {R:g}, got {eps:g}")
    full = {"start", "goal", "goal_tolerance", "waypoints", "k", "gamma_slope", "workspace"}
    if full <= set(doc):
        try:
            return Plan.from_json_dict(doc)
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError("plan", f"cannot read the plan document: {exc}") from None
    if "k" in doc:
        k, beta = doc["k"], doc.get("beta_scale", 1.0)
        _plan_number("plan.k", k, positive=True)
        _plan_number("plan.beta_scale", beta, positive=True)
    else:
        from srhc_drake.domains import select_navigation

        nav, _ = select_navigation(scenario)
        k, beta = nav.k, nav.beta_scale
    centers = [d["center"] for d in doms]
    return Plan.from_json_dict(
        {
            "scenario": scenario.name,
            "start": scenario.start,
            "goal": scenario.goal,
            "goal_tolerance": scenario.goal_tolerance,
            "waypoints": [scenario.start, *centers],
            "domains": doms,
            "k": k,
            "beta_scale": beta,
            "gamma_slope": scenario.planner.gamma_slope,
            "workspace": {"center": scenario.workspace.center, "radius": scenario.workspace.radius},
            "obstacles": [{"center": o.center, "radius": o.radius} for o in scenario.obstacles],
            "seed": scenario.seed,
        }
    )
