"""Exact segment / ball geometry for checking piecewise-linear paths against circular obstacles.

The obstacles of a scenario are closed balls ``B̄(c, r) = {p : ‖p − c‖ ≤ r}`` (paper Section II: O is
closed). A straight segment ``S = {p + s (q − p) : s ∈ [0, 1]}`` meets the ball iff the distance from
the centre to the segment is at most the radius,

    dist(c, S) = ‖p + s* (q − p) − c‖,   s* = clip( (c − p)·(q − p) / ‖q − p‖², 0, 1 ),

    S ∩ B̄(c, r) ≠ ∅  ⇔  dist(c, S) ≤ r.

So a segment that only touches the circle (tangent, or an endpoint on the circle) intersects the
closed obstacle, a segment with an endpoint inside intersects it, and a degenerate segment (p = q)
is the point p. Everything is vectorized with numpy broadcasting and works in any dimension n.

Used by the chance-constrained MILP baseline (:mod:`srhc_drake.analysis.baselines.milp`) for the question the
paper asks of the path of its reference [6] ("that path intersected with obstacles", Section V.A),
and by its open-loop Monte Carlo to check the continuous path between simulation sub-steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import segment_distance

__all__ = [
    "as_disks",
    "segment_point_distance",
    "segment_obstacle_distances",
    "segment_obstacle_hits",
    "segment_intersects_obstacles",
]


def as_disks(obstacles: Any, radii: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Obstacles as ``(centers (k, n), radii (k,))`` arrays.

    ``obstacles`` is a sequence of objects with ``.center`` and ``.radius`` (the scenario's
    ``Ball``), a sequence of ``(center, radius)`` pairs, or, when ``radii`` is given, the array of
    centres itself.
    """
    if radii is not None:
        centers = np.atleast_2d(np.asarray(obstacles, dtype=float))
        r = np.atleast_1d(np.asarray(radii, dtype=float))
    else:
        items = list(obstacles) if isinstance(obstacles, Sequence | np.ndarray) else None
        if items is None:
            raise InputError("obstacles", "must be a sequence of balls or (center, radius) pairs")
        if not items:
            return np.zeros((0, 0)), np.zeros(0)
        if all(hasattr(o, "center") and hasattr(o, "radius") for o in items):
            centers = np.asarray([o.center for o in items], dtype=float)
            r = np.asarray([o.radius for o in items], dtype=float)
        else:
            try:
                centers = np.asarray([o[0] for o in items], dtype=float)
                r = np.asarray([o[1] for o in items], dtype=float)
            except (TypeError, IndexError, ValueError) as exc:
                raise InputError(
                    "obstacles", "must be a sequence of balls or (center, radius) pairs"
                ) from exc
    if centers.ndim != 2 or r.shape != (centers.shape[0],):
        raise InputError("obstacles", f"centers {centers.shape} and radii {r.shape} do not match")
    if np.any(~np.isfinite(centers)) or np.any(~np.isfinite(r)) or np.any(r < 0):
        raise InputError("obstacles", "centers must be finite and radii non-negative")
    return centers, r


def segment_point_distance(p: np.ndarray, q: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from point(s) ``c`` to the segment(s) ``[p, q]``, broadcast over leading axes.

    ``p``, ``q``, ``c`` have shape ``(..., n)`` (broadcastable); the result has the broadcast
    shape without the last axis. Formula in the module docstring
    (:func:`srhc_drake.core.geometry.segment_distance`).
    """
    return segment_distance(p, q, c)


def _waypoints(waypoints: Any) -> np.ndarray:
    w = np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[0] < 1:
        raise InputError("waypoints", f"must be an (N, n) array, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise InputError("waypoints", "must be finite")
    return w


def segment_obstacle_distances(waypoints: Any, obstacles: Any, radii: Any = None) -> np.ndarray:
    """``D[i, j]`` = distance from obstacle centre j to the segment [w_i, w_{i+1}], (N−1, k).

    A single waypoint (N = 1) is treated as one degenerate segment, giving a (1, k) array.
    """
    w = _waypoints(waypoints)
    centers, _ = as_disks(obstacles, radii)
    if centers.size and centers.shape[1] != w.shape[1]:
        raise InputError("obstacles", f"dimension {centers.shape[1]} != waypoints {w.shape[1]}")
    p = w[:-1] if w.shape[0] > 1 else w
    q = w[1:] if w.shape[0] > 1 else w
    if centers.size == 0:
        return np.zeros((p.shape[0], 0))
    return segment_point_distance(p[:, None, :], q[:, None, :], centers[None, :, :])


def segment_obstacle_hits(waypoints: Any, obstacles: Any, radii: Any = None) -> np.ndarray:
    """Boolean (N−1, k): segment i meets closed obstacle j, i.e. ``dist(c_j, S_i) ≤ r_j``."""
    d = segment_obstacle_distances(waypoints, obstacles, radii)
    _, r = as_disks(obstacles, radii)
    return d <= r[None, :]


def segment_intersects_obstacles(waypoints: Any, obstacles: Any, radii: Any = None) -> bool:
    """True iff some straight segment between consecutive waypoints meets some closed obstacle.

    ``waypoints`` is an (N, n) array; ``obstacles`` as in :func:`as_disks`. Exact geometry: see the
    module docstring (touching counts as intersecting, the obstacles being closed).
    """
    return bool(np.any(segment_obstacle_hits(waypoints, obstacles, radii)))
