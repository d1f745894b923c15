"""Tests of the ground robot (srhc_drake/robots/unicycle.py, docs/robots.md §1): the look-ahead map and
its inverse, the actuator limits mapped to a bound on ‖u‖, the Itô form of the noise model, the
footprint through the inflated world, and the Drake vehicle's look-ahead point following the
point robot's path for the same noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
from srhc_drake.robots.unicycle import (
    UnicycleParams,
    UnicyclePlant,
    UnicycleVehicle,
    axle_from_look_ahead,
    footprint_clearance,
    look_ahead_inverse,
    look_ahead_jacobian,
    look_ahead_point,
)
from srhc_drake.scenario import load_scenario


def test_inverse_map_and_jacobian():
    rng = np.random.default_rng(1)
    for _ in range(50):
        th, ell = rng.uniform(-4, 4), rng.uniform(0.05, 2.0)
        u = rng.normal(size=2)
        vw = look_ahead_inverse(th, ell, u)
        np.testing.assert_allclose(look_ahead_jacobian(th, ell) @ vw, u, rtol=0, atol=1e-12)
        # J is the derivative of p along (v, ω): finite differences of p(q)
        q = np.array([rng.normal(), rng.normal(), th])
        h = 1e-6
        dq = h * np.array([vw[0] * math.cos(th), vw[0] * math.sin(th), vw[1]])
        fd = (look_ahead_point(q + dq, ell) - look_ahead_point(q - dq, ell)) / (2 * h)
        np.testing.assert_allclose(fd, u, rtol=0, atol=1e-6)
    np.testing.assert_allclose(
        look_ahead_point(axle_from_look_ahead([1, 2], 0.7, 0.3), 0.3), [1, 2]
    )


@pytest.mark.parametrize(
    "params",
    [
        UnicycleParams(look_ahead=0.25, v_max=1.5, omega_max=4.0),  # ℓω_max = 1 binds
        UnicycleParams(look_ahead=0.5, v_max=1.5, omega_max=4.0),  # v_max binds
        UnicycleParams(look_ahead=0.25, wheel_radius=0.05, half_track=0.15, wheel_speed_max=30.0),
    ],
)
def test_speed_bound_is_the_largest_disc_inside_the_limits(params):
    b = params.speed_bound()
    assert math.isfinite(b) and b > 0
    th = np.linspace(-math.pi, math.pi, 721)
    # every command on the circle ‖u‖ = bound, at every heading, meets the limits ...
    for phi in np.linspace(0, 2 * math.pi, 73):
        u = b * np.array([math.cos(phi), math.sin(phi)])
        assert all(params.within_limits(*look_ahead_inverse(t, params.look_ahead, u)) for t in th)
    # ... and 1 % more violates them at some heading (the bound is the largest such radius)
    u = 1.01 * b * np.array([1.0, 0.0])
    assert not all(params.within_limits(*look_ahead_inverse(t, params.look_ahead, u)) for t in th)


def test_params_reject_bad_values():
    with pytest.raises(InputError, match="look_ahead"):
        UnicycleParams(look_ahead=0.0)
    with pytest.raises(InputError, match="v_max"):
        UnicycleParams(v_max=-1.0)


def _ito_step_mean(correct: bool, n: int, seed: int):
    """Mean of (p(q + Δq) − p(q))/dt over n Euler–Maruyama steps of the vehicle's Itô SDE
    dq = G(θ)[(v, ω) dt + J⁻¹σ dW] with the command (v, ω) = J⁻¹u (+ (s²/2ℓ, 0) if ``correct``)."""
    rng = np.random.default_rng(seed)
    s, ell, dt, th = 0.8, 0.3, 1e-3, 0.9
    u = np.array([0.4, -0.2])
    q = np.array([0.0, 0.0, th])
    vw = look_ahead_inverse(th, ell, u) + (np.array([s * s / (2 * ell), 0.0]) if correct else 0.0)
    dW = rng.normal(scale=math.sqrt(dt), size=(n, 2))
    Jinv = np.linalg.inv(look_ahead_jacobian(th, ell))
    dn = (s * dW) @ Jinv.T  # (dv, dω) increments
    dv = vw[0] * dt + dn[:, 0]
    dth = vw[1] * dt + dn[:, 1]
    Q = np.stack([q[0] + dv * math.cos(th), q[1] + dv * math.sin(th), th + dth], axis=1)
    dp = (look_ahead_point(Q, ell) - look_ahead_point(q, ell)) / dt
    return dp.mean(axis=0), dp.std(axis=0, ddof=1) / math.sqrt(n), u, s * s / (2 * ell)


def test_ito_form_of_the_noise_model():
    """docs/robots.md §1: read in Itô's sense the vehicle noise needs +s²/(2ℓ) on v for p to have
    drift u; without it p drifts by −s²/(2ℓ)(cos θ, sin θ). Measured within 4 SE, and the
    uncorrected step is off by far more."""
    mean, se, u, c = _ito_step_mean(True, 400_000, 7)
    assert np.all(np.abs(mean - u) <= 4 * se)
    mean0, se0, _, _ = _ito_step_mean(False, 400_000, 8)
    off = mean0 - u
    np.testing.assert_allclose(
        off, -c * np.array([math.cos(0.9), math.sin(0.9)]), atol=float(4 * se0.max())
    )
    assert np.linalg.norm(off) > 20 * se0.max()


def test_saturation_meets_the_limits():
    P = UnicycleParams(v_max=1.0, omega_max=3.0, wheel_speed_max=25.0)
    plant = UnicyclePlant(P, 1.0, [0, 0, 0])
    rng = np.random.default_rng(3)
    for _ in range(200):
        v, w = plant.saturate(*(rng.normal(size=2) * 5))
        assert P.within_limits(v, w)


@pytest.fixture(scope="module")
def fig2():
    return load_scenario("paper_fig2")


def test_inflated_world(fig2):
    m = 0.45
    inf = fig2.inflated(m)
    assert inf.workspace.radius == pytest.approx(fig2.workspace.radius - m)
    np.testing.assert_allclose(inf.obstacle_radii, fig2.obstacle_radii + m)
    # a body in B(p, m) is free in the original world whenever p is free in the inflated one
    rng = np.random.default_rng(2)
    P = rng.uniform(-9, 9, size=(4000, 2))
    free = inf.clearance(P) >= 0
    ang = rng.uniform(0, 2 * math.pi, size=P.shape[0])
    edge = P + m * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    assert np.all(fig2.clearance(edge[free]) >= -1e-12)
    with pytest.raises(InputError, match="start"):
        fig2.inflated(1.3)  # the start (−3, −3) is then inside the grown obstacle at (−2, −2)


def test_vehicle_look_ahead_point_follows_the_point_robot(fig2):
    """ṗ = J(θ)J(θ)⁻¹(u + σw) = u + σw holds path by path for the held noise, so with the same
    seed the vehicle's p and the point plant switch at the same times and states, up to the
    integrators' error control (accuracy 1e-8). The body keeps the clearance that p keeps in the
    inflated world."""
    from srhc_drake.planning.plan_selection import plan_scenario

    P = UnicycleParams()
    inf = fig2.inflated(P.footprint_margin)
    plan = plan_scenario(inf)
    veh = build_navigation_diagram(
        inf, plan=plan.domains, plant=UnicycleVehicle.from_scenario(inf, P)
    )
    pt = build_navigation_diagram(inf, plan=plan.domains)
    a, b = simulate(inf, 0, nav=veh), simulate(inf, 0, nav=pt)
    assert a.termination == b.termination == "goal"
    assert len(a.markov.segments) == len(b.markov.segments)
    for sa, sb in zip(a.markov.segments, b.markov.segments, strict=True):
        assert abs(sa.t_exit - sb.t_exit) < 1e-3
        np.testing.assert_allclose(sa.x_exit, sb.x_exit, atol=1e-3)
    assert a.pose is not None and a.pose.shape == (len(a.t), 3)
    np.testing.assert_allclose(look_ahead_point(a.pose, P.look_ahead), a.x, atol=1e-9)
    body = footprint_clearance(fig2, a.pose, P.body_radius)
    assert np.all(body >= inf.clearance(a.x) - 1e-9)
    assert body.min() > 0


def test_sampled_vehicle_look_ahead_point_is_the_held_point_robot(fig2):
    """At 100 Hz the command u_k is held over each period and the adapter keeps evaluating
    J(θ(t))⁻¹u_k between samples, so ṗ = u_k + σw holds path by path (docs/robots.md,
    § Sampled): the vehicle's samples are the point plant's for the same seed (the model the
    batch engine's sampled mode simulates), up to the integrator's error alone: the gap shrinks
    in proportion to the integrator's target accuracy (the point plant is affine between noise
    updates, so its own steps are exact). Commands stay within the speed bound (no saturation)."""
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import Simulator

    from srhc_drake.diagrams.sampled import build_sampled_diagram, simulate_sampled
    from srhc_drake.sampled.design import design_for_rate

    P = UnicycleParams(look_ahead=0.1, body_radius=0.1, v_max=10.0, omega_max=100.0)
    inf = fig2.inflated(P.footprint_margin)
    d = design_for_rate(inf, 100.0, P.speed_bound(), t_max=20.0)
    veh = build_sampled_diagram(inf, design=d, plant=UnicycleVehicle.from_scenario(inf, P))
    pt = build_sampled_diagram(inf, design=d)
    a, b = simulate_sampled(inf, 0, nav=veh), simulate_sampled(inf, 0, nav=pt)
    assert a.termination == b.termination == "goal"
    assert a.samples == b.samples and abs(a.markov.arrival_time - b.markov.arrival_time) < 1e-9
    np.testing.assert_allclose(a.sample_x, b.sample_x, atol=1e-3)
    assert a.max_u <= P.speed_bound() * (1 + 1e-9)
    np.testing.assert_allclose(look_ahead_point(a.pose, P.look_ahead), a.x, atol=1e-9)

    def samples(nav, target):  # 0.2 s (20 periods) with the integrator at ``target``
        nav.controller.reset()
        sim = Simulator(nav.diagram)
        nav.diagram.SetRandomContext(sim.get_mutable_context(), RandomGenerator(0))
        sim.get_mutable_integrator().set_target_accuracy(target)
        sim.Initialize()
        sim.AdvanceTo(0.2)
        return nav.sample_logger.FindLog(sim.get_context()).data().T

    ref = samples(pt, 1e-6)
    gap = [np.abs(samples(veh, tol) - ref).max() for tol in (1e-4, 1e-6)]
    assert 0 < gap[1] < gap[0] / 20  # the integrator's error, not a different model
