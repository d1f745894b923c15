"""The batch engine's sampled-data mode: exact paths between samples, switching, recovery,
saturation, and the risk bound against Monte Carlo."""

import math

import numpy as np
import pytest

from srhc_drake.engine.sampled import COLLISION, GOAL, OUTER, simulate_design, simulate_sampled
from srhc_drake.planning.domains import Domain
from srhc_drake.sampled import commands
from srhc_drake.sampled import design as sd
from srhc_drake.scenario import scenario_from_yaml
from tests.scenes import SMALL_SCENE

# one goal domain beside a large obstacle; σ = 0.5 I
CENTER = np.array([0.0, 0.0])
DOM = Domain(CENTER, 1.0, 0.15)
OBST = (np.array([[0.0, 2.0]]), np.array([0.9]))  # 0.1 from the outer sphere
S, U_MAX, RATE, T = 0.5, 3.0, 10.0, 0.6


def _law(R_shell):
    M = commands.penalty_for_input_bound(DOM.eps, DOM.R, 2, s=S, u_max=U_MAX)
    return np.array([[*CENTER, DOM.eps, DOM.R, S * S, M, U_MAX, R_shell]]), M


def _reference(x0, law, n_paths, fine, rng):
    """Fine-grid reference of the held-command process (numpy): each period cut into `fine`
    exact Gaussian steps; obstacle hits and outer crossings by the radial bridge test on each
    fine step (independent of the engine's chord-plane test)."""
    dt = 1.0 / RATE
    h = dt / fine
    X = np.tile(x0, (n_paths, 1))
    alive = np.ones(n_paths, bool)
    hit = np.zeros(n_paths, bool)
    crossed = np.zeros(n_paths, bool)
    goal = np.zeros(n_paths, bool)
    U = np.empty((n_paths, 2))
    o, rho = OBST[0][0], OBST[1][0]
    for _k in range(int(round(T * RATE))):
        r = np.linalg.norm(X - CENTER, axis=1)
        goal |= alive & (r <= DOM.eps)
        alive &= ~goal
        for i in np.nonzero(alive)[0]:
            commands.sampled_control_row(X, i, CENTER, DOM.eps, DOM.R, S * S, law[0, 5], U_MAX, U)
        for _ in range(fine):
            X1 = X + U * h + S * math.sqrt(h) * rng.standard_normal(X.shape)
            d0 = np.linalg.norm(X - o, axis=1) - rho
            d1 = np.linalg.norm(X1 - o, axis=1) - rho
            u = rng.random(n_paths)
            p = np.where((d0 > 0) & (d1 > 0), np.exp(-2 * d0 * d1 / (S * S * h)), 1.0)
            hit |= alive & (u < p)
            y0 = DOM.R - np.linalg.norm(X - CENTER, axis=1)
            y1 = DOM.R - np.linalg.norm(X1 - CENTER, axis=1)
            q = np.where((y0 > 0) & (y1 > 0), np.exp(-2 * y0 * y1 / (S * S * h)), 1.0)
            crossed |= alive & (y0 > 0) & (rng.random(n_paths) < q)
            alive &= ~hit
            X = np.where(alive[:, None], X1, X)
    goal |= alive & (np.linalg.norm(X - CENTER, axis=1) <= DOM.eps)  # the sample at t_max
    alive &= ~goal
    return hit, crossed, goal, X, alive


def test_between_samples_matches_a_fine_step_reference():
    """Collision and outer-crossing frequencies and the final state within 3 SE of a 40-step
    reference per period (the engine: one exact Gaussian increment and one bridge test)."""
    x0 = np.array([0.0, 0.85])
    law, _ = _law(1.5)
    N = 6000
    res = simulate_sampled(
        [DOM], x0, rate_hz=RATE, n_paths=N, seed=3, law=law, shell=0.5, s=S, t_max=T, obstacles=OBST
    )
    hit, crossed, goal, X, alive = _reference(x0, law, N, 40, np.random.default_rng(4))
    for name, a, b in (
        ("collision", res.termination == COLLISION, hit),
        ("outer crossing", res.outer_crossed, crossed),
        ("goal", res.termination == GOAL, goal),
    ):
        pa, pb = a.mean(), b.mean()
        se = math.sqrt(pa * (1 - pa) / N + pb * (1 - pb) / N)
        assert 0.02 < pb < 0.98, name  # a frequency that can disagree
        assert abs(pa - pb) <= 3 * se, (name, pa, pb, se)
    # the state at t_max of the runs still going (timeouts): mean and spread per coordinate
    ea = res.seg_x_exit[np.arange(N), res.n_segments - 1][res.timeout]
    eb = X[alive]
    for k in range(2):
        se = math.sqrt(ea[:, k].var() / len(ea) + eb[:, k].var() / len(eb))
        assert abs(ea[:, k].mean() - eb[:, k].mean()) <= 3 * se
        va, vb = ea[:, k].var(), eb[:, k].var()
        se_v = math.sqrt(2 * va**2 / len(ea) + 2 * vb**2 / len(eb))
        assert abs(va - vb) <= 3 * se_v


