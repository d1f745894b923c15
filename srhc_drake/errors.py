"""Exceptions of srhc-drake.

``InputError`` is raised for every invalid argument, scenario field or flag. It is a ``ValueError``
(so callers may catch either) and carries the name of the offending field, so that the command line
can answer bad input with one line that names the problem and the field, and exit status 2.

``PlanningError`` is raised when a valid scenario admits no plan that satisfies the paper's
conditions (for example a corridor too narrow for condition (14)); its message names the waypoint
and the violated condition. The command line treats it like bad input.
"""

from __future__ import annotations


class InputError(ValueError):
    """An argument, scenario field or command-line flag is invalid.

    Parameters
    ----------
    field:
        Dotted name of the offending argument or field, e.g. ``"obstacles[2].radius"``.
    message:
        What is wrong with it, e.g. ``"must be positive, got -1"``.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


class PlanningError(RuntimeError):
    """No plan satisfying the paper's conditions exists for a valid scenario."""

    def __init__(self, message: str, *, waypoint: int | None = None, condition: str | None = None):
        self.waypoint = waypoint
        self.condition = condition
        super().__init__(message)
