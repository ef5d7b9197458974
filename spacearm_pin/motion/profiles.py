"""Torque profiles from waypoint lists, for any fixed-base robot: waypoints -> IK -> motion -> RNEA.

The waypoints (:mod:`~spacearm_pin.motion.waypoints`) are joint positions or positions (and
orientations) of a followed frame; Cartesian ones go through IK seeded with the previous
waypoint (the arm's analytic IK, any other robot's numerical one). Two paths:

* ``joint`` (default): a C2 joint-space interpolation through the waypoints
  (:func:`~spacearm_pin.motion.trajectory.through_waypoints`: the clamped cubic spline's
  velocities at the waypoints, at rest at both ends). Where the spline would leave a joint's
  range between waypoints, that joint falls back to the shape-preserving interpolation, and
  the summary says so. Without ``t`` the timing follows the tip speed: segment durations
  proportional to the frame's travel, then scaled so that the peak tip speed is the limit.
* ``line``: the frame moves on straight lines between Cartesian waypoints at the tip speed,
  IK at every sample (:mod:`~spacearm_pin.motion.line_path`).

A profile has a row at every waypoint's time and :data:`PROBES_PER_SEGMENT` more probes per
segment (every path; a straight line's where they are finer than the rows) where the ranges and
peaks are also checked. Torques are Pinocchio's RNEA
with the robot's gravity and payload. :func:`plan_profile` builds the plan; the plan computes and
streams the rows (:class:`~.profile_plan.ProfilePlan`): an hour at 1 kHz is written in bounded
memory, the summary taken as it goes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..finite import check_finite, check_size
from ..model.limits import TIP_SPEED_LIMIT
from ..model.robot import Robot
from .frame_kinematics import FrameKinematics, Kinematics
from .kinematics import ArmKinematics, UnreachableError
from .peaks import LIMIT_KEYS, PeakTracker, format_summary  # noqa: F401 - part of this module's interface
from .profile_plan import (  # noqa: F401 - the plan and its rows were part of this module
    BLOCK_ROWS,
    PROFILE_COLUMNS,
    RANGE_TOL,
    ProfilePlan,
    TorqueProfile,
    profile_columns,
    profile_from_trajectory,
    profile_table,
    range_excess,
)
from .timing import knot_times_for_speed
from .trajectory import sample_times, through_waypoints, waypoint_derivatives
from .waypoints import (  # noqa: F401 - re-exported: the waypoint reader was part of this module
    MAX_WAYPOINT_BYTES,
    MAX_WAYPOINT_TIME,
    MAX_WAYPOINTS,
    WaypointError,
    Waypoints,
    read_waypoints,
)

#: Shortest time [s] between two waypoints (shorter ones would merge into one row, or
#: overflow the accelerations).
MIN_SEGMENT_DURATION = 1e-6
#: Times inside each segment, besides the output rows, at which the joint ranges are checked
#: and the peaks taken (every path; a straight line's only where they are finer than the rows).
PROBES_PER_SEGMENT = 32
#: Most rows of a profile: it streams (:meth:`ProfilePlan.blocks`), so only its row times are
#: held at once (8 bytes a row: 80 MB here; 2.8 hours at 1 kHz).
MAX_PROFILE_ROWS = 10_000_000
#: An end segment shorter than this share of the motion gets a note (its ramp from or to rest is in it).
SHORT_END_SEGMENT = 0.05
#: Paths through the waypoints (``--path``).
PATHS = ("joint", "line")
#: Planners of ``--track inertial`` (``--method``), and how the summary names each.
TRACK_METHODS = ("jacobian", "reactionless", "min-rotation")
TRACK_SCHEMES = {
    "jacobian": "straight lines in the inertial frame, generalized Jacobian",
    "reactionless": "straight lines in the inertial frame, the satellite's attitude held (reaction null space)",
    "min-rotation": "least-rotation joint paths between the waypoints (optimised, timed by the planner)",
}
#: FK agreement [m] between the arm's analytic kinematics and Pinocchio's for the analytic IK to be used.
ARM_FK_TOL = 1e-9


def motion_kinematics(robot: Robot, frame: str | None = None, elbow: str | None = None) -> Kinematics:
    """The kinematics of the followed frame: the arm's analytic one where it applies.

    Args:
        robot: the robot.
        frame: the frame (``None``: :func:`~spacearm_pin.model.frames.default_frame`).
        elbow: the arm's elbow branch (``up``, ``down``) or ``None``.

    Raises:
        FrameError: an unknown frame.
        SpacearmError: ``elbow`` on a robot without the arm's analytic IK.
    """
    from ..model.arm import NotTheArmError

    generic = FrameKinematics(robot.model, frame)
    try:
        arm = ArmKinematics.from_model(robot.model, elbow)
    except NotTheArmError:
        arm = None
    if arm is not None and generic.frame == ArmKinematics.frame:
        fractions = np.array([[0.1, 0.7, 0.4], [0.9, 0.2, 0.6], [0.3, 0.5, 0.95]])
        q = arm.lower + fractions * (arm.upper - arm.lower)  # three configurations spread over the ranges
        if np.max(np.abs(arm.tool_position(q) - generic.tool_position(q))) <= ARM_FK_TOL:
            return arm
    if elbow is not None:
        from ..exceptions import SpacearmError

        raise SpacearmError(
            f"--elbow {elbow}: only the paper's arm (frame tool) has elbow branches; leave it out "
            "(the numerical IK follows the branch of the previous waypoint)"
        )
    return generic


def joint_waypoints(waypoints: Waypoints, kin: Kinematics) -> np.ndarray:
    """Joint positions [rad or m] of each waypoint, shape (K, nv): IK seeded with the previous one.

    Raises:
        WaypointError: a waypoint out of reach or out of the joint ranges, naming its row.
    """
    from .frame_kinematics import joint_units

    out = []
    nv = len(kin.lower)
    units = joint_units(kin.model) if isinstance(kin, FrameKinematics) else ["rad"] * nv
    previous = np.clip(np.zeros(nv), kin.lower, kin.upper)
    for k, value in enumerate(waypoints.values):
        if waypoints.kind == "q":
            q = value
            bad = np.flatnonzero((q < kin.lower - RANGE_TOL) | (q > kin.upper + RANGE_TOL))
            if bad.size:
                j = int(bad[0])
                raise WaypointError(
                    waypoints.path,
                    f"q{j + 1} = {q[j]:.6g} {units[j]} is outside joint {j + 1}'s range "
                    f"[{kin.lower[j]:.6g}, {kin.upper[j]:.6g}]",
                    waypoints.rows[k],
                )
        else:
            rotation = None if waypoints.rotations is None else waypoints.rotations[k]
            try:
                q = kin.inverse(value, previous, rotation)
            except UnreachableError as exc:
                raise WaypointError(waypoints.path, str(exc), waypoints.rows[k]) from None
        out.append(q)
        previous = q
    return np.array(out)


def plan_profile(
    waypoints: Waypoints,
    robot: Robot,
    *,
    rate: float = 100.0,
    speed: float = TIP_SPEED_LIMIT,
    jobs: int = 1,
    frame: str | None = None,
    path: str = "joint",
    elbow: str | None = None,
    table1: bool | None = None,
    floating: Any = None,
    track: str = "base",
    method: str = "jacobian",
    collision: Any = None,
) -> ProfilePlan:
    """Everything of a torque profile but its rows: IK of the waypoints, timing, interpolation.

    Args:
        waypoints: from :func:`read_waypoints` (with the robot's joints).
        robot: the robot (Pinocchio model with its gravity and payload).
        rate: output rate [Hz]; rows also at every waypoint time.
        speed: tip speed [m/s] used when the waypoints have no times.
        jobs: threads for the batched RNEA.
        frame: the followed frame (default: the arm's tool, another robot's last frame).
        path: ``joint`` or ``line`` (:data:`PATHS`).
        elbow: the arm's elbow branch.
        table1: hold the motion to table 1's tip speed and power (default: when the robot is
            the paper's arm).
        floating: the same URDF as a :class:`~spacearm_pin.model.floating.FloatingRobot` to
            free the satellite (:meth:`ProfilePlan.set_floating`); ``None`` for a fixed base.
        track: ``base`` (the waypoints are reached in the base frame: the fixed-base plan) or
            ``inertial`` (with ``floating``: in the inertial frame, on straight lines, by the
            generalized Jacobian; implies the line path).
        method: with ``track="inertial"``, :data:`TRACK_METHODS`: ``jacobian`` (the generalized
            Jacobian), ``reactionless`` (the same lines, the satellite's attitude held:
            :mod:`~spacearm_pin.motion.reactionless_tracking`) or ``min-rotation`` (least-rotation
            joint paths between the waypoints, timed by the planner:
            :mod:`~spacearm_pin.motion.min_rotation_waypoints`).
        collision: with ``min-rotation``, the robot's collision model (the optimiser's clearance).

    Raises:
        WaypointError: unreachable waypoint, two waypoints closer than
            :data:`MIN_SEGMENT_DURATION`, a motion leaving the joint ranges, ``--path line`` with
            joint waypoints.
        TooLargeError: more than :data:`MAX_PROFILE_ROWS` rows.
    """
    if path not in PATHS:
        raise WaypointError(waypoints.path, f"path {path!r}: expected one of {', '.join(PATHS)}")
    if track not in ("base", "inertial"):
        raise WaypointError(waypoints.path, f"track {track!r}: expected base or inertial")
    if track == "inertial":
        if floating is None or waypoints.kind != "xyz":
            raise WaypointError(
                waypoints.path,
                "--track inertial needs --base floating and x,y,z waypoints (positions in inertial space)",
            )
        path = "line"
    if method not in TRACK_METHODS or (method != "jacobian" and track != "inertial"):
        raise WaypointError(
            waypoints.path, f"method {method!r}: expected one of {', '.join(TRACK_METHODS)}, with track inertial"
        )
    if method == "min-rotation" and waypoints.times is not None:
        raise WaypointError(
            waypoints.path, "has a t column, and --method min-rotation times its segments: leave the t column out"
        )
    if method == "min-rotation" and waypoints.rotations is not None:
        raise WaypointError(
            waypoints.path, "has orientation columns, and --method min-rotation plans the frame's position only: "
            "leave them out, or use --method jacobian (or reactionless, 9 moving joints) to track the orientation",
        )  # fmt: skip
    if path == "line" and waypoints.kind != "xyz":
        raise WaypointError(
            waypoints.path, "--path line moves the frame along straight lines: expected x,y,z waypoints"
        )
    kin = motion_kinematics(robot, frame, elbow)
    q_knots = joint_waypoints(waypoints, kin)
    timed = waypoints.times is not None
    t_knots: np.ndarray = np.arange(len(q_knots), dtype=float) if waypoints.times is None else waypoints.times
    shape_preserving = np.zeros(robot.model.nv, dtype=bool)
    notes: list[str] = []
    line = tracking = None
    if method == "min-rotation":
        tracking = _min_rotation_tracking(waypoints, floating, q_knots[0], kin.frame, collision, speed)
        t_knots, q_knots = tracking.t_knots, tracking.q_knots
    elif path == "line":
        from .line_path import LinePath, segment_durations

        if not timed:
            durations = segment_durations(waypoints.values, speed)
            still = np.flatnonzero(durations == 0.0)
            if still.size:
                raise WaypointError(
                    waypoints.path,
                    "repeats the previous position: --path line moves at the tip speed (give times in a t column "
                    "for a turn in place)",
                    waypoints.rows[int(still[0]) + 1],
                )
            t_knots = np.concatenate([[0.0], np.cumsum(durations)])
        line = LinePath(t_knots, waypoints.values, waypoints.rotations)
    else:
        # The overshoot is decided on the motion's own times; a joint that goes shape-preserving
        # changes the timing, which is then redone (and checked again) with it.
        for _ in range(robot.model.nv + 1):
            if not timed:
                t_knots = knot_times_for_speed(q_knots, kin, speed, waypoints.rows, waypoints.path, shape_preserving)
            more, found = _spline_overshoot(t_knots, q_knots, kin, waypoints, shape_preserving)
            if not more.any():
                break
            shape_preserving, notes = shape_preserving | more, notes + found
    if not timed and not t_knots[-1] <= MAX_WAYPOINT_TIME:
        raise WaypointError(
            waypoints.path,
            f"at --speed {speed:g} m/s the motion would last {t_knots[-1]:.3g} s, more than MAX_WAYPOINT_TIME = "
            f"{MAX_WAYPOINT_TIME:g} s (beyond which the rows' times lose their resolution): raise --speed",
        )
    steps = np.diff(t_knots)
    if path == "joint" and len(steps) >= 3:
        total = float(t_knots[-1] - t_knots[0])
        ends = [(name, steps[k]) for name, k in (("first", 0), ("last", -1)) if steps[k] < SHORT_END_SEGMENT * total]
        if ends:
            shown = " and ".join(f"{name} ({duration:.3g} s)" for name, duration in ends)
            notes.append(
                f"the motion starts or ends at rest within its {shown} segment, of a {total:.3g} s motion: the "
                "acceleration from or to rest is squeezed into it (the largest torques are there); space the first "
                "and last waypoints further apart or give times"
            )
    shortest = int(np.argmin(steps))
    if not steps[shortest] >= MIN_SEGMENT_DURATION:
        how = "spread the waypoint times" if timed else "lower --speed"
        raise WaypointError(
            waypoints.path,
            f"rows {waypoints.rows[shortest]} and {waypoints.rows[shortest + 1]} are {steps[shortest]:.3g} s apart, "
            f"expected at least MIN_SEGMENT_DURATION = {MIN_SEGMENT_DURATION:g} s ({how})",
        )
    duration = float(t_knots[-1] - t_knots[0])
    how = "lower --rate" + ("" if timed else " or raise --speed")
    check_size(
        "the profile", duration * rate + len(t_knots), "rows", MAX_PROFILE_ROWS, "MAX_PROFILE_ROWS",
        f"it lasts {duration:.4g} s at {rate:g} Hz: {how}",
    )  # fmt: skip
    t = sample_times(duration, rate, extra=t_knots, start=float(t_knots[0]))
    if table1 is None:
        from ..model.arm import is_paper_arm

        table1 = is_paper_arm(robot)
    hint = (
        f"the shortest segment, rows {waypoints.rows[shortest]} to {waypoints.rows[shortest + 1]}, lasts "
        f"{steps[shortest]:.3g} s (expected a slower motion: longer times or a lower --speed)"
    )
    tracker = PeakTracker(robot.model, speed=speed, table1=table1, overflow_hint=hint, timed_by_speed=not timed)
    tracker.set_frames(floating=floating is not None, timing="inertial" if track == "inertial" else "base")
    tracker.describe(
        frame=kin.frame, path=path, waypoints=len(t_knots), waypoint_times=t_knots, duration=duration,
        shape_preserving=shape_preserving, notes=notes,
    )  # fmt: skip
    if waypoints.kind == "xyz" and floating is None:  # with the satellite free, the misses are the inertial ones
        tracker.waypoint_miss = float(np.max(np.linalg.norm(kin.tool_position(q_knots) - waypoints.values, axis=1)))
    knots = None if path == "line" else waypoint_derivatives(t_knots, q_knots, shape_preserving)
    plan = ProfilePlan(robot, kin, waypoints, t_knots, q_knots, t, path, tracker, knots, line, jobs)
    if track == "inertial":
        from .inertial_tracking import InertialTracking
        from .reactionless_tracking import ReactionlessTracking

        if tracking is None:
            assert line is not None  # the inertial track is a line path
            kind = ReactionlessTracking if method == "reactionless" else InertialTracking
            tracking = kind(floating, line, q_knots[0], kin.frame)
        plan.tracking, plan.method = tracking, method
        tracker.info["interpolation"]["scheme"] = TRACK_SCHEMES[method]
        if method == "min-rotation":
            tracker.slower_reason = (
                "; --method min-rotation times each segment by one quintic of its path whose peak rate would reach "
                "--speed (or a joint's limit) where the path is fastest per unit of it: elsewhere the frame is slower"
            )
    if floating is not None:
        plan.set_floating(floating)
    # Probes inside every segment: ranges and peaks between the rows (a rate below the motion's cannot hide a
    # peak). A straight line's probes are solved by IK one after the other, checked for branch jumps: they are
    # taken only where they are closer together than the rows (else the rows are the finer check).
    if path == "line" and plan.tracking is None and np.max(steps) / PROBES_PER_SEGMENT > 1.0 / rate:
        return plan
    fractions = (np.arange(PROBES_PER_SEGMENT) + 0.5) / PROBES_PER_SEGMENT
    t_probe = (t_knots[:-1, None] + fractions[None, :] * steps[:, None]).ravel()
    probes = plan.evaluate(t_probe, q_knots[0], rows=False)
    check_finite(dict(zip(profile_columns(robot.model.nv), profile_table(probes).T, strict=True)), hint)
    tracker.update(probes, rows=False)
    return plan


def _min_rotation_tracking(waypoints: Waypoints, floating, q0: np.ndarray, frame: str, collision, speed: float):
    """The chained least-rotation paths (:class:`~.min_rotation_waypoints.MinRotationTracking`) through the waypoints.

    Raises:
        WaypointError: a segment's goal not captured, naming its rows.
    """
    from . import min_rotation_waypoints as chained

    try:
        return chained.MinRotationTracking(
            floating, waypoints.values, q0, frame, collision=collision, tip_speed=speed
        )  # fmt: skip
    except chained.SegmentError as exc:
        rows = waypoints.rows
        raise WaypointError(
            waypoints.path, f"--method min-rotation from row {rows[exc.segment]} to row {rows[exc.segment + 1]}: "
            f"{exc.reason}",
        ) from None  # fmt: skip


def _spline_overshoot(
    t_knots: np.ndarray, q_knots: np.ndarray, kin: Kinematics, waypoints: Waypoints, shape_preserving: np.ndarray
) -> tuple[np.ndarray, list[str]]:
    """Joints, among the spline's, that leave their range between waypoints, and a note for each.

    Args:
        t_knots: the waypoint times [s], shape (K,).
        q_knots: the waypoints [rad or m], shape (K, nv).
        kin: the frame's kinematics (its joint ranges).
        waypoints: the waypoints as read (their rows, for the notes).
        shape_preserving: joints already shape-preserving, shape (nv,).

    Returns:
        ``(joints, notes)``: a mask of the joints to switch to the shape-preserving scheme, (nv,).
    """
    from .frame_kinematics import joint_units

    fractions = np.linspace(0.0, 1.0, PROBES_PER_SEGMENT + 2)[1:-1]
    t_probe = (t_knots[:-1, None] + fractions[None, :] * np.diff(t_knots)[:, None]).ravel()
    knots = waypoint_derivatives(t_knots, q_knots, shape_preserving)
    q = through_waypoints(t_knots, q_knots, t_probe, knots).q
    over = range_excess(q, kin)
    fallback = np.any(over > RANGE_TOL, axis=0) & ~shape_preserving
    units = joint_units(kin.model) if isinstance(kin, FrameKinematics) else ["rad"] * len(fallback)
    notes = []
    rows = waypoints.rows
    for j in np.flatnonzero(fallback):
        i = int(np.argmax(over[:, j]))
        k = i // PROBES_PER_SEGMENT
        notes.append(
            f"joint {j + 1}: the spline through the waypoints overshoots its range between rows {rows[k]} and "
            f"{rows[k + 1]} (by {over[i, j]:.3g} {units[j]}); this joint uses the shape-preserving interpolation "
            "instead"
        )
    return fallback, notes


def profile_from_waypoints(waypoints: Waypoints, robot: Robot, **options: Any) -> TorqueProfile:
    """Torque profile through waypoints, in memory: :func:`plan_profile`, then every row.

    Args:
        waypoints: from :func:`read_waypoints`.
        robot: the robot (Pinocchio model; its gravity is used, zero by default).
        **options: those of :func:`plan_profile` (``rate`` [Hz], ``speed`` [m/s], ``jobs``,
            ``frame``, ``path``, ``elbow``, ``table1``, ``floating``, ``track``).

    Raises:
        WaypointError, TooLargeError, NonFiniteError: see :func:`plan_profile` and
            :meth:`ProfilePlan.blocks`.
    """
    return plan_profile(waypoints, robot, **options).profile()
