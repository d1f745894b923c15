"""Rare-event estimation of P(collision) of the sampled-data design and the plain Monte Carlo
study at scale (issue 24, items 2 and 3), at small sizes: the Girsanov weights have mean 1, the
weighted estimator agrees with plain Monte Carlo of the batch engine (the same chain), the
durable scale study resumes to the same tally, every new flag refuses bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from srhc_drake.cli.main import main
from srhc_drake.core.errors import InputError
from srhc_drake.engine.sampled import COLLISION, simulate_sampled
from srhc_drake.engine.sampled_rare import sample_sampled_risk
from srhc_drake.planning.domains import Domain
from srhc_drake.sampled import commands
from tests.scenes import SMALL_SCENE

# one goal domain beside an obstacle 0.25 beyond its outer sphere; σ = 0.5 I, 10 Hz, 1 s
CENTER = np.array([0.0, 0.0])
DOM = Domain(CENTER, 1.0, 0.15)
OBST = (np.array([[0.0, 2.15]]), np.array([0.9]))
S, U_MAX, RATE, T = 0.5, 3.0, 10.0, 1.0
X0 = np.array([0.0, 0.85])


def _law():
    M = commands.penalty_for_input_bound(DOM.eps, DOM.R, 2, s=S, u_max=U_MAX)
    return np.array([[*CENTER, DOM.eps, DOM.R, S * S, M, U_MAX, 1.5]])


def _rare(n, seed, **kw):
    return sample_sampled_risk(
        [DOM],
        X0,
        law=_law(),
        rate_hz=RATE,
        n_paths=n,
        s=S,
        seed=seed,
        t_max=T,
        obstacles=OBST,
        **kw,
    )


@pytest.fixture(scope="module")
def plain():
    """Plain Monte Carlo of the engine's design mode: P(collision) ≈ 3.5·10⁻³ (1e5 runs)."""
    N = 100_000
    r = simulate_sampled(
        [DOM],
        X0,
        rate_hz=RATE,
        n_paths=N,
        seed=3,
        law=_law(),
        shell=0.5,
        s=S,
        t_max=T,
        obstacles=OBST,
    )
    k = int(np.sum(r.termination == COLLISION))
    p = k / N
    assert k >= 100  # a frequency plain Monte Carlo resolves to 10 %
    return p, math.sqrt(p * (1 - p) / N)


def test_girsanov_weights_have_mean_one():
    """E_Q[W_τ] = 1 at the end τ ≤ K of the first branch (bounded stopping time), for a mild
    tilt (κ = ¼) and for the constant push a_min = ½: within 3 SE."""
    for kw in (dict(kappa=0.25), dict(kappa=0.0, a_min=0.5)):
        w = _rare(20_000, 5, **kw).w_first
        se = w.std(ddof=1) / math.sqrt(w.size)
        assert 0 < se < 0.02
        assert abs(w.mean() - 1.0) < 3 * se, (kw, w.mean(), se)


def test_no_tilt_gives_unit_weights_and_the_plain_probability(plain):
    """κ = a_min = 0: W ≡ 1, and the conditioned estimator (survival products instead of drawn
    crossings) agrees with plain Monte Carlo of the engine within 3 SE."""
    p, se_p = plain
    q = _rare(100_000, 7, kappa=0.0, a_min=0.0)
    assert np.all(q.w_first == 1.0)
    v = q.values
    se = v.std(ddof=1) / math.sqrt(v.size)
    assert abs(v.mean() - p) < 3 * math.hypot(se, se_p), (v.mean(), se, p, se_p)


def test_importance_sampling_agrees_with_plain_monte_carlo(plain):
    """The tilted estimator (κ = 1, the reversal; κ = ½, the cancellation) agrees with 1e5 plain
    runs within 3 SE. (At 10 Hz in this small scene the tilt is not much better than plain Monte
    Carlo per path: its variance is not asserted here; see the study figures on paper_fig2.)"""
    p, se_p = plain
    for kappa in (1.0, 0.5):
        v = _rare(20_000, 11, kappa=kappa).values
        se = v.std(ddof=1) / math.sqrt(v.size)
        assert abs(v.mean() - p) < 3 * math.hypot(se, se_p), (kappa, v.mean(), se, p, se_p)


