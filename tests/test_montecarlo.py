"""Tests of the Monte Carlo certification (srhc_drake.analysis.studies.montecarlo) and of ``srhc montecarlo``.

Statistical checks use fixed seeds and tolerances of 4 standard errors. The theory compared with
(Fleming's I = −log g, the bounded law's outer-exit probability) comes from the closed forms of
srhc_drake.exitlaw.closed_form; the measured numbers from the batch engine.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scenes import LINE_SCENE_TEMPLATE, SMALL_SCENE
from scipy.stats import binom

from srhc_drake.analysis.studies import montecarlo as mc
from srhc_drake.cli.main import main
from srhc_drake.core.errors import InputError
from srhc_drake.engine.api import make_domain
from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
from srhc_drake.scenario import scenario_from_yaml

SCENE = SMALL_SCENE


@pytest.fixture(scope="module")
def line():
    """A scenario and a hand-built plan: four domains on the segment from (−3, 0) to the goal."""
    sc = scenario_from_yaml(SCENE)
    doms = [
        make_domain(c, 1.0, e)
        for c, e in zip([(-2.25, 0.0), (-1.5, 0.0), (-0.75, 0.0), (0.0, 0.0)], [0.1, 0.1, 0.1, 0.2])
    ]
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 2)
    plan = SimpleNamespace(
        domains=doms, seed=0, navigation_function=lambda: nav, start=sc.start_array
    )
    return sc, plan


def test_clopper_pearson_definition():
    for k, n in ((0, 10), (3, 10), (10, 10), (57, 400)):
        lo, hi = mc.clopper_pearson(k, n)
        if k > 0:
            assert binom.sf(k - 1, n, lo) == pytest.approx(0.025, rel=1e-8)
        else:
            assert lo == 0.0
        if k < n:
            assert binom.cdf(k, n, hi) == pytest.approx(0.025, rel=1e-8)
        else:
            assert hi == 1.0
    assert mc.clopper_pearson(0, 10)[1] == pytest.approx(1 - 0.025 ** (1 / 10))
    with pytest.raises(InputError):
        mc.clopper_pearson(3, 2)


def test_summary():
    x = np.array([1.0, 2.0, 4.0, np.nan, 7.0])
    s = mc.summary(x)
    assert s["n"] == 4 and s["mean"] == pytest.approx(3.5)
    assert s["se"] == pytest.approx(np.std([1, 2, 4, 7], ddof=1) / 2)
    assert s["quantiles"]["q50"] == pytest.approx(3.0)
    assert mc.summary([])["n"] == 0


def test_exact_study_certifies(line):
    sc, plan = line
    s = mc.run_study(sc, plan, "exact", runs=400, seed=11, chunk=150)
    assert s.runs == 400 and s.successes == 400
    assert s.collisions == 0 and s.outer_exits == 0 and s.timeouts == 0
    assert s.success_ci[0] > 0.99
    assert s.verdicts["all_hold"] == 400
    assert all(c["fails"] == 0 for c in s.verdicts["counts"].values())
    # Fleming: E[energy | x_entry] = −log g(x_entry), per domain and per run, within 4 SE
    for r in s.per_domain:
        assert r["entries"] == 400
        assert abs(r["z"]) < 4, r
    f = s.fleming
    assert abs(f["difference"]["mean"]) < 4 * f["difference"]["se"]
    assert s.clearance_bound > 0 and s.min_clearance > 0
    assert len(s.samples["switch_states"]) == 40
    d = s.to_dict()
    json.dumps(d)
    assert d["label"] == "exact" and "samples" not in d


def test_chunking_does_not_change_the_runs(line):
    sc, plan = line
    a = mc.run_study(sc, plan, "exact", runs=60, seed=5, chunk=60, verdicts=False)
    b = mc.run_study(sc, plan, "exact", runs=60, seed=5, chunk=7, verdicts=False)
    assert a.arrival_time["mean"] == b.arrival_time["mean"]
    assert a.energy == b.energy


def test_paper_law_costs_more_than_the_optimum(line):
    """The paper's law (18) reaches the goal too, but its energy exceeds the optimal cost I."""
    sc, plan = line
    s = mc.run_study(sc, plan, "paper", runs=2000, seed=12, verdicts=False)
    assert s.outer_exits == 0 and s.collisions == 0
    # paired per run: energy − Σ I_exact(x_entry) over the run's segments, > 4 SE above zero
    assert s.fleming["z_to_exact_I"] > 4
    e = mc.run_study(sc, plan, "exact", runs=400, seed=12, verdicts=False)
    assert abs(e.fleming["z_to_exact_I"]) < 4
    cmp = mc.compare(e, s)
    assert cmp["arrival_time"]["z"] > 4 and cmp["energy"]["z"] > 0


def test_bounded_outer_exits_match_the_exact_probability(line):
    sc, plan = line
    (s,) = mc.bounded_sweep(sc, plan, [1.0], runs=600, seed=13, verdicts=False)
    b = s.bounded
    assert s.outer_exits > 0 and s.collisions == 0
    # outer exits against Σ p_out(x_entry) over all entries: binomial-sum SE
    total, expected = 0, 0.0
    var = 0.0
    for r in s.per_domain:
        if r["entries"]:
            total += r["outer"]
            expected += r["p_out_theory"] * r["entries"]
    for r in s.per_domain:
        if r["entries"]:
            assert abs(r["z_out"]) < 4, r
            var += r["p_out_theory"] * (1 - r["p_out_theory"]) * r["entries"]
    assert abs(total - expected) < 4 * math.sqrt(var)
    assert b["outer_exits_total"] == total
    lo, hi = b["mission_failure_interval"]
    clo, chi = b["mission_failure_ci"]
    assert clo <= hi and chi >= lo  # the measured interval meets the theoretical one
    assert b["input_bound"] > 0
    rows = mc.sweep_table([s])
    assert rows[0]["M"] == 1.0 and rows[0]["outer_exits"] == total
    assert "M" in mc.format_sweep(rows)
    # Fleming with the terminal penalty: E[energy + M 1{outer}] = −log g_M
    f = s.fleming
    assert abs(f["difference"]["mean"]) < 4 * f["difference"]["se"]


