"""The unicycle study honours the speed limits (issue 25 item 3): with ``v_max`` / ``omega_max``
the batch and the fixed-plan Drake runs fly the bounded law whose one penalty
M = min(controller.M, min_i penalty_for_input_bound(ε_i, R_i, u_b)) keeps ‖u‖ ≤ u_b on every
annulus (srhc_drake/analysis/studies/robots.py). Before, both ran the scenario's exact law:
``--v-max 1e-9`` arrived in 2.800 s, as without a limit."""

from __future__ import annotations

import json

import pytest

from srhc_drake.analysis.studies.robots import capped_penalty, ground_robot_study
from srhc_drake.cli.main import main
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.robots.unicycle import UnicycleParams
from srhc_drake.scenario import load_scenario


@pytest.fixture(scope="module")
def study():
    sc = load_scenario("paper_fig2")
    return sc, ground_robot_study(sc, UnicycleParams(v_max=2.0), runs=200, drake_runs=1)


def test_speed_limited_study_flies_the_capped_bounded_law(study):
    sc, st = study
    assert st["controller"] == "bounded" and st["law"]["u_max"] == 2.0
    world = sc.inflated(UnicycleParams().footprint_margin)
    from srhc_drake.planning.plan_selection import plan_scenario

    plan = plan_scenario(world)
    M = st["law"]["M_vehicle"]
    assert M == capped_penalty(world, plan, 2.0) and 0 < M <= sc.controller.M
    s = world.isotropic_scale()
    for d in plan.domains:  # sup ‖u‖ over each annulus within the bound
        assert ep.bounded_input_bound(d.eps, d.R, 2, s=s, M=M) <= 2.0 * (1 + 1e-12)
    # the exact law never leaves an annulus; the bounded law does (a fixed plan ends there)
    assert st["batch_vehicle"]["outer_exits"] > 0
    d = st["drake_vehicle"]
    assert d["max_u"] <= 2.0 * (1 + 1e-9)  # the wheels never saturate (Claim 3)


def test_tiny_speed_limit_does_not_arrive(tmp_path):
    """``--v-max 1e-6`` (the smallest bound core/limits accepts): no run reaches the goal (it
    arrived in 2.800 s on every run before the bound was applied); the noise carries every run out
    through an outer sphere, so the verdict fails (exit 1)."""
    out = tmp_path / "s.json"
    argv = ["montecarlo", "paper_fig2", "--robot", "unicycle", "--v-max", "1e-6", "--runs", "50"]
    assert main(argv + ["--json", str(out)]) == 1
    st = json.loads(out.read_text())
    assert st["controller"] == "bounded" and st["batch_vehicle"]["goal"] == 0


def test_unicycle_at_a_rate_without_a_bound_is_refused(tmp_path, capsys):
    """Issue 25 item 11: ``--robot unicycle --rate 100`` without ``--u-max`` ran the sampled
    exact law (‖u‖ up to 20–35; seed 4 ended by an outer exit); now one line, exit 2."""
    argv = ["run", "paper_fig2", "--robot", "unicycle", "--rate", "100"]
    rc = main(argv + ["--out", str(tmp_path / "x"), "--progress", "off", "--t-max", "2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--u-max" in err[0] and "input bound" in err[0]
    assert not (tmp_path / "x").exists()
