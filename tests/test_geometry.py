"""Tests of srhc_drake.core.geometry: the point–segment distance, the ball clearance, the Domain record."""

import math

import numpy as np
import pytest

from srhc_drake.core.geometry import (
    Domain,
    boundary_gaps,
    clearance,
    point_segment_distance,
    radius_rtol,
    segment_distance,
)


def test_point_segment_distance_is_the_distance_to_the_nearest_point():
    """Against a dense sampling of the segment (the minimum over 20001 points is at most
    |q − p| / 40000 above the true distance, and never below it)."""
    rng = np.random.default_rng(0)
    P, Q, C = rng.normal(size=(3, 200, 3))
    Q[:5] = P[:5]  # degenerate segments: the distance to the point p
    s = np.linspace(0.0, 1.0, 20001)
    for p, q, c in zip(P, Q, C):
        pts = p + s[:, None] * (q - p)
        dense = np.min(np.linalg.norm(pts - c, axis=1))
        got = point_segment_distance(p, q, c)
        assert got <= dense * (1 + radius_rtol(3)) + 1e-15
        assert dense - got <= np.linalg.norm(q - p) / 40000 + 1e-15
    vec = segment_distance(P[:, None], Q[:, None], C[None, :4])
    assert vec.shape == (200, 4)
    assert vec[7, 2] == point_segment_distance(P[7], Q[7], C[2])


def test_clearance_of_the_ball_world():
    """min(R_W − ‖x − c_W‖, min_j ‖x − c_j‖ − r_j), at hand-computed points."""
    oc, orad = np.array([[2.0, 0.0], [0.0, 3.0]]), np.array([0.5, 1.0])
    x = np.array([[0.0, 0.0], [2.0, 0.0], [4.5, 0.0]])
    got = clearance(x, oc, orad, [0.0, 0.0], 5.0)
    assert got == pytest.approx([1.5, -0.5, 0.5])
    assert clearance(x[0], oc, orad) == pytest.approx(1.5)  # no workspace term
    assert math.isinf(clearance(x[0], np.zeros((0, 2)), np.zeros(0)))


def test_boundary_gaps_apart_at_hand_computed_points():
    """gap_O = min_j ‖x − c_j‖ − r_j and gap_W = R_W − ‖x − c_W‖ apart; their minimum is the
    clearance; no obstacle: gap_O = inf."""
    oc, orad = np.array([[2.0, 0.0], [0.0, 3.0]]), np.array([0.5, 1.0])
    x = np.array([[0.0, 0.0], [2.0, 0.0], [4.5, 0.0]])
    go, gw = boundary_gaps(x, oc, orad, [0.0, 0.0], 5.0)
    assert go == pytest.approx([1.5, -0.5, 2.0]) and gw == pytest.approx([5.0, 3.0, 0.5])
    assert np.minimum(go, gw) == pytest.approx(clearance(x, oc, orad, [0.0, 0.0], 5.0))
    go, gw = boundary_gaps(x[2], np.zeros((0, 2)), np.zeros(0), [0.0, 0.0], 5.0)
    assert go.shape == () and math.isinf(go) and gw == pytest.approx(0.5)


def test_domain_record_index_and_goal_flag():
    a = Domain([1.0, 2.0], 1.5, 0.2)
    assert a.index == -1 and not a.is_goal
    b = Domain([1.0, 2.0], 1.5, 0.2, index=3, is_goal=True)
    assert a != b and b == Domain(np.array([1.0, 2.0]), 1.5, 0.2, index=3, is_goal=True)
    with pytest.raises(ValueError):
        b.center[0] = 0.0
