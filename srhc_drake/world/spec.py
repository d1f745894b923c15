"""Scene entries as written in a scenario or scene file -> :mod:`srhc_drake.world.shapes` records.

An obstacle entry is a mapping with a ``type`` and the fields of that type (:data:`SHAPE_FIELDS`),
for example::

    obstacles:
      - {type: ball, center: [1.0, 2.0], radius: 0.3}
      - {type: box, center: [3.0, 0.0], size: [1.0, 0.5], yaw: 0.3}
      - {type: box, center: [0, 0, 1], size: [1, 1, 2], roll: 0.1, pitch: 0.0, yaw: 0.3}
      - {type: polygon, vertices: [[0, 0], [1, 0], [0.5, 1]]}
      - {type: polytope, A: [[1, 0, 0], [-1, 0, 0], ...], b: [1, 1, ...]}
      - {type: halfspace, normal: [0, 1], offset: -5}     # the obstacle is normal·x <= offset
      - {type: capsule, a: [0, 0], b: [1, 0], radius: 0.2}
      - {type: ellipsoid, center: [0, 0], radii: [1.0, 0.5], yaw: 0.2}
      - {type: cylinder, center: [0, 0, 0], radius: 0.3, length: 2.0, rotation: [[...], ...]}

and a workspace entry one of ``{type: ball, center, radius}``, ``{type: box, center, size, yaw |
roll, pitch, yaw | rotation}``, ``{type: polygon, vertices}`` (the free space is inside).
Orientation: ``rotation`` (an n × n matrix), or in 2-D ``yaw`` (radians, counter-clockwise), in
3-D ``roll``/``pitch``/``yaw`` (R = R_z(yaw) R_y(pitch) R_x(roll)); not both. A cylinder's axis
is the third column of its rotation. Lengths in metres, angles in radians.

Every error is an :class:`~srhc_drake.core.errors.InputError` naming the entry's field in full, e.g.
``world.obstacles[3].size: every entry must be positive, got [1.0, 0.0]``. Entries may be plain
mappings (``yaml.safe_load``) or :class:`ObstacleSpec` records (Drake's typed YAML loader, where a
field left at its default — an empty list, 0 for a length — counts as not given).
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the field types.
import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:  # the numba World is imported when a world is built
    from srhc_drake.world.clearance import World

from srhc_drake.world.shapes import (
    Ball,
    BallWorkspace,
    Box,
    BoxWorkspace,
    Capsule,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    Polygon,
    PolygonWorkspace,
    Polytope,
    Shape,
    Workspace,
    rotation_2d,
    rotation_rpy,
)

__all__ = [
    "as_mapping",
    "ObstacleSpec",
    "SHAPE_FIELDS",
    "WORKSPACE_FIELDS",
    "parse_obstacle",
    "parse_obstacles",
    "parse_workspace",
    "parse_world",
    "world_from_scenario",
]

_ORIENT = ("rotation", "roll", "pitch", "yaw")

#: type -> (required fields, optional fields) of an obstacle entry
SHAPE_FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "ball": (("center", "radius"), ()),
    "box": (("center", "size"), _ORIENT),
    "polygon": (("vertices",), ()),
    "polytope": (("A", "b"), ()),
    "halfspace": (("normal",), ("offset",)),
    "capsule": (("a", "b", "radius"), ()),
    "ellipsoid": (("center", "radii"), _ORIENT),
    "cylinder": (("center", "radius", "length"), _ORIENT),
}

#: type -> (required fields, optional fields) of a workspace entry
WORKSPACE_FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "ball": (("center", "radius"), ()),
    "box": (("center", "size"), _ORIENT),
    "polygon": (("vertices",), ()),
}


@dataclass
class ObstacleSpec:
    """One obstacle or workspace entry for Drake's typed YAML loader: ``type`` and the union of
    the fields of every type (:data:`SHAPE_FIELDS`); ``b`` is a capsule's second end point or a
    polytope's right-hand side."""

    type: str = ""
    center: list[float] = field(default_factory=list)
    radius: float = 0.0
    size: list[float] = field(default_factory=list)
    radii: list[float] = field(default_factory=list)
    length: float = 0.0
    rotation: list[list[float]] = field(default_factory=list)
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    vertices: list[list[float]] = field(default_factory=list)
    A: list[list[float]] = field(default_factory=list)
    b: list[float] = field(default_factory=list)
    a: list[float] = field(default_factory=list)
    normal: list[float] = field(default_factory=list)
    offset: float = 0.0


