"""The geodesic planner (srhc_drake/planning/geodesic.py, docs/geodesic_planner.md): its V's
certified bounds against dense sampling, the plans of the shipped world scenes, the scenario's
world entry and its one-line errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.planning.certificate import certify_plan
from srhc_drake.planning.domains import Plan
from srhc_drake.planning.geodesic import (
    certified_clearance,
    field_for_scenario,
    segment_clearance_bound,
)
from srhc_drake.planning.plan_selection import plan_method, plan_scenario
from srhc_drake.scenario.model import load_scenario, scenario_from_yaml
from srhc_drake.scenario.world_settings import scenario_world

OFFICE = load_scenario("office_2d")


@pytest.fixture(scope="module")
def office_plan():
    return plan_scenario(OFFICE)


def _sphere_points(c, eps, m, rng, ball=False):
    d = rng.standard_normal((m, c.shape[0]))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = eps * (rng.random(m) ** (1 / c.shape[0]) if ball else np.ones(m))
    return c + r[:, None] * d


@pytest.mark.parametrize("ball", [False, True])
def test_bounds_hold_against_dense_sampling(office_plan, ball):
    """max over 4000 points of each sphere (ball) ≤ the certified UB, min ≥ the certified LB."""
    V = office_plan.value
    rng = np.random.default_rng(0)
    centres = [office_plan.start] + [d.center for d in office_plan.domains]
    radii = [0.0] + [d.eps for d in office_plan.domains]
    # also spheres off the plan: larger radii, points near the walls
    extra = rng.uniform([0.3, 0.3], [11.7, 7.7], (20, 2))
    centres += list(extra)
    radii += list(rng.uniform(0.02, 0.15, 20))
    checked = 0
    for c, e in zip(centres, radii):
        c = np.asarray(c, float)
        P = _sphere_points(c, e, 4000, rng, ball) if e > 0 else c[None]
        v = V.value(P)
        ub = V.upper(c[None], e)[0]
        lb = V.lower(c[None], e, ball=ball)[0]
        if np.isfinite(ub):
            assert v.max() <= ub
            checked += 1
        assert v.min() >= lb
    assert checked >= len(office_plan.domains)


def test_sampling_detects_a_wrong_bound(office_plan):
    """The sampling of the test above is sharp enough to catch a bound without its + ε term
    (max V ≤ D(q) + ‖x − q‖) and a lower bound with the distance to the centre in place of the
    distance to the sphere (min over nodes of ‖q − x‖ + D(q)): both fail on the plan's spheres."""
    V = office_plan.value
    rng = np.random.default_rng(1)
    wrong_ub = wrong_lb = 0
    for d in office_plan.domains:
        P = _sphere_points(d.center, d.eps, 2000, rng)
        v = V.value(P)
        if v.max() > V.upper(d.center[None], 0.0)[0] + 0.0 * d.eps:
            wrong_ub += 1
        # a lower bound too high: the distance to the centre instead of to the sphere
        near = V._near(d.center[None], d.eps + V.reach)[0]
        q = near[near >= 0]
        r = np.linalg.norm(V.nodes[q] - d.center, axis=1)
        use = np.abs(r - d.eps) < V.rbar[q]
        if v.min() < ((r + V.D[q])[use].min() if use.any() else np.inf):
            wrong_lb += 1
    assert wrong_ub >= len(office_plan.domains) // 2
    assert wrong_lb >= len(office_plan.domains) // 2


def test_reference_path_is_certified_free(office_plan):
    world = scenario_world(OFFICE)
    P = office_plan.reference_path
    b = segment_clearance_bound(world, P[:-1], P[1:], 0.01)
    assert np.all(b > 0)
    # the bound never overstates the sampled clearance
    t = np.linspace(0, 1, 200)
    for a, c, lb in zip(P[:-1], P[1:], b):
        Z = a + t[:, None] * (c - a)
        assert certified_clearance(world, Z).min() >= lb


