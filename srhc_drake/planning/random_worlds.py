"""Random sphere worlds generated from a seed: scenes no cache has seen (benchmarks, tests).

:func:`random_scenario` places ``count`` obstacle balls uniformly at random (rejection sampling)
in a copy of a base scenario's workspace: centres uniform in the cube ``[−0.8 ρ_0, 0.8 ρ_0]^n``,
radii uniform in ``[0.03, 0.08] ρ_0``, each ball inside ``B(q_0, 0.9 ρ_0)``, at least ``gap``
from every other ball, and at least ``start_gap`` (``goal_gap``) from the start (goal). The start
is ``−0.75 ρ_0 (1, …, 1)/√n`` and the goal ``0.65 ρ_0 (1, …, 1)/√n`` (opposite sides of the
centre), so the straight line between them crosses the clutter. Same seed, same world.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.scenario import Ball, Scenario, load_scenario

__all__ = ["random_scenario"]

_BASE = {2: "cluttered_2d", 3: "sphere_world_3d"}


def random_scenario(
    seed: int,
    n: int = 2,
    count: int = 24,
    *,
    base: Scenario | None = None,
    gap: float = 0.4,
    start_gap: float = 1.0,
    goal_gap: float = 1.5,
    k_rule: str = "smallest",
    radius_range: tuple[float, float] | None = None,
) -> Scenario:
    """A validated scenario: ``base`` (default ``cluttered_2d`` / ``sphere_world_3d``) with
    ``count`` random obstacles (module docstring); raises ``InputError`` if they do not fit.
    ``radius_range``: radii uniform in it (metres) instead of ``[0.03, 0.08] ρ_0``."""
    if base is None:
        if n not in _BASE:
            raise InputError("n", f"no default base scenario in {n} dimensions")
        base = load_scenario(_BASE[n])
    n = int(base.n)
    rng = np.random.default_rng(int(seed))
    rho0 = float(base.workspace.radius)
    q0 = np.asarray(base.workspace.center, float)
    start = q0 - 0.75 * rho0 * np.ones(n) / np.sqrt(n)
    goal = q0 + 0.65 * rho0 * np.ones(n) / np.sqrt(n)
    centers: list[np.ndarray] = []
    radii: list[float] = []
    # the placed balls as arrays (the gap test of an attempt is one vectorized comparison)
    C = np.empty((max(count, 1), n))
    Rr = np.empty(max(count, 1))
    for _ in range(2000 * max(count, 1)):
        if len(centers) == count:
            break
        c = q0 + rng.uniform(-0.8 * rho0, 0.8 * rho0, n)
        r = float(
            rng.uniform(0.03, 0.08) * rho0 if radius_range is None else rng.uniform(*radius_range)
        )
        if np.linalg.norm(c - q0) + r > 0.9 * rho0:
            continue
        if np.linalg.norm(c - start) < r + start_gap or np.linalg.norm(c - goal) < r + goal_gap:
            continue
        k = len(centers)
        if k and np.any(np.sqrt(np.sum((C[:k] - c) ** 2, axis=1)) < r + Rr[:k] + gap):
            continue
        C[k], Rr[k] = c, r
        centers.append(c)
        radii.append(r)
    if len(centers) < count:
        raise InputError("count", f"only {len(centers)} of {count} obstacles fit")
    return dataclasses.replace(
        base,
        name=f"random_{n}d_{count}_seed{seed}",
        obstacles=[Ball(center=c.tolist(), radius=r) for c, r in zip(centers, radii)],
        start=start.tolist(),
        goal=goal.tolist(),
        planner=dataclasses.replace(base.planner, k_rule=k_rule),
        seed=int(seed),
    ).validate()