def as_mapping(entry: Any, fld: str) -> dict:
    """The mapping of a scene entry: an :class:`ObstacleSpec`'s given fields, or the entry itself
    when it is a mapping (InputError naming ``fld`` otherwise)."""
    if isinstance(entry, ObstacleSpec):
        given = {}
        for f in dataclasses.fields(entry):
            v = getattr(entry, f.name)
            if (isinstance(v, list) and not v) or (
                f.name in ("radius", "length", "roll", "pitch", "yaw", "offset") and v == 0.0
            ):
                continue
            given[f.name] = v
        return given
    if not isinstance(entry, Mapping):
        raise InputError(fld, f"must be a mapping with a type, got {type(entry).__name__}")
    return dict(entry)


def _check_keys(d: dict, fld: str, table: dict, what: str) -> str:
    kind = d.get("type")
    if not isinstance(kind, str) or kind.lower() not in table:
        raise InputError(f"{fld}.type", f"must be one of {', '.join(table)}, got {kind!r}")
    kind = kind.lower()
    required, optional = table[kind]
    for key in d:
        if key != "type" and key not in required and key not in optional:
            allowed = ", ".join(required + optional)
            raise InputError(f"{fld}.{key}", f"is not a field of a {what} {kind} ({allowed})")
    for key in required:
        if key not in d:
            raise InputError(f"{fld}.{key}", f"is required for a {what} {kind}")
    return kind


def _rotation(d: dict, fld: str, n: int) -> np.ndarray | None:
    """The rotation of the entry: ``rotation`` or the angles, None when neither is given."""
    angles = [k for k in ("roll", "pitch", "yaw") if k in d]
    if "rotation" in d and angles:
        raise InputError(f"{fld}.rotation", f"give rotation or {'/'.join(angles)}, not both")
    if "rotation" in d:
        return d["rotation"]
    if not angles:
        return None
    vals = {}
    for k in angles:
        try:
            vals[k] = float(d[k])
        except (TypeError, ValueError):
            raise InputError(f"{fld}.{k}", f"must be a number of radians, got {d[k]!r}") from None
        if not math.isfinite(vals[k]):
            raise InputError(f"{fld}.{k}", f"must be finite, got {d[k]!r}")
    if n == 2:
        if set(angles) - {"yaw"}:
            bad = sorted(set(angles) - {"yaw"})[0]
            raise InputError(f"{fld}.{bad}", "a 2-D shape turns by yaw only")
        return rotation_2d(vals["yaw"])
    return rotation_rpy(vals.get("roll", 0.0), vals.get("pitch", 0.0), vals.get("yaw", 0.0))


