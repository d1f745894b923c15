"""Benchmark: throughput of the certified clearance of :class:`srhc_drake.world.World`.

Worlds:

* ``barn``: a BARN-like world (Perille et al., "Benchmarking Metric Ground Navigation", 2020):
  ``count`` discs of radius 0.075 at a random subset of the 0.15 m grid over x ∈ [−4.5, 0],
  y ∈ [0, 9.6], inside the box workspace [−4.5, 0] × [0, 9.6];
* ``mixed_2d``: the same grid cells holding discs, rotated boxes, triangles and capsules in turn;
* ``spheres_3d``: ``count`` spheres and boxes (alternately) of size 0.15–0.3 in a 5 × 5 × 3 box.

For each: the build time of the world (packing and the grid index), and the points per second of
``clearance_parts`` at ``points`` uniform points of the workspace, one thread, with the grid index
and by brute force (on a tenth of the points; best of ``repeats`` after a warm-up call); for ``barn`` also the existing disc
kernel ``srhc_drake.core.geometry.clearance`` (obstacle part only) for comparison.

``run(points=200_000, repeats=5, count=250, seed=0) -> dict`` with ``rows`` for ``srhc bench``;
``python benchmarks/bench_clearance.py [--json PATH]`` prints it.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np


def _barn(count: int, seed: int, mixed: bool = False):
    from srhc_drake.world import Ball, Box, BoxWorkspace, Capsule, Polygon

    rng = np.random.default_rng(seed)
    xs = np.arange(-4.5, 1e-9, 0.15)
    ys = np.arange(0.0, 9.6 + 1e-9, 0.15)
    grid = np.array([(x, y) for x in xs for y in ys])
    pick = grid[rng.choice(grid.shape[0], size=count, replace=False)]
    shapes = []
    for k, c in enumerate(pick):
        kind = k % 4 if mixed else 0
        if kind == 0:
            shapes.append(Ball(c, 0.075))
        elif kind == 1:
            shapes.append(Box.planar(c, [0.12, 0.08], rng.uniform(0, np.pi)))
        elif kind == 2:
            t = rng.uniform(0, 2 * np.pi) + np.array([0.0, 2.1, 4.2])
            shapes.append(Polygon(c + 0.075 * np.column_stack([np.cos(t), np.sin(t)])))
        else:
            d = 0.04 * np.array([np.cos(k), np.sin(k)])
            shapes.append(Capsule(c - d, c + d, 0.035))
    ws = BoxWorkspace([-2.25, 4.8], [4.5, 9.6])
    return shapes, ws, pick


def _spheres_3d(count: int, seed: int):
    from srhc_drake.world import Ball, Box, BoxWorkspace, rotation_rpy

    rng = np.random.default_rng(seed)
    c = rng.uniform([-2.5, -2.5, -1.5], [2.5, 2.5, 1.5], size=(count, 3))
    shapes = [
        Ball(p, rng.uniform(0.15, 0.3))
        if k % 2 == 0
        else Box(p, rng.uniform(0.15, 0.3, 3), rotation_rpy(*rng.uniform(0, np.pi, 3)))
        for k, p in enumerate(c)
    ]
    return shapes, BoxWorkspace([0.0, 0.0, 0.0], [5.0, 5.0, 3.0])


def _rate(fn, x, repeats: int) -> float:
    fn(x[:10])  # compile / load the cached kernel
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(x)
        best = min(best, time.perf_counter() - t0)
    return x.shape[0] / best


def _measure(name, shapes, ws, points, repeats, rng) -> dict:
    from srhc_drake.world import World

    World(shapes[:8], ws)  # warm the grid-building kernel
    t0 = time.perf_counter()
    world = World(shapes, ws)
    build = time.perf_counter() - t0
    lo, hi = ws.bounding_box()
    x = rng.uniform(lo, hi, size=(points, lo.shape[0]))
    out = {
        "world": name,
        "obstacles": len(shapes),
        "build_seconds": build,
        "index": world.index_stats,
        "error_bound": world.error_bound,
        "indexed_points_per_s": _rate(world.clearance_parts, x, repeats),
        "brute_points_per_s": _rate(
            lambda p: world.clearance_parts(p, use_index=False),
            x[: max(10, points // 10)],
            repeats,
        ),
    }
    a, b = world.clearance_parts(x), world.clearance_parts(x, use_index=False)
    out["index_equals_brute_force"] = all(np.array_equal(u, v) for u, v in zip(a, b))
    return out, world, x


def run(*, points: int = 200_000, repeats: int = 5, count: int = 250, seed: int = 0) -> dict:
    """Measure (module docstring)."""
    from srhc_drake.core.geometry import clearance as ball_clearance

    t_start = time.perf_counter()
    rng = np.random.default_rng(seed + 1)
    shapes, ws, centres = _barn(count, seed)
    barn, _, x = _measure("barn", shapes, ws, points, repeats, rng)
    radii = np.full(count, 0.075)
    barn["geometry_clearance_points_per_s"] = _rate(
        lambda p: ball_clearance(p, centres, radii), x, repeats
    )
    shapes, ws, _ = _barn(count, seed, mixed=True)
    mixed, _, _ = _measure("mixed_2d", shapes, ws, points, repeats, rng)
    shapes, ws = _spheres_3d(count, seed)
    sph, _, _ = _measure("spheres_3d", shapes, ws, points, repeats, rng)
    rows = []
    for r in (barn, mixed, sph):
        head = f"clearance, {r['world']} ({r['obstacles']} obstacles)"
        rows.append(
            {
                "name": f"{head}: points/s, grid index",
                "value": r["indexed_points_per_s"],
                "unit": "1/s",
                "better": "higher",
            }
        )
        rows.append(
            {
                "name": f"{head}: points/s, brute force",
                "value": r["brute_points_per_s"],
                "unit": "1/s",
                "better": "higher",
            }
        )
        rows.append(
            {
                "name": f"{head}: build (pack + index)",
                "value": 1e3 * r["build_seconds"],
                "unit": "ms",
                "better": "lower",
            }
        )
    rows.append(
        {
            "name": "clearance, barn: geometry.clearance disc kernel, points/s",
            "value": barn["geometry_clearance_points_per_s"],
            "unit": "1/s",
        }
    )
    return {
        "rows": rows,
        "worlds": [barn, mixed, sph],
        "points": points,
        "repeats": repeats,
        "machine": {"platform": platform.platform(), "processor": platform.processor()},
        "wall_seconds": time.perf_counter() - t_start,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--count", type=int, default=250)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    r = run(points=args.points, repeats=args.repeats, count=args.count)
    for w in r["worlds"]:
        print(
            f"{w['world']:>10}: {w['obstacles']} obstacles, build {1e3 * w['build_seconds']:.1f} ms,"
            f" index {w['index']}, error bound {w['error_bound']:.2e}, identical to brute force:"
            f" {w['index_equals_brute_force']}\n            indexed {w['indexed_points_per_s']:.3e}"
            f" points/s, brute force {w['brute_points_per_s']:.3e} points/s"
        )
    print(
        f"geometry.clearance (barn discs, no workspace): "
        f"{r['worlds'][0]['geometry_clearance_points_per_s']:.3e} points/s"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(r, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
