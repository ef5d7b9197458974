"""Motions with the satellite free (``--base floating``): simulation and the base's reaction.

* :func:`simulate_floating`: forward dynamics (Pinocchio's ABA with the free-flyer root, zero
  base wrench, zero gravity) under joint torques, from rest or from joint rates ``v0`` with the
  base twist that makes the total momentum zero.
* :func:`base_reaction`: the satellite's motion while the joints follow a given trajectory
  (torque profiles): its twist is the one of zero momentum, ``v_b = -H_b^-1 H_bm qd``; its
  orientation is integrated along the motion (path-dependent): the rate is known at every row, so
  a fourth-order Magnus step per row (:func:`~.magnus.magnus_attitudes`, error-estimated;
  ``solve_ivp`` on the attitude quaternion, error-controlled, where the estimate is above
  :data:`~.magnus.MAGNUS_TOLERANCE`), and its position follows from the fixed centre of mass.

The inertial frame coincides with base_link at t = 0. Columns of the tables (CSV):
``base_x,base_y,base_z`` (base_link origin [m]), ``base_qx,base_qy,base_qz,base_qw`` (its
orientation, unit quaternion, scalar last), ``base_vx,base_vy,base_vz`` [m/s] and
``base_wx,base_wy,base_wz`` [rad/s] (its velocity and angular velocity), all in the inertial
frame, then ``x,y,z`` (the followed frame [m] in the inertial frame).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..constants import FLOATING_ATOL, FLOATING_RTOL
from ..exceptions import SpacearmError, SpacearmRuntimeError
from ..finite import MAX_ROWS, check_size
from ..model.floating import BASE_NQ, BASE_NV, FloatingRobot
from ..model.floating_dynamics import BaseRate, momentum, system_com, zero_momentum_velocity
from ..model.floating_state import (
    IDENTITY_POSE,
    full_configuration,
    quaternion_matrix,
    split_state,
    state_derivative,
    twist_local_to_world,
)
from . import columns
from .magnus import MAGNUS_MAX_STEP, MAGNUS_TOLERANCE, attitude_rate, magnus_attitudes
from .simulate import RangeEvent, event_dicts

#: The base columns of the tables.
BASE_COLUMNS = list(columns.BASE_COLUMNS)
#: Tolerances of the attitude integration of :func:`base_reaction` (``solve_ivp``, RK45).
ATTITUDE_RTOL, ATTITUDE_ATOL = 1e-10, 1e-12
#: Rows of the previous block kept for the interpolation across the blocks' seam.
MAGNUS_HISTORY = 3
#: Threads of the batched RNEA of a floating-base profile (:class:`FloatingProfile`). One: its
#: time goes to the serial per-row CRBA loop, during which an idle OpenMP worker of the
#: thread pool spins; with 2 threads the 60 s, 1 kHz profile took about 1.2 s of CPU and 1.9-2.4 s
#: of wall time, with one 0.8-0.9 s and 1.5-1.6 s (a loaded 2-core machine, issue 21b).
PROFILE_JOBS = 1
#: Floor [kg m/s, kg m^2/s] of the momentum scale the drift is relative to.
MOMENTUM_FLOOR = 1e-9


def check_evaluations(count: int, t: float, what: str) -> None:
    """Refuse more than :data:`~spacearm_pin.motion.simulate.MAX_RHS_EVALUATIONS` evaluations of an integration.

    Raises:
        SpacearmError: names the time reached and how to stay within the limit.
    """
    from .simulate import MAX_RHS_EVALUATIONS

    if count > MAX_RHS_EVALUATIONS:
        raise SpacearmError(
            f"{what} needed more than MAX_RHS_EVALUATIONS = {MAX_RHS_EVALUATIONS} evaluations by t = {t:.4g} s "
            "(a fast or stiff motion: lower the torques, rates or speed, or use a heavier satellite)"
        )


def rotation_angle(quat: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] of unit quaternions (qx, qy, qz, qw), shape (..., 4) -> (...)."""
    quat = np.asarray(quat, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(quat[..., :3], axis=-1), np.abs(quat[..., 3]))


