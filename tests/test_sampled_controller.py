"""Tests of the sampled-data controller (srhc_drake/systems/sampled_controller.py) and its diagram
(diagrams/sampled.py): switching, recovery and saturation at a sample, each with the case where
the rule acts and the case where it must not; the held command and its energy; and paper_fig2 runs
at 100 Hz whose Markov strings pass srhc_drake.planning.verdicts."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import GOAL, INNER, OUTER
from srhc_drake.exitlaw.closed_form import ExitLaw
from srhc_drake.planning.domains import Domain
from srhc_drake.planning.plan_sources import FixedPlanSource
from srhc_drake.sampled import design as sd
from srhc_drake.sampled import runtime
from srhc_drake.scenario import scenario_from_yaml
from srhc_drake.systems.sampled_controller import SampledExitTimeController

# two annuli on the x-axis in an empty workspace: D_1 around (1, 0), the goal domain D_2
DOMS = [Domain(center=[1.0, 0.0], R=1.5, eps=0.2), Domain(center=[2.0, 0.0], R=1.5, eps=0.1)]
GOAL_XY, TOL = [2.0, 0.0], 0.1
SCENE = """
name: two_domains
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
start: [0.0, 0.0]
goal: [2.0, 0.0]
goal_tolerance: 0.1
diffusion: {kind: scalar, scale: 1.0}
"""
U_MAX = 5.0


@pytest.fixture(scope="module")
def design():
    sc = scenario_from_yaml(SCENE)
    plan = SimpleNamespace(domains=DOMS, start=np.zeros(2), n=2)
    return sd.design_for_rate(sc, 100.0, U_MAX, plan=plan)


def designed(design, domains=None):
    src = None if domains is None else FixedPlanSource(domains, GOAL_XY, TOL, horizon=3)
    return SampledExitTimeController(2, np.eye(2), src, [0.0, 0.0], rate_hz=100.0, design=design)


def naive(variant="exact", domains=DOMS):
    src = FixedPlanSource(domains, GOAL_XY, TOL, horizon=2)
    M = 5.0 if variant == "bounded" else None
    return SampledExitTimeController(
        2, np.eye(2), src, [0.0, 0.0], rate_hz=100.0, variant=variant, M=M
    )


def sample(ctrl, x, ctx=None, t=0.0):
    """Apply one periodic update with the sampled state x at time t; return the context."""
    ctx = ctx or ctrl.CreateDefaultContext()
    ctx.SetTime(t)
    ctrl.x_port.FixValue(ctx, np.asarray(x, float))
    ctx.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(ctx))
    return ctx


def held(ctrl, ctx):
    return ctrl.u_port.Eval(ctx).copy()


# ---------------------------------------------------------------------------------- switching
def test_sample_inside_the_eps_ball_switches(design):
    c = designed(design)
    ctx = sample(c, [1.0 + 0.19, 0.0])  # r = 0.19 < ε = 0.2
    ms = c.markov_string(ctx)
    assert c.horizon(ctx).active.index == 1 and c.mode(ctx)["switches"] == 1
    assert [s.exit for s in ms.segments] == [INNER]
    assert np.allclose(ms.segments[0].x_exit, [1.19, 0.0]) and ms.segments[0].t_exit == 0.0
    # the command held after the switch is the design's command of D_2 at the sample
    assert np.array_equal(held(c, ctx), runtime.command(design, 1, [1.19, 0.0]))


def test_sample_outside_the_eps_ball_does_not_switch(design):
    c = designed(design)
    x = [1.0 + 0.2 + 1e-9, 0.0]  # r just above ε
    ctx = sample(c, x)
    assert c.horizon(ctx).active.index == 0 and c.mode(ctx)["switches"] == 0
    assert c.markov_string(ctx).segments == []
    assert np.array_equal(held(c, ctx), runtime.command(design, 0, x))


def test_sample_in_several_balls_advances_past_all_of_them():
    # a hand-made plan whose second ε-ball contains the first: a sample in both passes both
    doms = [
        Domain(center=[1.0, 0.0], R=1.5, eps=0.2),
        Domain(center=[1.1, 0.0], R=1.4, eps=0.3),
        Domain(center=[2.0, 0.0], R=1.5, eps=0.1),
    ]
    c = naive(domains=doms)
    ctx = sample(c, [1.05, 0.0], t=0.5)
    ms = c.markov_string(ctx)
    assert [s.domain for s in ms.segments] == [0, 1]
    assert ms.segments[1].t_entry == ms.segments[1].t_exit == 0.5  # zero dwell
    assert c.horizon(ctx).active.index == 2


def test_goal_ball_ends_the_run_only_in_the_goal_domain(design):
    c = designed(design)
    ctx = sample(c, [1.15, 0.0])  # into D_2 (the goal domain)
    assert c.mode(ctx)["status"] == "running"
    ctx = sample(c, [2.0 + 0.11, 0.0], ctx, t=0.01)  # just outside the goal ball
    assert c.mode(ctx)["status"] == "running"
    ctx = sample(c, [2.0 + 0.09, 0.0], ctx, t=0.02)
    ms = c.markov_string(ctx)
    assert c.mode(ctx)["status"] == "goal" and ms.termination == GOAL
    assert ms.arrival_time == 0.02 and ms.switches == 2
    # a sample in the goal ball while D_1 is active does not end the run (domain by domain)
    c2 = naive(domains=[Domain(center=[1.0, 0.0], R=1.5, eps=0.05), DOMS[1]])
    ctx2 = sample(c2, [2.05, 0.0])
    assert c2.mode(ctx2)["status"] == "running" and c2.horizon(ctx2).active.index == 0


# ----------------------------------------------------------------------------------- recovery
def test_sample_in_the_recovery_shell_gets_the_recovery_command(design):
    c = designed(design)
    d = DOMS[0]
    x = np.array([1.0 - d.R - 0.5 * design.shell, 0.0])  # R < r < R + w
    ctx = sample(c, x, t=0.3)
    m = c.mode(ctx)
    assert m["recoveries"] == 1 and m["outer_exits"] == 0 and m["lost"] == 0
    assert m["status"] == "running" and c.horizon(ctx).active.index == 0  # same domain
    assert c.markov_string(ctx).segments == []  # the segment goes on
    u = held(c, ctx)
    assert np.array_equal(u, runtime.command(design, 0, x))
    assert u[0] > 0 and abs(u[1]) < 1e-12 and np.linalg.norm(u) <= U_MAX  # toward the centre
    # a second sample in the shell is the same entry; back in the outer ball and out again is
    # a second one
    ctx = sample(c, x, ctx, t=0.31)
    assert c.mode(ctx)["recoveries"] == 1
    ctx = sample(c, [1.0 - d.R + 0.01, 0.0], ctx, t=0.32)
    assert c.mode(ctx)["recoveries"] == 1
    ctx = sample(c, x, ctx, t=0.33)
    assert c.mode(ctx)["recoveries"] == 2 and c.markov_string(ctx).recoveries == 2


def test_sample_inside_the_outer_ball_is_no_excursion(design):
    c = designed(design)
    ctx = sample(c, [1.0 - DOMS[0].R, 0.0])  # r = R: the closed outer ball
    m = c.mode(ctx)
    assert m["recoveries"] == 0 and m["lost"] == 0


def test_sample_beyond_the_recovery_ball_is_lost(design):
    c = designed(design)
    ctx = sample(c, [1.0 - DOMS[0].R - 1.01 * design.shell, 0.0])
    m = c.mode(ctx)
    assert m["lost"] == 1 and m["recoveries"] == 1 and m["status"] == "running"


def test_naive_law_ends_the_run_at_a_sample_outside_the_domain():
    c = naive("exact")
    ctx = sample(c, [1.0 + 1.5, 0.0])  # r = R: the law is undefined there
    ms = c.markov_string(ctx)
    assert c.mode(ctx)["status"] == "outer" and ms.termination == OUTER
    assert [s.exit for s in ms.segments] == [OUTER] and np.all(held(c, ctx) == 0.0)
    c2 = naive("exact")
    assert c2.mode(sample(c2, [1.0 + 1.5 - 1e-9, 0.0]))["status"] == "running"


# --------------------------------------------------------------------------------- saturation
def test_command_never_exceeds_u_max_where_the_unbounded_law_does(design):
    d = DOMS[0]
    r = np.linspace(d.eps * 1.001, d.R + 2 * design.shell, 400)
    X = np.stack([1.0 + r * np.cos(0.3), r * np.sin(0.3)], axis=1)
    exact = ExitLaw(d.center, d.eps, d.R, s=1.0)
    free = np.array([np.linalg.norm(exact.control(x)) for x in X[r < d.R]])
    assert free.max() > 10 * U_MAX  # the exact law near the outer sphere
    norms = []
    for x in X:
        c = designed(design)
        ctx = sample(c, x)
        norms.append(np.linalg.norm(held(c, ctx)))
    norms = np.array(norms)
    assert norms.max() <= U_MAX * (1 + 1e-12)
    assert norms.max() >= 0.99 * U_MAX  # the bound is reached (at r = R and in the shell)


def test_naive_command_is_the_continuous_law():
    x = np.array([1.0 + 1.45, 0.0])
    c = naive("exact")
    u = held(c, sample(c, x))
    exact = ExitLaw(DOMS[0].center, DOMS[0].eps, DOMS[0].R, s=1.0)
    assert np.array_equal(u, exact.control(x)) and np.linalg.norm(u) > 2 * U_MAX


def test_bad_arguments_name_the_field(design):
    src = FixedPlanSource(DOMS, GOAL_XY, TOL)
    with pytest.raises(InputError, match="rate_hz"):
        SampledExitTimeController(2, np.eye(2), src, [0.0, 0.0], rate_hz=0.0)
    with pytest.raises(InputError, match="rate_hz"):
        SampledExitTimeController(2, np.eye(2), None, [0.0, 0.0], rate_hz=50.0, design=design)
    with pytest.raises(InputError, match="controller"):
        SampledExitTimeController(2, np.eye(2), src, [0.0, 0.0], rate_hz=100.0, variant="numerical")
    with pytest.raises(InputError, match="plan"):
        designed(design, [Domain(center=[1.0, 0.1], R=1.5, eps=0.2), DOMS[1]])


# ------------------------------------------------------------------------ the sampled diagram
@pytest.fixture(scope="module")
def fig2():
    from srhc_drake.scenario import load_scenario

    return load_scenario("paper_fig2")


@pytest.fixture(scope="module")
def fig2_design(fig2):
    return sd.design_for_rate(fig2, 100.0, 10.0)


@pytest.fixture(scope="module")
def run100(fig2, fig2_design):
    from srhc_drake.diagrams.sampled import simulate_sampled

    return simulate_sampled(fig2, 0, design=fig2_design, t_max=30.0)


def test_diagram_holds_the_command_between_samples(run100):
    r = run100
    dt = 0.01
    assert np.allclose(r.sample_t, dt * np.arange(r.sample_t.size), atol=1e-12)
    assert r.samples == r.sample_t.size  # one controller update per logged sample
    # the u log at step end t_j holds the command applied over the step (t_{j-1}, t_j]: it
    # changes from t_{j-1} to t_j only when a sample time lies in [t_{j-1}, t_j)
    j = 1 + np.flatnonzero(np.any(np.diff(r.u, axis=0) != 0.0, axis=1))
    k = np.ceil(r.t[j - 1] / dt - 1e-9)
    assert j.size > 10 and np.all(k * dt < r.t[j] - 1e-12)
    assert r.max_u <= 10.0 * (1 + 1e-12)


def test_diagram_energy_is_the_integral_of_the_held_command(run100):
    r = run100
    # ∫ ½ |u|² dt with the logged piecewise-constant command (u[j] held over (t_{j-1}, t_j]),
    # σ = I
    e = float(np.sum(0.5 * np.sum(r.u[1:] ** 2, axis=1) * np.diff(r.t)))
    assert math.isclose(r.markov.energy, e, rel_tol=1e-9)


def test_paper_fig2_100hz_run_passes_the_per_run_checks(run100, fig2, fig2_design):
    from srhc_drake.planning import verdicts as runs

    ms = run100.markov
    assert ms.termination == GOAL and ms.min_clearance > 0
    # a sampled switch state lies in the closed ε-ball (not on the sphere)
    for s in ms.segments:
        assert np.linalg.norm(s.x_exit - s.center) <= s.eps
    V = fig2_design.value_function(fig2)  # the V the certificate proves (19s) for
    v = runs.check_run(ms, scenario=fig2, V=V, sampled=True)
    assert v.all_hold, v.table()
    assert v.inner_exits.info["max_switch_excess"] <= 0.0
    # the same string fails the check that its switch states lie on the spheres to 1e-6
    assert not runs.check_run(ms, scenario=fig2, V=V).inner_exits.holds


def test_naive_run_at_100hz_can_leave_its_domain(fig2):
    """The exact law sampled at 100 Hz without a design: seed 1 of paper_fig2 leaves a domain
    (a sample beyond an outer sphere ends the run); the string records the outer exit."""
    from srhc_drake.diagrams.sampled import simulate_sampled
    from srhc_drake.planning import verdicts as runs

    r = simulate_sampled(fig2, 1, rate_hz=100.0, controller="exact", t_max=30.0)
    assert r.termination == OUTER and r.outer_exits >= 1
    v = runs.check_run(r.markov, scenario=fig2, sphere_tol=1.0)
    assert not v.reached_goal.holds and not v.inner_exits.holds


def test_noise_period_divides_the_control_period():
    from srhc_drake.diagrams.sampled import sampled_noise_period

    assert sampled_noise_period(0.01, 1e-3) == pytest.approx(1e-3)
    h = sampled_noise_period(1 / 300, 1e-3)
    assert h <= 1e-3 and (1 / 300) / h == pytest.approx(round((1 / 300) / h))
    with pytest.raises(InputError, match="noise_period"):
        sampled_noise_period(0.01, 0.0)
