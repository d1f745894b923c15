"""Meshcat visualization of a navigation run: scene, domains, robot, trajectory, HTML replay.

:class:`NavigationVisualizer` is a ``LeafSystem`` with input ports ``x`` (the robot state) and
``plan`` (the planner's :class:`~srhc_drake.planning.plan_sources.Horizon`). It draws, on a
``pydrake.geometry.Meshcat``:

* the workspace boundary ∂W (a circle; three great circles in 3-D) and the obstacles O (paper
  Section II); for a world scenario (shapes, scene file, occupancy map) the world's true shapes
  and workspace outline instead (:func:`srhc_drake.viz.meshcat_world.draw_world_meshcat`),
* every waypoint x_i with its ε_i circle (red, the target N_i) and R_i circle (grey, N_i^c), as
  they are planned by the receding horizon (paper Fig. 1),
* the active domain highlighted (thick blue ε and R circles),
* the robot (a sphere at the steered point) and the trajectory so far (a polyline),
* with a ``body`` (a vehicle drawing of :mod:`srhc_drake.robots.bodies`), the vehicle itself at the
  pose read on the extra input port ``pose`` (e.g. the unicycle's disc and heading),
* with sensing (``sensing.radius`` ρ > 0, docs/sensing.md): unknown obstacles faint and known
  ones solid (the known set is recomputed from the reached ε-balls of the published horizon by
  :class:`srhc_drake.planning.sensing.Sensing`, the planner's own rule), the sensing circle (sphere in
  3-D) of radius ρ around the robot, and the plan changing live: domains of a window that a
  replan dropped before they became active are hidden,

and updates them ``update_rate`` times per simulated second (a periodic publish event, plus a
forced publish at initialization). Meshcat has no circle primitive: in 2-D circles are
``SetLine`` polylines of ``CIRCLE_POINTS`` vertices and obstacles are thin cylinders (disks); in
3-D the domain spheres and obstacles are translucent ``Sphere`` s. The 2-D scene lies in the world
x–z plane, (x₁, x₂) ↦ (x₁, 0, x₂), viewed by Meshcat's orthographic 2-D render mode.

Recording: between :meth:`start_recording` and :meth:`stop_recording` the robot's transform and the
visibility of the highlight of each domain are stored in a Meshcat animation (``StartRecording``;
``SetTransform``/``SetProperty`` with ``time_in_recording``); Meshcat animations cannot change
geometry, so the replay's path is ``PATH_PIECES`` polylines, each made visible at the time the
robot reaches it, and the robot is put at the run's last state at its last time (not left at the
last periodic publish, short of the goal).
:meth:`save_html` writes ``Meshcat.StaticHtml()``: a self-contained replay page.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import LeafSystem

from srhc_drake.core.errors import InputError

if TYPE_CHECKING:
    from pydrake.geometry import Rgba

    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.plan_sources import Horizon
    from srhc_drake.robots.bodies import QuadrotorBody, UnicycleBody
    from srhc_drake.scenario.model import Scenario

__all__ = ["DeferredMeshcat", "NavigationVisualizer", "circle_vertices", "quiet_meshcat", "ROOT"]

ROOT = "/srhc"
CIRCLE_POINTS = 96
#: polylines of the replay's path, each shown from the time it is reached (stop_recording)
PATH_PIECES = 120

_WORKSPACE = Rgba(0.15, 0.15, 0.15, 1.0)
_OBSTACLE = Rgba(0.35, 0.35, 0.38, 1.0)
_EPS = Rgba(0.85, 0.1, 0.1, 1.0)
_R = Rgba(0.45, 0.45, 0.45, 1.0)
_ACTIVE = Rgba(0.1, 0.35, 0.95, 1.0)
_GOAL = Rgba(0.1, 0.3, 0.95, 1.0)
_ROBOT = Rgba(0.05, 0.25, 0.85, 1.0)
_TRAJ = Rgba(0.1, 0.4, 0.95, 1.0)
_SAMPLES = Rgba(0.95, 0.55, 0.05, 1.0)
_UNKNOWN = Rgba(0.35, 0.35, 0.38, 0.15)
_SENSING = Rgba(0.1, 0.6, 0.3, 1.0)


def quiet_meshcat() -> Meshcat:
    """A ``Meshcat`` bound to localhost without Drake's "Meshcat listening" INFO line."""
    import logging

    from pydrake.geometry import MeshcatParams

    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(max(level, logging.WARNING))
    try:
        return Meshcat(MeshcatParams(host="localhost"))
    finally:
        logger.setLevel(level)


