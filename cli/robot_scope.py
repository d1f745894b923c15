"""``--robot`` on the studies: ``srhc sensing``, ``srhc risk``, ``srhc tradeoff`` (issues 25, 26).

``srhc sensing`` and ``srhc tradeoff`` run the point robot's SDE dx = u dt + σ dW (paper eq. (1))
in the numba batch engine (``srhc_drake.engine``), and a user's plant (``--robot
module:factory``, a Drake system, docs/robots.md §3) through the Drake engine: the navigation
diagram built with ``plant=factory(world)`` and simulated run by run
(:func:`vehicle_factory`). ``srhc risk`` cannot run a user's plant by construction
(:func:`refuse_vehicle`): its rate chart judges the sampled-data design, whose buffer and shell
are derived for the point's SDE with the command held over a sample period, and its ``--method
mc|is`` estimates draw that SDE's paths in the batch engine (``is`` reweighting them by
Girsanov's theorem, which needs the SDE's drift and σ); a Drake system is neither, and a plain Monte Carlo of it is ``srhc montecarlo
--robot module:factory --engine drake``. The unicycle and the quadrotor have their own studies
(``srhc montecarlo --robot unicycle|quadrotor``). Refusals are one line (exit 2).
"""

from __future__ import annotations

import argparse
from typing import Any

from srhc_drake.core.errors import InputError

__all__ = ["add_point_robot_argument", "add_vehicle_argument", "refuse_vehicle", "vehicle_factory"]


def add_point_robot_argument(parser: argparse.ArgumentParser) -> None:
    """``--robot`` (default ``point``; any other value is refused by :func:`refuse_vehicle`)."""
    parser.add_argument(
        "--robot",
        default="point",
        metavar="point",
        help="point only: this study runs the point robot's SDE on the batch engine",
    )


def add_vehicle_argument(parser: argparse.ArgumentParser) -> None:
    """``--robot point|module:factory`` (:func:`vehicle_factory`)."""
    parser.add_argument(
        "--robot",
        default="point",
        metavar="{point,module:factory}",
        help="point (the batch engine), or a user's plant module:factory (docs/robots.md §3), "
        "run on the Drake engine",
    )


def refuse_vehicle(args: argparse.Namespace, command: str) -> None:
    """Raise the one-line :class:`InputError` of ``--robot`` when it names a vehicle in a study
    that runs only the point robot's SDE (``srhc risk``, module docstring)."""
    robot = str(getattr(args, "robot", "point"))
    if robot == "point":
        return
    scene = str(getattr(args, "scenario", None) or "SCENARIO")
    if ":" in robot:
        raise InputError(
            "--robot",
            f"srhc {command} cannot run a user's Drake system ({robot}): its rate chart's bounds "
            "are derived for the point robot's SDE, and its estimators (plain, or importance "
            "sampling with Girsanov weights) draw that SDE's paths in the batch engine; measure "
            f"the vehicle with srhc montecarlo {scene} --robot {robot} "
            "--engine drake --runs N",
        )
    raise InputError(
        "--robot",
        f"srhc {command} studies the point robot's SDE on the batch engine, not the {robot}; "
        f"run the {robot} with srhc run or srhc montecarlo --robot {robot}",
    )


def vehicle_factory(args: argparse.Namespace, command: str) -> Any:
    """None for ``--robot point``; for ``module:factory`` the user's factory
    (:func:`srhc_drake.diagrams.robots.load_factory`: ``factory(scenario) -> plant``, with
    ``.spec``); the unicycle and the quadrotor are refused (one line: their own studies)."""
    robot = str(getattr(args, "robot", "point"))
    if robot == "point":
        return None
    if ":" not in robot:
        if robot not in ("unicycle", "quadrotor"):
            raise InputError("--robot", f"unknown robot {robot!r}; use point or module:factory")
        raise InputError(
            "--robot",
            f"srhc {command} runs the point robot or a user's plant (module:factory); study "
            f"the {robot} with srhc montecarlo --robot {robot}",
        )
    from srhc_drake.diagrams.robots import load_factory

    return load_factory(robot)
