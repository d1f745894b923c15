"""The aerial robot's plant (srhc_drake/robots/quadrotor.py): with zero wind its derivatives are those of
Drake's QuadrotorPlant at random states and rotor commands; the wind enters as force / m on the
acceleration of the centre of mass only; hover holds still."""

from __future__ import annotations

import numpy as np
from pydrake.examples import QuadrotorPlant

from srhc_drake.robots.quadrotor import WindQuadrotorPlant


def _drake_derivatives(plant, s, u):
    ctx = plant.CreateDefaultContext()
    ctx.SetContinuousState(s)
    plant.get_input_port(0).FixValue(ctx, u)
    return plant.EvalTimeDerivatives(ctx).CopyToVector()


def test_zero_wind_matches_quadrotor_plant():
    ref = QuadrotorPlant()
    ours = WindQuadrotorPlant(ref, wind_sigma=1.0)
    rng = np.random.default_rng(4)
    for _ in range(40):
        s = rng.normal(size=12)
        s[3:6] = rng.uniform(-1.2, 1.2, size=3)  # away from the pitch singularity at ±π/2
        u = rng.uniform(0.0, 4.0, size=4)
        ctx = ours.CreateDefaultContext()
        ctx.SetContinuousState(s)
        ours.u_port.FixValue(ctx, u)
        ours.wind_port.FixValue(ctx, np.zeros(3))
        mine = ours.EvalTimeDerivatives(ctx).CopyToVector()
        np.testing.assert_allclose(mine, _drake_derivatives(ref, s, u), rtol=1e-10, atol=1e-10)


def test_wind_is_a_force_on_the_centre_of_mass():
    p = WindQuadrotorPlant()
    rng = np.random.default_rng(5)
    s = rng.normal(size=12)
    u = rng.uniform(0, 3, size=4)
    w = np.array([0.3, -0.2, 0.5])
    d = p.derivatives(s, u, w) - p.derivatives(s, u, np.zeros(3))
    np.testing.assert_allclose(d[6:9], w / p.m, atol=1e-12)
    np.testing.assert_allclose(np.delete(d, [6, 7, 8]), 0.0, atol=1e-12)
    hover = p.derivatives(np.zeros(12), np.full(4, p.hover_thrust), np.zeros(3))
    np.testing.assert_allclose(hover, 0.0, atol=1e-12)


def test_velocity_loop_tracks_a_command_and_its_bandwidth_grows_with_q_v():
    from pydrake.systems.analysis import Simulator

    from srhc_drake.robots.quadrotor import QuadrotorVehicle, VelocityLQR

    p = WindQuadrotorPlant()
    bw = [VelocityLQR(p, q_v=q).bandwidth() for q in (1.0, 10.0, 100.0)]
    assert bw[0] < bw[1] < bw[2]

    class _Start:  # a 3-D start for the factory
        n = 3
        start_array = np.array([0.0, 0.0, 1.0])

    v = QuadrotorVehicle(q_v=10.0, wind_sigma=0.0).build(_Start())
    ctx = v.CreateDefaultContext()
    v_c = np.array([0.5, -0.3, 0.2])
    v.u_port.FixValue(ctx, v_c)
    v.w_port.FixValue(ctx, np.zeros(3))
    sim = Simulator(v, ctx)
    sim.AdvanceTo(3.0)
    s = v.q_port.Eval(ctx)
    np.testing.assert_allclose(s[6:9], v_c, atol=1e-2)  # ṗ → v_c within a few time constants
    assert np.all(np.abs(s[3:6]) < 0.05)  # level again once the velocity is reached
