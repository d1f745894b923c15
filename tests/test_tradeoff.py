"""``srhc tradeoff`` (srhc_drake.analysis.studies.tradeoff, srhc_drake.cli.tradeoff): the energy–time trade-off."""

from __future__ import annotations

import json

import pytest

from srhc_drake.analysis.studies.tradeoff import parse_penalties
from srhc_drake.cli.main import main
from srhc_drake.core.errors import InputError


def test_tradeoff_json_png_and_verdict(tmp_path, capsys):
    out, png = tmp_path / "t.json", tmp_path / "t.png"
    rc = main(
        [
            "tradeoff",
            "keep_in_disc",
            "--q",
            "0,10",
            "--runs",
            "200",
            "--json",
            str(out),
            "--png",
            str(png),
        ]
    )
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    assert png.stat().st_size > 0
    pts = data["points"]
    assert [p["q"] for p in pts] == [0.0, 10.0] and data["reference"]["variant"] == "paper"
    for p in pts:
        assert p["runs"] == 200 and p["collisions"] == 0 and p["outer_exits"] == 0
        assert p["arrival"]["n"] == p["goal"]
    # a time penalty buys arrival time with energy (far beyond the standard errors here)
    a0, a1 = pts[0]["arrival"], pts[1]["arrival"]
    e0, e1 = pts[0]["energy"], pts[1]["energy"]
    assert a1["mean"] + 5 * a1["se"] < a0["mean"] - 5 * a0["se"]
    assert e1["mean"] - 5 * e1["se"] > e0["mean"] + 5 * e0["se"]
    assert data["all_zero_collisions"] and rc == 0
    assert "0 collisions and 0 outer exits at every q" in text


def test_parse_penalties():
    assert parse_penalties("0, 0.1,1") == [0.0, 0.1, 1.0]
    for bad in ("", "a", "-1", "nan"):
        with pytest.raises(InputError, match="--q"):
            parse_penalties(bad)


def test_tradeoff_bad_input_exits_2(capsys):
    assert main(["tradeoff", "keep_in_disc", "--q", "-1", "--runs", "10"]) == 2
    assert "--q" in capsys.readouterr().err


def test_tradeoff_figure_ticks_are_plain_and_labels_alternate():
    """The energy axis reads plain numbers (no '2×10¹' minor labels) and neighbouring q labels sit
    on opposite sides of the curve (they overlapped: figure review, issue 26)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srhc_drake.analysis.studies.tradeoff import tradeoff_figure

    def point(q, e, t):
        return {"q": q, "energy": {"mean": e, "se": 0.1}, "arrival": {"mean": t, "se": 0.01},
                "zero_collisions": True, "outer_exits": 0}  # fmt: skip

    study = {"points": [point(0, 20.0, 2.0), point(0.1, 21.0, 1.98), point(1, 30.0, 1.5)],
             "variant": "exact", "scenario": "s", "runs": 10, "all_zero_collisions": True,
             "all_zero_outer_exits": True}  # fmt: skip
    fig = tradeoff_figure(study)
    ax = fig.axes[0]
    fig.canvas.draw()
    labels = [t.get_text() for t in ax.get_xticklabels(minor=True) + ax.get_xticklabels()]
    assert not any("10^" in s or "×10" in s or "times10" in s for s in labels), labels
    lo, hi = ax.get_xlim()
    shown = [t for t in ax.get_xticklabels() if t.get_text() and lo <= t.get_position()[0] <= hi]
    assert len(shown) >= 2  # the energy axis is labelled inside its range
    offsets = [a.xyann for a in ax.texts]
    assert offsets[0][1] > 0 > offsets[1][1]
    plt.close(fig)
    # energies within one decade (8.3 to 16.2, a user's vehicle): still three labelled ticks
    study["points"] = [point(0, 8.3, 2.8), point(1, 9.6, 2.3), point(10, 16.2, 1.2)]
    fig = tradeoff_figure(study)
    ax = fig.axes[0]
    fig.canvas.draw()
    lo, hi = ax.get_xlim()
    shown = [t for t in ax.get_xticklabels() if t.get_text() and lo <= t.get_position()[0] <= hi]
    assert len(shown) >= 3, [t.get_text() for t in shown]
    plt.close(fig)
