"""Liveness of the sampled-data design (issue 24, item 4): the repair of small ε-balls
(srhc_drake/sampled/liveness.py) keeps every plan condition, (19s) included, and stops the stall
it is for; the time-out bound of the sum of the domains' periods (radial_chain._sum_tail) is the
exact tail of independent laws, and holds against Monte Carlo."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from srhc_drake.sampled.design import design_for_rate
from srhc_drake.sampled.liveness import target_eps
from srhc_drake.sampled.radial_chain import _split_periods, _sum_tail
from srhc_drake.scenario.model import load_scenario


def _curve(p, L):
    return SimpleNamespace(survival=(1.0 - p) ** np.arange(L), timeout=None)


def test_sum_tail_is_the_tail_of_independent_geometric_laws():
    """Two geometric laws on 1, 2, … (P(Y > t) = (1 − p)^t): Y_1 + Y_2 − 2 is negative binomial,
    P(Y_1 + Y_2 > K) = Σ_{j > K} (j − 1) p² (1 − p)^(j − 2)."""
    p, K = 0.05, 80
    parts = [_curve(p, 400), _curve(p, 400)]
    j = np.arange(K + 1, 4000)
    exact = float(np.sum((j - 1) * p * p * (1 - p) ** (j - 2)))
    got = _sum_tail(parts, K)
    assert got == pytest.approx(exact, rel=1e-9, abs=1e-11)
    assert got >= exact  # the rounding allowance is added, never taken


def test_sum_tail_counts_a_truncated_curve_as_mass_at_infinity():
    parts = [_curve(0.5, 5)]  # U_4 = 1/16 beyond the end: never resolved
    assert _sum_tail(parts, 1000) == pytest.approx(0.5**4, rel=1e-12, abs=1e-11)


def test_split_is_valid_and_not_worse_than_an_even_split():
    parts = []
    for p in (0.02, 0.05, 0.2):
        u = (1 - p) ** np.arange(600)
        parts.append(
            SimpleNamespace(survival=u, timeout=lambda t, u=u: float(u[min(t, u.size - 1)]))
        )
    K = 300
    T = _split_periods(parts, K)
    assert T.sum() <= K and np.all(T >= 0)
    split = sum(p.timeout(t) for p, t in zip(parts, T))
    even = sum(p.timeout(K // 3) for p in parts)
    assert split <= even
    assert _sum_tail(parts, K) <= split  # the sum's tail is the tighter statement here


@pytest.fixture(scope="module")
def fig2_50():
    sc = load_scenario("paper_fig2")
    return sc, design_for_rate(sc, 50.0, 10.0, t_max=20.0, seed=0)


def test_repair_enlarges_small_balls_and_keeps_the_certificate(fig2_50):
    """At 50 Hz on paper_fig2 (s√(nΔ) = 0.2) the planned ε-balls below 0.2 are enlarged; the
    repaired plan still satisfies every condition of the certificate, (19s) proven."""
    sc, d = fig2_50
    target = target_eps(d.s2, d.period, d.n)
    assert target == pytest.approx(0.2)
    assert d.eps_repaired, "nothing was repaired"
    plain = design_for_rate(sc, 50.0, 10.0, t_max=20.0, seed=0, repair=False)
    for i, old, new in d.eps_repaired:
        assert plain.plan.domains[i].eps == old
        assert old < new <= target * (1 + 1e-12)
        assert d.plan.domains[i].eps == new
    for a, b in zip(plain.plan.domains, d.plan.domains):
        assert np.array_equal(a.center, b.center) and a.R == b.R and b.eps >= a.eps
    rep = d.certificate(sc)
    for name in ("(5)", "(14)", "(15)", "(16)", "(19)", "(19s)", "segments"):
        assert rep[name].holds, name
    assert d.to_dict()["eps_repaired"][0]["eps"] == d.eps_repaired[0][2]


def test_repair_stops_the_stall_of_sphere_world_3d():
    """sphere_world_3d at 100 Hz, u_max 10, t_max 20 s: the unrepaired design (ε = 0.033, 0.036
    against s√(nΔ) = 0.121) times out in most runs, the repaired one in few (300 runs each,
    seed 1; measured 994/1000 and 50/1000)."""
    from srhc_drake.engine.sampled import TIMEOUT, simulate_design

    sc = load_scenario("sphere_world_3d")
    out = {}
    for repair in (False, True):
        d = design_for_rate(sc, 100.0, 10.0, t_max=20.0, seed=0, repair=repair)
        res = simulate_design(sc, d, 300, 1)
        out[repair] = float(np.mean(res.termination == TIMEOUT))
        if repair:
            assert res.collision.sum() == 0
            bound = d.unconditional["timeout"]
            se = math.sqrt(out[True] * (1 - out[True]) / 300)
            assert out[True] <= bound + 3 * se  # the stated bound holds
    assert out[False] > 0.9
    assert out[True] < 0.15
