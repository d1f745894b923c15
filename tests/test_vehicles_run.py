"""The vehicles run (issue 25 item 1): the quadrotor and the speed-limited unicycle reach the goal
under the bounded law ``srhc run`` gives them, and a vehicle that lags the exact law gets a one-line
diagnosis instead of Drake's "Error control wants to select step smaller than minimum allowed"
(srhc_drake/robots/lagging.py, docs/robots.md "Vehicles that lag")."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem

from srhc_drake.cli.main import main
from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
from srhc_drake.diagrams.robots import make_robot
from srhc_drake.robots.lagging import VehicleLagError
from srhc_drake.robots.vehicles import AdaptedVehicle
from srhc_drake.scenario import load_scenario


def _report(tmp_path, argv):
    rc = main(argv + ["--out", str(tmp_path)])
    report = json.loads((tmp_path / "report.json").read_text())
    report["exit_status"] = rc
    return report


@pytest.mark.parametrize("seed", [0, 1])
def test_quadrotor_run_reaches_the_goal(tmp_path, seed):
    """Seed 1 raised the step-size RuntimeError at t = 18.0 s under the exact law (R − r = 6e-9
    m, ‖u‖ = 9e7), seed 0 as well; now the bounded law (‖u‖ ≤ 4) with the lag-tolerant recovery
    and the vehicle's speed limit. A run with recovered outer exits that reaches the goal exits 0
    (docs/exit_status.md, "Recoveries"; it exited 1 on inner_exits before). All seeds 0–9:
    scripts/vehicles_acceptance.py."""
    r = _report(tmp_path, ["run", "sphere_world_3d", "--robot", "quadrotor", "--seed", str(seed)])
    assert r["controller"] == "bounded"
    assert r["reached_goal"] and not r["collided"] and not r["body_collided"]
    assert r["exit_status"] == 0, r["verdicts"]["failed"]


@pytest.mark.parametrize("seed", [0, 5])
def test_speed_limited_unicycle_run_reaches_the_goal(tmp_path, seed):
    """--v-max 2 raised the same error at t = 0.16 s; now the bounded law within the speed bound,
    so the wheels never saturate (largest ‖u‖ ≤ 2). Seed 5 then failed a recovery replan at
    t = 4.685 s: a cascade of outer exits had left the look-ahead point in the clearance-margin
    layer (c = 0.0197 < 0.02), where no reference path or domain could be planned; now the
    recovery plans with margin min(0.02, c/2) and keeps the exit state inside its first domain."""
    argv = ["run", "paper_fig2", "--robot", "unicycle", "--v-max", "2", "--seed", str(seed)]
    r = _report(tmp_path, argv)
    assert r["controller"] == "bounded"
    assert r["reached_goal"] and not r["collided"] and not r["body_collided"]
    assert r["exit_status"] == 0, r["verdicts"]["failed"]


def test_exact_law_on_a_lagging_unicycle_is_diagnosed():
    world = load_scenario("paper_fig2")
    robot = make_robot(world, "unicycle", v_max=2.0)
    nav = build_navigation_diagram(robot.world, controller="exact", plant=robot.plant())
    with pytest.raises(VehicleLagError, match="use controller.variant: bounded") as err:
        simulate(robot.world, 0, nav=nav)
    assert "\n" not in str(err.value) and err.value.field == "controller.variant"


class _DoubleIntegrator(LeafSystem):
    """docs/robots.md §3's pattern: a user's base with state (p, v), p̈ = a + σw, |a| ≤ a_max."""

    def __init__(self, sc, a_max=1.0):
        super().__init__()
        self.sigma, self.a_max = sc.sigma_matrix(), a_max
        self.DeclareContinuousState(BasicVector(np.r_[sc.start_array, 0.0, 0.0]), 0, 0, 4)
        self.a, self.w = (self.DeclareVectorInputPort(n, 2) for n in ("a", "w"))
        self.DeclareVectorOutputPort(
            "x",
            2,
            lambda c, y: y.SetFromVector(c.get_continuous_state_vector().CopyToVector()[:2]),
            {self.all_state_ticket()},
        )  # noqa: E501
        self.DeclareStateOutputPort("q", ContinuousStateIndex(0))

    def DoCalcTimeDerivatives(self, c, d):
        s = c.get_continuous_state_vector().CopyToVector()
        a = np.clip(self.a.Eval(c), -self.a_max, self.a_max) + self.sigma @ self.w.Eval(c)
        d.get_mutable_vector().SetFromVector(np.r_[s[2:], a])


class _VelocityLoop(LeafSystem):
    def __init__(self, k=10.0):
        super().__init__()
        u, q = self.DeclareVectorInputPort("u", 2), self.DeclareVectorInputPort("q", 4)
        self.DeclareVectorOutputPort(
            "a", 2, lambda c, y: y.SetFromVector(k * (u.Eval(c) - q.Eval(c)[2:]))
        )  # noqa: E501


def test_users_lagging_vehicle_gets_the_diagnosis():
    """A double integrator behind a velocity loop, acceleration saturated at 1 m/s²: the exact
    law's run raised the RuntimeError (the state nears an outer sphere at t ≈ 2.7 s)."""
    sc = load_scenario("paper_fig2")
    nav = build_navigation_diagram(sc, plant=AdaptedVehicle(_DoubleIntegrator(sc), _VelocityLoop()))
    with pytest.raises(VehicleLagError, match="lags the exact law near the outer sphere"):
        simulate(sc, 0, nav=nav, t_max=20.0)
