"""Drake runs in the BARN worlds and their agreement with the batch engine (``srhc barn --drake N``).

Per world: the plan of the full-knowledge study (:func:`srhc_drake.analysis.studies.barn.barn_plan`),
``n_drake`` seeded runs of the Drake navigation diagram (:func:`srhc_drake.diagrams.builder.
simulate` with the fixed plan and the ``world``: the run's clearance and collision verdict from
``World.clearance`` less its error bound and the footprint; the per-run verdicts of
:func:`srhc_drake.planning.verdicts.check_run`), and ``n_batch`` batch runs on the World path; the
arrival times are compared by the two-sample KS test and the difference of means in standard
errors (:func:`srhc_drake.analysis.studies.agreement.compare_samples`, the agreement study's
rule: KS p > 0.01 and |z| ≤ 3).

The diagram's scenario is the BARN problem without obstacles (the posts are the World's): the
point robot dx = u dt + s dW from (−2, 3) to the goal ball B((−2, 13), 0.1), the exact law with
the study's time penalty, inside a ball workspace that contains the world's box (the box is the
World's workspace, checked through ``World.clearance``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from srhc_drake.analysis.studies.barn_worlds import BarnSettings
    from srhc_drake.scenario import Scenario

__all__ = ["barn_scenario", "barn_drake_agreement", "drake_lines"]


def barn_scenario(n: int, st: BarnSettings) -> Scenario:
    """The :class:`~srhc_drake.scenario.model.Scenario` of the Drake runs of BARN world n
    (module docstring)."""
    import yaml

    from srhc_drake.analysis.studies.barn_worlds import (
        BARN_WORKSPACE_CENTER,
        BARN_WORKSPACE_SIZE,
        TIME_LIMIT,
    )
    from srhc_drake.scenario import scenario_from_yaml

    half = 0.5 * math.hypot(*BARN_WORKSPACE_SIZE)
    doc = {
        "name": f"barn_{int(n)}_drake",
        "n": 2,
        "workspace": {"center": list(BARN_WORKSPACE_CENTER), "radius": half + 0.5},
        "obstacles": [],
        "start": [-2.0, 3.0],
        "goal": [-2.0, 13.0],
        "goal_tolerance": 0.1,
        "drift": {"kind": "zero"},
        "diffusion": {"kind": "scalar", "scale": float(st.s)},
        "controller": {"variant": st.variant, "time_penalty": float(st.time_penalty)},
        "simulation": {"t_max": TIME_LIMIT},
        "seed": 0,
    }
    return scenario_from_yaml(yaml.safe_dump(doc))


def barn_drake_agreement(
    ids: Sequence[int] | None,
    *,
    n_drake: int = 100,
    n_batch: int = 10000,
    seed: int = 0,
    settings: BarnSettings | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Per world the Drake runs, their verdicts and their agreement with the batch runs
    (``ids``: BARN world ids; ``None``: every shipped world)."""
    from srhc_drake.analysis.studies.agreement import compare_samples
    from srhc_drake.analysis.studies.barn import barn_plan
    from srhc_drake.analysis.studies.barn_worlds import TIME_LIMIT, BarnSettings, barn_world
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.engine.api import simulate_batch
    from srhc_drake.planning.verdicts import check_run
    from srhc_drake.world.barn import BARN_GOAL, BARN_START, BARN_WORLD_IDS

    st = settings or BarnSettings()
    rows = []
    for n in BARN_WORLD_IDS if ids is None else ids:
        world = barn_world(n)
        doms, info, method = barn_plan(n, world, st)
        row = {"world": int(n), "plan_method": method, "certified": bool(info.get("certified"))}
        if doms is None:
            rows.append({**row, "reason": info.get("reason", "")})
            continue
        sc = barn_scenario(n, st)
        nav = build_navigation_diagram(sc, plan=list(doms))
        arr, coll, verdict_fail, wall = [], 0, 0, 0.0
        for k in range(n_drake):
            t0 = time.perf_counter()
            r = simulate(sc, seed + k, nav=nav, t_max=TIME_LIMIT, world=world,
                         footprint=st.footprint)  # fmt: skip
            wall += time.perf_counter() - t0
            ms = r.markov
            arr.append(float(ms.arrival_time))
            v = check_run(ms, goal=BARN_GOAL, goal_tolerance=0.1)
            if v.checks["collision_free"].holds is not True:
                coll += 1
            if v.failed:
                verdict_fail += 1
        res = simulate_batch(
            doms, BARN_START, n_paths=n_batch, seed=seed + 1000 + n, variant=st.variant, s=st.s,
            t_max=TIME_LIMIT, dt_max=st.dt_max, world=world, footprint=st.footprint,
            time_penalty=st.time_penalty,
        )  # fmt: skip
        batch_coll = res.collided
        if batch_coll is None:  # simulate_batch(world=...) records the collisions with the world
            raise RuntimeError("the batch run of a BARN world has no world collisions")
        goal = res.termination == 0
        cmp = compare_samples(np.array(arr), np.where(goal, res.t_end, np.nan))
        row.update({
            "drake_runs": n_drake, "drake_collisions": coll, "drake_verdict_failures":
            verdict_fail, "drake_arrived": int(np.sum(np.isfinite(arr))),
            "drake_wall_seconds": wall, "batch_runs": n_batch,
            "batch_collisions": int(batch_coll.sum()), **cmp,
        })  # fmt: skip
        rows.append(row)
        if progress is not None:
            progress(row)
    done = [r for r in rows if "agrees" in r]
    return {
        "rows": rows,
        "summary": {
            "worlds": len(rows),
            "agree": sum(1 for r in done if r["agrees"]),
            "drake_runs": sum(r["drake_runs"] for r in done),
            "drake_collisions": sum(r["drake_collisions"] for r in done),
            "drake_verdict_failures": sum(r["drake_verdict_failures"] for r in done),
            "min_ks_pvalue": min((r["ks_pvalue"] for r in done), default=math.nan),
        },
    }


def drake_lines(doc: dict) -> str:
    """The Drake agreement table, in markdown."""
    lines = [
        "| world | Drake runs | Drake collisions | verdict failures | mean AT Drake / batch s | "
        "KS p | z | agrees |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in doc["rows"]:
        if "agrees" not in r:
            lines.append(f"| {r['world']} | 0 | - | - | - | - | - | no plan |")
            continue
        lines.append(
            f"| {r['world']} | {r['drake_runs']} | {r['drake_collisions']} | "
            f"{r['drake_verdict_failures']} | {r['mean_drake']:.3f} / {r['mean_batch']:.3f} | "
            f"{r['ks_pvalue']:.3g} | {r['z']:.2f} | {'yes' if r['agrees'] else 'no'} |"
        )
    s = doc["summary"]
    lines.append("")
    lines.append(
        f"Drake: {s['agree']}/{s['worlds']} worlds agree with the batch (KS p > 0.01, |z| <= 3), "
        f"{s['drake_collisions']} collisions in {s['drake_runs']} Drake runs"
    )
    return "\n".join(lines)
