"""Occupancy maps (srhc_drake.world.occupancy): the ROS map_server format and a clearance that
never overstates the distance, checked against the exact distance to the rasterised squares."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.world.occupancy import ALLOWANCE_CELLS, load_occupancy_map, write_pgm

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "srhc_drake" / "scenario" / "data" / "maps" / "two_rooms.yaml"
FREE, OCC, UNK = 254, 0, 205
EPS = 1e-12  # rounding of the distances (metres); far below any allowance tested


def _write_map(
    tmp_path: Path,
    pixels: np.ndarray,
    *,
    resolution=0.1,
    origin=(0.0, 0.0, 0.0),
    name="m",
    **fields,
) -> Path:
    write_pgm(tmp_path / f"{name}.pgm", pixels)
    doc = {
        "image": f"{name}.pgm",
        "resolution": resolution,
        "origin": list(origin),
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    doc.update(fields)
    lines = [f"{k}: {v}" for k, v in doc.items() if v is not None]
    path = tmp_path / f"{name}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _exact_distance(image: np.ndarray, resolution: float, origin, points: np.ndarray):
    """Distance from world points to the union of the image's non-free pixels' squares and the
    outside of the image, computed directly from the pixels (independently of the module)."""
    h, w = image.shape
    x0, y0, yaw = origin
    c, s = math.cos(yaw), math.sin(yaw)
    rel = points - [x0, y0]
    u = rel[:, 0] * c + rel[:, 1] * s  # map frame
    v = -rel[:, 0] * s + rel[:, 1] * c
    rows, cols = np.nonzero(image != FREE)  # image row 0 is the top
    cx = (cols + 0.5) * resolution
    cy = (h - 1 - rows + 0.5) * resolution
    dx = np.maximum(np.abs(u[:, None] - cx[None]) - resolution / 2, 0.0)
    dy = np.maximum(np.abs(v[:, None] - cy[None]) - resolution / 2, 0.0)
    d = np.sqrt(dx**2 + dy**2).min(axis=1, initial=np.inf)
    border = np.minimum.reduce([u, w * resolution - u, v, h * resolution - v])
    inside = border >= 0
    return np.where(inside, np.minimum(d, np.maximum(border, 0.0)), 0.0)


@pytest.mark.parametrize("seed", range(6))
def test_clearance_never_overstates(tmp_path, seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(8, 40, size=2)
    image = np.full((h, w), FREE, dtype=np.uint8)
    # blobs of occupied and unknown cells plus scattered single cells
    for value, k in ((OCC, 4), (UNK, 2)):
        for _ in range(k):
            i, j = rng.integers(0, h), rng.integers(0, w)
            image[i : i + rng.integers(1, 6), j : j + rng.integers(1, 6)] = value
    image[rng.random((h, w)) < 0.03] = OCC
    resolution = float(rng.uniform(0.02, 0.5))
    origin = (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)), float(rng.uniform(-3, 3)))
    m = load_occupancy_map(_write_map(tmp_path, image, resolution=resolution, origin=origin))
    # points in and a little around the map (world frame)
    local = rng.uniform(-0.1, 1.1, size=(3000, 2)) * [w * resolution, h * resolution]
    c, s = math.cos(origin[2]), math.sin(origin[2])
    pts = local @ np.array([[c, s], [-s, c]]) + origin[:2]
    got = m.clearance(pts)
    exact = _exact_distance(image, resolution, origin, pts)
    assert got.shape == (len(pts),)
    assert np.all(got <= exact + EPS), float(np.max(got - exact))
    assert np.all(exact - got <= ALLOWANCE_CELLS * resolution + EPS)
    assert m.allowance == pytest.approx(1.5 * math.sqrt(2) * resolution)
    # the bound is not vacuous: far from obstacles it is close to the distance
    far = exact > 3 * resolution
    if far.any():
        assert np.median(exact[far] - got[far]) < resolution


def test_clearance_of_a_rasterised_disc(tmp_path):
    """A disc of radius 1 m rasterised at 0.05 m (a pixel is occupied if its centre is in it)."""
    r, n = 0.05, 100
    centres = (np.arange(n) + 0.5) * r
    X, Y = np.meshgrid(centres, centres[::-1])  # image row 0 at the top
    image = np.where((X - 2.5) ** 2 + (Y - 2.5) ** 2 <= 1.0, OCC, FREE).astype(np.uint8)
    m = load_occupancy_map(_write_map(tmp_path, image, resolution=r, origin=(-2.5, -2.5, 0.0)))
    rng = np.random.default_rng(11)
    pts = rng.uniform(-2.5, 2.5, size=(4000, 2))
    got = m.clearance(pts)
    exact = _exact_distance(image, r, (-2.5, -2.5, 0.0), pts)
    assert np.all(got <= exact + EPS)
    assert np.all(exact - got <= m.allowance + EPS)
    # and relative to the disc itself, up to the rasterisation (half a pixel diagonal)
    disc = np.maximum(np.hypot(pts[:, 0], pts[:, 1]) - 1.0, 0.0)
    border = np.min(np.c_[pts + 2.5, 2.5 - pts], axis=1)
    true = np.minimum(disc, border)
    assert np.all(got <= true + r * math.sqrt(0.5) + EPS)


def test_shipped_two_rooms():
    m = load_occupancy_map(SHIPPED)
    assert m.shape == (93, 213) and m.resolution == 0.05
    assert set(np.unique(m.state)) == {-1, 0, 1}
    # the door (y in [1.65, 2.65] at x = 5.225) is passable; a wall is not
    door, wall = m.clearance(np.array([[5.225, 2.15], [5.225, 0.5]]))
    assert 0.5 - m.allowance <= door <= 0.5
    assert wall == 0.0
    # the boxes cover exactly the blocked cells
    boxes = m.occupied_boxes()
    area = sum(float(np.prod(b.size)) for b in boxes)
    assert area == pytest.approx(len(m.blocked_cells()) * m.resolution**2)
    assert len(m.occupied_boxes(merge=False)) == len(m.blocked_cells())
    assert len(boxes) < len(m.blocked_cells()) / 4


def test_negate_and_png_agree(tmp_path):
    from PIL import Image

    rng = np.random.default_rng(5)
    image = rng.choice(np.array([FREE, OCC, UNK], dtype=np.uint8), size=(12, 17), p=[0.7, 0.2, 0.1])
    a = load_occupancy_map(_write_map(tmp_path, image, name="a"))
    b = load_occupancy_map(_write_map(tmp_path, 255 - image, name="b", negate=1))
    np.testing.assert_array_equal(a.state, b.state)
    rgb = np.repeat(image[:, :, None], 3, axis=2)
    Image.fromarray(rgb).save(tmp_path / "c.png")
    path = _write_map(tmp_path, image, name="c")
    path.write_text(path.read_text().replace("c.pgm", "c.png"))
    c = load_occupancy_map(path)
    np.testing.assert_array_equal(a.state, c.state)
    # row 0 of the state is the bottom of the image
    np.testing.assert_array_equal(a.state[0] == 1, image[-1] == OCC)


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "fields, field, message",
    [
        ({"resolution": "abc"}, "m.yaml.resolution", "must be a number"),
        ({"resolution": -0.1}, "m.yaml.resolution", "must be positive"),
        ({"resolution": None}, "m.yaml.resolution", "missing"),
        ({"occupied_thresh": 1.5}, "m.yaml.occupied_thresh", r"\[0, 1\]"),
        ({"free_thresh": -0.1}, "m.yaml.free_thresh", r"\[0, 1\]"),
        ({"free_thresh": 0.9}, "m.yaml.free_thresh", "must not exceed"),
        ({"negate": 2}, "m.yaml.negate", "0 or 1"),
        ({"origin": "[1, 2]"}, "m.yaml.origin", "3 numbers"),
        ({"mode": "raw"}, "m.yaml.mode", "trinary"),
        ({"image": "nothere.pgm"}, "m.yaml.image", "no such file"),
    ],
)
def test_bad_fields(tmp_path, fields, field, message):
    path = _write_map(tmp_path, np.full((4, 5), FREE, dtype=np.uint8), **fields)
    with pytest.raises(InputError, match=message) as info:
        load_occupancy_map(path)
    assert info.value.field.startswith(field)
    assert "\n" not in str(info.value)


def test_bad_images(tmp_path):
    path = _write_map(tmp_path, np.full((6, 7), FREE, dtype=np.uint8))
    pgm = tmp_path / "m.pgm"
    data = pgm.read_bytes()
    pgm.write_bytes(data[:-5])  # truncated: wrong size for its header
    with pytest.raises(InputError, match="header says 7x6") as info:
        load_occupancy_map(path)
    assert info.value.field.startswith("m.yaml.image")
    pgm.write_bytes(b"P5\n7 x\n255\n" + data[-42:])
    with pytest.raises(InputError, match="bad PGM header"):
        load_occupancy_map(path)
    pgm.write_bytes(b"\x89garbage" * 10)
    with pytest.raises(InputError, match="not a readable image"):
        load_occupancy_map(path)
    with pytest.raises(InputError, match="no such file"):
        load_occupancy_map(tmp_path / "none.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(InputError, match="mapping"):
        load_occupancy_map(tmp_path / "list.yaml")
