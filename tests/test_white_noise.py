"""srhc_drake.systems.white_noise: held white noise whose hold restarts at every switch."""

from __future__ import annotations

import math

import numpy as np

from srhc_drake.systems.white_noise import SwitchRestartedNoise


def test_holds_have_unit_intensity():
    """η/√δ on a hold of length δ: √δ·w is N(0, 1) per coordinate (mean and variance within 3
    standard errors over 4000 holds of different lengths)."""
    noise = SwitchRestartedNoise(2, 1e-3, 2)
    z = np.array(
        [
            noise.sample(11, j, 1e-3 / (1 + j % 7)) * math.sqrt(1e-3 / (1 + j % 7))
            for j in range(4000)
        ]
    ).ravel()
    assert abs(z.mean()) < 3 / math.sqrt(z.size)
    assert abs(z.var() - 1.0) < 3 * math.sqrt(2.0 / z.size)


def test_a_switch_starts_a_fresh_hold_until_the_next_grid_time():
    """At a switch at t* the held value becomes sample j + 1 scaled by 1/√δ, δ = next multiple of
    h − t*; a grid time draws hold j + 1 of length h; a switch on a grid time leaves it to the
    grid update."""
    h = 1e-3
    noise = SwitchRestartedNoise(2, h, 2)

    def switch_at(t):
        ctx = noise.CreateDefaultContext()
        noise.set_seed(ctx, 7)
        before = ctx.get_discrete_state(0).CopyToVector()
        ctx.SetTime(t)
        noise._on_switch(ctx, None, ctx.get_mutable_state())  # the handler writes the state
        return before, ctx.get_discrete_state(0).CopyToVector()

    w0, w1 = switch_at(0.4 * h)
    assert np.allclose(w0, noise.sample(7, 0, h))
    assert np.allclose(w1, noise.sample(7, 1, 0.6 * h), rtol=1e-6)
    w0, w2 = switch_at(2 * h)  # on a grid time (up to rounding): no hold of its own, or one of h
    assert np.array_equal(w2, w0) or np.allclose(w2, noise.sample(7, 1, h), rtol=1e-6)
    ctx = noise.CreateDefaultContext()
    noise.set_seed(ctx, 7)
    values = ctx.get_mutable_discrete_state()
    noise._on_grid(ctx, values)
    assert np.allclose(values.get_vector(0).CopyToVector(), noise.sample(7, 1, h))


def test_a_run_is_a_function_of_its_seed():
    """Two runs of the Drake diagram with the same seed give the same Markov string; another seed
    another one."""
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    nav = build_navigation_diagram(sc)
    a, b, c = (simulate(sc, s, nav=nav) for s in (3, 3, 4))
    assert isinstance(nav.noise, SwitchRestartedNoise)
    assert a.sim_time == b.sim_time and a.markov.to_dict() == b.markov.to_dict()
    assert a.sim_time != c.sim_time
