"""The ``srhc`` command line.

One sub-command per capability. Each sub-command lives in its own module, named in ``COMMANDS``
and imported lazily, so that ``srhc --help`` is fast and the core package never imports the
``diagrams`` or ``analysis`` layers (only this entry point reaches upward, and only when asked).

A sub-command module provides ``configure(parser)`` (adds its arguments) and ``run(args) -> int``.
Bad input (``InputError``, ``PlanningError``, a missing file) is answered with one line on stderr
that names the problem and the field, and exit status 2; no traceback. Output paths (``--json``,
``--markdown``, ``--svg``, ``--dot``, ``--png``, ``--out``; a module's ``OUTPUTS`` says which are
directories and which suffixes a figure takes) are checked before the sub-command runs
(:func:`srhc_drake.core.outputs.check_output`). Exit statuses (``srhc_drake.core.errors.ExitStatus``, documented
in docs/exit_status.md): 0 ok, 1 a study ran but its certification failed, 2 bad input, 3
interrupted or a resource lost (a full disk, a lost scheduler; a durable study resumes).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from srhc_drake.cli.common import Parser, unknown_flag_message
from srhc_drake.core.errors import (
    STATUS_BAD_INPUT,
    STATUS_INTERRUPTED,
    InputError,
    PlanningError,
    ResourceError,
)

#: output flags checked before every sub-command: attribute -> (kind, accepted suffixes or None);
#: a sub-command module's ``OUTPUTS`` (same form) overrides or extends it
OUTPUT_FLAGS: dict[str, tuple[str, tuple[str, ...] | None]] = {
    "json": ("file", None),
    "markdown": ("file", None),
    "svg": ("file", None),
    "dot": ("file", None),
    "png": ("file", None),
    "out": ("dir", None),
}

#: sub-command name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "verify": ("srhc_drake.cli.verify", "checks that need no trust: exit problem vs Monte Carlo"),
    "plan": ("srhc_drake.cli.plan", "plan waypoints and annulus domains for a scenario"),
    "run": ("srhc_drake.cli.run", "simulate one run in the Drake diagram"),
    "diagram": ("srhc_drake.cli.diagram", "render the Drake diagram with Graphviz"),
    "montecarlo": ("srhc_drake.cli.montecarlo", "Monte Carlo certification of a scenario"),
    "risk": (
        "srhc_drake.cli.risk",
        "collision risk vs control rate: the sampled-data design chart",
    ),
    "bench": ("srhc_drake.cli.bench", "run every benchmark and write a table"),
    "baselines": (
        "srhc_drake.cli.baselines",
        "exit-time controller vs tracking and MILP baselines",
    ),
    "sensing": ("srhc_drake.cli.sensing", "Monte Carlo study of a scene with unknown obstacles"),
    "tradeoff": ("srhc_drake.cli.tradeoff", "energy vs arrival time of the time-penalised law"),
    "barn": ("srhc_drake.cli.barn", "the BARN benchmark: plan, certify and run its worlds"),
}


DESCRIPTION = (
    "srhc: stochastic receding-horizon control of a robot dx = b dt + u dt + σ dW among "
    "obstacles: certified plans, exit-time optimal control u = a ∇log g, one Drake run or "
    "Monte Carlo studies."
)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("srhc-drake")
    except PackageNotFoundError:  # a source tree on PYTHONPATH without an install
        return "unknown (not installed)"


def shipped_scenarios_text() -> str:
    """The help paragraph that names the shipped scenarios (``srhc --help``, ``srhc plan --help``)."""
    from srhc_drake.scenario import list_scenarios

    return (
        "shipped scenarios (give the name, or the path of your own YAML file; fields: "
        "docs/scenario_reference.md): " + ", ".join(list_scenarios())
    )


EPILOG = (
    "exit status: 0 ok, 1 the run or study finished but its certification failed, 2 bad input, "
    "3 interrupted or a resource lost (resumable). 'srhc COMMAND --help' lists a command's flags."
)


_Parser = Parser  # the name earlier code used


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """Build the parser; with ``only`` set, import just that sub-command's module."""
    shipped = shipped_scenarios_text()
    parser = _Parser(prog="srhc", description=DESCRIPTION, epilog=f"{shipped}. {EPILOG}")
    parser.add_argument("--version", action="version", version=f"srhc-drake {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module_name, help_text) in COMMANDS.items():
        if only != name:
            sub.add_parser(name, help=help_text, description=help_text)
            continue
        module = importlib.import_module(module_name)
        parents = module.parents() if hasattr(module, "parents") else []
        p = sub.add_parser(name, help=help_text, description=help_text, parents=parents)
        module.configure(p)
        if any(a.dest == "scenario" for a in p._actions):
            p.epilog = shipped
        p.set_defaults(
            _run=module.run,
            _outputs={**OUTPUT_FLAGS, **getattr(module, "OUTPUTS", {})},
        )
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    args, extras = parser.parse_known_args(argv)
    if extras:
        chosen = _subparser(parser, getattr(args, "command", None)) or parser
        chosen.error(unknown_flag_message(chosen, extras))
    if args.command is None:
        parser.print_help()
        return STATUS_BAD_INPUT
    previous = _sigterm_interrupts()
    try:
        check_outputs(args)
        return int(args._run(args) or 0)
    except (InputError, PlanningError) as exc:
        print(f"srhc {args.command}: error: {exc}", file=sys.stderr)
        return STATUS_BAD_INPUT
    except ResourceError as exc:
        print(f"srhc {args.command}: error: {exc}", file=sys.stderr)
        return STATUS_INTERRUPTED
    except FileNotFoundError as exc:
        print(
            f"srhc {args.command}: error: file not found: {_short(exc.filename)}", file=sys.stderr
        )
        return STATUS_BAD_INPUT
    except OSError as exc:  # a write that failed after the checks (disk full: resumable)
        import errno

        what = f"{exc.strerror or exc}" + (f": {_short(exc.filename)}" if exc.filename else "")
        print(f"srhc {args.command}: error: {what}", file=sys.stderr)
        full = exc.errno in (errno.ENOSPC, errno.EDQUOT)
        return STATUS_INTERRUPTED if full else STATUS_BAD_INPUT
    except RecursionError:
        print(f"srhc {args.command}: error: input nested too deeply", file=sys.stderr)
        return STATUS_BAD_INPUT
    except MemoryError:
        print(
            f"srhc {args.command}: error: out of memory (reduce the sizes asked for)",
            file=sys.stderr,
        )
        return STATUS_BAD_INPUT
    except KeyboardInterrupt:
        print(f"srhc {args.command}: interrupted", file=sys.stderr)
        return STATUS_INTERRUPTED
    finally:
        _restore_sigterm(previous)


def _subparser(parser, name):
    """The sub-command parser ``name`` of ``parser`` (None: none chosen)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices.get(name)
    return None


def _short(text) -> str:
    """A path of at most 80 characters: its end (the file's name) kept."""
    text = str(text)
    return text if len(text) <= 80 else "..." + text[-77:]


def check_outputs(args: argparse.Namespace) -> None:
    """Check every output path of ``args`` and its ``--seed`` (srhc_drake.core.limits.MAX_SEED)
    before the sub-command computes anything."""
    from srhc_drake.core.limits import check_seed
    from srhc_drake.core.outputs import check_output

    if isinstance(getattr(args, "seed", None), int):
        check_seed("--seed", args.seed)
    for attr, (kind, suffixes) in getattr(args, "_outputs", {}).items():
        value = getattr(args, attr, None)
        if isinstance(value, str):
            check_output(value, "--" + attr.replace("_", "-"), kind=kind, suffixes=suffixes)


def _sigterm_interrupts():
    """SIGTERM and SIGHUP (a closed terminal, issue 25) are answered like Ctrl-C (exit status 3,
    the one line "interrupted", a durable study keeps its chunks). Returns the previous handlers."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        try:
            previous[sig] = signal.signal(sig, handler)
        except (ValueError, OSError):
            pass
    return previous or None


def _restore_sigterm(previous) -> None:
    if previous:
        import signal

        for sig, h in previous.items():
            signal.signal(sig, h)


if __name__ == "__main__":
    sys.exit(main())
