"""Benchmark: evaluation of the exit-time control law u = a ∇log g (paper (11)).

Measures, on this machine:

* **closed form, one point from Python** — ``ExitLaw.control(x, out)`` (what the Drake controller
  calls at every step), median over ``repeats`` blocks of ``calls`` calls at points spread over
  the annulus; goal ≤ 2 µs per call (issue 2). Most of that is the fixed cost of entering a numba
  function from Python (argument unboxing), reported alongside as ``numba_dispatch_us``: the
  median cost of calling an empty ``@njit`` function with the same argument types.
* **closed form, batched** — ``exit_problem.control(X, ...)`` for ``points`` points (argument
  validation included), points per second, median of ``repeats``; goal ≥ 10⁷ points/s.
* **numerical table, one point from Python** — ``NumericalExitSolution.control(x)`` of
  :mod:`srhc_drake.exitlaw.numerical` (b = 0, σ = I on the default grid), median per call; goal
  ≤ 5 µs (issue 2). Skipped if that module is missing.

``run(**sizes) -> dict``: ``rows`` (name, value, unit, goal, better) for ``srhc bench`` and the
details. ``python benchmarks/bench_control.py [--json PATH]`` prints them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from numba import njit

from srhc_drake.exitlaw import closed_form as ep

CENTER = np.array([0.5, -0.25])
EPS, R = 0.25, 3.0


@njit(cache=True)
def _empty(x, params, u_out):
    return 0.0


def _points(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    r = EPS + (R - EPS) * (0.001 + 0.998 * rng.random(n))
    th = 2 * np.pi * rng.random(n)
    return np.ascontiguousarray(CENTER + np.stack([r * np.cos(th), r * np.sin(th)], axis=1))


def _per_call_us(f, pts, calls: int, repeats: int) -> float:
    for x in pts[:8]:
        f(x)
    blocks = []
    for k in range(repeats):
        x = pts[k % len(pts)]
        t0 = time.perf_counter()
        for _ in range(calls):
            f(x)
        blocks.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(blocks)


def run(calls: int = 20_000, repeats: int = 15, points: int = 1_000_000, seed: int = 0) -> dict:
    pts = _points(max(repeats, 64), seed)
    law = ep.ExitLaw(CENTER, EPS, R, s=1.0)
    out = np.empty(2)
    single = _per_call_us(lambda x: law.control(x, out), pts, calls, repeats)
    dispatch = _per_call_us(lambda x: _empty(x, law.params, out), pts, calls, repeats)
    X = _points(points, seed + 1)
    ep.control(X[:10], CENTER, EPS, R, s=1.0)
    times = []
    for _ in range(max(3, repeats // 3)):
        t0 = time.perf_counter()
        ep.control(X, CENTER, EPS, R, s=1.0)
        times.append(time.perf_counter() - t0)
    batched = points / statistics.median(times)
    rows = [
        {
            "name": "closed-form u(x), one point from Python (ExitLaw.control)",
            "value": single,
            "unit": "µs",
            "goal": 2.0,
            "better": "lower",
        },
        {
            "name": "  of which: numba dispatch of an empty @njit call",
            "value": dispatch,
            "unit": "µs",
            "better": "lower",
        },
        {
            "name": "closed-form u(X), batched (exit_problem.control)",
            "value": batched,
            "unit": "1/s",
            "goal": 1e7,
            "better": "higher",
        },
    ]
    out_d = {
        "single_call_us": single,
        "numba_dispatch_us": dispatch,
        "batched_points_per_s": batched,
        "points": points,
    }
    try:
        from srhc_drake.exitlaw.numerical import solve_annulus_exit_problem
    except ImportError:  # pragma: no cover
        out_d["numerical"] = "srhc_drake.exitlaw.numerical not available"
    else:
        sol = solve_annulus_exit_problem(CENTER, EPS, R, None, 1.0)
        num = _per_call_us(sol.control, pts, calls, repeats)
        rows.append(
            {
                "name": "numerical table u(x), one point from Python",
                "value": num,
                "unit": "µs",
                "goal": 5.0,
                "better": "lower",
            }
        )
        out_d["numerical_single_call_us"] = num
        out_d["numerical_grid"] = [sol.n_r, sol.n_theta]
    out_d["rows"] = rows
    return out_d


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=20_000)
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--points", type=int, default=1_000_000)
    p.add_argument("--json", metavar="PATH")
    a = p.parse_args()
    out = run(calls=a.calls, repeats=a.repeats, points=a.points)
    for r in out["rows"]:
        print(f"{r['name']:<62} {r['value']:>12.4g} {r['unit']:<4} goal {r.get('goal', '')}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
