"""``srhc barn [--worlds LIST|DIR] [--rate HZ --u-max U] [--footprint R] [--sensing R] --runs N
--json P --png P [--markdown P]``: the BARN benchmark.

Calls :func:`srhc_drake.analysis.studies.barn.barn_study` once: per world the plan time, the
domains, certified or not, collisions with their Clopper–Pearson 95 % interval, success (within
1 m of the goal before 100 s, no collision), arrival and the challenge score
success · OT / clip(AT, 2 OT, 8 OT). Prints the summary table (markdown); ``--json`` writes every
number, ``--png`` the figure of the worlds with their plans. Exit status 1 when a run collided.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from srhc_drake.core.errors import InputError
from srhc_drake.core.outputs import FIGURE_SUFFIXES

OUTPUTS = {"png": ("file", FIGURE_SUFFIXES)}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--worlds", default=None,
        help="world ids (e.g. 0,1,42 or 0-9) or a folder of world_N.world[.xz] files (default: "
        "all shipped)",
    )  # fmt: skip
    parser.add_argument("--runs", type=int, default=1000, help="batch runs per world")
    parser.add_argument("--seed", type=int, default=0, help="seed (world N uses seed + N)")
    parser.add_argument("--rate", type=float, default=None, help="control rate (Hz)")
    parser.add_argument("--u-max", type=float, default=None, help="input bound (m/s)")
    parser.add_argument("--footprint", type=float, default=0.0, help="disc footprint radius (m)")
    parser.add_argument("--sensing", type=float, default=None, help="sensing radius (m)")
    parser.add_argument(
        "--time-penalty", type=float, default=None, help="q of the exact law (default 50)"
    )
    parser.add_argument(
        "--drake", type=int, default=None, metavar="N",
        help="also N Drake runs per world, compared with the batch runs (KS on arrival)",
    )  # fmt: skip
    parser.add_argument("--json", metavar="PATH", help="write every number as JSON")
    parser.add_argument("--markdown", metavar="PATH", help="write the table as markdown")
    parser.add_argument("--png", metavar="PATH", help="draw the worlds with their plans")


def parse_worlds(text: str | None) -> list[int] | None:
    """``0,1,42`` / ``0-99`` (the shipped ones in the range) / a folder of ``world_N.world[.xz]`` -> world ids (shipped ones)."""
    from srhc_drake.world.barn import BARN_WORLD_IDS

    if text is None:
        return None
    p = Path(text)
    if p.is_dir():
        ids = sorted(int(f.name.split("_")[1].split(".")[0]) for f in p.glob("world_*.world*"))
    else:
        ids = []
        for part in text.split(","):
            part = part.strip()
            try:
                if "-" in part:
                    a, b = part.split("-", 1)
                    ids.extend(n for n in range(int(a), int(b) + 1) if n in BARN_WORLD_IDS)
                else:
                    ids.append(int(part))
            except ValueError:
                raise InputError("worlds", f"not a world id, range or folder: {part!r}") from None
    if not ids:
        raise InputError("worlds", f"names no world: {text!r}")
    for n in ids:
        if n not in BARN_WORLD_IDS:
            raise InputError("worlds", f"no shipped BARN world {n}; shipped: {BARN_WORLD_IDS}")
    return ids


def run(args: argparse.Namespace) -> int:
    from srhc_drake.analysis.studies.barn import barn_study, markdown_table, plot_barn
    from srhc_drake.analysis.studies.barn_worlds import BarnSettings
    from srhc_drake.core.checks import integer

    integer("runs", args.runs)
    from srhc_drake.core import limits as L

    L.check_float("--footprint", args.footprint, 0.0, L.MAX_LENGTH, "m")  # docs/limits.md
    st = BarnSettings(footprint=float(args.footprint))
    if args.time_penalty is not None:
        st.time_penalty = float(args.time_penalty)
    if args.drake is not None:  # checked before the study: a bad flag costs no runs
        if args.rate is not None or args.sensing is not None:
            raise InputError("drake", "the Drake runs are of the continuous-time study")
        integer("drake", args.drake, minimum=2)
    worlds = parse_worlds(args.worlds)
    doc = barn_study(
        worlds, runs=args.runs, seed=args.seed, settings=st, rate=args.rate, u_max=args.u_max,
        sensing=args.sensing,
    )  # fmt: skip
    table = markdown_table(doc)
    if args.drake is not None:
        from srhc_drake.analysis.studies.barn_drake import barn_drake_agreement, drake_lines

        doc["drake"] = barn_drake_agreement(
            worlds, n_drake=args.drake, n_batch=args.runs, seed=args.seed, settings=st
        )
        table += "\n\n" + drake_lines(doc["drake"])
    print(table)
    if args.markdown:
        Path(args.markdown).write_text(table + "\n")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=1, default=float)
    if args.png:
        plot_barn(doc, args.png)
    return 0 if doc["summary"]["collisions"] == 0 else 1
