"""``srhc diagram SCENARIO --svg PATH``: the Drake navigation diagram as a Graphviz picture.

Builds :func:`srhc_drake.diagrams.builder.build_navigation_diagram` for the scenario (at the scenario's
``controller.rate_hz``: :func:`srhc_drake.diagrams.sampled.build_sampled_diagram`), takes
``Diagram.GetGraphvizString()`` (systems as boxes with their named ports, connections as edges)
and renders it with the ``dot`` program of Graphviz (Debian package ``graphviz``). ``--dot PATH``
also writes the Graphviz source. A missing ``dot`` is bad input: one line naming it, exit 2.
The diagram's structure does not depend on a noise seed, so this command takes no ``--seed``.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING, Any

from srhc_drake.core.errors import InputError
from srhc_drake.core.variants import CONTROLLERS

if TYPE_CHECKING:
    from srhc_drake.scenario import Scenario

VARIANTS = CONTROLLERS


def parents() -> list:
    """The shared flags of ``srhc diagram`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("json", json=dict(metavar=None, help="write {svg, dot, systems} here"))]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="shipped scenario name or YAML path")
    parser.add_argument("--svg", required=True, help="write the rendered diagram here")
    parser.add_argument("--dot", default=None, help="also write the Graphviz source here")
    parser.add_argument("--controller", choices=VARIANTS, default=None, help="controller variant")
    parser.add_argument("--meshcat", action="store_true", help="include the Meshcat visualizer")


def graphviz_source(
    scenario: Scenario, *, controller: str | None = None, meshcat: Any = None
) -> str:
    """``GetGraphvizString()`` of the navigation diagram of ``scenario``; a scenario with
    ``controller.rate_hz`` gets its sampled-data diagram (:func:`srhc_drake.diagrams.sampled.
    build_sampled_diagram`: with ``controller.u_max`` the design, with sensing the one of
    docs/sensing.md "At a control rate"), the diagram ``srhc run`` simulates for it."""
    if float(scenario.controller.rate_hz) > 0:
        from srhc_drake.diagrams.sampled import build_sampled_diagram

        sampled = build_sampled_diagram(scenario, controller=controller, meshcat=meshcat)
        return sampled.diagram.GetGraphvizString()
    from srhc_drake.diagrams.builder import build_navigation_diagram

    nav = build_navigation_diagram(scenario, controller=controller, meshcat=meshcat)
    return nav.diagram.GetGraphvizString()


def render_svg(dot_source: str, path: str | Path) -> Path:
    """Render Graphviz source to an SVG file with ``dot -Tsvg``."""
    exe = shutil.which("dot")
    if exe is None:
        raise InputError(
            "dot", "Graphviz `dot` is not installed (Debian: apt-get install graphviz)"
        )
    from srhc_drake.core.outputs import write_bytes

    path = Path(path)
    proc = subprocess.run([exe, "-Tsvg"], input=dot_source.encode(), capture_output=True)
    if proc.returncode != 0:
        raise InputError("dot", f"dot failed: {proc.stderr.decode(errors='replace').strip()}")
    if dot_source:  # an empty source only checks that dot runs
        write_bytes(path, proc.stdout, "--svg")
    return path


def run(args: argparse.Namespace) -> int:
    import json

    from srhc_drake.core.outputs import write_text
    from srhc_drake.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    variant = scenario.check_controller(args.controller)
    if shutil.which("dot") is None:  # fail before the (slow) build
        render_svg("", args.svg)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(host="localhost"))
    src = graphviz_source(scenario, controller=variant, meshcat=meshcat)
    svg = render_svg(src, args.svg)
    if args.dot:
        write_text(args.dot, src, "--dot")
    print(f"wrote {svg}")
    if args.json:
        write_text(
            args.json,
            json.dumps({"svg": str(svg), "dot": args.dot, "scenario": scenario.name}, indent=2),
            "--json",
        )
    return 0
