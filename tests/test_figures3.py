"""Figure defects of the third review (issue 26, item 1), each checked from the figure's data:
the BARN grid's legend, outside every panel; the run figure's view holding every outer circle it
draws; the replay page's scene inside its frame; the diagram SVG's labels inside their boxes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_barn_figure_has_a_legend_outside_the_panels():
    """`srhc barn --png` had no legend: posts, plan domains, the reference path (published, not
    the path flown), start and goal are named, in one legend that covers no panel."""
    from srhc_drake.analysis.studies.barn import barn_figure

    rows = [
        {"world": w, "plan": [[0.0, 3.0, 1.0, 0.25], [0.0, 5.0, 1.2, 0.3]], "success": 1.0,
         "score": 0.5}
        for w in (0, 1)
    ]  # fmt: skip
    fig = barn_figure({"rows": rows})
    assert len(fig.legends) == 1
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    for word in ("post", "outer circle", "ε", "reference path", "not flown", "start", "goal"):
        assert any(word in t for t in texts), (word, texts)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    box = fig.legends[0].get_window_extent(r)
    for ax in fig.axes:
        assert not _overlaps(box, ax.get_window_extent(r))
    plt.close(fig)


def test_run_figure_view_holds_every_outer_circle(tmp_path, monkeypatch):
    """`srhc run paper_fig2 --seed 0 --t-max 0.5` (a run stopped in its second domain): the view
    was zoomed to the domains the run entered, so the outer circles of the plan's later domains,
    drawn too, were cut by the edge of the view."""
    from srhc_drake.cli.main import main
    from srhc_drake.core import outputs

    figs = []
    real = outputs.save_figure

    def keep(fig, path, *a, **k):
        figs.append(fig)
        return real(fig, path, *a, **k)

    monkeypatch.setattr(outputs, "save_figure", keep)
    monkeypatch.setattr(plt, "close", lambda *a: None)
    main(["run", "paper_fig2", "--seed", "0", "--t-max", "0.5", "--out", str(tmp_path)])
    (ax,) = [a for a in figs[0].axes if a.get_xlabel() == "x [m]"]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) >= 6  # the plan's six outer circles at least
    for ln in dashed:
        xy = ln.get_xydata()
        assert x0 <= xy[:, 0].min() and xy[:, 0].max() <= x1, (ln, (x0, x1))
        assert y0 <= xy[:, 1].min() and xy[:, 1].max() <= y1, (ln, (y0, y1))


def _screenshot(page, tmp_path, size):
    """Headless Chromium's screenshot (``size`` = (width, height)) of an HTML page as an
    (H, W, 3) int array (WebGL through SwiftShader, as in tests/test_meshcat.py)."""
    import shutil
    import subprocess

    import pytest

    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium is not installed (Debian package `chromium`)")
    PIL = pytest.importorskip("PIL.Image")
    png = tmp_path / f"shot_{size[0]}.png"
    cmd = [
        exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}", "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader", f"--window-size={size[0]},{size[1]}", "--hide-scrollbars",
        "--virtual-time-budget=8000", f"--screenshot={png}", f"file://{page}",
    ]  # fmt: skip
    try:
        subprocess.run(cmd, capture_output=True, timeout=90, check=False)
    except subprocess.TimeoutExpired:
        pytest.skip("chromium did not finish within 90 s")
    if not png.is_file():
        pytest.skip("chromium produced no screenshot here")
    return np.asarray(PIL.open(png).convert("RGB"), dtype=int)


def test_sensing_replay_frames_the_whole_workspace():
    """The sensing replay (sensing_wall_2d) draws the workspace circle and the unknown wall; its
    2-D view (Meshcat's orthographic extents) framed only the start–goal corridor, so the
    circle's top and bottom touched the frame. The view holds the workspace disc with a margin."""
    from srhc_drake.diagrams.builder import build_navigation_diagram
    from srhc_drake.scenario import load_scenario
    from srhc_drake.viz.meshcat_view import DeferredMeshcat

    sc = load_scenario("sensing_wall_2d")
    nav = build_navigation_diagram(sc, meshcat=DeferredMeshcat())
    x0, x1, y0, y1 = nav.visualizer.view
    (cx, cy), r = np.asarray(sc.workspace_center, float), float(sc.workspace.radius)
    margin = 0.05 * r
    assert x0 < cx - r - margin and cx + r + margin < x1
    assert y0 < cy - r - margin and cy + r + margin < y1


def test_sensing_replay_sits_inside_the_page_at_two_sizes(tmp_path):
    """`srhc run sensing_wall_2d --seed 0`: at 800 × 600 and at 1280 × 960 the drawn scene (every
    pixel that is not the white page, but Meshcat's "Open Controls" bar) keeps 2 % of the page
    clear on every side."""
    from srhc_drake.cli.main import main

    out = tmp_path / "run"
    main(["run", "sensing_wall_2d", "--seed", "0", "--out", str(out), "--progress", "off"])
    for w, h in ((800, 600), (1280, 960)):
        img = _screenshot(out / "replay.html", tmp_path, (w, h))
        drawn = np.any(img < 235, axis=-1)
        drawn[: int(0.04 * h), int(0.68 * w) :] = False  # the controls bar
        rows, cols = np.nonzero(drawn)
        assert rows.size > 1000  # a scene, not a blank page
        assert rows.min() > 0.02 * h and rows.max() < 0.98 * h, (w, rows.min(), rows.max())
        assert cols.min() > 0.02 * w and cols.max() < 0.98 * w, (w, cols.min(), cols.max())


def test_diagram_svg_names_what_flows_through_every_port(tmp_path):
    """`srhc diagram paper_fig2 --svg` (rasterised and looked at): the boxes of Drake's
    Multiplexer, AffineSystem, Demultiplexer and Integrator read u0 / u1 / y0 / y1, and the page
    title was Graphviz's "_13". Every port now reads what flows through it, the title is the
    diagram's name, and every text lies inside the picture (none cut)."""
    import re
    import shutil
    import xml.etree.ElementTree as ET

    import pytest

    from srhc_drake.cli.main import main

    if shutil.which("dot") is None:
        pytest.skip("Graphviz `dot` is not installed")
    svg = tmp_path / "d.svg"
    assert main(["diagram", "paper_fig2", "--svg", str(svg)]) == 0
    root = ET.parse(svg).getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    texts = [t.text or "" for t in root.iter("{http://www.w3.org/2000/svg}text")]
    assert not [t for t in texts if re.fullmatch(r"[uy]\d", t.strip())], texts
    for label in ("[u; w]", "½ uᵀa⁻¹u", "energy", "command"):
        assert label in texts
    assert root.find("s:g/s:title", ns).text == "srhc_navigation_paper_fig2"
    _, _, w, h = (float(v) for v in root.get("viewBox").split())
    g = root.find("s:g", ns)
    dx, dy = (float(v) for v in re.search(r"translate\(([-\d.]+) ([-\d.]+)\)",
                                          g.get("transform")).groups())  # fmt: skip
    for t in root.iter("{http://www.w3.org/2000/svg}text"):
        x, y = float(t.get("x")) + dx, float(t.get("y")) + dy
        assert 0 <= x <= w and 0 <= y <= h, (t.text, x, y)
