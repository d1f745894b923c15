"""Benchmark: the numerical exit-problem table of :mod:`srhc_drake.exitlaw.numerical`.

Measures, on this machine:

* the solve time (grid, assembly, sparse LU solve, spline tables) on the default grid
  (``n_r = 65``, ``n_theta = 128``) for a smooth drift with constant σ and for a state-dependent σ,
  median of ``repeats`` solves;
* the median time of one single-point ``NumericalExitSolution.control(x)`` call from Python (the
  real-time use of issue 2, goal ≤ 5 µs), and of ``g(x)`` and ``log_g(x)``; the median is over
  ``repeats`` blocks of ``calls`` calls at points spread over the annulus;
* the cost of ``numerical_control_kernel`` called from an ``@njit`` loop (as in the batch engine)
  and the batched ``control(X)`` throughput.

``run() -> dict``: ``rows`` (name, value, unit, goal, better) for ``srhc bench`` plus the figures as
plain keys. ``python benchmarks/bench_numerical_exit.py [--json PATH]`` prints them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from numba import njit

from srhc_drake.exitlaw.numerical import (
    DEFAULT_N_R,
    DEFAULT_N_THETA,
    solve_annulus_exit_problem,
)
from srhc_drake.exitlaw.numerical_kernels import numerical_control_kernel

CENTER = np.array([1.0, -0.5])
EPS, R = 0.1, 1.0


def _drift(X):
    Y = X - CENTER
    return np.stack([0.5 - 0.3 * Y[:, 1], 0.2 + 0.4 * Y[:, 0] * Y[:, 1]], axis=1)


def _sigma_state(X):
    Y = X - CENTER
    S = np.zeros((X.shape[0], 2, 2))
    S[:, 0, 0] = 1.0 + 0.2 * np.sin(Y[:, 0])
    S[:, 1, 1] = 0.8 + 0.1 * Y[:, 1] ** 2
    S[:, 0, 1] = 0.1
    return S


@njit(cache=True)
def _kernel_loop(X, params, ell, a):
    u = np.empty(2)
    s = 0.0
    for n in range(X.shape[0]):
        s += numerical_control_kernel(X[n], params, ell, a, u) + u[0]
    return s


def _points(n, seed):
    rng = np.random.default_rng(seed)
    r = EPS + (R - EPS) * rng.random(n) * 0.999
    th = 2 * np.pi * rng.random(n)
    return CENTER + np.stack([r * np.cos(th), r * np.sin(th)], axis=1)


def _per_call_us(f, pts, calls, repeats):
    f(pts[0])
    blocks = []
    for k in range(repeats):
        x = pts[k % len(pts)]
        t0 = time.perf_counter()
        for _ in range(calls):
            f(x)
        blocks.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(blocks)


def run(*, repeats: int = 7, calls: int = 20_000, batch: int = 1_000_000, seed: int = 0) -> dict:
    solve = {}
    sols = {}
    for name, sigma in (
        ("constant sigma", np.array([[0.9, 0.2], [0.0, 0.6]])),
        ("state-dependent sigma", _sigma_state),
    ):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            sols[name] = solve_annulus_exit_problem(
                CENTER, EPS, R, _drift, sigma, n_r=DEFAULT_N_R, n_theta=DEFAULT_N_THETA
            )
            times.append(time.perf_counter() - t0)
        solve[name] = statistics.median(times)
    sol = sols["constant sigma"]
    pts = _points(max(repeats, 16), seed)
    control_us = _per_call_us(sol.control, pts, calls, repeats)
    control_state_us = _per_call_us(sols["state-dependent sigma"].control, pts, calls, repeats)
    g_us = _per_call_us(sol.g, pts, calls, repeats)
    log_g_us = _per_call_us(sol.log_g, pts, calls, repeats)

    # njit loop along a path-like sequence (what the batch engine does) and batched Python call
    rng = np.random.default_rng(seed + 1)
    Xp = CENTER + np.array([0.5, 0.0]) + np.cumsum(rng.normal(0.0, 3e-4, (batch, 2)), axis=0)
    r = np.hypot(*(Xp - CENTER).T)
    Xp = Xp[(r > EPS) & (r < R)]
    args = sol.kernel_args()
    _kernel_loop(Xp[:10], *args)
    t0 = time.perf_counter()
    _kernel_loop(Xp, *args)
    kernel_ns = (time.perf_counter() - t0) / len(Xp) * 1e9
    Xb = _points(batch, seed + 2)
    sol.control(Xb[:10])
    t0 = time.perf_counter()
    sol.control(Xb)
    batch_rate = batch / (time.perf_counter() - t0)

    grid = f"{DEFAULT_N_R} x {DEFAULT_N_THETA}"
    rows = [
        {
            "name": f"numerical exit: solve, default grid {grid}, drift + constant σ",
            "value": solve["constant sigma"],
            "unit": "s",
            "better": "lower",
        },
        {
            "name": f"numerical exit: solve, default grid {grid}, drift + state-dependent σ",
            "value": solve["state-dependent sigma"],
            "unit": "s",
            "better": "lower",
        },
        {
            "name": "numerical exit: control(x), one point from Python (median)",
            "value": control_us,
            "unit": "µs",
            "goal": 5.0,
            "better": "lower",
        },
        {
            "name": "numerical exit: control(x), state-dependent σ table, one point",
            "value": control_state_us,
            "unit": "µs",
            "goal": 5.0,
            "better": "lower",
        },
        {
            "name": "numerical exit: g(x), one point from Python",
            "value": g_us,
            "unit": "µs",
            "better": "lower",
        },
        {
            "name": "numerical exit: numerical_control_kernel from @njit loop",
            "value": kernel_ns,
            "unit": "ns",
            "better": "lower",
        },
        {
            "name": "numerical exit: control(X) batched",
            "value": batch_rate,
            "unit": "points/s",
            "better": "higher",
        },
    ]
    return {
        "rows": rows,
        "grid": [DEFAULT_N_R, DEFAULT_N_THETA],
        "solve_seconds_default_grid": solve["constant sigma"],
        "solve_seconds_default_grid_state_sigma": solve["state-dependent sigma"],
        "control_us_median": control_us,
        "control_state_sigma_us_median": control_state_us,
        "g_us_median": g_us,
        "log_g_us_median": log_g_us,
        "kernel_ns_per_call_njit": kernel_ns,
        "batch_control_points_per_s": batch_rate,
        "max_cell_peclet": sol.max_cell_peclet,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="PATH")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    result = run(seed=args.seed)
    for r in result["rows"]:
        goal = f"  (goal {r['goal']:g})" if r.get("goal") is not None else ""
        print(f"{r['name']:<72} {r['value']:>12.4g} {r['unit']}{goal}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
