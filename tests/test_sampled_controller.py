"""Tests of the sampled-data controller (srhc_drake/sampled_controller.py) and its diagram
(diagrams/sampled.py): switching, recovery and saturation at a sample, each with the case where
the rule acts and the case where it must not; the held command and its energy; and paper_fig2 runs
at 100 Hz whose Markov strings pass analysis.runs."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from srhc_drake.domains import Domain
from srhc_drake.errors import InputError
from srhc_drake.exit_problem import ExitLaw
from srhc_drake.markov import GOAL, INNER, OUTER
from srhc_drake.sampled_controller import SampledExitTimeController
from srhc_drake.systems import FixedPlanSource

# two annuli on the x-axis: D_1 around (1, 0), the goal domain D_2 around (2, 0)
DOMS = [Domain(center=[1.0, 0.0], R=1.5, eps=0.2), Domain(center=[2.0, 0.0], R=1.5, eps=0.1)]
GOAL_XY, TOL = [2.0, 0.0], 0.1
RECOVERY = [Domain(center=[0.0, 1.0], R=2.5, eps=0.3), Domain(center=[2.0, 0.0], R=2.5, eps=0.1)]


class RecoveringSource(FixedPlanSource):
    """The fixed plan DOMS; ``recover`` hands out the plan RECOVERY (a new generation)."""

    def __init__(self):
        super().__init__(DOMS, GOAL_XY, TOL, horizon=2)
        self.recovery = FixedPlanSource(RECOVERY, GOAL_XY, TOL, horizon=2)
        self.calls = []

    def recover(self, h, x):
        self.calls.append(np.array(x))
        return replace(self.recovery.start(x), recoveries=h.recoveries + 1)


def controller(variant="bounded", u_max=None, source=None, **kw):
    src = source or FixedPlanSource(DOMS, GOAL_XY, TOL, horizon=2)
    M = 5.0 if variant == "bounded" else None
    return SampledExitTimeController(
        2, np.eye(2), src, [0.0, 0.0], rate_hz=100.0, u_max=u_max, variant=variant,
        penalty=M, **kw,
    )  # fmt: skip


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
def test_sample_inside_the_eps_ball_switches():
    c = controller()
    ctx = sample(c, [1.0 + 0.19, 0.0])  # r = 0.19 < ε = 0.2
    ms = c.markov_string(ctx)
    assert c.horizon(ctx).active.index == 1 and c.mode(ctx)["switches"] == 1
    assert [s.exit for s in ms.segments] == [INNER]
    assert np.allclose(ms.segments[0].x_exit, [1.19, 0.0]) and ms.segments[0].t_exit == 0.0
    # the command held after the switch is the law of D_2 at the sample
    u = ExitLaw(DOMS[1].center, DOMS[1].eps, DOMS[1].R, s=1.0, variant="bounded", M=5.0)
    assert np.allclose(held(c, ctx), u.control(np.array([1.19, 0.0])), rtol=1e-12)


def test_sample_outside_the_eps_ball_does_not_switch():
    c = controller()
    ctx = sample(c, [1.0 + 0.2 + 1e-9, 0.0])  # r just above ε
    assert c.horizon(ctx).active.index == 0 and c.mode(ctx)["switches"] == 0
    assert c.markov_string(ctx).segments == []
    u = ExitLaw(DOMS[0].center, DOMS[0].eps, DOMS[0].R, s=1.0, variant="bounded", M=5.0)
    assert np.allclose(held(c, ctx), u.control(np.array([1.2 + 1e-9, 0.0])), rtol=1e-12)


def test_sample_in_several_balls_advances_past_all_of_them():
    # a hand-made plan whose second ε-ball contains the first: a sample in both passes both
    doms = [Domain(center=[1.0, 0.0], R=1.5, eps=0.2), Domain(center=[1.1, 0.0], R=1.4, eps=0.3),
            Domain(center=[2.0, 0.0], R=1.5, eps=0.1)]  # fmt: skip
    c = controller(source=FixedPlanSource(doms, GOAL_XY, TOL, horizon=3))
    ctx = sample(c, [1.05, 0.0], t=0.5)
    ms = c.markov_string(ctx)
    assert [s.domain for s in ms.segments] == [0, 1]
    assert ms.segments[1].t_entry == ms.segments[1].t_exit == 0.5  # zero dwell
    assert c.horizon(ctx).active.index == 2


def test_goal_ball_ends_the_run_only_in_the_goal_domain():
    c = controller()
    ctx = sample(c, [1.15, 0.0])  # into D_2 (the goal domain)
    assert c.mode(ctx)["status"] == "running"
    ctx = sample(c, [2.0 + 0.11, 0.0], ctx, t=0.01)  # just outside the goal ball
    assert c.mode(ctx)["status"] == "running"
    ctx = sample(c, [2.0 + 0.09, 0.0], ctx, t=0.02)
    ms = c.markov_string(ctx)
    assert c.mode(ctx)["status"] == "goal" and ms.termination == GOAL
    assert ms.arrival_time == 0.02 and ms.switches == 2
    # a sample in the goal ball while D_1 is active does not end the run (domain by domain)
    c2 = controller(source=FixedPlanSource(
        [Domain(center=[1.0, 0.0], R=1.5, eps=0.05), DOMS[1]], GOAL_XY, TOL, horizon=2))  # fmt: skip
    ctx2 = sample(c2, [2.05, 0.0])
    assert c2.mode(ctx2)["status"] == "running" and c2.horizon(ctx2).active.index == 0


# ----------------------------------------------------------------------------------- recovery
def test_sample_outside_the_domain_triggers_recovery():
    src = RecoveringSource()
    c = controller(source=src)
    x = [1.0 - 1.5 - 1e-6, 0.0]  # r = R + 1e-6
    ctx = sample(c, x, t=0.3)
    ms = c.markov_string(ctx)
    assert len(src.calls) == 1 and np.allclose(src.calls[0], x)
    assert [s.exit for s in ms.segments] == [OUTER] and ms.segments[0].t_exit == 0.3
    m = c.mode(ctx)
    assert m["recoveries"] == 1 == m["outer_exits"] and m["status"] == "running"
    assert np.allclose(c.horizon(ctx).active.center, RECOVERY[0].center)
    u = ExitLaw(RECOVERY[0].center, RECOVERY[0].eps, RECOVERY[0].R, s=1.0, variant="bounded", M=5.0)
    assert np.allclose(held(c, ctx), u.control(np.array(x)), rtol=1e-12)


def test_sample_inside_the_domain_does_not_recover():
    src = RecoveringSource()
    c = controller(source=src)
    ctx = sample(c, [1.0 - 1.5 + 1e-6, 0.0])  # r = R − 1e-6
    assert src.calls == [] and c.mode(ctx)["recoveries"] == 0
    assert c.markov_string(ctx).segments == []


def test_unbounded_law_ends_the_run_at_a_sample_outside_the_domain():
    c = controller("exact", source=RecoveringSource())
    ctx = sample(c, [1.0 + 1.6, 0.0])
    ms = c.markov_string(ctx)
    assert c.mode(ctx)["status"] == "outer" and ms.termination == OUTER
    assert c.mode(ctx)["recoveries"] == 0 and np.all(held(c, ctx) == 0.0)


# --------------------------------------------------------------------------------- saturation
def test_command_is_saturated_at_u_max():
    x = [1.0 + 1.45, 0.0]  # near the outer sphere of D_1: the exact law is large there
    free = controller("exact")
    u_free = held(free, sample(free, x))
    assert np.linalg.norm(u_free) > 10.0  # an unsaturated law would exceed the bound
    c = controller("exact", u_max=2.0)
    ctx = sample(c, x)
    u = held(c, ctx)
    assert math.isclose(np.linalg.norm(u), 2.0, rel_tol=1e-12)
    assert np.allclose(u / np.linalg.norm(u), u_free / np.linalg.norm(u_free), rtol=1e-12)
    assert c.mode(ctx)["saturated"] == 1


def test_command_below_u_max_is_not_changed():
    x = [1.0 + 0.8, 0.3]
    free = controller("exact")
    u_free = held(free, sample(free, x))
    c = controller("exact", u_max=1.01 * np.linalg.norm(u_free))
    ctx = sample(c, x)
    assert np.array_equal(held(c, ctx), u_free) and c.mode(ctx)["saturated"] == 0


def test_bad_arguments_name_the_field():
    with pytest.raises(InputError, match="rate_hz"):
        SampledExitTimeController(
            2, np.eye(2), FixedPlanSource(DOMS, GOAL_XY, TOL), [0.0, 0.0], rate_hz=0.0,
            variant="exact",
        )  # fmt: skip
    with pytest.raises(InputError, match="u_max"):
        controller(u_max=-1.0)
    with pytest.raises(InputError, match="controller"):
        controller("numerical")


# ------------------------------------------------------------------------ the sampled diagram
@pytest.fixture(scope="module")
def fig2():
    from srhc_drake.scenario import load_scenario

    return load_scenario("paper_fig2")


@pytest.fixture(scope="module")
def run100(fig2):
    from diagrams.sampled import simulate_sampled

    return simulate_sampled(fig2, 0, rate_hz=100.0, u_max=10.0, controller="bounded", t_max=30.0)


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


def test_paper_fig2_100hz_run_passes_the_per_run_checks(run100, fig2):
    runs = pytest.importorskip("analysis.runs")
    ms = run100.markov
    assert ms.termination == GOAL and ms.min_clearance > 0
    # a sampled switch state lies in the closed ε-ball (not on the sphere): |r − ε| ≤ ε
    for s in ms.segments:
        assert np.linalg.norm(s.x_exit - s.center) <= s.eps
    v = runs.check_run(ms, scenario=fig2, sphere_tol=max(s.eps for s in ms.segments))
    assert v.all_hold, v.table()
    # the same string fails the check that its switch states lie on the spheres to 1e-6
    assert not runs.check_run(ms, scenario=fig2).inner_exits.holds


def test_recovered_run_passes_the_string_checks(fig2):
    """Seed 1 of paper_fig2 at 100 Hz, u_max = 10, bounded M = 5: one sample leaves its
    domain and the planner recovers; the string stays continuous with a new generation."""
    runs = pytest.importorskip("analysis.runs")
    from diagrams.sampled import simulate_sampled

    r = simulate_sampled(fig2, 1, rate_hz=100.0, u_max=10.0, controller="bounded", t_max=30.0)
    assert r.recoveries >= 1 and r.termination == GOAL
    v = runs.check_run(r.markov, scenario=fig2, sphere_tol=1.0)
    assert v.switches_finite.holds and v.switches_finite.info["recovered_outer_exits"] >= 1
    assert v.reached_goal.holds and not v.inner_exits.holds


def test_noise_period_divides_the_control_period():
    from diagrams.sampled import sampled_noise_period

    assert sampled_noise_period(0.01, 1e-3) == pytest.approx(1e-3)
    h = sampled_noise_period(1 / 300, 1e-3)
    assert h <= 1e-3 and (1 / 300) / h == pytest.approx(round((1 / 300) / h))
    with pytest.raises(InputError, match="noise_period"):
        sampled_noise_period(0.01, 0.0)
