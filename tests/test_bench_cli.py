"""Tests of ``srhc bench`` (cli/bench.py): table and JSON structure, row adapters, sizes."""

from __future__ import annotations

import json
import math

import pytest

from srhc_drake.cli import bench as bench_cli
from srhc_drake.cli.main import main

COLUMNS = ["benchmark", "figure", "measured", "unit", "paper", "goal", "ratio", "meets goal"]


def _cells(line: str) -> list[str]:
    assert line.startswith("|") and line.endswith("|")
    return [c.strip() for c in line[1:-1].split("|")]


def test_markdown_table_on_hand_made_rows():
    rows = [
        {
            "bench": "a",
            "name": "plan",
            "value": 20.0,
            "unit": "ms",
            "paper": 790.0,
            "goal": 40.0,
            "better": "lower",
        },
        {
            "bench": "a",
            "name": "rate",
            "value": 2.0e6,
            "unit": "1/s",
            "goal": 1e7,
            "better": "higher",
        },
        {"bench": "b", "name": "flag", "value": True, "unit": ""},
        {"bench": "b", "name": "missing", "value": None, "unit": "s", "paper": 1.19},
    ]
    lines = bench_cli.markdown_table(rows).splitlines()
    assert _cells(lines[0]) == COLUMNS and set(lines[1].replace("|", "")) == {"-"}
    body = [_cells(x) for x in lines[2:]]
    assert len(body) == 4
    plan, rate, flag, missing = body
    assert plan[:4] == ["a", "plan", "20", "ms"] and plan[4] == "790" and plan[5] == "40"
    assert math.isclose(float(plan[6]), 20.0 / 790.0, rel_tol=1e-2)  # ratio to the paper first
    assert plan[7] == "yes"  # 20 ≤ 40, lower is better
    assert math.isclose(float(rate[6]), 0.2, rel_tol=1e-2) and rate[7] == "no"  # 2e6 < 1e7
    assert flag[2] == "yes" and flag[6] == "" and flag[7] == ""
    assert missing[2] == "" and missing[4] == "1.19" and missing[6] == ""


def test_rows_adapters_and_sizes():
    assert bench_cli.rows_of("x", {"rows": [{"name": "n", "value": 1}]}) == [
        {"name": "n", "value": 1}
    ]
    rows = bench_cli.scalar_rows(
        {"solve_seconds": 1.5, "plan_ms": 3.0, "count": 4, "ok": True, "note": "text"}
    )
    assert [(r["name"], r["unit"]) for r in rows] == [
        ("solve seconds", "s"),
        ("plan ms", "ms"),
        ("count", ""),
    ]
    err = bench_cli.rows_of("x", {"error": "ValueError: boom"})
    assert err[0]["value"] is None and "boom" in err[0]["name"]

    def run(runs=10, repeats=3):
        return {}

    bench_cli.BENCH_SIZES["_probe"] = {"runs": 5, "paths": 7}
    try:
        assert bench_cli.sizes_for("_probe", run) == {"runs": 5}  # unknown keys dropped
        assert bench_cli.sizes_for("_probe", run, full=True) == {}
    finally:
        del bench_cli.BENCH_SIZES["_probe"]


FAKE_WITH_ROWS = """
def run(n: int = 3, seed: int = 0):
    return {"rows": [{"name": "speed", "value": float(n), "unit": "s", "paper": 2.0,
                      "better": "lower"}], "n": n, "seed": seed}
"""
FAKE_WITHOUT_ROWS = """
def run():
    return {"solve_seconds": 0.5, "label": "x"}
"""
FAKE_FAILING = """
def run():
    raise RuntimeError("broken on purpose")
"""


