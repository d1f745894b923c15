"""Every benchmark of the project in one process, tabulated (``srhc bench``): :func:`run_benchmarks`.

Each module ``benchmarks/bench_*.py`` defines ``run(**sizes) -> dict``. A benchmark reports its
figures as ``{"rows": [{"name", "value", "unit", "paper"?, "goal"?, "better"?}, ...], ...}``;
``paper`` is the paper's figure where it has one, ``goal`` the project's target, ``better`` is
``"lower"`` or ``"higher"`` (which way the goal is met). Other keys are kept in the JSON as details.
The ratio column is measured / paper (or measured / goal where the paper has no figure).

Sizes: without ``full`` each benchmark gets the smaller sizes of ``BENCH_SIZES`` (only the
keyword arguments its ``run`` accepts) so that the whole set finishes in a few minutes; ``full``
uses every benchmark's own defaults. A benchmark whose result has no ``rows`` is converted by its
entry in ``ADAPTERS`` (keyed by benchmark name), else by :func:`scalar_rows` (every top-level
number becomes a row, the unit read from the key's suffix).

:class:`BenchResult`: the document (``date``, ``machine``, ``rows``, ``results``), the markdown
table, and the verdict: it fails when a benchmark raised (the others are still reported).
"""

from __future__ import annotations

import importlib.util
import inspect
import math
import platform
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from datetime import date
from pathlib import Path
from types import ModuleType
from typing import Any

from srhc_drake.analysis.studies.verdict import Report
from srhc_drake.core.errors import InputError

__all__ = [
    "ADAPTERS",
    "BENCH_DIR",
    "BENCH_SIZES",
    "BenchResult",
    "load_benchmark",
    "machine_description",
    "markdown_table",
    "rows_of",
    "run_benchmarks",
    "scalar_rows",
    "sizes_for",
]

BENCH_DIR = Path(__file__).resolve().parents[1] / "benchmarks"

#: sizes used by ``srhc bench`` (without ``--full``); keys a benchmark's run() lacks are dropped
BENCH_SIZES: dict[str, dict] = {
    "engine": {"paths": 5000, "runs": 2000, "repeats": 1},
    "montecarlo": {"runs": 2000, "repeats": 1},
    "milp": {"repeats": 3, "repeats_20": 1, "n_runs": 1000, "substeps": 100},
    "numerical_exit": {"repeats": 3, "calls": 5000, "batch": 200_000},
    "planning": {"repeats": 10, "cold_repeats": 2, "worlds": 6},
    "drake": {"runs": 2},
    "tracking": {"runs": 1000},
    "agreement": {"n_drake": 6, "n_batch": 2000},
    "control": {"calls": 5000, "repeats": 7, "points": 200_000},
    "cold_start": {"repeats": 2, "first_run": False},
    "scaling": {"repeats": 1, "big": 200_000},  # 6000 runs: smaller hides the speed-up
    "sampled_control": {"samples": 10_000, "repeats": 5, "switches": 500, "runs": 2},
    "time_penalty": {"paths": 2000, "repeats": 3, "runs": 10_000},
    "robots": {"runs": 1, "t_max": 3.0},
    "dask_scale": {"runs": 20_000, "chunk": 10_000, "single": 2000},
}

_UNITS = (
    ("_seconds", "s"),
    ("_s", "s"),
    ("_ms", "ms"),
    ("_us", "µs"),
    ("_ns", "ns"),
    ("_per_s", "1/s"),
    ("_rate", "fraction"),
)


def scalar_rows(result: dict) -> list[dict]:
    """Rows from a benchmark result without ``rows``: each top-level int/float (not bool) value,
    named by its key, unit from the key's suffix (``_seconds``/``_s`` s, ``_ms``, ``_us`` µs,
    ``_ns``, ``_per_s`` 1/s, ``_rate`` fraction); no paper figure or goal."""
    rows = []
    for key, v in result.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or key == "wall_seconds":
            continue
        unit = ""
        for suffix, u in sorted(_UNITS, key=lambda su: -len(su[0])):
            if key.endswith(suffix):
                unit = u
                break
        rows.append({"name": key.replace("_", " "), "value": v, "unit": unit})
    return rows


#: benchmark name -> function(result dict) -> rows, for benchmarks that report no ``rows``
ADAPTERS: dict[str, Callable[[dict], list[dict]]] = {}


def rows_of(name: str, result: dict) -> list[dict]:
    """The rows of one benchmark result (its own, else via ``ADAPTERS`` / :func:`scalar_rows`)."""
    if "rows" in result and isinstance(result["rows"], list):
        return [r for r in result["rows"] if isinstance(r, dict) and "name" in r]
    if "error" in result:
        return [{"name": f"failed: {result['error']}", "value": None, "unit": ""}]
    return ADAPTERS.get(name, scalar_rows)(result)


