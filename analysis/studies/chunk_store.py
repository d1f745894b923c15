"""Chunk store of a durable Monte Carlo study (issue 7): the study's identity and hashes, the
byte-reproducible chunk files and their integrity check, the cutting of a study's runs into
chunks, and the writer's lock of the study directory. The study that uses it is
:func:`srhc_drake.analysis.studies.durable.run_durable_study`.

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
    runs computed again. The hash has no key: it catches accidents (truncation, bit rot, mixed
    studies), not a deliberate edit whose hash was recomputed (docs/distributed.md). ``DIR/lock`` (:class:`StudyLock`, ``fcntl.flock``) keeps a second writer
    out while a study runs; the kernel drops the lock when its holder dies, so a lock file left by
    a killed writer is stale and taken over. A lost Dask scheduler ends the study with a
    :class:`~srhc_drake.core.errors.ResourceError` (exit status 3): the chunks stored so far are kept
    and ``--resume`` continues.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import re
import time
import uuid
import zipfile
from pathlib import Path

import numpy as np

from srhc_drake.core.errors import InputError

__all__ = [
    "ChunkStore",
    "StudyLock",
    "encode_chunk",
    "verify_chunk",
    "decode_chunk",
    "atomic_write",
    "study_identity",
    "scenario_hash",
    "plan_hash",
    "chunk_ranges",
    "taper_ranges",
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


#: the parts of a plan that can change a study's result (the per-run verdicts read the plan's
#: world, k and goal; the engine its domains and start); timings and the evidence of the choice
#: of k are left out
PLAN_PARTS = ("domains", "start", "goal", "goal_tolerance", "waypoints", "k", "beta_scale",
              "gamma_slope", "workspace", "obstacles")  # fmt: skip


def plan_parts(plan) -> dict:
    """SHA-256 (first 16 hex digits) of each of :data:`PLAN_PARTS` of the plan (exact float
    bits): a resume names the parts that differ (issue 25: a plan whose ``obstacles`` list was
    emptied had the same domains, hence the same identity, and was resumed onto the real one)."""
    out = {}
    for part in PLAN_PARTS:
        v: object
        if part == "domains":
            v = [(d.center, d.R, d.eps) for d in plan.domains]
        else:
            v = getattr(plan, part, None)
        out[part] = _sha(_canonical(v))[:16]
    return out


def plan_hash(plan) -> str:
    """SHA-256 of every part of the plan that can change a study's result (:func:`plan_parts`)."""
    return _sha(plan_parts(plan))


def study_identity(ctx) -> dict:
    """What makes two studies the same (a resume must match it): not the chunk size."""
    return {
        "format": FORMAT,
        "scenario": str(getattr(ctx.scenario, "name", "")),
        "scenario_hash": scenario_hash(ctx.scenario),
        "plan_hash": plan_hash(ctx.plan),
        "plan_parts": plan_parts(ctx.plan),
        "variant": ctx.variant,
        "M": ctx.M,
        "seed": int(ctx.seed),
        "runs": int(ctx.runs),
        "engine": ctx.engine,
        "verdicts": bool(ctx.verdicts),
        "fan": int(ctx.fan),
        "engine_options": _canonical(ctx.engine_options),
    }


def describe_difference(old: dict, new: dict) -> str:
    """'' when the identities ``old`` (on disk) and ``new`` (asked for) agree, else the keys that
    differ: the plan's parts by name (``plan.obstacles``), the scenario's by its hash, a flag with
    both values; one line."""
    keys = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    if not keys:
        return ""
    parts = []
    op, np_ = old.get("plan_parts"), new.get("plan_parts")
    if "plan_parts" in keys and isinstance(op, dict) and isinstance(np_, dict):
        parts += [f"plan.{p}" for p in sorted(set(op) | set(np_)) if op.get(p) != np_.get(p)]
    for k in keys:
        if k in ("plan_parts", "plan_hash") and parts:
            continue
        if k in ("scenario_hash", "plan_hash", "plan_parts"):
            parts.append(k.removesuffix("_hash").replace("_parts", ""))
            continue
        a, b = repr(old.get(k)), repr(new.get(k))
        parts.append(f"{k} (it has {a[:60]}, this run asks for {b[:60]})")
    return ", ".join(dict.fromkeys(parts))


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


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: temporary file, flush, fsync, os.replace."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename is None:  # write/fsync errors name no file: say which (issue 25)
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise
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
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        self.fd: int | None = fd
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.pread(fd, 512, 0).decode(errors="replace").strip()
            except OSError:
                holder = ""
            os.close(fd)
            self.fd = None
            raise InputError(
                field,
                f"{Path(directory)} is in use by another writer ({holder or 'unknown'}); "
                "wait for it to finish",
            ) from None
        import socket

        info = f"host {socket.gethostname()} pid {os.getpid()} since {time.strftime('%FT%TZ', time.gmtime())}"
        os.ftruncate(fd, 0)
        os.pwrite(fd, info.encode(), 0)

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
            differ = describe_difference(old, self.identity)
            if differ:
                raise InputError("--resume", f"the study in {self.dir} differs in {differ}")
        else:
            if resume:
                raise InputError("--resume", f"no study to resume in {self.dir}")
            self.dir.mkdir(parents=True, exist_ok=True)
            if self.lock is None:
                self.lock = StudyLock(self.dir, field)
            atomic_write(man, json.dumps(self.identity, indent=1, sort_keys=True).encode())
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
        atomic_write(p, data)
        return p

    def paths(self) -> list[Path]:
        return [p for _, _, p in self.chunks()]
