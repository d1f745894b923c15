"""Exceptions of srhc-drake.

``InputError`` is raised for every invalid argument, scenario field or flag. It is a ``ValueError``
(so callers may catch either) and carries the name of the offending field, so that the command line
can answer bad input with one line that names the problem and the field, and exit status 2.

``PlanningError`` is raised when a valid scenario admits no plan that satisfies the paper's
conditions (for example a corridor too narrow for condition (14)); its message names the waypoint
and the violated condition. The command line treats it like bad input.

``ResourceError`` is raised when a resource is lost mid-way (a full disk, a lost Dask scheduler);
the command line answers it with one line and exit status 3 (``STATUS_INTERRUPTED``): what was
finished is kept, and a durable study continues with ``--resume``.

The exit statuses of the ``srhc`` process are defined here once (:class:`ExitStatus`, also as
``STATUS_*``) and documented in ``docs/exit_status.md``; they are not the exit codes of a
segment of a Markov string (how a run leaves a domain: :mod:`srhc_drake.core.markov`).
"""

from __future__ import annotations

import enum

__all__ = [
    "STATUS_BAD_INPUT",
    "STATUS_CERTIFICATION_FAILED",
    "STATUS_INTERRUPTED",
    "STATUS_OK",
    "ExitStatus",
    "InputError",
    "PlanningError",
    "ResourceError",
]


# ---------------------------------------------------------------- process exit status of ``srhc``
class ExitStatus(enum.IntEnum):
    """The exit status of the ``srhc`` process (docs/exit_status.md)."""

    #: the command did what was asked (a study: it ran and certified the plan)
    OK = 0
    #: a study ran to the end but the certification failed (a plan condition, a collision, an
    #: outer exit or a per-run verdict)
    CERTIFICATION_FAILED = 1
    #: bad input: a flag, a scenario field, a plan file or an output path (InputError,
    #: PlanningError); nothing was computed or written
    BAD_INPUT = 2
    #: interrupted (Ctrl-C, SIGTERM) or a resource lost mid-way (a full disk, a lost Dask
    #: scheduler): a study run with ``--out DIR`` keeps its finished chunks and continues with
    #: ``--resume``
    INTERRUPTED = 3


STATUS_OK = ExitStatus.OK
STATUS_CERTIFICATION_FAILED = ExitStatus.CERTIFICATION_FAILED
STATUS_BAD_INPUT = ExitStatus.BAD_INPUT
STATUS_INTERRUPTED = ExitStatus.INTERRUPTED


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


class ResourceError(RuntimeError):
    """A resource was lost or ran out mid-way (disk full, Dask scheduler gone); resumable.

    Parameters
    ----------
    field:
        What was lost, e.g. ``"--out"`` or ``"--scheduler"``.
    message:
        What happened and what to do, e.g. ``"disk full; free space and rerun with --resume"``.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")