def test_kernel_bad_input():
    with pytest.raises(InputError, match="kappa"):
        _rare(10, 0, kappa=-1.0)
    with pytest.raises(InputError, match="law"):
        sample_sampled_risk([DOM], X0, law=np.zeros((1, 3)), rate_hz=RATE, n_paths=10, s=S)
    with pytest.raises(InputError, match="seed"):
        _rare(10, -1)


# ------------------------------------------------------------------ CLI and the scale study
@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    p = tmp_path_factory.mktemp("rare") / "small.yaml"
    p.write_text(SMALL_SCENE)
    return str(p)


def test_risk_rate_method_is_certifies_and_writes_json(scene, tmp_path, capsys):
    out = tmp_path / "r.json"
    rc = main(
        [
            "risk",
            scene,
            "--rate",
            "50",
            "--u-max",
            "4",
            "--method",
            "is",
            "--runs",
            "400",
            "--target",
            "0.5",
            "--json",
            str(out),
        ]
    )
    doc = json.loads(out.read_text())
    assert rc == 0 and doc["upper"] <= 0.5 and doc["method"] == "is"
    assert doc["paths"] == 400 and doc["mc_paths_needed"] >= 1
    text = capsys.readouterr().out
    assert "upper limit" in text and "certified" in text


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--rate", "50"], "--rate"),  # --rate without --method
        (["--grow", "0.1"], "--grow"),  # --grow without --rate
        (["--confidence", "0.9"], "--confidence"),
        (["--rate", "50", "--method", "splitting"], "--method"),
        (["--rate", "50", "--method", "is", "--grow", "-1"], "--grow"),
        (["--rate", "50", "--method", "is", "--confidence", "1.5"], "--confidence"),
        (["--rate", "50", "--method", "is", "--target", "2"], "--target"),
        (["--rate", "50", "--method", "is", "--M", "3"], "--M"),
        (["--rate", "-5", "--method", "is"], "--rate"),
        (["--rate", "50", "--method", "is", "--runs", "100000000000"], "--runs"),  # too much work
        (["--rate", "50", "--method", "is", "--u-max", "x"], "--u-max"),
        (["--rate", "50", "--method", "is", "--out", "x"], "--out"),  # scale flags: mc only
        (["--rate", "50", "--method", "is", "--scheduler", "local"], "--scheduler"),
        (["--method", "mc", "--workers", "2"], "--workers"),  # ... and only with --rate
        (["--rate", "50", "--method", "mc", "--resume"], "--resume"),  # no --out
        (["--rate", "50", "--method", "mc", "--chunk", "0"], "--chunk"),
        (["--rate", "50", "--method", "mc", "--workers", "0"], "--workers"),
        (["--rate", "50", "--method", "mc", "--scheduler", "not an address"], "--scheduler"),
    ],
)
def test_risk_rate_bad_input(scene, capsys, argv, field):
    rc = main(["risk", scene, "--runs", "10", *argv])
    assert rc == 2
    assert field in capsys.readouterr().err


def test_scale_study_resumes_to_the_same_tally(scene, tmp_path):
    """A study stopped after its first chunk and resumed gives the counts of an uninterrupted
    one; a resume of another study is refused."""
    from srhc_drake.analysis.studies.sampled_scale import run_scale_study
    from srhc_drake.sampled.design import design_for_rate
    from srhc_drake.scenario import load_scenario

    sc = load_scenario(scene)
    d = design_for_rate(sc, 50, 4.0)
    full = run_scale_study(sc, d, runs=600, chunk=200, seed=2, batch=100)
    out = tmp_path / "s"
    part = run_scale_study(sc, d, runs=200, chunk=200, seed=2, out=out, batch=100)
    assert part["runs"] == 200
    # the same directory as a 600-run study: refused (runs differ) ...
    with pytest.raises(InputError, match="runs"):
        run_scale_study(sc, d, runs=600, chunk=200, seed=2, out=out, resume=True)
    # ... so fake the interruption: rewrite the manifest's runs and resume
    man = out / "manifest.json"
    ident = json.loads(man.read_text())
    ident["runs"] = 600
    man.write_text(json.dumps(ident))
    res = run_scale_study(sc, d, runs=600, chunk=300, seed=2, out=out, resume=True, batch=100)
    for key in ("runs", "collisions", "goal", "timeouts", "lost", "recovered"):
        assert res[key] == full[key], key
    assert res["arrival_time"]["mean"] == pytest.approx(full["arrival_time"]["mean"], rel=1e-12)
    with pytest.raises(InputError, match="seed"):
        run_scale_study(sc, d, runs=600, chunk=200, seed=3, out=out, resume=True)
    with pytest.raises(InputError, match="--out"):
        run_scale_study(sc, d, runs=600, chunk=200, seed=2, out=out)
    with pytest.raises(InputError, match="--chunk"):
        run_scale_study(sc, d, runs=600, chunk=0, seed=2)


