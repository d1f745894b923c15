"""Scene files read through Drake (srhc_drake.world.scene_files) and the shipped BARN worlds.

The BARN checks run in one child process, so that a crash of Drake fails the test instead of
ending pytest; the expected cylinders are read from the XML independently (ElementTree).
"""

from __future__ import annotations

import json
import lzma
import math
import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.world.barn import (
    BARN_DIR,
    BARN_WORLD_IDS,
    barn_reference_path,
    barn_world_path,
)
from srhc_drake.world.scene_files import load_scene, load_scene_string, planar_section
from srhc_drake.world.shapes import (
    Ball,
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    Polygon,
    Polytope,
)

ROOT = Path(__file__).resolve().parent.parent


def _child(code: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env=env,
    )


def _xml_cylinders(n: int) -> dict[str, tuple[float, float, float, float]]:
    """``name -> (x, y, z, radius)`` of the unit_cylinder models of world n, from the XML."""
    with lzma.open(barn_world_path(n), "rt") as f:
        root = ET.fromstring(f.read())
    world = root.find("world")
    out = {}
    for model in world.findall("model"):  # not the copies under <state>
        name = model.get("name")
        if not name.startswith("unit_cylinder"):
            continue
        pose = [float(v) for v in model.findtext("pose").split()]
        assert pose[3:] == [0.0, 0.0, 0.0]
        radius = float(model.find("link/collision/geometry/cylinder/radius").text)
        out[name] = (pose[0], pose[1], pose[2], radius)
    return out


def test_barn_data_shipped():
    assert len(BARN_WORLD_IDS) == 30
    assert (BARN_DIR / "LICENSE").read_text().startswith("MIT License")
    assert "MIT" in (BARN_DIR / "README.md").read_text()
    for n in BARN_WORLD_IDS:
        assert (BARN_DIR / "path_files" / f"path_{n}.npy").is_file()


@pytest.fixture(scope="module")
def barn_loaded() -> dict:
    """All 30 worlds loaded in ONE child process: planar discs at z = 0.1, and 3-D of world 0."""
    proc = _child(
        """
        import json
        from srhc_drake.world.barn import BARN_WORLD_IDS, load_barn_world
        out = {}
        for n in BARN_WORLD_IDS:
            s = load_barn_world(n, planar_height=0.1)
            out[n] = {
                "kinds": sorted({type(x).__name__ for x in s.shapes}),
                "models": list(s.models),
                "discs": [[*map(float, x.center), float(x.radius)] for x in s.shapes],
                "skipped": [list(k) for k in s.skipped],
            }
        s3 = load_barn_world(0, planar_height=None)
        out["3d"] = [[type(x).__name__, m] for x, m in zip(s3.shapes, s3.models)]
        g = [x for x in s3.shapes if type(x).__name__ == "HalfSpace"]
        out["ground"] = [list(map(float, g[0].normal)), g[0].offset]
        c = [x for x in s3.shapes if type(x).__name__ == "Cylinder"][0]
        out["cyl"] = [list(map(float, c.center)), c.radius, c.length,
                      list(map(float, c.rotation[:, 2]))]
        print("JSON" + json.dumps(out))
        """
    )
    assert proc.returncode == 0, f"child exit {proc.returncode}: {proc.stderr[-2000:]}"
    line = next(x for x in proc.stdout.splitlines() if x.startswith("JSON"))
    return json.loads(line[4:])


@pytest.mark.parametrize("n", BARN_WORLD_IDS)
def test_barn_world_discs_match_xml(barn_loaded, n):
    got = barn_loaded[str(n)]
    expected = _xml_cylinders(n)
    assert 184 <= len(expected) <= 361
    assert got["kinds"] == ["Ball"]
    assert len(got["discs"]) == len(expected)
    assert sorted(got["models"]) == sorted(expected)
    # the ground plane z <= 0 misses the plane z = 0.1
    assert got["skipped"] == [["ground_plane::collision", "does not meet the plane z = 0.1"]]
    for model, (x, y, r) in zip(got["models"], [d[:2] + d[2:] for d in got["discs"]]):
        ex, ey, ez, er = expected[model]
        assert r == 0.075 == er
        assert abs(x - ex) <= 1e-12 and abs(y - ey) <= 1e-12 and ez == 0.0


def test_barn_world_3d(barn_loaded):
    kinds = [k for k, _ in barn_loaded["3d"]]
    assert kinds.count("HalfSpace") == 1
    assert kinds.count("Cylinder") == len(_xml_cylinders(0))
    normal, offset = barn_loaded["ground"]
    assert normal == [0.0, 0.0, 1.0] and offset == 0.0
    center, radius, length, axis = barn_loaded["cyl"]
    assert radius == 0.075 and length == 1.0 and axis == [0.0, 0.0, 1.0]


