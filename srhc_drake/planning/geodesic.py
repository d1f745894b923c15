"""The geodesic planner: a grid cost-to-go over a world of any shape and the V it certifies.

The navigation function of :mod:`srhc_drake.planning.navigation` needs separated balls; this
planner needs only a certified clearance ``ĉ(x) = clearance(x) − error_bound_at(x)`` (a lower
bound of the distance ``d(x)`` from ``x`` to the complement of the free space ``P``), which
:class:`srhc_drake.world.World` and :class:`srhc_drake.world.map_world.MapWorld` give. The
mathematics and the proofs are in docs/geodesic_planner.md; in short:

Grid and graph. Nodes ``q = lo + h k`` on a grid of step ``h`` over the world's extent box, each
with the certified radius ``r_q = ĉ(q)`` (so ``B(q, r_q) ⊂ P``). An edge joins grid neighbours
(16-connected in 2-D: the 8 neighbours and the 8 knight moves; 26-connected in 3-D) when
``min(r_p, r_q) ≥ ‖p − q‖/2 + ρ``: every point of the segment is within ``‖p − q‖/2`` of an end,
and ``d`` is 1-Lipschitz, so the segment keeps ``ρ`` from the obstacles. The goal is one more
node (``r = ĉ(goal)``) joined to every node ``q`` with ``‖q − goal‖ < r_q`` (the segment lies in
``B(q, r_q)``). ``D(q)`` is the graph distance to the goal (Dijkstra,
``scipy.sparse.csgraph.dijkstra``; edge weights the Euclidean lengths), ``∞`` off the goal's
component.

The needed clearance ``ρ``: ``planner.path_clearance``, or automatically
``min(clearance_margin + spacing/2, 0.6 ρ*)`` with ``ρ*`` the widest-path (bottleneck) clearance
from the start to the goal, the largest ``ρ`` for which they are connected (a maximum spanning
forest grown by union–find until they meet). A world in which ``ρ*`` is below
``clearance_margin + h√n`` has no path of the needed clearance: :class:`PlanningError`.

The value function (:class:`GeodesicValue`)::

    V(x) = min { ‖x − q‖ + D(q) : q a node with ‖x − q‖ < r̄_q },    r̄_q = min(r_q, L),

``L`` the *reach* (a constant of the plan, ``max(eps_max, goal_tolerance) + 2 h √n``), ``V = ∞``
where no node qualifies. Its certified extrema over a sphere ``N = ∂B(x, ε)`` (or the closed ball)
are

    max_N V ≤ D(q) + ‖x − q‖ + ε      for any node q with ‖x − q‖ + ε < r̄_q,
    min_N V ≥ min_q ( dist(q, N) + D(q) ),   dist(q, N) = | ‖q − x‖ − ε |,

(the ball: ``max(‖q − x‖ − ε, 0)``), the minimum over *all* nodes; each with a rounding allowance
(docs/geodesic_planner.md). (19) is then ``UB_i − LB_{i−1} ≤ −γ(‖x_{i−1} − goal‖)``.

The reference path descends ``D`` (the Dijkstra tree) from the start's best node, and is then
shortcut greedily with segments whose sampled clearance bound ``min_k ĉ(z_k) − s/2`` (samples
``z_k`` a distance ``s`` apart) is at least ``ρ``. Waypoints are placed greedily along it
(:func:`plan_geodesic`), each the farthest path point within the spacing that satisfies (15) and
(16) with the inclusion margin and (19) with the certified bounds above; ``R_i = min(R_max,
ĉ(x_i) − clearance_margin)`` so ``B(x_i, R_i) ⊂ P`` ((14), (5)), and the segment
``[x_{i−1}, x_i]`` lies in that ball by (15).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.jit import kernel
from srhc_drake.planning.clearance_conditions import certified_clearance, segment_clearance_bound

if TYPE_CHECKING:
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld

__all__ = [
    "GeodesicField",
    "GeodesicValue",
    "build_field",
    "field_for_scenario",
    "geodesic_settings",
    "resample_path",
    "shortcut_path",
]

U = 2.0**-53
#: the most grid nodes the automatic resolution allows (2-D, 3-D)
MAX_NODES = {2: 120_000, 3: 150_000}


def _half_offsets(n: int) -> np.ndarray:
    """One of each pair ±o of the neighbour offsets: 16-connected in 2-D, 26-connected in 3-D."""
    if n == 2:
        return np.array([[1, 0], [0, 1], [1, 1], [1, -1], [2, 1], [1, 2], [2, -1], [1, -2]])
    out = []
    for o in np.ndindex(3, 3, 3):
        v = np.array(o) - 1
        if tuple(v) > (0, 0, 0):
            out.append(v)
    return np.array(out)


@kernel
def _bottleneck(src, dst, order, n_nodes, a, b):
    """Union–find over the edges in the given order (capacity descending) until ``a`` and ``b``
    are joined; returns the position in ``order`` of the joining edge, −1 if never."""
    parent = np.arange(n_nodes)
    for t in range(order.shape[0]):
        e = order[t]
        u = src[e]
        while parent[u] != u:
            parent[u] = parent[parent[u]]
            u = parent[u]
        v = dst[e]
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        if u != v:
            parent[u] = v
        ra = a
        while parent[ra] != ra:
            ra = parent[ra]
        rb = b
        while parent[rb] != rb:
            rb = parent[rb]
        if ra == rb:
            return t
    return -1


# ---------------------------------------------------------------------------------------------
@dataclass
class GeodesicValue:
    """``V(x) = min{‖x − q‖ + D(q) : ‖x − q‖ < r̄_q}`` over the grid nodes and the goal (module
    docstring), with certified bounds of its extrema over spheres and closed balls.

    The protocol the certificate uses (:func:`srhc_drake.planning.certificate.certify_domains`):
    ``value(X)``; ``sphere_max(c, ε, ball=False)`` and ``sphere_min(c, ε, ball=False)``, each
    ``(bound, found, point)``: a certified bound of the extremum over ``∂B(c, ε)`` (the closed
    ball with ``ball=True``), an attained value ``found = V(point)`` of a point of the set (so
    ``found ≤ max`` and ``found ≥ min``), and that point.
    """

    lo: np.ndarray  # grid origin (n,)
    h: float  # grid step
    dims: np.ndarray  # grid nodes per axis (n,)
    index: np.ndarray  # flat grid index -> node number, −1 for no node with finite D
    nodes: np.ndarray  # (M, n) node coordinates (the last one is the goal)
    D: np.ndarray  # (M,) cost to go, finite
    rbar: np.ndarray  # (M,) min(r_q, L)
    reach: float  # L
    goal: np.ndarray
    samples: int = field(default=0)

    @property
    def n(self) -> int:
        return int(self.lo.shape[0])

    def _box_offsets(self, radius: float) -> np.ndarray:
        k = int(math.ceil(radius / self.h)) + 1
        r = np.arange(-k, k + 1)
        return np.stack(np.meshgrid(*([r] * self.n), indexing="ij"), -1).reshape(-1, self.n)

    def _near(self, X: np.ndarray, radius: float):
        """Node numbers (m, K) of the grid nodes in a box around each point (−1: none)."""
        base = np.floor((X - self.lo) / self.h).astype(np.int64)
        off = self._box_offsets(radius)
        idx = base[:, None, :] + off[None]
        ok = np.all((idx >= 0) & (idx < self.dims), axis=2)
        flat = np.ravel_multi_index(tuple(np.clip(idx, 0, self.dims - 1).T), self.dims).T
        nodes = np.where(ok, self.index[flat], -1)
        return nodes

    def _candidates(self, X: np.ndarray, eps: np.ndarray):
        """(best D(q) + ‖x − q‖ over nodes with ‖x − q‖ + ε < r̄_q (rounding-safe), the node)."""
        out = np.full(len(X), np.inf)
        arg = np.full(len(X), -1, dtype=np.int64)
        goal_i = len(self.D) - 1
        for s in range(0, len(X), 512):
            Xs, es = X[s : s + 512], eps[s : s + 512]
            near = self._near(Xs, self.reach)
            near = np.concatenate([near, np.full((len(Xs), 1), goal_i)], axis=1)
            q = np.maximum(near, 0)
            dist = np.linalg.norm(self.nodes[q] - Xs[:, None, :], axis=2)
            slack = 8 * U * (dist + es[:, None] + np.abs(Xs).max(axis=1, keepdims=True) + 1.0)
            ok = (near >= 0) & (dist + es[:, None] + slack < self.rbar[q])
            val = np.where(ok, self.D[q] + dist, np.inf)
            j = np.argmin(val, axis=1)
            out[s : s + 512] = val[np.arange(len(Xs)), j]
            arg[s : s + 512] = np.where(np.isfinite(out[s : s + 512]), q[np.arange(len(Xs)), j], -1)
        return out, arg

    def value(self, X: npt.ArrayLike) -> np.ndarray:
        """V at the points (m, n) (∞ where no node qualifies)."""
        X = np.atleast_2d(np.asarray(X, float))
        # V's own definition: ‖x − q‖ < r̄_q, evaluated without the slack of the bounds
        out = np.full(len(X), np.inf)
        goal_i = len(self.D) - 1
        for s in range(0, len(X), 512):
            Xs = X[s : s + 512]
            near = np.concatenate(
                [self._near(Xs, self.reach), np.full((len(Xs), 1), goal_i)], axis=1
            )
            q = np.maximum(near, 0)
            dist = np.linalg.norm(self.nodes[q] - Xs[:, None, :], axis=2)
            ok = (near >= 0) & (dist < self.rbar[q])
            out[s : s + 512] = np.where(ok, self.D[q] + dist, np.inf).min(axis=1)
        return out

    def upper(self, X: np.ndarray, eps: npt.ArrayLike) -> np.ndarray:
        """Certified ``max`` of V over the closed balls ``B̄(x, ε)`` (so over the spheres):
        ``min_q D(q) + ‖x − q‖ + ε`` over the nodes with ``‖x − q‖ + ε < r̄_q``, with the
        rounding allowance; ∞ where none qualifies."""
        X = np.atleast_2d(np.asarray(X, float))
        e = np.broadcast_to(np.asarray(eps, float), (len(X),))
        best, _ = self._candidates(X, e)
        ub = best + e
        return ub + 16 * U * (np.abs(ub) + np.abs(X).max(axis=1) + 1.0)

    def lower(self, X: np.ndarray, eps: npt.ArrayLike, *, ball: bool = False) -> np.ndarray:
        """Certified ``min`` of V over the spheres ``S = ∂B(x, ε)`` (the closed balls with
        ``ball``): ``min dist(q, S) + D(q)`` over the nodes q that some point of S can use, those
        with ``dist(q, S) < r̄_q`` (kept with a rounding slack: more nodes only lower the
        minimum), less the rounding allowance; ∞ when there is none (V = ∞ on S)."""
        X = np.atleast_2d(np.asarray(X, float))
        e = np.broadcast_to(np.asarray(eps, float), (len(X),))
        out = np.empty(len(X))
        goal_i = len(self.D) - 1
        for i in range(len(X)):
            near = self._near(X[i][None], float(e[i]) + self.reach)[0]
            q = np.append(near[near >= 0], goal_i)
            r = np.linalg.norm(self.nodes[q] - X[i], axis=1)
            d = np.maximum(r - e[i], 0.0) if ball else np.abs(r - e[i])
            slack = 16 * U * (r + e[i] + np.abs(X[i]).max() + 1.0)
            v = np.where(d < self.rbar[q] + slack, d + self.D[q], np.inf)
            j = int(np.argmin(v))
            lb = v[j]
            out[i] = (
                lb - 16 * U * (lb + r[j] + e[i] + np.abs(X[i]).max() + 1.0)
                if np.isfinite(lb)
                else lb
            )
        return out

    def _sampled(self, c, eps, ball: bool):
        from srhc_drake.planning.navigation import default_sphere_samples, sampled_directions

        c = np.asarray(c, float)
        if eps <= 0:
            return c[None]
        D, _ = sampled_directions(self.n, self.samples or default_sphere_samples(self.n))
        pts = c + eps * D
        if ball:
            pts = np.vstack([c[None], c + 0.5 * eps * D, pts])
        return pts

    def sphere_max(
        self, c: npt.ArrayLike, eps: float, *, ball: bool = False
    ) -> tuple[float, float, np.ndarray]:
        """``(bound, found, point)`` of ``max V`` over ``∂B(c, ε)`` (closed ball: ``ball``)."""
        P = self._sampled(c, eps, ball)
        v = self.value(P)
        j = int(np.argmax(v))
        return float(self.upper(np.asarray(c, float)[None], eps)[0]), float(v[j]), P[j]

    def sphere_min(
        self, c: npt.ArrayLike, eps: float, *, ball: bool = False
    ) -> tuple[float, float, np.ndarray]:
        """``(bound, found, point)`` of ``min V`` over ``∂B(c, ε)`` (closed ball: ``ball``)."""
        P = self._sampled(c, eps, ball)
        v = self.value(P)
        j = int(np.argmin(v))
        return float(self.lower(np.asarray(c, float)[None], eps, ball=ball)[0]), float(v[j]), P[j]


# ---------------------------------------------------------------------------------------------
@dataclass
class GeodesicField:
    """The grid graph of a world at resolution ``h`` and clearance ``ρ``, its cost-to-go and V."""

    value: GeodesicValue
    h: float
    rho: float
    rho_star: float
    path_nodes: np.ndarray  # (k, n): the start's best node ... the goal, down the Dijkstra tree
    stats: dict


def auto_resolution(world: World | MapWorld, spacing: float) -> float:
    """``h = max((volume of the extent box / MAX_NODES)^(1/n), spacing/20)``."""
    lo, hi = world.extent()
    n = len(lo)
    vol = float(np.prod(hi - lo))
    return max((vol / MAX_NODES[n]) ** (1.0 / n), spacing / 20.0)


def build_field(
    world: World | MapWorld,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    h: float,
    rho: float | None = None,
    rho_cap: float,
    rho_floor: float,
    reach: float,
) -> GeodesicField:
    """The grid, the needed clearance ``ρ`` (given, or ``min(rho_cap, 0.6 ρ*)``), the cost to go
    and V (module docstring). ``PlanningError`` when the start or the goal has no node in view or
    no path keeps ``rho_floor``."""
    t0 = time.perf_counter()
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    lo, dims, G = _grid(world, h)
    r_all = certified_clearance(world, G)
    t_clear = time.perf_counter() - t0
    g = _free_graph(G, r_all, dims, h)
    ends = _endpoints(world, g, start, goal, reach, h)
    t1 = time.perf_counter()
    rho_star = _widest_path(g, ends, h)
    t_bottleneck = time.perf_counter() - t1
    if rho is None:
        rho = min(rho_cap, 0.6 * rho_star)
    if rho_star < rho_floor or rho > rho_star:
        raise PlanningError(
            f"the goal cannot be reached with the needed clearance: the widest path from the "
            f"start keeps {rho_star:.3g} from the obstacles, a plan needs "
            f"{max(rho_floor, rho if rho is not None else 0):.3g} (clearance_margin + "
            f"resolution·√n, or planner.path_clearance)",
            condition="path",
        )
    t2 = time.perf_counter()
    Dall, pred, n_edges = _cost_to_go(g, ends, rho)
    t_dijkstra = time.perf_counter() - t2
    finite = np.isfinite(Dall[: g.M]) & (g.r >= rho)
    path_nodes = _start_path(g, ends, Dall, pred, finite, goal)
    # V's nodes: the finite ones and the goal
    keep_nodes = np.nonzero(finite)[0]
    index = np.full(G.shape[0], -1, dtype=np.int64)
    flat_of = np.nonzero(g.flat_ok)[0]
    index[flat_of[keep_nodes]] = np.arange(keep_nodes.size)
    value = GeodesicValue(
        lo=lo,
        h=float(h),
        dims=dims,
        index=index,
        nodes=np.vstack([g.P[keep_nodes], goal[None]]),
        D=np.concatenate([Dall[keep_nodes], [0.0]]),
        rbar=np.concatenate([ends.reach_r[keep_nodes], [min(ends.rg, reach)]]),
        reach=float(reach),
        goal=goal.copy(),
    )
    stats = {
        "grid_nodes": int(G.shape[0]),
        "free_nodes": int(g.M),
        "value_nodes": int(keep_nodes.size + 1),
        "edges": n_edges,
        "seconds_clearance": t_clear,
        "seconds_bottleneck": t_bottleneck,
        "seconds_dijkstra": t_dijkstra,
        "seconds_field": time.perf_counter() - t0,
    }
    return GeodesicField(value, float(h), float(rho), rho_star, path_nodes, stats)


def _grid(world: World | MapWorld, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lo, dims, G)``: the corner, the node counts per axis and the nodes (row-major, "ij") of
    the grid of spacing ``h`` over the world's extent box. InputError on an unbounded world, a
    bad ``h`` or more than 4·10⁶ nodes."""
    lo, hi = world.extent()
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InputError("world", "the world is unbounded: give a workspace")
    n = lo.shape[0]
    if not (math.isfinite(h) and h > 0):
        raise InputError("planner.resolution", f"must be positive, got {h}")
    dims = np.floor((hi - lo) / h).astype(np.int64) + 1
    if int(np.prod(dims)) > 4_000_000:
        raise InputError(
            "planner.resolution",
            f"{h:g} gives {int(np.prod(dims))} grid nodes, more than 4e6: use a coarser one",
        )
    axes = [lo[k] + h * np.arange(dims[k]) for k in range(n)]
    G = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n)
    return lo, dims, G


