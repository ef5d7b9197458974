"""A torque profile computed block by block: the rows, their torques, and the satellite's reaction.

:func:`~.profiles.plan_profile` turns waypoints into a :class:`ProfilePlan` (the joint motion, its
timing, the peaks so far); the plan evaluates any block of row times (:meth:`ProfilePlan.evaluate`:
the trajectory, Pinocchio's RNEA or, with the satellite free, the reduced torques and the base's
reaction) and streams the table (:meth:`ProfilePlan.blocks`, :func:`profile_columns`), so that an
hour at 1 kHz is written in bounded memory, the summary taken as it goes.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..finite import check_finite
from ..model.batch import BatchRnea
from ..model.floating import BASE_NQ
from ..model.robot import Robot
from .frame_kinematics import FrameKinematics, Kinematics
from .peaks import PeakTracker
from .trajectory import JointTrajectory, segment_index, through_waypoints
from .waypoints import WaypointError, Waypoints

#: Joint-range tolerance [rad or m] of the sampled motion.
RANGE_TOL = 1e-9
#: Rows computed and written at once.
BLOCK_ROWS = 16_384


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


def range_excess(q: np.ndarray, kin: Kinematics) -> np.ndarray:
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
        method: with ``--track inertial``, its planner (:data:`~.profiles.TRACK_METHODS`).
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
        over = range_excess(traj.q, self.kin)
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
