"""Vehicles in world scenarios (issue 23 item 6): the world padded by the footprint.

``Scenario.inflated(r)`` of a world scenario sets ``world.pad`` = r; its clearance is the world's
less r, exactly (the Minkowski sum of a closed set with a ball, srhc_drake/world/padded.py),
and every user of the scenario's world (planner, certificate, verdicts, the batch engine's
collision verdict, the recoveries) reads that padded world. The unicycle's body (a disc of r_b
about the axle, inside B(p, ℓ + r_b)) then keeps a positive clearance to the true shapes.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.scenario import load_scenario
from srhc_drake.scenario.world_settings import scenario_world


@pytest.mark.parametrize("name, r", [("office_2d", 0.25), ("forest_room_3d", 0.25)])
def test_padded_clearance_is_the_world_clearance_less_r_against_drake(name, r, tmp_path):
    """c_r(x) = c(x) − r at random points: the padded world's obstacle part against Drake's
    ComputeSignedDistanceToPoint over the true shapes less r, its workspace part the base's
    less r, and the clearance their minimum."""
    from tests.test_world_clearance import TOL, drake_signed_distances

    sc = load_scenario(name)
    inf = sc.inflated(r)
    base, padded = scenario_world(sc), scenario_world(inf)
    assert inf.world.pad == r and padded.pad == r and padded.base is base
    lo, hi = base.extent()
    X = np.random.default_rng(3).uniform(lo, hi, size=(120, sc.n))
    from srhc_drake.world.shapes import Ellipsoid

    # Drake has no 2-D ellipse (test_world_clearance checks ours by an independent method):
    # its column is the base's; every other shape's is Drake's
    drake = [
        j for j, s in enumerate(base.obstacles) if not (isinstance(s, Ellipsoid) and sc.n == 2)
    ]
    per = base.signed_distances(X)
    per[:, drake] = drake_signed_distances([base.obstacles[j] for j in drake], X, tmp_path)
    ref = per.min(axis=1)
    assert np.max(np.abs(padded.signed_distances(X) - (base.signed_distances(X) - r))) <= 1e-12
    go, gw, idx = padded.clearance_parts(X)
    assert np.max(np.abs(go - (ref - r))) <= TOL
    bo, bw, bidx = base.clearance_parts(X)
    assert np.max(np.abs(gw - (bw - r))) <= 1e-12 and np.array_equal(idx, bidx)
    c = padded.clearance(X)
    assert np.max(np.abs(c - (np.minimum(ref, bw) - r))) <= TOL
    assert np.any(c < 0) and np.any(c > 0)
    assert np.all(padded.error_bound_at(X) >= base.error_bound_at(X))


def test_pad_adds_and_validates():
    sc = load_scenario("office_2d")
    twice = sc.inflated(0.1).inflated(0.15)
    assert twice.world.pad == pytest.approx(0.25)
    with pytest.raises(InputError) as exc:
        sc.inflated(0.1, 0.2)
    assert exc.value.field == "workspace_pad"
    with pytest.raises(InputError) as exc:
        load_scenario("paper_fig2").replace(
            world=dataclasses.replace(load_scenario("paper_fig2").world, pad=0.1)
        )
    assert exc.value.field == "world.pad"


def test_engine_collision_verdict_reads_the_pad():
    """The batch engine's World arrays of a padded world are its base's with the pad added to
    the footprint."""
    from srhc_drake.engine.world_collision import world_arrays

    sc = load_scenario("office_2d")
    wa = world_arrays(scenario_world(sc.inflated(0.25)), 0.05)
    assert wa.world is scenario_world(sc) and wa.footprint == pytest.approx(0.3)


def test_footprint_that_covers_the_start_is_one_line():
    from srhc_drake.diagrams.robots import make_robot

    with pytest.raises(InputError) as exc:
        make_robot(load_scenario("office_2d"), "unicycle", body_radius=1.0)
    assert exc.value.field == "--look-ahead" and "\n" not in str(exc.value)


def test_footprint_that_closes_the_doors_gives_one_line(capsys):
    """The default unicycle (ℓ + r_b = 0.45 m) in office_2d: its 0.9 m doors close (no path in
    the padded world): ``srhc run`` says so in one line."""
    from srhc_drake.cli.main import main

    code = main(["run", "office_2d", "--robot", "unicycle", "--out", "/tmp/_never_vehworld"])
    assert code != 0
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.strip()]
    assert len(err) == 1 and "no path" in err[0], err


def test_unicycle_in_office_keeps_its_body_clear():
    """A short seeded Drake run of the speed-limited unicycle (ℓ = 0.1, r_b = 0.15, v_max 2) in
    office_2d, planned in the world padded by 0.25 m: the body's clearance to the true shapes
    stays positive, the look-ahead point's stays in the padded free space."""
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.diagrams.robots import make_robot
    from srhc_drake.robots.lagging import LagTolerantGeodesicHorizon

    sc = load_scenario("office_2d")
    robot = make_robot(sc, "unicycle", look_ahead=0.1, body_radius=0.15, v_max=2.0)
    w = robot.world
    assert w.world.pad == pytest.approx(0.25)
    variant = robot.default_controller
    rh = robot.plan_source(seed=0)
    assert isinstance(rh, LagTolerantGeodesicHorizon)
    nav = build_navigation_diagram(
        w, controller=variant, plant=robot.plant(), u_max=robot.law_bound(variant), plan=rh
    )
    r = simulate(w, 0, nav=nav, t_max=12.0)
    rep = robot.report(r)
    assert r.markov.switches >= 1 and r.termination == "timeout"  # it drove the full 12 s
    assert rep["body_min_clearance"] > 0 and not rep["body_collided"]
    assert float(np.min(w.clearance(r.x))) > 0


