"""The scenario reference (docs/scenario_reference.md) against the scenario dataclasses.

The reference is generated from the dataclasses (field names, types, defaults); these tests check
the rest of it against the code: the committed page is the generated one, every numeric minimum
it states is enforced by ``Scenario.validate`` with the field named, every listed choice is the
code's, every field marked required is, and a newcomer can write a working scenario from the
documented fields alone.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path

import pytest
import yaml

from srhc_drake.core.errors import InputError
from srhc_drake.scenario import SCENARIO_DIR, load_scenario, scenario_from_yaml
from srhc_drake.scenario import reference as ref

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "scenario_reference.md"
ROWS = ref.reference_rows()


def _base() -> dict:
    return yaml.safe_load((SCENARIO_DIR / "paper_fig2.yaml").read_text())


def _set(raw: dict, path: str, value) -> tuple[dict, str]:
    """Set the dotted ``path`` (``obstacles[]`` = the first obstacle) in a copy of ``raw``;
    return the copy and the field name the error must carry."""
    raw = copy.deepcopy(raw)
    node = raw
    parts = path.split(".")
    for part in parts[:-1]:
        if part.endswith("[]"):
            node = node[part[:-2]][0]
        else:
            node = node.setdefault(part, {})
    if value is _DELETE:
        node.pop(parts[-1], None)
    else:
        node[parts[-1]] = value
    return raw, path.replace("[]", "[0]")


_DELETE = object()


def _reject(raw: dict, field: str) -> InputError:
    with pytest.raises(InputError) as info:
        scenario_from_yaml(yaml.safe_dump(raw))
    assert info.value.field.startswith(field), (info.value.field, field)
    return info.value


def test_committed_page_is_generated():
    assert PAGE.read_text() == ref.reference_markdown(), (
        "docs/scenario_reference.md is stale: run "
        "`python -m srhc_drake.scenario.reference > docs/scenario_reference.md`"
    )


def test_every_field_has_a_row_with_unit_default_and_meaning():
    assert len(ROWS) == len(ref.FIELD_DOCS)
    for row in ROWS:
        assert row.doc.text
    text = PAGE.read_text()
    for row in ROWS:
        assert f"| `{row.path}` |" in text


def test_an_undocumented_field_is_detected(monkeypatch):
    docs = dict(ref.FIELD_DOCS)
    docs.pop("planner.spacing")
    monkeypatch.setattr(ref, "FIELD_DOCS", docs)
    with pytest.raises(KeyError, match="planner.spacing"):
        ref.reference_rows()


NUMERIC = [r for r in ROWS if r.doc.minimum is not None and r.path != "n"]


@pytest.mark.parametrize("row", NUMERIC, ids=[r.path for r in NUMERIC])
def test_documented_minimum_is_enforced(row):
    lo = row.doc.minimum
    bad = lo if row.doc.exclusive else lo - 1
    if row.type == "integer":
        bad = int(bad)
    else:
        bad = float(bad)
    raw, field = _set(_base(), row.path, bad)
    _reject(raw, field)


def test_dimension_minimum_is_enforced():
    raw, _ = _set(_base(), "n", 0)
    _reject(raw, "n")


CHOICES = [r for r in ROWS if r.doc.bounds.startswith("one of")]


@pytest.mark.parametrize("row", CHOICES, ids=[r.path for r in CHOICES])
def test_documented_choices_are_the_codes(row):
    listed = re.findall(r"`([a-z0-9_]+)`", row.doc.bounds.split(";")[0])
    assert row.default in listed
    raw, field = _set(_base(), row.path, "no_such_choice")
    _reject(raw, field)


REQUIRED = [r for r in ROWS if r.doc.required]


@pytest.mark.parametrize("row", REQUIRED, ids=[r.path for r in REQUIRED])
def test_required_fields_are_required(row):
    raw, field = _set(_base(), row.path, _DELETE)
    _reject(raw, field)


def _documented_fields() -> dict[str, str]:
    """Field path -> default cell, read from the committed page (what a newcomer reads)."""
    rows = {}
    for line in PAGE.read_text().splitlines():
        m = re.match(r"\| `([^`]+)` \| [^|]+ \| [^|]* \| ([^|]*) \|", line)
        if m:
            rows[m.group(1)] = m.group(2).strip()
    return rows


def _paths(raw, prefix=""):
    for key, value in raw.items():
        path = prefix + key
        yield path
        if isinstance(value, dict):
            yield from _paths(value, path + ".")
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            for item in value:
                yield from _paths(item, path + "[].")


def test_new_scenario_from_the_documented_fields_only(tmp_path):
    from srhc_drake.analysis.checks.conditions import analyze_plan
    from srhc_drake.planning.plan_selection import plan_scenario

    documented = _documented_fields()
    required = [p for p, d in documented.items() if d == "required"]
    assert set(required) == {"workspace.center", "obstacles[].center", "start", "goal"}
    # a scene unlike the shipped ones: three obstacles between start and goal, smaller noise
    scene = {
        "name": "newcomer",
        "n": 2,
        "workspace": {"center": [1.0, 0.0], "radius": 8.0},
        "obstacles": [
            {"center": [-1.0, 0.3], "radius": 0.5},
            {"center": [1.0, -0.6], "radius": 0.4},
            {"center": [2.6, 0.8], "radius": 0.3},
        ],
        "start": [-3.0, 0.0],
        "goal": [4.0, 0.5],
        "goal_tolerance": 0.15,
        "diffusion": {"kind": "scalar", "scale": 0.5},
        "planner": {"spacing": 1.2, "k_rule": "fewest_domains"},
        "controller": {"variant": "exact"},
        "seed": 3,
    }
    used = set(_paths(scene))
    assert used <= set(documented), used - set(documented)
    path = tmp_path / "newcomer.yaml"
    path.write_text(yaml.safe_dump(scene))
    scenario = load_scenario(path)
    plan = plan_scenario(scenario)
    assert len(plan.domains) >= 2
    assert plan.domains[-1].center == pytest.approx(scene["goal"])
    report = analyze_plan(scenario, plan)
    assert report.holds, report.table()
