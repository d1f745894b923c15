"""``--robot`` on the studies (issues 25, 26; cli/robot_scope.py): ``srhc sensing`` and ``srhc
tradeoff`` fly a user's plant (``module:factory``) on the Drake engine (tests/test_user_vehicle.py);
``srhc risk`` cannot run a user's plant by construction and refuses it with one line that says
why and what to run instead; the unicycle and the quadrotor are refused by every study with one
line naming their own study (exit 2), never argparse's "unrecognized arguments"."""

from __future__ import annotations

import pytest

from srhc_drake.cli.main import main


def test_risk_refuses_a_user_vehicle_saying_why_and_what_instead(capsys):
    rc = main(["risk", "paper_fig2", "--robot", "docs_vehicle:make_plant"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert "cannot run a user's Drake system" in err[0] and "point robot's SDE" in err[0]
    assert "srhc montecarlo paper_fig2 --robot docs_vehicle:make_plant --engine drake" in err[0]


@pytest.mark.parametrize("command", ["sensing", "risk", "tradeoff"])
def test_the_unicycle_is_refused_with_one_line(capsys, command):
    rc = main([command, "paper_fig2", "--robot", "unicycle"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert "--robot" in err[0] and "srhc montecarlo --robot unicycle" in err[0]


@pytest.mark.parametrize("command", ["sensing", "tradeoff"])
def test_an_unknown_user_module_is_bad_input(capsys, command):
    rc = main([command, "paper_fig2", "--robot", "no_such_module_xyz:f"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "cannot import 'no_such_module_xyz'" in err[0]


def test_point_is_accepted(tmp_path):
    argv = ["tradeoff", "paper_fig2", "--robot", "point", "--q", "0", "--runs", "20"]
    assert main(argv + ["--no-reference"]) in (0, 1)
