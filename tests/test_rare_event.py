"""Rare-event estimation of the bounded law's outer-exit risk (srhc_drake.engine.rare_event,
srhc_drake.analysis.studies.rare_event): against the closed form p_out = e^(−M)(1 − g)/g_M in multiples of the SE,
against plain Monte Carlo of the same chain where it sees the event, E[W] = 1, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from srhc_drake.analysis.studies import rare_event as ar
from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import Domain
from srhc_drake.engine import rare_event as re
from srhc_drake.exitlaw import closed_form as ep

EPS, R = 0.2, 1.0


def _start(n):
    c = np.zeros(n)
    x0 = np.zeros(n)
    x0[0] = 0.6
    return x0, c


def _mean_se(v):
    v = np.asarray(v, float)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size))


@pytest.mark.parametrize("n,p", [(2, 1e-6), (3, 1e-9)])
def test_is_matches_closed_form(n, p):
    x0, c = _start(n)
    M = re.penalty_for_probability(p, x0, c, EPS, R)
    r = ar.annulus_risk(x0, c, EPS, R, M, paths=2000, seed=11)
    assert r["closed_form"] == pytest.approx(p, rel=1e-9)
    assert abs(r["estimate"] - p) <= 4.0 * r["se"]
    assert r["se"] < 0.1 * p  # resolves p: 10 % at 2000 paths
    lo, hi = r["interval"]
    assert lo < r["estimate"] < hi < r["upper"] + 2 * r["se"]
    assert r["mc_paths_needed"] == pytest.approx(3.0 / r["upper"], rel=0.01)


def test_chain_bias_is_linear_in_c_out():
    """Without extrapolation the chain overestimates p (the bias the extrapolation removes):
    at c_out = 0.01 by about 27 % at p = 1e-6, halved at c_out = 0.005."""
    x0, c = _start(2)
    M = re.penalty_for_probability(1e-6, x0, c, EPS, R)
    b = []
    for co in (0.01, 0.005):
        m, se = _mean_se(
            re.sample_annulus(
                x0, c, EPS, R, M, paths=2000, seed=3, step=re.ChainStep(c_out=co)
            ).values
        )
        b.append((m / 1e-6 - 1.0, se / 1e-6))
    assert b[0][0] > 10 * b[0][1]
    ratio_se = math.hypot(b[0][1] / b[1][0], b[0][0] * b[1][1] / b[1][0] ** 2)
    assert abs(b[0][0] / b[1][0] - 2.0) < 4 * ratio_se + 0.3


@pytest.mark.parametrize("n,p", [(2, 1e-2), (3, 2e-3)])
def test_is_matches_plain_mc_of_the_same_chain(n, p):
    x0, c = _start(n)
    M = re.penalty_for_probability(p, x0, c, EPS, R)
    mc = re.sample_annulus(x0, c, EPS, R, M, paths=40_000, seed=1, beta=0.0)
    is_ = re.sample_annulus(x0, c, EPS, R, M, paths=2000, seed=2, beta=1.0)
    m1, s1 = _mean_se(mc.values)
    m2, s2 = _mean_se(is_.values)
    assert mc.values.sum() >= 40  # plain MC sees the event
    assert abs(m1 - m2) <= 4.0 * math.hypot(s1, s2)
    assert s2 * math.sqrt(2000) < 0.1 * s1 * math.sqrt(40_000)  # IS: 10× smaller error per path


@pytest.mark.parametrize("beta,M,t_stop", [(0.5, 3.0, 1e3), (0.25, 8.0, 1e3), (1.0, 14.6, 0.01)])
def test_weights_have_mean_one(beta, M, t_stop):
    """E_Q[W] = 1: whole paths under partial tilts, and the full tilt stopped at t = 0.01 (over
    whole paths the full tilt's W is far too heavy-tailed for a standard error: its mass sits on
    the rare paths that reach the inner sphere)."""
    x0, c = _start(2)
    ps = re.sample_annulus(
        x0, c, EPS, R, M, paths=20_000, seed=9, beta=beta, step=re.ChainStep(t_stop=t_stop)
    )
    m, se = _mean_se(ps.weights)
    assert abs(m - 1.0) <= 4.0 * se
    assert se < 0.1


def test_splitting_matches_is_on_the_same_chain():
    x0, c = _start(2)
    M = re.penalty_for_probability(1e-4, x0, c, EPS, R)
    step = re.ChainStep(c_out=0.02)
    ests = [
        re.split_annulus(x0, c, EPS, R, M, paths=300, seed=k, step=step)["estimate"]
        for k in range(8)
    ]
    m1, s1 = _mean_se(ests)
    m2, s2 = _mean_se(re.sample_annulus(x0, c, EPS, R, M, paths=2000, seed=4, step=step).values)
    assert abs(m1 - m2) <= 4.0 * math.hypot(s1, s2)


def _plan(n=2):
    e = np.eye(n)[0]
    return [Domain(0.5 * e, 1.0, 0.2), Domain(1.0 * e, 1.0, 0.2), Domain(1.5 * e, 1.0, 0.2)]


def test_plan_is_matches_plain_mc():
    doms = _plan()
    x0 = np.zeros(2)
    mc = re.sample_plan(doms, x0, 4.0, paths=20_000, seed=1, beta=0.0)
    is_ = re.sample_plan(doms, x0, 4.0, paths=2000, seed=2)
    m1, s1 = _mean_se(mc.values)
    m2, s2 = _mean_se(is_.values)
    assert mc.values.sum() >= 100 and mc.stopped == 0 and is_.stopped == 0
    assert abs(m1 - m2) <= 4.0 * math.hypot(s1, s2)


def test_plan_risk_against_closed_form_range():
    doms = _plan(3)
    x0 = np.zeros(3)
    r = ar.plan_risk(doms, x0, 16.0, paths=1500, seed=5)
    lo, hi = r["theory"]
    assert 0 < lo <= hi < 1e-5
    assert lo - 4 * r["se"] <= r["estimate"] <= hi + 4 * r["se"]
    assert r["mc_paths_needed"] > 1e6


def test_mc_paths_needed_is_the_rule_of_three():
    assert ar.mc_paths_needed(3e-4) == math.ceil(math.log(0.05) / math.log1p(-3e-4))
    assert abs(ar.mc_paths_needed(1e-6) * 1e-6 - 3.0) < 0.01


@pytest.mark.parametrize(
    "kw,field",
    [
        (dict(paths=0), "paths"),
        (dict(paths=-5), "paths"),
        (dict(M=0.0), "M"),
        (dict(M=-1.0), "M"),
        (dict(confidence=1.0), "confidence"),
        (dict(confidence=0.0), "confidence"),
        (dict(confidence=1.5), "confidence"),
        (dict(method="magic"), "method"),
        (dict(order=4), "order"),
    ],
)
def test_bad_input(kw, field):
    x0, c = _start(2)
    args = dict(paths=10, M=5.0)
    args.update(kw)
    M = args.pop("M")
    with pytest.raises(InputError) as e:
        ar.annulus_risk(x0, c, EPS, R, M, **args)
    assert e.value.field == field
    if field in ("paths", "M", "confidence"):
        with pytest.raises(InputError):
            ar.plan_risk(_plan(), np.zeros(2), M, **args)


def test_bad_input_low_level():
    x0, c = _start(2)
    with pytest.raises(InputError):
        re.sample_annulus(x0, c, EPS, R, 5.0, paths=0)
    with pytest.raises(InputError):
        re.sample_annulus(x0, c, EPS, R, 5.0, paths=10, beta=1.5)
    with pytest.raises(InputError):
        re.sample_annulus(np.array([0.1, 0.0]), c, EPS, R, 5.0, paths=10)  # inside the ε-ball
    with pytest.raises(InputError):
        re.penalty_for_probability(0.0, x0, c, EPS, R)
    with pytest.raises(InputError):
        re.sample_plan(_plan(), np.zeros(2), 0.0, paths=10)


def test_closed_form_is_not_used_by_the_estimators():
    """The estimate changes with the chain's step (it is simulated, not computed)."""
    x0, c = _start(2)
    a = ar.annulus_risk(x0, c, EPS, R, 8.0, paths=400, seed=1, order=1)["estimate"]
    b = ar.annulus_risk(x0, c, EPS, R, 8.0, paths=400, seed=1, order=1, c_out=0.02)["estimate"]
    assert a != b
    assert ep.bounded_outer_exit_probability(x0, c, EPS, R, 8.0) > 0


