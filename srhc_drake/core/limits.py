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

__all__ = [
    "check_float",
    "check_int",
    "check_memory",
    "check_seed",
    "CHUNK_BYTES_PER_SEGMENT",
    "MAX_COEFFICIENT",
    "MAX_DIMENSION",
    "MAX_GRID_NODES",
    "MAX_HORIZON",
    "MAX_K",
    "MAX_LENGTH",
    "MAX_OBSTACLES",
    "MAX_PENALTY",
    "MAX_PLANNER_SAMPLES",
    "MAX_PLANNER_STEPS",
    "MAX_SEED",
    "MAX_STEPS_PER_RUN",
    "memory_budget",
    "MEMORY_CAP",
    "MIN_ACCURACY",
    "MIN_RELATIVE_LENGTH",
    "STUDY_BYTES_PER_RUN",
    "VERIFY_BYTES_PER_PATH",
]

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
#: the navigation exponent: the top of the automatic ladder (srhc_drake.planning.receding_horizon.k_ladder)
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

#: control rate of a sampled-data controller [Hz]: at least one period per run (Δ ≤ t_max) and at
#: most 10⁵ Hz (a period of 10 µs; the sampled engine simulates one Gaussian step per period, so a
#: run is t_max × rate steps): ``rate_hz`` ≥ MIN_RATE, ≤ MAX_RATE, and rate × t_max ≤
#: MAX_PERIODS_PER_RUN = 2·10⁶ (10⁵ Hz for the default 20 s; one run then takes ~3 s on one
#: core, measured ~7·10⁵ periods/s on the 2-core development host; issue 25: --rate 1e-300 divided
#: by zero, 1e308 overflowed, 1e9 hung)
MIN_RATE = 1e-3
MAX_RATE = 1e5
MAX_PERIODS_PER_RUN = 2 * 10**6
#: the input bound ‖u‖ ≤ u_max: 10⁻⁶ … 10⁶ (the penalty M of each domain grows like u_max R/s²)
MIN_INPUT_BOUND = 1e-6
MAX_INPUT_BOUND = 1e6
#: the time penalty q (running cost per second, ``--time-penalty``, ``tradeoff --q``): ≤ 10⁶; the
#: law's table needs 2κ(R − ε) cells with κ = √(2q)/s, and refuses past 2¹⁸ (exitlaw/time_penalty)
MAX_TIME_PENALTY = 1e6
#: the quadrotor's LQR weights (``--q-v``): 10⁻⁶ … 10⁶ (Drake's Riccati solver fails at 10³⁰⁰)
MIN_LQR_WEIGHT = 1e-6
MAX_LQR_WEIGHT = 1e6
#: the unicycle's speed limits (``--v-max`` [m/s], ``--omega-max`` [rad/s]): 10⁻⁶ … 10⁶, as the
#: input bound (the point's speed bound min(v_max, ℓ ω_max) becomes the bounded law's u_max)
MIN_SPEED = 1e-6
MAX_SPEED = 1e6
#: the unicycle's look-ahead ℓ (``--look-ahead``): ≥ 10⁻³ × the workspace radius and ≤ 10⁶ m.
#: The heading turns at |ω| ≤ ‖u‖/ℓ, so Drake's error control resolves the time scale ℓ/‖u‖: at
#: ℓ → 0 the steps collapse (issue 25: ℓ = 10⁻³⁰⁰ was accepted)
MIN_LOOK_AHEAD_RELATIVE = 1e-3
#: the unicycle's body radius r_b (``--body-radius``) and BARN's ``--footprint``: 0 … 10⁶ m
#: (MAX_LENGTH); ℓ + r_b must leave the start and the goal free in the world inflated by it
#: (checked where it is inflated: srhc_drake.robots.footprint)
#: the quadrotor's wind σ_w (``--wind-sigma``): 0 … 10³ (the velocity noise σ_w λ of the loop
#: of bandwidth λ = ‖K_v‖ ≤ ~10³ for q_v ≤ 10⁶ stays below the diffusion bound 10⁶; at 10³⁰⁰ a
#: study ran past 120 s)
MAX_WIND_SIGMA = 1e3
#: the sampled-data design's per-run risk target: (0, 1)
MAX_RISK = 1.0
#: the work of a sampled-data study, its worst case (every run to its time limit):
#: runs × rate × t_max periods ≤ 10¹¹ (the worst case; a run usually ends long before its
#: t_max, and the study shows progress and stops on Ctrl-C); a tradeoff's q-grid × runs ≤ 10⁸ runs; refused before anything is computed
MAX_STUDY_PERIODS = 10**11
MAX_STUDY_RUNS = 10**8
#: the largest number of q values of one tradeoff, and of rates of one ``risk --rates``
MAX_GRID_VALUES = 100
#: plan domains (a ``--plan`` file, a plan's generations): each costs one law table and one
#: certificate evaluation
MAX_DOMAINS = 10_000
#: the periods one call of the sampled engine's kernel may simulate (paths × rate × t_max): the
#: engine processes its paths in slices of at most this much work, so that Ctrl-C / SIGTERM, which
#: Python only sees between kernel calls, stops a run within seconds (issue 25, item 7)
SLICE_PERIODS = 2 * 10**6
#: the paths one call of the continuous engine's kernel may simulate
SLICE_PATHS = 1 << 14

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


