"""One verdict rule for every study, and the base of the study result types.

A study **fails** (:attr:`Verdict.exit_status` 1, ``srhc_drake.core.errors.STATUS_CERTIFICATION_FAILED``)
when, in the runs it judges (the subject of the study: every controller variant, the vehicle, the
design at a rate, the sensing plan — not a reference such as the naive sampled law or the point
robot beside a vehicle):

* any run collides (a path that left the free space, a vehicle's body that touched an obstacle);
* any run fails a per-run verdict (``srhc_drake.planning.verdicts.check_run``), where verdicts
  were checked;
* more runs time out, or end without reaching the goal, than the study allows (none, unless a
  study says otherwise: :func:`judge`'s ``timeouts_allowed``);
* outer exits, where the study counts them as failures (the continuous-time unbounded laws,
  whose plan (7) promises inner exits; the bounded law, a sampled-data design and a vehicle with
  recoveries count them as recoveries, not failures);
* its certificate (the plan's conditions, a design's (19s)) fails;
* a sampled-data design is not live: its a-priori bound on P(time-out) is above the target
  (:func:`not_live`, docs/sampled_data.md §8), whatever the runs measured.

Otherwise it holds (exit status 0). The reasons are kept (:attr:`Verdict.reasons`), one short
phrase each, and printed on the study's last line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from srhc_drake.core.errors import STATUS_CERTIFICATION_FAILED, STATUS_OK

__all__ = ["Report", "StudyResult", "Verdict", "judge", "not_live"]


@dataclass(frozen=True)
class Verdict:
    """The verdict of a study: the reasons it failed (empty: it holds)."""

    reasons: tuple[str, ...] = ()

    @property
    def holds(self) -> bool:
        return not self.reasons

    @property
    def exit_status(self) -> int:
        return STATUS_OK if self.holds else STATUS_CERTIFICATION_FAILED

    def __add__(self, other: Verdict) -> Verdict:
        return Verdict(self.reasons + other.reasons)

    def line(self) -> str:
        """One line: ``verdict: holds`` or ``verdict: FAILS (reason; reason)``."""
        return (
            "verdict: holds" if self.holds else "verdict: FAILS (" + "; ".join(self.reasons) + ")"
        )

    def to_json(self) -> dict:
        return {"holds": self.holds, "reasons": list(self.reasons), "exit_status": self.exit_status}


def judge(
    label: str,
    *,
    runs: int,
    collisions: int = 0,
    verdict_failures: int | None = None,
    timeouts: int = 0,
    timeouts_allowed: int = 0,
    short_of_goal: int = 0,
    outer_exits: int = 0,
    outer_exits_fail: bool = False,
    certificate: bool | None = None,
) -> Verdict:
    """The verdict of the runs ``label`` of a study under the rule of the module docstring.
    ``verdict_failures``: runs whose per-run verdicts do not all hold (None: not checked);
    ``timeouts``: runs that timed out; ``short_of_goal``: other runs that ended neither at the
    goal nor by a collision (lost control, a failed recovery)."""
    why = []
    if certificate is False:
        why.append(f"{label}: the certificate fails")
    if collisions:
        why.append(f"{label}: {collisions} of {runs} runs collided")
    if timeouts > timeouts_allowed:
        allowed = f" (allowed {timeouts_allowed})" if timeouts_allowed else ""
        why.append(f"{label}: {timeouts} of {runs} runs timed out{allowed}")
    if short_of_goal > 0:
        why.append(f"{label}: {short_of_goal} of {runs} runs ended short of the goal")
    if outer_exits_fail and outer_exits:
        why.append(f"{label}: {outer_exits} of {runs} runs left through an outer sphere")
    if verdict_failures:
        why.append(f"{label}: per-run verdicts fail in {verdict_failures} of {runs} runs")
    return Verdict(tuple(why))


def not_live(label: str, design: dict) -> Verdict:
    """A design that cannot prove its progress is never certified (docs/sampled_data.md §8): a
    reason when the a-priori time-out bound of ``design`` (a sampled design's ``to_dict()``,
    ``unconditional.timeout``) is above its liveness target, whatever the runs measured; none
    without that bound."""
    un = design.get("unconditional") or {}
    if not un or un.get("live", True):
        return Verdict()
    return Verdict(
        (
            f"{label}: not live (P(time-out) ≤ {un['timeout']:.3g}, above the target "
            f"{un['liveness_target']:g}): not certified",
        )
    )


@dataclass
class StudyResult:
    """The base of a study's result: :meth:`to_json` (the JSON document), :meth:`text` (what the
    command line prints), :attr:`verdict` and :attr:`exit_status` (the rule above)."""

    doc: dict
    lines: list[str] = field(default_factory=list)

    @property
    def verdict(self) -> Verdict:  # pragma: no cover - every study defines its own
        raise NotImplementedError

    @property
    def exit_status(self) -> int:
        return self.verdict.exit_status

    def to_json(self) -> dict:
        """The JSON document of the study, with its ``verdict``."""
        return {**self.doc, "verdict": self.verdict.to_json()}

    def text(self) -> str:
        """The printed report: the study's lines and the verdict's line."""
        return "\n".join([*self.lines, self.verdict.line()])


@dataclass
class Report:
    """The base of a command's result whose JSON document and printed lines are its own, as docs/
    name them (``srhc plan``, ``run``, ``verify``, ``baselines``, ``tradeoff``, ``bench``): no
    ``verdict`` key or line is added. ``reasons``: why it fails (empty: it holds, exit status 0;
    else 1, ``srhc_drake.core.errors.STATUS_CERTIFICATION_FAILED``)."""

    doc: dict
    lines: list[str] = field(default_factory=list)
    reasons: tuple[str, ...] = ()

    @property
    def verdict(self) -> Verdict:
        return Verdict(self.reasons)

    @property
    def exit_status(self) -> int:
        return self.verdict.exit_status

    def to_json(self) -> dict:
        """The JSON document (the command's ``--json``)."""
        return self.doc

    def text(self) -> str:
        """What the command prints."""
        return "\n".join(self.lines)
