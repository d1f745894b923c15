"""Durable Monte Carlo studies (srhc_drake.analysis.studies.durable, ``srhc montecarlo --out/--resume``, issue 7).

The reference is always an uninterrupted in-process :func:`srhc_drake.analysis.studies.montecarlo.run_study` with
the same seed and a different chunk size; interrupted studies (SIGKILL, SIGINT of a real
``srhc`` subprocess) are resumed and must give the same statistics bit for bit (the JSON of every
field but the timings), with every run stored exactly once.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scenes import SMALL_SCENE

from srhc_drake.analysis.studies import assembly, executors
from srhc_drake.analysis.studies import chunk_store as cs
from srhc_drake.analysis.studies import durable as st
from srhc_drake.analysis.studies import montecarlo as mc
from srhc_drake.core.errors import InputError
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.scenario import scenario_from_yaml

SCENE = SMALL_SCENE
SRHC = [sys.executable, "-m", "srhc_drake.cli.main"]
RUNS, CHUNK = 600, 20


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "small.yaml"
    path.write_text(SCENE)
    sc = scenario_from_yaml(SCENE)
    return path, sc, plan_scenario(sc)


def _stats(doc: dict) -> str:
    """A study's JSON without the timings (everything else must be equal bit for bit)."""
    doc = {k: v for k, v in doc.items() if k not in ("wall_seconds", "engine_seconds")}
    return json.dumps(doc, sort_keys=True)


@pytest.fixture(scope="module")
def reference(small):
    _, sc, plan = small
    s = mc.run_study(sc, plan, "exact", runs=RUNS, seed=5, chunk=250, verdicts=False)
    return _stats(json.loads(json.dumps(s.to_dict())))


def _coverage(directory: Path) -> list[tuple[int, int]]:
    out = []
    for p in sorted(directory.glob("chunk-*.npz")):
        with np.load(p) as z:
            out.append((int(z["first"]), int(z["count"])))
            assert z["termination"].shape == (int(z["count"]),)
    return out


def _exactly_once(directory: Path, runs: int) -> None:
    cov = _coverage(directory)
    ends = [0] + [f + c for f, c in cov]
    assert [f for f, _ in cov] == ends[:-1], "chunks must tile the runs without gaps or overlaps"
    assert ends[-1] == runs


def _start(small, out: Path, *extra):
    path, _, _ = small
    cmd = [
        *SRHC,
        "montecarlo",
        str(path),
        "--runs",
        str(RUNS),
        "--seed",
        "5",
        "--chunk",
        str(CHUNK),
        "--no-verdicts",
        "--quiet",
        "--out",
        str(out),
        *extra,
    ]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_chunk(proc, directory: Path, timeout=300.0) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        n = len(list(directory.glob("chunk-*.npz"))) if directory.is_dir() else 0
        if n:
            return n
        if proc.poll() is not None:
            pytest.fail(f"srhc exited early: {proc.stderr.read()}")
        time.sleep(0.01)
    proc.kill()
    pytest.fail("no chunk file appeared")


