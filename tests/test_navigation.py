"""Navigation function: analytic gradient, log-space accuracy, choice of k (no spurious minimum)."""

from __future__ import annotations

import numpy as np
import pytest

from srhc_drake.planning.navigation import (
    NavigationFunction,
    SphereWorld,
    beta_scale_for,
    choose_k,
    find_saddles,
    find_spurious_minima,
    navigation_for_scenario,
)
from srhc_drake.scenario import load_scenario


def _world(name):
    return SphereWorld.from_scenario(load_scenario(name))


def _free_points(world, count, seed=0, min_clear=0.02):
    rng = np.random.default_rng(seed)
    n = world.n
    x = world.workspace_center + world.workspace_radius * rng.uniform(-1, 1, (4 * count, n))
    x = x[world.clearance(x) > min_clear]
    return x[:count]


def _grid_local_minima(nav, m):
    """Strict discrete local minima of log φ on an m×m grid (8 neighbours), away from the goal."""
    w = nav.world
    c, r = w.workspace_center, w.workspace_radius
    xs = np.linspace(c[0] - r, c[0] + r, m)
    ys = np.linspace(c[1] - r, c[1] + r, m)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    P = np.stack([X.ravel(), Y.ravel()], axis=1)
    free = w.clearance(P) > 0
    V = np.where(free, nav.log_value(P), np.inf).reshape(m, m)
    core = V[1:-1, 1:-1]
    mask = np.isfinite(core)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx or dy:
                mask &= core < V[1 + dx : m - 1 + dx, 1 + dy : m - 1 + dy]
    idx = np.argwhere(mask) + 1
    pts = np.array([[xs[i], ys[j]] for i, j in idx]).reshape(-1, 2)
    h = 2 * r / (m - 1)
    return pts[np.linalg.norm(pts - w.goal, axis=1) > 2 * h]


@pytest.mark.parametrize("name,k", [("paper_fig2", 2), ("cluttered_2d", 6), ("cluttered_2d", 60)])
def test_gradient_matches_finite_differences(name, k):
    world = _world(name)
    nav = NavigationFunction(world, k)
    x = _free_points(world, 400, seed=k)
    phi, g = nav.value_and_gradient(x)
    lp, gl = nav.log_value_and_gradient(x)
    h = 1e-6
    fd = np.empty_like(x)
    fdl = np.empty_like(x)
    for i in range(world.n):
        e = np.zeros(world.n)
        e[i] = h
        fd[:, i] = (nav.value(x + e) - nav.value(x - e)) / (2 * h)
        fdl[:, i] = (nav.log_value(x + e) - nav.log_value(x - e)) / (2 * h)
    # central differences of O(1) values with h = 1e-6: round-off ~1e-10, truncation ~h^2
    assert np.all(np.abs(fd - g) <= 1e-5 * np.linalg.norm(g, axis=1)[:, None] + 1e-8)
    assert np.all(np.abs(fdl - gl) <= 1e-5 * np.linalg.norm(gl, axis=1)[:, None] + 1e-8)
    assert np.allclose(np.exp(lp), phi, rtol=1e-12, atol=0)


def test_gradient_3d_and_goal_and_outside():
    world = _world("sphere_world_3d")
    nav = NavigationFunction(world, 4)
    x = _free_points(world, 200, seed=3)
    _, g = nav.value_and_gradient(x)
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        fd = (nav.value(x + e) - nav.value(x - e)) / (2 * h)
        assert np.max(np.abs(fd - g[:, i])) < 1e-5 * np.max(np.abs(g))
    phi0, g0 = nav.value_and_gradient(world.goal)
    assert phi0 == 0.0 and np.all(g0 == 0.0)
    inside_obstacle = world.obstacle_centers[0]
    assert nav.value(inside_obstacle) == 1.0
    assert np.all(nav.gradient(inside_obstacle) == 0.0)


def test_log_space_accurate_where_phi_is_one():
    """For large k, 1 − φ ≈ cβ/(kγ^k) is far below machine epsilon; log φ must still resolve it."""
    world = _world("paper_fig2")
    k = 40
    nav = NavigationFunction(world, k, beta_scale=1.0)
    x = np.array([[6.0, 5.0], [-7.0, 1.0], [2.0, -8.0]])
    gam = np.sum((x - world.goal) ** 2, axis=1)
    b0 = world.workspace_radius**2 - np.sum((x - world.workspace_center) ** 2, axis=1)
    bj = np.prod(
        np.sum((x[:, None, :] - world.obstacle_centers) ** 2, axis=2) - world.obstacle_radii**2,
        axis=1,
    )
    beta = b0 * bj
    # log φ = −(1/k) log(1 + β/γ^k) = −(1/k) log1p(β/γ^k) exactly
    expected = -np.log1p(beta / gam**k) / k
    got = nav.log_value(x)
    assert np.all(expected < 0) and np.all(expected > -1e-20)  # invisible in φ itself
    assert np.allclose(got, expected, rtol=1e-10, atol=0)
    lp, gl = nav.log_value_and_gradient(x)
    assert np.all(np.isfinite(gl)) and np.all(np.linalg.norm(gl, axis=1) > 0)


