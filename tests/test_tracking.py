"""Tests of the deterministic tracking baseline (issue 6) and of its linear-Gaussian simulator.

Theory used here is independent of the module: the reflection principle for the first passage of
Brownian motion across a line, the AR(1) variance of a sampled proportional loop, the engine's
own normal stream (``srhc_drake.core.rng.normal_stream``) and hand-computed polylines.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.stats import norm

from srhc_drake.analysis.baselines.tracking import (
    simulate_linear,
    simulate_tracking,
    time_parameterize,
    tracking_summary,
)
from srhc_drake.core.errors import InputError

RUNS = 400


def _model(nx=2, h=0.1, q=1.0):
    """x_{j+1} = x_j + h u_j + w_j, w_j ~ N(0, q h I): the point robot with σ = sqrt(q) I."""
    I = np.eye(nx)
    return SimpleNamespace(A=I, B=h * I, c=np.zeros(nx), Q=q * h * I, C=I, dt=h)


@pytest.fixture(scope="module")
def fig2():
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    return sc, plan_scenario(sc, seed=sc.seed)


def test_time_parameterization_by_hand():
    ref = time_parameterize([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]], speed=2.0)
    assert ref.duration == pytest.approx(3.5) and ref.length == pytest.approx(7.0)
    x, v = ref.at([0.0, 1.0, 1.5, 2.5, 3.5, 10.0])
    assert np.allclose(x, [[0, 0], [2, 0], [3, 0], [3, 2], [3, 4], [3, 4]])
    assert np.allclose(v[:2], [[2, 0], [2, 0]]) and np.allclose(v[3], [0, 2])
    assert np.allclose(v[4:], 0.0)
    with pytest.raises(InputError):
        time_parameterize([[0.0, 0.0], [1.0, 0.0]], speed=0.0)


def test_run_i_uses_path_i_of_the_engine_stream():
    from srhc_drake.core.rng import normal_stream

    m = _model(h=1.0)  # one step from 0 with no checks: x_end = L ξ = ξ
    res = simulate_linear(
        m, np.zeros(2), np.zeros((1, 2)), n_runs=5, n_steps=1, seed=11, first_path=3
    )
    for i in range(5):
        assert np.array_equal(res.x_end[i], normal_stream(np.uint64(11), np.uint64(3 + i), 2))


def test_sampled_proportional_loop_variance():
    """e_{j+1} = (1 − K h) e_j + w_j: Var e_n = q h (1 − ρ^{2n}) / (1 − ρ²), ρ = 1 − K h."""
    h, K, q, n_steps, n = 0.05, 2.0, 0.5, 40, 4000
    res = simulate_linear(
        _model(h=h, q=q),
        np.zeros(2),
        np.zeros((1, 2)),
        n_runs=n,
        n_steps=n_steps,
        seed=2,
        feedback=K * np.eye(2),
    )
    rho = 1 - K * h
    var = q * h * (1 - rho ** (2 * n_steps)) / (1 - rho**2)
    se_var = var * math.sqrt(2 / (n - 1))
    assert np.all(np.abs(res.x_end.var(axis=0, ddof=1) - var) <= 4 * se_var)
    assert np.all(np.abs(res.x_end.mean(axis=0)) <= 4 * math.sqrt(var / n))


def test_bridge_crossing_matches_reflection_principle():
    """Brownian motion from distance y0 of a (nearly flat) obstacle: P(hit by T) = 2Φ(−y0/√T).

    Ten coarse steps only: the end points alone would miss most crossings, the bridge does not.
    """
    y0, T, Rb, n = 0.5, 1.0, 1e4, 4000
    m = _model(h=T / 10)
    res = simulate_linear(
        m,
        np.zeros(2),
        np.zeros((1, 2)),
        n_runs=n,
        n_steps=10,
        seed=5,
        obstacles=([[y0 + Rb, 0.0]], [Rb]),
        stop_on_collision=False,
    )
    p = 2 * norm.cdf(-y0 / math.sqrt(T))
    p_hat = res.obstacle_hit[:, 0].mean()
    assert abs(p_hat - p) <= 4 * math.sqrt(p * (1 - p) / n), (p_hat, p)
    # and a time-limit-only run of the same stream without the obstacle never collides
    free = simulate_linear(m, np.zeros(2), np.zeros((1, 2)), n_runs=200, n_steps=10, seed=5)
    assert not free.collided.any()


def test_chord_check_deterministic():
    """Noise-free straight runs: through a disk in one big step collides; passing it does not."""
    m = _model(h=1.0, q=0.0)
    hit = simulate_linear(
        m, np.zeros(2), [[4.0, 0.0]], n_runs=1, n_steps=1, obstacles=([[2.0, 0.1]], [0.2])
    )
    assert hit.collided[0] and hit.termination[0] == 1
    assert 0.0 < hit.t_collision[0] < 1.0
    miss = simulate_linear(
        m, np.zeros(2), [[4.0, 0.0]], n_runs=1, n_steps=1, obstacles=([[2.0, 0.25]], [0.2])
    )
    assert not miss.collided[0] and miss.min_clearance[0] > 0


def test_zero_noise_follows_the_reference(fig2):
    sc, plan = fig2
    res = simulate_tracking(sc, plan, runs=2, seed=0, noise_scale=0.0)
    s = tracking_summary(res)
    assert s["collisions"] == 0 and s["arrivals"] == 2
    ref = res.reference
    # independent: the first arc length at which the dense reference enters the goal ball
    P = ref.points
    seg = np.diff(P, axis=0)
    ts = np.linspace(0.0, 1.0, 201)
    dense = (P[:-1, None, :] + ts[None, :, None] * seg[:, None, :]).reshape(-1, 2)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(seg, axis=1))])
    arcs = (arc[:-1, None] + ts[None, :] * np.diff(arc)[:, None]).ravel()
    inside = np.linalg.norm(dense - sc.goal_array, axis=1) <= sc.goal_tolerance
    t_enter = arcs[np.argmax(inside)] / ref.speed
    assert np.allclose(res.sim.t_goal, t_enter, atol=0.01)
    # the closed loop stays on the reference: clearance as the reference's own
    assert np.allclose(res.sim.min_clearance, sc.clearance(dense).min(), atol=0.01)


def test_tracking_collides_where_the_exit_time_controller_does_not(fig2):
    """paper_fig2, the same run count: tracking's collision rate is > 0 with its exact CI, the
    exit-time controller's is 0 (and its clearance bound certifies every run)."""
    from srhc_drake.analysis.studies.montecarlo import run_study

    sc, plan = fig2
    tr = tracking_summary(simulate_tracking(sc, plan, runs=RUNS, seed=0))
    assert tr["runs"] == RUNS and tr["collisions"] > 0
    lo, hi = tr["collision_ci"]
    assert 0.0 < lo <= tr["collision_rate"] <= hi
    assert tr["arrivals"] + tr["collisions"] + tr["timeouts"] == RUNS
    assert tr["arrival_time"]["n"] == tr["arrivals"] and tr["arrival_time"]["se"] > 0
    et = run_study(sc, plan, "exact", runs=RUNS, seed=0, verdicts=False, fan=0)
    assert et.collisions == 0 and et.clearance_bound > 0


