"""The :class:`Plan`: a complete plan of a scenario, the one type a plan has at every seam.

Waypoints ``x_0 = start, x_1, …, x_N = goal`` with one annulus domain ``D_i = {ε_i < ‖x − x_i‖ <
R_i}`` per later waypoint (paper Section V; ``Plan.domains[i − 1]`` is ``D_i``), the navigation
function ``V = φ`` they were placed on (its ``k`` and ``beta_scale``), and the evidence of how it was
made. It is built by :meth:`srhc_drake.planning.receding_horizon.RecedingHorizon.plan` (the full plan
is :func:`srhc_drake.planning.plan_selection.plan_scenario`), read from ``srhc plan --json`` by
:meth:`Plan.from_json_dict` and certified by :func:`srhc_drake.planning.certificate.certify_plan`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain
from srhc_drake.planning.navigation import NavigationFunction, SphereWorld

if TYPE_CHECKING:
    from srhc_drake.planning.certificate import PlanReport
    from srhc_drake.scenario.model import Scenario

__all__ = ["Plan"]


@dataclass
class Plan:
    """A complete plan: waypoints (``waypoints[0]`` = start), one domain per later waypoint.

    ``navigation`` is the evidence of the choice of k
    (:func:`srhc_drake.planning.plan_selection.select_navigation`); ``V = φ`` uses ``k`` and the
    normalization ``beta_scale`` of β (:mod:`srhc_drake.planning.navigation`). ``plan_seconds`` is the wall
    time of :func:`srhc_drake.planning.plan_selection.plan_scenario` (with the choice of k, which is cached
    per geometry, when ``k_cached`` is False); ``replan_seconds_median`` the median time of one
    receding-horizon step (placing one waypoint, extending the path as needed).

    ``method`` is ``"navigation"`` (V = φ, the navigation function with ``k``) or ``"geodesic"``
    (:mod:`srhc_drake.planning.geodesic`: ``k = 0``, ``navigation`` holds the grid's evidence
    and ``value`` the :class:`~srhc_drake.planning.geodesic.GeodesicValue` V that the
    certificate proves (19) for; a plan read from a file rebuilds it from the scenario with
    the stored resolution and path clearance, :meth:`value_function`).

    ``provenance`` says where the plan comes from: the digest that
    :func:`srhc_drake.planning.plan_selection.plan_scenario` records of what it planned from and
    what it produced (:func:`srhc_drake.planning.plan_selection.planning_digest`), or ``""`` for any
    other plan (a hand-built one, a window of a run). A study recognises the scenario's own plan by
    it (:func:`srhc_drake.planning.plan_selection.is_scenario_plan`) without planning again.
    """

    scenario_name: str
    start: np.ndarray
    goal: np.ndarray
    goal_tolerance: float
    waypoints: np.ndarray
    domains: list[Domain]
    reference_path: np.ndarray
    k: float
    navigation: dict
    gamma_slope: float
    workspace: dict
    obstacles: list[dict]
    seed: int
    beta_scale: float = 1.0
    plan_seconds: float = float("nan")
    replan_seconds_median: float = float("nan")
    k_cached: bool = False
    stats: dict = field(default_factory=dict)
    provenance: str = ""
    nav: NavigationFunction | None = field(default=None, repr=False, compare=False)
    method: str = "navigation"
    value: object = field(default=None, repr=False, compare=False)

    @property
    def n(self) -> int:
        return int(self.start.size)

    def value_function(self, scenario: Scenario | None = None) -> Any:
        """The V of this plan: φ (:meth:`navigation_function`) or, for a geodesic plan, its
        :class:`~srhc_drake.planning.geodesic.GeodesicValue` (rebuilt from ``scenario`` with the
        plan's resolution and path clearance when the plan was read from a file)."""
        if self.method != "geodesic":
            return self.navigation_function()
        if self.value is None:
            if scenario is None:
                raise InputError("scenario", "a geodesic plan's V is rebuilt from its scenario")
            from srhc_drake.planning.geodesic import field_for_scenario

            fld, _ = field_for_scenario(
                scenario,
                h=self.navigation.get("resolution"),
                rho=self.navigation.get("path_clearance"),
            )
            self.value = fld.value
        return self.value

    def navigation_function(self) -> NavigationFunction:
        """The ``V = φ`` of this plan."""
        if self.nav is None:
            world = SphereWorld(
                self.goal,
                np.asarray(self.workspace["center"]),
                self.workspace["radius"],
                np.array([o["center"] for o in self.obstacles]).reshape(-1, self.n),
                np.array([o["radius"] for o in self.obstacles]),
            )
            self.nav = NavigationFunction(world, self.k, beta_scale=self.beta_scale)
        return self.nav

    def certificate(self, scenario: Scenario) -> PlanReport:
        """The certificate of this plan for ``scenario``
        (:func:`srhc_drake.planning.certificate.certify_plan`, a ``PlanReport``)."""
        from srhc_drake.planning.certificate import certify_plan

        return certify_plan(scenario, self)

    def conditions(self, scenario: Scenario) -> dict:
        """``{cond: {"holds", "margin", "worst_waypoint", ...}}`` for (5), (14), (15), (16), (19),
        the spacing and the segments: :meth:`certificate` as a dict."""
        return self.certificate(scenario).to_dict()

    @classmethod
    def from_json_dict(cls, doc: dict) -> Plan:
        """Rebuild a plan from :meth:`to_json_dict` output (e.g. ``srhc plan --json``)."""
        nan = float("nan")
        return cls(
            scenario_name=doc.get("scenario", ""),
            start=np.asarray(doc["start"], float),
            goal=np.asarray(doc["goal"], float),
            goal_tolerance=float(doc["goal_tolerance"]),
            waypoints=np.asarray(doc["waypoints"], float),
            domains=[Domain.from_dict(d) for d in doc["domains"]],
            reference_path=np.asarray(doc.get("reference_path", []), float),
            k=float(doc["k"]),
            navigation=doc.get("navigation", {}),
            gamma_slope=float(doc["gamma_slope"]),
            workspace=doc["workspace"],
            obstacles=doc["obstacles"],
            seed=int(doc.get("seed", 0)),
            beta_scale=float(doc.get("beta_scale", 1.0)),
            plan_seconds=doc.get("plan_seconds") or nan,
            replan_seconds_median=doc.get("replan_seconds_median") or nan,
            k_cached=bool(doc.get("k_cached", False)),
            stats=doc.get("stats", {}),
            provenance=str(doc.get("provenance", "")),
            method=str(doc.get("method", "navigation")),
        )

    def to_json_dict(
        self, scenario: Scenario | None = None, *, conditions: dict | None = None
    ) -> dict:
        """The ``srhc plan --json`` document, with the ``conditions`` given or certified for
        ``scenario`` (:meth:`conditions`)."""
        if conditions is None:
            if scenario is None:
                raise InputError("conditions", "give the conditions or the scenario to certify")
            conditions = self.conditions(scenario)

        def num(x):
            x = float(x)
            return x if np.isfinite(x) else None

        return {
            "scenario": self.scenario_name,
            "n": self.n,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "goal_tolerance": self.goal_tolerance,
            "workspace": self.workspace,
            "obstacles": self.obstacles,
            "waypoints": self.waypoints.tolist(),
            "domains": [d.to_dict() for d in self.domains],
            "k": self.k,
            "beta_scale": self.beta_scale,
            "gamma_slope": self.gamma_slope,
            "conditions": conditions,
            "plan_seconds": num(self.plan_seconds),
            "replan_seconds_median": num(self.replan_seconds_median),
            "k_cached": self.k_cached,
            "navigation": self.navigation,
            "reference_path": self.reference_path.tolist(),
            "seed": self.seed,
            "stats": self.stats,
            "provenance": self.provenance,
        } | ({"method": self.method} if self.method != "navigation" else {})