def test_risk_bound_holds_where_it_is_not_vacuous():
    """A weak law (u_max = 1) at 10 Hz, starting at the outer sphere on the side of an obstacle
    0.35 away: collisions well above zero, below the proven bound K·p_step (< 1) and below the
    mean ledger (the bound at each sample's own distance)."""
    u_max, gap, T_run = 1.0, 0.35, 0.6
    M = commands.penalty_for_input_bound(DOM.eps, DOM.R, 2, s=S, u_max=u_max)
    law = np.array([[*CENTER, DOM.eps, DOM.R, S * S, M, u_max, DOM.R]])
    obst = (np.array([[0.0, DOM.R + gap + 0.9]]), np.array([0.9]))
    N = 4000
    res = simulate_sampled(
        [DOM],
        np.array([0.0, 0.95]),
        rate_hz=RATE,
        n_paths=N,
        seed=5,
        law=law,
        shell=0.0,
        s=S,
        t_max=T_run,
        obstacles=obst,
        cover=(gap, 0.0),
    )
    K = int(round(T_run * RATE))
    bound = K * sd.period_risk([gap], None, v=u_max, s2=S * S, dt=1 / RATE, n=2)
    coll = res.termination == COLLISION
    assert 0 < bound < 1
    assert coll.sum() >= 40  # well above zero
    assert np.mean(coll & ~res.uncovered) <= bound
    assert coll.mean() <= bound
    se = res.ledger.std() / math.sqrt(N)
    assert coll.mean() <= res.ledger.mean() - 3 * se  # the ledger bound holds, with room
    # the ledger stopped at 1 (docs/sampled_data.md §5) still bounds it
    ell = np.minimum(res.ledger, 1.0) + (res.ledger >= 1.0)
    assert coll.mean() <= ell.mean() - 3 * ell.std() / math.sqrt(N) and ell.mean() < bound
    assert res.uncovered.any()  # no shell: samples do get closer than the buffer


# ----------------------------------------------------------------------------- the design
@pytest.fixture(scope="module")
def small():
    sc = scenario_from_yaml(SMALL_SCENE)
    design = sd.design_for_rate(sc, 50.0, 4.0, t_max=20.0)
    return sc, design


def test_design_mode_switches_at_samples_and_saturates(small):
    sc, design = small
    res = simulate_design(sc, design, 400, 1)
    assert res.goal.mean() > 0.95
    dt = 1 / design.rate_hz
    for p in range(50):
        ns = res.n_segments[p]
        doms = res.seg_domain[p, :ns]
        assert np.all(np.diff(doms) >= 1)  # forward only (zero-dwell passes skip indices)
        for s in range(ns - 1 if res.goal[p] else ns - 1):
            t = res.seg_t_exit[p, s]
            assert abs(t / dt - round(t / dt)) < 1e-6  # switches happen at sample times
            d = design.plan.domains[doms[s]]
            assert np.linalg.norm(res.seg_x_exit[p, s] - d.center) <= d.eps
    # the path touches ε-balls between samples more often than the controller switches
    assert res.eps_touches.sum() > (res.n_segments - 1).sum()
    assert res.u_peak.max() <= design.u_max * (1 + 1e-12)


def test_sampled_markov_strings_pass_the_per_run_checks(small):
    """The engine's Markov strings of the design (switch samples in the closed ε-balls, the
    bridge verdict on collisions) pass every check of srhc_drake.planning.verdicts with sampled=True and the
    certificate's V; read on the spheres they fail; a collided run fails collision_free."""
    from srhc_drake.planning.verdicts import check_run

    sc, design = small
    res = simulate_design(sc, design, 60, 1)
    V = design.value_function(sc)
    assert design.certificate(sc)["(19s)"].holds
    for i in range(res.n_paths):
        ms = res.markov_string(i)
        assert ms.energy == pytest.approx(res.energy[i], rel=1e-12)
        v = check_run(ms, scenario=sc, V=V, sampled=True)
        assert v.all_hold == bool(res.goal[i]), v.table()
    assert not check_run(res.markov_string(0), scenario=sc, V=V).inner_exits.holds
    # a run of the weak law next to an obstacle collides: its string says so
    M = commands.penalty_for_input_bound(DOM.eps, DOM.R, 2, s=S, u_max=1.0)
    law = np.array([[*CENTER, DOM.eps, DOM.R, S * S, M, 1.0, DOM.R]])
    obst = (np.array([[0.0, DOM.R + 0.35 + 0.9]]), np.array([0.9]))
    hit = simulate_sampled(
        [DOM],
        np.array([0.0, 0.95]),
        rate_hz=RATE,
        n_paths=200,
        seed=5,
        law=law,
        s=S,
        t_max=0.6,
        obstacles=obst,
    )
    i = int(np.flatnonzero(hit.termination == COLLISION)[0])
    ms = hit.markov_string(i)
    assert ms.termination == "collision" and ms.segments[-1].exit == "collision"
    v = check_run(ms, V=V, goal=CENTER, goal_tolerance=DOM.eps, sampled=True)
    assert v.collision_free.holds is False and v.collision_free.info["source"] == "events"


