"""Tests of the plan conditions (srhc_drake.analysis.checks.conditions): each condition on a hand-built domain list
built to violate it, the certified sphere extrema against dense independent samples, the
rigorous gradient bound against sampled gradients, and the shipped scenarios' plans."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scenes import LINE_SCENE_TEMPLATE

from srhc_drake.analysis.checks.conditions import analyze_domains, analyze_plan
from srhc_drake.core.errors import InputError
from srhc_drake.planning.certified_extrema import (
    ball_extremum,
    navigation_gradient_bound,
    sphere_extremum,
)
from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
from srhc_drake.scenario import load_scenario, scenario_from_yaml

SCENE = LINE_SCENE_TEMPLATE


def scene(obstacle="[0.0, 4.0]", radius=0.5):
    return scenario_from_yaml(SCENE.format(obstacle=obstacle, radius=radius))


def line_domains(changes=None):
    """Waypoints (−2.25, 0), (−1.5, 0), (−0.75, 0), (0, 0); R = 1, ε = 0.1 (0.2 at the goal)."""
    doms = [
        {"center": [-2.25, 0.0], "R": 1.0, "eps": 0.1},
        {"center": [-1.5, 0.0], "R": 1.0, "eps": 0.1},
        {"center": [-0.75, 0.0], "R": 1.0, "eps": 0.1},
        {"center": [0.0, 0.0], "R": 1.0, "eps": 0.2},
    ]
    for (i, key), value in (changes or {}).items():
        doms[i][key] = value
    return doms


def report(sc, doms, k=2):
    return analyze_domains(sc, doms, k=k)


def test_valid_line_plan_holds():
    rep = report(scene(), line_domains())
    assert rep.holds, rep.table()
    # exact ball geometry of the first domain: (15) margin min(R − d − 0, d − 0 − ε), d = 0.75
    assert rep["(15)"].margins[0] == pytest.approx(0.25)
    assert rep["(15)"].details[1] == pytest.approx({"outer": 1 - 0.75 - 0.1, "inner": 0.75 - 0.2})
    # (14) at the goal domain: obstacle at distance 4, radius 0.5: 4 − 0.5 − 1
    assert rep["(14)"].margins[3] == pytest.approx(2.5)
    assert all(d["status"] == "proven" for d in rep["(19)"].details)
    d = rep.to_dict()
    assert set(d) == {"(5)", "(14)", "(15)", "(16)", "(19)", "spacing", "segments"}
    assert all(v["holds"] for v in d.values())
    full = json.loads(json.dumps(rep.to_dict(per_waypoint=True)))
    assert len(full["(19)"]["margins"]) == 4 and full["(19)"]["details"][0]["status"] == "proven"
    assert "(19)" in rep.table() and "NO" not in rep.table()


def test_14_obstacle_in_the_ball():
    # obstacle surface 0.9 from the second waypoint: B(x_2, 1) hits it, (14) and (5) fail there
    rep = report(scene("[-1.5, 1.0]", 0.1), line_domains())
    assert not rep["(14)"].holds and rep["(14)"].worst_waypoint == 2
    assert rep["(14)"].margin == pytest.approx(1.0 - 0.1 - 1.0)
    assert not rep["(5)"].holds and rep["(5)"].worst_waypoint == 2
    assert rep["(15)"].holds and rep["(16)"].holds
    assert "(14) fails at waypoint(s) [2]" in rep.table()


def test_14_touching_holds_but_5_reads_the_annulus():
    # an obstacle wholly inside the ε-ball of waypoint 2: (14) fails, the annulus D_2 misses it
    rep = report(scene("[-1.5, 0.0]", 0.05), line_domains())
    assert not rep["(14)"].holds and rep["(14)"].worst_waypoint == 2
    assert rep["(5)"].details[1]["annulus_obstacles"] == pytest.approx(0.1 - 0.0 - 0.05)
    # workspace containment is part of (14)
    doms = line_domains({(3, "R"): 10.5})
    rep = report(scene(), doms)
    assert rep["(14)"].details[3]["workspace"] == pytest.approx(10.0 - 10.5)
    assert not rep["(14)"].holds


def test_5_open_annulus_tangent_to_a_closed_obstacle_holds():
    """D_i is open, the obstacle closed: tangent (‖x_i − q‖ = R_i + r) they are disjoint and (5)
    holds with margin 0; closer by one ulp it fails. The previous sphere touching the outer
    sphere of D_i is not inside the open annulus: (5) fails at margin 0 there."""
    # obstacle centre (−1.5, 1.5), radius 0.5: tangent to B(x_2, R_2 = 1) (R_i + r = 1.5 exactly)
    rep = report(scene("[-1.5, 1.5]", 0.5), line_domains())
    assert rep["(5)"].details[1]["annulus_obstacles"] == 0.0
    assert rep["(5)"].margins[1] == 0.0 and rep["(5)"].holds, rep.table()
    assert rep["(14)"].holds
    rep = report(scene(f"[-1.5, {float(np.nextafter(1.5, 0.0))!r}]", 0.5), line_domains())
    assert rep["(5)"].details[1]["annulus_obstacles"] < 0 and not rep["(5)"].holds
    # N_1 (centre −2.25, ε 0.25) reaches the outer sphere of D_2 (d + ε = 0.75 + 0.25 = R_2)
    rep = report(scene(), line_domains({(0, "eps"): 0.25}))
    assert rep["(5)"].details[1]["previous_sphere_in_domain"] == 0.0
    assert not rep["(5)"].holds and 2 in rep["(5)"].failing_waypoints


def test_zero_clearance_margin_plans_pass_their_certificate():
    """``clearance_margin: 0`` builds domains tangent to the obstacles; they are certified."""
    from srhc_drake.planning.plan_selection import plan_scenario

    text = SCENE.format(obstacle="[-1.5, 0.9]", radius=0.5)
    sc = scenario_from_yaml(text.replace("spacing: 1.0}", "spacing: 1.0, clearance_margin: 0.0}"))
    assert sc.planner.clearance_margin == 0.0

    rep = analyze_plan(sc, plan_scenario(sc))
    assert rep["(14)"].margin == 0.0  # tangent somewhere
    assert rep.holds, rep.table()


def test_15_outer_part():
    # R_3 = 0.8 < d + ε_2 = 0.85: the previous ε-ball sticks out of B(x_3, R_3)
    rep = report(scene(), line_domains({(2, "R"): 0.8}))
    assert not rep["(15)"].holds and rep["(15)"].worst_waypoint == 3
    assert rep["(15)"].margin == pytest.approx(0.8 - 0.75 - 0.1)
    assert not rep["(16)"].holds and not rep["(5)"].holds
    assert rep["(14)"].holds


def test_15_inner_part():
    # ε_2 = 0.7: d − ε_1 − ε_2 = 0.75 − 0.1 − 0.7 < 0, the ε-balls overlap
    rep = report(scene(), line_domains({(1, "eps"): 0.7}))
    # waypoint 2 (inner part) and waypoint 3 (outer part: 1 − 0.75 − 0.7 < 0)
    assert not rep["(15)"].holds and rep["(15)"].failing_waypoints == [2, 3]
    assert rep["(15)"].details[1]["inner"] == pytest.approx(-0.05)
    assert rep["(15)"].details[2]["outer"] == pytest.approx(-0.45)
    assert not rep["(16)"].holds
    assert rep["(5)"].details[1]["spheres_disjoint"] == pytest.approx(-0.05)


def test_16_reads_the_sphere_not_the_ball():
    """x_2 inside the previous ε-ball: (15) fails, but the sphere N_1 lies in D_2 ((5), (16))."""
    doms = line_domains({(0, "eps"): 0.5, (1, "center"): [-2.0, 0.0], (1, "eps"): 0.1})
    rep = report(scene(), doms)
    # d = 0.25 < ε_1 = 0.5: distances from x_2 to N_1 fill [0.25, 0.75] ⊂ (0.1, 1)
    assert rep["(16)"].margins[1] == pytest.approx(min(0.25 - 0.1, 1.0 - 0.75))
    assert rep["(16)"].margins[1] > 0
    assert rep["(15)"].margins[1] == pytest.approx(0.25 - 0.5 - 0.1)
    assert not rep["(15)"].holds


def test_16_start_outside_the_first_domain():
    doms = line_domains({(0, "center"): [-2.0, 0.0], (0, "R"): 0.9})  # ‖x_0 − x_1‖ = 1 > 0.9
    rep = report(scene(), doms)
    assert not rep["(16)"].holds and rep["(16)"].worst_waypoint == 1


def test_spacing():
    rep = analyze_domains(scene(), line_domains(), k=2, spacing=0.7)
    assert not rep["spacing"].holds and rep["spacing"].margin == pytest.approx(0.7 - 0.75)


def test_segments():
    # a small obstacle across the segment [x_1, x_2]; the margin is the exact point–segment
    # distance minus the radius ((14) fails here as well: the segment lies in B(x_2, R_2))
    doms = [
        {"center": [-2.0, 0.0], "R": 1.05, "eps": 0.05},
        {"center": [-1.0, 0.0], "R": 1.05, "eps": 0.05},
        {"center": [0.0, 0.0], "R": 1.05, "eps": 0.2},
    ]
    rep = report(scene("[-1.5, 0.01]", 0.02), doms)
    assert not rep["segments"].holds and rep["segments"].worst_waypoint == 2
    assert rep["segments"].margin == pytest.approx(0.01 - 0.02)
    rep = report(scene("[-1.5, 0.2]", 0.02), doms)
    assert rep["segments"].margins[1] == pytest.approx(0.2 - 0.02)


def test_19_violated_with_witnesses():
    # waypoint 2 moved away from the goal: V on N_2 exceeds V on N_1
    doms = line_domains({(1, "center"): [-2.3, 0.6], (1, "R"): 1.5})
    sc = scene()
    rep = report(sc, doms)
    c19 = rep["(19)"]
    assert not c19.holds and 2 in c19.failing_waypoints
    det = c19.details[1]
    assert det["status"] == "violated" and det["margin_attained"] < 0
    # the witnesses are points of the spheres and reproduce the attained margin
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 2)
    y = np.array(det["max_V_N_i"]["point"])
    z = np.array(det["min_V_N_prev"]["point"])
    assert np.linalg.norm(y - [-2.3, 0.6]) == pytest.approx(0.1)
    assert np.linalg.norm(z - [-2.25, 0.0]) == pytest.approx(0.1)
    gam = 0.001 * np.linalg.norm([-2.25, 0.0])
    assert det["margin_attained"] == pytest.approx(-gam - (nav.value(y) - nav.value(z)), abs=1e-12)


def test_19_gamma_makes_it_fail():
    """A large γ slope turns a decrease of V into a violation of (19)."""
    rep = analyze_domains(scene(), line_domains(), k=2, gamma_slope=10.0)
    assert not rep["(19)"].holds
    assert all(d["status"] == "violated" for d in rep["(19)"].details)


@pytest.mark.parametrize("kind", ["max", "min"])
def test_sphere_extremum_2d_brackets_dense_samples(kind):
    sc = load_scenario("paper_fig2")
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 3)
    rng = np.random.default_rng(0)
    for _ in range(4):
        c = rng.uniform(-4, 2, 2)
        eps = rng.uniform(0.05, 0.3)
        if sc.clearance(c) < eps + 0.05:
            continue
        ex = sphere_extremum(nav, c, eps, kind, tau=1e-7)
        t = np.linspace(0, 2 * np.pi, 200_001)
        v = nav.value(c + eps * np.stack([np.cos(t), np.sin(t)], 1))
        dense = v.max() if kind == "max" else v.min()
        assert ex.proven
        assert np.linalg.norm(ex.point - c) == pytest.approx(eps)
        assert float(nav.value(ex.point[None])[0]) == pytest.approx(ex.found, abs=1e-15)
        if kind == "max":
            assert ex.found <= ex.bound and dense <= ex.bound
            assert ex.found >= dense - 1e-9
        else:
            assert ex.found >= ex.bound and dense >= ex.bound
            assert ex.found <= dense + 1e-9
        assert ex.gap <= 1e-7 + 1e-11


def test_sphere_extremum_3d_brackets_dense_samples():
    sc = load_scenario("sphere_world_3d")
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 3)
    c, eps = np.array([-1.0, 0.5, -1.5]), 0.25
    m = 200_000
    i = np.arange(m) + 0.5
    z = 1 - 2 * i / m
    r = np.sqrt(1 - z * z)
    t = np.pi * (1 + 5**0.5) * i
    v = nav.value(c + eps * np.stack([r * np.cos(t), r * np.sin(t), z], 1))
    for kind, dense in (("max", v.max()), ("min", v.min())):
        ex = sphere_extremum(nav, c, eps, kind, tau=1e-4)
        assert ex.proven
        if kind == "max":
            assert dense <= ex.bound and ex.found >= dense - 1e-8
        else:
            assert dense >= ex.bound and ex.found <= dense + 1e-8
        assert ex.gap <= 1e-4 + 1e-11


@pytest.mark.parametrize("n", [1, 2, 3])
def test_ball_extremum_brackets_dense_samples_of_the_closed_ball(n):
    """The certified extrema over a closed ball bracket dense uniform samples of the ball; around
    the goal the minimum over the ball is V(goal) = 0 while the one over its sphere is not."""
    name = {1: None, 2: "paper_fig2", 3: "sphere_world_3d"}[n]
    if n == 1:
        world = SphereWorld(np.zeros(1), np.zeros(1), 5.0, np.array([[2.0]]), np.array([0.5]))
        nav, c, eps, goal = NavigationFunction(world, 2), np.array([-1.0]), 0.4, np.zeros(1)
    else:
        sc = load_scenario(name)
        nav, goal = NavigationFunction(SphereWorld.from_scenario(sc), 3), sc.goal_array
        c, eps = (np.array([-1.0, 0.5, -1.5]), 0.25) if n == 3 else (np.array([2.0, 1.0]), 0.3)
    rng = np.random.default_rng(2)
    u = rng.standard_normal((200_000, n))
    u *= (rng.uniform(0, 1, (200_000, 1)) ** (1 / n)) / np.linalg.norm(u, axis=1, keepdims=True)
    tau = 1e-6 if n < 3 else 1e-4
    for center in (c, goal):
        v = nav.value(center + eps * u)
        for kind, dense in (("max", v.max()), ("min", v.min())):
            ex = ball_extremum(nav, center, eps, kind, tau=tau)
            assert ex.proven and np.linalg.norm(ex.point - center) <= eps * (1 + 1e-12)
            assert float(nav.value(ex.point[None])[0]) == pytest.approx(ex.found, abs=1e-15)
            # found is attained in the ball, bound is certified, and they are τ apart
            assert (dense <= ex.bound) if kind == "max" else (dense >= ex.bound)
            assert ex.gap <= tau + 1e-11
    lo_ball = ball_extremum(nav, goal, eps, "min", tau=tau)
    lo_sphere = sphere_extremum(nav, goal, eps, "min", tau=tau)
    assert lo_ball.bound <= 0.0 <= lo_ball.found <= tau + 1e-11 < 2 * tau < lo_sphere.bound


def _goal_ball_domains():
    """paper_fig2: a waypoint whose ε-ball holds the goal, then the goal domain."""
    sc = load_scenario("paper_fig2")
    g = sc.goal_array
    doms = [
        {"center": (g + [0.3, 0.0]).tolist(), "R": 0.9, "eps": 0.5},
        {"center": g.tolist(), "R": 1.0, "eps": 0.1},
    ]
    return sc, doms


def test_19s_fails_where_a_switch_sample_can_lie_next_to_the_goal():
    """(19) on the spheres holds but (19s) fails: the closed ε-ball of waypoint 1 holds the goal,
    so a sample that switches there can have V ≈ 0, below every V of the goal ball's sphere."""
    sc, doms = _goal_ball_domains()
    rep = analyze_domains(sc, doms, k=3, sampled=True)
    assert rep["(19)"].margins[1] >= 0 and rep["(19)"].proven[1]
    c = rep["(19s)"]
    assert not c.holds and c.failing_waypoints == [2]
    assert c.details[1]["status"] == "violated"
    on_ball = c.details[1]["min_V_ball_prev"]["found"]
    assert on_ball < 0.01 * rep["(19)"].details[1]["min_V_N_prev"]["bound"]
    # without sampled=True the certificate has no (19s)
    assert "(19s)" not in analyze_domains(sc, doms, k=3).conditions