def frame_in_inertial(robot: FloatingRobot, q_full: np.ndarray, frame: str | None = None) -> np.ndarray:
    """Positions [m] of a frame in the inertial frame, for configurations of shape (N, nq)."""
    fid = robot.frame_id(frame)
    out = np.empty((len(q_full), 3))
    for i, qf in enumerate(q_full):
        pin.framesForwardKinematics(robot.model, robot.data, qf)
        out[i] = robot.data.oMf[fid].translation
    return out


@dataclass(frozen=True)
class FloatingMotion:
    """A sampled motion of the arm on its free satellite.

    Attributes:
        t: times [s], shape (N,).
        q: arm joint positions [rad or m], shape (N, n).
        qd: joint rates [rad/s or m/s], shape (N, n).
        tau: joint torques [N m or N], shape (N, n).
        base_pose: base_link origin [m] and quaternion (qx, qy, qz, qw), inertial frame, (N, 7).
        base_twist: velocity [m/s] of the base_link origin and angular velocity [rad/s], inertial
            frame, (N, 6).
        p_frame: the followed frame's origin [m] in the inertial frame, (N, 3).
        momentum_drift: largest |[P, L]| [kg m/s, kg m^2/s] over the rows, relative to the
            largest momentum the arm's own motion carries (that scale floored at :data:`MOMENTUM_FLOOR`).
        com_drift: largest displacement [m] of the system's centre of mass from its start.
        frame: the followed frame's name.
        events: joint-range events, in time order.
        stopped: True when stopped at the first range event.
        kinetic: the whole system's kinetic energy [J] (Pinocchio's), shape (N,).
        work: the joint torques' work [J] since t = 0, integrated with the state, shape (N,).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    base_pose: np.ndarray
    base_twist: np.ndarray
    p_frame: np.ndarray
    momentum_drift: float
    com_drift: float
    frame: str
    events: list[RangeEvent] = field(default_factory=list)
    stopped: bool = False
    kinetic: np.ndarray = field(default_factory=lambda: np.zeros(0))
    work: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def base_table(self) -> np.ndarray:
        """Rows of :data:`BASE_COLUMNS` then ``x,y,z``, shape (N, 16)."""
        return np.column_stack([self.base_pose, self.base_twist, self.p_frame])

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures of the base's reaction."""
        angles = rotation_angle(self.base_pose[:, 3:7])
        return {
            "base": "floating",
            "frame": self.frame,
            "max_base_rotation_rad": float(np.max(angles)),
            "max_base_displacement_m": float(np.max(np.linalg.norm(self.base_pose[:, :3], axis=1))),
            "final_base_pose": self.base_pose[-1].tolist(),
            "momentum_drift_relative": self.momentum_drift,
            "com_drift_m": self.com_drift,
            "events": event_dicts(self.events),
            "stopped_at_limit": self.stopped,
        }


def _drifts(robot: FloatingRobot, q_full: np.ndarray, v_full: np.ndarray) -> tuple[float, float]:
    """Largest momentum relative to the arm's own momentum scale, and the CoM's largest move [m].

    The scale is the largest momentum the joints alone carry, floored at :data:`MOMENTUM_FLOOR`:
    an arm that barely moves has rounding for both its momentum and the drift, whose ratio
    would mean nothing.
    """
    moms, coms, scale = [], [], 0.0
    for qf, vf in zip(q_full, v_full, strict=True):
        moms.append(momentum(robot, qf, vf, about="com"))
        coms.append(system_com(robot, qf))
        arm_only = vf.copy()
        arm_only[:BASE_NV] = 0.0  # the momentum the joints alone would carry with the base held
        scale = max(scale, float(np.max(np.abs(momentum(robot, qf, arm_only, about="com")))))
    drift = float(np.max(np.abs(moms)))
    coms_arr = np.array(coms)
    return drift / max(scale, MOMENTUM_FLOOR), float(np.max(np.linalg.norm(coms_arr - coms_arr[0], axis=1)))


