"""Tests of the chance-constrained MILP baseline (issue 6) and of the segment/obstacle geometry.

The chance constraints are re-derived here without the module's code: the covariance from its
closed form (point robot Σ_t = t Δt σσᵀ; double integrator position Σ_t = σσᵀ (tΔt)³/3, the
variance of integrated Brownian motion), Φ⁻¹ from ``scipy.stats.norm.ppf``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import binomtest, norm

from srhc_drake.analysis.baselines.geometry import (
    as_disks,
    segment_intersects_obstacles,
    segment_obstacle_distances,
    segment_obstacle_hits,
)
from srhc_drake.analysis.baselines.milp import (
    CcMilpProblem,
    from_scenario,
    open_loop_collision_rate,
    solve_cc_milp,
)
from srhc_drake.core.errors import InputError, PlanningError

SIGMA = 0.1


def tiny_problem(**kw) -> CcMilpProblem:
    """One obstacle just above the straight line from start to goal; u_max forbids hopping it."""
    args = dict(
        start=[-1.0, 0.0],
        goal=[1.0, 0.0],
        obstacle_centers=[[0.0, 0.05]],
        obstacle_radii=[0.2],
        sigma=SIGMA * np.eye(2),
        workspace_center=[0.0, 0.0],
        workspace_radius=5.0,
        horizon=1.0,
        risk_bound=0.2,
        n_faces=6,
        u_max=2.5,
    )
    args.update(kw)
    return CcMilpProblem(**args)


@pytest.fixture(scope="module")
def point_plan():
    return solve_cc_milp(tiny_problem(), 5)


@pytest.fixture(scope="module")
def di_plan():
    return solve_cc_milp(tiny_problem(model="double_integrator", horizon=2.0, u_max=10.0), 5)


def check_chance_constraints(res, position_cov):
    """Each (t, o): some face a of the result's polygon has aᵀμ_t − b ≥ Φ⁻¹(1−δ) sqrt(aᵀ Σ_t a)."""
    prob = res.problem
    N = res.n_steps
    assert res.risk_allocation.shape == (N, len(prob.obstacle_radii))
    assert res.risk_allocation.sum() <= prob.risk_bound * (1 + 1e-9)
    assert np.all(res.risk_allocation > 0)
    a = res.face_normals
    assert np.allclose(np.linalg.norm(a, axis=1), 1.0)
    for o, (c, r) in enumerate(zip(prob.obstacle_centers, prob.obstacle_radii)):
        b = res.face_offsets[o]
        # the polygon contains the disk: every face at distance ≥ r from the centre
        assert np.all(b - a @ c >= r - 1e-12)
        # and is bounded: the normals positively span the plane (every angular gap below π)
        ang = np.sort(np.mod(np.arctan2(a[:, 1], a[:, 0]), 2 * np.pi))
        assert np.max(np.diff(np.append(ang, ang[0] + 2 * np.pi))) < np.pi
        for t in range(1, N + 1):
            cov = position_cov(t)
            need = norm.ppf(1 - res.risk_allocation[t - 1, o]) * np.sqrt(
                np.einsum("ji,ik,jk->j", a, cov, a)
            )
            have = a @ res.waypoints[t] - b
            assert np.any(have >= need - 1e-6), (t, o, have - need)


def test_point_robot_plan_satisfies_recomputed_chance_constraints(point_plan):
    res = point_plan
    prob = res.problem
    dt = prob.horizon / res.n_steps
    assert res.status == "optimal"
    assert math.isclose(res.dt, dt)
    check_chance_constraints(res, lambda t: t * dt * (SIGMA**2) * np.eye(2))
    # dynamics x_{t+1} = x_t + u_t Δt, start, terminal equality, input bound, L1 cost
    assert np.allclose(np.diff(res.waypoints, axis=0), res.inputs * dt, atol=1e-7)
    assert np.allclose(res.waypoints[0], prob.start)
    assert np.allclose(res.waypoints[-1], prob.goal, atol=1e-7)
    assert np.all(np.abs(res.inputs) <= prob.u_max + 1e-7)
    assert math.isclose(res.objective, dt * np.abs(res.inputs).sum(), rel_tol=1e-6, abs_tol=1e-7)
    # the constraints bite: the straight line is not allowed and some constraint is active
    assert segment_intersects_obstacles([prob.start, prob.goal], prob.obstacles)
    assert np.any(np.isclose(res.slack, norm.isf(res.risk_allocation), atol=1e-4))
    # reported margins are the tightening of the module docstring
    expect = (
        norm.ppf(1 - res.risk_allocation)[:, :, None]
        * np.sqrt(dt * np.arange(1, res.n_steps + 1))[:, None, None]
        * SIGMA
    )
    assert np.allclose(res.margins, expect)


