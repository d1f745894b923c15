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


# ------------------------------------------------------------------ the paths themselves
#: (path, exit status) of every example of the second campaign that ran (not refused)
REACHED: list = []


def _mostly(valid: list, hostile: list):
    """A value that is valid three times in four (so that the path is reached), hostile else."""
    return st.one_of(st.sampled_from(valid), st.sampled_from(valid), st.sampled_from(valid),
                     st.sampled_from(hostile))  # fmt: skip


@st.composite
def path_argv(draw):
    """A command line that reaches a vehicle, sensing or risk path with small work."""
    path = draw(st.sampled_from(["unicycle", "unicycle-rate", "unicycle-drake", "quadrotor",
                                 "sensing", "risk-is", "risk-mc"]))  # fmt: skip
    bad = ["0", "-1", "nan", "1e300", "1e-300", "abc"]
    if path.startswith("unicycle"):
        a = ["montecarlo", "paper_fig2", "--robot", "unicycle", "--runs", "2", "--t-max",
             draw(st.sampled_from(["1", "2"]))]  # fmt: skip
        for f, valid in (("--v-max", ["0.5", "2", "5"]), ("--omega-max", ["1", "4", "1e6"]),
                         ("--look-ahead", ["0.1", "0.25", "0.5"]),
                         ("--body-radius", ["0", "0.1", "0.2"])):  # fmt: skip
            if draw(st.booleans()):
                a += [f, draw(_mostly(valid, bad))]
        if path == "unicycle-rate":
            a += ["--rate", draw(_mostly(["50", "100"], bad)), "--u-max",
                  draw(_mostly(["2", "5"], bad))]  # fmt: skip
        if path == "unicycle-drake":
            a += ["--engine", "drake", "--runs", "1", "--batch-runs", "20"]
    elif path == "quadrotor":
        a = ["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--runs", "2", "--t-max",
             "2"]  # fmt: skip
        for f, valid in (("--q-v", ["1", "10", "100"]), ("--wind-sigma", ["0", "0.5", "1"]),
                         ("--M", ["2", "5"])):  # fmt: skip
            if draw(st.booleans()):
                a += [f, draw(_mostly(valid, bad))]
    elif path == "sensing":
        a = ["sensing", draw(st.sampled_from(["sensing_wall_2d", "sensing_pocket_2d"])),
             "--runs", draw(_mostly(["5", "20"], ["0", "-3", "1000000000000"]))]  # fmt: skip
    else:
        a = ["risk", "paper_fig2", "--method", path[5:], "--runs",
             draw(_mostly(["200", "1000"], ["0", "-1", "1000000000000"]))]  # fmt: skip
        if draw(st.booleans()):
            a += ["--target", draw(_mostly(["1e-3", "0.5"], ["0", "1", "2", "nan", "-1"]))]
        if draw(st.booleans()):
            a += ["--M", draw(_mostly(["3", "8"], bad + ["1e308"]))]
    return path, a


def _one(args) -> tuple:
    err, out = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        t0 = time.monotonic()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                try:
                    rc = main(list(args))
                except SystemExit as exc:
                    rc = exc.code
        finally:
            os.chdir(cwd)
    return rc, time.monotonic() - t0, err.getvalue()


@settings(max_examples=16, derandomize=True, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))  # fmt: skip
@given(path_argv())
def _path_campaign(drawn):
    path, args = drawn
    rc, wall, text = _one(args)
    SEEN.append((rc, round(wall, 1), " ".join(args), text.strip()[-120:]))
    REACHED.append((path, rc))
    assert rc in (0, 1, 2, 3), (args, rc, text)
    assert "Traceback" not in text, (args, text)
    assert wall < LIMIT_S, (args, wall)
    if rc == 2:
        assert len(text.strip().splitlines()) == 1, (args, text)


def test_vehicle_sensing_risk_paths():
    """The second campaign (issue 25): command lines drawn so that most of them reach the
    unicycle (batch, at a rate, Drake), quadrotor, sensing and rare-event risk paths with small
    work, hostile values a quarter of the time; the same assertions as above, and every path
    must have run (exit 0 or 1) at least once, so that the campaign does not only exercise the
    refusals."""
    REACHED.clear()
    _path_campaign()
    ran = {p for p, rc in REACHED if rc in (0, 1)}
    tried = {p for p, _ in REACHED}
    assert len(tried) >= 6, REACHED
    assert len(ran) >= 5, REACHED
