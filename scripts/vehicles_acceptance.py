"""Issue 25's acceptance of the vehicles: ``srhc run`` reaches the goal on seeds 0–9.

Runs, each as its own ``srhc run`` process (``python -m srhc_drake.cli``, the command a user types),

    srhc run sphere_world_3d --robot quadrotor --seed S
    srhc run paper_fig2 --robot unicycle --v-max 2 --seed S

for S in ``--seeds`` (default 0–9), and prints one line per run: the exit status, the outcome and
arrival time from its ``report.json``, the recoveries and the body's smallest clearance. Exits 0
when every run exits 0 having reached the goal with no collision (docs/exit_status.md: a run with
recovered outer exits that reaches the goal holds), 1 otherwise. ``--json PATH`` writes the rows.

    PYTHONPATH=. python scripts/vehicles_acceptance.py            # all 20 runs (~5 min, 1 core)
    PYTHONPATH=. python scripts/vehicles_acceptance.py --seeds 0 1

tests/test_vehicles_run.py runs two seeds of each in the suite.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

RUNS = {
    "quadrotor": ["sphere_world_3d", "--robot", "quadrotor"],
    "unicycle": ["paper_fig2", "--robot", "unicycle", "--v-max", "2"],
}


def run_one(robot: str, seed: int, out: Path) -> dict:
    """One ``srhc run`` of ``robot`` (a key of :data:`RUNS`) with ``seed`` into ``out``: its exit
    status and the figures of its report."""
    argv = [sys.executable, "-m", "srhc_drake.cli", "run", *RUNS[robot], "--seed", str(seed)]
    proc = subprocess.run(
        [*argv, "--out", str(out)], capture_output=True, text=True, env=os.environ.copy()
    )
    row: dict = {"robot": robot, "seed": seed, "exit": proc.returncode}
    report = out / "report.json"
    if report.is_file():
        r = json.loads(report.read_text())
        row.update(
            termination=r["termination"],
            reached_goal=r["reached_goal"],
            arrival_time=r["arrival_time"],
            recoveries=r["recoveries"],
            collided=bool(r["collided"] or r.get("body_collided")),
            body_min_clearance=r.get("body_min_clearance"),
            failed_verdicts=(r.get("verdicts") or {}).get("failed", []),
        )
    else:
        row.update(termination="no report", reached_goal=False, collided=None)
    if proc.returncode:
        row["stderr"] = proc.stderr.strip().splitlines()[-1:] or [""]
    return row


def passed(row: dict) -> bool:
    """The acceptance of one run: exit 0, at the goal, no collision."""
    return row["exit"] == 0 and bool(row.get("reached_goal")) and row.get("collided") is False


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--robots", nargs="+", choices=sorted(RUNS), default=list(RUNS))
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for robot in args.robots:
            for seed in args.seeds:
                row = run_one(robot, seed, Path(tmp) / f"{robot}-{seed}")
                rows.append(row)
                t = row.get("arrival_time")
                print(
                    f"{robot:<9} seed {seed}: exit {row['exit']}  {row['termination']:<8} "
                    f"arrival {'-' if t is None else f'{t:7.2f} s'}  recoveries "
                    f"{row.get('recoveries', '-')}  body clearance "
                    f"{row.get('body_min_clearance') or float('nan'):.3f} m"
                    + ("" if passed(row) else f"  FAILS {row.get('stderr', '')}"),
                    flush=True,
                )
    ok = sum(passed(r) for r in rows)
    print(f"acceptance: {ok} of {len(rows)} runs exit 0 at the goal with no collision")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0 if ok == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
