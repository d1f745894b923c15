"""Benchmark/study: the Drake diagram against the batch engine on ``paper_fig2``.

Runs :func:`srhc_drake.analysis.studies.agreement.agreement_study`: ``n_drake`` seeded Drake runs (receding-horizon
planner system, default settings) against ``n_batch`` batch-engine runs over the same plan, and
compares arrival time and number of switches by the two-sample Kolmogorov–Smirnov test (p > 0.01)
and the difference of means in standard errors (|z| ≤ 3); the control energy is reported beside.
The full study (200 vs 10⁴, the issue's sizes) takes tens of minutes of CPU on the Drake side;
``run()`` defaults to it, ``srhc bench`` may pass smaller sizes.

``run(n_drake=200, n_batch=10_000, workers=2) -> dict`` with ``rows`` for ``srhc bench`` and the
whole study record; ``python benchmarks/bench_agreement.py [--json PATH]`` prints and writes it.
"""

from __future__ import annotations

import argparse
import json


def run(*, n_drake: int = 200, n_batch: int = 10_000, workers: int = 2, seed: int = 2026) -> dict:
    from srhc_drake.analysis.studies.agreement import agreement_study

    r = agreement_study(
        "paper_fig2", n_drake=n_drake, n_batch=n_batch, batch_seed=seed, workers=workers
    )
    s = r["statistics"]
    rows = []
    for name in ("arrival_time", "switches"):
        rows.append(
            {
                "name": f"Drake vs batch engine, {name}: KS p-value ({n_drake} vs {n_batch} runs)",
                "value": s[name]["ks_pvalue"],
                "unit": "",
                "goal": 0.01,
                "better": "higher",
            }
        )
        rows.append(
            {
                "name": f"Drake vs batch engine, {name}: |difference of means| in SE",
                "value": abs(s[name]["z"]),
                "unit": "SE",
                "goal": 3.0,
                "better": "lower",
            }
        )
    return {"rows": rows, "study": r}


def main(argv=None) -> int:
    from srhc_drake.analysis.studies.agreement import format_report

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drake-runs", type=int, default=200)
    ap.add_argument("--batch-runs", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    r = run(n_drake=args.drake_runs, n_batch=args.batch_runs, workers=args.workers)
    print(format_report(r["study"]))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(r, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
