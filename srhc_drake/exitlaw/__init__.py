"""The exit-time laws: the closed forms (exact, paper, bounded) with a time penalty, and the
numerical solver of the annulus exit problem."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "ExitLaw": "srhc_drake.exitlaw.closed_form:ExitLaw",
    "NumericalExitSolution": "srhc_drake.exitlaw.numerical:NumericalExitSolution",
    "solve_annulus_exit_problem": "srhc_drake.exitlaw.numerical:solve_annulus_exit_problem",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
