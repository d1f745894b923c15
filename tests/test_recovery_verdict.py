"""The per-run verdict ``inner_exits`` after a recovery (docs/exit_status.md, "Recoveries"): an
outer exit followed by the planner's replan is counted as a recovered outer exit, not a failure of
(7); an outer exit that ends the run fails, and a collision still fails the run."""

from __future__ import annotations

import numpy as np

from srhc_drake.analysis.studies.run_report import RunReport
from srhc_drake.core.markov import GOAL, INNER, OUTER, MarkovString, Segment
from srhc_drake.planning.verdicts import check_run


def _seg(domain, c, R, eps, t0, t1, x0, x1, exit_):
    return Segment(
        domain, np.array(c, float), R, eps, t0, t1, np.array(x0, float), np.array(x1, float),
        exit_, 1.0, r_max=max(np.linalg.norm(np.subtract(x0, c)), np.linalg.norm(np.subtract(x1, c))),
    )  # fmt: skip


def _string(last_exit=INNER, termination=GOAL, min_clearance=0.5):
    """1-D-like run in the plane: domain 0 (inner exit), domain 1 left through its outer sphere,
    a recovery (indices restart), its domain 0 and the goal domain 1 (inner exits)."""
    segs = [
        _seg(0, [1, 0], 1.5, 0.5, 0.0, 1.0, [0, 0], [1.5, 0], INNER),
        _seg(1, [3, 0], 1.5, 0.5, 1.0, 2.0, [1.5, 0], [3, 1.5], OUTER),  # recovered below
        _seg(0, [3, 2], 1.0, 0.5, 2.0, 3.0, [3, 1.5], [3.5, 2], INNER),
        _seg(1, [4, 2], 1.0, 0.2, 3.0, 4.0, [3.5, 2], [4, 2.2] if last_exit == INNER else [4, 3],
             last_exit),
    ]  # fmt: skip
    return MarkovString(segs, termination=termination, recoveries=1, min_clearance=min_clearance)


def _check(ms):
    return check_run(
        ms, goal=[4.0, 2.0], goal_tolerance=0.2, V=lambda x: np.linalg.norm(x - [4.0, 2.0], axis=1)
    )


def test_a_recovered_outer_exit_is_not_a_failure_of_inner_exits():
    v = _check(_string())
    ie = v.checks["inner_exits"]
    assert ie.holds is True
    assert ie.info["outer_exits"] == 1 and ie.info["recovered_outer_exits"] == 1
    assert v.checks["switches_finite"].holds is True
    assert v.checks["reached_goal"].holds and v.checks["collision_free"].holds
    assert v.all_hold, v.failed


def test_an_outer_exit_that_ends_the_run_fails():
    v = _check(_string(last_exit=OUTER, termination=OUTER))
    ie = v.checks["inner_exits"]
    assert ie.holds is False
    assert ie.info["outer_exits"] == 2 and ie.info["recovered_outer_exits"] == 1
    assert not v.all_hold


def test_a_run_with_a_recovery_that_collides_fails():
    v = _check(_string(min_clearance=-0.01))
    assert v.checks["inner_exits"].holds is True
    assert v.checks["collision_free"].holds is False
    assert not v.all_hold


def _report(ms, verdicts, collided=False):
    return {
        "reached_goal": ms.termination == GOAL,
        "collided": collided,
        "termination": ms.termination,
        "verdicts": verdicts.to_dict(),
    }


def _status(doc):
    r = RunReport(doc)
    return r.exit_status, "; ".join(r.verdict.reasons)


def test_exit_status_of_srhc_run_after_a_recovery():
    """srhc run's verdict (RunReport): 0 for the recovered run at the goal, 1 when it collided or
    ended outside."""
    ms = _string()
    assert _status(_report(ms, _check(ms)))[0] == 0
    ms = _string(min_clearance=-0.01)
    status, why = _status(_report(ms, _check(ms), collided=True))
    assert status == 1 and "collision_free" in why
    ms = _string(last_exit=OUTER, termination=OUTER)
    status, why = _status(_report(ms, _check(ms)))
    assert status == 1 and "inner_exits" in why
