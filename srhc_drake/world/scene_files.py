"""Static collision geometry of SDFormat, URDF and Gazebo ``.world`` files, read through Drake.

``load_scene(path)`` parses the file with ``pydrake.multibody.parsing.Parser`` into a
``MultibodyPlant`` registered with a ``SceneGraph``, finalises the plant and reads every geometry
with the proximity role back from the ``SceneGraph`` inspector: its shape (``GetShape``), its pose
``X_FG`` in its frame (``GetPoseInFrame``) and the frame's body, whose world pose ``X_WB`` the
plant gives in its default context. The world pose of a geometry is ``X_WG = X_WB X_FG``; the
shapes of :mod:`srhc_drake.world.shapes` are built from ``X_WG = (R, p)`` and Drake's shape
parameters (Drake's conventions, ``drake/geometry/shape_specification.h``):

- ``Sphere(r)``: ``Ball(p, r)``; ``Ellipsoid(a, b, c)``: ``Ellipsoid(p, (a, b, c), R)``;
- ``Box(w, d, h)``: ``Box(p, (w, d, h), R)``;
- ``Cylinder(r, L)`` and ``Capsule(r, L)``: axis ``R e_z`` through ``p``, length ``L``; the capsule's
  segment is ``p -+ (L/2) R e_z``;
- ``HalfSpace``: the solid is ``z_G <= 0``, so ``{x: n.x <= n.p}`` with ``n = R e_z``;
- ``Convex`` and ``Mesh``: the convex hull Drake computes (``inspector.GetConvexHull``), as a
  ``Polytope(A, b)`` from its facets (``scipy.spatial.ConvexHull``, unit outward normals). For a
  non-convex ``Mesh`` the hull contains the mesh: the obstacle is enlarged, never shrunk, so a
  distance computed from it never overstates the true distance.

Only the geometry of bodies welded to the world (``MultibodyPlant.IsAnchored``: ``<static>``
models, links fixed to ``world``) is static; geometry of movable bodies is listed in
``Scene.skipped`` and not returned.

**Planar section** (``planar_height=h``): a ground robot moving in the plane ``z = h`` meets the
section ``S ∩ {z = h}`` of each obstacle ``S``. With ``d = h - p_z`` and a shape's axis
``a = R e_z``:

- sphere: the disc of radius ``sqrt(r^2 - d^2)`` about ``p_xy`` when ``|d| < r``;
- cylinder standing (``|a_z| = 1``): the disc ``(p_xy, r)`` when ``|d| <= L/2``; lying
  (``a_z = 0``): the rectangle of length ``L`` along ``a_xy`` and width ``2 sqrt(r^2 - d^2)``;
- capsule standing: the disc of radius ``r`` (``|d| <= L/2``) or ``sqrt(r^2 - (|d| - L/2)^2)``
  over the caps; lying: the 2-D capsule ``(a_xy, b_xy, sqrt(r^2 - d^2))``;
- box with an axis vertical (any column ``k`` of ``R`` with ``|R_zk| = 1``): the rectangle of the
  other two sides with their yaw; any other box and every convex hull: the convex polygon whose
  vertices are the crossings of the hull's edges with the plane (exact for a polytope);
- ellipsoid ``(x - p)^T M (x - p) <= 1``, ``M = R diag(radii)^-2 R^T = [[P, q], [q^T, s]]``: with
  ``w = x_xy - p_xy``, completing the square gives ``(w - w0)^T P (w - w0) <= k`` with
  ``w0 = -d P^-1 q`` and ``k = 1 - s d^2 + d^2 q^T P^-1 q``: an ellipse when ``k > 0``;
- half-space ``n.x <= c``: the 2-D half-plane ``n_xy.u <= c - n_z h`` (normalised) when
  ``n_xy != 0``; a horizontal one is empty at ``h`` or fills the plane (refused).

"Upright" and "lying" are decided with a tolerance of 1e-9 on the axis' components. A tilted
cylinder or capsule (its section is not a disc, rectangle or capsule) and a half-space that fills
the plane are refused with ``InputError`` naming the model. Shapes that miss the plane are listed
in ``Scene.skipped``.

**What is done to the XML before Drake sees it** (in memory; the file is not changed):

- ``<state>`` (Gazebo's saved simulation state, which repeats every pose) is removed: Drake's
  libsdformat rejects it ("XML Element[model], child of element[state], not defined in SDF").
- World elements that only configure a simulator or a renderer (``light``, ``physics``, ``gui``,
  ``scene``, ``spherical_coordinates``, ``atmosphere``, ``magnetic_field``, ``gravity``, ``wind``,
  ``audio``) are removed; Drake ignores them with a warning each.
- ``<include>`` of Gazebo's stock ``model://sun`` (a light) is dropped and ``model://ground_plane``
  is replaced by the stock ground plane (a static plane of normal ``+z`` through the include's pose).
- **Every collision ``<plane>`` is replaced by a placeholder sphere** and read back as a
  ``HalfSpace``. This is the cause of the segmentation faults the BARN worlds gave: a
  ``<static>`` model's link is *welded* to the world, not *anchored* to it, so its geometry is a
  *dynamic* geometry of ``SceneGraph``, and an ``fcl::Halfspace`` as a dynamic geometry corrupts
  FCL's dynamic AABB tree (its AABB spans ``±max double``; Drake issue #19263, open). Measured with
  pydrake 1.51.1: the BARN ground plane plus the first 13 unit cylinders of world_0 parse, plus
  14 crash (SIGSEGV inside ``ProximityEngine::AddDynamicGeometry``, FCL's tree insertion); built
  with the plant's API, a ``HalfSpace`` on a body welded to the world plus 16 cylinders in a row
  loads and plus 20 crashes, while the same half-space on the world body (anchored) plus 100
  cylinders, and every BARN world without its ground plane, load. The placeholder keeps
  Drake's own pose semantics (model, link and collision poses, ``relative_to`` frames) and the
  half-space is formed from the placeholder's world pose and the ``<normal>`` of the XML.
- Relative mesh URIs are made absolute (the text is handed to ``AddModelsFromString``, which has
  no base directory).

Any failure of the XML parser or of Drake's parser is answered with ``InputError(path, message)``
(one line). With ``isolated=True`` the file is read in a child process, so that even an unknown
crash of Drake's native code becomes an ``InputError`` instead of ending the caller's process.
"""

