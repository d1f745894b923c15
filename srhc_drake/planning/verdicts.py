"""Per-run analysis: the verdicts of one run, computed from its Markov string.

A run of the switched system (paper (1), (4)) is recorded as a
:class:`~srhc_drake.core.markov.MarkovString`: one segment per domain ``D_i`` visited, with entry and
exit times ``t_{i−1}``, ``t_i``, entry and exit states, the boundary left through, the energy and the
largest distance ``r_max`` from the domain centre. The Drake diagram and the batch engine write the
same record, so :func:`check_run` checks both. The checks, and what each one reads:

``switches_finite``   Section VI (Markov string, no Zeno): the number of switches (segments that
                      ended on their inner sphere) is finite and equals the number of domains
                      traversed, the domain indices increase strictly, and the string is continuous
                      (Dirac renewal kernel, no state reset): ``t_entry`` of a segment is the
                      ``t_exit`` of the previous one and ``x_entry`` its ``x_exit``. With
                      recoveries (bounded law in the Drake diagram: an outer exit followed by a
                      replan, the indices restarting), each recovery counts as a transition and
                      starts a new generation of indices; a run that ends with an outer exit or a
                      time-out has traversed its last domain without a switch and fails.
``inner_exits``       (7): every segment ended on its inner sphere ``N_i`` (no outer exit, no
                      time-out) or, with recoveries, on its outer sphere followed by the
                      planner's replan (a recovered outer exit, counted as
                      ``recovered_outer_exits``: the receding horizon's answer to an outer exit
                      of the bounded law, Section VI, not a failure; docs/exit_status.md,
                      "Recoveries"; an outer exit that ends the run fails), and its exit state
                      lies on ``N_i`` (``| ‖x − x_i‖ − ε_i | ≤
                      sphere_tol``; the largest deviation is reported). For a *sampled* run
                      (``sampled=True``: a sampled-data controller switches at the first sample
                      in the closed ε-ball, docs/sampled_data.md §3) the exit state must lie in
                      the closed ball instead: ``‖x − x_i‖ ≤ ε_i + sphere_tol`` (the largest
                      excess ``‖x − x_i‖ − ε_i`` is reported, ≤ 0 when it holds).
``dwell_positive``    (6) and Section VI: every dwell time ``τ_i = t_i − t_{i−1}`` is positive and
                      finite; the smallest is reported.
``v_decrease``        Proposition 1, from (19): ``V(x(t_i)) − V(x(t_{i−1})) ≤ −γ(‖x_{i−1} − goal‖)``
                      at consecutive switch states (``x(t_0)`` the start, ``x_{i−1}`` the previous
                      waypoint, the start for ``i = 1``; ``γ(r) = gamma_slope · r``). Since
                      ``x(t_i) ∈ N_i`` and ``x(t_{i−1}) ∈ N_{i−1}``, (19) implies it; for a
                      sampled run ``x(t_i) ∈ B̄(x_i, ε_i)`` and the certificate's (19s) (the
                      extrema over the closed balls) implies it — with ``V`` the certificate's
                      (``srhc_drake.planning.certificate.plan_value_function``). The smallest
                      margin ``−γ − ΔV`` and the switch where it occurs are reported; the sequence
                      must also be strictly decreasing (``strictly_decreasing``). A run that
                      timed out before its first switch has neither evaluated (``holds = None``:
                      a time-out, counted as one by the studies, not a violation of (19)).
``reached_goal``      the run ended in the goal ball: termination ``goal`` and
                      ``‖x(t_end) − goal‖ ≤ goal_tolerance + sphere_tol``.
``collision_free``    the path never entered an obstacle or left the workspace. Two numbers are
                      reported: ``measured`` = the Markov string's ``min_clearance`` (measured along
                      the simulated path, NaN when the simulator did not measure it) and ``bound``
                      = ``min over segments of (clearance(x_i) − r_i)`` where ``r_i`` is the
                      segment's ``r_max`` (the path stays in ``B̄(x_i, r_max)``; the clearance is
                      1-Lipschitz), or ``R_i`` when ``r_max`` was not recorded. The verdict uses
                      ``measured > 0`` when it exists, else ``bound > 0`` (``bound ≥ 0`` with the
                      ``R_i`` fallback: the open ball ``B(x_i, R_i)`` misses the obstacles by
                      (14)); ``source`` says which. Between the measurement and the bound: the
                      string's own ``collision_free`` (the sampled batch engine's verdict from
                      its Brownian-bridge crossing tests, ``source = "events"``). A sampled run
                      may leave ``B(x_i, R_i)`` between samples (its recovery shell), so with
                      ``sampled=True`` the ``R_i`` fallback proves nothing and is not used.

A check that cannot be evaluated (no ``V`` for ``v_decrease``, no scenario for the clearance
bound and nothing measured) has ``holds = None``; :attr:`RunVerdicts.all_hold` is True only when
every check was evaluated and holds.

:func:`check_batch` computes the same verdicts for every path of a batch-engine result at once
(arrays instead of objects); the tests compare it with :func:`check_run` path by path.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import (
    GOAL,
    INNER,
    OUTER,
    TERM_GOAL,
    TERM_TIMEOUT,
    TIMEOUT,
    MarkovString,
    Segment,
)

if TYPE_CHECKING:
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.scenario.model import Scenario

__all__ = ["Check", "RunVerdicts", "BatchVerdicts", "check_run", "check_batch", "CHECKS"]

CHECKS = (
    "switches_finite",
    "inner_exits",
    "dwell_positive",
    "v_decrease",
    "strictly_decreasing",
    "reached_goal",
    "collision_free",
)


@dataclass
class Check:
    """One verdict: ``holds`` (True, False, or None when not evaluated), the measured ``value``
    and the numbers behind it in ``info``."""

    holds: bool | None
    value: float | int | None = None
    info: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "holds": self.holds,
            "value": _json(self.value),
            **{k: _json(v) for k, v in self.info.items()},
        }


def _json(v):
    if isinstance(v, float | np.floating):
        v = float(v)
        return v if math.isfinite(v) else (None if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.ndarray):
        return [_json(x) for x in v.tolist()]
    if isinstance(v, list | tuple):
        return [_json(x) for x in v]
    return v


@dataclass
class RunVerdicts:
    """The per-run verdicts (see the module docstring), one :class:`Check` per name in ``CHECKS``."""

    checks: dict[str, Check]
    switches: int
    segments: int
    termination: str
    arrival_time: float
    energy: float

    def __getattr__(self, name):
        checks = self.__dict__.get("checks", {})
        if name in checks:
            return checks[name]
        raise AttributeError(name)

    @property
    def all_hold(self) -> bool:
        return all(c.holds is True for c in self.checks.values())

    @property
    def failed(self) -> list[str]:
        return [k for k, c in self.checks.items() if c.holds is False]

    @property
    def unchecked(self) -> list[str]:
        return [k for k, c in self.checks.items() if c.holds is None]

    def to_dict(self) -> dict:
        return {
            "all_hold": self.all_hold,
            "failed": self.failed,
            "unchecked": self.unchecked,
            "switches": self.switches,
            "segments": self.segments,
            "termination": self.termination,
            "arrival_time": _json(self.arrival_time),
            "energy": _json(self.energy),
            "checks": {k: c.to_dict() for k, c in self.checks.items()},
        }

    def table(self) -> str:
        lines = [f"{'check':<20} {'holds':<6} value"]
        for k, c in self.checks.items():
            h = "n/a" if c.holds is None else ("yes" if c.holds else "NO")
            v = c.value
            vs = f"{v:.6g}" if isinstance(v, float) else str(v)
            lines.append(f"{k:<20} {h:<6} {vs}")
        return "\n".join(lines)


def _value_function(V, scenario, k):
    """A vectorized x (m, n) -> V(x) (m,) from a NavigationFunction, a callable, or the scenario."""
    if V is None:
        if scenario is None:
            return None
        from srhc_drake.planning.navigation import (
            NavigationFunction,
            SphereWorld,
            navigation_for_scenario,
        )

        if k is not None and k > 0:
            V = NavigationFunction(SphereWorld.from_scenario(scenario), k)
        else:
            V = navigation_for_scenario(scenario)[0]
    f = V.value if hasattr(V, "value") else V
    return lambda x: np.asarray(f(np.atleast_2d(np.asarray(x, float))), float).reshape(-1)


def _valid_sphere_tol(sphere_tol: float) -> None:
    """Reject a ``sphere_tol`` that is not a finite non-negative number."""
    if not (math.isfinite(sphere_tol) and sphere_tol >= 0):
        raise InputError("sphere_tol", f"must be a finite non-negative number, got {sphere_tol}")


def _valid_gamma_slope(gamma_slope: float | None) -> float:
    """The slope of ``γ(r) = gamma_slope · r`` (0 when None); a finite non-negative number."""
    gamma_slope = 0.0 if gamma_slope is None else float(gamma_slope)
    if not (math.isfinite(gamma_slope) and gamma_slope >= 0):
        raise InputError("gamma_slope", f"must be a finite non-negative number, got {gamma_slope}")
    return gamma_slope


def _scenario_targets(
    scenario: Scenario | None,
    goal: npt.ArrayLike | None,
    goal_tolerance: float | None,
    gamma_slope: float | None,
) -> tuple[npt.ArrayLike | None, float | None, float | None]:
    """``goal``, ``goal_tolerance`` and ``gamma_slope``, each taken from ``scenario`` (its goal,
    goal tolerance and ``planner.gamma_slope``) where not given explicitly."""
    if scenario is not None:
        goal = scenario.goal_array if goal is None else goal
        goal_tolerance = scenario.goal_tolerance if goal_tolerance is None else goal_tolerance
        gamma_slope = scenario.planner.gamma_slope if gamma_slope is None else gamma_slope
    return goal, goal_tolerance, gamma_slope


def _stack(segs: list[Segment], attr: str) -> np.ndarray:
    """The vectors ``attr`` (``x_entry``, ``x_exit``, ``center``) of the segments as an (S, n)
    array (n = 1 for an empty string)."""
    S = len(segs)
    dim = len(segs[0].x_entry) if S else 1
    return np.array([getattr(sg, attr) for sg in segs], float).reshape(S, dim)


def _count(segs: list[Segment], kind: str) -> int:
    """The number of segments that ended through ``kind`` (INNER, OUTER, TIMEOUT, ...)."""
    return sum(1 for s in segs if s.exit == kind)


def _recovered_outer_exits(segs: list[Segment]) -> int:
    """The outer exits followed by another segment: recoveries (the planner replanned)."""
    return sum(1 for s in segs[:-1] if s.exit == OUTER)


def _check_switches_finite(segs: list[Segment]) -> Check:
    """``switches_finite``: the switches (inner exits) plus the recoveries equal the domains
    traversed (distinct (generation, index) pairs), the indices increase strictly within a
    generation, the times are finite, and the string is continuous (``t_entry``/``x_entry`` of a
    segment equal ``t_exit``/``x_exit`` of the previous one: time gap ≤ 1e-12·max(1, |t_end|),
    state gap ≤ 1e-9)."""
    # a segment that ends on its outer sphere and is followed by another one was recovered
    # (Drake, bounded law): the planner replanned and the domain indices restart; each such
    # recovery is a transition of the string and starts a new generation of indices.
    S = len(segs)
    switches = _count(segs, INNER)
    recovered = _recovered_outer_exits(segs)
    gen, keys, increasing = 0, [], True
    for j, s in enumerate(segs):
        if j and segs[j - 1].exit == OUTER:
            gen += 1
        elif j and s.domain <= segs[j - 1].domain:
            increasing = False
        keys.append((gen, s.domain))
    traversed = len(set(keys))
    Xin, Xout = _stack(segs, "x_entry"), _stack(segs, "x_exit")
    times = [v for s in segs for v in (s.t_entry, s.t_exit)]
    finite_times = all(math.isfinite(t) for t in times)
    gap_t = max((abs(b.t_entry - a.t_exit) for a, b in zip(segs, segs[1:])), default=0.0)
    gap_x = float(np.sqrt(np.max(np.sum((Xin[1:] - Xout[:-1]) ** 2, axis=1)))) if S > 1 else 0.0
    continuous = gap_t <= 1e-12 * max(1.0, abs(segs[-1].t_exit)) and gap_x <= 1e-9 if S else True
    return Check(
        holds=bool(
            S > 0
            and finite_times
            and switches + recovered == traversed
            and increasing
            and continuous
        ),
        value=switches,
        info={
            "domains_traversed": traversed,
            "recovered_outer_exits": recovered,
            "indices_increasing": increasing,
            "finite_times": finite_times,
            "continuous": bool(continuous),
            "largest_time_gap": gap_t,
            "largest_state_gap": gap_x,
        },
    )


def _check_inner_exits(segs: list[Segment], sphere_tol: float, sampled: bool) -> Check:
    """``inner_exits``: every segment ended on its inner sphere or was a recovered outer exit, no
    time-out, and the largest switch deviation (:func:`_switch_deviation`) is ≤ ``sphere_tol``."""
    S = len(segs)
    switches = _count(segs, INNER)
    recovered = _recovered_outer_exits(segs)
    outer = _count(segs, OUTER)
    timeouts = _count(segs, TIMEOUT)
    is_inner = np.array([sg.exit == INNER for sg in segs], bool)
    dev = _switch_deviation(
        _stack(segs, "x_exit"), _stack(segs, "center"), np.array([sg.eps for sg in segs]), sampled
    )
    max_dev = float(np.max(dev[is_inner])) if np.any(is_inner) else 0.0
    other = S - switches - outer - timeouts  # e.g. a collision that ended a sampled run
    # an outer exit followed by a replan (a recovery) is the receding horizon's answer to it, not a
    # failure of (7) (docs/exit_status.md, "Recoveries"); an outer exit that ends the run fails
    return Check(
        holds=bool(
            S > 0
            and outer == recovered
            and timeouts == 0
            and switches + recovered == S
            and max_dev <= sphere_tol
        ),
        value=switches,
        info={
            "outer_exits": outer,
            "recovered_outer_exits": recovered,
            "timeouts": timeouts,
            "other_exits": other,
            ("max_switch_excess" if sampled else "max_switch_deviation"): max_dev,
        },
    )


def _check_dwell_positive(segs: list[Segment]) -> Check:
    """``dwell_positive``: every dwell ``τ_i = t_i − t_{i−1}`` finite and positive; the value is
    the smallest."""
    S = len(segs)
    dwells = np.array([s.dwell for s in segs], float)
    min_dwell = float(np.min(dwells)) if S else math.nan
    ok_dwell = bool(S > 0 and np.all(np.isfinite(dwells)) and np.all(dwells > 0))
    return Check(
        holds=ok_dwell,
        value=min_dwell,
        info={"shortest_segment": int(np.argmin(dwells)) if S else None},
    )


def _generations(segs: list[Segment]) -> list[list[Segment]]:
    """The segments split into generations: a new one after each recovered outer exit."""
    chains: list[list[Segment]] = []
    cur: list[Segment] = []
    for j, sg in enumerate(segs):
        if j and segs[j - 1].exit == OUTER:
            chains.append(cur)
            cur = []
        cur.append(sg)
    chains.append(cur)
    return chains


def _check_v_decrease(
    segs: list[Segment],
    termination: str,
    Vf: Callable[[np.ndarray], np.ndarray] | Sequence[Callable[[np.ndarray], np.ndarray]] | None,
    goal: np.ndarray | None,
    gamma_slope: float,
) -> tuple[Check, Check]:
    """``v_decrease`` and ``strictly_decreasing`` (Proposition 1, (19)): over each generation's
    leading run of inner exits, the margins ``−γ(‖x_{i−1} − goal‖) − (V(x(t_i)) − V(x(t_{i−1})))``
    (``x_0`` the generation's first entry state) must be ≥ 0 and the increments ``ΔV`` < 0.
    ``Vf`` a list: one V per generation (a geodesic recovery plans a new V), in order."""
    if Vf is None or goal is None or not segs:
        return (
            Check(None, None, {"reason": "no V or goal given"}),
            Check(None, None, {"reason": "no V given"}),
        )
    margins, dvs, vals = [], [], []
    chains = _generations(segs)
    Vs: list[Any] = list(Vf) if isinstance(Vf, list | tuple) else [Vf] * len(chains)
    if len(Vs) != len(chains):
        why = {"reason": f"{len(Vs)} generation V for {len(chains)} generations"}
        return Check(None, None, dict(why)), Check(None, None, dict(why))
    for Vg, chain in zip(Vs, chains):
        inner = []
        for sg in chain:
            if sg.exit != INNER:
                break
            inner.append(sg)
        if not inner:
            continue
        states = np.array([chain[0].x_entry] + [sg.x_exit for sg in inner])
        v = Vg(states)
        wps = np.array([chain[0].x_entry] + [sg.center for sg in inner[:-1]])
        gam = gamma_slope * np.linalg.norm(wps - goal, axis=1)
        dv = np.diff(v)
        margins.append(-gam - dv)
        dvs.append(dv)
        vals.append(v.tolist())
    if margins:
        m = np.concatenate(margins)
        dv = np.concatenate(dvs)
        j = int(np.argmin(m))
        return (
            Check(
                holds=bool(np.all(m >= 0)),
                value=float(m[j]),
                info={
                    "worst_switch": j + 1,
                    "V": vals[0] if len(vals) == 1 else vals,
                    "switches_checked": int(m.size),
                },
            ),
            Check(
                holds=bool(np.all(dv < 0)),
                value=float(np.max(dv)),
                info={"largest_increment": float(np.max(dv))},
            ),
        )
    if termination == TIMEOUT:  # stuck in its first domain: a time-out, judged as one
        why = {"reason": "the run timed out before its first switch"}
        return Check(None, None, dict(why)), Check(None, None, dict(why))
    return (
        Check(False, None, {"reason": "no switch happened"}),
        Check(False, None, {"reason": "no switch happened"}),
    )


def _check_reached_goal(
    ms: MarkovString, goal: np.ndarray | None, goal_tolerance: float | None, sphere_tol: float
) -> Check:
    """``reached_goal``: termination ``goal`` and ``‖x(t_end) − goal‖ ≤ goal_tolerance +
    sphere_tol``; the value is the distance."""
    segs = ms.segments
    if segs and goal is not None and goal_tolerance is not None:
        dist = float(np.linalg.norm(segs[-1].x_exit - goal))
        holds = bool(ms.termination == GOAL and dist <= float(goal_tolerance) + sphere_tol)
        return Check(
            holds, dist, {"termination": ms.termination, "goal_tolerance": float(goal_tolerance)}
        )
    return Check(False if not segs else None, None, {"termination": ms.termination})


def _check_collision_free(ms: MarkovString, scenario: Scenario | None, sampled: bool) -> Check:
    """``collision_free``: the measured ``min_clearance`` > 0 (and no drawn collision), else the
    string's own event verdict, else the bound ``min_i (clearance(x_i) − r_i)`` (module
    docstring); ``source`` says which was used."""
    segs = ms.segments
    measured = float(ms.min_clearance)
    events = getattr(ms, "collision_free", None)
    bound, bound_kind = math.nan, None
    if scenario is not None and segs:
        C = _stack(segs, "center")
        rmax = np.array([s.r_max for s in segs], float)
        use_R = ~np.isfinite(rmax)
        r = np.where(use_R, [s.R for s in segs], rmax)
        bound = float(np.min(scenario.clearance(C) - r))
        bound_kind = "R_i" if np.any(use_R) else "r_max"
    if sampled and bound_kind == "R_i":
        bound, bound_kind = math.nan, None  # a sampled path may leave B(x_i, R_i)
    collision_holds: bool | None
    value: float | None
    if math.isfinite(measured):
        # a collision the simulator drew between grid points (events False) overrides
        collision_holds, value, source = measured > 0 and events is not False, measured, "measured"
    elif events is not None:
        collision_holds, value, source = bool(events), None, "events"
    elif math.isfinite(bound):
        value, source = bound, f"bound ({bound_kind})"
        outer = _count(segs, OUTER)
        collision_holds = (bound >= 0 and outer == 0) if bound_kind == "R_i" else bound > 0
    else:
        collision_holds, value, source = None, None, "none"
    return Check(
        None if collision_holds is None else bool(collision_holds),
        value,
        {"source": source, "measured": measured, "bound": bound},
    )


def check_run(
    markov_string: MarkovString | dict,
    *,
    scenario: Scenario | None = None,
    V: NavigationFunction
    | Callable[[np.ndarray], np.ndarray]
    | Sequence[Callable[[np.ndarray], np.ndarray]]
    | None = None,
    k: float | None = None,
    gamma_slope: float | None = None,
    goal: npt.ArrayLike | None = None,
    goal_tolerance: float | None = None,
    sphere_tol: float = 1e-6,
    sampled: bool = False,
) -> RunVerdicts:
    """The verdicts of one run (module docstring) from its Markov string (or its ``to_dict()``).

    ``scenario`` supplies the goal, goal tolerance, γ slope (``planner.gamma_slope``), the obstacles
    for the clearance bound and, when ``V`` is not given, the navigation function (exponent ``k``,
    default the scenario's automatic choice). ``V`` is a ``NavigationFunction`` or a callable
    ``(m, n) -> (m,)``. Explicit ``goal``/``goal_tolerance``/``gamma_slope`` override the scenario;
    without a goal, the last segment's centre and ε are used. ``sphere_tol`` is the accuracy to
    which a simulator puts switch states on their sphere (the Drake diagram: 1e-6); ``sampled``:
    the run of a sampled-data controller (switch states in the closed ε-balls, no ``R_i``
    clearance fallback).
    """
    ms = MarkovString.from_dict(markov_string) if isinstance(markov_string, dict) else markov_string
    if not isinstance(ms, MarkovString):
        raise InputError("markov_string", "must be a MarkovString or its dict form")
    _valid_sphere_tol(sphere_tol)
    segs = ms.segments
    goal, goal_tolerance, gamma_slope = _scenario_targets(
        scenario, goal, goal_tolerance, gamma_slope
    )
    if goal is None and segs:
        goal = segs[-1].center
    if goal_tolerance is None and segs:
        goal_tolerance = segs[-1].eps
    goal_arr = None if goal is None else np.asarray(goal, float)
    slope = _valid_gamma_slope(gamma_slope)

    checks: dict[str, Check] = {
        "switches_finite": _check_switches_finite(segs),
        "inner_exits": _check_inner_exits(segs, sphere_tol, sampled),
        "dwell_positive": _check_dwell_positive(segs),
    }
    if isinstance(V, list | tuple):  # one V per generation (the geodesic recoveries' own)
        Vf: Any = [_value_function(v, scenario, k) for v in V]
    else:
        Vf = _value_function(V, scenario, k)
    checks["v_decrease"], checks["strictly_decreasing"] = _check_v_decrease(
        segs, ms.termination, Vf, goal_arr, slope
    )
    checks["reached_goal"] = _check_reached_goal(ms, goal_arr, goal_tolerance, sphere_tol)
    checks["collision_free"] = _check_collision_free(ms, scenario, sampled)
    return RunVerdicts(
        checks=checks,
        switches=_count(segs, INNER),
        segments=len(segs),
        termination=ms.termination,
        arrival_time=ms.arrival_time,
        energy=ms.energy,
    )


def _switch_deviation(X: np.ndarray, C: np.ndarray, E: np.ndarray, sampled: bool) -> np.ndarray:
    """Per switch: ``| ‖x − x_i‖ − ε_i |`` (on the sphere N_i), or for a sampled run the excess
    ``‖x − x_i‖ − ε_i`` over the closed ball (≤ 0 inside). X, C: (..., n); E: (...)."""
    r = np.sqrt(np.sum((X - C) ** 2, axis=-1))
    return r - E if sampled else np.abs(r - E)


# ------------------------------------------------------------------ vectorized over a batch
@dataclass
class BatchVerdicts:
    """The verdicts of :func:`check_run` for every path of a batch-engine result, as arrays.

    ``holds[name]`` is an int8 array over the paths: 1 holds, 0 fails, −1 not evaluated (the
    ``None`` of :class:`Check`); ``all_hold`` a bool array; ``values[name]`` the value of each
    check (float arrays, NaN where :func:`check_run` gives None).
    """

    holds: dict[str, np.ndarray]
    values: dict[str, np.ndarray]

    @property
    def all_hold(self) -> np.ndarray:
        return np.all(np.stack([h == 1 for h in self.holds.values()]), axis=0)

    def counts(self) -> dict:
        return {
            c: {
                "holds": int(np.sum(h == 1)),
                "fails": int(np.sum(h == 0)),
                "unchecked": int(np.sum(h == -1)),
            }
            for c, h in self.holds.items()
        }

    def failed(self, i: int) -> list[str]:
        return [c for c, h in self.holds.items() if h[i] == 0]


def _tri(ok: np.ndarray, evaluated: np.ndarray | None = None) -> np.ndarray:
    """A verdict array over the paths: 1 where ``ok``, 0 elsewhere, −1 where not ``evaluated``."""
    h = np.where(ok, 1, 0).astype(np.int8)
    return h if evaluated is None else np.where(evaluated, h, -1).astype(np.int8)


@dataclass(frozen=True)
class _Segments:
    """The per-segment arrays of a batch result that the checks share, (P, S) or (P, S, n).

    ``valid``: segment index < ``n_segments``; ``has``: the path has a segment; ``last``: the
    index of its last segment (0 for none); ``C``, ``E``, ``Rd``: centre, ε and R of each
    segment's domain; ``ex``: its exit code (−1 past the end); ``inner``: a valid inner exit;
    ``switches``, ``outer``: per path, the inner and outer exits.
    """

    P: int
    Smax: int
    nseg: np.ndarray
    valid: np.ndarray
    has: np.ndarray
    last: np.ndarray
    rows: np.ndarray
    dom: np.ndarray
    C: np.ndarray
    E: np.ndarray
    Rd: np.ndarray
    ex: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    X0: np.ndarray
    X1: np.ndarray
    inner: np.ndarray
    switches: np.ndarray
    outer: np.ndarray

    @classmethod
    def of(cls, result: Any) -> _Segments:
        """The arrays of ``result`` (a :class:`srhc_drake.engine.api.BatchResult`)."""
        P, Smax = result.seg_domain.shape
        nseg = result.n_segments.astype(np.int64)
        valid = result.valid()
        dom = np.where(valid, result.seg_domain, 0)
        ex = np.where(valid, result.seg_exit, -1)
        inner = valid & (ex == 0)
        return cls(
            P=P,
            Smax=Smax,
            nseg=nseg,
            valid=valid,
            has=nseg > 0,
            last=np.maximum(nseg - 1, 0),
            rows=np.arange(P),
            dom=dom,
            C=result.centers[dom],
            E=result.eps[dom],
            Rd=result.R[dom],
            ex=ex,
            t0=result.seg_t_entry,
            t1=result.seg_t_exit,
            X0=result.seg_x_entry,
            X1=result.seg_x_exit,
            inner=inner,
            switches=inner.sum(axis=1),
            outer=np.sum(valid & (ex == 1), axis=1),
        )


def _batch_switches_finite(result: Any, a: _Segments) -> tuple[np.ndarray, np.ndarray]:
    """``switches_finite`` per path: switches = segments (the indices increase strictly, so all
    are distinct), the indices increasing, the times finite, the string continuous (time gap ≤
    1e-12·max(1, |t_end|), state gap ≤ 1e-9); the value is the number of switches."""
    d_next = np.diff(result.seg_domain, axis=1)
    pair = a.valid[:, 1:]
    increasing = np.all(~pair | (d_next > 0), axis=1)
    traversed = a.nseg  # indices increase strictly: all distinct
    t0, t1, X0, X1 = a.t0, a.t1, a.X0, a.X1
    with np.errstate(invalid="ignore"):
        fin = np.all(~a.valid | (np.isfinite(t0) & np.isfinite(t1)), axis=1)
        gap_t = np.max(np.where(pair, np.abs(t0[:, 1:] - t1[:, :-1]), 0.0), axis=1, initial=0.0)
        gap_x = np.max(
            np.where(pair, np.sqrt(np.sum((X0[:, 1:] - X1[:, :-1]) ** 2, axis=2)), 0.0),
            axis=1,
            initial=0.0,
        )
    t_last = np.abs(t1[a.rows, a.last])
    continuous = (gap_t <= 1e-12 * np.maximum(1.0, t_last)) & (gap_x <= 1e-9)
    ok = a.has & fin & (a.switches == traversed) & increasing & continuous
    return _tri(ok), a.switches.astype(float)


def _batch_inner_exits(a: _Segments, sphere_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """``inner_exits`` per path: every segment an inner exit (no outer exit, no time-out) with
    the largest ``| ‖x − x_i‖ − ε_i |`` ≤ ``sphere_tol``; the value is the number of switches."""
    touts = np.sum(a.valid & (a.ex == 2), axis=1)
    dev = _switch_deviation(a.X1, a.C, a.E, False)
    max_dev = np.max(np.where(a.inner, dev, 0.0), axis=1, initial=0.0)
    ok = a.has & (a.outer == 0) & (touts == 0) & (a.switches == a.nseg) & (max_dev <= sphere_tol)
    return _tri(ok), a.switches.astype(float)


def _batch_dwell_positive(a: _Segments) -> tuple[np.ndarray, np.ndarray]:
    """``dwell_positive`` per path: every dwell ``t_i − t_{i−1}`` finite and positive; the value
    is the smallest (NaN for a path without segments)."""
    with np.errstate(invalid="ignore"):
        dw = a.t1 - a.t0
        ok_dw = np.all(~a.valid | (np.isfinite(dw) & (dw > 0)), axis=1)
    value = np.where(a.has, np.min(np.where(a.valid, dw, np.inf), axis=1), np.nan)
    return _tri(a.has & ok_dw), value


def _batch_v_decrease(
    result: Any,
    a: _Segments,
    Vf: Callable[[np.ndarray], np.ndarray] | None,
    G: np.ndarray,
    gamma_slope: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``v_decrease`` and ``strictly_decreasing`` per path over the leading run of inner exits:
    holds and value (the smallest margin ``−γ − ΔV``; the largest ``ΔV``) of each."""
    P = a.P
    if Vf is None or not np.any(a.has):
        nan = np.full(P, np.nan)
        return np.full(P, -1, np.int8), nan, np.full(P, -1, np.int8), nan
    lead = np.cumprod(a.inner, axis=1).astype(bool)  # inner exits before the first other exit
    nlead = lead.sum(axis=1)
    v0 = Vf(a.X0[:, 0])  # (P,)
    vx = np.full((P, a.Smax), np.nan)
    vx[lead] = Vf(a.X1[lead])
    Vt = np.concatenate([v0[:, None], vx], axis=1)  # V(x(t_0)), V(x(t_1)), ...
    W = np.concatenate([a.X0[:, :1], a.C[:, :-1]], axis=1)  # x_0 (start), x_1, ... waypoints
    gam = gamma_slope * np.sqrt(np.sum((W - G[:, None, :]) ** 2, axis=2))
    dv = np.diff(Vt, axis=1)
    m = -gam - dv
    with np.errstate(invalid="ignore"):
        worst = np.min(np.where(lead, m, np.inf), axis=1)
        big = np.max(np.where(lead, dv, -np.inf), axis=1)
    any_sw = nlead > 0
    # a run that timed out before its first switch is a time-out, not a failure of (19)
    judged = a.has & (any_sw | (result.termination != TERM_TIMEOUT))
    return (
        _tri(any_sw & (worst >= 0), judged),
        np.where(any_sw, worst, np.nan),
        _tri(any_sw & (big < 0), judged),
        np.where(any_sw, big, np.nan),
    )


def _batch_reached_goal(
    result: Any, a: _Segments, G: np.ndarray, tol: np.ndarray, sphere_tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """``reached_goal`` per path: termination goal and ``‖x(t_end) − goal‖ ≤ tol + sphere_tol``;
    the value is the distance."""
    dist = np.sqrt(np.sum((a.X1[a.rows, a.last] - G) ** 2, axis=1))
    ok = a.has & (result.termination == TERM_GOAL) & (dist <= tol + sphere_tol)
    return _tri(ok), np.where(a.has, dist, np.nan)


def _batch_collision_free(
    result: Any, a: _Segments, scenario: Scenario | None
) -> tuple[np.ndarray, np.ndarray]:
    """``collision_free`` per path: the measured ``min_clearance`` > 0, else the bound
    ``min_i (clearance(x_i) − r_i)`` (> 0; ≥ 0 and no outer exit with the ``R_i`` fallback),
    and no collision drawn (``result.collided``); the value is the number used."""
    measured = np.asarray(result.min_clearance, float)
    bound = np.full(a.P, np.nan)
    use_R_any = np.zeros(a.P, bool)
    if scenario is not None:
        cc = scenario.clearance(result.centers)[a.dom]  # (P, S)
        rmax = result.seg_r_max
        use_R = a.valid & ~np.isfinite(rmax)
        r = np.where(use_R, a.Rd, rmax)
        bound = np.where(a.has, np.min(np.where(a.valid, cc - r, np.inf), axis=1), np.nan)
        use_R_any = np.any(use_R, axis=1)
    m_ok = np.isfinite(measured)
    b_ok = np.isfinite(bound)
    with np.errstate(invalid="ignore"):
        b_hold = np.where(use_R_any, (bound >= 0) & (a.outer == 0), bound > 0)
        h = np.where(m_ok, measured > 0, b_hold)
    collided = getattr(result, "collided", None)  # the World path's drawn collisions
    if collided is not None:
        h = h & ~collided
    return _tri(h, m_ok | b_ok), np.where(m_ok, measured, np.where(b_ok, bound, np.nan))


def check_batch(
    result: Any,
    *,
    scenario: Scenario | None = None,
    V: NavigationFunction | Callable[[np.ndarray], np.ndarray] | None = None,
    k: float | None = None,
    gamma_slope: float | None = None,
    goal: npt.ArrayLike | None = None,
    goal_tolerance: float | None = None,
    sphere_tol: float = 1e-6,
) -> BatchVerdicts:
    """:func:`check_run` for every path of a :class:`srhc_drake.engine.api.BatchResult`, vectorized.

    The same checks with the same numbers as ``check_run(result.markov_string(i), ...)`` for each
    path ``i`` (tests/test_runs.py compares the two path by path). The batch engine has no
    recovery (an outer exit ends the path), so every path is one generation of domain indices.
    """
    _valid_sphere_tol(sphere_tol)
    a = _Segments.of(result)
    goal, goal_tolerance, gamma_slope = _scenario_targets(
        scenario, goal, goal_tolerance, gamma_slope
    )
    G = (
        np.broadcast_to(np.asarray(goal, float), (a.P, a.C.shape[2]))
        if goal is not None
        else a.C[a.rows, a.last]
    )
    tol = np.full(a.P, float(goal_tolerance)) if goal_tolerance is not None else a.E[a.rows, a.last]
    slope = _valid_gamma_slope(gamma_slope)
    holds, values = {}, {}
    holds["switches_finite"], values["switches_finite"] = _batch_switches_finite(result, a)
    holds["inner_exits"], values["inner_exits"] = _batch_inner_exits(a, sphere_tol)
    holds["dwell_positive"], values["dwell_positive"] = _batch_dwell_positive(a)
    Vf = _value_function(V, scenario, k)
    (
        holds["v_decrease"],
        values["v_decrease"],
        holds["strictly_decreasing"],
        values["strictly_decreasing"],
    ) = _batch_v_decrease(result, a, Vf, G, slope)
    holds["reached_goal"], values["reached_goal"] = _batch_reached_goal(
        result, a, G, tol, sphere_tol
    )
    holds["collision_free"], values["collision_free"] = _batch_collision_free(result, a, scenario)
    return BatchVerdicts(holds={c: holds[c] for c in CHECKS}, values={c: values[c] for c in CHECKS})
