"""Issue 25, second round (items 11, 12 and the vehicle limits): the messages and numbers a user
sees tell the truth.

- ``keep_in_disc`` at a rate is refused because its goal is 0.1 from the wall and the design
  needs 0.12 there at any rate, not because of the recovery shell (item 11).
"""

from __future__ import annotations

import pytest

from srhc_drake.core.errors import PlanningError
from srhc_drake.sampled import design as sd
from srhc_drake.scenario.model import load_scenario


@pytest.mark.parametrize("rate", [50.0, 1e4])
def test_keep_in_disc_refusal_names_the_goal_not_the_shell(rate):
    sc = load_scenario("keep_in_disc")
    with pytest.raises(PlanningError) as info:
        sd.design_for_rate(sc, rate, 10.0)
    msg = str(info.value)
    assert "recovery shell w =" not in msg, msg
    assert "the goal is 0.1 from the workspace boundary" in msg, msg
    assert "no control rate fits" in msg, msg
    assert "0.12" in msg, msg


def _walled_goal_yaml() -> str:
    """A goal inside a closed ring of overlapping obstacles, unknown until sensed."""
    import math

    ring = "\n".join(
        f"  - {{center: [{3 + 1.3 * math.cos(a):.3f}, {1.3 * math.sin(a):.3f}], radius: 0.45}}"
        for a in (2 * math.pi * k / 14 for k in range(14))
    )
    return f"""name: walled
n: 2
workspace: {{center: [0.0, 0.0], radius: 6.0}}
obstacles:
{ring}
start: [-3.0, 0.0]
goal: [3.0, 0.0]
goal_tolerance: 0.2
drift: {{kind: zero}}
diffusion: {{kind: scalar, scale: 1.0}}
planner: {{spacing: 1.0, inclusion_margin: 0.07}}
controller: {{variant: exact, M: 5.0}}
sensing: {{radius: 3.0}}
seed: 0
"""


def test_walled_goal_certificate_fails_at_the_goal():
    """A sensing plan that stops before the goal is not certified (item 12), however well its
    domains chain."""
    from srhc_drake.analysis.studies.sensing import certify_sensing_plan
    from srhc_drake.planning.sensing import plan_with_sensing
    from srhc_drake.scenario.model import scenario_from_yaml

    sc = scenario_from_yaml(_walled_goal_yaml())
    sp = plan_with_sensing(sc, max_switches=40)
    assert not sp.reached_goal
    cert = certify_sensing_plan(sc, sp)
    assert cert["goal"]["holds"] is False and cert["goal"]["margin"] < 0
    assert cert["all_hold"] is False


def test_walled_goal_sensing_says_not_certified(tmp_path, capsys):
    from srhc_drake.cli.main import main

    p = tmp_path / "walled.yaml"
    p.write_text(_walled_goal_yaml())
    rc = main(["sensing", str(p), "--runs", "20"])
    out = capsys.readouterr().out
    assert rc == 1
    assert "certified: True" not in out, out
    assert "NOT certified: the plan does not reach the goal" in out
    assert "verdict: FAILS (the sensing plan does not reach the goal" in out


def test_design_failure_reports_the_scene_clearance_of_the_goal():
    """``srhc plan sphere_world_3d --rate 50 --u-max 10``: the goal's clearance is 1.33 in the
    scene, 0.27 only in the design's padded world (item 12)."""
    sc = load_scenario("sphere_world_3d")
    with pytest.raises(PlanningError) as info:
        sd.design_for_rate(sc, 50.0, 10.0)
    msg = str(info.value)
    assert "the goal's clearance is 1.33 in the scene, 0.27 in the design's world" in msg, msg
    assert "Near the goal: its clearance is" not in msg, msg
