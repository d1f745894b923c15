"""A vehicle behind the point plant's ports: the adapter pattern (docs/robots.md §3).

The exit-time controller steers a point: it reads ``x`` (n) and commands the point's velocity
``u`` (n); the noise enters on ``w`` (m, unit-intensity white noise). :class:`AdaptedVehicle`
composes a user's vehicle with an *adapter* that turns u into the vehicle's actuator commands,
into one ``Diagram`` with exactly the point plant's ports, so that
``build_navigation_diagram(scenario, plant=AdaptedVehicle(vehicle, adapter))`` runs it unchanged.

Wiring rule (by port name):

* every output port of the adapter feeds the vehicle's input port of the same name (the actuator
  commands, e.g. the unicycle's ``vw``);
* every input port of the adapter other than ``u`` is fed by the vehicle's output port of the
  same name (what the adapter measures, e.g. the pose ``q``);
* exported: ``u`` (the adapter's), ``w`` and ``x`` (the vehicle's) and, when the vehicle has it,
  ``q`` (its full state or pose: logged by the diagram and drawn by a Meshcat body).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydrake.systems.framework import Diagram, DiagramBuilder

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from pydrake.systems.framework import System

__all__ = ["AdaptedVehicle"]


def _ports(system: System, kind: str) -> dict:
    get = system.get_input_port if kind == "input" else system.get_output_port
    count = system.num_input_ports() if kind == "input" else system.num_output_ports()
    return {get(i).get_name(): get(i) for i in range(count)}


class AdaptedVehicle(Diagram):
    """``vehicle`` (input ports: its actuators and ``w``; output ports ``x`` and optionally ``q``)
    and ``adapter`` (input ``u`` and measurements; outputs: actuator commands) wired by name
    (module docstring). Attributes ``vehicle``, ``adapter``, ``u_port``, ``w_port``, ``x_port``,
    ``q_port`` (None without a ``q``)."""

    def __init__(self, vehicle: System, adapter: System, name: str = "vehicle"):
        super().__init__()
        v_in, v_out = _ports(vehicle, "input"), _ports(vehicle, "output")
        a_in, a_out = _ports(adapter, "input"), _ports(adapter, "output")
        for where, ports, need in (
            ("vehicle", v_in, "w"),
            ("vehicle", v_out, "x"),
            ("adapter", a_in, "u"),
        ):
            if need not in ports:
                raise InputError(f"{where}.{need}", f"the {where} needs a port named {need!r}")
        builder = DiagramBuilder()
        self.vehicle = builder.AddSystem(vehicle)
        self.adapter = builder.AddSystem(adapter)
        for pname, port in a_out.items():
            if pname not in v_in:
                raise InputError(f"adapter.{pname}", "the vehicle has no input port of that name")
            builder.Connect(port, v_in[pname])
        for pname, port in a_in.items():
            if pname == "u":
                continue
            if pname not in v_out:
                raise InputError(f"adapter.{pname}", "the vehicle has no output port of that name")
            builder.Connect(v_out[pname], port)
        builder.ExportInput(a_in["u"], "u")
        builder.ExportInput(v_in["w"], "w")
        builder.ExportOutput(v_out["x"], "x")
        if "q" in v_out:
            builder.ExportOutput(v_out["q"], "q")
        builder.BuildInto(self)
        self.set_name(name)
        self.u_port = self.GetInputPort("u")
        self.w_port = self.GetInputPort("w")
        self.x_port = self.GetOutputPort("x")
        self.q_port = self.GetOutputPort("q") if "q" in v_out else None
