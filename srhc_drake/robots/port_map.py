"""A user's Drake system behind the point plant's ports, mapped by name or index (no wrapper
diagram to write; docs/robots.md §3).

The navigation diagram needs a plant with input ports ``u`` (n, the velocity command of the
steered point) and ``w`` (m, unit-intensity white noise) and output ports ``x`` (n, the steered
point) and optionally ``q`` (the full state, logged). :class:`PortMappedVehicle` takes any system
and says which of its ports play these roles, each by port name or index, optionally a *slice*
of a port, so a ``LinearSystem`` (one input ``u0``, one output ``y0``) fits as it is:

* ``u=0, w=0`` with ``u_rows=(0, n)``, ``w_rows=(n, n + m)``: the system's single input is the
  stack [u; w], assembled by a ``Multiplexer`` from the two exported ports;
* ``x=0, x_rows=(0, n)``: the steered point is the first n entries of output 0 (a
  ``MatrixGain`` selects them), ``q=0``: the whole output is logged.

The system multiplies w by σ itself (e.g. the columns of B that read w are σ =
``scenario.sigma_matrix()``): the diagram's noise source is unit white noise. The initial state
is the system's own default (for a ``LinearSystem``: ``configure_default_state``; the
``initial_state`` argument calls it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from pydrake.systems.framework import System

__all__ = ["PortMappedVehicle"]


def _port(system: System, kind: str, key: str | int, role: str) -> Any:
    count = system.num_input_ports() if kind == "input" else system.num_output_ports()
    get = system.get_input_port if kind == "input" else system.get_output_port
    names = [get(i).get_name() for i in range(count)]
    if isinstance(key, int | np.integer) and not isinstance(key, bool):
        if not 0 <= int(key) < count:
            raise InputError(role, f"the system has {count} {kind} ports, no index {key}")
        return get(int(key))
    if key in names:
        return get(names.index(key))
    raise InputError(role, f"no {kind} port {key!r}; the system has {names}")


def _rows(rows: tuple[int, int] | None, size: int, role: str) -> tuple[int, int]:
    a, b = (0, size) if rows is None else (int(rows[0]), int(rows[1]))
    if not 0 <= a < b <= size:
        raise InputError(role, f"rows {a}:{b} do not fit a port of size {size}")
    return a, b


class PortMappedVehicle(Diagram):
    """``system`` with its ports renamed to the point plant's (module docstring). Attributes
    ``system``, ``u_port``, ``w_port``, ``x_port``, ``q_port`` (None without ``q``)."""

    def __init__(
        self,
        system: System,
        *,
        u: str | int = "u",
        w: str | int = "w",
        x: str | int = "x",
        q: str | int | None = None,
        u_rows: tuple[int, int] | None = None,
        w_rows: tuple[int, int] | None = None,
        x_rows: tuple[int, int] | None = None,
        initial_state: npt.ArrayLike | None = None,
        name: str = "vehicle",
    ):
        super().__init__()
        if initial_state is not None:
            configure = getattr(system, "configure_default_state", None)
            if configure is None:
                raise InputError("initial_state", "the system has no configure_default_state")
            configure(np.asarray(initial_state, float))
        builder = DiagramBuilder()
        self.system = builder.AddSystem(system)
        pu = _port(system, "input", u, "u")
        pw = _port(system, "input", w, "w")
        if pu.get_index() == pw.get_index():  # one input port carries [u; w] (a LinearSystem)
            size = pu.size()
            ua, ub = _rows(u_rows, size, "u_rows")
            wa, wb = _rows(w_rows, size, "w_rows")
            parts = sorted([(ua, ub, "u"), (wa, wb, "w")])
            if parts[0][0] != 0 or parts[0][1] != parts[1][0] or parts[1][1] != size:
                raise InputError("u_rows", "u_rows and w_rows must split the input in two")
            mux = builder.AddSystem(Multiplexer([b - a for a, b, _ in parts]))
            builder.Connect(mux.get_output_port(0), pu)
            for i, (_, _, role) in enumerate(parts):
                builder.ExportInput(mux.get_input_port(i), role)
        else:
            for port, rows, role in ((pu, u_rows, "u"), (pw, w_rows, "w")):
                if rows is not None and _rows(rows, port.size(), role) != (0, port.size()):
                    raise InputError(f"{role}_rows", "a slice needs u and w on one port")
                builder.ExportInput(port, role)
        px = _port(system, "output", x, "x")
        xa, xb = _rows(x_rows, px.size(), "x_rows")
        if (xa, xb) == (0, px.size()):
            builder.ExportOutput(px, "x")
        else:
            S = np.zeros((xb - xa, px.size()))
            S[np.arange(xb - xa), np.arange(xa, xb)] = 1.0
            sel = builder.AddSystem(MatrixGain(S))
            builder.Connect(px, sel.get_input_port(0))
            builder.ExportOutput(sel.get_output_port(0), "x")
        if q is not None:
            builder.ExportOutput(_port(system, "output", q, "q"), "q")
        builder.BuildInto(self)
        self.set_name(name)
        self.u_port = self.GetInputPort("u")
        self.w_port = self.GetInputPort("w")
        self.x_port = self.GetOutputPort("x")
        self.q_port = self.GetOutputPort("q") if q is not None else None
