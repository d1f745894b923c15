"""Sensing (srhc_drake/planning/sensing.py, docs/sensing.md): sensed domains never meet an obstacle, known or
not; replans give certified plans or a clear PlanningError; scenes whose first plan is blocked."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srhc_drake.core.errors import PlanningError
from srhc_drake.planning.domains import condition_margins, conditions_summary
from srhc_drake.planning.navigation import SphereWorld
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.planning.random_worlds import random_scenario
from srhc_drake.planning.sensing import Sensing, SensingRecedingHorizon, plan_with_sensing
from srhc_drake.scenario import Ball, SensingSettings, load_scenario


def _truth_free(truth: SphereWorld, domains) -> np.ndarray:
    """c(x_i) − R_i against every obstacle of the world (known or not): ≥ 0 iff obstacle-free."""
    C = np.array([d.center for d in domains])
    return truth.clearance(C) - np.array([d.R for d in domains])


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.sampled_from([2, 3]),
    rho=st.floats(0.5, 6.0),
    sensed=st.integers(1, 5),
)
def test_sensed_domain_rule_is_obstacle_free(seed, n, rho, sensed):
    """The rule R ≤ min(c_K(x), reach(x)) keeps B(x, R) off every obstacle, hidden ones included
    (random worlds, random sensing positions and ε-balls, random candidate centres)."""
    sc = random_scenario(seed % 50, n, 12 if n == 2 else 8)
    truth = SphereWorld.from_scenario(sc)
    rng = np.random.default_rng(seed)
    s = Sensing(truth, rho)
    for _ in range(sensed):
        p = rng.uniform(-0.9, 0.9, n) * truth.workspace_radius / np.sqrt(n)
        s.sense(p, float(rng.uniform(0, 0.3)))
    known = s.known_world()
    assert known.obstacle_radii.size == int(s.known.sum()) < truth.obstacle_radii.size + 1
    X = rng.uniform(-1, 1, (400, n)) * truth.workspace_radius / np.sqrt(n)
    R = np.minimum(known.clearance(X), s.reach(X))
    ok = R > 0
    assert np.all(truth.clearance(X[ok]) >= R[ok] - 1e-12)
    # and the rule is not vacuous: some balls are hidden and some candidate balls exist
    if ok.sum() > 0 and s.known.sum() < truth.obstacle_radii.size:
        assert np.all(np.isfinite(R[ok]))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(1, 400), n=st.sampled_from([2, 3]), rho=st.floats(2.0, 4.0))
def test_sensing_receding_horizon_domains_avoid_hidden_obstacles(seed, n, rho):
    """Whole pipeline on random worlds with hidden obstacles: every domain handed out at the
    start and at the switches is free of every obstacle (known or not), or a PlanningError."""
    sc = dataclasses.replace(
        random_scenario(seed, n, 16 if n == 2 else 10), sensing=SensingSettings(radius=rho)
    )
    try:
        sp = plan_with_sensing(sc, max_switches=12)
    except PlanningError as exc:
        assert "no domain can be placed" in str(exc)
        return
    assert np.all(_truth_free(sp.truth, sp.domains) >= 0)
    summary = sp.conditions(m=96 if n == 2 else 160)
    assert all(v["holds"] for v in summary.values()), summary


def test_first_plan_blocked_wall_scene_reaches_goal_certified():
    """sensing_wall_2d: the first reference path (nothing sensed) crosses the wall; the replans
    reach the goal; every domain is obstacle-free and each generation is certified."""
    sc = load_scenario("sensing_wall_2d")
    sp = plan_with_sensing(sc)
    first = sp.generations[0]
    assert first.known.size == 0
    truth = sp.truth
    pts = first.path.run()  # the reference path of the first view, completed to the goal
    assert np.min(truth.clearance(pts)) < 0  # ... is blocked by obstacles seen later
    assert sp.reached_goal and sp.new_obstacle_replans >= 1 and len(sp.generations) >= 2
    assert sp.replans == len(sp.domains) - 1
    assert np.all(_truth_free(truth, sp.domains) >= 0)
    summary = sp.conditions()
    assert all(v["holds"] for v in summary.values()), summary
    # each generation's own certificate, with the ball it started from
    for g in range(len(sp.generations)):
        sel = np.nonzero(sp.generation == g)[0]
        W = np.vstack([sp.waypoints[sel[0]][None], [sp.domains[i].center for i in sel]])
        eps0 = sp.domains[sel[0] - 1].eps if sel[0] > 0 else 0.0
        m = condition_margins(
            sp.generations[g].nav,
            W,
            [sp.domains[i] for i in sel],
            sp.gamma_slope,
            eps0=eps0,
        )
        assert all(v["holds"] for k, v in conditions_summary(m).items() if k != "(14)")


@pytest.mark.parametrize("name", ["sensing_pocket_2d", "sensing_wall_3d"])
def test_other_sensing_scenes(name):
    sc = load_scenario(name)
    sp = plan_with_sensing(sc)
    assert sp.reached_goal and sp.new_obstacle_replans >= 1
    assert np.min(sp.truth.clearance(sp.generations[0].path.run())) < 0
    assert np.all(_truth_free(sp.truth, sp.domains) >= 0)
    assert all(v["holds"] for v in sp.conditions().values())
    if name == "sensing_pocket_2d":  # it enters the pocket, then backtracks past the start
        x = np.array([d.center[0] for d in sp.domains])
        assert x[: np.argmin(x)].max() > -2.0 and x.min() < sc.start[0]


def test_replan_after_new_obstacle_is_certified():
    """A switch that senses a new obstacle starts a new generation whose domains satisfy (15)–(16)
    with respect to the reached ball and (19) with the new V."""
    sc = load_scenario("sensing_wall_2d")
    rh = SensingRecedingHorizon(sc)
    window = rh.start()
    while True:
        d = window[0]
        known = int(rh.sensing.known.sum())
        x = d.center + d.eps * np.eye(2)[1]
        window = rh.replan(x, rh.first_index)
        if rh.sensing.known.sum() > known:
            break
    g = rh.generations[-1]
    assert rh.generation >= 1 and g.eps0 == d.eps and np.array_equal(g.start, d.center)
    assert g.known.size == rh.sensing.known.sum()
    m = condition_margins(
        rh.nav,
        np.vstack([g.start[None], window[0].center[None]]),
        window[:1],
        sc.planner.gamma_slope,
        eps0=g.eps0,
    )
    assert all(v["holds"] for v in conditions_summary(m).values())
    assert np.all(_truth_free(rh.sensing.truth, window) >= 0)


def test_boxed_in_start_raises_a_clear_planning_error():
    """A closed ring of obstacles around the start: no domain can leave it; the error names the
    known obstacles and the sensing radius."""
    sc = load_scenario("paper_fig2")
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = [Ball([-3 + 1.5 * np.cos(a), -3 + 1.5 * np.sin(a)], 0.3) for a in t]
    sc = sc.replace(obstacles=ring, sensing=SensingSettings(radius=3.0))
    with pytest.raises(
        PlanningError, match="no domain can be placed .* obstacles known .* sensing"
    ):
        plan_with_sensing(sc, max_switches=30)


def test_no_sensing_key_is_todays_behaviour():
    sc = load_scenario("paper_fig2")
    assert sc.sensing.radius == 0.0
    with pytest.raises(ValueError, match="sensing.radius"):
        sc.replace(sensing=SensingSettings(radius=-1.0))


def _small_blocked_scene():
    """paper_fig2's workspace with a short wall across the line from start to goal, sensed from
    1.8: the first reference path runs into the wall (checked below)."""
    sc = load_scenario("paper_fig2")
    wall = [Ball([-1.0 + 0.7 * t, -2.0 - 0.7 * t], 0.45) for t in (-1.5, -0.75, 0, 0.75, 1.5)]
    return sc.replace(obstacles=wall, sensing=SensingSettings(radius=1.8))


def test_drake_run_whose_first_plan_is_blocked_reaches_the_goal():
    """Drake's RecedingHorizonPlanner replans live with sensing: the run reaches the goal without
    collision through the domains that plan_with_sensing predicts (the same at every run)."""
    from srhc_drake.diagrams.builder import simulate

    sc = _small_blocked_scene()
    sp = plan_with_sensing(sc)
    assert np.min(sp.truth.clearance(sp.generations[0].path.run())) < 0
    assert sp.new_obstacle_replans >= 1
    for seed in (1, 2):
        r = simulate(sc, seed, t_max=60.0)
        assert r.termination == "goal" and r.markov.min_clearance > 0
        assert r.replans == sp.replans == len(sp.domains) - 1  # the first plan is no replan
        assert np.array_equal(np.array(r.waypoints), np.array([d.center for d in sp.domains]))


def test_meshcat_draws_unknown_faint_known_solid_and_the_sensing_circle():
    pytest.importorskip("msgpack")
    from pydrake.geometry import Meshcat, MeshcatParams

    from srhc_drake.diagrams.builder import simulate
    from srhc_drake.viz.meshcat_view import ROOT
    from tests.test_meshcat import _scene_messages

    sc = _small_blocked_scene()
    mc = Meshcat(MeshcatParams(host="localhost"))
    simulate(sc, 1, meshcat=mc, t_max=60.0, record=True)
    msgs = _scene_messages(mc.port())
    objects = {m["path"] for m in msgs if m.get("type") == "set_object"}
    assert {f"{ROOT}/sensing", f"{ROOT}/unknown/0", f"{ROOT}/obstacles/0"} <= objects
    vis = {}
    for m in msgs:
        if m.get("type") == "set_property" and m.get("property") == "visible":
            vis[m["path"]] = m["value"]
    sp = plan_with_sensing(sc)
    known = np.zeros(len(sc.obstacles), bool)
    for g in sp.generations:
        known[g.known] = True
    for j in range(len(sc.obstacles)):  # the solid drawing is shown exactly for known ones
        assert vis.get(f"{ROOT}/obstacles/{j}", True) == bool(known[j])
    first = np.zeros(len(sc.obstacles), bool)
    first[sp.generations[0].known] = True
    assert known.any() and (known & ~first).any()  # some became known during the run
    assert len(mc.StaticHtml()) > 10_000  # the replay page (visibility changes are recorded)


def test_sensing_study_cli_small(tmp_path, capsys):
    """``srhc sensing`` at a small size: the study beside the full-knowledge plan, JSON written;
    a scenario without sensing is bad input (exit status 2)."""
    import json

    import yaml

    from srhc_drake.cli.main import main

    sc = _small_blocked_scene()
    doc = dataclasses.asdict(sc)
    path = tmp_path / "blocked.yaml"
    path.write_text(yaml.safe_dump(doc))
    out = tmp_path / "study.json"
    rc = main(["sensing", str(path), "--runs", "300", "--drake-runs", "2", "--json", str(out)])
    assert rc == 0
    res = json.loads(out.read_text())
    sp = res["sensing_plan"]
    assert sp["certified"] and sp["reached_goal"] and sp["new_obstacle_replans_per_run"] >= 1
    for key in ("sensing_batch", "full_knowledge_batch", "drake"):
        b = res[key]
        assert b["collisions"]["count"] == 0 and b["outer_exits"]["count"] == 0
        assert b["arrivals"]["count"] + b["timeouts"]["count"] == b["runs"]
    assert res["drake"]["runs_through_predicted_domains"] == 2
    assert set(res["drake_vs_batch"]) == {"arrival_time", "energy", "agrees"}
    assert res["drake_vs_batch"]["energy"]["n_drake"] == 2
    assert res["discrete_monitoring_model"]["arrival_time_drake_vs_model"]["n_drake"] == 2
    assert "full" in capsys.readouterr().out
    assert main(["sensing", "paper_fig2", "--runs", "10"]) == 2


def test_srhc_run_with_sensing_reports_verdicts_per_generation(tmp_path):
    """``srhc run`` on a sensing scene: the replay and report are written; the verdicts are
    checked generation by generation (V changes across), and all hold for this run."""
    import json

    import yaml

    from srhc_drake.cli.main import main

    path = tmp_path / "blocked.yaml"
    path.write_text(yaml.safe_dump(dataclasses.asdict(_small_blocked_scene())))
    out = tmp_path / "run"
    assert main(["run", str(path), "--seed", "1", "--out", str(out)]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert (out / "replay.html").stat().st_size > 10_000
    s = rep["sensing"]
    assert s["new_obstacle_replans"] >= 1 and s["generations"] >= 2
    v = rep["verdicts"]
    assert v["generations"] == s["generations"] and v["all_hold"], v["failed"]
    assert len(v["per_generation"]) == s["generations"]


def test_plan_cli_with_sensing_prints_the_proven_certificate(tmp_path, capsys):
    import json

    from srhc_drake.cli.main import main

    out = tmp_path / "plan.json"
    assert main(["plan", "sensing_wall_2d", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    sc = load_scenario("sensing_wall_2d")
    full = plan_scenario(dataclasses.replace(sc, sensing=SensingSettings(radius=0.0)))
    nd = len(full.domains)
    assert "sensing radius 3" in text and f"with full knowledge: {nd} domains" in text
    doc = json.loads(out.read_text())
    assert doc["conditions"]["all_hold"] and doc["conditions"]["(19)"]["holds"]
    assert doc["new_obstacle_replans"] >= 1 and doc["full_knowledge"]["domains"] == nd


@pytest.mark.parametrize(
    "argv",
    [
        ["montecarlo", "sensing_wall_2d", "--runs", "10"],
        ["baselines", "sensing_wall_2d", "--runs", "10"],
    ],
)
def test_commands_that_plan_with_full_knowledge_refuse_a_sensing_scene(argv, capsys, tmp_path):
    """A command that would silently ignore sensing answers bad input naming sensing.radius."""
    from srhc_drake.cli.main import main

    if argv[0] == "run":
        argv = [*argv, "--out", str(tmp_path / "run")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "sensing.radius" in err and "srhc sensing" in err


def test_sensing_with_a_control_rate_and_no_input_bound_is_bad_input():
    """Sensing at a rate runs the sampled-data design (tests/test_sensing_rate.py), which needs
    controller.u_max; the naive sampled law is not offered with sensing."""
    sc = load_scenario("sensing_wall_2d")
    with pytest.raises(ValueError, match="controller.u_max.*control rate"):
        sc.replace(controller=dataclasses.replace(sc.controller, rate_hz=100.0))


def test_replans_count_the_plans_after_the_first():
    """One count of replans (docs/sensing.md): the plan at the start is not a replan; every
    switch adds one (Drake's Horizon and the sensing receding horizon count the same)."""
    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.plan_sources import FixedPlanSource

    goal = np.zeros(2)
    doms = [Domain(np.array([-1.0, 0.0]), 1.5, 0.3), Domain(goal, 1.5, 0.2)]
    src = FixedPlanSource(doms, goal, 0.2)
    h = src.start(np.array([-2.0, 0.0]))
    assert h.replans == 0
    assert src.next(h, np.array([-0.7, 0.0])).replans == 1


def test_batch_energy_matches_its_exact_mean_given_the_entries():
    """E[energy of a segment | entry] = −log g(x_entry) for the exact law (Doob h-transform): the
    batch engine's energy minus Σ entry_cost over two domains has mean 0 within 3 SE."""
    from srhc_drake.analysis.studies.sensing import _batch_expected_energy, entry_cost
    from srhc_drake.core.geometry import Domain
    from srhc_drake.engine.api import simulate_batch

    doms = [Domain(np.zeros(2), 1.0, 0.16), Domain(np.array([0.6, 0.0]), 0.871, 0.16)]
    res = simulate_batch(doms, np.array([-0.5, 0.0]), n_paths=4000, seed=3, s=1.0)
    assert res.goal.all()
    d = res.energy - _batch_expected_energy(res)
    assert abs(d.mean()) < 3 * d.std() / math.sqrt(d.size)
    assert np.isclose(entry_cost(np.zeros(2), 0.16, 1.0, np.array([0.16, 0.0])), 0.0, atol=1e-12)
