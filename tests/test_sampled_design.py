"""The sampled-data design: input bound, excursion bounds, buffers, switching, recovery, saturation."""

import dataclasses
import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.sampled import commands, runtime
from srhc_drake.sampled import design as sd
from srhc_drake.scenario import scenario_from_yaml
from tests.scenes import SMALL_SCENE


@pytest.fixture(scope="module")
def design():
    sc = scenario_from_yaml(SMALL_SCENE)
    return sd.design_for_rate(sc, 50.0, 4.0, t_max=10.0)


# ------------------------------------------------------------------ saturation
def test_saturate_projects_onto_the_ball_and_keeps_small_commands():
    u = np.array([[3.0, 4.0], [0.3, -0.4], [0.0, 0.0]])
    out = commands.saturate(u, 2.0)
    np.testing.assert_allclose(np.linalg.norm(out[0]), 2.0, rtol=1e-15)
    np.testing.assert_allclose(out[0] / np.linalg.norm(out[0]), [0.6, 0.8], rtol=1e-15)
    np.testing.assert_array_equal(out[1:], u[1:])


def test_saturation_is_needed_the_exact_law_exceeds_u_max_near_the_outer_sphere(design):
    """Failing case: the unbounded exact law breaks ‖u‖ ≤ u_max; the sampled command never does."""
    d = design.plan.domains[0]
    s = math.sqrt(design.s2)
    r = np.linspace(d.eps, d.R * (1 - 1e-6), 400)
    X = d.center + r[:, None] * np.array([1.0, 0.0])
    u_exact = ep.control(X, d.center, d.eps, d.R, s=s)
    assert np.linalg.norm(u_exact, axis=1).max() > 10 * design.u_max
    X_all = d.center + np.linspace(0.01, d.R + 2 * design.shell, 800)[:, None] * np.array(
        [0.6, 0.8]
    )
    norms = [np.linalg.norm(runtime.command(design, 0, x)) for x in X_all]
    assert max(norms) <= design.u_max * (1 + 1e-12)
    # the bound is attained (M chosen from u_max, not smaller): at the outer sphere ‖u‖ ≈ u_max
    assert max(norms) >= 0.999 * design.u_max


def test_penalty_inverts_the_bounded_input_bound():
    M = commands.penalty_for_input_bound(0.2, 1.5, 2, s=1.0, u_max=10.0)
    assert ep.bounded_input_bound(0.2, 1.5, 2, s=1.0, M=M) <= 10.0
    assert ep.bounded_input_bound(0.2, 1.5, 2, s=1.0, M=M * (1 + 1e-6)) > 10.0
    with pytest.raises(InputError, match="u_max"):
        commands.penalty_for_input_bound(0.2, 1.5, 2, s=1.0, u_max=-1.0)


# ------------------------------------------------------------------ excursion bounds vs Monte Carlo
def _paths(n_paths, n_steps, dt, n, v, rng):
    """Fine-grid paths of v t + W_t (s = 1) with drift v along the first axis."""
    h = dt / n_steps
    inc = rng.standard_normal((n_paths, n_steps, n)) * math.sqrt(h)
    inc[..., 0] += v * h
    return np.cumsum(inc, axis=1)


def test_halfspace_passage_matches_monte_carlo():
    """Exact first-passage law: the fine-grid frequency (a slight undercount) within 3 SE below."""
    rng = np.random.default_rng(1)
    dt, v, D = 0.1, 2.0, 0.5
    p = sd.halfspace_passage(D, v, 1.0, dt)
    X = _paths(40000, 400, dt, 1, v, rng)
    freq = np.mean(X[..., 0].max(axis=1) >= D)
    se = math.sqrt(p * (1 - p) / X.shape[0])
    assert p - 3 * se - 0.01 * p <= freq <= p + 3 * se  # the grid misses a few crossings
    assert sd.halfspace_passage(D, v + 1, 1.0, dt) > p  # increasing in the drift


