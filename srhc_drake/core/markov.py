"""Markov strings: the record of one run of the switched closed-loop system.

Paper Section VI: the solution of the switched SDE (1) is a Markov string, a concatenation of
Markov processes each truncated at its exit time τ_i, joined by forced transitions with a Dirac
renewal kernel (no state reset). A run is recorded as one :class:`Segment` per domain D_i visited:
which domain (index and geometry), entry and exit times t_{i−1}, t_i, entry and exit states,
the boundary it left through, the control energy ∫ ½ uᵀ a⁻¹ u dt spent in it, and the largest
distance from the domain centre reached (so a clearance bound can be checked from the record).

The same format is produced by the Drake diagram (``ExitTimeController``) and by the batch engine,
so one analysis checks both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "COLLISION",
    "EXIT_INNER",
    "EXIT_OUTER",
    "EXIT_TIMEOUT",
    "EXITS",
    "GOAL",
    "INNER",
    "LOST",
    "MarkovString",
    "OUTER",
    "RUN_ENDS",
    "Segment",
    "TERM_COLLISION",
    "TERM_GOAL",
    "TERM_LOST",
    "TERM_OUTER",
    "TERM_TIMEOUT",
    "TERMINATIONS",
    "TIMEOUT",
]

# How a segment and a run end: the one home of their names (in records, JSON and tables) and
# of their integer codes (in the arrays of the batch engines and the study columns, and inside
# numba kernels): a code is the index of its name in EXITS / RUN_ENDS.

#: how a segment ended
INNER = "inner"  # reached the ε-sphere N_i: the nominal switch
OUTER = "outer"  # reached the outer sphere N_i^c (impossible with unbounded inputs)
TIMEOUT = "timeout"  # the run's time limit expired inside this domain
EXITS = (INNER, OUTER, TIMEOUT)
#: a segment (and run) ended by a collision of the path: the sampled batch engine stops there
COLLISION = "collision"
#: the integer codes of the exits in arrays (batch engine, study columns): index into EXITS
EXIT_INNER, EXIT_OUTER, EXIT_TIMEOUT = 0, 1, 2

#: how a run ended
GOAL = "goal"  # entered the goal ball (the last domain's ε-ball)
LOST = "lost"  # the aerial robot's run was given up (its integrator failed, a Zeno recovery)
#: every way a run can end, in the order of the codes TERM_*: Drake and the continuous batch
#: engine end a run in the first three (TERMINATIONS), the sampled engine also by a collision,
#: the aerial batch also by ``lost``
RUN_ENDS = (GOAL, OUTER, TIMEOUT, COLLISION, LOST)
TERMINATIONS = RUN_ENDS[:3]
#: the integer codes of the terminations in arrays: index into RUN_ENDS (and TERMINATIONS)
TERM_GOAL, TERM_OUTER, TERM_TIMEOUT, TERM_COLLISION, TERM_LOST = 0, 1, 2, 3, 4


@dataclass
class Segment:
    """One truncated process of the Markov string: the run inside domain D_i.

    ``r_max`` is the largest ‖x − x_i‖ at the recorded states, in the recorder's own arithmetic: a
    norm of ``x_entry − center`` evaluated elsewhere agrees with it to the relative tolerance
    :func:`srhc_drake.core.geometry.radius_rtol` (n), not bit for bit."""

    domain: int
    center: np.ndarray
    R: float
    eps: float
    t_entry: float
    t_exit: float
    x_entry: np.ndarray
    x_exit: np.ndarray
    exit: str
    energy: float
    r_max: float = math.nan

    @property
    def dwell(self) -> float:
        return self.t_exit - self.t_entry

    def to_dict(self) -> dict:
        return {
            "domain": int(self.domain),
            "center": [float(v) for v in self.center],
            "R": float(self.R),
            "eps": float(self.eps),
            "t_entry": float(self.t_entry),
            "t_exit": float(self.t_exit),
            "x_entry": [float(v) for v in self.x_entry],
            "x_exit": [float(v) for v in self.x_exit],
            "exit": self.exit,
            "energy": float(self.energy),
            "r_max": float(self.r_max),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Segment:
        return cls(
            domain=int(d["domain"]),
            center=np.asarray(d["center"], dtype=float),
            R=float(d["R"]),
            eps=float(d["eps"]),
            t_entry=float(d["t_entry"]),
            t_exit=float(d["t_exit"]),
            x_entry=np.asarray(d["x_entry"], dtype=float),
            x_exit=np.asarray(d["x_exit"], dtype=float),
            exit=str(d["exit"]),
            energy=float(d["energy"]),
            r_max=float(d.get("r_max", math.nan)),
        )


@dataclass
class MarkovString:
    """A whole run: its segments in order, how it ended, and counters of the run.

    ``recoveries`` counts outer exits after which the planner replanned and the run went on
    (bounded inputs, Section VI); ``min_clearance`` is the smallest distance to an obstacle or the
    workspace boundary measured along the simulated path (NaN when not measured);
    ``collision_free`` the simulator's verdict on the continuous path when it decides collisions
    by events instead of measuring a clearance (the sampled batch engine: Brownian-bridge
    crossing tests between samples), None when it gives none.
    """

    segments: list[Segment] = field(default_factory=list)
    termination: str = TIMEOUT
    recoveries: int = 0
    min_clearance: float = math.nan
    collision_free: bool | None = None

    @property
    def switches(self) -> int:
        """Number of forced transitions: segments that ended on their inner sphere."""
        return sum(1 for s in self.segments if s.exit == INNER)

    @property
    def arrival_time(self) -> float:
        """t at which the goal ball was entered (NaN if it was not)."""
        return self.segments[-1].t_exit if self.termination == GOAL and self.segments else math.nan

    @property
    def energy(self) -> float:
        return float(sum(s.energy for s in self.segments))

    def to_dict(self) -> dict:
        d = {
            "termination": self.termination,
            "recoveries": int(self.recoveries),
            "min_clearance": float(self.min_clearance),
            "segments": [s.to_dict() for s in self.segments],
        }
        if self.collision_free is not None:
            d["collision_free"] = bool(self.collision_free)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> MarkovString:
        return cls(
            segments=[Segment.from_dict(s) for s in d["segments"]],
            termination=str(d["termination"]),
            recoveries=int(d.get("recoveries", 0)),
            min_clearance=float(d.get("min_clearance", math.nan)),
            collision_free=None if d.get("collision_free") is None else bool(d["collision_free"]),
        )
