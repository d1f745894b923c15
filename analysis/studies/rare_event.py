"""Rare-event certification of the outer-exit risk of the ``bounded`` law (issue 24).

The estimators of :mod:`srhc_drake.engine.rare_event` are unbiased for the outer-exit probability of
their Euler chain (the engine's step rule with c_out, Brownian-bridge crossings). That chain's
probability differs from the continuous one by a bias linear in c_out to first order (measured:
one annulus R = 1, ε = 0.2, r₀ = 0.6, p = 10⁻⁶: +27 %, +13 %, +6.6 %, +3.0 % at c_out = 0.01,
0.005, 0.0025, 0.00125; p = 10⁻⁹: +47 %, +21 %, +10 %, +4.8 %), so the estimate reported here is
the Richardson extrapolation to c_out → 0 of independent estimates at c_out/2^j,

    order 2:  p̂ = 2 p̂(c/2) − p̂(c);        order 3:  p̂ = (8 p̂(c/4) − 6 p̂(c/2) + p̂(c))/3,

(the coefficients cancel the terms c and c² of the expansion p(c) = p + a c + b c² + …; order 1 is
the chain at c itself), with the paths split between the step sizes in the proportions
:data:`SPLIT` (about |coefficient| / √cost). Its variance is Σ a_j² Var(p̂_j), the estimates being
independent.

Confidence limits: the central limit theorem on the combined estimate, two-sided
p̂ ± z_{1−α/2} SE and one-sided p̂ + z_{1−α} SE (normal approximation; the per-path estimates are
weighted indicators, unbounded a priori, so no distribution-free bound such as
:func:`srhc_drake.analysis.statistics.empirical_bernstein_upper` applies without an assumed bound on the
weights). The number of plain Monte Carlo paths that would give the same one-sided upper limit U
with zero events is n = ⌈ln(1 − confidence)/ln(1 − U)⌉ ≈ 3/U at 95 % (Clopper–Pearson at k = 0).

Measured (the defaults: importance sampling, order 3, c_out = 0.01; R = 1, ε = 0.2, r₀ = 0.6, s = 1;
issue 24): relative error per path √N·SE/p̂ ≈ 1.5 (p = 10⁻⁶) and 2.0 (10⁻⁹), against 0.4–0.5 for
the chain at one c_out and 14–31 for fixed-effort splitting of the same chain; at 10⁵ paths
p̂/p − 1 = −1.1 % (z −2.3) and −1.2 % (z −1.9) in 2-D, +0.04 % (z +0.07) and +0.14 % (z +0.23) in 3-D; coverage of
the 95 % interval in 100 repetitions of 2000 paths: 92 (2-D, 10⁻⁶), 88 (3-D, 10⁻⁹), ≥ 93 at 10⁻³
(tests/test_rare_event.py, slow). The residual of the extrapolation (about −1 %) and the right skew
of the weights at the coarsest c_out (99.9 % quantile 4.4× the mean in 3-D at 10⁻⁹) make the
interval undercover; it is not a certificate at the 1 % level.

Re-measured with the present code (:func:`coverage`, seed 77, 100 repetitions of 2000 paths;
issue 24 item (c)): 99 of 100 (2-D, 10⁻⁶; mean p̂/p − 1 = −0.2 % ± 0.3 %) and 97 of 100 (3-D,
10⁻⁹; +0.5 % ± 0.4 %) for both the CLT interval and the bootstrap-t interval
(:func:`bootstrap_t`, ``ci="bootstrap-t"``: the studentised bootstrap, second-order accurate
under skew), one-sided upper limits 98 and 98 of 100. The undercoverage above (92, 88) was not
reproduced: no cause is claimed and c_out is unchanged. The default stays ``clt``; both intervals
are returned (``interval_clt``, ``interval_bootstrap_t``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.engine import rare_event as re

__all__ = [
    "annulus_risk",
    "combine",
    "coverage",
    "mc_paths_needed",
    "plan_risk",
    "plan_theory",
    "RICHARDSON",
    "scenario_risk",
    "SPLIT",
]

#: Richardson coefficients (a_j for c_out / 2^j, j = 0, 1, …) by order
RICHARDSON = {1: (1.0,), 2: (-1.0, 2.0), 3: (1.0 / 3.0, -2.0, 8.0 / 3.0)}
#: share of the paths at each step size (c/2^j), about |a_j| / √(2^j), normalised
SPLIT = {1: (1.0,), 2: (0.4, 0.6), 3: (0.1, 0.46, 0.44)}


def _z(q: float) -> float:
    from scipy.stats import norm

    return float(norm.ppf(q))


def mc_paths_needed(upper: float, confidence: float = 0.95) -> int:
    """Plain Monte Carlo paths whose one-sided Clopper–Pearson upper limit with zero events,
    1 − (1 − confidence)^(1/n), equals ``upper``: n = ⌈ln(1 − confidence)/ln(1 − upper)⌉."""
    confidence = re.check_confidence(confidence)
    if not 0 < upper < 1:
        return 1
    return int(math.ceil(math.log(1.0 - confidence) / math.log1p(-upper)))


def _est_se(parts, coefficients) -> tuple[float, float]:
    est, var = 0.0, 0.0
    for a, v in zip(coefficients, parts, strict=True):
        est += a * float(v.mean())
        var += a * a * (float(v.var(ddof=1)) / v.size if v.size > 1 else math.inf)
    return est, math.sqrt(var)


#: resamples of the bootstrap-t interval
BOOTSTRAP = 2000


def bootstrap_t(parts, coefficients, confidence: float = 0.95, resamples: int = BOOTSTRAP,
                seed: int = 0) -> tuple[tuple[float, float], float]:  # fmt: skip
    """The studentised (bootstrap-t) interval of Σ a_j p̂_j (Efron & Tibshirani 1993, §12.5;
    Hall 1992, §3.10): each part resampled with replacement within itself, T* = (p̂* − p̂)/SE*,
    two-sided [p̂ − t*_{1−α/2} SE, p̂ − t*_{α/2} SE] and one-sided upper p̂ − t*_{α₁} SE
    (α = 1 − confidence, α₁ the one-sided α), t*_q the q-quantile of T*. It corrects the
    CLT interval's error of order n^(−½) from the skewness of the weighted indicators (second-order
    accurate), which makes the CLT interval miss from below: a sample with few large weights has
    both a low estimate and a low SE."""
    parts = [np.asarray(v, float) for v in parts]
    est, se = _est_se(parts, coefficients)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 2024]))
    T = np.empty(resamples)
    for b in range(resamples):
        res = [v[rng.integers(0, v.size, v.size)] for v in parts]
        e, s = _est_se(res, coefficients)
        T[b] = (e - est) / s if s > 0 else 0.0
    a = 1.0 - confidence
    lo_q, hi_q, up_q = np.quantile(T, [1 - a / 2, a / 2, a])
    return (est - lo_q * se, est - hi_q * se), est - up_q * se


def combine(parts, coefficients, confidence: float = 0.95, ci: str = "clt",
            seed: int = 0) -> dict:  # fmt: skip
    """Σ a_j p̂_j of independent samples ``parts`` (arrays of per-path estimates) with its SE
    (Σ a_j² s_j²/n_j)^½; ``interval`` (two-sided) and ``upper`` (one-sided) by ``ci``:
    ``clt`` (p̂ ± z SE, the default) or ``bootstrap-t`` (:func:`bootstrap_t`); both are
    returned as ``interval_clt``/``upper_clt`` and ``interval_bootstrap_t``/``upper_bootstrap_t``."""
    confidence = re.check_confidence(confidence)
    if ci not in CI_METHODS:
        raise InputError("ci", f"must be one of {list(CI_METHODS)}, got {ci!r}")
    parts = [np.asarray(v, float) for v in parts]
    est, se = _est_se(parts, coefficients)
    z2 = _z(0.5 + confidence / 2.0)
    z1 = _z(confidence)
    interval_clt, upper_clt = (est - z2 * se, est + z2 * se), est + z1 * se
    out: dict[str, Any] = dict(estimate=est, se=se, confidence=confidence, ci=ci,
                               interval_clt=interval_clt, upper_clt=upper_clt)  # fmt: skip
    if all(v.size > 1 for v in parts) and se > 0:
        iv, up = bootstrap_t(parts, coefficients, confidence, seed=seed)
    else:
        iv, up = interval_clt, upper_clt
    out.update(interval_bootstrap_t=iv, upper_bootstrap_t=up)
    key = "clt" if ci == "clt" else "bootstrap_t"
    out.update(interval=out[f"interval_{key}"], upper=out[f"upper_{key}"])
    return out


CI_METHODS = ("bootstrap-t", "clt")


def _check_common(paths, confidence, order, method):
    integer("paths", paths)
    confidence = re.check_confidence(confidence)
    if order not in RICHARDSON:
        raise InputError("order", f"must be one of {sorted(RICHARDSON)}, got {order!r}")
    if method not in re.METHODS:
        raise InputError("method", f"must be one of {list(re.METHODS)}, got {method!r}")
    return confidence


def _extrapolated(sampler, paths, seed, c_out, order, confidence, step_kw, ci="clt") -> dict:
    parts, used, steps, weights, stopped = [], 0, 0, [], 0
    for j, share in enumerate(SPLIT[order]):
        n_j = max(2, int(round(share * paths)))
        step = re.ChainStep(c_out=c_out / 2**j, **step_kw)
        ps = sampler(step, n_j, seed + 1000 * j)
        parts.append(ps.values)
        used += ps.paths
        steps += ps.steps
        stopped += ps.stopped
        if ps.weights is not None:
            weights.append(ps.weights)
    out = combine(parts, RICHARDSON[order], confidence, ci=ci, seed=seed)
    out.update(paths=used, steps=steps, stopped=stopped, order=order, c_out=c_out,
               per_step=[float(np.mean(p)) for p in parts])  # fmt: skip
    out["mc_paths_needed"] = mc_paths_needed(out["upper"], confidence)
    if weights:
        w = np.concatenate(weights)
        out["weight_mean"] = float(w.mean())
        out["weight_se"] = float(w.std(ddof=1) / math.sqrt(w.size))
    return out


def annulus_risk(x0, center, eps, R, M, *, paths: int, s: float = 1.0, seed: int = 0,
                 method: str = "is", confidence: float = 0.95, order: int = 3,
                 c_out: float = 0.01, ci: str = "clt", **step_kw) -> dict:  # fmt: skip
    """P(outer exit) of the ``bounded`` law from x0 in one annulus, by importance sampling
    (``is``, the tilt β = 1), plain Monte Carlo (``mc``) or splitting (``splitting``), with the
    Richardson extrapolation of the module docstring (splitting: one run per step size, its SE from
    the spread of 10 runs). Returns the estimate, SE, interval, one-sided upper limit, the paths
    and steps used, the plain-MC paths needed for the same upper limit, and ``closed_form`` (the
    closed form of :func:`srhc_drake.exitlaw.closed_form.bounded_outer_exit_probability`, for comparison
    only)."""
    from srhc_drake.exitlaw import closed_form as ep

    confidence = _check_common(paths, confidence, order, method)
    re.check_penalty(M)
    if method == "splitting":
        out = _split_risk(x0, center, eps, R, M, paths, s, seed, confidence, order, c_out, step_kw)
    else:
        beta = 1.0 if method == "is" else 0.0

        def sampler(step, n, sd):
            return re.sample_annulus(x0, center, eps, R, M, paths=n, s=s, seed=sd, beta=beta,
                                     step=step)  # fmt: skip

        out = _extrapolated(sampler, paths, seed, c_out, order, confidence, step_kw, ci)
    out["method"] = method
    out["closed_form"] = float(ep.bounded_outer_exit_probability(
        np.asarray(x0, float), center, eps, R, M))  # fmt: skip
    return out


def _split_risk(x0, center, eps, R, M, paths, s, seed, confidence, order, c_out, step_kw):
    runs = 10
    x, c = np.asarray(x0, float), np.asarray(center, float)
    stages = 1 + re.splitting_levels(float(np.linalg.norm(x - c)), eps, R, M, c.size).size
    parts, used, steps = [], 0, 0
    for j, share in enumerate(SPLIT[order]):
        step = re.ChainStep(c_out=c_out / 2**j, **step_kw)
        ests = []
        for k in range(runs):
            d = re.split_annulus(x0, center, eps, R, M, s=s, seed=seed + 1000 * j + k, step=step,
                                 paths=max(2, int(share * paths / (runs * stages))))  # fmt: skip
            ests.append(d["estimate"])
            used += d["paths"]
            steps += d["steps"]
        parts.append(np.array(ests))
    out = combine(parts, RICHARDSON[order], confidence, ci="clt")  # 10 runs: no bootstrap
    out.update(paths=used, steps=steps, order=order, c_out=c_out, stopped=0)
    out["mc_paths_needed"] = mc_paths_needed(out["upper"], confidence)
    return out


def plan_risk(domains, x0, M, *, paths: int, s: float = 1.0, seed: int = 0, method: str = "is",
              confidence: float = 0.95, order: int = 3, c_out: float = 0.01,
              **step_kw) -> dict:  # fmt: skip
    """P(some domain of the plan is left through its outer sphere) for the ``bounded`` law,
    by importance sampling per domain entry (``is``) or plain Monte Carlo (``mc``), Richardson
    extrapolated; ``theory``: the range of 1 − Π(1 − p_i) over the entry radii of the closed form
    (:func:`srhc_drake.analysis.studies.montecarlo.bounded_theory` style, for comparison only)."""
    confidence = _check_common(paths, confidence, order, method)
    if method == "splitting":
        raise InputError("method", "splitting is implemented for one annulus; use is or mc")
    beta = 1.0 if method == "is" else 0.0

    def sampler(step, n, sd):
        return re.sample_plan(domains, x0, M, paths=n, s=s, seed=sd, beta=beta, step=step)

    out = _extrapolated(sampler, paths, seed, c_out, order, confidence, step_kw)
    out["method"] = method
    out["theory"] = plan_theory(domains, x0, M)
    return out


def plan_theory(domains, x0, M) -> tuple[float, float]:
    """The closed-form range of P(some outer exit): 1 − Π(1 − p_i) with p_i at the smallest and
    the largest entry radius of domain i (entry on the previous ε-sphere; x0 for the first)."""
    from srhc_drake.exitlaw import closed_form as ep

    doms = list(getattr(domains, "domains", domains))
    lo, hi = [], []
    prev_c, prev_e = np.asarray(x0, float), 0.0
    for d in doms:
        c = np.asarray(d.center, float)
        dist = float(np.linalg.norm(c - prev_c))
        rs = np.clip([dist - prev_e, dist + prev_e], d.eps, d.R)
        p = [float(ep.bounded_outer_exit_probability(c + np.eye(c.size)[0] * r, c, d.eps, d.R, M))
             for r in rs]  # fmt: skip
        lo.append(min(p))
        hi.append(max(p))
        prev_c, prev_e = c, float(d.eps)
    return ep.mission_failure_probability(lo), ep.mission_failure_probability(hi)


def coverage(
    x0,
    center,
    eps,
    R,
    M,
    *,
    repetitions: int,
    paths: int,
    seed: int = 0,
    confidence: float = 0.95,
    **kw,
) -> dict:
    """How often the two-sided interval of :func:`annulus_risk` (importance sampling) covers the
    closed form in independent repetitions; also the mean relative deviation."""
    integer("repetitions", repetitions)
    hits, dev, steps = {"clt": 0, "bootstrap_t": 0}, [], 0
    up_hits = {"clt": 0, "bootstrap_t": 0}
    for k in range(repetitions):
        r = annulus_risk(x0, center, eps, R, M, paths=paths, seed=seed + 10_000 * k,
                         confidence=confidence, **kw)  # fmt: skip
        for key in hits:
            lo, hi = r[f"interval_{key}"]
            hits[key] += int(lo <= r["closed_form"] <= hi)
            up_hits[key] += int(r["closed_form"] <= r[f"upper_{key}"])
        dev.append(r["estimate"] / r["closed_form"] - 1.0)
        steps += r["steps"]
    d = np.array(dev)
    main = "bootstrap_t" if kw.get("ci") == "bootstrap-t" else "clt"
    return dict(covered=hits[main], covered_by=hits, upper_covered_by=up_hits,
                repetitions=repetitions, mean_rel_dev=float(d.mean()),
                se_rel_dev=float(d.std(ddof=1) / math.sqrt(d.size)), steps=steps)  # fmt: skip


def scenario_risk(scenario, *, method: str, paths: int, seed: int = 0, M: float | None = None,
                  confidence: float = 0.95) -> dict:  # fmt: skip
    """:func:`plan_risk` (``is``, ``mc``) of the scenario's plan (``plan_scenario``) from its
    start, with its penalty M (``controller.M`` of a ``bounded`` controller, or ``M``); needs
    σ = s·I and no drift b (the chain simulates dx = u dt + s dW)."""
    from srhc_drake.core.variants import isotropic_variance
    from srhc_drake.planning.plan_selection import plan_scenario

    if scenario.has_drift():
        raise InputError(
            "scenario", "the rare-event estimators simulate dx = u dt + s dW: no drift"
        )
    sig = scenario.sigma_matrix()
    s2 = isotropic_variance(sig @ sig.T)
    if s2 is None:
        raise InputError("scenario", "the rare-event estimators need σ = s·I")
    if M is None:
        if scenario.controller.variant != "bounded":
            raise InputError("--M", "the scenario's controller is not bounded: give the penalty M")
        M = float(scenario.controller.M)
    plan = plan_scenario(scenario)
    out = plan_risk(plan.domains, scenario.start_array, re.check_penalty(M), paths=paths,
                    s=math.sqrt(s2), seed=seed, method=method, confidence=confidence)  # fmt: skip
    out.update(M=M, domains=len(plan.domains))
    return out
