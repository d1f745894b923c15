"""Numerical robustness (issue 7): no NaN or infinity reaches a report.

* The control law at the edges of its domain: r → R⁻ (the last float below R), r → ε, r = ε,
  exactly at the waypoint centre (u = 0 there by definition), for σ = 0.01 … 10 and every
  closed-form variant, in 2-D and 3-D.
* The batch engine at extreme noise levels and long horizons (σ = 0.01 needs t ~ 1/σ²).
* A property-based test (hypothesis, derandomized): random valid sphere worlds in 2-D and 3-D with
  up to 12 obstacles and σ log-uniform in [0.01, 10] (time limit and largest step scaled by 1/σ²,
  the time scale of the closed loop) are planned; the planner either raises its documented
  PlanningError or returns a plan whose conditions (5), (14)-(16), (19) all hold
  (srhc_drake.analysis.checks.conditions.analyze_plan); the batch engine's study of that plan has no collision, no
  outer exit and no NaN or infinity in any field of its report.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srhc_drake.analysis.checks.conditions import analyze_plan
from srhc_drake.analysis.studies import montecarlo as mc
from srhc_drake.core.errors import PlanningError
from srhc_drake.engine.api import make_domain, simulate_batch
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.scenario import scenario_from_yaml

LAWS = [("exact", None), ("paper", None), ("bounded", 1e-3), ("bounded", 5.0), ("bounded", 1e3)]


@pytest.mark.parametrize("n", [2, 3])
def test_control_law_finite_at_the_edges(n):
    c, eps, R = np.full(n, 0.3), 0.1, 1.0
    radii = [
        eps,
        np.nextafter(eps, 1.0),
        eps * (1 + 1e-9),
        0.5,
        R * (1 - 1e-12),
        np.nextafter(R, 0),
    ]
    X = np.tile(c, (len(radii), 1))
    X[:, 0] += radii
    for variant, M in LAWS:
        for s in (0.01, 1.0, 10.0):
            u = ep.control(X, c, eps, R, s=s, variant=variant, M=M)
            assert np.all(np.isfinite(u)), (variant, M, s, u)
            # the law points inward (towards the centre) everywhere in the annulus
            assert np.all(u[:, 0] < 0), (variant, M, s, u)
            at_centre = ep.control(c[None], c, eps, R, s=s, variant=variant, M=M, inner=True)
            assert np.array_equal(at_centre, np.zeros((1, n)))
            g = ep.hitting_probability(X, c, eps, R, variant=variant, M=M)
            assert np.all(np.isfinite(g)) and np.all((g > 0) & (g <= 1 + 1e-12))


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("s", [0.01, 10.0])
def test_engine_extreme_noise_long_horizon(n, s):
    e = np.eye(n)[0]
    doms = [make_domain(x * e, 1.0, 0.1) for x in (-2.25, -1.5, -0.75)]
    doms.append(make_domain(np.zeros(n), 1.0, 0.2))
    for variant, M in (("exact", None), ("paper", None), ("bounded", 50.0)):
        res = simulate_batch(
            doms,
            -3.0 * e,
            n_paths=100,
            seed=7,
            variant=variant,
            M=M,
            s=s,
            t_max=200.0 / s**2,
            dt_max=1e-2 / s**2,
        )
        v = res.valid()
        assert np.all(res.goal), (variant, np.bincount(res.termination))
        for name in ("seg_t_entry", "seg_t_exit", "seg_energy", "seg_r_max", "seg_martingale"):
            assert np.all(np.isfinite(getattr(res, name)[v])), name
        assert np.all(np.isfinite(res.seg_x_exit[v])) and np.all(np.isfinite(res.t_end))
        assert np.all(res.seg_r_max[v] < np.array([d.R for d in doms])[res.seg_domain[v]])


def _world(seed: int, n: int, k: int, log_s: float) -> str:
    """A valid sphere world: workspace B(0, W), start and goal on opposite sides, up to k
    disjoint obstacles (gap ≥ 0.3) inside the workspace and away from start and goal."""
    rng = np.random.default_rng(seed)
    W = float(rng.uniform(5.0, 10.0))
    d = rng.normal(size=n)
    d /= np.linalg.norm(d)
    start, goal = -0.6 * W * d, 0.6 * W * d
    obs: list[tuple[np.ndarray, float]] = []
    for _ in range(40 * k):
        if len(obs) == k:
            break
        r = float(rng.uniform(0.2, 1.0))
        c = rng.uniform(-W, W, size=n)
        if np.linalg.norm(c) + r > W - 0.5:
            continue
        if min(np.linalg.norm(c - start), np.linalg.norm(c - goal)) < r + 0.6:
            continue
        if any(np.linalg.norm(c - c2) < r + r2 + 0.3 for c2, r2 in obs):
            continue
        obs.append((c, r))
    s = 10.0**log_s

    def v(x):
        return "[" + ", ".join(f"{float(t):.6f}" for t in x) + "]"

    lines = [
        f"name: random_{n}d_{seed}",
        f"n: {n}",
        f"workspace: {{center: {v(np.zeros(n))}, radius: {W:.6f}}}",
        "obstacles:" if obs else "obstacles: []",
        *[f"  - {{center: {v(c)}, radius: {r:.6f}}}" for c, r in obs],
        f"start: {v(start)}",
        f"goal: {v(goal)}",
        "goal_tolerance: 0.2",
        f"diffusion: {{kind: scalar, scale: {s:.6g}}}",
        f"simulation: {{t_max: {400.0 / s**2:.6g}, dt_max: {1e-2 / s**2:.6g}}}",
        f"seed: {seed % 1000}",
    ]
    return "\n".join(lines) + "\n"


def _non_finite(doc, path=""):
    """Paths of the report fields that are NaN / infinite (JSON null, "inf", "-inf")."""
    if isinstance(doc, dict):
        for k, x in doc.items():
            yield from _non_finite(x, f"{path}.{k}")
    elif isinstance(doc, list):
        for i, x in enumerate(doc):
            yield from _non_finite(x, f"{path}[{i}]")
    elif (
        doc is None or doc in ("inf", "-inf") or (isinstance(doc, float) and not math.isfinite(doc))
    ):
        yield path


#: fields that are None by design for the exact law (no penalty, no bounded section)
NOT_APPLICABLE = {".M", ".bounded"}


@settings(
    max_examples=6,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    database=None,
)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.sampled_from([2, 3]),
    k=st.integers(0, 12),
    log_s=st.floats(-2.0, 1.0),
)
def test_random_sphere_worlds(seed, n, k, log_s):
    sc = scenario_from_yaml(_world(seed, n, k, log_s))
    try:
        plan = plan_scenario(sc)
    except PlanningError as exc:  # the documented answer for a world without a valid plan
        assert str(exc)
        return
    report = analyze_plan(sc, plan)
    assert report.holds, report.table()
    study = mc.run_study(sc, plan, "exact", runs=200, seed=seed % 97, verdicts=False)
    assert study.collisions == 0 and study.min_clearance > 0
    assert study.outer_exits == 0
    bad = set(_non_finite(study.to_dict())) - NOT_APPLICABLE
    assert not bad, sorted(bad)


@pytest.mark.parametrize(
    ("n", "M"),
    [
        (2, 10.0),
        (2, 20.0),
        (2, 200.0),
        (3, 10.0),
        (3, 20.0),
        (3, 200.0),
    ],
)
def test_bounded_outer_exits_at_large_M(n, M):
    """The bounded law's outer exits against the exact expectation Σ p_out(x_entry) (a Poisson-
    binomial count): two-sided Poisson tail ≥ 10⁻³. Large M makes u_M repel like the exact law
    next to the outer sphere; a step floor that ignores it produced outer exits at a rate of
    ~0.5 % whatever M (the engine's d* floor)."""
    from scipy.stats import poisson

    e = np.eye(n)[0]
    doms = [make_domain(x * e, 1.0, 0.1) for x in (-2.25, -1.5, -0.75)]
    doms.append(make_domain(np.zeros(n), 1.0, 0.2))
    res = simulate_batch(doms, -3.0 * e, n_paths=2000, seed=3, variant="bounded", M=M, s=1.0)
    v = res.valid()
    outer = int(np.sum(res.seg_exit[v] == 1))
    lam = 0.0
    for i, d in enumerate(doms):
        x = res.seg_x_entry[v][res.seg_domain[v] == i]
        lam += float(np.sum(ep.bounded_outer_exit_probability(x, d.center, d.eps, d.R, M)))
    tail = min(poisson.sf(outer - 1, lam), poisson.cdf(outer, lam))
    assert tail >= 1e-3, (outer, lam)
