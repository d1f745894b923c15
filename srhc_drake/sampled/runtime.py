"""The per-sample rules a sampled-data controller applies with a design
(:class:`~srhc_drake.sampled.design.SampledDesign`; docs/sampled_data.md §1–§2): which domain is
active after a sample (:func:`advance`, past every ε-ball already reached), whether the goal is
reached (:func:`reached_goal`), the recovery annulus of a sample beyond the outer sphere
(:func:`recovery_domain`) and the command held over the period (:func:`command`, the kernel
:func:`srhc_drake.sampled.commands.sampled_control_point`).

Public API: ``advance(design, index, x)``, ``reached_goal(design, x)``,
``recovery_domain(design, index, x)``, ``command(design, index, x, out=None)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError
from srhc_drake.sampled.commands import sampled_control_point

if TYPE_CHECKING:
    from srhc_drake.planning.domains import Domain
    from srhc_drake.sampled.design import SampledDesign

__all__ = ["advance", "reached_goal", "recovery_domain", "command"]


def _point(design: SampledDesign, x: npt.ArrayLike) -> np.ndarray:
    x = np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1))
    if x.shape != (design.n,) or not np.all(np.isfinite(x)):
        raise InputError("x", f"must be a finite vector of length {design.n}")
    return x


def _index(design: SampledDesign, index: int) -> int:
    D = len(design.plan.domains)
    if isinstance(index, bool) or not isinstance(index, int | np.integer) or not 0 <= index < D:
        raise InputError("index", f"must be a domain index in [0, {D}), got {index!r}")
    return int(index)


def advance(design: SampledDesign, index: int, x: npt.ArrayLike) -> int:
    """The active domain after the sample x: while x lies in the closed ε-ball of the active domain
    (and that is not the goal domain), move to the next one, so every ball already reached is
    passed at this sample (zero-dwell segments). Returns the new index (D − 1 and x in the goal
    ball means the goal is reached: check with ``reached_goal``)."""
    index = _index(design, index)
    x = _point(design, x)
    doms = design.plan.domains
    while index < len(doms) - 1 and np.linalg.norm(x - doms[index].center) <= doms[index].eps:
        index += 1
    return index


def reached_goal(design: SampledDesign, x: npt.ArrayLike) -> bool:
    """True when the sample x lies in the goal ball (the last domain's closed ε-ball)."""
    d = design.plan.domains[-1]
    return bool(np.linalg.norm(_point(design, x) - d.center) <= d.eps)


def recovery_domain(design: SampledDesign, index: int, x: npt.ArrayLike) -> Domain | None:
    """The recovery rule for a sample x outside the active domain's closed outer ball.

    Returns the recovery annulus ``Domain(center_i, R_i + shell, eps_i)`` — same centre and
    target, outer sphere moved out by the shell; it keeps ``design.buffer`` from every obstacle —
    when x lies in its closed ball, else ``None`` (the sample is *lost*: outside its recovery
    ball; the command stays the recovery command, and the studies count the run as lost; it is
    still covered by the proof while it keeps the buffer from the obstacles). While
    the sample is in the shell the command is the strongest pull toward the centre within u_max,
    −u_max (x − x_i)/‖x − x_i‖ (:func:`command`); back inside
    ‖x − x_i‖ ≤ R_i the domain's own law applies again (no replanning, the domain sequence of
    the plan is kept).
    """
    from srhc_drake.planning.domains import Domain

    index = _index(design, index)
    x = _point(design, x)
    d = design.plan.domains[index]
    r = float(np.linalg.norm(x - d.center))
    Rr = d.R + design.shell
    return Domain(d.center, Rr, d.eps) if r <= Rr else None


def command(
    design: SampledDesign, index: int, x: npt.ArrayLike, out: np.ndarray | None = None
) -> np.ndarray:
    """The command held over the period that starts at sample x in domain ``index``
    (:func:`sampled_control_point` with that domain's row of ``point_params``)."""
    index = _index(design, index)
    x = _point(design, x)
    u = np.empty(design.n) if out is None else out
    sampled_control_point(x, design.point_params[index], u)
    return u
