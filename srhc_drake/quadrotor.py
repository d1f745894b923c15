"""The aerial robot's plant: Drake's quadrotor dynamics with a stochastic wind-force input.

``pydrake.examples.QuadrotorPlant`` has one input port (the four rotor thrust commands) and no
input for a disturbance. :class:`WindQuadrotorPlant` is a ``LeafSystem`` with the same dynamics
and the same parameters (mass m, arm length L, inertia I, thrust and moment constants k_F, k_M,
gravity g, read from a ``QuadrotorPlant``) plus a wind force in the world frame:

state s = (p, rpy, ṗ, rpẏ) ∈ R¹² (position, roll–pitch–yaw, their rates), inputs ``u`` (4, rotor
commands) and ``wind`` (3, force in the world frame [N]):

    F_B = (0, 0, k_F Σ u_i),     τ_B = (L k_F (u₂ − u₄), L k_F (u₃ − u₁), k_M (u₁ − u₂ + u₃ − u₄)),
    p̈ = (R(rpy) F_B + (0, 0, −m g) + wind) / m,
    ω_B = the body angular velocity of (rpy, rpẏ),   ω̇_B = I⁻¹ (τ_B − ω_B × I ω_B),
    rpÿ = the rpy acceleration of (rpy, rpẏ, R(rpy) ω̇_B)

(``RollPitchYaw.CalcAngularVelocityInChildFromRpyDt`` and
``CalcRpyDDtFromRpyDtAndAngularAccelInParent``: the conversions Drake's plant uses). With
wind = 0 the derivatives are QuadrotorPlant's; ``tests/test_quadrotor.py`` checks it at random
states and inputs. A stochastic wind is white noise of intensity σ_w² on ``wind`` (the diagram's
``RandomSource`` and gain, as for the point robot).

The position p is the centre of mass; output ports ``x`` (p, what a velocity-commanding exit-time
controller steers through an inner loop) and ``state`` (s).
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem

from srhc_drake.errors import InputError

__all__ = ["WindQuadrotorPlant"]


class WindQuadrotorPlant(LeafSystem):
    """QuadrotorPlant's dynamics plus a world-frame wind force (module docstring).

    ``reference``: a ``pydrake.examples.QuadrotorPlant`` whose parameters are used (default: a new
    one with Drake's defaults); ``s0``: the initial 12-state.
    """

    def __init__(self, reference=None, s0=None):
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
        self._I_inv = np.linalg.inv(self.I)
        s0 = np.zeros(12) if s0 is None else np.asarray(s0, dtype=float)
        if s0.shape != (12,) or not np.all(np.isfinite(s0)):
            raise InputError("s0", "must be 12 finite numbers")
        self.s0 = s0.copy()
        self.DeclareContinuousState(BasicVector(s0), 6, 6, 0)
        self.u_port = self.DeclareVectorInputPort("u", 4)
        self.wind_port = self.DeclareVectorInputPort("wind", 3)
        self.state_port = self.DeclareStateOutputPort("state", ContinuousStateIndex(0))
        self.x_port = self.DeclareVectorOutputPort("x", 3, self._calc_x, {self.all_state_ticket()})

    @property
    def hover_thrust(self) -> float:
        """The rotor command that holds the vehicle still: m g / (4 k_F)."""
        return self.m * self.g / (4.0 * self.kF)

    def _calc_x(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector()[:3])

    def derivatives(self, s, u, wind) -> np.ndarray:
        """ṡ for state s (12), rotor commands u (4) and wind force (3) (module docstring)."""
        s = np.asarray(s, dtype=float)
        uF = self.kF * np.asarray(u, dtype=float)
        uM = self.kM * np.asarray(u, dtype=float)
        F_B = np.array([0.0, 0.0, uF.sum()])
        tau_B = np.array(
            [self.L * (uF[1] - uF[3]), self.L * (uF[2] - uF[0]), uM[0] - uM[1] + uM[2] - uM[3]]
        )
        rpy = RollPitchYaw(s[3:6])
        R = RotationMatrix(rpy).matrix()
        acc = (R @ F_B + np.array([0.0, 0.0, -self.m * self.g]) + np.asarray(wind)) / self.m
        rpy_dt = s[9:12]
        w_B = rpy.CalcAngularVelocityInChildFromRpyDt(rpy_dt)
        alpha_B = self._I_inv @ (tau_B - np.cross(w_B, self.I @ w_B))
        rpy_ddt = rpy.CalcRpyDDtFromRpyDtAndAngularAccelInParent(rpy_dt, R @ alpha_B)
        return np.concatenate([s[6:9], rpy_dt, acc, rpy_ddt])

    def DoCalcTimeDerivatives(self, context, derivatives):
        s = context.get_continuous_state_vector().CopyToVector()
        ds = self.derivatives(s, self.u_port.Eval(context), self.wind_port.Eval(context))
        derivatives.get_mutable_vector().SetFromVector(ds)