def test_risk_rate_method_mc_streams_a_durable_study(scene, tmp_path, capsys):
    out = tmp_path / "study"
    argv = [
        "risk",
        scene,
        "--rate",
        "50",
        "--u-max",
        "4",
        "--method",
        "mc",
        "--runs",
        "300",
        "--chunk",
        "100",
        "--out",
        str(out),
        "--json",
        str(tmp_path / "r.json"),
    ]
    assert main(argv) == 0
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["runs"] == 300 and doc["chunks"] == 3
    assert len(list(out.glob("chunk-*.json"))) == 3
    assert main([*argv, "--resume"]) == 0  # nothing left to run: the same tally
    assert json.loads((tmp_path / "r.json").read_text())["collisions"] == doc["collisions"]
    assert main(argv) == 2  # an existing study without --resume
    assert "--out" in capsys.readouterr().err


def test_scale_study_survives_a_killed_worker(scene, tmp_path):
    """Two local Dask workers; after the first chunk one worker process is killed with SIGKILL.
    The scheduler re-runs its task: every run counted once, the counts equal to one process."""
    import os
    import signal

    pytest.importorskip("distributed")
    from srhc_drake.analysis.studies.executors import DaskExecutor
    from srhc_drake.analysis.studies.sampled_scale import run_scale_study
    from srhc_drake.sampled.design import design_for_rate
    from srhc_drake.scenario import load_scenario

    sc = load_scenario(scene)
    d = design_for_rate(sc, 50, 4.0)
    ref = run_scale_study(sc, d, runs=1200, chunk=100, seed=4, batch=50)
    killed = {}
    with DaskExecutor(workers=2) as ex:
        pids = ex.client.run(os.getpid)

        def progress(done, total):
            if not killed:
                addr, pid = sorted(pids.items())[0]
                os.kill(pid, signal.SIGKILL)
                killed.update(pid=pid)

        res = run_scale_study(
            sc,
            d,
            runs=1200,
            chunk=100,
            seed=4,
            batch=50,
            out=tmp_path / "s",
            client=ex.client,
            progress=progress,
        )
        after = ex.client.run(os.getpid)
    assert killed and killed["pid"] not in after.values()
    spans = sorted(tuple(map(int, p.stem.split("-")[1:])) for p in (tmp_path / "s").glob("chunk-*"))
    assert sum(c for _, c in spans) == 1200 and len(spans) == 12
    for key in ("runs", "collisions", "goal", "timeouts", "lost", "recovered", "outer_crossed"):
        assert res[key] == ref[key], key


def test_bootstrap_t_interval():
    """On normal data the bootstrap-t interval is the CLT one to within 10 % of its width; on
    right-skewed data (weighted indicators: log-normal weights on 5 % of the paths) its upper
    limit lies above the CLT one, the direction that repairs the CLT interval's undercoverage."""
    from srhc_drake.analysis.studies.rare_event import combine

    rng = np.random.default_rng(0)
    r = combine([rng.normal(1.0, 1.0, 2000)], (1.0,), ci="bootstrap-t")
    (lo, hi), (lc, hc) = r["interval"], r["interval_clt"]
    assert abs(lo - lc) < 0.1 * (hc - lc) and abs(hi - hc) < 0.1 * (hc - lc)
    v = np.where(rng.random(2000) < 0.05, rng.lognormal(0.0, 1.5, 2000), 0.0)
    r = combine([v[:700], v[700:]], (-1.0, 2.0), ci="bootstrap-t")
    assert r["upper_bootstrap_t"] > r["upper_clt"] and r["upper"] == r["upper_bootstrap_t"]
    with pytest.raises(InputError, match="ci"):
        combine([v], (1.0,), ci="wald")
