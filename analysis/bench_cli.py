"""``srhc bench``: run every benchmark of the project in one process and tabulate the figures.

Each module ``benchmarks/bench_*.py`` defines ``run(**sizes) -> dict``. A benchmark reports its
figures as ``{"rows": [{"name", "value", "unit", "paper"?, "goal"?, "better"?}, ...], ...}``;
``paper`` is the paper's figure where it has one, ``goal`` the project's target, ``better`` is
``"lower"`` or ``"higher"`` (which way the goal is met). Other keys are kept in the JSON as details.
The ratio column is measured / paper (or measured / goal where the paper has no figure).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import platform
import sys
import time
import traceback
from datetime import date
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parents[1] / "benchmarks"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", metavar="PATH", help="write all figures as JSON")
    parser.add_argument("--markdown", metavar="PATH", help="write the table as markdown")
    parser.add_argument("--only", metavar="NAME", action="append", help="run only bench_NAME")
    parser.add_argument("--seed", type=int, default=0, help="seed for randomized benchmarks")


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"benchmarks.{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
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


def _fmt(v) -> str:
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


def run(args: argparse.Namespace) -> int:
    paths = sorted(BENCH_DIR.glob("bench_*.py"))
    if args.only:
        wanted = {f"bench_{n.removeprefix('bench_')}" for n in args.only}
        unknown = wanted - {p.stem for p in paths}
        if unknown:
            from srhc_drake.errors import InputError

            raise InputError("--only", f"no benchmark named {', '.join(sorted(unknown))}")
        paths = [p for p in paths if p.stem in wanted]
    results: dict[str, dict] = {}
    rows: list[dict] = []
    for path in paths:
        name = path.stem.removeprefix("bench_")
        print(f"[bench] {name} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        try:
            out = _load(path).run()
        except Exception as exc:  # a failing benchmark is reported, the others still run
            traceback.print_exc()
            out = {"error": f"{type(exc).__name__}: {exc}"}
        out["wall_seconds"] = time.perf_counter() - t0
        results[name] = out
        for r in out.get("rows", []):
            rows.append({"bench": name, **r})
    table = markdown_table(rows)
    header = f"Measured {date.today().isoformat()} on {machine_description()}."
    print(header)
    print(table)
    doc = {"date": date.today().isoformat(), "machine": machine_description(), "results": results}
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(doc, indent=2, default=float))
    if args.markdown:
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(header + "\n\n" + table + "\n")
    return 0
