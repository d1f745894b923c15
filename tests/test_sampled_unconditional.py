"""The a-priori unconditional bound and the liveness bound of the sampled-data design
(srhc_drake.sampled.radial_chain, docs/sampled_data.md §8), checked against Monte Carlo of the
sampled law itself (the design's numba kernel, exact Gaussian samples)."""

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.sampled import commands
from srhc_drake.sampled.radial_chain import domain_chain

# one 2-D domain, s = 1, 20 Hz, u_max = 4: a sample reaches r_top = R + 0.35 (the "obstacle
# distance" here) often enough to be measured
EPS, R, N_DIM, S2, U_MAX, DT, TOP = 0.2, 1.0, 2, 1.0, 4.0, 0.05, 1.35


def _mc(runs, periods, entry, seed):
    """(lost fraction, fraction not switched after each t) by the design's own command."""
    M = commands.penalty_for_input_bound(EPS, R, N_DIM, s=1.0, u_max=U_MAX)
    params = np.array([0.0, 0.0, EPS, R, S2, M, U_MAX, TOP])
    rng = np.random.default_rng(seed)
    x = np.zeros((runs, N_DIM))
    x[:, 0] = entry
    alive = np.ones(runs, bool)
    lost = np.zeros(runs, bool)
    alive_at = np.empty(periods + 1)
    alive_at[0] = 1.0
    u = np.empty(N_DIM)
    for t in range(periods):
        idx = np.flatnonzero(alive)
        for i in idx:
            commands.sampled_control_point(x[i], params, u)
            x[i] += u * DT
        x[idx] += math.sqrt(S2 * DT) * rng.standard_normal((idx.size, N_DIM))
        r = np.linalg.norm(x[idx], axis=1)
        gone = r > TOP
        lost[idx[gone]] = True
        alive[idx[gone | (r <= EPS)]] = False
        alive_at[t + 1] = np.mean(alive | lost)
    return lost.mean(), alive_at, M


def test_chain_bounds_monte_carlo_of_the_sampled_law():
    runs, periods, entry = 4000, 120, 0.9
    p_lost, alive_at, M = _mc(runs, periods, entry, seed=7)
    ch = domain_chain(
        eps=EPS,
        R=R,
        n=N_DIM,
        s2=S2,
        M=M,
        u_max=U_MAX,
        dt=DT,
        entry=entry,
        periods=periods,
        obstacle_gaps=[TOP],
        cells=240,
    )
    se = math.sqrt(max(p_lost, 1 / runs) * (1 - p_lost) / runs)
    assert p_lost > 5 * se  # measurable: the test can fail
    assert p_lost <= ch.lost + 3 * se
    assert ch.lost <= 3 * p_lost  # and the bound is not vacuous
    for t in (5, 20, 60):
        st = math.sqrt(alive_at[t] * (1 - alive_at[t]) / runs) + 1 / runs
        assert alive_at[t] <= ch.timeout(t) + 3 * st
    # the collision term adds to the lost one and stays a probability
    assert ch.lost <= ch.risk <= 1.0


def test_finer_grid_tightens_and_entry_extremes():
    kw = dict(
        eps=EPS, R=R, n=N_DIM, s2=S2, M=3.0, u_max=U_MAX, dt=DT, periods=200, obstacle_gaps=[TOP]
    )
    a = domain_chain(entry=0.9, cells=120, **kw)
    b = domain_chain(entry=0.9, cells=480, **kw)
    assert b.lost <= a.lost * (1 + 1e-9)
    assert domain_chain(entry=EPS, **kw).risk == 0.0
    assert domain_chain(entry=TOP + 0.1, **kw).risk == 1.0


def test_bad_domain_input():
    with pytest.raises(InputError):
        domain_chain(
            eps=1.0,
            R=0.5,
            n=2,
            s2=1.0,
            M=3.0,
            u_max=1.0,
            dt=0.01,
            entry=0.7,
            periods=10,
            obstacle_gaps=[2.0],
        )
    with pytest.raises(InputError):
        domain_chain(eps=0.1, R=0.5, n=2, s2=1.0, M=3.0, u_max=1.0, dt=0.01, entry=0.3, periods=10)


def test_rho_interval_bounds_hold_the_engine_law():
    """ρ̄ of every cell bounds |r − ‖u‖Δ| of the numba kernel at points of the cell (r = R
    itself excluded: with M = M_CAP the law's size overflows there and the saturation returns
    0, on a set of probability zero)."""
    from srhc_drake.sampled.radial_chain import _rho_bound

    for n, M in ((2, 2.5), (3, 1.2), (3, 700.0)):
        grid = np.concatenate([np.linspace(EPS, R, 41), np.linspace(R, TOP, 11)[1:]])
        rho = _rho_bound(grid, 40, EPS, R, n, S2, M, U_MAX, DT)
        params = np.array([0.0] * n + [EPS, R, S2, M, U_MAX, TOP])
        u = np.empty(n)
        for j in range(grid.size - 1):
            for r in np.linspace(grid[j], grid[j + 1], 7)[1:]:
                if r == R:
                    continue
                x = np.zeros(n)
                x[0] = r
                commands.sampled_control_point(x, params, u)
                assert abs(r - np.linalg.norm(u) * DT) <= rho[j] + 1e-12
    assert ep.BOUNDED is not None
