"""Sensing at a control rate (docs/sensing.md, "At a control rate"; srhc_drake/planning/sensing.py with
``pad``, srhc_drake/sampled/design.py with sensing, analysis/studies/sensing_rate.py): every recovery
ball keeps its buffer from every obstacle, known or not; replanning at a rate gives a certified
plan or a clear PlanningError; the Drake sampled-data diagram replans live through the predicted
domains and reaches the goal; what stays refused is bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srhc_drake.core.errors import PlanningError
from srhc_drake.core.geometry import boundary_gaps
from srhc_drake.planning.navigation import SphereWorld
from srhc_drake.planning.random_worlds import random_scenario
from srhc_drake.planning.sensing import Sensing, padded_world, plan_with_sensing
from srhc_drake.scenario import SensingSettings, load_scenario

SCENE = "sensing_wall_rate_2d"


def _gaps(truth: SphereWorld, X):
    """(distance to the nearest obstacle of the whole world, distance to ∂W) of each row of X."""
    oc, orad = truth.obstacle_centers, truth.obstacle_radii
    return boundary_gaps(X, oc, orad, truth.workspace_center, truth.workspace_radius)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.sampled_from([2, 3]),
    rho=st.floats(1.0, 6.0),
    sensed=st.integers(1, 5),
    po=st.floats(0.1, 1.5),
    pw=st.floats(0.1, 1.5),
)
def test_sampled_sensed_rule_keeps_every_recovery_ball_buffered(seed, n, rho, sensed, po, pw):
    """R ≤ min(c_K^pad(x), reach(x) − pad) (Proposition 2) keeps the pad from every obstacle,
    hidden ones included, and the workspace pad from ∂W (random worlds, sensing positions,
    ε-balls, pads and candidate centres). The rule sees only the pads, pad = δ + w: for every
    split into buffer δ and shell w the recovery ball B̄(x, R + w) keeps δ (δ_W), so no shell is
    drawn."""
    sc = random_scenario(seed % 50, n, 12 if n == 2 else 8)
    truth = SphereWorld.from_scenario(sc)
    if pw >= truth.workspace_radius:
        return
    rng = np.random.default_rng(seed)
    s = Sensing(truth, rho, padded_world(truth, po, pw))
    for _ in range(sensed):
        p = rng.uniform(-0.9, 0.9, n) * truth.workspace_radius / np.sqrt(n)
        s.sense(p, float(rng.uniform(0, 0.3)))
    X = rng.uniform(-1, 1, (400, n)) * truth.workspace_radius / np.sqrt(n)
    R = np.minimum(s.known_world().clearance(X), s.reach(X) - po)
    ok = R > 0
    go, gw = _gaps(truth, X[ok])
    assert np.all(go - R[ok] >= po - 1e-12)
    assert np.all(gw - R[ok] >= pw - 1e-12)


def test_without_the_pad_in_the_sensed_rule_a_hidden_obstacle_breaks_the_buffer():
    """The rule needs ``reach − (δ + w)``, not ``reach``: an obstacle just outside the sensed ball
    is unknown, and a domain sized by the bare reach has its recovery ball within δ of it."""
    truth = SphereWorld(
        goal=np.array([5.0, 0.0]),
        workspace_center=np.zeros(2),
        workspace_radius=10.0,
        obstacle_centers=np.array([[3.6, 0.0]]),
        obstacle_radii=np.array([0.5]),
        reference=np.zeros(2),
    )
    po = pw = 1.0
    s = Sensing(truth, 3.0, padded_world(truth, po, pw))
    s.sense(np.zeros(2), 0.0)
    assert not s.known.any()  # the obstacle starts 3.1 from the sensing point: unknown
    x = np.array([[0.5, 0.0]])
    bare = np.minimum(s.known_world().clearance(x), s.reach(x))
    padded = np.minimum(s.known_world().clearance(x), s.reach(x) - po)
    go, _ = _gaps(truth, x)
    assert go[0] - bare[0] < po  # broken by the bare rule (recovery ball + buffer meets it)
    assert go[0] - padded[0] >= po  # kept by the padded one


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(1, 400),
    n=st.sampled_from([2, 3]),
    rho=st.floats(2.5, 5.0),
    po=st.floats(0.2, 0.8),
)
def test_padded_sensing_pipeline_keeps_the_buffers_or_says_why(seed, n, rho, po):
    """Whole pipeline with pads on random worlds with hidden obstacles: every domain handed out
    keeps δ + w from every obstacle (known or not) and δ_W + w from ∂W, and stays in a sensed
    ball with that pad; or a PlanningError that says where no domain fits."""
    sc = dataclasses.replace(
        random_scenario(seed, n, 14 if n == 2 else 8), sensing=SensingSettings(radius=rho)
    )
    try:
        sp = plan_with_sensing(sc, max_switches=8, pad=(po, 0.5 * po))
    except PlanningError as exc:
        assert "no domain can be placed" in str(exc)
        return
    m = sp.margins(m=96 if n == 2 else 160)
    assert np.all(m["buffers"] >= 0) and np.all(m["sensed"] >= 0)
    assert np.all(m["(14)"] >= 0.5 * po)  # the smaller pad: (14) includes the workspace
    summary = sp.conditions(m=96 if n == 2 else 160)  # (5), (15), (16), (19) per generation
    assert all(v["holds"] for v in summary.values()), summary


@pytest.fixture(scope="module")
def design():
    from srhc_drake.sampled.design import design_for_rate

    sc = load_scenario(SCENE)
    return sc, design_for_rate(sc, sc.controller.rate_hz, sc.controller.u_max)


def test_scene_design_is_certified_and_its_first_plan_is_blocked(design):
    """The shipped scene: the sampled design with sensing reaches the goal, its certificate holds
    (with (19s) per generation and the buffers of every recovery ball), the first reference path
    (nothing sensed) runs into the wall, and the full-knowledge sampled design exists too."""
    from srhc_drake.analysis.studies.sensing import certify_sensing_plan
    from srhc_drake.sampled.design import design_for_rate

    sc, d = design
    sp = d.plan
    assert d.sensing and d.feasible and d.risk_bound <= 1e-3 * (1 + 1e-9)
    assert sp.reached_goal and sp.new_obstacle_replans >= 1 and len(sp.generations) >= 2
    assert np.isclose(sp.pad, d.buffer + d.shell) and np.isclose(
        sp.pad_workspace, d.buffer_workspace + d.shell
    )
    first = sp.generations[0]
    assert first.known.size == 0 and np.min(sp.truth.clearance(first.path.run())) < 0
    cert = certify_sensing_plan(sc, sp, sampled=True)
    assert cert["all_hold"] and {"(19s)", "buffers", "sensed"} <= set(cert), cert
    full = dataclasses.replace(sc, sensing=SensingSettings(radius=0.0))
    fd = design_for_rate(full, sc.controller.rate_hz, sc.controller.u_max)
    assert fd.certificate(full).holds
    with pytest.raises(ValueError, match="one V per generation"):
        d.value_function(sc)


def test_the_design_uses_nothing_the_robot_does_not_know(design):
    """A hidden obstacle the run never senses (far from the path) changes nothing in the design
    with sensing: δ, δ_W, w, the bound and the domains (δ does not count the obstacles; the room
    at the start counts only what is sensed there). A J-counting δ would grow with it."""
    from srhc_drake.sampled.design import design_for_rate
    from srhc_drake.scenario import Ball

    sc, d = design
    far = sc.replace(obstacles=[*sc.obstacles, Ball(center=[6.0, -6.0], radius=0.5)])
    d2 = design_for_rate(far, sc.controller.rate_hz, sc.controller.u_max)
    assert int(d2.plan.known_after[-1]) == int(d.plan.known_after[-1])  # never sensed
    assert (d2.buffer, d2.buffer_workspace, d2.shell, d2.risk_bound) == (
        d.buffer,
        d.buffer_workspace,
        d.shell,
        d.risk_bound,
    )
    for a, b in zip(d2.plan.domains, d.plan.domains, strict=True):
        assert np.array_equal(a.center, b.center) and (a.eps, a.R) == (b.eps, b.R)
    # the full-knowledge design does count its obstacles: one more grows δ
    full = dataclasses.replace(sc, sensing=SensingSettings(radius=0.0))
    full_far = dataclasses.replace(far, sensing=SensingSettings(radius=0.0))
    u = (sc.controller.rate_hz, sc.controller.u_max)
    assert design_for_rate(full_far, *u).buffer > design_for_rate(full, *u).buffer


def test_the_sequence_does_not_depend_on_where_in_the_ball_the_sample_switches(design):
    """The planner senses with the reached ε-ball, not the sample: replanning live with switch
    samples anywhere in the closed ε-balls (random points, the centre, the sphere) hands out the
    design's replayed domains bit for bit, so every run of the design uses one sequence."""
    from srhc_drake.planning.sensing import SensingRecedingHorizon

    sc, d = design
    sp = d.plan
    rng = np.random.default_rng(7)
    for how in ("random", "centre", "sphere"):
        rh = SensingRecedingHorizon(sc, pad=(sp.pad, sp.pad_workspace))
        got = [rh.start()[0]]
        while len(got) < len(sp.domains):
            dom = got[-1]
            v = rng.normal(size=sc.n)
            r = {"random": dom.eps * rng.uniform() ** (1 / sc.n), "centre": 0.0}.get(how, dom.eps)
            x = dom.center + r * v / np.linalg.norm(v)
            got.append(rh.replan(x, rh.first_index)[0])
        for a, b in zip(got, sp.domains, strict=True):
            assert np.array_equal(a.center, b.center) and (a.eps, a.R) == (b.eps, b.R)
        assert rh.replans == len(sp.domains) - 1


