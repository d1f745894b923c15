"""The batch engines' collision verdict against a :class:`~srhc_drake.world.World` of any shapes.

What is decided
---------------
Between two grid points x, y of a path (a step of length h of the continuous engine, or a piece
of a sampled period) the path is a Brownian bridge with covariance a = s² I. It collides if it
meets an obstacle O_j (inflated by the footprint radius ρ_f ≥ 0: the set {φ_j ≤ ρ_f}) or leaves
the workspace. For one convex O_j let p be its point nearest to the chord [x, y] and H the
plane through p normal to the segment joining p to the chord's nearest point: H supports O_j, and
both end points lie at least m_j = min over the chord of φ_j from H (the closest pair of two
convex sets). A path that enters O_j crosses H, whose bridge probability is
exp(−2 d d'/(s² h)) with d, d' ≥ m_j the end points' distances to H (the half-plane formula of
:mod:`srhc_drake.engine.sampled`), so

    P[hit O_j] ≤ exp(−2 m_j² / (s² h)),

and by the union bound P[collision] ≤ min(1, Σ_j exp(−2 L_j²/(s² h)) + P_W) with L_j ≤ m_j:
L_j = min(φ_j(x), φ_j(y)) − ‖y − x‖/2 (every chord point lies within ‖y − x‖/2 of an end point
and φ_j is 1-Lipschitz), refined where it is small (L_j < 3 s√h) by a golden-section search for
the minimum of the convex t ↦ φ_j(x + t(y − x)) (the smallest value seen, less the final bracket
times ‖y − x‖). Each L_j is further lowered by the world's clearance error bound, and an end point
with φ_j ≤ that bound counts as a collision (P = 1): a point inside any shape is a collision.
The workspace: a box or polygon is the intersection of the half-planes of its faces; leaving it
crosses one of them, each with the exact half-plane probability exp(−2 d d'/(s² h)) (d, d' the
end points' distances to the face plane); a ball workspace uses the radial distances (the
tangent-plane approximation of the engines, slightly low by the boundary's curvature). One
uniform U < P decides the step. The result never understates the hit probability of the union
(conservative), for worlds whose obstacles are convex: every shape of :mod:`srhc_drake.world`
is.

Cost: a step whose chord keeps L = c(x_ref) − ε − max(‖x − x_ref‖, ‖y − x_ref‖) from every
obstacle (c the world's clearance at a reference point x_ref, ε its error bound) with
2 L²/(s² h) > 69 + log(m + f) (m obstacles, f workspace faces) has P ≤ e⁻⁶⁹ ≈ 10⁻³⁰ and is
not drawn: the neglected probability is at most 10⁻³⁰ per step. Otherwise x_ref moves to x (one
clearance query through the world's spatial index) and the test is repeated; only a step that
still fails it evaluates every obstacle. A path of a certified plan keeps its outer spheres
inside the free space, so the full test is rare.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from srhc_drake.core.jit import kernel
from srhc_drake.world.clearance import nearest_obstacle, shape_signed_distance

if TYPE_CHECKING:
    from srhc_drake.world.clearance import World
    from srhc_drake.world.map_world import MapWorld
    from srhc_drake.world.padded import PaddedWorld

__all__ = ["WorldArrays", "world_arrays", "no_world_arrays", "Q_SKIP"]

#: the exponent below which a step's collision bound is not drawn (e^-69 ≈ 1e-30)
Q_SKIP = 69.0
_GOLDEN = 0.6180339887498949
_GOLDEN_ITERS = 60  # bracket 0.618^60 ≈ 3e-13 of the chord

WS_NONE, WS_FACES, WS_BALL = 0, 1, 2


class WorldArrays:
    """The arrays of a world as the engine kernels take them (one by one, never in a tuple)."""

    def __init__(self, world: World | MapWorld | PaddedWorld | None = None, footprint: float = 0.0):
        if world is None:
            self.kinds = np.zeros(0, dtype=np.int64)
            self.starts = np.zeros(0, dtype=np.int64)
            self.P = np.zeros(1)
            self.items = np.zeros(0, dtype=np.int64)
            self.ws_kind = -1
            self.ws_P = np.zeros(1)
            self.glo = np.zeros(3)
            self.gh = np.ones(3)
            self.gdims = np.ones(3, dtype=np.int64)
            self.cstart = np.zeros(2, dtype=np.int64)
            self.citems = np.zeros(0, dtype=np.int64)
            self.use_grid = False
            self.err = 0.0
            self.faces = np.zeros((0, 4))
            self.ws_mode = WS_NONE
            self.ws_ball = np.zeros(4)
            self.logm = 0.0
            self.footprint = 0.0
            return
        from srhc_drake.world.padded import PaddedWorld

        base: Any = world
        if isinstance(world, PaddedWorld):  # a padded world: its base, inflated by the pad too
            base, footprint = world.base, float(footprint) + world.pad
        w = _as_shape_world(base)
        self.kinds, self.starts, self.P = w._kinds, w._starts, w._P
        self.items = w._all
        self.ws_kind, self.ws_P = int(w._ws_kind), w._ws_P
        self.glo, self.gh, self.gdims = w._glo, w._gh, w._gdims
        self.cstart, self.citems, self.use_grid = w._cstart, w._citems, bool(w._use_grid)
        e = float(w.error_bound)
        self.err = e if math.isfinite(e) else 1e-9
        self.faces, self.ws_mode, self.ws_ball = _workspace_faces(w.workspace)
        self.logm = math.log(len(w.obstacles) + self.faces.shape[0] + 1.0)
        self.footprint = float(footprint)
        self.world = w

    def args(self) -> tuple:
        """The kernel arguments, in the order of the kernels' signatures."""
        return (
            self.kinds,
            self.starts,
            self.P,
            self.items,
            np.int64(self.ws_kind),
            self.ws_P,
            self.glo,
            self.gh,
            self.gdims,
            self.cstart,
            self.citems,
            self.use_grid,
            float(self.err),
            self.faces,
            np.int64(self.ws_mode),
            self.ws_ball,
            float(self.logm),
            float(self.footprint),
        )


