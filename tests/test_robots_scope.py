"""``--robot`` on the point-only studies (issue 25, a user's vehicle): ``srhc sensing``, ``srhc
risk`` and ``srhc tradeoff`` run the point robot's SDE on the batch engine, so a vehicle is
refused with one line naming why and where it runs (exit 2); before, argparse answered
"unrecognized arguments" without a reason (cli/robot_scope.py)."""

from __future__ import annotations

import pytest

from srhc_drake.cli.main import main


@pytest.mark.parametrize("command", ["sensing", "risk", "tradeoff"])
@pytest.mark.parametrize("robot", ["docs_vehicle:make_plant", "unicycle"])
def test_vehicle_is_refused_with_one_line(capsys, command, robot):
    rc = main([command, "paper_fig2", "--robot", robot])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert "--robot" in err[0] and "batch engine" in err[0] and f"--robot {robot}" in err[0]
    if ":" in robot:
        assert "a user's Drake system" in err[0] and "--engine drake" in err[0]


def test_point_is_accepted(tmp_path):
    argv = ["tradeoff", "paper_fig2", "--robot", "point", "--q", "0", "--runs", "20"]
    assert main(argv + ["--no-reference"]) in (0, 1)
