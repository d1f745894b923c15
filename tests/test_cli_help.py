"""The command line explains itself: every flag has a help text, the shipped scenarios are listed
where a scenario is asked for, ``--version`` answers."""

from __future__ import annotations

import argparse

import pytest

from srhc_drake.cli import main as cli
from srhc_drake.scenario import list_scenarios


def _subparser(name: str) -> argparse.ArgumentParser:
    parser = cli.build_parser(only=name)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_every_flag_has_help(name):
    p = _subparser(name)
    for action in p._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        text = (action.help or "").strip()
        flag = "/".join(action.option_strings) or action.dest
        assert text and text != argparse.SUPPRESS, f"srhc {name} {flag} has no help text"
        assert "unused" not in text.lower(), f"srhc {name} {flag}: {text}"


def test_top_level_help_lists_scenarios_and_exit_statuses(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "The ``srhc``" not in out
    for name in list_scenarios():
        assert name in out
    assert "exit status" in out


@pytest.mark.parametrize("name", [n for n in cli.COMMANDS if n in ("plan", "run", "montecarlo")])
def test_scenario_commands_list_the_shipped_scenarios(name, capsys):
    with pytest.raises(SystemExit):
        cli.main([name, "--help"])
    out = capsys.readouterr().out
    for scenario in list_scenarios():
        assert scenario in out


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("srhc-drake ")