def test_recovery_replans_in_the_padded_world():
    """The lag-tolerant geodesic recovery from a state near a wall plans in the padded world: its
    first domain's ball keeps the clearance margin from the padded obstacles."""
    from srhc_drake.diagrams.robots import make_robot
    from srhc_drake.planning.clearance_conditions import certified_clearance

    sc = load_scenario("office_2d")
    robot = make_robot(sc, "unicycle", look_ahead=0.1, body_radius=0.15, v_max=2.0)
    rh = robot.plan_source(seed=0)
    rh.start()
    x = np.array([3.557, 4.861])  # 0.39 m from the wall x = 4 (0.14 m in the padded world)
    doms = rh.recover(x)
    world = scenario_world(robot.world)
    c = certified_clearance(world, np.array([d.center for d in doms]))
    assert np.all(np.array([d.R for d in doms]) <= c + 1e-12)
    assert np.linalg.norm(x - doms[0].center) < doms[0].R
    assert len(rh.values) == 2 and rh.generation == 1


def test_quadrotor_in_forest_room_flies_clear():
    """A short seeded Drake run of the quadrotor in forest_room_3d (padded by 0.25 m): its centre
    of mass keeps more than the footprint from the true shapes."""
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.diagrams.robots import QUADROTOR_MARGIN, make_robot

    sc = load_scenario("forest_room_3d")
    robot = make_robot(sc, "quadrotor")
    w = robot.world
    variant = robot.default_controller
    nav = build_navigation_diagram(
        w, controller=variant, plant=robot.plant(), u_max=robot.law_bound(variant),
        plan=robot.plan_source(seed=0),
    )  # fmt: skip
    r = simulate(w, 0, nav=nav, t_max=3.0)
    rep = robot.report(r)
    assert rep["footprint_margin"] == QUADROTOR_MARGIN
    assert rep["body_min_clearance"] > 0 and r.termination == "timeout"  # flew the full 3 s


def test_no_path_is_a_planning_error():
    from srhc_drake.planning.plan_selection import plan_scenario

    with pytest.raises(PlanningError, match="no path"):
        plan_scenario(load_scenario("office_2d").inflated(0.45))


def test_time_penalised_bounded_law_keeps_inward_within_the_bound():
    """With a time penalty (office_2d: q = 50, s = 0.1) the bounded law at the scenario's M = 5
    drives *out* of the domain near R (the outer exit is cheaper than the time to the inner
    sphere); the penalty of ``bounded_penalty_for_input_bound`` keeps it inward everywhere with
    sup ‖u‖ ≤ u_max, and it is what the controller uses with ``u_max`` and q > 0."""
    from srhc_drake.core.geometry import Domain
    from srhc_drake.core.variants import BOUNDED
    from srhc_drake.exitlaw.closed_form import (
        bounded_input_bound,
        bounded_penalty_for_input_bound,
    )
    from srhc_drake.exitlaw.time_penalty import penalised_radial
    from srhc_drake.systems.controller import ExitTimeController

    eps, R, s, q, u_max = 0.1, 1.0, 0.1, 50.0, 2.0
    r = np.linspace(eps, R, 200)
    out5 = s**2 * penalised_radial(r, eps, R, 2, s**2, q, BOUNDED, 5.0)[1]
    assert out5[-1] > 0.5  # outwards at R with M = 5
    M = bounded_penalty_for_input_bound(eps, R, 2, s=s, u_max=u_max, q=q)
    assert M > 5.0
    u = s**2 * penalised_radial(r, eps, R, 2, s**2, q, BOUNDED, M)[1]
    assert np.all(u < 0)  # inwards everywhere
    assert bounded_input_bound(eps, R, 2, s=s, M=M, q=q) <= u_max
    assert bounded_input_bound(eps, R, 2, s=s, M=1.01 * M, q=q) > u_max  # the largest
    ctrl = ExitTimeController(
        2, s**2 * np.eye(2), variant="bounded", M=5.0, time_penalty=q, u_max=u_max
    )
    law = ctrl.law(Domain(center=np.zeros(2), eps=eps, R=R, index=0))
    for rad in (0.3, 0.9, 0.999):  # the controller's command: inwards, within the bound
        u = np.empty(2)
        law(np.array([rad, 0.0]), u)
        assert u[0] < 0 and np.linalg.norm(u) <= u_max * (1 + 1e-9)