def test_bench_cli_on_fake_benchmarks(tmp_path, monkeypatch, capsys):
    d = tmp_path / "benchmarks"
    d.mkdir()
    (d / "bench_fake.py").write_text(FAKE_WITH_ROWS)
    (d / "bench_plain.py").write_text(FAKE_WITHOUT_ROWS)
    (d / "bench_broken.py").write_text(FAKE_FAILING)
    monkeypatch.setattr(bench_cli, "BENCH_DIR", d)
    monkeypatch.setitem(bench_cli.BENCH_SIZES, "fake", {"n": 4})
    out_json, out_md = tmp_path / "b.json", tmp_path / "b.md"
    rc = main(["bench", "--json", str(out_json), "--markdown", str(out_md), "--seed", "9"])
    assert rc == 1  # bench_broken failed (issue 25: it exited 0); the others are still reported
    doc = json.loads(out_json.read_text())
    assert set(doc) >= {"date", "machine", "rows", "results"}
    assert set(doc["results"]) == {"fake", "plain", "broken"}
    fake = doc["results"]["fake"]
    assert fake["n"] == 4 and fake["seed"] == 9 and fake["sizes"] == {"n": 4, "seed": 9}
    assert "RuntimeError" in doc["results"]["broken"]["error"]
    by = {(r["bench"], r["name"]): r for r in doc["rows"]}
    assert by[("fake", "speed")]["value"] == 4.0
    assert by[("plain", "solve seconds")]["unit"] == "s"
    assert any(b == "broken" and r["value"] is None for (b, _), r in by.items())
    md = out_md.read_text().splitlines()
    assert md[0].startswith("Measured ") and _cells(md[2]) == COLUMNS
    speed = next(_cells(x) for x in md if "| fake | speed |" in x)
    assert speed[4] == "2" and math.isclose(float(speed[6]), 2.0)  # 4 s vs the paper's 2 s
    printed = capsys.readouterr().out
    assert "| fake | speed |" in printed
    # --full: the benchmark's own defaults
    rc = main(["bench", "--only", "fake", "--full", "--json", str(out_json)])
    assert rc == 0 and json.loads(out_json.read_text())["results"]["fake"]["n"] == 3
    assert main(["bench", "--only", "nosuch"]) == 2


def test_srhc_bench_only_tracking_json(tmp_path, monkeypatch):
    """A real benchmark end to end, at a small size: rows in the documented format."""
    monkeypatch.setitem(bench_cli.BENCH_SIZES, "tracking", {"runs": 60})
    path = tmp_path / "bench.json"
    assert main(["bench", "--only", "tracking", "--json", str(path)]) == 0
    doc = json.loads(path.read_text())
    res = doc["results"]["tracking"]
    assert "error" not in res and res["sizes"]["runs"] == 60
    assert res["comparison"]["runs"] == 60
    rows = [r for r in doc["rows"] if r["bench"] == "tracking"]
    assert len(rows) == len(res["rows"]) >= 3
    for r in rows:
        assert isinstance(r["name"], str) and "unit" in r
        assert isinstance(r["value"], int | float)
        assert r.get("better", "lower") in ("lower", "higher")
    rates = [r["value"] for r in rows if "collision rate" in r["name"]]
    assert len(rates) == 3 and all(0.0 <= v <= 1.0 for v in rates)  # K = 1, exit-time, K = 4


@pytest.mark.parametrize("name", sorted(bench_cli.BENCH_SIZES))
def test_bench_sizes_match_run_signatures(name):
    """Every size ``srhc bench`` passes is a keyword of that benchmark's run()."""
    import inspect

    path = bench_cli.BENCH_DIR / f"bench_{name}.py"
    if not path.exists():
        pytest.skip(f"benchmarks/bench_{name}.py not present")
    params = inspect.signature(bench_cli._load(path).run).parameters
    assert set(bench_cli.BENCH_SIZES[name]) <= set(params)


def test_a_benchmark_with_a_cached_kernel_loads_again_and_failures_exit_1(tmp_path, monkeypatch):
    """Issue 25, item 11: a benchmark module with a ``cache=True`` kernel is loaded dynamically;
    numba's cache reloads the kernel by the module's name, which failed ("No module named
    '<dynamic>'") on every run after the first. And a failing benchmark makes ``srhc bench`` exit 1."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    bench = tmp_path / "benches"
    bench.mkdir()
    (bench / "bench_cached.py").write_text(
        "from numba import njit\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n"
        "def run():\n    return {'rows': [{'name': 'v', 'value': f(1.0), 'unit': ''}]}\n"
    )
    root = str(Path(__file__).resolve().parents[1])
    code = (
        "import sys\nfrom pathlib import Path\nfrom srhc_drake.cli import bench\n"
        f"print(bench._load(Path({str(bench / 'bench_cached.py')!r})).run()['rows'][0]['value'])\n"
    )
    env = {
        **os.environ,
        "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
        "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]),
    }
    for _ in range(2):  # compiled, then loaded from the cache
        r = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
        )
        assert r.returncode == 0 and r.stdout.strip() == "2.0", r.stderr[-2000:]
    (bench / "bench_broken.py").write_text("def run():\n    raise ValueError('boom')\n")
    monkeypatch.setattr(bench_cli, "BENCH_DIR", bench)
    assert main(["bench", "--only", "broken"]) == 1
