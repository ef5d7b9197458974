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
with the robot's gravity and payload. A profile streams (:meth:`ProfilePlan.blocks`): an hour at
1 kHz is written in bounded memory, the summary taken as it goes.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..finite import check_finite, check_size
from ..model.batch import BatchRnea
from ..model.floating import BASE_NQ
from ..model.limits import TIP_SPEED_LIMIT
from ..model.robot import Robot
from .frame_kinematics import FrameKinematics, Kinematics
from .kinematics import ArmKinematics, UnreachableError
from .peaks import LIMIT_KEYS, PeakTracker, format_summary  # noqa: F401 - part of this module's interface
from .timing import knot_times_for_speed
from .trajectory import JointTrajectory, sample_times, segment_index, through_waypoints, waypoint_derivatives
from .waypoints import (  # noqa: F401 - re-exported: the waypoint reader was part of this module
    MAX_WAYPOINT_BYTES,
    MAX_WAYPOINT_TIME,
    MAX_WAYPOINTS,
    WaypointError,
    Waypoints,
    read_waypoints,
)

#: Joint-range tolerance [rad or m] of the sampled motion.
RANGE_TOL = 1e-9
#: Shortest time [s] between two waypoints (shorter ones would merge into one row, or
#: overflow the accelerations).
MIN_SEGMENT_DURATION = 1e-6
#: Times inside each segment, besides the output rows, at which the joint ranges are checked
#: and the peaks taken (every path; a straight line's only where they are finer than the rows).
PROBES_PER_SEGMENT = 32
#: Rows computed and written at once.
BLOCK_ROWS = 16_384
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


def profile_columns(nv: int) -> list[str]:
    """CSV columns: ``t, q1..qN, dq1..dqN, ddq1..ddqN, tau1..tauN, x, y, z, tip_speed, power``."""
    joints = [f"{prefix}{k + 1}" for prefix in ("q", "dq", "ddq", "tau") for k in range(nv)]
    return ["t", *joints, "x", "y", "z", "tip_speed", "power"]


#: The arm's columns.
PROFILE_COLUMNS = profile_columns(3)


@dataclass(frozen=True)
class TorqueProfile:
    """A torque profile and its figures.

    Attributes:
        trajectory: the joint trajectory.
        tau: joint torques [N m or N] by Pinocchio's RNEA, shape (N, nv).
        p_tool: the followed frame's positions [m] in the base frame, shape (N, 3).
        tip_speed: its speed [m/s], shape (N,).
        power: sum of absolute joint powers [W], shape (N,).
        knot_times: waypoint times [s], shape (K,).
        q_knots: waypoint joint positions [rad or m], shape (K, nv).
        summary: peak figures against the limits (:class:`~spacearm_pin.motion.peaks.PeakTracker`).
        base: with the satellite free, the base columns
            (:data:`~spacearm_pin.motion.floating_motion.BASE_COLUMNS`), shape (N, 13); then
            ``p_tool`` and ``tip_speed`` are in the inertial frame. ``None`` for a fixed base.
        tip_speed_base: with the satellite free, the frame's speed [m/s] relative to the base
            (base frame: the speed ``--speed`` times), shape (N,); ``None`` for a fixed base
            (``tip_speed`` is that speed).
    """

    trajectory: JointTrajectory
    tau: np.ndarray
    p_tool: np.ndarray
    tip_speed: np.ndarray
    power: np.ndarray
    knot_times: np.ndarray
    q_knots: np.ndarray
    summary: dict[str, Any] = field(default_factory=dict)
    base: np.ndarray | None = None
    tip_speed_base: np.ndarray | None = None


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


def _range_excess(q: np.ndarray, kin: Kinematics) -> np.ndarray:
    """How far [rad or m] each sample is outside each joint's range (<= 0 inside), shape (N, nv)."""
    return np.maximum(kin.lower - q, q - kin.upper)


