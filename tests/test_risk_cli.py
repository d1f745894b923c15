"""``srhc risk``, ``srhc montecarlo --rate`` and ``srhc plan --rate`` (issue 12), at small sizes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from srhc_drake.cli.main import main
from srhc_drake.core.errors import InputError
from tests.scenes import SMALL_SCENE


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    p = tmp_path_factory.mktemp("risk") / "small.yaml"
    p.write_text(SMALL_SCENE)
    return str(p)


def test_montecarlo_at_a_rate_writes_the_sampled_fields(scene, tmp_path, capsys):
    out = tmp_path / "mc.json"
    rc = main(
        ["montecarlo", scene, "--rate", "50", "--u-max", "4", "--runs", "200", "--json", str(out)]
    )
    doc = json.loads(out.read_text())
    for key in (
        "rate_hz",
        "u_max",
        "collisions",
        "collision_ci",
        "outer_exits",
        "recoveries",
        "risk_bound",
    ):
        assert key in doc
    assert doc["rate_hz"] == 50.0 and doc["u_max"] == 4.0
    assert rc == (0 if doc["collisions"] == 0 else 1)
    assert doc["naive"]["u_peak"] > doc["sampled"]["u_peak"]
    out = capsys.readouterr().out
    assert "proven bound" in out and "stated: P(collision) ≤" in out
    # the risk statement beside risk_bound, its numbers consistent with the row
    st, s = doc["risk_statement"], doc["sampled"]
    assert st["covered"]["risk_bound"] == doc["risk_bound"]
    assert st["total_upper"] == pytest.approx(
        min(1.0, doc["risk_bound"] + s["uncovered"]["upper95_one_sided"])
    )
    assert st["ledger"]["upper"] == pytest.approx(
        s["ledger"]["mean"] + 1.6449 * s["ledger"]["se"], rel=1e-4
    )
    assert st["collision_upper"] == min(st["total_upper"], st["ledger_bounded"]["upper"])
    assert st["ledger_bounded"]["upper"] >= st["ledger_bounded"]["mean"] + 7 * 2 * 3.6 / (3 * 200)
    # the design's plan is certified with (19s), and every run that arrived passes every check
    assert doc["certificate"]["holds"] and doc["certificate"]["conditions"]["(19s)"]["holds"]
    assert s["verdicts"]["all_hold"] == s["goal"]["count"] > 0


def test_risk_statement_adds_what_the_conditional_bound_leaves_out():
    """With lost/uncovered runs (the u_max = 5 look-ahead robot: 22 % uncovered, 17 collisions
    in 10⁴ under a risk_bound of 1e-3) the stated limit is the total or the ledger, not
    risk_bound; with no uncovered run it is risk_bound + the Clopper–Pearson allowance."""
    from types import SimpleNamespace

    from srhc_drake.analysis.studies.sampled import _binomial, ledger_bounded, risk_statement

    design = SimpleNamespace(risk_bound=1e-3)
    rng = np.random.default_rng(0)

    def row(uncovered, ledger, collisions):
        return {
            "uncovered": _binomial(uncovered, 10_000),
            "collisions": collisions,
            "runs": 10_000,
            "collision_upper95": _binomial(collisions, 10_000)["upper95_one_sided"],
            "ledger": {"mean": float(ledger.mean()), "se": float(ledger.std() / 100)},
            "ledger_bounded": ledger_bounded(ledger),
            "lost": _binomial(uncovered, 10_000),
            "visit_ledger": {"mean": 0.5, "se": 0.01},
        }

    bad = risk_statement(design, row(2200, rng.exponential(4e-3, 10_000), 17))
    assert bad["total_upper"] > 0.2
    assert bad["collision_upper"] == bad["ledger_bounded"]["upper"] < 0.01
    assert bad["measured"]["collisions"] / 1e4 > design.risk_bound  # risk_bound alone misleads
    assert bad["collision_upper"] >= bad["measured"]["collisions"] / 1e4
    good = risk_statement(design, row(0, np.full(10_000, 0.05), 0))
    assert good["collision_upper"] == good["total_upper"]
    assert 1e-3 < good["total_upper"] < 1e-3 + 3.1e-4  # CP one-sided 95 % of 0/10⁴ ≈ 3.0e-4


def test_the_stopped_ledger_limit_does_not_overclaim_on_a_missed_tail():
    """Ledgers of 10⁴ runs from a heavy-tailed law, P(L = 1) = 10⁻⁴, else 10⁻¹³, in a sample that
    drew no tail value: mean + 1.645 SE (normal approximation) claims ≈ 10⁻¹³, below the true
    E[L] ≈ 10⁻⁴ — it fails; the empirical-Bernstein limit of the stopped ledger holds."""
    from srhc_drake.analysis.statistics import empirical_bernstein_upper
    from srhc_drake.analysis.studies.sampled import ledger_bounded

    L = np.full(10_000, 1e-13)
    true_mean = 1e-4 * 1.0 + (1 - 1e-4) * 1e-13
    assert L.mean() + 1.645 * L.std() / 100 < true_mean
    up = ledger_bounded(L)["upper"]
    assert up >= 2 * true_mean and up == pytest.approx(empirical_bernstein_upper(L, 2.0), rel=1e-9)
    with pytest.raises(InputError, match="x"):
        empirical_bernstein_upper([0.5, 3.0], 2.0)


def test_risk_chart(scene, tmp_path):
    js, png = tmp_path / "risk.json", tmp_path / "risk.png"
    main(
        [
            "risk",
            scene,
            "--rates",
            "50,200",
            "--u-max",
            "4",
            "--runs",
            "100",
            "--json",
            str(js),
            "--png",
            str(png),
        ]
    )
    doc = json.loads(js.read_text())
    assert doc["rates"] == [50.0, 200.0]
    assert len(doc["sampled"]) == len(doc["naive"]) == 2
    # a faster rate needs a smaller buffer for the same target
    assert doc["sampled"][1]["buffer"] < doc["sampled"][0]["buffer"]
    assert png.stat().st_size > 10_000


def test_risk_chart_with_one_input_bound_per_rate(scene, tmp_path):
    js = tmp_path / "risk.json"
    main(["risk", scene, "--rates", "50,200", "--u-max", "3,4", "--runs", "30", "--json", str(js)])
    doc = json.loads(js.read_text())
    assert doc["u_max"] == doc["u_max_per_rate"] == [3.0, 4.0]
    assert [r["design"]["u_max"] for r in doc["sampled"]] == [3.0, 4.0]
    assert all(r["certificate_holds"] for r in doc["sampled"])


def test_plan_prints_the_bound_at_a_rate(scene, capsys):
    main(["plan", scene, "--rate", "100", "--u-max", "4"])
    out = capsys.readouterr().out
    assert "sampled-data design at 100 Hz" in out and "proven bound" in out
    assert "this is not P(collision)" in out and "(19s)" in out


@pytest.mark.parametrize(
    "argv, field",
    [
        (["risk", "paper_fig2", "--rates", "a,b"], "--rates"),
        (["risk", "paper_fig2", "--rates", "100", "--u-max", "-1"], "--u-max"),
        (["risk", "paper_fig2", "--rates", "100,200", "--u-max", "1,2,3"], "--u-max"),
        (["risk", "paper_fig2", "--rates", "100", "--u-max", "x"], "--u-max"),
        (["montecarlo", "paper_fig2", "--rate", "0"], "--rate"),
        (["plan", "paper_fig2", "--rate", "100", "--t-max", "nan"], "--t-max"),
    ],
)
def test_bad_rate_input_is_one_line_and_status_2(argv, field, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]


def test_scenario_rate_selects_the_sampled_study(tmp_path):
    """controller.rate_hz / u_max in the YAML: montecarlo runs the sampled study without flags."""
    p = tmp_path / "rated.yaml"
    p.write_text(
        SMALL_SCENE.replace(
            "controller: {variant: exact, M: 2.0}",
            "controller: {variant: exact, M: 2.0, rate_hz: 50.0, u_max: 4.0}",
        )
    )
    out = tmp_path / "mc.json"
    main(["montecarlo", str(p), "--runs", "50", "--json", str(out)])
    doc = json.loads(out.read_text())
    assert doc["rate_hz"] == 50.0 and doc["u_max"] == 4.0