from __future__ import annotations

import logging
import lzma
import math
import pickle
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.world.shapes import (
    Ball,
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    Polygon,
    Polytope,
    Shape,
)

__all__ = ["Scene", "load_scene", "load_scene_string", "planar_section"]

#: tolerance on the components of a unit axis when deciding "upright" / "lying"
AXIS_TOL = 1e-9

#: world children that only configure a simulator or a renderer (Drake ignores them)
_SIMULATOR_ELEMENTS = (
    "state",
    "light",
    "physics",
    "gui",
    "scene",
    "spherical_coordinates",
    "atmosphere",
    "magnetic_field",
    "gravity",
    "wind",
    "audio",
)

_PLACEHOLDER = "__srhc_plane_"
_PLACEHOLDER_RADIUS = 1e-3

#: Gazebo's stock ground plane (gazebo/models/ground_plane/model.sdf), collision only
_GROUND_PLANE = """<model name="{name}"><static>true</static>{pose}<link name="link">
<collision name="collision"><geometry><plane><normal>0 0 1</normal><size>100 100</size></plane>
</geometry></collision></link></model>"""


@dataclass(frozen=True)
class Scene:
    """The static obstacles read from a scene file.

    Attributes
    ----------
    shapes:
        The obstacles in world coordinates (3-D shapes, or their 2-D sections at
        ``planar_height``).
    names:
        ``"model::geometry"`` of each shape (the ``SceneGraph`` name of its geometry).
    models:
        The model instance name of each shape.
    dimension:
        3, or 2 for a planar section.
    skipped:
        ``(name, reason)`` of geometries not returned (movable bodies, shapes missing the plane).
    warnings:
        Drake's parser warnings, without their line numbers, each once.
    """

    path: str
    shapes: tuple
    names: tuple[str, ...]
    models: tuple[str, ...]
    dimension: int
    planar_height: float | None = None
    skipped: tuple[tuple[str, str], ...] = ()
    warnings: tuple[str, ...] = field(default=(), repr=False)

    def __len__(self) -> int:
        return len(self.shapes)

    def __iter__(self):
        return iter(self.shapes)


