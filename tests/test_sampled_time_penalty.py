"""The time penalty at a control rate (issue 24, item 5; docs/sampled_data.md §10): the sampled
command of the time-penalised bounded law against the continuous-time law at the sample point
(one home: the law table of srhc_drake/exitlaw/time_penalty.py), the command-interval bounds of
the radial chain, the Drake sampled controller against the batch engine's kernel, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.exitlaw.time_penalty import penalised_table
from srhc_drake.sampled import commands, runtime
from srhc_drake.sampled import design as sd
from srhc_drake.sampled.commands import M_CAP
from srhc_drake.sampled.penalised import command_interval, inward_penalty

U_MAX = 10.0


def _row(c, eps, R, s2, M, q, w=0.3):
    """A point_params row: (c, ε, R, s², M, u_max, R + w, 1, law table)."""
    tab = penalised_table(eps, R, len(c), s2, q, M)
    return np.concatenate([c, [eps, R, s2, M, U_MAX, R + w, 1.0], tab])


def _law(x, c, eps, R, s2, M, q):
    """The continuous-time bounded law of (L − q)ψ = 0 (Bessel closed form), saturated at u_max."""
    u = ep.control(x, c, eps, R, s=math.sqrt(s2), variant="bounded", M=M, q=q)
    big = float(np.max(np.abs(u)))  # at M = M_CAP and r = R, ‖u‖² would overflow
    if not big > 0:
        return u
    d = u / big
    size = big * float(np.linalg.norm(d))
    return d / np.linalg.norm(d) * min(size, U_MAX)


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("q", [0.5, 3.0, 20.0])
def test_sampled_command_is_the_continuous_law_at_the_sample(n, q):
    rng = np.random.default_rng(7)
    c, eps, R, s2 = rng.normal(size=n), 0.15, 1.2, 0.8
    for M in (M_CAP, inward_penalty(eps, R, n, s2, q) + 1.0):
        row = _row(c, eps, R, s2, M, q)
        u = np.empty(n)
        for r in np.r_[
            eps * (1 + 1e-12), np.linspace(eps, R, 41)[1:-1], R * (1 - 1e-9), R * (1 - 1e-12)
        ]:
            e = rng.normal(size=n)
            x = c + r * e / np.linalg.norm(e)
            code = commands.sampled_control_point(x, row, u)
            assert code == 0
            ref = _law(x, c, eps, R, s2, M, q)
            # the law table's tolerance (1e-9 relative to κ + n/r, time_penalty.TABLE_TOLERANCE)
            scale = s2 * (math.sqrt(2 * q / s2) + n / r) * r
            assert np.linalg.norm(u - ref) <= 1e-8 * scale, (r, u, ref)


def test_beyond_the_outer_sphere_the_command_is_the_recovery_pull():
    c, eps, R, s2, q = np.zeros(2), 0.2, 1.0, 1.0, 3.0
    row = _row(c, eps, R, s2, M_CAP, q, w=0.3)
    u = np.empty(2)
    assert commands.sampled_control_point(np.array([0.0, 1.1]), row, u) == 1
    assert np.allclose(u, [0.0, -U_MAX], rtol=0, atol=1e-12)
    assert commands.sampled_control_point(np.array([0.0, 1.5]), row, u) == 2  # lost
    assert np.allclose(u, [0.0, -U_MAX], rtol=0, atol=1e-12)


def test_zero_table_row_is_the_q0_kernel_bit_for_bit():
    c, eps, R, s2, M = np.array([0.3, -0.2]), 0.1, 1.0, 1.0, 4.0
    X = np.array([[0.9, 0.1], [0.3, 0.6], [0.31, -0.2], [2.0, 0.0]])
    tab = np.zeros((1, 1))
    for i in range(X.shape[0]):
        U0, U1 = np.empty((1, 2)), np.empty((1, 2))
        a = commands.sampled_control_row(X[i : i + 1], 0, c, eps, R, s2, M, U_MAX, U0)
        b = commands.sampled_control_row_q(X[i : i + 1], 0, c, eps, R, s2, M, U_MAX, tab, 0, U1)
        assert a == b and np.array_equal(U0, U1)


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("M_kind", ["cap", "low"])
def test_command_interval_contains_the_law_on_every_cell(n, M_kind):
    """The monotone bounds of sampled/penalised.py hold the inward size m(r) of u_M at dense
    points of each cell, including M below M_in (the law turns outward near R) and cells at the
    spheres."""
    eps, R, s2, q = 0.14, 1.3, 1.0, 3.0
    M = M_CAP if M_kind == "cap" else 0.5 * inward_penalty(eps, R, n, s2, q)
    grid = np.linspace(eps, R, 61)
    lo, hi = command_interval(grid[:-1], grid[1:], eps, R, n, s2, q, M)
    assert np.all(lo <= hi)
    c = np.zeros(n)
    e = np.r_[1.0, np.zeros(n - 1)]
    outward = 0
    for j in range(grid.size - 1):
        for f in np.linspace(0.0, 1.0, 9):
            r = grid[j] + f * (grid[j + 1] - grid[j])
            u = ep.control(c + r * e, c, eps, R, s=1.0, variant="bounded", M=M, q=q)
            m = -float(u[0])  # inward size
            assert lo[j] - 1e-9 * abs(m) <= m <= hi[j] + 1e-9 * abs(m), (j, r, m, lo[j], hi[j])
            outward += m < 0
    assert (outward > 0) == (M_kind == "low")  # below M_in the law points outward near R


# ------------------------------------------------------------------ the design and the engines
@pytest.fixture(scope="module")
def fig2q():
    from srhc_drake.scenario import load_scenario

    return load_scenario("paper_fig2").with_time_penalty(3.0)


@pytest.fixture(scope="module")
def design_q(fig2q):
    return sd.design_for_rate(fig2q, 100.0, U_MAX)


def test_design_takes_the_scenarios_time_penalty(design_q, fig2q):
    d = design_q
    assert d.time_penalty == 3.0 and d.law_tables.shape[0] == len(d.plan.domains)
    assert d.to_dict()["time_penalty"] == 3.0
    assert d.point_params.shape[0] == len(d.plan.domains)
    for k, dom in enumerate(d.plan.domains):  # the design's command is the law at the sample
        x = dom.center + 0.5 * (dom.eps + dom.R) * np.array([0.6, 0.8])
        ref = _law(x, dom.center, dom.eps, dom.R, 1.0, d.M[k], 3.0)
        assert np.allclose(runtime.command(d, k, x), ref, rtol=1e-8, atol=1e-9)
    u = d.unconditional
    assert u["B"] < 1e-3 and u["live"]


def test_drake_controller_commands_are_the_batch_engines(design_q, fig2q):
    """Two Drake runs of the design: at every sample the held command equals the batch engine's
    kernel (sampled_control_row_q on the design's tables, the active domain by the same rule)."""
    from srhc_drake.diagrams.sampled import simulate_sampled

    d = design_q
    C = np.array([dom.center for dom in d.plan.domains])
    checked = 0
    for seed in (0, 1):
        r = simulate_sampled(fig2q, seed, design=d, t_max=10.0)
        assert r.markov.termination == "goal"
        i = 0
        for k in range(r.sample_t.size - 1):
            x = np.ascontiguousarray(r.sample_x[k])
            if runtime.reached_goal(d, x):
                break
            i = runtime.advance(d, i, x)
            j = int(np.searchsorted(r.t, r.sample_t[k], side="right"))
            if j >= r.t.size or r.t[j] > r.sample_t[k + 1] + 1e-12:
                continue
            U = np.empty((1, 2))
            dom = d.plan.domains[i]
            lp = d.law_params[i]
            commands.sampled_control_row_q(
                x.reshape(1, 2), 0, C[i], dom.eps, dom.R, lp[4], lp[5], lp[6], d.tables, i, U
            )
            assert np.array_equal(U[0], r.u[j]), (k, U[0], r.u[j])
            checked += 1
    assert checked > 100


def test_arrival_times_of_drake_and_batch_agree(design_q, fig2q):
    """Kolmogorov–Smirnov: 12 Drake runs against 4000 batch runs of the same design (different
    random streams); p > 0.001."""
    from scipy.stats import ks_2samp

    from srhc_drake.diagrams.sampled import simulate_sampled
    from srhc_drake.engine.sampled import simulate_design

    res = simulate_design(fig2q, design_q, 4000, 3)
    assert res.collision.sum() == 0
    batch = res.t_end[res.termination == 0]
    drake = [simulate_sampled(fig2q, 100 + s, design=design_q, t_max=20.0) for s in range(12)]
    t = np.array([r.markov.segments[-1].t_exit for r in drake])
    assert ks_2samp(t, batch).pvalue > 1e-3


def test_bad_input_names_the_field(fig2q, design_q):
    from srhc_drake.engine.sampled import simulate_design

    with pytest.raises(InputError, match="time_penalty"):
        sd.design_for_rate(fig2q, 100.0, U_MAX, q=-1.0)
    with pytest.raises(InputError, match="time_penalty"):
        sd.design_for_rate(fig2q, 100.0, U_MAX, q=float("nan"))
    with pytest.raises(InputError, match="law_tables"):
        simulate_design(fig2q, design_q, 2, 0, law_tables=np.zeros((1, 5)))
    with pytest.raises(InputError, match="law_tables"):
        simulate_design(
            fig2q, design_q, 2, 0, law_tables=np.full(design_q.law_tables.shape, np.nan)
        )


def test_cli_montecarlo_at_a_rate_takes_the_time_penalty(capsys):
    from srhc_drake.cli.main import main

    assert main(["montecarlo", "paper_fig2", "--rate", "100", "--time-penalty", "-1",
                 "--runs", "5"]) == 2  # fmt: skip
    assert "--time-penalty" in capsys.readouterr().err