def test_bad_arguments(line):
    sc, plan = line
    with pytest.raises(InputError, match="engine"):
        mc.run_study(sc, plan, "exact", runs=3, engine="gpu")
    with pytest.raises(InputError, match="runs"):
        mc.run_study(sc, plan, "exact", runs=0)
    with pytest.raises(InputError, match="controller.variant"):
        mc.run_study(sc, plan, "magic", runs=3)


def test_cli_small_run(tmp_path, capsys):
    out = tmp_path / "mc.json"
    png = tmp_path / "png"
    rc = main(
        [
            "montecarlo",
            "paper_fig2",
            "--runs",
            "40",
            "--seed",
            "3",
            "--controller",
            "exact,paper,bounded",
            "--M",
            "2,4",
            "--json",
            str(out),
            "--png",
            str(png),
            "--quiet",
        ]
    )
    text = capsys.readouterr().out
    assert rc == 0, text
    doc = json.loads(out.read_text())
    assert set(doc["studies"]) == {"exact", "paper", "bounded(M=2)", "bounded(M=4)"}
    ex = doc["studies"]["exact"]
    assert ex["runs"] == 40 and ex["collisions"] == 0 and ex["outer_exits"] == 0
    assert ex["verdicts"]["all_hold"] == 40
    assert all(v["holds"] for v in doc["plan"]["conditions"].values())
    assert [r["M"] for r in doc["bounded_sweep"]] == [2.0, 4.0]
    assert doc["paper_vs_exact"]["arrival_time"]["difference"] > 0
    for name in ("fan.png", "histograms.png", "domain_energy.png", "bounded.png"):
        assert (png / name).stat().st_size > 10_000
    assert "paper − exact" in text and "bounded inputs" in text


@pytest.mark.parametrize(
    "args",
    [
        ["--controller", "fast"],
        ["--M", "-1"],
        ["--runs", "0"],
        ["--engine", "gpu"],
    ],
)
def test_cli_bad_input(args, capsys):
    try:
        rc = main(["montecarlo", "paper_fig2", "--quiet", *args])
    except SystemExit as exc:  # argparse's own usage errors
        rc = exc.code
    assert rc == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_drake_engine_one_run(line):
    sc, plan = line
    sc = scenario_from_yaml(SCENE.replace("scale: 0.5", "scale: 1.0"))  # 4× faster runs
    s = mc.run_study(sc, plan, "exact", runs=1, seed=2, engine="drake")
    assert s.runs == 1 and s.successes == 1 and s.outer_exits == 0
    assert s.verdicts["all_hold"] == 1
    assert len(s.samples["trajectories"]) == 1
    # the fixed hand-built plan was followed: every segment matched a plan domain
    assert s.samples["unmatched_segments"] == 0
    assert [r["entries"] for r in s.per_domain] == [1, 1, 1, 1]


def test_success_excludes_collisions_and_statistics_are_over_successes():
    """A plan whose annuli cross an obstacle: some runs collide on their way to the goal. A
    success is a goal reached with no collision and no outer exit; arrival time and energy are
    summarised over the successes only, and the outcomes partition the runs."""
    sc = scenario_from_yaml(LINE_SCENE_TEMPLATE.format(obstacle="[-1.5, 0.45]", radius=0.2))
    doms = [
        make_domain(c, 1.0, e)
        for c, e in zip([(-2.25, 0.0), (-1.5, 0.0), (-0.75, 0.0), (0.0, 0.0)], [0.1, 0.1, 0.1, 0.2])
    ]
    nav = NavigationFunction(SphereWorld.from_scenario(sc), 2)
    plan = SimpleNamespace(
        domains=doms, seed=0, navigation_function=lambda: nav, start=sc.start_array
    )
    s = mc.run_study(sc, plan, "exact", runs=300, seed=4, verdicts=False)
    o = s.outcomes
    assert s.collisions > 0 and s.outer_exits == 0 and s.timeouts == 0
    assert o["goal_with_collision"] == s.collisions  # the exact law reaches the goal
    assert s.successes == o["success"] == s.runs - s.collisions
    assert sum(o.values()) == s.runs
    assert s.success_probability == s.successes / s.runs < 1.0
    assert s.arrival_time["n"] == s.energy["n"] == s.successes
    assert s.row()["statistics_over"] == s.successes
    assert "reached the goal after a collision" in mc.format_table([s])


def test_drake_engine_follows_a_given_plan(tmp_path):
    """``--plan P`` with the Drake engine: the diagram follows P's domains (every segment matched
    one of them), not the scenario's own receding-horizon plan."""
    from srhc_drake.analysis.studies.plan_file import load_plan

    sc = scenario_from_yaml(SCENE.replace("scale: 0.5", "scale: 1.0"))
    centers = [(-2.25, 0.0), (-1.5, 0.0), (-0.75, 0.0), (0.0, 0.0)]
    doc = {
        "domains": [
            {"center": list(c), "R": 1.0, "eps": e} for c, e in zip(centers, [0.1, 0.1, 0.1, 0.2])
        ]
    }
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    plan = load_plan(path, sc)
    s = mc.run_study(sc, plan, "exact", runs=1, seed=2, engine="drake", verdicts=False)
    assert s.samples["unmatched_segments"] == 0
    assert [r["entries"] for r in s.per_domain] == [1, 1, 1, 1]
