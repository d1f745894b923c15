"""Tests of ``srhc verify`` (srhc_drake.analysis.checks.verify, srhc_drake.cli.verify) through the CLI entry point."""

from __future__ import annotations

import json
import math

import pytest

from srhc_drake.analysis.checks.verify import exact_mean_exit_time_2d, format_table
from srhc_drake.cli.main import main


def test_verify_json_rows_exist_and_hold(tmp_path, capsys):
    out = tmp_path / "verify.json"
    rc = main(["verify", "--paths", "2000", "--seed", "3", "--json", str(out)])
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    rows = data["rows"]
    checks = [r["check"] for r in rows]
    for needle in (
        "P[inner exit] uncontrolled, n=2",
        "P[inner exit] uncontrolled, n=3",
        "outer exits, exact law",
        "E[energy] = -log g(x0), exact",
        "E[energy], paper law (18)",
        "E[exit time], paper law (18)",
        "P[outer exit], bounded M=2",
        "P[outer exit], bounded M=5",
        "outer exits, exact law q=1, n=2",
        "outer exits, exact law q=10, n=3",
        "E[q tau + energy] = -log psi(x0), q=1, n=2",
        "E[q tau + energy] = -log psi(x0), q=10, n=3",
        "E[exit time] = -d/dq log psi(x0), q=10, n=2",
        "P[outer exit], bounded M=2 q=1, n=3",
    ):
        assert any(c.startswith(needle) for c in checks), needle
    assert sum(c.startswith("P[inner exit] uncontrolled") for c in checks) == 6
    outer = next(r for r in rows if r["check"].startswith("outer exits"))
    assert outer["n_paths"] >= 10_000 and outer["estimate"] == 0
    for r in rows:
        if r["holds"] is not None:
            assert r["holds"], r
        if r["theory"] is not None and r["se"] is not None:
            assert abs(r["estimate"] - r["theory"]) <= 3 * r["se"]
    assert data["all_hold"] and rc == 0
    # the count says what was checked: rows with a theory value; the others are measurements
    with_theory = [r for r in rows if r["holds"] is not None]
    assert data["checks"] == len(with_theory) == data["held"]
    assert data["measured_only"] == len(rows) - len(with_theory) == 2
    assert f"{data['held']} of {data['checks']} checks hold" in text
    assert "2 rows without a theory value" in text


def test_verify_rejects_bad_paths(capsys):
    assert main(["verify", "--paths", "5"]) == 2
    assert "--paths" in capsys.readouterr().err


def test_exact_exit_time_formula_solves_its_ode():
    """w = g·E_h[τ] must satisfy (s²/2)(w'' + w'/r) = −g with w(ε) = w(R) = 0 (finite differences)."""
    eps, R = 0.25, 3.0
    L = math.log(R / eps)

    def w(r):
        return exact_mean_exit_time_2d(r, eps, R) * math.log(R / r) / L

    for r in (0.5, 1.0, 2.0):
        h = 1e-4
        d2 = (w(r + h) - 2 * w(r) + w(r - h)) / h**2
        d1 = (w(r + h) - w(r - h)) / (2 * h)
        assert 0.5 * (d2 + d1 / r) == pytest.approx(-math.log(R / r) / L, rel=1e-5)
    assert exact_mean_exit_time_2d(eps + 1e-9) == pytest.approx(0.0, abs=1e-6)


def test_format_table_marks_failures():
    t = format_table([{"check": "x", "theory": 1.0, "estimate": 2.0, "se": 0.1, "holds": False}])
    assert "NO" in t
