"""Tests of the Drake leaf systems (srhc_drake/systems/controller.py): the plant's Itô correction, the
controller's law against srhc_drake.exitlaw.closed_form, the hybrid switching with its witness functions,
advancing past ε-balls, bounded inputs with recovery, and the numerical variant."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace as NS

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import GOAL, INNER, OUTER
from srhc_drake.diagrams.builder import add_white_noise, build_navigation_diagram, simulate
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.scenario import load_scenario
from srhc_drake.systems.plant import StochasticPlant, ito_correction


# ------------------------------------------------------------------------------ the plant
def _sigma(x):
    return np.array([[x[0] * x[1], math.sin(x[0])], [x[1] ** 2, 2.0 + x[0]]])


def _sigma_jac(x):
    J = np.zeros((2, 2, 2))  # J[i, k, j] = dσ_ik/dx_j
    J[0, 0] = [x[1], x[0]]
    J[0, 1] = [math.cos(x[0]), 0.0]
    J[1, 0] = [0.0, 2 * x[1]]
    J[1, 1] = [1.0, 0.0]
    return J


def test_ito_correction_fd_matches_analytic_jacobian():
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = rng.normal(size=2)
        a = ito_correction(_sigma, x, _sigma_jac)
        b = ito_correction(_sigma, x)
        np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-8)
        # c_i = −½ Σ_k Σ_j ∂σ_ik/∂x_j σ_jk written out for i = 0 by hand
        s = _sigma(x)
        c0 = -0.5 * (x[1] * s[0, 0] + x[0] * s[1, 0] + math.cos(x[0]) * s[0, 1])
        assert a[0] == pytest.approx(c0, rel=1e-12)


def test_ito_correction_vanishes_for_constant_sigma():
    c = ito_correction(lambda x: np.array([[1.0, 0.3], [0.0, 2.0]]), np.array([0.4, -1.0]))
    np.testing.assert_allclose(c, 0.0, atol=1e-9)


def _gbm_final_states(ito: bool, seeds: range, n: int = 50, h: float = 0.01, T: float = 1.0):
    """Final states of n independent 1-D paths of dx = x dW (Itô) or dx = x ∘ dW (Stratonovich),
    simulated as one n-dimensional plant with σ(x) = diag(x), x(0) = 1."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(
        StochasticPlant(
            n,
            n,
            sigma=lambda x: np.diag(x),
            sigma_jacobian=lambda x: np.einsum("ik,ij->ikj", np.eye(n), np.eye(n)),
            ito=ito,
            x0=np.ones(n),
        )
    )
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
    builder.Connect(zero.get_output_port(), plant.u_port)
    _, gain = add_white_noise(builder, n, h)
    builder.Connect(gain.get_output_port(), plant.w_port)
    diagram = builder.Build()
    out = []
    for seed in seeds:
        sim = Simulator(diagram)
        ctx = sim.get_mutable_context()
        ctx.SetAccuracy(1e-8)
        diagram.SetRandomContext(ctx, RandomGenerator(seed))
        sim.Initialize()
        sim.AdvanceTo(T)
        out.append(plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector())
    return np.concatenate(out)


def test_plant_realizes_ito_not_stratonovich():
    """dx = x dW, x0 = 1: the Itô mean is E[x(1)] = 1; the Stratonovich solution x0·e^{W}
    has mean e^{1/2} ≈ 1.649. Held noise integrated by an ODE solver gives Stratonovich; the
    plant's correction −½ x must give Itô. Tolerances: 3 standard errors of the sample mean."""
    ito = _gbm_final_states(True, range(10))
    strat = _gbm_final_states(False, range(10, 20))
    for sample, mean in ((ito, 1.0), (strat, math.exp(0.5))):
        se = sample.std(ddof=1) / math.sqrt(sample.size)
        assert abs(sample.mean() - mean) < 3 * se, (sample.mean(), mean, se)
    se = math.hypot(
        ito.std(ddof=1) / math.sqrt(ito.size), strat.std(ddof=1) / math.sqrt(strat.size)
    )
    assert strat.mean() - ito.mean() > 3 * se