def test_batch_runs_of_the_scene_go_through_the_replayed_domains(design):
    """A small batch study of the scene: no collision, every run passes the per-run verdicts
    (per generation, sampled), an arriving run makes D − 1 replans; outer exits are recoveries."""
    from srhc_drake.analysis.studies.sensing_rate import _batch

    sc, d = design
    row = _batch(sc, d, 60, 1, None, d.plan)
    assert row["collisions"] == 0 and row["timeouts"] == 0
    assert row["verdicts"]["all_hold"] == row["runs"], row["verdicts"]
    assert row["replans_per_run"]["mean"] == len(d.plan.domains) - 1
    assert row["outer_exits"]["count"] > 0  # the bounded law crosses outer spheres (recoveries)


def test_drake_run_at_the_rate_replans_live_and_reaches_the_goal(design):
    """One Drake run of the sampled-data diagram of the scene: the controller asks the sensing
    receding horizon for every window at the switch samples, goes through the predicted domains,
    reaches the goal without collision, and its verdicts hold per generation."""
    from srhc_drake.analysis.studies.sensing_rate import sampled_drake_records

    sc, d = design
    (rec,) = sampled_drake_records(sc, d, [3])
    assert rec["termination"] == "goal" and rec["min_clearance"] > 0
    assert rec["predicted_domains"] and rec["verdicts_hold"], rec
    assert rec["replans"] == len(d.plan.domains) - 1


