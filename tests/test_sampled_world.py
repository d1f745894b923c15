"""The sampled-data engine's World path, the World design at a rate, sensing in a World and the
BARN rate and sensing studies (issue 23 item 6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import Domain
from srhc_drake.engine.sampled import COLLISION, simulate_sampled
from srhc_drake.world.clearance import World
from srhc_drake.world.shapes import Ball, BallWorkspace, Box, BoxWorkspace

DOMS = [Domain(np.zeros(2), 1.0, 0.1, is_goal=True)]
START = [0.6, 0.0]


def _naive(world=None, footprint=0.0, **kw):
    return simulate_sampled(
        DOMS, START, rate_hz=50.0, n_paths=1500, seed=7, mode="naive", s=0.3, t_max=20.0,
        u_max=2.0, world=world, footprint=footprint, **kw,
    )  # fmt: skip


def _p(res):
    return float(np.mean(res.termination == COLLISION))


def test_wall_between_start_and_goal_is_hit():
    # a thin wall across the way to the goal: every run that arrives crossed it, so every run
    # collides (the run ends there)
    wall = Box.planar([0.3, 0.0], [0.05, 3.0])
    res = _naive(World([wall], BoxWorkspace([0.0, 0.0], [4.0, 4.0])))
    assert np.sum(res.termination == 0) == 0
    assert _p(res) > 0.95
    assert np.all(res.collision_object[res.termination == COLLISION] == -3)


def test_world_disc_is_conservative_against_the_ball_path():
    # one disc the held path can brush: the World bound overstates the hit probability (the
    # supporting-plane bound, union bound), never understates it
    o, r = np.array([0.3, 0.25]), 0.1
    ball = _naive(obstacles=(o[None, :], np.array([r])))
    world = _naive(World([Ball(o, r)]))
    pb, pw = _p(ball), _p(world)
    se = math.sqrt(max(pb * (1 - pb), 1e-4) / 1500)
    assert pb > 0.02
    assert pw >= pb - 3 * se


def test_footprint_equals_the_inflated_disc():
    o = np.array([0.3, 0.25])
    a = _naive(World([Ball(o, 0.05)]), footprint=0.05)
    b = _naive(World([Ball(o, 0.10)]))
    assert _p(a) > 0.02
    # the same bridge bounds up to rounding, the same streams: the same verdicts but for ties
    assert np.mean(a.termination != b.termination) < 0.01


def test_world_argument_errors():
    w = World([Ball([0.3, 0.25], 0.1)])
    with pytest.raises(InputError):
        _naive(w, obstacles=(np.zeros((1, 2)), np.ones(1)))
    with pytest.raises(InputError):
        _naive(None, footprint=0.1)
    with pytest.raises(InputError):
        _naive(w, footprint=-1.0)


def test_world_design_buffers_and_check():
    from srhc_drake.sampled.world_design import design_for_world, rate_buffers

    w = World([Ball([2.0, 0.0], 0.5)], BallWorkspace([0.0, 0.0], 5.0))
    b100 = rate_buffers(w, rate_hz=100, u_max=2, s=0.1, t_max=20)
    b20 = rate_buffers(w, rate_hz=20, u_max=2, s=0.1, t_max=20)
    assert 0 < b100["buffer"] < b20["buffer"] and 0 < b100["shell"] < b20["shell"]
    # the domain keeps 2 - 0.5 - 0.6 = 0.9 > w + δ + footprint: accepted
    d = [Domain(np.zeros(2), 0.6, 0.1, is_goal=True)]
    des = design_for_world(w, d, [0.3, 0.0], rate_hz=100, u_max=2, s=0.1, t_max=20,
                           footprint=0.15, time_penalty=50.0)  # fmt: skip
    assert des.risk_bound <= 1e-3 * (1 + 1e-9) and des.feasible
    # without a time penalty: the bounded law's M per domain (no law tables)
    des0 = design_for_world(w, d, [0.3, 0.0], rate_hz=100, u_max=2, s=0.1, t_max=20,
                            footprint=0.15)  # fmt: skip
    assert des0.risk_bound == pytest.approx(des.risk_bound, rel=1e-12)
    assert des0.M[0] > 0 and des0.feasible
    # a domain that reaches to within the footprint of the disc: refused
    d2 = [Domain(np.zeros(2), 1.3, 0.1, is_goal=True)]
    with pytest.raises(PlanningError, match="domain 1"):
        design_for_world(w, d2, [0.3, 0.0], rate_hz=100, u_max=2, s=0.1, t_max=20,
                         footprint=0.15)  # fmt: skip


def test_world_sensing_knows_a_box_by_its_nearest_point():
    from srhc_drake.planning.world_sensing import WorldSensing

    box = Box.planar([3.0, 0.0], [2.0, 2.0])  # nearest point 2.0 from the origin
    far = Ball([0.0, 6.0], 0.5)  # 5.5 from the origin
    sen = WorldSensing(World([box, far]), radius=2.1)
    assert sen.sense([0.0, 0.0]).tolist() == [0]
    assert sen.known.tolist() == [True, False]
    assert len(sen.known_world().obstacles) == 1
    sen2 = WorldSensing(World([box, far]), radius=1.9)
    assert sen2.sense([0.0, 0.0]).size == 0
    assert sen.reach(np.array([[0.5, 0.0]]))[0] == pytest.approx(1.6)


def test_barn_rate_study_one_world():
    from srhc_drake.analysis.studies.barn import barn_study
    from srhc_drake.analysis.studies.barn_worlds import BarnSettings

    doc = barn_study([0], runs=100, settings=BarnSettings(footprint=0.15), rate=100.0, u_max=2.0)
    row = doc["rows"][0]
    assert row["lowest_rate_planned"] == 50.0  # 20 Hz: footprint + pad 0.55 m is too wide
    assert [r["planned"] for r in row["rates"]] == [False, True, True]
    assert row["collisions"] == 0 and row["uncovered"] == 0
    assert row["success"] >= 0.95
    assert row["risk_bound"] <= 1e-3 * (1 + 1e-9)
    with pytest.raises(InputError):
        barn_study([0], runs=10, rate=100.0)


def test_barn_sensing_study_one_world():
    from srhc_drake.analysis.studies.barn import barn_study
    from srhc_drake.analysis.studies.barn_worlds import BarnSettings

    doc = barn_study([0], runs=100, settings=BarnSettings(), sensing=2.0)
    row = doc["rows"][0]
    assert row["reached_goal"] and row["certified"]
    assert 0 < row["known"] < 209  # the posts far from the route stay unknown
    assert row["collisions"] == 0 and row["success"] >= 0.95


def test_drake_runs_in_a_barn_world_take_the_world_clearance():
    from srhc_drake.analysis.studies.barn_drake import barn_drake_agreement

    doc = barn_drake_agreement([0], n_drake=3, n_batch=300)
    row = doc["rows"][0]
    assert row["drake_arrived"] == 3
    assert row["drake_collisions"] == 0 and row["drake_verdict_failures"] == 0
    # the arrival means agree within 4 standard errors of their difference
    assert abs(row["mean_drake"] - row["mean_batch"]) <= 4 * row["se_difference"]


def test_world_design_time_penalty_runs_through_the_design_command():
    """One q-aware sampled command for every design: a World design with q > 0 carries its law
    tables (exact, M = 0) as ``law_tables``, and the command the Drake controller reads
    (``sampled_control_point`` on ``point_params``) is the time-penalised exact law of the
    continuous engine (``time_penalty.control_row_q``), saturated at u_max, with the recovery
    pull −u_max (x − c)/r beyond R."""
    from srhc_drake.exitlaw.time_penalty import control_row_q
    from srhc_drake.sampled.commands import sampled_control_point
    from srhc_drake.sampled.world_design import design_for_world

    w = World([Ball([2.0, 0.0], 0.5)], BallWorkspace([0.0, 0.0], 5.0))
    d = [Domain(np.zeros(2), 0.6, 0.1, is_goal=True)]
    des = design_for_world(w, d, [0.3, 0.0], rate_hz=100, u_max=2, s=0.1, t_max=20,
                           time_penalty=50.0)  # fmt: skip
    assert des.time_penalty == 50.0 and des.law_tables is not None
    params = des.point_params[0]
    s2, u_max = 0.01, 2.0
    checked = 0
    assert 0.6 + des.shell < 0.75
    for r in np.linspace(0.105, 0.75, 40):
        x = np.array([r * math.cos(0.3), r * math.sin(0.3)])
        u = np.zeros(2)
        code = sampled_control_point(x, params, u)
        if r < 0.6:
            ref = np.zeros((1, 2))
            control_row_q(x[None, :], 0, np.zeros(2), 0.1, 0.6, s2, des.law_tables, 0, ref)
            ref = ref[0] * min(1.0, u_max / np.linalg.norm(ref[0]))
            assert code == 0
            np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-15)
            checked += 1
        else:  # the recovery shell (code 1) and beyond it (2, lost): the pull toward c
            assert code == (1 if r <= 0.6 + des.shell else 2)
            np.testing.assert_allclose(u, -u_max * x / r, rtol=1e-12)
    assert checked > 20


def test_barn_drake_runs_every_shipped_world_when_none_is_named(monkeypatch):
    """``srhc barn --drake N`` without ``--worlds`` passes ``None``: every shipped world (it
    crashed with a TypeError after the whole batch study)."""
    import srhc_drake.world.barn as barn
    from srhc_drake.analysis.studies.barn_drake import barn_drake_agreement

    monkeypatch.setattr(barn, "BARN_WORLD_IDS", (0,))
    doc = barn_drake_agreement(None, n_drake=2, n_batch=100)
    assert [r["world"] for r in doc["rows"]] == [0]
    assert doc["summary"]["drake_runs"] == 2


def test_a_bad_drake_flag_is_refused_before_the_study(monkeypatch, capsys):
    """A bad ``--drake`` costs no runs: one line and exit 2 before the batch study starts."""
    import srhc_drake.analysis.studies.barn as study
    from srhc_drake.cli.main import main

    def no_study(*args, **kwargs):
        raise AssertionError("the study ran before the flag was checked")

    monkeypatch.setattr(study, "barn_study", no_study)
    assert main(["barn", "--worlds", "0", "--runs", "10", "--drake", "1"]) == 2
    assert main(["barn", "--worlds", "0", "--runs", "10", "--drake", "5", "--sensing", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("drake" in line for line in err)