def test_reproducible_from_seed_and_run_index(fig2):
    sc, plan = fig2
    full = simulate_tracking(sc, plan, runs=30, seed=4).sim
    a = simulate_tracking(sc, plan, runs=12, seed=4).sim
    b = simulate_tracking(sc, plan, runs=18, seed=4, first_path=12).sim
    for name in ("termination", "t_end", "t_goal", "energy", "min_clearance", "x_end"):
        joined = np.concatenate([getattr(a, name), getattr(b, name)])
        assert np.array_equal(getattr(full, name), joined, equal_nan=True), name
    other = simulate_tracking(sc, plan, runs=30, seed=5).sim
    assert not np.array_equal(full.x_end, other.x_end)


def test_bad_input(fig2):
    sc, plan = fig2
    with pytest.raises(InputError):
        simulate_tracking(sc, plan, runs=0)
    with pytest.raises(InputError):
        simulate_tracking(sc, plan, runs=2, gain=-1.0)
    with pytest.raises(InputError):
        simulate_tracking(sc, plan, runs=2, dt=0.0)


def test_srhc_baselines_cli(tmp_path, capsys):
    from srhc_drake.cli.main import main

    path = tmp_path / "baselines.json"
    assert (
        main(["baselines", "paper_fig2", "--runs", "40", "--seed", "3", "--json", str(path)]) == 0
    )
    doc = json.loads(path.read_text())
    assert doc["runs"] == 40 and doc["seed"] == 3
    names = [r["controller"] for r in doc["rows"]]
    assert len(names) == 3 and names[0].startswith("exit-time") and "tracking" in names[1]
    assert names[2].startswith("MILP")
    for r in doc["rows"]:
        assert r["runs"] == 40 and 0 <= r["collisions"] <= 40
        lo, hi = r["collision_ci"]
        assert lo <= r["collision_rate"] <= hi
    out = capsys.readouterr().out
    assert "P tracking" in out and "95% CI" in out
    assert main(["baselines", "paper_fig2", "--runs", "0"]) == 2


def test_comparison_table_explains_its_columns_and_says_n_a():
    """The baselines table has a legend line per column group, and a missing value (the MILP's
    energy) is "n/a", never "—±—"."""
    import math

    from srhc_drake.analysis.baselines.tracking import COLUMNS_LEGEND, format_comparison

    row = {
        "controller": "MILP [6] open loop (8 wp, T = 0.5 s)",
        "runs": 10,
        "collisions": 1,
        "collision_rate": 0.1,
        "collision_ci": (0.0025, 0.445),
        "arrival_rate": 0.3,
        "arrival_mean": 0.37,
        "arrival_se": 0.004,
        "arrival_q05": 0.34,
        "arrival_q50": 0.36,
        "arrival_q95": 0.44,
        "energy_mean": math.nan,
        "energy_se": math.nan,
    }
    text = format_comparison({"scenario": "s", "runs": 10, "seed": 0, "rows": [row]})
    assert "—" not in text and "n/a" in text
    for line in COLUMNS_LEGEND:
        assert line in text
    for column in ("coll", "arrived", "arrival", "energy"):
        assert any(line.startswith(column) or f", {column}" in line for line in COLUMNS_LEGEND)
