"""The scenario reference: every YAML field of :class:`srhc_drake.scenario.model.Scenario`, documented.

The field names, their types and their defaults are read from the scenario dataclasses
(:mod:`srhc_drake.scenario.model`), never written here; this module adds what a dataclass cannot say:
the unit, the bounds that :meth:`Scenario.validate` enforces, and a sentence of meaning.
:func:`reference_rows` fails when a dataclass field has no entry in ``FIELD_DOCS`` or an entry
names no field, and ``tests/test_scenario_reference.py`` checks every stated numeric bound against
``Scenario.validate``, so the reference cannot drift from the code.

``python -m srhc_drake.scenario.reference`` prints the Markdown page ``docs/scenario_reference.md``
(the Sphinx build regenerates it; a test checks that the committed page is the generated one).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from srhc_drake.scenario import model as _sc
from srhc_drake.scenario import validation as _va

__all__ = ["FIELD_DOCS", "FieldDoc", "FieldRow", "reference_markdown", "reference_rows"]


@dataclass(frozen=True)
class FieldDoc:
    """What one field means, in which unit, and which values are valid.

    Parameters
    ----------
    unit:
        The physical unit ("m", "s", "m/s", "1/s", "m/√s", "1/m") or "" for a pure number.
    text:
        One or two sentences of meaning.
    minimum:
        The smallest valid value of a numeric field (``None``: no lower bound stated).
    exclusive:
        ``True`` when ``minimum`` itself is invalid (the field must be greater than it).
    bounds:
        Further constraints in words (shapes, relations to other fields).
    required:
        ``True`` when the default is not valid, so that a scenario must give the field.
    """

    unit: str
    text: str
    minimum: float | None = None
    exclusive: bool = False
    bounds: str = ""
    required: bool = False


_V = "`n`"

#: One entry per dataclass field, keyed by its dotted YAML path (``obstacles[]`` is any obstacle).
FIELD_DOCS: dict[str, FieldDoc] = {
    "name": FieldDoc("", "Label used in reports and file names; the file's stem when empty."),
    "n": FieldDoc(
        "",
        "Dimension of the workspace (2 or 3 for the shipped scenes; the closed-form laws hold "
        "for any n, the numerical controller is 2-D only).",
        minimum=1,
    ),
    "workspace": FieldDoc("", "The workspace W, an open ball."),
    "workspace.center": FieldDoc("m", "Centre of W.", bounds=f"{_V} finite numbers", required=True),
    "workspace.radius": FieldDoc("m", "Radius of W.", minimum=0, exclusive=True),
    "obstacles": FieldDoc("", "The obstacles: closed balls, each inside W. May be empty."),
    "obstacles[].center": FieldDoc(
        "m", "Centre of one obstacle.", bounds=f"{_V} finite numbers", required=True
    ),
    "obstacles[].radius": FieldDoc(
        "m",
        "Radius of one obstacle.",
        minimum=0,
        exclusive=True,
        bounds="the ball must lie inside W",
    ),
    "start": FieldDoc(
        "m",
        "Initial state x₀.",
        bounds=f"{_V} numbers, inside W, outside every obstacle",
        required=True,
    ),
    "goal": FieldDoc(
        "m",
        "Goal point (the paper's origin).",
        bounds=f"{_V} numbers, inside W, outside every obstacle",
        required=True,
    ),
    "goal_tolerance": FieldDoc(
        "m",
        "Radius of the goal ball: ε of the last domain. A run succeeds when it enters this ball.",
        minimum=0,
        exclusive=True,
        bounds="smaller than `planner.R_max`",
    ),
    "drift": FieldDoc("", "The drift b(x) of the SDE dx = b dt + u dt + σ dW."),
    "drift.kind": FieldDoc(
        "",
        "`zero`: b = 0; `constant`: b = velocity; `linear`: b = matrix · x + velocity.",
        bounds="one of " + ", ".join(f"`{k}`" for k in _va.DRIFT_KINDS),
    ),
    "drift.velocity": FieldDoc(
        "m/s",
        "Constant part of the drift (a wind or current). Needed by `constant`, optional for "
        "`linear`, not allowed for `zero`.",
        bounds=f"{_V} finite numbers",
    ),
    "drift.matrix": FieldDoc(
        "1/s",
        "The matrix A of the `linear` drift b = A x + velocity (rows of numbers).",
        bounds="n × n finite numbers; only with `linear`",
    ),
    "diffusion": FieldDoc("", "The constant diffusion σ; a = σσᵀ must be positive definite."),
    "diffusion.kind": FieldDoc(
        "",
        "`scalar`: σ = scale · I; `diagonal`: σ = diag(diagonal); `full`: σ = matrix.",
        bounds="one of " + ", ".join(f"`{k}`" for k in _va.DIFFUSION_KINDS),
    ),
    "diffusion.scale": FieldDoc(
        "m/√s", "Noise scale s of the `scalar` model.", minimum=0, exclusive=True
    ),
    "diffusion.diagonal": FieldDoc(
        "m/√s", "Diagonal of σ for the `diagonal` model.", bounds=f"{_V} non-zero numbers"
    ),
    "diffusion.matrix": FieldDoc(
        "m/√s",
        "σ for the `full` model: n rows of m numbers (m noise channels).",
        bounds="n rows; σσᵀ positive definite",
    ),
    "planner": FieldDoc("", "The deterministic planner and the waypoint and domain construction."),
    "planner.spacing": FieldDoc(
        "m",
        "d, the largest distance between consecutive waypoints (paper Section II); 0 scales it "
        "with the workspace, d = min(1, R_W/10) with R_W the workspace radius.",
        minimum=0,
    ),
    "planner.horizon": FieldDoc(
        "",
        "Waypoints planned ahead at each receding-horizon step (Section IV).",
        minimum=1,
    ),
    "planner.samples": FieldDoc(
        "", "Candidate trajectories per randomized planning step.", minimum=1
    ),
    "planner.horizon_time": FieldDoc(
        "s", "Length of each sampled candidate trajectory.", minimum=0, exclusive=True
    ),
    "planner.dt": FieldDoc(
        "s", "Time step of the sampled candidate trajectories.", minimum=0, exclusive=True
    ),
    "planner.k": FieldDoc(
        "",
        "Exponent of the navigation function V; 0 chooses it automatically (the smallest k "
        "without spurious minima, raised until the plan meets every condition).",
        minimum=0,
    ),
    "planner.k_rule": FieldDoc(
        "",
        "How the automatic k is chosen: the first k whose plan meets every condition "
        "(`smallest`) or the one whose plan has the fewest domains (`fewest_domains`).",
        bounds="one of " + ", ".join(f"`{k}`" for k in _va.K_RULES),
    ),
    "planner.gamma_slope": FieldDoc(
        "1/m",
        "Slope of the class-K function γ(r) = gamma_slope · r of condition (19): how much V "
        "must drop from one inner sphere to the next (V is a pure number in [0, 1]).",
        minimum=0,
    ),
    "planner.eps_max": FieldDoc(
        "m", "Upper bound on every inner radius ε_i.", minimum=0, exclusive=True
    ),
    "planner.R_max": FieldDoc(
        "m", "Upper bound on every outer radius R_i.", minimum=0, exclusive=True
    ),
    "planner.clearance_margin": FieldDoc(
        "m",
        "Distance kept between each outer ball B(x_i, R_i) and every obstacle (condition (14)).",
        minimum=0,
    ),
    "planner.method": FieldDoc(
        "",
        "The deterministic planner: `auto` (the navigation function for a ball scenario, the "
        "geodesic planner for a scenario with a `world` entry), `navigation` (Rimon–Koditschek, "
        "separated balls) or `geodesic` (grid cost-to-go, any world; docs/geodesic_planner.md).",
        bounds="one of "
        + ", ".join(f"`{k}`" for k in _va.PLAN_METHODS)
        + "; `navigation` needs a ball scenario",
    ),
    "planner.resolution": FieldDoc(
        "m",
        "Grid step h of the geodesic planner; 0 chooses max((extent volume / N)^(1/n), "
        "spacing/20) with N = 1.2·10⁵ nodes in 2-D, 1.5·10⁵ in 3-D.",
        minimum=0,
        bounds="at most 4·10⁶ grid nodes",
    ),
    "planner.path_clearance": FieldDoc(
        "m",
        "ρ, the clearance the geodesic reference path keeps from the obstacles; 0 chooses "
        "min(clearance_margin + spacing/2, 0.6 ρ*), ρ* the clearance of the widest path.",
        minimum=0,
        bounds="at most ρ*; at least clearance_margin + h√n",
    ),
    "planner.inclusion_margin": FieldDoc(
        "m",
        "m, the margin of the inclusions (15)/(16): every entry point into D_(i+1) (a point of "
        "N_i) lies at least m inside its outer sphere, ε_i + ‖x_i − x_(i+1)‖ ≤ R_(i+1) − m, and "
        "m outside its inner sphere. A sampled simulation (Drake's held noise, step h) resolves "
        "the law near the outer sphere only from about 3 σ√h on (docs/sensing.md). Also the "
        "tolerance of the planner's switch test ‖x − x_i‖ ≤ ε_i + m, hence at least 10⁻⁶ × "
        "workspace.radius (docs/limits.md).",
        minimum=0,
        exclusive=True,
    ),
    "controller": FieldDoc("", "The exit-time controller u = a ∇log g."),
    "controller.variant": FieldDoc(
        "",
        "`exact` (harmonic g, the default), `paper` (the paper's law (18)), `bounded` "
        "(Section VI, penalty M) or `numerical` (exit problem solved on a grid; needed with a "
        "drift or an anisotropic σ).",
        bounds="one of "
        + ", ".join(f"`{k}`" for k in _sc.CONTROLLER_VARIANTS)
        + "; the closed forms need b = 0 and σ = s·I, `numerical` needs n = 2",
    ),
    "controller.M": FieldDoc(
        "",
        "Penalty M on the outer sphere for `bounded`: larger M, larger input bound (∝ e^M), "
        "smaller failure probability (∝ e^−M).",
        minimum=0,
        exclusive=True,
    ),
    "controller.grid_r": FieldDoc(
        "", "Radial grid points of the numerical exit-problem solver.", minimum=8
    ),
    "controller.grid_theta": FieldDoc(
        "", "Angular grid points of the numerical exit-problem solver.", minimum=8
    ),
    "controller.rate_hz": FieldDoc(
        "Hz",
        "Control rate of a sampled-data controller (the command is held between samples); "
        "0 runs the law in continuous time.",
        minimum=0,
    ),
    "controller.u_max": FieldDoc(
        "m/s",
        "Input bound ‖u‖ ≤ u_max of the sampled-data controller; 0 means no bound.",
        minimum=0,
        bounds="a positive bound needs `rate_hz` > 0; sensing at a rate needs one",
    ),
    "controller.time_penalty": FieldDoc(
        "1/s",
        "Running cost q per second of the time-penalised law, which minimises "
        "E[∫ (q + ½ uᵀa⁻¹u) dt] (docs/time_penalty.md): larger q, faster arrival at more "
        "energy; 0 is the paper's exit-time law (energy alone).",
        minimum=0,
        bounds="not with the `paper` variant",
    ),
    "world": FieldDoc(
        "",
        "A world of any shape instead of the ball `workspace` and `obstacles` "
        "(srhc_drake/scenario/world_settings.py): shapes, a scene file, an occupancy map or a "
        "BARN world. With it, the top-level `obstacles` must be empty and `workspace` is derived "
        "(the ball around the world's extent box); planned by the geodesic planner.",
    ),
    "world.obstacles": FieldDoc(
        "",
        "Obstacles of any type, overlapping or touching allowed: `{type: box, center, size, "
        "yaw}` etc. (the fields below; srhc_drake/world/spec.py lists which each type takes).",
        bounds="one dimension, n",
    ),
    "world.workspace": FieldDoc(
        "", "The workspace (free space inside): `{type: ball | box | polygon, ...}`; optional."
    ),
    "world.file": FieldDoc(
        "",
        "An SDFormat, URDF or Gazebo `.world` file (also `.xz`) whose static collision geometry "
        "Drake reads; relative to the scenario file's folder.",
        bounds="a readable file Drake parses",
    ),
    "world.planar_height": FieldDoc(
        "m",
        "Height of the horizontal section of a scene file (a 2-D scenario; required there) or of "
        "a BARN world (default 0.1); nan means not given.",
        bounds="finite; only with `file` (n = 2) or `barn`",
    ),
    "world.map": FieldDoc(
        "",
        "A ROS map_server occupancy map (YAML with image, resolution, origin, thresholds); "
        "unknown cells count as occupied; relative to the scenario file's folder.",
        bounds="n = 2; stands alone (no obstacles or workspace)",
    ),
    "world.barn": FieldDoc(
        "",
        "A shipped BARN world N (srhc_drake/scenario/data/barn), with the workspace box "
        "x ∈ [−4.5, 0], y ∈ [0, 15] unless `world.workspace` is given; −1: none.",
        bounds="a shipped id (srhc_drake.world.barn.BARN_WORLD_IDS), or −1",
    ),
    "world.pad": FieldDoc(
        "m",
        "The world grown by a footprint of radius r: every obstacle ⊕ the closed ball of radius "
        "r, the workspace shrunk by r, so the clearance is exactly the world's less r "
        "(srhc_drake.world.padded). The world of a vehicle's reference point (`--robot "
        "unicycle|quadrotor` sets it, `Scenario.inflated`).",
        minimum=0,
        bounds="a world entry beside it",
    ),
    "sensing": FieldDoc("", "What the robot knows of the obstacles (docs/sensing.md)."),
    "sensing.radius": FieldDoc(
        "m",
        "Sensing radius ρ: 0 means every obstacle is known from the start; ρ > 0 means an "
        "obstacle becomes known once part of it lies within ρ of the robot at a switch (at a "
        "control rate: at a switch sample), and every domain (at a rate: every recovery ball "
        "with its buffer) is kept inside a sensed ball.",
        minimum=0,
        bounds="0, or greater than `goal_tolerance`",
    ),
    "simulation": FieldDoc("", "Settings shared by the Drake diagram and the batch engine."),
    "simulation.t_max": FieldDoc(
        "s",
        "Time limit of one run (a run that has not arrived by then times out).",
        minimum=0,
        exclusive=True,
    ),
    "simulation.accuracy": FieldDoc(
        "",
        "Accuracy set on the Drake diagram's context: it sets how precisely a switch is "
        "located (within 0.01 · accuracy seconds); the integrator's error control has its own "
        "target, `simulator.accuracy` (default 1e-4).",
        minimum=0,
        exclusive=True,
    ),
    "simulation.noise_period": FieldDoc(
        "s",
        "h, how long Drake's RandomSource holds each noise sample (white noise is w/√h).",
        minimum=0,
        exclusive=True,
    ),
    "simulation.dt_max": FieldDoc(
        "s", "Largest time step of the batch engine.", minimum=0, exclusive=True
    ),
    "simulator": FieldDoc(
        "",
        "Drake's `SimulatorConfig` (the same fields and defaults), applied to the diagram's "
        "`Simulator` with `ApplySimulatorConfig`: the integrator and its error control "
        '(docs/drake.md, "Simulator settings").',
    ),
    "simulator.integration_scheme": FieldDoc(
        "",
        "The integrator of the Drake diagram.",
        bounds="one of " + ", ".join(f"`{k}`" for k in _va.INTEGRATION_SCHEMES),
    ),
    "simulator.max_step_size": FieldDoc(
        "s", "Largest step of the integrator.", minimum=0, exclusive=True
    ),
    "simulator.accuracy": FieldDoc(
        "",
        "Target accuracy of the integrator's error control (not `simulation.accuracy`, the "
        "context's accuracy, which sets how precisely a switch is located).",
        minimum=0,
        exclusive=True,
        bounds="at most 1",
    ),
    "simulator.use_error_control": FieldDoc(
        "", "`false`: fixed steps of `max_step_size` (no error control)."
    ),
    "simulator.target_realtime_rate": FieldDoc(
        "",
        "0: as fast as possible; 1: paced to real time (e.g. to watch a run in Meshcat).",
        minimum=0,
    ),
    "simulator.publish_every_time_step": FieldDoc(
        "", "Publish (e.g. draw in Meshcat) at every integrator step too."
    ),
    "seed": FieldDoc(
        "", "Seed of the randomized planner (and the default seed of the runs).", minimum=0
    ),
}

_SHAPE_FIELD_TEXT = {
    "type": (
        "",
        "The shape: ball, box, polygon, polytope, halfspace, capsule, ellipsoid or "
        "cylinder (3-D); a workspace: ball, box or polygon.",
    ),
    "center": ("m", "Centre (n numbers)."),
    "radius": ("m", "Radius of a ball, capsule or cylinder."),
    "size": ("m", "Side lengths of a box (n numbers)."),
    "radii": ("m", "Semi-axes of an ellipsoid (n numbers)."),
    "length": ("m", "Length of a cylinder along its axis (the rotation's third column)."),
    "rotation": ("", "Orientation as an n × n rotation matrix (or give the angles)."),
    "roll": ("rad", "Roll angle (3-D), R = R_z(yaw) R_y(pitch) R_x(roll)."),
    "pitch": ("rad", "Pitch angle (3-D)."),
    "yaw": ("rad", "Yaw angle (counter-clockwise in 2-D)."),
    "vertices": ("m", "Vertices of a convex polygon (2-D), in order."),
    "A": ("", "Rows a_i of a polytope {x: A x ≤ b} (3-D)."),
    "b": ("m", "A polytope's right-hand side, or a capsule's second end point."),
    "a": ("m", "A capsule's first end point."),
    "normal": ("", "Normal ν of a half-space {x: ν·x ≤ offset}."),
    "offset": ("m", "Offset of a half-space."),
}
for _prefix in ("world.obstacles[].", "world.workspace."):
    for _name, (_unit, _text) in _SHAPE_FIELD_TEXT.items():
        FIELD_DOCS[_prefix + _name] = FieldDoc(
            _unit,
            _text,
            bounds="positive sizes; one-line errors name the entry's field"
            if _name in ("radius", "size", "radii", "length")
            else "",
        )


@dataclass(frozen=True)
class FieldRow:
    """One field of the reference: its dotted path, YAML type, default and documentation."""

    path: str
    type: str
    default: object
    doc: FieldDoc

    @property
    def bounds_text(self) -> str:
        """The valid values in words: the numeric minimum and the further constraints."""
        parts = []
        if self.doc.minimum is not None:
            op = ">" if self.doc.exclusive else "≥"
            parts.append(f"{op} {self.doc.minimum:g}")
        if self.doc.bounds:
            parts.append(self.doc.bounds)
        return "; ".join(parts)


def _type_name(t: object) -> str:
    if dataclasses.is_dataclass(t):
        return "mapping"
    if t is float:
        return "number"
    if t is int:
        return "integer"
    if t is str:
        return "text"
    if t is bool:
        return "true or false"
    if typing.get_origin(t) is list:
        (item,) = typing.get_args(t)
        if dataclasses.is_dataclass(item):
            return "list of mappings"
        if typing.get_origin(item) is list:
            return "matrix (list of lists of numbers)"
        return "list of numbers"
    raise TypeError(f"no YAML type name for {t!r}")


def _default(f: dataclasses.Field) -> object:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is dataclasses.MISSING:
        raise TypeError(f"field {f.name!r} has no default")
    value = f.default_factory()
    return None if dataclasses.is_dataclass(value) else value


def _walk(schema: Any, prefix: str) -> Iterator[tuple[str, object, object]]:
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        t = hints[f.name]
        path = prefix + f.name
        yield path, t, _default(f)
        if dataclasses.is_dataclass(t):
            yield from _walk(t, path + ".")
        elif typing.get_origin(t) is list and dataclasses.is_dataclass(typing.get_args(t)[0]):
            yield from _walk(typing.get_args(t)[0], path + "[].")


def reference_rows() -> list[FieldRow]:
    """Every field of :class:`~srhc_drake.scenario.model.Scenario`, depth first, with its documentation.

    Raises
    ------
    KeyError
        If a dataclass field has no entry in :data:`FIELD_DOCS`, or an entry names no field.
    """
    walked = list(_walk(_sc.Scenario, ""))
    missing = [p for p, _, _ in walked if p not in FIELD_DOCS]
    extra = sorted(set(FIELD_DOCS) - {p for p, _, _ in walked})
    if missing or extra:
        raise KeyError(f"scenario reference out of date: undocumented {missing}, unknown {extra}")
    return [FieldRow(p, _type_name(t), d, FIELD_DOCS[p]) for p, t, d in walked]


def _format_default(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, str):
        return f"`{value}`" if value else '`""`'
    if isinstance(value, float) and math.isfinite(value):
        return f"`{value:g}`"
    return f"`{value}`"


def reference_markdown() -> str:
    """The Markdown page of the scenario reference (``docs/scenario_reference.md``)."""
    lines = [
        "# Scenario reference",
        "",
        "<!-- Generated by `python -m srhc_drake.scenario.reference` from the dataclasses of",
        "     srhc_drake/scenario/model.py; do not edit by hand. -->",
        "",
        "A scenario is a YAML mapping with the fields below, loaded by",
        "`srhc_drake.scenario.load_scenario(PATH)` or given as a path to any `srhc` command",
        "(`srhc plan my_scene.yaml`). The fields marked *required* must be given; every other",
        "field takes its default when left out. Unknown keys and wrongly typed values are refused",
        "with a message naming the field.",
        "Nested fields are written as nested mappings (`planner: {spacing: 0.8}`); `obstacles` is a",
        "list of mappings, each with the fields `obstacles[].…`. The shipped scenes",
        "(`srhc_drake/scenario/scenarios/*.yaml`) are complete examples. Lengths are in metres and times in",
        "seconds; the noise scale σ has the unit m/√s, so that σ²·t is a squared length.",
        "",
        "| field | type | unit | default | valid values | meaning |",
        "|---|---|---|---|---|---|",
    ]
    for row in reference_rows():
        cells = [
            f"`{row.path}`",
            row.type,
            row.doc.unit,
            "required" if row.doc.required else _format_default(row.default),
            row.bounds_text,
            row.doc.text,
        ]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += [
        "",
        "A minimal scenario (every other field at its default):",
        "",
        "```yaml",
        "name: my_scene",
        "n: 2",
        "workspace: {center: [0.0, 0.0], radius: 10.0}",
        "obstacles:",
        "  - {center: [-1.0, -1.5], radius: 0.4}",
        "start: [-3.0, -3.0]",
        "goal: [0.0, 0.0]",
        "```",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    print(reference_markdown(), end="")
