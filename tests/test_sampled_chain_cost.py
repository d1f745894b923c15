"""The per-period collision term of the radial chain (srhc_drake.sampled.radial_chain._cost,
docs/sampled_data.md §8): from a sample in cell C_j the held command is radial, so the path's
deterministic part stays within r_max = max(r_j, ρ̄_j) of the centre and only the noise must
cover the rest of the gap (the driftless passage). Checked against the exact first-passage law of
a half-plane obstacle (the largest obstacle with a given gap: every ball with that gap lies
inside it) at the design's own command, and against Monte Carlo of whole runs."""

import math

import numpy as np

from srhc_drake.sampled import commands
from srhc_drake.sampled.bounds import halfspace_passage
from srhc_drake.sampled.radial_chain import _cost, _rho_bound, domain_chain


def _grid(eps, R, top, n_in, n_out):
    return np.concatenate([np.linspace(eps, R, n_in + 1), np.linspace(R, top, n_out + 1)[1:]])


def test_radial_term_is_below_the_direction_free_one():
    """Every cell: the new term ≤ the old (drift u_max toward every obstacle from r_j), strictly
    below it somewhere; with obstacles, a workspace and with sensing (one ball term)."""
    eps, R, top, n, s2, dt, u_max = 0.2, 1.0, 1.6, 2, 1.0, 0.05, 10.0
    grid = _grid(eps, R, top, 60, 30)
    M = commands.penalty_for_input_bound(eps, R, n, s=1.0, u_max=u_max)
    rho = _rho_bound(grid, 60, eps, R, n, s2, M, u_max, dt)
    for gaps, ws, sense in (([1.6, 2.0, 2.5], 1.8, None), ((), 1.9, 1.6), ([1.7], None, None)):
        new = _cost(grid, rho, gaps, ws, sense, n, s2, dt, u_max)
        old = _cost(grid, rho, gaps, ws, sense, n, s2, dt, u_max, radial=False)
        assert np.all(new <= old)
        assert np.any(new < 0.5 * old)
        assert np.all((new >= 0) & (new <= 1))


def _exact_halfplane(r, e_sign, m, gap, s2, dt):
    """P(the path from the sample c + r e, e = e_sign·n, held command −m e, reaches the half-plane
    n·(y − c) ≥ gap within Δ): the Bachelier–Lévy law (exact for drift of either sign)."""
    y0 = e_sign * r
    return halfspace_passage(gap - y0, -e_sign * m, s2, dt)


def test_cost_covers_the_exact_passage_where_the_command_overshoots():
    """Small ε, 20 Hz, u_max 10: near ε the held command carries the sample through the centre
    (mΔ > 2r), so the path ends at |ρ| > r on the far side — toward an obstacle there. At the
    design's own command, at 6 points of every cell and from both sides, c_j must be at least
    the exact passage probability to the half-plane with the obstacle's gap. A cost evaluated at
    r_j alone (r_max = r instead of max(r, |ρ|)) fails here: the overshooting cells' exact
    passage is many times the driftless passage from r_j (asserted below, so this test can
    detect that error)."""
    eps, R, n, s2, dt, u_max = 0.05, 0.6, 2, 1.0, 0.05, 10.0
    gap = 0.8
    M = commands.penalty_for_input_bound(eps, R, n, s=1.0, u_max=u_max)
    grid = _grid(eps, R, gap, 55, 20)
    rho = _rho_bound(grid, 55, eps, R, n, s2, M, u_max, dt)
    cost = _cost(grid, rho, [gap], None, None, n, s2, dt, u_max)
    params = np.array([0.0] * n + [eps, R, s2, M, u_max, gap])
    u = np.empty(n)
    worst_ratio = 0.0  # exact / (driftless passage from r_j): > 1 where r_max = r_j undercovers
    for j in range(grid.size - 1):
        for r in np.linspace(grid[j], grid[j + 1], 7)[1:]:
            if r == R or r >= gap:
                continue
            x = np.zeros(n)
            x[0] = r
            commands.sampled_control_point(x, params, u)
            m = -u[0]  # inward size (the command is −m e, e = +x̂ here)
            for side in (1.0, -1.0):
                p = _exact_halfplane(r, side, m, gap, s2, dt)
                assert p <= cost[j] * (1 + 1e-9) + 1e-15, (j, r, side, p, cost[j])
                naive = halfspace_passage(gap - grid[j + 1], 0.0, s2, dt)
                worst_ratio = max(worst_ratio, p / naive)
    assert worst_ratio > 2.0


