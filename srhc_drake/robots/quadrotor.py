"""The aerial robot's plant: Drake's quadrotor dynamics with a stochastic wind-force input.

``pydrake.examples.QuadrotorPlant`` has one input port (the four rotor thrust commands) and no
input for a disturbance. :class:`WindQuadrotorPlant` is a ``LeafSystem`` with the same dynamics
and the same parameters (mass m, arm length L, inertia I, thrust and moment constants k_F, k_M,
gravity g, read from a ``QuadrotorPlant``) plus a wind force in the world frame:

state s = (p, rpy, ṗ, rpẏ) ∈ R¹² (position, roll–pitch–yaw, their rates), inputs ``rotors``
(4, rotor commands) and ``w`` (3, unit-intensity white noise; the wind force in the world frame
is wind = m σ_w w [N], so that σ_w w is the wind's acceleration):

    F_B = (0, 0, k_F Σ u_i),     τ_B = (L k_F (u₂ − u₄), L k_F (u₃ − u₁), k_M (u₁ − u₂ + u₃ − u₄)),
    p̈ = (R(rpy) F_B + (0, 0, −m g) + wind) / m,
    ω_B = the body angular velocity of (rpy, rpẏ),   ω̇_B = I⁻¹ (τ_B − ω_B × I ω_B),
    rpÿ = the rpy acceleration of (rpy, rpẏ, R(rpy) ω̇_B)

(``RollPitchYaw.CalcAngularVelocityInChildFromRpyDt`` and
``CalcRpyDDtFromRpyDtAndAngularAccelInParent``: the conversions Drake's plant uses). With
wind = 0 the derivatives are QuadrotorPlant's; ``tests/test_quadrotor.py`` checks it at random
states and inputs.

The position p is the centre of mass; output ports ``x`` (p, what a velocity-commanding exit-time
controller steers through an inner loop) and ``q`` (s, the full state).

:class:`VelocityLQR` is that inner loop: the LQR gain K of the plant linearized at hover
(``LinearQuadraticRegulator`` with Q = diag(q_p I₃, q_a I₃, q_v I₃, q_r I₃), R = I₄), applied with
the position error left out, so that it tracks a commanded velocity v_c:

    rotors = clip(u_hover − K (s − s_ref), 0, thrust_max),   s_ref = (p, 0, v_c, 0),

evaluated continuously (the loop rate of a flight controller is far above the outer law's).
``q_v`` sets the tracking bandwidth; the gain of the velocity error ‖K_v‖ and the closed loop's
slowest velocity pole are reported by :meth:`VelocityLQR.bandwidth`. The guarantee of the point
robot does not carry over: the vehicle follows v_c with a lag and the wind is a force, not a
velocity (docs/robots.md §2 says what is measured).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem

from srhc_drake.core.errors import InputError
from srhc_drake.robots.quadrotor_kernels import pack_params, quadrotor_derivatives, velocity_loop

if TYPE_CHECKING:
    from pydrake.examples import QuadrotorPlant
    from pydrake.systems.framework import Context, ContinuousState

    from srhc_drake.robots.vehicles import AdaptedVehicle
    from srhc_drake.scenario.model import Scenario

__all__ = ["QuadrotorVehicle", "V_COMMAND_MAX", "V_ERROR_MAX", "VelocityLQR", "WindQuadrotorPlant"]


class WindQuadrotorPlant(LeafSystem):
    """QuadrotorPlant's dynamics plus a world-frame wind force (module docstring).

    .. pydrake_system::

        name: WindQuadrotorPlant
        input_ports:
        - rotors
        - w
        output_ports:
        - q
        - x

    ``reference``: a ``pydrake.examples.QuadrotorPlant`` whose parameters are used (default: a new
    one with Drake's defaults); ``s0``: the initial 12-state; ``wind_sigma``: σ_w, the wind's
    acceleration per unit noise (wind force = m σ_w w; None or 0: the ``w`` input is ignored).
    """

    def __init__(
        self,
        reference: QuadrotorPlant | None = None,
        s0: npt.ArrayLike | None = None,
        wind_sigma: float | None = None,
    ):
        super().__init__()
        if reference is None:
            from pydrake.examples import QuadrotorPlant

            reference = QuadrotorPlant()
        self.m = float(reference.m())
        self.g = float(reference.g())
        self.L = float(reference.length())
        self.kF = float(reference.force_constant())
        self.kM = float(reference.moment_constant())
        self.I = np.asarray(reference.inertia(), dtype=float)
        self.params = pack_params(self.m, self.g, self.L, self.kF, self.kM, self.I)
        s0 = np.zeros(12) if s0 is None else np.asarray(s0, dtype=float)
        if s0.shape != (12,) or not np.all(np.isfinite(s0)):
            raise InputError("s0", "must be 12 finite numbers")
        self.s0 = s0.copy()
        self.wind_scale = 0.0 if wind_sigma is None else float(wind_sigma)
        if not (np.isfinite(self.wind_scale) and self.wind_scale >= 0):
            raise InputError("wind_sigma", f"must be a non-negative number, got {wind_sigma}")
        self.DeclareContinuousState(BasicVector(s0), 6, 6, 0)
        self.u_port = self.DeclareVectorInputPort("rotors", 4)
        self.wind_port = self.DeclareVectorInputPort("w", 3)
        self.state_port = self.DeclareStateOutputPort("q", ContinuousStateIndex(0))
        self.x_port = self.DeclareVectorOutputPort("x", 3, self._calc_x, {self.all_state_ticket()})

    @property
    def hover_thrust(self) -> float:
        """The rotor command that holds the vehicle still: m g / (4 k_F)."""
        return self.m * self.g / (4.0 * self.kF)

    def _calc_x(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector()[:3])

    def derivatives(self, s: np.ndarray, u: np.ndarray, wind: np.ndarray) -> np.ndarray:
        """ṡ for state s (12), rotor commands u (4) and wind force (3) (module docstring; the
        kernel :func:`srhc_drake.robots.quadrotor_kernels.quadrotor_derivatives`)."""
        out = np.empty(12)
        quadrotor_derivatives(
            np.ascontiguousarray(s, dtype=float),
            np.ascontiguousarray(u, dtype=float),
            np.asarray(wind, dtype=float) / self.m,
            self.params,
            out,
        )
        return out

    def DoCalcTimeDerivatives(self, context: Context, derivatives: ContinuousState) -> None:
        s = context.get_continuous_state_vector().CopyToVector()
        wind = self.m * self.wind_scale * self.wind_port.Eval(context)
        ds = self.derivatives(s, self.u_port.Eval(context), wind)
        derivatives.get_mutable_vector().SetFromVector(ds)


class VelocityLQR(LeafSystem):
    """The velocity-tracking inner loop (module docstring): input ports ``u`` (3, commanded
    velocity of the centre of mass) and ``q`` (12, the state); output ``rotors`` (4).

    .. pydrake_system::

        name: VelocityLQR
        input_ports:
        - u
        - q
        output_ports:
        - rotors

    ``plant``: a :class:`WindQuadrotorPlant`; ``q_v``: the weight of the velocity error (the
    bandwidth knob); ``thrust_max``: the largest rotor command (default 4 × hover);
    ``v_error_max``: the velocity-error limit (the tilt limit); ``v_command_max``: the speed
    limit, the commanded velocity saturated at it (:func:`velocity_loop`)."""

    def __init__(
        self,
        plant: WindQuadrotorPlant,
        *,
        q_v: float = 10.0,
        q_a: float = 1.0,
        q_r: float = 0.1,
        thrust_max: float | None = None,
        v_error_max: float = math.inf,
        v_command_max: float = math.inf,
    ):
        super().__init__()
        from pydrake.examples import QuadrotorPlant
        from pydrake.systems.controllers import LinearQuadraticRegulator
        from pydrake.systems.primitives import Linearize

        from srhc_drake.core import limits as L

        L.check_float("q_v", q_v, L.MIN_LQR_WEIGHT, L.MAX_LQR_WEIGHT, "the LQR's Riccati solve")
        ref = QuadrotorPlant(plant.m, plant.L, plant.I, plant.kF, plant.kM)
        ctx = ref.CreateDefaultContext()
        ctx.SetContinuousState(np.zeros(12))
        self.u_hover = np.full(4, plant.hover_thrust)
        ref.get_input_port(0).FixValue(ctx, self.u_hover)
        lin = Linearize(ref, ctx)
        Q = np.diag([1e-6] * 3 + [q_a] * 3 + [q_v] * 3 + [q_r] * 3)
        try:
            K, _ = LinearQuadraticRegulator(lin.A(), lin.B(), Q, np.eye(4))
        except RuntimeError as exc:  # Drake's Riccati solver: one line, naming the weight
            raise InputError("q_v", f"the velocity loop's LQR has no solution: {exc}") from None
        self.K = np.ascontiguousarray(K, dtype=float)
        self.A, self.B = np.asarray(lin.A()), np.asarray(lin.B())
        self.thrust_max = 4.0 * plant.hover_thrust if thrust_max is None else float(thrust_max)
        self.q_v = float(q_v)
        if not (v_error_max > 0):
            raise InputError("v_error_max", f"must be positive, got {v_error_max}")
        self.v_error_max = float(v_error_max)
        if not (v_command_max > 0):
            raise InputError("v_command_max", f"must be positive, got {v_command_max}")
        self.v_command_max = float(v_command_max)
        self.v_port = self.DeclareVectorInputPort("u", 3)
        self.q_port = self.DeclareVectorInputPort("q", 12)
        self.DeclareVectorOutputPort("rotors", 4, self._calc)

    def bandwidth(self) -> float:
        """The slowest decay rate [1/s] of the velocity loop: the smallest |Re λ| over the modes of
        the linear closed loop A − B K (attitude and velocity states, position left out) whose
        eigenvectors put more than a fifth of their weight on the velocity."""
        idx = list(range(3, 12))
        Acl = (self.A - self.B @ self.K)[np.ix_(idx, idx)]
        lam, vec = np.linalg.eig(Acl)
        w = np.abs(vec[3:6, :]).sum(axis=0) / np.abs(vec).sum(axis=0)  # weight on the velocity
        return float(np.min(np.abs(lam.real[w > 0.2])))

    def command(self, s: np.ndarray, v_c: np.ndarray) -> np.ndarray:
        """rotors = clip(u_hover − K (s − (p, 0, v̂_c, 0)), 0, thrust_max), v̂_c the command
        saturated at ``v_command_max`` and the velocity error at ``v_error_max`` (:func:`srhc_drake.robots.quadrotor_kernels.velocity_loop`)."""
        out = np.empty(4)
        velocity_loop(
            np.ascontiguousarray(s, dtype=float),
            np.ascontiguousarray(v_c, dtype=float),
            self.K,
            float(self.u_hover[0]),
            self.thrust_max,
            self.v_error_max,
            self.v_command_max,
            out,
        )
        return out

    def _calc(self, context, output):
        output.SetFromVector(self.command(self.q_port.Eval(context), self.v_port.Eval(context)))


#: the velocity-loop's default velocity-error limit [m/s] (the tilt limit, docs/robots.md §2)
V_ERROR_MAX = 0.5

#: the vehicle's default speed limit [m/s]: the commanded velocity is saturated at it. Under the
#: tilt limit the loop decelerates at most at a_max ≈ g tan θ_max ≈ 2.9 m/s² (θ_max ≈ 0.285 rad at
#: V_ERROR_MAX, q_v = 10), so from speed v it stops within ≈ v/λ + v²/(2 a_max) (λ ≈ 8 1/s the loop
#: bandwidth): 0.94 m at 2 m/s, 3.2 m at the capped law's 4 m/s, against a plan margin of 0.2 m
#: and the recovery's room (docs/robots.md, "Vehicles that lag")
V_COMMAND_MAX = 2.0


class QuadrotorVehicle:
    """Factory of the aerial robot behind the point plant's ports: ``build(scenario)`` returns an
    :class:`~srhc_drake.robots.vehicles.AdaptedVehicle` of a :class:`WindQuadrotorPlant` (hovering at the
    start, wind σ_w = ``wind_sigma``) and its :class:`VelocityLQR` (``q_v``, velocity-error limit
    ``v_error_max``, default :data:`V_ERROR_MAX`; ``math.inf``: the loop without the limit; speed
    limit ``v_command_max``, default :data:`V_COMMAND_MAX`)."""

    def __init__(
        self,
        *,
        q_v: float = 10.0,
        wind_sigma: float = 1.0,
        thrust_max: float | None = None,
        v_error_max: float = V_ERROR_MAX,
        v_command_max: float = V_COMMAND_MAX,
    ):
        self.q_v, self.wind_sigma, self.thrust_max = float(q_v), float(wind_sigma), thrust_max
        self.v_error_max = float(v_error_max)
        self.v_command_max = float(v_command_max)

    def build(self, scenario: Scenario) -> AdaptedVehicle:
        from srhc_drake.robots.vehicles import AdaptedVehicle

        if scenario.n != 3:
            raise InputError("robot", "the quadrotor flies in a 3-D scenario (n = 3)")
        s0 = np.zeros(12)
        s0[:3] = scenario.start_array
        plant = WindQuadrotorPlant(s0=s0, wind_sigma=self.wind_sigma)
        loop = VelocityLQR(
            plant,
            q_v=self.q_v,
            thrust_max=self.thrust_max,
            v_error_max=self.v_error_max,
            v_command_max=self.v_command_max,
        )
        v = AdaptedVehicle(plant, loop, "quadrotor")
        v.loop = loop
        return v
