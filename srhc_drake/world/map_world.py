"""An occupancy map as a world: the clearance interface of :class:`srhc_drake.world.World`.

:class:`MapWorld` wraps a :class:`srhc_drake.world.occupancy.OccupancyMap` so that the planner
and the certificate read it through the same four members as a world of shapes: ``dim`` (2),
``clearance(points)``, ``error_bound_at(points)`` and ``extent()``. The map's clearance
(:meth:`OccupancyMap.clearance`) never overstates the distance to the occupied, unknown or
outside cells, so its error bound, as a *lower* bound, is 0: ``clearance − error_bound_at`` is a
certified lower bound of the distance to the complement of the free space, as it is for a
:class:`~srhc_drake.world.World`. ``obstacles`` are the occupied and unknown cells as boxes (for
figures); the free space is the map's free cells.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from srhc_drake.world.occupancy import OccupancyMap

__all__ = ["MapWorld"]


class MapWorld:
    """The free cells of an occupancy map, with the map's never-overstating clearance."""

    dim = 2

    def __init__(self, occupancy: OccupancyMap):
        self.map = occupancy
        self.workspace = None
        self._boxes: tuple | None = None

    @property
    def obstacles(self) -> tuple:
        """The occupied and unknown cells, merged into row runs, as 2-D boxes."""
        if self._boxes is None:
            self._boxes = tuple(self.map.occupied_boxes())
        return self._boxes

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """The bounding box of the map's rectangle in the world frame."""
        w, h = self.map.extent
        corners = self.map.to_world(np.array([[0.0, 0.0], [w, 0.0], [0.0, h], [w, h]]))
        return corners.min(axis=0), corners.max(axis=0)

    def clearance(self, points: npt.ArrayLike) -> np.ndarray:
        """A lower bound of the distance to the occupied, unknown or outside cells (0 there)."""
        x = np.asarray(points, dtype=float)
        shape = x.shape[:-1]
        return self.map.clearance(x.reshape(-1, 2)).reshape(shape)

    def error_bound_at(self, points: npt.ArrayLike) -> np.ndarray:
        """0: :meth:`clearance` is already a lower bound (it never overstates)."""
        return np.zeros(np.asarray(points).shape[:-1])

    @property
    def error_bound(self) -> float:
        return 0.0

    def __repr__(self) -> str:
        rows, cols = self.map.shape
        return f"MapWorld({self.map.source!r}, {rows}x{cols} cells of {self.map.resolution:g} m)"