def test_naive_row_breaks_the_bound_and_leaves_its_domains(small):
    """Failing case of saturation and recovery: the exact law held at the rate exceeds u_max by
    orders of magnitude and ends runs outside their domains; the design does neither."""
    from srhc_drake.planning.plan_selection import plan_scenario

    sc, design = small
    naive = simulate_design(sc, design, 400, 1, mode="naive", plan=plan_scenario(sc))
    res = simulate_design(sc, design, 400, 1)
    assert naive.u_peak.max() > 50 * design.u_max
    assert (naive.termination == OUTER).sum() >= 5
    assert (res.termination == OUTER).sum() == 0
    assert res.recovery_episodes.sum() > 0  # the design's samples do reach the shell ...
    assert res.lost.mean() < 0.05  # ... and come back


def test_recovery_shell_width_decides_lost(small):
    """Without a shell every recovery sample is lost; with the design's shell few are."""
    sc, design = small
    lost0 = simulate_design(sc, design, 300, 2, shell=0.0).lost.mean()
    lost1 = simulate_design(sc, design, 300, 2).lost.mean()
    assert lost0 > 0.3 and lost1 < lost0 / 5


def test_state_dependent_drift_substeps_error():
    """b(x) = −x (an Ornstein–Uhlenbeck plant), command ≈ 0 (saturated at 10⁻¹²), 5 Hz for 1 s:
    one piece per period has the Euler mean (1 − Δ)^5 = 0.328, 8 SE off the exact e^(−1); 16 pieces
    per period agree with the exact mean and variance (1 − e^(−2))/2 within 3 SE."""
    far = Domain(np.array([50.0, 50.0]), 100.0, 0.01)
    A = -np.eye(2)
    N = 20000
    means = {}
    for sub in (1, 16):
        r = simulate_sampled(
            [far],
            np.array([1.0, 0.0]),
            rate_hz=5.0,
            n_paths=N,
            seed=7,
            mode="naive",
            u_max=1e-12,
            s=1.0,
            drift=(A, np.zeros(2)),
            substeps=sub,
            t_max=1.0,
        )
        assert r.timeout.all()
        xT = r.seg_x_exit[:, 0]
        means[sub] = (xT[:, 0].mean(), xT[:, 0].std() / math.sqrt(N), xT[:, 1].var())
    exact, var = math.exp(-1.0), (1 - math.exp(-2.0)) / 2
    m1, se1, _ = means[1]
    assert abs(m1 - exact) > 3 * se1  # the frozen-drift error is visible at one piece ...
    assert abs(m1 - 0.8**5) <= 3 * se1  # ... and is the Euler error of the mean
    m16, se16, v16 = means[16]
    assert abs(m16 - exact) <= 3 * se16
    assert abs(v16 - var) <= 3 * var * math.sqrt(2 / N)


def test_visit_ledger_bounds_the_lost_runs(small):
    """P(lost) ≤ E[Σ over the shell entries of e^(−λ_i (R_i + w − r_entry))] (docs/sampled_data.md
    §6), on the small scene with a narrow shell (w = 0.15, lost ≈ 1 %): the mean visit ledger
    lies above the lost fraction by more than 3 SE; with λ taken 6 × too large (no
    supermartingale) the same paths (the ledger draws no random numbers) break it."""
    sc, design = small
    N = 1500
    lam = np.array(design.shell_rate)
    res = simulate_design(sc, design, N, 2, shell=0.15)
    fake = simulate_design(sc, design, N, 2, shell=0.15, shell_rate=6 * lam)
    assert np.array_equal(res.lost, fake.lost) and res.recovery_episodes.sum() > N
    p = res.lost.mean()
    se = math.sqrt(p * (1 - p) / N)
    v, se_v = res.visit_ledger.mean(), res.visit_ledger.std() / math.sqrt(N)
    assert 0.002 < p and p + 3 * math.hypot(se, se_v) < v < 1
    vf, se_f = fake.visit_ledger.mean(), fake.visit_ledger.std() / math.sqrt(N)
    assert vf + 3 * math.hypot(se, se_f) < p
