"""Property-based campaign over the rate, vehicle, time-penalty, sensing and risk surface (issue
25; hypothesis, derandomized): the command lines of ``plan``, ``montecarlo``, ``risk`` and
``tradeoff`` with a hostile or ordinary control rate, input bound, time penalty, risk target,
vehicle and its parameters, on a plain or a sensing scene. Each goes through
``srhc_drake.cli.main.main`` in-process and must end with exit status 0, 1, 2 or 3, without a
traceback (an exception out of ``main``) and within its limit: a request the limits allow is
small here (≤ 2 runs, t_max ≤ 2 s), so a call past 120 s (a loaded 2-core host) is a hang that the up-front work
estimate (docs/limits.md) should have refused. Exit 2 has exactly one line on stderr.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
import time

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srhc_drake.cli.main import main

#: seconds one accepted request of this campaign may take (a hang is far beyond)
LIMIT_S = 120.0
#: (exit status, seconds, command line, end of stderr) of every example run (for a report)
SEEN: list = []

HOSTILE = ["1e-300", "1e308", "-1", "0", "nan", "inf", "1e9", "1e6", "abc", "1e-7", "5e-324"]


def _num(lo: float, hi: float):
    return st.one_of(
        st.sampled_from(HOSTILE),
        st.floats(lo, hi, allow_nan=False).map(lambda v: f"{v:.4g}"),
    )


command = st.sampled_from(["plan", "montecarlo", "risk", "tradeoff"])
scene = st.sampled_from(["paper_fig2", "sphere_world_3d", "sensing_pocket_2d"])
vehicle = st.sampled_from([None, "unicycle", "quadrotor"])


@st.composite
def argv(draw):
    cmd = draw(command)
    # the 3-D scene's risk and tradeoff studies take minutes of honest work: the plain 2-D scene
    sc = draw(scene) if cmd in ("plan", "montecarlo") else "paper_fig2"
    a = [cmd, sc]
    if cmd == "plan":
        a += ["--rate", draw(_num(5, 500)), "--u-max", draw(_num(0.5, 50))]
        if draw(st.booleans()):
            a += ["--risk", draw(st.sampled_from(["0.5", "1e-3", "2", "0", "-1", "nan", "1e-300"]))]
    elif cmd == "montecarlo":
        a += [
            "--runs",
            draw(st.sampled_from(["1", "2", "0", "-5", "1000000000000"])),
            "--t-max",
            draw(st.sampled_from(["1", "2", "1e-300", "1e9"])),
        ]
        mode = draw(st.sampled_from(["rate", "q", "vehicle"]))
        if mode == "rate":
            a += ["--rate", draw(_num(5, 200)), "--u-max", draw(_num(0.5, 50))]
            if draw(st.booleans()):
                a += ["--risk", draw(st.sampled_from(["1e-2", "1", "0", "1e-300"]))]
        elif mode == "q":
            a += ["--time-penalty", draw(_num(0, 10))]
        else:
            v = draw(vehicle)
            if v is not None:
                a += ["--robot", v]
                if v == "unicycle":
                    a += ["--v-max", draw(_num(0.5, 5))]
                else:
                    a += ["--q-v", draw(_num(1, 100)), "--wind-sigma", draw(_num(0, 2))]
    elif cmd == "risk":
        a += [
            "--rates",
            ",".join(draw(st.lists(_num(20, 200), min_size=1, max_size=2))),
            "--runs",
            draw(st.sampled_from(["1", "2", "0", str(10**12)])),
            "--t-max",
            "2",
        ]
    else:
        a += [
            "--q",
            ",".join(draw(st.lists(_num(0, 5), min_size=1, max_size=2))),
            "--runs",
            draw(st.sampled_from(["2", "0", str(10**12)])),
            "--no-reference",
        ]
    return a


@settings(
    max_examples=40,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
)
@given(argv())
def test_rate_vehicle_risk_surface(args):
    err = io.StringIO()
    out = io.StringIO()
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        t0 = time.monotonic()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                try:
                    rc = main(list(args))
                except SystemExit as exc:  # argparse usage errors
                    rc = exc.code
        finally:
            os.chdir(cwd)
        wall = time.monotonic() - t0
    text = err.getvalue()
    SEEN.append((rc, round(wall, 1), " ".join(args), text.strip()[-120:]))
    assert rc in (0, 1, 2, 3), (args, rc, text)
    assert "Traceback" not in text, (args, text)
    assert wall < LIMIT_S, (args, wall)
    if rc == 2:
        assert len(text.strip().splitlines()) == 1, (args, text)
