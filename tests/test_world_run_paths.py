"""Every way a world scenario (shapes, scene file, occupancy map, BARN) reaches a run plans with the
geodesic planner, never with the navigation function's receding horizon (issue 23): the Drake
diagram's default plan source (``srhc run``, ``srhc diagram``), its recovery, ``srhc montecarlo
--engine drake``; the modes that cannot (a footprint that covers the start, the ball design at a
rate (``design_for_rate``; the CLI's ``--rate --u-max`` paths build the World design,
``world_design.design_at_rate``), the ball sensing planner) refuse with one line.

Each domain handed to a run must keep ``R_i ≤ ĉ(x_i) − clearance_margin`` (ĉ the world's certified
clearance, World.clearance less its error bound), and the domains are those of
:func:`srhc_drake.planning.plan_selection.plan_scenario`. Before this, the default plan source of
office_2d was the navigation function's receding horizon over the (empty) derived ball world:
its first domains had R = 1.0 at waypoints 0.71 m from the desk.
"""

from __future__ import annotations

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.planning.clearance_conditions import certified_clearance
from srhc_drake.planning.geodesic_horizon import GeodesicRecedingHorizon
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.planning.plan_sources import plan_source
from srhc_drake.scenario import load_scenario
from srhc_drake.scenario.world_settings import scenario_world

WORLDS = ["office_2d", "two_rooms_map", "barn_0", "forest_room_3d"]


def _assert_certified(scenario, domains):
    """Every domain's outer ball lies in the free space with the clearance margin: R_i + margin
    ≤ ĉ(x_i), and ĉ(x_i) > 0 (the waypoints are free)."""
    world = scenario_world(scenario)
    C = np.array([d.center for d in domains], float)
    R = np.array([d.R for d in domains], float)
    c = certified_clearance(world, C)
    assert np.all(c > 0), "a waypoint is not in the free space"
    slack = c - scenario.planner.clearance_margin - R
    assert np.all(slack >= -1e-9), f"domain {int(np.argmin(slack))} reaches into an obstacle"


def _same_domains(a, b):
    assert len(a) == len(b)
    for d, e in zip(a, b, strict=True):
        np.testing.assert_allclose(d.center, e.center, rtol=0, atol=1e-12)
        assert abs(d.R - e.R) <= 1e-12 and abs(d.eps - e.eps) <= 1e-12


@pytest.mark.parametrize("name", WORLDS)
def test_default_plan_source_walks_the_geodesic_plan(name):
    """The diagram's default source (plan=None): start, then replan at a point of every reached
    ε-sphere, hands out exactly plan_scenario's domains, each certified."""
    sc = load_scenario(name)
    plan = plan_scenario(sc)
    src = plan_source(sc, None)
    assert isinstance(src.rh, GeodesicRecedingHorizon)
    h = src.start(sc.start_array)
    got = [h.active]
    e = np.zeros(sc.n)
    e[0] = 1.0
    while not h.active_is_goal:
        d = h.active
        h = src.next(h, d.center + d.eps * e)
        got.append(h.active)
    _same_domains(got, plan.domains)
    _assert_certified(sc, got)
    assert h.recoveries == 0 and h.payload == 0  # generation 0: no recovery


def test_recovery_plans_geodesically_from_the_exit_state():
    """An outer exit (a state off the reached sphere) gets a fresh geodesic plan from that state:
    a new generation, the state inside its first domain, every domain certified."""
    sc = load_scenario("office_2d")
    rh = GeodesicRecedingHorizon(sc)
    rh.start()
    x = np.array([5.0, 3.0])  # free, between the wall x = 4 and the meeting table, off the plan
    window = rh.replan(x, 0)
    assert rh.generation == 1 and rh.first_index == 0
    assert np.linalg.norm(x - window[0].center) < window[0].R
    _assert_certified(sc, rh.domains)
    np.testing.assert_allclose(rh.domains[-1].center, sc.goal_array, atol=1e-12)
    assert rh.nav is rh.plan().value  # the V of the verdicts is the recovery plan's
    with pytest.raises(Exception, match="not in the free space"):
        rh.recover(np.array([4.0, 2.0]))  # inside the wall


