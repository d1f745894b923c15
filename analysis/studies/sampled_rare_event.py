"""Rare-event certification of P(collision) of the sampled-data design (issue 24, item 2).

``method="is"``: the conditioned, branch-per-domain importance-sampling estimator of
:mod:`srhc_drake.engine.sampled_rare` (tilt κ, a_min; Girsanov weights of the held-command Gaussian
period). ``method="mc"``: plain Monte Carlo of the batch engine's design mode
(:func:`srhc_drake.engine.sampled.simulate_design`), whose collision frequency estimates the same
probability of the same chain. Multilevel splitting is not offered for the sampled design: on one
annulus it was measured at a relative error per path of 14–31 against 1.5–2.0 for importance
sampling (:mod:`srhc_drake.analysis.studies.rare_event`), and a split of a sampled run would have to
clone the whole controller state (active domain, period, random stream).

Confidence limits
-----------------
``is``: the per-path values V_i are i.i.d. with mean p; the one-sided upper limit at confidence c is
the CLT limit p̂ + z_c SE, SE = sd(V)/√N (normal approximation: the weights are unbounded, so no
distribution-free limit applies). Beside it the diagnostics that say whether the CLT can be
trusted: the share of the largest value in the sum (``max_share``; near 1/N for a well-behaved
sample, a large share means the variance is not yet seen) and the effective sample size
(Σ V)²/Σ V². ``mc``: k collisions in N runs, the one-sided Clopper–Pearson upper limit
B(c; k + 1, N − k). The plain Monte Carlo paths that would give the same upper limit U with zero
collisions: n = ⌈ln(1 − c)/ln(1 − U)⌉ (:func:`srhc_drake.analysis.studies.rare_event.mc_paths_needed`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from srhc_drake.core.checks import finite, integer
from srhc_drake.core.errors import InputError

__all__ = ["design_risk", "SAMPLED_METHODS", "is_summary"]

SAMPLED_METHODS = ("mc", "is")
#: paths per engine call (memory flat in the number of paths)
BATCH = 20_000


def _z(q: float) -> float:
    from scipy.stats import norm

    return float(norm.ppf(q))


def is_summary(values, confidence: float = 0.95) -> dict:
    """Estimate, SE, two-sided CLT interval, one-sided CLT upper limit and the diagnostics
    (module docstring) of i.i.d. per-path values."""
    v = np.asarray(values, float)
    N = v.size
    est = float(v.mean())
    se = float(v.std(ddof=1) / math.sqrt(N)) if N > 1 else math.inf
    tot, sq = float(v.sum()), float(np.dot(v, v))
    z1, z2 = _z(confidence), _z(0.5 + confidence / 2)
    return dict(
        estimate=est,
        se=se,
        interval=(est - z2 * se, est + z2 * se),
        upper=est + z1 * se,
        confidence=confidence,
        max_share=float(v.max() / tot) if tot > 0 else 0.0,
        ess=float(tot * tot / sq) if sq > 0 else 0.0,
    )


def design_risk(
    scenario,
    design,
    *,
    method: str,
    paths: int,
    seed: int = 0,
    confidence: float = 0.95,
    obstacle_grow: float = 0.0,
    kappa: float = 1.0,
    a_min: float = 0.0,
    batch: int = BATCH,
    progress=None,
) -> dict:
    """P(collision) of ``design`` on ``scenario`` (its real obstacles grown by ``obstacle_grow``)
    by ``method`` (``is`` | ``mc``, module docstring): the estimate, SE, interval, one-sided upper
    limit at ``confidence``, paths and periods simulated, wall seconds and the plain-MC paths
    needed for the same limit. ``progress(done, total)`` is called after each batch."""
    from srhc_drake.analysis.statistics import clopper_pearson
    from srhc_drake.analysis.studies.rare_event import mc_paths_needed
    from srhc_drake.engine import rare_event as re_

    if method not in SAMPLED_METHODS:
        raise InputError(
            "--method",
            f"must be one of {list(SAMPLED_METHODS)} for the sampled "
            f"design (splitting: not implemented there), got {method!r}",
        )
    paths = integer("--runs", paths)
    integer("--seed", seed, minimum=0)
    confidence = re_.check_confidence(confidence)
    g = finite("obstacle_grow", obstacle_grow)
    if g < 0:
        raise InputError("--grow", f"must be ≥ 0, got {g}")
    batch = integer("batch", batch)
    t0 = time.perf_counter()
    out = dict(
        method=method,
        paths=paths,
        confidence=confidence,
        obstacle_grow=g,
        rate_hz=design.rate_hz,
        u_max=design.u_max,
        seed=seed,
    )
    if method == "mc":
        from srhc_drake.engine.sampled import COLLISION, simulate_design

        obs = (scenario.obstacle_centers, scenario.obstacle_radii + g)
        k, periods = 0, 0
        for first in range(0, paths, batch):
            m = min(batch, paths - first)
            r = simulate_design(scenario, design, m, seed, first_path=first, obstacles=obs)
            k += int(np.sum(r.termination == COLLISION))
            periods += int(r.n_samples.sum())
            if progress:
                progress(first + m, paths)
        p = k / paths
        # one-sided Clopper–Pearson at c: the upper end of the two-sided interval at 2c − 1
        upper = clopper_pearson(k, paths, 2 * confidence - 1)[1]
        out.update(
            estimate=p,
            se=math.sqrt(max(p * (1 - p), 0.0) / paths),
            collisions=k,
            interval=clopper_pearson(k, paths, confidence),
            upper=upper,
            periods=periods,
        )
    else:
        from srhc_drake.engine.sampled_rare import sample_design_risk

        vals, wf, periods, branches = [], [], 0, 0
        for first in range(0, paths, batch):
            m = min(batch, paths - first)
            q = sample_design_risk(
                scenario,
                design,
                m,
                seed,
                obstacle_grow=g,
                kappa=kappa,
                a_min=a_min,
                first_path=first,
            )
            vals.append(q.values)
            wf.append(q.w_first)
            periods += int(q.periods.sum())
            branches += int(q.branches.sum())
            if progress:
                progress(first + m, paths)
        v = np.concatenate(vals)
        w = np.concatenate(wf)
        out.update(is_summary(v, confidence))
        out.update(
            periods=periods,
            branches=branches,
            kappa=kappa,
            a_min=a_min,
            weight_mean=float(w.mean()),
            weight_se=float(w.std(ddof=1) / math.sqrt(w.size)) if w.size > 1 else math.inf,
        )
    out["interval"] = tuple(float(x) for x in out["interval"])
    out["mc_paths_needed"] = mc_paths_needed(min(max(out["upper"], 1e-300), 1.0), confidence)
    out["wall_seconds"] = time.perf_counter() - t0
    return out