class DeferredMeshcat:
    """Stands in for a ``pydrake.geometry.Meshcat`` and starts no server while a run goes.

    Every call (``SetObject``, ``SetLine``, ``SetTransform``, ``SetProperty``, ``StartRecording``,
    ...) is recorded with copies of its array arguments; :meth:`StaticHtml` replays the calls, in
    order, into a Meshcat made for that moment (:func:`quiet_meshcat`, localhost, no INFO line),
    returns its self-contained page and lets it go. ``srhc run`` without ``--meshcat`` uses it,
    so the HTML replay is written without a live server during the run.
    """

    def __init__(self):
        self._calls: list[tuple[str, tuple, dict]] = []

    def __getattr__(self, name: str) -> Callable[..., None]:
        if name.startswith("_"):
            raise AttributeError(name)
        if name in ("web_url", "port"):
            raise AttributeError(f"a DeferredMeshcat serves nothing (no {name})")

        def record(*args, **kwargs):
            args = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
            self._calls.append((name, args, kwargs))

        return record

    def StaticHtml(self) -> str:  # noqa: N802 - Meshcat's API
        meshcat = quiet_meshcat()
        try:
            for name, args, kwargs in self._calls:
                getattr(meshcat, name)(*args, **kwargs)
            return meshcat.StaticHtml()
        finally:
            del meshcat


def circle_vertices(center: npt.ArrayLike, radius: float, n: int = CIRCLE_POINTS) -> np.ndarray:
    """(3, n + 1) vertices of the circle ∂B(center, radius) of a 2-D scene in the x–z plane."""
    th = np.linspace(0.0, 2.0 * math.pi, n + 1)
    c = np.asarray(center, dtype=float)
    return np.vstack([c[0] + radius * np.cos(th), np.zeros_like(th), c[1] + radius * np.sin(th)])


def _embed(x: np.ndarray) -> np.ndarray:
    """World point of a scene point: (x₁, x₂) ↦ (x₁, 0, x₂) in 2-D; x itself in 3-D."""
    if x.size == 2:
        return np.array([x[0], 0.0, x[1]])
    if x.size == 3:
        return np.asarray(x, dtype=float)
    return np.concatenate([x[:3], np.zeros(max(0, 3 - x.size))])[:3]


