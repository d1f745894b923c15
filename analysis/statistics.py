"""Statistics of Monte Carlo studies: correctly rounded sums, the Clopper–Pearson interval, summaries.

* :func:`fsum` — Σx correctly rounded (equal to ``math.fsum`` bit for bit) by exact integer
  accumulation per binary exponent (:class:`ExactSum` merges partial sums of chunks exactly), so a
  mean does not depend on the order in which runs or chunks arrive;
* :func:`clopper_pearson` — the exact binomial confidence interval of a success probability;
* :func:`summary` — n, mean, standard error s/√n, standard deviation, extremes and quantiles;
* :func:`json_value` — a result made ready for JSON.
"""

from __future__ import annotations

import math

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.core.jit import kernel

__all__ = [
    "ExactSum",
    "QUANTILES",
    "clopper_pearson",
    "fsum",
    "json_value",
    "standard_error",
    "summary",
]

#: exponent bins of the exact accumulator: 2047 biased exponents, room above for the carries
_EXACT_BINS = 2048 + 128
#: a biased exponent from which on a value (|x| ≥ 2^907) is left to math.fsum: below it no
#: partial sum of fewer than 2^60 values can overflow, in math.fsum or here
_EXACT_MAX_EXPONENT = 1982


@kernel
def _exact_bins(bits):
    """Σx exactly, for the float64 x whose bit patterns are ``bits`` (int64): ``acc[e]`` holds an
    integer with Σx = Σ_e acc[e]·2^(e − 1075), e the biased exponent (1 for subnormals) and each
    x = ±m·2^(e − 1075) with its 53-bit significand m. Every 1000 values the bins are carried
    (acc[e] = q·2^53 + r → acc[e] = r, acc[e + 53] += q), so no int64 overflows. Returns
    (acc, False) at a NaN, an infinity or |x| ≥ 2^907 (left to math.fsum)."""
    acc = np.zeros(_EXACT_BINS, np.int64)
    c = 0
    for k in range(bits.size):
        v = bits[k]
        e = (v >> 52) & 0x7FF
        if e >= _EXACT_MAX_EXPONENT:
            return acc, False
        m = v & 0xFFFFFFFFFFFFF
        if e == 0:
            e = 1
        else:
            m |= 1 << 52
        acc[e] += -m if v < 0 else m
        c += 1
        if c == 1000:
            for j in range(acc.size - 53):
                q = acc[j] >> 53
                if q != 0:
                    acc[j] -= q << 53
                    acc[j + 53] += q
            c = 0
    return acc, True


def _exact_scaled(a: np.ndarray) -> int | None:
    """Σa·2^1074 as an exact integer (every float64 is an integer multiple of 2^−1074), or None
    when ``a`` holds a value :func:`_exact_bins` leaves to math.fsum."""
    acc, ok = _exact_bins(np.ascontiguousarray(a, dtype=np.float64).reshape(-1).view(np.int64))
    if not ok:
        return None
    nz = np.nonzero(acc)[0]
    return sum(v << (e - 1) for e, v in zip(nz.tolist(), acc[nz].tolist()))


def _scaled_to_float(s: int) -> float:
    """The float nearest to s·2^−1074 (ties to even: Python's int / int is correctly rounded)."""
    return s / (1 << 1074) if s else 0.0


def fsum(x) -> float:
    """Correctly rounded Σx of a float array, equal bit for bit to ``math.fsum(x.tolist())``
    (round to nearest, ties to even; an exact zero is +0.0) and about 20× faster: the exact sum
    is accumulated in integer exponent bins (:func:`_exact_bins`) and rounded once. Arrays with a
    NaN, an infinity or a huge value (|x| ≥ 2^907) go to math.fsum itself, for its special
    values and its errors (``-inf + inf``, intermediate overflow)."""
    a = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
    s = _exact_scaled(a)
    return math.fsum(a.tolist()) if s is None else _scaled_to_float(s)


