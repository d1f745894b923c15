"""The result of ``srhc sensing``: :func:`sensing_certification` runs the study of a scene with
sensing — :func:`srhc_drake.analysis.studies.sensing.sensing_study` in continuous time, or
:func:`srhc_drake.analysis.studies.sensing_rate.sampled_sensing_study` at the scene's
``controller.rate_hz`` — and returns a :class:`SensingStudyResult`, judged by the one rule of
:mod:`srhc_drake.analysis.studies.verdict` on the sensing plan's runs (the batch and the Drake
runs; the full-knowledge plan beside them is a reference): its certificate holds, and no run
collides or times out; in continuous time no run leaves through an outer sphere (at a rate an
outer crossing is a recovery, and the design must be live: its a-priori time-out bound at most
the target, docs/sampled_data.md §8)."""

from __future__ import annotations

from dataclasses import dataclass

from srhc_drake.analysis.studies.verdict import StudyResult, Verdict, judge, not_live

__all__ = ["SensingStudyResult", "sensing_certification"]


def _count(x) -> int:
    return int(x["count"] if isinstance(x, dict) else x)


@dataclass
class SensingStudyResult(StudyResult):
    """A sensing study (``doc``: the study's document)."""

    sampled: bool = False

    @property
    def verdict(self) -> Verdict:
        d = self.doc
        sp = d["sensing_plan"]
        if not sp.get("reached_goal", True):  # a goal walled off, a livelock: nothing ran
            return Verdict((f"the sensing plan does not reach the goal: {sp.get('stop')}",))
        v = Verdict(() if sp["certified"] else ("the sensing plan's certificate fails",))
        if d["sensing_batch"] is None:
            return v + Verdict(("no batch runs",))
        for key, label in (("sensing_batch", "sensing plan, batch"), ("drake", "Drake")):
            b = d.get(key)
            if b is None:
                continue
            v += judge(
                label,
                runs=int(b["runs"]),
                collisions=_count(b["collisions"]),
                timeouts=_count(b.get("timeouts", 0)),
                outer_exits=_count(b.get("outer_exits", 0)),
                outer_exits_fail=not self.sampled
                and not (key == "drake" and d.get("drake_outer_exits_are_recoveries", False)),
            )
        if self.sampled:  # at a rate: the design must be live (docs/sampled_data.md §8)
            v += not_live("sampled design", d.get("design") or {})
        return v

    def to_json(self) -> dict:
        return super().to_json()


def sensing_certification(
    scenario, *, runs: int, drake_runs: int = 0, seed: int = 0, vehicle=None,
    controller: str = "exact",
):  # fmt: skip
    """The study of ``srhc sensing`` (module docstring) and its printed report; ``vehicle`` (a
    user's plant factory) flies the Drake runs of the continuous-time study under ``controller``
    (:func:`srhc_drake.analysis.studies.sensing.sensing_study`)."""
    if scenario.controller.rate_hz > 0:
        from srhc_drake.analysis.studies.sensing_rate import (
            format_sampled_study,
            sampled_sensing_study,
        )

        out = sampled_sensing_study(scenario, runs=runs, drake_runs=drake_runs, seed=seed)
        return SensingStudyResult(doc=out, lines=[format_sampled_study(out)], sampled=True)
    from srhc_drake.analysis.studies.sensing import format_study, sensing_study

    out = sensing_study(
        scenario, runs=runs, drake_runs=drake_runs, seed=seed, vehicle=vehicle,
        controller=controller,
    )  # fmt: skip
    return SensingStudyResult(doc=out, lines=[format_study(out)], sampled=False)
