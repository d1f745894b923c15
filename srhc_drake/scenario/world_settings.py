"""The ``world`` entry of a scenario: obstacles of any shape, scene files, occupancy maps, BARN.

A scenario's free space is either the ball world of its ``workspace`` and ``obstacles`` (balls;
the navigation function's worlds) or, when its ``world`` entry is given, the world that entry
describes (:class:`WorldSettings`):

* ``world: {obstacles: [ENTRIES], workspace: ENTRY}``: shapes of any type
  (:mod:`srhc_drake.world.spec`: ball, box, polygon, polytope, halfspace, capsule, ellipsoid,
  cylinder; overlapping or touching); a ball, box or polygon workspace (the free space inside);
* ``world: {file: PATH, planar_height: H}``: the static collision geometry of an SDFormat, URDF
  or Gazebo ``.world`` file read through Drake (:func:`srhc_drake.world.scene_files.load_scene`),
  for a 2-D scenario its horizontal section at height ``H``;
* ``world: {map: PATH.yaml}``: a ROS ``map_server`` occupancy map
  (:func:`srhc_drake.world.occupancy.load_occupancy_map`, wrapped as a
  :class:`srhc_drake.world.map_world.MapWorld`);
* ``world: {barn: N}``: the shipped BARN world ``N`` (:mod:`srhc_drake.world.barn`) at
  ``planar_height`` (default 0.1 m), with the workspace box ``x ∈ [−4.5, 0], y ∈ [0, 15]``
  unless one is given.

``pad: r`` (any of them, default 0): the world grown by a footprint of radius r, whose
clearance is exactly the world's less r (:class:`srhc_drake.world.padded.PaddedWorld`; what
:meth:`srhc_drake.scenario.model.Scenario.inflated` sets for a vehicle, docs/robots.md).

``file`` and ``barn`` may be combined with further ``obstacles`` and a ``workspace``; ``map``
stands alone. Relative paths are resolved against the scenario file's folder when the scenario
is loaded (:func:`resolve_paths`). In a world scenario the top-level ``obstacles`` must be empty;
its ``workspace`` ball is derived (:func:`bounding_ball`: the ball around the world's extent box),
for code that needs a bound of the world, and the free space is the world's alone.

:func:`scenario_world` returns the world (cached per entry) with the clearance interface of
:class:`srhc_drake.world.World` (``dim``, ``clearance``, ``error_bound_at``, ``extent``); for a
ball scenario, the same balls as a :class:`~srhc_drake.world.World`.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the field types.
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.world.spec import ObstacleSpec

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld
    from srhc_drake.world.padded import PaddedWorld

__all__ = [
    "BARN_WORKSPACE",
    "WorldSettings",
    "bounding_ball",
    "has_world",
    "resolve_paths",
    "scenario_world",
    "world_document",
    "world_pad",
]

#: the workspace box of a BARN scenario: the obstacle field's width, from y = 0 to beyond the goal
BARN_WORKSPACE = {"type": "box", "center": [-2.25, 7.5], "size": [4.5, 15.0]}


@dataclass
class WorldSettings:
    """A world of any shape (module docstring). Every field is optional; see
    docs/scenario_reference.md for units and meaning."""

    obstacles: list[ObstacleSpec] = field(default_factory=list)
    workspace: ObstacleSpec = field(default_factory=ObstacleSpec)
    file: str = ""
    planar_height: float = math.nan
    map: str = ""
    barn: int = -1
    #: r ≥ 0 [m]: the world grown by a footprint (obstacles ⊕ B̄(0, r), workspace shrunk by r),
    #: the world of a vehicle's reference point (srhc_drake.world.padded; Scenario.inflated)
    pad: float = 0.0


def has_world(scenario: "Scenario") -> bool:
    """True when the scenario's ``world`` entry is given (its free space is that world's)."""
    w = getattr(scenario, "world", None)
    if w is None:
        return False
    return bool(w.obstacles or w.workspace.type or w.file or w.map or w.barn >= 0)


def resolve_paths(world: WorldSettings, base: Path) -> None:
    """Make ``file`` and ``map`` absolute against ``base`` (the scenario file's folder)."""
    for name in ("file", "map"):
        v = getattr(world, name)
        if v and not Path(v).is_absolute():
            setattr(world, name, str((base / v).resolve()))


_CACHE: dict = {}


def _key(scenario) -> tuple:
    """The cache key of the world without its pad (a padded world wraps the cached base)."""
    doc = dataclasses.asdict(scenario.world)
    doc.pop("pad", None)
    return (int(scenario.n), repr(doc))


def world_pad(scenario: "Scenario") -> float:
    """The scenario's ``world.pad`` [m], checked: a finite radius ≥ 0."""
    r = float(getattr(scenario.world, "pad", 0.0))
    if not (math.isfinite(r) and r >= 0):
        raise InputError("world.pad", f"must be a finite radius >= 0 (m), got {r}")
    return r


def _build(w: WorldSettings, n: int):
    from srhc_drake.world.clearance import World
    from srhc_drake.world.spec import parse_obstacles, parse_workspace

    sources = [k for k in ("file", "map") if getattr(w, k)] + (["barn"] if w.barn >= 0 else [])
    if len(sources) > 1:
        raise InputError(f"world.{sources[1]}", f"give one of file, map, barn; not {sources}")
    if w.map:
        if w.obstacles or w.workspace.type:
            raise InputError("world.map", "an occupancy map stands alone (no obstacles/workspace)")
        if n != 2:
            raise InputError("world.map", f"an occupancy map is 2-D; the scenario has n = {n}")
        from srhc_drake.world.map_world import MapWorld
        from srhc_drake.world.occupancy import load_occupancy_map

        return MapWorld(load_occupancy_map(w.map))
    shapes = parse_obstacles(w.obstacles, "world.obstacles")
    ws_entry: ObstacleSpec | dict | None = w.workspace if w.workspace.type else None
    h = w.planar_height
    if not math.isnan(h) and not math.isfinite(h):
        raise InputError("world.planar_height", f"must be a finite height in metres, got {h}")
    if w.barn >= 0:
        if n != 2:
            raise InputError("world.barn", f"the BARN worlds are planned in 2-D; n = {n}")
        from srhc_drake.world.barn import load_barn_world

        scene = load_barn_world(int(w.barn), planar_height=0.1 if math.isnan(h) else h)
        shapes = list(scene.shapes) + shapes
        if ws_entry is None:
            ws_entry = BARN_WORKSPACE
    elif w.file:
        from srhc_drake.world.scene_files import load_scene

        if n == 2 and math.isnan(h):
            raise InputError(
                "world.planar_height", "a 2-D scenario over a scene file needs the section height"
            )
        if n == 3 and not math.isnan(h):
            raise InputError("world.planar_height", "is for 2-D scenarios (n = 2) only")
        scene = load_scene(w.file, planar_height=None if n == 3 else h)
        shapes = list(scene.shapes) + shapes
    elif not math.isnan(h):
        raise InputError("world.planar_height", "is for a scene file or a BARN world")
    ws = parse_workspace(ws_entry, "world.workspace") if ws_entry is not None else None
    for j, s in enumerate(shapes):
        if s.dim != n:
            raise InputError(f"world.obstacles[{j}]", f"is {s.dim}-D, the scenario has n = {n}")
    if ws is not None and ws.dim != n:
        raise InputError("world.workspace", f"is {ws.dim}-D, the scenario has n = {n}")
    if not shapes and ws is None:
        raise InputError("world", "has neither obstacles nor a workspace")
    world = World(shapes, ws, dim=n)
    lo, hi = world.extent()
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InputError("world.workspace", "the world is unbounded: give a workspace")
    return world


def scenario_world(scenario: "Scenario") -> "World | MapWorld":
    """The world of ``scenario`` (module docstring), cached per ``world`` entry (grown by
    ``world.pad`` when it is positive); for a ball
    scenario its balls and ball workspace as a :class:`srhc_drake.world.World`."""
    if not has_world(scenario):
        from srhc_drake.world.spec import world_from_scenario

        key = ("balls", repr(scenario.workspace), repr(scenario.obstacles), int(scenario.n))
        if key not in _CACHE:
            _CACHE[key] = world_from_scenario(scenario)
        return _CACHE[key]
    key = _key(scenario)
    if key not in _CACHE:
        if len(_CACHE) > 64:
            _CACHE.clear()
        _CACHE[key] = _build(scenario.world, int(scenario.n))
    r = world_pad(scenario)
    if r == 0.0:
        return _CACHE[key]
    pkey = key + (r,)
    if pkey not in _CACHE:
        from srhc_drake.world.padded import PaddedWorld

        _CACHE[pkey] = PaddedWorld(_CACHE[key], r)
    # the padded world has the clearance interface of the other two (typed as them: every
    # reader of a scenario's world takes World | MapWorld and reads only that interface)
    return cast("World | MapWorld", _CACHE[pkey])


def bounding_ball(world: "World | MapWorld | PaddedWorld") -> tuple[list[float], float]:
    """Centre and radius of the ball around the world's extent box."""
    lo, hi = world.extent()
    c = 0.5 * (np.asarray(lo) + np.asarray(hi))
    return c.tolist(), float(0.5 * np.linalg.norm(np.asarray(hi) - np.asarray(lo)))


def world_document(scenario: "Scenario") -> dict:
    """The scenario's ``world`` entry as plain data (the fields given)."""
    w = scenario.world
    doc: dict = {}
    if w.obstacles:
        doc["obstacles"] = [_spec_doc(o) for o in w.obstacles]
    if w.workspace.type:
        doc["workspace"] = _spec_doc(w.workspace)
    for name in ("file", "map"):
        if getattr(w, name):
            doc[name] = getattr(w, name)
    if w.barn >= 0:
        doc["barn"] = int(w.barn)
    if not math.isnan(w.planar_height):
        doc["planar_height"] = float(w.planar_height)
    if float(getattr(w, "pad", 0.0)) != 0.0:
        doc["pad"] = float(w.pad)
    return doc


def _spec_doc(o) -> dict:
    from srhc_drake.world.spec import as_mapping

    return dict(as_mapping(o, "world"))


def validate_world(scenario: "Scenario") -> None:
    """The checks of a world scenario (:meth:`Scenario.validate` calls it): the world builds,
    no top-level obstacles, start and goal in its free space; sets the derived workspace ball."""
    if scenario.obstacles:
        raise InputError(
            "obstacles", "a scenario with a world entry lists its obstacles under world.obstacles"
        )
    world = scenario_world(scenario)
    n = int(scenario.n)
    for name in ("start", "goal"):
        p = np.asarray(getattr(scenario, name), dtype=float)
        if p.shape != (n,) or not np.all(np.isfinite(p)):
            raise InputError(name, f"must have {n} finite numbers")
        c = float(np.asarray(world.clearance(p[None]))[0])
        if not c > 0:
            r = world_pad(scenario)
            grown = f"; the world is padded by world.pad = {r:.3g} m" if r else ""
            raise InputError(
                name,
                f"{p.tolist()} is not in the free space of the world (inside an obstacle, a wall "
                f"or outside the workspace: clearance {c:.3g}{grown})",
            )
    centre, radius = bounding_ball(world)
    scenario.workspace = dataclasses.replace(scenario.workspace, center=centre, radius=radius)
