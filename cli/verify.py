"""``srhc verify``: the checks that need no trust (exit problem against Monte Carlo).

Runs :func:`srhc_drake.analysis.checks.verify.run_all` — uncontrolled inner-exit frequency against g in 2-D and 3-D,
zero outer exits of the exact law in ≥ 10⁴ paths, Fleming's identity E[energy] = −log g(x0), the
exact law's mean exit time, the paper law's energy and exit time beside the exact one, and the
bounded law's outer-exit frequency against the exact probability for M = 2 and 5 — and prints the
table (check, theory, Monte Carlo estimate, standard error, holds). ``--json PATH`` writes the same
rows. Exit status 0 when every check holds, 1 otherwise, 2 on bad input.
"""

from __future__ import annotations

import json

from srhc_drake.core.errors import InputError


def parents() -> list:
    """The shared flags of ``srhc verify`` (:func:`srhc_drake.cli.common.shared`)."""
    from srhc_drake.cli.common import shared

    return [shared("seed", "json", json="write the rows as JSON")]


def configure(parser) -> None:
    parser.add_argument("--paths", type=int, default=10_000, help="paths per check (default 10000)")


def run(args) -> int:
    from srhc_drake.analysis.checks.verify import format_table, run_all

    if args.paths < 100:
        raise InputError("--paths", f"must be at least 100, got {args.paths}")
    from srhc_drake.core import limits as L

    L.check_memory(
        "--paths", L.VERIFY_BYTES_PER_PATH * args.paths,
        f"{args.paths} paths per check ({L.VERIFY_BYTES_PER_PATH} B each)",
    )  # fmt: skip
    if args.seed < 0:
        raise InputError("--seed", f"must be non-negative, got {args.seed}")
    out = run_all(n_paths=args.paths, seed=args.seed)
    print(format_table(out["rows"]))
    for r in out["rows"]:
        d = r["detail"]
        if "control_variate_estimate" in d:
            print(
                f"  {r['check']}: control-variate estimate {d['control_variate_estimate']:.5g} "
                f"± {d['control_variate_se']:.2g} (relative error "
                f"{d['control_variate_relative_error']:+.2%})"
            )
    print(
        f"{out['held']} of {out['checks']} checks hold"
        + ("" if out["all_hold"] else " (SOME CHECKS FAIL)")
        + f" (|estimate − theory| ≤ {out['tolerance_se']:g} SE; {out['seconds']:.1f} s, seed "
        f"{args.seed}); {out['measured_only']} rows without a theory value (n/a) are "
        "measurements reported for comparison, not checks"
    )
    if args.json:
        from srhc_drake.core.outputs import write_text

        write_text(args.json, json.dumps(out, indent=2), "--json")
    return 0 if out["all_hold"] else 1
