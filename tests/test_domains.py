"""Waypoints and domains: receding horizon = full plan, recovery, inserted waypoints, errors."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from srhc_drake.core.errors import PlanningError
from srhc_drake.planning.domains import Domain, condition_margins, conditions_summary
from srhc_drake.planning.navigation import K_LADDER
from srhc_drake.planning.plan import Plan
from srhc_drake.planning.plan_selection import plan_scenario, select_navigation
from srhc_drake.planning.receding_horizon import RecedingHorizon
from srhc_drake.scenario import Ball, load_scenario


def _all_hold(plan, scenario):
    summary = plan.conditions(scenario)
    return all(v["holds"] for v in summary.values()), summary


def test_domain_dict_roundtrip_and_equality():
    d = Domain(np.array([1.0, 2.0]), 1.5, 0.2)
    assert Domain.from_dict(d.to_dict()) == d
    assert d != Domain(np.array([1.0, 2.0]), 1.5, 0.1)
    with pytest.raises(ValueError):
        d.center[0] = 3.0  # frozen


def _replay(scenario, plan, horizon, seed=0):
    sc = dataclasses.replace(
        scenario, planner=dataclasses.replace(scenario.planner, horizon=horizon)
    )
    rh = RecedingHorizon(sc, seed=plan.seed, nav=plan.navigation_function())
    window = rh.start()
    assert len(window) == min(horizon, len(plan.domains))
    got = [window[0]]
    rng = np.random.default_rng(seed)
    index = 0
    while index < len(plan.domains) - 1:
        d = rh.domains[index]
        u = rng.standard_normal(plan.n)
        x = d.center + d.eps * u / np.linalg.norm(u)  # the switch state: a point on N_index
        window = rh.replan(x, index)
        assert rh.first_index == index + 1 and rh.generation == 0
        assert len(window) == min(horizon, len(plan.domains) - index - 1)
        got.append(window[0])
        index += 1
    return got


@pytest.mark.parametrize("name", ["paper_fig2", "cluttered_2d", "sphere_world_3d"])
@pytest.mark.parametrize("horizon", [1, 3])
def test_replanning_at_switches_reproduces_full_plan(name, horizon):
    sc = load_scenario(name)
    plan = plan_scenario(sc)
    got = _replay(sc, plan, horizon)
    assert got == plan.domains
    # and the default construction (k selected from the scenario) gives the same first window
    rh = RecedingHorizon(sc)
    assert rh.start()[0] == plan.domains[0]


def test_plan_structure():
    sc = load_scenario("paper_fig2")
    plan = plan_scenario(sc)
    assert np.array_equal(plan.waypoints[0], sc.start_array)
    assert len(plan.waypoints) == len(plan.domains) + 1
    assert np.array_equal(plan.domains[-1].center, sc.goal_array)
    assert plan.domains[-1].eps == sc.goal_tolerance
    for w, d in zip(plan.waypoints[1:], plan.domains):
        assert np.array_equal(w, d.center)
    ok, summary = _all_hold(plan, sc)
    assert ok, summary
    assert plan.plan_seconds > 0 and plan.replan_seconds_median > 0
    doc = plan.to_json_dict(sc)
    assert set(doc["conditions"]) >= {"(5)", "(14)", "(15)", "(16)", "(19)"}
    back = Plan.from_json_dict(json.loads(json.dumps(doc)))
    assert back.domains == plan.domains and np.array_equal(back.waypoints, plan.waypoints)
    x = plan.reference_path[::7]
    assert np.array_equal(back.navigation_function().value(x), plan.navigation_function().value(x))
    nav, ev = select_navigation(sc)
    assert nav.k == plan.k and ev["k"] == plan.k and ev["k_start"] in K_LADDER


def test_recovery_from_an_arbitrary_state():
    sc = load_scenario("paper_fig2")
    rh = RecedingHorizon(sc)
    rh.start()
    x = np.array([2.0, -5.0])  # e.g. after an exit through an outer sphere
    window = rh.replan(x, None)
    assert rh.generation == 1 and rh.first_index == 0
    d = window[0]
    assert d.eps < np.linalg.norm(x - d.center) < d.R
    # a state far from the reached ε-sphere also triggers recovery
    rh.replan(np.array([-2.0, 4.0]), 0)
    assert rh.generation == 2
    rh.finish()
    plan = rh.plan()
    assert np.array_equal(plan.waypoints[0], [-2.0, 4.0])
    assert np.array_equal(plan.domains[-1].center, sc.goal_array)
    margins = condition_margins(plan.navigation_function(), plan.waypoints, plan.domains, 1e-3)
    assert all(v["holds"] for v in conditions_summary(margins).values())


def test_narrow_gap_gets_denser_waypoints():
    """A corridor narrower than the spacing: the waypoints near it are inserted closer together."""
    sc = load_scenario("paper_fig2")
    sc = sc.replace(
        obstacles=[Ball(center=[0.0, 1.3], radius=0.8), Ball(center=[0.0, -1.3], radius=0.8)],
        start=[-4.0, 0.0],
        goal=[4.0, 0.0],
        planner=dataclasses.replace(sc.planner, spacing=1.2),
    )
    plan = plan_scenario(sc)
    ok, summary = _all_hold(plan, sc)
    assert ok, summary
    W = plan.waypoints
    steps = np.linalg.norm(np.diff(W, axis=0), axis=1)
    path = plan.reference_path
    assert np.abs(path[np.argmin(np.abs(path[:, 0])), 1]) < 0.5  # the path takes the gap
    near = np.abs(W[1:, 0]) < 0.5
    assert near.sum() >= 2
    assert steps[near].max() < 0.5 < 1.0 < steps.max() <= 1.2 + 1e-12


def test_impossible_goal_domain_names_condition():
    sc = load_scenario("paper_fig2").replace(goal=[-3.0, -0.7], goal_tolerance=0.2)
    with pytest.raises(PlanningError) as err:
        plan_scenario(sc)
    assert err.value.condition == "(15)"
    assert "goal" in str(err.value)


def test_recovery_from_outer_spheres_and_next_to_an_obstacle():
    """States where an outer exit leaves the robot: on ∂B(x_i, R_i), and 0.03 from an obstacle."""
    sc = load_scenario("paper_fig2")
    plan = plan_scenario(sc)
    rng = np.random.default_rng(2)
    states = []
    for d in plan.domains[::2]:
        u = rng.standard_normal(2)
        states.append(d.center + d.R * u / np.linalg.norm(u))
    q, r = sc.obstacle_centers[1], sc.obstacle_radii[1]
    states.append(q + (r + 0.03) * np.array([-1.0, 0.0]))
    rh = RecedingHorizon(sc)
    rh.start()
    for x in states:
        window = rh.recover(x)
        assert window[0].eps < np.linalg.norm(x - window[0].center) < window[0].R
        p = rh.plan()
        assert np.array_equal(p.domains[-1].center, sc.goal_array)
        margins = condition_margins(p.navigation_function(), p.waypoints, p.domains, 1e-3)
        assert all(v["holds"] for v in conditions_summary(margins).values())


def test_k_rule_fewest_domains():
    sc = load_scenario("paper_fig2")
    a = plan_scenario(sc, k_rule="smallest")
    b = plan_scenario(sc, k_rule="fewest_domains")
    assert sc.planner.k_rule == "fewest_domains"  # the shipped setting
    assert plan_scenario(sc).k == b.k
    assert a.navigation["k_rule"] == "smallest" and b.navigation["k_rule"] == "fewest_domains"
    ok = [t for t in b.navigation["selection"] if "domains" in t]
    assert len(b.domains) == min(t["domains"] for t in ok) <= len(a.domains)
    assert a.k == ok[0]["k"] == b.navigation["k_start"]  # both start at the goal-dominance k
    assert _all_hold(b, sc)[0]
    with pytest.raises(ValueError):
        plan_scenario(sc, k_rule="largest")


@pytest.mark.parametrize("n, count, seed", [(2, 24, 1), (3, 15, 2)])
def test_plan_in_a_random_world_is_certified(n, count, seed):
    """A world no cache has seen (srhc_drake.planning.random_worlds): the automatic k gives a certified plan, the
    first trial is k_start, and the evidence records the goal dominance it came from."""
    from srhc_drake.planning.random_worlds import random_scenario

    sc = random_scenario(seed, n, count)
    assert len(sc.obstacles) == count
    plan = plan_scenario(sc)
    ok, summary = _all_hold(plan, sc)
    assert ok, summary
    ev = plan.navigation
    assert ev["selection"][0]["k"] == ev["k_start"] <= max(ev["kappa_max"], 1.0)
    assert plan.k in K_LADDER


def test_goal_next_to_an_obstacle_names_the_numbers_that_collide():
    """A goal 0.3 from an obstacle: no plan, and the error states the goal's clearance, the
    bound it puts on R_N, the (15) window for d_N and the path clearance."""
    sc = load_scenario("paper_fig2")
    sc = sc.replace(obstacles=[Ball([0.0, 0.8], 0.5), *sc.obstacles])
    with pytest.raises(PlanningError) as err:
        plan_scenario(sc)
    msg = str(err.value)
    assert "furthest attempt" in msg and "its clearance is 0.3" in msg
    assert "R_N ≤ min(R_max 3, 0.3 − clearance_margin 0.02) = 0.28" in msg
    assert "d_N ≤ 0.27" in msg and "keeps 0.27" in msg