def test_affine_plant_has_the_derivatives_of_the_python_plant():
    """Constant σ and b(x) = A x + c go to the C++ AffineSystem; its ẋ must equal the Python
    realization's b(x) + u + σ w at random states and inputs (non-diagonal σ, m ≠ n)."""
    rng = np.random.default_rng(5)
    n, m = 3, 2
    A, c, s = rng.normal(size=(n, n)), rng.normal(size=n), rng.normal(size=(n, m))
    x0 = rng.normal(size=n)
    plants = [
        StochasticPlant(n, m, sigma=s, drift=(A, c), x0=x0),
        StochasticPlant(n, m, sigma=s, drift=lambda x: A @ x + c, x0=x0),
    ]
    assert plants[0].is_affine and not plants[1].is_affine
    for _ in range(3):
        x, u, w = rng.normal(size=n), rng.normal(size=n), rng.normal(size=m)
        xdots = []
        for plant in plants:
            ctx = plant.CreateDefaultContext()
            np.testing.assert_array_equal(ctx.get_continuous_state_vector().CopyToVector(), x0)
            ctx.SetContinuousState(x)
            plant.u_port.FixValue(ctx, u)
            plant.w_port.FixValue(ctx, w)
            np.testing.assert_array_equal(plant.x_port.Eval(ctx), x)
            xdots.append(plant.EvalTimeDerivatives(ctx).CopyToVector())
        np.testing.assert_allclose(xdots[0], A @ x + c + u + s @ w, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(xdots[1], xdots[0], rtol=1e-12, atol=1e-12)


def test_plant_validates_arguments():
    with pytest.raises(InputError, match="sigma"):
        StochasticPlant(2, 2, sigma=np.ones((3, 2)))
    with pytest.raises(InputError, match="sigma"):
        StochasticPlant(2, 3, sigma=1.0)
    with pytest.raises(InputError, match="n"):
        StochasticPlant(0, 1, sigma=1.0)


# ----------------------------------------------------------------------- hand-made scenes
@pytest.fixture(scope="module")
def free_scene():
    """paper_fig2 without obstacles and a straight 4-domain plan to the goal."""
    sc = dataclasses.replace(load_scenario("paper_fig2"), obstacles=[])
    s, g = sc.start_array, sc.goal_array
    pts = [s + (g - s) * j / 4 for j in range(1, 5)]
    doms = [NS(center=p, eps=0.2, R=1.5) for p in pts]
    return sc, doms


def test_controller_output_is_the_exit_law(free_scene):
    sc, doms = free_scene
    for variant, M in (("exact", None), ("paper", None), ("bounded", 3.0)):
        nav = build_navigation_diagram(sc, controller=variant, M=M, plan=doms)
        ctx = nav.diagram.CreateDefaultContext()
        pctx = nav.plant.GetMyContextFromRoot(ctx)
        cctx = nav.controller.GetMyContextFromRoot(ctx)
        d = doms[0]
        for x in ([-2.9, -2.1], [-1.5, -2.8], [-2.0, -2.2]):
            pctx.SetContinuousState(np.array(x))
            u = nav.controller.u_port.Eval(cctx)
            want = ep.control(np.array(x), d.center, d.eps, d.R, s=1.0, variant=variant, M=M)
            np.testing.assert_allclose(u, want, rtol=1e-12, atol=1e-14)
            cmd = nav.controller.command_port.Eval(cctx)  # [u, ½ uᵀ a⁻¹ u], a = I
            np.testing.assert_array_equal(cmd[:2], u)
            assert cmd[2] == pytest.approx(0.5 * want.dot(want), rel=1e-12)
        # beyond the outer sphere (met only while the outer exit is isolated) the bounded law
        # is its value on the sphere, continued radially; the unbounded laws are undefined (NaN)
        x = d.center + np.array([0.6, 0.8]) * d.R * (1 + 1e-6)
        pctx.SetContinuousState(x)
        u = nav.controller.u_port.Eval(cctx)
        if variant == "bounded":
            y = d.center + np.array([0.6, 0.8]) * d.R * (1 - 1e-12)
            want = ep.control(y, d.center, d.eps, d.R, s=1.0, variant=variant, M=M)
            np.testing.assert_allclose(u, want, rtol=1e-9)
        else:
            assert np.all(np.isnan(u))


def test_exact_run_switches_on_every_sphere(free_scene):
    sc, doms = free_scene
    r = simulate(sc, 4, controller="exact", plan=doms, t_max=60.0)
    ms = r.markov
    assert r.termination == GOAL
    assert [s.domain for s in ms.segments] == [0, 1, 2, 3]
    assert all(s.exit == INNER for s in ms.segments)
    assert r.max_switch_deviation < 1e-6
    for s in ms.segments:  # every exit state on its ε-sphere, inside the domain throughout
        assert abs(np.linalg.norm(s.x_exit - s.center) - s.eps) < 1e-6
        assert s.r_max < s.R
        assert s.energy > 0 and s.dwell > 0
    for a, b in zip(ms.segments, ms.segments[1:]):  # Dirac renewal kernel: no jump
        assert b.t_entry == a.t_exit
        np.testing.assert_array_equal(b.x_entry, a.x_exit)
    np.testing.assert_allclose(ms.segments[0].x_entry, sc.start_array)
    # the energy of the run is the integral of ½ uᵀ a⁻¹ u along the logged controls (a = I);
    # trapezoid over integrator steps, so a loose relative tolerance
    rate = 0.5 * np.sum(r.u**2, axis=1)
    approx = float(np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(r.t)))
    assert ms.energy == pytest.approx(approx, rel=0.05)
    assert ms.arrival_time == pytest.approx(r.t[-1])


