"""Benchmark/study: the geodesic planner (srhc_drake/planning/geodesic.py) against the navigation
function, on BARN worlds and on crowded random ball worlds.

* The shipped sphere worlds (``paper_fig2``, ``cluttered_2d``, ``sphere_world_3d``): plan time,
  domains and path length of both planners (the geodesic one with ``planner.method: geodesic``);
  each plan certified.
* BARN worlds (point robot, σ = 0.1 I, the ``barn_0`` settings over ``world: {barn: N}``): plan
  time per world (the world loaded beforehand; the plan is field + path + domains), certified or
  not. Targets: median ≤ 1 s, worst ≤ 3 s.
* Crowded random 2-D ball worlds (workspace radius 10, radii 0.2–0.6, gaps ≥ 0.1,
  :func:`srhc_drake.planning.random_worlds.random_scenario`) with 100 and 200 obstacles: the
  share of seeds that plan and certify among those where a path of the needed clearance exists
  (the planner's own widest path reaches ``clearance_margin + h√2``; seeds without one are
  counted apart), and the plan time; then plan time against the obstacle count.

Plan time against the obstacle count, 10 to 1000 (``counts``, default 10, 25, 50, 100, 200, 500,
1000; medians). Up to 200 the worlds are the issue's (radii 0.2–0.6); 500 or 1000 balls of radius
0.2–0.6 with gaps of 0.1 cannot fit in B(0, 9) (their area alone, ≈ 272 and 545 m², exceeds its
254 m²), so above 200 the radii shrink with the count: each ball grown by half the gap covers, on
average, the area it covers at 200, i.e. ``r + gap/2`` uniform in ``[0.25, 0.65] · √(200/count)``
(:func:`crowded_radii`; at 1000: r ∈ [0.062, 0.241]), which keeps the covered fraction of the
disc that of the 200-obstacle worlds.

Measured on this host (2 shared cores, 2026-05): BARN, all 30 planned and certified, median
0.37 s, worst 0.71 s; random worlds with 100 obstacles, 20 of 20 seeds planned and certified
(median 0.32 s, worst 0.48 s); with 200, 20 of 20 (median 0.48 s, worst 0.60 s); 10 and 50
obstacles 0.54 / 0.51 s median (3 seeds; the grid, not the obstacles, sets the time).

``run(barn=30, seeds=20, counts=COUNTS, nav=True) -> dict`` with ``rows`` for ``srhc bench``;
``python benchmarks/bench_geodesic.py [--json PATH] [--counts 10,25,...] [--seeds N]`` prints and
writes it (``--only-counts`` skips the sphere and BARN parts).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np


def _geodesic(sc):
    return dataclasses.replace(sc, planner=dataclasses.replace(sc.planner, method="geodesic"))


def _plan(sc):
    from srhc_drake.core.errors import PlanningError
    from srhc_drake.planning.certificate import certify_plan
    from srhc_drake.planning.plan_selection import plan_scenario

    t0 = time.perf_counter()
    try:
        plan = plan_scenario(sc)
    except PlanningError as exc:
        return {"ok": False, "seconds": time.perf_counter() - t0, "error": str(exc)}
    sec = time.perf_counter() - t0
    rep = certify_plan(sc, plan)
    return {
        "ok": True,
        "certified": bool(rep.holds),
        "seconds": sec,
        "domains": len(plan.domains),
        "path_length": float(plan.stats.get("path_length", float("nan"))),
    }


def sphere_worlds(nav: bool = True) -> list[dict]:
    from srhc_drake.planning import k_selection
    from srhc_drake.scenario import load_scenario

    out = []
    for name in ("paper_fig2", "cluttered_2d", "sphere_world_3d"):
        sc = load_scenario(name)
        row = {"scenario": name, "geodesic": _plan(_geodesic(sc))}
        if nav:
            k_selection.clear_cache()
            row["navigation"] = _plan(sc)
        out.append(row)
    return out


def barn_worlds(count: int = 30) -> list[dict]:
    from srhc_drake.scenario import load_scenario
    from srhc_drake.scenario.world_settings import scenario_world
    from srhc_drake.world.barn import BARN_WORLD_IDS

    base = load_scenario("barn_0")
    out = []
    for n in BARN_WORLD_IDS[:count]:
        sc = dataclasses.replace(
            base, name=f"barn_{n}", world=dataclasses.replace(base.world, barn=n)
        )
        t0 = time.perf_counter()
        sc.validate()
        scenario_world(sc)
        load = time.perf_counter() - t0
        r = _plan(sc)
        out.append({"world": n, "load_seconds": load, **r})
    return out


#: the obstacle counts of the plan-time curve
COUNTS = (10, 25, 50, 100, 200, 500, 1000)

#: the gap between balls of the crowded worlds, and the count up to which their radii are 0.2–0.6
GAP, FULL_SIZE_UP_TO = 0.1, 200


def crowded_radii(count: int) -> tuple[float, float]:
    """The radius range of the crowded worlds with ``count`` balls (module docstring): (0.2, 0.6)
    up to 200, else ``r + gap/2`` in ``[0.25, 0.65] · √(200/count)``."""
    if count <= FULL_SIZE_UP_TO:
        return (0.2, 0.6)
    s = (FULL_SIZE_UP_TO / count) ** 0.5
    return (0.25 * s - GAP / 2, 0.65 * s - GAP / 2)


def random_worlds(count: int, seeds: int) -> dict:
    from srhc_drake.core.errors import InputError
    from srhc_drake.planning.random_worlds import random_scenario

    rows = []
    for seed in range(seeds):
        try:
            t0 = time.perf_counter()
            sc = random_scenario(seed, 2, count, gap=GAP, radius_range=crowded_radii(count))
            make = time.perf_counter() - t0
        except InputError as exc:
            rows.append({"seed": seed, "fits": False, "error": str(exc)})
            continue
        r = _plan(_geodesic(sc))
        no_path = (not r["ok"]) and "cannot be reached" in r.get("error", "")
        rows.append(
            {"seed": seed, "fits": True, "path_exists": not no_path, "make_seconds": make, **r}
        )
    with_path = [r for r in rows if r.get("fits") and r["path_exists"]]
    planned = [r for r in with_path if r["ok"] and r["certified"]]
    secs = [r["seconds"] for r in rows if r.get("fits")]
    return {
        "count": count,
        "radius_range": list(crowded_radii(count)),
        "seeds": seeds,
        "fit": sum(1 for r in rows if r.get("fits")),
        "path_exists": len(with_path),
        "planned_certified": len(planned),
        "share": len(planned) / len(with_path) if with_path else float("nan"),
        "seconds_median": float(np.median(secs)) if secs else float("nan"),
        "seconds_max": float(np.max(secs)) if secs else float("nan"),
        "runs": rows,
    }


def run(
    *,
    barn: int = 30,
    seeds: int = 20,
    counts: tuple[int, ...] = COUNTS,
    nav: bool = True,
    spheres: bool = True,
    curve_seeds: int | None = None,
) -> dict:
    """The three parts of the module docstring; ``curve_seeds``: seeds per count off 100 and 200
    (default max(3, seeds // 4))."""
    sph = sphere_worlds(nav) if spheres else []
    b = barn_worlds(barn) if barn else []
    other = max(3, seeds // 4) if curve_seeds is None else int(curve_seeds)
    crowded = {c: random_worlds(c, seeds if c in (100, 200) else other) for c in counts}
    rows = []
    if b:
        secs = [r["seconds"] for r in b]
        rows += [
            {
                "name": f"BARN plan time, median over {len(b)} worlds",
                "value": float(np.median(secs)),
                "unit": "s",
                "goal": 1.0,
                "better": "lower",
            },
            {
                "name": f"BARN plan time, worst of {len(b)} worlds",
                "value": float(np.max(secs)),
                "unit": "s",
                "goal": 3.0,
                "better": "lower",
            },
            {
                "name": "BARN worlds planned and certified",
                "value": sum(1 for r in b if r["ok"] and r["certified"]),
                "unit": "",
                "goal": len(b),
                "better": "higher",
            },
        ]
    for c, r in crowded.items():
        rows.append(
            {
                "name": f"random worlds, {c} obstacles: plan time, median of {r['fit']} seeds",
                "value": r["seconds_median"],
                "unit": "s",
                "goal": 1.0,
                "better": "lower",
            }
        )
    for c in (100, 200):
        if c in crowded:
            r = crowded[c]
            rows += [
                {
                    "name": f"random worlds, {c} obstacles: share planned where a path exists",
                    "value": r["share"],
                    "unit": "",
                    "goal": 0.95,
                    "better": "higher",
                },
                {
                    "name": f"random worlds, {c} obstacles: worst plan time",
                    "value": r["seconds_max"],
                    "unit": "s",
                    "goal": 1.0,
                    "better": "lower",
                },
            ]
    return {
        "rows": rows,
        "sphere_worlds": sph,
        "barn": b,
        "crowded": {str(k): v for k, v in crowded.items()},
    }


def _print(res: dict) -> None:
    print("sphere worlds: planner, plan s, domains, path length, certified")
    for r in res["sphere_worlds"]:
        for m in ("navigation", "geodesic"):
            if m in r:
                x = r[m]
                if x["ok"]:
                    print(
                        f"  {r['scenario']:16} {m:10} {x['seconds']:7.3f} {x['domains']:4d} "
                        f"{x['path_length']:8.3f} {x['certified']}"
                    )
                else:
                    print(f"  {r['scenario']:16} {m:10} no plan: {x['error'][:80]}")
    if res["barn"]:
        print("BARN: world, load s, plan s, domains, certified")
        for r in res["barn"]:
            print(
                f"  {r['world']:4d} {r['load_seconds']:6.2f} {r['seconds']:6.3f} "
                f"{r.get('domains', '-')} {r.get('certified', r.get('error', '')[:60])}"
            )
    print(
        "crowded random worlds: obstacles, seeds fit, path exists, planned+certified, median s, max s"
    )
    for k, v in res["crowded"].items():
        print(
            f"  {k:>5} {v['fit']:3d}/{v['seeds']:<3d} {v['path_exists']:3d} "
            f"{v['planned_certified']:3d} {v['seconds_median']:7.3f} {v['seconds_max']:7.3f}"
        )
    for row in res["rows"]:
        print(f"{row['name']}: {row['value']:.4g} {row['unit']} (goal {row['goal']})")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json")
    ap.add_argument("--barn", type=int, default=30)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--counts", default=",".join(map(str, COUNTS)))
    ap.add_argument("--curve-seeds", type=int, default=None)
    ap.add_argument("--no-nav", action="store_true")
    ap.add_argument("--only-counts", action="store_true", help="the random worlds only")
    a = ap.parse_args()
    res = run(
        barn=0 if a.only_counts else a.barn,
        seeds=a.seeds,
        counts=tuple(int(c) for c in a.counts.split(",")),
        nav=not a.no_nav,
        spheres=not a.only_counts,
        curve_seeds=a.curve_seeds,
    )
    _print(res)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1, default=float)