class ExactSum:
    """Σ of the values of several arrays, correctly rounded once at the end (the fsum of all
    of them, whatever the order in which the arrays come)."""

    def __init__(self):
        self.scaled = 0
        self.special: list[np.ndarray] = []  # arrays left to math.fsum

    def add(self, a) -> None:
        a = np.asarray(a, float)
        s = _exact_scaled(a)
        if s is None:
            self.special.append(a.reshape(-1).copy())
        else:
            self.scaled += s

    def merge(self, other: ExactSum) -> None:
        self.scaled += other.scaled
        self.special += other.special

    def value(self) -> float:
        if not self.special:
            return _scaled_to_float(self.scaled)
        # math.fsum of the special arrays and of floats that add up exactly to the rest
        parts, s = [], self.scaled
        while s:
            f = _scaled_to_float(s)
            parts.append(f)
            num, den = f.as_integer_ratio()  # den a power of two ≤ 2^1074
            s -= num * ((1 << 1074) // den)
        return math.fsum([*parts, *(v for a in self.special for v in a.tolist())])


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval for p from k successes in n trials (Clopper–Pearson):
    [B(α/2; k, n − k + 1), B(1 − α/2; k + 1, n − k)], B the beta quantile, α = 1 − level
    (0 and 1 at k = 0 and k = n).

    >>> lo, hi = clopper_pearson(0, 10)
    >>> lo, round(hi, 4)  # the "rule of three" region: 1 − 0.025^(1/10)
    (0.0, 0.3085)
    >>> [round(v, 4) for v in clopper_pearson(5, 10)]
    [0.1871, 0.8129]
    """
    from scipy.stats import beta

    if n <= 0 or not 0 <= k <= n:
        raise InputError("k", f"needs 0 ≤ k ≤ n and n > 0, got k={k}, n={n}")
    a = 1.0 - level
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def empirical_bernstein_upper(x, bound: float, delta: float = 0.05) -> float:
    """One-sided upper confidence limit of E[X] for i.i.d. X ∈ [0, bound] (Maurer & Pontil 2009,
    Theorem 4, scaled by ``bound``): with probability ≥ 1 − δ,

        E[X] ≤ x̄ + √(2 V ln(2/δ) / n) + 7 · bound · ln(2/δ) / (3 (n − 1)),

    V the sample variance (ddof = 1). Distribution-free: no normal approximation, so a rare
    large value that the sample missed cannot make it overclaim; the last term is its price
    (≈ 1.7·10⁻³ · bound/2 at n = 10⁴, δ = 0.05).

    >>> round(empirical_bernstein_upper([0.0] * 10_000, 2.0), 6)
    0.001722
    """
    x = np.asarray(x, float).reshape(-1)
    n = x.size
    if n < 2 or not np.all(np.isfinite(x)) or np.any(x < 0) or np.any(x > bound):
        raise InputError("x", f"needs at least 2 finite values in [0, {bound}]")
    if not 0 < delta < 1:
        raise InputError("delta", f"must lie in (0, 1), got {delta}")
    log = math.log(2.0 / delta)
    var = float(np.var(x, ddof=1))
    return float(np.mean(x) + math.sqrt(2.0 * var * log / n) + 7.0 * bound * log / (3.0 * (n - 1)))


QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def standard_error(x) -> float:
    """The standard error s/√n of the mean of the sample x (n values, s² = Σ(x − mean)²/(n − 1),
    NumPy's sum); NaN for fewer than two values.

    >>> standard_error([1.0, 3.0]), standard_error([5.0])
    (1.0, nan)
    """
    x = np.asarray(x, float)
    return float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan


def summary(x) -> dict:
    """n, mean, standard error s/√n, standard deviation, min, max and quantiles of finite x.

    The mean Σx/n and s² = Σ(x − mean)²/(n − 1) use correctly rounded sums (:func:`fsum`, equal
    to math.fsum), so the result does not depend on the order of x.

    >>> s = summary([1.0, 2.0, 3.0, float("nan")])
    >>> s["n"], s["mean"], s["std"], s["min"], s["quantiles"]["q50"]
    (3, 2.0, 1.0, 1.0, 2.0)
    """
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "se": math.nan, "std": math.nan}
    mean = fsum(x) / n
    sd = math.sqrt(fsum((x - mean) ** 2) / (n - 1)) if n > 1 else math.nan
    q = np.quantile(x, QUANTILES)
    return {
        "n": n,
        "mean": mean,
        "se": sd / math.sqrt(n) if n > 1 else math.nan,
        "std": sd,
        "min": float(np.min(x)),
        "max": float(np.max(x)),
        "quantiles": {f"q{int(round(100 * p)):02d}": float(v) for p, v in zip(QUANTILES, q)},
    }


def json_value(v):
    """v with NumPy scalars and arrays as Python values and non-finite floats as None / "inf" /
    "-inf", ready for ``json.dump``.

    >>> json_value({"a": np.array([1.0, np.inf]), "b": np.int64(3), "c": float("nan")})
    {'a': [1.0, 'inf'], 'b': 3, 'c': None}
    """
    if isinstance(v, dict):
        return {str(k): json_value(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [json_value(x) for x in v]
    if isinstance(v, np.ndarray):
        return json_value(v.tolist())
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        v = float(v)
        return v if math.isfinite(v) else (None if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, np.bool_):
        return bool(v)
    return v
