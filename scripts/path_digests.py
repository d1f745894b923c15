"""Digests of the plans and paths of the shipped scenarios, to check a refactor changes nothing.

Bit-for-bit reproducibility is a property of one machine (DEVELOPING.md, "Hosts"): run this before
and after a change on the same host and compare the two outputs, e.g.

    python scripts/path_digests.py > before.json   # on the old code
    python scripts/path_digests.py --compare before.json

For ``paper_fig2`` and ``sphere_world_3d`` with the ``exact``, ``paper`` and ``bounded`` laws it
hashes (SHA-256 of the raw bytes) the receding-horizon plan (centres, radii, k), every array of a
seeded :func:`srhc_drake.engine.api.simulate_scenario` batch with both kernels, and one seeded run of
the Drake diagram (states, controls and Markov string).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys

import numpy as np

SCENARIOS = ("paper_fig2", "sphere_world_3d")
VARIANTS = ("exact", "paper", "bounded")


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(np.asarray(a))
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:24]


def _batch(res) -> dict:
    return {
        k: _digest(getattr(res, k))
        for k in sorted(res.__dataclass_fields__)
        if isinstance(getattr(res, k), np.ndarray)
    }


def digests(n_paths: int = 64, drake: bool = True) -> dict:
    from srhc_drake.engine.api import simulate_scenario
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

    out = {}
    for name in SCENARIOS:
        sc = load_scenario(name)
        plan = plan_scenario(sc, seed=0)
        doms = plan.domains
        out[f"{name}/plan"] = _digest(
            [d.center for d in doms], [d.R for d in doms], [d.eps for d in doms], [plan.k]
        )
        for v in VARIANTS:
            for kern in ("auto", "general"):
                res = simulate_scenario(
                    sc,
                    plan,
                    n_paths=n_paths if kern == "auto" else 16,
                    seed=7,
                    variant=v,
                    kernel=kern,
                )
                out[f"{name}/{v}/engine-{kern}"] = _batch(res)
            if drake:
                from srhc_drake.diagrams.builder import simulate

                r = simulate(sc, 3, controller=v, t_max=min(sc.simulation.t_max, 20.0))
                ms = r.markov
                out[f"{name}/{v}/drake"] = (
                    _digest(
                        r.t,
                        r.x,
                        r.u,
                        [s.t_exit for s in ms.segments],
                        [s.x_exit for s in ms.segments],
                        [s.energy for s in ms.segments],
                        [s.r_max for s in ms.segments],
                    )
                    + f" {r.termination}"
                )
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--compare", help="a JSON file written by an earlier run")
    p.add_argument("--paths", type=int, default=64)
    p.add_argument("--no-drake", action="store_true")
    args = p.parse_args(argv)
    d = digests(args.paths, drake=not args.no_drake)
    if not args.compare:
        json.dump(d, sys.stdout, indent=1, sort_keys=True)
        print()
        return 0
    with open(args.compare) as f:
        old = json.load(f)
    bad = [k for k in sorted(set(old) | set(d)) if old.get(k) != d.get(k)]
    for k in bad:
        print(f"DIFFERS {k}: {old.get(k)} -> {d.get(k)}")
    print(f"{len(d) - len(bad)} of {len(d)} digests identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
