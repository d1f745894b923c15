"""An unknown YAML key names the nearest valid key and its line (issue 26, item 4)."""

import pathlib

import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.scenario.model import SCENARIO_DIR, scenario_from_yaml
from srhc_drake.scenario.yaml_marks import key_line, nearest_key

TEXT = (pathlib.Path(SCENARIO_DIR) / "paper_fig2.yaml").read_text()


def _line_of(text: str, needle: str) -> int:
    return next(i + 1 for i, ln in enumerate(text.splitlines()) if needle in ln)


def test_top_level_typo_names_nearest_key_and_line():
    bad = TEXT.replace("goal_tolerance:", "goal_tol:")
    with pytest.raises(InputError) as err:
        scenario_from_yaml(bad)
    msg = str(err.value)
    assert "goal_tol" in msg
    assert "did you mean goal_tolerance?" in msg
    assert f"(line {_line_of(bad, 'goal_tol:')})" in msg


def test_nested_and_list_typos():
    bad = TEXT.replace("{k_rule: fewest_domains}", "{k_rul: fewest_domains}")
    with pytest.raises(InputError) as err:
        scenario_from_yaml(bad)
    assert "planner.k_rul" in str(err.value) and "did you mean k_rule?" in str(err.value)
    assert f"(line {_line_of(bad, 'k_rul')})" in str(err.value)
    bad = TEXT.replace(
        "- {center: [-2.0, -2.0], radius: 0.2}", "- {center: [-2.0, -2.0], radus: 0.2}"
    )
    with pytest.raises(InputError) as err:
        scenario_from_yaml(bad)
    assert "obstacles[1].radus" in str(err.value) and "did you mean radius?" in str(err.value)
    assert f"(line {_line_of(bad, 'radus')})" in str(err.value)


def test_no_suggestion_for_nonsense():
    bad = TEXT + "zzzqqq: 1\n"
    with pytest.raises(InputError) as err:
        scenario_from_yaml(bad)
    assert "did you mean" not in str(err.value)
    assert f"(line {len(bad.splitlines())})" in str(err.value)


def test_helpers():
    assert nearest_key("goal_tol", ["goal", "goal_tolerance", "start"]) == "goal_tolerance"
    assert nearest_key("xyz", ["goal", "start"]) is None
    assert key_line("a: 1\nb:\n  c: 2\n", ["b", "c"]) == 3
    assert key_line("a: [1, {q: 2}]\n", ["a", 1, "q"]) == 1
    assert key_line(None, ["a"]) is None
