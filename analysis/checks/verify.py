"""Checks that need no trust: the exit problem against the batch engine's Monte Carlo (``srhc verify``).

Every check simulates one annulus domain D = {ε < ‖x − c‖ < R} (ε = 0.25, R = 3, σ = I, b = 0) with
:func:`srhc_drake.engine.api.simulate_batch` and compares a Monte Carlo estimate with a number from
:mod:`srhc_drake.exitlaw.closed_form` that the simulation does not use (docs/mathematics.md):

* **hitting probability** — the uncontrolled process dζ = σ dW (paper (10)) leaves D through the
  inner sphere with probability g(x0) (paper (12); log(R/r)/log(R/ε) in 2-D, the r^(2−n) law in
  3-D). Estimate: the frequency of inner exits, SE √(p̂(1 − p̂)/N).
* **no outer exits** — the controlled process with the exact law u = a∇log g (paper (11)) is the
  Doob h-transform with h = g and never reaches the outer sphere: zero outer exits in ≥ 10⁴ paths.
* **Fleming's identity** — E[∫ ½ uᵀ a⁻¹ u dt] = I(x0) = −log g(x0) (paper (9)–(11)). Estimate:
  the mean energy, SE from the sample. The row's ``detail`` also gives the control-variate
  estimate (energy + Σ ∇log g·σΔW, a zero-mean martingale, :class:`srhc_drake.engine.api.BatchResult`),
  whose much smaller SE exposes the discretisation bias of the scheme.
* **mean exit time of the exact law** (2-D) — for the h-transformed process E_h[τ] = w(r0)/g(r0),
  where w solves L w = −g, w(ε) = w(R) = 0 (L_h v = g⁻¹L(g v) = −1); with L = (s²/2)Δ in 2-D,
  w(r) = −r²(log(R/r) + 1)/(2 s² log(R/ε)) + C₁ log r + C₂.
* **the paper's law** (18) — its energy and mean exit time beside the exact law's (no theory: the
  paper's g is not the exit probability in 2-D, so its cost is not Fleming's I; shown to measure
  the difference).
* **bounded inputs** (Section VI) — the frequency of outer exits with u_M against
  ``exit_problem.bounded_outer_exit_probability`` = e^(−M)(1 − g)/g_M, for M = 2 and M = 5.
* **time penalty** (docs/time_penalty.md) — for n = 2, 3 and q = 1, 10 the law u = a∇log ψ,
  (L − q)ψ = 0: no outer exit in ≥ 10⁴ paths, E[qτ + ∫½uᵀa⁻¹u dt] = −log ψ(x0) (3 SE and 2 %),
  E[τ] = −∂_q log ψ(x0), and the bounded ψ_M = ψ_in + e^(−M)ψ_out (M = 2): outer-exit frequency
  against e^(−M)ψ_out/ψ_M.

Each check returns rows ``{"check", "theory", "estimate", "se", "holds", "n_paths", "detail"}``;
``holds`` is |estimate − theory| ≤ 3·SE (or the exact count for the outer exits), ``None`` where
there is nothing to hold. Seeds are fixed; tolerances are 3 standard errors, never widened.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from srhc_drake.analysis.statistics import standard_error
from srhc_drake.analysis.studies.verdict import Report
from srhc_drake.core.errors import InputError
from srhc_drake.engine.api import make_domain, simulate_batch
from srhc_drake.exitlaw import closed_form as ep

__all__ = [
    "VerifyResult",
    "verify",
    "check_bounded",
    "check_controlled",
    "check_hitting_probability",
    "check_time_penalty",
    "EPS",
    "exact_mean_exit_time_2d",
    "format_table",
    "M_PENALISED",
    "R",
    "REL_TOL",
    "run_all",
    "T_MAX",
    "TIME_PENALTIES",
    "Z",
]

EPS = 0.25
R = 3.0
Z = 3.0  # tolerance in standard errors
T_MAX = 200.0


def _outer_row(check, res, n_paths) -> dict:
    """The row of a law that must never leave through the outer sphere: 0 outer exits in
    ``n_paths`` ≥ 10⁴ paths (the timeouts are reported beside)."""
    return _row(
        check, 0.0, float(res.outer.sum()), None, n_paths,
        holds=bool(res.outer.sum() == 0 and n_paths >= 10_000), timeouts=int(res.timeout.sum()),
    )  # fmt: skip


def _row(check, theory, estimate, se, n_paths, holds=None, **detail) -> dict:
    if holds is None and theory is not None and se is not None:
        holds = bool(abs(estimate - theory) <= Z * se)
    return {
        "check": check,
        "theory": None if theory is None else float(theory),
        "estimate": float(estimate),
        "se": None if se is None else float(se),
        "holds": holds,
        "n_paths": int(n_paths),
        "detail": detail,
    }


def _start(n: int, r0: float) -> tuple[np.ndarray, np.ndarray]:
    c = np.zeros(n)
    x0 = np.zeros(n)
    x0[0] = r0
    return c, x0


def check_hitting_probability(n: int, radii=(0.5, 1.0, 2.0), *, n_paths=10_000, seed=0) -> list:
    """Inner-exit frequency of the uncontrolled process (variant ``none``) against g(x0)."""
    rows = []
    for j, r0 in enumerate(radii):
        c, x0 = _start(n, r0)
        res = simulate_batch(
            [make_domain(c, R, EPS)], x0, n_paths=n_paths, seed=seed + 101 * n + j,
            variant="none", t_max=T_MAX,
        )  # fmt: skip
        p = float(np.mean(res.goal))
        se = math.sqrt(max(p * (1 - p), 1.0 / n_paths) / n_paths)
        g = float(ep.hitting_probability(x0, c, EPS, R))
        rows.append(
            _row(
                f"P[inner exit] uncontrolled, n={n}, r0={r0:g}",
                g,
                p,
                se,
                n_paths,
                timeouts=int(res.timeout.sum()),
            )  # fmt: skip
        )
    return rows


def exact_mean_exit_time_2d(r0: float, eps: float = EPS, R_: float = R, s: float = 1.0) -> float:
    """E_h[τ] of the exact law in 2-D: w(r0)/g(r0) with w from the module docstring."""
    big_l = math.log(R_ / eps)

    def part(r):
        return -(r * r) * (math.log(R_ / r) + 1.0) / (2.0 * s * s * big_l)

    # C1 log r + C2 fixes w(eps) = w(R) = 0
    c1 = (part(eps) - part(R_)) / (math.log(R_) - math.log(eps))
    c2 = -part(R_) - c1 * math.log(R_)
    w = part(r0) + c1 * math.log(r0) + c2
    return w / (math.log(R_ / r0) / big_l)


def _energy_stats(res):
    e = res.seg_energy[:, 0]
    cv = e + res.seg_martingale[:, 0]
    return (
        float(e.mean()),
        standard_error(e),
        float(cv.mean()),
        standard_error(cv),
    )


def check_controlled(r0: float = 1.0, *, n_paths=10_000, seed=0) -> list:
    """Exact law: outer exits (≥ 10⁴ paths), Fleming's identity, mean exit time; the paper's law
    beside it (energy and mean exit time)."""
    c, x0 = _start(2, r0)
    dom = [make_domain(c, R, EPS)]
    I = float(ep.cost_to_go(x0, c, EPS, R))
    n_outer = max(n_paths, 10_000)
    res = simulate_batch(dom, x0, n_paths=n_outer, seed=seed + 7, variant="exact", t_max=T_MAX)
    rows = [_outer_row(f"outer exits, exact law, n=2, r0={r0:g}", res, n_outer)]
    m, se, mcv, secv = _energy_stats(res)
    rows.append(
        _row(
            f"E[energy] = -log g(x0), exact, r0={r0:g}",
            I,
            m,
            se,
            n_outer,
            control_variate_estimate=mcv,
            control_variate_se=secv,
            relative_error=(m - I) / I,
            control_variate_relative_error=(mcv - I) / I,
        )  # fmt: skip
    )
    t = res.t_end[res.goal]
    t_th = exact_mean_exit_time_2d(r0)
    rows.append(
        _row(
            f"E[exit time], exact, r0={r0:g}",
            t_th,
            float(t.mean()),
            standard_error(t),
            t.size,
        )  # fmt: skip
    )
    pap = simulate_batch(dom, x0, n_paths=n_paths, seed=seed + 8, variant="paper", t_max=T_MAX)
    pm, pse, _, _ = _energy_stats(pap)
    rows.append(
        _row(
            f"E[energy], paper law (18), r0={r0:g} (exact: {m:.4f})",
            None,
            pm,
            pse,
            n_paths,
            exact_estimate=m,
            outer_exits=int(pap.outer.sum()),
            timeouts=int(pap.timeout.sum()),
        )  # fmt: skip
    )
    pt = pap.t_end[pap.goal]
    rows.append(
        _row(
            f"E[exit time], paper law (18), r0={r0:g} (exact: {t.mean():.4f})",
            None,
            float(pt.mean()),
            standard_error(pt),
            pt.size,
            exact_estimate=float(t.mean()),
        )  # fmt: skip
    )
    return rows


def check_bounded(Ms=(2.0, 5.0), r0: float = 1.0, *, n_paths=10_000, seed=0) -> list:
    """Outer-exit frequency of the bounded law u_M against the exact per-domain probability."""
    c, x0 = _start(2, r0)
    rows = []
    for j, M in enumerate(Ms):
        res = simulate_batch(
            [make_domain(c, R, EPS)], x0, n_paths=n_paths, seed=seed + 31 + j,
            variant="bounded", M=M, t_max=T_MAX,
        )  # fmt: skip
        p = float(np.mean(res.outer))
        th = float(ep.bounded_outer_exit_probability(x0, c, EPS, R, M))
        se = math.sqrt(max(p * (1 - p), 1.0 / n_paths) / n_paths)
        rows.append(
            _row(
                f"P[outer exit], bounded M={M:g}, r0={r0:g}",
                th,
                p,
                se,
                n_paths,
                input_bound=ep.bounded_input_bound(EPS, R, 2, s=1.0, M=M),
                timeouts=int(res.timeout.sum()),
            )  # fmt: skip
        )
    return rows


REL_TOL = 0.02  # the generalised Fleming identity per domain within 2 % (issue 17)
TIME_PENALTIES = (1.0, 10.0)
M_PENALISED = 2.0


def check_time_penalty(qs=TIME_PENALTIES, ns=(2, 3), r0: float = 1.0, *, n_paths=10_000, seed=0):
    """The time-penalised law u = a∇log ψ, (L − q)ψ = 0 (docs/time_penalty.md), for n = 2, 3 and
    each q: zero outer exits in ≥ 10⁴ paths; the generalised Fleming identity
    E[qτ + ∫½uᵀa⁻¹u dt] = −log ψ(x0) (within 3 SE and 2 %); the mean exit time of the h-transform
    with killing, E_h[τ] = −∂_q log ψ(x0) (closed form, ``exit_problem.mean_exit_time``); and the
    bounded version ψ_M = ψ_in + e^(−M) ψ_out: its outer-exit frequency against
    e^(−M) ψ_out(x0)/ψ_M(x0), its input bound in the detail."""
    rows = []
    for n in ns:
        c, x0 = _start(n, r0)
        dom = [make_domain(c, R, EPS)]
        for j, q in enumerate(qs):
            n_outer = max(n_paths, 10_000)
            res = simulate_batch(
                dom, x0, n_paths=n_outer, seed=seed + 41 + 10 * n + j, variant="exact",
                t_max=T_MAX, time_penalty=q,
            )  # fmt: skip
            rows.append(
                _outer_row(f"outer exits, exact law q={q:g}, n={n}, r0={r0:g}", res, n_outer)
            )
            J = float(ep.cost_to_go(x0, c, EPS, R, q=q, s=1.0))
            cost = q * res.seg_t_exit[:, 0] + res.seg_energy[:, 0]
            cv = cost + res.seg_martingale[:, 0]
            m, se = float(cost.mean()), standard_error(cost)
            rel = (m - J) / J
            rows.append(
                _row(
                    f"E[q tau + energy] = -log psi(x0), q={q:g}, n={n}, r0={r0:g}",
                    J,
                    m,
                    se,
                    cost.size,
                    holds=bool(abs(m - J) <= Z * se and abs(rel) <= REL_TOL),
                    relative_error=rel,
                    relative_tolerance=REL_TOL,
                    control_variate_estimate=float(cv.mean()),
                    control_variate_se=standard_error(cv),
                    control_variate_relative_error=float(cv.mean() / J - 1),
                    energy=float(res.seg_energy[:, 0].mean()),
                )  # fmt: skip
            )
            t = res.t_end[res.goal]
            rows.append(
                _row(
                    f"E[exit time] = -d/dq log psi(x0), q={q:g}, n={n}, r0={r0:g}",
                    float(ep.mean_exit_time(x0, c, EPS, R, q=q, s=1.0)),
                    float(t.mean()),
                    standard_error(t),
                    t.size,
                )  # fmt: skip
            )
            M = M_PENALISED
            bres = simulate_batch(
                dom, x0, n_paths=n_paths, seed=seed + 61 + 10 * n + j, variant="bounded", M=M,
                t_max=T_MAX, time_penalty=q,
            )  # fmt: skip
            p = float(np.mean(bres.outer))
            th = float(ep.bounded_outer_exit_probability(x0, c, EPS, R, M, q=q, s=1.0))
            rows.append(
                _row(
                    f"P[outer exit], bounded M={M:g} q={q:g}, n={n}, r0={r0:g}",
                    th,
                    p,
                    math.sqrt(max(p * (1 - p), 1.0 / n_paths) / n_paths),
                    n_paths,
                    input_bound=ep.bounded_input_bound(EPS, R, n, s=1.0, M=M, q=q),
                    timeouts=int(bres.timeout.sum()),
                )  # fmt: skip
            )
    return rows


def run_all(*, n_paths: int = 10_000, seed: int = 0) -> dict:
    """Every check; returns {"rows": [...], "all_hold", "checks" (rows with a theory value, i.e.
    that can fail), "held", "measured_only" (rows reported beside them without a theory value),
    "seconds", ...}."""
    t0 = time.perf_counter()
    rows = []
    rows += check_hitting_probability(2, n_paths=n_paths, seed=seed)
    rows += check_hitting_probability(3, n_paths=n_paths, seed=seed)
    rows += check_controlled(n_paths=n_paths, seed=seed)
    rows += check_bounded(n_paths=n_paths, seed=seed)
    rows += check_time_penalty(n_paths=n_paths, seed=seed)
    checked = [r for r in rows if r["holds"] is not None]
    all_hold = all(r["holds"] for r in checked)
    return {
        "rows": rows,
        "all_hold": bool(all_hold),
        "checks": len(checked),
        "held": sum(bool(r["holds"]) for r in checked),
        "measured_only": len(rows) - len(checked),
        "seed": int(seed),
        "n_paths": int(n_paths),
        "domain": {"eps": EPS, "R": R, "sigma": 1.0, "drift": 0.0},
        "tolerance_se": Z,
        "seconds": time.perf_counter() - t0,
    }


def format_table(rows) -> str:
    """A plain-text table: check, theory, Monte Carlo estimate, standard error, holds."""

    def f(v):
        return "n/a" if v is None else f"{v:.5g}"

    head = ("check", "theory", "estimate", "SE", "holds")
    body = [
        (
            r["check"],
            f(r["theory"]),
            f(r["estimate"]),
            f(r["se"]),
            "n/a" if r["holds"] is None else ("yes" if r["holds"] else "NO"),
        )
        for r in rows
    ]
    w = [max(len(x[i]) for x in [head, *body]) for i in range(5)]
    lines = ["  ".join(h.ljust(w[i]) for i, h in enumerate(head)), "  ".join("-" * x for x in w)]
    lines += ["  ".join(c.ljust(w[i]) for i, c in enumerate(b)) for b in body]
    return "\n".join(lines)


@dataclass
class VerifyResult(Report):
    """``srhc verify``: the document of :func:`run_all` (``rows``, ``all_hold``, ...), the table
    and the summary line; it fails when a check with a theory value does not hold."""


def verify(n_paths: int = 10_000, seed: int = 0) -> VerifyResult:
    """:func:`run_all` with ``n_paths`` per check (at least 100, within the memory limit of
    docs/limits.md) and ``seed`` ≥ 0, as the result of ``srhc verify``: the table, the control
    variate estimates and one line that says how many checks hold."""
    from srhc_drake.core import limits as L

    if n_paths < 100:
        raise InputError("--paths", f"must be at least 100, got {n_paths}")
    L.check_memory(
        "--paths", L.VERIFY_BYTES_PER_PATH * n_paths,
        f"{n_paths} paths per check ({L.VERIFY_BYTES_PER_PATH} B each)",
    )  # fmt: skip
    if seed < 0:
        raise InputError("--seed", f"must be non-negative, got {seed}")
    out = run_all(n_paths=n_paths, seed=seed)
    lines = [format_table(out["rows"])]
    for r in out["rows"]:
        d = r["detail"]
        if "control_variate_estimate" in d:
            lines.append(
                f"  {r['check']}: control-variate estimate {d['control_variate_estimate']:.5g} "
                f"± {d['control_variate_se']:.2g} (relative error "
                f"{d['control_variate_relative_error']:+.2%})"
            )
    lines.append(
        f"{out['held']} of {out['checks']} checks hold"
        + ("" if out["all_hold"] else " (SOME CHECKS FAIL)")
        + f" (|estimate − theory| ≤ {out['tolerance_se']:g} SE; {out['seconds']:.1f} s, seed "
        f"{seed}); {out['measured_only']} rows without a theory value (n/a) are "
        "measurements reported for comparison, not checks"
    )
    failed = [r["check"] for r in out["rows"] if r["holds"] is not None and not r["holds"]]
    return VerifyResult(doc=out, lines=lines, reasons=tuple(f"{c} fails" for c in failed))