def _as_shape_world(world):
    """A :class:`World` of shapes: itself, or for an occupancy map its occupied cells as boxes."""
    from srhc_drake.world.clearance import World

    if isinstance(world, World):
        return world
    obstacles = getattr(world, "obstacles", None)
    if obstacles is None:
        from srhc_drake.core.errors import InputError

        raise InputError("world", f"is not a world of shapes: {type(world).__name__}")
    return World(tuple(obstacles), getattr(world, "workspace", None), dim=world.dim)


def _workspace_faces(ws):
    """(faces (f, 4): unit outward normal ν (3) and offset β, inside ν·x ≤ β; mode; ball)."""
    from srhc_drake.world.shapes import BallWorkspace, BoxWorkspace, PolygonWorkspace

    ball = np.zeros(4)
    if ws is None:
        return np.zeros((0, 4)), WS_NONE, ball
    if isinstance(ws, BallWorkspace):
        ball[: ws.center.shape[0]] = ws.center
        ball[3] = ws.radius
        return np.zeros((0, 4)), WS_BALL, ball
    rows = []
    if isinstance(ws, BoxWorkspace):
        n = ws.center.shape[0]
        Rm = np.eye(n) if ws.rotation is None else np.asarray(ws.rotation, float)
        for k in range(n):
            for sgn in (1.0, -1.0):
                nu = sgn * Rm[:, k]
                beta = float(nu @ ws.center) + 0.5 * float(ws.size[k])
                rows.append(list(nu) + [0.0] * (3 - n) + [beta])
    elif isinstance(ws, PolygonWorkspace):
        V = ws.vertices
        m = V.shape[0]
        for i in range(m):
            p, q = V[i], V[(i + 1) % m]
            e = q - p
            nu = np.array([e[1], -e[0]]) / math.hypot(e[0], e[1])  # outward for CCW
            rows.append([nu[0], nu[1], 0.0, float(nu @ p)])
    else:  # pragma: no cover - the workspaces of srhc_drake.world.shapes are the three above
        from srhc_drake.core.errors import InputError

        raise InputError("workspace", f"unsupported workspace {type(ws).__name__}")
    return np.ascontiguousarray(np.array(rows, dtype=float)), WS_FACES, ball


def world_arrays(
    world: World | MapWorld | PaddedWorld | None, footprint: float = 0.0
) -> WorldArrays:
    """The engine arrays of ``world`` (a :class:`~srhc_drake.world.World`, a map world, or one of
    them padded: its base with the pad added to ``footprint``)."""
    return WorldArrays(world, footprint)


def no_world_arrays() -> WorldArrays:
    """Placeholder arrays for the ball path (never read)."""
    return WorldArrays(None)


