"""The records of a batch of runs (:class:`BatchResult`) and the step-size constants of the engine
(:class:`StepControl`); produced by :func:`srhc_drake.engine.api.simulate_batch`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import (
    EXITS,
    TERM_GOAL,
    TERM_OUTER,
    TERM_TIMEOUT,
    TERMINATIONS,
    MarkovString,
    Segment,
)

__all__ = ["BatchResult", "PathEnds", "StepControl", "TERMINATION_NAMES"]

#: names of the path termination codes (0 goal, 1 outer, 2 timeout): ``markov.TERMINATIONS``
TERMINATION_NAMES = TERMINATIONS


# ------------------------------------------------------------------ results
@dataclass
class StepControl:
    """Constants of the step-size rule (module docstring).

    c_diff: diffusive step near a sphere, h ≤ c_diff · d² / s̄²; c_out: the same at the outer sphere
    for laws that repel from it (no floor there); c_out_bounded: c_out for the ``bounded`` law,
    finer because its repelling zone next to R ends at d* (3-D, M = 20, 8000 paths: 1 spurious
    outer exit with 0.02, none with 0.01); c_drift: h ≤ c_drift · d / |b + u|;
    floor: δ = floor · ε, the distance below which the step stops shrinking (Brownian-bridge
    crossing handles the rest); max_steps: a safety limit per path (reported as a timeout).
    """

    c_diff: float = 0.05
    c_out: float = 0.02
    c_out_bounded: float = 0.01
    c_drift: float = 0.1
    floor: float = 0.1
    scheme: str = "heun"
    max_steps: int = 50_000_000

    def validate(self) -> StepControl:
        for name in ("c_diff", "c_out", "c_out_bounded", "c_drift", "floor"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and 0 < v <= 1):
                raise InputError(f"step.{name}", f"must be a number in (0, 1], got {v!r}")
        if self.scheme not in ("heun", "euler"):
            raise InputError("step.scheme", f"must be 'heun' or 'euler', got {self.scheme!r}")
        integer("step.max_steps", self.max_steps)
        return self


class PathEnds:
    """How each path of a batch ended, from its ``termination`` codes (``markov.TERM_*``) and
    ``t_end``: shared by the continuous-time and the sampled-data batch results."""

    # Provided by the dataclasses that inherit this (BatchResult, SampledBatchResult).
    termination: np.ndarray
    t_end: np.ndarray
    centers: np.ndarray
    R: np.ndarray
    eps: np.ndarray
    seg_domain: np.ndarray
    seg_t_exit: np.ndarray
    seg_x_exit: np.ndarray
    seg_exit: np.ndarray
    seg_energy: np.ndarray

    @property
    def n_paths(self) -> int:
        return int(self.termination.shape[0])

    @property
    def goal(self) -> np.ndarray:
        return self.termination == TERM_GOAL

    @property
    def outer(self) -> np.ndarray:
        return self.termination == TERM_OUTER

    @property
    def timeout(self) -> np.ndarray:
        return self.termination == TERM_TIMEOUT

    @property
    def arrival_time(self) -> np.ndarray:
        """t at which the goal ball was entered; NaN for runs that did not reach it."""
        return np.where(self.goal, self.t_end, np.nan)

    def _check_row(self, i: object) -> int:
        if not isinstance(i, int | np.integer) or not 0 <= i < self.n_paths:
            raise InputError("i", f"must be a path row in [0, {self.n_paths}), got {i!r}")
        return int(i)

    def _segment(
        self,
        i: int,
        s: int,
        t_entry: float,
        x_entry: npt.ArrayLike,
        exit_names: Sequence[str],
        r_max: float = math.nan,
    ) -> Segment:
        """Segment ``s`` of path ``i`` from the per-segment arrays (``seg_domain``,
        ``seg_t_exit``, ``seg_x_exit``, ``seg_exit`` read through ``exit_names``,
        ``seg_energy``) and the domains (``centers``, ``R``, ``eps``), entered at
        (``t_entry``, ``x_entry``)."""
        d = int(self.seg_domain[i, s])
        return Segment(
            domain=d,
            center=self.centers[d].copy(),
            R=float(self.R[d]),
            eps=float(self.eps[d]),
            t_entry=float(t_entry),
            t_exit=float(self.seg_t_exit[i, s]),
            x_entry=np.array(x_entry, float),
            x_exit=self.seg_x_exit[i, s].copy(),
            exit=exit_names[int(self.seg_exit[i, s])],
            energy=float(self.seg_energy[i, s]),
            r_max=float(r_max),
        )


@dataclass
class BatchResult(PathEnds):
    """Records of ``n_paths`` runs (paths ``first_path`` … ``first_path + n_paths − 1``).

    Per path (shape (P,)): ``termination`` (0 goal, 1 outer, 2 timeout; names in
    ``TERMINATION_NAMES``), ``t_end``, ``n_segments``, ``n_steps``, ``min_clearance`` (NaN when no
    obstacles were given). Per segment (shape (P, S) or (P, S, n), S = number of domains, valid for
    segment index < n_segments): ``seg_domain``, ``seg_t_entry``, ``seg_t_exit``, ``seg_x_entry``,
    ``seg_x_exit``, ``seg_exit`` (0 inner, 1 outer, 2 timeout), ``seg_energy``, ``seg_r_max``,
    ``seg_martingale``.

    ``seg_martingale`` is Σ_steps ∇log g(x_j)·σΔW_j = Σ (a⁻¹u(x_j))·σΔW_j over the segment's steps,
    with ∇log g at the left point and the full increment of the step that ends the segment: a
    stopped discrete martingale with mean exactly zero whatever the law (optional stopping; ΔW_j
    is independent of x_j). ``seg_energy + seg_martingale`` is therefore an estimator of the mean
    energy with the same expectation and, for the optimal law, a much smaller variance (Itô:
    d log g(x) = ½|σᵀ∇log g|² dt + ∇log g·σ dW along the controlled path, so energy + martingale ≈
    I(x_entry) − I(x_exit) path by path). Zero for ``none``.
    """

    first_path: int
    seed: int
    variant: str
    centers: np.ndarray
    R: np.ndarray
    eps: np.ndarray
    termination: np.ndarray
    t_end: np.ndarray
    n_segments: np.ndarray
    n_steps: np.ndarray
    min_clearance: np.ndarray
    seg_domain: np.ndarray
    seg_t_entry: np.ndarray
    seg_t_exit: np.ndarray
    seg_x_entry: np.ndarray
    seg_x_exit: np.ndarray
    seg_exit: np.ndarray
    seg_energy: np.ndarray
    seg_r_max: np.ndarray
    seg_martingale: np.ndarray
    wall_seconds: float = math.nan
    meta: dict = field(default_factory=dict)
    #: World path (``simulate_batch(world=...)``): per path the time of its first collision with
    #: the true shapes (NaN: none; engine.world_collision); None on the ball path
    t_collision: np.ndarray | None = None

    @property
    def collided(self) -> np.ndarray | None:
        """Per path: a collision with the world's true shapes was drawn (None on the ball path,
        whose verdict is ``min_clearance``)."""
        return None if self.t_collision is None else np.isfinite(self.t_collision)

    def valid(self) -> np.ndarray:
        """(P, S) mask of the recorded segments."""
        return np.arange(self.seg_domain.shape[1])[None, :] < self.n_segments[:, None]

    @property
    def energy(self) -> np.ndarray:
        """Total control energy of each run, Σ over its segments."""
        return np.where(self.valid(), self.seg_energy, 0.0).sum(axis=1)

    def markov_string(self, i: int) -> MarkovString:
        """Path ``i`` (0-based row of this batch) as a :class:`~srhc_drake.core.markov.MarkovString`."""
        i = self._check_row(i)
        segs = [
            self._segment(
                i, s, self.seg_t_entry[i, s], self.seg_x_entry[i, s], EXITS, self.seg_r_max[i, s]
            )
            for s in range(int(self.n_segments[i]))
        ]
        return MarkovString(
            segments=segs,
            termination=TERMINATION_NAMES[int(self.termination[i])],
            min_clearance=float(self.min_clearance[i]),
            collision_free=None if (hit := self.collided) is None else not bool(hit[i]),
        )

    def clearance_bound(
        self, obstacle_centers: npt.ArrayLike, obstacle_radii: npt.ArrayLike, *, use_R: bool = False
    ) -> np.ndarray:
        """Per path, min over its segments of min_j (‖x_k − c_j‖ − r_j) − ρ_k, the clearance of the
        ball B(x_k, ρ_k) around each visited domain centre.

        ρ_k = r_max (the largest distance reached at the grid points, so a bound for the sampled
        path), or with ``use_R`` ρ_k = R_k, a bound for the continuous path of every segment that
        did not exit through its outer sphere (the path stays in B(x_k, R_k) until it exits).
        """
        oc = np.asarray(obstacle_centers, dtype=float).reshape(-1, self.centers.shape[1])
        orad = np.asarray(obstacle_radii, dtype=float).reshape(-1)
        if orad.size == 0:
            return np.full(self.n_paths, np.inf)
        dc = np.linalg.norm(self.centers[:, None, :] - oc[None], axis=-1) - orad  # (D, J)
        per_dom = dc.min(axis=1)  # (D,)
        dom = np.maximum(self.seg_domain, 0)
        rho = self.R[dom] if use_R else self.seg_r_max
        b = per_dom[dom] - rho
        return np.where(self.valid(), b, np.inf).min(axis=1)

    @classmethod
    def concatenate(cls, parts: Sequence[BatchResult]) -> BatchResult:
        """Join consecutive chunks (``first_path`` contiguous, same seed and domains)."""
        parts = list(parts)
        if not parts:
            raise InputError("parts", "needs at least one BatchResult")
        p0 = parts[0]
        nxt = p0.first_path
        for p in parts:
            if p.first_path != nxt or p.seed != p0.seed or p.variant != p0.variant:
                raise InputError("parts", "chunks must be consecutive, with one seed and variant")
            if not (np.array_equal(p.centers, p0.centers) and np.array_equal(p.R, p0.R)):
                raise InputError("parts", "chunks must share the domains")
            nxt += p.n_paths
        arrays = {}
        for name in cls.__dataclass_fields__:
            v = getattr(p0, name)
            if isinstance(v, np.ndarray) and name not in ("centers", "R", "eps"):
                arrays[name] = np.concatenate([getattr(p, name) for p in parts])
        return cls(
            first_path=p0.first_path,
            seed=p0.seed,
            variant=p0.variant,
            centers=p0.centers,
            R=p0.R,
            eps=p0.eps,
            wall_seconds=float(sum(p.wall_seconds for p in parts)),
            meta=dict(p0.meta),
            **arrays,
        )
