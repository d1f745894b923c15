"""Meshcat tests (srhc_drake/viz/meshcat_view.py): the live scene through Meshcat's own websocket
interface, and the standalone HTML replay rendered by headless Chromium."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams

from srhc_drake.diagrams.builder import simulate
from srhc_drake.scenario import load_scenario
from srhc_drake.viz.meshcat_view import ROOT


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper_fig2")


def _scene_messages(port: int) -> list[dict]:
    """Connect as a browser would (ws://localhost:PORT) and collect the msgpack'd commands that
    Meshcat sends to bring a new client up to date with the scene."""
    msgpack = pytest.importorskip("msgpack")
    websocket = pytest.importorskip("websocket")
    ws = websocket.create_connection(f"ws://localhost:{port}", timeout=10)
    ws.settimeout(1.5)
    msgs = []
    try:
        while True:
            m = ws.recv()
            if isinstance(m, bytes):
                msgs.append(msgpack.unpackb(m, raw=False, strict_map_key=False))
    except websocket.WebSocketTimeoutException:
        pass
    finally:
        ws.close()
    return msgs


def _html_messages(html: str) -> list[dict]:
    """The msgpack'd commands that a ``Meshcat.StaticHtml()`` page replays into its viewer (each
    embedded as ``fetch("data:application/octet-binary;base64,…")``), decoded."""
    import base64
    import re

    msgpack = pytest.importorskip("msgpack")
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [msgpack.unpackb(base64.b64decode(b), raw=False, strict_map_key=False) for b in blobs]


def _animation_tracks(msgs: list[dict]) -> dict:
    """``{(path, track name): [(frame, value), …]}`` of the last ``set_animation`` command."""
    anims = [m for m in msgs if m.get("type") == "set_animation"]
    assert anims, "no animation recorded"
    return {
        (a["path"], t["name"]): [(k["time"], k["value"]) for k in t["keys"]]
        for a in anims[-1]["animations"]
        for t in a["clip"]["tracks"]
    }


def test_live_scene_has_robot_circles_and_robot_moved(scenario):
    mc = Meshcat(MeshcatParams(host="localhost"))
    r = simulate(scenario, 3, meshcat=mc, t_max=1.0)
    msgs = _scene_messages(mc.port())
    objects = {m["path"] for m in msgs if m.get("type") == "set_object"}
    assert f"{ROOT}/robot" in objects
    assert f"{ROOT}/workspace" in objects
    assert {f"{ROOT}/obstacles/0", f"{ROOT}/obstacles/1"} <= objects
    for k in range(scenario.planner.horizon):  # ε and R circles of the planned horizon
        assert f"{ROOT}/domains/{k}/eps" in objects and f"{ROOT}/domains/{k}/R" in objects
    assert f"{ROOT}/trajectory" in objects
    tf = [m for m in msgs if m.get("type") == "set_transform" and m["path"] == f"{ROOT}/robot"]
    assert tf
    p = np.asarray(tf[-1]["matrix"], dtype=float).reshape(4, 4).T[:3, 3]  # column-major
    shown = np.array([p[0], p[2]])  # 2-D scenes lie in the x–z plane
    start = scenario.start_array
    assert np.linalg.norm(shown - start) > 1e-3  # the robot moved
    # it is drawn at the last published state (periodic publish at 30 Hz)
    i = np.searchsorted(r.t, np.floor(r.t[-1] * 30) / 30 - 1e-9)
    assert np.min(np.linalg.norm(r.x[max(0, i - 2) :] - shown, axis=1)) < 1e-9
    # the active domain's highlight is visible
    vis = [m for m in msgs if m.get("type") == "set_property" and m.get("property") == "visible"]
    assert any(m["path"].endswith("/active") and m["value"] is True for m in vis)


def test_sampled_run_at_100hz_is_live_with_its_samples(scenario):
    """The sampled-data diagram at 100 Hz (the design for u_max = 10) on Meshcat: the robot
    moves, the design's domains are drawn as they become active, and the sampled states are a
    point cloud at /srhc/samples (also in the replay: the recording is published)."""
    from srhc_drake.diagrams.sampled import simulate_sampled

    mc = Meshcat(MeshcatParams(host="localhost"))
    r = simulate_sampled(scenario, 0, rate_hz=100.0, u_max=10.0, meshcat=mc, t_max=1.0, record=True)
    msgs = _scene_messages(mc.port())
    objects = {m["path"] for m in msgs if m.get("type") == "set_object"}
    assert {f"{ROOT}/robot", f"{ROOT}/samples", f"{ROOT}/domains/0/eps"} <= objects
    cloud = [m for m in msgs if m.get("type") == "set_object" and m["path"] == f"{ROOT}/samples"]
    assert r.sample_x.shape[0] == 101  # t = 0, 0.01, ..., 1.0
    pos = cloud[-1]["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    xyz = np.frombuffer(pos.data, dtype=np.float32).reshape(-1, 3)  # (x₁, 0, x₂) per sample
    assert np.allclose(xyz[:, [0, 2]], r.sample_x, atol=1e-5) and np.all(xyz[:, 1] == 0)
    assert len(mc.StaticHtml()) > 10_000


def _screenshot(page, tmp_path):
    """Headless Chromium's 800 × 600 screenshot of an HTML page as an (H, W, 3) int array."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium is not installed (Debian package `chromium`)")
    PIL = pytest.importorskip("PIL.Image")
    png = tmp_path / "shot.png"
    cmd = [
        exe,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        "--window-size=800,600",
        "--virtual-time-budget=8000",
        f"--screenshot={png}",
        f"file://{page}",
    ]
    try:
        subprocess.run(cmd, capture_output=True, timeout=90, check=False)
    except subprocess.TimeoutExpired:
        pytest.skip("chromium did not finish within 90 s")
    if not png.is_file():
        pytest.skip("chromium produced no screenshot here")
    return np.asarray(PIL.open(png).convert("RGB"), dtype=int)


