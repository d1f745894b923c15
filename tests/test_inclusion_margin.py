"""The entry rule of ``planner.inclusion_margin`` (srhc_drake/planning/domains.py, docs/sensing.md): with
margin m every entry point into D_i (a point of N_(i−1), or the start) lies at least m inside the
outer sphere of D_i and at least m outside its inner sphere,

    ε_(i−1) + d_i ≤ R_i − m,        d_i − ε_(i−1) − ε_i ≥ m,        d_i = ‖x_i − x_(i−1)‖,

checked with the certificate's own ball geometry (srhc_drake.planning.certificate.ball_conditions), and
shown to be able to fail: a plan made with a smaller margin violates the larger one."""

from __future__ import annotations

import dataclasses

import numpy as np

from srhc_drake.core.geometry import radius_rtol
from srhc_drake.planning.certificate import ball_conditions
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.planning.sensing import plan_with_sensing
from srhc_drake.scenario import load_scenario


def _entry_margins(start, domains, n):
    """(outer, inner) parts of (15) per domain: R_i − d_i − ε_(i−1) and d_i − ε_(i−1) − ε_i."""
    C = np.array([d.center for d in domains]).reshape(len(domains), n)
    R = np.array([d.R for d in domains])
    E = np.array([d.eps for d in domains])
    prev_c = np.vstack([np.asarray(start, float)[None], C[:-1]])
    prev_e = np.concatenate([[0.0], E[:-1]])
    b = ball_conditions(C, R, E, prev_c, prev_e, np.zeros((0, n)), np.zeros(0), np.zeros(n), 1e9)
    return b["outer15"], b["inner15"], R


def _with_margin(sc, m):
    return dataclasses.replace(sc, planner=dataclasses.replace(sc.planner, inclusion_margin=m))


def _holds(outer, inner, R, m, n):
    slack = radius_rtol(n) * (R + 1.0)  # d_i here and in the planner: two evaluations of a norm
    return bool(np.all(outer >= m - slack) and np.all(inner >= m - slack))


def test_every_sensed_domain_is_entered_at_least_the_margin_inside_its_spheres():
    sc = load_scenario("sensing_wall_2d")
    m = sc.planner.inclusion_margin
    assert m > 0.01  # the scene sets a margin above the default (docs/sensing.md)
    sp = plan_with_sensing(sc)
    outer, inner, R = _entry_margins(sc.start_array, sp.domains, sc.n)
    assert sp.reached_goal and _holds(outer, inner, R, m, sc.n)
    # ... and still goes through the gap of the wall (balls of radius 0.6 at x = 0, y ≤ 3 and
    # y ≥ 6): the waypoint polyline crosses x = 0 once, between the balls
    W = sp.waypoints
    k = np.nonzero(np.sign(W[:-1, 0]) != np.sign(W[1:, 0]))[0]
    assert k.size == 1
    a, b = W[k[0]], W[k[0] + 1]
    y = a[1] + (b[1] - a[1]) * (0.0 - a[0]) / (b[0] - a[0])
    assert 3.6 < y < 5.4
    # the test can fail: the plan made with the default margin enters closer than m
    sp0 = plan_with_sensing(_with_margin(sc, 0.01))
    outer0, inner0, R0 = _entry_margins(sc.start_array, sp0.domains, sc.n)
    assert _holds(outer0, inner0, R0, 0.01, sc.n)
    assert not _holds(outer0, inner0, R0, m, sc.n)
    assert outer0.min() < m


def test_a_known_world_plan_keeps_its_margin():
    sc = load_scenario("paper_fig2")
    m = 0.05
    plan = plan_scenario(_with_margin(sc, m))
    outer, inner, R = _entry_margins(plan.start, plan.domains, sc.n)
    assert _holds(outer, inner, R, m, sc.n)
    plan0 = plan_scenario(sc)  # the default 0.01
    outer0, inner0, R0 = _entry_margins(plan0.start, plan0.domains, sc.n)
    assert _holds(outer0, inner0, R0, 0.01, sc.n) and not _holds(outer0, inner0, R0, m, sc.n)
