"""The one plan certificate (srhc_drake.planning.certificate): the planner's own check, ``Plan.conditions``
and ``srhc_drake.analysis.checks.conditions`` agree with the paper's definitions on hand-made plans where the
earlier planner check did not, a plan file is checked against the scenario, the plan's γ is used,
and the rounding bound of φ holds against 80-digit arithmetic next to obstacle surfaces."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scenes import LINE_SCENE_TEMPLATE

from srhc_drake.analysis.checks.conditions import analyze_plan
from srhc_drake.core.geometry import Domain
from srhc_drake.planning.certificate import certify_domains, certify_plan, goal_radius_needed
from srhc_drake.planning.certified_extrema import value_error_bound
from srhc_drake.planning.domains import condition_margins
from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
from srhc_drake.planning.plan import Plan
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.scenario import load_scenario, scenario_from_yaml


def scene(obstacle="[0.0, 4.0]", radius=0.5):
    return scenario_from_yaml(LINE_SCENE_TEMPLATE.format(obstacle=obstacle, radius=radius))


def _planner_check(sc, doms, k=2.0):
    """The planner's own margins (domains.condition_margins) on the scenario's world."""
    nav = NavigationFunction(SphereWorld.from_scenario(sc), k)
    W = np.vstack([sc.start_array[None], [d["center"] for d in doms]])
    D = [Domain(d["center"], d["R"], d["eps"]) for d in doms]
    return condition_margins(nav, W, D, sc.planner.gamma_slope)


def test_previous_ball_inside_the_next_domain():
    """x₂ = x₁ + (0.05, 0), ε₁ = 0.4, ε₂ = 0.1, R₂ = 0.6: the sphere N₁ lies in D₂ (its distances
    from x₂ fill [0.35, 0.45] ⊂ (0.1, 0.6)), so (16) and the nesting parts of (5) hold with
    margin min(0.35 − 0.1, 0.6 − 0.45) = 0.15; (15) fails (the ε₁-ball covers x₂): −0.45. The
    planner used to report (5) and (16) as (15): −0.45."""
    sc = scene()
    doms = [
        {"center": [-2.0, 0.0], "R": 1.5, "eps": 0.4},
        {"center": [-1.95, 0.0], "R": 0.6, "eps": 0.1},
        {"center": [0.0, 0.0], "R": 2.5, "eps": 0.2},
    ]
    rep = certify_domains(sc, doms, k=2.0)
    mine = _planner_check(sc, doms)
    for m in (rep["(16)"].margins[1], rep["(5)"].margins[1], mine["(16)"][1], mine["(5)"][1]):
        assert m == pytest.approx(0.15)
    assert rep["(15)"].margins[1] == pytest.approx(-0.45) == mine["(15)"][1]


def test_obstacle_in_the_hole_of_the_annulus():
    """An obstacle wholly inside the ε-ball of D₁ (D₁ ∩ O = ∅): (5) holds, (14) fails (the ball
    B(x₁, R₁) meets it); the planner used to report (5) as failing with (14)."""
    sc = scene(obstacle="[-2.0, 0.0]", radius=0.1)
    doms = [
        {"center": [-2.0, 0.0], "R": 1.5, "eps": 0.3},
        {"center": [0.0, 0.0], "R": 1.5, "eps": 0.2},
    ]
    rep = certify_domains(sc, doms, k=2.0)
    mine = _planner_check(sc, doms)
    assert rep["(5)"].details[0]["annulus_obstacles"] == pytest.approx(0.2)  # ε − ‖x − q‖ − r
    assert rep["(14)"].margins[0] < 0 and mine["(14)"][0] < 0
    assert mine["(5)"][0] > 0 and rep["(5)"].margins[0] > 0


def test_a_plan_file_is_checked_against_the_scenario():
    """A plan made without the obstacle (its file says ``obstacles: []``) crosses the scenario's
    obstacle: the certificate, whoever calls it, fails (14) and (5)."""
    free = scene(obstacle="[0.0, 8.0]", radius=0.5)
    plan = plan_scenario(free)
    doc = json.loads(json.dumps(plan.to_json_dict(free)))
    doc["obstacles"] = []
    back = Plan.from_json_dict(doc)
    blocked = scene(obstacle="[-1.5, 0.0]", radius=0.3)
    assert back.conditions(free)["(14)"]["holds"]
    for d in (back.conditions(blocked), analyze_plan(blocked, back).to_dict()):
        assert not d["(14)"]["holds"] and not d["(5)"]["holds"]
    assert back.conditions(blocked) == certify_plan(blocked, back).to_dict()


def test_the_plans_gamma_is_used():
    """(19) margin = −γ(‖x_{i−1} − goal‖) − (max V − min V): raising the plan's γ slope by Δ lowers
    the attained margin of waypoint i by Δ ‖x_{i−1} − goal‖."""
    sc = scene()
    plan = plan_scenario(sc)
    base = certify_plan(sc, plan)["(19)"].details
    plan.gamma_slope += 0.01
    raised = certify_plan(sc, plan)["(19)"].details
    prev = np.vstack([plan.start[None], plan.waypoints[1:-1]])
    for a, b, x in zip(base, raised, prev):
        dist = np.linalg.norm(x - sc.goal_array)
        assert b["gamma"] == pytest.approx(a["gamma"] + 0.01 * dist)
        assert b["margin_attained"] == pytest.approx(a["margin_attained"] - 0.01 * dist, abs=1e-12)


def _phi_mp(mp, x, goal, Q, r2, sign, k, c):
    """φ = γ / (γ^k + c Π β_j)^(1/k) in mpmath from the float data, exactly."""
    x = [mp.mpf(float(v)) for v in x]
    gam = sum((xi - mp.mpf(float(g))) ** 2 for xi, g in zip(x, goal))
    beta = mp.mpf(float(c))
    for q, rr, s in zip(Q, r2, sign):
        dd = sum((xi - mp.mpf(float(qi))) ** 2 for xi, qi in zip(x, q))
        beta *= mp.mpf(float(s)) * (dd - mp.mpf(float(rr)))
    return gam / (gam ** mp.mpf(float(k)) + beta) ** (1 / mp.mpf(float(k)))


@pytest.mark.parametrize("k", [12.0, 20.0])
def test_rounding_bound_of_phi_next_to_obstacle_surfaces(k):
    """sphere_world_3d, points 1e-12 … 1e-9 outside each obstacle surface (and ten near the start):
    |fl(φ) − φ| ≤ value_error_bound against 80-digit arithmetic, while the error does exceed the
    1e-12 that the proof of (19) used to assume; the largest bound is within 10³ of the largest
    error, and the bound is below 1e-13 away from the obstacles."""
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 80
    sc = load_scenario("sphere_world_3d")
    nav = NavigationFunction(SphereWorld.from_scenario(sc), k)
    goal, Q, r2, sign, kk, logc = nav.params
    c = nav.beta_scale
    rng = np.random.default_rng(5)
    pts = []
    for q, r in zip(sc.obstacle_centers, sc.obstacle_radii):
        u = rng.standard_normal((30, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        delta = 10.0 ** rng.uniform(-12, -9, (30, 1))
        pts.append(q + (r + delta) * u)
    pts.append(sc.start_array + rng.uniform(-0.3, 0.3, (10, 3)))
    X = np.vstack(pts)
    keep = sc.clearance(X) > 0
    X = X[keep]
    got = nav.value(X)
    bound = value_error_bound(nav, X)
    err = np.array(
        [abs(float(_phi_mp(mp, x, goal, Q, r2, sign, kk, c)) - g) for x, g in zip(X, got)]
    )
    assert np.all(np.isfinite(bound))
    assert np.all(err <= bound), (err / bound).max()
    assert err.max() > 1e-12  # the former allowance is too small there
    print(f"k = {k}: largest error {err.max():.3g}, largest bound {bound.max():.3g}")
    assert bound.max() <= 1e3 * err.max()  # not vacuous where it matters
    assert np.all(bound[-keep[-10:].sum() :] < 1e-13)  # away from the obstacles it is small


def test_goal_radius_needed_is_condition_15_at_the_goal():
    """A previous ball of radius ε whose near side keeps m beyond the goal tolerance (centre at
    tol + m + ε from the goal) ends, m inside, exactly at R_N = goal_radius_needed(tol, m, ε);
    ``floor`` bounds 2(ε + m) from below."""
    tol, m, eps = 0.3, 0.01, 0.2
    d = tol + m + eps
    assert goal_radius_needed(tol, m, eps) == pytest.approx(d + eps + m)
    assert goal_radius_needed(tol, m) == pytest.approx(tol + 2 * m)
    assert goal_radius_needed(tol, m, eps, floor=1.0) == pytest.approx(tol + 1.0)
    assert goal_radius_needed(tol, m, eps, floor=0.1) == goal_radius_needed(tol, m, eps)
