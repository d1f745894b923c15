"""Meshcat visualization of a navigation run: scene, domains, robot, trajectory, HTML replay.

:class:`NavigationVisualizer` is a ``LeafSystem`` with input ports ``x`` (the robot state) and
``plan`` (the planner's :class:`~srhc_drake.systems.Horizon`). It draws, on a
``pydrake.geometry.Meshcat``:

* the workspace boundary ∂W (a circle; three great circles in 3-D) and the obstacles O (paper
  Section II),
* every waypoint x_i with its ε_i circle (red, the target N_i) and R_i circle (grey, N_i^c), as
  they are planned by the receding horizon (paper Fig. 1),
* the active domain highlighted (thick blue ε and R circles),
* the robot (a sphere at the steered point) and the trajectory so far (a polyline),
* with a ``body`` (a vehicle drawing of :mod:`srhc_drake.robot_bodies`), the vehicle itself at the
  pose read on the extra input port ``pose`` (e.g. the unicycle's disc and heading),
* with sensing (``sensing.radius`` ρ > 0, docs/sensing.md): unknown obstacles faint and known
  ones solid (the known set is recomputed from the reached ε-balls of the published horizon by
  :class:`srhc_drake.sensing.Sensing`, the planner's own rule), the sensing circle (sphere in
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
geometry, so the trajectory polyline of the replay is the whole trajectory, drawn at the end.
:meth:`save_html` writes ``Meshcat.StaticHtml()``: a self-contained replay page.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import LeafSystem

from srhc_drake.errors import InputError

__all__ = ["NavigationVisualizer", "circle_vertices", "ROOT"]

ROOT = "/srhc"
CIRCLE_POINTS = 96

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


def circle_vertices(center, radius: float, n: int = CIRCLE_POINTS) -> np.ndarray:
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

    Parameters
    ----------
    scenario : the :class:`~srhc_drake.scenario.Scenario` (workspace, obstacles, start, goal).
    meshcat : a ``pydrake.geometry.Meshcat``.
    update_rate : publishes per simulated second.
    robot_radius : drawn radius of the robot [m].
    body : a vehicle drawing (``.size``: length of the pose vector; ``.draw(meshcat, path)``;
        ``.transform(pose) -> RigidTransform``), drawn at ``/srhc/vehicle``; adds the input port
        ``pose``.
    """

    def __init__(
        self,
        scenario,
        meshcat: Meshcat,
        *,
        update_rate: float = 30.0,
        robot_radius=None,
        body=None,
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
        self._active_path: str | None = None
        self._trajectory: list[np.ndarray] = []
        self._recording = False
        self._record_t0 = 0.0
        self.sensing = None
        if float(getattr(getattr(scenario, "sensing", None), "radius", 0.0) or 0.0) > 0:
            from srhc_drake.navigation import SphereWorld
            from srhc_drake.sensing import Sensing

            self.sensing = Sensing(SphereWorld.from_scenario(scenario), scenario.sensing.radius)
        self.draw_scene()

    # -------------------------------------------------------------- static scene
    def draw_scene(self) -> None:
        """Workspace boundary, obstacles, start and goal."""
        mc, sc = self.meshcat, self.scenario
        mc.Delete(ROOT)
        if self.n == 2:
            cx, cz, half = self._bounds()
            mc.Set2dRenderMode(
                X_WC=RigidTransform([cx, -10.0 * sc.workspace.radius, cz]),
                xmin=-half * 4 / 3,
                xmax=half * 4 / 3,
                ymin=-half,
                ymax=half,
            )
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
            # the workspace sphere as three great circles (a translucent sphere around the
            # camera would veil the scene)
            th = np.linspace(0.0, 2.0 * math.pi, 4 * CIRCLE_POINTS + 1)
            c, r = sc.workspace_center, sc.workspace.radius
            ring = np.vstack([np.cos(th), np.sin(th), np.zeros_like(th)]) * r
            for k, perm in enumerate(([0, 1, 2], [0, 2, 1], [2, 0, 1])):
                mc.SetLine(f"{ROOT}/workspace/{k}", ring[perm] + c[:, None], 2.0, _WORKSPACE)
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
            # look at the middle of start and goal from a distance that shows both
            mid = 0.5 * (sc.start_array + sc.goal_array)
            span = float(np.linalg.norm(sc.goal_array - sc.start_array)) + 2.0 * sc.planner.R_max
            eye = mid + 0.6 * span * np.array([0.35, -0.9, 0.55])
            mc.SetCameraPose(eye, mid)
            mc.SetProperty("/Grid", "visible", False)
            mc.SetProperty("/Axes", "visible", False)
        mc.SetObject(f"{ROOT}/start", Sphere(0.8 * self.robot_radius), Rgba(0.05, 0.25, 0.85, 1))
        mc.SetTransform(f"{ROOT}/start", RigidTransform(_embed(sc.start_array)))
        mc.SetObject(f"{ROOT}/robot", Sphere(self.robot_radius), _ROBOT)
        mc.SetTransform(f"{ROOT}/robot", RigidTransform(_embed(sc.start_array)))
        if self.body is not None:
            self.body.draw(mc, f"{ROOT}/vehicle")
        self._drawn.clear()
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

    def _bounds(self):
        """Centre (x, z) and half height of the 2-D view: start, goal and obstacles, with a
        margin of planner.R_max, clipped to the workspace."""
        sc = self.scenario
        pts = [sc.start_array, sc.goal_array] + [np.asarray(o.center) for o in sc.obstacles]
        P = np.vstack(pts)
        m = float(sc.planner.R_max)
        lo = np.maximum(P.min(axis=0) - m, sc.workspace_center - sc.workspace.radius)
        hi = np.minimum(P.max(axis=0) + m, sc.workspace_center + sc.workspace.radius)
        cx, cz = (lo + hi) / 2
        return float(cx), float(cz), float(max(hi - lo) / 2)

    def _draw_domain(self, d) -> str:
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
        if self.body is not None:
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

    def _sense(self, h, t: float) -> None:
        """Sense with the ε-balls reached so far (every active domain of the history but the
        current one) and show the obstacles that became known."""
        reached = list(h.history[:-1])
        if len(reached) < self._sensed:  # a new run (the planner restarted)
            self.sensing.reset()
            self.sensing.sense(self.scenario.start_array, 0.0)
            self._sensed = 0
            for j in range(self.sensing.known.size):
                self._set_visible(f"{ROOT}/obstacles/{j}", bool(self.sensing.known[j]), t)
        for d in reached[self._sensed :]:
            for j in self.sensing.sense(d.center, d.eps):
                self._set_visible(f"{ROOT}/obstacles/{j}", True, t)
        self._sensed = len(reached)

    def draw_points(self, name: str, X, *, size: float | None = None, rgba=None) -> None:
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

    def stop_recording(self, trajectory: np.ndarray | None = None) -> None:
        """Stop recording, draw the whole trajectory (``trajectory`` (N, n), else the published
        samples) and publish the animation to the browsers."""
        self.meshcat.StopRecording()
        self._recording = False
        if trajectory is not None and len(trajectory) >= 2:
            pts = np.array([_embed(np.asarray(p)) for p in trajectory]).T.copy()
            self.meshcat.SetLine(f"{ROOT}/trajectory", pts, 2.0, _TRAJ)
        self.meshcat.PublishRecording()

    def save_html(self, path) -> Path:
        """Write the self-contained replay page ``Meshcat.StaticHtml()`` to ``path``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.meshcat.StaticHtml(), encoding="utf-8")
        return path
