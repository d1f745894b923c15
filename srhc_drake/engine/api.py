"""Batch Monte Carlo engine: many independent runs of the switched closed-loop SDE (numba).

What is simulated
-----------------
Each path follows the Itô SDE of the paper, eq. (1), in closed loop with the exit-time optimal
controller of domain ``D_k = {ε_k < ‖x − x_k‖ < R_k}`` (paper (11); (18) for ``paper``):

    dx = (b(x) + u_k(x)) dt + σ dW,        b(x) = A x + c,  a = σσᵀ (constant, n × m σ),

with its own mode index k. When the path reaches the ε_k-sphere the controller switches to
``u_{k+1}`` (the forced transition of the Markov string, paper Section VI); if the state is then
already inside later ε-balls, every such domain is passed at once (a zero-dwell segment each).
A path stops at the goal (the inner exit of the last domain), at an outer-sphere hit, or at the
time limit ``t_max``. The laws are the kernels of :mod:`srhc_drake.exitlaw.closed_form`
(``control_row``, the same function the Drake controller calls) for ``exact``, ``paper`` and
``bounded``; the ``numerical`` variant calls ``numerical_exit_kernels.numerical_control_kernel`` on
per-domain tables; ``none`` sets u = 0 (the uncontrolled process ζ of paper (10), used to check
the hitting probability g by Monte Carlo).

Scheme (docs/mathematics.md, "Discretisation near the outer sphere")
--------------------------------------------------------------------
Heun's predictor–corrector for the drift (Euler–Maruyama predictor x̃ = x + f(x)h + σΔW, then
x₁ = x + ½(f(x) + f(x̃))h + σΔW; weak order 2 for additive noise, Kloeden & Platen §15.1; the
Euler step is kept when x̃ leaves the domain; ``StepControl(scheme="euler")`` for plain
Euler–Maruyama), with a state-dependent step. With r = ‖x − x_k‖, d_in = r − ε, d_out = R − r,
s̄² the largest eigenvalue of a, f = b + u the drift and δ = ``floor`` · ε,

    h = min( dt_max,  c_diff · max(d_in, δ)² / s̄²,  c_drift · max(d_in, δ) / |f|,
             c_out · d_out² / s̄²,  c_drift · d_out / |f|,  t_max − t ),

where, for the laws that repel from the outer sphere (exact, paper, numerical: |u| ~ s²/d_out), the
outer terms have no floor: one step then moves d_out by the factor 1 + c_out + √c_out·Z, so a jump
across needs Z < −(1 + c_out)/√c_out (≈ −7.2 for c_out = 0.02). For ``bounded`` and ``none``, where
the outer sphere is reachable, d_out is floored at δ (with c_diff) like the inner distance, so the
step stays positive; for ``bounded`` the floor is min(δ, d*), d* = e^(−M)/|g'(R)| the distance
from R inside which g < e^(−M): farther in, u_M ≈ s² g'/g repels like the exact law
(|u| ~ s²/d_out) and is resolved as for it, with c_out (a floor δ > d* and c_diff stepped over
that drift and the driftless Brownian bridge then overestimated the outer exits: 19 in 4000 paths
for M = 20 and for M = 200, against an exact expectation of 3·10⁻⁴ and 10⁻⁸²; in 3-D a residual
of 1 in 2000 paths remained for M = 20 with c_out = 0.02, so ``bounded`` uses c_out = 0.01). Crossings between grid points are
detected without bias: besides an end point beyond a sphere, a crossing of the radial distance
y = r − ρ (ρ = ε or R) between two points with y₀, y₁ of the same sign is drawn with the Brownian-bridge probability

    P[cross | y₀, y₁] = exp(−2 y₀ y₁ / (σ_r² h)),        σ_r² = e_rᵀ a e_r.

At a crossing the exit time is t + θh with θ = |y₀| / (|y₀| + |y₁|) and the exit state is the
point x₀ + θ(x₁ − x₀) projected radially onto the sphere; the run continues from there.

The control energy ∫ ½ uᵀ a⁻¹ u dt (Fleming's cost, paper (9)–(11)) is integrated by the
trapezoid rule over each accepted step, which removes the O(h) bias of the left-point rule where
the rate ½ s² (d log g/dr)² varies fastest, at the outer sphere. The partial step θh that ends on
the ε-sphere uses the rate at its start (left-point rule): the rate on the ε-sphere grows like
1/(ε² log²(R/ε)) in 2-D and 1/ε² in 3-D, while a crossing found by the Brownian-bridge test can
start far from the sphere (the radial bridge is a one-dimensional approximation; near the centre
of a small ε-ball its crossing probability exceeds the true one), so the trapezoid rule there added
θh·rate(ε)/2, which made the mean energy diverge as ε/R → 0 (one annulus R = 1, r₀ = 0.5: 1401
against −log g = 2.99 at ε/R = 10⁻⁶). With the rate at the start the mean energy of the exact law
matches −log g(x₀) at ε/R = 10⁻², 10⁻⁴, 10⁻⁶ (tests/test_engine.py). A partial step that ends on
the outer sphere uses the trapezoid rule where the law is finite there (``bounded``, ``none``), the
left-point rule where it is infinite. Only the energy depends on this rule: paths, times and
exits do not.

Kernels
-------
Two compiled kernels run the same scheme: a scalar one for n = 2 and 3 with a = s² I, a square σ
and a closed-form law (or none), which keeps the state in scalars (the arrays padded to three
coordinates; in 2-D the third, which would add exact zeros, is left out), and the general one (any n, any σ, the
numerical law). They perform the same floating-point operations in the same order, so they give
the same paths bit for bit (``kernel="general"`` forces the general one; tested). A step is a
chain of dependent square roots, logarithms and divisions, so the scalar kernel advances four
independent paths side by side (lanes) through each phase of the step, which lets the processor
overlap their chains; a lane whose path ends takes the next one of its block. The law is
``exit_problem.radial_w_sq`` (u = s² w (x − c), w = (1/r) d log g/dr; in 2-D from r² and the
per-domain λ = log R + κ, one logarithm and one division per evaluation); the per-domain constants
(κ, λ, the distance floors) are computed once at each domain entry. The Brownian-bridge test
U < exp(−q) skips the exponential where U·(1 + q + q²/2) > 1 + 10⁻¹² (the same decision; most
tested steps). The clearance is evaluated only where its 1-Lipschitz bound
c(x_ref) − ‖x − x_ref‖ does not already exceed the running minimum (scalar kernel), which leaves
the minimum unchanged.

Random numbers
--------------
Each path has its own xoshiro256** generator, seeded by splitmix64 from (seed, path index), with
normals from the 256-layer ziggurat (Marsaglia & Tsang 2000). A path therefore depends only on (seed, path index): the
same whatever the batch size, the ``first_path`` offset or the number of threads, so chunks of a
study can be run apart and concatenated bit for bit (:meth:`BatchResult.concatenate`).

Output
------
:class:`BatchResult`: per path the termination (goal / outer / timeout), end time, number of
segments and steps, the smallest clearance to the obstacles and the workspace boundary measured at
every grid point (when obstacles are given; a sample of the path, which may come O(√h) closer
between grid points — :meth:`BatchResult.clearance_bound` gives bounds from r_max, or from R_k for
the continuous path, and the clearance of each domain centre), and per segment (shape (paths, segments, ...)) the
domain index, entry/exit times and states, the boundary exited through, the energy and r_max, the
largest ‖x − x_k‖ reached. :meth:`BatchResult.markov_string` converts one path into the
:class:`~srhc_drake.core.markov.MarkovString` that the Drake diagram also produces.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numba
import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import integer, positive
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain
from srhc_drake.core.variants import (
    ENGINE_VARIANTS,
    NONE,
    NUMERICAL,
    check_time_penalty_law,
    isotropic_variance,
)
from srhc_drake.engine.arguments import (
    clearance_arrays,
    domains_arrays,
    drift_arrays,
    noise_matrix,
    seed_value,
    vector,
)
from srhc_drake.engine.kernels import LANES, run_batch, run_batch3
from srhc_drake.engine.results import TERMINATION_NAMES, BatchResult, StepControl
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.exitlaw import time_penalty as tp

if TYPE_CHECKING:
    from srhc_drake.core.geometry import Domain
    from srhc_drake.exitlaw.numerical import NumericalExitSolution
    from srhc_drake.planning.plan import Plan
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld

__all__ = [
    "BatchResult",
    "StepControl",
    "TERMINATION_NAMES",
    "simulate_batch",
    "simulate_scenario",
    "ENGINE_VARIANTS",
]


def _numerical_tables(tables, centers, R, eps, drift_fn, sig, grid, q=0.0):
    try:
        from srhc_drake.exitlaw import numerical as ne
    except ImportError:  # pragma: no cover
        raise InputError("variant", "'numerical' needs srhc_drake.exitlaw.numerical") from None
    D, n = centers.shape
    if n != 2:
        raise InputError("variant", "'numerical' solves the exit problem in 2-D only")
    if tables is None:
        n_r, n_theta = grid if grid is not None else (ne.DEFAULT_N_R, ne.DEFAULT_N_THETA)
        tables = [
            ne.solve_annulus_exit_problem(
                centers[k],
                eps[k],
                R[k],
                drift_fn,
                sig,
                n_r=n_r,
                n_theta=n_theta,
                time_penalty=q,
            )
            for k in range(D)
        ]
    tables = list(tables)
    if len(tables) != D:
        raise InputError("tables", f"needs one table per domain ({D}), got {len(tables)}")
    args = [t.kernel_args() for t in tables]
    for k, t in enumerate(tables):
        if not (np.allclose(t.center, centers[k]) and np.isclose(t.R, R[k])):
            raise InputError(f"tables[{k}]", "was solved for another domain")
        if t.a_constant is None:
            raise InputError(f"tables[{k}]", "the engine needs a table with a constant σ")
        if getattr(t, "time_penalty", 0.0) != q:
            raise InputError(f"tables[{k}]", f"was solved for another time penalty (q = {q})")
    shapes = {a[1].shape for a in args}
    if len(shapes) != 1:
        raise InputError("tables", "all tables must use the same grid (n_r, n_theta)")
    nparams = np.ascontiguousarray(np.stack([a[0] for a in args]))
    nell = np.ascontiguousarray(np.stack([a[1] for a in args]))
    na = np.ascontiguousarray(np.stack([a[2] for a in args]))
    return nparams, nell, na


# ------------------------------------------------------------------ public API
def _law_tables(code, qon, q, Mv, s2, centers, R, eps, A, bc, has_drift, sig, tables, grid):
    """``(qtab, nparams, nell, na)``: the time-penalised law tables of the closed forms (one row
    per domain when ``qon``) and the numerical exit solutions' packed tables (``numerical``), or
    the placeholders the kernels take otherwise."""
    n = centers.shape[1]
    if qon:
        qtab = tp.penalised_tables(eps, R, n, s2, q, Mv if code == ep.BOUNDED else None)
    else:
        qtab = np.zeros((1, tp.QT_HEAD))
    if code == NUMERICAL:

        def drift_fn(X):
            return X @ A.T + bc

        nparams, nell, na = _numerical_tables(
            tables, centers, R, eps, drift_fn if has_drift else None, sig, grid, q
        )
    else:
        nparams = np.zeros((1, 13))
        nell = np.zeros((1, 1, 1, 4, 4))
        na = np.zeros((1, 3, 1, 1, 4, 4))
    return qtab, nparams, nell, na


def _path_outputs(P: int, S: int, n: int) -> tuple[np.ndarray, ...]:
    """The kernels' output arrays for ``P`` paths of at most ``S`` segments in R^n: termination,
    t_end, segment count, step count, clearance, then per segment domain, entry/exit times and
    states, exit code, energy, r_max and martingale (unwritten entries NaN / −1)."""
    return (
        np.empty(P, dtype=np.int8),
        np.empty(P),
        np.empty(P, dtype=np.int32),
        np.empty(P, dtype=np.int64),
        np.empty(P),
        np.full((P, S), -1, dtype=np.int32),
        np.full((P, S), np.nan),
        np.full((P, S), np.nan),
        np.full((P, S, n), np.nan),
        np.full((P, S, n), np.nan),
        np.full((P, S), -1, dtype=np.int8),
        np.full((P, S), np.nan),
        np.full((P, S), np.nan),
        np.full((P, S), np.nan),
    )


def simulate_batch(
    domains: Sequence[Domain],
    x0: npt.ArrayLike,
    *,
    n_paths: int,
    seed: int = 0,
    variant: str = "exact",
    M: float | None = None,
    s: float | None = None,
    sigma: npt.ArrayLike | None = None,
    drift: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    t_max: float = 200.0,
    dt_max: float = 1e-2,
    first_path: int = 0,
    obstacles: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    workspace: tuple[npt.ArrayLike, float] | None = None,
    tables: Sequence[NumericalExitSolution] | None = None,
    grid: tuple[int, int] | None = None,
    step: StepControl | None = None,
    kernel: str = "auto",
    time_penalty: float = 0.0,
    world: World | MapWorld | None = None,
    footprint: float = 0.0,
) -> BatchResult:
    """Simulate ``n_paths`` runs of the switched closed-loop SDE from ``x0`` over ``domains``.

    Parameters
    ----------
    domains : sequence of objects with ``.center`` (n,), ``.R``, ``.eps`` (e.g. ``domains.Domain``);
        the last one is the goal domain (its ε-ball is the goal ball).
    x0 : (n,) start, inside the first domain (or inside its ε-ball: then it is passed at once).
    n_paths, seed, first_path : paths ``first_path … first_path + n_paths − 1`` of the study keyed
        by ``seed`` (0 ≤ seed < 2⁶⁴); each path depends only on (seed, path index).
    variant : ``exact`` | ``paper`` | ``bounded`` (needs ``M``) | ``numerical`` | ``none`` (u = 0).
    s, sigma : σ = s·I, or a constant σ (n × m; a scalar or a diagonal vector also accepted).
        Closed-form variants need a = σσᵀ = s²·I.
    drift : (A, c) for b(x) = A x + c, or None (b = 0).
    t_max, dt_max : time limit of a run and largest step.
    obstacles : (centers (J, n), radii (J,)) to measure the clearance along each path; with
        ``workspace`` = (center, radius) the distance to the workspace boundary is included.
    tables : for ``numerical``, one ``NumericalExitSolution`` per domain (solved here when None,
        on ``grid`` = (n_r, n_theta)).
    step : :class:`StepControl` constants.
    time_penalty : the running cost q ≥ 0 of the time-penalised law (``exact``, ``bounded``,
        ``numerical``): u = a ∇log ψ with (L − q)ψ = 0 (``time_penalty.penalised_table``, one law
        table per domain; ``numerical_exit`` with ``time_penalty``); 0 is today's law, bit for bit.
    kernel : ``auto`` (the scalar kernel for n = 2, 3 with a = s² I, a square σ and a closed-form
        law or none; the general one otherwise) or ``general`` (always the general one; the two
        give the same paths bit for bit, a check of the scalar one).
    world, footprint : a :class:`~srhc_drake.world.World` (or a map world) of any shapes: the
        World path. The clearance is then the world's (less the footprint radius, ≥ 0) and each
        step draws the conservative Brownian-bridge collision verdict against the true shapes
        inflated by the footprint (:mod:`srhc_drake.engine.world_collision`); the result's
        ``t_collision`` / ``collided`` hold it; ``obstacles`` and ``workspace`` are then unused.
        None (default): the ball path, unchanged.
    """
    centers, R, eps = domains_arrays(domains)
    D, n = centers.shape
    x0 = vector("x0", x0, n)
    code, Mv, t_max, dt_max, step = _check_settings(
        variant, M, n_paths, first_path, seed, t_max, dt_max, step, kernel
    )
    b = _batch_inputs(
        first_path,
        seed,
        x0,
        centers,
        R,
        eps,
        variant,
        code,
        Mv,
        s,
        sigma,
        drift,
        time_penalty,
        tables,
        grid,
        t_max,
        dt_max,
        step,
        obstacles,
        workspace,
        world is not None,
    )
    wa = _world_arrays(world, footprint, n)
    P = int(n_paths)
    coll = np.full(P if world is not None else 1, np.nan)
    outs = _path_outputs(P, D, n)
    t0 = time.perf_counter()
    if _scalar_kernel_fits(kernel, n, b.sig, b.iso, code, world is not None):
        _run_scalar(b, outs, world is not None, wa, coll)
    else:
        _run_general(b, outs)
    wall = time.perf_counter() - t0
    t_collision = coll if world is not None else None
    return _batch_result(b, variant, outs, t_collision, wall)


def _batch_inputs(
    first_path: int,
    seed: int,
    x0: np.ndarray,
    centers: np.ndarray,
    R: np.ndarray,
    eps: np.ndarray,
    variant: str,
    code: int,
    Mv: float,
    s: float | None,
    sigma: npt.ArrayLike | None,
    drift: tuple[npt.ArrayLike, npt.ArrayLike] | None,
    time_penalty: float,
    tables: Sequence[NumericalExitSolution] | None,
    grid: tuple[int, int] | None,
    t_max: float,
    dt_max: float,
    step: StepControl,
    obstacles: tuple[npt.ArrayLike, npt.ArrayLike] | None,
    workspace: tuple[npt.ArrayLike, float] | None,
    world: bool,
) -> _Batch:
    """The kernels' inputs (:class:`_Batch`) of checked settings: the noise, drift and law
    arrays (the time-penalised and numerical tables), and the clearance's obstacles and workspace
    (the clearance always measured on the World path, ``world``)."""
    n = centers.shape[1]
    sig, a, ainv, s2max, s2, iso = _noise_arrays(s, sigma, n, code, variant)
    A, bc, has_drift = drift_arrays(drift, n)
    q = tp.check_time_penalty(time_penalty)
    check_time_penalty_law(variant, q, "time_penalty")
    qon = q > 0 and code in (ep.EXACT, ep.BOUNDED)
    qtab, nparams, nell, na = _law_tables(
        code, qon, q, Mv, s2, centers, R, eps, A, bc, has_drift, sig, tables, grid
    )
    oc, orad, wc, wr, do_clear = clearance_arrays(obstacles, workspace, n)
    if world:
        do_clear = True
    return _Batch(
        first_path=first_path,
        seed=seed,
        x0=x0,
        centers=centers,
        eps=eps,
        R=R,
        code=code,
        Mv=Mv,
        q=q,
        s2=s2,
        s2max=s2max,
        iso=iso,
        sig=sig,
        a=a,
        ainv=ainv,
        A=A,
        bc=bc,
        has_drift=has_drift,
        qon=qon,
        qtab=qtab,
        nparams=nparams,
        nell=nell,
        na=na,
        t_max=t_max,
        dt_max=dt_max,
        step=step,
        c_out=float(step.c_out_bounded if code == ep.BOUNDED else step.c_out),
        do_clear=do_clear,
        oc=oc,
        orad=orad,
        wc=wc,
        wr=wr,
    )


def _check_settings(
    variant: str,
    M: float | None,
    n_paths: int,
    first_path: int,
    seed: int,
    t_max: float,
    dt_max: float,
    step: StepControl | None,
    kernel: str,
) -> tuple[int, float, float, float, StepControl]:
    """The checked settings of :func:`simulate_batch`: ``(law code, M, t_max, dt_max, step)``
    (M = 0 unless the law is ``bounded``); InputError on an unknown variant or kernel, a missing
    or bad M, a non-integer path count or offset, a bad seed, or a non-positive time."""
    if variant not in ENGINE_VARIANTS:
        raise InputError(
            "variant", f"unknown variant {variant!r}; use one of {sorted(ENGINE_VARIANTS)}"
        )
    code = ENGINE_VARIANTS[variant]
    if code == ep.BOUNDED:
        _, Mv = ep.check_variant("bounded", M)
    else:
        Mv = 0.0
    integer("n_paths", n_paths)
    integer("first_path", first_path, minimum=0)
    seed_value(seed)
    t_max = positive("t_max", t_max)
    dt_max = positive("dt_max", dt_max)
    step = (step or StepControl()).validate()
    if kernel not in ("auto", "general"):
        raise InputError("kernel", f"must be 'auto' or 'general', got {kernel!r}")
    return code, Mv, t_max, dt_max, step


def _noise_arrays(
    s: float | None, sigma: npt.ArrayLike | None, n: int, code: int, variant: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float, bool]:
    """``(σ, a, a⁻¹, s̄², a₁₁, isotropic)`` of the noise σ = s·I or ``sigma`` (a = σσᵀ, s̄² its
    largest eigenvalue); InputError when a closed-form law is asked for with a ≠ s²·I."""
    sig = np.ascontiguousarray(noise_matrix(s, sigma, n))
    a = sig @ sig.T
    ainv = np.linalg.inv(a)
    s2max = float(np.linalg.eigvalsh(a).max())
    s2 = float(a[0, 0])
    iso = isotropic_variance(a) is not None
    if code in (ep.EXACT, ep.PAPER, ep.BOUNDED) and not iso:
        raise InputError("sigma", f"the {variant!r} law needs σσᵀ = s²·I; use 'numerical'")
    return sig, a, ainv, s2max, s2, iso


def _world_arrays(world: World | MapWorld | None, footprint: float, n: int) -> Any:
    """The World collision verdict's kernel arrays (:mod:`srhc_drake.engine.world_collision`) for
    ``world`` inflated by ``footprint``, or the placeholders of the ball path when ``world`` is
    None; InputError on a negative footprint or a world of another dimension than the domains."""
    if world is None:
        from srhc_drake.engine.world_collision import no_world_arrays

        return no_world_arrays()
    from srhc_drake.engine.world_collision import world_arrays

    fp = float(footprint)
    if not (math.isfinite(fp) and fp >= 0.0):
        raise InputError("footprint", f"must be a radius >= 0, got {footprint!r}")
    wa = world_arrays(world, fp)
    if wa.world.dim != n:
        raise InputError("world", f"is {wa.world.dim}-D, the domains are {n}-D")
    return wa


def _scalar_kernel_fits(
    kernel: str, n: int, sig: np.ndarray, iso: bool, code: int, world: bool
) -> bool:
    """Whether the scalar kernel runs the batch: n = 2 or 3, a square σ with σσᵀ = s²·I and a
    closed-form law or none, unless ``kernel="general"``; InputError when a World is given and
    the scalar kernel does not fit (the collision verdict runs only there)."""
    scalar = (
        kernel != "general"
        and n in (2, 3)
        and sig.shape[1] == n
        and iso
        and code in (NONE, ep.EXACT, ep.PAPER, ep.BOUNDED)
    )
    if world and not scalar:
        raise InputError(
            "world",
            "the World collision verdict runs in the scalar kernel: n = 2 or 3, σ = s·I and a "
            "closed-form law (exact, paper, bounded) or none",
        )
    return scalar


def _pad3(v: npt.ArrayLike, n: int) -> np.ndarray:
    """``v`` with its last axis (of length ``n``) padded with zeros to 3, C-contiguous."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3,))
    out[..., :n] = v
    return np.ascontiguousarray(out)


