"""The replay and the live Meshcat view end where the run ends, on the goal ball, and the
replay's path grows with the robot (issue 26, item 1)."""

import numpy as np
import pytest

from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
from srhc_drake.scenario.model import load_scenario
from srhc_drake.viz.meshcat_view import PATH_PIECES, DeferredMeshcat


@pytest.fixture(scope="module")
def run():
    sc = load_scenario("paper_fig2")
    mc = DeferredMeshcat()
    nav = build_navigation_diagram(sc, meshcat=mc, controller=sc.controller.variant)
    return sc, mc, simulate(sc, 0, nav=nav, record=True)


def test_robot_drawn_last_at_the_final_state(run):
    sc, mc, r = run
    assert r.termination == "goal"
    dist = np.linalg.norm(r.x[-1] - sc.goal_array)
    assert dist == pytest.approx(sc.goal_tolerance, abs=1e-6)  # the run stops on the goal ball
    moves = [a for name, a, _ in mc._calls if name == "SetTransform" and a[0] == "/srhc/robot"]
    last = moves[-1]
    p = last[1].translation()
    assert np.allclose([p[0], p[2]], r.x[-1], atol=1e-12)
    assert len(last) == 3 and last[2] == pytest.approx(r.t[-1])  # at the run's last time
    # no keyframe of the robot after it
    assert max(a[2] for a in moves if len(a) == 3) == pytest.approx(r.t[-1])


def test_replay_path_grows_with_the_robot(run):
    sc, mc, r = run
    pieces = sorted(
        {a[0] for name, a, _ in mc._calls if name == "SetLine" and a[0].startswith("/srhc/path/")},
        key=lambda s: int(s.rsplit("/", 1)[1]),
    )
    assert 10 <= len(pieces) <= PATH_PIECES
    shown = {}
    for name, a, _ in mc._calls:
        if name == "SetProperty" and a[0] in pieces and a[2] is True and len(a) == 4:
            shown[a[0]] = a[3]
    times = [shown[p] for p in pieces]
    assert times[0] == 0.0 and np.all(np.diff(times) > 0) and times[-1] < r.t[-1]
    hidden = {
        a[0]
        for name, a, _ in mc._calls
        if name == "SetProperty" and a[0] in pieces and a[2] is False
    }
    assert hidden == set(pieces[1:])  # every later piece starts hidden
    # the pieces join into the logged trajectory
    lines = {a[0]: a[1] for name, a, _ in mc._calls if name == "SetLine" and a[0] in pieces}
    pts = np.hstack([lines[p][:, (0 if i == 0 else 1) :] for i, p in enumerate(pieces)])
    assert np.allclose(pts[[0, 2]].T, r.x)
