"""Tests of the per-run verdicts (srhc_drake.planning.verdicts): each check fails on a hand-built Markov string
built to break it and holds on one built to satisfy it; a batch-engine run over a hand-built plan
passes every check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import LINE_SCENE_TEMPLATE

from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import GOAL, INNER, OUTER, TIMEOUT, MarkovString, Segment
from srhc_drake.planning.verdicts import CHECKS, check_run

GOAL_X = np.zeros(2)
CENTERS = [(-2.25, 0.0), (-1.5, 0.0), (-0.75, 0.0), (0.0, 0.0)]
EPS = [0.1, 0.1, 0.1, 0.2]
R = 1.0


def V(x):
    """A positive definite function of the goal distance (stands in for φ)."""
    return np.linalg.norm(np.atleast_2d(x) - GOAL_X, axis=1)


def good_string() -> MarkovString:
    """Start (−3, 0); each segment exits on the near side of its ε-sphere at t = 1, 2, 3, 4."""
    segs, x, t = [], np.array([-3.0, 0.0]), 0.0
    for d, (c, e) in enumerate(zip(CENTERS, EPS)):
        c = np.array(c)
        xe = c + np.array([-e, 0.0])
        segs.append(Segment(d, c, R, e, t, t + 1.0, x.copy(), xe, INNER, 0.5, r_max=0.9))
        x, t = xe, t + 1.0
    return MarkovString(segs, GOAL, min_clearance=0.5)


def verdicts(ms, **kw):
    opts = dict(V=V, gamma_slope=0.01, goal=GOAL_X, goal_tolerance=0.2)
    opts.update(kw)
    return check_run(ms, **opts)


def test_good_run_passes_every_check():
    v = verdicts(good_string())
    assert v.all_hold, v.table()
    assert set(v.checks) == set(CHECKS)
    assert v.switches == 4 and v.segments == 4
    assert v.dwell_positive.value == pytest.approx(1.0)
    assert v.arrival_time == pytest.approx(4.0)
    d = v.to_dict()
    assert d["all_hold"] and d["failed"] == [] and d["unchecked"] == []
    # the dict form of the string gives the same verdicts
    assert check_run(
        good_string().to_dict(), V=V, gamma_slope=0.01, goal=GOAL_X, goal_tolerance=0.2
    ).all_hold


def test_outer_exit_fails():
    ms = good_string()
    s = ms.segments[2]
    ms.segments[2] = Segment(
        s.domain,
        s.center,
        s.R,
        s.eps,
        s.t_entry,
        s.t_exit,
        s.x_entry,
        s.center + np.array([0.0, R]),
        OUTER,
        s.energy,
    )
    del ms.segments[3:]
    ms.termination = OUTER
    v = verdicts(ms)
    assert v.inner_exits.holds is False and v.inner_exits.info["outer_exits"] == 1
    assert v.switches_finite.holds is False  # 2 switches, 3 domains traversed
    assert v.reached_goal.holds is False
    assert not v.all_hold
    # the V check only uses the switch states before the outer exit, and they decrease
    assert v.v_decrease.holds is True and v.v_decrease.info["switches_checked"] == 2


def test_zero_dwell_fails():
    ms = good_string()
    s = ms.segments[1]
    ms.segments[1] = Segment(
        s.domain,
        s.center,
        s.R,
        s.eps,
        s.t_entry,
        s.t_entry,
        s.x_entry,
        s.x_exit,
        INNER,
        s.energy,
        s.r_max,
    )
    for later in ms.segments[2:]:  # keep the string continuous in time
        later.t_entry -= 1.0
        later.t_exit -= 1.0
    v = verdicts(ms)
    assert v.dwell_positive.holds is False
    assert v.dwell_positive.value == 0.0 and v.dwell_positive.info["shortest_segment"] == 1
    assert v.switches_finite.holds is True
    assert v.failed == ["dwell_positive"]


def test_infinite_dwell_fails():
    ms = good_string()
    ms.segments[-1].t_exit = math.inf
    v = verdicts(ms)
    assert v.dwell_positive.holds is False and v.switches_finite.holds is False


def test_v_increase_fails():
    ms = good_string()
    # move domain 1 off the line so that its switch state is farther from the goal than x(t_1)
    segs = ms.segments
    c = np.array([-2.25, 0.9])
    x1 = c + np.array([0.0, 0.1])  # ‖x1‖ = √(2.25² + 1²) ≈ 2.462 > ‖x(t_1)‖ = 2.35
    segs[1] = Segment(1, c, R, 0.1, 1.0, 2.0, segs[0].x_exit, x1, INNER, 0.5, 0.9)
    segs[2].x_entry = x1
    v = verdicts(ms)
    assert v.v_decrease.holds is False and v.v_decrease.info["worst_switch"] == 2
    assert v.strictly_decreasing.holds is False
    assert v.v_decrease.value == pytest.approx(-0.01 * 2.25 - (math.hypot(2.25, 1.0) - 2.35))


def test_v_decrease_needs_gamma():
    """A decrease smaller than γ(‖x_{i−1} − goal‖) fails even though V decreases strictly."""
    v = verdicts(good_string(), gamma_slope=0.5)  # γ at x_0 = 1.5 > ΔV = 0.65
    assert v.strictly_decreasing.holds is True
    assert v.v_decrease.holds is False and v.v_decrease.info["worst_switch"] == 1


def test_unfinished_run_fails():
    ms = good_string()
    s = ms.segments[3]
    ms.segments[3] = Segment(
        s.domain,
        s.center,
        s.R,
        s.eps,
        s.t_entry,
        200.0,
        s.x_entry,
        s.center + np.array([-0.5, 0.0]),
        TIMEOUT,
        s.energy,
        s.r_max,
    )
    ms.termination = TIMEOUT
    v = verdicts(ms)
    assert v.reached_goal.holds is False and v.reached_goal.value == pytest.approx(0.5)
    assert v.inner_exits.holds is False and v.inner_exits.info["timeouts"] == 1
    assert math.isnan(v.arrival_time)
    assert not v.all_hold


def test_empty_string_fails():
    v = verdicts(MarkovString([], TIMEOUT))
    assert not v.all_hold
    assert v.switches_finite.holds is False and v.reached_goal.holds is False


def test_exit_state_off_its_sphere_fails():
    ms = good_string()
    ms.segments[1].x_exit = ms.segments[1].x_exit + np.array([-1e-3, 0.0])
    ms.segments[2].x_entry = ms.segments[1].x_exit
    v = verdicts(ms)
    assert v.inner_exits.holds is False
    assert v.inner_exits.info["max_switch_deviation"] == pytest.approx(1e-3)
    assert verdicts(ms, sphere_tol=2e-3).inner_exits.holds is True


def _sampled_string(frac: float) -> MarkovString:
    """good_string with every switch state moved inside its ε-ball, at ``frac`` · ε from the
    centre (frac > 1: outside the closed ball)."""
    ms = good_string()
    for j, s in enumerate(ms.segments):
        s.x_exit = s.center + np.array([-frac * s.eps, 0.0])
        if j + 1 < len(ms.segments):
            ms.segments[j + 1].x_entry = s.x_exit
    return ms


def test_sampled_switch_states_lie_in_the_closed_ball():
    """A sampled run switches at a sample inside the ε-ball: off the sphere (fails the sphere
    reading), inside the closed ball (holds with sampled=True); a switch state beyond the ball
    fails the sampled reading."""
    ms = _sampled_string(0.5)
    assert verdicts(ms).inner_exits.holds is False
    v = verdicts(ms, sampled=True)
    assert v.inner_exits.holds is True and v.all_hold, v.table()
    assert v.inner_exits.info["max_switch_excess"] == pytest.approx(-0.05)
    v = verdicts(_sampled_string(1.2), sampled=True)
    assert v.inner_exits.holds is False
    assert v.inner_exits.info["max_switch_excess"] == pytest.approx(0.2 * 0.2)  # goal: ε = 0.2


def test_collision_events_decide_when_nothing_is_measured():
    """The sampled batch engine's bridge verdict (collision_free on the string) is used when no
    clearance was measured; with sampled=True the R_i fallback (path in B(x_i, R_i)) is not."""
    from srhc_drake.scenario import scenario_from_yaml

    sc = scenario_from_yaml(SCENE.format(obstacle="[-1.5, 2.0]", radius=0.05))
    ms = _sampled_string(0.5)
    ms.min_clearance = math.nan
    for s in ms.segments:
        s.r_max = math.nan
    assert check_run(ms, scenario=sc, V=V).collision_free.info["source"] == "bound (R_i)"
    v = check_run(ms, scenario=sc, V=V, sampled=True)
    assert v.collision_free.holds is None and v.collision_free.info["source"] == "none"
    ms.collision_free = False
    v = check_run(ms, scenario=sc, V=V, sampled=True)
    assert v.collision_free.holds is False and v.collision_free.info["source"] == "events"
    ms.collision_free = True
    again = MarkovString.from_dict(ms.to_dict())
    assert again.collision_free is True
    assert check_run(again, scenario=sc, V=V, sampled=True).collision_free.holds is True
    # a measured clearance still decides first
    ms.min_clearance = -0.01
    assert check_run(ms, scenario=sc, V=V, sampled=True).collision_free.holds is False


def test_state_reset_breaks_the_string():
    ms = good_string()
    ms.segments[2].x_entry = ms.segments[2].x_entry + np.array([0.0, 0.05])
    v = verdicts(ms)
    assert v.switches_finite.holds is False and not v.switches_finite.info["continuous"]


def test_repeated_domain_fails():
    ms = good_string()
    ms.segments[2].domain = 1
    assert verdicts(ms).switches_finite.holds is False


def test_collision_measured_and_bound():
    from srhc_drake.scenario import scenario_from_yaml

    ms = good_string()
    ms.min_clearance = -0.01
    assert verdicts(ms).collision_free.holds is False
    # clearance bound from the scenario: an obstacle surface 0.9 from the second centre = r_max
    sc = scenario_from_yaml(SCENE.format(obstacle="[-1.5, 0.95]", radius=0.05))
    ms.min_clearance = math.nan
    v = check_run(ms, scenario=sc, V=V)
    assert v.collision_free.info["source"] == "bound (r_max)"
    assert v.collision_free.value == pytest.approx(0.95 - 0.05 - 0.9)
    assert v.collision_free.holds is False  # bound 0: not > 0
    sc = scenario_from_yaml(SCENE.format(obstacle="[-1.5, 2.0]", radius=0.05))
    v = check_run(ms, scenario=sc, V=V)
    assert v.collision_free.holds is True and v.collision_free.value == pytest.approx(1.05)
    assert v.all_hold, v.table()


def test_unchecked_without_v_or_clearance():
    ms = good_string()
    ms.min_clearance = math.nan
    v = check_run(ms, goal=GOAL_X, goal_tolerance=0.2)
    assert v.v_decrease.holds is None and v.collision_free.holds is None
    assert set(v.unchecked) == {"v_decrease", "strictly_decreasing", "collision_free"}
    assert not v.all_hold and v.failed == []


def test_bad_arguments():
    with pytest.raises(InputError, match="markov_string"):
        check_run([1, 2])
    with pytest.raises(InputError, match="gamma_slope"):
        check_run(good_string(), gamma_slope=-1.0)


SCENE = LINE_SCENE_TEMPLATE


def test_engine_runs_pass_on_a_valid_plan():
    """Batch-engine runs of the exact law over a hand-built plan: every verdict holds."""
    from srhc_drake.engine.api import make_domain, simulate_scenario
    from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
    from srhc_drake.scenario import scenario_from_yaml

    sc = scenario_from_yaml(SCENE.format(obstacle="[0.0, 4.0]", radius=0.5))
    doms = [make_domain(c, R, e) for c, e in zip(CENTERS, EPS)]
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 2)
    res = simulate_scenario(sc, doms, 20, seed=3, variant="exact")
    for i in range(res.n_paths):
        v = check_run(res.markov_string(i), scenario=sc, V=nav)
        assert v.all_hold, (i, v.table())


def test_recovered_run():
    """Bounded law with recovery: an outer exit, a replan (indices restart), then the goal."""
    ms = good_string()
    s = ms.segments[1]
    x_out = s.center + np.array([0.0, R])  # left D_2 through its outer sphere
    ms.segments[1] = Segment(
        s.domain, s.center, s.R, s.eps, s.t_entry, s.t_exit, s.x_entry, x_out, OUTER, s.energy, R
    )
    # new plan from x_out: two domains, indices 0, 1, the last one at the goal
    c0 = np.array([-1.0, 0.6])
    x1 = c0 + 0.1 * (-c0 / np.linalg.norm(c0))
    ms.segments[2:] = [
        Segment(0, c0, 1.0, 0.1, 2.0, 3.0, x_out, x1, INNER, 0.5, 0.9),
        Segment(1, GOAL_X, 1.5, 0.2, 3.0, 4.0, x1, np.array([-0.2, 0.0]), INNER, 0.5, 1.2),
    ]
    ms.recoveries = 1
    v = verdicts(ms)
    assert v.switches_finite.holds is True, v.switches_finite
    assert v.switches_finite.info["recovered_outer_exits"] == 1
    # the recovered outer exit is not a failure of (7) (docs/exit_status.md, "Recoveries")
    assert v.inner_exits.holds is True and v.inner_exits.info["outer_exits"] == 1
    assert v.inner_exits.info["recovered_outer_exits"] == 1
    assert v.reached_goal.holds is True
    assert v.v_decrease.holds is True and v.v_decrease.info["switches_checked"] == 3
    # without the recovery the restart of the indices breaks the string
    ms.segments[1].exit = INNER
    ms.segments[1].x_exit = s.x_exit
    assert verdicts(ms).switches_finite.holds is False


@pytest.mark.parametrize(
    "case",
    ["exact", "bounded", "timeout", "bad_plan"],
)
def test_check_batch_agrees_with_check_run(case):
    """The vectorized verdicts equal check_run on every path (holds and values)."""
    from srhc_drake.engine.api import make_domain, simulate_scenario
    from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
    from srhc_drake.planning.verdicts import check_batch
    from srhc_drake.scenario import scenario_from_yaml

    sc = scenario_from_yaml(SCENE.format(obstacle="[-1.5, 1.6]", radius=0.5))
    centers, eps = list(CENTERS), list(EPS)
    if case == "bad_plan":  # ε-balls overlapping the next sphere: pass-through, zero dwells
        eps = [0.1, 0.7, 0.1, 0.2]
    doms = [make_domain(c, R, e) for c, e in zip(centers, eps)]
    kw = {"exact": {}, "bad_plan": {}, "timeout": {"t_max": 0.8}}.get(case, {})
    variant = "bounded" if case == "bounded" else "exact"
    if case == "bounded":
        kw["M"] = 1.0
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 2)
    res = simulate_scenario(sc, doms, 60, seed=9, variant=variant, **kw)
    bv = check_batch(res, scenario=sc, V=nav)
    seen = set()
    for i in range(res.n_paths):
        v = check_run(res.markov_string(i), scenario=sc, V=nav)
        for c, ch in v.checks.items():
            want = -1 if ch.holds is None else int(ch.holds)
            assert bv.holds[c][i] == want, (case, i, c, ch)
            seen.add((c, want))
            if isinstance(ch.value, float) and math.isfinite(ch.value):
                assert bv.values[c][i] == pytest.approx(ch.value, rel=1e-12, abs=1e-15), (i, c)
        assert bool(bv.all_hold[i]) == v.all_hold
    if case == "exact":
        assert bv.all_hold.all()
    else:  # the case breaks something in some path
        assert not bv.all_hold.all() and (bv.counts()["inner_exits"]["fails"] or case == "bad_plan")
