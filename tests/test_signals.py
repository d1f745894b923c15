"""A run is stopped within seconds by SIGTERM, SIGHUP or Ctrl-C (issue 25, items 7 and 12): the
engines return from their compiled kernels at bounded intervals (srhc_drake.core.slices), so the
signal is seen; the answer is exit status 3 and one line. Before, ``montecarlo --rate 1e9`` was
still running 6 minutes after its SIGTERM (the main thread stayed inside one kernel call), and
SIGHUP ended a run with exit 129 and no message."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from srhc_drake.core.slices import path_slices


def test_path_slices_cover_and_bound():
    assert list(path_slices(0, 10.0, 100.0)) == []
    s = list(path_slices(95, 10.0, 100.0, threads=2))
    assert s[0] == (0, 10) and s[-1] == (90, 95)
    assert [hi - lo for lo, hi in s[:-1]] == [10] * 9
    assert list(path_slices(5, 1e9, 100.0, threads=2)) == [(0, 2), (2, 4), (4, 5)]
    assert list(path_slices(100, 1.0, 40.0, multiple=16)) == [(0, 48), (48, 96), (96, 100)]


def _start(tmp_path):
    root = str(Path(__file__).resolve().parents[1])  # this tree's package, whatever the cwd
    env = {
        **os.environ,
        "PYTHONUNBUFFERED": "1",
        "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]),
    }
    argv = [
        sys.executable,
        "-m",
        "srhc_drake.cli.main",
        "montecarlo",
        "paper_fig2",
        "--rate",
        "1e5",
        "--u-max",
        "10",
        "--runs",
        "2000",
        "--t-max",
        "20",
    ]
    return subprocess.Popen(
        argv, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _wait_for_handler(pid: int, sig: int, timeout: float = 240.0) -> None:
    """Wait until process ``pid`` catches ``sig`` (Linux: the SigCgt mask of /proc/PID/status)."""
    status = f"/proc/{pid}/status"
    if not os.path.exists(status):
        time.sleep(30.0)
        return
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with open(status) as fh:
            mask = next(int(x.split()[1], 16) for x in fh if x.startswith("SigCgt:"))
        if mask >> (int(sig) - 1) & 1:
            return
        time.sleep(0.2)
    raise AssertionError(f"no handler for {sig} after {timeout} s: {open(status).read()[:900]}")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_signal_stops_a_long_sampled_study_within_seconds(sig, tmp_path):
    """2000 runs at the largest allowed rate (2·10⁶ periods each at worst, minutes of work in
    all): signalled while the study simulates, the process exits 3 within 20 s (one kernel call
    is ≤ 2·10⁶ periods per thread, ~3 s)."""
    p = _start(tmp_path)
    try:
        _wait_for_handler(p.pid, sig)  # the CLI's handler is in place (after the imports)
        time.sleep(15.0)  # plan and design (~10 s), then the engine
        assert p.poll() is None, "the study ended before the signal"
        t0 = time.monotonic()
        p.send_signal(sig)
        rc = p.wait(timeout=60)
        waited = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    err = p.stderr.read()
    assert rc == 3, err
    assert waited < 20.0, waited
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "srhc montecarlo: interrupted", err


ENGINE_SCRIPT = """
import sys
from srhc_drake.cli.main import _sigterm_interrupts
from srhc_drake.engine.api import make_domain
from srhc_drake.engine.sampled import simulate_sampled

_sigterm_interrupts()
dom = [make_domain([0.0, 0.0], 100.0, 0.01)]
kw = dict(rate_hz=1e5, mode="naive", variant="exact", u_max=1e-6, s=1.0, t_max=20.0)
simulate_sampled(dom, [1.0, 0.0], n_paths=2, **kw)  # compiled (or loaded) before the clock
print("simulating", flush=True)
try:
    simulate_sampled(dom, [1.0, 0.0], n_paths=64, **kw)  # ~64 x 2e6 periods: minutes
except KeyboardInterrupt:
    print("interrupted", file=sys.stderr)
    sys.exit(3)
print("finished", flush=True)
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_reaches_python_between_kernel_calls(sig, tmp_path):
    """The sampled engine itself, 64 paths of 2·10⁶ periods (a Brownian motion in a wide
    annulus, u ≈ 0): signalled 3 s into the simulation, it returns to Python and raises within
    15 s. Before, the 64 paths were one kernel call of minutes that no signal could end."""
    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    p = subprocess.Popen(
        [sys.executable, "-c", ENGINE_SCRIPT],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout.readline().strip() == "simulating", p.stderr.read()
        time.sleep(3.0)
        assert p.poll() is None
        t0 = time.monotonic()
        p.send_signal(sig)
        rc = p.wait(timeout=120)
        waited = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    err = p.stderr.read()
    assert rc == 3, err
    assert waited < 15.0, waited
