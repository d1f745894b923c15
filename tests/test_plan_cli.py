"""``srhc plan``: every shipped scenario plans, and an independent check of the JSON.

The check below recomputes each condition from the JSON document alone, with its own formula for
``V = φ`` and plain dense sampling; it does not call the planner's functions.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from srhc_drake.cli.main import main

SHIPPED = ["paper_fig2", "cluttered_2d", "wind_2d", "sphere_world_3d"]


def _phi(doc, x):
    """φ = γ / (γ^k + c β)^(1/k) (log-sum-exp), straight from the JSON fields."""
    x = np.atleast_2d(x)
    goal = np.asarray(doc["goal"])
    k = doc["k"]
    c = doc["beta_scale"]
    gam = np.sum((x - goal) ** 2, axis=1)
    wc = np.asarray(doc["workspace"]["center"])
    logb = np.log(doc["workspace"]["radius"] ** 2 - np.sum((x - wc) ** 2, axis=1)) + np.log(c)
    for o in doc["obstacles"]:
        logb = logb + np.log(np.sum((x - np.asarray(o["center"])) ** 2, axis=1) - o["radius"] ** 2)
    with np.errstate(divide="ignore"):
        lg = np.log(gam)
    return np.exp(lg - np.logaddexp(k * lg, logb) / k)


def _sphere(center, r, n, m):
    if n == 2:
        t = np.linspace(0, 2 * np.pi, m, endpoint=False)
        u = np.stack([np.cos(t), np.sin(t)], axis=1)
    else:
        u = np.random.default_rng(0).standard_normal((m, n))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
    return np.asarray(center) + r * u


def _free_distance(doc, x):
    """Distance from the points x to the obstacles / workspace boundary (positive = free)."""
    wc = np.asarray(doc["workspace"]["center"])
    d = doc["workspace"]["radius"] - np.linalg.norm(x - wc, axis=1)
    for o in doc["obstacles"]:
        d = np.minimum(d, np.linalg.norm(x - np.asarray(o["center"]), axis=1) - o["radius"])
    return d


def independent_check(doc) -> dict:
    """Smallest margin of each condition recomputed from the JSON with dense sampling."""
    n = doc["n"]
    W = np.asarray(doc["waypoints"])
    doms = doc["domains"]
    goal = np.asarray(doc["goal"])
    m = 1440 if n == 2 else 3000
    out = {c: np.inf for c in ("(5)", "(14)", "(15)", "(16)", "(19)", "segments")}
    prev_c, prev_e = W[0], 0.0
    rng = np.random.default_rng(1)
    for i, d in enumerate(doms):
        c, R, e = np.asarray(d["center"]), d["R"], d["eps"]
        assert np.allclose(c, W[i + 1])
        # (14): points filling the open ball B(c, R) are free
        u = rng.standard_normal((4000, n))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        ball = c + (R * rng.uniform(0, 1, (4000, 1)) ** (1 / n)) * u
        shell = _sphere(c, R * (1 - 1e-12), n, m)
        m14 = min(_free_distance(doc, ball).min(), _free_distance(doc, shell).min())
        out["(14)"] = min(out["(14)"], m14)
        # (15)/(16): the previous ε-sphere (or the start) lies strictly inside the annulus
        Np = _sphere(prev_c, prev_e, n, m) if prev_e > 0 else prev_c[None, :]
        r = np.linalg.norm(Np - c, axis=1)
        m15 = min(R - r.max(), r.min() - e)
        out["(15)"] = min(out["(15)"], m15)
        out["(16)"] = min(out["(16)"], m15)
        # (5): annulus obstacle-free (as (14)), N_{i−1} ⊂ D_i, N_{i−1} ∩ N_i = ∅
        Ni = _sphere(c, e, n, m)
        gap = np.min(np.linalg.norm(Np[:, None, :] - Ni[None, :: m // 120, :], axis=2))
        out["(5)"] = min(out["(5)"], m14, m15, gap)
        # (19): max_{N_i} V − min_{N_{i−1}} V ≤ −γ(‖x_{i−1} − goal‖)
        lhs = _phi(doc, Ni).max() - _phi(doc, Np).min()
        out["(19)"] = min(out["(19)"], -(lhs + doc["gamma_slope"] * np.linalg.norm(prev_c - goal)))
        # the straight segment between consecutive waypoints is collision-free
        t = np.linspace(0, 1, 400)[:, None]
        out["segments"] = min(out["segments"], _free_distance(doc, prev_c + t * (c - prev_c)).min())
        prev_c, prev_e = c, e
    return out


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    d = tmp_path_factory.mktemp("plans")
    out = {}
    for name in SHIPPED:
        path = d / f"{name}.json"
        rc = main(["plan", name, "--json", str(path)])
        assert rc == 0
        out[name] = json.loads(path.read_text())
    return out


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenario_plans_and_independent_check_holds(plans, name):
    doc = plans[name]
    for key in ("waypoints", "domains", "goal", "obstacles", "k", "conditions", "plan_seconds"):
        assert key in doc
    assert doc["replan_seconds_median"] > 0 and doc["plan_seconds"] > 0
    assert np.allclose(doc["waypoints"][0], doc["start"])
    last = doc["domains"][-1]
    assert np.allclose(last["center"], doc["goal"]) and last["eps"] == doc["goal_tolerance"]
    for cond in ("(5)", "(14)", "(15)", "(16)", "(19)"):
        assert doc["conditions"][cond]["holds"], (cond, doc["conditions"][cond])
    margins = independent_check(doc)
    for cond in ("(14)", "(15)", "(19)", "segments"):
        assert margins[cond] >= 0, (cond, margins[cond])
    for cond in ("(5)", "(16)"):
        assert margins[cond] > 0, (cond, margins[cond])
    # the planner's reported margins are conservative with respect to dense sampling
    assert doc["conditions"]["(19)"]["margin"] <= margins["(19)"] + 1e-9
    spacing = np.linalg.norm(np.diff(np.asarray(doc["waypoints"]), axis=0), axis=1)
    assert spacing.max() <= 1.0 + 1e-9  # planner.spacing ≤ 1 in every shipped scenario


def test_independent_check_detects_a_bad_plan(plans):
    """The checker is not vacuous: corrupt a radius and an ε and it reports the violations."""
    doc = json.loads(json.dumps(plans["paper_fig2"]))
    obst = np.asarray(doc["obstacles"][0]["center"])
    d0 = doc["domains"][0]
    d0["R"] = float(np.linalg.norm(np.asarray(d0["center"]) - obst))  # reaches into an obstacle
    doc["domains"][2]["eps"] = 0.9 * np.linalg.norm(
        np.asarray(doc["domains"][2]["center"]) - np.asarray(doc["domains"][1]["center"])
    )
    m = independent_check(doc)
    assert m["(14)"] < 0 and m["(15)"] < 0 and m["(19)"] < 0


def test_png_and_output(tmp_path, capsys):
    png = tmp_path / "fig.png"
    rc = main(["plan", "paper_fig2", "--png", str(png), "--seed", "3"])
    assert rc == 0
    assert png.stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "(19)" in text and "holds" in text and "replan median" in text


def test_bad_scenario_exits_2(capsys):
    assert main(["plan", "no_such_scenario"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scenario" in err
