"""Tests of `srhc run` and `srhc diagram` (cli/run.py, cli/diagram.py)."""

from __future__ import annotations

import json
import shutil

import pytest

from srhc_drake.cli.main import main


def test_run_writes_report_png_and_replay(tmp_path, capsys):
    out = tmp_path / "demo"
    rc = main(
        [
            "run",
            "paper_fig2",
            "--seed",
            "1",
            "--out",
            str(out),
            "--summary",
            "--json",
            str(tmp_path / "r.json"),
            "--progress",
            "off",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    for name in ("report.json", "trajectory.png", "replay.html"):
        assert (out / name).is_file() and (out / name).stat().st_size > 1000
        assert str(out / name) in text
    r = json.loads((out / "report.json").read_text())
    assert r == json.loads((tmp_path / "r.json").read_text())
    assert r["reached_goal"] is True and r["collided"] is False
    assert r["outer_exits"] == 0 and r["recoveries"] == 0
    assert r["switches"] == len(r["markov_string"]["segments"]) >= 2
    assert r["max_switch_deviation"] < 1e-6
    segs = r["markov_string"]["segments"]
    assert r["arrival_time"] == pytest.approx(segs[-1]["t_exit"])
    assert r["control_energy"] == pytest.approx(sum(s["energy"] for s in segs))
    assert r["min_clearance"] > 0
    assert r["verdicts"]["all_hold"] is True  # analysis.studies.run_report
    assert (out / "trajectory.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "meshcat" in (out / "replay.html").read_text().lower()


@pytest.mark.parametrize(
    "argv, field",
    [
        (["run", "wind_2d", "--controller", "exact"], "controller.variant"),
        (["run", "paper_fig2", "--seed", "-1"], "--seed"),
        (["run", "paper_fig2", "--controller", "bounded", "--M", "-2"], "--M"),
        (["run", "no_such_scenario"], "scenario"),
        (["run", "paper_fig2", "--t-max", "0"], "--t-max"),
        (["run", "paper_fig2", "--rate", "0"], "--rate"),
        (["run", "paper_fig2", "--rate", "100", "--u-max", "-1"], "--u-max"),
        (["run", "paper_fig2", "--u-max", "10"], "--u-max"),
        (
            ["run", "paper_fig2", "--rate", "100", "--u-max", "10", "--controller", "exact"],
            "--controller",
        ),
    ],
)
def test_run_bad_input_is_one_line_and_status_2(tmp_path, capsys, argv, field):
    rc = main(argv + ["--out", str(tmp_path / "o"), "--progress", "off"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and field in err and "Traceback" not in err


def test_run_at_a_control_rate_with_an_input_bound(tmp_path, capsys):
    """``srhc run --rate 100 --u-max 10``: the sampled-data design's run, with its report, the
    Meshcat replay (sampled states as points), the proven bound said to cover the runs whose
    samples are all covered, and the per-run checks read for a sampled run."""
    out = tmp_path / "rate"
    argv = ["run", "paper_fig2", "--rate", "100", "--u-max", "10", "--out", str(out)]
    assert main(argv + ["--summary", "--progress", "off"]) == 0
    text = capsys.readouterr().out
    assert "100 Hz" in text and "P(collision, every sample covered) ≤" in text
    r = json.loads((out / "report.json").read_text())
    assert r["rate_hz"] == 100.0 and r["u_max"] == 10.0 and r["max_u"] <= 10.0 * (1 + 1e-12)
    assert r["reached_goal"] is True and r["collided"] is False
    assert 0 < r["risk_bound"] <= 1e-3 and r["design"]["u_max"] == 10.0
    assert "every sample covered" in r["risk_bound_meaning"]
    v = r["verdicts"]
    assert v["all_hold"], v["failed"]
    assert v["checks"]["inner_exits"]["max_switch_excess"] <= 0.0  # switches inside the balls
    assert r["samples"] >= 100 and r["lost"] == 0
    segs = r["markov_string"]["segments"]
    assert r["arrival_time"] == pytest.approx(segs[-1]["t_exit"])
    k = r["arrival_time"] * 100.0
    assert k == pytest.approx(round(k), abs=1e-9)  # the goal is reached at a sample
    if "verdicts" in r:
        assert r["verdicts"]["all_hold"] is True
    assert "meshcat" in (out / "replay.html").read_text().lower()


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` is not installed")
def test_diagram_command_renders_svg(tmp_path):
    svg = tmp_path / "d.svg"
    assert main(["diagram", "paper_fig2", "--svg", str(svg), "--dot", str(tmp_path / "d.dot")]) == 0
    assert "<svg" in svg.read_text()
    assert "digraph" in (tmp_path / "d.dot").read_text()


def test_diagram_command_without_dot(tmp_path, capsys, monkeypatch):
    import srhc_drake.cli.diagram as dc

    monkeypatch.setattr(dc.shutil, "which", lambda name: None)
    rc = main(["diagram", "paper_fig2", "--svg", str(tmp_path / "d.svg")])
    err = capsys.readouterr().err
    assert rc == 2 and "dot" in err and "graphviz" in err.lower()


def test_run_takes_the_rate_from_the_scenario(tmp_path):
    """A scenario with ``controller.rate_hz`` runs at that rate without --rate (the naive law:
    no ``u_max``), and the run's arrival or end is a sample time."""
    from srhc_drake.scenario import SCENARIO_DIR

    text = (SCENARIO_DIR / "paper_fig2.yaml").read_text()
    text = text.replace(
        "controller: {variant: exact, M: 5.0}", "controller: {variant: exact, rate_hz: 50.0}"
    )
    assert "rate_hz: 50.0" in text
    path = tmp_path / "fig2_50hz.yaml"
    path.write_text(text)
    out = tmp_path / "o"
    # 0.5 s ends in a time-out, a failed run (exit status 1); the report is written all the same
    assert main(["run", str(path), "--out", str(out), "--t-max", "0.5", "--progress", "off"]) == 1
    r = json.loads((out / "report.json").read_text())
    assert r["termination"] == "timeout"
    assert r["rate_hz"] == 50.0 and r["u_max"] is None and "risk_bound" not in r
    assert (
        r["samples"] == 25
    )  # t = 0, 0.02, ..., 0.48 (AdvanceTo(0.5) stops before the event at 0.5)


def _srhc(*argv, timeout=300):
    """``srhc`` in a child process (Drake's log lines go to the real stderr, not capsys)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])
    )
    return subprocess.run(
        [sys.executable, "-m", "srhc_drake.cli.main", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def test_run_without_meshcat_starts_no_server_and_a_timeout_exits_1(tmp_path):
    """A time-out is a failed run: exit status 1 with the reason; no Meshcat INFO line, though
    the replay is written."""
    proc = _srhc("run", "paper_fig2", "--t-max", "0.5", "--out", str(tmp_path / "o"))
    assert proc.returncode == 1, proc.stderr
    assert "Meshcat listening" not in proc.stdout + proc.stderr
    assert "certification failed" in proc.stderr and "timeout" in proc.stderr
    assert (tmp_path / "o" / "replay.html").stat().st_size > 1000
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert report["termination"] == "timeout" and not report["verdicts"]["all_hold"]


def test_run_meshcat_keeps_serving_for_wait_seconds(tmp_path):
    import time

    t0 = time.perf_counter()
    proc = _srhc(
        "run", "paper_fig2", "--t-max", "0.3", "--meshcat", "--wait", "2", "--out", str(tmp_path)
    )
    assert proc.returncode == 1  # the short run times out
    assert "Meshcat: http://localhost:" in proc.stdout
    assert "keeps serving" in proc.stdout and "for 2 s" in proc.stdout
    assert time.perf_counter() - t0 >= 2.0


def test_run_wait_needs_meshcat(capsys):
    assert main(["run", "paper_fig2", "--wait", "3"]) == 2
    assert "--wait" in capsys.readouterr().err
