"""The context of a Monte Carlo study: what every chunk of runs needs, built once by
:func:`srhc_drake.analysis.studies.montecarlo.prepare_study` and read by the chunks
(:func:`~srhc_drake.analysis.studies.montecarlo.compute_chunk`) and their assembly
(:mod:`srhc_drake.analysis.studies.assembly`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from srhc_drake.planning.geodesic import GeodesicValue
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.scenario import Scenario

__all__ = ["StudyContext"]


@dataclass
class StudyContext:
    """Everything a chunk of a study needs: the validated arguments of :func:`run_study`, the plan's
    domains, the numerical tables (``numerical``) and the navigation function of the verdicts.

    A chunk of runs ``[first, first + count)`` is a pure function of (context, first, count)
    (:func:`compute_chunk`); the context pickles without its caches (the Drake diagram, the
    navigation function, which a worker process rebuilds from the plan), so that it can be sent to
    other processes (:mod:`srhc_drake.analysis.studies.durable`)."""

    scenario: Scenario
    #: a :class:`~srhc_drake.planning.plan.Plan`, a sensing plan or any object with ``domains``
    plan: object
    domains: list
    variant: str
    M: float | None
    engine: str
    seed: int
    runs: int
    verdicts: bool
    fan: int
    engine_options: dict
    tables: list | None = None
    nav: NavigationFunction | GeodesicValue | None = None
    cache: dict = field(default_factory=dict, repr=False)

    def __getstate__(self) -> dict[str, Any]:
        from srhc_drake.planning.plan import Plan

        d = dict(self.__dict__)
        d["cache"] = {}
        plan = d["plan"]
        if isinstance(plan, Plan):
            d["plan"] = dataclasses.replace(plan, nav=None)
            d["nav"] = None
        return d

    def navigation(self) -> NavigationFunction | GeodesicValue | None:
        """The plan's V for the verdicts' check of (19), built once: its navigation function, or
        for a geodesic plan (a world scenario) its geodesic cost-to-go
        (:meth:`~srhc_drake.planning.plan.Plan.value_function`); None without verdicts or for a
        plan that has none."""
        from srhc_drake.planning.plan import Plan

        if self.nav is None and self.verdicts and isinstance(self.plan, Plan):
            self.nav = self.plan.value_function(self.scenario)
        return self.nav
