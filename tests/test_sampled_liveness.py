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
from srhc_drake.scenario import load_scenario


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
    for repair in (False, True):  # the energy-optimal law (q = 0), not the scene's rate q
        d = design_for_rate(sc, 100.0, 10.0, t_max=20.0, seed=0, repair=repair, q=0.0)
        res = simulate_design(sc, d, 300, 1)
        out[repair] = float(np.mean(res.termination == TIMEOUT))
        if repair:
            assert res.collision.sum() == 0
            bound = d.unconditional["timeout"]
            se = math.sqrt(out[True] * (1 - out[True]) / 300)
            assert out[True] <= bound + 3 * se  # the stated bound holds
    assert out[False] > 0.9
    assert out[True] < 0.15


def test_sphere_world_3d_default_design_at_100_hz_is_live():
    """The shipped scene at 100 Hz, u_max 10, t_max 20 s (the CLI's defaults): its default design
    holds the time-penalised law of ``controller.rate_time_penalty`` = 5 and is live, B stated;
    the energy-optimal design (q = 0, the default before) is not (docs/sampled_data.md §9:
    P(time-out) ≤ 0.987 stated, 701 of 1000 runs timed out). 200 runs of the live design, seed 1:
    no time-out, no collision (10⁴ runs measured 0 and 0)."""
    from srhc_drake.engine.sampled import TIMEOUT, simulate_design

    sc = load_scenario("sphere_world_3d")
    d = design_for_rate(sc, 100.0, 10.0, t_max=20.0)
    assert d.time_penalty == 5.0
    un = d.unconditional
    assert un["live"] and un["timeout"] <= 1e-3
    assert 0 < un["B"] < 1e-6
    res = simulate_design(sc, d, 200, 1)
    assert res.collision.sum() == 0 and int(np.sum(res.termination == TIMEOUT)) == 0
    from srhc_drake.analysis.checks.plan_check import design_lines

    line = next(x for x in design_lines(d) if x.startswith("unconditional"))
    assert "time penalty q = 5" in line and "NOT LIVE" not in line  # what srhc plan prints


def test_rate_time_penalty_is_the_q_at_a_rate_only():
    """``controller.rate_time_penalty`` is q at a rate (settings, design), continuous time keeps
    ``time_penalty``, and a q given (``--time-penalty``) is q everywhere, 0 included."""
    from srhc_drake.scenario.settings import ControlSettings

    sc = load_scenario("sphere_world_3d")
    assert sc.controller.time_penalty == 0.0 and sc.controller.rate_time_penalty == 5.0
    assert sc.controller.sampled_time_penalty == 5.0
    cont = ControlSettings.resolve(sc)
    assert cont.time_penalty == 0.0 and cont.apply(sc) is sc
    at_rate = ControlSettings.resolve(sc, rate=100.0)
    assert at_rate.time_penalty == 5.0
    assert at_rate.apply(sc).controller.time_penalty == 5.0
    given = ControlSettings.resolve(sc, rate=100.0, time_penalty=0.0)
    assert given.time_penalty == 0.0
    assert given.apply(sc).controller.sampled_time_penalty == 0.0
    assert sc.with_time_penalty(2.0).controller.sampled_time_penalty == 2.0
    assert load_scenario("paper_fig2").controller.sampled_time_penalty == 0.0


@pytest.mark.parametrize(
    "controller",
    [
        "{variant: exact, M: 2.0, rate_time_penalty: -1.0}",
        "{variant: exact, M: 2.0, rate_time_penalty: .nan}",
        "{variant: paper, M: 2.0, rate_time_penalty: 1.0}",
    ],
)
def test_bad_rate_time_penalty_names_its_field(tmp_path, controller):
    from srhc_drake.core.errors import InputError
    from tests.scenes import SMALL_SCENE

    p = tmp_path / "s.yaml"
    p.write_text(
        SMALL_SCENE.replace("controller: {variant: exact, M: 2.0}", f"controller: {controller}")
    )
    with pytest.raises(InputError) as e:
        load_scenario(p)
    assert e.value.field == "controller.rate_time_penalty"


@pytest.mark.parametrize("live", [True, False])
def test_a_rate_study_of_a_design_that_is_not_live_is_not_certified(live):
    """``srhc montecarlo --rate`` and ``srhc sensing`` at a rate: no collision, no time-out and the
    certificate holding are not enough; a design whose stated time-out bound is above the target
    fails the verdict."""
    from srhc_drake.analysis.studies.certification import RateStudyResult

    un = {"live": live, "timeout": 2e-4 if live else 0.5, "liveness_target": 1e-3, "B": 1e-6}
    doc = {
        "sampled": {"runs": 100, "collisions": 0, "timeouts": 0, "verdicts": {"fails": {}}},
        "certificate": {"holds": True},
        "design": {"unconditional": un},
    }
    from srhc_drake.analysis.studies.sensing_result import SensingStudyResult

    batch = {"runs": 100, "collisions": 0, "timeouts": 0, "outer_exits": 3}
    sensing = {
        "sensing_plan": {"reached_goal": True, "certified": True},
        "sensing_batch": batch,
        "design": {"unconditional": un},
    }  # ``srhc sensing`` at a rate
    for v in (
        RateStudyResult(doc=doc).verdict,
        SensingStudyResult(doc=sensing, sampled=True).verdict,
    ):
        assert v.holds is live
        if not live:
            assert any("not live" in r and "not certified" in r for r in v.reasons)
            assert v.exit_status == 1
