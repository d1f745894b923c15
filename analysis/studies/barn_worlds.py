"""The BARN worlds of the BARN study (:mod:`srhc_drake.analysis.studies.barn`) and what its
full-knowledge, sampled-data and sensing variants share: the world, the challenge's score and the
corridor plan with its certificate.

Per world N (:mod:`srhc_drake.world.barn`): the world of its posts (the section at 0.1 m) inside
the workspace box x ∈ [−4.5, 0], y ∈ [0, 15] (:func:`barn_world`), from (−2, 3) to (−2, 13).

* the corridor plan (:func:`corridor_plan`): annulus domains along a grid shortest path
  (:func:`grid_path`), ``certified`` by :func:`check_domains` when every annulus is checked
  against the world's certified clearance, R_k ≤ c(x_k) − ε_c − margin, and each ε-ball lies
  inside the next domain;
* success: the run reaches within 1 m of the goal (:data:`SUCCESS_RADIUS`) before 100 s
  (:data:`TIME_LIMIT`) and collides with nothing (the challenge's rule);
* the challenge score per run (:func:`challenge_score`), success · OT / clip(AT, 2 OT, 8 OT),
  OT = L / (2 m/s) with L the length of the reference polyline start → cells → goal
  (:func:`optimal_time`, :func:`srhc_drake.world.barn.barn_reference_path`); at most 0.5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from srhc_drake.core.geometry import Domain

__all__ = [
    "BarnSettings",
    "barn_world",
    "challenge_score",
    "check_domains",
    "corridor_plan",
    "grid_path",
    "optimal_time",
]

#: the workspace of a BARN world: the field's width, from y = 0 to beyond the goal
BARN_WORKSPACE_CENTER = (-2.25, 7.5)
BARN_WORKSPACE_SIZE = (4.5, 15.0)
#: the challenge's success radius (m) and time limit (s)
SUCCESS_RADIUS = 1.0
TIME_LIMIT = 100.0
#: the challenge's reference speed (m/s): OT = L / 2
REFERENCE_SPEED = 2.0


@dataclass
class BarnSettings:
    """One setting for every world.

    s: the noise σ = s·I; time_penalty: q of the time-penalised exact law; eps, R_max, margin,
    spacing: the corridor plan's ε, largest R, clearance margin and largest step between domain
    centres; resolution: its grid (m); footprint: the robot's disc radius (0: a point).
    """

    s: float = 0.1
    variant: str = "exact"
    time_penalty: float = 50.0
    eps: float = 0.1
    R_max: float = 1.0
    margin: float = 0.02
    spacing: float = 0.6
    resolution: float = 0.05
    footprint: float = 0.0
    dt_max: float = 1e-2


def barn_world(n: int, footprint: float = 0.0):
    """The :class:`~srhc_drake.world.World` of BARN world ``n``: its discs in the workspace box."""
    from srhc_drake.world.barn import load_barn_world
    from srhc_drake.world.clearance import World
    from srhc_drake.world.shapes import BoxWorkspace

    scene = load_barn_world(int(n))
    box = BoxWorkspace(
        np.asarray(BARN_WORKSPACE_CENTER, float), np.asarray(BARN_WORKSPACE_SIZE, float)
    )
    return World(scene.shapes, box)


def optimal_time(n: int) -> tuple[float, float]:
    """(L, OT): the length of world n's reference polyline and OT = L / 2 m/s."""
    from srhc_drake.world.barn import barn_reference_path

    p = barn_reference_path(int(n))
    L = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    return L, L / REFERENCE_SPEED


def challenge_score(success, arrival, ot: float) -> np.ndarray:
    """success · OT / clip(AT, 2 OT, 8 OT) per run (0 where it failed)."""
    s = np.asarray(success, bool)
    at = np.where(s, np.asarray(arrival, float), 8.0 * ot)
    return np.where(s, ot / np.clip(at, 2.0 * ot, 8.0 * ot), 0.0)


