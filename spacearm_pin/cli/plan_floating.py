"""``plan --base floating --method reactionless|min-rotation``: plans that spare the satellite.

``reactionless`` (six moving joints or more, prismatic ones left still): the reaction null space
(:mod:`~spacearm_pin.motion.reactionless`), the frame on a straight inertial line to the goal.
``min-rotation`` (any arm, the paper's 3-DOF one): the optimised joint path of
:mod:`~spacearm_pin.motion.min_rotation`. Either is flown with the satellite free
(:mod:`~spacearm_pin.motion.min_rotation_profile`) and compared with the fixed-base plan of the
same goal: the straight joint path to the goal's fixed-base IK, timed the same way.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

#: Output rate [Hz] of the planned motion's rows.
PLAN_RATE = 100.0
#: Times the reactionless motion is slowed down when a joint exceeds its velocity limit.
SLOWDOWN_TRIES = 4


def _refuse_fixed_base_options(args: argparse.Namespace) -> None:
    from .common import UsageError

    if args.method not in ("reactionless", "min-rotation"):
        raise UsageError(
            f"--method {args.method} with --base floating: the paper's planners are for a fixed base; a free "
            "satellite is planned with --method reactionless or min-rotation"
        )
    if args.base != "floating":
        raise UsageError(f"--method {args.method} plans for a free satellite: add --base floating")
    for option, given in (("--points", args.points), ("--step", args.step), ("--tol", args.tol),
                          ("--speed", args.speed)):  # fmt: skip
        if given is not None:
            raise UsageError(f"{option} is not used by --method {args.method}; leave it out")
    if args.geometry_only:
        raise UsageError(f"--geometry-only has no robot to plan for: leave it out with --method {args.method}")


def _start(args: argparse.Namespace, robot, attitude) -> Any:
    """Start joints: ``--q0``, or the IK of ``--start`` (X,Y,Z, base frame), else the middle of the joint ranges."""
    import numpy as np

    from ..motion.min_rotation import fixed_base_ik
    from .common import UsageError, parse_vector

    lower, upper, _ = robot.joint_ranges()
    middle = np.where(np.isfinite(lower + upper), 0.5 * (lower + upper), 0.0)
    if args.q0 is not None:
        if args.start is not None:
            raise UsageError("--q0 and --start both give the start: leave one out")
        q0 = np.array(parse_vector(args.q0, length=robot.n, name="--q0"))
        outside = [k for k in range(robot.n) if not lower[k] <= q0[k] <= upper[k]]
        if outside:
            k = outside[0]
            raise UsageError(
                f"--q0: joint {k + 1} ({robot.joint_names[k]}) at {q0[k]:g} is outside its range "
                f"[{lower[k]:g}, {upper[k]:g}]"
            )
        return q0
    if args.start is None:
        return middle
    start = np.array(parse_vector(args.start, length=3, name="--start"))
    q0 = fixed_base_ik(attitude, start, middle)
    miss = float(np.linalg.norm(attitude.local_frame(q0) - start))
    if miss > 1e-4:
        raise UsageError(f"--start {args.start}: not reachable by the frame (closest {miss:.3g} m away)")
    return q0


def _reactionless(robot, q0, goal, frame, collision=None) -> tuple[Any, dict[str, Any]]:
    """The reactionless motion slowed down for the velocity limits, ``collision``'s near pairs pushed apart."""
    import numpy as np
    import pinocchio as pin

    from ..model.floating_state import full_configuration
    from ..model.limits import TIP_SPEED_LIMIT
    from ..motion.min_rotation_profile import QUINTIC_PEAK
    from ..motion.reactionless import frame_in_inertial, reactionless_motion
    from ..motion.reactionless_tracking import moving_joints
    from ..motion.trajectory import JointTrajectory

    com0 = pin.centerOfMass(robot.model, robot.data, full_configuration(robot, q0)).copy()
    length = float(np.linalg.norm(goal - frame_in_inertial(robot, q0, com0, frame)))
    duration = max(1.02 * QUINTIC_PEAK * length / TIP_SPEED_LIMIT, 1.0)
    limits = np.asarray(robot.model.velocityLimit[6:], dtype=float)
    for _ in range(SLOWDOWN_TRIES):
        motion = reactionless_motion(
            robot, q0, goal, duration, rate=PLAN_RATE, frame=frame, joints=moving_joints(robot), collision=collision
        )
        over = float(np.max(np.abs(motion.qd) / limits))
        if over <= 1.0:
            break
        duration *= 1.05 * over
    qdd = np.gradient(motion.qd, motion.t, axis=0)
    return JointTrajectory(motion.t, motion.q, motion.qd, qdd), {
        "planner_attitude_deg": float(np.degrees(np.max(motion.attitude_rad))), "planner_miss_m": motion.miss_m,
    }  # fmt: skip