# The paths run in slices of at most limits.SLICE_PATHS per kernel call (for the scalar kernel a
# multiple of the lane block, which keeps the blocks of one call): Python sees a SIGINT / SIGTERM
# only between calls (issue 25, item 7); every path depends only on (seed, path index), bit for
# bit, so the slices change nothing in the paths.


@dataclass(frozen=True)
class _Batch:
    """The checked inputs of one :func:`simulate_batch` call, as the kernels take them (the
    domains' arrays, the law's code, M and tables, the noise and drift arrays, the step control
    and the clearance's obstacles and workspace)."""

    first_path: int
    seed: int
    x0: np.ndarray
    centers: np.ndarray
    eps: np.ndarray
    R: np.ndarray
    code: int
    Mv: float
    q: float
    s2: float
    s2max: float
    iso: bool
    sig: np.ndarray
    a: np.ndarray
    ainv: np.ndarray
    A: np.ndarray
    bc: np.ndarray
    has_drift: bool
    qon: bool
    qtab: np.ndarray
    nparams: np.ndarray
    nell: np.ndarray
    na: np.ndarray
    t_max: float
    dt_max: float
    step: StepControl
    c_out: float
    do_clear: bool
    oc: np.ndarray
    orad: np.ndarray
    wc: np.ndarray
    wr: float