# ----------------------------------------------------------------------------- reading the text
def _file_kind(path: Path) -> tuple[str, bool]:
    """``("sdf" | "urdf", compressed)`` from the file name."""
    suffixes = [s.lower() for s in path.suffixes]
    compressed = bool(suffixes) and suffixes[-1] == ".xz"
    if compressed:
        suffixes = suffixes[:-1]
    ext = suffixes[-1] if suffixes else ""
    if ext in (".sdf", ".world"):
        return "sdf", compressed
    if ext == ".urdf":
        return "urdf", compressed
    raise InputError(
        str(path), f"unknown scene file type {ext or '(none)'!r}: expected .sdf, .world or .urdf"
    )


def _read_text(path: Path, compressed: bool) -> str:
    try:
        if compressed:
            with lzma.open(path, "rt", encoding="utf-8") as f:
                return f.read()
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(path), "no such file") from None
    except IsADirectoryError:
        raise InputError(str(path), "is a directory, not a scene file") from None
    except (OSError, lzma.LZMAError, UnicodeDecodeError) as e:
        raise InputError(str(path), f"cannot be read: {_one_line(e)}") from None


def _one_line(e: BaseException | str) -> str:
    text = " ".join(str(e).split())
    return text if len(text) <= 300 else text[:297] + "..."


# ------------------------------------------------------------------------------ preprocessing
def _namespaces(text: str) -> dict[str, str]:
    import io

    ns = {}
    for _event, (prefix, uri) in ET.iterparse(io.StringIO(text), events=("start-ns",)):
        ns[prefix] = uri
    return ns


def _absolute_uri(uri: str, base: Path | None) -> str:
    """A relative (or absolute) file path as an absolute ``file://`` URI; other URIs unchanged.

    Drake accepts only URIs with a scheme in text handed to ``AddModelsFromString``."""
    uri = uri.strip()
    if re.match(r"^[A-Za-z][A-Za-z0-9+.-]*://", uri):
        return uri
    if uri.startswith("/"):
        return "file://" + uri
    if base is None:
        return uri
    return "file://" + str((base / uri).resolve())


def _parse_float_list(text: str | None, n: int, where: str) -> np.ndarray:
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError:
        values = []
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise InputError(where, f"expected {n} finite numbers, got {text!r}")
    return np.array(values)


def _preprocess(
    text: str, kind: str, source: str, base: Path | None
) -> tuple[str, dict[str, np.ndarray]]:
    """The XML text Drake is given, and the normals (collision frame) of the replaced planes."""
    try:
        namespaces = _namespaces(text)
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise InputError(source, f"not well-formed XML: {e}") from None
    for prefix, uri in namespaces.items():
        if prefix:
            ET.register_namespace(prefix, uri)
    planes: dict[str, np.ndarray] = {}
    if kind == "sdf":
        if root.tag != "sdf":
            raise InputError(source, f"not an SDFormat file: root element <{root.tag}>, not <sdf>")
        for world in root.iter("world"):
            for tag in _SIMULATOR_ELEMENTS:
                for element in world.findall(tag):
                    world.remove(element)
            for inc in list(world.findall("include")):
                uri = (inc.findtext("uri") or "").strip()
                if uri == "model://sun":
                    world.remove(inc)
                elif uri == "model://ground_plane":
                    pose = inc.find("pose")
                    name = inc.findtext("name") or "ground_plane"
                    model = ET.fromstring(
                        _GROUND_PLANE.format(
                            name=name, pose="" if pose is None else ET.tostring(pose, "unicode")
                        )
                    )
                    index = list(world).index(inc)
                    world.remove(inc)
                    world.insert(index, model)
        for collision in root.iter("collision"):
            geometry = collision.find("geometry")
            plane = None if geometry is None else geometry.find("plane")
            if geometry is None or plane is None:
                continue
            key = f"{_PLACEHOLDER}{len(planes)}"
            normal_text = plane.findtext("normal")
            normal = (
                np.array([0.0, 0.0, 1.0])
                if normal_text is None
                else _parse_float_list(normal_text, 3, f"{source}: <plane><normal>")
            )
            if not np.linalg.norm(normal) > 0:
                raise InputError(f"{source}: <plane><normal>", "must be a nonzero vector")
            planes[key] = normal / np.linalg.norm(normal)
            collision.set("name", f"{collision.get('name', 'collision')}{key}")
            geometry.remove(plane)
            sphere = ET.SubElement(geometry, "sphere")
            ET.SubElement(sphere, "radius").text = repr(_PLACEHOLDER_RADIUS)
        for uri_element in root.iter("uri"):
            if uri_element.text:
                uri_element.text = _absolute_uri(uri_element.text, base)
    else:
        if root.tag != "robot":
            raise InputError(source, f"not a URDF file: root element <{root.tag}>, not <robot>")
        for mesh in root.iter("mesh"):
            if filename := mesh.get("filename"):
                mesh.set("filename", _absolute_uri(filename, base))
    return ET.tostring(root, encoding="unicode"), planes