def test_barn_reference_path_is_free():
    """The reference polyline's cells lie in free space (a check of the cell -> metre map)."""
    for n in BARN_WORLD_IDS[:5]:
        path = barn_reference_path(n)
        centers = np.array([xyzr[:2] for xyzr in _xml_cylinders(n).values()])
        d = np.linalg.norm(path[1:-1, None, :] - centers[None], axis=2).min(axis=1)
        assert d.min() > 0.075 + 0.075  # a cell centre is at least one cell from any cylinder
        assert np.allclose(path[0], [-2, 3]) and np.allclose(path[-1], [-2, 13])


def test_dynamic_halfspace_is_the_crash():
    """The cause of the BARN segfault: the ground <plane> of a static model (a half-space welded,
    not anchored, to the world: a dynamic SceneGraph geometry, Drake issue #19263).

    world_0 with only <state> removed crashes Drake's parser; the same text without the ground
    plane loads. If a Drake release fixes #19263 the first assertion fails: then the placeholder
    in scene_files may go, and this test with it."""
    code = """
        import lzma, re, sys, xml.etree.ElementTree as ET, logging
        logging.getLogger("drake").setLevel(logging.ERROR)
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
        from pydrake.systems.framework import DiagramBuilder
        from srhc_drake.world.barn import barn_world_path
        root = ET.fromstring(lzma.open(barn_world_path(0), "rt").read())
        world = root.find("world")
        world.remove(world.find("state"))
        if sys.argv[1] == "no_ground":
            world.remove([m for m in world.findall("model") if m.get("name") == "ground_plane"][0])
        plant, sg = AddMultibodyPlantSceneGraph(DiagramBuilder(), 0.0)
        Parser(plant).AddModelsFromString(ET.tostring(root, encoding="unicode"), "sdf")
        plant.Finalize()
        print("loaded", sg.model_inspector().num_geometries())
    """
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    runs = {}
    for arg in ("as_published", "no_ground"):
        runs[arg] = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(code), arg],
            capture_output=True,
            text=True,
            timeout=300,
            cwd=ROOT,
            env=env,
        )
    assert runs["as_published"].returncode < 0, (  # killed by a signal (SIGSEGV here)
        runs["as_published"].returncode,
        runs["as_published"].stderr[-500:],
    )
    assert runs["no_ground"].returncode == 0, runs["no_ground"].stderr[-500:]
    assert "loaded" in runs["no_ground"].stdout


# ---------------------------------------------------------------- tiny files of our own
YAW = math.radians(30.0)

TINY_SDF = f"""<?xml version="1.0"?>
<sdf version="1.9">
  <world name="tiny">
    <light name="sun" type="directional"><direction>0 0 -1</direction></light>
    <physics type="ode"><max_step_size>0.001</max_step_size></physics>
    <include><uri>model://ground_plane</uri></include>
    <include><uri>model://sun</uri></include>
    <model name="crate">
      <static>true</static>
      <pose>1 2 0.5 0 0 {YAW!r}</pose>
      <link name="l"><collision name="c"><geometry><box><size>0.4 0.2 1</size></box></geometry>
      </collision></link>
    </model>
    <model name="post">
      <static>1</static>
      <pose>-1 0.5 0.75 0 0 0</pose>
      <link name="l"><collision name="c"><geometry>
        <cylinder><radius>0.3</radius><length>1.5</length></cylinder></geometry></collision>
      </link>
    </model>
    <model name="ball">
      <static>true</static>
      <pose>0 -2 0.6 0 0 0</pose>
      <link name="l"><collision name="c"><geometry><sphere><radius>0.5</radius></sphere>
      </geometry></collision></link>
    </model>
    <model name="log">
      <static>true</static>
      <pose>3 0 0.2 {math.pi / 2!r} 0 0</pose>
      <link name="l"><collision name="c"><geometry>
        <cylinder><radius>0.25</radius><length>2</length></cylinder></geometry></collision>
      </link>
    </model>
    <model name="egg">
      <static>true</static>
      <pose>-3 -3 0.5 0 0 0.4</pose>
      <link name="l"><collision name="c"><geometry>
        <ellipsoid><radii>0.6 0.3 0.5</radii></ellipsoid></geometry></collision></link>
    </model>
    <model name="robot">
      <pose>5 5 0.5 0 0 0</pose>
      <link name="l">
        <inertial><mass>1</mass><inertia><ixx>1</ixx><iyy>1</iyy><izz>1</izz></inertia></inertial>
        <collision name="c"><geometry><sphere><radius>0.2</radius></sphere></geometry>
        </collision></link>
    </model>
  </world>
</sdf>
"""

