"""The study identity of a durable Monte Carlo study covers the whole plan (issue 25, item 4): a
plan whose ``obstacles`` list was emptied has the same domains and start as the real plan, and was
resumed onto the real plan's finished study (8000/8000 verdicts where the plan gives 6155/8000).
A resume with any part of the plan changed is refused with one line naming the part."""

from __future__ import annotations

import json

from srhc_drake.analysis.studies import chunk_store as cs
from srhc_drake.cli.main import main


def _plan_json(tmp_path, edit=None):
    path = tmp_path / "plan.json"
    assert main(["plan", "paper_fig2", "--json", str(path)]) == 0
    if edit is not None:
        doc = json.loads(path.read_text())
        edit(doc)
        path.write_text(json.dumps(doc))
    return path


def test_resume_with_emptied_obstacles_is_refused(tmp_path, capsys):
    real = _plan_json(tmp_path)
    out = tmp_path / "study"
    argv = ["montecarlo", "paper_fig2", "--runs", "20", "--chunk", "10", "--out", str(out)]
    assert main([*argv, "--plan", str(real)]) in (0, 1)
    empty = tmp_path / "empty.json"
    doc = json.loads(real.read_text())
    assert doc["obstacles"], "the shipped plan has obstacles"
    doc["obstacles"] = []
    empty.write_text(json.dumps(doc))
    capsys.readouterr()
    rc = main([*argv, "--plan", str(empty), "--resume"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, err
    assert len(err) == 1 and "plan.obstacles" in err[0] and "--resume" in err[0], err


def test_plan_parts_name_what_differs():
    old = {
        "plan_parts": {"domains": "a", "obstacles": "b", "k": "c"},
        "plan_hash": "x",
        "seed": 0,
        "runs": 10,
    }
    new = {
        "plan_parts": {"domains": "a", "obstacles": "B", "k": "C"},
        "plan_hash": "y",
        "seed": 0,
        "runs": 20,
    }
    text = cs.describe_difference(old, new)
    assert (
        text.startswith("plan.k, plan.obstacles")
        and "runs (it has 10, this run asks for 20)" in text
    )
    assert cs.describe_difference(old, dict(old)) == ""
