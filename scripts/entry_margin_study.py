"""How Drake's energy error depends on the entry's distance from the outer sphere.

The experiment behind ``planner.inclusion_margin`` (docs/sensing.md, "Drake and the batch
engine", cause 2). Distances ``d`` are in units of ``u = σ√h`` (h the hold of Drake's white
noise, ``simulation.noise_period``). For each ``d``:

* **one domain**: the goal domain ``{ε < ‖x‖ < R}`` (ε = 0.235, R = 1.203, the sizes of a sensed
  domain of ``sensing_wall_2d``), entered at ``x_0 = (R − d, 0, …)``. The exact law's mean
  control energy is ``I(x_0) = −log g(x_0)`` (Doob h-transform, docs/mathematics.md);
* **two domains**: A = ``{0.16 < ‖x‖ < 1}`` from ``x_0 = (−0.5, 0, …)``, then the goal domain B
  centred at ``(0.6, 0, …)`` with ε_B = 0.16 and ``R_B = 0.6 + ε_A + d``: the point of ``N_A``
  farthest from B's centre (where a path from ``x_0`` mostly arrives) is ``d`` from B's outer
  sphere. The exact mean of B's energy given its entry ``x_e`` is ``−log g_B(x_e)``;
* **inner** (``--kinds inner``, here ``f`` is ε/(σ√h)): the domain ``{ε < ‖x‖ < 1.203}`` from
  ``x_0 = (0.6, 0, …)``, far from the outer sphere: the late crossing of the ε-sphere alone.

Drake (``drake_runs`` runs, seeds 0, 1, …, noise restarted at the switch) and the batch engine
(``batch_paths`` paths, seed 0) each give the energy of the last domain minus its exact mean
given the entry, mean ± standard error; ``z`` is Drake's mean residual over its standard error,
``z_vs_batch`` the difference of the two simulators over the combined standard error.

The model fitted from them (docs/sensing.md, "Drake and the batch engine"): per domain, Drake's
energy minus ``−log g(x_entry)`` is about ``σ√h (β |∂I/∂ε| − c |∇I(x_entry)|)``, β = 0.5826 (the
ε-sphere crossed late, as a discretely monitored barrier) and c ≈ 0.37 (the outer sphere's
repulsion not resolved by the held noise); ``--plans SCENES`` sums it over the entries of batch
paths of the sensing scenes' replayed domains (``--margins``: inclusion margins to compare).

    python scripts/entry_margin_study.py --json results/entry_margin.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

EPS1, R1 = 0.235, 1.203
EPS_A, R_A, X0_A = 0.16, 1.0, -0.5
D_AB, EPS_B = 0.6, 0.16


def _scenario(n: int, start, goal, tol: float, h: float):
    from srhc_drake.scenario import scenario_from_yaml

    vec = lambda v: "[" + ", ".join(f"{float(a)!r}" for a in v) + "]"  # noqa: E731
    text = (
        f"name: entry_margin\nn: {n}\nworkspace: {{center: {vec([0.0] * n)}, radius: 5.0}}\n"
        f"obstacles: []\nstart: {vec(start)}\ngoal: {vec(goal)}\ngoal_tolerance: {tol!r}\n"
        f"simulation: {{noise_period: {h!r}, t_max: 50.0}}\n"
    )
    return scenario_from_yaml(text)


def _mean_se(v) -> tuple[float, float]:
    v = np.asarray(v, float)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size))


def case(n: int, kind: str, f: float, drake_runs: int, batch_paths: int, h: float) -> dict:
    from srhc_drake.analysis.studies.sensing import entry_cost
    from srhc_drake.core.geometry import Domain
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate
    from srhc_drake.engine.api import simulate_batch

    u = math.sqrt(h)  # σ = 1
    d = f * u
    e0 = np.zeros(n)
    e0[0] = 1.0
    if kind == "one":
        start = (R1 - d) * e0
        doms = [Domain(np.zeros(n), R1, EPS1)]
    elif kind == "inner":  # far from the outer sphere: the ε-sphere alone (f is ε / (σ√h))
        start = 0.6 * e0
        doms = [Domain(np.zeros(n), R1, d)]
    else:
        start = X0_A * e0
        doms = [
            Domain(np.zeros(n), R_A, EPS_A),
            Domain(D_AB * e0, D_AB + EPS_A + d, EPS_B),
        ]
    last = doms[-1]
    sc = _scenario(n, start, last.center, last.eps, h)
    res = simulate_batch(
        doms, start, n_paths=batch_paths, seed=0, variant="exact", s=1.0, t_max=50.0
    )
    ok = res.goal
    seg = np.sum(res.valid(), axis=1) - 1  # index of the last segment of each path
    rows = np.nonzero(ok)[0]
    xe = res.seg_x_entry[rows, seg[rows]]
    b_res = res.seg_energy[rows, seg[rows]] - entry_cost(last.center, last.eps, last.R, xe)
    nav = build_navigation_diagram(sc, controller="exact", plan=doms)
    resid, outer, dist = [], 0, []
    t0 = time.perf_counter()
    for seed in range(drake_runs):
        r = simulate(sc, seed, nav=nav)
        if r.termination != "goal":
            outer += r.termination == "outer"
            continue
        s = r.markov.segments[-1]
        resid.append(s.energy - float(entry_cost(last.center, last.eps, last.R, s.x_entry)))
        dist.append(last.R - float(np.linalg.norm(s.x_entry - last.center)))
    dm, ds = _mean_se(resid)
    bm, bs = _mean_se(b_res)
    return {
        "n": n,
        "kind": kind,
        "d_over_sigma_sqrt_h": f,
        "d": d,
        "exact_at_closest_entry": float(
            entry_cost(last.center, last.eps, last.R, last.center + (last.R - d) * e0)
        ),
        "entry_distance_median": float(np.median(dist)) if dist else float("nan"),
        "drake": {"runs": drake_runs, "arrived": len(resid), "outer": outer, "mean": dm, "se": ds},
        "batch": {"paths": batch_paths, "arrived": int(ok.sum()), "mean": bm, "se": bs},
        "z": dm / ds,
        **(
            {}
            if kind != "one"
            else {  # the model's constant: error = −c σ√h |∇I(x_0)|
                "grad_I_at_entry": (gi := float(grad_I(np.array([R1 - d]), EPS1, R1, n)[0])),
                "c_fit": -dm / (u * gi),
                "c_fit_se": ds / (u * gi),
            }
        ),
        "z_vs_batch": (dm - bm) / math.hypot(ds, bs),
        "drake_seconds": time.perf_counter() - t0,
    }


def grad_I(r, eps: float, R: float, n: int) -> np.ndarray:
    """``|∇I|`` at radius ``r`` of the domain ``(ε, R)``, ``I = −log g`` (radial: ``|g'(r)| / g(r)``,
    by a central difference of :func:`srhc_drake.analysis.studies.sensing.entry_cost` along the radius)."""
    from srhc_drake.analysis.studies.sensing import entry_cost

    r = np.asarray(r, float)
    dr = 1e-7 * R
    lo, hi = np.clip(r - dr, eps, R), np.clip(r + dr, eps, R)
    e = np.zeros((r.size, n))
    e[:, 0] = 1.0
    c = np.zeros(n)
    return np.abs(
        entry_cost(c, eps, R, e * hi[:, None]) - entry_cost(c, eps, R, e * lo[:, None])
    ) / (hi - lo)


BETA = 0.5826  # −ζ(1/2)/√(2π): a discretely monitored barrier is crossed as if shifted by β σ√h


def d_I_d_eps(eps: float, R: float, n: int) -> float:
    """``|∂I/∂ε|`` of the annulus ``(ε, R)``, the same at every start ``x`` (radial hitting
    probability g of docs/mathematics.md): ``1 / (ε log(R/ε))`` for n = 2,
    ``ε^(1−n) / ∫_ε^R r^(1−n) dr`` in general."""
    if n == 2:
        return 1.0 / (eps * math.log(R / eps))
    return eps ** (1 - n) / ((eps ** (2 - n) - R ** (2 - n)) / (n - 2))


def plan_prediction(name: str, c: float, paths: int, margins) -> list[dict]:
    """The model ``energy error ≈ −c σ√h Σ_i E|∇I_i(x_entry,i)|`` (the single-domain fit,
    ``c`` per entry) for a sensing scene, from the entries of ``paths`` batch paths (seed 0) over
    its replayed domains, for each inclusion margin in ``margins`` (None: the scene's own)."""
    from srhc_drake.engine.api import simulate_batch
    from srhc_drake.planning.sensing import plan_with_sensing
    from srhc_drake.scenario import load_scenario

    out = []
    for m in margins:
        sc = load_scenario(name)
        if m is not None:
            sc.planner.inclusion_margin = float(m)
        sp = plan_with_sensing(sc)
        u = sc.isotropic_scale() * math.sqrt(float(sc.simulation.noise_period))
        res = simulate_batch(
            sp.domains,
            sc.start_array,
            n_paths=paths,
            seed=0,
            variant="exact",
            s=sc.isotropic_scale(),
            t_max=float(sc.simulation.t_max),
        )
        valid, tot, inner = res.valid(), np.zeros(res.n_paths), np.zeros(res.n_paths)
        for s in range(res.seg_domain.shape[1]):
            rows = np.nonzero(valid[:, s])[0]
            for d in np.unique(res.seg_domain[rows, s]):
                sel = rows[res.seg_domain[rows, s] == d]
                r = np.linalg.norm(res.seg_x_entry[sel, s] - res.centers[d], axis=1)
                tot[sel] += grad_I(r, res.eps[d], res.R[d], sc.n)
                inner[sel] += d_I_d_eps(res.eps[d], res.R[d], sc.n)
        g = res.goal
        out.append(
            {
                "scene": name,
                "inclusion_margin": float(sc.planner.inclusion_margin),
                "domains": len(sp.domains),
                "generations": len(sp.generations),
                "arrival_time": float(res.arrival_time[g].mean()),
                "energy": float(res.energy[g].mean()),
                "predicted_outer": float(-c * u * tot[g].mean()),
                "predicted_inner": float(BETA * u * inner[g].mean()),
                "predicted_drake_energy_error": float(u * (BETA * inner[g] - c * tot[g]).mean()),
            }
        )
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dims", default="2")
    p.add_argument("--kinds", default="one,two")
    p.add_argument("--f", default="0.4,1,2,3,4,6", help="d / (σ√h) values")
    p.add_argument("--drake-runs", type=int, default=1000)
    p.add_argument("--batch-paths", type=int, default=100_000)
    p.add_argument("--h", type=float, default=1e-3)
    p.add_argument("--json", default=None)
    p.add_argument("--plans", default="", help="sensing scenes: the model's prediction instead")
    p.add_argument("--margins", default="", help="inclusion margins for --plans (default: own)")
    p.add_argument("--c", type=float, default=0.37, help="the fitted constant of the model")
    a = p.parse_args(argv)
    if a.plans:
        margins = [float(v) for v in a.margins.split(",")] if a.margins else [None]
        rows = [r for name in a.plans.split(",") for r in plan_prediction(name, a.c, 4000, margins)]
        for r in rows:
            print(r, flush=True)
        if a.json:
            with open(a.json, "w") as fh:
                json.dump({"c": a.c, "paths": 4000, "seed": 0, "rows": rows}, fh, indent=1)
        return 0
    rows = []
    for n in (int(v) for v in a.dims.split(",")):
        for kind in a.kinds.split(","):
            for f in (float(v) for v in a.f.split(",")):
                r = case(n, kind, f, a.drake_runs, a.batch_paths, a.h)
                rows.append(r)
                print(
                    f"n={n} {kind} d={f:g}σ√h I={r['exact_at_closest_entry']:.3f}  Drake "
                    f"{r['drake']['mean']:+.3f} ± {r['drake']['se']:.3f} (z {r['z']:+.1f}, "
                    f"{r['drake']['arrived']}/{r['drake']['runs']})  batch {r['batch']['mean']:+.4f}"
                    f" ± {r['batch']['se']:.4f}  z_vs_batch {r['z_vs_batch']:+.1f}  "
                    f"[{r['drake_seconds']:.0f} s]",
                    flush=True,
                )
                if a.json:
                    out = {"h": a.h, "sigma": 1.0, "rows": rows, "argv": sys.argv[1:]}
                    with open(a.json, "w") as fh:
                        json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
