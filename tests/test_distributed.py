"""Distributed Monte Carlo on Dask (srhc_drake.analysis.studies.executors.DaskExecutor, issue 7).

A local cluster of two worker processes (Nanny-managed) runs a durable study; after the first
chunk is stored, one worker process is killed with SIGKILL while the others' tasks run. The
Nanny restarts it, the scheduler re-runs its lost task, and the study must hold every run exactly
once with statistics equal, bit for bit, to a single-process run with the same seed.
"""

from __future__ import annotations

import json
import os
import signal
import time

import numpy as np
import pytest
from scenes import SMALL_SCENE

from srhc_drake.analysis.studies import durable as st
from srhc_drake.analysis.studies import executors
from srhc_drake.analysis.studies import montecarlo as mc
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.scenario import scenario_from_yaml

pytest.importorskip("distributed")

SCENE = SMALL_SCENE
RUNS, CHUNK = 480, 30


def _stats(study) -> str:
    d = {k: v for k, v in study.to_dict().items() if k not in ("wall_seconds", "engine_seconds")}
    return json.dumps(d, sort_keys=True)


def _task_threads(_):
    import numba

    executors.limit_numba_threads()
    return numba.get_num_threads()


def _profiler_enabled():
    import dask

    return dask.config.get("distributed.worker.profile.enabled")


def test_worker_killed_mid_study(tmp_path):
    sc = scenario_from_yaml(SCENE)
    plan = plan_scenario(sc)
    ref = mc.run_study(sc, plan, "exact", runs=RUNS, seed=3, chunk=RUNS, verdicts=True)
    killed = {}
    with executors.DaskExecutor(workers=2) as ex:
        pids = ex.client.run(os.getpid)
        assert len(pids) == 2
        threads = ex.client.run(lambda: int(os.environ.get("NUMBA_NUM_THREADS", "0")))
        assert set(threads.values()) == {1}
        # no dashboard, so no statistical profiler taking the GIL from the chunks
        profiling = ex.client.run(_profiler_enabled)
        assert set(profiling.values()) == {False}
        # in the thread that runs the chunk tasks, numba uses one thread
        futs = [ex.client.submit(_task_threads, i, pure=False) for i in range(4)]
        assert {f.result() for f in futs} == {1}

        def on_chunk(first, count):
            if not killed:  # the other worker is busy with its chunk, more are queued
                addr, pid = sorted(pids.items())[0]
                busy = [k for k in ex.client.processing([addr])[addr] if "chunk" in str(k)]
                os.kill(pid, signal.SIGKILL)
                killed.update(addr=addr, pid=pid, busy=busy, at=time.monotonic())

        study = st.run_durable_study(
            sc,
            plan,
            "exact",
            runs=RUNS,
            seed=3,
            chunk=CHUNK,
            out=tmp_path,
            verdicts=True,
            executor=ex,
            on_chunk=on_chunk,
        )
        after = ex.client.run(os.getpid)
    assert killed and killed["pid"] not in after.values(), "the killed worker must be gone"
    assert killed["busy"], "the worker must be killed while it runs a chunk task"
    # every run present exactly once
    spans = []
    for p in sorted(tmp_path.glob("chunk-*.npz")):
        with np.load(p) as z:
            spans.append((int(z["first"]), int(z["count"])))
    assert [f for f, _ in spans] == [0] + list(np.cumsum([c for _, c in spans])[:-1])
    assert sum(c for _, c in spans) == RUNS == study.runs
    assert study.verdicts["all_hold"] == ref.verdicts["all_hold"]
    assert _stats(study) == _stats(ref)


def test_every_worker_gone_ends_the_study_within_30_s(tmp_path):
    """Issue 25, item 9: with every worker of the cluster gone after the first chunk, the study
    ends within 30 s with a ResourceError (exit 3 in the CLI) that says to resume, instead of
    waiting for ever; the chunks stored so far are kept, and ``--resume`` finishes the study."""
    from srhc_drake.core.errors import ResourceError

    sc = scenario_from_yaml(SCENE)
    plan = plan_scenario(sc)
    gone = {}
    with executors.DaskExecutor(workers=2) as ex:

        def on_chunk(first, count):
            if not gone:
                ex.cluster.scale(0)
                gone["at"] = time.monotonic()

        with pytest.raises(ResourceError, match="no Dask worker left") as info:
            st.run_durable_study(
                sc,
                plan,
                "exact",
                runs=RUNS,
                seed=3,
                chunk=CHUNK,
                out=tmp_path,
                verdicts=False,
                executor=ex,
                on_chunk=on_chunk,
            )
        waited = time.monotonic() - gone["at"]
    assert waited < 30.0, waited
    assert "--resume" in str(info.value)
    kept = sorted(tmp_path.glob("chunk-*.npz"))
    assert kept
    study = st.run_durable_study(
        sc,
        plan,
        "exact",
        runs=RUNS,
        seed=3,
        chunk=CHUNK,
        out=tmp_path,
        verdicts=False,
        resume=True,
    )
    assert study.runs == RUNS


def test_lost_scheduler_prints_one_line(tmp_path):
    """Issue 25, item 9: ``srhc montecarlo --scheduler ADDRESS`` whose scheduler is killed after
    the first chunk exits 3 with exactly one line on stderr (distributed's own "ERROR" tracebacks,
    33 lines before, are quieted), and the study resumes."""
    import subprocess
    import sys

    py = sys.executable
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    scene = tmp_path / "small.yaml"
    scene.write_text(SCENE)
    sfile = tmp_path / "scheduler.json"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    sched = subprocess.Popen(
        [py, "-m", "distributed.cli.dask_scheduler", "--scheduler-file", str(sfile),
         "--port", "0", "--no-dashboard"], **quiet,
    )  # fmt: skip
    worker = None
    try:
        for _ in range(300):
            if sfile.exists() and sfile.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(sfile.read_text())["address"]
        worker = subprocess.Popen(
            [py, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
             "--nthreads", "1", "--no-dashboard"], **quiet,
        )  # fmt: skip
        out = tmp_path / "study"
        cmd = [py, "-m", "srhc_drake.cli", "montecarlo", str(scene), "--runs", "200000",
               "--chunk", "500", "--seed", "3", "--out", str(out), "--scheduler", address,
               "--quiet"]  # fmt: skip
        run = subprocess.Popen(
            cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env
        )
        t0 = time.monotonic()
        chunks = out / "exact"  # one folder per variant
        while not list(chunks.glob("chunk-*.npz")) and time.monotonic() - t0 < 240:
            assert run.poll() is None, run.stderr.read()
            time.sleep(0.2)
        assert list(chunks.glob("chunk-*.npz")), "no chunk stored"
        sched.kill()
        sched.wait(10)
        _, err = run.communicate(timeout=120)
    finally:
        for p in (worker, sched):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(10)
    lines = err.strip().splitlines()
    assert run.returncode == 3, err
    assert len(lines) == 1, err
    assert "--resume" in lines[0] or "resume" in lines[0], lines
