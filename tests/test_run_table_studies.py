"""``srhc montecarlo … --table PATH`` for every study (issue 26, item 5): one row per run at a
control rate (the design and the naive law), for the unicycle (the batch look-ahead point and the
point robot), the quadrotor and a user's vehicle, beside the JSON of the same study. Before, the
table was refused for all but the point robot in continuous time."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from srhc_drake.cli.main import main

ROOT = Path(__file__).resolve().parents[1]


def _read(path: Path) -> dict:
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    t = pcsv.read_csv(path) if path.suffix == ".csv" else pq.read_table(path)
    return t.to_pydict()


def _group(t: dict, label: str) -> dict:
    rows = [i for i, v in enumerate(t["variant"]) if v == label]
    return {k: [t[k][i] for i in rows] for k in t}


def _study(tmp_path, argv, suffix=".csv"):
    table, js = tmp_path / f"runs{suffix}", tmp_path / "mc.json"
    rc = main(["montecarlo", *argv, "--quiet", "--table", str(table), "--json", str(js)])
    assert rc in (0, 1)
    return _read(table), json.loads(js.read_text())


def _mean(xs) -> float:
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return float(np.mean(xs))


def test_table_at_a_rate(tmp_path):
    t, doc = _study(tmp_path, ["paper_fig2", "--rate", "100", "--u-max", "10", "--runs", "12"],
                    ".parquet")  # fmt: skip
    assert len(t["run"]) == 24 and set(t["variant"]) == {"design", "naive"}
    for label, s in (("design", doc["sampled"]), ("naive", doc["naive"])):
        g = _group(t, label)
        assert g["run"] == list(range(12)) and set(g["seed"]) == {0}
        assert sum(g["reached_goal"]) == s["goal"]["count"]
        assert sum(g["collided"]) == s["collisions"]
        assert sum(x == "timeout" for x in g["termination"]) == s["timeouts"]
        assert sum(x > 0 for x in g["recoveries"]) == s["recoveries"]["count"]
        assert sum(g["outer_exits"]) == s["outer_exits"]["count"]
        assert _mean(g["arrival_time"]) == pytest.approx(s["arrival_time"]["mean"], rel=1e-12)
        assert all(d >= 1 for d, ok in zip(g["domains_passed"], g["reached_goal"]) if ok)
    # the design's runs recover (shell entries); its table says so
    assert sum(_group(t, "design")["recoveries"]) > 0


def test_table_of_the_unicycle(tmp_path):
    t, doc = _study(tmp_path, ["paper_fig2", "--robot", "unicycle", "--runs", "15"])
    assert len(t["run"]) == 30
    for label, key, seed in (
        ("vehicle_batch", "batch_vehicle", 0),
        ("point_batch", "batch_point", 1),
    ):
        g, s = _group(t, label), doc[key]
        assert g["run"] == list(range(15)) and set(g["seed"]) == {seed}
        assert sum(g["reached_goal"]) == s["goal"]
        assert sum(g["collided"]) == s["collisions"]
        assert sum(g["outer_exits"]) == s["outer_exits"]
        assert sum(x == "timeout" for x in g["termination"]) == s["timeouts"]
        assert min(g["min_clearance"]) == pytest.approx(s["min_clearance"], rel=1e-12)
        assert _mean(g["arrival_time"]) == pytest.approx(s["arrival_mean"], rel=1e-12)
        assert set(g["recoveries"]) == {0}  # the batch engine ends a run at an outer exit
    assert "_runs" not in json.dumps(doc)


def test_table_of_the_quadrotor(tmp_path):
    t, doc = _study(tmp_path, ["sphere_world_3d", "--robot", "quadrotor", "--runs", "4",
                               "--t-max", "6"])  # fmt: skip
    assert len(t["run"]) == 8
    for label, key in (("quadrotor", "quadrotor"), ("point", "point_robot")):
        g, s = _group(t, label), doc[key]
        assert g["run"] == list(range(4))
        assert sum(g["reached_goal"]) == s["goal"]
        assert sum(x == "timeout" for x in g["termination"]) == s["timeouts"]
        assert sum(g["collided"]) == s["collisions"]
        assert sum(g["outer_exits"]) == s["outer_exits"]
        assert np.mean(g["recoveries"]) == pytest.approx(s["recoveries_per_run"], rel=1e-12)
        assert min(g["min_clearance"]) == pytest.approx(s["min_clearance"], rel=1e-12)
        assert all(d >= 1 for d in g["domains_passed"])  # 6 s: every run passes a domain


def _vehicle_factory(tmp_path) -> Path:
    text = (ROOT / "docs" / "robots.md").read_text()
    section = text[text.index("### A `LinearSystem` as it is") :]
    factory = re.findall(r"```python\n(.*?)```", section, flags=re.S)[0]
    path = tmp_path / "my_vehicle_table.py"
    path.write_text(factory)
    return path


def test_table_of_a_user_vehicle(tmp_path):
    spec = f"{_vehicle_factory(tmp_path)}:double_integrator"
    t, doc = _study(tmp_path, ["paper_fig2", "--robot", spec, "--controller", "bounded",
                               "--engine", "drake", "--runs", "2", "--seed", "5"])  # fmt: skip
    assert len(t["run"]) == 4
    for label in ("vehicle", "point_robot"):
        g, s = _group(t, label), doc[label]
        assert g["seed"] == [5, 6] and g["run"] == [0, 1]  # Drake run i: seed + i
        assert sum(g["reached_goal"]) == s["arrived"]
        assert sum(g["collided"]) == s["collisions"]
        assert min(g["min_clearance"]) == pytest.approx(s["min_clearance"], rel=1e-12)
        assert _mean(g["arrival_time"]) == pytest.approx(s["arrival_time"]["mean"], rel=1e-12)
        assert all(d >= 1 for d in g["domains_passed"])
    assert "_records" not in json.dumps(doc)


def test_a_wrong_table_suffix_is_refused_before_the_study(tmp_path, capsys):
    import time

    t0 = time.perf_counter()
    assert main(["montecarlo", "paper_fig2", "--robot", "unicycle", "--runs", "5",
                 "--table", str(tmp_path / "t.txt")]) == 2  # fmt: skip
    assert time.perf_counter() - t0 < 5.0  # no study ran
    assert "--table" in capsys.readouterr().err
