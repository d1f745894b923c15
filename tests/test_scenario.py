"""Scenario loading and validation (srhc_drake.scenario: model, loader, validation)."""

import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.scenario import list_scenarios, load_scenario, scenario_from_yaml

BASE = """
name: t
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [3.0, 0.0], radius: 0.5}
start: [-3.0, -3.0]
goal: [0.0, 0.0]
"""


def test_shipped_scenarios_load_and_validate():
    names = list_scenarios()
    assert {"paper_fig2", "cluttered_2d", "wind_2d", "sphere_world_3d"} <= set(names)
    for name in names:
        s = load_scenario(name)
        assert s.name == name
        assert s.start_array.shape == (s.n,)


def test_paper_fig2_is_the_papers_scene():
    s = load_scenario("paper_fig2")
    assert s.n == 2 and s.workspace.radius == 10.0
    np.testing.assert_allclose(s.start, [-3, -3])
    np.testing.assert_allclose(s.goal, [0, 0])
    np.testing.assert_allclose(s.obstacle_centers, [[-3, -1], [-2, -2]])
    np.testing.assert_allclose(s.obstacle_radii, [0.2, 0.2])
    np.testing.assert_allclose(s.sigma_matrix(), np.eye(2))
    assert s.closed_form_available()


def test_scenario_requirements():
    assert len(load_scenario("cluttered_2d").obstacles) >= 8
    wind = load_scenario("wind_2d")
    assert wind.has_drift() and wind.isotropic_scale() is None
    assert wind.controller.variant == "numerical"
    s3 = load_scenario("sphere_world_3d")
    assert s3.n == 3 and len(s3.obstacles) >= 4


