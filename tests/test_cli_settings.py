"""The thin command line (issues 22, 25, 26): shared flags with no abbreviation and a suggestion
for a typo, the control settings resolved once with every flag that does not act refused, one
verdict rule for every study (time-outs included, reported as time-outs), the per-run table.

Each test fails on the code before this change: ``--run 100`` was taken as ``--runs``; an unknown
flag got argparse's bare "unrecognized arguments"; ``montecarlo --u-max`` without a rate, ``plan
--u-max/--risk/--t-max`` without a rate, ``--risk 2`` and the point robot's ``--look-ahead`` were
accepted; ``tradeoff`` planned a sensing scene with every obstacle known; a study whose runs all
timed out, or whose vehicle collided 187 times in 200 runs, exited 0; a run that timed out before
its first switch failed ``v_decrease``; there was no ``--table``.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from srhc_drake.cli.main import main as _main
from srhc_drake.core.errors import InputError
from srhc_drake.scenario import load_scenario
from srhc_drake.scenario.settings import DESIGN_U_MAX, ControlSettings

BASE = """name: base
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [-1.5, 1.6], radius: 0.5}
start: [-3.0, 0.0]
goal: [0.0, 0.0]
goal_tolerance: 0.2
diffusion: {kind: scalar, scale: 0.5}
"""


def main(argv) -> int:
    """``srhc ARGV`` in-process; a usage error (argparse's SystemExit) as its exit status."""
    try:
        return _main(argv)
    except SystemExit as exc:
        return int(exc.code)


def _one_line_error(capsys, rc, *needles):
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert "\n" not in err and "Traceback" not in err, err
    for n in needles:
        assert n in err, err
    return err


# ------------------------------------------------------------------ settings, resolved once
def test_settings_defaults_come_from_the_scenario_once():
    sc = load_scenario("paper_fig2")
    st = ControlSettings.resolve(sc)
    assert st.rate_hz is None and st.u_max is None and st.robot == "point"
    assert st.design_u_max == DESIGN_U_MAX and st.design_t_max == 20.0 and st.risk == 1e-3
    st = ControlSettings.resolve(sc, rate=50, u_max=3, risk=0.01)
    assert (st.rate_hz, st.u_max, st.design_u_max, st.risk) == (50.0, 3.0, 3.0, 0.01)
    assert {"rate_hz", "u_max", "risk"} <= st.given
    rate_sc = load_scenario("sensing_wall_rate_2d")
    st = ControlSettings.resolve(rate_sc)
    assert st.rate_hz == float(rate_sc.controller.rate_hz) > 0
    assert st.u_max == float(rate_sc.controller.u_max) > 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.rate_hz = 1.0


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(rate=-1), "--rate"),
        (dict(rate=float("nan")), "--rate"),
        (dict(risk=2), "--risk"),
        (dict(risk=1), "--risk"),
        (dict(u_max=5, sampled_only=True), "--u-max"),
        (dict(t_max=5, sampled_only=True), "--t-max"),
        (dict(risk=0.01, sampled_only=True), "--risk"),
        (dict(look_ahead=0.3), "--look-ahead"),
        (dict(q_v=3), "--q-v"),
        (dict(robot="unicycle", q_v=3), "--q-v"),
        (dict(robot="quadrotor", v_max=1), "--v-max"),
        (dict(time_penalty=-1), "--time-penalty"),
    ],
)
def test_settings_refuse_what_does_not_act(kw, field):
    with pytest.raises(InputError) as info:
        ControlSettings.resolve(load_scenario("paper_fig2"), **kw)
    assert info.value.field == field


# ------------------------------------------------------------------ the parser
def test_no_abbreviation_and_a_suggestion(capsys):
    # before: '--run 100' was taken as '--runs 100' and the study ran
    rc = main(["montecarlo", "paper_fig2", "--run", "100"])
    _one_line_error(capsys, rc, "--run", "did you mean --runs?")
    rc = main(["run", "paper_fig2", "--seeds", "3"])
    _one_line_error(capsys, rc, "--seeds", "did you mean --seed?")
    rc = main(["plan", "paper_fig2", "--rat=50"])
    _one_line_error(capsys, rc, "--rat", "did you mean --rate?")
    rc = main(["risk", "paper_fig2", "--zzzzzz"])
    _one_line_error(capsys, rc, "--zzzzzz", "--help")