def _min_rotation(args, robot, q0, goal, frame) -> tuple[Any, dict[str, Any]]:
    import numpy as np

    from ..motion import min_rotation_waypoints  # the optimiser's settings, shared with torques --method min-rotation
    from ..motion.min_rotation import min_rotation_path
    from ..motion.min_rotation_timing import path_duration, timed_path
    from .common import motion_robot
    from .contacts import contact_model

    collision = contact_model(args, motion_robot(args))
    settings, collision = min_rotation_waypoints.planner_settings(robot, collision)
    path = min_rotation_path(robot, goal, q0, frame=frame, collision=collision, **settings)
    motion = timed_path(path, path_duration(robot, path, frame=frame), rate=PLAN_RATE)
    return motion, {
        "planner_largest_rotation_deg": float(np.degrees(path.largest_rad)),
        "planner_final_rotation_deg": float(np.degrees(path.final_rad)), "planner_miss_m": path.miss_m,
        "seeds": path.seeds,
    }  # fmt: skip


def plan_floating(args: argparse.Namespace) -> int:
    """``plan --method reactionless|min-rotation --base floating``: plan, fly, compare, write."""
    import numpy as np

    from ..csv_table import write_table_csv
    from ..finite import quiet_floating_point
    from ..motion.min_rotation import PathAttitude, fixed_base_ik
    from ..motion.min_rotation_profile import fly, line_duration, quintic_line
    from ..text import json_text
    from .common import check_outputs, floating_robot, motion_robot, parse_vector, resolve_urdf, robot_label
    from .contacts import contact_lines, contact_summary, contact_sweep, touched

    _refuse_fixed_base_options(args)
    check_outputs({"--out": args.out, "--plot": args.plot}, inputs=[resolve_urdf(args)])
    goal = np.array(parse_vector(args.goal, length=3, name="--goal"))
    robot = floating_robot(args)
    attitude = PathAttitude(robot, np.zeros(robot.n), args.frame)
    q0 = _start(args, robot, attitude)
    begun, begun_cpu = time.perf_counter(), time.process_time()
    with quiet_floating_point():
        if args.method == "reactionless":
            from .contacts import contact_model

            motion, planner = _reactionless(robot, q0, goal, args.frame, contact_model(args, motion_robot(args)))
        else:
            motion, planner = _min_rotation(args, robot, q0, goal, args.frame)
        planning_s, planning_cpu_s = time.perf_counter() - begun, time.process_time() - begun_cpu
        flown = fly(robot, motion, goal, args.frame)
        attitude = PathAttitude(robot, q0, args.frame)
        q_fixed = fixed_base_ik(attitude, goal, q0)
        line = quintic_line(q0, q_fixed, line_duration(robot, q0, q_fixed, args.frame), PLAN_RATE)
        fixed = fly(robot, line, goal, args.frame)
    sweep = contact_sweep(args, motion_robot(args))
    if sweep is not None:
        sweep.feed(motion.t, motion.q)
    contacts = contact_summary(sweep)
    from ..model.limits import CAPTURE_TOLERANCE
    from ..motion.frame_kinematics import joint_units
    from ..motion.limit_report import limit_report

    lower, upper, _ = robot.joint_ranges()
    moved = np.flatnonzero(np.ptp(motion.q, axis=0) > 0)  # the joints that move (a hand's fingers stay still)
    moved = moved if len(moved) else np.arange(robot.n)
    velocity = np.asarray(robot.model.velocityLimit[6:], float)
    limits = limit_report(
        motion.t, motion.q[:, moved], motion.qd[:, moved], lower[moved], upper[moved], velocity[moved],
        [robot.joint_names[k] for k in moved], [joint_units(robot.model)[6 + k] for k in moved],
    )  # fmt: skip

    data = {
        "method": args.method, "robot": robot_label(args), "frame": args.frame or robot.tool_frame,
        "goal_inertial_m": goal.tolist(), "q_start_rad": q0.tolist(), "q_end_rad": motion.q[-1].tolist(),
        "satellite": robot.satellite.to_dict(), "planning_s": planning_s, "planning_cpu_s": planning_cpu_s,
        **flown.summary(),
        "captured": flown.miss_m <= CAPTURE_TOLERANCE, "capture_tolerance_m": CAPTURE_TOLERANCE,
        "planner": planner, "limits": limits.to_dict(), "fixed_base_plan": fixed.summary(), **contacts,
    }  # fmt: skip
    if args.out:
        write_table_csv(args.out, flown.columns, flown.table)
    if args.plot:
        _plot(args.plot, flown, fixed, robot if robot.n == 3 else None, args.frame)
    if args.json:
        print(json_text(data))
    else:
        print(_text(data))
        print(limits.line())
        print(contact_lines(contacts, args.strict))
    return 1 if args.strict and (touched(contacts) or not data["captured"] or not limits.ok) else 0