def test_drake_run_of_office_keeps_out_of_the_walls():
    """``srhc run office_2d``'s diagram (build_navigation_diagram with plan=None): the domains the
    run used are plan_scenario's first ones, certified, and the path keeps positive clearance
    from the true shapes."""
    from srhc_drake.diagrams.builder import simulate

    sc = load_scenario("office_2d")
    r = simulate(sc, 0, t_max=40.0)
    plan = plan_scenario(sc)
    used = []
    for s in r.markov.segments:
        if not used or not np.array_equal(used[-1].center, s.center):
            used.append(s)
    assert len(used) >= 3
    _same_domains(used, plan.domains[: len(used)])
    _assert_certified(sc, used)
    c = scenario_world(sc).clearance(r.x)
    assert float(np.min(c)) > 0


def test_navigation_receding_horizon_refuses_a_world():
    """The navigation function's receding horizon (and what is built on it: the vehicles' lag
    tolerant horizon, the aerial batch) refuses a world scenario with one line."""
    from srhc_drake.planning.receding_horizon import RecedingHorizon

    with pytest.raises(InputError, match="geodesic") as exc:
        RecedingHorizon(load_scenario("office_2d"))
    assert exc.value.field == "planner.method" and "\n" not in str(exc.value)


def test_montecarlo_drake_engine_uses_the_geodesic_horizon(monkeypatch):
    """``srhc montecarlo office_2d --engine drake``: the diagram's source is the geodesic horizon
    over the study's plan (it recovers geodesically after an outer exit of the bounded law)."""
    import dataclasses

    from srhc_drake.analysis.studies import montecarlo as mc
    from srhc_drake.diagrams import builder

    sc = load_scenario("office_2d")
    # without the scenario's time penalty the bounded law leaves no outer sphere in 2 s, so the
    # source still holds its first generation (the study's plan) at the end
    sc = sc.replace(
        simulation=dataclasses.replace(sc.simulation, t_max=2.0),
        controller=dataclasses.replace(sc.controller, time_penalty=0.0),
    )
    plan = plan_scenario(sc)
    seen = []
    real = builder.build_navigation_diagram

    def spy(scenario, **kw):
        seen.append(kw.get("plan"))
        return real(scenario, **kw)

    monkeypatch.setattr(builder, "build_navigation_diagram", spy)
    mc.run_study(sc, plan, "bounded", runs=1, engine="drake", verdicts=False)
    assert len(seen) == 1 and isinstance(seen[0], GeodesicRecedingHorizon)
    _same_domains(seen[0].domains, plan.domains)


def test_sampled_naive_run_follows_the_geodesic_plan():
    """``srhc run office_2d --rate 50`` (no input bound): the sampled diagram's plan is
    plan_scenario's."""
    from srhc_drake.diagrams.sampled import build_sampled_diagram

    sc = load_scenario("office_2d")
    nav = build_sampled_diagram(sc, rate_hz=50.0)
    _same_domains(nav.plan.domains, plan_scenario(sc).domains)


def _vehicle(sc):
    """A footprint that leaves no free space at the start (the vehicles themselves are offered in
    world scenarios, padded by the footprint: tests/test_world_vehicles.py)."""
    from srhc_drake.diagrams.robots import make_robot

    return make_robot(sc, "unicycle", body_radius=1.0)


def _ball_design(sc):
    """The ball design itself (it pads balls); the CLI paths call world_design.design_at_rate."""
    from srhc_drake.sampled.design import design_for_rate

    return design_for_rate(sc, 100.0, 1.0)


def _ball_sensing(sc):
    import dataclasses

    return plan_source(sc.replace(sensing=dataclasses.replace(sc.sensing, radius=2.0)), None)


@pytest.mark.parametrize(
    "call, field",
    [(_vehicle, "--look-ahead"), (_ball_design, "u_max"), (_ball_sensing, "sensing.radius")],
    ids=["vehicle", "ball-design-at-a-rate", "ball-sensing"],
)
def test_modes_without_world_support_refuse_in_one_line(call, field):
    sc = load_scenario("office_2d")
    with pytest.raises(InputError) as exc:
        call(sc)
    assert exc.value.field == field and "\n" not in str(exc.value)


def test_ball_design_refusal_names_the_world_design():
    """``design_for_rate`` itself still pads balls only; its one line names the World design."""
    from srhc_drake.sampled.design import WORLD_DESIGN_REFUSED

    with pytest.raises(InputError, match="design_at_rate") as exc:
        _ball_design(load_scenario("office_2d"))
    assert str(exc.value).endswith(WORLD_DESIGN_REFUSED)


@pytest.fixture(scope="module")
def office_design():
    from srhc_drake.sampled.world_design import design_at_rate

    sc = load_scenario("office_2d")
    return sc, design_at_rate(sc, 100.0, 2.0)