@dataclass(frozen=True)
class _FreeGraph:
    """The grid graph of the free nodes: ``flat_ok`` (which grid nodes have a positive certified
    clearance), their points ``P`` (M, n) and clearances ``r``, and the edges between neighbours
    (``src``, ``dst`` numbered among the free nodes) with their lengths ``w`` and capacities
    ``cap`` = min(r_p, r_q) − |p − q|/2."""

    flat_ok: np.ndarray
    P: np.ndarray
    r: np.ndarray
    M: int
    src: np.ndarray
    dst: np.ndarray
    w: np.ndarray
    cap: np.ndarray


def _free_graph(G: np.ndarray, r_all: np.ndarray, dims: np.ndarray, h: float) -> _FreeGraph:
    """The :class:`_FreeGraph` of the grid nodes ``G`` (spacing ``h``, ``dims`` per axis) with
    certified clearances ``r_all``: every free node joined to its free neighbours of
    :func:`_half_offsets` (each edge once)."""
    n = G.shape[1]
    flat_ok = r_all > 0
    num = np.full(G.shape[0], -1, dtype=np.int64)
    num[flat_ok] = np.arange(int(flat_ok.sum()))
    r = r_all[flat_ok]
    grid_idx = np.stack(np.unravel_index(np.nonzero(flat_ok)[0], tuple(dims)), -1)
    src, dst, w, cap = [], [], [], []
    for o in _half_offsets(n):
        j = grid_idx + o
        ok = np.all((j >= 0) & (j < dims), axis=1)
        jf = np.ravel_multi_index(tuple(j[ok].T), tuple(dims))
        nb = num[jf]
        a = np.nonzero(ok)[0][nb >= 0]
        b = nb[nb >= 0]
        length = h * float(np.linalg.norm(o))
        src.append(a)
        dst.append(b)
        w.append(np.full(a.shape, length))
        cap.append(np.minimum(r[a], r[b]) - 0.5 * length * (1 + 1e-12))
    src_a, dst_a, w_a, cap_a = (np.concatenate(v) for v in (src, dst, w, cap))
    P = G[flat_ok]
    return _FreeGraph(flat_ok, P, r, P.shape[0], src_a, dst_a, w_a, cap_a)