# ------------------------------------------------------------------ kernels
@kernel(inline=True)
def world_clearance3(
    n3, x0, x1, x2, wk, wst, wP, wall, wsk, wsP, glo, gh, gdims, cst, cit, wgrid, wfp
):
    """min(gap_O, gap_W) at x (the World's clearance, through its spatial index) less the
    footprint radius."""
    if wsk >= 0:
        gw = -shape_signed_distance(wsk, wsP, 0, n3, x0, x1, x2)
    else:
        gw = math.inf
    cell = -1
    if wgrid:
        k0 = np.floor((x0 - glo[0]) / gh[0])
        k1 = np.floor((x1 - glo[1]) / gh[1])
        k2 = np.floor((x2 - glo[2]) / gh[2]) if n3 else 0.0
        if 0.0 <= k0 < gdims[0] and 0.0 <= k1 < gdims[1] and 0.0 <= k2 < gdims[2]:
            cell = (int(k0) * gdims[1] + int(k1)) * gdims[2] + int(k2)
    if cell >= 0:
        v, _ = nearest_obstacle(wk, wst, wP, cit, cst[cell], cst[cell + 1], n3, x0, x1, x2)
    else:
        v, _ = nearest_obstacle(wk, wst, wP, wall, 0, wall.shape[0], n3, x0, x1, x2)
    return min(v, gw) - wfp


@kernel
def _chord_min(kind, P, o, n3, x0, x1, x2, d0, d1, d2, ell):
    """A lower bound of min over t ∈ [0, 1] of φ(x + t d) for a convex shape: golden section on
    the convex function, the smallest value seen less the final bracket times ‖d‖."""
    a = 0.0
    b = 1.0
    c = b - _GOLDEN * (b - a)
    e = a + _GOLDEN * (b - a)
    fc = shape_signed_distance(kind, P, o, n3, x0 + c * d0, x1 + c * d1, x2 + c * d2)
    fe = shape_signed_distance(kind, P, o, n3, x0 + e * d0, x1 + e * d1, x2 + e * d2)
    for _ in range(_GOLDEN_ITERS):
        if fc <= fe:
            b = e
            e = c
            fe = fc
            c = b - _GOLDEN * (b - a)
            fc = shape_signed_distance(kind, P, o, n3, x0 + c * d0, x1 + c * d1, x2 + c * d2)
        else:
            a = c
            c = e
            fc = fe
            e = a + _GOLDEN * (b - a)
            fe = shape_signed_distance(kind, P, o, n3, x0 + e * d0, x1 + e * d1, x2 + e * d2)
    best = min(fc, fe)
    return best - (b - a) * ell


@kernel
def chord_hit_bound(
    n3, x0, x1, x2, y0, y1, y2, s2h, wk, wst, wP, wsk, wsP, werr, wfaces, wsmode, wball, wfp
):
    """The bound min(1, Σ_j exp(−2 L_j²/(s² h)) + P_W) on the probability that the bridge from x
    to y over h (s2h = s² h) meets an obstacle inflated by the footprint or leaves the workspace
    (module docstring); 1 when an end point is inside."""
    d0 = y0 - x0
    d1 = y1 - x1
    d2 = y2 - x2 if n3 else 0.0
    ell = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    sh3 = 3.0 * math.sqrt(s2h)
    tot = 0.0
    for j in range(wk.shape[0]):
        p0 = shape_signed_distance(wk[j], wP, wst[j], n3, x0, x1, x2) - wfp - werr
        p1 = shape_signed_distance(wk[j], wP, wst[j], n3, y0, y1, y2) - wfp - werr
        if p0 <= 0.0 or p1 <= 0.0:
            return 1.0
        L = min(p0, p1) - 0.5 * ell
        if L < sh3:
            L = _chord_min(wk[j], wP, wst[j], n3, x0, x1, x2, d0, d1, d2, ell) - wfp - werr
            if L <= 0.0:
                return 1.0
        q = 2.0 * L * L / s2h
        if q < 745.0:
            tot += math.exp(-q)
    if wsmode == WS_FACES:
        for f in range(wfaces.shape[0]):
            g0 = wfaces[f, 3] - wfaces[f, 0] * x0 - wfaces[f, 1] * x1 - wfaces[f, 2] * x2
            g1 = wfaces[f, 3] - wfaces[f, 0] * y0 - wfaces[f, 1] * y1 - wfaces[f, 2] * y2
            g0 -= wfp + werr
            g1 -= wfp + werr
            if g0 <= 0.0 or g1 <= 0.0:
                return 1.0
            q = 2.0 * g0 * g1 / s2h
            if q < 745.0:
                tot += math.exp(-q)
    elif wsmode == WS_BALL:
        e0 = x0 - wball[0]
        e1 = x1 - wball[1]
        e2 = x2 - wball[2] if n3 else 0.0
        g0 = wball[3] - math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - wfp - werr
        e0 = y0 - wball[0]
        e1 = y1 - wball[1]
        e2 = y2 - wball[2] if n3 else 0.0
        g1 = wball[3] - math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - wfp - werr
        if g0 <= 0.0 or g1 <= 0.0:
            return 1.0
        q = 2.0 * g0 * g1 / s2h
        if q < 745.0:
            tot += math.exp(-q)
    return min(tot, 1.0)


