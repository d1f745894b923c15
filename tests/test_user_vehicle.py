"""A user's vehicle end to end (issue 26, item 3): the LinearSystem example of docs/robots.md
(§3, "A LinearSystem as it is") runs as written, in the library and through
``srhc run / montecarlo --robot module:factory``; one default controller variant everywhere."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from srhc_drake.core.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def _blocks():
    text = (ROOT / "docs" / "robots.md").read_text()
    section = text[text.index("### A `LinearSystem` as it is") :]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


@pytest.fixture(scope="module")
def vehicle_file(tmp_path_factory):
    factory, _ = _blocks()
    path = tmp_path_factory.mktemp("veh") / "my_vehicle.py"
    path.write_text(factory)
    return path


def test_doc_example_runs_with_the_bounded_law(vehicle_file):
    factory, usage = _blocks()
    ns: dict = {}
    exec(compile(factory + "\n" + usage, "robots.md", "exec"), ns)
    r, sc = ns["result"], ns["scenario"]
    assert r.termination == "goal"
    assert np.allclose(r.x[0], sc.start_array)  # the initial state is the scenario's start
    assert r.pose.shape[1] == 4 and np.allclose(r.pose[0, 2:], 0.0)  # q: [p, v], at rest
    assert np.allclose(r.pose[:, :2], r.x)  # x is the first n rows of the output


def test_port_mapping_errors_name_the_port():
    from pydrake.systems.primitives import LinearSystem

    from srhc_drake.robots.port_map import PortMappedVehicle

    sys_ = LinearSystem(np.zeros((2, 2)), np.eye(2, 4), np.eye(2), np.zeros((2, 4)))
    with pytest.raises(InputError, match="no input port 'accel'"):
        PortMappedVehicle(sys_, u="accel", w=0)
    with pytest.raises(InputError, match="u_rows"):
        PortMappedVehicle(sys_, u=0, w=0, u_rows=(0, 1), w_rows=(2, 4), x=0)


def test_cli_run_and_montecarlo_with_a_user_vehicle(vehicle_file, tmp_path, capsys):
    from srhc_drake.cli.main import main

    spec = f"{vehicle_file}:double_integrator"
    main(
        [
            "run",
            "paper_fig2",
            "--robot",
            spec,
            "--controller",
            "bounded",
            "--out",
            str(tmp_path / "run"),
        ]
    )
    rep = json.loads((tmp_path / "run" / "report.json").read_text())
    assert rep["robot"] == spec and rep["termination"] == "goal" and not rep["collided"]
    code = main(
        [
            "montecarlo",
            "paper_fig2",
            "--robot",
            spec,
            "--controller",
            "bounded",
            "--engine",
            "drake",
            "--runs",
            "3",
            "--json",
            str(tmp_path / "mc.json"),
        ]
    )
    doc = json.loads((tmp_path / "mc.json").read_text())
    assert code == 0 and doc["vehicle"]["runs"] == 3 and doc["vehicle"]["arrived"] == 3
    assert doc["point_robot"]["runs"] == 3 and doc["controller"] == "bounded"
    # the batch engine cannot run a Drake plant; an unknown module is bad input
    assert main(["montecarlo", "paper_fig2", "--robot", spec, "--runs", "3"]) == 2
    assert main(["run", "paper_fig2", "--robot", "no_such_module_xyz:f"]) == 2


def test_default_variant_is_the_scenarios():
    import inspect

    from srhc_drake.diagrams.builder import build_navigation_diagram
    from srhc_drake.scenario import load_scenario

    assert inspect.signature(build_navigation_diagram).parameters["controller"].default is None
    sc = load_scenario("paper_fig2")
    sc = sc.replace(
        controller=sc.controller.__class__(**{**vars(sc.controller), "variant": "bounded"})
    )
    assert build_navigation_diagram(sc).variant == "bounded"


def test_sensing_and_tradeoff_fly_a_user_vehicle_on_drake(vehicle_file, tmp_path, capsys):
    """`srhc sensing` and `srhc tradeoff --robot module:factory` run the docs' double integrator
    through the Drake diagram (before: refused with "studies the point robot's SDE")."""
    from srhc_drake.cli.main import main

    spec = f"{vehicle_file}:double_integrator"
    argv = ["tradeoff", "paper_fig2", "--robot", spec, "--controller", "bounded", "--q", "0,10"]
    code = main(argv + ["--runs", "3", "--no-reference", "--json", str(tmp_path / "t.json")])
    doc = json.loads((tmp_path / "t.json").read_text())
    assert code == 0 and doc["engine"] == "drake" and doc["robot"] == spec
    assert [p["runs"] for p in doc["points"]] == [3, 3] and doc["all_zero_collisions"]
    assert all(p["goal"] == 3 for p in doc["points"])
    # the time penalty reaches the vehicle's law: q = 10 arrives sooner than q = 0 on these seeds
    assert doc["points"][1]["arrival"]["mean"] < doc["points"][0]["arrival"]["mean"]
    assert main(argv + ["--runs", "1000"]) == 2  # 3000 Drake runs: refused before running
    capsys.readouterr()
    argv = ["sensing", "sensing_wall_2d", "--robot", spec, "--controller", "bounded"]
    code = main(argv + ["--runs", "200", "--drake-runs", "1", "--json", str(tmp_path / "s.json")])
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["robot"] == spec and doc["drake_controller"] == "bounded"
    assert doc["drake"]["runs"] == 1 and doc["drake"]["arrivals"]["count"] == 1
    assert doc["drake"]["collisions"]["count"] == 0 and doc["drake"]["recoveries"] > 0
    assert doc["drake_vs_batch"] is None  # two different systems: not compared
    assert code == 0 and "Drake, vehicle" in capsys.readouterr().out
    assert main(argv) == 2  # a vehicle needs --drake-runs
