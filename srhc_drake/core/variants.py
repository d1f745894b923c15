"""The registry of controller variants: names, the integer codes the numba kernels switch on, and
which laws a noise matrix admits.

========== ====== ==================================================================================
name       code   law
========== ====== ==================================================================================
none       −1     u = 0: the uncontrolled process ζ of paper (10) (batch engine only)
exact       0     u = a ∇log g, g the exact hitting probability of the annulus (paper (11))
paper       1     the paper's closed form (18)
bounded     2     u_M = a ∇log g_M, g_M = (1 − e^(−M)) g + e^(−M): bounded inputs (paper Section VI)
numerical   3     u = a ∇log g from the numerical exit problem (:mod:`srhc_drake.exitlaw.numerical`)
========== ====== ==================================================================================

Options of the laws: the **time penalty** q ≥ 0 (``controller.time_penalty``, docs/time_penalty.md)
turns the exit problem into (L − q)ψ = 0 and the law into u = a ∇log ψ; it is an option of the
laws in :data:`TIME_PENALTY_LAWS` (the closed form of ``exact`` and ``bounded`` in the Bessel basis,
``numerical`` by the finite-difference solver), q = 0 being the law above.

The closed forms (exact, paper, bounded) need a = σσᵀ = s² I (:func:`isotropic_variance`); a new
variant is registered here (its name in :data:`CONTROLLERS`, its code in :data:`ENGINE_VARIANTS`)
and every list of choices (scenario validation, the Drake controller, the CLIs) follows.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = [
    "NONE",
    "EXACT",
    "PAPER",
    "BOUNDED",
    "NUMERICAL",
    "CLOSED_FORM",
    "CONTROLLERS",
    "TIME_PENALTY_LAWS",
    "check_time_penalty_law",
    "ENGINE_VARIANTS",
    "isotropic_variance",
]

NONE, EXACT, PAPER, BOUNDED, NUMERICAL = -1, 0, 1, 2, 3

#: the closed-form laws of :mod:`srhc_drake.exitlaw.closed_form`, by name
CLOSED_FORM = {"exact": EXACT, "paper": PAPER, "bounded": BOUNDED}
#: the controller variants a scenario, the Drake controller and the CLIs accept
CONTROLLERS = ("exact", "paper", "bounded", "numerical")
#: every variant of the batch engine, with the code its kernels switch on
ENGINE_VARIANTS = {"none": NONE, **CLOSED_FORM, "numerical": NUMERICAL}


#: the laws that take a time penalty q > 0 (option ``time_penalty``)
TIME_PENALTY_LAWS = ("exact", "bounded", "numerical")


def check_time_penalty_law(variant: str, q: float, field: str) -> None:
    """Raise InputError naming ``field`` when a time penalty q > 0 is asked of a law that has none."""
    if q > 0 and variant not in TIME_PENALTY_LAWS:
        from srhc_drake.core.errors import InputError

        raise InputError(
            field, f"applies to the {', '.join(TIME_PENALTY_LAWS)} laws, not {variant!r}"
        )


def isotropic_variance(a: npt.ArrayLike) -> float | None:
    """s² when the noise matrix a = σσᵀ equals s² I (relative 10⁻¹², absolute 10⁻¹⁴: the closed-form
    laws apply), else None."""
    a = np.asarray(a, dtype=float)
    s2 = float(a[0, 0])
    if np.allclose(a, s2 * np.eye(a.shape[0]), rtol=1e-12, atol=1e-14):
        return s2
    return None
