"""Argument checks shared by the library and the command line: each returns the value converted,
or raises :class:`~srhc_drake.core.errors.InputError` naming the field and the problem (the CLI turns
it into one line and exit status 2)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from srhc_drake.core.errors import InputError

__all__ = ["finite", "integer", "is_number", "positive", "shown"]


def integer(
    field: str, value: Any, minimum: int = 1, maximum: int | None = None, why: str = ""
) -> int:
    """``value`` as an int when it is an integer (Python or NumPy, not a bool) ≥ ``minimum``
    (1: "a positive integer", 0: "a non-negative integer") and, with ``maximum``, ≤ ``maximum``
    (``why``: the reason of the bound, e.g. a limit of docs/limits.md)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        what = {1: "a positive integer", 0: "a non-negative integer"}.get(
            minimum, f"an integer ≥ {minimum}"
        )
        raise InputError(field, f"must be {what}, got {shown(value)}")
    if maximum is not None and value > maximum:
        text = str(value)
        got = text if len(text) <= 30 else f"a {len(text)}-digit number"
        reason = f" ({why})" if why else ""
        raise InputError(field, f"must be in [{minimum}, {maximum}]{reason}, got {got}")
    return int(value)


def shown(value: object, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters (a message never prints a huge value)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def is_number(value: object) -> bool:
    """True for a Python int or float that is not a bool (what a YAML number loads as)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def positive(field: str, value: Any) -> float:
    """``value`` as a float when it is a finite number > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"must be a number, got {shown(value)}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(field, f"must be a positive finite number, got {shown(value)}")
    return v


def finite(field: str, value: Any) -> float:
    """``value`` as a float when it is a finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise InputError(field, f"must be finite, got {v}")
    return v