def test_same_seed_same_run_and_seeds_differ(free_scene):
    sc, doms = free_scene
    a = simulate(sc, 11, plan=doms, t_max=2.0)
    b = simulate(sc, 11, plan=doms, t_max=2.0)
    c = simulate(sc, 12, plan=doms, t_max=2.0)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.markov.to_dict() == b.markov.to_dict()
    assert not np.array_equal(a.x[-1], c.x[-1])


def test_advances_past_balls_already_reached():
    """Domain 1's ε-ball contains domain 0's whole ε-sphere: at the switch on N_0 the state is
    already inside it, so the planner passes it at once (a zero-dwell segment, as the batch
    engine records it) and the run goes on in domain 2."""
    sc = dataclasses.replace(load_scenario("paper_fig2"), obstacles=[])
    sc = dataclasses.replace(sc, start=[-1.2, 0.0], goal=[0.0, 0.0])
    doms = [
        NS(center=np.array([-0.8, 0.0]), eps=0.1, R=1.0),
        NS(center=np.array([-0.75, 0.0]), eps=0.3, R=1.2),
        NS(center=np.array([0.0, 0.0]), eps=sc.goal_tolerance, R=1.5),
    ]
    r = simulate(sc, 2, plan=doms, t_max=60.0)
    segs = r.markov.segments
    assert r.termination == GOAL
    assert [s.domain for s in segs] == [0, 1, 2]
    assert segs[1].dwell == 0.0 and segs[1].energy == 0.0
    assert np.linalg.norm(segs[1].x_exit - segs[1].center) < segs[1].eps
    assert segs[2].t_entry == segs[0].t_exit


def test_bounded_inputs_recover_after_outer_exits():
    """With a small penalty M the bounded law leaves through outer spheres (Section VI); each
    outer exit is recorded on its R-sphere, the planner replans from the exit state (recovery)
    and the run goes on. If a recovery replan is impossible (the exit state too close to an
    obstacle for the planner) the run ends there as an outer exit, with the reason."""
    sc = load_scenario("paper_fig2")
    nav = build_navigation_diagram(sc, controller="bounded", M=1.0, log_controls=True)
    r = simulate(sc, 0, nav=nav, t_max=60.0)
    ms = r.markov
    # u logged at every step equals u evaluated after the run from the Markov string's segments
    # (what simulate does without a u logger), across the recoveries
    np.testing.assert_array_equal(r.u, nav.controller.controls(ms.segments, r.t, r.x))
    outer = [i for i, s in enumerate(ms.segments) if ms.segments[i].exit == OUTER]
    assert r.recoveries >= 1 and ms.recoveries == r.recoveries
    assert len(outer) == r.recoveries + (1 if r.failure else 0)
    assert outer[0] < len(ms.segments) - 1  # the run went on after the first outer exit
    for i in outer:
        s = ms.segments[i]
        assert abs(np.linalg.norm(s.x_exit - s.center) - s.R) < 1e-6
    assert (r.termination == OUTER) == bool(r.failure)
    assert ms.min_clearance > 0  # an outer exit is not a collision: every R_i is below clearance