# ------------------------------------------------------------------------------ Drake parsing
class _Collect(logging.Filter):
    def __init__(self):
        super().__init__()
        self.messages: list[str] = []

    def filter(self, record: logging.LogRecord) -> bool:
        msg = re.sub(r"^.*?:\d+: (warning|error): ", "", record.getMessage())
        if msg not in self.messages:
            self.messages.append(msg)
        return False


def _parse_with_drake(text: str, kind: str, source: str) -> tuple[Any, Any, tuple[str, ...]]:
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    parser = Parser(plant)
    # Two files may both name their models "default"; keep them apart rather than fail.
    parser.SetAutoRenaming(True)
    collect = _Collect()
    logger = logging.getLogger("drake")
    logger.addFilter(collect)
    try:
        parser.AddModelsFromString(text, kind)
        plant.Finalize()
    except (RuntimeError, ValueError) as e:
        raise InputError(source, f"Drake cannot parse it: {_one_line(e)}") from None
    finally:
        logger.removeFilter(collect)
    return plant, scene_graph, tuple(collect.messages)


def _hull_polytope(vertices: np.ndarray, where: str) -> Polytope:
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(vertices)
    except (QhullError, ValueError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(
            where, f"its convex hull is degenerate (a flat or empty mesh): {_one_line(first)}"
        ) from None
    return Polytope(hull.equations[:, :3], -hull.equations[:, 3])


def _read_geometries(
    plant: Any, scene_graph: Any, planes: dict[str, np.ndarray], source: str
) -> tuple[list, list]:
    """``(name, model, shape3d, hull_vertices_world | None)`` of the anchored geometries."""
    from pydrake.geometry import Box as DBox
    from pydrake.geometry import Capsule as DCapsule
    from pydrake.geometry import Convex as DConvex
    from pydrake.geometry import Cylinder as DCylinder
    from pydrake.geometry import Ellipsoid as DEllipsoid
    from pydrake.geometry import HalfSpace as DHalfSpace
    from pydrake.geometry import Mesh as DMesh
    from pydrake.geometry import Role
    from pydrake.geometry import Sphere as DSphere

    inspector = scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    out, skipped = [], []
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        name = inspector.GetName(gid)
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(gid))
        model = plant.GetModelInstanceName(body.model_instance())
        placeholder = next((k for k in planes if name.endswith(k)), None)
        shown = name[: -len(placeholder)] if placeholder else name
        if not plant.IsAnchored(body):
            skipped.append((shown, "on a movable body (not static)"))
            continue
        X_WG = plant.EvalBodyPoseInWorld(context, body).multiply(inspector.GetPoseInFrame(gid))
        R = np.asarray(X_WG.rotation().matrix(), dtype=float)
        p = np.asarray(X_WG.translation(), dtype=float)
        shape = inspector.GetShape(gid)
        hull = None
        s3: Shape
        if placeholder is not None:
            n = R @ planes[placeholder]
            s3 = HalfSpace(n, float(n @ p))
        elif isinstance(shape, DSphere):
            s3 = Ball(p, shape.radius())
        elif isinstance(shape, DBox):
            s3 = Box(p, np.array([shape.width(), shape.depth(), shape.height()]), R)
        elif isinstance(shape, DCylinder):
            s3 = Cylinder(p, shape.radius(), shape.length(), R)
        elif isinstance(shape, DCapsule):
            half = 0.5 * shape.length() * R[:, 2]
            s3 = Capsule(p - half, p + half, shape.radius())
        elif isinstance(shape, DEllipsoid):
            s3 = Ellipsoid(p, np.array([shape.a(), shape.b(), shape.c()]), R)
        elif isinstance(shape, DHalfSpace):
            s3 = HalfSpace(R[:, 2], float(R[:, 2] @ p))
        elif isinstance(shape, DConvex | DMesh):
            try:
                mesh = inspector.GetConvexHull(gid)
            except RuntimeError as e:
                raise InputError(
                    f"{source}: {shown}", f"Drake has no convex hull: {_one_line(e)}"
                ) from None
            if mesh is None:
                raise InputError(f"{source}: {shown}", "Drake has no convex hull of this mesh")
            local = np.array([mesh.vertex(i) for i in range(mesh.num_vertices())], dtype=float)
            hull = local @ R.T + p
            s3 = _hull_polytope(hull, f"{source}: {shown}")
        else:
            raise InputError(
                f"{source}: {shown}", f"unsupported shape {type(shape).__name__} (model {model})"
            )
        out.append((shown, model, s3, hull))
    return out, skipped