def test_double_integrator_plan(di_plan):
    res = di_plan
    prob = res.problem
    dt = prob.horizon / res.n_steps
    check_chance_constraints(res, lambda t: (SIGMA**2) * (t * dt) ** 3 / 3 * np.eye(2))
    p, v = res.states[:, :2], res.states[:, 2:]
    assert np.allclose(p[1:], p[:-1] + v[:-1] * dt + 0.5 * dt**2 * res.inputs, atol=1e-7)
    assert np.allclose(v[1:], v[:-1] + dt * res.inputs, atol=1e-7)
    assert np.allclose(v[0], 0) and np.allclose(v[-1], 0, atol=1e-7)
    assert np.allclose(p[-1], prob.goal, atol=1e-7)
    assert np.all(np.abs(res.inputs) <= prob.u_max + 1e-7)
    stats = open_loop_collision_rate(res, n_runs=200, seed=3, substeps=5)
    assert stats.n_runs == 200 and stats.collisions == round(stats.collision_rate * 200)
    # a waypoint-time position inside an obstacle is a point of the path: counted as a collision
    assert stats.collision_rate >= stats.waypoint_collision_rate
    # each face frequency against its exact value Φ(−slack/std), within 3 SE (+ one run)
    p = stats.predicted
    assert np.all(np.abs(stats.face_violation - p) <= 3 * np.sqrt(p * (1 - p) / 200) + 1 / 200)


def test_iterative_risk_allocation_keeps_budget_and_does_not_raise_cost():
    prob = tiny_problem(model="double_integrator", horizon=2.0, u_max=10.0)
    uni = solve_cc_milp(prob, 5)
    ira = solve_cc_milp(prob, 5, risk_allocation="iterative", ira_iterations=4)
    assert len(ira.solve_history) >= 2
    assert math.isclose(ira.risk_allocation.sum(), prob.risk_bound, rel_tol=1e-9)
    assert ira.objective <= uni.objective * (1 + 1e-6)
    objs = [h["objective"] for h in ira.solve_history]
    assert all(b <= a * (1 + 1e-6) for a, b in zip(objs, objs[1:]))
    dt = prob.horizon / 5
    check_chance_constraints(ira, lambda t: (SIGMA**2) * (t * dt) ** 3 / 3 * np.eye(2))


def test_box_terminal_constraint():
    res = solve_cc_milp(tiny_problem(goal_tolerance=0.1), 5)
    assert np.all(np.abs(res.waypoints[-1] - res.problem.goal) <= 0.1 + 1e-7)


def test_infeasible_raises_planning_error():
    # noise so large that the goal, 0.75 from the obstacle's faces, cannot meet the margin
    with pytest.raises(PlanningError):
        solve_cc_milp(tiny_problem(sigma=2.0 * np.eye(2), u_max=None), 3)


def test_bad_arguments():
    with pytest.raises(InputError):
        tiny_problem(model="unicycle")
    with pytest.raises(InputError):
        tiny_problem(risk_bound=1.5)
    with pytest.raises(InputError):
        tiny_problem(start=[0.0, 0.1])  # inside the obstacle
    with pytest.raises(InputError):
        solve_cc_milp(tiny_problem(), 0)


def test_open_loop_monte_carlo_consistent_with_chance_bound(point_plan):
    res = point_plan
    n = 4000
    stats = open_loop_collision_rate(res, n_runs=n, seed=1, substeps=10)
    again = open_loop_collision_rate(res, n_runs=n, seed=1, substeps=10)
    assert stats.collision_rate == again.collision_rate  # fixed seed, reproducible
    # per (t, o): frequency of a_{j*}ᵀ p_t ≤ b_{j*} is Binomial(n, Φ(−slack)); exact binomial test,
    # Bonferroni over the cells at level 1e-3
    cells = stats.predicted.size
    assert np.max(stats.predicted) > 0.01  # some constraint is active, so the test has teeth
    for p_hat, p in zip(stats.face_violation.ravel(), stats.predicted.ravel()):
        k = int(round(p_hat * n))
        assert binomtest(k, n, p).pvalue > 1e-3 / cells, (p_hat, p)
    # joint bound on the waypoints: P(some p_t in an obstacle) ≤ Δ (one-sided, 4 standard errors)
    d = res.problem.risk_bound
    assert stats.waypoint_collision_rate <= d + 4 * math.sqrt(d * (1 - d) / n)
    # the continuous path contains the waypoints, so it collides at least as often
    assert stats.collision_rate >= stats.waypoint_collision_rate


