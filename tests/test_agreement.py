"""Small version of the Drake vs batch-engine agreement study (analysis/studies/agreement.py): a
two-domain plan in an obstacle-free scene, 40 Drake runs against 4000 batch-engine runs; the
arrival-time distributions must agree (two-sample KS p > 0.01, means within 3 standard errors),
and the study's comparison must reject a sample that is shifted."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace as NS

import numpy as np
import pytest

from srhc_drake.analysis.studies.agreement import batch_samples, compare_samples, drake_samples
from srhc_drake.scenario import load_scenario


@pytest.fixture(scope="module")
def scene():
    sc = dataclasses.replace(
        load_scenario("paper_fig2"), obstacles=[], start=[-1.6, 0.0], goal=[0.0, 0.0]
    )
    doms = [
        NS(center=np.array([-0.8, 0.0]), eps=0.2, R=1.2),
        NS(center=np.array([0.0, 0.0]), eps=sc.goal_tolerance, R=1.2),
    ]
    return sc, doms


@pytest.fixture(scope="module")
def samples(scene):
    sc, doms = scene
    drake = drake_samples(sc, 40, plan=doms, workers=1, t_max=60.0)
    batch = batch_samples(sc, doms, 4000, 7, t_max=60.0)
    return drake, batch


def test_drake_and_batch_engine_agree(samples):
    drake, batch = samples
    assert all(r["termination"] == "goal" for r in drake)
    assert np.all(batch["termination"] == "goal")
    a = np.array([r["arrival_time"] for r in drake])
    c = compare_samples(a, batch["arrival_time"])
    assert c["ks_pvalue"] > 0.01 and abs(c["z"]) <= 3.0, c
    assert c["agrees"]
    s = compare_samples([r["switches"] for r in drake], batch["switches"])
    assert s["constant"] and s["agrees"] and s["mean_drake"] == 2
    assert max(r["max_switch_deviation"] for r in drake) < 1e-6


def test_comparison_detects_a_shift(samples):
    """The same Drake sample delayed by 2 standard deviations of the batch arrival time must
    fail the comparison (the test can fail)."""
    drake, batch = samples
    a = np.array([r["arrival_time"] for r in drake])
    c = compare_samples(a + 2.0 * np.std(batch["arrival_time"]), batch["arrival_time"])
    assert not c["agrees"]


# ------------------------------------------------------------------ at a control rate (issue 12)
@pytest.fixture(scope="module")
def sampled_study():
    """paper_fig2 at 100 Hz, the sampled-data design for u_max = 10: 60 runs of the Drake
    sampled-data diagram against 2000 runs of the batch engine's sampled mode."""
    from srhc_drake.analysis.studies.agreement import sampled_agreement_study

    return sampled_agreement_study(
        "paper_fig2",
        rate_hz=100.0,
        u_max=10.0,
        n_drake=60,
        n_batch=2000,
        workers=1,
        keep_samples=True,
    )


@pytest.mark.slow
def test_sampled_drake_and_batch_engine_agree(sampled_study):
    r = sampled_study
    d = r["drake"]
    assert d["runs"] == 60 and d["goal"] == 60 and d["collided"] == 0
    assert d["plan_followed"] == 60  # every run went through the design's domains in order
    assert d["largest_u"] <= 10.0 * (1 + 1e-12)
    a = r["statistics"]["arrival_time"]
    assert a["ks_pvalue"] > 0.01 and abs(a["z"]) <= 3.0, a
    s = r["statistics"]["switches"]
    assert s["constant"] and s["agrees"] and s["mean_drake"] == r["domains"]
    # arrival times are sample times in both simulators
    t = np.array([x["arrival_time"] for x in r["drake_runs"]]) * 100.0
    assert np.allclose(t, np.round(t), atol=1e-9)
    assert r["agrees"]


@pytest.mark.slow
def test_sampled_comparison_detects_a_delay(sampled_study):
    """The same Drake arrival times delayed by 4 standard errors of the difference of means must
    fail the comparison against the batch sample (the test can fail)."""
    from srhc_drake.analysis.studies.agreement import compare_samples

    r = sampled_study
    a, b = (np.array(r["samples"][k]) for k in ("drake_arrival_time", "batch_arrival_time"))
    assert a.size == 60 and b.size == 2000
    shift = 4.0 * r["statistics"]["arrival_time"]["se_difference"]
    assert compare_samples(a, b)["agrees"]
    assert not compare_samples(a + shift, b)["agrees"]
