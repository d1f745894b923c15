"""Held white noise whose hold restarts at every switch of the Markov string (docs/drake.md).

Drake integrates the plant ẋ = b(x) + u + σ w as an ODE, so white noise is approximated by a
piecewise-constant w. ``RandomSource(kGaussian, m, h)`` followed by ``Gain(1/√h)`` holds one
N(0, I) sample ξ_k on each grid interval [kh, (k+1)h). With a switch detected by a witness in the
middle of a hold, the rest of that hold keeps the sample that carried the path across the ε-sphere:
the first instants of the next domain are driven by noise *correlated with the crossing* (it points
into the ε-ball just left, typically towards the next centre), while a Brownian motion after a
stopping time is independent of its past (strong Markov property). In a domain whose cost to go
I = −log g is steep at the entry (entry near R), this biases the energy of every segment but the
first low: on ``sensing_wall_2d`` (40 small domains, h = 1 ms) the Drake energy was 8 % below the
batch engine (9 standard errors), while E[energy | entry] = −log g(x_entry) (Doob h-transform) held
in the batch engine and in Drake for a single domain started at rest.

:class:`SwitchRestartedNoise` removes that correlation. Its hold intervals are the grid intervals
[kh, (k+1)h) cut at every switch time t*: at t* a fresh sample starts and is held until the next
multiple of h. On a hold of length δ the output is

    w = η / √δ,        η ~ N(0, I_m),

so ∫ w dt over every hold is N(0, δ I) (unit intensity, as for ``Gain(1/√h)`` on a full hold) and
the holds are independent: the noise after a switch is independent of the path before it. The
samples come from the counter-based streams of :mod:`srhc_drake.core.rng`: hold j of the run with seed s
draws the first m normals of stream (s, j), so a run is a function of its seed.

The switch is the same witness as the controller's and the planner's (min(w_in, w_out) of the
active domain, :func:`srhc_drake.planning.switching.switch_witness_values`), so the three systems update in
the same event. Ports: inputs ``x`` (n) and ``plan`` (the planner's :class:`Horizon`), output ``w``
(m, the held value; a state output, no Python call per evaluation).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    EventStatus,
    LeafSystem,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.rng import normal_stream
from srhc_drake.planning.switching import switch_witness_values

if TYPE_CHECKING:
    from pydrake.systems.framework import Context, WitnessFunction

__all__ = ["SwitchRestartedNoise"]

#: a switch closer than this fraction of h to the next grid time starts no hold of its own (the grid
#: update that follows at once draws the next sample)
_MIN_HOLD = 1e-9


class SwitchRestartedNoise(LeafSystem):
    """Unit-intensity held white noise, restarted at every switch (module docstring).

    .. pydrake_system::

        name: SwitchRestartedNoise
        input_ports:
        - x
        - plan
        output_ports:
        - w

    ``m``: noise dimension; ``h``: the grid period (``simulation.noise_period``); ``n``: the state
    dimension (the ``x`` input). :meth:`set_seed` must be called on the context before a run.
    """

    def __init__(self, m: int, h: float, n: int):
        super().__init__()
        integer("m", m)
        integer("n", n)
        if not (math.isfinite(h) and h > 0):
            raise InputError("noise_period", f"must be positive, got {h}")
        self.m, self.h, self.n = int(m), float(h), int(n)
        # group 0: the held value w; group 1: [hold index j, seed]
        self._w_index = self.DeclareDiscreteState(BasicVector(np.zeros(self.m)))
        self._c_index = self.DeclareDiscreteState(BasicVector(np.zeros(2)))
        self.w_port = self.DeclareStateOutputPort("w", self._w_index)
        self.x_port = self.DeclareVectorInputPort("x", self.n)
        self.plan_port = self.DeclareAbstractInputPort("plan", AbstractValue.Make(None))
        self.DeclarePeriodicDiscreteUpdateEvent(self.h, self.h, self._on_grid)
        self.switch_witness = self.MakeWitnessFunction(
            "switch (restart the hold)",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._switch_value,
            UnrestrictedUpdateEvent(self._on_switch),
        )
        self._witnesses = [self.switch_witness]

    # ------------------------------------------------------------------ samples
    def sample(self, seed: int, j: int, delta: float) -> np.ndarray:
        """w of hold j (length ``delta``) of the run with ``seed``: η/√δ, η the first m normals
        of the counter-based stream (seed, j)."""
        eta = normal_stream(np.uint64(seed), np.uint64(j), self.m)
        return eta / math.sqrt(delta)

    def set_seed(self, context: Context, seed: int) -> None:
        """Start a run with ``seed`` in this system's ``context``: hold 0 is [0, h)."""
        integer("seed", seed, minimum=0)
        context.get_mutable_discrete_state(self._c_index).SetFromVector([0.0, float(seed)])
        context.get_mutable_discrete_state(self._w_index).SetFromVector(
            self.sample(int(seed), 0, self.h)
        )

    def _counter(self, context: Context) -> tuple[int, int]:
        j, seed = context.get_discrete_state(self._c_index).CopyToVector()
        return int(j), int(seed)

    # ------------------------------------------------------------------- events
    def _on_grid(self, context, discrete_state):
        """A grid time kh: a new hold of length h."""
        j, seed = self._counter(context)
        discrete_state.get_mutable_vector(self._c_index).SetFromVector([j + 1.0, float(seed)])
        discrete_state.get_mutable_vector(self._w_index).SetFromVector(
            self.sample(seed, j + 1, self.h)
        )
        return EventStatus.Succeeded()

    def DoGetWitnessFunctions(self, context: Context) -> list[WitnessFunction]:
        return self._witnesses

    def _switch_value(self, context: Context) -> float:
        return min(switch_witness_values(self.plan_port.Eval(context), self.x_port.Eval(context)))

    def _on_switch(self, context, event, state):
        """A switch at t*: a new hold until the next grid time (length δ = that time − t*)."""
        t = context.get_time()
        nxt = (math.floor(t / self.h) + 1.0) * self.h
        delta = nxt - t
        if delta < _MIN_HOLD * self.h or delta > self.h:
            return EventStatus.DidNothing()
        j, seed = self._counter(context)
        state.get_mutable_discrete_state(self._c_index).SetFromVector([j + 1.0, float(seed)])
        state.get_mutable_discrete_state(self._w_index).SetFromVector(
            self.sample(seed, j + 1, delta)
        )
        return EventStatus.Succeeded()
