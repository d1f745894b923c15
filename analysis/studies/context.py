"""The context of a Monte Carlo study: what every chunk of runs needs, built once by
:func:`srhc_drake.analysis.studies.montecarlo.prepare_study` and read by the chunks
(:func:`~srhc_drake.analysis.studies.montecarlo.compute_chunk`) and their assembly
(:mod:`srhc_drake.analysis.studies.assembly`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

__all__ = ["StudyContext"]


@dataclass
class StudyContext:
    """Everything a chunk of a study needs: the validated arguments of :func:`run_study`, the plan's
    domains, the numerical tables (``numerical``) and the navigation function of the verdicts.

    A chunk of runs ``[first, first + count)`` is a pure function of (context, first, count)
    (:func:`compute_chunk`); the context pickles without its caches (the Drake diagram, the
    navigation function, which a worker process rebuilds from the plan), so that it can be sent to
    other processes (:mod:`srhc_drake.analysis.studies.durable`)."""

    scenario: object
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
    nav: object = None
    cache: dict = field(default_factory=dict, repr=False)

    def __getstate__(self):
        d = dict(self.__dict__)
        d["cache"] = {}
        plan = d["plan"]
        if dataclasses.is_dataclass(plan) and hasattr(plan, "navigation_function"):
            d["plan"] = dataclasses.replace(plan, nav=None)
            d["nav"] = None
        return d

    def navigation(self):
        if self.nav is None and self.verdicts and hasattr(self.plan, "navigation_function"):
            self.nav = self.plan.navigation_function()
        return self.nav
