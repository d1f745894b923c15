"""Progress of long computations (issue 14: no sub-command silent for more than a minute)."""

import io

from srhc_drake.core.progress import Heartbeat, progress_bar


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_heartbeat_prints_only_after_its_interval():
    clock, out = _Clock(), io.StringIO()
    hb = Heartbeat(100, desc="batch exact", unit="runs", interval=30.0, stream=out, clock=clock)
    clock.t = 29.0
    hb.update(10)
    assert out.getvalue() == ""
    clock.t = 31.0
    hb.update(10)
    assert out.getvalue() == "srhc: batch exact: 20/100 runs, 31 s\n"
    clock.t = 45.0
    hb.update(10)  # less than 30 s after the last line: nothing
    assert out.getvalue().count("\n") == 1
    clock.t = 62.0
    hb.update(10)
    assert out.getvalue().splitlines()[-1] == "srhc: batch exact: 40/100 runs, 62 s"


def test_progress_bar_off_a_terminal_is_a_heartbeat(monkeypatch):
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert isinstance(progress_bar(10, desc="d", unit="runs", enabled=True), Heartbeat)
    assert not isinstance(progress_bar(10, desc="d", unit="runs", enabled=False), Heartbeat)
    assert not isinstance(
        progress_bar(10, desc="d", unit="runs", enabled=True, force_bar=True), Heartbeat
    )


def test_a_study_off_a_terminal_reports_progress(monkeypatch, capsys):
    """run_study with stderr not a terminal prints heartbeat lines (interval 0 here), and none
    with progress off."""
    from srhc_drake.analysis.studies.montecarlo import run_study
    from srhc_drake.core import progress
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

    scenario = load_scenario("paper_fig2")
    plan = plan_scenario(scenario)
    monkeypatch.setattr(progress, "HEARTBEAT_S", 0.0)
    run_study(scenario, plan, "exact", runs=40, seed=1, chunk=20, progress=True, verdicts=False)
    lines = capsys.readouterr().err.splitlines()
    assert [ln.split(": ")[2].split(",")[0] for ln in lines] == ["20/40 runs", "40/40 runs"]
    run_study(scenario, plan, "exact", runs=40, seed=1, chunk=20, progress=False, verdicts=False)
    assert capsys.readouterr().err == ""
