"""``--robot`` on the studies that take only the point robot: ``srhc sensing``, ``srhc risk``,
``srhc tradeoff`` (issue 25).

These studies run the point robot's SDE dx = u dt + σ dW (paper eq. (1)) in the numba batch
engine (``srhc_drake.engine``): the rare-event estimator, the rate chart, the q sweep and the
sensing batch rows all integrate that SDE path by path, with the law's command as the velocity. A
vehicle — the unicycle, the quadrotor or a user's ``module:factory`` Drake system — is not that
SDE (a user's plant is a Drake system the batch engine cannot run at all), so ``--robot`` other
than ``point`` is refused with one line naming where a vehicle runs (exit 2), rather than an
argparse "unrecognized arguments" or a study of the point under the vehicle's name.
"""

from __future__ import annotations

import argparse

from srhc_drake.core.errors import InputError

__all__ = ["add_point_robot_argument", "refuse_vehicle"]


def add_point_robot_argument(parser: argparse.ArgumentParser) -> None:
    """``--robot`` (default ``point``; any other value is refused by :func:`refuse_vehicle`)."""
    parser.add_argument(
        "--robot",
        default="point",
        metavar="point",
        help="point only: this study runs the point robot's SDE on the batch engine",
    )


def refuse_vehicle(args: argparse.Namespace, command: str) -> None:
    """Raise the one-line :class:`InputError` of ``--robot`` when it names a vehicle."""
    robot = str(getattr(args, "robot", "point"))
    if robot == "point":
        return
    kind = "a user's Drake system" if ":" in robot else f"the {robot}"
    raise InputError(
        "--robot",
        f"srhc {command} studies the point robot's SDE on the batch engine, which cannot run "
        f"{kind} ({robot}); run the vehicle with srhc run or srhc montecarlo --robot {robot}"
        + (" --engine drake" if ":" in robot else ""),
    )
