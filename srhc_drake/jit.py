"""The one decorator for the project's numba kernels: ``@kernel``, ``@kernel(inline=True)``,
``@kernel(parallel=True)``.

Every kernel is compiled ahead of its first call with the same flags: ``cache=True`` (the machine
code is kept in ``__pycache__``, keyed by the host CPU), ``error_model="numpy"`` (a float division
by zero gives ±inf or NaN as in NumPy, without a Python exception check in the loop);
``inline=True`` inlines the function into its numba callers at the IR level
(``inline="always"``: the small helpers of the hot loops), ``parallel=True`` enables ``prange``.
"""

from __future__ import annotations

from numba import njit

__all__ = ["kernel"]


def kernel(fn=None, *, inline: bool = False, parallel: bool = False):
    """``njit(cache=True, error_model="numpy")`` with ``inline="always"`` and ``parallel=True``
    when asked; usable bare (``@kernel``) or with options (``@kernel(inline=True)``)."""
    opts = {"cache": True, "error_model": "numpy"}
    if inline:
        opts["inline"] = "always"
    if parallel:
        opts["parallel"] = True
    if fn is None:
        return njit(**opts)
    return njit(**opts)(fn)
