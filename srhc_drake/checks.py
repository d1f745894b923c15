"""Argument checks shared by the library and the command line: each returns the value converted,
or raises :class:`~srhc_drake.errors.InputError` naming the field and the problem (the CLI turns
it into one line and exit status 2)."""

from __future__ import annotations

import math

import numpy as np

from srhc_drake.errors import InputError

__all__ = ["integer", "positive"]


def integer(field: str, value, minimum: int = 1) -> int:
    """``value`` as an int when it is an integer (Python or NumPy, not a bool) ≥ ``minimum``
    (1: "a positive integer", 0: "a non-negative integer")."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        what = {1: "a positive integer", 0: "a non-negative integer"}.get(
            minimum, f"an integer ≥ {minimum}"
        )
        raise InputError(field, f"must be {what}, got {_show(value)}")
    return int(value)


def _show(value, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters (a message never prints a huge value)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def positive(field: str, value) -> float:
    """``value`` as a float when it is a finite number > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"must be a number, got {_show(value)}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(field, f"must be a positive finite number, got {_show(value)}")
    return v
