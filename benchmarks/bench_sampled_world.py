"""Benchmark: path-periods per CPU second of the sampled-data engine's World path on a BARN world.

BARN world ``world`` (default 0; :mod:`srhc_drake.world.barn`) planned and designed as the rate
study does it (``srhc barn --rate 100 --u-max 2 --footprint 0.15``,
:mod:`srhc_drake.analysis.studies.barn_rate`: :func:`~srhc_drake.sampled.world_design.rate_buffers`,
the corridor plan padded by the footprint and the buffers,
:func:`~srhc_drake.sampled.world_design.design_for_world` with the time penalty q = 50), then
``paths`` runs of :func:`srhc_drake.engine.sampled.simulate_sampled` with ``world=`` (held
commands, exact Gaussian periods, the conservative bridge collision bound against the true discs
inflated by the footprint, the clearance and ledger at every sample) on one thread. A
path-period is one sample of one run (``n_samples`` summed). CPU seconds are
``time.process_time``, the median of ``repeats`` calls after a warm-up call (compilation or cache
load), so a loaded host does not lower the figure. Planning and the design are not timed.
Target (issue 23): 10⁴ runs of one world (~1.06·10⁷ periods at 100 Hz) in ≤ 1–2 min of CPU,
i.e. ≥ 10⁵ path-periods per CPU s.

``run(paths=1000, repeats=5, world=0, rate_hz=100, u_max=2, footprint=0.15) -> dict`` with
``rows`` for ``srhc bench``; ``python benchmarks/bench_sampled_world.py [--json PATH]`` prints it (the first
row's ``value`` is the figure; rows: ``name``, ``value``, ``unit``, ``goal``, ``better``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import time


def _design(world: int, rate_hz: float, u_max: float, footprint: float):
    """(world, design, settings) of the rate study at ``rate_hz`` (None design: it does not plan)."""
    from srhc_drake.analysis.studies.barn_worlds import (
        TIME_LIMIT,
        BarnSettings,
        barn_world,
        corridor_plan,
    )
    from srhc_drake.sampled.world_design import design_for_world, rate_buffers
    from srhc_drake.world.barn import BARN_GOAL, BARN_START

    st = BarnSettings(footprint=footprint)
    w = barn_world(world)
    b = rate_buffers(w, rate_hz=rate_hz, u_max=u_max, s=st.s, t_max=TIME_LIMIT, risk=1e-3)
    pad = max(b["pad_obstacles"], b["pad_workspace"])
    doms, info = corridor_plan(
        w, BARN_START, BARN_GOAL, dataclasses.replace(st, footprint=footprint + pad)
    )
    if doms is None or not info.get("certified"):
        return w, None, st
    des = design_for_world(
        w, doms, BARN_START, rate_hz=rate_hz, u_max=u_max, s=st.s, t_max=TIME_LIMIT, risk=1e-3,
        footprint=footprint, time_penalty=st.time_penalty, name=f"barn_{world}",
    )  # fmt: skip
    return w, des, st


def run(
    paths: int = 1000,
    repeats: int = 5,
    world: int = 0,
    rate_hz: float = 100.0,
    u_max: float = 2.0,
    footprint: float = 0.15,
) -> dict:
    import numba

    from srhc_drake.analysis.studies.barn_worlds import TIME_LIMIT
    from srhc_drake.engine.sampled import simulate_sampled
    from srhc_drake.world.barn import BARN_START

    w, des, st = _design(world, rate_hz, u_max, footprint)
    if des is None:
        return {"benchmark": "sampled_world", "world": world, "rows": [], "planned": False}
    kw = dict(
        rate_hz=rate_hz, law=des.law_params, shell=des.shell, s=st.s, t_max=TIME_LIMIT, world=w,
        footprint=footprint, cover=(des.buffer, des.buffer_workspace), shell_rate=des.shell_rate,
        law_tables=des.law_tables,
    )  # fmt: skip
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    cpus = []
    try:
        simulate_sampled(des.plan.domains, BARN_START, n_paths=8, seed=0, **kw)  # warm-up
        for k in range(repeats):
            t0 = time.process_time()
            res = simulate_sampled(des.plan.domains, BARN_START, n_paths=paths, seed=1 + k, **kw)
            cpus.append(time.process_time() - t0)
            periods = int(res.n_samples.sum())
    finally:
        numba.set_num_threads(threads)
    cpu = statistics.median(cpus)
    rate = periods / cpu
    return {
        "benchmark": "sampled_world",
        "world": world,
        "domains": len(des.plan.domains),
        "host": platform.processor() or platform.machine(),
        "cpu_seconds": cpus,
        "rows": [
            {
                "name": f"sampled World path-periods per CPU s (BARN {world}, {rate_hz:g} Hz)",
                "value": rate,
                "unit": "1/s",
                "goal": 1e5,
                "better": "higher",
                "paths": paths,
                "path_periods": periods,
                "cpu_seconds_median": cpu,
            },
            {
                "name": f"CPU s per 10^4 runs (BARN {world}, {rate_hz:g} Hz, one thread)",
                "value": 1e4 * cpu / paths,
                "unit": "s",
                "goal": 120.0,
                "better": "lower",
            },
        ],
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--paths", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--world", type=int, default=0)
    p.add_argument("--json")
    a = p.parse_args(argv)
    out = run(a.paths, a.repeats, a.world)
    for row in out["rows"]:
        print(f"{row['name']}: {row['value']:.3g} {row['unit']} (median of {a.repeats})")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
