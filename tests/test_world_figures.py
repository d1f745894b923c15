"""srhc_drake.viz.world_figures: the true shapes' outlines."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from srhc_drake.viz.world_figures import draw_world, shape_outline  # noqa: E402
from srhc_drake.world.clearance import World  # noqa: E402
from srhc_drake.world.shapes import (  # noqa: E402
    Ball,
    Box,
    BoxWorkspace,
    Capsule,
    Ellipsoid,
    HalfSpace,
    Polygon,
)


def _mixed():
    return World(
        [
            Ball([1.0, 1.0], 0.5),
            Box.planar([-1.0, 1.0], [1.0, 0.4], 0.3),
            Polygon([[0.0, -1.0], [1.0, -1.5], [0.5, -0.5]]),
            Capsule([-2.0, -1.0], [-1.0, -1.5], 0.2),
            Ellipsoid([2.0, -1.0], [0.6, 0.3], np.eye(2)),
            HalfSpace([0.0, 1.0], -2.5),
        ],
        BoxWorkspace([0.0, 0.0], [6.0, 6.0]),
    )


def test_outlines_lie_on_the_shapes_boundary():
    w = _mixed()
    view = (np.array([-3.0, -3.0]), np.array([3.0, 3.0]))
    for j, s in enumerate(w.obstacles[:5]):
        P = shape_outline(s, view, k=128)
        d = w.signed_distances(P)[:, j]
        # vertices of the curved outlines are on the boundary; a box/polygon's corners too
        assert np.max(np.abs(d)) < 1e-9, (type(s).__name__, np.max(np.abs(d)))
    H = shape_outline(w.obstacles[5], view)
    assert np.all(H[:, 1] <= -2.5 + 1e-12) and np.isclose(H[:, 1].min(), -3.0)


def test_draw_world_draws_every_shape():
    fig, ax = plt.subplots()
    draw_world(ax, _mixed())
    assert len(ax.collections) == 1 and len(ax.collections[0].get_paths()) == 6
    plt.close(fig)