TINY_URDF = f"""<?xml version="1.0"?>
<robot name="tiny">
  <link name="world"/>
  <link name="crate"><collision><origin xyz="1 2 0.5" rpy="0 0 {YAW!r}"/>
    <geometry><box size="0.4 0.2 1"/></geometry></collision></link>
  <link name="post"><collision><origin xyz="-1 0.5 0.75"/>
    <geometry><cylinder radius="0.3" length="1.5"/></geometry></collision></link>
  <link name="ball"><collision><origin xyz="0 -2 0.6"/>
    <geometry><sphere radius="0.5"/></geometry></collision></link>
  <joint name="j1" type="fixed"><parent link="world"/><child link="crate"/></joint>
  <joint name="j2" type="fixed"><parent link="world"/><child link="post"/></joint>
  <joint name="j3" type="fixed"><parent link="world"/><child link="ball"/></joint>
</robot>
"""


def _by_model(scene):
    return {m: s for m, s in zip(scene.models, scene.shapes)}


def _check_common_section(shapes, h):
    crate = shapes["crate"]
    assert isinstance(crate, Box)
    np.testing.assert_allclose(crate.center, [1, 2], atol=1e-12)
    np.testing.assert_allclose(crate.size, [0.4, 0.2], atol=1e-12)
    c, s = math.cos(YAW), math.sin(YAW)
    np.testing.assert_allclose(crate.rotation, [[c, -s], [s, c]], atol=1e-12)
    post = shapes["post"]
    assert isinstance(post, Ball)
    np.testing.assert_allclose(post.center, [-1, 0.5], atol=1e-12)
    assert post.radius == pytest.approx(0.3, abs=1e-12)
    ball = shapes["ball"]
    assert isinstance(ball, Ball)
    np.testing.assert_allclose(ball.center, [0, -2], atol=1e-12)
    assert ball.radius == pytest.approx(math.sqrt(0.5**2 - (h - 0.6) ** 2), abs=1e-12)


def test_tiny_sdf_3d(tmp_path):
    path = tmp_path / "tiny.sdf"
    path.write_text(TINY_SDF)
    scene = load_scene(path)
    assert scene.dimension == 3
    shapes = _by_model(scene)
    assert set(shapes) == {"ground_plane", "crate", "post", "ball", "log", "egg"}
    assert ("robot::c", "on a movable body (not static)") in scene.skipped
    assert isinstance(shapes["ground_plane"], HalfSpace)
    np.testing.assert_allclose(shapes["ground_plane"].normal, [0, 0, 1], atol=1e-15)
    assert shapes["ground_plane"].offset == 0.0
    crate = shapes["crate"]
    assert isinstance(crate, Box)
    np.testing.assert_allclose(crate.center, [1, 2, 0.5])
    np.testing.assert_allclose(crate.size, [0.4, 0.2, 1])
    assert isinstance(shapes["post"], Cylinder) and shapes["post"].length == 1.5
    assert isinstance(shapes["ball"], Ball) and shapes["ball"].radius == 0.5
    np.testing.assert_allclose(shapes["log"].rotation[:, 2], [0, -1, 0], atol=1e-15)
    assert isinstance(shapes["egg"], Ellipsoid)


def test_tiny_sdf_planar_section(tmp_path):
    path = tmp_path / "tiny.sdf"
    path.write_text(TINY_SDF)
    h = 0.3
    scene = load_scene(path, planar_height=h)
    assert scene.dimension == 2
    shapes = _by_model(scene)
    assert "ground_plane" not in shapes
    _check_common_section(shapes, h)
    log = shapes["log"]  # lying along y: a rectangle 2 long, 2 sqrt(r^2 - d^2) wide
    assert isinstance(log, Box)
    np.testing.assert_allclose(log.center, [3, 0], atol=1e-12)
    np.testing.assert_allclose(log.size, [2, 2 * math.sqrt(0.25**2 - 0.1**2)], atol=1e-12)
    np.testing.assert_allclose(np.abs(log.rotation[:, 0]), [0, 1], atol=1e-12)
    egg = shapes["egg"]  # upright ellipsoid: semi-axes scaled by sqrt(1 - (d/c)^2), same yaw
    assert isinstance(egg, Ellipsoid)
    k = math.sqrt(1 - (0.2 / 0.5) ** 2)
    np.testing.assert_allclose(egg.center, [-3, -3], atol=1e-12)
    np.testing.assert_allclose(sorted(egg.radii), sorted([0.6 * k, 0.3 * k]), atol=1e-12)
    major = egg.rotation[:, int(np.argmax(egg.radii))]
    assert abs(abs(major @ [math.cos(0.4), math.sin(0.4)]) - 1) < 1e-12
    # above the post (top at 1.5) and the ball (top at 1.1) only the crate (top 1.0) is gone too
    high = _by_model(load_scene(path, planar_height=1.2))
    assert set(high) == {"post"}


