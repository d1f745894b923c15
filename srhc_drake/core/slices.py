"""Slices of a batch of paths, so that one call of a compiled kernel does a bounded amount of work.

A numba kernel holds the interpreter for as long as it runs: a SIGINT or SIGTERM only sets a flag,
and Python raises ``KeyboardInterrupt`` at the next bytecode after the kernel returns. The engines
therefore run their paths in slices (issue 25, item 7): :func:`path_slices` cuts ``n_paths`` into
consecutive ranges of at most ``max(threads, budget // work_per_path)`` paths (rounded to a
multiple of ``multiple``), so that each call does at most ``budget`` units of worst-case work (or
one path per thread). Since every path of the engines depends only on (seed, path index), the
slices give the same records bit for bit as one call over all paths.
"""

from __future__ import annotations

import math
from collections.abc import Iterator


def path_slices(
    n_paths: int, work_per_path: float, budget: float, threads: int = 1, multiple: int = 1
) -> Iterator[tuple[int, int]]:
    """Consecutive (lo, hi) ranges covering ``range(n_paths)``, each of at most
    ``max(threads, budget // work_per_path)`` paths rounded up to a multiple of ``multiple``."""
    n_paths = int(n_paths)
    w = float(work_per_path)
    per = int(budget // w) if math.isfinite(w) and w > 0 else n_paths
    per = max(int(threads), 1, per)
    m = max(1, int(multiple))
    per = -(-per // m) * m
    lo = 0
    while lo < n_paths:
        hi = min(n_paths, lo + per)
        yield lo, hi
        lo = hi