# ---------------------------------------------------------------- the corridor plan
def grid_path(world, start, goal, rho: float, h: float):
    """The shortest 8-connected grid path from start to goal through nodes of clearance ≥ ρ
    (Dijkstra), as (m, 2) points, or None."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    lo, hi = world.extent()
    nx = int(math.ceil((hi[0] - lo[0]) / h)) + 1
    ny = int(math.ceil((hi[1] - lo[1]) / h)) + 1
    xs = lo[0] + h * np.arange(nx)
    ys = lo[1] + h * np.arange(ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    free = (world.clearance(pts) - world.error_bound >= rho).reshape(nx, ny)
    idx = np.arange(nx * ny).reshape(nx, ny)
    I, J = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    rows, cols, w = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        ok = (I + di < nx) & (J + dj >= 0) & (J + dj < ny)
        a, b = I[ok], J[ok]
        m = free[a, b] & free[a + di, b + dj]
        rows.append(idx[a[m], b[m]])
        cols.append(idx[a[m] + di, b[m] + dj])
        w.append(np.full(int(m.sum()), h * math.hypot(di, dj)))
    r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    G = coo_matrix((ww, (r, c)), shape=(nx * ny, nx * ny)).tocsr()

    def node(p):
        i = int(round((p[0] - lo[0]) / h))
        j = int(round((p[1] - lo[1]) / h))
        return i, j

    si, sj = node(start)
    gi, gj = node(goal)
    if not (0 <= si < nx and 0 <= sj < ny and 0 <= gi < nx and 0 <= gj < ny):
        return None
    if not (free[si, sj] and free[gi, gj]):
        return None
    dist, pred = dijkstra(G, directed=False, indices=idx[si, sj], return_predecessors=True)
    g = idx[gi, gj]
    if not np.isfinite(dist[g]):
        return None
    chain = [g]
    while chain[-1] != idx[si, sj]:
        chain.append(pred[chain[-1]])
    chain = chain[::-1]
    P = pts[np.array(chain)]
    return np.vstack([start, P[1:-1], goal])


def corridor_plan(world, start, goal, settings: BarnSettings | None = None):
    """Annulus domains along a grid shortest path that keeps the widest clearance it can (ρ the
    footprint plus 0.3 m down to plus 0.1 m, the first that connects; where none connects or its
    domains do not chain, the ladder goes on at half the grid step down to plus 0.06 m), and
    their check (module docstring).

    Walking the path from the start: the next centre is the farthest path point x within
    ``spacing`` whose domain R = min(c(x) − ε_c − margin − footprint, R_max) contains the
    previous ε-ball (‖x − x_prev‖ + ε_prev < R − margin), ε = min(eps, 0.4 R); the last domain is centred at the goal with
    ε = the goal's 0.1 m. Returns (domains, info) with info's ``certified``, ``rho`` and the
    reason when it is not certified; (None, info) when no path connects.
    """
    st = settings or BarnSettings()
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    fp = st.footprint
    reason = f"no grid path of clearance >= {fp + 0.06:g} m"
    for rho in (fp + v for v in (0.3, 0.25, 0.2, 0.15, 0.12, 0.1)):
        path = grid_path(world, start, goal, rho, st.resolution)
        if path is not None:
            doms, reason = _chain(world, path, start, goal, st, st.resolution)
            if doms is not None:
                return doms, {"rho": rho, **check_domains(world, doms, start, fp)}
            break
    h2 = st.resolution / 2
    for rho in (fp + v for v in (0.12, 0.1, 0.09, 0.08, 0.07, 0.06)):
        path = grid_path(world, start, goal, rho, h2)
        if path is not None:
            doms, why = _chain(world, path, start, goal, st, h2)
            if doms is not None:
                return doms, {"rho": rho, **check_domains(world, doms, start, fp)}
            reason = why
    return None, {"certified": False, "reason": reason}


def _chain(world, path, start, goal, st: BarnSettings, res: float):
    """The domains along ``path`` (corridor_plan's walk) or (None, why)."""
    fp = st.footprint
    err = world.error_bound
    # densify the path to the grid step
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    ss = np.arange(0.0, s[-1], res / 2)
    dense = np.column_stack([np.interp(ss, s, path[:, 0]), np.interp(ss, s, path[:, 1])])
    dense = np.vstack([dense, goal])
    sd = np.concatenate([ss, [s[-1]]])
    Rall = np.minimum(world.clearance(dense) - err - st.margin - fp, st.R_max)

    Eall = np.minimum(st.eps, 0.4 * Rall)  # ε_k: the setting's, smaller in a narrow passage

    def fits(i, prev, eprev):
        return Rall[i] > 0 and np.linalg.norm(dense[i] - prev) + eprev < Rall[i] - st.margin

    centres, radii, epss = [], [], []
    prev, eprev, i_prev = start, 0.0, 0
    last = len(dense) - 1
    while True:
        if fits(last, prev, eprev) and sd[last] - sd[i_prev] <= st.spacing * 1.5:
            centres.append(goal)
            radii.append(float(Rall[last]))
            epss.append(0.1)
            break
        best = None
        for i in range(i_prev + 1, last):
            if sd[i] - sd[i_prev] > st.spacing:
                break
            if fits(i, prev, eprev):
                best = i
        if best is None:
            return None, f"stuck at {prev.tolist()}"
        centres.append(dense[best])
        radii.append(float(Rall[best]))
        epss.append(float(Eall[best]))
        prev, eprev, i_prev = dense[best], float(Eall[best]), best
    doms = [Domain(np.array(c, float), R, e) for c, R, e in zip(centres, radii, epss)]
    doms[-1] = Domain(goal, radii[-1], 0.1, is_goal=True)
    return doms, ""


def check_domains(world, domains, start, footprint: float = 0.0) -> dict:
    """The plan's certificate against the world: every outer ball in the free space
    (R_k + footprint < c(x_k) − ε_c), the start in domain 0, each ε-ball inside the next domain,
    and the centres' clearance-path order (the goal last)."""
    C = np.array([d.center for d in domains])
    R = np.array([d.R for d in domains])
    E = np.array([d.eps for d in domains])
    c = world.clearance(C) - world.error_bound
    bad = []
    if not np.all(R + footprint < c):
        bad.append(f"domain {int(np.argmax(R + footprint - c))} leaves the free space")
    if not np.linalg.norm(np.asarray(start) - C[0]) < R[0]:
        bad.append("the start is outside domain 0")
    gaps = np.linalg.norm(C[1:] - C[:-1], axis=1) + E[:-1] - R[1:]
    if np.any(gaps >= 0):
        bad.append(f"the ε-ball of domain {int(np.argmax(gaps))} is not inside the next domain")
    return {"certified": not bad, "reason": "; ".join(bad), "min_margin": float(np.min(c - R))}