def _run_scalar(
    b: _Batch, outs: tuple[np.ndarray, ...], world: bool, wa: Any, coll: np.ndarray
) -> None:
    """Run the batch in the scalar kernel (:func:`~srhc_drake.engine.kernels.run_batch3`), the
    state and points padded to three coordinates, into the output arrays ``outs``."""
    from srhc_drake.core.limits import SLICE_PATHS
    from srhc_drake.core.slices import path_slices

    n = b.centers.shape[1]
    P = outs[0].shape[0]
    sig3 = np.zeros((3, 3))
    sig3[:n, :n] = b.sig
    A3 = np.zeros((3, 3))
    A3[:n, :n] = b.A
    block = max(LANES, min(256, -(-P // (4 * numba.get_num_threads()))))
    x03, c3, bc3 = _pad3(b.x0, n), _pad3(b.centers, n), _pad3(b.bc, n)
    oc3, wc3 = _pad3(b.oc, n), _pad3(b.wc, n)
    for lo, hi in path_slices(P, 1.0, SLICE_PATHS, multiple=block):
        run_batch3(
            np.int64(b.first_path + lo),
            np.int64(hi - lo),
            np.int64(block),
            np.uint64(b.seed),
            np.int64(n),
            x03,
            c3,
            b.eps,
            b.R,
            np.int64(b.code),
            float(b.Mv),
            b.s2,
            b.s2max,
            sig3,
            A3,
            bc3,
            b.has_drift,
            b.qon,
            b.qtab,
            b.t_max,
            b.dt_max,
            float(b.step.c_diff),
            b.c_out,
            float(b.step.c_drift),
            float(b.step.floor),
            b.code in (ep.EXACT, ep.PAPER),
            b.step.scheme == "heun",
            np.int64(b.step.max_steps),
            b.do_clear,
            oc3,
            b.orad,
            wc3,
            float(b.wr),
            *[v[lo:hi] for v in outs],
            world,
            *wa.args(),
            coll[lo:hi] if world else coll,
        )


def _run_general(b: _Batch, outs: tuple[np.ndarray, ...]) -> None:
    """Run the batch in the general kernel (:func:`~srhc_drake.engine.kernels.run_batch`: any n,
    any σ, the numerical law) into the output arrays ``outs``."""
    from srhc_drake.core.limits import SLICE_PATHS
    from srhc_drake.core.slices import path_slices

    P = outs[0].shape[0]
    for lo, hi in path_slices(P, 1.0, SLICE_PATHS):
        run_batch(
            np.int64(b.first_path + lo),
            np.int64(hi - lo),
            np.uint64(b.seed),
            b.x0,
            b.centers,
            b.eps,
            b.R,
            np.int64(b.code),
            float(b.Mv),
            b.s2,
            b.s2max,
            b.iso,
            b.sig,
            b.a,
            b.ainv,
            b.A,
            b.bc,
            b.has_drift,
            b.qon,
            b.qtab,
            b.nparams,
            b.nell,
            b.na,
            b.t_max,
            b.dt_max,
            float(b.step.c_diff),
            b.c_out,
            float(b.step.c_drift),
            float(b.step.floor),
            b.code in (ep.EXACT, ep.PAPER, NUMERICAL),
            b.step.scheme == "heun",
            np.int64(b.step.max_steps),
            b.do_clear,
            b.oc,
            b.orad,
            b.wc,
            float(b.wr),
            *[v[lo:hi] for v in outs],
        )


def _batch_result(
    b: _Batch,
    variant: str,
    outs: tuple[np.ndarray, ...],
    t_collision: np.ndarray | None,
    wall: float,
) -> BatchResult:
    """The :class:`BatchResult` of the kernels' output arrays ``outs`` (:func:`_path_outputs`'
    order) and the settings ``b``; the clearance NaN when none was measured."""
    term, t_end, nseg, nsteps, clear, s_dom, s_t0, s_t1, s_x0, s_x1, s_exit, s_en, s_rmax, s_mg = (
        outs
    )
    return BatchResult(
        first_path=int(b.first_path),
        seed=int(b.seed),
        variant=variant,
        centers=b.centers,
        R=b.R,
        eps=b.eps,
        termination=term,
        t_end=t_end,
        n_segments=nseg,
        n_steps=nsteps,
        min_clearance=clear if b.do_clear else np.full(term.shape[0], np.nan),
        seg_domain=s_dom,
        seg_t_entry=s_t0,
        seg_t_exit=s_t1,
        seg_x_entry=s_x0,
        seg_x_exit=s_x1,
        seg_exit=s_exit,
        seg_energy=s_en,
        seg_r_max=s_rmax,
        seg_martingale=s_mg,
        wall_seconds=wall,
        t_collision=t_collision,
        meta={
            "M": b.Mv,
            "time_penalty": b.q,
            "t_max": b.t_max,
            "dt_max": b.dt_max,
            "threads": numba.get_num_threads(),
            "step": b.step.__dict__.copy(),
        },
    )


def simulate_scenario(
    scenario: Scenario,
    plan: Plan | Sequence[Domain],
    n_paths: int,
    seed: int,
    variant: str | None = None,
    **kw: Any,
) -> BatchResult:
    """:func:`simulate_batch` with everything taken from a Scenario and a Plan.

    Uses ``plan.domains`` (or ``plan`` itself if it is a sequence of domains), the scenario's start,
    drift b = A x + c, σ, controller variant (checked by ``Scenario.check_controller``), penalty
    M and time penalty q (``controller.time_penalty``), ``simulation.t_max`` / ``dt_max``, the numerical grid, and its obstacles and workspace for
    the clearance (for a ``world`` scenario its World: the World path, with the collision verdict
    against the true shapes). Keyword arguments override these.
    """
    variant = scenario.check_controller(variant)
    # a Plan (or anything with .domains), else a sequence of domains
    doms = cast("Sequence[Domain]", getattr(plan, "domains", plan))
    opts: dict[str, Any] = dict(
        variant=variant,
        M=scenario.controller.M if variant == "bounded" else None,
        sigma=scenario.sigma_matrix(),
        drift=(scenario.drift_matrix(), scenario.drift_offset()) if scenario.has_drift() else None,
        t_max=scenario.simulation.t_max,
        dt_max=scenario.simulation.dt_max,
        obstacles=(scenario.obstacle_centers, scenario.obstacle_radii),
        workspace=(scenario.workspace_center, scenario.workspace.radius),
        grid=(scenario.controller.grid_r, scenario.controller.grid_theta),
        time_penalty=float(getattr(scenario.controller, "time_penalty", 0.0)),
    )
    world = _scenario_world(scenario)
    if world is not None:  # a world scenario: the World path against its true shapes
        opts.pop("obstacles")
        opts.pop("workspace")
        opts["world"] = world
    opts.update(kw)
    x0 = opts.pop("x0", scenario.start_array)
    return simulate_batch(doms, x0, n_paths=n_paths, seed=seed, **opts)


def _scenario_world(scenario):
    """The World of a world scenario (``world:`` entry), or None for a ball scenario (and where
    the project has no world scenarios)."""
    try:
        from srhc_drake.scenario.world_settings import has_world, scenario_world
    except ImportError:
        return None
    return scenario_world(scenario) if has_world(scenario) else None


def make_domain(center: np.ndarray, R: float, eps: float) -> Domain:
    """The :class:`~srhc_drake.core.geometry.Domain` (center, R, eps)."""
    return Domain(center, R, eps)