def test_world_quadrotor_loop_trails_within_the_lag_margin():
    """In a world scenario the quadrotor's velocity loop (q_v = QUADROTOR_WORLD_Q_V) trails its
    command by V_COMMAND_MAX/λ within the world lag margin; the ball worlds' q_v = 10 does not
    (and stays the ball worlds' default)."""
    from srhc_drake.diagrams.robots import (
        QUADROTOR_WORLD_LAG_MARGIN,
        QUADROTOR_WORLD_Q_V,
        make_robot,
    )
    from srhc_drake.robots.quadrotor import V_COMMAND_MAX, VelocityLQR, WindQuadrotorPlant

    plant = WindQuadrotorPlant(s0=np.zeros(12))
    lam = VelocityLQR(plant, q_v=QUADROTOR_WORLD_Q_V).bandwidth()
    assert V_COMMAND_MAX / lam <= QUADROTOR_WORLD_LAG_MARGIN
    assert V_COMMAND_MAX / VelocityLQR(plant, q_v=10.0).bandwidth() > QUADROTOR_WORLD_LAG_MARGIN
    assert (
        make_robot(load_scenario("forest_room_3d"), "quadrotor").params.q_v == QUADROTOR_WORLD_Q_V
    )
    assert make_robot(load_scenario("sphere_world_3d"), "quadrotor").params.q_v == 10.0
    assert make_robot(load_scenario("forest_room_3d"), "quadrotor", q_v=10.0).params.q_v == 10.0


def test_world_quadrotor_stops_within_the_lag_margin():
    """At the world speed limit QUADROTOR_WORLD_V_MAX the q_v = QUADROTOR_WORLD_Q_V loop (tilt
    limit V_ERROR_MAX) stops within the lag margin under a zero command (the plant's own
    derivatives, explicit Euler at 0.5 ms); from the ball worlds' limit V_COMMAND_MAX it does not.
    The ball worlds keep V_COMMAND_MAX."""
    from srhc_drake.diagrams.robots import (
        QUADROTOR_WORLD_LAG_MARGIN,
        QUADROTOR_WORLD_Q_V,
        QUADROTOR_WORLD_V_MAX,
        make_robot,
    )
    from srhc_drake.robots.quadrotor import (
        V_COMMAND_MAX,
        V_ERROR_MAX,
        VelocityLQR,
        WindQuadrotorPlant,
    )
    from srhc_drake.robots.quadrotor_kernels import quadrotor_derivatives

    plant = WindQuadrotorPlant(s0=np.zeros(12))
    loop = VelocityLQR(plant, q_v=QUADROTOR_WORLD_Q_V, v_error_max=V_ERROR_MAX)

    def stop(v0: float) -> float:
        s, ds, dt, far = np.zeros(12), np.empty(12), 5e-4, 0.0
        s[6] = v0
        for _ in range(4000):
            quadrotor_derivatives(s, loop.command(s, np.zeros(3)), np.zeros(3), plant.params, ds)
            s = s + dt * ds
            far = max(far, s[0])
        return far

    assert stop(QUADROTOR_WORLD_V_MAX) <= QUADROTOR_WORLD_LAG_MARGIN
    assert stop(V_COMMAND_MAX) > 3 * QUADROTOR_WORLD_LAG_MARGIN
    forest = make_robot(load_scenario("forest_room_3d"), "quadrotor").params
    assert forest.v_command_max == QUADROTOR_WORLD_V_MAX
    assert make_robot(load_scenario("sphere_world_3d"), "quadrotor").params.v_command_max == (
        V_COMMAND_MAX
    )