def test_tiny_urdf_planar_section(tmp_path):
    path = tmp_path / "tiny.urdf"
    path.write_text(TINY_URDF)
    scene = load_scene(path, planar_height=0.3)
    assert len(scene) == 3
    shapes = {
        name.split("::")[0] if "::" in name else name: s
        for name, s in zip(scene.names, scene.shapes)
    }
    kinds = sorted(type(s).__name__ for s in scene.shapes)
    assert kinds == ["Ball", "Ball", "Box"]
    by_kind = {}
    for s in scene.shapes:
        if isinstance(s, Box):
            by_kind["crate"] = s
        elif abs(s.radius - 0.3) < 1e-12:
            by_kind["post"] = s
        else:
            by_kind["ball"] = s
    assert shapes  # names exist
    _check_common_section(by_kind, 0.3)


def test_isolated_matches_in_process(tmp_path):
    path = tmp_path / "tiny.sdf"
    path.write_text(TINY_SDF)
    a = load_scene(path, planar_height=0.3)
    b = load_scene(path, planar_height=0.3, isolated=True)
    assert a.names == b.names
    for x, y in zip(a.shapes, b.shapes):
        assert type(x) is type(y)
        for f in x.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(x, f), getattr(y, f))
    with pytest.raises(InputError, match="no such file"):
        load_scene(tmp_path / "missing.sdf", isolated=True)


def test_isolated_survives_a_crash(tmp_path, monkeypatch):
    """A child that dies of a signal is answered with InputError, and this process lives."""
    fake = tmp_path / "crashing_python"
    fake.write_text("#!/bin/sh\nkill -SEGV $$\n")
    fake.chmod(0o755)
    monkeypatch.setattr(sys, "executable", str(fake))
    with pytest.raises(InputError, match=r"Drake crashed reading this file \(signal 11\)"):
        load_scene(tmp_path / "x.sdf", isolated=True)


# ---------------------------------------------------------------------------- bad files
def _one_line_error(path, **kw) -> InputError:
    with pytest.raises(InputError) as info:
        load_scene(path, **kw)
    e = info.value
    assert "\n" not in str(e)
    assert str(path) in str(e)
    return e


def test_missing_file(tmp_path):
    e = _one_line_error(tmp_path / "nothing.world")
    assert "no such file" in str(e)


def test_garbage_files(tmp_path):
    junk = tmp_path / "junk.sdf"
    junk.write_bytes(os.urandom(200).replace(b"<", b"x"))
    _one_line_error(junk)
    text = tmp_path / "notxml.world"
    text.write_text("this is not a world\n")
    assert "not well-formed XML" in str(_one_line_error(text))
    wrong_root = tmp_path / "html.sdf"
    wrong_root.write_text("<html><body/></html>")
    assert "root element <html>" in str(_one_line_error(wrong_root))
    bad_sdf = tmp_path / "bad.sdf"
    bad_sdf.write_text(
        '<sdf version="1.9"><model name="m"><static>1</static><link name="l"><collision '
        'name="c"><geometry><box><size>a b c</size></box></geometry></collision></link></model>'
        "</sdf>"
    )
    assert "Drake cannot parse it" in str(_one_line_error(bad_sdf))
    bad_urdf = tmp_path / "bad.urdf"
    bad_urdf.write_text(
        '<robot name="r"><link name="a"/><joint name="j" type="fixed">'
        '<parent link="nowhere"/><child link="a"/></joint></robot>'
    )
    assert "Drake cannot parse it" in str(_one_line_error(bad_urdf))
    suffix = tmp_path / "scene.txt"
    suffix.write_text("<sdf/>")
    assert "unknown scene file type" in str(_one_line_error(suffix))
    xz = tmp_path / "w.world.xz"
    xz.write_bytes(b"not xz data")
    assert "cannot be read" in str(_one_line_error(xz))


