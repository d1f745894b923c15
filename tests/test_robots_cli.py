"""`srhc run --robot unicycle` (diagrams/robots.py, cli/run.py): the report's body figures,
the Meshcat body, the sampled design bounded by the robot's limits, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams

from srhc_drake.cli.main import main
from srhc_drake.core.errors import InputError
from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
from srhc_drake.diagrams.robots import make_robot
from srhc_drake.scenario import load_scenario


def test_run_unicycle_report(tmp_path):
    out = tmp_path / "u"
    rc = main(["run", "paper_fig2", "--robot", "unicycle", "--out", str(out), "--progress", "off"])
    assert rc == 0
    r = json.loads((out / "report.json").read_text())
    assert r["robot"] == "unicycle" and r["reached_goal"] is True
    assert r["footprint_margin"] == pytest.approx(0.45)
    # the body keeps at least the clearance p keeps in the inflated world
    assert r["body_min_clearance"] >= r["min_clearance"] > 0 and r["body_collided"] is False
    assert len(r["final_pose"]) == 3


def test_run_unicycle_sampled_uses_the_speed_bound(tmp_path):
    out = tmp_path / "s"
    args = ["run", "paper_fig2", "--robot", "unicycle", "--rate", "100", "--look-ahead", "0.1"]
    args += ["--body-radius", "0.1", "--v-max", "10", "--omega-max", "100", "--out", str(out)]
    assert main(args + ["--progress", "off", "--t-max", "20"]) == 0
    r = json.loads((out / "report.json").read_text())
    assert r["u_max"] == pytest.approx(10.0) and r["max_u"] <= 10.0 * (1 + 1e-9)
    assert r["body_collided"] is False and r["rate_hz"] == 100.0


@pytest.mark.parametrize(
    "extra, field",
    [
        (["--robot", "unicycle", "--rate", "100", "--v-max", "5", "--u-max", "6"], "--u-max"),
        (["--look-ahead", "0.3"], "--robot"),
        (["--robot", "unicycle", "--body-radius", "1.5"], "start"),
    ],
)
def test_bad_robot_input_is_one_line_and_status_2(tmp_path, capsys, extra, field):
    rc = main(["run", "paper_fig2", "--out", str(tmp_path / "x"), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and field in err[0]


def test_meshcat_draws_the_body_with_its_heading():
    sc = load_scenario("paper_fig2")
    robot = make_robot(sc, "unicycle")
    mc = Meshcat(MeshcatParams(host="localhost"))
    nav = build_navigation_diagram(robot.world, meshcat=mc, plant=robot.plant(), body=robot.body)
    r = simulate(robot.world, 0, nav=nav, t_max=0.5, record=True)
    for part in ("body", "heading", "look_ahead"):
        assert mc.HasPath(f"/srhc/vehicle/{part}")
    X = robot.body.transform(r.pose[-1])
    # the heading bar points along (cos θ, sin θ) in the scene's x–z plane
    th = r.pose[-1, 2]
    np.testing.assert_allclose(X.rotation().matrix()[:, 0], [np.cos(th), 0, np.sin(th)], atol=1e-12)
    with pytest.raises(InputError):
        make_robot(sc, "tank")


def test_replay_animates_the_body_with_its_heading():
    """The HTML replay (what ``srhc run`` writes through a DeferredMeshcat, whose calls the page
    replays) moves the vehicle at the recording's frame times to the logged pose: position
    (x, y) and heading θ, a rotation about the scene's normal."""
    from srhc_drake.viz.meshcat_view import DeferredMeshcat

    sc = load_scenario("paper_fig2")
    robot = make_robot(sc, "unicycle")
    mc = DeferredMeshcat()
    nav = build_navigation_diagram(robot.world, meshcat=mc, plant=robot.plant(), body=robot.body)
    r = simulate(robot.world, 0, nav=nav, t_max=0.5, record=True)
    frames = [
        a[1:]
        for name, a, _ in mc._calls
        if name == "SetTransform" and a[0] == "/srhc/vehicle" and len(a) == 3
    ]
    assert len(frames) >= 15  # 30 frames per second over 0.5 s
    headings = []
    for X, t in frames:
        j = int(np.argmin(np.abs(r.t - t)))
        assert abs(r.t[j] - t) < 1e-9
        R = X.rotation().matrix()
        th = np.arctan2(R[2, 0], R[0, 0])
        assert abs(np.angle(np.exp(1j * (th - r.pose[j, 2])))) < 1e-9
        np.testing.assert_allclose(X.translation()[[0, 2]], r.pose[j, :2], atol=1e-12)
        headings.append(th)
    assert np.ptp(headings) > 0.5  # the body turns in the replay


