"""The ground-robot study at a reduced size (analysis/studies/robots.py; the full one is
results/robots_unicycle_paper_fig2.json): no footprint collision, arrival within 1.3× the point
robot, the Drake vehicle's body clear of the obstacles, the figure and the JSON record."""

from __future__ import annotations

import json

from srhc_drake.analysis.studies.robots import ground_robot_study, plot_study, public
from srhc_drake.robots.unicycle import UnicycleParams
from srhc_drake.scenario import load_scenario


def test_reduced_ground_robot_study(tmp_path):
    sc = load_scenario("paper_fig2")
    st = ground_robot_study(sc, UnicycleParams(), runs=600, seed=3, drake_runs=2)
    v, p = st["batch_vehicle"], st["batch_point"]
    assert v["runs"] == p["runs"] == 600
    assert v["collisions"] == 0 and v["outer_exits"] == 0 and v["goal"] == 600
    assert 0.0 <= v["collision_ci"][0] <= v["collision_ci"][1] < 0.01
    assert st["arrival_ratio"] <= 1.3
    d = st["drake_vehicle"]
    assert d["runs"] == 2 and d["goal"] == 2 and d["body_collisions"] == 0
    assert d["body_min_clearance"] > 0
    png = plot_study(st, tmp_path / "robots.png")
    assert png.stat().st_size > 1000
    rec = json.loads(json.dumps(public(st), allow_nan=False))
    assert "_arrival" not in rec["batch_vehicle"] and rec["params"]["speed_bound"] is None


def test_reduced_sampled_ground_robot_study():
    """At 100 Hz with the design bounded by the robot's limits (ℓ = r_b = 0.1, ‖u‖ ≤ 10): no
    collision of the continuous path in the batch engine's sampled mode, the proven bound ≤ 10⁻³,
    the command never beyond the speed bound in the Drake vehicle (no actuator saturation); the
    record flags the shell cut for lack of room and counts the runs the bound does not cover."""
    sc = load_scenario("paper_fig2")
    P = UnicycleParams(look_ahead=0.1, body_radius=0.1, v_max=10.0, omega_max=100.0)
    st = ground_robot_study(sc, P, runs=400, seed=5, drake_runs=1, rate_hz=100.0, t_max=20.0)
    d = st["design_vehicle"]
    assert d["u_max"] == 10.0 and d["feasible"] and d["risk_bound"] <= 1e-3 * (1 + 1e-9)
    v = st["batch_vehicle"]
    assert v["collisions"] == 0 and v["u_peak"] <= 10.0 * (1 + 1e-9)
    # the grown obstacles leave no room for the whole shell beside the start: the record says so
    # (a narrower shell loses more samples, and the bound does not reach a run with an uncovered
    # sample, docs/sampled_data.md §5), and splits the collisions by coverage
    assert d["shell_shrunk"] and d["shell"] < d["shell_default"]
    assert not st["design_point"]["shell_shrunk"]
    assert st["design_point"]["shell"] == st["design_point"]["shell_default"]
    for row in (v, st["batch_point"]):
        assert row["collisions"] == row["collisions_covered"] + row["collisions_uncovered"]
        assert row["collisions_covered_ci"][0] <= d["risk_bound"]
        assert 0 <= row["uncovered"] <= row["lost"]
        rs = row["risk_statement"]
        assert 0 < rs["ledger"]["mean"] < 1 and rs["uncovered"]["count"] == row["uncovered"]
        assert rs["collision_upper"] >= row["collisions"] / row["runs"]
    assert st["drake_vehicle"]["body_collisions"] == 0
    assert st["drake_vehicle"]["max_u"] <= P.speed_bound() * (1 + 1e-9)