def test_load_by_path(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text(BASE)
    s = load_scenario(str(p))
    assert s.name == "t"


def test_clearance_is_signed_distance_to_the_forbidden_set():
    s = scenario_from_yaml(BASE)
    assert s.clearance(np.array([0.0, 0.0])) == pytest.approx(2.5)
    assert s.clearance(np.array([3.2, 0.0])) < 0
    assert s.clearance(np.array([-9.5, 0.0])) == pytest.approx(0.5)


BAD = [
    ("start: [3.1, 0.0]", "start", "inside obstacle"),
    ("goal: [3.0, 0.2]", "goal", "inside obstacle"),
    ("start: [20.0, 0.0]", "start", "outside the workspace"),
    ("goal: [0.0, -11.0]", "goal", "outside the workspace"),
    ("obstacles: [{center: [9.8, 0.0], radius: 0.5}]", "obstacles[0]", "not inside"),
    ("obstacles: [{center: [5.0, 0.0], radius: -0.5}]", "obstacles[0].radius", "positive"),
    ("obstacles: [{center: [5.0, 0.0], radius: 0.0}]", "obstacles[0].radius", "positive"),
    ("workspace: {center: [0.0, 0.0], radius: -1.0}", "workspace.radius", "positive"),
    ("start: [.nan, 0.0]", "start", "finite"),
    ("goal: [.inf, 0.0]", "goal", "finite"),
    ("start: [1.0, 2.0, 3.0]", "start", "2 numbers"),
    ("obstacles: [{center: [5.0], radius: 0.5}]", "obstacles[0].center", "2 numbers"),
    ("diffusion: {kind: full, matrix: [[1.0, 1.0], [1.0, 1.0]]}", "diffusion", "singular"),
    ("diffusion: {kind: diagonal, diagonal: [1.0, 0.0]}", "diffusion.diagonal", "singular"),
    ("diffusion: {kind: scalar, scale: 0.0}", "diffusion.scale", "positive"),
    ("diffusion: {kind: weird}", "diffusion.kind", "unknown"),
    ("drift: {kind: gale}", "drift.kind", "unknown"),
    ("drift: {kind: linear}", "drift.matrix", "needs a matrix"),
    ("drift: {kind: constant, velocity: [1.0, 0.0]}", "controller.variant", "numerical"),
    ("frobnicate: 3", "frobnicate", "unknown key"),
    ("planner: {spacing: 1.0, nonsense: 2}", "planner.nonsense", "unknown key"),
    ("goal_tolerance: abc", "goal_tolerance", "must be a number"),
    ("workspace: {center: [0.0, zero], radius: 10.0}", "workspace.center[1]", "must be a number"),
    ("obstacles: [{center: [5.0, 0.0], radius: big}]", "obstacles[0].radius", "must be a number"),
    ("planner: {horizon: 2.5}", "planner.horizon", "must be an integer"),
    ("drift: {kind: linear, matrix: [1.0, 2.0]}", "drift.matrix[0]", "list of numbers"),
    ("goal_tolerance: 0.0", "goal_tolerance", "positive"),
    ("planner: {horizon: 0}", "planner.horizon", "at least 1"),
    ("controller: {variant: optimal}", "controller.variant", "unknown variant"),
    ("seed: -4", "seed", "non-negative"),
    ("controller: {rate_hz: -100.0}", "controller.rate_hz", "0 (none) or positive"),
    ("controller: {rate_hz: .inf}", "controller.rate_hz", "0 (none) or positive"),
    ("controller: {u_max: 10.0}", "controller.u_max", "needs a control rate"),
    ("controller: {rate_hz: 100.0, u_max: -1.0}", "controller.u_max", "0 (none) or positive"),
    ("planner: {inclusion_margin: 0.0}", "planner.inclusion_margin", "must be positive"),
    ("planner: {inclusion_margin: -0.1}", "planner.inclusion_margin", "must be positive"),
    ("planner: {inclusion_margin: .nan}", "planner.inclusion_margin", "finite"),
    ("planner: {inclusion_margin: far}", "planner.inclusion_margin", "must be a number"),
]


@pytest.mark.parametrize(("override", "field", "words"), BAD)
def test_invalid_scenarios_name_the_field(override, field, words):
    key = override.split(":")[0]
    lines = [ln for ln in BASE.strip().splitlines() if not ln.startswith(key)]
    if key == "obstacles":
        lines = [ln for ln in lines if not ln.startswith("  - ")]
    text = "\n".join(lines) + "\n" + override + "\n"
    with pytest.raises(InputError) as info:
        scenario_from_yaml(text)
    assert info.value.field == field, str(info.value)
    assert words in str(info.value)


def test_inclusion_margin_defaults_to_one_centimetre_and_reaches_the_planner():
    s = scenario_from_yaml(BASE)
    assert s.planner.inclusion_margin == 0.01
    s = scenario_from_yaml(BASE + "planner: {inclusion_margin: 0.1}\n")
    assert s.planner.inclusion_margin == 0.1
    from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
    from srhc_drake.planning.receding_horizon import RecedingHorizon

    nav = NavigationFunction(SphereWorld.from_scenario(s), 3.0, beta_scale=1.0)
    assert RecedingHorizon(s, nav=nav, nav_evidence={}).inclusion_margin == 0.1


def test_control_rate_fields_default_to_continuous_time():
    s = scenario_from_yaml(BASE)
    assert s.controller.rate_hz == 0.0 and s.controller.u_max == 0.0
    s = scenario_from_yaml(BASE + "controller: {rate_hz: 100.0, u_max: 10.0}\n")
    assert s.controller.rate_hz == 100.0 and s.controller.u_max == 10.0


def test_yaml_syntax_error_and_missing_and_unknown_names(tmp_path):
    with pytest.raises(InputError, match="YAML syntax error at line"):
        scenario_from_yaml("start: [1.0, 2.0\n")
    with pytest.raises(InputError, match="unknown scenario 'nowhere'"):
        load_scenario("nowhere")
    with pytest.raises(InputError, match="file not found"):
        load_scenario(str(tmp_path / "missing.yaml"))


def test_controller_check():
    s = load_scenario("paper_fig2")
    for v in ("exact", "paper", "bounded"):
        assert s.check_controller(v) == v
    wind = load_scenario("wind_2d")
    with pytest.raises(InputError, match="drift"):
        wind.check_controller("exact")
    with pytest.raises(InputError, match="2-D"):
        load_scenario("sphere_world_3d").check_controller("numerical")
