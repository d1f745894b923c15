"""Benchmark: path-steps per CPU second of the batch engine's World path on a BARN world.

BARN world ``world`` (default 0; :mod:`srhc_drake.world.barn`) with its corridor plan
(:func:`srhc_drake.analysis.studies.barn_worlds.corridor_plan`), the point robot σ = 0.1 I, the exact
law with the time penalty q = 50, ``paths`` runs of :func:`srhc_drake.engine.api.simulate_batch`
with ``world=`` (the conservative collision verdict against the true discs, and the clearance
through the world's spatial index) on one thread; for comparison the same runs on the ball path
with the discs as ``obstacles`` (brute-force clearance, no collision draw) and with no obstacles.
CPU seconds are ``time.process_time`` (best of ``repeats`` after a warm-up call), so a loaded
host does not lower the figure. Target (issue 23): >= 5e6 path-steps per CPU s.

``run(paths=2000, repeats=3, world=0) -> dict`` with ``rows`` for ``srhc bench``;
``python benchmarks/bench_barn.py [--json PATH]`` prints it.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np


def run(paths: int = 2000, repeats: int = 3, world: int = 0) -> dict:
    import numba

    from srhc_drake.analysis.studies.barn_worlds import barn_world, corridor_plan
    from srhc_drake.engine.api import simulate_batch
    from srhc_drake.world.barn import BARN_GOAL, BARN_START

    w = barn_world(world)
    doms, info = corridor_plan(w, BARN_START, BARN_GOAL)
    C = np.array([s.center for s in w.obstacles])
    r = np.array([s.radius for s in w.obstacles])
    cases = {
        "world (true shapes, collision verdict)": dict(world=w),
        "ball path, discs as obstacles": dict(obstacles=(C, r)),
        "ball path, no obstacles": dict(),
    }
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    rows = []
    try:
        for name, kw in cases.items():
            run1 = dict(n_paths=paths, seed=1, s=0.1, t_max=100.0, time_penalty=50.0, **kw)
            simulate_batch(doms, BARN_START, **{**run1, "n_paths": 8})  # warm-up (compile)
            best = np.inf
            for _ in range(repeats):
                t0 = time.process_time()
                res = simulate_batch(doms, BARN_START, **run1)
                best = min(best, time.process_time() - t0)
            steps = int(res.n_steps.sum())
            rows.append(
                {
                    "case": name,
                    "paths": paths,
                    "path_steps": steps,
                    "cpu_seconds": best,
                    "steps_per_cpu_second": steps / best,
                    "collisions": int(res.collided.sum()) if res.collided is not None else None,
                }
            )
    finally:
        numba.set_num_threads(threads)
    return {
        "benchmark": "barn",
        "world": world,
        "domains": len(doms),
        "certified": info["certified"],
        "host": platform.processor() or platform.machine(),
        "rows": rows,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--paths", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--world", type=int, default=0)
    p.add_argument("--json")
    a = p.parse_args(argv)
    out = run(a.paths, a.repeats, a.world)
    for row in out["rows"]:
        print(f"{row['case']:42} {row['steps_per_cpu_second']:.3g} path-steps per CPU s")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
