"""The batch engine's World path: collisions against the true shapes (engine.world_collision)."""

from __future__ import annotations

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain
from srhc_drake.engine.api import simulate_batch
from srhc_drake.world.clearance import World
from srhc_drake.world.shapes import Ball, BallWorkspace, Box, BoxWorkspace


def _wall_world(x_lo: float, x_hi: float) -> World:
    wall = Box.planar([0.5 * (x_lo + x_hi), 0.0], [x_hi - x_lo, 6.0])
    return World([wall], BoxWorkspace([0.0, 0.0], [10.0, 10.0]))


def test_path_forced_through_a_wall_collides():
    # one domain around the origin, start at x = 1.5 behind a wall at x in [0.5, 0.7]: every run
    # that reaches the goal ball crossed the wall
    doms = [Domain(np.zeros(2), 2.0, 0.1, is_goal=True)]
    res = simulate_batch(
        doms,
        [1.5, 0.0],
        n_paths=200,
        seed=3,
        s=0.3,
        t_max=50.0,
        world=_wall_world(0.5, 0.7),
        time_penalty=2.0,
    )
    goal = res.termination == 0
    assert goal.sum() > 150
    assert np.all(res.collided[goal])
    assert np.all(res.t_collision[goal] <= res.t_end[goal])
    assert np.all(res.min_clearance[goal] < 0)


def test_wall_out_of_reach_gives_no_collision():
    doms = [Domain(np.zeros(2), 2.0, 0.1, is_goal=True)]
    res = simulate_batch(
        doms,
        [1.5, 0.0],
        n_paths=200,
        seed=3,
        s=0.3,
        t_max=50.0,
        world=_wall_world(2.2, 2.4),
        time_penalty=2.0,
    )
    assert not res.collided.any()
    assert np.all(res.min_clearance > 0)


def test_a_thin_wall_between_grid_points_is_caught_by_the_bridge():
    # a wall of 1 mm: the grid points almost never land inside it, the bridge test still counts
    # every crossing (conservatively)
    doms = [Domain(np.zeros(2), 2.0, 0.1, is_goal=True)]
    res = simulate_batch(
        doms,
        [1.5, 0.0],
        n_paths=200,
        seed=4,
        s=0.3,
        t_max=50.0,
        world=_wall_world(0.6, 0.601),
        time_penalty=2.0,
    )
    goal = res.termination == 0
    assert goal.sum() > 150
    assert np.all(res.collided[goal])


def test_world_of_distant_balls_matches_the_ball_path_bit_for_bit():
    # with no collision draw (every chord skipped) the World path takes the ball path's random
    # numbers: the same runs
    doms = [Domain(np.array([1.0, 0.0]), 1.5, 0.1), Domain(np.array([2.0, 0.5]), 1.5, 0.1)]
    C = np.array([[1.0, 3.0], [4.5, 0.0]])
    r = np.array([0.5, 0.4])
    world = World([Ball(c, rr) for c, rr in zip(C, r)], BallWorkspace([0.0, 0.0], 10.0))
    kw = dict(n_paths=64, seed=5, s=0.2, t_max=30.0)
    a = simulate_batch(doms, [0.0, 0.0], obstacles=(C, r), workspace=([0.0, 0.0], 10.0), **kw)
    b = simulate_batch(doms, [0.0, 0.0], world=world, **kw)
    assert not b.collided.any()
    assert np.array_equal(a.termination, b.termination)
    assert np.array_equal(a.t_end, b.t_end)
    assert np.array_equal(a.seg_x_exit, b.seg_x_exit, equal_nan=True)
    assert np.allclose(a.min_clearance, b.min_clearance, rtol=0, atol=1e-12)
    assert a.t_collision is None and a.collided is None


def test_footprint_shrinks_the_clearance():
    doms = [Domain(np.zeros(2), 1.0, 0.1, is_goal=True)]
    world = _wall_world(2.2, 2.4)
    a = simulate_batch(doms, [0.5, 0.0], n_paths=16, seed=1, s=0.2, world=world)
    b = simulate_batch(doms, [0.5, 0.0], n_paths=16, seed=1, s=0.2, world=world, footprint=0.3)
    assert np.allclose(a.min_clearance - 0.3, b.min_clearance, atol=1e-12)
    with pytest.raises(InputError):
        simulate_batch(doms, [0.5, 0.0], n_paths=4, seed=1, s=0.2, world=world, footprint=-1.0)


def test_barn_world_certified_plan_has_no_collision():
    from srhc_drake.analysis.studies.barn_worlds import barn_world, corridor_plan
    from srhc_drake.world.barn import BARN_GOAL, BARN_START

    world = barn_world(0)
    doms, info = corridor_plan(world, BARN_START, BARN_GOAL)
    assert info["certified"], info
    res = simulate_batch(
        doms, BARN_START, n_paths=200, seed=0, s=0.1, t_max=100.0, world=world, time_penalty=50.0
    )
    assert np.all(res.termination == 0)
    assert not res.collided.any()
    assert np.all(res.min_clearance > 0)


def test_check_batch_counts_the_drawn_collisions():
    from srhc_drake.planning.verdicts import check_batch

    doms = [Domain(np.zeros(2), 2.0, 0.1, is_goal=True)]
    res = simulate_batch(
        doms,
        [1.5, 0.0],
        n_paths=50,
        seed=3,
        s=0.3,
        t_max=50.0,
        world=_wall_world(0.6, 0.601),
        time_penalty=2.0,
    )
    v = check_batch(res, goal=np.zeros(2), goal_tolerance=0.1)
    free = v.holds["collision_free"]
    assert not np.any(free[res.collided])


def test_check_run_of_a_collided_path_is_not_collision_free():
    from srhc_drake.planning.verdicts import check_run

    doms = [Domain(np.zeros(2), 2.0, 0.1, is_goal=True)]
    res = simulate_batch(
        doms,
        [1.5, 0.0],
        n_paths=20,
        seed=3,
        s=0.3,
        t_max=50.0,
        world=_wall_world(0.6, 0.601),
        time_penalty=2.0,
    )
    i = int(np.argmax(res.collided))
    assert res.collided[i]
    v = check_run(res.markov_string(i), goal=np.zeros(2), goal_tolerance=0.1)
    assert v.checks["collision_free"].holds is False