@kernel(inline=True)
def chord_skips(cref, werr, logm, n3, x0, x1, x2, y0, y1, y2, r0, r1, r2, s2h):
    """True when the chord [x, y] keeps L = cref − ε − max(‖x − x_ref‖, ‖y − x_ref‖) > 0 with
    2 L²/(s² h) > Q_SKIP + log(m + f): its collision bound is below e^-69 (module docstring)."""
    a0 = x0 - r0
    a1 = x1 - r1
    a2 = x2 - r2 if n3 else 0.0
    b0 = y0 - r0
    b1 = y1 - r1
    b2 = y2 - r2 if n3 else 0.0
    da = a0 * a0 + a1 * a1 + a2 * a2
    db = b0 * b0 + b1 * b1 + b2 * b2
    L = cref - werr - math.sqrt(max(da, db))
    return L > 0.0 and 2.0 * L * L > (Q_SKIP + logm) * s2h


@kernel(inline=True)
def world_gaps3(n3, x0, x1, x2, wk, wst, wP, wall, wsk, wsP, glo, gh, gdims, cst, cit, wgrid, wfp):
    """(gap_O, gap_W) at x less the footprint radius: the obstacle part (through the spatial
    index) and the workspace part of the World's clearance, each ``world_clearance3``'s terms."""
    if wsk >= 0:
        gw = -shape_signed_distance(wsk, wsP, 0, n3, x0, x1, x2)
    else:
        gw = math.inf
    cell = -1
    if wgrid:
        k0 = np.floor((x0 - glo[0]) / gh[0])
        k1 = np.floor((x1 - glo[1]) / gh[1])
        k2 = np.floor((x2 - glo[2]) / gh[2]) if n3 else 0.0
        if 0.0 <= k0 < gdims[0] and 0.0 <= k1 < gdims[1] and 0.0 <= k2 < gdims[2]:
            cell = (int(k0) * gdims[1] + int(k1)) * gdims[2] + int(k2)
    if cell >= 0:
        v, _ = nearest_obstacle(wk, wst, wP, cit, cst[cell], cst[cell + 1], n3, x0, x1, x2)
    else:
        v, _ = nearest_obstacle(wk, wst, wP, wall, 0, wall.shape[0], n3, x0, x1, x2)
    return v - wfp, gw - wfp


@kernel(inline=True)
def piece_hit_bound(
    xa, xb, s2h, xr, cref, wk, wst, wP, wsk, wsP, werr, wfaces, wsmode, wball, wlogm, wfp
):
    """The collision bound of the bridge from xa to xb (n-vectors, s2h = s² h) against the World
    for the sampled engine: 0 when the chord keeps the skip distance from the reference point xr
    whose footprint-reduced clearance is ``cref`` (``chord_skips``: the bound is below e^-69),
    else ``chord_hit_bound`` (module docstring)."""
    n3 = xa.shape[0] == 3
    a2 = xa[2] if n3 else 0.0
    b2 = xb[2] if n3 else 0.0
    r2 = xr[2] if n3 else 0.0
    if chord_skips(
        cref, werr, wlogm, n3, xa[0], xa[1], a2, xb[0], xb[1], b2, xr[0], xr[1], r2, s2h
    ):
        return 0.0
    return chord_hit_bound(
        n3, xa[0], xa[1], a2, xb[0], xb[1], b2, s2h, wk, wst, wP, wsk, wsP, werr, wfaces, wsmode,
        wball, wfp,
    )  # fmt: skip
