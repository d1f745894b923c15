"""The batch simulator of the aerial robot (srhc_drake/engine/aerial.py): a batch path is the
Drake diagram's run on the same noise (switch times, energy, termination), and so is the point
robot through the same kernel (ẋ = u + σ ξ/√h) against the Drake point plant; the tilt limit keeps a large command from flipping the
vehicle, and bad arguments name their field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.scenario import load_scenario


@pytest.fixture(scope="module")
def world():
    return load_scenario("sphere_world_3d").inflated(0.25)


def _drake_and_batch(world, path, t_max, vehicle):
    """Batch path ``path`` of stream 5 and the Drake run of its seed; their switch times."""
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.engine.aerial import drake_seed, simulate_aerial_batch
    from srhc_drake.robots.quadrotor import QuadrotorVehicle

    b = simulate_aerial_batch(
        world, 1, 5, first_path=path, vehicle=vehicle, q_v=10.0, wind_sigma=1.0, t_max=t_max
    )
    plant = QuadrotorVehicle(q_v=10.0, wind_sigma=1.0).build(world) if vehicle != "point" else None
    nav = build_navigation_diagram(world, controller="bounded", plant=plant)
    r = simulate(world, drake_seed(5, path), nav=nav, t_max=t_max)
    drake_t = [s.t_exit for s in r.markov.segments if s.exit in ("inner", "outer")]
    batch_t = b.events_t[0][np.isfinite(b.events_t[0])]
    assert len(drake_t) >= 2 and len(drake_t) == len(batch_t)
    # the same noise (SwitchRestartedNoise of seed 5 + path): both integrate the same smooth ODE
    # between noise updates, Drake's RK3 at its target accuracy 1e-4 (positions to ~1e-4 m, at
    # ~3 m/s a few 1e-5 s in a crossing time), RK4 per hold here: the switch times agree to a
    # tenth of the hold h = 1 ms (a different noise would move them by ~0.1 s)
    np.testing.assert_allclose(batch_t, drake_t, atol=1e-4)
    assert r.markov.energy == pytest.approx(float(b.energy[0]), rel=1e-3)  # RK3 at 1e-4
    return b, r


def test_batch_path_is_the_drake_run_on_the_same_noise(world):
    b, r = _drake_and_batch(world, 3, 3.0, "quadrotor")
    assert r.termination == "timeout" and b.count("timeout") == 1
    assert b.recoveries[0] == r.recoveries


def test_point_robot_is_the_drake_point_plant_on_the_same_noise(world):
    b, _ = _drake_and_batch(world, 2, 4.0, "point")
    assert np.all(b.tilt_max == 0.0)


def test_tilt_limit_keeps_the_vehicle_upright_where_the_bare_loop_flips():
    from srhc_drake.robots.quadrotor import VelocityLQR, WindQuadrotorPlant
    from srhc_drake.robots.quadrotor_kernels import (
        quadrotor_derivatives,
        tilt_cosine,
        velocity_loop,
    )

    plant = WindQuadrotorPlant()
    v_c = np.array([3.0, 0.0, 0.0])

    def worst_tilt(e_max):
        loop = VelocityLQR(plant, q_v=100.0, v_error_max=e_max)
        s, u, d, zero, h = np.zeros(12), np.empty(4), np.empty(12), np.zeros(3), 1e-3

        def f(x):
            velocity_loop(
                x, v_c, loop.K, float(loop.u_hover[0]), loop.thrust_max, e_max, math.inf, u
            )
            quadrotor_derivatives(x, u, zero, plant.params, d)
            return d.copy()

        worst = 0.0
        for _ in range(2000):
            k1 = f(s)
            k2 = f(s + h / 2 * k1)
            k3 = f(s + h / 2 * k2)
            k4 = f(s + h * k3)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            worst = max(worst, math.acos(min(1.0, tilt_cosine(s))))
        return worst, s

    flipped, _ = worst_tilt(math.inf)
    upright, s = worst_tilt(0.5)
    assert flipped > math.pi / 2  # the linear loop turns the vehicle over on a 3 m/s step
    assert upright < math.radians(35)
    np.testing.assert_allclose(s[6:9], v_c, atol=1e-2)  # and still reaches the command


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"vehicle": "boat"}, "vehicle"),
        ({"n_paths": 0}, "n_paths"),
        ({"wind_sigma": -1.0}, "wind_sigma"),
        ({"q_v": 0.0}, "q_v"),
        ({"v_error_max": 0.0}, "v_error_max"),
        ({"t_max": -1.0}, "t_max"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_arguments_name_their_field(world, kw, field):
    from srhc_drake.engine.aerial import simulate_aerial_batch

    args = {"n_paths": 1, "t_max": 0.01} | kw
    with pytest.raises(InputError) as e:
        simulate_aerial_batch(world, args.pop("n_paths"), args.pop("seed", 0), **args)
    assert e.value.field == field


def test_needs_a_3d_scenario():
    from srhc_drake.engine.aerial import simulate_aerial_batch

    with pytest.raises(InputError) as e:
        simulate_aerial_batch(load_scenario("paper_fig2"), 1, 0)
    assert e.value.field == "scenario"
