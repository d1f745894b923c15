"""The random sphere worlds of srhc_drake/planning/random_worlds.py: the placement rules hold for a
crowded world (the vectorized gap test), and a seed gives the same world."""

from __future__ import annotations

import numpy as np

from srhc_drake.planning.random_worlds import random_scenario


def test_crowded_world_keeps_its_rules():
    sc = random_scenario(3, 2, 400, gap=0.1, radius_range=(0.1, 0.3))
    C, r = sc.obstacle_centers, sc.obstacle_radii
    assert len(r) == 400 and np.all((r >= 0.1) & (r <= 0.3))
    D = np.linalg.norm(C[:, None] - C[None], axis=2)
    need = r[:, None] + r[None] + 0.1
    np.fill_diagonal(D, np.inf)
    assert np.all(D >= need * (1 - 1e-12))
    rho0 = sc.workspace.radius
    assert np.all(np.linalg.norm(C - sc.workspace_center, axis=1) + r <= 0.9 * rho0 * (1 + 1e-12))
    assert np.all(np.linalg.norm(C - sc.start_array, axis=1) >= r + 1.0 - 1e-12)
    assert np.all(np.linalg.norm(C - sc.goal_array, axis=1) >= r + 1.5 - 1e-12)
    again = random_scenario(3, 2, 400, gap=0.1, radius_range=(0.1, 0.3))
    np.testing.assert_array_equal(again.obstacle_centers, C)
