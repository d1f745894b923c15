"""The ``srhc`` command line.

One sub-command per capability. Each sub-command lives in its own module, named in ``COMMANDS``
and imported lazily, so that ``srhc --help`` is fast and the core package never imports the
``diagrams`` or ``analysis`` layers (only this entry point reaches upward, and only when asked).

A sub-command module provides ``configure(parser)`` (adds its arguments) and ``run(args) -> int``.
Bad input (``InputError``, ``PlanningError``, a missing file) is answered with one line on stderr
that names the problem and the field, and exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from srhc_drake.errors import InputError, PlanningError

#: sub-command name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "verify": ("analysis.verify_cli", "checks that need no trust: exit problem vs Monte Carlo"),
    "plan": ("analysis.plan_cli", "plan waypoints and annulus domains for a scenario"),
    "run": ("diagrams.run_cli", "simulate one run in the Drake diagram"),
    "diagram": ("diagrams.diagram_cli", "render the Drake diagram with Graphviz"),
    "montecarlo": ("analysis.montecarlo_cli", "Monte Carlo certification of a scenario"),
    "bench": ("analysis.bench_cli", "run every benchmark and write a table"),
    "baselines": ("analysis.baselines_cli", "exit-time controller vs tracking and MILP baselines"),
}


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """Build the parser; with ``only`` set, import just that sub-command's module."""
    parser = _Parser(prog="srhc", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if only == name:
            module = importlib.import_module(module_name)
            module.configure(p)
            p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (InputError, PlanningError) as exc:
        print(f"srhc {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"srhc {args.command}: error: file not found: {exc.filename}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"srhc {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
