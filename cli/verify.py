"""``srhc verify``: the checks that need no trust (exit problem against Monte Carlo).

Runs :func:`srhc_drake.analysis.checks.verify.run_all` — uncontrolled inner-exit frequency against g in 2-D and 3-D,
zero outer exits of the exact law in ≥ 10⁴ paths, Fleming's identity E[energy] = −log g(x0), the
exact law's mean exit time, the paper law's energy and exit time beside the exact one, and the
bounded law's outer-exit frequency against the exact probability for M = 2 and 5 — and prints the
table (check, theory, Monte Carlo estimate, standard error, holds). ``--json PATH`` writes the same
rows. Exit status 0 when every check holds, 1 otherwise, 2 on bad input. The result is
:func:`srhc_drake.analysis.checks.verify.verify`'s.
"""

from __future__ import annotations

import argparse
import json


def parents() -> list[argparse.ArgumentParser]:
    """The shared flags of ``srhc verify`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("seed", "json", json="write the rows as JSON")]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--paths", type=int, default=10_000, help="paths per check (default 10000)")


def run(args: argparse.Namespace) -> int:
    from srhc_drake.analysis.checks.verify import verify
    from srhc_drake.core.outputs import write_text

    result = verify(n_paths=args.paths, seed=args.seed)
    print(result.text())
    if args.json:
        write_text(args.json, json.dumps(result.to_json(), indent=2), "--json")
    return result.exit_status
