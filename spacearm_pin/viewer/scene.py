"""The scene: the arm from its URDF visuals and the motion as a meshcat animation.

Also the tool path, waypoints and planner points as spheres, the capture tolerance as a
translucent sphere; with the satellite free, its body axes and the inertial axes
(:mod:`~spacearm_pin.viewer.satellite_axes`).

Motions come from a profile CSV as written by ``spacearm torques`` or ``spacearm simulate``
(at least ``t,q1,q2,q3``), or from :func:`demo_motion`.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..atomic import input_problem
from ..model.limits import CAPTURE_TOLERANCE
from ..model.robot import Robot
from ..motion.profiles import motion_kinematics
from .motion_file import (  # noqa: F401 - Motion and its reader were defined here: part of this module's interface
    ANIMATION_FPS,
    BASE_POSE_COLUMNS,
    MAX_ANIMATION_FRAMES,
    Motion,
    MotionFileError,
    read_motion_csv,
)

#: Most points of the drawn tool path (a longer profile's path is drawn through every k-th row).
MAX_PATH_POINTS = 20_000
#: Most waypoints or planner points marked with spheres (each is an object of the scene).
MAX_MARKERS = 1000
#: Largest plan JSON read [bytes].
MAX_PLAN_BYTES = 16 * 2**20
#: Radius [m] of the waypoint and planner-point spheres.
POINT_RADIUS = 0.035
#: Colours (0xRRGGBB) of the path, the waypoints, planner points and the capture sphere.
#: (The tool is red in the arm's URDF: the waypoints are cyan, to tell them apart.)
PATH_COLOR, WAYPOINT_COLOR, PLANNER_COLOR, CAPTURE_COLOR = 0x1F77B4, 0x17BECF, 0x9467BD, 0x2CA02C
#: Opacity of the capture sphere: the waypoint inside it shows through, the sphere stands out of the
#: background as a halo 15 mm wide around the waypoint's sphere (about 14 px across at the default distance).
CAPTURE_OPACITY = 0.5
#: Scene path of the followed frame's axes (x red, y green, z blue), animated with the robot.
TOOL_AXES_PATH = "motion/tool_axes"
#: Length of the tool axes, as a share of the camera's distance from its target (0.3 m on the arm).
TOOL_AXES_SHARE = 0.08
#: Camera target [m] in the base frame, and the camera's offset from it in meshcat's y-up
#: camera frame (x, z, -y of the base frame).
CAMERA_TARGET, CAMERA_OFFSET = [1.4, 0.0, 0.4], [1.6, 1.5, 3.0]
#: The demo's waypoints: tool positions [m] in the base frame.
DEMO_WAYPOINTS = np.array([[2.5, 0.0, 0.3], [2.0, 0.8, 0.6], [2.2, -0.5, 1.0], [2.2, 0.3, 0.2]])


def check_motion_joints(path: str | Path, motion: Motion, robot: Robot, robot_name: str) -> None:
    """Refuse a motion whose joint columns do not match the robot's degrees of freedom.

    Raises:
        MotionFileError: both counts, e.g. a 6-joint profile shown on the 3-joint arm.
    """
    count, nv = motion.q.shape[1], robot.model.nv
    if count != nv:
        raise MotionFileError(
            path,
            f"has {count} joint column(s) (q1..q{count}) but {robot_name} has {nv} joint(s) (q1..q{nv}); "
            "expected a profile of this robot (give its --robot or --urdf)",
        )


def read_plan_json(path: str | Path) -> tuple[np.ndarray, np.ndarray | None, str | None]:
    """Planner points [m] and goal [m] from the output of ``spacearm plan --json``.

    Returns:
        ``(points, goal, robot)``: shape (M, 3), (3,) or ``None`` when the file has no goal, and
        the robot the plan was checked on (``None``: not recorded, or ``--geometry-only``).

    Raises:
        MotionFileError: missing file, larger than :data:`MAX_PLAN_BYTES`, not JSON (or nested
            too deeply to read), no ``points`` list of [x, y, z], a point or the goal not finite,
            more than :data:`MAX_MARKERS` points.
    """
    import json

    problem = input_problem(path)
    if problem is not None:
        shown = str(path) if str(path).strip() else "''"
        raise MotionFileError(shown, f"{problem} (expected the output of spacearm plan --json)")
    path = Path(path)
    expected = "expected JSON with a 'points' list of [x, y, z] (spacearm plan --json)"
    try:
        if path.stat().st_size > MAX_PLAN_BYTES:
            raise MotionFileError(path, f"larger than MAX_PLAN_BYTES = {MAX_PLAN_BYTES}; {expected}")
        data = json.loads(path.read_text(encoding="utf-8-sig"))
        points = np.asarray(data["points"], dtype=float)
        goal = np.asarray(data["goal"], dtype=float).reshape(3) if "goal" in data else None
        robot = str(data["robot"]) if isinstance(data.get("robot"), str) else None
    except OSError as exc:
        raise MotionFileError(path, f"cannot be read ({exc.strerror})") from None
    except RecursionError:
        raise MotionFileError(path, f"nested too deeply; {expected}") from None
    except (ValueError, KeyError, TypeError, IndexError, UnicodeDecodeError):
        raise MotionFileError(path, expected) from None
    if points.size == 0:
        points = points.reshape(0, 3)
    if points.ndim != 2 or points.shape[1] != 3:
        raise MotionFileError(path, f"'points' has shape {points.shape}; {expected}")
    if not np.all(np.isfinite(points)):
        raise MotionFileError(path, "a point is not finite")
    if goal is not None and not np.all(np.isfinite(goal)):
        raise MotionFileError(path, f"the goal {goal.tolist()} is not finite, expected [x, y, z] in metres")
    check_markers(path, len(points))
    return points, goal, robot


def mark_motion(
    motion: Motion,
    robot: Robot,
    *,
    waypoints: str | Path | None = None,
    plan: str | Path | None = None,
    frame: str | None = None,
    robot_name: str | None = None,
) -> Motion:
    """The motion with waypoints and planner points to mark.

    Args:
        motion: the motion to show.
        robot: the robot (waypoints given as joint positions are placed by its forward kinematics).
        waypoints: a waypoint CSV (``x,y,z`` [m, base frame] or ``q1..qN`` [rad]); its last
            point becomes the target (the capture sphere).
        plan: the output of ``spacearm plan --json``; its goal is the target unless the
            waypoints give one.
        frame: the frame the waypoints place (default: the arm's tool, another robot's last frame).
        robot_name: how ``spacearm plan`` names the robot shown; a plan checked on another robot is refused.

    Returns:
        A copy of ``motion`` with ``waypoints``, ``planner_points`` and ``target`` set.

    Raises:
        WaypointError, MotionFileError: a file that cannot be used, or too many points to mark.
    """
    if waypoints is not None:
        from ..motion.waypoints import read_waypoints
        from .curves import match_waypoint_times

        read = read_waypoints(waypoints, robot.joint_names, robot.model.nv)
        check_markers(waypoints, len(read.values))
        points = read.values
        kin = motion_kinematics(robot, frame)
        if read.kind == "q":
            times = match_waypoint_times(motion, points)
            points = kin.tool_position(points)
        else:
            times = match_waypoint_times(motion, points, kin.tool_position)
        if read.times is not None:
            times = read.times
        motion = replace(motion, waypoints=points, target=points[-1], waypoint_times=times)
    if plan is not None:
        points, goal, planned_for = read_plan_json(plan)
        if robot_name is not None and planned_for is not None and planned_for != robot_name:
            raise MotionFileError(
                plan, f"is a plan for {planned_for}, not for {robot_name} (give its --robot or --urdf)"
            )
        motion = replace(motion, planner_points=points, target=goal if motion.target is None else motion.target)
    return motion


def check_markers(what: str | Path, count: int) -> None:
    """Refuse more than :data:`MAX_MARKERS` points to mark.

    Raises:
        MotionFileError: naming ``what`` and the count.
    """
    if count > MAX_MARKERS:
        raise MotionFileError(what, f"{count} points to mark, more than MAX_MARKERS = {MAX_MARKERS}")


def demo_motion(robot: Robot) -> Motion:
    """A short built-in motion of the arm through :data:`DEMO_WAYPOINTS` at 0.3 m/s."""
    from ..motion.profiles import Waypoints, profile_from_waypoints

    waypoints = Waypoints(Path("demo"), "xyz", DEMO_WAYPOINTS, None, list(range(2, 2 + len(DEMO_WAYPOINTS))))
    profile = profile_from_waypoints(waypoints, robot, rate=ANIMATION_FPS)
    traj = profile.trajectory
    columns = {
        f"{name}{j + 1}": values[:, j] for name, values in (("dq", traj.qd), ("tau", profile.tau)) for j in range(3)
    }
    columns |= {"tip_speed": profile.tip_speed, "power": profile.power}
    return Motion(
        traj.t, traj.q, DEMO_WAYPOINTS.copy(), np.zeros((0, 3)), DEMO_WAYPOINTS[-1].copy(),
        columns=columns, waypoint_times=profile.knot_times,
    )  # fmt: skip


def _visualizer(zmq_url: str):
    import meshcat

    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL on connecting
        return meshcat.Visualizer(zmq_url=zmq_url)


def camera_placement(robot: Robot, motion: Motion | None, path: np.ndarray | None) -> tuple[list, list]:
    """Camera target [m] in the base frame and offset (meshcat's y-up camera frame) for a robot.

    The paper's arm gets :data:`CAMERA_TARGET` and :data:`CAMERA_OFFSET`; another robot is looked
    at from the same direction, at the centre of its joints and frame path, from a distance
    proportional to their extent.
    """
    from ..model.arm import is_paper_arm

    if is_paper_arm(robot) or motion is None:
        return CAMERA_TARGET, CAMERA_OFFSET
    import pinocchio as pin

    from ..model.batch import configuration_from_angles

    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, configuration_from_angles(robot.model, motion.q[:1])[0])
    points = [placement.translation for placement in data.oMi]
    if path is not None:
        points += list(path)
    cloud = np.array(points)
    low, high = cloud.min(axis=0), cloud.max(axis=0)
    extent = max(float(np.max(high - low)), 0.2)
    direction = np.asarray(CAMERA_OFFSET, dtype=float) / np.linalg.norm(CAMERA_OFFSET)
    return ((low + high) / 2).tolist(), (direction * 1.8 * extent).tolist()


def build_scene(
    zmq_url: str,
    robot: Robot,
    motion: Motion | None,
    *,
    pose_time: float | None = None,
    frame: str | None = None,
    floating=None,
):
    """Draw a robot and a motion into the meshcat server at ``zmq_url``.

    Args:
        zmq_url: the server's ZMQ URL.
        robot: the robot with its visual geometry (meshes resolved).
        motion: what to show, joint positions of this robot; ``None`` draws an empty scene
            (grid and background only).
        pose_time: show the robot still at this time [s] instead of an animation.
        frame: the frame whose path is drawn (default: the arm's tool, another robot's last frame).
        floating: the same robot on its free satellite
            (:class:`~spacearm_pin.model.floating.FloatingRobot`, with visuals) to show a motion
            with base poses: the satellite moves, the path is drawn in the inertial frame.

    Returns:
        The meshcat ``Visualizer``.
    """
    import meshcat.animation
    import meshcat.geometry as g
    import meshcat.transformations as tf
    from pinocchio.visualize import MeshcatVisualizer

    vis = _visualizer(zmq_url)
    vis.delete()
    kin = None if motion is None else motion_kinematics(robot, frame)
    path = None
    if motion is not None and kin is not None:
        stride = max(1, int(np.ceil(len(motion.q) / MAX_PATH_POINTS)))
        rows = np.concatenate([np.arange(len(motion.q))[:-1:stride], [len(motion.q) - 1]])
        path = kin.tool_position(motion.q[rows])
        if floating is not None and motion.base_pose is not None:  # base frame -> inertial frame, row by row
            import pinocchio as pin

            path = np.array([pin.XYZQUATToSE3(motion.base_pose[i]).act(p) for i, p in zip(rows, path, strict=True)])
    target, offset = camera_placement(robot, motion, path)
    vis["/Cameras/default"].set_transform(tf.translation_matrix(target))
    vis["/Cameras/default/rotated/<object>"].set_property("position", offset)
    if motion is None or path is None:
        return vis
    import pinocchio as pin

    from ..model.batch import configuration_from_angles

    moving = floating is not None and motion.base_pose is not None
    shown = floating if moving else robot
    from .contact_marks import contact_overlay, contact_time, show_contact

    t_contact = contact_time(motion)
    links = [] if motion.contact is None else motion.contact["links"]
    overlay = contact_overlay(shown.model, shown.visual_model, links)  # empty without a contact
    viz = MeshcatVisualizer(shown.model, overlay, shown.visual_model)  # visuals, and the contact's red copies
    if moving:
        frame_id = floating.frame_id(frame)
    else:
        from ..model.frames import frame_index

        frame_id = frame_index(robot.model, frame)

    from .satellite_axes import draw_satellite_axes, place_body_axes

    def display(node_vis, q) -> None:  # the robot, the tool axes (and the satellite's) at one configuration
        viz.viewer = node_vis
        viz.display(q)
        pin.updateFramePlacement(shown.model, viz.data, frame_id)
        node_vis[TOOL_AXES_PATH].set_transform(viz.data.oMf[frame_id].homogeneous)
        if moving:
            place_body_axes(node_vis, q)
        viz.viewer = vis

    def configurations(time):
        q = motion.at(time).reshape(-1, motion.q.shape[1])
        if not moving:
            return configuration_from_angles(robot.model, q)
        from ..model.floating_state import full_configuration

        return full_configuration(floating, q, motion.base_at(time).reshape(-1, 7))

    with contextlib.redirect_stdout(io.StringIO()):
        viz.initViewer(viewer=vis)
        viz.loadViewerModel(rootNodeName="spacearm", collision_color=[0.9, 0.05, 0.05, 1.0])
        viz.display_collisions = t_contact is not None  # placed with the robot, shown only from the contact on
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
            g.Sphere(CAPTURE_TOLERANCE),
            g.MeshLambertMaterial(color=CAPTURE_COLOR, opacity=CAPTURE_OPACITY, transparent=True),
        )
        node.set_transform(tf.translation_matrix(motion.target))
    _draw_axes(vis[TOOL_AXES_PATH], TOOL_AXES_SHARE * float(np.linalg.norm(offset)))
    if moving:
        draw_satellite_axes(vis, floating, motion.base_at(motion.t[0]).reshape(7))
    if pose_time is not None:
        display(vis, configurations(pose_time)[0])
        if t_contact is not None:
            show_contact(vis, pose_time >= t_contact)
        return vis
    display(vis, configurations(motion.t[0])[0])
    if t_contact is not None:
        show_contact(vis, motion.t[0] >= t_contact)
    anim = meshcat.animation.Animation(default_framerate=ANIMATION_FPS)
    times, _ = motion.frame_times()
    for index, q in enumerate(configurations(times)):
        with anim.at_frame(vis, index) as frame_vis:
            display(frame_vis, q)
            if t_contact is not None:
                show_contact(frame_vis, times[index] >= t_contact)
    vis.set_animation(anim, play=True, repetitions=1)
    return vis


def _draw_axes(node, length: float) -> None:
    """Three cylinders along x (red), y (green), z (blue) of a node's frame, each ``length`` [m] long."""
    from .satellite_axes import draw_axes

    draw_axes(node, length)


def page_data(robot: Robot, motion: Motion | None, pose_time: float | None = None, floating=None) -> dict:
    """What the page's script needs besides the scene: the curves, the tool axes' and the satellite axes' paths.

    Args:
        robot: the robot.
        motion: the motion (``None``: an empty scene).
        pose_time: the time [s] of a still pose (the plots' cursor stays there), or ``None``.
        floating: the robot on its satellite when the scene moves it (:func:`build_scene`): the
            page gets the satellite axes' toggle.

    Returns:
        ``{"curves": ..., "axes_path": [...] or None, "axes_visible": True, "satellite_axes_path":
        [...] or None}`` (see
        :func:`~spacearm_pin.viewer.curves.motion_curves`; ``curves["time"]["pose"]`` is
        ``pose_time``); an empty scene has neither.
    """
    from .curves import motion_curves

    if motion is None:
        return {"curves": None, "axes_path": None, "axes_visible": False, "satellite_axes_path": None}
    curves = motion_curves(motion, robot)
    curves["time"]["pose"] = pose_time
    if motion.contact:  # the page marks the first contact's time on every plot
        a, b = motion.contact["links"]
        curves["contact"] = {"t": float(motion.contact["t_s"]), "label": f"contact {a} - {b}"}
    return {
        "curves": curves,
        "axes_path": ["meshcat", *TOOL_AXES_PATH.split("/")],
        "axes_visible": True,
        "satellite_axes_path": satellite_axes_path(motion, floating),
    }


def satellite_axes_path(motion: Motion, floating) -> list[str] | None:
    """The satellite axes' node for the page's toggle, ``None`` when the scene draws none (a fixed base)."""
    from .satellite_axes import SATELLITE_AXES_PATH

    if floating is None or motion.base_pose is None:
        return None
    return ["meshcat", *SATELLITE_AXES_PATH.split("/")]


def static_html(
    robot: Robot, motion: Motion | None, *, pose_time: float | None = None, frame: str | None = None, floating=None
) -> str:
    """A self-contained HTML page of the scene and the motion's curves (meshcat's static export): plays offline.

    The curves (:mod:`~spacearm_pin.viewer.curves`) come from the motion: its angles, and the
    velocities, torques and the rest when ``motion.columns`` has them.

    Args:
        robot: the robot with its visual geometry.
        motion: the motion (``None``: an empty scene).
        pose_time: a still pose at this time [s] instead of the animation.
        frame: the frame whose path is drawn.
        floating: the robot on its free satellite, for a motion with base poses (see :func:`build_scene`).
    """
    from .server import MeshcatServer

    with MeshcatServer(serve_web=False) as server:
        vis = build_scene(server.zmq_url, robot, motion, pose_time=pose_time, frame=frame, floating=floating)
        try:
            html = vis.static_html()
        finally:
            vis.window.zmq_socket.close()
    from .page import static_page

    return static_page(html, page_data(robot, motion, pose_time, floating))
