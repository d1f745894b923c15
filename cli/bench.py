"""``srhc bench``: run every benchmark of the project in one process and tabulate the figures.

The benchmarks, their sizes and the table are :mod:`srhc_drake.analysis.bench`'s
(:func:`~srhc_drake.analysis.bench.run_benchmarks`); this module parses the flags, prints the
table and writes ``--json`` and ``--markdown``. Exit status 1 when a benchmark raised.
"""

from __future__ import annotations

import argparse
import json
import sys

from srhc_drake.analysis.bench import (  # noqa: F401  (the names earlier code used)
    ADAPTERS,
    BENCH_DIR,
    BENCH_SIZES,
    load_benchmark,
    machine_description,
    markdown_table,
    rows_of,
    scalar_rows,
    sizes_for,
)

_load = load_benchmark  # the name earlier code used


def parents() -> list[argparse.ArgumentParser]:
    """The shared flags of ``srhc bench`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [
        shared("json", "seed", json="write all figures as JSON",
               seed=dict(default=None, help="seed passed to the benchmarks that take one"))
    ]  # fmt: skip


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--markdown", metavar="PATH", help="write the table as markdown")
    parser.add_argument("--only", metavar="NAME", action="append", help="run only bench_NAME")
    parser.add_argument(
        "--full", action="store_true", help="each benchmark's own (larger) default sizes"
    )


def run(args: argparse.Namespace) -> int:
    from srhc_drake.analysis.bench import run_benchmarks
    from srhc_drake.core.outputs import write_text

    result = run_benchmarks(
        BENCH_DIR, only=args.only, full=getattr(args, "full", False), seed=args.seed
    )
    print(result.text())
    if args.json:
        write_text(args.json, json.dumps(result.to_json(), indent=2, default=float), "--json")
    if args.markdown:
        write_text(args.markdown, result.markdown, "--markdown")
    if result.reasons:
        # a benchmark that raised is a failed command, whatever the others measured
        failed = [r.removesuffix(" failed") for r in result.reasons]
        print(
            f"srhc bench: {len(failed)} benchmark(s) failed: {', '.join(failed)}", file=sys.stderr
        )
    return result.exit_status