def _mesh_sdf(tmp_path, obj_text: str) -> Path:
    (tmp_path / "m.obj").write_text(obj_text)
    path = tmp_path / "mesh.sdf"
    path.write_text(
        '<sdf version="1.9"><model name="meshy" xmlns:drake="http://drake.mit.edu">'
        '<static>true</static><pose>1 2 0 0 0 0</pose><link name="l"><collision name="c">'
        "<geometry><mesh><uri>m.obj</uri><drake:declare_convex/></mesh></geometry></collision>"
        "</link></model></sdf>"
    )
    return path


def test_meshes(tmp_path):
    # an open box (no top): not closed, but its convex hull is the unit cube
    verts = "".join(f"v {x} {y} {z}\n" for z in (0, 1) for y in (0, 1) for x in (0, 1))
    faces = "f 1 2 6\nf 1 6 5\nf 2 4 8\nf 2 8 6\nf 4 3 7\nf 4 7 8\nf 3 1 5\nf 3 5 7\nf 1 3 4\n"
    path = _mesh_sdf(tmp_path, verts + faces + "f 1 4 2\n")
    scene = load_scene(path)
    (poly,) = scene.shapes
    assert isinstance(poly, Polytope)
    inside = np.array([1.5, 2.5, 0.5])
    assert np.all(poly.A @ inside < poly.b)
    assert np.max(poly.A @ [2.01, 2.5, 0.5] - poly.b) > 0
    (sec,) = load_scene(path, planar_height=0.5).shapes
    assert isinstance(sec, Polygon)
    np.testing.assert_allclose(
        sorted(map(tuple, sec.vertices)), [(1, 2), (1, 3), (2, 2), (2, 3)], atol=1e-12
    )
    # a flat mesh (one triangle): not a solid -> InputError naming the geometry
    flat = _mesh_sdf(tmp_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert "meshy" in str(_one_line_error(flat))
    # a mesh file that is garbage, and a missing one
    junk = _mesh_sdf(tmp_path, "garbage\n")
    _one_line_error(junk)
    (tmp_path / "m.obj").unlink()
    assert "does not exist" in str(_one_line_error(path))


def test_unrepresentable_sections_refused():
    tilted = (
        '<sdf version="1.9"><model name="leaning_post"><static>1</static>'
        '<pose>0 0 0.5 0.3 0 0</pose><link name="l"><collision name="c"><geometry><cylinder>'
        "<radius>0.1</radius><length>1</length></cylinder></geometry></collision></link></model>"
        "</sdf>"
    )
    with pytest.raises(InputError, match="leaning_post.*tilted cylinder"):
        load_scene_string(tilted, planar_height=0.2)
    assert len(load_scene_string(tilted)) == 1  # in 3-D it is fine
    with pytest.raises(InputError, match="fills the whole plane"):
        planar_section(HalfSpace([0, 0, 1], 0.0), -0.1, name="floor")
    with pytest.raises(InputError, match="planar_height"):
        load_scene_string(tilted, planar_height=float("nan"))


def test_section_formulas():
    """Sections checked against point membership on a grid (tilted box, lying capsule)."""
    rng = np.random.default_rng(3)
    from scipy.spatial.transform import Rotation

    R = Rotation.from_euler("xyz", [0.4, -0.3, 1.1]).as_matrix()
    box = Box([0.2, -0.1, 0.05], [1.0, 0.6, 0.8], R)
    poly = planar_section(box, 0.1)
    assert isinstance(poly, Polygon)
    pts = rng.uniform(-1.5, 1.5, size=(4000, 2))
    local = (np.c_[pts, np.full(len(pts), 0.1)] - box.center) @ R
    in_box = np.all(np.abs(local) <= box.size / 2, axis=1)
    v = poly.vertices
    edges = np.roll(v, -1, axis=0) - v
    cross = edges[:, 0][None] * (pts[:, None, 1] - v[None, :, 1]) - edges[:, 1][None] * (
        pts[:, None, 0] - v[None, :, 0]
    )
    in_poly = np.all(cross >= 0, axis=1)  # counter-clockwise: inside is on the left
    assert np.array_equal(in_box, in_poly)
    cap = planar_section(Capsule([0, 0, 0.2], [1, 1, 0.2], 0.3), 0.1)
    assert isinstance(cap, Capsule) and cap.radius == pytest.approx(math.sqrt(0.09 - 0.01))
    assert planar_section(Capsule([0, 0, 0], [0, 0, 1], 0.3), 1.2).radius == pytest.approx(
        math.sqrt(0.09 - 0.04)
    )
    assert planar_section(Ball([0, 0, 0], 1.0), 1.0) is None
