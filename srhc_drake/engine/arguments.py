"""Validation of the batch engine's arguments: each function returns the arrays the kernels take,
or raises :class:`~srhc_drake.core.errors.InputError` naming the argument. Shared by
:func:`srhc_drake.engine.api.simulate_batch` and :func:`srhc_drake.engine.sampled.simulate_sampled`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import positive
from srhc_drake.core.errors import InputError

__all__ = [
    "clearance_arrays",
    "domains_arrays",
    "drift_arrays",
    "noise_matrix",
    "seed_value",
    "vector",
]


def vector(name: str, value: npt.ArrayLike, n: int | None = None) -> np.ndarray:
    """``value`` as a finite 1-D float array (of length ``n`` when given); InputError naming
    ``name`` otherwise."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, f"must be an array of numbers, got {value!r}") from None
    if v.ndim != 1 or (n is not None and v.shape[0] != n):
        raise InputError(name, f"must be a vector of length {n}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(name, "must be finite")
    return v


def domains_arrays(domains: Iterable[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(centers (N, n), R (N,), eps (N,))`` of a sequence of domains (objects with ``center``,
    ``R``, ``eps``, e.g. :class:`srhc_drake.core.geometry.Domain`), each with 0 < ε < R."""
    if domains is None or isinstance(domains, str | bytes):
        raise InputError("domains", "must be a sequence of domains with .center, .R, .eps")
    try:
        items = list(domains)
    except TypeError:
        raise InputError(
            "domains", "must be a sequence of domains with .center, .R, .eps"
        ) from None
    if not items:
        raise InputError("domains", "must contain at least one domain")
    centers, R, eps = [], [], []
    for i, d in enumerate(items):
        try:
            c, r_, e_ = d.center, d.R, d.eps
        except AttributeError:
            raise InputError(f"domains[{i}]", "needs attributes center, R and eps") from None
        centers.append(vector(f"domains[{i}].center", c))
        e_, r_ = positive(f"domains[{i}].eps", e_), positive(f"domains[{i}].R", r_)
        if not e_ < r_:
            raise InputError(f"domains[{i}].eps", f"must be smaller than R = {r_}, got {e_}")
        R.append(r_)
        eps.append(e_)
    n = centers[0].shape[0]
    for i, c in enumerate(centers):
        if c.shape[0] != n:
            raise InputError(f"domains[{i}].center", f"must have {n} coordinates like domain 0")
    return np.ascontiguousarray(np.array(centers)), np.array(R), np.array(eps)


def noise_matrix(s: float | None, sigma: npt.ArrayLike | None, n: int) -> np.ndarray:
    """σ as an (n, m) array from either the scalar ``s`` (σ = s I, default 1) or ``sigma`` (a
    scalar, a diagonal or an n × m matrix) with σσᵀ positive definite."""
    if s is not None and sigma is not None:
        raise InputError("sigma", "give either s or sigma, not both")
    if sigma is None:
        s = 1.0 if s is None else positive("s", s)
        return s * np.eye(n)
    sig = np.asarray(sigma, dtype=float)
    if sig.ndim == 0:
        return positive("sigma", float(sig)) * np.eye(n)
    if sig.ndim == 1:
        sig = np.diag(sig)
    if sig.ndim != 2 or sig.shape[0] != n:
        raise InputError("sigma", f"must be an {n} × m matrix, got shape {sig.shape}")
    if not np.all(np.isfinite(sig)):
        raise InputError("sigma", "must be finite")
    a = sig @ sig.T
    eig = np.linalg.eigvalsh(a)
    if eig.min() <= 1e-12 * max(1.0, eig.max()):
        raise InputError("sigma", "σσᵀ must be positive definite")
    return sig


def drift_arrays(drift: tuple | None, n: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(A, c, has_drift)`` of the drift b(x) = A x + c given as a pair ``(A, c)`` (either may be
    None: zero) or None."""
    if drift is None:
        return np.zeros((n, n)), np.zeros(n), False
    try:
        A, c = drift
    except (TypeError, ValueError):
        raise InputError("drift", "must be a pair (A, c) for b(x) = A x + c, or None") from None
    A = np.zeros((n, n)) if A is None else np.asarray(A, dtype=float)
    if A.shape != (n, n) or not np.all(np.isfinite(A)):
        raise InputError("drift", f"A must be a finite {n} × {n} matrix, got shape {A.shape}")
    c = np.zeros(n) if c is None else vector("drift", c, n)
    return np.ascontiguousarray(A), c, bool(np.any(A) or np.any(c))


def clearance_arrays(
    obstacles: tuple | None, workspace: tuple | None, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, bool]:
    """``(centers (J, n), radii (J,), workspace centre (n,), workspace radius, measured)`` of the
    world in which a batch measures each path's clearance: ``obstacles`` = (centers, radii) or
    None, ``workspace`` = (center, radius) or None (then radius 0); ``measured`` is False when
    neither is given."""
    if obstacles is not None:
        try:
            oc, orad = obstacles
        except (TypeError, ValueError):
            raise InputError("obstacles", "must be a pair (centers, radii)") from None
        oc = np.ascontiguousarray(np.asarray(oc, dtype=float).reshape(-1, n))
        orad = np.ascontiguousarray(np.asarray(orad, dtype=float).reshape(-1))
        if oc.shape[0] != orad.shape[0] or not (np.all(np.isfinite(oc)) and np.all(orad >= 0)):
            raise InputError("obstacles", "needs J finite centres and J non-negative radii")
    else:
        oc, orad = np.zeros((0, n)), np.zeros(0)
    if workspace is not None:
        try:
            wc, wr = workspace
        except (TypeError, ValueError):
            raise InputError("workspace", "must be a pair (center, radius)") from None
        wc, wr = vector("workspace", wc, n), positive("workspace", wr)
    else:
        wc, wr = np.zeros(n), 0.0
    return oc, orad, wc, wr, obstacles is not None or workspace is not None


def seed_value(seed: object) -> int:
    """``seed`` when it is an integer in [0, 2⁶⁴) (a study's key of the counter-based streams)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**64:
        raise InputError("seed", f"must be an integer in [0, 2^64), got {seed!r}")
    return int(seed)