def load_scene_string(
    text: str,
    kind: str = "sdf",
    *,
    planar_height: float | None = None,
    source: str = "<string>",
    base_dir: str | Path | None = None,
) -> Scene:
    """The static obstacles described by SDFormat (``kind="sdf"``) or URDF text.

    ``source`` names the text in error messages; ``base_dir`` resolves relative mesh URIs. See
    :func:`load_scene` and the module docstring.
    """
    if kind not in ("sdf", "urdf"):
        raise InputError("kind", f"must be 'sdf' or 'urdf', got {kind!r}")
    height = _check_height(planar_height)
    base = None if base_dir is None else Path(base_dir)
    xml, planes = _preprocess(text, kind, source, base)
    plant, scene_graph, warnings = _parse_with_drake(xml, kind, source)
    geometries, skipped = _read_geometries(plant, scene_graph, planes, source)
    shapes, names, models = [], [], []
    for name, model, s3, hull in geometries:
        if height is not None:
            s = planar_section(s3, height, name=f"{source}: {name} (model {model})", hull=hull)
            if s is None:
                skipped.append((name, f"does not meet the plane z = {height:g}"))
                continue
        else:
            s = s3
        shapes.append(s)
        names.append(name)
        models.append(model)
    return Scene(
        path=source,
        shapes=tuple(shapes),
        names=tuple(names),
        models=tuple(models),
        dimension=3 if height is None else 2,
        planar_height=height,
        skipped=tuple(skipped),
        warnings=warnings,
    )


def _check_height(planar_height: float | None) -> float | None:
    if planar_height is None:
        return None
    try:
        h = float(planar_height)
    except (TypeError, ValueError):
        raise InputError("planar_height", f"must be a number, got {planar_height!r}") from None
    if not math.isfinite(h):
        raise InputError("planar_height", f"must be finite, got {planar_height!r}")
    return h


def load_scene(
    path: str | Path, *, planar_height: float | None = None, isolated: bool = False
) -> Scene:
    """The static collision geometry of an SDFormat (``.sdf``), Gazebo ``.world`` or URDF file.

    Parameters
    ----------
    path:
        The file; a trailing ``.xz`` (e.g. ``world_0.world.xz``) is decompressed in memory.
    planar_height:
        ``None``: the 3-D shapes. A number ``h``: their sections by the plane ``z = h`` (2-D
        shapes), for a robot moving in that plane.
    isolated:
        Read the file in a child process (``python -m srhc_drake.world.scene_files``), so that a
        crash of Drake's native code is answered with ``InputError`` instead of ending this
        process. Costs a Python start and a pydrake import (about 1-2 s).

    Returns
    -------
    Scene
        The shapes in world coordinates with their names (see :class:`Scene`).

    Raises
    ------
    InputError
        ``(path, message)``: a missing, unreadable or malformed file, a file Drake rejects, a
        shape that cannot be represented (a degenerate mesh, a planar section that is not a
        disc, box, polygon, capsule, ellipse or half-plane).
    """
    path = Path(path)
    height = _check_height(planar_height)
    if isolated:
        return _load_isolated(path, height)
    kind, compressed = _file_kind(path)
    text = _read_text(path, compressed)
    return load_scene_string(
        text, kind, planar_height=height, source=str(path), base_dir=path.resolve().parent
    )


