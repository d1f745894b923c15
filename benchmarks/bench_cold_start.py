"""Benchmark: cold start, ``srhc plan paper_fig2`` in a fresh process (issue 13: ≤ 3 s wall).

Runs ``python -m srhc_drake.cli.main plan paper_fig2`` (this interpreter, this source tree first on
``PYTHONPATH``) in a new process ``repeats`` times, after one untimed run that fills numba's
on-disk cache (:mod:`srhc_drake.core.jit`) where it is missing; each run imports the package, plans
(the choice of k included: nothing is cached across processes but numba's machine code), replays
the receding horizon and prints the certificate. Figures: the median wall time (``perf_counter``
around the child) and, as a detail, the median CPU time of the child (user + system, from
``resource.getrusage(RUSAGE_CHILDREN)``), which is less sensitive to other load on a shared
machine.

With ``first_run`` (the default; ``srhc bench`` without ``--full`` leaves it out) also one run
from a copy of the three packages in a temporary directory (no ``__pycache__``, so neither the
project's bytecode nor numba's cache; ``NUMBA_CACHE_DIR`` unset): the first run of a fresh clone,
which compiles every kernel the command uses (7–11 s on the 2-core development host; later runs
load them from the cache).

``run(repeats=..., first_run=...) -> dict``: ``rows`` for ``srhc bench`` plus the figures as plain
keys (``srhc bench --only cold_start``).
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMAND = ("plan", "paper_fig2")
PACKAGES = ("srhc_drake", "analysis", "diagrams")


def _child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def time_command(root: Path = ROOT) -> tuple[float, float]:
    """Wall and CPU seconds of one ``srhc plan paper_fig2`` in a new process, with the packages
    of ``root`` (a copy of them: numba's cache of that copy, ``NUMBA_CACHE_DIR`` unset)."""
    full = dict(os.environ)
    full["PYTHONPATH"] = os.pathsep.join(
        [str(root)] + [p for p in [os.environ.get("PYTHONPATH")] if p]
    )
    if root != ROOT:
        full.pop("NUMBA_CACHE_DIR", None)
    c0, t0 = _child_cpu(), time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "srhc_drake.cli.main", *COMMAND],
        cwd=root,
        env=full,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    wall, cpu = time.perf_counter() - t0, _child_cpu() - c0
    if done.returncode != 0:
        raise RuntimeError(
            f"srhc {' '.join(COMMAND)} exited {done.returncode}: {done.stderr[-500:]}"
        )
    return wall, cpu


def run(repeats: int = 5, first_run: bool = True) -> dict:
    time_command()  # fills numba's cache if it is missing (and the bytecode cache)
    t = [time_command() for _ in range(repeats)]
    wall = statistics.median(w for w, _ in t)
    cpu = statistics.median(c for _, c in t)
    out = {
        "cold_start": {
            "wall_s": wall,
            "cpu_s": cpu,
            "wall_all_s": [w for w, _ in t],
            "cpu_all_s": [c for _, c in t],
            "repeats": repeats,
        }
    }
    rows = [
        {
            "name": "srhc plan paper_fig2 in a fresh process, numba cache present (median wall)",
            "value": wall,
            "unit": "s",
            "goal": 3.0,
            "better": "lower",
        },
        {
            "name": "srhc plan paper_fig2 in a fresh process, numba cache present (median CPU)",
            "value": cpu,
            "unit": "s",
            "better": "lower",
        },
    ]
    if first_run:
        with tempfile.TemporaryDirectory() as tmp:
            for package in PACKAGES:
                shutil.copytree(
                    ROOT / package,
                    Path(tmp) / package,
                    ignore=shutil.ignore_patterns("__pycache__"),
                )
            w, c = time_command(Path(tmp))
        out["cold_start"].update(first_run_wall_s=w, first_run_cpu_s=c)
        for what, v in (("wall", w), ("CPU", c)):
            rows.append(
                {
                    "name": f"srhc plan paper_fig2, first run of a fresh clone (compiles; {what})",
                    "value": v,
                    "unit": "s",
                    "better": "lower",
                }
            )
    out["rows"] = rows
    return out