def _text(data: dict[str, Any]) -> str:
    fixed = data["fixed_base_plan"]
    torques = ", ".join(f"{x:.4g}" for x in data["peak_torques"])
    return "\n".join([
        f"{data['method']}: {data['robot']}, frame {data['frame']}, goal {data['goal_inertial_m']} m (inertial), "
        f"{data['duration_s']:.4g} s, planned in {data['planning_s']:.3g} s",
        f"  satellite rotation: largest {data['largest_rotation_deg']:.4g} deg, final "
        f"{data['final_rotation_deg']:.4g} deg (the fixed-base plan: {fixed['largest_rotation_deg']:.4g} deg, "
        f"{fixed['final_rotation_deg']:.4g} deg)",
        f"  miss {data['miss_m'] * 1e3:.4g} mm ({'captured' if data['captured'] else 'NOT captured'} "
        f"within {data['capture_tolerance_m'] * 1e3:g} mm; the fixed-base plan misses by "
        f"{fixed['miss_m'] * 1e3:.4g} mm)",
        f"  peak torques {torques} (fixed-base plan: {', '.join(f'{x:.4g}' for x in fixed['peak_torques'])}), "
        f"peak power {data['peak_power_w']:.4g} W ({fixed['peak_power_w']:.4g} W), peak tip speed "
        f"{data['peak_tip_speed_m_s']:.4g} m/s",
    ])  # fmt: skip


#: Grid points per joint of the disturbance map in ``--plot``.
MAP_POINTS = 31


