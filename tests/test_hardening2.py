"""Issue 25, second round (items 11, 12 and the vehicle limits): the messages and numbers a user
sees tell the truth.

- ``keep_in_disc`` at a rate is refused because its goal is 0.1 from the wall and the design
  needs 0.12 there at any rate, not because of the recovery shell (item 11).
"""

from __future__ import annotations

import pytest

from srhc_drake.core.errors import PlanningError
from srhc_drake.sampled import design as sd
from srhc_drake.scenario import load_scenario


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
    from srhc_drake.scenario import scenario_from_yaml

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


@pytest.mark.parametrize(
    "robot, option, value",
    [
        ("unicycle", "v_max", 1e-300),
        ("unicycle", "v_max", 1e300),
        ("unicycle", "omega_max", 1e-7),
        ("unicycle", "omega_max", 1e7),
        ("unicycle", "look_ahead", 1e-300),
        ("unicycle", "look_ahead", 1e-3),  # below 10⁻³ × the workspace radius 10
        ("unicycle", "look_ahead", 1e300),
        ("unicycle", "body_radius", 1e300),
        ("quadrotor", "wind_sigma", 1e300),
        ("quadrotor", "wind_sigma", 1001.0),
        ("quadrotor", "q_v", 1e-300),
        ("quadrotor", "q_v", 1e300),
    ],
)
def test_robot_options_bounded_before_any_work(robot, option, value):
    """Every robot option has a bound (docs/limits.md), checked in ControlSettings.resolve."""
    from srhc_drake.core.errors import InputError
    from srhc_drake.scenario.settings import ControlSettings

    sc = load_scenario("paper_fig2" if robot == "unicycle" else "sphere_world_3d")
    with pytest.raises(InputError) as info:
        ControlSettings.resolve(sc, robot=robot, **{option: value})
    assert info.value.field == "--" + option.replace("_", "-")


def test_robot_options_within_bounds_accepted():
    from srhc_drake.scenario.settings import ControlSettings

    sc = load_scenario("paper_fig2")
    st = ControlSettings.resolve(sc, robot="unicycle", v_max=2.0, omega_max=1e6, look_ahead=0.01,
                                 body_radius=0.0)  # fmt: skip
    assert st.robot_options() == dict(v_max=2.0, omega_max=1e6, look_ahead=0.01, body_radius=0.0)


def test_footprint_without_a_world_names_the_flag(capsys):
    from srhc_drake.cli.main import main

    rc = main(
        ["montecarlo", "paper_fig2", "--robot", "unicycle", "--look-ahead", "9", "--runs", "2"]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert "--look-ahead" in err and "clearance of the start" in err and "workspace_pad" not in err


def test_an_empty_cache_manifest_is_not_damage(tmp_path):
    """A process that exits before any kernel is cached (a bad flag, exit 2) records the empty
    manifest ``{}``; the next process must not call that damage and clear the cache (found by the
    hostile rerun: a spurious warning line before every one-line error)."""
    from srhc_drake.core import jit_cache

    jit_cache.record(tmp_path)
    assert (tmp_path / jit_cache.MANIFEST).read_text() == "{}"
    assert jit_cache.damaged(tmp_path) is None
    (tmp_path / jit_cache.MANIFEST).write_text("{not json")
    assert jit_cache.damaged(tmp_path) == jit_cache.MANIFEST
    (tmp_path / jit_cache.MANIFEST).write_text("[1, 2]")
    assert jit_cache.damaged(tmp_path) == jit_cache.MANIFEST