@dataclass(frozen=True)
class _Endpoints:
    """How the goal (node M of the graph) and the start (node M + 1) join the free nodes: the
    nodes' reach min(r, reach) ``reach_r``, their distances ``dg``/``ds`` to the goal and the
    start, the nodes that see each (``gsel``, ``ssel``: distance below the reach), and the
    certified clearances ``rg``/``rs`` of the goal and the start."""

    reach_r: np.ndarray
    dg: np.ndarray
    ds: np.ndarray
    gsel: np.ndarray
    ssel: np.ndarray
    rg: float
    rs: float


def _endpoints(
    world: World | MapWorld,
    g: _FreeGraph,
    start: np.ndarray,
    goal: np.ndarray,
    reach: float,
    h: float,
) -> _Endpoints:
    """The :class:`_Endpoints` of ``start`` and ``goal``; PlanningError when either is not in the
    free space or sees no grid node."""
    reach_r = np.minimum(g.r, reach)
    dg = np.linalg.norm(g.P - goal, axis=1)
    ds = np.linalg.norm(g.P - start, axis=1)
    gsel = np.nonzero(dg < reach_r)[0]
    ssel = np.nonzero(ds < reach_r)[0]
    rg = float(certified_clearance(world, goal[None])[0])
    rs = float(certified_clearance(world, start[None])[0])
    if rs <= 0:
        raise PlanningError(
            f"the start {np.round(start, 4).tolist()} is not in the free space "
            f"(certified clearance {rs:.3g})",
            waypoint=0,
            condition="(14)",
        )
    if rg <= 0:
        raise PlanningError(
            f"the goal {np.round(goal, 4).tolist()} is not in the free space "
            f"(certified clearance {rg:.3g})",
            condition="(14)",
        )
    if gsel.size == 0 or ssel.size == 0:
        which = "goal" if gsel.size == 0 else "start"
        raise PlanningError(
            f"the {which} sees no grid node at resolution {h:g} (its clearance "
            f"{rg if which == 'goal' else rs:.3g}): use a finer planner.resolution",
            condition="path",
        )
    return _Endpoints(reach_r, dg, ds, gsel, ssel, rg, rs)


