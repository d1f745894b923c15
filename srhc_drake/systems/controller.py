"""Drake leaf systems of the switched closed loop: the exit-time controller and the planner.

The closed loop of the paper, eq. (1)/(4), dx = b(x) dt + u_i(x) dt + σ(x) dW with
u_i = a ∇ log g_i (eq. (11)), a = σσᵀ, is split into three systems that
``diagrams/builder.py`` wires together: the plant (:mod:`srhc_drake.systems.plant`),
:class:`ExitTimeController` (the hybrid switched system: the law of the active domain, its
Markov string, one witness function per switch) and :class:`RecedingHorizonPlanner` (the
horizon, replanned at every switch). How they work — the mode, the witnesses w_in and w_out, the
recovery at an outer exit, the goal ball, and the accuracy of the switching (the Wong–Zakai path,
the late first passage β σ √h, β ≈ 0.5826) — is in docs/drake.md, "The hybrid controller and its
witness functions", "The planner system" and "Accuracy of the switching".
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    EventStatus,
    LeafSystem,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import Domain
from srhc_drake.core.markov import GOAL, INNER, OUTER, TIMEOUT, MarkovString, Segment
from srhc_drake.core.variants import CONTROLLERS, check_time_penalty_law, isotropic_variance
from srhc_drake.exitlaw.closed_form import (
    BOUNDED,
    ExitLaw,
    control_point,
)
from srhc_drake.exitlaw.commands import closed_form_command
from srhc_drake.exitlaw.time_penalty import check_time_penalty
from srhc_drake.planning.plan_sources import Horizon
from srhc_drake.planning.switching import (
    advance_horizon,
    in_goal_ball,
    switch_witness_values,
)

if TYPE_CHECKING:
    from pydrake.systems.framework import Context, State, WitnessFunction

    from srhc_drake.exitlaw.numerical import NumericalExitSolution
    from srhc_drake.planning.plan_sources import FixedPlanSource, RecedingHorizonSource
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "ControllerMode",
    "ExitTimeController",
    "RecedingHorizonPlanner",
    "finalize_markov_string",
]


# ====================================================================== the controller
@dataclass(frozen=True)
class ControllerMode:
    """The controller's discrete (abstract) state: the Markov string being recorded.

    ``segments``: closed segments; ``t_entry``, ``x_entry``, ``e_entry``: entry time, state and
    energy of the open segment; ``status``: ``running`` | ``goal`` | ``outer``;
    ``outer_exits``: outer-sphere exits so far; ``recoveries``: those after which the run went on.
    """

    segments: tuple[Segment, ...] = ()
    t_entry: float = 0.0
    x_entry: np.ndarray = field(default_factory=lambda: np.zeros(0))
    e_entry: float = 0.0
    status: str = "running"
    outer_exits: int = 0
    recoveries: int = 0

    def __deepcopy__(self, memo):
        return self


class _ClosedFormLaw:
    """u = a ∇ log g of one domain via exit_problem.control_point (writes into a buffer);
    ``command(x, cmd)`` writes [u, ½ uᵀ a⁻¹ u] (:func:`closed_form_command`)."""

    def __init__(self, law: ExitLaw):
        self.params = law.params
        self.bounded = law.code == BOUNDED
        self.center = law.center
        self.R = law.R
        self.inv_s2 = 1.0 / float(law.params[law.center.size + 2])

    def command(self, x: np.ndarray, cmd: np.ndarray) -> None:
        closed_form_command(x, self.params, self.bounded, self.inv_s2, cmd)

    def __call__(self, x: np.ndarray, out: np.ndarray) -> None:
        dl = control_point(x, self.params, out)
        if dl != dl and self.bounded:
            # Beyond the outer sphere (only while the integrator isolates the outer-exit event)
            # the bounded law is continued radially by its value on the sphere r = R.
            d = x - self.center
            r = math.sqrt(d.dot(d))
            control_point(self.center + d * (self.R * (1.0 - 1e-12) / r), self.params, out)


class _NumericalLaw:
    """u = a ∇ log g of one domain from a tabulated srhc_drake.exitlaw.numerical solution;
    ``command(x, cmd)`` writes [u, ½ uᵀ a⁻¹ u]."""

    def __init__(self, solution: NumericalExitSolution, a_inv: np.ndarray) -> None:
        from srhc_drake.exitlaw.numerical_kernels import numerical_control_kernel

        self.kernel = numerical_control_kernel
        self.args = solution.kernel_args()
        self.a_inv = a_inv

    def __call__(self, x: np.ndarray, out: np.ndarray) -> None:
        self.kernel(x, *self.args, out)

    def command(self, x: np.ndarray, cmd: np.ndarray) -> None:
        u = cmd[:-1]
        self.kernel(x, *self.args, u)
        cmd[-1] = 0.5 * u.dot(self.a_inv @ u)


def _law_key(center: npt.ArrayLike, eps: float, R: float) -> tuple:
    return (np.asarray(center, dtype=float).tobytes(), float(eps), float(R))


class ExitTimeController(LeafSystem):
    """The hybrid exit-time optimal controller: the law u = a ∇ log g of the active domain, the
    witness of its switch, the Markov string (docs/drake.md, "The hybrid controller").

    .. pydrake_system::

        name: ExitTimeController
        input_ports:
        - x
        - plan
        - energy
        output_ports:
        - command
        - u
        - markov_string

    Parameters
    ----------
    n : dimension.
    a : a = σσᵀ, an (n, n) positive definite array (the energy is ∫ ½ uᵀ a⁻¹ u dt).
    variant : ``exact`` | ``paper`` | ``bounded`` | ``numerical``.
    M : the penalty of ``bounded`` (Section VI).
    drift, sigma : for ``numerical``: b (None, a constant vector or b(X) -> (N, 2)) and σ as
        accepted by ``numerical_exit.solve_annulus_exit_problem``.
    grid : (n_r, n_theta) of the numerical solver.
    x0 : the initial state (entry state of the first segment).
    time_penalty : the running cost q ≥ 0 of the time-penalised law u = a ∇log ψ,
        (L − q)ψ = 0 (``exit_problem``, ``numerical_exit``; docs/time_penalty.md); 0: today's law.
    u_max : ``bounded`` only: an input bound; the penalty of each domain is then
        M_i = min(M, M(u_max; ε_i, R_i)), ``srhc_drake.sampled.commands.penalty_for_input_bound``,
        so that sup ‖u_i‖ ≤ u_max over every annulus (a vehicle whose actuators saturate beyond
        u_max, docs/robots.md §1, Claim 3); with a time penalty the largest M within the bound
        (:meth:`_penalty`); None: M in every domain.
    """

    def __init__(
        self,
        n: int,
        a: npt.ArrayLike,
        *,
        variant: str = "exact",
        M: float | None = None,
        drift: Callable[[np.ndarray], np.ndarray] | None = None,
        sigma: npt.ArrayLike | None = None,
        grid: tuple[int, int] = (48, 96),
        x0: npt.ArrayLike | None = None,
        time_penalty: float = 0.0,
        u_max: float | None = None,
    ):
        super().__init__()
        a = np.asarray(a, dtype=float)
        if a.shape != (n, n):
            raise InputError("a", f"must be {n}×{n}")
        self.n = n
        self.variant = variant
        if variant not in CONTROLLERS:
            raise InputError("controller", f"unknown variant {variant!r}")
        self.M = M
        self.bounded = variant == "bounded"
        if u_max is not None and not (self.bounded and u_max > 0 and math.isfinite(u_max)):
            raise InputError("u_max", f"a positive input bound of the bounded law, got {u_max}")
        self.u_max = None if u_max is None else float(u_max)
        self.time_penalty = check_time_penalty(time_penalty)
        check_time_penalty_law(variant, self.time_penalty, "time_penalty")
        self._a = a
        self._a_inv = np.linalg.inv(a)
        self._s2 = None
        if variant != "numerical":
            s2 = isotropic_variance(a)
            if s2 is None:
                raise InputError("controller", f"{variant!r} needs a = s²·I; use 'numerical'")
            self._s2 = s2
        elif n != 2:
            raise InputError("controller", "'numerical' solves the exit problem in 2-D only")
        elif sigma is None:
            raise InputError("sigma", "'numerical' solves the exit problem with σ: give sigma")
        self._drift = drift
        self._sigma = sigma
        self._grid = grid
        self._laws: dict[int, tuple[Domain, _ClosedFormLaw | _NumericalLaw]] = {}
        self._laws_by_key: dict[tuple, _ClosedFormLaw | _NumericalLaw] = {}
        self._cmd = np.zeros(n + 1)
        self._inv_s2 = None if self._s2 is None else 1.0 / self._s2
        self._last_domain = None
        self._last_law: Callable[[np.ndarray, np.ndarray], None] | None = None
        self._x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).copy()

        self.x_port = self.DeclareVectorInputPort("x", n)
        self.plan_port = self.DeclareAbstractInputPort("plan", AbstractValue.Make(None))
        self.energy_port = self.DeclareVectorInputPort("energy", 1)
        self._mode_index = self.DeclareAbstractState(
            AbstractValue.Make(ControllerMode(x_entry=self._x0.copy()))
        )
        # [u, ½ uᵀ a⁻¹ u] in one Python call per evaluation; the diagram splits it with a
        # Demultiplexer and integrates the cost rate with a (C++) Integrator
        # prerequisites x and plan only (not the default "all sources", which includes the
        # noise source's discrete state and time): the integrator's first stage after a noise
        # update and the u logger reuse the cached value instead of calling Python again
        sources = {
            self.input_port_ticket(self.x_port.get_index()),
            self.input_port_ticket(self.plan_port.get_index()),
        }
        self.command_port = self.DeclareVectorOutputPort(
            "command", n + 1, self._calc_command, prerequisites_of_calc=sources
        )
        self.u_port = self.DeclareVectorOutputPort(
            "u", n, self._calc_u, prerequisites_of_calc=sources
        )
        self.markov_port = self.DeclareAbstractOutputPort(
            "markov_string",
            lambda: AbstractValue.Make(MarkovString()),
            self._calc_markov,
            prerequisites_of_calc={self.abstract_state_ticket(self._mode_index)},
        )

        self.switch_witness = self.MakeWitnessFunction(
            "ε-sphere (goal ball in the goal domain) or outer sphere",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._switch_value,
            UnrestrictedUpdateEvent(self._on_switch),
        )
        self._witnesses = [self.switch_witness]

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        variant: str | None = None,
        M: float | None = None,
        time_penalty: float | None = None,
        u_max: float | None = None,
    ) -> ExitTimeController:
        variant = scenario.check_controller(variant)
        if M is None:
            M = scenario.controller.M
        drift = None
        if scenario.has_drift():

            def drift(X, _s=scenario):
                return _s.drift_function(X)

        return cls(
            scenario.n,
            scenario.a_matrix(),
            variant=variant,
            M=M if variant == "bounded" else None,
            drift=drift,
            sigma=scenario.sigma_matrix(),
            grid=(scenario.controller.grid_r, scenario.controller.grid_theta),
            x0=scenario.start_array,
            time_penalty=scenario.controller.time_penalty if time_penalty is None else time_penalty,
            u_max=u_max,
        )

    # ---------------------------------------------------------------- laws
    def law(self, domain: Domain) -> _ClosedFormLaw | _NumericalLaw:
        """The control law of one domain, built once and cached (numerical: solved once)."""
        hit = self._laws.get(id(domain))
        if hit is not None and hit[0] is domain:
            return hit[1]
        if self.variant == "numerical":
            from srhc_drake.exitlaw.numerical import solve_annulus_exit_problem

            assert self._sigma is not None  # 'numerical' checks it in __init__
            sol = solve_annulus_exit_problem(
                domain.center,
                domain.eps,
                domain.R,
                self._drift,
                self._sigma,
                n_r=self._grid[0],
                n_theta=self._grid[1],
                time_penalty=self.time_penalty,
            )
            law: _ClosedFormLaw | _NumericalLaw = _NumericalLaw(sol, self._a_inv)
        else:
            law = _ClosedFormLaw(
                ExitLaw(
                    domain.center,
                    domain.eps,
                    domain.R,
                    a=self._a,
                    variant=self.variant,
                    M=self._penalty(domain),
                    q=self.time_penalty,
                )
            )
        self._laws[id(domain)] = (domain, law)
        self._laws_by_key[_law_key(domain.center, domain.eps, domain.R)] = law
        return law

    def _penalty(self, domain: Domain) -> float | None:
        """M of the domain's law: M, or with ``u_max`` min(M, M(u_max; ε, R)); with ``u_max`` and
        a time penalty q > 0 the largest M whose time-penalised law keeps ‖u‖ ≤ u_max
        (``exitlaw.closed_form.bounded_penalty_for_input_bound``): below the time cost of the
        inner sphere a smaller M (the scenario's) makes the law drive *out* of the domain; where
        no M keeps it within u_max (a tiny ε, whose pull alone exceeds it) the cap of q = 0."""
        if self.u_max is None or not self.bounded:
            return self.M
        if self.time_penalty > 0:
            from srhc_drake.exitlaw.closed_form import bounded_penalty_for_input_bound

            assert self._s2 is not None
            try:
                return bounded_penalty_for_input_bound(
                    domain.eps, domain.R, self.n, s=math.sqrt(self._s2), u_max=self.u_max,
                    q=self.time_penalty,
                )  # fmt: skip
            except InputError:  # the pull at a tiny inner sphere alone exceeds u_max: q = 0's cap
                pass
        from srhc_drake.sampled.commands import penalty_for_input_bound

        assert self._s2 is not None  # bounded is a closed-form variant: a = s² I (__init__)
        Mu = penalty_for_input_bound(
            domain.eps, domain.R, self.n, s=math.sqrt(self._s2), u_max=self.u_max
        )
        return Mu if self.M is None else min(float(self.M), Mu)

    def controls(self, segments: Sequence[Segment], t: np.ndarray, X: np.ndarray) -> np.ndarray:
        """u at logged samples (t_k, x_k) of a run, (N, n): the law of the segment active at t_k
        — the first segment with t_k ≤ t_exit, since a sample at a switch time is taken before
        the switch is applied — evaluated by the code of the ``command`` output (the laws this
        controller used, so the values are those it output at these states)."""
        X = np.ascontiguousarray(X, dtype=float)
        U = np.empty_like(X)
        if not len(segments) or not len(t):
            U[:] = np.nan
            return U
        t_exit = np.array([s.t_exit for s in segments])
        seg_of = np.minimum(np.searchsorted(t_exit, t, side="left"), len(segments) - 1)
        cmd = np.empty(self.n + 1)
        laws: dict[int, Callable[[np.ndarray, np.ndarray], None]] = {}
        for k, j in enumerate(seg_of):
            law = laws.get(j)
            if law is None:
                s = segments[j]
                law = laws[j] = self.law_at(s.center, s.eps, s.R).command
            law(X[k], cmd)
            U[k] = cmd[: self.n]
        return U

    def law_at(self, center: npt.ArrayLike, eps: float, R: float) -> _ClosedFormLaw | _NumericalLaw:
        """The law of the domain (center, ε, R): the one already built for it, else a new one."""
        law = self._laws_by_key.get(_law_key(center, eps, R))
        if law is None:
            c = np.ascontiguousarray(np.asarray(center, dtype=float))
            law = self.law(Domain(c, float(R), float(eps)))
        return law

    def prepare(self, horizon: Horizon) -> None:
        """Build the laws of every domain in a horizon ahead of time (numerical: solve them)."""
        for d in horizon.domains:
            self.law(d)

    # ---------------------------------------------------------------- calcs
    def _calc_command(self, context, output):
        # one Python call per evaluation (the integrator's stages and the u logger): read the
        # inputs once, one compiled call for [u, cost] into a preallocated buffer
        d = self.plan_port.Eval(context).domains[0]
        if d is not self._last_domain:
            self._last_law = self.law(d).command
            self._last_domain = d
        command = self._last_law
        assert command is not None  # set with _last_domain, which starts as None
        command(self.x_port.Eval(context), self._cmd)
        output.SetFromVector(self._cmd)

    def _calc_u(self, context, output):
        output.SetFromVector(self.command_port.Eval(context)[: self.n])

    def _calc_markov(self, context, output):
        mode = context.get_abstract_state(self._mode_index).get_value()
        output.set_value(self.markov_string(mode))

    def markov_string(self, mode: ControllerMode) -> MarkovString:
        term = mode.status if mode.status in (GOAL, OUTER) else TIMEOUT
        return MarkovString(
            segments=list(mode.segments), termination=term, recoveries=mode.recoveries
        )

    # ------------------------------------------------------------- witnesses
    def DoGetWitnessFunctions(self, context: Context) -> list[WitnessFunction]:
        # One witness, min(w_in, w_out) of the active domain (switch_witness_values): the goal
        # ball is the ε-ball of the goal domain, so in the goal domain w_in is the goal witness;
        # before it, entering the goal ball does not end the run (the Markov string goes domain
        # by domain, as in the batch engine).
        return self._witnesses

    def _x(self, context: Context) -> np.ndarray:
        return self.x_port.Eval(context)

    def _switch_value(self, context: Context) -> float:
        return min(switch_witness_values(self.plan_port.Eval(context), self._x(context)))

    def _on_switch(self, context, event, state):
        """The merged witness fired: the sphere crossed is the one whose value is the smaller
        (≈ 0; the other is ≥ R_i − ε_i − |that| > 0)."""
        h = self.plan_port.Eval(context)
        w_in, w_out = switch_witness_values(h, self._x(context))
        if w_out < w_in:
            return self._on_outer(context, event, state)
        if h.active_is_goal:
            return self._on_goal(context, event, state)
        return self._on_inner(context, event, state)

    def _close(
        self, context: Context, exit_kind: str
    ) -> tuple[ControllerMode, float, np.ndarray, float]:
        """(mode with the open segment closed by ``exit_kind``, t, x, energy).

        Domains that the planner passed at once when it made the current horizon (the state was
        already inside their ε-balls) come first, as zero-dwell segments, like the batch engine.
        """
        mode = context.get_abstract_state(self._mode_index).get_value()
        h = self.plan_port.Eval(context)
        d = h.domains[0]
        t = context.get_time()
        x = np.array(self._x(context))
        # the energy input is optional: a hand-wired diagram may leave it out (energies NaN)
        e = (
            float(self.energy_port.Eval(context)[0])
            if self.energy_port.HasValue(context)
            else math.nan
        )
        zero = tuple(
            Segment(
                domain=k.index,
                center=k.center.copy(),
                R=k.R,
                eps=k.eps,
                t_entry=mode.t_entry,
                t_exit=mode.t_entry,
                x_entry=mode.x_entry,
                x_exit=mode.x_entry,
                exit=INNER,
                energy=0.0,
            )
            for k in h.skipped
        )
        seg = Segment(
            domain=d.index,
            center=d.center.copy(),
            R=d.R,
            eps=d.eps,
            t_entry=mode.t_entry,
            t_exit=t,
            x_entry=mode.x_entry,
            x_exit=x,
            exit=exit_kind,
            energy=e - mode.e_entry,
        )
        return replace(mode, segments=mode.segments + zero + (seg,)), t, x, e

    def _set(self, state: State, mode: ControllerMode) -> None:
        state.get_mutable_abstract_state(self._mode_index).set_value(mode)

    def _on_inner(self, context, event, state):
        mode, t, x, e = self._close(context, INNER)
        self._set(state, replace(mode, t_entry=t, x_entry=x, e_entry=e))
        return EventStatus.Succeeded()

    def _on_outer(self, context, event, state):
        mode, t, x, e = self._close(context, OUTER)
        if self.bounded:
            mode = replace(mode, outer_exits=mode.outer_exits + 1, recoveries=mode.recoveries + 1)
            if in_goal_ball(self.plan_port.Eval(context), x):
                # the recovery would start in the goal ball: the run has arrived (the batch
                # engines count the exit as a recovery, then the goal, at this time)
                self._set(state, replace(mode, status=GOAL))
                return EventStatus.ReachedTermination(self, "goal ball reached at an outer exit")
            self._set(state, replace(mode, t_entry=t, x_entry=x, e_entry=e))
            return EventStatus.Succeeded()
        self._set(state, replace(mode, status=OUTER, outer_exits=mode.outer_exits + 1))
        return EventStatus.ReachedTermination(self, "outer sphere reached (unbounded inputs)")

    def _on_goal(self, context, event, state):
        mode, t, x, e = self._close(context, INNER)
        self._set(state, replace(mode, status=GOAL))
        return EventStatus.ReachedTermination(self, "goal ball reached")

    # ---------------------------------------------------------------- access
    def mode(self, context: Context) -> ControllerMode:
        """The controller's mode in (its own or the diagram's) context."""
        return context.get_abstract_state(self._mode_index).get_value()

    def final_markov_string(self, context: Context, *, failed: bool = False) -> MarkovString:
        """The Markov string at the end of a simulation: if the run is still going (time limit),
        the open segment is closed with exit ``timeout``. ``failed``: the planner could not
        recover from the last outer exit; the run ended there (termination ``outer``)."""
        mode = self.mode(context)
        if failed:
            return self.markov_string(replace(mode, status=OUTER))
        if mode.status == "running":
            mode, *_ = self._close(context, TIMEOUT)
        return self.markov_string(mode)


# ========================================================================= the planner
class RecedingHorizonPlanner(LeafSystem):
    """The planner system: the current horizon, replanned at every switch from its plan source
    (docs/drake.md, "The planner system").

    .. pydrake_system::

        name: RecedingHorizonPlanner
        input_ports:
        - x
        output_ports:
        - plan
        - active_domain

    ``source``: a :class:`~srhc_drake.planning.plan_sources.FixedPlanSource` or
    :class:`~srhc_drake.planning.plan_sources.RecedingHorizonSource` (anything with
    ``start(x0)``, ``next(horizon, x)``, ``recover(horizon, x)`` returning a :class:`Horizon`).
    ``recover``: replan from the exit state at an outer exit (bounded inputs).
    """

    def __init__(
        self,
        n: int,
        source: FixedPlanSource | RecedingHorizonSource,
        x0: npt.ArrayLike,
        *,
        recover: bool = False,
    ):
        super().__init__()
        self.n = n
        self.source = source
        self.recover = bool(recover)
        x0 = np.asarray(x0, dtype=float)
        self._x0 = x0.copy()
        self.initial_horizon = source.start(x0)
        self.x_port = self.DeclareVectorInputPort("x", n)
        self._h_index = self.DeclareAbstractState(AbstractValue.Make(self.initial_horizon))
        self.plan_port = self.DeclareStateOutputPort("plan", self._h_index)
        self.active_port = self.DeclareVectorOutputPort(
            "active_domain",
            n + 3,
            self._calc_active,
            prerequisites_of_calc={self.abstract_state_ticket(self._h_index)},
        )
        self.switch_witness = self.MakeWitnessFunction(
            "ε-sphere (replan) or, with recover, outer sphere (recovery replan)",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._switch_value,
            UnrestrictedUpdateEvent(self._on_switch),
        )
        # goal domain: nothing to replan at the goal ball (the controller ends the run), so only
        # the outer sphere, and only with recover
        self._witnesses = {
            (False, False): [self.switch_witness],
            (False, True): [self.switch_witness],
            (True, False): [],
            (True, True): [self.switch_witness],
        }

    def horizon(self, context: Context) -> Horizon:
        return context.get_abstract_state(self._h_index).get_value()

    def reset(self) -> None:
        """Restart the horizon source before reusing the diagram for another run (a stateful
        receding horizon replays its deterministic first window; the context's initial
        :class:`Horizon` is unchanged)."""
        self.source.start(self._x0)

    def _calc_active(self, context, output):
        d = self.horizon(context).active
        output.SetFromVector(np.concatenate([d.center, [d.eps, d.R, float(d.index)]]))

    def DoGetWitnessFunctions(self, context: Context) -> list[WitnessFunction]:
        return self._witnesses[(self.horizon(context).active_is_goal, self.recover)]

    def _planner_values(self, context: Context) -> tuple[float, float]:
        """(w_in, w_out) as the planner sees them: w_in disabled (+1) in the goal domain, w_out
        disabled (+1) without ``recover``."""
        h = self.horizon(context)
        w_in, w_out = switch_witness_values(h, self.x_port.Eval(context))
        return (1.0 if h.active_is_goal else w_in), (w_out if self.recover else 1.0)

    def _switch_value(self, context: Context) -> float:
        return min(self._planner_values(context))

    def _on_switch(self, context, event, state):
        """The merged witness fired: replan after the sphere with the smaller value (≈ 0)."""
        w_in, w_out = self._planner_values(context)
        if w_out < w_in:
            return self._on_outer(context, event, state)
        return self._on_inner(context, event, state)

    def _advance(self, h: Horizon, x: np.ndarray) -> Horizon:
        """:func:`advance_horizon` with this planner's source."""
        return advance_horizon(self.source, h, x)

    def _on_inner(self, context, event, state):
        h = self.horizon(context)
        x = np.array(self.x_port.Eval(context))
        try:
            new = self._advance(self.source.next(h, x), x)
        except PlanningError as exc:  # e.g. sensing: no domain ahead with what is known
            state.get_mutable_abstract_state(self._h_index).set_value(
                replace(h, failure=f"replan failed: {exc}")
            )
            return EventStatus.ReachedTermination(self, f"replan failed: {exc}")
        state.get_mutable_abstract_state(self._h_index).set_value(new)
        return EventStatus.Succeeded()

    def _on_outer(self, context, event, state):
        if not self.recover:
            return EventStatus.DidNothing()
        h = self.horizon(context)
        x = np.array(self.x_port.Eval(context))
        if in_goal_ball(h, x):  # nothing to plan: the controller ends the run at the goal
            state.get_mutable_abstract_state(self._h_index).set_value(
                replace(h, recoveries=h.recoveries + 1)
            )
            return EventStatus.ReachedTermination(self, "goal ball reached at an outer exit")
        try:
            new = self._advance(self.source.recover(h, x), x)
        except PlanningError as exc:
            state.get_mutable_abstract_state(self._h_index).set_value(
                replace(h, failure=f"recovery replan failed: {exc}")
            )
            return EventStatus.ReachedTermination(self, f"recovery replan failed: {exc}")
        state.get_mutable_abstract_state(self._h_index).set_value(new)
        return EventStatus.Succeeded()


# ====================================================================== post-processing
def finalize_markov_string(
    ms: MarkovString, t: np.ndarray, X: np.ndarray, clearance: Callable[[np.ndarray], np.ndarray]
) -> MarkovString:
    """Fill r_max of every segment (largest ‖x − x_i‖ over the logged samples in
    [t_entry, t_exit], and the entry/exit states) and ``min_clearance`` (smallest
    ``clearance(x)`` over the logged path) from the logged trajectory ``t`` (N,), ``X`` (N, n)."""
    ms = copy.copy(ms)
    segs = []
    for s in ms.segments:
        sel = (t >= s.t_entry) & (t <= s.t_exit)
        pts = np.vstack([X[sel], s.x_entry[None, :], s.x_exit[None, :]])
        r = np.linalg.norm(pts - s.center, axis=1)
        segs.append(replace(s, r_max=float(r.max())))
    ms.segments = segs
    ms.min_clearance = float(np.min(clearance(X))) if len(X) else math.nan
    return ms