class NavigationVisualizer(LeafSystem):
    """Draws a navigation run on Meshcat (see the module docstring).

    .. pydrake_system::

        name: NavigationVisualizer
        input_ports:
        - x
        - plan
        - pose (only with a body)

    Parameters
    ----------
    scenario : the :class:`~srhc_drake.scenario.model.Scenario` (workspace, obstacles, start, goal).
    meshcat : a ``pydrake.geometry.Meshcat``.
    update_rate : publishes per simulated second.
    robot_radius : drawn radius of the robot [m].
    body : a vehicle drawing (``.size``: length of the pose vector; ``.draw(meshcat, path)``;
        ``.transform(pose) -> RigidTransform``), drawn at ``/srhc/vehicle``; adds the input port
        ``pose``.
    """

    def __init__(
        self,
        scenario: Scenario,
        meshcat: Meshcat,
        *,
        update_rate: float = 30.0,
        robot_radius: float | None = None,
        body: UnicycleBody | QuadrotorBody | None = None,
    ):
        super().__init__()
        if scenario.n not in (2, 3):
            raise InputError("n", "Meshcat drawing supports 2-D and 3-D scenes")
        if not (math.isfinite(update_rate) and update_rate > 0):
            raise InputError("update_rate", f"must be positive, got {update_rate}")
        self.scenario = scenario
        self.meshcat = meshcat
        self.n = scenario.n
        scale = float(scenario.workspace.radius)
        self.robot_radius = float(robot_radius or 0.012 * scale)
        self.x_port = self.DeclareVectorInputPort("x", self.n)
        self.plan_port = self.DeclareAbstractInputPort("plan", AbstractValue.Make(None))
        self.body = body
        self.pose_port = None
        if body is not None:
            self.pose_port = self.DeclareVectorInputPort("pose", int(body.size))
        self.DeclarePeriodicPublishEvent(1.0 / update_rate, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)
        self._drawn: dict[tuple, str] = {}
        self._balls: list[tuple[np.ndarray, float]] = []  # outer balls of the drawn domains
        self.view: tuple | None = None  # what fit_camera framed last
        self._active_path: str | None = None
        self._trajectory: list[np.ndarray] = []
        self._recording = False
        self._record_t0 = 0.0
        self.sensing = None
        from srhc_drake.scenario.world_settings import has_world, scenario_world

        #: a world scenario's world (shapes, scene file, map), drawn with its true shapes
        self.world = scenario_world(scenario) if has_world(scenario) else None
        if float(getattr(getattr(scenario, "sensing", None), "radius", 0.0) or 0.0) > 0:
            from srhc_drake.planning.navigation import SphereWorld
            from srhc_drake.planning.sensing import Sensing

            self.sensing = Sensing(SphereWorld.from_scenario(scenario), scenario.sensing.radius)
        self.draw_scene()

    # -------------------------------------------------------------- static scene
    def draw_scene(self) -> None:
        """Workspace boundary, obstacles, start and goal."""
        mc, sc = self.meshcat, self.scenario
        mc.Delete(ROOT)
        if self.world is not None:  # a world scenario: its true shapes (meshcat_world)
            from srhc_drake.viz.meshcat_world import draw_world_meshcat

            if self.n == 3:
                for hidden in ("/Grid", "/Axes", "/Background"):
                    mc.SetProperty(hidden, "visible", False)
            draw_world_meshcat(mc, self.world, ROOT)
            self.fit_camera(*self._scene_balls(initial=True))
            if self.n == 2:
                goal_ring = circle_vertices(sc.goal_array, sc.goal_tolerance)
                mc.SetLine(f"{ROOT}/goal", goal_ring, 3.0, _GOAL)
            else:
                mc.SetObject(f"{ROOT}/goal", Sphere(sc.goal_tolerance), Rgba(0.1, 0.3, 0.95, 0.4))
                mc.SetTransform(f"{ROOT}/goal", RigidTransform(sc.goal_array))
        elif self.n == 2:
            self.fit_camera(*self._scene_balls(initial=True))
            mc.SetLine(
                f"{ROOT}/workspace",
                circle_vertices(sc.workspace_center, sc.workspace.radius, 4 * CIRCLE_POINTS),
                3.0,
                _WORKSPACE,
            )
            disk = RollPitchYaw(math.pi / 2, 0.0, 0.0)
            for j, o in enumerate(sc.obstacles):
                p = f"{ROOT}/obstacles/{j}"
                X = RigidTransform(disk, _embed(np.asarray(o.center)) + [0, 0.05, 0])
                if self.sensing is not None:
                    mc.SetObject(f"{ROOT}/unknown/{j}", Cylinder(o.radius, 0.01), _UNKNOWN)
                    mc.SetTransform(f"{ROOT}/unknown/{j}", X)
                mc.SetObject(p, Cylinder(o.radius, 0.01), _OBSTACLE)
                mc.SetTransform(p, X)
            if self.sensing is not None:
                ring = circle_vertices(np.zeros(2), self.sensing.radius)
                mc.SetLine(f"{ROOT}/sensing", ring, 2.0, _SENSING)
            goal_ring = circle_vertices(sc.goal_array, sc.goal_tolerance)
            mc.SetLine(f"{ROOT}/goal", goal_ring, 3.0, _GOAL)
        else:
            # no workspace sphere: it surrounds the camera, and drawn as great circles it only
            # crosses the view with arcs; Meshcat's grid, axes and background box are hidden
            for hidden in ("/Grid", "/Axes", "/Background"):
                mc.SetProperty(hidden, "visible", False)
            for j, o in enumerate(sc.obstacles):
                p = f"{ROOT}/obstacles/{j}"
                X = RigidTransform(np.asarray(o.center, dtype=float))
                if self.sensing is not None:
                    mc.SetObject(f"{ROOT}/unknown/{j}", Sphere(o.radius), _UNKNOWN)
                    mc.SetTransform(f"{ROOT}/unknown/{j}", X)
                mc.SetObject(p, Sphere(o.radius), _OBSTACLE)
                mc.SetTransform(p, X)
            if self.sensing is not None:
                mc.SetObject(
                    f"{ROOT}/sensing", Sphere(self.sensing.radius), Rgba(0.1, 0.6, 0.3, 0.06)
                )
            mc.SetObject(f"{ROOT}/goal", Sphere(sc.goal_tolerance), Rgba(0.1, 0.3, 0.95, 0.4))
            mc.SetTransform(f"{ROOT}/goal", RigidTransform(sc.goal_array))
            self.fit_camera(*self._scene_balls(initial=True))
        mc.SetObject(f"{ROOT}/start", Sphere(0.8 * self.robot_radius), Rgba(0.05, 0.25, 0.85, 1))
        mc.SetTransform(f"{ROOT}/start", RigidTransform(_embed(sc.start_array)))
        mc.SetObject(f"{ROOT}/robot", Sphere(self.robot_radius), _ROBOT)
        mc.SetTransform(f"{ROOT}/robot", RigidTransform(_embed(sc.start_array)))
        if self.body is not None:
            self.body.draw(mc, f"{ROOT}/vehicle")
        self._drawn.clear()
        self._balls.clear()
        self._active_path = None
        self._trajectory = []
        self._window: list[str] = []
        self._reached: set[str] = set()
        self._shown: set[str] = set()
        if self.sensing is not None:
            self.sensing.reset()
            self._sensed = 0  # reached ε-balls sensed so far
            self.sensing.sense(sc.start_array, 0.0)
            for j in range(len(sc.obstacles)):
                self._set_visible(f"{ROOT}/obstacles/{j}", bool(self.sensing.known[j]), 0.0)
            mc.SetTransform(f"{ROOT}/sensing", RigidTransform(_embed(sc.start_array)))

    def _scene_balls(
        self, extra: Sequence[np.ndarray] = (), *, initial: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """Centres and radii of what the view must show: start, goal ball, the obstacles near
        the start–goal corridor (within planner.R_max of its box), every domain drawn so far
        (its outer ball) and the points ``extra`` (a trajectory)."""
        sc = self.scenario
        P = [sc.start_array, sc.goal_array]
        # before any domain is drawn, room for the domains around start and goal
        r = [float(sc.planner.R_max)] * 2 if initial else [0.0, float(sc.goal_tolerance)]
        for c, R in self._balls:
            P.append(c)
            r.append(R)
        lo = np.min(np.vstack(P) - np.array(r)[:, None], axis=0) - sc.planner.R_max
        hi = np.max(np.vstack(P) + np.array(r)[:, None], axis=0) + sc.planner.R_max
        for o in sc.obstacles:
            c = np.asarray(o.center, dtype=float)
            if np.all(c + o.radius >= lo) and np.all(c - o.radius <= hi):
                P.append(c)
                r.append(float(o.radius))
        if self.world is not None:  # a world: its whole extent
            wlo, whi = (np.asarray(v, float) for v in self.world.extent())
            P += [wlo, whi]
            r += [0.0, 0.0]
        for x in extra:
            P.append(np.asarray(x, dtype=float)[: self.n])
            r.append(0.0)
        return np.vstack(P), np.asarray(r)

    def fit_camera(
        self,
        centers: npt.ArrayLike,
        radii: npt.ArrayLike,
        margin: float = 0.06,
        aspect: float = 4 / 3,
    ) -> None:
        """Frame the balls B(centers[k], radii[k]): in 2-D Meshcat's orthographic top-down view
        (``Set2dRenderMode``, whose extents are world coordinates) of the bounding box, widened
        to the page's aspect ratio (width/height, 4:3 by default) plus a margin; in 3-D a
        perspective camera aimed at the centre of the bounding box from a fixed direction, at
        the smallest distance at which every ball lies inside Meshcat's 75° (vertical) field of
        view, plus the margin."""
        C = np.asarray(centers, dtype=float).reshape(-1, self.n)
        r = np.asarray(radii, dtype=float).reshape(-1)
        lo = np.min(C - r[:, None], axis=0)
        hi = np.max(C + r[:, None], axis=0)
        mid = 0.5 * (lo + hi)
        if self.n == 2:
            w, h = (hi - lo) * (1.0 + 2.0 * margin)
            w, h = max(w, h * aspect), max(h, w / aspect)
            self.meshcat.Set2dRenderMode(
                X_WC=RigidTransform([mid[0], -10.0 * self.scenario.workspace.radius, mid[1]]),
                xmin=float(mid[0] - w / 2),
                xmax=float(mid[0] + w / 2),
                ymin=float(mid[1] - h / 2),
                ymax=float(mid[1] + h / 2),
            )
            self.view = (mid[0] - w / 2, mid[0] + w / 2, mid[1] - h / 2, mid[1] + h / 2)
            return
        direction = np.array([0.45, -0.75, 0.5])
        direction /= np.linalg.norm(direction)  # from the target towards the camera
        right = np.cross(-direction, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, -direction)
        tan_v = math.tan(math.radians(75.0) / 2)  # Meshcat's vertical field of view
        tan_h = tan_v * aspect
        P = C - mid
        depth = P @ direction + r  # nearest point of each ball towards the camera
        need = np.maximum(
            depth + (np.abs(P @ right) + r) / tan_h, depth + (np.abs(P @ up) + r) / tan_v
        )
        distance = (1.0 + 2.0 * margin) * float(np.max(need))
        self.meshcat.SetCameraPose(mid + distance * direction, mid)
        self.view = (mid, distance)

    def _draw_domain(self, d: Domain) -> str:
        """Draw the ε and R circles (spheres in 3-D) of a domain once; returns its path."""
        key = (round(float(d.center[0]), 12), round(float(d.center[-1]), 12), d.eps, d.R)
        path = self._drawn.get(key)
        if path is not None:
            return path
        path = f"{ROOT}/domains/{len(self._drawn)}"
        mc = self.meshcat
        if self.n == 2:
            mc.SetLine(f"{path}/eps", circle_vertices(d.center, d.eps), 2.0, _EPS)
            mc.SetLine(f"{path}/R", circle_vertices(d.center, d.R), 1.0, _R)
            mc.SetLine(f"{path}/active/eps", circle_vertices(d.center, d.eps), 4.0, _ACTIVE)
            mc.SetLine(f"{path}/active/R", circle_vertices(d.center, d.R), 3.0, _ACTIVE)
        else:
            X = RigidTransform(np.asarray(d.center, dtype=float))
            mc.SetObject(f"{path}/eps", Sphere(d.eps), Rgba(0.85, 0.1, 0.1, 0.35))
            mc.SetObject(f"{path}/R", Sphere(d.R), Rgba(0.5, 0.5, 0.5, 0.06))
            mc.SetObject(f"{path}/active/R", Sphere(d.R * 1.001), Rgba(0.1, 0.35, 0.95, 0.12))
            for p in ("eps", "R", "active"):
                mc.SetTransform(f"{path}/{p}", X)
        self._balls.append((np.asarray(d.center, dtype=float)[: self.n].copy(), float(d.R)))
        mc.SetObject(f"{path}/waypoint", Sphere(0.5 * self.robot_radius), _EPS)
        mc.SetTransform(f"{path}/waypoint", RigidTransform(_embed(np.asarray(d.center))))
        self._set_visible(f"{path}/active", False, 0.0)
        self._drawn[key] = path
        return path

    def _set_visible(self, path: str, visible: bool, t: float) -> None:
        if self._recording:
            self.meshcat.SetProperty(path, "visible", visible, t - self._record_t0)
        else:
            self.meshcat.SetProperty(path, "visible", visible)

    # ------------------------------------------------------------------ publish
    def _publish(self, context):
        t = context.get_time()
        x = np.array(self.x_port.Eval(context))
        h = self.plan_port.Eval(context)
        if h is not None:
            paths = [self._draw_domain(d) for d in h.domains]
            active = paths[0]
            if active != self._active_path:
                if self._active_path is not None:
                    self._set_visible(f"{self._active_path}/active", False, t)
                self._set_visible(f"{active}/active", True, t)
                self._active_path = active
            self._reached.add(active)
            for p in self._window:  # dropped by a replan before it became active
                if p not in paths and p not in self._reached:
                    self._set_visible(p, False, t)
            for p in paths:
                if p not in self._window:
                    if self._recording and p not in self._shown:
                        # hidden in the replay until it is handed out (a keyframe at the start)
                        self._set_visible(p, False, self._record_t0)
                    self._set_visible(p, True, t)
                    self._shown.add(p)
            self._window = paths
            if self.sensing is not None:
                self._sense(h, t)
        X = RigidTransform(_embed(x))
        moves = [(f"{ROOT}/robot", X)]
        if self.sensing is not None:
            moves.append((f"{ROOT}/sensing", X))
        if self.body is not None and self.pose_port is not None:  # set together
            pose = np.array(self.pose_port.Eval(context))
            moves.append((f"{ROOT}/vehicle", self.body.transform(pose)))
        for path, X in moves:
            if self._recording:
                self.meshcat.SetTransform(path, X, t - self._record_t0)
            else:
                self.meshcat.SetTransform(path, X)
        self._trajectory.append(_embed(x))
        if len(self._trajectory) >= 2:
            self.meshcat.SetLine(
                f"{ROOT}/trajectory", np.asarray(self._trajectory).T.copy(), 2.0, _TRAJ
            )

    def _sense(self, h: Horizon, t: float) -> None:
        """Sense with the ε-balls reached so far (every active domain of the history but the
        current one) and show the obstacles that became known."""
        sensing = self.sensing
        assert sensing is not None  # called only with sensing (_publish)
        reached = list(h.history[:-1])
        if len(reached) < self._sensed:  # a new run (the planner restarted)
            sensing.reset()
            sensing.sense(self.scenario.start_array, 0.0)
            self._sensed = 0
            for j in range(sensing.known.size):
                self._set_visible(f"{ROOT}/obstacles/{j}", bool(sensing.known[j]), t)
        for d in reached[self._sensed :]:
            for j in sensing.sense(d.center, d.eps):
                self._set_visible(f"{ROOT}/obstacles/{j}", True, t)
        self._sensed = len(reached)

    def draw_points(
        self, name: str, X: npt.ArrayLike, *, size: float | None = None, rgba: Rgba | None = None
    ) -> None:
        """Draw the points ``X`` (N, n) as a point cloud at ``/srhc/<name>`` (e.g. the sampled
        states of a run at a control rate); they appear in the live view and in the replay."""
        from pydrake.perception import BaseField, Fields, PointCloud

        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.size == 0:
            return
        cloud = PointCloud(X.shape[0], Fields(BaseField.kXYZs))
        cloud.mutable_xyzs()[:] = np.array([_embed(p) for p in X]).T
        self.meshcat.SetObject(
            f"{ROOT}/{name}",
            cloud,
            float(size or 1.2 * self.robot_radius),
            _SAMPLES if rgba is None else rgba,
        )

    # ---------------------------------------------------------------- recording
    def start_recording(self, t0: float = 0.0, frames_per_second: float = 30.0) -> None:
        """Record robot motion and highlight changes from simulated time ``t0`` on."""
        self.meshcat.StartRecording(frames_per_second, True)
        self._recording = True
        self._record_t0 = float(t0)
        if self.sensing is not None:  # obstacles not yet known start hidden in the replay
            for j in np.nonzero(~self.sensing.known)[0]:
                self._set_visible(f"{ROOT}/obstacles/{j}", False, t0)
        if self._active_path is not None:
            self._set_visible(f"{self._active_path}/active", True, t0)

    def stop_recording(
        self,
        trajectory: np.ndarray | None = None,
        times: np.ndarray | None = None,
        pose: np.ndarray | None = None,
    ) -> None:
        """Stop recording and publish the animation to the browsers.

        With ``trajectory`` (N, n) the robot (its sensing circle, and the vehicle at the last
        row of ``pose``) is put at the run's last state ``trajectory[-1]`` — at ``times[-1]`` in
        the replay: the periodic publish (``update_rate``) lands up to one period before the
        run stops on the goal ball, which left the robot short of it (0.39 m from the goal of
        paper_fig2, seed 0, against the goal tolerance 0.2). With ``times`` too the replay draws
        the path as it is travelled: ``PATH_PIECES`` polylines, each shown from the time its
        first point is reached (Meshcat animates visibility, not geometry); without ``times``
        the whole trajectory is drawn at once (else the published samples are)."""
        if trajectory is not None and len(trajectory) >= 1:
            x = np.asarray(trajectory[-1], dtype=float)[: self.n]
            t_end = None if times is None else float(times[-1])
            X = RigidTransform(_embed(x))
            moves = [(f"{ROOT}/robot", X)]
            if self.sensing is not None:
                moves.append((f"{ROOT}/sensing", X))
            if self.body is not None and pose is not None and len(pose):
                moves.append((f"{ROOT}/vehicle", self.body.transform(np.asarray(pose[-1]))))
            for path, T in moves:
                if self._recording and t_end is not None:
                    self.meshcat.SetTransform(path, T, t_end - self._record_t0)
                else:
                    self.meshcat.SetTransform(path, T)
        pieces = (
            trajectory is not None
            and times is not None
            and self._recording
            and len(trajectory) >= 2
            and len(times) == len(trajectory)
        )
        if pieces:
            assert trajectory is not None and times is not None  # pieces says so
            self.meshcat.Delete(f"{ROOT}/trajectory")
            pts = np.array([_embed(np.asarray(p)[: self.n]) for p in trajectory]).T.copy()
            cuts = np.unique(np.linspace(0, pts.shape[1] - 1, PATH_PIECES + 1).astype(int))
            for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
                path = f"{ROOT}/path/{k}"
                self.meshcat.SetLine(path, pts[:, a : b + 1].copy(), 2.0, _TRAJ)
                shown = max(float(times[a]), self._record_t0)
                if shown > self._record_t0:
                    self._set_visible(path, False, self._record_t0)
                self._set_visible(path, True, shown)
        self.meshcat.StopRecording()
        self._recording = False
        if not pieces and trajectory is not None and len(trajectory) >= 2:
            pts = np.array([_embed(np.asarray(p)) for p in trajectory]).T.copy()
            self.meshcat.SetLine(f"{ROOT}/trajectory", pts, 2.0, _TRAJ)
        # frame what the run showed: the workspace part around the plan and the trajectory
        if trajectory is not None:
            drawn = [np.asarray(p, dtype=float)[: self.n] for p in trajectory]
        else:  # the published samples, stored as world points
            drawn = [p[[0, 2]] if self.n == 2 else p for p in self._trajectory]
        self.fit_camera(*self._scene_balls(drawn))
        self.meshcat.PublishRecording()

    def save_html(self, path: str | os.PathLike) -> Path:
        """Write the self-contained replay page ``Meshcat.StaticHtml()`` to ``path``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.meshcat.StaticHtml(), encoding="utf-8")
        return path
