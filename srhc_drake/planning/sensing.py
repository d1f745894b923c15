"""Unknown obstacles revealed by sensing, and the receding horizon that replans on what is known.

Sensing model (scenario field ``sensing: {radius: ρ}``; docs/sensing.md has the proofs)
-----------------------------------------------------------------------------------------
The robot knows the workspace and the goal. It senses every obstacle that has a point within ρ of
where it is. At the start ``x_0`` it senses ``B(x_0, ρ)``. At a switch it is somewhere on the
reached ε-sphere ``N_i = ∂B(x_i, ε_i)``; whichever point that is, its ball ``B(x, ρ)`` contains
``B(x_i, ρ − ε_i)``, so the planner uses that ball (the part every switch point senses). The
*sensed balls* are ``S_0 = B(x_0, ρ)`` and ``S_i = B(x_i, ρ − ε_i)`` for the ε-balls reached; an
obstacle ``B̄(q_j, ρ_j)`` is *known* once it meets a sensed ball ``B(p, r)``, i.e.
``‖q_j − p‖ − ρ_j < r`` (``≤`` is used, which knows slightly more).

Sensed domain rule
------------------
A domain ``D_i = {ε_i < ‖x − x_i‖ < R_i}`` is placed only with

    R_i ≤ min( c_K(x_i), max_S (r_S − ‖x_i − p_S‖) ) − clearance_margin,

where ``c_K`` is the clearance (14) in the known world (known obstacles and the workspace
boundary) and the max runs over the sensed balls ``S = B(p_S, r_S)`` so far
(:meth:`Sensing.reach`). Then ``B(x_i, R_i) ⊂ S`` for one sensed ball, every obstacle that meets
``S`` is known, and the known ones are kept out by ``c_K``: the domain meets no obstacle, known or
not (docs/sensing.md, Proposition 1). Knowledge only grows, so a domain stays obstacle-free after
later sensing: domains already handed out never need to change.

Replanning (:class:`SensingRecedingHorizon`)
--------------------------------------------
At the start and at every switch the robot senses. If no new obstacle became known the current
plan is extended (the new sensed ball lets further waypoints get domains). If one did, the
navigation function ``V`` is rebuilt on the known obstacles and a fresh reference path and
domains are planned from the reached ε-ball ``N_i`` (its centre ``x_i`` is the new start and
``ε_i`` its ball: the first new domain satisfies (15)–(16) with respect to ``N_i`` and (19) with
the new ``V``), a new *generation*. The exponent k of the previous generation is tried first
(reuse between replans), then :func:`srhc_drake.planning.navigation.k_start` of the known world and the
ladder. A window may end before ``horizon`` domains when the sensed region ends; a switch with no
domain ahead plans afresh. Because the planner's input at a switch is the reached ε-ball (not the
exact point on it), the sequence of domains is the same for every run of the exact law (which
never leaves through an outer sphere): :func:`plan_with_sensing` computes it by replaying the
switches, and the batch engine can run it as a fixed sequence.

What is guaranteed: every domain ever used is obstacle-free (collision-freedom with probability
one for the unbounded law, as with full knowledge), each generation satisfies (5), (14)–(16)
and (19) with its own ``V``, and the switch between generations satisfies (15)–(16). What is
not: ``V`` changes at a generation change, so the decrease (19) does not chain across
generations and a world can make the planner replan forever (livelock) or find no plan
(``PlanningError``); :func:`plan_with_sensing` stops after ``max_switches`` and says so.

At a control rate (``pad``)
---------------------------
The sampled-data design (:func:`srhc_drake.sampled.design.design_for_rate`) needs every recovery
ball ``B̄(x_i, R_i + w)`` to keep its buffer δ from every obstacle and δ_W from ∂W. With
``pad = (δ + w, δ_W + w)`` the planner plans in the known world with every obstacle grown by
``δ + w`` and the workspace shrunk by ``δ_W + w``, and the rule becomes

    R_i ≤ min( c_K^pad(x_i), max_S (r_S − ‖x_i − p_S‖) − (δ + w) ) − clearance_margin,

so that ``B(x_i, R_i + w + δ)`` lies in one sensed ball (docs/sensing.md, Proposition 2). The
switch sample lies anywhere in the closed ε-ball; the sensed ball ``B(x_i, ρ − ε_i)`` is inside
what every point of that ball senses, so the sequence of domains is again the same for every run
(a recovery keeps its domain: the design's rule).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import boundary_gaps
from srhc_drake.planning import navigation as _nv
from srhc_drake.planning.domains import (
    Domain,
    condition_margins,
    conditions_summary,
    default_sphere_samples,
)
from srhc_drake.planning.navigation import NavigationFunction, SphereWorld, beta_scale_for
from srhc_drake.planning.receding_horizon import RecedingHorizon

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "Sensing",
    "SensingRecedingHorizon",
    "SensingPlan",
    "plan_with_sensing",
    "padded_world",
    "refuse_sensing",
]


def refuse_sensing(scenario: Scenario, what: str) -> None:
    """Raise ``InputError`` naming ``sensing.radius`` when ``scenario`` has sensing: ``what`` (a
    command or mode) plans with every obstacle known, which would silently ignore it."""
    if float(scenario.sensing.radius) > 0:
        raise InputError(
            "sensing.radius",
            f"{what} plans with every obstacle known; for a scene with sensing use "
            "`srhc sensing` (studies), `srhc run` or `srhc plan` (in continuous time, or at a "
            "control rate with an input bound)",
        )


def padded_world(world: SphereWorld, obstacle_pad: float, workspace_pad: float) -> SphereWorld:
    """``world`` with every obstacle radius grown by ``obstacle_pad`` and the workspace radius
    shrunk by ``workspace_pad`` (same obstacles in the same order, not validated: grown balls
    may overlap or leave the workspace): the planning world of a sampled-data design with
    sensing (module docstring, "At a control rate")."""
    return SphereWorld(
        goal=world.goal,
        workspace_center=world.workspace_center,
        workspace_radius=world.workspace_radius - float(workspace_pad),
        obstacle_centers=world.obstacle_centers,
        obstacle_radii=world.obstacle_radii + float(obstacle_pad),
        reference=world.reference,
    )


class Sensing:
    """What is known of a sphere world: the sensed balls and the obstacles that meet them.

    ``truth``: the whole :class:`SphereWorld` (every obstacle); ``radius``: ρ.
    """

    def __init__(self, truth: SphereWorld, radius: float, plan_world: SphereWorld | None = None):
        if not (np.isfinite(radius) and radius > 0):
            raise InputError("sensing.radius", f"must be positive, got {radius}")
        self.truth = truth
        #: the world the planner plans in (the same obstacles, in the same order, possibly
        #: inflated and with a shrunk workspace: the sampled-data design's buffers)
        self.plan_world = truth if plan_world is None else plan_world
        self.radius = float(radius)
        self.reset()

    def reset(self) -> None:
        n = self.truth.n
        self.centers = np.zeros((0, n))  # sensed balls B(centers[b], radii[b])
        self.radii = np.zeros(0)
        self.known = np.zeros(self.truth.obstacle_radii.size, bool)
        self.version = 0

    def sense(self, p: npt.ArrayLike, eps: float = 0.0) -> np.ndarray:
        """Add the sensed ball ``B(p, ρ − eps)`` (``eps``: the radius of the reached ε-ball centred
        at ``p``; 0 at a point). Returns the indices of the obstacles that became known."""
        p = np.asarray(p, float).reshape(self.truth.n)
        r = self.radius - float(eps)
        if not r > 0:
            return np.zeros(0, int)
        self.centers = np.vstack([self.centers, p[None, :]])
        self.radii = np.append(self.radii, r)
        self.version += 1
        w = self.truth
        d = np.linalg.norm(w.obstacle_centers - p, axis=1) - w.obstacle_radii
        new = (d <= r) & ~self.known
        self.known |= new
        return np.nonzero(new)[0]

    def reach(self, X: npt.ArrayLike) -> np.ndarray:
        """``max_b (r_b − ‖x − p_b‖)`` over the sensed balls: the largest R with ``B(x, R)`` inside
        one of them (−inf before any sensing)."""
        X = np.asarray(X, float)
        shape = X.shape[:-1]
        Y = X.reshape(-1, self.truth.n)
        if self.radii.size == 0:
            return np.full(shape, -np.inf)
        d = np.linalg.norm(Y[:, None, :] - self.centers[None, :, :], axis=2)
        return np.max(self.radii[None, :] - d, axis=1).reshape(shape)

    def known_world(self, reference: np.ndarray | None = None) -> SphereWorld:
        """The sphere world of the known obstacles (same goal and workspace) as the planner sees
        it (``plan_world``: the obstacles known in the real world, with the planning radii)."""
        w = self.plan_world
        return SphereWorld(
            goal=w.goal,
            workspace_center=w.workspace_center,
            workspace_radius=w.workspace_radius,
            obstacle_centers=w.obstacle_centers[self.known],
            obstacle_radii=w.obstacle_radii[self.known],
            reference=w.reference if reference is None else reference,
        )


@dataclass
class Generation:
    """One plan of the sensing receding horizon: made at ``start`` (ball radius ``eps0``) with
    the obstacles known then (indices into the scenario's obstacles) and exponent ``k``."""

    index: int
    start: np.ndarray
    eps0: float
    known: np.ndarray
    k: float
    beta_scale: float
    trials: list = field(default_factory=list)
    nav: NavigationFunction | None = field(default=None, repr=False)
    path: object = field(default=None, repr=False)  # its PathPlanner (the reference path)


class SensingRecedingHorizon(RecedingHorizon):
    """:class:`srhc_drake.planning.receding_horizon.RecedingHorizon` with sensing (module docstring).

    ``radius``: ρ (default ``scenario.sensing.radius``, which must then be positive). Same
    interface: ``start(x0)``, ``replan(x, index)``, ``recover(x)`` return windows of domains;
    ``generation`` and ``first_index`` say which plan the indices refer to. ``replans`` counts
    the plans after the first (one per switch, one per recovery: the count of
    :class:`srhc_drake.planning.plan_sources.Horizon`), ``new_obstacle_replans`` those that found a new obstacle,
    ``replan_seconds`` the wall time of each replan.
    """

    #: domains a new generation places before the robot moves on (the rest of the window follows
    #: at the next switches, when more is sensed): keeps the wait at a switch short
    fresh_ahead = 1

    def __init__(
        self,
        scenario: Scenario,
        *,
        radius: float | None = None,
        pad: tuple[float, float] = (0.0, 0.0),
        **options: Any,
    ):
        rho = float(scenario.sensing.radius if radius is None else radius)
        truth = SphereWorld.from_scenario(scenario)
        po, pw = (float(p) for p in pad)
        if not all(np.isfinite(p) and p >= 0 for p in (po, pw)):
            raise InputError("pad", f"must be two finite non-negative numbers, got {pad}")
        if pw >= truth.workspace_radius:
            raise InputError("pad", f"the workspace pad {pw:g} leaves no workspace")
        #: (obstacle pad, workspace pad): the sampled-data design's buffer + shell (module doc)
        self.pad = (po, pw)
        plan_world = padded_world(truth, po, pw) if po or pw else None
        self.sensing = Sensing(truth, rho, plan_world)
        placeholder = NavigationFunction(self.sensing.known_world(), 1.0, beta_scale=1.0)
        super().__init__(scenario, nav=placeholder, nav_evidence={}, **options)
        self.partial_windows = True
        # no lookahead: beyond the window the sensed region usually ends (and handed-out domains
        # are frozen anyway)
        self.lookahead = 0
        self.generations: list[Generation] = []
        self.replans = 0
        self.new_obstacle_replans = 0
        self.replan_seconds: list[float] = []
        self.fresh_seconds: list[float] = []  # the replans that made a new generation
        self.new_obstacle_seconds: list[float] = []  # ... because a new obstacle was sensed

    @property
    def knowledge_version(self) -> int:
        return self.sensing.version

    def domain_clearance(self, X: npt.ArrayLike) -> np.ndarray:
        """``min(c_K(x), reach(x) − pad)``: the sensed domain rule (module docstring); ``c_K`` in
        the known world with the planning radii, ``pad`` the obstacle pad (0 in continuous time;
        the buffer + shell of a sampled-data design, so that the recovery ball and its buffer lie
        in a sensed ball too)."""
        return np.minimum(self.nav.world.clearance(X), self.sensing.reach(X) - self.pad[0])

    # -- planning -----------------------------------------------------------------------------
    def _exponents(self, world: SphereWorld, start: np.ndarray) -> Iterator[int]:
        """The previous generation's k first (reuse), then k_start of the known world and the
        ladder up and down (computed only if needed)."""
        prev = int(round(self.generations[-1].k)) if self.generations else None
        if prev is not None:
            yield prev
        s = self.settings
        clearance = self.path_options.get("path_clearance")
        if clearance is None:
            clearance = s.clearance_margin + 0.25 * s.spacing
        k0, _ = _nv.k_start(world, start, clearance)
        order = (
            [k0]
            + [k for k in _nv.K_LADDER if k > k0]
            + [k for k in reversed(_nv.K_LADDER) if k < k0]
        )
        yield from (k for k in order if k != prev)

    def _fresh(self, start: np.ndarray, eps0: float) -> list[Domain]:
        """A new generation from the ball ``B(start, eps0)`` on the known obstacles."""
        start = np.asarray(start, float).reshape(self.sensing.truth.n)
        world = self.sensing.known_world(reference=start)
        trials = []
        error = None
        for k in self._exponents(world, start):
            c = beta_scale_for(world, k, start)
            self.nav = NavigationFunction(world, k, beta_scale=c)
            try:
                self._new(start, eps0)
                window = self._window(0, self.fresh_ahead)
            except PlanningError as exc:
                error = exc
                trials.append({"k": k, "result": str(exc)})
                continue
            trials.append({"k": k, "result": "window placed", "domains": len(window)})
            self.generations.append(
                Generation(
                    len(self.generations),
                    start,
                    float(eps0),
                    np.nonzero(self.sensing.known)[0],
                    float(k),
                    c,
                    trials,
                    self.nav,
                    self.builder.path,
                )
            )
            return window
        known = int(self.sensing.known.sum())
        raise PlanningError(
            f"no domain can be placed from {np.round(start, 3).tolist()} (ball ε = {eps0:.3g}) "
            f"with the {known} obstacles known and sensing radius {self.sensing.radius:g}, for any "
            f"k in {[t['k'] for t in trials]}; last: {error}",
            waypoint=getattr(error, "waypoint", None),
            condition=getattr(error, "condition", None),
        )

    # -- API ------------------------------------------------------------------------------------
    def start(self, x0: npt.ArrayLike | None = None) -> list[Domain]:
        """Sense at ``x0`` (default: the scenario's start) and plan the first window."""
        x0 = self.scenario.start_array if x0 is None else np.asarray(x0, float)
        self.sensing.reset()
        self.generations = []
        self.replans = self.new_obstacle_replans = 0
        self.replan_seconds = []
        self.fresh_seconds = []
        self.new_obstacle_seconds = []
        self.generation = 0
        self.sensing.sense(x0, 0.0)
        return self._fresh(x0, 0.0)

    def replan(self, x: npt.ArrayLike, index: int | None) -> list[Domain]:
        """The robot reached ``N_index`` at ``x``: sense, then extend the plan or plan afresh."""
        if self._b is None:
            raise PlanningError("replan before start", condition="path")
        x = np.asarray(x, float).reshape(self.sensing.truth.n)
        if index is None or not (0 <= index < len(self._b.domains)):
            return self.recover(x)
        dom = self._b.domains[index]
        if np.linalg.norm(x - dom.center) > dom.eps + self.inclusion_margin:
            return self.recover(x)
        if self._b.reached_goal and index == len(self._b.domains) - 1:
            return []
        t0 = time.perf_counter()
        self.replans += 1
        new = self.sensing.sense(dom.center, dom.eps)
        try:
            if new.size:
                raise PlanningError("new obstacles", condition="sensing")
            window = self._window(index + 1)
        except PlanningError:
            self.new_obstacle_replans += bool(new.size)
            self.generation += 1
            window = self._fresh(dom.center, dom.eps)
            self.fresh_seconds.append(time.perf_counter() - t0)
            if new.size:
                self.new_obstacle_seconds.append(time.perf_counter() - t0)
        self.replan_seconds.append(time.perf_counter() - t0)
        return window

    def recover(self, x: npt.ArrayLike) -> list[Domain]:
        """From an arbitrary free state (e.g. after an outer exit): sense there, plan afresh."""
        x = np.asarray(x, float).reshape(self.sensing.truth.n)
        self.replans += 1
        self.generation += 1
        new = self.sensing.sense(x, 0.0)
        self.new_obstacle_replans += bool(new.size)
        return self._fresh(x, 0.0)

    def finish(self) -> None:
        raise PlanningError(
            "a sensing plan cannot be completed to the goal in advance", condition="sensing"
        )


@dataclass
class SensingPlan:
    """The domains a run of the exact law goes through with sensing (:func:`plan_with_sensing`).

    ``domains[i]`` is used after ``domains[i−1]`` (``waypoints[0]`` the start); ``generation[i]``
    indexes ``generations`` (the plan, hence the ``V``, that placed ``domains[i]``); ``known_after``
    the number of known obstacles once ``domains[i]`` is handed out; ``reached_goal`` whether the
    last domain is the goal domain; ``stop`` why the replay stopped otherwise.
    """

    scenario_name: str
    start: np.ndarray
    goal: np.ndarray
    goal_tolerance: float
    radius: float
    domains: list[Domain]
    generation: np.ndarray
    generations: list[Generation]
    known_after: np.ndarray
    truth: SphereWorld
    gamma_slope: float
    replans: int
    new_obstacle_replans: int
    replan_seconds: list[float]
    fresh_seconds: list[float]
    new_obstacle_seconds: list[float]
    sensed_centers: np.ndarray
    sensed_radii: np.ndarray
    reached_goal: bool
    stop: str = ""
    #: the obstacle pad of the sensed rule and the workspace pad of the planning world (a
    #: sampled-data design's δ + w and δ_W + w; 0 in continuous time)
    pad: float = 0.0
    pad_workspace: float = 0.0

    @property
    def n(self) -> int:
        return int(self.start.size)

    @property
    def waypoints(self) -> np.ndarray:
        return np.vstack([self.start[None, :], [d.center for d in self.domains]])

    def margins(self, m: int | None = None) -> dict:
        """Per-domain margins: (5), (15), (16) and the segments for consecutive domains; (14)
        against **every** obstacle (known or not); (19) with the ``V`` of the generation that
        placed the domain; ``sensed`` the containment ``reach − R − pad`` in the balls sensed
        before the domain was used (≥ 0 by the sensed domain rule)."""
        if m is None:
            m = 4 * default_sphere_samples(self.truth.n)
        W = self.waypoints
        N = len(self.domains)
        C = np.array([d.center for d in self.domains]).reshape(N, -1)
        R = np.array([d.R for d in self.domains])
        E = np.array([d.eps for d in self.domains])
        Eprev = np.concatenate([[0.0], E[:-1]])
        dist = np.linalg.norm(C - W[:N], axis=1)
        m15 = np.minimum(R - dist - Eprev, dist - Eprev - E)
        m14 = self.truth.clearance(C) - R
        m19 = np.empty(N)
        for g in np.unique(self.generation):
            sel = np.nonzero(self.generation == g)[0]
            nav = self.generations[g].nav
            assert nav is not None  # every generation is made with its V (start)
            # one pair at a time: the previous ball may belong to another plan
            for i in sel.tolist():
                mg = condition_margins(
                    nav, W[i : i + 1], [self.domains[i]], self.gamma_slope, m=m, eps0=Eprev[i]
                )
                m19[i] = mg["(19)"][0]
        sensed = np.empty(N)
        for i in range(N):
            nb = min(i + 1, self.sensed_radii.size)  # balls S_0 .. S_i sensed before D_{i+1}
            d = np.linalg.norm(C[i] - self.sensed_centers[:nb], axis=1)
            sensed[i] = np.max(self.sensed_radii[:nb] - d) - R[i] - self.pad
        seg = self.truth.segment_clearance(W[:N], C)
        out = {
            "(5)": np.minimum(m14, m15),
            "(14)": m14,
            "(15)": m15,
            "(16)": m15.copy(),
            "(19)": m19,
            "segments": seg,
            "sensed": sensed,
        }
        if self.pad or self.pad_workspace:  # a sampled-data design: the pads (docs/sensing.md)
            out["buffers"] = self.buffer_margins()
        return out

    def buffer_margins(self) -> np.ndarray:
        """Per domain, ``min(gap_O(x_i) − R_i − pad, gap_W(x_i) − R_i − pad_workspace)`` with
        ``gap_O`` the distance from the centre to the nearest obstacle of the **whole** world
        (known or not) and ``gap_W`` to ∂W: ≥ 0 when every recovery ball ``B̄(x_i, R_i + w)``
        keeps δ from every obstacle and δ_W from ∂W (Proposition 2 of docs/sensing.md)."""
        C = np.array([d.center for d in self.domains]).reshape(len(self.domains), -1)
        R = np.array([d.R for d in self.domains])
        w = self.truth
        go, gw = boundary_gaps(
            C, w.obstacle_centers, w.obstacle_radii, w.workspace_center, w.workspace_radius
        )
        return np.minimum(gw - R - self.pad_workspace, go - R - self.pad)

    def conditions(self, m: int | None = None) -> dict:
        """``{cond: {"holds", "margin"}}`` (see :meth:`margins`)."""
        return conditions_summary(self.margins(m))

    def to_json_dict(self) -> dict:
        return {
            "scenario": self.scenario_name,
            "sensing_radius": self.radius,
            "pad": [self.pad, self.pad_workspace],
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "domains": [d.to_dict() for d in self.domains],
            "generation": self.generation.tolist(),
            "known_after": self.known_after.tolist(),
            "generations": [
                {
                    "start": g.start.tolist(),
                    "eps0": g.eps0,
                    "known": g.known.tolist(),
                    "k": g.k,
                    "beta_scale": g.beta_scale,
                    "trials": g.trials,
                }
                for g in self.generations
            ],
            "replans": self.replans,
            "new_obstacle_replans": self.new_obstacle_replans,
            "replan_ms_median": float(np.median(self.replan_seconds) * 1e3)
            if self.replan_seconds
            else None,
            "reached_goal": self.reached_goal,
            "stop": self.stop,
            "conditions": self.conditions(),
        }


def _on_sphere(d: Domain) -> np.ndarray:
    e = np.zeros(d.center.size)
    e[0] = 1.0
    return d.center + d.eps * e


def plan_with_sensing(
    scenario: Scenario,
    *,
    radius: float | None = None,
    max_switches: int | None = None,
    **options: Any,
) -> SensingPlan:
    """Replay the switches of a run of the exact law with sensing: the domains it goes through.

    ``pad=(obstacle pad, workspace pad)`` (an option of :class:`SensingRecedingHorizon`) plans
    in the known world with inflated obstacles and a shrunk workspace and keeps every ball
    ``B(x_i, R_i + obstacle pad)`` inside a sensed ball: the sampled-data design with sensing
    (:func:`srhc_drake.sampled.design.design_for_rate`; docs/sensing.md, "At a control rate").

    Each switch is made at a point of the reached ε-sphere (which point does not matter: the
    planner senses with the reached ball, module docstring). Raises ``PlanningError`` when a
    replan finds no domain; stops after ``max_switches`` switches (default ``50 ·`` the workspace
    diameter over the spacing) and says so in ``stop`` (possible livelock).
    """
    rh = SensingRecedingHorizon(scenario, radius=radius, **options)
    if max_switches is None:
        max_switches = int(50 * 2 * scenario.workspace.radius / scenario.planner.spacing)
    window = rh.start()
    domains, gens, known = [window[0]], [rh.generation], [int(rh.sensing.known.sum())]
    stop = ""
    goal = scenario.goal_array
    tol = float(scenario.goal_tolerance)

    def is_goal(d):
        return d.eps == tol and np.array_equal(d.center, goal)

    while not is_goal(domains[-1]):
        if len(domains) > max_switches:
            stop = f"stopped after {max_switches} switches without reaching the goal (livelock?)"
            break
        d = domains[-1]
        window = rh.replan(_on_sphere(d), rh.first_index)
        if not window:
            stop = "the planner returned no domain"
            break
        domains.append(window[0])
        gens.append(rh.generation)
        known.append(int(rh.sensing.known.sum()))
    # each change of rh.generation in the sequence is one successful _fresh: rh.generations[j]
    starts = [0]
    for i in range(1, len(gens)):
        if gens[i] != gens[i - 1]:
            starts.append(i)
    g_of = np.zeros(len(domains), int)
    for j, s0 in enumerate(starts):
        g_of[s0:] = j
    return SensingPlan(
        scenario_name=str(scenario.name),
        start=scenario.start_array.copy(),
        goal=goal.copy(),
        goal_tolerance=tol,
        radius=rh.sensing.radius,
        domains=domains,
        generation=g_of,
        generations=rh.generations,
        known_after=np.array(known),
        truth=rh.sensing.truth,
        gamma_slope=float(scenario.planner.gamma_slope),
        replans=rh.replans,
        new_obstacle_replans=rh.new_obstacle_replans,
        replan_seconds=list(rh.replan_seconds),
        fresh_seconds=list(rh.fresh_seconds),
        new_obstacle_seconds=list(rh.new_obstacle_seconds),
        sensed_centers=rh.sensing.centers.copy(),
        sensed_radii=rh.sensing.radii.copy(),
        reached_goal=is_goal(domains[-1]),
        stop=stop,
        pad=rh.pad[0],
        pad_workspace=rh.pad[1],
    )