def simulate_floating(
    robot: FloatingRobot,
    torque: np.ndarray | Callable[[float], np.ndarray],
    *,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    duration: float = 5.0,
    dt: float = 0.1,
    rtol: float = FLOATING_RTOL,
    atol: float = FLOATING_ATOL,
    frame: str | None = None,
    stop_at_limits: bool = False,
) -> FloatingMotion:
    """Free-floating forward dynamics under joint torques (zero base wrench, zero gravity).

    Args:
        robot: the floating robot.
        torque: joint torques [N m or N], shape (n,), or a function of time [s] giving them.
        q0: initial joint positions [rad or m], shape (n,); default zero.
        v0: initial joint rates [rad/s or m/s], shape (n,); default zero (at rest). The base
            starts with the twist that makes the total momentum zero.
        duration: simulated time [s] (> 0).
        dt: output step [s] (> 0).
        rtol: relative tolerance of ``solve_ivp`` (RK45).
        atol: absolute tolerance of ``solve_ivp``.
        frame: the frame whose inertial position is tabulated (default the robot's tool frame).
        stop_at_limits: stop at the first joint-range event.

    Returns:
        The motion, base pose and twist in the inertial frame, momentum and CoM drifts,
        joint-range events.

    Raises:
        SpacearmError: a bad duration or step, ``rtol`` below
            :data:`~spacearm_pin.motion.simulate.MIN_RTOL`, too many rows;
            SpacearmRuntimeError when the integration fails.
    """
    from scipy.integrate import solve_ivp

    from .simulate import MIN_RTOL, events_found, range_events, rows_with_stop

    if not (duration > 0 and dt > 0):
        raise SpacearmError(f"duration {duration} s and dt {dt} s must be > 0")
    if not MIN_RTOL <= rtol < 1.0:
        raise SpacearmError(
            f"rtol {rtol:g}: expected at least MIN_RTOL = {MIN_RTOL:.3g} (solve_ivp's smallest) and below 1 "
            "(a relative error of 100 %)"
        )
    steps = int(check_size("the simulation", np.floor(duration / dt + 1e-9) + 1, "rows", MAX_ROWS, "MAX_ROWS",
                           f"{duration:g} s every {dt:g} s: raise --dt or shorten --duration")) - 1  # fmt: skip
    n = robot.n
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
    v0 = np.zeros(n) if v0 is None else np.asarray(v0, dtype=float)
    if callable(torque):
        tau_of = torque
    else:
        constant = np.asarray(torque, dtype=float)

        def tau_of(t: float) -> np.ndarray:
            return constant

    try:  # the state: Pinocchio's q_full, v_full, then the work of the joint torques
        y0 = np.concatenate([full_configuration(robot, q0), zero_momentum_velocity(robot, q0, v0), [0.0]])
    except np.linalg.LinAlgError:
        raise SpacearmRuntimeError(
            "the satellite's inertia matrix is singular at q0 (expected a rigid satellite)"
        ) from None
    if not np.all(np.isfinite(y0)):
        raise SpacearmError("the initial state is not finite (expected smaller --v0, or a heavier satellite)")

    evaluations = [0]

    def rhs(t, y):
        evaluations[0] += 1
        check_evaluations(evaluations[0], t, "the floating-base simulation")
        tau = tau_of(t)
        out = np.append(state_derivative(robot, y[:-1], tau), np.dot(tau, y[-1 - n : -1]))
        if not np.all(np.isfinite(out)):
            raise SpacearmError(f"the motion overflows at t = {t:.4g} s; expected smaller torques or rates")
        return out

    t_eval = np.arange(steps + 1) * dt
    if duration - t_eval[-1] > 1e-12 * duration:
        t_eval = np.append(t_eval, duration)
    lower, upper, positions = robot.joint_ranges()
    events = range_events(lower, upper, positions, stop_at_limits)
    try:
        sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), y0, t_eval=t_eval, rtol=rtol, atol=atol, events=events or None)
    except np.linalg.LinAlgError:
        raise SpacearmRuntimeError("the floating-base dynamics became singular during the integration") from None
    if sol.status == -1:
        raise SpacearmRuntimeError(f"integration failed: {sol.message}")
    nq = robot.model.nq
    t_rows, y = rows_with_stop(sol)
    q_full, v_full, work = y[:, :nq].copy(), y[:, nq:-1].copy(), y[:, -1].copy()
    q_full[:, 3:7] /= np.linalg.norm(q_full[:, 3:7], axis=1, keepdims=True)
    state = split_state(robot, q_full, v_full)
    drift, com = _drifts(robot, q_full, v_full)
    tau = np.array([tau_of(t) for t in t_rows])
    kinetic = np.array(
        [pin.computeKineticEnergy(robot.model, robot.data, qf, vf) for qf, vf in zip(q_full, v_full, strict=True)]
    )
    return FloatingMotion(
        t_rows, state.q, state.qd, tau, state.base_pose, state.base_twist, frame_in_inertial(robot, q_full, frame),
        drift, com, robot.model.frames[robot.frame_id(frame)].name, events_found(events, sol), sol.status == 1,
        kinetic, work,
    )  # fmt: skip