@pytest.mark.parametrize("name", ["office_2d", "two_rooms_map", "barn_0", "forest_room_3d"])
def test_shipped_world_scenes_plan_and_certify(name):
    sc = load_scenario(name)
    assert plan_method(sc) == "geodesic"
    plan = plan_scenario(sc)
    rep = certify_plan(sc, plan)
    assert rep.holds, rep.table()
    world = scenario_world(sc)
    # every outer ball lies in the free space by the certified clearance
    for d in plan.domains:
        assert certified_clearance(world, d.center[None])[0] >= d.R


def test_plan_file_round_trip_rebuilds_v(office_plan):
    doc = office_plan.to_json_dict(OFFICE)
    assert doc["method"] == "geodesic" and doc["conditions"]["(19)"]["holds"]
    again = Plan.from_json_dict(doc)
    assert again.method == "geodesic" and again.value is None
    rep = certify_plan(OFFICE, again)
    assert rep.holds
    np.testing.assert_array_equal(again.value.D, office_plan.value.D)


def test_auto_keeps_navigation_for_ball_scenarios():
    for name in ("paper_fig2", "cluttered_2d", "sphere_world_3d"):
        assert plan_method(load_scenario(name)) == "navigation"


@pytest.mark.parametrize("name", ["paper_fig2", "sphere_world_3d"])
def test_geodesic_on_sphere_worlds(name):
    sc = load_scenario(name)
    sc = dataclasses.replace(sc, planner=dataclasses.replace(sc.planner, method="geodesic"))
    plan = plan_scenario(sc)
    assert plan.method == "geodesic"
    assert certify_plan(sc, plan).holds


BOXES = """
name: boxes
n: 2
world:
  workspace: {type: box, center: [0, 0], size: [6, 4]}
  obstacles:
    - {type: box, center: [0, 0], size: [0.4, 3.0]}
    - {type: box, center: [0.3, 0.2], size: [1.0, 0.4], yaw: 0.5}
start: START
goal: [2.0, 0.0]
planner: {spacing: 0.5, eps_max: 0.1, R_max: 1.0}
"""


def test_touching_boxes_plan():
    sc = scenario_from_yaml(BOXES.replace("START", "[-2.0, 0.0]"))
    plan = plan_scenario(sc)
    assert certify_plan(sc, plan).holds


def test_start_inside_a_wall_is_one_line():
    with pytest.raises(InputError) as e:
        scenario_from_yaml(BOXES.replace("START", "[0.0, 1.0]"))
    assert e.value.field == "start" and "\n" not in str(e.value)


def test_goal_unreachable_is_a_planning_error():
    text = BOXES.replace("START", "[-2.0, 0.0]").replace(
        "    - {type: box, center: [0, 0], size: [0.4, 3.0]}",
        "    - {type: box, center: [0, 0], size: [0.4, 4.0]}",
    )
    sc = scenario_from_yaml(text)
    with pytest.raises(PlanningError) as e:
        plan_scenario(sc)
    assert "cannot be reached" in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize(
    "change, field",
    [
        ("planner: {spacing: 0.5, method: nav}", "planner.method"),
        ("planner: {spacing: 0.5, method: navigation}", "planner.method"),
        ("planner: {spacing: 0.5, resolution: -1.0}", "planner.resolution"),
    ],
)
def test_planner_fields_are_validated(change, field):
    text = BOXES.replace("START", "[-2.0, 0.0]").replace(
        "planner: {spacing: 0.5, eps_max: 0.1, R_max: 1.0}", change
    )
    with pytest.raises(InputError) as e:
        scenario_from_yaml(text)
    assert e.value.field == field


def test_world_entry_errors_name_the_field():
    bad = BOXES.replace("START", "[-2.0, 0.0]").replace("size: [6, 4]", "size: [6, 0]")
    with pytest.raises(InputError) as e:
        scenario_from_yaml(bad)
    assert e.value.field.startswith("world.workspace")
    both = BOXES.replace("START", "[-2.0, 0.0]") + "obstacles: [{center: [1, 1], radius: 0.1}]\n"
    with pytest.raises(InputError) as e:
        scenario_from_yaml(both)
    assert e.value.field == "obstacles"


def test_field_is_deterministic():
    f1, _ = field_for_scenario(OFFICE)
    f2, _ = field_for_scenario(OFFICE)
    np.testing.assert_array_equal(f1.value.D, f2.value.D)
    assert f1.rho == f2.rho
