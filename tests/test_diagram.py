"""Tests of the navigation diagram (diagrams/builder.py, cli/diagram.py): wiring and
names, the Graphviz picture, and one paper_fig2 run with the default settings — every recorded
switch state on its ε-sphere to within 1e-6 and the per-run verdicts of srhc_drake.planning.verdicts."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from srhc_drake.cli.diagram import render_svg
from srhc_drake.core.markov import GOAL, INNER
from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
from srhc_drake.scenario.model import load_scenario

REPO = Path(__file__).resolve().parents[1]
NAMES = ("plant", "controller", "planner", "energy", "command_split", "noise")


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper_fig2")


@pytest.fixture(scope="module")
def run0(scenario):
    return simulate(scenario, 0)


def test_diagram_names_and_ports(scenario):
    nav = build_navigation_diagram(scenario)
    for name in NAMES:
        assert nav.diagram.GetSubsystemByName(name).get_name() == name  # throws if absent
    assert nav.plant.get_name() == "plant" and nav.controller.get_name() == "controller"
    dot = nav.diagram.GetGraphvizString()
    for name in NAMES:
        assert name in dot
    for port in ("plan", "markov_string", "active_domain", "energy", "command"):
        assert port in dot
    assert nav.visualizer is None and nav.variant == "exact"
    assert nav.noise_period == scenario.simulation.noise_period


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` is not installed")
def test_graphviz_svg(tmp_path, scenario):
    nav = build_navigation_diagram(scenario)
    out = render_svg(nav.diagram.GetGraphvizString(), tmp_path / "d.svg")
    text = out.read_text()
    assert "<svg" in text and "controller" in text and "planner" in text


def test_committed_svg_shows_the_diagram():
    text = (REPO / "diagrams" / "paper_fig2.svg").read_text()
    assert "<svg" in text
    for name in ("plant", "controller", "planner", "energy", "noise"):
        assert name in text


def test_paper_fig2_default_run_switches_on_the_spheres(run0, scenario):
    """The accuracy item: with the default integrator settings (RK3, context accuracy from the
    scenario) every recorded switch state lies within 1e-6 of the ε-sphere it crossed."""
    ms = run0.markov
    assert run0.termination == GOAL
    inner = [s for s in ms.segments if s.exit == INNER]
    assert len(inner) == len(ms.segments) >= 2
    devs = [abs(np.linalg.norm(s.x_exit - s.center) - s.eps) for s in inner]
    assert max(devs) == run0.max_switch_deviation < 1e-6
    assert np.linalg.norm(run0.x[-1] - scenario.goal_array) <= scenario.goal_tolerance + 1e-6
    assert ms.min_clearance > 0
    assert run0.x.shape == run0.u.shape == (run0.t.size, 2)


def test_paper_fig2_run_passes_the_per_run_checks(run0, scenario):
    from srhc_drake.planning import verdicts as runs

    v = runs.check_run(run0.markov, scenario=scenario)
    assert v.all_hold, v.table()


def test_controls_evaluated_after_the_run_equal_the_logged_ones(run0, scenario):
    """Without a u logger simulate evaluates u at the logged states with the law of the segment
    active at each sample; a run with the logger must give the same path and the same u."""
    logged = simulate(scenario, 0, log_controls=True)
    np.testing.assert_array_equal(logged.x, run0.x)
    np.testing.assert_array_equal(logged.u, run0.u)
    assert np.all(np.isfinite(run0.u))


def test_reused_diagram_gives_the_same_run(scenario):
    """A diagram reused for a second run (its receding-horizon source restarted) reproduces the
    run of a freshly built one."""
    nav = build_navigation_diagram(scenario)
    simulate(scenario, 8, nav=nav, t_max=1.5)
    again = simulate(scenario, 9, nav=nav, t_max=1.5)
    fresh = simulate(scenario, 9, t_max=1.5)
    np.testing.assert_array_equal(again.x, fresh.x)
    assert again.markov.to_dict() == fresh.markov.to_dict()


def test_reused_diagram_with_recoveries_repeats_fresh_runs():
    """A recovery that moves the receding horizon up the k ladder (``RecedingHorizon.recover``)
    replaces its navigation function; the next run of a reused diagram must start from the one
    it was built with (``RecedingHorizon.start``), or its runs differ from the same seeds on a
    fresh diagram. k = 1 on paper_fig2 (bounded law, M = 1): seed 3's recoveries climb to k = 2."""
    from srhc_drake.planning.domains import RecedingHorizon
    from srhc_drake.planning.navigation import NavigationFunction

    sc = load_scenario("paper_fig2")
    world = RecedingHorizon(sc).nav.world

    def planner():
        return RecedingHorizon(sc, nav=NavigationFunction(world, 1.0), nav_evidence={})

    nav = build_navigation_diagram(sc, controller="bounded", M=1.0, plan=planner())
    rh = nav.planner.source.rh
    climbed = []
    for seed in (3, 4, 3):
        a = simulate(sc, seed, nav=nav, t_max=8.0)
        climbed.append(rh.nav.k > 1.0)
        b = simulate(sc, seed, controller="bounded", M=1.0, plan=planner(), t_max=8.0)
        np.testing.assert_array_equal(a.x, b.x)
        assert a.markov.to_dict() == b.markov.to_dict()
        assert (a.recoveries, a.replans, a.failure) == (b.recoveries, b.replans, b.failure)
    assert climbed[0]  # the case the test is about happened