def _load_isolated(path: Path, height: float | None) -> Scene:
    args = [sys.executable, "-m", "srhc_drake.world.scene_files", str(path)]
    if height is not None:
        args.append(repr(height))
    import os

    # the child imports this package from where this process found it
    root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    proc = subprocess.run(args, capture_output=True, timeout=600, env=env)
    if proc.returncode < 0:
        raise InputError(str(path), f"Drake crashed reading this file (signal {-proc.returncode})")
    try:
        result = pickle.loads(proc.stdout)
    except Exception as e:
        err = proc.stderr.decode(errors="replace").strip().splitlines()
        why = err[-1] if err else f"unreadable answer ({type(e).__name__}: {e})"
        raise InputError(
            str(path), f"the reading process failed (exit {proc.returncode}): {_one_line(why)}"
        ) from None
    if isinstance(result, tuple):  # ("InputError", field, message) from the child
        raise InputError(result[1], result[2])
    return result


# ----------------------------------------------------------------------------- planar section
def _yaw_rotation(direction_xy: np.ndarray) -> np.ndarray:
    c, s = direction_xy / np.linalg.norm(direction_xy)
    return np.array([[c, -s], [s, c]])


def _ccw_hull_2d(points: np.ndarray) -> np.ndarray | None:
    """Vertices of the 2-D convex hull, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) < 3:
        return None

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    upper: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    hull = lower[:-1] + upper[:-1]
    return np.array(hull) if len(hull) >= 3 else None


def _polytope_section(vertices: np.ndarray, h: float) -> Polygon | None:
    """The section by ``z = h`` of the convex hull of ``vertices`` (3-D), or None if empty."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(vertices)
    pts = []
    z = vertices[:, 2] - h
    for i in np.flatnonzero(z == 0.0):
        pts.append(vertices[i, :2])
    edges = set()
    for tri in hull.simplices:
        for k in range(3):
            a, b = sorted((int(tri[k]), int(tri[(k + 1) % 3])))
            edges.add((a, b))
    for a, b in edges:
        if z[a] * z[b] < 0.0:
            t = z[a] / (z[a] - z[b])
            pts.append(vertices[a, :2] + t * (vertices[b, :2] - vertices[a, :2]))
    if len(pts) < 3:
        return None
    poly = _ccw_hull_2d(np.array(pts))
    return None if poly is None else Polygon(poly)


def _box_vertices(box: Box) -> np.ndarray:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    assert box.rotation is not None  # Box.__post_init__ sets the identity for None
    return box.center + (signs * (0.5 * box.size)) @ box.rotation.T