def test_ball_exit_bound_holds_and_is_not_vacuous():
    rng = np.random.default_rng(2)
    dt, v = 0.05, 1.0
    X = _paths(20000, 200, dt, 2, v, rng)
    sup = np.linalg.norm(X, axis=2).max(axis=1)
    for d in (0.6, 0.8):
        bound = sd.ball_exit_bound(d, v, 1.0, dt, 2)
        freq = np.mean(sup >= d)
        assert 0 < bound < 1
        assert freq <= bound
        assert freq > bound / 50  # a bound of the right order, not a vacuous one


# ------------------------------------------------------------------ the design
def test_design_keeps_buffer_and_shell_from_every_obstacle(design):
    sc = scenario_from_yaml(SMALL_SCENE)
    for d in design.plan.domains:
        gap = sc.clearance(d.center) - d.R
        assert gap >= design.buffer + design.shell - 1e-9
    assert design.risk_bound == pytest.approx(min(1.0, design.periods * design.step_risk))
    assert design.periods == 500
    assert len(design.M) == len(design.plan.domains)
    # the per-period bound at the worst point of a recovery ball equals the design's step risk
    worst = sd.period_risk(
        [design.buffer],
        design.buffer_workspace,
        v=design.speed,
        s2=design.s2,
        dt=design.period,
        n=2,
    )
    assert worst == pytest.approx(design.step_risk, rel=1e-12)


def test_sample_risk_decreases_with_clearance(design):
    sc = scenario_from_yaml(SMALL_SCENE)
    o = sc.obstacle_centers[0]
    rho = sc.obstacle_radii[0]
    e = np.array([0.0, -1.0])
    p = [sd.sample_risk(design, o + (rho + g) * e) for g in (0.05, 0.2, 0.4)]
    assert p[0] > p[1] > p[2] > 0


# ------------------------------------------------------------------ switching
def test_switching_at_samples_advances_past_every_ball_reached(design):
    doms = design.plan.domains
    # a sample just outside the first ε-ball: no switch (failing case)
    x_out = doms[0].center + np.array([doms[0].eps * 1.001, 0.0])
    assert runtime.advance(design, 0, x_out) == 0
    # a sample inside it: switch to the next domain
    x_in = doms[0].center + np.array([doms[0].eps * 0.5, 0.0])
    assert runtime.advance(design, 0, x_in) >= 1
    # nested ε-balls (a synthetic plan): one sample passes every ball it lies in, in one call
    from types import SimpleNamespace

    from srhc_drake.planning.domains import Domain

    nested = [
        Domain([0.0, 0.0], 2.0, 0.5),
        Domain([0.2, 0.0], 2.0, 0.5),
        Domain([0.4, 0.0], 2.0, 0.3),
        Domain([3.0, 0.0], 2.0, 0.2),
    ]
    fake = dataclasses.replace(design, plan=SimpleNamespace(domains=nested, n=2))
    assert runtime.advance(fake, 0, np.array([0.3, 0.0])) == 3
    assert runtime.advance(fake, 0, np.array([-0.3, 0.3])) == 1  # in ball 0 only
    assert not runtime.reached_goal(fake, np.array([0.3, 0.0]))
    assert runtime.reached_goal(fake, np.array([3.1, 0.0]))


