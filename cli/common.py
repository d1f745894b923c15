"""What the sub-commands of ``srhc`` share: the parser class and the parent parsers of the flags
declared by several sub-commands.

:class:`Parser` never abbreviates a flag (``allow_abbrev=False``: ``--run 100`` is not taken for
``--runs``) and answers a usage error with one line and exit status 2. :func:`unknown_flag_message`
names the nearest valid flag of an unknown one (``difflib.get_close_matches``).

:func:`shared` builds a parent parser (``argparse``'s ``parents=``) holding the shared flags by
name (:data:`SPECS`: ``seed``, ``json``, ``out``, ``png``, ``runs``, ``controller``, ``M``,
``time_penalty``, ``rate``, ``u_max``, ``t_max``, ``risk``, ``robot`` with the vehicle options);
a sub-command may give a flag its own default and help text (``shared("seed", seed={...})``),
as the flag's meaning there requires. :func:`settings_from_args` resolves the control flags into
one :class:`~srhc_drake.scenario.settings.ControlSettings`.
"""

from __future__ import annotations

import argparse
import difflib
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    from srhc_drake.scenario import Scenario
    from srhc_drake.scenario.settings import ControlSettings

__all__ = ["Parser", "SPECS", "shared", "settings_from_args", "unknown_flag_message"]


class Parser(argparse.ArgumentParser):
    """ArgumentParser with no abbreviations whose usage errors are one line and exit status 2."""

    def __init__(self, *a: Any, **kw: Any) -> None:
        kw["allow_abbrev"] = False
        super().__init__(*a, **kw)

    def error(self, message: str) -> NoReturn:  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def option_strings(parser: argparse.ArgumentParser) -> list[str]:
    """Every long flag of ``parser``."""
    return sorted({o for a in parser._actions for o in a.option_strings if o.startswith("--")})


def unknown_flag_message(parser: argparse.ArgumentParser, extras: list[str]) -> str:
    """The one-line error of the arguments ``parser`` did not recognise: the first unknown flag
    with the nearest valid flag (``did you mean --seed?``), or the stray values."""
    flags = [e for e in extras if e.startswith("-") and e not in ("-", "--")]
    if not flags:
        return "unrecognized arguments: " + " ".join(extras)
    bad = flags[0].split("=", 1)[0]
    near = difflib.get_close_matches(bad, option_strings(parser), n=1, cutoff=0.6)
    hint = f" (did you mean {near[0]}?)" if near else f" ('{parser.prog} --help' lists the flags)"
    return f"unrecognized argument {bad}{hint}"


# flag -> (option strings, add_argument keywords); the help texts are the sub-commands' own
SPECS: dict[str, tuple[tuple[str, ...], dict]] = {
    "seed": (("--seed",), dict(type=int, default=0, help="seed of the noise (default 0)")),
    "json": (("--json",), dict(metavar="PATH", default=None, help="write the results as JSON")),
    "out": (("--out",), dict(metavar="DIR", default=None, help="output directory")),
    "png": (("--png",), dict(metavar="PATH", default=None, help="draw the figure")),
    "runs": (("--runs",), dict(type=int, default=1000, help="runs (default 1000)")),
    "controller": (("--controller",), dict(default=None, help="controller variant")),
    "M": (("--M",), dict(type=float, default=None, help="penalty M of the bounded variant")),
    "time_penalty": (
        ("--time-penalty",),
        dict(
            type=float,
            default=None,
            metavar="Q",
            help="running cost q ≥ 0 per second of the time-penalised law (default: the "
            "scenario's)",
        ),
    ),  # fmt: skip
    "rate": (
        ("--rate",),
        dict(
            type=float,
            default=None,
            help="control rate [Hz]: sampled-data execution (default: controller.rate_hz; "
            "absent = continuous time)",
        ),
    ),  # fmt: skip
    "u_max": (
        ("--u-max",),
        dict(type=float, default=None, help="input bound (default: controller.u_max, else 10)"),
    ),
    "t_max": (
        ("--t-max",),
        dict(
            type=float,
            default=None,
            help="time limit of a sampled run [s] (the bound's horizon; default 20)",
        ),
    ),  # fmt: skip
    "risk": (
        ("--risk",),
        dict(type=float, default=None, help="per-run risk the design aims at (default 1e-3)"),
    ),
    "robot": (
        ("--robot",),
        dict(
            default="point",
            metavar="{point,unicycle,quadrotor,module:factory}",
            help="the vehicle (default point); module:factory runs a user's plant "
            "(docs/robots.md §3)",
        ),
    ),  # fmt: skip
    "look_ahead": (("--look-ahead",), dict(type=float, default=None, help="unicycle: ℓ [m]")),
    "body_radius": (("--body-radius",), dict(type=float, default=None, help="unicycle: r_b [m]")),
    "v_max": (("--v-max",), dict(type=float, default=None, help="unicycle: |v| limit [m/s]")),
    "omega_max": (
        ("--omega-max",),
        dict(type=float, default=None, help="unicycle: |ω| limit [rad/s]"),
    ),
    "q_v": (("--q-v",), dict(type=float, default=None, help="quadrotor: velocity-loop weight")),
    "wind_sigma": (("--wind-sigma",), dict(type=float, default=None, help="quadrotor: wind σ_w")),
}

#: the sampled-data flags and the robot flags, in the order ``srhc --help`` lists them
RATE = ("rate", "u_max", "t_max", "risk")
ROBOT = ("robot", "look_ahead", "body_radius", "v_max", "omega_max", "q_v", "wind_sigma")


def shared(*names: str, **overrides: dict | str) -> argparse.ArgumentParser:
    """A parent parser holding the shared flags ``names`` (:data:`SPECS`); ``overrides``: per flag
    the keywords that differ in this sub-command (a string: its help text)."""
    parent = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    for name in names:
        flags, kw = SPECS[name]
        extra = overrides.get(name, {})
        kw = {**kw, **({"help": extra} if isinstance(extra, str) else extra)}
        parent.add_argument(*flags, **kw)
    unknown = set(overrides) - set(names)
    if unknown:
        raise KeyError(f"overrides of flags not asked for: {sorted(unknown)}")
    return parent


def settings_from_args(
    args: argparse.Namespace, scenario: Scenario, *, sampled_only: bool = False
) -> ControlSettings:
    """The :class:`~srhc_drake.scenario.settings.ControlSettings` of the control flags in
    ``args`` (those a sub-command does not have count as not given)."""
    from srhc_drake.scenario.settings import ControlSettings

    def get(name):
        return getattr(args, name, None)

    return ControlSettings.resolve(
        scenario,
        rate=get("rate"),
        u_max=get("u_max"),
        time_penalty=get("time_penalty"),
        t_max=get("t_max"),
        risk=get("risk"),
        robot=get("robot"),
        sampled_only=sampled_only,
        **{k: get(k) for k in ROBOT[1:]},
    )