def _widest_path(g: _FreeGraph, ends: _Endpoints, h: float) -> float:
    """ρ*, the bottleneck clearance of the widest path from the start to the goal
    (:func:`_bottleneck` over the edges sorted by decreasing capacity, the endpoints' edges with
    the capacity of their node); PlanningError when no path joins them."""
    M = g.M
    bsrc = np.concatenate([g.src, ends.gsel, ends.ssel])
    bdst = np.concatenate([g.dst, np.full(ends.gsel.size, M), np.full(ends.ssel.size, M + 1)])
    bcap = np.concatenate([g.cap, g.r[ends.gsel], g.r[ends.ssel]])
    order = np.argsort(-bcap, kind="stable")
    t = _bottleneck(bsrc, bdst, order, M + 2, M, M + 1)
    if t < 0:
        raise PlanningError(
            "the goal cannot be reached from the start: no path through the free space "
            f"(grid resolution {h:g})",
            condition="path",
        )
    return float(bcap[order[t]])


def _cost_to_go(g: _FreeGraph, ends: _Endpoints, rho: float) -> tuple[np.ndarray, np.ndarray, int]:
    """``(D, predecessors, edges)``: Dijkstra's cost to go to the goal (node M) of every node in
    the graph at clearance ``rho`` (the edges with capacity ≥ ρ, goal edges from the nodes with
    r ≥ ρ), its shortest-path tree and the graph's number of edges."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    M = g.M
    keep = g.cap >= rho
    gk = ends.gsel[g.r[ends.gsel] >= rho]
    A = coo_matrix(
        (
            np.concatenate([g.w[keep], ends.dg[gk]]),
            (np.concatenate([g.src[keep], gk]), np.concatenate([g.dst[keep], np.full(gk.size, M)])),
        ),
        shape=(M + 1, M + 1),
    ).tocsr()
    goal_node: Any = M  # one source: the 1-D distances (scipy-stubs type only arrays)
    Dall, pred = dijkstra(A, directed=False, indices=goal_node, return_predecessors=True)
    return Dall, pred, int(keep.sum() + gk.size)


def _start_path(
    g: _FreeGraph,
    ends: _Endpoints,
    Dall: np.ndarray,
    pred: np.ndarray,
    finite: np.ndarray,
    goal: np.ndarray,
) -> np.ndarray:
    """The graph's path from the start to the goal: from the start's best node (min over the
    nodes that see it of |start − q| + D(q)) down the shortest-path tree; PlanningError when the
    start sees no node connected to the goal or the tree is broken."""
    M, ssel = g.M, ends.ssel
    sv = np.where(finite[ssel], ends.ds[ssel] + Dall[ssel], np.inf)
    if sv.size == 0 or not np.isfinite(sv.min()):
        raise PlanningError("the start sees no node connected to the goal", condition="path")
    q0 = int(ssel[int(np.argmin(sv))])
    chain = [q0]
    while chain[-1] != M:
        chain.append(int(pred[chain[-1]]))
        if chain[-1] < 0 or len(chain) > M + 2:
            raise PlanningError("broken cost-to-go tree", condition="path")
    return np.vstack([g.P[chain[:-1]], goal[None]])


def shortcut_path(
    world: World | MapWorld, points: np.ndarray, rho: float, step: float
) -> np.ndarray:
    """Greedy shortcut of a polyline: from each kept point the farthest later point joined by a
    segment of certified clearance ≥ ``rho`` (:func:`segment_clearance_bound`); the next point
    is always admitted (the graph's edges are certified)."""
    P = np.asarray(points, float)
    out = [P[0]]
    i = 0
    m = len(P)
    while i < m - 1:
        # exponential search for a failing j, then bisection
        good, step_j = i + 1, 1
        bad = None
        while True:
            j = min(m - 1, i + 2 * step_j)
            if j <= good:
                break
            if segment_clearance_bound(world, P[i], P[j], step)[0] >= rho:
                good, step_j = j, 2 * step_j
                if j == m - 1:
                    break
            else:
                bad = j
                break
        if bad is not None:
            while bad - good > 1:
                mid = (good + bad) // 2
                if segment_clearance_bound(world, P[i], P[mid], step)[0] >= rho:
                    good = mid
                else:
                    bad = mid
        out.append(P[good])
        i = good
    return np.array(out)


def resample_path(poly: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along a polyline at most ``step`` apart (its vertices kept) and their arc length."""
    pts = [poly[0]]
    for a, b in zip(poly[:-1], poly[1:]):
        L = float(np.linalg.norm(b - a))
        k = max(1, int(math.ceil(L / step)))
        t = np.arange(1, k + 1) / k
        pts.extend(a + t[:, None] * (b - a))
    P = np.array(pts)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    return P, arc


# ---------------------------------------------------------------------------------------------
def geodesic_settings(scenario: Scenario) -> dict:
    """The numbers of a geodesic plan of ``scenario``: resolution h, reach L, the bounds on ρ."""
    from srhc_drake.scenario.world_settings import scenario_world

    world = scenario_world(scenario)
    p = scenario.planner
    n = int(scenario.n)
    h = float(getattr(p, "resolution", 0.0) or 0.0) or auto_resolution(world, p.spacing)
    reach = max(p.eps_max, scenario.goal_tolerance) + 2 * h * math.sqrt(n)
    rho = float(getattr(p, "path_clearance", 0.0) or 0.0) or None
    return {
        "world": world,
        "h": h,
        "reach": reach,
        "rho": rho,
        "rho_cap": p.clearance_margin + 0.5 * p.spacing,
        "rho_floor": p.clearance_margin + h * math.sqrt(n),
    }


def field_for_scenario(
    scenario: Scenario, *, h: float | None = None, rho: float | None = None
) -> tuple[GeodesicField, World | MapWorld]:
    """``(GeodesicField, world)`` of ``scenario`` (a given ``h``/``rho`` overrides the settings:
    a plan read from a file rebuilds its V with its own)."""
    s = geodesic_settings(scenario)
    f = build_field(
        s["world"],
        scenario.start_array,
        scenario.goal_array,
        h=float(h) if h else s["h"],
        rho=float(rho) if rho else s["rho"],
        rho_cap=s["rho_cap"],
        rho_floor=s["rho_floor"],
        reach=max(scenario.planner.eps_max, scenario.goal_tolerance)
        + 2 * (float(h) if h else s["h"]) * math.sqrt(scenario.n),
    )
    return f, s["world"]
