"""A ground robot: the unicycle (differential drive) steered through its look-ahead point.

The vehicle has pose q = (x, y, θ) and speeds (v, ω):

    ẋ = v cos θ,   ẏ = v sin θ,   θ̇ = ω.

It is under-actuated, but its *look-ahead point* p = (x + ℓ cos θ, y + ℓ sin θ), a distance ℓ > 0
ahead of the axle, is not: by the chain rule

    ṗ = J(θ) (v, ω)ᵀ,   J(θ) = [[cos θ, −ℓ sin θ], [sin θ, ℓ cos θ]] = R(θ) diag(1, ℓ),

with det J = ℓ ≠ 0, so any velocity u of p is produced by (v, ω) = J(θ)⁻¹ u = diag(1, 1/ℓ) R(θ)ᵀ u
(:func:`look_ahead_inverse`). The exit-time law of the point robot steers p; the
:class:`LookAheadAdapter` turns its command into wheel commands.

Noise model (docs/robots.md §1). The disturbance is white noise of intensity σσᵀ on the velocity
of the look-ahead point, entering through the vehicle's own speeds: the applied speeds are

    (v, ω) = (v_c, ω_c) + J(θ)⁻¹ σ ẇ,

(v_c, ω_c) the actuator command and ẇ unit-intensity white noise, read in the Stratonovich sense
(the limit of a physical wide-band disturbance, Wong–Zakai; the Drake plant's held noise converges
to it). Then, path by path, dp = J(θ)(J(θ)⁻¹u dt + J(θ)⁻¹σ∘dW) = u dt + σ dW (the Stratonovich
chain rule is the ordinary one, and σ is constant so σ∘dW = σ dW): p obeys *exactly* the point
robot's SDE (paper eq. (1) with b = 0). In Itô form the same vehicle noise carries the correction
+s²/(2ℓ) on v (σ = s I): an Itô-read disturbance without it would give p the drift
−s²/(2ℓ)(cos θ, sin θ) (derived in docs/robots.md).

Footprint. The body is the disc of radius r_b about the axle (x, y), which lies at distance ℓ from
p, so the body stays inside B(p, ℓ + r_b): if p keeps clearance ≥ 0 in the world whose obstacles
are inflated by ℓ + r_b and whose workspace is shrunk by ℓ + r_b
(:meth:`~srhc_drake.scenario.model.Scenario.inflated`), the body never touches an obstacle or the
workspace boundary.

Actuator limits (:meth:`UnicycleParams.speed_bound`). (v, ℓω) = R(θ)ᵀ u is a rotation of u, so
v² + ℓ²ω² = ‖u‖². |v| ≤ v_max and |ω| ≤ ω_max hold for *every* heading iff ‖u‖ ≤ min(v_max,
ℓ ω_max) (the largest disc inside the rectangle |v| ≤ v_max, |ℓω| ≤ ℓω_max). Wheel speeds of a
differential drive with wheel radius r_w and half track b_w are (v ± b_w ω)/r_w; |·| ≤ φ_max is
the diamond |v| + b_w|ω| ≤ r_w φ_max, whose inscribed disc in the (v, ℓω) plane has radius
r_w φ_max / √(1 + (b_w/ℓ)²). The bound on ‖u‖ is the smallest of the radii that apply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem

from srhc_drake.core.errors import InputError
from srhc_drake.robots.vehicles import AdaptedVehicle

if TYPE_CHECKING:
    from pydrake.systems.framework import Context, ContinuousState

    from srhc_drake.scenario.model import Scenario

__all__ = [
    "LookAheadAdapter",
    "UnicycleParams",
    "UnicyclePlant",
    "UnicycleVehicle",
    "axle_from_look_ahead",
    "footprint_clearance",
    "look_ahead_inverse",
    "look_ahead_jacobian",
    "look_ahead_point",
]


@dataclass(frozen=True)
class UnicycleParams:
    """Geometry and limits of the ground robot.

    look_ahead: ℓ [m], distance of the steered point ahead of the axle. body_radius: r_b [m], the
    body disc about the axle. v_max [m/s], omega_max [rad/s]: limits of the commanded speeds
    (inf: none). wheel_radius r_w [m], half_track b_w [m], wheel_speed_max φ_max [rad/s]: the
    wheel-speed limits of a differential drive (φ_max = inf: none).
    """

    look_ahead: float = 0.25
    body_radius: float = 0.2
    v_max: float = math.inf
    omega_max: float = math.inf
    wheel_radius: float = 0.05
    half_track: float = 0.15
    wheel_speed_max: float = math.inf

    def __post_init__(self):
        for name in ("look_ahead", "wheel_radius", "half_track"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"robot.{name}", f"must be a positive number, got {v}")
        if not (math.isfinite(self.body_radius) and self.body_radius >= 0):
            raise InputError("robot.body_radius", f"must be non-negative, got {self.body_radius}")
        for name in ("v_max", "omega_max", "wheel_speed_max"):
            v = getattr(self, name)
            if not (v > 0):  # inf allowed
                raise InputError(f"robot.{name}", f"must be positive (or inf), got {v}")

    @property
    def footprint_margin(self) -> float:
        """ℓ + r_b: the body lies in B(p, ℓ + r_b) (module docstring)."""
        return self.look_ahead + self.body_radius

    def speed_bound(self) -> float:
        """The largest ‖u‖ of the look-ahead point whose wheel command J(θ)⁻¹u meets every limit
        at every heading θ: min(v_max, ℓ ω_max, r_w φ_max / √(1 + (b_w/ℓ)²)) (module docstring)."""
        ell = self.look_ahead
        wheel = self.wheel_radius * self.wheel_speed_max / math.hypot(1.0, self.half_track / ell)
        return float(min(self.v_max, ell * self.omega_max, wheel))

    def within_limits(self, v: float, omega: float, slack: float = 1e-9) -> bool:
        """True when (v, ω) meets the speed and wheel-speed limits (up to a relative ``slack``)."""
        k = 1.0 + slack
        wheel = (abs(v) + self.half_track * abs(omega)) / self.wheel_radius
        return (
            abs(v) <= k * self.v_max
            and abs(omega) <= k * self.omega_max
            and (wheel <= k * self.wheel_speed_max)
        )


def look_ahead_point(q: npt.ArrayLike, ell: float) -> np.ndarray:
    """p = (x + ℓ cos θ, y + ℓ sin θ) of poses q (..., 3) -> (..., 2)."""
    q = np.asarray(q, dtype=float)
    return np.stack(
        [q[..., 0] + ell * np.cos(q[..., 2]), q[..., 1] + ell * np.sin(q[..., 2])], axis=-1
    )


def axle_from_look_ahead(p: npt.ArrayLike, theta: float, ell: float) -> np.ndarray:
    """The pose q = (p − ℓ (cos θ, sin θ), θ) whose look-ahead point is p."""
    p = np.asarray(p, dtype=float)
    return np.array([p[0] - ell * math.cos(theta), p[1] - ell * math.sin(theta), float(theta)])


def look_ahead_jacobian(theta: float, ell: float) -> np.ndarray:
    """J(θ) = [[cos θ, −ℓ sin θ], [sin θ, ℓ cos θ]]: ṗ = J(θ)(v, ω)ᵀ."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -ell * s], [s, ell * c]])


