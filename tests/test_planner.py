"""Randomized receding-horizon path planner: reaches the goal, collision-free, φ decreasing."""

from __future__ import annotations

import numpy as np
import pytest

from srhc_drake.core.errors import PlanningError
from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
from srhc_drake.planning.planner import PathPlanner
from srhc_drake.scenario import load_scenario


def _planner(name, k, seed=0, **kw):
    sc = load_scenario(name)
    nav = NavigationFunction(SphereWorld.from_scenario(sc), k)
    p = sc.planner
    opts = dict(
        drift_matrix=sc.drift_matrix(),
        drift_offset=sc.drift_offset(),
        samples=p.samples,
        horizon_time=p.horizon_time,
        dt=p.dt,
        spacing=p.spacing,
        clearance_margin=p.clearance_margin,
    )
    opts.update(kw)
    return sc, PathPlanner(nav, sc.start_array, np.random.default_rng(seed), **opts)


def _dense_segment_clearance(sc, P, per=50):
    t = np.linspace(0, 1, per)[None, :, None]
    pts = (P[:-1, None, :] + t * (P[1:, None, :] - P[:-1, None, :])).reshape(-1, sc.n)
    return sc.clearance(pts).min()


@pytest.mark.parametrize(
    "name,k", [("paper_fig2", 3), ("cluttered_2d", 60), ("wind_2d", 4), ("sphere_world_3d", 5)]
)
def test_path_reaches_goal_collision_free_and_phi_decreases(name, k):
    sc, pp = _planner(name, k)
    P = pp.run()
    assert np.array_equal(P[0], sc.start_array)
    assert np.array_equal(P[-1], sc.goal_array)
    assert _dense_segment_clearance(sc, P) >= sc.planner.clearance_margin
    assert np.all(np.diff(pp.log_phi) < 0)
    step = np.linalg.norm(np.diff(P, axis=0), axis=1)
    assert step.max() <= 2 * (pp.speed + np.linalg.norm(sc.drift_offset())) * pp.dt


def test_deterministic_given_seed_and_random_otherwise():
    _, a = _planner("paper_fig2", 3, seed=4)
    _, b = _planner("paper_fig2", 3, seed=4)
    _, c = _planner("paper_fig2", 3, seed=5)
    Pa, Pb, Pc = a.run(), b.run(), c.run()
    assert np.array_equal(Pa, Pb)
    assert Pa.shape != Pc.shape or not np.array_equal(Pa, Pc)


def test_chunked_extension_equals_one_run():
    _, a = _planner("cluttered_2d", 60, seed=1)
    _, b = _planner("cluttered_2d", 60, seed=1)
    Pa = a.run()
    for s in np.arange(0.3, 40, 0.37):
        b.extend_to(s)
    assert np.array_equal(Pa, b.points)


def test_gradient_fallback_keeps_phi_decreasing():
    """With one sample per step most iterations fall back to the gradient flow."""
    sc, pp = _planner("paper_fig2", 3, samples=1)
    pp.run()
    assert pp.fallbacks > 0
    assert np.all(np.diff(pp.log_phi) < 0)
    assert np.array_equal(pp.points[-1], sc.goal_array)


def test_linear_drift_rollout_follows_dynamics():
    """The candidate rollouts integrate x' = A x + c + u: with A ≠ 0 the plan still reaches the goal."""
    sc, pp = _planner(
        "paper_fig2", 3, drift_matrix=np.array([[0.0, -0.2], [0.2, 0.0]]), drift_offset=None
    )
    P = pp.run()
    assert np.array_equal(P[-1], sc.goal_array)
    assert _dense_segment_clearance(sc, P) >= sc.planner.clearance_margin


def test_start_outside_free_space_raises():
    sc = load_scenario("paper_fig2")
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 3)
    with pytest.raises(PlanningError):
        PathPlanner(nav, sc.obstacle_centers[0], np.random.default_rng(0))
