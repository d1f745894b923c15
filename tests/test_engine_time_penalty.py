"""The batch engine with a time penalty q (issue 17): generalised Fleming identity, mean exit time
of the h-transform with killing, no outer exits, the bounded law's exact outer-exit probability,
both kernels the same paths, q = 0 the same paths as without it."""

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.engine import api as E
from srhc_drake.exitlaw import closed_form as ep

K_SE = 4.0  # statistical tolerance in standard errors (fixed seeds)


def _one_domain(n, eps, R, r0):
    c = np.zeros(n)
    x0 = np.zeros(n)
    x0[0] = r0
    return [E.make_domain(c, R, eps)], x0, c


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("q", [10.0, 50.0])
def test_fleming_identity_exit_time_and_no_outer_exit(n, q):
    """E[qτ + ∫½uᵀa⁻¹u dt] = −log ψ(x₀) (within K_SE standard errors and 2 %), E[τ] = −∂_q log ψ
    (within K_SE standard errors), no outer exit (s = 0.1, ε = 0.05, R = 0.5, r₀ = 0.4)."""
    s, eps, R = 0.1, 0.05, 0.5
    dom, x0, c = _one_domain(n, eps, R, 0.4)
    b = E.simulate_batch(dom, x0, n_paths=3000, seed=11, s=s, time_penalty=q)
    assert b.outer.sum() == 0 and b.goal.all()
    J = q * b.t_end + b.energy
    J_cv = q * b.t_end + b.energy + b.seg_martingale[:, 0]  # zero-mean control variate added
    j_ex = float(ep.cost_to_go(x0, c, eps, R, q=q, s=s))
    for est in (J, J_cv):
        se = est.std() / math.sqrt(est.size)
        assert abs(est.mean() - j_ex) < K_SE * se + 1e-12
        assert abs(est.mean() / j_ex - 1) < 0.02
    t_ex = float(ep.mean_exit_time(x0, c, eps, R, q=q, s=s))
    se = b.t_end.std() / math.sqrt(b.n_paths)
    assert abs(b.t_end.mean() - t_ex) < K_SE * se


@pytest.mark.parametrize("n", [2, 3])
def test_kernels_give_the_same_paths_with_q(n):
    dom, x0, _ = _one_domain(n, 0.05, 0.5, 0.3)
    for variant, M in (("exact", None), ("bounded", 3.0)):
        a = E.simulate_batch(
            dom, x0, n_paths=64, seed=2, s=0.1, time_penalty=5.0, variant=variant, M=M
        )
        g = E.simulate_batch(
            dom,
            x0,
            n_paths=64,
            seed=2,
            s=0.1,
            time_penalty=5.0,
            variant=variant,
            M=M,
            kernel="general",
        )
        for f in ("termination", "t_end", "n_steps", "seg_x_exit", "seg_energy", "seg_martingale"):
            assert np.array_equal(getattr(a, f), getattr(g, f), equal_nan=True), f


def test_q_zero_is_todays_engine():
    dom, x0, _ = _one_domain(2, 0.05, 0.5, 0.3)
    a = E.simulate_batch(dom, x0, n_paths=64, seed=4, s=0.1)
    b = E.simulate_batch(dom, x0, n_paths=64, seed=4, s=0.1, time_penalty=0.0)
    for f in ("termination", "t_end", "n_steps", "seg_x_exit", "seg_energy", "seg_martingale"):
        assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True), f
    assert b.meta["time_penalty"] == 0.0


@pytest.mark.parametrize("n", [2, 3])
def test_bounded_law_outer_exit_frequency_is_the_closed_form(n):
    """p_out = e^(−M) ψ_out/ψ_M (the h-transform with killing) against the outer-exit frequency
    (K_SE binomial standard errors), and E[qτ + energy] = −log ψ_M(x₀) (outer exits pay their
    running cost; the terminal cost M of an outer exit is added to the estimate)."""
    s, eps, R, q = 0.1, 0.05, 0.5, 2.0
    dom, x0, c = _one_domain(n, eps, R, 0.3)
    M = float(ep.cost_to_go(x0, c, eps, R, q=q, s=s)) - 1.0  # makes the outer exit likely
    p = float(ep.bounded_outer_exit_probability(x0, c, eps, R, M, q=q, s=s))
    assert 0.05 < p < 0.95
    b = E.simulate_batch(dom, x0, n_paths=3000, seed=5, s=s, variant="bounded", M=M, time_penalty=q)
    f = b.outer.mean()
    assert abs(f - p) < K_SE * math.sqrt(p * (1 - p) / b.n_paths)
    J = q * b.t_end + b.energy + M * b.outer
    j_ex = float(ep.cost_to_go(x0, c, eps, R, q=q, s=s, variant="bounded", M=M))
    assert abs(J.mean() - j_ex) < K_SE * J.std() / math.sqrt(J.size)


def test_time_penalty_input_errors():
    dom, x0, _ = _one_domain(2, 0.05, 0.5, 0.3)
    for variant in ("paper", "none"):
        with pytest.raises(InputError, match="time_penalty"):
            E.simulate_batch(dom, x0, n_paths=4, s=0.1, variant=variant, time_penalty=1.0)
    with pytest.raises(InputError, match="q"):
        E.simulate_batch(dom, x0, n_paths=4, s=0.1, time_penalty=-1.0)