def _dim_of(d: dict, key: str, fld: str) -> int:
    try:
        a = np.asarray(d[key], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{fld}.{key}", f"must be a list of numbers, got {d[key]!r}") from None
    if a.ndim != 1 or a.shape[0] not in (2, 3):
        raise InputError(f"{fld}.{key}", f"must be a vector of 2 or 3 numbers, got {d[key]!r}")
    return a.shape[0]


def _build(make: Callable[..., Any], fld: str) -> Any:
    try:
        return make()
    except InputError as exc:
        raise InputError(f"{fld}.{exc.field.split('.', 1)[-1]}", exc.message) from None


def parse_obstacle(entry: Any, fld: str = "world.obstacles[0]") -> Shape:
    """One obstacle entry (module docstring) as a shape; errors name ``fld.<field>``."""
    d = as_mapping(entry, fld)
    kind = _check_keys(d, fld, SHAPE_FIELDS, "obstacle")
    if kind == "ball":
        return _build(lambda: Ball(d["center"], d["radius"]), fld)
    if kind == "box":
        R = _rotation(d, fld, _dim_of(d, "center", fld))
        return _build(lambda: Box(d["center"], d["size"], R), fld)
    if kind == "polygon":
        return _build(lambda: Polygon(d["vertices"]), fld)
    if kind == "polytope":
        return _build(lambda: Polytope(d["A"], d["b"]), fld)
    if kind == "halfspace":
        return _build(lambda: HalfSpace(d["normal"], d.get("offset", 0.0)), fld)
    if kind == "capsule":
        return _build(lambda: Capsule(d["a"], d["b"], d["radius"]), fld)
    if kind == "ellipsoid":
        R = _rotation(d, fld, _dim_of(d, "center", fld))
        return _build(lambda: Ellipsoid(d["center"], d["radii"], R), fld)
    if _dim_of(d, "center", fld) != 3:
        raise InputError(f"{fld}.center", "a cylinder is 3-D: the centre needs 3 numbers")
    R = _rotation(d, fld, 3)
    return _build(lambda: Cylinder(d["center"], d["radius"], d["length"], R), fld)


def parse_obstacles(entries: Any, fld: str = "world.obstacles") -> list[Shape]:
    """A list of obstacle entries as shapes (``fld[j].<field>`` in the errors), all of one
    dimension."""
    if entries is None:
        return []
    if isinstance(entries, (str, bytes, Mapping)) or not hasattr(entries, "__iter__"):
        raise InputError(fld, f"must be a list of obstacle entries, got {type(entries).__name__}")
    shapes: list[Shape] = []
    for j, e in enumerate(entries):
        s = parse_obstacle(e, f"{fld}[{j}]")
        if shapes and s.dim != shapes[0].dim:
            raise InputError(
                f"{fld}[{j}]", f"is {s.dim}-D, the obstacles before it are {shapes[0].dim}-D"
            )
        shapes.append(s)
    return shapes


def parse_workspace(entry: Any, fld: str = "world.workspace") -> Workspace:
    """A workspace entry (ball, box or polygon; the free space inside) as a workspace record."""
    d = as_mapping(entry, fld)
    kind = _check_keys(d, fld, WORKSPACE_FIELDS, "workspace")
    if kind == "ball":
        return _build(lambda: BallWorkspace(d["center"], d["radius"]), fld)
    if kind == "box":
        R = _rotation(d, fld, _dim_of(d, "center", fld))
        return _build(lambda: BoxWorkspace(d["center"], d["size"], R), fld)
    return _build(lambda: PolygonWorkspace(d["vertices"]), fld)


def parse_world(mapping: Any, fld: str = "world", *, cells: int | None = None) -> "World":
    """``{workspace: entry, obstacles: [entries]}`` (workspace optional) as a :class:`World`."""
    if not isinstance(mapping, Mapping):
        raise InputError(
            fld, f"must be a mapping with obstacles and a workspace, got {type(mapping).__name__}"
        )
    for key in mapping:
        if key not in ("workspace", "obstacles"):
            raise InputError(f"{fld}.{key}", "is not a field of a world (workspace, obstacles)")
    shapes = parse_obstacles(mapping.get("obstacles"), f"{fld}.obstacles")
    ws = None
    if mapping.get("workspace") is not None:
        ws = parse_workspace(mapping["workspace"], f"{fld}.workspace")
        for j, s in enumerate(shapes):
            if s.dim != ws.dim:
                raise InputError(
                    f"{fld}.obstacles[{j}]", f"is {s.dim}-D, the workspace is {ws.dim}-D"
                )
    if not shapes and ws is None:
        raise InputError(fld, "has neither obstacles nor a workspace")
    from srhc_drake.world.clearance import World

    return World(shapes, ws, cells=cells)


class _HasRadius(Protocol):
    @property
    def radius(self) -> float: ...


class BallScenario(Protocol):
    """What :func:`world_from_scenario` reads (a :class:`srhc_drake.scenario.model.Scenario`,
    which this layer may not import)."""

    @property
    def obstacle_centers(self) -> np.ndarray: ...

    @property
    def obstacle_radii(self) -> np.ndarray: ...

    @property
    def workspace_center(self) -> np.ndarray: ...

    @property
    def workspace(self) -> _HasRadius: ...


def world_from_scenario(scenario: BallScenario, *, cells: int | None = None) -> "World":
    """The :class:`World` of a ball scenario (:class:`srhc_drake.scenario.model.Scenario`: its
    ``obstacles`` balls and its ball ``workspace``), read through the scenario's
    ``obstacle_centers``, ``obstacle_radii``, ``workspace_center`` and ``workspace.radius``."""
    centres = np.asarray(scenario.obstacle_centers, dtype=float)
    radii = np.asarray(scenario.obstacle_radii, dtype=float)
    shapes = [
        _build(lambda c=c, r=r: Ball(c, r), f"obstacles[{j}]")
        for j, (c, r) in enumerate(zip(centres, radii))
    ]
    ws = _build(
        lambda: BallWorkspace(scenario.workspace_center, scenario.workspace.radius), "workspace"
    )
    from srhc_drake.world.clearance import World

    return World(shapes, ws, cells=cells)
