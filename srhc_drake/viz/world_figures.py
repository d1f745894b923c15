"""Drawing the true shapes of a 2-D :class:`~srhc_drake.world.World` (or an occupancy map).

:func:`draw_world` adds to a matplotlib ``Axes``: balls (discs) as circles, boxes as their
rotated rectangles, polygons, capsules as their stadium outlines, ellipses, half-planes clipped
to the view box (the polygon view ∩ {ν·x ≤ β}, Sutherland–Hodgman clipping of the view
rectangle by one plane), the workspace's outline, and for a map world (an object with ``map``,
an :class:`~srhc_drake.world.occupancy.OccupancyMap`) the map itself as an image: free white,
occupied black, unknown grey, placed by its origin (x, y, yaw).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld
    from srhc_drake.world.shapes import Shape

__all__ = ["draw_world", "shape_outline", "world_view"]


def world_view(world: World | MapWorld, pad: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """The view box (lo, hi) of a world: its extent, padded by ``pad`` of its span."""
    lo, hi = (np.asarray(v, float) for v in world.extent())
    span = hi - lo
    return lo - pad * span, hi + pad * span


def _clip_halfplane(poly: np.ndarray, nu: np.ndarray, beta: float) -> np.ndarray:
    out = []
    m = poly.shape[0]
    for i in range(m):
        p, q = poly[i], poly[(i + 1) % m]
        fp, fq = nu @ p - beta, nu @ q - beta
        if fp <= 0:
            out.append(p)
        if (fp < 0) != (fq < 0) and fp != fq:
            out.append(p + (q - p) * (fp / (fp - fq)))
    return np.array(out) if out else np.zeros((0, 2))


def shape_outline(
    shape: Shape, view: tuple[np.ndarray, np.ndarray] | None = None, k: int = 64
) -> np.ndarray:
    """The outline of a 2-D shape as an (m, 2) polygon (a half-plane clipped to ``view``)."""
    from srhc_drake.world.shapes import Ball, Box, Capsule, Ellipsoid, HalfSpace, Polygon, Polytope

    t = np.linspace(0.0, 2.0 * math.pi, k, endpoint=False)
    ring = np.column_stack([np.cos(t), np.sin(t)])
    if isinstance(shape, Ball):
        return shape.center + shape.radius * ring
    if isinstance(shape, Box):
        h = 0.5 * np.asarray(shape.size, float)
        q = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * h
        return shape.center + q @ np.asarray(shape.rotation, float).T
    if isinstance(shape, Polytope):
        return shape.polygon.vertices
    if isinstance(shape, Polygon):
        return shape.vertices
    if isinstance(shape, Capsule):
        a, b = np.asarray(shape.a, float), np.asarray(shape.b, float)
        d = b - a
        ang = math.atan2(d[1], d[0]) if np.any(d) else 0.0
        t1 = np.linspace(ang - math.pi / 2, ang + math.pi / 2, k // 2)
        t2 = t1 + math.pi
        arc_b = b + shape.radius * np.column_stack([np.cos(t1), np.sin(t1)])
        arc_a = a + shape.radius * np.column_stack([np.cos(t2), np.sin(t2)])
        return np.vstack([arc_b, arc_a])
    if isinstance(shape, Ellipsoid):
        return shape.center + (ring * shape.radii) @ np.asarray(shape.rotation, float).T
    if isinstance(shape, HalfSpace):
        if view is None:
            raise ValueError("a half-plane needs a view box")
        lo, hi = view
        rect = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        return _clip_halfplane(rect, np.asarray(shape.normal, float), float(shape.offset))
    raise TypeError(f"cannot draw {type(shape).__name__}")


def draw_world(
    ax: Axes,
    world: World | MapWorld,
    *,
    view: tuple[np.ndarray, np.ndarray] | None = None,
    color: str = "0.3",
    workspace: bool = True,
    **kw: Any,
) -> Axes:
    """Draw the world's true shapes on a 2-D ``ax`` (module docstring); returns ``ax``."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Polygon as MPolygon

    if getattr(world, "dim", 2) != 2:
        raise ValueError("draw_world draws 2-D worlds")
    view = world_view(world) if view is None else view
    occ = getattr(world, "map", None)
    if occ is not None:
        img = np.where(occ.state == 0, 1.0, np.where(occ.state == 1, 0.0, 0.6))
        rows, cols = occ.state.shape
        x0, y0, yaw = occ.origin
        r = occ.resolution
        from matplotlib.transforms import Affine2D

        tr = Affine2D().rotate(yaw).translate(x0, y0) + ax.transData
        ax.imshow(
            img,
            origin="lower",
            cmap="gray",
            vmin=0,
            vmax=1,
            extent=(0, cols * r, 0, rows * r),
            transform=tr,
            interpolation="nearest",
            zorder=0,
        )
    else:
        patches = [MPolygon(shape_outline(s, view), closed=True) for s in world.obstacles]
        patches = [p for p in patches if len(p.get_xy()) > 2]
        ax.add_collection(PatchCollection(patches, color=color, lw=0, **kw))
    ws = getattr(world, "workspace", None)
    if workspace and ws is not None:
        P = shape_outline(ws.as_shape(), view)
        ax.add_patch(MPolygon(P, closed=True, fill=False, lw=0.8, color="k"))
    ax.set_xlim(view[0][0], view[1][0])
    ax.set_ylim(view[0][1], view[1][1])
    ax.set_aspect("equal")
    return ax
