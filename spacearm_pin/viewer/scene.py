"""The scene: the arm from its URDF visuals, the motion as a meshcat animation, the tool path,
waypoints and planner points as spheres, the capture tolerance as a translucent sphere.

Motions come from a profile CSV as written by ``spacearm torques`` or ``spacearm simulate``
(at least ``t,q1,q2,q3``), or from :func:`demo_motion`.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import SpacearmError
from ..kinematics import ArmKinematics
from ..model import Robot
from ..torques import CAPTURE_TOLERANCE

#: Animation frame rate [frames/s] (meshcat's clips are keyed by frame).
ANIMATION_FPS = 30
#: Radius [m] of the waypoint and planner-point spheres.
POINT_RADIUS = 0.035
#: Colours (0xRRGGBB) of the path, the waypoints, planner points and the capture sphere.
PATH_COLOR, WAYPOINT_COLOR, PLANNER_COLOR, CAPTURE_COLOR = 0x1F77B4, 0xD62728, 0x9467BD, 0x2CA02C
#: Camera target [m] in the base frame, and the camera's offset from it in meshcat's y-up
#: camera frame (x, z, -y of the base frame).
CAMERA_TARGET, CAMERA_OFFSET = [1.4, 0.0, 0.4], [1.6, 1.5, 3.0]
#: The demo's waypoints: tool positions [m] in the base frame.
DEMO_WAYPOINTS = np.array([[2.5, 0.0, 0.3], [2.0, 0.8, 0.6], [2.2, -0.5, 1.0], [2.2, 0.3, 0.2]])


class MotionFileError(SpacearmError):
    """A motion CSV that cannot be shown.

    Attributes:
        path: the file.
        reason: what is wrong.
    """

    def __init__(self, path: str | Path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


@dataclass(frozen=True)
class Motion:
    """A motion to show.

    Attributes:
        t: times [s], shape (N,), increasing.
        q: joint angles [rad], shape (N, 3).
        waypoints: tool positions [m] to mark, shape (K, 3).
        planner_points: extra points [m] to mark (e.g. a planner's), shape (M, 3).
        target: the goal [m] around which the capture tolerance is drawn, or ``None``.
    """

    t: np.ndarray
    q: np.ndarray
    waypoints: np.ndarray
    planner_points: np.ndarray
    target: np.ndarray | None

    def at(self, time: float) -> np.ndarray:
        """Joint angles [rad] at a time [s] (linear interpolation between rows)."""
        return np.array([np.interp(time, self.t, self.q[:, j]) for j in range(self.q.shape[1])])


def read_motion_csv(path: str | Path) -> Motion:
    """Read a profile CSV with at least ``t,q1,q2,q3``.

    Raises:
        MotionFileError: missing file, no ``t`` or ``q`` columns, a bad cell, fewer than two
            rows, times not increasing.
    """
    path = Path(path)
    if not path.is_file():
        raise MotionFileError(path, "file not found (expected a profile CSV with t,q1,q2,q3)")
    try:
        rows = list(csv.reader(io.StringIO(path.read_text())))
    except (OSError, UnicodeDecodeError) as exc:
        raise MotionFileError(path, f"cannot be read ({exc})") from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise MotionFileError(path, "is empty (expected a header with t,q1,q2,q3)")
    header = [h.strip().lower() for h in rows[0]]
    missing = [c for c in ("t", "q1", "q2", "q3") if c not in header]
    if missing:
        raise MotionFileError(path, f"missing column(s) {', '.join(missing)} (expected at least t,q1,q2,q3)")
    cols = [header.index(c) for c in ("t", "q1", "q2", "q3")]
    values = []
    for number, row in enumerate(rows[1:], start=2):
        try:
            record = [float(row[c]) for c in cols]
        except (ValueError, IndexError):
            raise MotionFileError(path, f"row {number}: expected numbers in t,q1,q2,q3") from None
        if not all(math.isfinite(x) for x in record):
            raise MotionFileError(path, f"row {number}: a value is not finite")
        values.append(record)
    if len(values) < 2:
        raise MotionFileError(path, "has fewer than two rows")
    table = np.array(values)
    bad = np.flatnonzero(np.diff(table[:, 0]) <= 0)
    if bad.size:
        raise MotionFileError(path, f"row {bad[0] + 3}: time does not increase")
    return Motion(table[:, 0], table[:, 1:], np.zeros((0, 3)), np.zeros((0, 3)), None)


def read_plan_json(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Planner points [m] and goal [m] from the output of ``spacearm plan --json``.

    Raises:
        MotionFileError: missing file, not JSON, or no ``points`` list of [x, y, z].
    """
    import json

    path = Path(path)
    if not path.is_file():
        raise MotionFileError(path, "file not found (expected the output of spacearm plan --json)")
    try:
        data = json.loads(path.read_text())
        points = np.asarray(data["points"], dtype=float).reshape(-1, 3)
        goal = np.asarray(data["goal"], dtype=float).reshape(3) if "goal" in data else None
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        raise MotionFileError(path, "expected JSON with a 'points' list of [x, y, z] (spacearm plan --json)") from None
    if not np.all(np.isfinite(points)):
        raise MotionFileError(path, "a point is not finite")
    return points, goal


def demo_motion(robot: Robot) -> Motion:
    """A short built-in motion of the arm through :data:`DEMO_WAYPOINTS` at 0.3 m/s."""
    from ..torques import Waypoints, profile_from_waypoints

    waypoints = Waypoints(Path("demo"), "xyz", DEMO_WAYPOINTS, None, list(range(2, 2 + len(DEMO_WAYPOINTS))))
    profile = profile_from_waypoints(waypoints, robot, rate=ANIMATION_FPS)
    traj = profile.trajectory
    return Motion(traj.t, traj.q, DEMO_WAYPOINTS.copy(), np.zeros((0, 3)), DEMO_WAYPOINTS[-1].copy())


def _visualizer(zmq_url: str):
    import meshcat

    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL on connecting
        return meshcat.Visualizer(zmq_url=zmq_url)


def build_scene(zmq_url: str, robot: Robot, motion: Motion | None, *, pose_time: float | None = None):
    """Draw the arm and a motion into the meshcat server at ``zmq_url``.

    Args:
        zmq_url: the server's ZMQ URL.
        robot: the arm with its visual geometry.
        motion: what to show; ``None`` draws an empty scene (grid and background only).
        pose_time: show the arm still at this time [s] instead of an animation.

    Returns:
        The meshcat ``Visualizer``.
    """
    import meshcat.animation
    import meshcat.geometry as g
    import meshcat.transformations as tf
    from pinocchio.visualize import MeshcatVisualizer

    vis = _visualizer(zmq_url)
    vis.delete()
    vis["/Cameras/default"].set_transform(tf.translation_matrix(CAMERA_TARGET))
    vis["/Cameras/default/rotated/<object>"].set_property("position", CAMERA_OFFSET)
    if motion is None:
        return vis
    import pinocchio as pin

    viz = MeshcatVisualizer(robot.model, pin.GeometryModel(), robot.visual_model)  # visuals only
    with contextlib.redirect_stdout(io.StringIO()):
        viz.initViewer(viewer=vis)
        viz.loadViewerModel(rootNodeName="spacearm")
    kin = ArmKinematics.from_model(robot.model)
    path = kin.tool_position(motion.q)
    vis["motion/tool_path"].set_object(
        g.Line(g.PointsGeometry(path.T.astype(np.float32)), g.LineBasicMaterial(color=PATH_COLOR, linewidth=3))
    )
    for name, points, color in (
        ("waypoints", motion.waypoints, WAYPOINT_COLOR),
        ("planner", motion.planner_points, PLANNER_COLOR),
    ):
        for k, p in enumerate(points):
            node = vis[f"motion/{name}/{k}"]
            node.set_object(g.Sphere(POINT_RADIUS), g.MeshLambertMaterial(color=color))
            node.set_transform(tf.translation_matrix(p))
    if motion.target is not None:
        node = vis["motion/capture_tolerance"]
        node.set_object(
            g.Sphere(CAPTURE_TOLERANCE), g.MeshLambertMaterial(color=CAPTURE_COLOR, opacity=0.35, transparent=True)
        )
        node.set_transform(tf.translation_matrix(motion.target))
    if pose_time is not None:
        viz.display(motion.at(pose_time))
        return vis
    viz.display(motion.q[0])
    anim = meshcat.animation.Animation(default_framerate=ANIMATION_FPS)
    frames = int(np.floor((motion.t[-1] - motion.t[0]) * ANIMATION_FPS)) + 1
    for frame in range(frames):
        with anim.at_frame(vis, frame) as frame_vis:
            viz.viewer = frame_vis
            viz.display(motion.at(motion.t[0] + frame / ANIMATION_FPS))
    viz.viewer = vis
    vis.set_animation(anim, play=True, repetitions=1)
    return vis


def static_html(robot: Robot, motion: Motion | None, *, pose_time: float | None = None) -> str:
    """A self-contained HTML page of the scene (meshcat's static export): plays offline.

    Args:
        robot: the arm with its visual geometry.
        motion: the motion (``None``: an empty scene).
        pose_time: a still pose at this time [s] instead of the animation.
    """
    from .server import MeshcatServer

    with MeshcatServer(serve_web=False) as server:
        vis = build_scene(server.zmq_url, robot, motion, pose_time=pose_time)
        try:
            return vis.static_html()
        finally:
            vis.window.zmq_socket.close()