def test_19s_holds_on_the_line_plan():
    rep = analyze_domains(scene(), line_domains(), k=2, sampled=True)
    assert rep["(19s)"].holds and all(rep["(19s)"].proven)
    # the ball's extrema are at least as wide as the sphere's
    assert min(rep["(19s)"].margins) <= min(rep["(19)"].margins) + 1e-3


def test_gradient_bound_covers_sampled_gradients():
    for name, k in (("cluttered_2d", 4), ("sphere_world_3d", 3)):
        sc = load_scenario(name)
        nav = NavigationFunction(SphereWorld.from_scenario(sc), k)
        rng = np.random.default_rng(1)
        n = sc.n
        c = rng.uniform(-7, 7, (400, n))
        h = rng.uniform(1e-3, 0.5, 400)
        L = navigation_gradient_bound(nav, c, h)
        fin = np.isfinite(L)
        # infinite exactly where the ball leaves the free space
        assert np.array_equal(fin, sc.clearance(c) > h)
        u = rng.standard_normal((400, 200, n))
        u *= (rng.uniform(0, 1, (400, 200, 1)) ** (1 / n)) / np.linalg.norm(
            u, axis=2, keepdims=True
        )
        X = c[:, None, :] + h[:, None, None] * u
        G = np.linalg.norm(nav.gradient(X.reshape(-1, n)), axis=1).reshape(400, 200).max(axis=1)
        assert np.all(G[fin] <= L[fin])


def test_bad_domains():
    with pytest.raises(InputError, match=r"domains\[1\]"):
        report(scene(), line_domains({(1, "eps"): 2.0}))
    with pytest.raises(InputError, match="domains"):
        report(scene(), [])
    with pytest.raises(InputError, match="kind"):
        sphere_extremum(None, [0.0, 0.0], 1.0, "mean")


@pytest.mark.parametrize("name", ["paper_fig2", "cluttered_2d", "sphere_world_3d", "wind_2d"])
def test_shipped_scenario_plans_hold(name):
    from srhc_drake.planning.plan_selection import plan_scenario

    sc = load_scenario(name)
    plan = plan_scenario(sc)
    rep = analyze_plan(sc, plan)
    assert rep.holds, rep.table()
    assert rep.n_waypoints == len(plan.domains)
    assert math.isfinite(rep["(19)"].margin) and rep["(19)"].margin >= 0
