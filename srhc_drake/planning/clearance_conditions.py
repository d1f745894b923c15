"""The ball conditions (5), (14)–(16) and the segments against a world of any shape.

:func:`srhc_drake.planning.certificate.ball_conditions` reads the conditions in closed form for
ball obstacles; :func:`clearance_conditions` reads them through a world's certified clearance
``ĉ(x) = clearance(x) − error_bound_at(x)`` (a lower bound of the distance from ``x`` to the
complement of the free space P, :mod:`srhc_drake.world.clearance`), for any world with that
interface (:class:`srhc_drake.world.World`, :class:`srhc_drake.world.map_world.MapWorld`). It
returns the same keys, so the certificate reports both alike.

* (14): ``B(x_i, R_i) ⊂ P`` holds when ``R_i ≤ d(x_i)``; proven by ``margin_i = ĉ(x_i) − R_i ≥ 0``
  (the ``obstacles14`` part; ``workspace`` is included in ĉ and reported as the same number).
* (5): the annulus parts: ``D_i ⊂ B(x_i, R_i) ⊂ P``, so (14)'s margin is a margin of
  ``D_i ∩ O = ∅, D_i ⊂ W`` (sufficient; an obstacle inside the hole ``B(x_i, ε_i)`` is not
  credited, unlike the closed form for balls); the sphere parts as in ``ball_conditions``.
* (15), (16): pure ball geometry, the same formulas.
* segments ``[x_{i−1}, x_i]``: the certified lower bound of its clearance
  (:func:`segment_clearance_bound`, samples at most ``seg_step``
  apart), which must be ``> 0``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld

__all__ = ["certified_clearance", "clearance_conditions", "segment_clearance_bound"]


def certified_clearance(world: World | MapWorld, points: npt.ArrayLike) -> np.ndarray:
    """``clearance(x) − error_bound_at(x)``: a lower bound of the distance from ``x`` to the
    complement of the free space (negative outside it)."""
    x = np.asarray(points, float)
    return np.asarray(world.clearance(x), float) - np.asarray(world.error_bound_at(x), float)


def segment_clearance_bound(
    world: World | MapWorld, a: np.ndarray, b: np.ndarray, step: float
) -> np.ndarray:
    """A lower bound of the least distance from the segments ``[a_k, b_k]`` to the complement of
    the free space: ``min_j ĉ(z_j) − s/2`` over points ``z_j`` a distance ``s ≤ step`` apart
    (ends included; every point of a segment is within ``s/2`` of one, ``d`` is 1-Lipschitz)."""
    A = np.atleast_2d(np.asarray(a, float))
    B = np.atleast_2d(np.asarray(b, float))
    A, B = np.broadcast_arrays(A, B)
    L = np.linalg.norm(B - A, axis=1)
    k = np.maximum(1, np.ceil(L / step).astype(np.int64))
    out = np.empty(len(A))
    for m in np.unique(k):
        sel = np.nonzero(k == m)[0]
        t = np.linspace(0.0, 1.0, int(m) + 1)
        Z = A[sel, None, :] + t[None, :, None] * (B[sel] - A[sel])[:, None, :]
        c = certified_clearance(world, Z.reshape(-1, A.shape[1])).reshape(len(sel), -1)
        out[sel] = c.min(axis=1) - 0.5 * L[sel] / m * (1 + 1e-12)
    return out


def clearance_conditions(
    C: np.ndarray,
    R: np.ndarray,
    E: np.ndarray,
    prev_c: np.ndarray,
    prev_e: np.ndarray,
    world: World | MapWorld,
    *,
    seg_step: float | None = None,
) -> dict:
    """The parts of the certificate for domains (centres C, radii R, ε E) after ``prev_c`` with
    ``prev_e`` in ``world`` (module docstring); the keys of ``ball_conditions``."""
    C, R, E = np.asarray(C, float), np.asarray(R, float), np.asarray(E, float)
    prev_c, prev_e = np.asarray(prev_c, float), np.asarray(prev_e, float)
    N = C.shape[0]
    c = certified_clearance(world, C)
    nearest = np.full(N, -1)
    if hasattr(world, "clearance_parts"):
        nearest = np.asarray(world.clearance_parts(C)[2])
    d = np.linalg.norm(C - prev_c, axis=1)
    m14 = c - R
    outer15 = R - d - prev_e
    inner15 = d - prev_e - E
    m15 = np.minimum(outer15, inner15)
    in_inner = np.abs(d - prev_e) - E
    in_outer = R - d - prev_e
    m16 = np.minimum(in_inner, in_outer)
    disjoint = np.maximum(d - prev_e - E, np.abs(prev_e - E) - d)
    m5 = np.minimum.reduce([m14, m16, disjoint])
    holds5 = (m14 >= 0) & (m16 > 0) & (disjoint > 0)
    if seg_step is None:
        seg_step = max(1e-3, 0.25 * float(np.min(R))) if N else 1.0
    mseg = segment_clearance_bound(world, prev_c, C, seg_step) if N else np.zeros(0)
    return {
        "(14)": m14,
        "(15)": m15,
        "(16)": m16,
        "(5)": m5,
        "holds5": holds5,
        "segments": mseg,
        "obstacles14": m14,
        "workspace": m14,
        "nearest_obstacle": nearest,
        "outer15": outer15,
        "inner15": inner15,
        "in_inner": in_inner,
        "in_outer": in_outer,
        "disjoint": disjoint,
        "annulus_obstacles": m14,
        "segment_obstacles": mseg,
        "segment_workspace": mseg,
    }