def look_ahead_inverse(theta: float, ell: float, u: np.ndarray) -> np.ndarray:
    """(v, ω) = J(θ)⁻¹ u = (cos θ u₁ + sin θ u₂, (−sin θ u₁ + cos θ u₂)/ℓ)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * u[0] + s * u[1], (-s * u[0] + c * u[1]) / ell])


def footprint_clearance(scenario: Scenario, Q: np.ndarray, body_radius: float) -> np.ndarray:
    """Clearance of the body disc B((x, y), r_b) in the *original* scenario, for poses Q (..., 3):
    ``scenario.clearance(axle) − r_b`` (positive: the body is in the free space)."""
    Q = np.asarray(Q, dtype=float)
    return scenario.clearance(Q[..., :2]) - float(body_radius)


class UnicyclePlant(LeafSystem):
    """The unicycle with the look-ahead noise model (module docstring).

    .. pydrake_system::

        name: UnicyclePlant
        input_ports:
        - vw
        - w
        output_ports:
        - q
        - x

    Continuous state q = (x, y, θ). Input ports ``vw`` (2: the commanded v, ω; saturated to the
    limits of ``params``, as actuators do) and ``w`` (2: unit-intensity white noise). Output
    ports ``q`` (the pose) and ``x`` (the look-ahead point p, kept as ``p_port``). Derivatives

        (v, ω) = sat(v_c, ω_c) + J(θ)⁻¹ σ w,   q̇ = (v cos θ, v sin θ, ω),

    ``sigma`` a constant 2 × 2 matrix (or a number s for s I). ``q0``: the initial pose.
    """

    def __init__(self, params: UnicycleParams, sigma: npt.ArrayLike, q0: npt.ArrayLike):
        super().__init__()
        s = np.asarray(sigma, dtype=float)
        if s.ndim == 0:
            s = float(s) * np.eye(2)
        if s.shape != (2, 2) or not np.all(np.isfinite(s)):
            raise InputError("sigma", f"must be a finite 2×2 matrix, got shape {s.shape}")
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (3,) or not np.all(np.isfinite(q0)):
            raise InputError("q0", "must be 3 finite numbers (x, y, θ)")
        self.params = params
        self.sigma = s
        self.q0 = q0.copy()
        self._ell = float(params.look_ahead)
        self._limited = (
            math.isfinite(params.v_max)
            or math.isfinite(params.omega_max)
            or (math.isfinite(params.wheel_speed_max))
        )
        self.DeclareContinuousState(BasicVector(q0), 0, 0, 3)
        self.vw_port = self.DeclareVectorInputPort("vw", 2)
        self.w_port = self.DeclareVectorInputPort("w", 2)
        self.q_port = self.DeclareStateOutputPort("q", ContinuousStateIndex(0))
        self.p_port = self.DeclareVectorOutputPort("x", 2, self._calc_p, {self.all_state_ticket()})

    def saturate(self, v: float, omega: float) -> tuple[float, float]:
        """The actuators' (v, ω): each speed clipped to its limit, then both scaled by one factor
        onto the wheel-speed diamond |v| + b_w|ω| ≤ r_w φ_max."""
        P = self.params
        v = min(max(v, -P.v_max), P.v_max)
        omega = min(max(omega, -P.omega_max), P.omega_max)
        wheel = (abs(v) + P.half_track * abs(omega)) / P.wheel_radius
        if wheel > P.wheel_speed_max:
            f = P.wheel_speed_max / wheel
            v, omega = v * f, omega * f
        return v, omega

    def _calc_p(self, context, output):
        q = context.get_continuous_state_vector().CopyToVector()
        output.SetFromVector([q[0] + self._ell * math.cos(q[2]), q[1] + self._ell * math.sin(q[2])])

    def DoCalcTimeDerivatives(self, context: Context, derivatives: ContinuousState) -> None:
        q = context.get_continuous_state_vector().CopyToVector()
        vc, wc = self.vw_port.Eval(context)
        if self._limited:
            vc, wc = self.saturate(vc, wc)
        dv, dw = look_ahead_inverse(q[2], self._ell, self.sigma @ self.w_port.Eval(context))
        v, om = vc + dv, wc + dw
        derivatives.get_mutable_vector().SetFromVector([v * math.cos(q[2]), v * math.sin(q[2]), om])


class LookAheadAdapter(LeafSystem):
    """The adapter from a point-velocity command to the unicycle: input ports ``u`` (2, the
    commanded velocity of p) and ``q`` (3, the pose); output port ``vw`` = J(θ)⁻¹ u
    (:func:`look_ahead_inverse`), evaluated continuously (direct feedthrough).

    .. pydrake_system::

        name: LookAheadAdapter
        input_ports:
        - u
        - q
        output_ports:
        - vw
    """

    def __init__(self, look_ahead: float):
        super().__init__()
        self._ell = float(look_ahead)
        self.u_port = self.DeclareVectorInputPort("u", 2)
        self.q_port = self.DeclareVectorInputPort("q", 3)
        self.vw_port = self.DeclareVectorOutputPort("vw", 2, self._calc)

    def _calc(self, context, output):
        u = self.u_port.Eval(context)
        theta = self.q_port.Eval(context)[2]
        output.SetFromVector(look_ahead_inverse(theta, self._ell, u))


class UnicycleVehicle(AdaptedVehicle):
    """The unicycle and its look-ahead adapter behind the point plant's ports
    (:class:`~srhc_drake.robots.vehicles.AdaptedVehicle`): input ports ``u`` (2, velocity command of p)
    and ``w`` (2, unit white noise), output ports ``x`` (2, the look-ahead point p, what the
    exit-time controller steers) and ``q`` (3, the pose, for the footprint and the drawing).

    ``p0``: the initial look-ahead point (the scenario's start); ``theta0``: the initial heading.
    """

    def __init__(
        self, params: UnicycleParams, sigma: npt.ArrayLike, p0: npt.ArrayLike, theta0: float = 0.0
    ):
        q0 = axle_from_look_ahead(p0, theta0, params.look_ahead)
        super().__init__(
            UnicyclePlant(params, sigma, q0), LookAheadAdapter(params.look_ahead), "unicycle"
        )
        self.params = params
        self.n, self.m = 2, 2
        self.plant = self.vehicle

    @classmethod
    def from_scenario(
        cls, scenario: Scenario, params: UnicycleParams | None = None, theta0: float | None = None
    ) -> UnicycleVehicle:
        """The vehicle of a 2-D scenario with σ from the scenario; p starts at the start, heading
        toward the goal unless ``theta0`` is given."""
        if scenario.n != 2:
            raise InputError("robot", "the unicycle drives in a 2-D scenario (n = 2)")
        sigma = scenario.sigma_matrix()
        if sigma.shape != (2, 2):
            raise InputError("diffusion", "the unicycle's noise model needs a 2×2 σ")
        if theta0 is None:
            d = scenario.goal_array - scenario.start_array
            theta0 = math.atan2(d[1], d[0])
        return cls(params or UnicycleParams(), sigma, scenario.start_array, float(theta0))