def _scene_box(img):
    """Rows and columns of the drawn scene: the pixels that are not the white page (the
    "Open Controls" bar at the top right is Meshcat's, not the scene's)."""
    drawn = np.any(img < 235, axis=-1)
    drawn[:30, 540:] = False
    rows, cols = np.nonzero(drawn)
    return rows.min(), rows.max(), cols.min(), cols.max()


def _assert_framed(img):
    """The scene lies inside the screenshot (it touches no edge, so nothing is clipped), it is
    centred, and it fills a good part of the page (not a corner, not a dot)."""
    h, w = img.shape[:2]
    r0, r1, c0, c1 = _scene_box(img)
    assert r0 > 2 and c0 > 2 and r1 < h - 3 and c1 < w - 3, (r0, r1, c0, c1)
    assert abs((r0 + r1) / 2 - h / 2) < 0.15 * h and abs((c0 + c1) / 2 - w / 2) < 0.15 * w
    assert max((r1 - r0) / h, (c1 - c0) / w) > 0.5


def test_html_replay_renders_in_headless_chromium(scenario, tmp_path):
    from srhc_drake.diagrams.builder import build_navigation_diagram

    mc = Meshcat(MeshcatParams(host="localhost"))
    nav = build_navigation_diagram(scenario, meshcat=mc)
    simulate(scenario, 5, nav=nav, t_max=1.0, record=True)
    page = nav.visualizer.save_html(tmp_path / "replay.html")
    img = _screenshot(page, tmp_path)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    red = (r > 150) & (g < 90) & (b < 90)  # ε circles
    blue = (b > 150) & (r < 120)  # robot, trajectory, goal, active domain
    dark = (r < 90) & (g < 90) & (b < 90)  # obstacles and workspace boundary
    assert red.sum() > 50 and blue.sum() > 50 and dark.sum() > 50
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20  # not a blank page
    _assert_framed(img)


def test_replay_of_a_whole_run_is_framed_in_2d_and_3d(tmp_path):
    """``srhc run``'s replay (recorded without a live server) frames the plan and the path:
    top-down in 2-D, a clean perspective in 3-D (no grey background planes)."""
    from srhc_drake.cli.main import main

    for name in ("paper_fig2", "sphere_world_3d"):
        out = tmp_path / name
        assert main(["run", name, "--seed", "0", "--out", str(out), "--progress", "off"]) == 0
        img = _screenshot(out / "replay.html", tmp_path)
        _assert_framed(img)
        if name == "sphere_world_3d":  # the page around the scene is white, not Meshcat's grey box
            h, w = img.shape[:2]
            corners = [
                img[5:40, 5:40],
                img[h - 40 : h - 5, 5:40],
                img[h - 40 : h - 5, w - 40 : w - 5],
            ]
            assert all(c.mean() > 240 for c in corners)


def test_replay_at_a_rate_with_sensing_shows_unknown_faint_known_solid(tmp_path):
    """``srhc run`` on the sampled-data design with sensing (``sensing_wall_rate_2d``, seed 0,
    recorded without a live server): 8 s into the replay of the 10 s run, the four obstacles the
    planner knows by then (sensed at 1.6–6.1 s) are solid dark discs, the rest of the wall is
    faint grey, and the green sensing circle is drawn around the robot."""
    import json

    from srhc_drake.cli.main import main

    out = tmp_path / "run"
    argv = ["run", "sensing_wall_rate_2d", "--seed", "0", "--out", str(out), "--progress", "off"]
    assert main(argv) == 0
    assert json.loads((out / "report.json").read_text())["sensing"]["known_obstacles"] == 4
    img = _screenshot(out / "replay.html", tmp_path)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    dark = (r < 90) & (g < 90) & (b < 90)  # known obstacles (and the thin workspace arc)
    dark[:30, 540:] = False  # Meshcat's black "Open Controls" bar
    grey = (np.abs(r - g) < 12) & (np.abs(g - b) < 12) & (r > 160) & (r < 215)  # faint ones
    green = (g - r > 50) & (g > 120) & (b < 150)  # the sensing circle
    # four discs of about 1500 pixels each (a few hundred dark pixels with none known)
    assert dark.sum() > 3000 and grey.sum() > 4000 and green.sum() > 200