class BaseReaction:
    """The satellite's reaction to a prescribed joint motion, integrated block by block.

    Args:
        robot: the floating robot.
        joint_motion: ``f(t (M,)) -> (q (M, n), qd (M, n))``, the joint trajectory at any times.
        frame: the followed frame (default the robot's tool frame).
        dynamics: the reduced dynamics to use (a
            :class:`~spacearm_pin.model.floating_inverse.ReducedInverseDynamics` of ``robot``;
            default a new one).
    """

    def __init__(
        self,
        robot: FloatingRobot,
        joint_motion: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
        frame: str | None = None,
        dynamics=None,
    ):
        from ..model.floating_inverse import ReducedInverseDynamics

        self.robot = robot
        self.joint_motion = joint_motion
        self.frame = frame
        self.dynamics = ReducedInverseDynamics(robot) if dynamics is None else dynamics
        self.quat = IDENTITY_POSE[3:7].copy()
        self.t: float | None = None
        self.com0: np.ndarray | None = None
        self.max_momentum = 0.0
        self.evaluations = 0
        self._rate = BaseRate(robot)
        #: The last rows' times [s] (<= MAGNUS_HISTORY) and body rates [rad/s] (the Magnus steps' seam).
        self._history = (np.zeros(0), np.zeros((0, 3)))
        #: Blocks whose attitude went through ``solve_ivp`` (the Magnus estimate above its tolerance).
        self.ivp_blocks = 0
        #: The followed frame's orientations in the inertial frame at the last block's rows, (N, 3, 3).
        self.rotations = np.zeros((0, 3, 3))

    def _omega_local(self, t: float) -> np.ndarray:
        """The base's angular velocity [rad/s] in base_link axes at time ``t`` [s] of the joint motion."""
        q, qd = self.joint_motion(np.array([t]))
        return self._rate(q[0], qd[0])

    def _attitudes(self, t: np.ndarray, omega: np.ndarray | None = None) -> np.ndarray:
        """Unit attitude quaternions (N, 4) at the rows ``t`` [s], integrated on from the last block.

        With the body rates ``omega`` (N, 3) [rad/s] at the rows: Magnus steps on the rows
        (:func:`~.magnus.magnus_attitudes`) where their estimate vouches for them, else ``solve_ivp``.
        """
        if omega is not None:
            t = np.asarray(t, dtype=float)
            before_t, before_w = self._history
            times, rates = np.concatenate([before_t, t]), np.concatenate([before_w, omega])
            first = max(len(before_t) - 1, 0)
            found = magnus_attitudes(times, rates, self.quat, first) if self.t is None or len(before_t) else None
            self._history = (times[-MAGNUS_HISTORY:].copy(), rates[-MAGNUS_HISTORY:].copy())
            if found is not None:
                quats = found[0][1:] if len(before_t) else found[0]
                self.quat, self.t = quats[-1].copy(), float(t[-1])
                return quats
            at_nodes = self._attitudes_at_nodes(t)
            if at_nodes is not None:
                return at_nodes
            self.ivp_blocks += 1
        return self._attitudes_ivp(t)

    def _attitudes_at_nodes(self, t: np.ndarray) -> np.ndarray | None:
        """:meth:`_attitudes` by Magnus steps with the rate at their Gauss nodes (:mod:`.magnus_nodes`), or None.

        The steps are split at the joint motion's ``breaks`` (times [s] where its derivatives jump)
        when it has them; ``None`` when the estimate exceeds :data:`~.magnus.MAGNUS_TOLERANCE`.
        """
        from .magnus_nodes import node_magnus_attitudes

        t = np.asarray(t, dtype=float)
        grid = t if self.t is None else np.concatenate([[self.t], t])
        if len(grid) < 2 or not np.all(np.diff(grid) > 0):
            return None

        def rate(times: np.ndarray) -> np.ndarray:
            q, qd = self.joint_motion(times)
            return self.dynamics.base_motion(q, qd)[0][:, 3:]

        breaks = getattr(self.joint_motion, "breaks", None)
        found = node_magnus_attitudes(grid, rate, self.quat, breaks, MAGNUS_TOLERANCE, MAGNUS_MAX_STEP)
        if found is None:
            return None
        quats = found[0] if self.t is None else found[0][1:]
        self.quat, self.t = quats[-1].copy(), float(t[-1])
        return quats

    def _attitudes_ivp(self, t: np.ndarray) -> np.ndarray:
        """:meth:`_attitudes` by ``solve_ivp`` (RK45, :data:`ATTITUDE_RTOL`) on the rate ``f(q(t), qd(t))``."""
        from scipy.integrate import solve_ivp

        quats = np.empty((len(t), 4))
        start = 0
        if self.t is None:
            self.t = float(t[0])
            quats[0] = self.quat
            start = 1
        if start < len(t):

            def rhs(time, quat):
                self.evaluations += 1
                check_evaluations(self.evaluations, time, "the satellite's attitude integration")
                return attitude_rate(quat, self._omega_local(time))

            sol = solve_ivp(
                rhs, (self.t, float(t[-1])), self.quat, t_eval=t[start:], rtol=ATTITUDE_RTOL, atol=ATTITUDE_ATOL
            )
            if sol.status == -1:
                raise SpacearmRuntimeError(f"the base attitude integration failed: {sol.message}")
            quats[start:] = sol.y.T
            self.quat, self.t = sol.y[:, -1].copy(), float(t[-1])
        return quats / np.linalg.norm(quats, axis=1, keepdims=True)

    def advance_with_speed(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`advance`, and the followed frame's speed [m/s] in the inertial frame, shape (N,)."""
        robot = self.robot
        model, data, fid = robot.model, robot.data, robot.frame_id(self.frame)
        twist_local, com_local = self.dynamics.base_motion(q, qd)
        quats = self._attitudes(t, twist_local[:, 3:])
        rotations = quaternion_matrix(quats)
        com_turned = np.einsum("nij,nj->ni", rotations, com_local)  # with the base_link origin at the inertial origin
        if self.com0 is None:
            self.com0 = com_turned[0].copy()
        poses = np.concatenate([self.com0 - com_turned, quats], axis=1)  # the system's CoM does not move
        rows = np.empty((len(t), 16))
        rows[:, :BASE_NQ] = poses
        rows[:, BASE_NQ : BASE_NQ + BASE_NV] = twist_local_to_world(poses, twist_local)
        q_full = full_configuration(robot, q, poses)
        v_full = np.concatenate([twist_local, qd], axis=1)
        velocities, momenta, self.rotations = np.empty((len(t), 3)), np.empty((len(t), 6)), np.empty((len(t), 3, 3))
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i in range(len(t)):
            # Pinocchio's centroidal momentum: an independent check that the reaction keeps it at zero
            momenta[i] = pin.computeCentroidalMomentum(model, data, q_full[i], v_full[i]).vector
            pin.updateFramePlacement(model, data, fid)  # computeCentroidalMomentum ran the kinematics
            rows[i, 13:16] = data.oMf[fid].translation
            self.rotations[i] = data.oMf[fid].rotation
            velocities[i] = pin.getFrameVelocity(model, data, fid, world).linear
        self.max_momentum = max(self.max_momentum, float(np.max(np.abs(momenta))))
        speeds = np.linalg.norm(velocities, axis=1)
        return rows, speeds

    def advance(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Base pose (N, 7) and inertial twist (N, 6), and the frame's inertial position (N, 3), at rows ``t``.

        Args:
            t: the rows' times [s], increasing, continuing the previous block's.
            q: joint positions at them, shape (N, n).
            qd: joint rates at them, shape (N, n).

        Returns:
            Rows of :data:`BASE_COLUMNS` then ``x,y,z``, shape (N, 16).
        """
        return self.advance_with_speed(t, q, qd)[0]

    def advance_batched(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray, kin) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`advance_with_speed` without its loop over the rows: the frame from the fixed-base kinematics.

        The frame's position and velocity relative to base_link are the fixed-base ones (``kin``, of
        the same URDF and frame, batched), turned and moved with the base: ``p = p_b + R p_rel``,
        ``v = v_b + omega x (R p_rel) + R v_rel``. The momentum check is one batched RNEA,
        ``RNEA(q, 0, v) = M v`` (zero gravity), whose base rows are the total momentum about
        base_link's origin in its axes (zero up to rounding), an algorithm other than the CRBA blocks
        the twist comes from. :attr:`rotations` is left empty (:meth:`frame_rotations` gives them
        where needed).

        Args:
            t: the rows' times [s], increasing, continuing the previous block's.
            q: joint positions at them, shape (N, n).
            qd: joint rates at them, shape (N, n).
            kin: the followed frame's fixed-base kinematics (``tool_position``, ``tool_velocity``).

        Returns:
            Rows of :data:`BASE_COLUMNS` then ``x,y,z``, shape (N, 16), and the frame's speed [m/s] (N,).
        """
        robot = self.robot
        twist_local, com_local = self.dynamics.base_motion(q, qd)
        quats = self._attitudes(t, twist_local[:, 3:])
        rotations = quaternion_matrix(quats)
        com_turned = np.einsum("nij,nj->ni", rotations, com_local)
        if self.com0 is None:
            self.com0 = com_turned[0].copy()
        rows = np.empty((len(t), 16))
        rows[:, :3], rows[:, 3:BASE_NQ] = self.com0 - com_turned, quats
        rows[:, BASE_NQ : BASE_NQ + BASE_NV] = twist_local_to_world(rows[:, :BASE_NQ], twist_local)
        lever = np.einsum("nij,nj->ni", rotations, kin.tool_position(q))
        rows[:, 13:16] = rows[:, :3] + lever
        velocity = rows[:, 7:10] + np.cross(rows[:, 10:13], lever)
        velocity += np.einsum("nij,nj->ni", rotations, kin.tool_velocity(q, qd))
        q_full = np.ascontiguousarray(full_configuration(robot, q).T)
        v_full = np.ascontiguousarray(np.concatenate([twist_local, qd], axis=1).T)
        forces = np.empty_like(v_full)
        pool, jobs = self.dynamics.pool, self.dynamics.jobs
        pin.rneaInParallel(jobs, pool, q_full, np.zeros_like(v_full), v_full, forces)
        self.max_momentum = max(self.max_momentum, float(np.max(np.abs(forces[:BASE_NV]))))
        self.rotations = np.zeros((0, 3, 3))
        return rows, np.linalg.norm(velocity, axis=1)

    def frame_rotations(self, q: np.ndarray, base_pose: np.ndarray) -> np.ndarray:
        """The followed frame's orientations (K, 3, 3), inertial frame, at joint positions (K, n), base poses (K, 7)."""
        robot = self.robot
        fid = robot.frame_id(self.frame)
        out = np.empty((len(q), 3, 3))
        for i, qf in enumerate(full_configuration(robot, q, base_pose)):
            pin.framesForwardKinematics(robot.model, robot.data, qf)
            out[i] = robot.data.oMf[fid].rotation
        return out


class FloatingProfile:
    """The dynamics of a torque profile with the satellite free: reduced torques, the base's reaction.

    Used by :class:`~spacearm_pin.motion.profile_plan.ProfilePlan` (``--base floating``): the joints
    follow the fixed-base plan's trajectory; ``tau`` is the reduced free-floating inverse
    dynamics (zero momentum, zero base wrench), the frame's position and speed are taken in the
    inertial frame, and the base's columns are added.

    Args:
        robot: the floating robot (the same URDF as the plan's).
        joint_motion: the plan's joint trajectory at any times, ``f(t) -> (q, qd)``.
        frame: the followed frame.
        jobs: threads asked for the batched RNEA; the reduced dynamics run on
            :data:`PROFILE_JOBS` whatever it is (see there).
        kin: the frame's fixed-base kinematics (of the same URDF and frame): the rows without a loop
            over them (:meth:`BaseReaction.advance_batched`); ``None``: Pinocchio row by row.
    """

    columns: tuple[str, ...] = tuple(BASE_COLUMNS)

    def __init__(
        self,
        robot: FloatingRobot,
        joint_motion: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
        frame: str | None,
        jobs: int = 1,
        kin=None,
    ):
        from ..model.floating_inverse import ReducedInverseDynamics

        self.robot = robot
        self.frame = frame
        self.dynamics = ReducedInverseDynamics(robot, PROFILE_JOBS)
        self.reaction = BaseReaction(robot, joint_motion, frame, self.dynamics)
        self.kin = kin
        self.max_rotation = 0.0
        self.at_waypoints: list[np.ndarray] = []
        self.rotations_at_waypoints: list[np.ndarray] = []

    def torques(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Reduced joint torques [N m or N], shape (N, n)."""
        return self.dynamics(q, qd, qdd)

    def frame_speeds(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The followed frame's speed [m/s] in the inertial frame at joint states (N, n), shape (N,).

        A speed does not depend on the base's pose (a rigid motion of the whole system turns the
        velocity, keeping its norm): it is taken at the identity pose, with no attitude to
        integrate, so it can be probed between the rows.
        """
        robot, fid = self.robot, self.robot.frame_id(self.frame)
        twist_local, _ = self.dynamics.base_motion(q, qd)
        q_full = full_configuration(robot, q)
        v_full = np.concatenate([twist_local, qd], axis=1)
        velocities = np.empty((len(q), 3))
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i in range(len(q)):
            pin.forwardKinematics(robot.model, robot.data, q_full[i], v_full[i])
            pin.updateFramePlacement(robot.model, robot.data, fid)
            velocities[i] = pin.getFrameVelocity(robot.model, robot.data, fid, world).linear
        return np.linalg.norm(velocities, axis=1)

    def rows(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The base columns (N, 13), the frame's inertial position (N, 3) and speed [m/s] (N,) at rows ``t``."""
        if self.kin is not None:
            table, speeds = self.reaction.advance_batched(t, q, qd, self.kin)
        else:
            table, speeds = self.reaction.advance_with_speed(t, q, qd)
        self.max_rotation = max(self.max_rotation, float(np.max(rotation_angle(table[:, 3:7]))))
        return table[:, :13], table[:, 13:16], speeds