def test_paper_fig2_from_scenario_eight_waypoints():
    from srhc_drake.scenario import load_scenario

    scen = load_scenario("paper_fig2")
    prob = from_scenario(scen)
    assert np.allclose(prob.sigma, np.eye(2)) and prob.obstacle_centers.shape == (2, 2)
    res = solve_cc_milp(prob, 8, time_limit=30)
    dt = prob.horizon / 8
    check_chance_constraints(res, lambda t: t * dt * np.eye(2))
    # against a dense sampling of the straight segments (decisive: the margin is not ~0)
    W = np.asarray(res.waypoints)
    s_ = np.linspace(0.0, 1.0, 4001)[:, None]
    pts = np.concatenate([W[i] + s_ * (W[i + 1] - W[i]) for i in range(len(W) - 1)])
    gap = np.min(
        np.linalg.norm(pts[:, None] - prob.obstacle_centers[None], axis=2) - prob.obstacle_radii
    )
    assert abs(gap) > 1e-3
    assert res.segments_intersect == bool(gap <= 0)
    assert set(res.summary()) >= {"solve_seconds", "status", "segments_intersect", "objective"}


# ----------------------------------------------------------------------------------- geometry
UNIT = [((0.0, 0.0), 1.0)]


@pytest.mark.parametrize(
    ("p", "q", "expected"),
    [
        ((-2.0, 1.0), (2.0, 1.0), True),  # tangent: touches the closed disk at (0, 1)
        ((-2.0, 1.0 + 1e-9), (2.0, 1.0 + 1e-9), False),  # just above the tangent
        ((-2.0, 0.0), (2.0, 0.0), True),  # straight through the centre, both ends outside
        ((-2.0, 0.5), (2.0, 0.5), True),  # through a chord
        ((0.1, 0.1), (0.2, -0.3), True),  # both endpoints inside
        ((0.0, 0.0), (5.0, 5.0), True),  # one endpoint inside
        ((1.0, 0.0), (3.0, 0.0), True),  # endpoint on the circle
        ((2.0, 2.0), (3.0, -1.0), False),  # miss
        (
            (1.5, 0.0),
            (3.0, 0.0),
            False,
        ),  # the line passes through the disk, the segment stops short
        ((2.0, 0.0), (2.0, 0.0), False),  # degenerate segment outside
        ((0.5, 0.0), (0.5, 0.0), True),  # degenerate segment inside
    ],
)
def test_segment_cases(p, q, expected):
    assert segment_intersects_obstacles([p, q], UNIT) is expected


def test_segment_distances_and_hits_multi():
    w = np.array([[-3.0, 0.0], [3.0, 0.0], [3.0, 3.0]])
    obs = [((0.0, 0.5), 0.4), ((0.0, 0.5), 0.6), ((4.0, 1.5), 1.0)]
    d = segment_obstacle_distances(w, obs)
    assert d.shape == (2, 3)
    assert np.allclose(d[0], [0.5, 0.5, math.hypot(1.0, 1.5)])
    assert np.allclose(d[1], [math.hypot(3.0, 0.0), 3.0, 1.0])
    hits = segment_obstacle_hits(w, obs)
    assert hits.tolist() == [[False, True, False], [False, False, True]]
    assert segment_intersects_obstacles(w, obs)
    assert not segment_intersects_obstacles(w, obs[:1])


def test_geometry_inputs():
    c, r = as_disks([[0.0, 0.0, 0.0]], [1.0])  # arrays, 3-D
    assert c.shape == (1, 3) and r.tolist() == [1.0]
    assert segment_intersects_obstacles([[-2, 0, 0.99], [2, 0, 0.99]], c, r)
    assert not segment_intersects_obstacles([[-2, 0, 1.01], [2, 0, 1.01]], c, r)
    assert not segment_intersects_obstacles([[0.0, 2.0], [1.0, 2.0]], [])
    with pytest.raises(InputError):
        segment_intersects_obstacles([[0.0, 0.0], [1.0, 1.0]], [((0, 0, 0), 1.0)])
    with pytest.raises(InputError):
        segment_intersects_obstacles([[0.0, 0.0]], [((0, 0), -1.0)])


@pytest.mark.parametrize("model", ["point", "double_integrator"])
def test_simulator_terminal_moments(model, point_plan, di_plan):
    """The open-loop simulator's p_N has mean μ_N and covariance σ²·(T or T³/3)·I (closed form)."""
    res = point_plan if model == "point" else di_plan
    T = res.problem.horizon
    var = SIGMA**2 * (T if model == "point" else T**3 / 3)
    n = 4000
    stats = open_loop_collision_rate(res, n_runs=n, seed=7, substeps=4)
    se_mean = math.sqrt(var / n)
    assert np.all(np.abs(stats.final_mean - res.waypoints[-1]) <= 4 * se_mean)
    se_var = var * math.sqrt(2 / (n - 1))
    assert np.all(np.abs(np.diag(stats.final_cov) - var) <= 4 * se_var)
    assert abs(stats.final_cov[0, 1]) <= 4 * var / math.sqrt(n - 1)
