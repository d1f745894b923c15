"""Occupancy grid maps in the ROS ``map_server`` format, and a clearance that never overstates.

**The format** (ROS ``map_server`` / Nav2 ``map_io``): a YAML file with

- ``image``: the image file (PGM, PNG, ...), relative to the YAML file;
- ``resolution``: metres per pixel;
- ``origin``: ``[x, y, yaw]``, the pose of the lower-left corner of the lower-left pixel;
- ``negate``: 0 or 1; ``occupied_thresh`` and ``free_thresh`` in ``[0, 1]``;
- ``mode`` (optional): ``trinary`` (the default) or ``scale``; both classify a pixel the same way
  here (a ``scale`` map's intermediate values count as not free).

A pixel of grey value ``v`` (the mean of the colour channels, scaled to 0..255) has occupancy
probability ``p = (255 - v) / 255`` (``p = v / 255`` when ``negate``); it is *occupied* when
``p > occupied_thresh``, *free* when ``p < free_thresh`` and *unknown* otherwise (and when its alpha
is 0). Image row 0 is the top of the map. **Unknown cells, and everything outside the image, count
as occupied**: a robot may not assume free space it has not seen.

**The clearance.** Let ``O`` be the union of the closed occupied squares (cells of side ``r``, the
resolution, including unknown cells and the outside of the map) and ``d(q) = dist(q, O)``. The
exact Euclidean distance transform of the grid (``scipy.ndimage.distance_transform_edt``, on the
grid padded by one ring of unknown cells, which is exact for the outside: the nearest point of
the outside lies on the map's border, which the ring covers) gives at each cell centre ``c`` the
distance ``E(c)`` to the nearest occupied cell *centre*. Every point of a square is within
``r √2 / 2`` of its centre and the centre is in the square, so

    E(c) - r √2/2  <=  d(c)  <=  E(c).

``d`` is 1-Lipschitz, so for each of the four cell centres ``c_i`` around a query point ``q``
(bilinear stencil), ``d(q) >= d(c_i) - |q - c_i|``, and the clearance returned is

    clearance(q) = max(0, max_i [E(c_i) - r √2/2 - |q - c_i|])  <=  d(q).

It is never more than the true distance, and never less than ``d(q) - (3/2) √2 r``: for the
nearest centre ``c`` (``|q - c| <= r √2/2``), ``E(c) >= d(c) >= d(q) - |q - c|``, so the term of
``c`` is at least ``d(q) - 2|q - c| - r √2/2``. The allowance is thus at most ``2.12 r`` (stated as
``OccupancyMap.allowance``); ``tests/test_occupancy.py`` checks both bounds against the exact
point-to-square distance on random points. A clearance of 0 means the point may be in, or
touching, an occupied or unknown cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.world.shapes import Box

__all__ = ["OccupancyMap", "load_occupancy_map", "read_image", "write_pgm"]

#: worst case of ``d(q) - clearance(q)`` in cells: (3/2) sqrt(2)
ALLOWANCE_CELLS = 1.5 * math.sqrt(2.0)


# ----------------------------------------------------------------------------------- images
def _pgm_tokens(data: bytes, count: int, where: str) -> tuple[list[bytes], int]:
    """The first ``count`` whitespace-separated header tokens (``#`` comments skipped)."""
    tokens: list[bytes] = []
    i, n = 0, len(data)
    while len(tokens) < count:
        while i < n and data[i : i + 1].isspace():
            i += 1
        if i < n and data[i : i + 1] == b"#":
            while i < n and data[i : i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        j = i
        while j < n and not data[j : j + 1].isspace() and data[j : j + 1] != b"#":
            j += 1
        if j == i:
            raise InputError(where, "truncated PGM header")
        tokens.append(data[i:j])
        i = j
    return tokens, i


def _read_pgm(data: bytes, where: str) -> np.ndarray:
    """A PGM (P5 binary or P2 text) as a float array of grey values scaled to 0..255."""
    magic = data[:2]
    tokens, end = _pgm_tokens(data, 4, where)
    try:
        width, height, maxval = (int(t) for t in tokens[1:4])
    except ValueError:
        header = b" ".join(tokens).decode(errors="replace")
        raise InputError(where, f"bad PGM header {header!r}") from None
    if width <= 0 or height <= 0 or not 0 < maxval < 65536:
        raise InputError(where, f"bad PGM size {width}x{height} or maxval {maxval}")
    if magic == b"P5":
        start = end + 1  # exactly one whitespace byte after maxval
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype("u1")
        expected = width * height * dtype.itemsize
        body = data[start:]
        if len(body) < expected:
            raise InputError(
                where,
                f"PGM data has {len(body)} bytes, its header says {width}x{height} "
                f"({expected} bytes)",
            )
        pixels = np.frombuffer(body[:expected], dtype=dtype).astype(float)
    else:
        try:
            values = [int(t) for t in data[end:].split()]
        except ValueError:
            raise InputError(where, "non-numeric PGM (P2) pixel values") from None
        if len(values) != width * height:
            raise InputError(
                where,
                f"PGM has {len(values)} pixels, its header says {width}x{height} "
                f"({width * height})",
            )
        pixels = np.array(values, dtype=float)
    if pixels.max(initial=0) > maxval:
        raise InputError(where, f"PGM pixel values exceed maxval {maxval}")
    return (pixels * (255.0 / maxval)).reshape(height, width)


def read_image(path: str | Path, *, field: str = "image") -> tuple[np.ndarray, np.ndarray]:
    """``(grey, transparent)`` of an image: grey values 0..255 (mean of the colour channels) and
    a boolean mask of fully transparent pixels. PGM is parsed here; other formats by Pillow."""
    path = Path(path)
    where = f"{field} ({path})"
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(where, "no such file") from None
    except OSError as e:
        raise InputError(where, f"cannot be read: {e}") from None
    if data[:2] in (b"P5", b"P2"):
        grey = _read_pgm(data, where)
        return grey, np.zeros(grey.shape, dtype=bool)
    try:
        import io

        from PIL import Image

        with Image.open(io.BytesIO(data)) as img:
            img.load()
            mode = img.mode
            if mode in ("I;16", "I;16B", "I"):
                arr = np.asarray(img, dtype=float)
                arr = arr * (255.0 / max(arr.max(initial=0), 1.0)) if mode == "I" else arr / 257
                return arr, np.zeros(arr.shape, dtype=bool)
            rgba = np.asarray(img.convert("RGBA"), dtype=float)
    except InputError:
        raise
    except Exception as e:
        raise InputError(where, f"not a readable image: {type(e).__name__}: {e}") from None
    if mode in ("L", "LA", "1"):
        grey = rgba[..., 0]
    else:
        grey = rgba[..., :3].mean(axis=2)
    return grey, rgba[..., 3] == 0


def write_pgm(path: str | Path, grey: np.ndarray) -> None:
    """Write a 2-D array of 0..255 integers as a binary PGM (P5); row 0 is the top."""
    grey = np.asarray(grey)
    if grey.ndim != 2 or grey.min() < 0 or grey.max() > 255:
        raise InputError("grey", "must be a 2-D array of values in 0..255")
    h, w = grey.shape
    Path(path).write_bytes(f"P5\n{w} {h}\n255\n".encode() + grey.astype(np.uint8).tobytes())


# -------------------------------------------------------------------------------------- map
@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """An occupancy grid with a clearance that never overstates the distance to its obstacles.

    ``state[i, j]`` is the cell in row ``i`` from the **bottom** and column ``j`` (``y`` grows
    with ``i``): 0 free, 1 occupied, -1 unknown. Cell ``(i, j)`` is the square
    ``[j r, (j + 1) r] x [i r, (i + 1) r]`` of the map frame, placed in the world by ``origin``
    ``(x, y, yaw)``.
    """

    state: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    source: str = "<array>"
    _edt: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        from scipy.ndimage import distance_transform_edt

        state = np.asarray(self.state, dtype=np.int8)
        if state.ndim != 2 or state.size == 0:
            raise InputError("state", "must be a nonempty 2-D array")
        if not np.isin(state, (-1, 0, 1)).all():
            raise InputError("state", "values must be 0 (free), 1 (occupied) or -1 (unknown)")
        if not (isinstance(self.resolution, int | float) and self.resolution > 0):
            raise InputError("resolution", f"must be positive, got {self.resolution!r}")
        object.__setattr__(self, "resolution", float(self.resolution))
        state.setflags(write=False)
        object.__setattr__(self, "state", state)
        blocked = np.ones((state.shape[0] + 2, state.shape[1] + 2), dtype=bool)
        blocked[1:-1, 1:-1] = state != 0  # unknown counts as occupied; the ring is the outside
        # exact Euclidean distance from each cell centre to the nearest blocked cell centre
        edt = distance_transform_edt(~blocked, sampling=self.resolution)
        object.__setattr__(self, "_edt", edt)

    # ---------------------------------------------------------------------------- geometry
    @property
    def shape(self) -> tuple[int, int]:
        return self.state.shape

    @property
    def allowance(self) -> float:
        """The most by which ``clearance`` may understate the distance: (3/2) √2 · resolution."""
        return ALLOWANCE_CELLS * self.resolution

    @property
    def extent(self) -> tuple[float, float]:
        """Width and height of the map (metres)."""
        rows, cols = self.state.shape
        return cols * self.resolution, rows * self.resolution

    def _rotation(self) -> np.ndarray:
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        return np.array([[c, -s], [s, c]])

    def to_map(self, points: np.ndarray) -> np.ndarray:
        """World points (m, 2) in the map frame (origin at the lower-left corner, axes of the
        image)."""
        pts = np.asarray(points, dtype=float)
        return (pts - np.array(self.origin[:2])) @ self._rotation()

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """Map-frame points (m, 2) in the world frame."""
        return np.asarray(points, dtype=float) @ self._rotation().T + np.array(self.origin[:2])

    def blocked_cells(self) -> np.ndarray:
        """``(k, 2)`` integer ``(i, j)`` of the occupied and unknown cells."""
        return np.argwhere(self.state != 0)

    def occupied_boxes(self, *, include_unknown: bool = True, merge: bool = True) -> list[Box]:
        """The occupied (and by default unknown) cells as 2-D ``Box`` es in world coordinates.

        ``merge``: each horizontal run of cells of a row as one box (the same union, fewer boxes,
        for figures). The outside of the map, also counted as occupied, is not included.
        """
        mask = (self.state == 1) | (include_unknown & (self.state == -1))
        r = self.resolution
        rot = self._rotation()
        boxes = []
        for i in range(mask.shape[0]):
            row = np.concatenate([[False], mask[i], [False]])
            starts = np.flatnonzero(row[1:] & ~row[:-1])
            stops = np.flatnonzero(~row[1:] & row[:-1])
            for a, b in zip(starts, stops):
                runs = [(a, b)] if merge else [(j, j + 1) for j in range(a, b)]
                for j0, j1 in runs:
                    center = self.to_world(np.array([[(j0 + j1) * r / 2, (i + 0.5) * r]]))[0]
                    boxes.append(Box(center, np.array([(j1 - j0) * r, r]), rot))
        return boxes

    # --------------------------------------------------------------------------- distances
    def clearance(self, points: np.ndarray) -> np.ndarray:
        """A lower bound of the distance from each point (m, 2) to the occupied, unknown or
        outside cells: ``max(0, max_i [E(c_i) - r√2/2 - |q - c_i|])`` over the four cell centres
        around ``q`` (module docstring). Never more than the true distance; at most
        ``allowance`` less."""
        q = self.to_map(np.atleast_2d(points))
        if q.ndim != 2 or q.shape[1] != 2:
            raise InputError("points", f"must be an (m, 2) array, got shape {np.shape(points)}")
        r = self.resolution
        rows, cols = self.state.shape
        # padded-grid index of the centre at or below-left of q: centre of padded cell (a, b)
        # is ((b - 1 + 0.5) r, (a - 1 + 0.5) r) in the map frame
        fb = np.floor(q[:, 0] / r - 0.5).astype(np.int64) + 1
        fa = np.floor(q[:, 1] / r - 0.5).astype(np.int64) + 1
        best = np.full(len(q), -np.inf)
        half_diag = r * math.sqrt(0.5)
        for da in (0, 1):
            for db in (0, 1):
                a = np.clip(fa + da, 0, rows + 1)
                b = np.clip(fb + db, 0, cols + 1)
                centre = np.column_stack([(b - 0.5) * r, (a - 0.5) * r])
                term = self._edt[a, b] - half_diag - np.linalg.norm(q - centre, axis=1)
                best = np.maximum(best, term)
        inside = (q[:, 0] >= 0) & (q[:, 0] <= cols * r) & (q[:, 1] >= 0) & (q[:, 1] <= rows * r)
        out = np.maximum(best, 0.0)
        out[~inside] = 0.0
        return out


# ------------------------------------------------------------------------------------ YAML
def _number(doc: dict, key: str, where: str) -> float:
    if key not in doc:
        raise InputError(f"{where}.{key}", "missing")
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where}.{key}", f"must be a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise InputError(f"{where}.{key}", f"must be finite, got {value!r}")
    return float(value)


def load_occupancy_map(yaml_path: str | Path) -> OccupancyMap:
    """Read a ROS ``map_server`` map (YAML + image) as an :class:`OccupancyMap`.

    Raises ``InputError`` naming the field (``map.yaml.resolution``, ``image (...)``, ...) for a
    missing or malformed YAML, a missing or unreadable image, a PGM whose data does not match
    its header, a non-numeric or non-positive resolution, an origin that is not three numbers,
    thresholds outside ``[0, 1]`` or ``free_thresh > occupied_thresh``, ``negate`` not 0 or 1, an
    unknown ``mode``.
    """
    import yaml

    path = Path(yaml_path)
    where = path.name
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(str(path), "no such file") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        msg = " ".join(str(e).split())
        raise InputError(str(path), f"not a readable YAML file: {msg[:200]}") from None
    if not isinstance(doc, dict):
        raise InputError(str(path), "must be a YAML mapping with image, resolution, origin, ...")
    if not isinstance(doc.get("image"), str) or not doc["image"].strip():
        raise InputError(f"{where}.image", f"must name the image file, got {doc.get('image')!r}")
    resolution = _number(doc, "resolution", where)
    if resolution <= 0:
        raise InputError(f"{where}.resolution", f"must be positive, got {resolution!r}")
    origin = doc.get("origin")
    if (
        not isinstance(origin, list | tuple)
        or len(origin) != 3
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in origin)
        or not all(math.isfinite(v) for v in origin)
    ):
        raise InputError(f"{where}.origin", f"must be [x, y, yaw] (3 numbers), got {origin!r}")
    occ = _number(doc, "occupied_thresh", where)
    free = _number(doc, "free_thresh", where)
    for key, value in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            raise InputError(f"{where}.{key}", f"must lie in [0, 1], got {value!r}")
    if free > occ:
        raise InputError(
            f"{where}.free_thresh", f"must not exceed occupied_thresh ({occ}), got {free}"
        )
    if "negate" not in doc:
        raise InputError(f"{where}.negate", "missing")
    negate = doc["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        raise InputError(f"{where}.negate", f"must be 0 or 1, got {negate!r}")
    mode = doc.get("mode", "trinary")
    if mode not in ("trinary", "scale"):
        raise InputError(f"{where}.mode", f"must be 'trinary' or 'scale', got {mode!r}")
    image_path = Path(doc["image"]).expanduser()
    if not image_path.is_absolute():
        image_path = path.resolve().parent / image_path
    grey, transparent = read_image(image_path, field=f"{where}.image")
    p = grey / 255.0 if negate else (255.0 - grey) / 255.0
    state = np.full(grey.shape, -1, dtype=np.int8)
    state[p > occ] = 1
    state[p < free] = 0
    state[transparent] = -1
    return OccupancyMap(
        state=state[::-1].copy(),  # image row 0 is the top of the map
        resolution=resolution,
        origin=(float(origin[0]), float(origin[1]), float(origin[2])),
        source=str(path),
    )
