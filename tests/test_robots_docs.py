"""The bring-your-own-plant example of docs/robots.md §3 runs as written (srhc_drake/robots/vehicles.py):
the spinning base reaches the goal, turned by ω₀ t, on the point robot's path for the same seed;
and AdaptedVehicle names the missing port when the wiring rule cannot be met."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from pydrake.systems.framework import LeafSystem

from srhc_drake.core.errors import InputError
from srhc_drake.diagrams.builder import simulate
from srhc_drake.robots.lagging import VehicleLagError
from srhc_drake.robots.unicycle import LookAheadAdapter, UnicycleParams, UnicyclePlant
from srhc_drake.robots.vehicles import AdaptedVehicle
from srhc_drake.scenario.model import load_scenario

DOC = Path(__file__).resolve().parents[1] / "docs" / "robots.md"


def _example() -> str:
    """The adapter example of docs/robots.md §3 (the block that defines ``SpinningBase``; the
    page's other examples are tested in tests/test_user_vehicle.py)."""
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    found = [b for b in blocks if "class SpinningBase" in b]
    assert len(found) == 1
    return found[0]


def test_example_is_at_most_30_lines():
    lines = [ln for ln in _example().splitlines() if ln.strip()]
    assert len(lines) <= 30


def test_example_runs_and_its_base_follows_the_point_robot():
    ns: dict = {}
    exec(compile(_example(), str(DOC), "exec"), ns)  # noqa: S102 - the documented example
    r = ns["result"]
    assert r.termination == "goal"
    point = simulate(load_scenario("paper_fig2"), 0)
    assert abs(r.markov.arrival_time - point.markov.arrival_time) < 1e-3
    # without the adapter (u sent as the body-frame command) the spinning base is not the point
    sc = ns["scenario"]
    direct = ns["AdaptedVehicle"](ns["SpinningBase"](sc), _Identity())
    nav = ns["build_navigation_diagram"](sc, plant=direct)
    try:
        d = simulate(sc, 0, nav=nav, t_max=2.0)
    except VehicleLagError as exc:  # the rotated command drives the path into an outer sphere,
        assert "lags the exact law near the outer sphere" in str(exc)  # where the law diverges
    else:
        assert d.termination != "goal" or abs(d.markov.arrival_time - r.markov.arrival_time) > 0.05


class _Identity(LeafSystem):
    """u passed straight to the base as its body-frame command (no adapter)."""

    def __init__(self):
        super().__init__()
        u = self.DeclareVectorInputPort("u", 2)
        self.DeclareVectorOutputPort("v_body", 2, lambda c, y: y.SetFromVector(u.Eval(c)))


def test_adapted_vehicle_names_a_missing_port():
    P = UnicycleParams()
    plant = UnicyclePlant(P, 1.0, [0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="adapter.u"):
        AdaptedVehicle(plant, UnicyclePlant(P, 1.0, [0.0, 0.0, 0.0]))
    v = AdaptedVehicle(plant, LookAheadAdapter(P.look_ahead))
    assert v.q_port is not None and v.x_port.size() == 2
