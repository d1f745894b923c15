"""A world grown by a footprint: the free space of a point that stands for a body of radius r.

For a closed obstacle set O and r ≥ 0 the Minkowski sum O ⊕ B̄(0, r) = {x : d(x, O) ≤ r}, and
for x outside it d(x, O ⊕ B̄(0, r)) = d(x, O) − r (the nearest point of O lies on a segment from x
whose first r-stretch from O is inside the sum; e.g. Clarke, *Optimization and Nonsmooth
Analysis*, or any text on distance functions of closed sets). The same holds for the complement
of the workspace, whose free space shrinks to {x ∈ W : d(x, ∂W) ≥ r}. So the signed distance to
the complement of the padded free space is exactly

    c_r(x) = c(x) − r,

c = :meth:`srhc_drake.world.World.clearance`, positive in the padded free space (inside it the
value keeps its sign: negative wherever the ball B(x, r) meets an obstacle or leaves W). A body
contained in B(p, r) is therefore in the free space of the world whenever c_r(p) ≥ 0, which is
how a vehicle's reference point plans (docs/robots.md §1: the unicycle's ℓ + r_b, the quadrotor's
footprint).

:class:`PaddedWorld` wraps a :class:`~srhc_drake.world.World` or a
:class:`~srhc_drake.world.map_world.MapWorld` with that clearance and the same members
(``dim``, ``clearance``, ``clearance_parts``, ``signed_distances``, ``error_bound_at``,
``error_bound``, ``extent``); ``obstacles``, ``workspace`` and ``map`` are the base's (the true
shapes, for drawing), ``base`` and ``pad`` say what it wraps. Subtracting the exact constant r
adds one rounding of |c| + r, which the error bound covers with the term 2u(‖x‖ + 2L + r)
(L the largest |coordinate| of the base's extent box, so |c(x)| ≤ ‖x‖ + 2L), added to the
base's. The batch engine's collision verdict reads the base's
arrays with the footprint r added (:mod:`srhc_drake.engine.world_collision`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld

__all__ = ["PaddedWorld", "padded"]

_U = 2.0**-53


class PaddedWorld:
    """``base`` with every obstacle grown and the workspace shrunk by ``pad`` (module docstring)."""

    base: World | MapWorld
    pad: float

    def __init__(self, base: World | MapWorld | PaddedWorld, pad: float):
        pad = float(pad)
        if not (math.isfinite(pad) and pad >= 0):
            raise InputError("world.pad", f"must be a finite radius >= 0 (m), got {pad}")
        inner: Any = base
        if isinstance(base, PaddedWorld):  # pads add: (O ⊕ B_a) ⊕ B_b = O ⊕ B_{a+b}
            inner = base.base
            pad += float(base.pad)
        self.base = inner
        self.pad = pad
        self.dim = int(inner.dim)
        lo, hi = inner.extent()
        self._L = float(np.max(np.maximum(np.abs(np.asarray(lo)), np.abs(np.asarray(hi)))))

    # the base's drawing members (the true shapes)
    @property
    def obstacles(self) -> Any:
        return self.base.obstacles

    @property
    def workspace(self) -> Any:
        return self.base.workspace

    @property
    def map(self) -> Any:
        """The occupancy map of a padded map world (AttributeError for a world of shapes)."""
        m = getattr(self.base, "map", None)
        if m is None:
            raise AttributeError("map")
        return m

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """The base's box (the padded free space lies inside it)."""
        return self.base.extent()

    def clearance(self, points: npt.ArrayLike, **kw: Any) -> np.ndarray:
        """c(x) − pad: the signed distance to the complement of the padded free space."""
        return np.asarray(self.base.clearance(points, **kw), float) - self.pad

    def clearance_parts(
        self, points: npt.ArrayLike, **kw: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The base's ``(gap_O − pad, gap_W − pad, nearest)`` (a map world: InputError)."""
        parts = getattr(self.base, "clearance_parts", None)
        if parts is None:
            raise InputError("world", "an occupancy map has no obstacle/workspace parts")
        go, gw, i = parts(points, **kw)
        return np.asarray(go) - self.pad, np.asarray(gw) - self.pad, i

    def signed_distances(self, points: npt.ArrayLike) -> np.ndarray:
        """(..., m): the signed distance to each grown obstacle, φ_j − pad."""
        sd = getattr(self.base, "signed_distances", None)
        if sd is None:
            raise InputError("world", "an occupancy map has no per-obstacle distances")
        return np.asarray(sd(points), float) - self.pad

    def error_bound_at(self, points: npt.ArrayLike) -> np.ndarray:
        """The base's bound plus 2u(‖x‖ + 2L + pad), L the largest |coordinate| of the extent
        box (module docstring: |c(x)| ≤ ‖x‖ + 2L); for an unbounded base 2u(|c(x)| + pad)."""
        x = np.asarray(points, dtype=float)
        e = np.asarray(self.base.error_bound_at(x), float)
        if math.isfinite(self._L):
            return e + 2.0 * _U * (np.linalg.norm(x, axis=-1) + 2.0 * self._L + self.pad)
        c = np.abs(np.asarray(self.base.clearance(x), float))
        return e + 2.0 * _U * (c + self.pad)

    @property
    def error_bound(self) -> float:
        """:meth:`error_bound_at` at the extent box's farthest corner (inf when unbounded)."""
        lo, hi = self.extent()
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            return math.inf
        corner = np.maximum(np.abs(np.asarray(lo)), np.abs(np.asarray(hi)))
        return float(self.error_bound_at(corner))

    def __repr__(self) -> str:
        return f"PaddedWorld({self.base!r}, pad={self.pad:g})"


def padded(world: World | MapWorld | PaddedWorld, pad: float) -> World | MapWorld | PaddedWorld:
    """``world`` itself for ``pad == 0``, else :class:`PaddedWorld` (pads add up)."""
    if float(pad) == 0.0:
        return world
    return PaddedWorld(world, pad)