@pytest.mark.slow
def test_interval_coverage():
    """The 95 % interval covers the closed form in ≥ 93 of 100 independent repetitions
    (p = 10⁻³, 2000 paths each; measured at p = 10⁻⁶ and 10⁻⁹ in the report of issue 24)."""
    x0, c = _start(2)
    M = re.penalty_for_probability(1e-3, x0, c, EPS, R)
    cv = ar.coverage(x0, c, EPS, R, M, repetitions=100, paths=2000, seed=77)
    assert cv["covered"] >= 93


def test_cli_risk_method(tmp_path, capsys):
    from srhc_drake.cli.main import main
    from tests.scenes import SMALL_SCENE

    scene = tmp_path / "small.yaml"
    scene.write_text(SMALL_SCENE)
    rc = main(
        ["risk", str(scene), "--method", "is", "--M", "12", "--runs", "200", "--target", "1e-3"]
    )
    out = capsys.readouterr().out
    assert rc == 0 and "certified" in out and "plain MC needs" in out
    assert main(["risk", str(scene), "--method", "is", "--runs", "20"]) == 2  # exact law: no M
    assert main(["risk", str(scene), "--method", "splitting", "--M", "12"]) == 2
    assert main(["risk", str(scene), "--method", "is", "--M", "12", "--target", "2"]) == 2
    assert main(["risk", str(scene), "--method", "is", "--M", "-1", "--runs", "20"]) == 2
