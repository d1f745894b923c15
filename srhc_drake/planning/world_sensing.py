"""Sensing in a :class:`~srhc_drake.world.World` of any shapes (issue 23 item 6).

The sensing model of :mod:`srhc_drake.planning.sensing` with shapes for balls: the robot knows
the workspace and the goal; a sensed ball ``S = B(p, r)`` (``r = ρ`` at the start, ``ρ − ε_i``
at a switch on the reached ε-sphere, the part every point of that sphere senses) makes known
every shape that has a point within it, i.e. whose signed distance from p is below r:

    shape j known  ⇔  φ_j(p) ≤ r + ε_c      (φ_j the world's signed distance, ε_c its error bound;
                                             ``≤`` and the allowance know slightly more).

The domain rule is the same: ``R_i + ρ_f ≤ min(c_K(x_i), max_S (r_S − ‖x_i − p_S‖)) − margin``
(c_K the certified clearance of the known world, ρ_f the footprint radius), so ``B(x_i, R_i + ρ_f)``
lies in one sensed ball, every shape meeting that ball is known and kept out by c_K: the domain
with the footprint meets no shape, known or not (docs/sensing.md, Proposition 1, whose proof only
uses that a shape meeting a sensed ball is known).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from srhc_drake.world.clearance import World

__all__ = ["WorldSensing"]


class WorldSensing:
    """What is known of a World: the sensed balls and the shapes that meet them."""

    def __init__(self, truth: World, radius: float) -> None:
        if not (np.isfinite(radius) and radius > 0):
            raise InputError("sensing.radius", f"must be positive, got {radius}")
        self.truth = truth
        self.radius = float(radius)
        self.centers = np.zeros((0, truth.dim))
        self.radii = np.zeros(0)
        self.known = np.zeros(len(truth.obstacles), bool)
        self.version = 0
        self._known_world: World | None = None

    def sense(self, p: npt.ArrayLike, eps: float = 0.0) -> np.ndarray:
        """Add the sensed ball ``B(p, ρ − eps)``; the indices of the shapes that became known."""
        p = np.asarray(p, float).reshape(self.truth.dim)
        r = self.radius - float(eps)
        if not r > 0:
            return np.zeros(0, int)
        self.centers = np.vstack([self.centers, p[None, :]])
        self.radii = np.append(self.radii, r)
        d = self.truth.signed_distances(p[None, :])[0]
        new = (d <= r + float(self.truth.error_bound_at(p))) & ~self.known
        if new.any():
            self.known |= new
            self.version += 1
            self._known_world = None
        return np.nonzero(new)[0]

    def reach(self, X: npt.ArrayLike) -> np.ndarray:
        """``max_S (r_S − ‖x − p_S‖)``: the largest R with ``B(x, R)`` inside one sensed ball."""
        X = np.asarray(X, float)
        shape = X.shape[:-1]
        Y = X.reshape(-1, self.truth.dim)
        if self.radii.size == 0:
            return np.full(shape, -np.inf)
        out = np.full(Y.shape[0], -np.inf)
        for c, r in zip(self.centers, self.radii):  # sensed balls one at a time (memory)
            out = np.maximum(out, r - np.linalg.norm(Y - c, axis=1))
        return out.reshape(shape)

    def known_world(self) -> World:
        """The :class:`~srhc_drake.world.World` of the known shapes and the workspace."""
        if self._known_world is None:
            from srhc_drake.world.clearance import World

            shapes = tuple(s for s, k in zip(self.truth.obstacles, self.known) if k)
            self._known_world = World(shapes, self.truth.workspace, dim=self.truth.dim)
        return self._known_world
