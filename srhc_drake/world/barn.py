"""The 30 shipped worlds of the BARN benchmark (Benchmark Autonomous Robot Navigation).

The worlds are Gazebo SDFormat 1.6 files of ``Daffan/the-barn-challenge``
(``jackal_helper/worlds/BARN/``, MIT licence), shipped unchanged but xz-compressed under
``srhc_drake/scenario/data/barn/`` with their reference paths (see the README there). They are
read through Drake by :func:`srhc_drake.world.scene_files.load_scene`, which removes the
``<state>`` section Drake rejects and replaces the ground ``<plane>`` that crashed Drake (a
half-space as a dynamic geometry, Drake issue #19263; see that module).

The task, as the challenge's ``run.py`` defines it: start ``(-2, 3)`` heading ``+y``, goal
``(-2, 13)``; a reference path ``path_N.npy`` is an ``(m, 2)`` integer array of grid cells
``(x, y)``, in metres ``X = 0.15 x - 0.075 - 4.5``, ``Y = 0.15 y + 5.075``; the optimal time is
``OT = L / (2 m/s)`` with ``L`` the length of the polyline start -> cells -> goal.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from srhc_drake.world.scene_files import Scene

__all__ = [
    "BARN_DIR",
    "BARN_GOAL",
    "BARN_START",
    "BARN_WORLD_IDS",
    "barn_reference_path",
    "barn_world_path",
    "load_barn_world",
]

#: the folder of the shipped BARN data (worlds/world_N.world.xz, path_files/path_N.npy)
BARN_DIR = Path(__file__).resolve().parent.parent / "scenario" / "data" / "barn"
#: start and goal of every BARN run (metres, world frame)
BARN_START = np.array([-2.0, 3.0])
BARN_GOAL = np.array([-2.0, 13.0])
#: radius of every BARN obstacle (``unit_cylinder``) and the spacing of their grid (metres)
BARN_CYLINDER_RADIUS = 0.075
BARN_CELL = 0.15


def _ids() -> tuple[int, ...]:
    names = sorted(BARN_DIR.glob("worlds/world_*.world.xz"))
    return tuple(sorted(int(p.name.split("_")[1].split(".")[0]) for p in names))


#: the ids N of the shipped worlds world_N
BARN_WORLD_IDS: tuple[int, ...] = _ids()


def barn_world_path(n: int) -> Path:
    """The shipped file of BARN world ``n`` (``world_n.world.xz``)."""
    if n not in BARN_WORLD_IDS:
        raise InputError("barn_world", f"no shipped BARN world {n!r}; shipped: {BARN_WORLD_IDS}")
    return BARN_DIR / "worlds" / f"world_{n}.world.xz"


def load_barn_world(n: int, *, planar_height: float | None = 0.1, isolated: bool = False) -> Scene:
    """The obstacles of BARN world ``n`` (a :class:`~srhc_drake.world.scene_files.Scene`).

    By default the section at ``z = 0.1`` m (a ground robot): one ``Ball`` (a disc) of radius 0.075 per
    ``unit_cylinder`` model; the ground plane (``z <= 0``) does not meet that plane and is listed
    in ``Scene.skipped``. ``planar_height=None`` gives the 3-D cylinders and the ground half-space.
    """
    from srhc_drake.world.scene_files import load_scene

    return load_scene(barn_world_path(n), planar_height=planar_height, isolated=isolated)


def barn_reference_path(n: int) -> np.ndarray:
    """The challenge's reference polyline of world ``n``: start, the path cells, goal, in metres.

    ``(m + 2, 2)``; cells map by ``X = 0.15 x - 0.075 - 4.5``, ``Y = 0.15 y + 5.075`` (the
    challenge's ``path_coord_to_gazebo_coord``).
    """
    barn_world_path(n)
    cells = np.load(BARN_DIR / "path_files" / f"path_{n}.npy").astype(float)
    xy = np.column_stack([BARN_CELL * cells[:, 0] - 0.075 - 4.5, BARN_CELL * cells[:, 1] + 5.075])
    return np.vstack([BARN_START, xy, BARN_GOAL])