def test_unknown_flag_in_a_subprocess_is_one_line():
    p = subprocess.run(
        [sys.executable, "-m", "srhc_drake.cli", "montecarlo", "paper_fig2", "--run", "5"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2
    assert p.stderr.strip() == (
        "srhc montecarlo: error: unrecognized argument --run (did you mean --runs?)"
    )


def test_shared_flags_keep_their_help_and_defaults():
    from srhc_drake.cli import main as cli

    def flags(name):
        parser = cli.build_parser(only=name)
        sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
        return {o: a for a in sub.choices[name]._actions for o in a.option_strings}

    mc, run, plan, sensing = flags("montecarlo"), flags("run"), flags("plan"), flags("sensing")
    assert mc["--runs"].default == 1000 and sensing["--runs"].default == 10_000
    assert mc["--seed"].default == 0 and plan["--seed"].default is None
    assert run["--out"].default == "out/run" and mc["--out"].default is None
    assert run["--seed"].help == "noise seed (default 0)"
    assert mc["--u-max"].help == "input bound (default: controller.u_max, else 10)"
    for f in ("--robot", "--look-ahead", "--v-max", "--q-v", "--wind-sigma"):
        assert mc[f].help == run[f].help


@pytest.mark.parametrize(
    "argv, field",
    [
        # before: montecarlo ran the unbounded law, plan did nothing with the flags
        (["montecarlo", "paper_fig2", "--u-max", "5"], "--u-max"),
        (["montecarlo", "paper_fig2", "--t-max", "5"], "--t-max"),
        (["plan", "paper_fig2", "--u-max", "10"], "--u-max"),
        (["plan", "paper_fig2", "--risk", "0.01"], "--risk"),
        (["plan", "paper_fig2", "--t-max", "5"], "--t-max"),
        (["montecarlo", "paper_fig2", "--rate", "50", "--risk", "2"], "--risk"),
        (["plan", "paper_fig2", "--rate", "50", "--risk", "5"], "--risk"),
        (["montecarlo", "paper_fig2", "--look-ahead", "0.3"], "--look-ahead"),
        (["montecarlo", "paper_fig2", "--q-v", "3"], "--q-v"),
        (["run", "paper_fig2", "--q-v", "3"], "--q-v"),
        (["montecarlo", "paper_fig2", "--robot", "unicycle", "--u-max", "1"], "--u-max"),
        (["montecarlo", "paper_fig2", "--rate", "50", "--controller", "paper"], "--controller"),
        (["montecarlo", "paper_fig2", "--batch-runs", "5"], "--batch-runs"),
        (["montecarlo", "paper_fig2", "--table", "t.txt"], "--table"),
        # before: tradeoff planned a sensing scene as if every obstacle were known
        (["tradeoff", "sensing_wall_2d", "--runs", "5"], "sensing.radius"),
        (["tradeoff", "sensing_wall_rate_2d", "--runs", "5"], "sensing.radius"),
    ],
)
def test_flags_that_do_not_act_are_refused(argv, field, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _one_line_error(capsys, main(argv), field)


def test_tradeoff_refuses_a_control_rate(tmp_path, capsys):
    p = tmp_path / "rate.yaml"
    p.write_text(BASE + "controller: {variant: exact, rate_hz: 50, u_max: 5}\n")
    _one_line_error(capsys, main(["tradeoff", str(p), "--runs", "5"]), "controller.rate_hz")


# ------------------------------------------------------------------ one verdict rule
def test_a_study_whose_runs_time_out_fails(tmp_path, capsys):
    """Every run times out (t_max 0.05 s): exit 1, reported as time-outs; before, exit 0 with
    --no-verdicts, and with verdicts each run also failed v_decrease ('no switch happened')."""
    p = tmp_path / "short.yaml"
    p.write_text(BASE + "simulation: {t_max: 0.05}\n")
    js = tmp_path / "mc.json"
    assert main(["montecarlo", str(p), "--runs", "40", "--quiet", "--no-verdicts"]) == 1
    assert "40 of 40 runs timed out" in capsys.readouterr().out
    assert main(["montecarlo", str(p), "--runs", "40", "--quiet", "--json", str(js)]) == 1
    doc = json.loads(js.read_text())
    assert doc["verdict"]["exit_status"] == 1
    assert "exact: 40 of 40 runs timed out" in doc["verdict"]["reasons"]
    s = doc["studies"]["exact"]
    assert s["timeouts"] == 40
    # a time-out before the first switch is not a failure of (19): v_decrease is not evaluated
    vd = s["verdicts"]["counts"]["v_decrease"]
    assert vd["fails"] == 0 and vd["unchecked"] == 40


def test_a_passing_study_exits_0(capsys):
    assert main(["montecarlo", "paper_fig2", "--runs", "50", "--quiet"]) == 0
    assert capsys.readouterr().out.strip().endswith("verdict: holds")


def test_a_vehicle_study_that_collides_fails(tmp_path, capsys):
    """issue 25 item 2: 187 collisions in 200 runs exited 0."""
    js = tmp_path / "u.json"
    rc = main(
        [
            "montecarlo",
            "paper_fig2",
            "--robot",
            "unicycle",
            "--rate",
            "50",
            "--u-max",
            "1e-6",
            "--runs",
            "200",
            "--quiet",
            "--json",
            str(js),
        ]
    )
    assert rc == 1
    doc = json.loads(js.read_text())
    assert doc["batch_vehicle"]["collisions"] > 0
    assert any("collided" in r for r in doc["verdict"]["reasons"])


def test_check_run_reports_a_time_out_as_a_time_out():
    from srhc_drake.core.markov import MarkovString, Segment
    from srhc_drake.planning.verdicts import check_run

    sc = load_scenario("paper_fig2")
    from srhc_drake.planning.plan_selection import plan_scenario

    plan = plan_scenario(sc)
    d = plan.domains[0]
    x0 = np.asarray(sc.start_array, float)
    seg = Segment(
        domain=0,
        center=np.asarray(d.center),
        R=d.R,
        eps=d.eps,
        t_entry=0.0,
        t_exit=1.0,
        x_entry=x0,
        x_exit=x0,
        exit="timeout",
        energy=0.1,
    )
    ms = MarkovString(segments=[seg], termination="timeout", min_clearance=0.5)
    v = check_run(ms, scenario=sc, V=plan.navigation_function())
    assert v.checks["v_decrease"].holds is None
    assert "timed out" in v.checks["v_decrease"].info["reason"]
    assert not v.all_hold and v.checks["reached_goal"].holds is False


# ------------------------------------------------------------------ the per-run table
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_table_one_row_per_run(tmp_path, suffix, capsys):
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    table = tmp_path / f"runs{suffix}"
    js = tmp_path / "mc.json"
    rc = main(
        [
            "montecarlo",
            "paper_fig2",
            "--runs",
            "30",
            "--controller",
            "exact,paper",
            "--quiet",
            "--table",
            str(table),
            "--json",
            str(js),
        ]
    )
    assert rc in (0, 1)
    t = (pcsv.read_csv(table) if suffix == ".csv" else pq.read_table(table)).to_pydict()
    assert len(t["run"]) == 60
    for col in (
        "variant",
        "run",
        "seed",
        "termination",
        "arrival_time",
        "energy",
        "collided",
        "domains_passed",
        "recoveries",
    ):
        assert col in t
    doc = json.loads(js.read_text())
    for label in ("exact", "paper"):
        rows = [i for i, v in enumerate(t["variant"]) if v == label]
        assert [t["run"][i] for i in rows] == list(range(30))
        s = doc["studies"][label]
        assert sum(t["collided"][i] for i in rows) == s["collisions"]
        assert sum(t["termination"][i] == "timeout" for i in rows) == s["timeouts"]
        goal = [t["arrival_time"][i] for i in rows if t["termination"][i] == "goal"]
        ok = [
            t["arrival_time"][i]
            for i in rows
            if t["termination"][i] == "goal" and not t["collided"][i] and t["outer_exits"][i] == 0
        ]
        assert len(goal) >= s["successes"]
        assert np.mean(ok) == pytest.approx(s["arrival_time"]["mean"], rel=1e-12)


def test_a_sensing_study_whose_runs_time_out_fails(tmp_path, capsys):
    """issue 25 item 2: `srhc sensing` with most runs timed out exited 0."""
    from srhc_drake.scenario import SCENARIO_DIR

    text = (SCENARIO_DIR / "sensing_wall_2d.yaml").read_text()
    p = tmp_path / "short_sensing.yaml"
    p.write_text(
        text.replace("name: sensing_wall_2d", "name: short_sensing")
        + "\nsimulation: {t_max: 0.5}\n"
    )
    js = tmp_path / "s.json"
    assert main(["sensing", str(p), "--runs", "20", "--json", str(js)]) == 1
    doc = json.loads(js.read_text())
    assert doc["sensing_batch"]["timeouts"]["count"] == 20
    assert "sensing plan, batch: 20 of 20 runs timed out" in doc["verdict"]["reasons"]
    assert capsys.readouterr().out.strip().splitlines()[-1].startswith("verdict: FAILS")