@dataclass
class ProfilePlan:
    """A torque profile ready to be computed block by block.

    Attributes:
        robot: the robot (its model carries gravity and any payload).
        kin: the followed frame's kinematics.
        waypoints: the waypoints as read.
        t_knots: waypoint times [s], shape (K,).
        q_knots: waypoint joint positions [rad or m], shape (K, nv).
        t: the rows' times [s], shape (N,).
        path: ``joint`` or ``line``.
        tracker: the running peaks and the summary.
        knots: joint path: velocities and accelerations at the waypoints, each (K, nv).
        line: line path: the Cartesian path.
        jobs: threads for the batched RNEA.
        floating: with the satellite free, its dynamics
            (:class:`~spacearm_pin.motion.floating_motion.FloatingProfile`, see
            :meth:`set_floating`); ``None`` for a fixed base.
        tracking: with ``--track inertial``, the joint motion that keeps the tool on the lines in
            the inertial frame (:class:`~spacearm_pin.motion.inertial_tracking.InertialTracking`),
            or the chained least-rotation paths.
        method: with ``--track inertial``, its planner (:data:`TRACK_METHODS`).
        final_rotation: the satellite's rotation [rad] from its start at the last row (after :meth:`blocks`).
    """

    robot: Robot
    kin: Kinematics
    waypoints: Waypoints
    t_knots: np.ndarray
    q_knots: np.ndarray
    t: np.ndarray
    path: str
    tracker: PeakTracker
    knots: tuple[np.ndarray, np.ndarray] | None = None
    line: Any = None
    jobs: int = 1
    floating: Any = None
    tracking: Any = None
    method: str | None = None
    final_rotation: float | None = None
    _jacobians: Any = field(default=None, repr=False)
    _probes: PeakTracker | None = field(default=None, repr=False)

    @property
    def columns(self) -> list[str]:
        """The CSV columns (:func:`profile_columns`, then the base's with the satellite free)."""
        extra = [] if self.floating is None else self.floating.columns
        return [*profile_columns(self.robot.model.nv), *extra]

    def set_floating(self, robot, frame: str | None = None) -> None:
        """Free the satellite: reduced torques, the base's reaction, the frame in the inertial frame.

        Args:
            robot: the same URDF as a :class:`~spacearm_pin.model.floating.FloatingRobot`.
            frame: the followed frame (default the plan's).
        """
        from .floating_motion import FloatingProfile

        last = [self.q_knots[0]]

        def joint_motion(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            traj = self._trajectory(t, last[0], accelerations=False)
            last[0] = traj.q[-1]
            return traj.q, traj.qd

        followed = frame or self.kin.frame
        kin = self.kin if followed == self.kin.frame else None  # the fixed-base kinematics of the same frame
        self.floating = FloatingProfile(robot, joint_motion, followed, self.jobs, kin=kin)

    def _trajectory(self, t: np.ndarray, seed: np.ndarray, accelerations: bool = True) -> JointTrajectory:
        if self.tracking is not None:
            return self.tracking.trajectory(t, accelerations=accelerations)
        if self.line is None:
            return through_waypoints(self.t_knots, self.q_knots, t, self.knots)
        from .line_path import LineUnreachableError, line_trajectory

        if self._jacobians is None:  # the arm's analytic IK; Pinocchio's Jacobians of its tool frame
            self._jacobians = self.kin if isinstance(self.kin, FrameKinematics) else FrameKinematics(self.robot.model)
        kin = self.kin

        def ik(p, previous, rotation):  # the seed's branch or nothing: no restarts on a continuous path
            if isinstance(kin, FrameKinematics):
                return kin.inverse(p, previous, rotation, restarts=0)
            return kin.inverse(p, previous, rotation)

        try:
            return line_trajectory(self.line, t, self._jacobians, ik, seed)
        except LineUnreachableError as exc:
            k = int(segment_index(self.t_knots, np.array([exc.t]))[0])
            rows = self.waypoints.rows
            raise WaypointError(
                self.waypoints.path,
                f"the straight line between rows {rows[k]} and {rows[k + 1]}, at t = {exc.t:.6g} s: {exc.error}",
            ) from None

    def evaluate(self, t: np.ndarray, seed: np.ndarray, rows: bool = True) -> TorqueProfile:
        """The profile at times ``t`` [s] (a block of rows), with ``seed`` the line path's last q.

        ``rows=False`` marks probes between the rows (with the satellite free, they carry
        torques, joint speeds and the frame's speed; no positions).
        """
        traj = self._trajectory(t, seed)
        over = _range_excess(traj.q, self.kin)
        if np.any(over > RANGE_TOL):
            i, j = np.unravel_index(np.argmax(over), over.shape)
            k = int(segment_index(self.t_knots, np.array([t[i]]))[0])
            lines = self.waypoints.rows
            raise WaypointError(
                self.waypoints.path,
                f"the motion between rows {lines[k]} and {lines[k + 1]} leaves joint {j + 1}'s range "
                f"[{self.kin.lower[j]:.6g}, {self.kin.upper[j]:.6g}] (reaches {traj.q[i, j]:.6g} at t = {t[i]:.4g} s)",
            )
        if self.floating is None:
            return profile_from_trajectory(self.robot, self.kin, traj, self.t_knots, self.q_knots, jobs=self.jobs)
        tau = self.floating.torques(traj.q, traj.qd, traj.qdd)
        power = np.sum(np.abs(tau * traj.qd), axis=1)
        relative = np.linalg.norm(self.kin.tool_velocity(traj.q, traj.qd), axis=1)  # in the base frame
        if not rows:  # probes between the rows: no positions (the base's attitude moves on at rows), speeds
            speed = self.floating.frame_speeds(traj.q, traj.qd)
            zeros = np.zeros((len(t), 3))
            return TorqueProfile(traj, tau, zeros, speed, power, self.t_knots, self.q_knots, tip_speed_base=relative)
        base, p_frame, speed = self.floating.rows(t, traj.q, traj.qd)
        return TorqueProfile(
            traj, tau, p_frame, speed, power, self.t_knots, self.q_knots, base=base, tip_speed_base=relative
        )

    def blocks(self, rows: int = BLOCK_ROWS) -> Iterator[np.ndarray]:
        """The profile's rows, :func:`profile_columns`, in blocks of ``rows``; updates :attr:`tracker`.

        Raises:
            WaypointError: the motion leaves a joint range, or the line path a reachable pose.
            NonFiniteError: a torque, speed or power overflows.
        """
        import copy

        if self._probes is None:  # the peaks of the probes: the start of every pass over the rows
            self._probes = copy.deepcopy(self.tracker)
        else:
            self.tracker = copy.deepcopy(self._probes)
            if self.floating is not None:  # the satellite starts again at rest, its waypoint records empty
                self.set_floating(self.floating.robot, self.floating.frame)
        seed = self.q_knots[0]
        for start in range(0, len(self.t), rows):
            part = self.evaluate(self.t[start : start + rows], seed)
            seed = part.trajectory.q[-1]
            table = profile_table(part)
            check_finite(dict(zip(self.columns, table.T, strict=True)), self.tracker.overflow_hint)
            self.tracker.update(part)
            if self.floating is not None:
                if part.base is not None:
                    from .floating_motion import rotation_angle

                    self.final_rotation = float(rotation_angle(part.base[-1:, 3:7])[0])
                at_knots = np.isin(part.trajectory.t, self.t_knots)
                self.floating.at_waypoints.extend(part.p_tool[at_knots])
                reaction = self.floating.reaction
                if len(reaction.rotations) == len(at_knots):
                    self.floating.rotations_at_waypoints.extend(reaction.rotations[at_knots])
                elif np.any(at_knots) and part.base is not None:  # batched rows: the orientation at waypoints only
                    poses = part.base[at_knots, :BASE_NQ]  # base_link origin and quaternion
                    self.floating.rotations_at_waypoints.extend(
                        reaction.frame_rotations(part.trajectory.q[at_knots], poses)
                    )
            yield table

    def floating_summary(self) -> dict[str, Any]:
        """The satellite's reaction, after :meth:`blocks` (``{"base": "fixed"}`` for a fixed base).

        Its largest rotation, the momentum left (a check: zero up to rounding), and the frame's
        miss [m] at every Cartesian waypoint in the inertial frame (``None`` for joint waypoints).
        """
        if self.floating is None:
            return {"base": "fixed"}
        misses = turns = None
        if self.waypoints.kind == "xyz" and len(self.floating.at_waypoints) == len(self.t_knots):
            reached = np.array(self.floating.at_waypoints)
            misses = np.linalg.norm(reached - self.waypoints.values, axis=1).tolist()
            if self.waypoints.rotations is not None:
                import pinocchio as pin

                turned = zip(self.floating.rotations_at_waypoints, self.waypoints.rotations, strict=True)
                turns = [float(np.linalg.norm(pin.log3(wanted.T @ got))) for got, wanted in turned]
        return {
            "base": "floating",
            "satellite": self.floating.robot.satellite.to_dict(),
            "max_base_rotation_rad": self.floating.max_rotation,
            "final_base_rotation_rad": self.final_rotation,
            **({} if self.method is None else {"track_method": self.method}),
            **self._planner_segments(),
            "max_momentum": self.floating.reaction.max_momentum,
            "waypoint_miss_inertial_m": misses,
            "max_waypoint_miss_inertial_m": None if misses is None else max(misses),
            "waypoint_orientation_miss_inertial_rad": turns,
        }

    def _planner_segments(self) -> dict[str, Any]:
        """``--method min-rotation``: the planner's own account of each segment (else nothing)."""
        if not hasattr(self.tracking, "planner_summary"):
            return {}
        return {"planner_segments": self.tracking.planner_summary()}

    def profile(self) -> TorqueProfile:
        """The whole profile in memory, with its summary."""
        table = np.concatenate(list(self.blocks()))
        nv = self.robot.model.nv
        end = 4 * nv + 6
        traj = JointTrajectory(table[:, 0], *(table[:, 1 + k * nv : 1 + (k + 1) * nv] for k in range(3)))
        return TorqueProfile(
            traj, table[:, 1 + 3 * nv : 1 + 4 * nv], table[:, end - 5 : end - 2], table[:, end - 2], table[:, end - 1],
            self.t_knots, self.q_knots, self.tracker.summary(), None if self.floating is None else table[:, end:],
        )  # fmt: skip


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
    over = _range_excess(q, kin)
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


def profile_from_trajectory(
    robot: Robot,
    kin: Kinematics,
    traj: JointTrajectory,
    t_knots: np.ndarray,
    q_knots: np.ndarray,
    *,
    jobs: int = 1,
) -> TorqueProfile:
    """Torques (Pinocchio's RNEA), frame positions, tip speeds and powers along a trajectory.

    Args:
        robot: the robot.
        kin: the followed frame's kinematics.
        traj: the sampled joint trajectory.
        t_knots: waypoint times [s], shape (K,).
        q_knots: waypoint positions [rad or m], shape (K, nv).
        jobs: threads for the batched RNEA.

    Returns:
        The profile, without its summary.
    """
    tau = BatchRnea(robot.model, jobs=jobs)(traj.q, traj.qd, traj.qdd)
    p_tool = kin.tool_position(traj.q)
    tip_speed = np.linalg.norm(kin.tool_velocity(traj.q, traj.qd), axis=1)
    power = np.sum(np.abs(tau * traj.qd), axis=1)
    return TorqueProfile(traj, tau, p_tool, tip_speed, power, np.asarray(t_knots, float), np.asarray(q_knots))


def profile_table(profile: TorqueProfile) -> np.ndarray:
    """The profile as rows of :func:`profile_columns` (and the base's), shape (N, 4 nv + 6 [+ 13])."""
    traj = profile.trajectory
    parts = [traj.t, traj.q, traj.qd, traj.qdd, profile.tau, profile.p_tool, profile.tip_speed, profile.power]
    return np.column_stack(parts if profile.base is None else [*parts, profile.base])
