"""Small version of the Drake vs batch-engine agreement study (analysis/agreement.py): a
two-domain plan in an obstacle-free scene, 40 Drake runs against 4000 batch-engine runs; the
arrival-time distributions must agree (two-sample KS p > 0.01, means within 3 standard errors),
and the study's comparison must reject a sample that is shifted."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace as NS

import numpy as np
import pytest

from analysis.agreement import batch_samples, compare_samples, drake_samples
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
