"""Bounds on every size and number a user gives, derived from what the code and the machine can do.

The bounds are documented, with their reasons, in ``docs/limits.md``; each is checked before
anything is allocated or computed, and a refusal is an :class:`~srhc_drake.core.errors.InputError`
naming the field and the limit (exit status 2).

Memory: :func:`memory_budget` is the smaller of :data:`MEMORY_CAP` (2 GiB) and half of the memory
the machine has available now (``psutil.virtual_memory().available``); :func:`check_memory`
refuses a request whose estimated size (bytes per item × items, the estimates named beside the
sub-commands that use them) exceeds it, with both figures in the message.
"""

from __future__ import annotations

import math
from typing import Any

from srhc_drake.core.errors import InputError

#: the largest memory any sub-command may use (issue 14), before the machine's own limit
MEMORY_CAP = 2 * 2**30
#: seeds: Drake's RandomGenerator keeps 32 bits (2³² gives seed 0's stream), so every seed of the
#: command line and of a scenario lies in [0, 2³² − 1] (a Drake study's seed + runs − 1 too)
MAX_SEED = 2**32 - 1
#: dimensions: the plan certificate proves (19) by branch and bound for n ≤ 3 only
#: (srhc_drake.planning.certified_extrema.sphere_extremum); in n ≥ 4 it could only sample, so nothing is certified
MAX_DIMENSION = 3
#: the largest coordinate or length (|x|, radii): far below the float range, so that squares and
#: the navigation function's products of squared distances stay finite
MAX_LENGTH = 1e6
#: the smallest length relative to the workspace radius (goal tolerance, ε bounds, obstacle
#: radii, spacing): the engine's energy and exit statistics are checked down to ε/R = 10⁻⁶
#: (tests/test_engine.py), and the steps near a sphere scale with ε
MIN_RELATIVE_LENGTH = 1e-6
#: σ entries and the drift's coefficients: |value| ≤ 10⁶ (a = σσᵀ stays finite and elliptic)
MAX_COEFFICIENT = 1e6
#: the bounded law's penalty: e^(−M) underflows to 0 beyond ~745, which makes g_M's constants
#: singular; 700 keeps e^(−M) ≈ 10⁻³⁰⁴ representable
MAX_PENALTY = 700.0
#: the navigation exponent: the top of the automatic ladder (srhc_drake.planning.domains.k_ladder)
MAX_K = 100
#: planner: candidates per step, and time steps per candidate (horizon_time / dt)
MAX_PLANNER_SAMPLES = 100_000
MAX_PLANNER_STEPS = 100_000
#: planner: receding-horizon waypoints planned ahead
MAX_HORIZON = 1_000
#: obstacles of a scenario (each planner step and each certificate evaluation is linear in it)
MAX_OBSTACLES = 1_000
#: numerical exit-problem grid (sparse LU on grid_r × grid_theta nodes per domain)
MAX_GRID_NODES = 65_536
#: simulated time of one run in units of the engine's largest step, and of Drake's noise period
MAX_STEPS_PER_RUN = 10**9
#: integrator accuracy of the Drake diagram
MIN_ACCURACY = 1e-14

#: estimated resident bytes per run of a study: the per-run records kept by the assembly
#: (srhc_drake.analysis.studies.montecarlo.RUN_KEEP: 73 bytes) and the temporaries of the final statistics
STUDY_BYTES_PER_RUN = 160
#: estimated bytes per path and segment of one batch-engine chunk (BatchResult: 9 segment arrays,
#: 2 of them n-vectors, plus the chunk's columns and digest)
CHUNK_BYTES_PER_SEGMENT = 400
#: estimated bytes per path of a verification check (BatchResult of one domain)
VERIFY_BYTES_PER_PATH = 600


def memory_budget() -> int:
    """min(MEMORY_CAP, half of the memory available now), in bytes."""
    try:
        import psutil

        avail = int(psutil.virtual_memory().available)
    except Exception:  # noqa: BLE001 - no psutil, or no /proc: the fixed cap
        return MEMORY_CAP
    return int(min(MEMORY_CAP, avail // 2))


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB" if b >= 2**27 else f"{b / 2**20:.3g} MiB"


def check_memory(field: str, nbytes: float, what: str) -> None:
    """Refuse (InputError naming ``field``) when ``nbytes`` exceeds :func:`memory_budget`."""
    budget = memory_budget()
    if not math.isfinite(nbytes) or nbytes > budget:
        raise InputError(
            field,
            f"{what} needs about {_gib(nbytes)} of memory, more than the limit {_gib(budget)} "
            f"(the smaller of {_gib(MEMORY_CAP)} and half of the available memory)",
        )


def check_int(field: str, value: Any, lo: int, hi: int, why: str = "") -> int:
    """``value`` as an int in [lo, hi] (:func:`srhc_drake.core.checks.integer`)."""
    from srhc_drake.core.checks import integer

    return integer(field, value, minimum=lo, maximum=hi, why=why)


def check_seed(field: str, seed: Any) -> int:
    """A seed in [0, MAX_SEED]."""
    return check_int(field, seed, 0, MAX_SEED, "Drake's random generator keeps 32 bits")


def check_float(field: str, value: Any, lo: float, hi: float, why: str = "") -> float:
    """``value`` as a finite float in [lo, hi], or InputError naming ``field`` and the bounds."""
    v = float(value)
    if not math.isfinite(v):
        raise InputError(field, "must be a finite number")
    if not lo <= v <= hi:
        raise InputError(
            field, f"must be in [{lo:g}, {hi:g}]{' (' + why + ')' if why else ''}, got {v:g}"
        )
    return v
