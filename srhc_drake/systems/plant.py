"""The plant of the switched closed loop as a Drake system: dx = b(x) dt + u dt + σ(x) dW.

:class:`StochasticPlant`: continuous state x ∈ Rⁿ, input ports ``u`` (n) and ``w`` (m,
unit-intensity white noise), output port ``x``; derivatives ẋ = b(x) + u + σ(x) w + c(x). Drake's white noise is a
``RandomSource(kGaussian, m, h)`` that holds an N(0, 1) sample for h seconds; w = ξ/√h has
unit intensity (∫ w dt over one hold is N(0, h)). The 1/√h gain sits between the source and
the plant (``srhc_drake.diagrams.builder.add_white_noise``). An ODE integrator driven by such held noise
converges, as h → 0, to the *Stratonovich* SDE (Wong–Zakai). For a state-dependent σ the plant
therefore adds the Itô–Stratonovich correction (docs/mathematics.md)

    c_i(x) = −½ Σ_k Σ_j (∂σ_ik/∂x_j) σ_jk       (−½ Σ_k (Dσ_k) σ_k,  σ_k the k-th column),

so that the simulated process is the Itô SDE (1). For a constant σ, c = 0.

The plant is a small ``Diagram``: for constant σ and affine drift b(x) = A x + c (every
shipped scenario) a C++ ``AffineSystem`` ẋ = A x + [I σ] [u; w] + c behind a ``Multiplexer``,
so that the integrator's derivative evaluations make no Python call; otherwise the Python
``LeafSystem`` :class:`ItoPlant` with the correction. (The ``AffineSystem`` draws its
zero-covariance random initial state from the diagram's generator in ``SetRandomContext``:
a diagram keeps the noise stream of a seed by adding its noise source before the plant.)

The controller and the planner of the closed loop are in :mod:`srhc_drake.systems.controller`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pydrake.systems.framework import (
    BasicVector,
    ContinuousStateIndex,
    Diagram,
    DiagramBuilder,
    LeafSystem,
)
from pydrake.systems.primitives import AffineSystem, Multiplexer

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from pydrake.systems.framework import Context, ContinuousState

    from srhc_drake.scenario.model import Scenario

__all__ = ["ItoPlant", "StochasticPlant", "ito_correction"]


def ito_correction(
    sigma: Callable[[np.ndarray], np.ndarray],
    x: np.ndarray,
    jacobian: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """c(x) = −½ Σ_k (Dσ_k) σ_k, i.e. c_i = −½ Σ_jk (∂σ_ik/∂x_j) σ_jk (docs/mathematics.md).

    Adding c to the drift of the Stratonovich SDE dx = b dt + σ ∘ dW gives the Itô SDE
    dx = b dt + σ dW. ``jacobian(x)`` returns J[i, k, j] = ∂σ_ik/∂x_j; without it J is taken by
    central differences with step 1e-6 · max(1, |x_j|).
    """
    x = np.asarray(x, dtype=float)
    s = np.asarray(sigma(x), dtype=float)
    if jacobian is not None:
        J = np.asarray(jacobian(x), dtype=float)
    else:
        n = x.size
        J = np.empty(s.shape + (n,))
        for j in range(n):
            h = 1e-6 * max(1.0, abs(x[j]))
            xp = x.copy()
            xm = x.copy()
            xp[j] += h
            xm[j] -= h
            J[:, :, j] = (np.asarray(sigma(xp)) - np.asarray(sigma(xm))) / (2.0 * h)
    return -0.5 * np.einsum("ikj,jk->i", J, s)


class StochasticPlant(Diagram):
    """ẋ = b(x) + u + σ(x) w (+ the Itô correction for a state-dependent σ); see the module doc.

    Input ports ``u`` (n) and ``w`` (m), output port ``x`` (n, the state). A ``Diagram`` that
    wraps one of two realizations of the same derivatives:

    * constant σ and affine (or no) drift b(x) = A x + c — every shipped scenario — a C++
      ``AffineSystem`` ẋ = A x + [I σ] [u; w] + c fed by a ``Multiplexer`` of u and w, so the
      integrator evaluates the derivatives without a Python call (the Itô correction is 0);
    * a callable σ(x) or b(x): the Python ``LeafSystem`` :class:`ItoPlant`, which adds the
      Itô–Stratonovich correction c(x) (module doc).

    Parameters
    ----------
    n, m : state and noise dimensions.
    sigma : a constant (n, m) array (or a number s for σ = s·I with m = n), or a callable
        σ(x) -> (n, m) for a state-dependent diffusion.
    drift : None (b = 0), a pair (A, c) for b(x) = A x + c, or a callable b(x) -> (n,).
    sigma_jacobian : for a callable σ, J(x)[i, k, j] = ∂σ_ik/∂x_j (else finite differences).
    ito : add the Itô–Stratonovich correction (default True; False integrates the Stratonovich
        SDE, kept to show the difference).
    x0 : default initial state.
    """

    def __init__(
        self,
        n: int,
        m: int,
        *,
        sigma: npt.ArrayLike | Callable[[np.ndarray], np.ndarray],
        drift: Callable[[np.ndarray], np.ndarray]
        | tuple[npt.ArrayLike, npt.ArrayLike]
        | None = None,
        sigma_jacobian: Callable[[np.ndarray], np.ndarray] | None = None,
        ito: bool = True,
        x0: npt.ArrayLike | None = None,
    ):
        super().__init__()
        self.core = ItoPlant(
            n, m, sigma=sigma, drift=drift, sigma_jacobian=sigma_jacobian, ito=ito, x0=x0
        )
        self.n, self.m = n, m
        self.ito = self.core.ito
        builder = DiagramBuilder()
        if self.core.is_affine:
            core = self.core
            A = np.zeros((n, n)) if core._A is None else core._A
            c = np.zeros(n) if core._c is None else core._c
            assert core._sigma is not None  # is_affine: a constant σ
            B = np.hstack([np.eye(n), core._sigma])
            dyn = builder.AddNamedSystem(
                "dynamics", AffineSystem(A, B, c, np.eye(n), np.zeros((n, n + m)), np.zeros(n))
            )
            dyn.configure_default_state(core.x0)
            mux = builder.AddNamedSystem("u_w", Multiplexer([n, m]))
            builder.Connect(mux.get_output_port(0), dyn.get_input_port())
            builder.ExportInput(mux.get_input_port(0), "u")
            builder.ExportInput(mux.get_input_port(1), "w")
            builder.ExportOutput(dyn.get_output_port(), "x")
            self.dynamics = dyn
        else:
            leaf = builder.AddNamedSystem("dynamics", self.core)
            builder.ExportInput(leaf.u_port, "u")
            builder.ExportInput(leaf.w_port, "w")
            builder.ExportOutput(leaf.x_port, "x")
            self.dynamics = leaf
        builder.BuildInto(self)
        self.u_port = self.GetInputPort("u")
        self.w_port = self.GetInputPort("w")
        self.x_port = self.GetOutputPort("x")

    @classmethod
    def from_scenario(cls, scenario: Scenario, *, ito: bool = True) -> StochasticPlant:
        """The plant of a :class:`~srhc_drake.scenario.model.Scenario`: b(x) = A x + c, constant σ."""
        sigma = scenario.sigma_matrix()
        drift = (scenario.drift_matrix(), scenario.drift_offset()) if scenario.has_drift() else None
        return cls(
            scenario.n, sigma.shape[1], sigma=sigma, drift=drift, ito=ito, x0=scenario.start_array
        )

    @property
    def is_affine(self) -> bool:
        """True when the derivatives are the C++ ``AffineSystem`` (constant σ, affine drift)."""
        return self.core.is_affine

    def sigma(self, x: np.ndarray) -> np.ndarray:
        """σ(x), an (n, m) array."""
        return self.core.sigma(x)

    def drift(self, x: np.ndarray) -> np.ndarray:
        """The drift actually integrated: b(x) plus, if ``ito``, the Itô correction c(x)."""
        return self.core.drift(x)


class ItoPlant(LeafSystem):
    """The Python realization of :class:`StochasticPlant` (same parameters, ports ``u``, ``w``,
    ``x``): ẋ = b(x) + u + σ(x) w + c(x), c the Itô–Stratonovich correction of a state-dependent
    σ (module doc), evaluated in ``DoCalcTimeDerivatives``. :class:`StochasticPlant` uses it for
    a callable σ or b; for constant σ and affine b it only holds the validated parameters.

    .. pydrake_system::

        name: ItoPlant
        input_ports:
        - u
        - w
        output_ports:
        - x
    """

    def __init__(
        self,
        n: int,
        m: int,
        *,
        sigma: npt.ArrayLike | Callable[[np.ndarray], np.ndarray],
        drift: Callable[[np.ndarray], np.ndarray]
        | tuple[npt.ArrayLike, npt.ArrayLike]
        | None = None,
        sigma_jacobian: Callable[[np.ndarray], np.ndarray] | None = None,
        ito: bool = True,
        x0: npt.ArrayLike | None = None,
    ):
        super().__init__()
        integer("n", n)
        integer("m", m)
        self.n, self.m = n, m
        self._sigma_fn = None
        self._sigma_jac = sigma_jacobian
        if callable(sigma):
            self._sigma_fn = sigma
            self._sigma = None
        else:
            s = np.asarray(sigma, dtype=float)
            if s.ndim == 0:
                if m != n:
                    raise InputError("sigma", "a scalar σ needs m = n")
                s = float(s) * np.eye(n)
            if s.shape != (n, m) or not np.all(np.isfinite(s)):
                raise InputError("sigma", f"must be a finite {n}×{m} matrix, got shape {s.shape}")
            self._sigma = s
        self.ito = bool(ito)
        self._A = None
        self._c = None
        self._drift_fn = None
        if drift is None:
            pass
        elif callable(drift):
            self._drift_fn = drift
        else:
            A, c = drift
            self._A = np.asarray(A, dtype=float).reshape(n, n)
            self._c = np.asarray(c, dtype=float).reshape(n)
            if not np.any(self._A):
                self._A = None
            if not np.any(self._c):
                self._c = None
        x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        if x0.shape != (n,):
            raise InputError("x0", f"must have {n} numbers")
        self.x0 = x0.copy()
        self.DeclareContinuousState(BasicVector(x0), 0, 0, n)
        self.u_port = self.DeclareVectorInputPort("u", n)
        self.w_port = self.DeclareVectorInputPort("w", m)
        self.x_port = self.DeclareStateOutputPort("x", ContinuousStateIndex(0))

    @property
    def is_affine(self) -> bool:
        """Constant σ and b(x) = A x + c (or none): the derivatives are affine in (x, u, w)."""
        return self._sigma_fn is None and self._drift_fn is None

    def sigma(self, x: np.ndarray) -> np.ndarray:
        """σ(x), an (n, m) array."""
        if self._sigma_fn is not None:
            return np.asarray(self._sigma_fn(x), dtype=float)
        assert self._sigma is not None  # a constant σ was given
        return self._sigma

    def drift(self, x: np.ndarray) -> np.ndarray:
        """The drift actually integrated: b(x) plus, if ``ito``, the Itô correction c(x)."""
        b = np.zeros(self.n)
        if self._drift_fn is not None:
            b = b + np.asarray(self._drift_fn(x), dtype=float)
        if self._A is not None:
            b = b + self._A @ x
        if self._c is not None:
            b = b + self._c
        if self._sigma_fn is not None and self.ito:
            b = b + ito_correction(self._sigma_fn, x, self._sigma_jac)
        return b

    def DoCalcTimeDerivatives(self, context: Context, derivatives: ContinuousState) -> None:
        u = self.u_port.Eval(context)
        w = self.w_port.Eval(context)
        if self._sigma_fn is None:
            xdot = u + self._sigma @ w
            if self._A is not None:
                xdot += self._A @ context.get_continuous_state_vector().CopyToVector()
            if self._c is not None:
                xdot += self._c
            if self._drift_fn is not None:
                x = context.get_continuous_state_vector().CopyToVector()
                xdot += np.asarray(self._drift_fn(x), dtype=float)
        else:
            x = context.get_continuous_state_vector().CopyToVector()
            xdot = u + self.sigma(x) @ w + self.drift(x)
        derivatives.get_mutable_vector().SetFromVector(xdot)