def planar_section(
    shape: Shape, h: float, *, name: str = "shape", hull: np.ndarray | None = None
) -> Shape | None:
    """The section of a 3-D shape by the plane ``z = h`` as a 2-D shape, or None if empty.

    ``hull``: for a ``Polytope`` read from a mesh, its vertices (world frame). Raises
    ``InputError(name, ...)`` when the section is not representable (see the module docstring).
    """
    if isinstance(shape, Ball):
        d = h - shape.center[2]
        if abs(d) >= shape.radius:
            return None
        return Ball(shape.center[:2], math.sqrt(shape.radius**2 - d**2))
    if isinstance(shape, Cylinder | Capsule):
        if isinstance(shape, Cylinder):
            assert shape.rotation is not None  # set by __post_init__
            axis = shape.rotation[:, 2]
            center, half, r = shape.center, 0.5 * shape.length, shape.radius
        else:
            seg = shape.b - shape.a
            length = float(np.linalg.norm(seg))
            axis = seg / length if length > 0 else np.array([0.0, 0.0, 1.0])
            center, half, r = 0.5 * (shape.a + shape.b), 0.5 * length, shape.radius
        d = h - center[2]
        kind = type(shape).__name__.lower()
        if abs(abs(axis[2]) - 1.0) <= AXIS_TOL:  # standing
            if abs(d) <= half:
                return Ball(center[:2], r)
            if isinstance(shape, Capsule) and abs(d) - half < r:
                return Ball(center[:2], math.sqrt(r**2 - (abs(d) - half) ** 2))
            return None
        if abs(axis[2]) <= AXIS_TOL:  # lying
            if abs(d) >= r:
                return None
            w = math.sqrt(r**2 - d**2)
            if isinstance(shape, Capsule):
                return Capsule(shape.a[:2], shape.b[:2], w)
            return Box(center[:2], np.array([2.0 * half, 2.0 * w]), _yaw_rotation(axis[:2]))
        raise InputError(
            name,
            f"a tilted {kind} (axis {np.round(axis, 6).tolist()}) has no disc, rectangle or "
            f"capsule section at z = {h:g}",
        )
    if isinstance(shape, Box):
        R = shape.rotation
        assert R is not None  # set by __post_init__
        vertical = [k for k in range(3) if abs(abs(R[2, k]) - 1.0) <= AXIS_TOL]
        if vertical:
            k = vertical[0]
            if abs(h - shape.center[2]) > 0.5 * shape.size[k]:
                return None
            i, j = [m for m in range(3) if m != k]
            rot = _yaw_rotation(R[:2, i])
            # the second in-plane axis is +-R[:2, j]; the box is symmetric, so its sign is free
            return Box(shape.center[:2], np.array([shape.size[i], shape.size[j]]), rot)
        return _polytope_section(_box_vertices(shape), h)
    if isinstance(shape, Polytope):
        if hull is None:
            raise InputError(name, "a polytope's section needs its vertices")
        return _polytope_section(hull, h)
    if isinstance(shape, Ellipsoid):
        R, radii, c = shape.rotation, shape.radii, shape.center
        assert R is not None  # set by __post_init__
        M = R @ np.diag(1.0 / radii**2) @ R.T
        P, q, s = M[:2, :2], M[:2, 2], M[2, 2]
        d = h - c[2]
        Pinv_q = np.linalg.solve(P, q)
        k = 1.0 - s * d * d + d * d * float(q @ Pinv_q)
        if k <= 0.0:
            return None
        w0 = -d * Pinv_q
        lam, V = np.linalg.eigh(P / k)
        if np.linalg.det(V) < 0:
            V[:, 1] = -V[:, 1]
        return Ellipsoid(c[:2] + w0, 1.0 / np.sqrt(lam), V)
    if isinstance(shape, HalfSpace):
        n, off = shape.normal, shape.offset
        nxy = float(np.linalg.norm(n[:2]))
        if nxy <= AXIS_TOL:
            if n[2] * h <= off:
                raise InputError(
                    name,
                    f"the horizontal half-space {{n.x <= {off:g}}}, n = {np.round(n, 6).tolist()}, "
                    f"fills the whole plane z = {h:g}",
                )
            return None
        return HalfSpace(n[:2] / nxy, (off - n[2] * h) / nxy)
    raise InputError(name, f"no planar section of a {type(shape).__name__}")


def _main(argv: list[str]) -> int:
    """Child process of ``load_scene(..., isolated=True)``: the pickled Scene (or InputError)."""
    import os

    path = argv[0]
    height = float(argv[1]) if len(argv) > 1 else None
    out = os.dup(1)
    os.dup2(2, 1)  # anything printed while loading goes to stderr, not into the pickle
    try:
        result: object = load_scene(path, planar_height=height)
    except InputError as e:
        result = ("InputError", e.field, e.message)
    finally:
        sys.stdout.flush()
        os.dup2(out, 1)
    with os.fdopen(out, "wb") as f:
        f.write(pickle.dumps(result))
    return 0


if __name__ == "__main__":
    # run the imported module's _main, so that the pickle names srhc_drake.world.scene_files.Scene
    # rather than __main__.Scene
    import importlib

    sys.exit(importlib.import_module("srhc_drake.world.scene_files")._main(sys.argv[1:]))