def _resume(small, out: Path, json_path: Path, chunk: int):
    path, _, _ = small
    cmd = [
        *SRHC,
        "montecarlo",
        str(path),
        "--runs",
        str(RUNS),
        "--seed",
        "5",
        "--chunk",
        str(chunk),
        "--no-verdicts",
        "--quiet",
        "--out",
        str(out),
        "--resume",
        "--json",
        str(json_path),
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(json_path.read_text())


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_study_resumes_bit_for_bit(small, reference, tmp_path, sig):
    out = tmp_path / "study"
    proc = _start(small, out)
    _wait_for_chunk(proc, out / "exact")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 3  # STATUS_INTERRUPTED: resumable
        assert "Traceback" not in err and err.strip().splitlines() == [
            "srhc montecarlo: interrupted"
        ]
    done = _coverage(out / "exact")
    assert 0 < sum(c for _, c in done) < RUNS, "the kill must land part way through the study"
    assert not list((out / "exact").glob(".*tmp*")) or sig == signal.SIGKILL
    # resume with another chunk size: only the missing runs are simulated
    doc = _resume(small, out, tmp_path / "resumed.json", chunk=35)
    assert _stats(doc["studies"]["exact"]) == reference
    _exactly_once(out / "exact", RUNS)
    assert set(done) <= set(_coverage(out / "exact")), "finished chunks are kept, not redone"


def test_chunks_do_not_matter_and_files_are_reproducible(small, tmp_path, monkeypatch):
    _, sc, plan = small
    kw = dict(runs=90, seed=11, verdicts=True, M=1.5)
    a = mc.run_study(sc, plan, "bounded", chunk=90, **kw)
    b = st.run_durable_study(sc, plan, "bounded", chunk=13, out=tmp_path / "b", **kw)
    assert _stats(a.to_dict()) == _stats(b.to_dict())
    monkeypatch.setattr(assembly, "SPILL_SEGMENTS", 1)  # run_study with its chunks on disk
    c = mc.run_study(sc, plan, "bounded", chunk=40, **kw)
    assert _stats(a.to_dict()) == _stats(c.to_dict())
    assert a.outer_exits > 0 and a.verdicts["checked"]  # the bounded/verdict columns are used
    ctx = mc.prepare_study(sc, plan, "bounded", runs=90, seed=11, M=1.5, verdicts=True)
    ident = cs.study_identity(ctx)
    data1 = cs.encode_chunk(mc.compute_chunk(ctx, 13, 13)[0], ident)
    data2 = cs.encode_chunk(mc.compute_chunk(ctx, 13, 13)[0], ident)
    assert data1 == data2 == (tmp_path / "b" / "chunk-000000000013-000000013.npz").read_bytes()
    cols = cs.decode_chunk(data1)
    assert int(cols["first"]) == 13 and cols["termination"].shape == (13,)


def test_resume_refuses_another_study(small, tmp_path):
    _, sc, plan = small
    st.run_durable_study(sc, plan, "exact", runs=20, seed=1, chunk=10, out=tmp_path, verdicts=False)
    with pytest.raises(InputError) as e:  # not asked to resume
        st.run_durable_study(sc, plan, "exact", runs=20, seed=1, out=tmp_path, verdicts=False)
    assert e.value.field == "--out"
    for change in (dict(runs=30), dict(seed=2), dict(verdicts=True)):
        kw = dict(runs=20, seed=1, verdicts=False) | change
        with pytest.raises(InputError, match=next(iter(change))) as e:
            st.run_durable_study(sc, plan, "exact", out=tmp_path, resume=True, **kw)
        assert e.value.field == "--resume"
    with pytest.raises(InputError, match="M"):
        st.run_durable_study(
            sc, plan, "bounded", runs=20, seed=1, out=tmp_path, resume=True, verdicts=False
        )
    with pytest.raises(InputError) as e:
        st.run_durable_study(sc, plan, "exact", runs=20, out=tmp_path / "none", resume=True)
    assert e.value.field == "--resume"
    # a stale temporary file of a killed writer is ignored and removed
    stale = tmp_path / ".chunk-000000000000-000000010.npz.tmp-1-abc"
    stale.write_bytes(b"partial")
    s = st.run_durable_study(
        sc, plan, "exact", runs=20, seed=1, out=tmp_path, resume=True, verdicts=False
    )
    assert s.runs == 20 and not stale.exists()


def test_overlapping_chunk_files_are_set_aside(small, tmp_path):
    _, sc, plan = small
    kw = dict(runs=20, seed=1, verdicts=False)
    ref = st.run_durable_study(sc, plan, "exact", chunk=10, out=tmp_path, **kw)
    src = tmp_path / "chunk-000000000010-000000010.npz"
    os.link(src, tmp_path / "chunk-000000000005-000000010.npz")
    seen = []
    s = st.run_durable_study(
        sc, plan, "exact", out=tmp_path, resume=True, report=lambda *a: seen.append(a), **kw
    )
    assert [name for name, _ in seen] == ["chunk-000000000005-000000010.npz"]
    assert "overlaps" in seen[0][1]
    assert _stats(s.to_dict()) == _stats(ref.to_dict())


def _rezip(path: Path, edit) -> None:
    """Rewrite a chunk file with one member changed by ``edit(name, array) -> array`` (zipfile
    recomputes the CRC; the chunk's own content hash is left as it was)."""
    import io
    import zipfile

    with zipfile.ZipFile(path) as zf:
        members = [(i.filename, zf.read(i)) for i in zf.infolist()]
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in members:
            arr = np.lib.format.read_array(io.BytesIO(data))
            new = edit(name, arr)
            out = io.BytesIO()
            np.lib.format.write_array(out, new)
            zf.writestr(name, out.getvalue())
    path.write_bytes(buf.getvalue())


def test_corrupt_and_foreign_chunks_are_named_and_recomputed(small, tmp_path):
    """Every bad chunk is detected on resume — truncated, from another study (seed 8, same name),
    an edited value with the zip CRC recomputed, one without identity — named, set aside and
    recomputed: the study equals the uninterrupted one."""
    _, sc, plan = small
    kw = dict(runs=50, verdicts=False)
    ref = mc.run_study(sc, plan, "exact", seed=1, chunk=50, **kw)
    out, other = tmp_path / "s", tmp_path / "other"
    st.run_durable_study(sc, plan, "exact", seed=1, chunk=10, out=out, **kw)
    st.run_durable_study(sc, plan, "exact", seed=8, chunk=10, out=other, **kw)
    name = "chunk-{:012d}-000000010.npz".format
    p0 = out / name(0)
    p0.write_bytes(p0.read_bytes()[: p0.stat().st_size // 2])  # truncated
    os.replace(other / name(10), out / name(10))  # foreign: another seed

    def edit(member, arr):
        if member == "t_end.npy":
            arr = arr.copy()
            arr[3] += 1.0
        return arr

    _rezip(out / name(20), edit)  # edited, CRC recomputed
    _rezip(out / name(30), lambda m, a: a if not m.startswith("_") else a)  # intact rezip: fine
    ctx = mc.prepare_study(sc, plan, "exact", seed=1, **kw)
    cols, _ = mc.compute_chunk(ctx, 40, 10)
    (out / name(40)).write_bytes(cs.encode_chunk(cols))  # no identity, no hash
    seen = {}
    s = st.run_durable_study(
        sc,
        plan,
        "exact",
        seed=1,
        chunk=10,
        out=out,
        resume=True,
        report=lambda n, why: seen.setdefault(n, why),
        **kw,
    )
    assert set(seen) == {name(0), name(10), name(20), name(40)}, seen
    assert "truncated" in seen[name(0)]
    assert "another study" in seen[name(10)] and "seed" in seen[name(10)]
    assert "content hash" in seen[name(20)]
    assert "identity" in seen[name(40)]
    assert all((out / f".bad-{n}").exists() for n in seen)
    assert _stats(s.to_dict()) == _stats(ref.to_dict())
    # the directory is whole again: a second resume finds nothing bad and computes nothing
    seen.clear()
    s2 = st.run_durable_study(
        sc, plan, "exact", seed=1, out=out, resume=True, report=lambda *a: seen.update(x=a), **kw
    )
    assert not seen and _stats(s2.to_dict()) == _stats(ref.to_dict())


def test_one_writer_per_study_directory(small, tmp_path):
    """The study directory's lock keeps a second writer out while the first runs, and a lock
    left by a killed writer is stale and taken over."""
    _, sc, plan = small
    kw = dict(runs=20, seed=1, verdicts=False)
    st.run_durable_study(sc, plan, "exact", chunk=10, out=tmp_path, **kw)
    lock = cs.StudyLock(tmp_path)
    with pytest.raises(InputError, match="in use by another writer") as e:
        st.run_durable_study(sc, plan, "exact", out=tmp_path, resume=True, **kw)
    assert f"pid {os.getpid()}" in str(e.value)
    lock.release()
    code = (
        "import sys, time; from srhc_drake.analysis.studies.chunk_store import StudyLock; "
        f"l = StudyLock({str(tmp_path)!r}); print('locked', flush=True); time.sleep(60)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        with pytest.raises(InputError, match=f"pid {proc.pid}"):
            st.run_durable_study(sc, plan, "exact", out=tmp_path, resume=True, **kw)
    finally:
        proc.kill()
        proc.wait()
    assert (tmp_path / cs.LOCK).exists()  # the dead writer's lock file is left: stale
    s = st.run_durable_study(sc, plan, "exact", out=tmp_path, resume=True, **kw)
    assert s.runs == 20


def test_taper_cuts_only_the_last_chunks_and_keeps_the_runs():
    ranges = cs.chunk_ranges(0, 10_003, 1000)
    assert cs.taper_ranges(ranges, 1) == ranges  # one worker: nothing to balance
    for workers in (2, 3, 20):
        out = cs.taper_ranges(ranges, workers)
        ends = [f + c for f, c in out]
        assert [f for f, _ in out] == [0, *ends[:-1]] and ends[-1] == 10_003  # tiles the runs
        k = min(workers, len(ranges))
        assert out[: len(ranges) - k] == ranges[: len(ranges) - k]  # the others untouched
        tail = out[len(ranges) - k :]
        assert max(c for _, c in tail) <= -(-1000 // cs.TAPER)
    assert cs.taper_ranges([], 2) == []


def test_lost_scheduler_is_a_resumable_error():
    """A cancelled or failed chunk future (the scheduler killed mid-study) ends the study with a
    ResourceError (exit status 3, resumable), not a TypeError from unpacking the error."""
    from srhc_drake.core.errors import ResourceError

    def stream(items):
        s = executors._TaskStream.__new__(executors._TaskStream)
        s.futs, s.ctx_f, s._it = {}, None, iter(items)
        return s

    class Cancelled(Exception):
        pass

    with pytest.raises(ResourceError, match="--resume") as e:
        next(stream([("fut", Cancelled("FutureCancelledError"))]))
    assert e.value.field == "--scheduler"

    def failing():
        raise OSError("connection closed")
        yield  # pragma: no cover

    with pytest.raises(ResourceError, match="lost the Dask scheduler"):
        next(stream(failing()))