# ------------------------------------------------------------------ recovery
def test_recovery_rule_in_the_shell_and_lost_beyond(design):
    d = design.plan.domains[1]
    e = np.array([0.0, 1.0])
    inside = d.center + 0.5 * d.R * e
    shell = d.center + (d.R + 0.5 * design.shell) * e
    lost = d.center + (d.R + 1.5 * design.shell) * e
    rec = runtime.recovery_domain(design, 1, shell)
    assert rec is not None and rec.R == pytest.approx(d.R + design.shell) and rec.eps == d.eps
    assert runtime.recovery_domain(design, 1, lost) is None
    # in the shell the command is the strongest pull toward the centre within the bound
    u = runtime.command(design, 1, shell)
    np.testing.assert_allclose(u, -design.u_max * e, rtol=1e-12)
    # inside, it is the bounded law itself
    u_in = ep.control(
        inside, d.center, d.eps, d.R, s=math.sqrt(design.s2), variant="bounded", M=design.M[1]
    )
    np.testing.assert_allclose(runtime.command(design, 1, inside), u_in, rtol=1e-12)
    code = commands.sampled_control_point(lost, design.law_params[1], np.empty(2))
    assert code == 2


def test_shell_pulls_at_u_max_also_where_the_law_peaks_near_eps():
    """The shell w is sized for a path pulled back at u_max; in a small domain sup‖u_M‖ = u_max is
    attained near ε and the law's own value at R is smaller (the first domain of paper_fig2 with
    obstacles grown by 0.2 m at u_max = 5: ε = 0.092, R = 0.383, ‖u_M(R)‖ = 3.5). The shell's
    command is still −u_max (x − c)/r."""
    c, eps, R, u_max = np.zeros(2), 0.092, 0.383, 5.0
    M = commands.penalty_for_input_bound(eps, R, 2, s=1.0, u_max=u_max)
    u_R = ep.control(np.array([R, 0.0]), c, eps, R, s=1.0, variant="bounded", M=M)
    assert np.linalg.norm(u_R) < 0.8 * u_max  # the law pulls weakly at its outer sphere
    X = np.array([[R * 1.1, 0.0], [0.0, -R * 1.5]])
    U = np.empty_like(X)
    for i in range(2):
        assert commands.sampled_control_row(X, i, c, eps, R, 1.0, M, u_max, U) == 1
    np.testing.assert_allclose(U, -u_max * X / np.linalg.norm(X, axis=1)[:, None], rtol=1e-12)


def test_bad_input_names_the_field():
    sc = scenario_from_yaml(SMALL_SCENE)
    with pytest.raises(InputError, match="rate_hz"):
        sd.design_for_rate(sc, 0.0, 4.0)
    with pytest.raises(InputError, match="u_max"):
        sd.design_for_rate(sc, 50.0, float("nan"))


def test_visit_escape_bound_holds_against_the_sampled_chain():
    """The per-visit escape bound e^(−λ w) of the recovery shell (docs/sampled_data.md §6) against
    the sampled radial chain with the held pull (2-D, 100 Hz, u_R = 10, s = 1, R = 1): a visit
    entered at the outer sphere ends beyond R + w no more often than the bound (within 3 SE),
    which is not vacuous; with 2.5 λ (not a supermartingale rate) the 'bound' is broken."""
    R, u_R, dt, w, N = 1.0, 10.0, 0.01, 0.1, 40_000
    lam = sd.shell_drift_rate(R, u_R, s2=1.0, dt=dt, n=2)
    assert 10.0 < lam < 2 * u_R  # below the continuous-time rate 2u_R/s² − (n − 1)/R
    rng = np.random.default_rng(7)
    X = np.tile([R * (1 + 1e-12), 0.0], (N, 1))
    up = np.zeros(N, bool)
    alive = np.ones(N, bool)
    while alive.any():
        r = np.linalg.norm(X, axis=1)
        X[alive] += -u_R * dt * X[alive] / r[alive, None] + math.sqrt(dt) * rng.standard_normal(
            (int(alive.sum()), 2)
        )
        r = np.linalg.norm(X, axis=1)
        up |= alive & (r > R + w)
        alive &= (r > R) & (r <= R + w)
    p = up.mean()
    se = math.sqrt(p * (1 - p) / N)
    bound = sd.visit_escape_bound(lam, w)
    assert 0.01 < p <= bound + 3 * se and bound < 0.5
    assert p > sd.visit_escape_bound(2.5 * lam, w) + 3 * se
