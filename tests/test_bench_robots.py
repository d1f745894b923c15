"""Smoke test of benchmarks/bench_robots.py at a tiny size: rows in the shape ``srhc bench`` reads
(no timing is asserted)."""

from __future__ import annotations

import importlib.util
from pathlib import Path


def test_bench_robots_rows():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_robots.py"
    spec = importlib.util.spec_from_file_location("bench_robots", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.run(runs=1, t_max=0.3, batch_runs=4, batch_t_max=0.3)
    names = [r["name"] for r in out["rows"]]
    assert len(names) == 6 and any("quadrotor, batch" in n for n in names)
    for r in out["rows"]:
        assert r["value"] > 0 and r["unit"] in ("sim-s/s", "runs/s") and r["better"] == "higher"
    assert out["quadrotor_batch"]["runs"] == 4
    assert out["quadrotor"]["sim_seconds"][0] > 0