def _mc_halfplane(runs, periods, entry, seed, eps, R, u_max, top, gap, facing):
    """Per run, P(the continuous path reaches the half-plane n·y ≥ gap, or a sample lies beyond
    radius ``top``, within ``periods`` periods before the switch), given its samples: between two
    samples (constant held command) the path is a Brownian bridge, which crosses the level from
    y_a, y_b < gap with probability exp(−2(gap − y_a)(gap − y_b)/(s²Δ)) (exact, Rao–Blackwell).
    n = x̂ (a fixed obstacle), or with ``facing`` n = the sample's direction e_k in each period
    (the obstacle re-placed in front of every sample: the worst case the chain's per-period term,
    uniform over directions, must cover)."""
    n, s2, dt = 2, 1.0, 0.05
    M = commands.penalty_for_input_bound(eps, R, n, s=1.0, u_max=u_max)
    params = np.array([0.0, 0.0, eps, R, s2, M, u_max, top])
    rng = np.random.default_rng(seed)
    x = np.zeros((runs, n))
    x[:, 0] = entry
    alive = np.ones(runs, bool)
    safe = np.ones(runs)  # P(no crossing so far | samples)
    hit = np.zeros(runs, bool)  # a sample beyond top or in the half-plane
    u = np.empty(n)
    for _ in range(periods):
        idx = np.flatnonzero(alive)
        if idx.size == 0:
            break
        nrm = x[idx] / np.linalg.norm(x[idx], axis=1)[:, None] if facing else None
        ya = np.einsum("ij,ij->i", x[idx], nrm) if facing else x[idx, 0].copy()
        for i in idx:
            commands.sampled_control_point(x[i], params, u)
            x[i] += u * dt
        x[idx] += math.sqrt(s2 * dt) * rng.standard_normal((idx.size, n))
        yb = np.einsum("ij,ij->i", x[idx], nrm) if facing else x[idx, 0]
        cross = np.where(
            yb >= gap, 1.0, np.exp(-2 * (gap - ya) * np.maximum(gap - yb, 0) / (s2 * dt))
        )
        safe[idx] *= 1.0 - cross
        r = np.linalg.norm(x[idx], axis=1)
        out = (r > top) | (yb >= gap)
        hit[idx[out]] = True
        alive[idx[out | (r <= eps)]] = False
    value = np.where(hit, 1.0, 1.0 - safe)
    return float(value.mean()), float(value.std(ddof=1) / math.sqrt(runs)), M


def test_chain_risk_bounds_monte_carlo_collisions():
    """One 2-D domain (ε 0.2, R 1, s 1, 20 Hz, u_max 4) with a half-plane obstacle 0.35 beyond R:
    collisions within periods are frequent. The chain's risk (new term) covers the exact-bridge
    Monte Carlo frequency for a fixed obstacle and for the obstacle facing every sample (the
    chain's worst case), and is within a factor 5 of the latter (measured 0.42 against 0.11: the
    driftless passage ignores the inward pull within the period, 0.2 m here)."""
    eps, R, u_max, gap = 0.2, 1.0, 4.0, 1.35
    runs, periods, entry = 3000, 120, 0.9
    kw = dict(eps=eps, R=R, n=2, s2=1.0, u_max=u_max, dt=0.05, entry=entry, periods=periods)
    for facing, seed in ((False, 11), (True, 12)):
        p, se, M = _mc_halfplane(runs, periods, entry, seed, eps, R, u_max, gap, gap, facing)
        ch = domain_chain(obstacle_gaps=[gap], cells=240, M=M, **kw)
        assert p > 10 * se  # collisions are frequent: the test can fail
        assert p <= ch.risk + 3 * se, (facing, p, se, ch.risk)
    assert ch.risk <= 5 * p, (p, ch.risk)