def check_rate(field: str, rate_hz: Any, t_max: float | None = None) -> float:
    """A control rate in [MIN_RATE, MAX_RATE] with rate × t_max ≤ MAX_PERIODS_PER_RUN and at
    least one period per run (t_max given)."""
    r = check_float(field, rate_hz, MIN_RATE, MAX_RATE, "a period of 10 µs at most")
    if t_max is not None:
        t = float(t_max)
        if math.isfinite(t) and t > 0:
            if r * t < 1.0:
                raise InputError(
                    field, f"{r:g} Hz gives no period within t_max = {t:g} s (needs rate ≥ 1/t_max)"
                )
            if r * t > MAX_PERIODS_PER_RUN:
                raise InputError(
                    field,
                    f"{r:g} Hz × t_max {t:g} s = {r * t:.3g} periods per run, more than the limit "
                    f"{MAX_PERIODS_PER_RUN:.0e} (lower the rate or --t-max)",
                )
    return r


def check_study_periods(field: str, runs: int, rate_hz: float, t_max: float) -> None:
    """Refuse a sampled study whose worst-case work runs × rate × t_max exceeds MAX_STUDY_PERIODS."""
    work = float(runs) * float(rate_hz) * float(t_max)
    if not math.isfinite(work) or work > MAX_STUDY_PERIODS:
        raise InputError(
            field,
            f"{runs} runs × {rate_hz:g} Hz × {t_max:g} s = {work:.3g} periods at worst, more than "
            f"the limit {MAX_STUDY_PERIODS:.0e} of one study (fewer runs, a lower rate or t_max)",
        )


def check_penalty(field: str, M: Any) -> float:
    """The bounded law's penalty M in (0, MAX_PENALTY]."""
    v = float(M)
    if not (math.isfinite(v) and v > 0):
        raise InputError(field, f"must be a positive number, got {v:g}")
    if v > MAX_PENALTY:
        raise InputError(
            field, f"must be at most {MAX_PENALTY:g} (e^(−M) underflows near 745), got {v:g}"
        )
    return v


def check_robot_options(robot: str, options: dict, scenario: Any = None) -> None:
    """The bounds of the robots' options (docs/limits.md), ``options`` name -> value or None:
    ``v_max``, ``omega_max`` in [MIN_SPEED, MAX_SPEED]; ``look_ahead`` in
    [MIN_LOOK_AHEAD_RELATIVE × workspace radius, MAX_LENGTH]; ``body_radius`` in [0, MAX_LENGTH];
    ``q_v`` in [MIN_LQR_WEIGHT, MAX_LQR_WEIGHT]; ``wind_sigma`` in [0, MAX_WIND_SIGMA]. The
    errors name the command-line flag."""
    R = None
    if scenario is not None and getattr(scenario, "workspace", None) is not None:
        R = float(scenario.workspace.radius)
    ell_lo = MIN_LOOK_AHEAD_RELATIVE * (1.0 if R is None else R)
    bounds = {
        "v_max": (MIN_SPEED, MAX_SPEED, "m/s; the bounded law's input bound"),
        "omega_max": (MIN_SPEED, MAX_SPEED, "rad/s"),
        "look_ahead": (ell_lo, MAX_LENGTH, "≥ 10⁻³ × the workspace radius: the heading's time "
                       "scale ℓ/‖u‖ that the integrator resolves"),
        "body_radius": (0.0, MAX_LENGTH, "m"),
        "q_v": (MIN_LQR_WEIGHT, MAX_LQR_WEIGHT, "the LQR's Riccati solve"),
        "wind_sigma": (0.0, MAX_WIND_SIGMA, "the loop's velocity noise stays finite"),
    }  # fmt: skip
    for k, v in options.items():
        if v is None or k not in bounds:
            continue
        lo, hi, why = bounds[k]
        check_float("--" + k.replace("_", "-"), v, lo, hi, why)
