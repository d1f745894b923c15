"""Float helpers of the kernels that give the same bits as the plain expression, only faster.

``exp_or_zero(y)`` = e^y, with the exponentials that underflow answered without calling libm.
For y < :data:`EXP_ZERO_BELOW` = −800 the true value e^y < e^−800 ≈ 3.6·10⁻³⁴⁸ lies below half the
smallest subnormal double 2⁻¹⁰⁷⁴ ≈ 4.9·10⁻³²⁴ by a factor ~10²⁴, so ``math.exp(y)`` is +0.0
(IEEE 754 round to nearest; any implementation with an error below 2⁻¹⁰⁷⁵ in absolute terms) and
``exp_or_zero`` returns that +0.0 itself; elsewhere (NaN included) it is ``math.exp(y)``.

Why: glibc's ``exp`` takes a slow path on underflow (the SVID error handling of the compatibility
symbol that numba links: ``__kernel_standard`` and ``errno``), several times slower than a normal
call. The sampled-data engine's bridge probabilities exp(−2 d d'/(σ² h)) and per-period bounds
underflow at almost every period of a path far from a sphere (exponents ~ −10³ … −10⁵); on BARN
world 0 at 100 Hz the underflows took ~15 % of the kernel's time (``perf``: ``xflow``,
``__kernel_standard``, ``with_errno``).
"""

from __future__ import annotations

import math

from srhc_drake.core.jit import kernel

__all__ = ["EXP_ZERO_BELOW", "exp_or_zero"]

#: below this exponent e^y is +0.0 in double precision (module docstring)
EXP_ZERO_BELOW = -800.0


@kernel(inline=True)
def exp_or_zero(y):
    """e^y; +0.0 without a libm call for y < EXP_ZERO_BELOW (where e^y rounds to +0.0)."""
    if y < EXP_ZERO_BELOW:
        return 0.0
    return math.exp(y)