def test_numerical_variant_runs_on_wind_2d():
    sc = load_scenario("wind_2d")
    r = simulate(sc, 0, t_max=1.5)
    assert np.all(np.isfinite(r.u))
    assert r.max_switch_deviation < 1e-6
    assert r.markov.segments and r.markov.segments[0].domain == 0


def test_outer_exit_with_unbounded_inputs_ends_the_run(free_scene):
    """The h-transformed process never reaches the outer sphere, so the event cannot be provoked
    by simulation; its callback is called directly on a state on the outer sphere: the segment
    closes as an outer exit and the run ends (ReachedTermination)."""
    from pydrake.systems.framework import EventStatus

    sc, doms = free_scene
    nav = build_navigation_diagram(sc, controller="exact", plan=doms)
    ctx = nav.diagram.CreateDefaultContext()
    d = doms[0]
    x = d.center + np.array([d.R, 0.0])
    nav.plant.GetMyContextFromRoot(ctx).SetContinuousState(x)
    cctx = nav.controller.GetMyContextFromRoot(ctx)
    # the merged witness min(w_in, w_out) is 0 there and its event dispatches to the outer exit
    assert nav.controller._switch_value(cctx) == pytest.approx(0.0, abs=1e-12)
    status = nav.controller._on_switch(cctx, None, cctx.get_mutable_state())
    assert status.severity() == EventStatus.Severity.kReachedTermination
    ms = nav.controller.final_markov_string(cctx)
    assert ms.termination == OUTER and ms.segments[-1].exit == OUTER
    np.testing.assert_allclose(ms.segments[-1].x_exit, x)


def test_outer_exit_in_the_goal_ball_ends_the_run_at_the_goal():
    """An outer exit (bounded law, recoveries) at a state already in the goal ball: the run has
    arrived (the batch engines count a recovery, then the goal). Hand-made: the active domain's
    outer sphere passes through the goal ball and the state lies there, on that sphere. Both
    systems' witness handlers end the run, the controller with termination goal (the segment
    closed on the outer sphere), not the planner's error "the receding horizon returned no
    domains" (a recovery from the goal ball has nothing to plan)."""
    from pydrake.systems.framework import EventStatus

    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.plan_sources import Horizon

    sc = load_scenario("paper_fig2")
    nav = build_navigation_diagram(sc, controller="bounded", M=1.0)
    g, tol = sc.goal_array, sc.goal_tolerance
    x = g + np.array([0.5 * tol, 0.0])
    d0 = Domain(x + np.array([0.3, 0.0]), 0.3, 0.05, index=0)
    goal = Domain(g.copy(), 0.4, tol, index=1, is_goal=True)
    ctx = nav.diagram.CreateDefaultContext()
    nav.plant.GetMyContextFromRoot(ctx).SetContinuousState(x)
    pctx = nav.planner.GetMyMutableContextFromRoot(ctx)
    pctx.get_mutable_abstract_state(0).set_value(Horizon((d0, goal), g, tol))
    cctx = nav.controller.GetMyContextFromRoot(ctx)
    terminated = EventStatus.Severity.kReachedTermination
    after = {}
    for system, sctx in ((nav.planner, pctx), (nav.controller, cctx)):
        assert system._switch_value(sctx) == pytest.approx(0.0, abs=1e-12)  # on the R-sphere
        root = ctx.Clone()  # the handler writes the state after the event here
        state = system.GetMyMutableContextFromRoot(root).get_mutable_state()
        assert system._on_switch(sctx, None, state).severity() == terminated
        after[system] = state.get_abstract_state(0).get_value()
    assert after[nav.planner].recoveries == 1
    mode = after[nav.controller]
    ms = nav.controller.markov_string(mode)
    assert ms.termination == GOAL and ms.recoveries == 1 and mode.outer_exits == 1
    assert [s.exit for s in ms.segments] == [OUTER]
    assert ms.arrival_time == ms.segments[-1].t_exit