def sizes_for(
    name: str,
    run_fn: Callable[..., Any],
    full: bool = False,
    table: dict[str, dict] | None = None,
) -> dict:
    """The keyword arguments of ``table[name]`` (default :data:`BENCH_SIZES`) that ``run_fn``
    accepts ({} with full)."""

    if full:
        return {}
    want = (BENCH_SIZES if table is None else table).get(name, {})
    try:
        params = inspect.signature(run_fn).parameters
    except (TypeError, ValueError):
        return {}
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return dict(want)
    return {k: v for k, v in want.items() if k in params}


def load_benchmark(path: Path) -> ModuleType:
    """Import ``path`` as module ``benchmarks.<stem>``, registered in ``sys.modules`` before it
    runs: numba's cache (``cache=True``) pickles a kernel's globals by module name and re-imports
    that module when it loads the kernel back, so an unregistered module ("<dynamic>") compiled
    once and failed on every later run (issue 25, item 11)."""
    name = f"benchmarks.{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load the benchmark {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


def machine_description() -> str:
    import os

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def _fmt(v: object) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.3g}"
        return f"{v:.4g}"
    return str(v)


def markdown_table(rows: list[dict]) -> str:
    lines = [
        "| benchmark | figure | measured | unit | paper | goal | ratio | meets goal |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ref = r.get("paper") if r.get("paper") is not None else r.get("goal")
        ratio = ""
        if isinstance(r.get("value"), int | float) and isinstance(ref, int | float) and ref:
            ratio = f"{r['value'] / ref:.3g}"
        meets = ""
        if r.get("goal") is not None and isinstance(r.get("value"), int | float):
            lower = r.get("better", "lower") == "lower"
            meets = (
                "yes" if (r["value"] <= r["goal"] if lower else r["value"] >= r["goal"]) else "no"
            )
        lines.append(
            f"| {r['bench']} | {r['name']} | {_fmt(r.get('value'))} | {r.get('unit', '')} | "
            f"{_fmt(r.get('paper'))} | {_fmt(r.get('goal'))} | {ratio} | {meets} |"
        )
    return "\n".join(lines)


@dataclass
class BenchResult(Report):
    """The benchmarks' figures: ``doc`` (``date``, ``machine``, ``rows``, ``results``),
    ``lines`` (the header line and the table), ``reasons`` (the benchmarks that failed)."""

    header: str = ""
    table: str = ""

    @property
    def markdown(self) -> str:
        """The ``--markdown`` file: the header, a blank line and the table."""
        return self.header + "\n\n" + self.table + "\n"


def run_benchmarks(
    directory: Path,
    *,
    only: list[str] | None = None,
    full: bool = False,
    seed: int | None = None,
    sizes: dict[str, dict] | None = None,
) -> BenchResult:
    """Run every ``bench_*.py`` of ``directory`` (``only``: those names, InputError for an unknown
    one) at ``sizes`` (default :data:`BENCH_SIZES`; ``full``: their own defaults), ``seed`` passed
    to those that take one; a failing benchmark is reported (its traceback on stderr) and the
    others still run."""
    sizes = BENCH_SIZES if sizes is None else sizes
    paths = sorted(Path(directory).glob("bench_*.py"))
    if only:
        wanted = {f"bench_{n.removeprefix('bench_')}" for n in only}
        unknown = wanted - {p.stem for p in paths}
        if unknown:
            raise InputError("--only", f"no benchmark named {', '.join(sorted(unknown))}")
        paths = [p for p in paths if p.stem in wanted]
    results: dict[str, dict] = {}
    rows: list[dict] = []
    for path in paths:
        name = path.stem.removeprefix("bench_")
        print(f"[bench] {name} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        try:
            fn = load_benchmark(path).run
            kw = sizes_for(name, fn, full, table=sizes)
            if seed is not None and "seed" in inspect.signature(fn).parameters:
                kw["seed"] = seed
            out = fn(**kw)
            if not isinstance(out, dict):
                out = {"value": out}
            out["sizes"] = kw
        except Exception as exc:  # a failing benchmark is reported, the others still run
            traceback.print_exc()
            out = {"error": f"{type(exc).__name__}: {exc}"}
        out["wall_seconds"] = time.perf_counter() - t0
        results[name] = out
        for r in rows_of(name, out):
            rows.append({"bench": name, **r})
    table = markdown_table(rows)
    today, machine = date.today().isoformat(), machine_description()
    header = f"Measured {today} on {machine}."
    doc = {"date": today, "machine": machine, "rows": rows, "results": results}
    failed = sorted(n for n, out in results.items() if "error" in out)
    return BenchResult(
        doc=doc, lines=[header, table], reasons=tuple(f"{n} failed" for n in failed),
        header=header, table=table,
    )  # fmt: skip