def test_montecarlo_robot_unicycle(tmp_path, capsys):
    js = tmp_path / "mc.json"
    rc = main(
        [
            "montecarlo",
            "paper_fig2",
            "--robot",
            "unicycle",
            "--runs",
            "2",
            "--engine",
            "drake",
            "--json",
            str(js),
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert "Drake vehicle 2 runs" in out and "arrival ratio" in out
    r = json.loads(js.read_text())
    assert r["batch_vehicle"]["runs"] == 20 and r["drake_vehicle"]["runs"] == 2
    assert r["batch_vehicle"]["collisions"] == 0 and r["drake_vehicle"]["body_collisions"] == 0


def test_montecarlo_robot_quadrotor(tmp_path, capsys):
    js = tmp_path / "mc.json"
    rc = main(
        [
            "montecarlo",
            "sphere_world_3d",
            "--robot",
            "quadrotor",
            "--runs",
            "3",
            "--t-max",
            "0.5",
            "--json",
            str(js),
        ]
    )
    # every run times out at --t-max 0.5 s: the study fails (the one verdict rule, issue 25)
    assert rc == 1
    assert "quadrotor " in capsys.readouterr().out
    r = json.loads(js.read_text())
    assert r["verdict"]["reasons"] == ["quadrotor: 3 of 3 runs timed out"]
    for who in ("quadrotor", "point_robot"):
        s = r[who]
        assert s["runs"] == 3 and s["timeouts"] + s["goal"] + s["outer_ended"] == 3
        assert {
            "collisions",
            "collision_ci",
            "outer_exits",
            "recoveries_per_run",
            "arrival_mean",
            "energy_mean",
        } <= set(s)
    assert r["robot_params"]["q_v"] == 10.0 and r["controller"] == "bounded"


def test_run_quadrotor_reports_its_body(tmp_path):
    out = tmp_path / "q"
    rc = main(
        [
            "run",
            "sphere_world_3d",
            "--robot",
            "quadrotor",
            "--controller",
            "bounded",
            "--t-max",
            "1",
            "--out",
            str(out),
            "--progress",
            "off",
        ]
    )
    assert rc in (0, 1)  # 1: stopped by --t-max before the goal (certification not reached)
    r = json.loads((out / "report.json").read_text())
    assert r["robot"] == "quadrotor" and r["robot_params"]["q_v"] == 10.0
    assert r["body_min_clearance"] > 0 and len(r["final_pose"]) == 6


@pytest.mark.parametrize(
    "argv, field",
    [
        (["run", "paper_fig2", "--robot", "quadrotor"], "--robot"),
        (["run", "sphere_world_3d", "--robot", "quadrotor", "--v-max", "3"], "--robot"),
        (["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--q-v", "-1"], "--q-v"),
        (
            ["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--wind-sigma", "-1"],
            "--wind-sigma",
        ),
        (
            ["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--engine", "drake"],
            "--engine",
        ),
        (["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--rate", "100"], "--rate"),
        (
            ["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--controller", "numerical"],
            "--controller",
        ),
        (["montecarlo", "paper_fig2", "--robot", "quadrotor"], "--robot"),
    ],
)
def test_bad_quadrotor_input(tmp_path, capsys, argv, field):
    rc = main([*argv, *(["--out", str(tmp_path / "x")] if argv[0] == "run" else [])])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and field in err[0]


def test_meshcat_draws_the_quadrotor():
    robot = make_robot(load_scenario("sphere_world_3d"), "quadrotor", wind_sigma=0.5)
    mc = Meshcat(MeshcatParams(host="localhost"))
    nav = build_navigation_diagram(
        robot.world, controller="bounded", meshcat=mc, plant=robot.plant(), body=robot.body
    )
    r = simulate(robot.world, 0, nav=nav, t_max=0.2, record=True)
    for part in ("arm_x", "arm_y", "rotor0", "rotor3"):
        assert mc.HasPath(f"/srhc/vehicle/{part}")
    X = robot.body.transform(r.pose[-1])
    np.testing.assert_allclose(X.translation(), r.x[-1], atol=1e-12)


def test_montecarlo_batch_runs_needs_the_drake_engine(tmp_path, capsys):
    rc = main(
        ["montecarlo", "paper_fig2", "--robot", "unicycle", "--runs", "5", "--batch-runs", "50"]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--batch-runs" in err[0]
