"""The control settings of one command or study, resolved once: rate, input bound, time penalty,
the sampled-data design's horizon and risk target, the robot and its options.

:meth:`ControlSettings.resolve` takes what a caller gave (a command-line flag, a keyword argument;
``None`` = not given) and the scenario, and returns one frozen :class:`ControlSettings` with one
set of defaults:

================  ==========================================================================
``rate_hz``       the value given, else ``controller.rate_hz`` when > 0, else ``None``
                  (continuous time)
``u_max``         the value given, else ``controller.u_max`` when > 0, else ``None`` (no bound);
                  :attr:`ControlSettings.design_u_max` is the bound a sampled-data *design*
                  uses: ``u_max``, else :data:`DESIGN_U_MAX` (10)
``time_penalty``  the value given, else at a rate ``controller.rate_time_penalty`` when > 0,
                  else ``controller.time_penalty``
``t_max``         the value given, else ``None`` (:attr:`ControlSettings.design_t_max`: else
                  :data:`DESIGN_T_MAX`, 20 s, the sampled-data bound's horizon)
``risk``          the value given, else :data:`DESIGN_RISK` (10⁻³), in (0, 1)
``robot``         ``point`` unless given (``module:factory``: a user's vehicle); its
                  options (``look_ahead``, ``body_radius``,
                  ``v_max``, ``omega_max`` of the unicycle, ``q_v``, ``wind_sigma`` of the
                  quadrotor) ``None`` unless given
================  ==========================================================================

Validation, done here so that no flag is silently ignored (each refusal an
:class:`~srhc_drake.core.errors.InputError` naming the flag): every number given is finite and
positive (``time_penalty`` ≥ 0), ``risk`` < 1; a robot option that is not the chosen robot's is
refused; with ``sampled_only=True`` (a mode where these flags only act on a sampled-data design:
``srhc plan``, ``srhc montecarlo``) ``--u-max``, ``--t-max`` and ``--risk`` given without a control
rate are refused.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "ControlSettings",
    "DESIGN_RISK",
    "DESIGN_T_MAX",
    "DESIGN_U_MAX",
    "ROBOTS",
    "ROBOT_OPTIONS",
]

#: the input bound of a sampled-data design when neither a flag nor the scenario gives one
DESIGN_U_MAX = 10.0
#: the horizon [s] of a sampled-data design's risk bound when none is given
DESIGN_T_MAX = 20.0
#: the per-run risk a sampled-data design aims at when none is given
DESIGN_RISK = 1e-3

ROBOTS = ("point", "unicycle", "quadrotor")
#: robot -> the options it takes
ROBOT_OPTIONS: dict[str, tuple[str, ...]] = {
    "point": (),
    "unicycle": ("look_ahead", "body_radius", "v_max", "omega_max"),
    "quadrotor": ("q_v", "wind_sigma"),
}
_ALL_OPTIONS = ("look_ahead", "body_radius", "v_max", "omega_max", "q_v", "wind_sigma")


def flag(name: str) -> str:
    """The command-line flag of a setting: ``u_max`` -> ``--u-max`` (``rate_hz`` -> ``--rate``)."""
    return "--rate" if name == "rate_hz" else "--" + name.replace("_", "-")


def _number(name: str, value, *, zero: bool = False) -> float | None:
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(flag(name), f"must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not zero):
        what = "0 (none) or positive" if zero else "a positive number"
        raise InputError(flag(name), f"must be {what}, got {value}")
    return v


@dataclass(frozen=True)
class ControlSettings:
    """How the robot is controlled in one command or study (module docstring)."""

    rate_hz: float | None = None
    u_max: float | None = None
    time_penalty: float = 0.0
    t_max: float | None = None
    risk: float = DESIGN_RISK
    robot: str = "point"
    look_ahead: float | None = None
    body_radius: float | None = None
    v_max: float | None = None
    omega_max: float | None = None
    q_v: float | None = None
    wind_sigma: float | None = None
    #: the names of the settings given explicitly (not defaults)
    given: frozenset = frozenset()

    @classmethod
    def resolve(
        cls,
        scenario: Scenario | None = None,
        *,
        rate: float | None = None,
        u_max: float | None = None,
        time_penalty: float | None = None,
        t_max: float | None = None,
        risk: float | None = None,
        robot: str | None = None,
        sampled_only: bool = False,
        **options: Any,
    ) -> ControlSettings:
        """The settings from the values given (``None``: not given) and ``scenario``'s
        ``controller`` section (module docstring for the defaults and the refusals).
        ``options``: the robot options (``look_ahead`` … ``wind_sigma``)."""
        unknown = sorted(set(options) - set(_ALL_OPTIONS))
        if unknown:
            raise InputError(flag(unknown[0]), "not a robot option")
        ctrl = getattr(scenario, "controller", None)
        given = {
            k
            for k, v in dict(
                rate_hz=rate,
                u_max=u_max,
                time_penalty=time_penalty,
                t_max=t_max,
                risk=risk,
                robot=robot,
                **options,
            ).items()
            if v is not None
        }
        rate_v = _number("rate_hz", rate)
        if rate_v is None and ctrl is not None and float(ctrl.rate_hz or 0) > 0:
            rate_v = float(ctrl.rate_hz)
        u_v = _number("u_max", u_max)
        if u_v is None and ctrl is not None and float(ctrl.u_max or 0) > 0:
            u_v = float(ctrl.u_max)
        q_v = _number("time_penalty", time_penalty, zero=True)
        if q_v is None and rate_v is not None:  # at a rate: controller.rate_time_penalty
            q_v = float(getattr(ctrl, "sampled_time_penalty", 0.0) or 0.0) or None
        if q_v is None:
            q_v = float(getattr(ctrl, "time_penalty", 0.0) or 0.0)
        t_v = _number("t_max", t_max)
        r_v = _number("risk", risk)
        if r_v is not None and not r_v < 1:
            raise InputError("--risk", f"is a probability per run, below 1, got {risk}")
        name = "point" if robot is None else str(robot)
        if name not in ROBOTS and ":" not in name:  # module:factory: a user's vehicle
            raise InputError(
                "--robot", f"unknown robot {name!r}; use one of {ROBOTS} or module:factory"
            )
        opts = {}
        for k in _ALL_OPTIONS:
            v = options.get(k)
            if v is not None and k not in ROBOT_OPTIONS.get(name, ()):
                owner = next(r for r, ks in ROBOT_OPTIONS.items() if k in ks)
                who = f"the {name} robot" if name in ROBOTS else "a user's vehicle"
                raise InputError(flag(k), f"is an option of --robot {owner}, not of {who}")
            # the wind and the body radius may be 0 (none); every other option is positive
            opts[k] = _number(k, v, zero=k in ("wind_sigma", "body_radius"))
        from srhc_drake.core.limits import check_robot_options

        check_robot_options(name, opts, scenario)  # their bounds (docs/limits.md), before any work
        if rate_v is not None:  # the documented bounds, before any planning (docs/limits.md)
            from srhc_drake.core import limits as L

            horizon = DESIGN_T_MAX if t_v is None else t_v
            L.check_rate("--rate" if rate is not None else "controller.rate_hz", rate_v, horizon)
            if u_v is not None:
                L.check_float("--u-max", u_v, L.MIN_INPUT_BOUND, L.MAX_INPUT_BOUND)
        if sampled_only and rate_v is None:
            for k in ("u_max", "t_max", "risk"):
                if k in given:
                    raise InputError(
                        flag(k),
                        "acts on the sampled-data design only: give a control rate (--rate, "
                        "or controller.rate_hz in the scenario)",
                    )
        return cls(
            rate_hz=rate_v,
            u_max=u_v,
            time_penalty=q_v,
            t_max=t_v,
            risk=DESIGN_RISK if r_v is None else r_v,
            robot=name,
            given=frozenset(given),
            **opts,
        )

    @property
    def sampled(self) -> bool:
        """Whether the controller runs at a control rate (sampled-data execution)."""
        return self.rate_hz is not None

    @property
    def design_u_max(self) -> float:
        """The input bound of a sampled-data design: ``u_max``, else :data:`DESIGN_U_MAX`."""
        return DESIGN_U_MAX if self.u_max is None else self.u_max

    @property
    def design_t_max(self) -> float:
        """The horizon of a sampled-data design's bound: ``t_max``, else :data:`DESIGN_T_MAX`."""
        return DESIGN_T_MAX if self.t_max is None else self.t_max

    def robot_options(self) -> dict:
        """The options of the chosen robot that were given (name -> value)."""
        names = ROBOT_OPTIONS.get(self.robot, ())
        return {k: getattr(self, k) for k in names if getattr(self, k) is not None}

    def refuse(self, *names: str, why: str) -> None:
        """Refuse any of the settings ``names`` that was given explicitly (InputError naming
        its flag, with ``why``)."""
        for n in names:
            if n in self.given:
                raise InputError(flag(n), why)

    def apply(self, scenario: Scenario) -> Scenario:
        """``scenario`` with this time penalty (validated against its law): the one given, or
        at a rate ``controller.rate_time_penalty`` when positive (then the scene's q in continuous
        time too, so that a rate study's continuous-time reference runs the same law)."""
        if "time_penalty" in self.given:
            return scenario.with_time_penalty(self.time_penalty, "--time-penalty")
        rq = float(getattr(scenario.controller, "rate_time_penalty", 0.0) or 0.0)
        if self.sampled and rq > 0:
            return scenario.with_time_penalty(rq, "controller.rate_time_penalty")
        return scenario

    def replace(self, **changes: Any) -> ControlSettings:
        return dataclasses.replace(self, **changes)