def test_world_design_at_a_rate_keeps_the_buffers(office_design):
    """``srhc plan/run/montecarlo office_2d --rate 100 --u-max 2``: the design plans
    geodesically in the world padded by max(δ + w, δ_W + w), and every recovery ball
    B̄(x_i, R_i + w) keeps δ from the obstacles and δ_W from the workspace boundary, checked
    against World.clearance directly (less its error bound); the proven bound meets the target,
    the law is the scenario's (q = 50), and the radial chain's B says it is not computed."""
    sc, d = office_design
    world = scenario_world(sc)
    assert d.world_shapes is world and d.plan.method == "geodesic"
    C = np.array([x.center for x in d.plan.domains], float)
    R = np.array([x.R for x in d.plan.domains], float)
    c = world.clearance(C) - world.error_bound_at(C)
    assert np.all(R + d.shell + max(d.buffer, d.buffer_workspace) <= c + 1e-12)
    np.testing.assert_allclose(d.plan.domains[-1].center, sc.goal_array, atol=1e-12)
    assert d.feasible and d.risk_bound <= 1e-3 * (1 + 1e-9)
    assert d.time_penalty == sc.controller.time_penalty > 0 and d.law_tables is not None
    assert d.unconditional["computed"] is False and "B" not in d.unconditional
    assert d.to_dict()["unconditional"]["computed"] is False


def test_montecarlo_at_a_rate_in_a_world_checks_the_true_shapes(office_design, monkeypatch):
    """A small batch of the design (the batch engine with the true world): 0 collisions against
    the true shapes, every run at the goal, every sample covered; the engine got the world, not
    the scenario's empty derived ball world. The same runs without the world (no obstacles)
    are what the engine must never be handed."""
    from srhc_drake.engine import sampled as es

    sc, d = office_design
    seen = []
    real = es.simulate_sampled

    def spy(*a, **kw):
        seen.append(kw)
        return real(*a, **kw)

    monkeypatch.setattr(es, "simulate_sampled", spy)
    res = es.simulate_design(sc, d, 40, 7)
    assert seen[0]["world"] is scenario_world(sc) and "obstacles" not in seen[0]
    assert int(res.collision.sum()) == 0 and int(res.goal.sum()) == 40
    assert int(res.uncovered.sum()) == 0
    assert float(np.min(res.min_clearance)) > 0


@pytest.mark.parametrize("name", ["office_2d", "two_rooms_map"])
def test_montecarlo_of_a_shipped_world_scenario_reaches_the_goal(name, tmp_path):
    """``srhc montecarlo`` of a shipped world scenario: its per-run verdicts check (19) with the
    plan's geodesic V (they asked the box or map workspace for a ball's centre: KeyError), and
    the scenario's law (σ = 0.1, time penalty q = 50) arrives well before t_max in every run
    (without q every run timed out)."""
    import json

    from srhc_drake.cli.main import main

    out = tmp_path / "mc.json"
    assert main(["montecarlo", name, "--runs", "20", "--quiet", "--json", str(out)]) == 0
    study = json.loads(out.read_text())["studies"]["exact"]
    assert study["successes"] == 20 and study["collisions"] == 0 and study["timeouts"] == 0
    assert study["verdicts"]["all_hold"] == 20


def test_cli_run_and_montecarlo_at_a_rate_in_a_map_world(tmp_path):
    """``srhc run two_rooms_map --rate 100 --u-max 2`` (the Drake sampled controller over the
    World design) reaches the goal with positive clearance to the true map; ``srhc montecarlo``
    at the same rate (batch engine, true map): 0 collisions, every run at the goal, the proven
    bound meets 10⁻³ and B is reported as not computed."""
    import json

    from srhc_drake.cli.main import main

    rep = tmp_path / "run.json"
    args = ["run", "two_rooms_map", "--rate", "100", "--u-max", "2", "--out", str(tmp_path)]
    assert main([*args, "--json", str(rep)]) == 0
    r = json.loads(rep.read_text())
    assert r["reached_goal"] and not r["collided"] and r["min_clearance"] > 0
    assert r["risk_bound"] <= 1e-3 * (1 + 1e-9)
    out = tmp_path / "mc.json"
    mc = ["montecarlo", "two_rooms_map", "--rate", "100", "--u-max", "2", "--runs", "20"]
    assert main([*mc, "--quiet", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["collisions"] == 0 and d["sampled"]["goal"]["count"] == 20
    assert d["design"]["unconditional"]["computed"] is False