@pytest.mark.parametrize(
    "argv, field",
    [
        (["run", "sensing_wall_2d", "--rate", "100"], "--u-max"),
        (["run", SCENE, "--robot", "unicycle"], "--robot"),
        (["montecarlo", SCENE, "--runs", "10"], "sensing.radius"),
        (["risk", SCENE, "--runs", "10"], "sensing.radius"),
        (["baselines", SCENE, "--runs", "10"], "sensing.radius"),
    ],
)
def test_what_stays_refused_is_one_line_of_bad_input(argv, field, capsys, tmp_path):
    from srhc_drake.cli.main import main

    if argv[0] == "run":
        argv = [*argv, "--out", str(tmp_path / "run")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert field in err and "\n" not in err and "Traceback" not in err


def test_a_scenario_with_sensing_and_a_rate_needs_an_input_bound():
    sc = load_scenario(SCENE)
    with pytest.raises(ValueError, match="controller.u_max"):
        sc.replace(controller=dataclasses.replace(sc.controller, u_max=0.0))


def test_srhc_sensing_runs_the_study_at_the_rate(tmp_path, capsys):
    """``srhc sensing`` on the scene: the sampled study end to end at a small size (the design,
    batch runs beside the full-knowledge design, Drake runs, their comparison, the risk
    statement), exit status 0 (certified, no collision)."""
    import json

    from srhc_drake.cli.main import main

    path = tmp_path / "s.json"
    assert main(["sensing", SCENE, "--runs", "40", "--drake-runs", "2", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "stated: P(collision)" in out and "Drake vs batch" in out
    doc = json.loads(path.read_text())
    b = doc["sensing_batch"]
    assert b["runs"] == 40 and b["risk_statement"]["covered"]["risk_bound"] <= 1e-3 * (1 + 1e-9)
    assert doc["full_knowledge_batch"]["runs"] == 40 and doc["drake"]["runs"] == 2
    assert doc["drake"]["runs_through_predicted_domains"] == 2


def test_the_diagram_of_a_scene_at_a_rate_is_the_sampled_one():
    """``srhc diagram`` draws what ``srhc run`` simulates: the sampled-data diagram (its sample
    logger), not the continuous one, for a scene that sets controller.rate_hz."""
    from srhc_drake.cli.diagram import graphviz_source

    src = graphviz_source(load_scenario(SCENE))
    assert "sample_logger" in src and "planner" not in src


def test_meshcat_at_the_rate_shows_what_the_planner_knows_when_it_knows_it(design):
    """Meshcat on one run of the sampled-data diagram of the scene (a local server, its messages
    and its StaticHtml replay decoded): every obstacle has a faint drawing, and the solid one is
    hidden until the planner knows the obstacle; at the end exactly the planner's known obstacles
    are solid, and in the replay each appears at the switch sample whose reached ε-ball sensed it
    (within a frame of 1/30 s); the sensing circle moves with the robot; the plan's drawing
    changes live (windows ahead are drawn, a domain that a replan dropped is hidden again)."""
    pytest.importorskip("msgpack")
    from pydrake.geometry import Meshcat, MeshcatParams

    from srhc_drake.diagrams.sampled import build_sampled_diagram, simulate_sampled
    from srhc_drake.viz.meshcat_view import ROOT
    from tests.test_meshcat import _animation_tracks, _html_messages, _scene_messages

    sc, d = design
    mc = Meshcat(MeshcatParams(host="localhost"))
    nav = build_sampled_diagram(sc, design=d, meshcat=mc)
    r = simulate_sampled(sc, 3, nav=nav, record=True)
    assert r.termination == "goal"
    msgs = _scene_messages(mc.port())
    J = len(sc.obstacles)
    objects = {m["path"]: m["object"] for m in msgs if m.get("type") == "set_object"}
    opacity = {
        p: objects[p]["materials"][0]["opacity"]
        for j in range(J)
        for p in (f"{ROOT}/unknown/{j}", f"{ROOT}/obstacles/{j}")
    }
    for j in range(J):
        assert opacity[f"{ROOT}/unknown/{j}"] < 0.5 and opacity[f"{ROOT}/obstacles/{j}"] == 1.0
    shown = {}  # the last visibility the live page was sent
    for m in msgs:
        if m.get("type") == "set_property" and m.get("property") == "visible":
            shown[m["path"]] = m["value"]
    # what the planner knows, and when: the start's ball, then the reached ε-ball of every
    # segment the run left at a switch sample (the goal segment senses nothing)
    known = nav.controller.source.rh.sensing.known
    replay = Sensing(SphereWorld.from_scenario(sc), sc.sensing.radius)
    replay.sense(sc.start_array, 0.0)
    initial = replay.known.copy()
    when = {}
    for s in r.markov.segments[:-1]:
        for j in replay.sense(s.center, s.eps):
            when[int(j)] = s.t_exit
    assert np.array_equal(replay.known, known) and (known & ~initial).any()
    for j in range(J):
        assert shown.get(f"{ROOT}/obstacles/{j}", True) == bool(known[j]), j
    fps = 30.0
    live, html = _animation_tracks(msgs), _animation_tracks(_html_messages(mc.StaticHtml()))
    for tracks in (live, html):
        for j in range(J):
            keys = tracks.get((f"{ROOT}/obstacles/{j}", ".visible"), [])
            assert (keys[:1] == [(0, False)]) == (not initial[j]), (j, keys)
            on = [f for f, v in keys if v]
            if j in when:  # appears once, at the switch sample that sensed it
                assert len(on) == 1 and abs(on[0] / fps - when[j]) <= 2 / fps, (j, on, when[j])
            else:
                assert not on, (j, keys)
        # the sensing circle is where the robot is, at every frame, and it moves
        ring = tracks[(f"{ROOT}/sensing", ".position")]
        assert ring == tracks[(f"{ROOT}/robot", ".position")]
        P = np.array([v for _, v in ring])
        assert np.allclose(P[0], [sc.start_array[0], 0.0, sc.start_array[1]])
        assert np.max(np.linalg.norm(P - P[0], axis=1)) > sc.sensing.radius
        # the plan changes live: a domain shown ahead of the robot and dropped by a replan
        dropped = [
            p
            for (p, name), keys in tracks.items()
            if p.startswith(f"{ROOT}/domains/")
            and p.count("/") == 3
            and [v for _, v in keys][-3:] == [False, True, False]
        ]
        assert dropped and all(shown[p] is False for p in dropped)
    drawn = {p.rsplit("/", 1)[0] for p in objects if p.startswith(f"{ROOT}/domains/")}
    assert len(drawn) > len(r.waypoints)  # windows ahead of the active domain are drawn too
