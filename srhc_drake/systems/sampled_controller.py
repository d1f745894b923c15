"""The sampled-data exit-time controller: the switched law executed at a fixed control rate.

A robot reads its state every Δ = 1/rate seconds, holds the command until the next sample
(zero-order hold) and saturates it. :class:`SampledExitTimeController` is that controller as a
Drake ``LeafSystem``, driven by one ``DeclarePeriodicDiscreteUpdateEvent`` at period Δ (offset 0,
so the first sample is at t = 0). At the sample t_k it reads x_k = x(t_k) on its ``x`` input and,
with D_i = {ε_i < ‖x − x_i‖ < R_i} the active domain:

* goal: in the goal domain (the last one, whose ε-ball is the goal ball), ‖x_k − goal‖ ≤
  goal_tolerance ends the run (``ReachedTermination``); the segment closes with exit ``inner``;
* switch: otherwise ‖x_k − x_i‖ ≤ ε_i (the sample lies in the closed active ε-ball) closes the
  segment with exit ``inner`` and makes D_{i+1} active, advancing past every ε-ball the sample
  already lies in (:func:`srhc_drake.planning.switching.advance_horizon`, the planner system's rule; the
  domains passed are zero-dwell segments, as in the continuous controller and the batch engine);
* command: u_k, held over [t_k, t_{k+1}), from the law of the (new) active domain at x_k.

With a sampled-data design (:mod:`srhc_drake.sampled.design`, ``design_for_rate``) the law is the
design's: the bounded law of Section VI with the domain's penalty M_i (sup‖u_M‖ ≤ u_max), and ‖u‖
≤ u_max; a sample beyond the outer sphere, in the recovery shell R_i < ‖x − x_i‖ ≤ R_i + w, gets
the recovery command (the pull u_max toward x_i) and the run stays in
D_i — the design's recovery rule (``srhc_drake.sampled.runtime.recovery_domain``): each entry of the
samples into the shell is counted as a recovery (the batch engine's ``recovery_episodes``); a
sample beyond the recovery ball is *lost* (counted; the command is still the recovery command). All of
it is ``srhc_drake.sampled.commands.sampled_control_point``, the single home of the sampled command,
which the batch engine's sampled mode calls too.

Without a design the continuous-time law of :mod:`srhc_drake.exitlaw.closed_form` (``control_row`` on
``ExitLaw.params``, the code of the continuous controller) is sampled as it is — no bound, no
buffer, no recovery: a sample on or beyond the outer sphere, where the law is undefined, ends the
run with termination ``outer``. That is the naive reference the design is measured against.

The control energy ∫ ½ uᵀ a⁻¹ u dt (the incremental cost after eq. (11), a = s² I) is exact for a
held command: each period adds ½ ‖u_k‖²/s² · (t_{k+1} − t_k), added at the next sample (and for
the last, partial period when the run ends).

State (all discrete, so that a sample is one Python call with no copy of Python objects):

``u`` group (n)
    the held command u_k; the ``u`` output port is this state (no Python call to read it).
``mode`` group
    entry time, entry energy and entry state of the open segment, the cumulative energy, the time
    of the last sample, counters (samples, switches, terminal outer exits, shell entries, lost samples,
    samples at the input bound), the run status, the number of recorded segments, the run's
    constants (goal, tolerance, u_max, 1/s², kind of law) and the law parameters of the active
    domain (the precompiled law evaluation: one compiled call per sample, :func:`sample_step`).
``window`` group
    the current horizon, the active domain first: per slot (index, centre, ε, R, is_goal).
``record`` group
    the closed segments of the Markov string, one row each (domain, centre, ε, R, exit time,
    exit state, exit kind, energy); a segment's entry is the previous one's exit (no state
    reset: the Dirac renewal kernel of Section VI), the first one's the start.

Output ports: ``u`` (held command), ``plan`` (a :class:`~srhc_drake.planning.plan_sources.Horizon` decoded from
the window, for the visualizer; the window group holds as many domains as the source's
``horizon``, and the ``history`` is decoded from the record: the domains made active so far, from
whose reached ε-balls the visualizer senses as the planner did) and ``markov_string`` (a :class:`~srhc_drake.core.markov.MarkovString`
decoded from the record: the same format as the continuous controller's, so
``srhc_drake.planning.verdicts.check_run`` checks it unchanged; its switch times and states are sample times and
sampled states, so a switch state lies in the closed ε-ball rather than on its sphere).

The plant between samples is the diagram's (``diagrams/sampled.py``): with a held command and
held noise the affine plant's increment over one noise period is exactly u h + σ ξ √h, so the
sampled states have the law of the zero-order-hold SDE when the noise period divides Δ.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from srhc_drake.core.checks import positive
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain
from srhc_drake.core.jit import kernel
from srhc_drake.core.markov import (
    GOAL,
    INNER,
    OUTER,
    TERM_GOAL,
    TERM_OUTER,
    TIMEOUT,
    MarkovString,
    Segment,
)
from srhc_drake.exitlaw.closed_form import ExitLaw, control_row
from srhc_drake.planning.plan_sources import FixedPlanSource, Horizon, horizon_domain
from srhc_drake.planning.switching import advance_horizon
from srhc_drake.sampled.commands import sampled_control_point

if TYPE_CHECKING:
    from pydrake.systems.framework import Context

    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.plan_sources import RecedingHorizonSource
    from srhc_drake.sampled.design import SampledDesign
    from srhc_drake.scenario.model import Scenario

__all__ = ["SampledExitTimeController", "sample_step", "hold_command"]

# sample outcomes (sample_step)
HOLD, SWITCH, OUTSIDE, GOAL_REACHED, DONE = 0, 1, 2, 3, 4
# run status (mode[STATUS])
#: the codes of markov.RUN_ENDS as discrete-state values; RUNNING (not an end) is negative
RUNNING, STATUS_GOAL, STATUS_OUTER = -1.0, float(TERM_GOAL), float(TERM_OUTER)
# the law of the mode group: the sampled design's (bounded, recovery shell, saturated) or a
# continuous-time law of exit_problem sampled as it is (the naive reference)
DESIGN, NAIVE = 0.0, 1.0
# exit codes of a recorded segment
_EXIT_CODES = {INNER: 0.0, OUTER: 1.0, TIMEOUT: 2.0}
_EXIT_NAMES = {0: INNER, 1: OUTER, 2: TIMEOUT}

# layout of the mode group: scalars, the run's constants, then the goal (n), the entry state of
# the open segment x_entry (n) and the law params of the active domain (n + 6)
T_ENTRY, E_ENTRY, ENERGY, LAST_T = 0, 1, 2, 3
SAMPLES, SWITCHES, OUTER_EXITS, RECOVERIES, AT_BOUND = 4, 5, 6, 7, 8
STATUS, ROWS, IS_GOAL, IN_SHELL, LOST = 9, 10, 11, 12, 13
GOAL_TOL, U_MAX, INV_S2, KIND = 14, 15, 16, 17
_SCALARS = 18  # goal at [_SCALARS, _SCALARS + n), x_entry next, then the law params


@kernel
def hold_command(x, cmd, mode):
    """cmd ← the command held from the sample x, for the active domain's law (its params at the
    end of ``mode``). Returns 0 (x in the closed outer ball), 1 (x in the recovery shell) or 2
    (x beyond the recovery ball: lost; the recovery command is still written); with the naive
    law 0, or 2 where the law is undefined (‖x − x_i‖ ≥ R_i, cmd NaN).

    ``DESIGN``: ``srhc_drake.sampled.commands.sampled_control_point`` (the bounded law with the
    domain's M, the pull u_max toward the centre beyond the outer sphere). A sample in the shell
    after one in the outer ball is an entry into the shell (a recovery: the recovery command is
    applied); lost samples are counted. ``NAIVE``: ``exit_problem.control_row`` on
    ``ExitLaw.params`` (the continuous-time law, unbounded). Samples whose command is at the
    bound (‖u‖ ≥ u_max (1 − 10⁻⁹)) are counted."""
    n = x.shape[0]
    p = mode[_SCALARS + 2 * n :]
    if mode[KIND] == DESIGN:
        code = sampled_control_point(x, p, cmd)
        if code == 0:
            mode[IN_SHELL] = 0.0
        else:
            if mode[IN_SHELL] == 0.0:
                mode[IN_SHELL] = 1.0
                mode[RECOVERIES] += 1.0
            if code == 2:
                mode[LOST] += 1.0
    else:
        dl = control_row(
            x.reshape((1, n)),
            0,
            p[:n],
            p[n],
            p[n + 1],
            p[n + 2],
            int(p[n + 3]),
            p[n + 4],
            cmd.reshape((1, n)),
        )
        code = 2 if dl != dl else 0
    q = 0.0
    for k in range(n):
        q += cmd[k] * cmd[k]
    um = mode[U_MAX]
    if q >= um * um * (1.0 - 1e-9):
        mode[AT_BOUND] += 1.0
    return code


@kernel
def sample_step(x, t, cmd, mode):
    """One sample at time t with sampled state x (module docstring), in place on the ``u``
    group ``cmd`` and the ``mode`` group:

    adds the energy ½ ‖u‖²/s² (t − t_last) of the command held since the last sample, counts the
    sample, and returns GOAL_REACHED (goal domain, x in the closed goal ball), SWITCH (x in the
    closed active ε-ball), OUTSIDE (naive law only: ‖x − x_i‖ ≥ R_i) or HOLD, in which case
    ``cmd`` is the new held command (:func:`hold_command`). The events are handled by the
    caller; a run that has ended returns DONE. The goal, its tolerance, u_max, 1/s² and the kind
    of law are constants in ``mode`` (a call with four arguments: numba's dispatch from Python
    costs per argument)."""
    if mode[STATUS] != RUNNING:
        return DONE
    n = x.shape[0]
    e = 0.0
    for k in range(n):
        e += cmd[k] * cmd[k]
    mode[ENERGY] += 0.5 * mode[INV_S2] * e * (t - mode[LAST_T])
    mode[LAST_T] = t
    mode[SAMPLES] += 1.0
    goal = mode[_SCALARS : _SCALARS + n]
    p = mode[_SCALARS + 2 * n :]
    r2 = 0.0
    for k in range(n):
        d = x[k] - p[k]
        r2 += d * d
    r = math.sqrt(r2)
    if mode[IS_GOAL] != 0.0:
        g2 = 0.0
        for k in range(n):
            d = x[k] - goal[k]
            g2 += d * d
        if math.sqrt(g2) <= mode[GOAL_TOL]:
            return GOAL_REACHED
    elif r <= p[n]:
        return SWITCH
    if mode[KIND] == NAIVE and r >= p[n + 1]:
        return OUTSIDE
    hold_command(x, cmd, mode)
    return HOLD


class SampledExitTimeController(LeafSystem):
    """The sampled-data exit-time controller (see the module docstring).

    .. pydrake_system::

        name: SampledExitTimeController
        input_ports:
        - x
        output_ports:
        - u
        - plan
        - markov_string

    Two ways to build it:

    ``design`` (a :class:`srhc_drake.sampled.design.SampledDesign`)
        the design for the rate: its plan (a fixed sequence of domains, the goal domain last),
        the bounded law with its M_i per domain, the recovery shell and ‖u‖ ≤ u_max, all through
        ``srhc_drake.sampled.commands.sampled_control_point``; ``source`` defaults to the
        design's plan.
    ``variant`` (exact | paper | bounded with ``M``), no design
        the continuous-time law of :mod:`srhc_drake.exitlaw.closed_form` sampled as it is: no bound, no
        buffer, no recovery — a sample outside the active domain ends the run (termination
        ``outer``). The reference that shows what the design buys.

    Parameters
    ----------
    n : dimension.
    a : a = σσᵀ = s² I (the closed-form laws; ``numerical`` is not offered at a sample rate).
    source : the horizon source (``start(x0)``, ``next(h, x)`` returning a
        :class:`~srhc_drake.planning.plan_sources.Horizon`), e.g. ``FixedPlanSource`` over a plan.
    x0 : the initial state.
    rate_hz : the control rate; Δ = 1/rate_hz (must be the design's rate).
    capacity : most segments a run can record (the record is preallocated state).
    """

    def __init__(
        self,
        n: int,
        a: npt.ArrayLike,
        source: FixedPlanSource | RecedingHorizonSource | None = None,
        x0: npt.ArrayLike | None = None,
        *,
        rate_hz: float,
        design: SampledDesign | None = None,
        variant: str = "exact",
        M: float | None = None,
        capacity: int = 64,
    ):
        super().__init__()
        a = np.asarray(a, dtype=float)
        if a.shape != (n, n):
            raise InputError("a", f"must be {n}×{n}")
        s2 = float(a[0, 0])
        if not np.allclose(a, s2 * np.eye(n), rtol=1e-12, atol=1e-14):
            raise InputError("controller", "a sampled controller needs a = s²·I (closed form)")
        rate_hz = positive("rate_hz", rate_hz)
        if isinstance(capacity, bool) or not isinstance(capacity, int) or capacity < 2:
            raise InputError("capacity", f"must be an integer ≥ 2, got {capacity!r}")
        if x0 is None:
            raise InputError("x0", "the initial state is required")
        self.n = n
        self.rate_hz = rate_hz
        self.period = 1.0 / rate_hz
        self.design = design
        self.capacity = capacity
        self._a = a
        self._s2 = s2
        self._inv_s2 = 1.0 / s2
        self._x0 = np.asarray(x0, dtype=float).copy()
        if self._x0.shape != (n,):
            raise InputError("x0", f"must have {n} numbers")
        self._params: dict[tuple, np.ndarray] = {}
        if design is not None:
            if abs(design.rate_hz - rate_hz) > 1e-9 * rate_hz:
                raise InputError("rate_hz", f"{rate_hz} differs from the design's {design.rate_hz}")
            if abs(design.s2 - s2) > 1e-12 * s2:
                raise InputError("a", "differs from the design's s²")
            self.variant = "bounded"
            self.u_max = float(design.u_max)
            self._M = None
            self._design_rows = {
                (np.asarray(d.center, float).tobytes(), float(d.eps), float(d.R)): row
                for d, row in zip(design.plan.domains, design.point_params)
            }
            if source is None:
                last = design.plan.domains[-1]
                source = FixedPlanSource(list(design.plan.domains), last.center, last.eps)
        else:
            if variant not in ("exact", "paper", "bounded"):
                raise InputError(
                    "controller",
                    f"a sampled controller runs exact | paper | bounded, not {variant!r}",
                )
            if variant == "bounded" and M is None:
                raise InputError("M", "the bounded variant needs a penalty M")
            if source is None:
                raise InputError("source", "a controller without a design needs a plan source")
            self.variant = variant
            self.u_max = math.inf
            self._M = M
        self.source = source

        h0 = source.start(self._x0)
        self.initial_horizon = h0
        self.goal = np.ascontiguousarray(h0.goal, dtype=float)
        self.goal_tolerance = float(h0.goal_tolerance)
        self.slots = max(len(h0.domains), int(getattr(source, "horizon", 0) or 0), 1)
        self._row = 2 * n + 6  # domain, centre (n), ε, R, t_exit, x_exit (n), exit, energy
        self._slot = n + 4  # index, centre (n), ε, R, is_goal

        # the law params of a domain: n + 6 numbers, or with a time penalty the design's
        # point_params row (a flag and the law table follow; all rows have one length)
        width = n + 6 if design is None else int(design.point_params.shape[1])
        mode0 = np.zeros(_SCALARS + 2 * n + width)
        mode0[STATUS] = RUNNING
        mode0[GOAL_TOL] = self.goal_tolerance
        mode0[U_MAX] = self.u_max
        mode0[INV_S2] = self._inv_s2
        mode0[KIND] = DESIGN if design is not None else NAIVE
        mode0[_SCALARS : _SCALARS + n] = self.goal
        self._xe = slice(_SCALARS + n, _SCALARS + 2 * n)  # x_entry in the mode group
        mode0[self._xe] = self._x0
        self._set_active(mode0, h0.active)
        window0 = np.zeros(self.slots * self._slot)
        self._write_window(window0, h0)
        self._u_index = self.DeclareDiscreteState(n)
        self._mode_index = self.DeclareDiscreteState(mode0)
        self._window_index = self.DeclareDiscreteState(window0)
        self._record_index = self.DeclareDiscreteState(capacity * self._row)

        self.x_port = self.DeclareVectorInputPort("x", n)
        # plain ints and a bound method for the fast path (no index conversion per call)
        self._eval_x = self.x_port.Eval
        self._u_group, self._mode_group = int(self._u_index), int(self._mode_index)
        self.u_port = self.DeclareStateOutputPort("u", self._u_index)
        self.plan_port = self.DeclareAbstractOutputPort(
            "plan",
            lambda: AbstractValue.Make(h0),
            self._calc_plan,
            prerequisites_of_calc={
                self.discrete_state_ticket(self._window_index),
                self.discrete_state_ticket(self._mode_index),
                self.discrete_state_ticket(self._record_index),
            },
        )
        self.markov_port = self.DeclareAbstractOutputPort(
            "markov_string",
            lambda: AbstractValue.Make(MarkovString()),
            self._calc_markov,
            prerequisites_of_calc={
                self.discrete_state_ticket(self._record_index),
                self.discrete_state_ticket(self._mode_index),
            },
        )
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._on_sample)

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        source: FixedPlanSource | RecedingHorizonSource | None = None,
        *,
        rate_hz: float,
        design: SampledDesign | None = None,
        variant: str | None = None,
        M: float | None = None,
        capacity: int = 64,
    ) -> SampledExitTimeController:
        """The controller for a scenario (a = σσᵀ, x0 = start). Without a ``design``: the
        scenario's variant (or ``variant``) sampled as it is, M defaulting to
        ``controller.M``."""
        if design is None:
            variant = scenario.check_controller(variant)
            if variant == "bounded" and M is None:
                M = scenario.controller.M
        return cls(
            scenario.n,
            scenario.a_matrix(),
            source,
            scenario.start_array,
            rate_hz=rate_hz,
            design=design,
            variant=variant or "bounded",
            M=M if variant == "bounded" else None,
            capacity=capacity,
        )

    # ------------------------------------------------------------------ laws
    def law_params(self, domain: Domain) -> np.ndarray:
        """The law parameters of a domain as the compiled step reads them (n + 6 numbers): with a
        design its row of ``design.point_params`` (c, ε, R, s², M_i, u_max, R + w, and with a time
        penalty a flag 1 and the domain's law table:
        ``srhc_drake.sampled.commands.sampled_control_row_q``); else ``ExitLaw.params`` (c, ε, R,
        s², variant code, M) and a 0."""
        key = (np.asarray(domain.center, float).tobytes(), float(domain.eps), float(domain.R))
        p = self._params.get(key)
        if p is None:
            if self.design is not None:
                row = self._design_rows.get(key)
                if row is None:
                    raise InputError("plan", f"domain {domain.index} is not one of the design's")
                p = np.asarray(row, dtype=float)
            else:
                law = ExitLaw(
                    domain.center,
                    domain.eps,
                    domain.R,
                    a=self._a,
                    variant=self.variant,
                    M=self._M if self.variant == "bounded" else None,
                )
                p = np.concatenate([law.params, [0.0]])
            self._params[key] = p
        return p

    def _set_active(self, mode: np.ndarray, d: Domain) -> None:
        n = self.n
        mode[_SCALARS + 2 * n :] = self.law_params(d)
        mode[IS_GOAL] = 1.0 if d.is_goal else 0.0

    # --------------------------------------------------------------- encoding
    def _write_window(self, window: np.ndarray, h: Horizon) -> None:
        n, w = self.n, self._slot
        window[:] = 0.0
        window[0::w] = -1.0  # empty slots
        for j, d in enumerate(h.domains[: self.slots]):
            row = window[j * w : (j + 1) * w]
            row[0] = d.index
            row[1 : 1 + n] = d.center
            row[1 + n] = d.eps
            row[2 + n] = d.R
            row[3 + n] = 1.0 if d.is_goal else 0.0

    def _horizon(self, window: np.ndarray, mode: np.ndarray) -> Horizon:
        n, w = self.n, self._slot
        doms = []
        for j in range(self.slots):
            row = window[j * w : (j + 1) * w]
            if row[0] < 0:
                break
            doms.append(
                Domain(
                    row[1 : 1 + n],
                    float(row[2 + n]),
                    float(row[1 + n]),
                    index=int(row[0]),
                    is_goal=bool(row[3 + n]),
                )
            )
        return Horizon(
            tuple(doms), self.goal, self.goal_tolerance, recoveries=int(mode[RECOVERIES])
        )

    def _append(
        self,
        record: list,
        mode: np.ndarray,
        d: Domain,
        t: float,
        x: np.ndarray,
        exit_kind: str,
        energy: float,
    ) -> None:
        k = int(mode[ROWS])
        if k >= self.capacity:
            raise RuntimeError(
                f"the Markov string has more than {self.capacity} segments; build the "
                "controller with a larger capacity"
            )
        n, w = self.n, self._row
        row = record[k * w : (k + 1) * w]
        row[0] = d.index
        row[1 : 1 + n] = d.center
        row[1 + n] = d.eps
        row[2 + n] = d.R
        row[3 + n] = t
        row[4 + n : 4 + 2 * n] = x
        row[4 + 2 * n] = _EXIT_CODES[exit_kind]
        row[5 + 2 * n] = energy
        mode[ROWS] = k + 1

    def _segments(self, record: list, upto: int) -> list[Segment]:
        n, w = self.n, self._row
        segs = []
        t_prev, x_prev = 0.0, self._x0.copy()
        for k in range(upto):
            row = record[k * w : (k + 1) * w]
            x_exit = np.array(row[4 + n : 4 + 2 * n])
            segs.append(
                Segment(
                    domain=int(row[0]),
                    center=np.array(row[1 : 1 + n]),
                    R=float(row[2 + n]),
                    eps=float(row[1 + n]),
                    t_entry=t_prev,
                    t_exit=float(row[3 + n]),
                    x_entry=x_prev,
                    x_exit=x_exit,
                    exit=_EXIT_NAMES[int(row[4 + 2 * n])],
                    energy=float(row[5 + 2 * n]),
                )
            )
            t_prev, x_prev = float(row[3 + n]), x_exit
        return segs

    # ----------------------------------------------------------------- sample
    def _on_sample(self, context, discrete_state):
        # the fast path: one input evaluation, two state views, one compiled call
        x = self._eval_x(context)
        cmd = discrete_state.get_mutable_value(self._u_group)
        mode = discrete_state.get_mutable_value(self._mode_group)
        code = sample_step(x, context.get_time(), cmd, mode)
        if code == HOLD:
            return None
        if code == DONE:
            return EventStatus.DidNothing()
        return self._on_event(code, context.get_time(), x, cmd, mode, discrete_state)

    def _close(
        self, mode: np.ndarray, record: list, h: Horizon, t: float, x: np.ndarray, exit_kind: str
    ) -> None:
        """Close the active segment at the sample (t, x) and open the next one there."""
        e = float(mode[ENERGY])
        self._append(record, mode, h.active, t, x, exit_kind, e - mode[E_ENTRY])
        mode[T_ENTRY] = t
        mode[E_ENTRY] = e
        mode[self._xe] = x

    def _on_event(self, code, t, x, cmd, mode, discrete_state):
        window = discrete_state.get_mutable_value(self._window_index)
        record = discrete_state.get_mutable_value(self._record_index)
        x = np.array(x)
        h = self._horizon(window, mode)
        if code == OUTSIDE:  # the naive law only: the run ends
            self._close(mode, record, h, t, x, OUTER)
            mode[OUTER_EXITS] += 1
            return self._end(mode, cmd, STATUS_OUTER, "a sample left the active domain")
        self._close(mode, record, h, t, x, INNER)
        mode[SWITCHES] += 1
        if code == GOAL_REACHED:
            return self._end(mode, cmd, STATUS_GOAL, "goal ball reached at a sample")
        new = advance_horizon(self.source, self.source.next(h, x), x)
        for k in new.skipped:  # zero-dwell segments of the ε-balls the sample already lies in
            self._append(record, mode, k, t, x, INNER, 0.0)
            mode[SWITCHES] += 1
        self._write_window(window, new)
        self._set_active(mode, new.active)
        d = new.active
        if d.is_goal and float(np.linalg.norm(x - self.goal)) <= self.goal_tolerance:
            # the sample lies in the goal ball when the goal domain becomes active
            self._append(record, mode, d, t, x, INNER, 0.0)
            mode[SWITCHES] += 1
            return self._end(mode, cmd, STATUS_GOAL, "goal ball reached at a sample")
        if hold_command(x, cmd, mode) == 2 and mode[KIND] == NAIVE:
            self._close(mode, record, new, t, x, OUTER)
            mode[OUTER_EXITS] += 1
            return self._end(mode, cmd, STATUS_OUTER, "the new domain does not contain the sample")
        return EventStatus.Succeeded()

    def _end(self, mode: np.ndarray, cmd: np.ndarray, status: float, why: str) -> EventStatus:
        mode[STATUS] = status
        cmd[:] = 0.0
        return EventStatus.ReachedTermination(self, why)

    # ----------------------------------------------------------------- output
    def _calc_plan(self, context, output):
        """The horizon of the window group, with its ``history``: the domains of the recorded
        segments (every domain made active and left, the zero-dwell ones included), then the
        active one while the run goes (a finished run's last segment is its active domain). The
        visualizer senses with the reached ε-balls of this history, as the planner did at the
        switch samples (docs/sensing.md, "At a control rate")."""
        window = context.get_discrete_state(self._window_index).get_value()
        mode = context.get_discrete_state(self._mode_index).get_value()
        record = context.get_discrete_state(self._record_index).get_value()
        h = self._horizon(window, mode)
        hist = [
            horizon_domain(s.domain, s, self.goal, self.goal_tolerance)
            for s in self._segments(record, int(mode[ROWS]))
        ]
        if mode[STATUS] == RUNNING:
            hist.append(h.active)
        output.set_value(replace(h, history=tuple(hist)))

    def _calc_markov(self, context, output):
        output.set_value(self.markov_string(context))

    # ----------------------------------------------------------------- access
    def mode(self, context: Context) -> dict:
        """The counters of a run in (this system's or the diagram's) context: samples, switches,
        outer_exits (naive law: the sample outside its domain that ended the run), recoveries
        (design: entries of the samples into a recovery shell), lost (samples beyond the
        recovery ball), at_bound (samples whose command has ‖u‖ = u_max), status, energy."""
        mode = context.get_discrete_state(self._mode_index).get_value()
        status = {RUNNING: "running", STATUS_GOAL: GOAL, STATUS_OUTER: OUTER}[mode[STATUS]]
        return {
            "samples": int(mode[SAMPLES]),
            "switches": int(mode[SWITCHES]),
            "outer_exits": int(mode[OUTER_EXITS]),
            "recoveries": int(mode[RECOVERIES]),
            "lost": int(mode[LOST]),
            "at_bound": int(mode[AT_BOUND]),
            "status": status,
            "energy": float(mode[ENERGY]),
        }

    def horizon(self, context: Context) -> Horizon:
        """The current horizon (the active domain first)."""
        return self.plan_port.Eval(context)

    def markov_string(self, context: Context) -> MarkovString:
        """The Markov string recorded so far (closed segments only)."""
        mode = context.get_discrete_state(self._mode_index).get_value()
        record = context.get_discrete_state(self._record_index).get_value()
        term = {STATUS_GOAL: GOAL, STATUS_OUTER: OUTER}.get(float(mode[STATUS]), TIMEOUT)
        return MarkovString(
            segments=self._segments(record, int(mode[ROWS])),
            termination=term,
            recoveries=int(mode[RECOVERIES]),
        )

    def final_markov_string(self, context: Context, x_end: npt.ArrayLike) -> MarkovString:
        """The Markov string at the end of a simulation: a run still going (time limit) gets its
        open segment closed with exit ``timeout`` at the context time and state ``x_end``, with
        the energy of the command held since the last sample."""
        ms = self.markov_string(context)
        mode = context.get_discrete_state(self._mode_index).get_value()
        if mode[STATUS] != RUNNING:
            return ms
        t = context.get_time()
        u = context.get_discrete_state(self._u_index).get_value()
        e = float(mode[ENERGY]) + 0.5 * self._inv_s2 * float(u @ u) * (t - float(mode[LAST_T]))
        window = context.get_discrete_state(self._window_index).get_value()
        d = self._horizon(window, mode).active
        ms.segments.append(
            Segment(
                domain=d.index,
                center=d.center.copy(),
                R=d.R,
                eps=d.eps,
                t_entry=float(mode[T_ENTRY]),
                t_exit=float(t),
                x_entry=np.array(mode[self._xe]),
                x_exit=np.asarray(x_end, dtype=float).copy(),
                exit=TIMEOUT,
                energy=e - float(mode[E_ENTRY]),
            )
        )
        return ms

    def reset(self) -> None:
        """Restart the horizon source before reusing the diagram for another run (a stateful
        receding horizon replays its deterministic first window)."""
        self.source.start(self._x0)
