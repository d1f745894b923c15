"""The receding horizon: a window of domains planned ahead of the robot, replanned at switches.

Paper Section IV. :class:`RecedingHorizon` keeps ``horizon`` waypoints planned ahead of the robot. ``start(x0)``
plans the first window; ``replan(x, index)`` is called when the robot reaches ``N_index`` (0-based
into the current domain list) and returns the next window ``domains[index+1 : index+1+horizon]``,
after extending the reference path with the randomized planner just far enough to place the
waypoints of the new window (plus two of lookahead, so that the backtracking of
:mod:`srhc_drake.planning.domains` never changes a domain already handed out). Already planned waypoints stay: conditions (5)–(19) only couple
consecutive domains, so the tail of a valid window remains valid, and the nominal flow therefore
reproduces :func:`srhc_drake.planning.plan_selection.plan_scenario` exactly (same seed, same computations in
the same order).
If ``x`` is not on (or within ``inclusion_margin`` of) ``N_index`` — e.g. after an exit through an
outer sphere with the bounded controller — ``replan`` calls ``recover(x)``, which plans a fresh path
and all domains from ``x`` to the goal (new random stream ``(seed, generation)``) and restarts the
domain indices at 0 (``first_index`` and ``generation`` tell the caller). ``replan`` at the goal
domain returns an empty window.

The choice of k for a plan (:func:`srhc_drake.planning.plan_selection.select_navigation`) and the full plan
of a scenario (:func:`srhc_drake.planning.plan_selection.plan_scenario`) are in
:mod:`srhc_drake.planning.plan_selection` (the search itself in :mod:`srhc_drake.planning.k_selection`).
The waypoints and domains themselves are placed by
:class:`srhc_drake.planning.domains.WaypointBuilder` (its rules are in
:mod:`srhc_drake.planning.domains`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import Domain
from srhc_drake.planning.certificate import goal_radius_needed
from srhc_drake.planning.domains import WaypointBuilder
from srhc_drake.planning.k_selection import select_navigation
from srhc_drake.planning.navigation import NavigationFunction, beta_scale_for
from srhc_drake.planning.plan import Plan

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario

__all__ = ["RecedingHorizon", "k_ladder"]


class RecedingHorizon:
    """Receding-horizon waypoint/domain planner (paper Section IV; see module docstring).

    Parameters
    ----------
    scenario: a :class:`srhc_drake.scenario.model.Scenario` planned by the navigation function
        (a world scenario, whose obstacles are not balls, is refused with InputError:
        :class:`~srhc_drake.planning.geodesic_horizon.GeodesicRecedingHorizon` plans those).
    seed: seed of the randomized planner (default ``scenario.seed``).
    nav: a navigation function to use (default: from the scenario, k chosen automatically).
    eps_fraction: ``f`` in ``ε_i = min(eps_max, f d_i, f R_i)``.
    v_margin: extra margin required in (19) (in units of V).
    sphere_samples: directions used to bound V on the ε-spheres.
    k_rule: rule of :func:`srhc_drake.planning.plan_selection.select_navigation` when ``nav`` is not
        given.
    path_options: keyword arguments of :class:`srhc_drake.planning.planner.PathPlanner`.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        seed: int | None = None,
        nav: NavigationFunction | None = None,
        nav_evidence: dict | None = None,
        eps_fraction: float = 0.25,
        v_margin: float = 1e-5,
        sphere_samples: int | None = None,
        k_rule: str | None = None,
        **path_options: Any,
    ):
        from srhc_drake.planning.geodesic_horizon import NAVIGATION_IN_WORLD
        from srhc_drake.scenario.world_settings import has_world

        if has_world(scenario):  # its balls are none of its obstacles: domains through walls
            raise InputError("planner.method", NAVIGATION_IN_WORLD)
        self.scenario = scenario
        self.settings = scenario.planner
        self.seed = int(scenario.seed if seed is None else seed)
        if nav is None:
            nav, nav_evidence = select_navigation(
                scenario,
                horizon=RecedingHorizon,
                seed=self.seed,
                eps_fraction=eps_fraction,
                v_margin=v_margin,
                sphere_samples=sphere_samples,
                k_rule=k_rule,
                **path_options,
            )
        self.nav = nav
        self.nav_evidence = nav_evidence or {}
        # what start() restores: a recovery may move self.nav up the k ladder during a run
        self._nav_at_start = (self.nav, self.nav_evidence)
        self.horizon = int(self.settings.horizon)
        self.goal_tolerance = float(scenario.goal_tolerance)
        self.drift_matrix = np.asarray(scenario.drift_matrix(), float)
        self.drift_offset = np.asarray(scenario.drift_offset(), float)
        if not 0 < eps_fraction < 0.5:
            raise InputError("eps_fraction", f"must be in (0, 0.5), got {eps_fraction}")
        self.eps_fraction = float(eps_fraction)
        #: m of (15)/(16) (``planner.inclusion_margin``) and the tolerance of the test of ``replan``
        self.inclusion_margin = float(self.settings.inclusion_margin)
        self.v_margin = float(v_margin)
        self.sphere_samples = sphere_samples
        self.path_options = path_options
        self.generation = 0
        self.first_index = 0
        self._b: WaypointBuilder | None = None
        #: a window may end before ``horizon`` domains when no further domain can be placed yet
        #: (sensing: the known region ends); the error that stopped it is kept here
        self.partial_windows = False
        self.window_stop: str = ""

    # -- state --------------------------------------------------------------------------------
    @property
    def builder(self) -> WaypointBuilder:
        """The waypoint builder of the current generation; PlanningError before :meth:`start`."""
        if self._b is None:
            raise PlanningError("no plan yet: start (or recover) first", condition="path")
        return self._b

    @property
    def domains(self) -> list[Domain]:
        """All domains planned so far in the current generation."""
        return list(self._b.domains) if self._b else []

    @property
    def waypoints(self) -> np.ndarray:
        return np.array(self._b.waypoints) if self._b else np.zeros((0, self.nav.world.n))

    @property
    def complete(self) -> bool:
        """True once the goal domain is planned."""
        return bool(self._b and self._b.reached_goal)

    def _ensure(self, count: int) -> None:
        b = self.builder
        while len(b.domains) < count and b.place_next():
            pass

    @property
    def knowledge_version(self) -> int:
        """Changes whenever :meth:`domain_clearance` may change (sensing); 0 for a known world."""
        return 0

    #: domains placed beyond each window (so that backtracking never changes a handed-out one)
    lookahead = 2

    def domain_clearance(self, X: npt.ArrayLike) -> np.ndarray:
        """Largest radius of a ball around ``X`` free of every obstacle: the clearance ``c(x)`` of
        condition (14) in the known world (a sensing planner also bounds it by the sensed region,
        :mod:`srhc_drake.planning.sensing`)."""
        return self.nav.world.clearance(X)

    def _window(self, first: int, count: int | None = None) -> list[Domain]:
        """``domains[first : first + horizon]``, placing up to ``count`` (default ``horizon``)
        plus :attr:`lookahead` domains from ``first`` on first."""
        self.window_stop = ""
        count = self.horizon if count is None else int(count)
        try:
            self._ensure(first + count + self.lookahead)
        except PlanningError as exc:
            if not self.partial_windows or len(self.builder.domains) <= first:
                raise
            self.window_stop = str(exc)
        b = self.builder
        b.frozen = max(b.frozen, min(first + self.horizon, len(b.domains)))
        self.first_index = first
        return list(b.domains[first : first + self.horizon])

    def _new(self, x0: npt.ArrayLike, eps0: float = 0.0) -> None:
        x0 = np.asarray(x0, float).reshape(self.nav.world.n)
        if self.nav.world.clearance(x0) <= 0:
            raise PlanningError(
                f"cannot plan from {np.round(x0, 4).tolist()}: not in the free space",
                waypoint=0,
                condition="(14)",
            )
        self._check_goal_domain(x0)
        rng = np.random.default_rng([self.seed, self.generation])
        self._b = WaypointBuilder(self, x0, rng, eps0)

    def _check_goal_domain(self, x0: np.ndarray) -> None:
        """The goal domain needs ``R_N ≥ d_N + ε_{N−1} > goal_tolerance`` ((15)); fail early."""
        world = self.nav.world
        if np.linalg.norm(x0 - world.goal) <= self.goal_tolerance:
            return
        s = self.settings
        R_goal = min(s.R_max, float(world.clearance(world.goal)) - s.clearance_margin)
        if R_goal < goal_radius_needed(self.goal_tolerance, self.inclusion_margin):
            raise PlanningError(
                f"the goal domain cannot contain the previous ε-ball: the goal's clearance allows "
                f"R ≤ {R_goal:.4g}, but (15) needs R > goal_tolerance = {self.goal_tolerance:g} "
                f"(+ 2 × inclusion margin {self.inclusion_margin:g})",
                waypoint=None,
                condition="(15)",
            )

    # -- API ----------------------------------------------------------------------------------
    def start(self, x0: npt.ArrayLike | None = None) -> list[Domain]:
        """Plan the first window from ``x0`` (default: the scenario's start); returns it.

        A new run: the navigation function and its evidence are those given at construction again
        (a :meth:`recover` of the previous run may have changed them), so a reused planner plans
        as a fresh one."""
        self.nav, self.nav_evidence = self._nav_at_start
        self.generation = 0
        self._new(self.scenario.start_array if x0 is None else x0)
        return self._window(0)

    def replan(self, x: npt.ArrayLike, index: int | None) -> list[Domain]:
        """The robot reached ``N_index`` at ``x``: return ``domains[index+1 : index+1+horizon]``.

        With ``index=None``, or when ``x`` is not within ``inclusion_margin`` of ``N_index``, a
        fresh plan is made from ``x`` (:meth:`recover`).
        """
        if self._b is None:
            raise PlanningError("replan before start", condition="path")
        x = np.asarray(x, float).reshape(self.nav.world.n)
        if index is None or not (0 <= index < len(self._b.domains)):
            return self.recover(x)
        dom = self._b.domains[index]
        if np.linalg.norm(x - dom.center) > dom.eps + self.inclusion_margin:
            return self.recover(x)
        return self._window(index + 1)

    def recover(self, x: npt.ArrayLike) -> list[Domain]:
        """Plan a fresh path and domains from an arbitrary free state ``x``; indices restart at 0.

        The new plan is completed to the goal at once (a recovery is rare, and a complete plan
        means later replans cannot fail). It first uses the current ``V``; if that admits no plan
        from ``x``, the next exponents of :func:`k_ladder` with β normalized at ``x`` are tried
        (``self.nav`` then changes; the evidence records it under ``"recoveries"``).
        """
        self.generation += 1
        x = np.asarray(x, float).reshape(self.nav.world.n)
        world = self.nav.world
        candidates = [self.nav] + [
            NavigationFunction(world, k, beta_scale=beta_scale_for(world, k, x))
            for k in k_ladder(int(np.ceil(self.nav.k)))[1:]
        ]
        error = None
        for nav in candidates:
            old = self.nav
            self.nav = nav
            try:
                self._new(x)
                self.finish()
            except PlanningError as exc:
                error = exc
                self.nav = old
                continue
            if nav is not old:
                rec = {"generation": self.generation, "k": nav.k, "beta_scale": nav.beta_scale}
                self.nav_evidence = {
                    **self.nav_evidence,
                    "recoveries": [*self.nav_evidence.get("recoveries", []), rec],
                }
            return self._window(0)
        assert error is not None  # candidates is never empty
        raise error

    def finish(self) -> None:
        """Plan the remaining waypoints up to the goal."""
        while self.builder.place_next():
            pass

    def plan(self, *, plan_seconds: float = float("nan"), k_cached: bool = False) -> Plan:
        """The current plan as a :class:`Plan` (the reference path computed so far)."""
        b = self.builder
        sc = self.scenario
        times = b.place_seconds
        return Plan(
            scenario_name=str(getattr(sc, "name", "")),
            start=np.asarray(b.x0, float),
            goal=self.nav.world.goal.copy(),
            goal_tolerance=self.goal_tolerance,
            waypoints=np.array(b.waypoints),
            domains=list(b.domains),
            reference_path=b.path.points.copy(),
            k=self.nav.k,
            navigation=self.nav_evidence,
            gamma_slope=float(self.settings.gamma_slope),
            workspace={
                "center": self.nav.world.workspace_center.tolist(),
                "radius": self.nav.world.workspace_radius,
            },
            obstacles=[
                {"center": c.tolist(), "radius": float(r)}
                for c, r in zip(self.nav.world.obstacle_centers, self.nav.world.obstacle_radii)
            ],
            seed=self.seed,
            beta_scale=self.nav.beta_scale,
            plan_seconds=plan_seconds,
            replan_seconds_median=float(np.median(times)) if times else float("nan"),
            k_cached=k_cached,
            stats={
                "path_iterations": b.path.iterations,
                "gradient_fallbacks": b.path.fallbacks,
                "path_length": b.path.arc_length,
                "generation": self.generation,
            },
            nav=self.nav,
        )


def k_ladder(k0: int, k_max: int = 100) -> list[int]:
    """``k0, ⌈1.5 k0⌉, …`` up to ``k_max``: the exponents tried by :meth:`RecedingHorizon.recover`."""
    out = [int(k0)]
    while out[-1] < k_max:
        out.append(min(k_max, int(np.ceil(1.5 * out[-1]))))
    return out