def _plot(path: str, flown, fixed, arm=None, frame: str | None = None) -> None:
    """The satellite's rotation over time (ours, the fixed-base plan's), our joints, and a 3-joint arm's map.

    The map: the disturbance map (rotation per metre of vertical tool motion over (θ2, θ3)) with our path.
    """
    import numpy as np

    from ..motion.floating_motion import rotation_angle
    from ..plots import _pyplot, _save

    plt = _pyplot()
    rows = 3 if arm is not None else 2
    fig, axes = plt.subplots(rows, 1, figsize=(8, 3 * rows), sharex=False)
    top, bottom = axes[0], axes[1]
    if arm is not None:
        from ..motion.min_rotation_map import disturbance_map

        lower, upper, _ = arm.joint_ranges()
        theta2, theta3 = (np.linspace(lower[k], upper[k], MAP_POINTS) for k in (1, 2))
        grid = np.degrees(disturbance_map(arm, theta2, theta3, np.array([0.0, 0.0, 1.0]), frame))
        shown = axes[2].pcolormesh(theta3, theta2, np.minimum(grid, np.nanpercentile(grid, 95)), shading="auto")
        fig.colorbar(shown, ax=axes[2], label="deg per m of vertical tool motion")
        axes[2].plot(flown.table[:, 3], flown.table[:, 2], "w-", lw=0.8, label="planned path")
        axes[2].set_xlabel("θ3 [rad]")
        axes[2].set_ylabel("θ2 [rad]")
        axes[2].set_title("disturbance map (Dubowsky-Torres), θ1 = 0")
        axes[2].legend(loc="upper right")
    for plan, label in ((flown, "planned"), (fixed, "fixed-base plan")):
        columns = plan.columns
        quat = plan.table[:, columns.index("base_qx") : columns.index("base_qw") + 1]
        top.plot(plan.table[:, 0], np.degrees(rotation_angle(quat)), label=label)
    top.set_ylabel("satellite rotation [deg]")
    top.legend()
    n = sum(1 for c in flown.columns if c.startswith("q") and c[1:].isdigit())
    for j in range(n):
        bottom.plot(flown.table[:, 0], flown.table[:, 1 + j], label=f"q{j + 1}")
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("joint [rad]")
    bottom.legend()
    fig.tight_layout()
    _save(fig, path)


#: Largest written profile taken as waypoints [bytes] (it is read whole: about 700 000 rows of
#: the arm's floating profile).
MAX_PROFILE_INPUT_BYTES = 256 * 2**20


def profile_waypoints(path: str, nv: int):
    """A written profile (``t,q1..qN,dq1..``, as ``plan --out`` and ``torques --out`` write) as joint waypoints.

    Every k-th row is kept (the last always) so that there are at most
    :data:`~spacearm_pin.motion.waypoints.MAX_WAYPOINTS`; ``None`` when the file is not a profile
    (then the waypoint reader handles it, and its errors).

    Args:
        path: the CSV.
        nv: the robot's joints.
    """
    import numpy as np

    from ..atomic import input_problem
    from ..motion.waypoints import MAX_WAYPOINTS, WaypointError, Waypoints

    if input_problem(path) is not None:  # a FIFO would block here: the waypoint reader says what it is
        return None
    joints = [f"q{k + 1}" for k in range(nv)]
    try:
        with open(path, encoding="utf-8-sig") as handle:
            header = [h.strip() for h in handle.readline().split(",")]
    except (OSError, UnicodeDecodeError):
        return None
    if header[: 1 + nv] != ["t", *joints] or "dq1" not in header:
        return None
    size = os.stat(path).st_size
    if size > MAX_PROFILE_INPUT_BYTES:
        raise WaypointError(path, f"{size} bytes, more than MAX_PROFILE_INPUT_BYTES = {MAX_PROFILE_INPUT_BYTES}")
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise WaypointError(path, f"is not a numeric profile ({exc})") from None
    if table.shape[1] != len(header) or len(table) < 2 or not np.all(np.isfinite(table)):
        raise WaypointError(path, f"expected {len(header)} finite numbers a row and at least 2 rows")
    t = table[:, 0]
    if np.any(np.diff(t) <= 0):
        raise WaypointError(path, "the times do not increase")
    keep = np.unique(np.append(np.arange(0, len(t), int(np.ceil(len(t) / MAX_WAYPOINTS))), len(t) - 1))
    from pathlib import Path

    return Waypoints(Path(path), "q", table[keep, 1 : 1 + nv], t[keep], [int(k) + 2 for k in keep])