def test_beta_scale_keeps_critical_points_and_direction():
    world = _world("cluttered_2d")
    a = NavigationFunction(world, 5, beta_scale=1.0)
    b = NavigationFunction(world, 5, beta_scale=1e-7)
    x = _free_points(world, 300, seed=5)
    ga = a.gradient(x)
    gb = b.gradient(x)
    cos = np.sum(ga * gb, axis=1) / (np.linalg.norm(ga, axis=1) * np.linalg.norm(gb, axis=1))
    assert np.all(cos > 1 - 1e-10)
    c = beta_scale_for(world, 5, world.reference)
    nav = NavigationFunction(world, 5, beta_scale=c)
    assert nav.value(world.reference) == pytest.approx(2 ** (-1 / 5), rel=1e-12)


def test_spurious_minima_detected_for_small_k_and_absent_for_chosen_k():
    """The grid detector finds the spurious minima of k = 1 in the cluttered world (so the test can
    fail), and neither the grid nor the search finds any for the k chosen by choose_k."""
    world = _world("cluttered_2d")
    small = NavigationFunction(world, 1)
    assert len(_grid_local_minima(small, 301)) > 0
    assert find_spurious_minima(small)["minima"]
    k, ev = choose_k(world)
    assert k > 1
    assert ev["tried"][0]["k"] == 1 and ev["tried"][0]["minima"]
    assert not ev["tried"][-1]["minima"] and ev["tried"][-1]["k"] == k
    nav = NavigationFunction(world, k)
    assert len(_grid_local_minima(nav, 801)) == 0


@pytest.mark.parametrize("name", ["paper_fig2", "wind_2d"])
def test_scenario_navigation_has_no_spurious_minimum_on_fine_grid(name):
    sc = load_scenario(name)
    nav, ev = navigation_for_scenario(sc)
    assert ev["beta_scale"] == nav.beta_scale
    assert len(_grid_local_minima(nav, 801)) == 0


def test_saddles_one_per_obstacle_paper_fig2():
    """Morse theory on a disc with M holes: #saddles = M for a navigation function."""
    world = _world("paper_fig2")
    k, _ = choose_k(world)
    saddles = find_saddles(NavigationFunction(world, k))
    assert len(saddles) == world.obstacle_radii.size


def test_goal_dominance_bounds_the_descent_towards_the_goal():
    """Where k > κ(x) the direction to the goal strictly decreases φ: ⟨∇log φ, x − x_d⟩ > 0, and
    the inequality ⟨∇log φ, x − x_d⟩ ≥ 2 (1 − w)(1 − κ/k) of the module docstring holds."""
    from srhc_drake.planning.navigation import goal_dominance
    from srhc_drake.planning.random_worlds import random_scenario

    sc = random_scenario(4, 2, 12)
    world = SphereWorld.from_scenario(sc)
    rng = np.random.default_rng(0)
    X = rng.uniform(-9.5, 9.5, (4000, 2))
    X = X[world.clearance(X) > 0.05]
    kap = goal_dominance(world, X)
    assert np.all(np.isfinite(kap)) and np.all(kap >= 0)
    assert np.isinf(goal_dominance(world, world.obstacle_centers[:1]))[0]
    for k in (3.0, 20.0):
        nav = NavigationFunction(world, k, beta_scale=1.0)
        _, g = nav.log_value_and_gradient(X)
        inner = np.sum(g * (X - world.goal), axis=1)
        sel = kap < k
        assert sel.sum() > 50
        assert np.all(inner[sel] > 0)
        # the bound with 1 − w = β/(γ^k + β) computed independently
        gam = np.sum((X - world.goal) ** 2, axis=1)
        logb = np.log(world.workspace_radius**2 - np.sum(X**2, axis=1)) + np.sum(
            np.log(
                np.sum((X[:, None] - world.obstacle_centers) ** 2, axis=2) - world.obstacle_radii**2
            ),
            axis=1,
        )
        omw = 1.0 / (1.0 + np.exp(k * np.log(gam) - logb))
        lower = 2 * omw * (1 - kap / k)
        assert np.all(inner[sel] >= lower[sel] * (1 - 1e-9) - 1e-300)
