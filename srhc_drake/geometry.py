"""Euclidean geometry shared by the engine, the planner, the baselines and the analysis.

Rounding of a distance
----------------------
A distance ‖x − c‖ = √(Σᵢ (xᵢ − cᵢ)²) in n coordinates, evaluated in binary64 in any order of the
sum (the kernels' loop, NumPy's ``linalg.norm``, a BLAS dot), has a relative error of at most
(n/2 + 1)·u + O(u²), u = 2⁻⁵³ (n roundings of the differences and squares accumulate to γₙ in the
sum, halved by the square root, plus the root's own rounding; Higham, *Accuracy and Stability of
Numerical Algorithms*, §3.1). Two evaluations therefore agree to the relative tolerance
:func:`radius_rtol` — the one comparisons of radii computed in different places (the engine's
r_max and exit radii against a norm taken afterwards) may use.
"""

from __future__ import annotations

__all__ = ["radius_rtol"]

_U = 2.0**-53


def radius_rtol(n: int) -> float:
    """Relative tolerance (n + 2)·2⁻⁵³ (with a factor 2 for the O(u²) terms) within which two
    binary64 evaluations of a Euclidean distance in n coordinates agree (module docstring)."""
    return 2.0 * (n + 2) * _U
