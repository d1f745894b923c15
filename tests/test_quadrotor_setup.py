"""The quadrotor batch flies the setup of ``srhc run`` (issue 25, docs/robots.md "Vehicles that
lag"): the bounded law with each domain's penalty capped so that ‖u‖ ≤ QUADROTOR_U_MAX, as the
Drake controller's ``u_max`` caps it, and the plan's 0.2 m clearance margin with the lag-tolerant
recovery (``Robot.plan_source``). Before, ``srhc montecarlo --robot quadrotor`` and
``aerial_study`` ran the uncapped law (M = 5) over the scenario's 0.02 m plan."""

from __future__ import annotations

import json

from srhc_drake.cli.main import main
from srhc_drake.diagrams.robots import QUADROTOR_LAG_MARGIN, QUADROTOR_U_MAX, make_robot
from srhc_drake.engine.aerial import _PlanPool
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.scenario.model import load_scenario
from srhc_drake.systems.controller import ExitTimeController


def test_batch_penalties_are_the_drake_controllers():
    robot = make_robot(load_scenario("sphere_world_3d"), "quadrotor")
    w = robot.world
    rh = robot.plan_source()
    rh.start()
    rh.finish()
    s = float(w.sigma_matrix()[0, 0])
    pool = _PlanPool(w, "bounded", w.controller.M, s, u_cap=QUADROTOR_U_MAX)
    ctrl = ExitTimeController.from_scenario(w, "bounded", None, u_max=QUADROTOR_U_MAX)
    capped = 0
    for d in rh.domains:
        M = pool.penalty(d)
        assert M == ctrl._penalty(d) and M <= w.controller.M
        assert ep.bounded_input_bound(d.eps, d.R, 3, s=s, M=M) <= QUADROTOR_U_MAX * (1 + 1e-12)
        capped += M < w.controller.M
    assert capped > 0  # the cap binds on some domain (else the test shows nothing)


def test_montecarlo_quadrotor_flies_srhc_runs_setup(tmp_path):
    out = tmp_path / "q.json"
    argv = ["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--runs", "2"]
    assert main(argv + ["--t-max", "2", "--json", str(out)]) in (0, 1)
    doc = json.loads(out.read_text())
    assert doc["controller"] == "bounded" and doc["u_max"] == QUADROTOR_U_MAX
    assert doc["clearance_margin"] == QUADROTOR_LAG_MARGIN