def test_banded_tails_dominate_and_are_ordered():
    """Q̃ of the fine-grid computation: ≥ the full non-central χ tails of the running-max ρ̂
    (mass only moved up), nonincreasing along a row, nondecreasing down a column (rows
    stochastically ordered, so P maps nondecreasing vectors to nondecreasing ones)."""
    from srhc_drake.sampled.radial_chain import _banded_ordered, _tails

    eps, R, top, n, s2, dt, u_max = 0.2, 1.0, 1.6, 3, 1.0, 0.002, 10.0
    grid = _grid(eps, R, top, 200, 100)
    M = commands.penalty_for_input_bound(eps, R, n, s=1.0, u_max=u_max)
    rho = _rho_bound(grid, 200, eps, R, n, s2, M, u_max, dt)
    Qt = _banded_ordered(rho, grid, s2 * dt, n)
    Q = _tails(np.maximum.accumulate(rho), grid, s2 * dt, n)
    assert np.all(Qt >= Q - 1e-15)
    assert np.all(np.diff(Qt, axis=1) <= 0) and np.all(np.diff(Qt, axis=0) >= 0)
    assert np.max(Qt - Q) < 1e-15  # only the far tails moved


def test_stepped_chain_bounds_monte_carlo_and_the_per_period_chain():
    """step = 8 (k-step products, staircase survival) on the Monte Carlo case of
    test_chain_risk_bounds_monte_carlo_collisions: still ≥ the facing-obstacle frequency, and
    within 30 % of the per-period chain (the two differ by the band's far tails, the running
    maxima and the staircase; neither is below the other in general)."""
    eps, R, u_max, gap = 0.2, 1.0, 4.0, 1.35
    runs, periods, entry = 3000, 120, 0.9
    p, se, M = _mc_halfplane(runs, periods, entry, 12, eps, R, u_max, gap, gap, True)
    kw = dict(eps=eps, R=R, n=2, s2=1.0, M=M, u_max=u_max, dt=0.05, entry=entry, periods=periods)
    one = domain_chain(obstacle_gaps=[gap], cells=240, **kw)
    eight = domain_chain(obstacle_gaps=[gap], cells=240, step=8, **kw)
    assert p <= eight.risk + 3 * se, (p, se, eight.risk)
    assert 0.7 * one.risk <= eight.risk <= 1.3 * one.risk
    assert 0.7 * one.lost <= eight.lost <= 1.3 * one.lost
    assert eight.survival.size == eight.iterations + 1


def test_sum_tail_on_the_coarse_lattice_equals_the_fine_one():
    """Staircase curves on the multiples of k: the convolution on kℕ gives the fine one's tail."""
    from srhc_drake.sampled.radial_chain import _Curve, _sum_tail

    k, rng = 8, np.random.default_rng(3)
    parts = []
    for size in (10, 25, 7):
        coarse = np.concatenate([[1.0], np.sort(rng.uniform(0, 1, size))[::-1]])
        parts.append(_Curve(np.concatenate([[1.0], np.repeat(coarse[:-1], k)[1:], coarse[-1:]])))
    assert all(p.survival.size % k == 1 for p in parts)
    for K in (40, 123, 300):
        fine, coarse = _sum_tail(parts, K), _sum_tail(parts, K, step=k)
        assert abs(fine - coarse) <= 1e-10, (K, fine, coarse)
