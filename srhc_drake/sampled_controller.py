"""The sampled-data exit-time controller: the switched law executed at a fixed control rate.

A robot reads its state every Δ = 1/rate seconds, holds the command until the next sample
(zero-order hold) and saturates it. :class:`SampledExitTimeController` is that controller as a
Drake ``LeafSystem``, driven by one ``DeclarePeriodicDiscreteUpdateEvent`` at period Δ (offset 0,
so the first sample is at t = 0). At the sample t_k it reads x_k = x(t_k) on its ``x`` input and,
with D_i = {ε_i < ‖x − x_i‖ < R_i} the active domain:

* goal: in the goal domain (the last one, whose ε-ball is the goal ball), ‖x_k − goal‖ ≤
  goal_tolerance ends the run (``ReachedTermination``); the segment closes with exit ``inner``;
* switch: otherwise ‖x_k − x_i‖ ≤ ε_i (the sample lies in the active ε-ball) closes the segment
  with exit ``inner`` and makes D_{i+1} active, advancing past every ε-ball the sample already
  lies in (:func:`srhc_drake.systems.advance_horizon`, the planner system's rule; the domains
  passed are zero-dwell segments, as in the continuous controller and the batch engine);
* recovery: ‖x_k − x_i‖ ≥ R_i (the sample lies outside the active domain) closes the segment
  with exit ``outer``; with ``recover`` (bounded inputs) the horizon source replans from x_k
  (``source.recover``, a new generation of domain indices) and the run goes on; without it (the
  unbounded laws, whose continuous-time run can never get there) the run ends with termination
  ``outer``;
* command: u_k = sat(u_i(x_k)), the law of the (new) active domain at the sample, with the
  saturation ‖u_k‖ ≤ u_max (:func:`saturate`), held over [t_k, t_{k+1}).

The law is the closed-form u = a ∇ log g of :mod:`srhc_drake.exit_problem` (``control_row`` on
``ExitLaw.params``: exact | paper | bounded with penalty M, the latter per domain when ``penalty``
is a function of the domain), a = s² I. The control energy ∫ ½ uᵀ a⁻¹ u dt (the incremental cost
after eq. (11)) is exact for a held command: each period adds ½ ‖u_k‖²/s² · (t_{k+1} − t_k), added
at the next sample (and for the last, partial period when the run ends).

State (all discrete, so that a sample is one Python call with no copy of Python objects):

``u`` group (n)
    the held command u_k; the ``u`` output port is this state (no Python call to read it).
``mode`` group
    entry time, entry energy and entry state of the open segment, the cumulative energy, the time
    of the last sample, counters (samples, switches, outer exits, recoveries, saturated samples),
    the run status, the number of recorded segments and ``ExitLaw.params`` of the active domain
    (the precompiled law evaluation: one compiled call per sample, :func:`sample_step`).
``window`` group
    the current horizon, the active domain first: per slot (index, centre, ε, R, is_goal).
``record`` group
    the closed segments of the Markov string, one row each (domain, centre, ε, R, exit time,
    exit state, exit kind, energy); a segment's entry is the previous one's exit (no state
    reset: the Dirac renewal kernel of Section VI), the first one's the start.

Output ports: ``u`` (held command), ``plan`` (a :class:`~srhc_drake.systems.Horizon` decoded from
the window, for the visualizer) and ``markov_string`` (a :class:`~srhc_drake.markov.MarkovString`
decoded from the record: the same format as the continuous controller's, so
``analysis.runs.check_run`` checks it unchanged; its switch times and states are sample times and
sampled states).

The plant between samples is the diagram's (``diagrams/sampled.py``): with a held command and
held noise the affine plant's increment over one noise period is exactly u h + σ ξ √h, so the
sampled states have the law of the zero-order-hold SDE when the noise period divides Δ.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from srhc_drake.errors import InputError, PlanningError
from srhc_drake.exit_problem import ExitLaw, control_row
from srhc_drake.markov import GOAL, INNER, OUTER, TIMEOUT, MarkovString, Segment
from srhc_drake.systems import Horizon, HorizonDomain, advance_horizon

__all__ = ["SampledExitTimeController", "sample_step", "hold_command", "saturate"]

# sample outcomes (sample_step)
HOLD, SWITCH, OUTSIDE, GOAL_REACHED, DONE = 0, 1, 2, 3, 4
# run status (mode[STATUS])
RUNNING, STATUS_GOAL, STATUS_OUTER = 0.0, 1.0, 2.0
# exit codes of a recorded segment
_EXIT_CODES = {INNER: 0.0, OUTER: 1.0, TIMEOUT: 2.0}
_EXIT_NAMES = {0: INNER, 1: OUTER, 2: TIMEOUT}

# layout of the mode group: scalars, the run's constants, then the goal (n), the entry state of
# the open segment x_entry (n) and the law params of the active domain (n + 5)
T_ENTRY, E_ENTRY, ENERGY, LAST_T = 0, 1, 2, 3
SAMPLES, SWITCHES, OUTER_EXITS, RECOVERIES, SATURATED = 4, 5, 6, 7, 8
STATUS, ROWS, IS_GOAL, REPLANS = 9, 10, 11, 12
GOAL_TOL, U_MAX, INV_S2 = 13, 14, 15
_SCALARS = 16  # goal at [_SCALARS, _SCALARS + n), x_entry next, then the law params


@njit(cache=True, error_model="numpy", inline="always")
def saturate(u, u_max):
    """u ← u · min(1, u_max/‖u‖) in place (the radial projection onto ‖u‖ ≤ u_max; u_max ≤ 0
    or infinite: no bound); returns True when u was scaled."""
    if not (u_max > 0.0) or u_max == math.inf:
        return False
    s = 0.0
    for k in range(u.shape[0]):
        s += u[k] * u[k]
    if s <= u_max * u_max:
        return False
    f = u_max / math.sqrt(s)
    for k in range(u.shape[0]):
        u[k] *= f
    return True


@njit(cache=True, error_model="numpy")
def hold_command(x, cmd, mode):
    """cmd ← sat(u(x)) for the active domain's law (``ExitLaw.params`` at the end of ``mode``,
    u_max in ``mode``):
    u = s² (d log g/dr)(x − c)/r by ``exit_problem.control_row``, then :func:`saturate`; counts a
    saturated sample in ``mode``. Returns d log g/dr (NaN outside the outer sphere)."""
    n = x.shape[0]
    p = mode[_SCALARS + 2 * n :]
    dl = control_row(
        x.reshape((1, n)), 0, p[:n], p[n], p[n + 1], p[n + 2], int(p[n + 3]), p[n + 4],
        cmd.reshape((1, n)),
    )  # fmt: skip
    if saturate(cmd, mode[U_MAX]):
        mode[SATURATED] += 1.0
    return dl


@njit(cache=True, error_model="numpy")
def sample_step(x, t, cmd, mode):
    """One sample at time t with sampled state x (module docstring), in place on the ``u``
    group ``cmd`` and the ``mode`` group:

    adds the energy ½ ‖u‖²/s² (t − t_last) of the command held since the last sample, counts the
    sample, and returns GOAL_REACHED (goal domain, x in the goal ball), SWITCH (x in the active
    ε-ball), OUTSIDE (‖x − x_i‖ ≥ R_i) or HOLD, in which case ``cmd`` is the new held command
    (:func:`hold_command`). The three events are handled by the caller; a run that has ended
    returns DONE. The goal, its tolerance, u_max and 1/s² are constants in ``mode`` (a call with
    four arguments: numba's dispatch from Python costs per argument)."""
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
    if r >= p[n + 1]:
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

    Parameters
    ----------
    n : dimension.
    a : a = σσᵀ = s² I (the closed-form laws; ``numerical`` is not offered at a sample rate).
    source : the horizon source (``start(x0)``, ``next(h, x)``, ``recover(h, x)`` returning a
        :class:`~srhc_drake.systems.Horizon`): ``FixedPlanSource`` or ``RecedingHorizonSource``.
    x0 : the initial state.
    rate_hz : the control rate; Δ = 1/rate_hz.
    u_max : the input bound ‖u‖ ≤ u_max (None or inf: no bound).
    variant : ``exact`` | ``paper`` | ``bounded``.
    penalty : M of ``bounded``: a number, or a function of a domain (``center``, ``eps``, ``R``)
        returning its M (a design that picks M per domain from u_max).
    recover : replan from a sample outside the active domain (default: ``variant == 'bounded'``).
    capacity : most segments a run can record (the record is preallocated state).
    """

    def __init__(
        self,
        n: int,
        a,
        source,
        x0,
        *,
        rate_hz: float,
        u_max: float | None = None,
        variant: str = "bounded",
        penalty=None,
        recover: bool | None = None,
        capacity: int = 64,
    ):
        super().__init__()
        a = np.asarray(a, dtype=float)
        if a.shape != (n, n):
            raise InputError("a", f"must be {n}×{n}")
        s2 = float(a[0, 0])
        if not np.allclose(a, s2 * np.eye(n), rtol=1e-12, atol=1e-14):
            raise InputError("controller", "a sampled controller needs a = s²·I (closed form)")
        if variant not in ("exact", "paper", "bounded"):
            raise InputError(
                "controller", f"a sampled controller runs exact | paper | bounded, not {variant!r}"
            )
        rate_hz = _positive("rate_hz", rate_hz)
        if u_max is None:
            u_max = math.inf
        u_max = float(u_max)
        if not u_max > 0:
            raise InputError("u_max", f"must be positive, got {u_max}")
        if variant == "bounded" and penalty is None:
            raise InputError("M", "the bounded variant needs a penalty M")
        if isinstance(capacity, bool) or not isinstance(capacity, int) or capacity < 2:
            raise InputError("capacity", f"must be an integer ≥ 2, got {capacity!r}")
        self.n = n
        self.variant = variant
        self.rate_hz = rate_hz
        self.period = 1.0 / rate_hz
        self.u_max = u_max
        self.bounded = variant == "bounded"
        self.recover = self.bounded if recover is None else bool(recover)
        self.source = source
        self.capacity = capacity
        self._a = a
        self._s2 = s2
        self._inv_s2 = 1.0 / s2
        self._penalty = penalty
        self._x0 = np.asarray(x0, dtype=float).copy()
        if self._x0.shape != (n,):
            raise InputError("x0", f"must have {n} numbers")
        self._params: dict[tuple, np.ndarray] = {}

        h0 = source.start(self._x0)
        self.initial_horizon = h0
        self.goal = np.ascontiguousarray(h0.goal, dtype=float)
        self.goal_tolerance = float(h0.goal_tolerance)
        self.slots = max(len(h0.domains), int(getattr(source, "horizon", 0) or 0), 1)
        self._row = 2 * n + 6  # domain, centre (n), ε, R, t_exit, x_exit (n), exit, energy
        self._slot = n + 4  # index, centre (n), ε, R, is_goal

        mode0 = np.zeros(_SCALARS + 3 * n + 5)
        mode0[GOAL_TOL] = self.goal_tolerance
        mode0[U_MAX] = u_max
        mode0[INV_S2] = self._inv_s2
        mode0[_SCALARS : _SCALARS + n] = self.goal
        self._xe = slice(_SCALARS + n, _SCALARS + 2 * n)  # x_entry in the mode group
        mode0[self._xe] = self._x0
        mode0[REPLANS] = float(h0.replans)
        self._set_active(mode0, h0.active)
        window0 = np.zeros(self.slots * self._slot)
        self._write_window(window0, h0)
        self._u_index = self.DeclareDiscreteState(n)
        self._mode_index = self.DeclareDiscreteState(mode0)
        self._window_index = self.DeclareDiscreteState(window0)
        self._record_index = self.DeclareDiscreteState(capacity * self._row)

        self.x_port = self.DeclareVectorInputPort("x", n)
        self.u_port = self.DeclareStateOutputPort("u", self._u_index)
        self.plan_port = self.DeclareAbstractOutputPort(
            "plan",
            lambda: AbstractValue.Make(h0),
            self._calc_plan,
            prerequisites_of_calc={
                self.discrete_state_ticket(self._window_index),
                self.discrete_state_ticket(self._mode_index),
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
        scenario,
        source,
        *,
        rate_hz: float,
        u_max: float | None = None,
        variant: str = "bounded",
        penalty=None,
        recover: bool | None = None,
        capacity: int = 64,
    ) -> SampledExitTimeController:
        """The controller for a scenario (a = σσᵀ, x0 = start); ``penalty`` defaults to the
        scenario's ``controller.M``."""
        variant = scenario.check_controller(variant)
        if variant == "bounded" and penalty is None:
            penalty = scenario.controller.M
        return cls(
            scenario.n,
            scenario.a_matrix(),
            source,
            scenario.start_array,
            rate_hz=rate_hz,
            u_max=u_max,
            variant=variant,
            penalty=penalty if variant == "bounded" else None,
            recover=recover,
            capacity=capacity,
        )

    # ------------------------------------------------------------------ laws
    def penalty_of(self, domain) -> float | None:
        """M of the bounded law in ``domain`` (None for the unbounded variants)."""
        if not self.bounded:
            return None
        p = self._penalty
        return float(p(domain)) if callable(p) else float(p)

    def law_params(self, domain) -> np.ndarray:
        """``ExitLaw.params`` (c, ε, R, s², variant code, M) of a domain, built once per domain."""
        key = (np.asarray(domain.center, float).tobytes(), float(domain.eps), float(domain.R))
        p = self._params.get(key)
        if p is None:
            law = ExitLaw(
                domain.center,
                domain.eps,
                domain.R,
                a=self._a,
                variant=self.variant,
                M=self.penalty_of(domain),
            )
            p = self._params[key] = law.params
        return p

    def _set_active(self, mode: np.ndarray, d: HorizonDomain) -> None:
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
                HorizonDomain(
                    int(row[0]),
                    np.ascontiguousarray(row[1 : 1 + n]),
                    float(row[1 + n]),
                    float(row[2 + n]),
                    bool(row[3 + n]),
                )
            )
        return Horizon(
            tuple(doms),
            self.goal,
            self.goal_tolerance,
            replans=int(mode[REPLANS]),
            recoveries=int(mode[RECOVERIES]),
        )

    def _append(self, record, mode, d: HorizonDomain, t, x, exit_kind: str, energy) -> None:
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

    def _segments(self, record, upto: int) -> list[Segment]:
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
        x = self.x_port.Eval(context)
        cmd = discrete_state.get_mutable_value(self._u_index)
        mode = discrete_state.get_mutable_value(self._mode_index)
        code = sample_step(x, context.get_time(), cmd, mode)
        if code == HOLD:
            return None
        if code == DONE:
            return EventStatus.DidNothing()
        return self._on_event(code, context.get_time(), x, cmd, mode, discrete_state)

    def _close(self, mode, record, h: Horizon, t, x, exit_kind: str) -> None:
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
        if code == GOAL_REACHED:
            self._close(mode, record, h, t, x, INNER)
            mode[SWITCHES] += 1
            mode[STATUS] = STATUS_GOAL
            cmd[:] = 0.0
            return EventStatus.ReachedTermination(self, "goal ball reached at a sample")
        if code == SWITCH:
            self._close(mode, record, h, t, x, INNER)
            mode[SWITCHES] += 1
            new = advance_horizon(self.source, self.source.next(h, x), x)
        else:  # OUTSIDE
            self._close(mode, record, h, t, x, OUTER)
            mode[OUTER_EXITS] += 1
            if not self.recover:
                mode[STATUS] = STATUS_OUTER
                cmd[:] = 0.0
                return EventStatus.ReachedTermination(self, "a sample left the active domain")
            try:
                new = advance_horizon(self.source, self.source.recover(h, x), x)
            except PlanningError as exc:
                mode[STATUS] = STATUS_OUTER
                cmd[:] = 0.0
                return EventStatus.ReachedTermination(self, f"recovery replan failed: {exc}")
            mode[RECOVERIES] += 1
        for k in new.skipped:  # zero-dwell segments of the ε-balls the sample already lies in
            self._append(record, mode, k, t, x, INNER, 0.0)
            mode[SWITCHES] += 1
        mode[REPLANS] += new.replans - h.replans
        self._write_window(window, new)
        self._set_active(mode, new.active)
        d = new.active
        if d.is_goal and float(np.linalg.norm(x - self.goal)) <= self.goal_tolerance:
            # the sample lies in the goal ball when the goal domain becomes active
            self._append(record, mode, d, t, x, INNER, 0.0)
            mode[SWITCHES] += 1
            mode[STATUS] = STATUS_GOAL
            cmd[:] = 0.0
            return EventStatus.ReachedTermination(self, "goal ball reached at a sample")
        if float(np.linalg.norm(x - d.center)) >= d.R:
            mode[STATUS] = STATUS_OUTER
            cmd[:] = 0.0
            return EventStatus.ReachedTermination(
                self, "the new domain does not contain the sample"
            )
        hold_command(x, cmd, mode)
        return EventStatus.Succeeded()

    # ----------------------------------------------------------------- output
    def _calc_plan(self, context, output):
        window = context.get_discrete_state(self._window_index).get_value()
        mode = context.get_discrete_state(self._mode_index).get_value()
        output.set_value(self._horizon(window, mode))

    def _calc_markov(self, context, output):
        output.set_value(self.markov_string(context))

    # ----------------------------------------------------------------- access
    def mode(self, context) -> dict:
        """The counters of a run in (this system's or the diagram's) context: samples, switches,
        outer_exits, recoveries, saturated (samples whose command was saturated), status,
        energy, replans."""
        mode = context.get_discrete_state(self._mode_index).get_value()
        status = {RUNNING: "running", STATUS_GOAL: "goal", STATUS_OUTER: "outer"}[mode[STATUS]]
        return {
            "samples": int(mode[SAMPLES]),
            "switches": int(mode[SWITCHES]),
            "outer_exits": int(mode[OUTER_EXITS]),
            "recoveries": int(mode[RECOVERIES]),
            "saturated": int(mode[SATURATED]),
            "status": status,
            "energy": float(mode[ENERGY]),
            "replans": int(mode[REPLANS]),
        }

    def horizon(self, context) -> Horizon:
        """The current horizon (the active domain first)."""
        return self.plan_port.Eval(context)

    def markov_string(self, context) -> MarkovString:
        """The Markov string recorded so far (closed segments only)."""
        mode = context.get_discrete_state(self._mode_index).get_value()
        record = context.get_discrete_state(self._record_index).get_value()
        term = {STATUS_GOAL: GOAL, STATUS_OUTER: OUTER}.get(float(mode[STATUS]), TIMEOUT)
        return MarkovString(
            segments=self._segments(record, int(mode[ROWS])),
            termination=term,
            recoveries=int(mode[RECOVERIES]),
        )

    def final_markov_string(self, context, x_end) -> MarkovString:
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


def _positive(name: str, v) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise InputError(name, f"must be a number, got {v!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(name, f"must be a positive finite number, got {v}")
    return v
