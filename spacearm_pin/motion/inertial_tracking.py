"""``--track inertial``: the tool on straight lines in the inertial frame despite the satellite's reaction.

With the satellite free, a joint motion planned for a fixed base misses its targets in inertial
space (the base turns and drifts). Here the joint rates come from the generalized Jacobian
``J*`` (Umetani & Yoshida 1989): ``qd = J*+ (xd_line(t) + K (x_line(t) - x))``, ``x`` the tool's
inertial position, ``J*`` taken at the current base attitude; with orientation columns (robots of six joints or
more) the tool's attitude follows the path's geodesic the same way, on the angular rows of
``J*``. The motion is path-dependent,
so the joint positions and the base's attitude are integrated together (``solve_ivp``, RK45,
error-controlled, dense output); the base's position follows from the fixed centre of mass.
The feedback term ``K`` only removes the integration's own drift.

The joint accelerations are the exact time derivative of the rate law along the motion
(:meth:`InertialTracking.rates_and_accelerations`), in closed form: with ``A = J* J*^T + d^2 I``,
``mu = A^-1 r`` and ``qd = J*^T mu`` (``r`` the commanded task rate),
``qdd = dJ*^T mu + J*^T A^-1 (dr - (dJ* J*^T + J* dJ*^T) mu)``, where
``dJ* = dJ_m + dJ_b S + J_b dS`` (``S = -H_b^-1 H_bm``, ``dS = -H_b^-1 (dH_bm + dH_b S)``, ``dM = C + C^T``
from Pinocchio's Coriolis matrix, ``dJ`` Pinocchio's frame Jacobian time variation) and
``dr = a_line + K (v_line - J* qd)`` (and ``dw_line + K Jlog3(R_e) R_e^T (w_line - R_e w_tool)``
on the angular rows). At a waypoint, where the line is at rest, it is zero.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import SpacearmError, SpacearmRuntimeError
from ..model.floating import BASE_NV, FloatingRobot
from ..model.floating_dynamics import crba_blocks, system_com
from ..model.floating_state import IDENTITY_POSE, full_configuration
from .floating_motion import check_evaluations
from .line_path import LinePath
from .magnus import attitude_rate
from .trajectory import JointTrajectory

#: Feedback gain [1/s] on the tool's inertial position error (and orientation error, when tracked).
TRACK_GAIN = 20.0
#: Damping of the pseudo-inverse of J* (damped least squares) [m, or rad on the angular rows].
TRACK_DAMPING = 1e-6
#: Tolerances of the integration.
TRACK_RTOL, TRACK_ATOL = 1e-10, 1e-12


def frame_chain_mask(robot: FloatingRobot, frame_id: int) -> np.ndarray:
    """1 for the arm joints between the satellite and frame ``frame_id``, 0 for the others, shape (n,).

    A joint off that chain (a finger beside the hand, another limb) does not move the frame in the
    base frame; in ``J*`` it would only through the satellite's reaction to it, so the tracker
    holds it still rather than swing it, at the damped pseudo-inverse's whim, out of its range.
    """
    model = robot.model
    mask = np.zeros(robot.n)
    joint = model.frames[frame_id].parentJoint
    while joint > 1:  # 0 the universe, 1 the satellite's free flyer
        start, count = model.joints[joint].idx_v - BASE_NV, model.joints[joint].nv
        mask[start : start + count] = 1.0
        joint = model.parents[joint]
    return mask


class InertialTracking:
    """The joint motion that moves the tool along a line path in the inertial frame, the satellite free.

    A subclass may hold the satellite's attitude (:attr:`hold_attitude`: the three rows of the
    attitude coupling ``K`` added to the task, their target zero; see
    :mod:`~spacearm_pin.motion.reactionless_tracking`) and keep some joints still (:attr:`mask`).

    Args:
        robot: the arm on its satellite (inertial frame = base frame at t = 0).
        path: the tool's path in the inertial frame (positions, and orientations for a robot of
            six joints or more).
        q0: joint positions [rad or m] at the path's start (the tool at its first point), shape (n,).
        frame: the tool frame (default the robot's).

    Raises:
        SpacearmRuntimeError: the integration fails (a singular J* on the way).
    """

    #: Add ``K q̇ = 0`` (the satellite's angular velocity zero) to the task.
    hold_attitude: bool = False
    #: 1 for a joint that moves, 0 for one held still, shape (n,); ``None``: the joints of the frame's
    #: chain (:func:`frame_chain_mask`).
    mask: np.ndarray | None = None

    def __init__(self, robot: FloatingRobot, path: LinePath, q0: np.ndarray, frame: str | None = None):
        from scipy.integrate import solve_ivp

        if path.rotations is not None and robot.n < 6:
            raise SpacearmError(
                f"--track inertial with orientation columns needs at least 6 joints to hold a pose (the robot has "
                f"{robot.n}): leave out the orientation columns to track positions only"
            )
        self.robot, self.path, self.frame = robot, path, frame
        self.n = robot.n
        self.frame_id = robot.frame_id(frame)
        if self.mask is None:  # joints off the frame's chain (a hand's fingers) would move only through J*'s coupling
            self.mask = frame_chain_mask(robot, self.frame_id)
        q0 = np.asarray(q0, dtype=float)
        self.com0 = system_com(robot, full_configuration(robot, q0))
        self.evaluations = 0
        self.lower, self.upper, _ = robot.joint_ranges()
        y0 = np.concatenate([q0, IDENTITY_POSE[3:7]])
        t0, t1 = float(path.t_knots[0]), float(path.t_knots[-1])
        self.solution = solve_ivp(
            self._derivative, (t0, t1), y0, dense_output=True, rtol=TRACK_RTOL, atol=TRACK_ATOL,
            max_step=float(np.min(np.diff(path.t_knots))) / 8,
        )  # fmt: skip
        if self.solution.status == -1:
            raise SpacearmRuntimeError(f"the inertial tracking failed: {self.solution.message}")

    def pose(self, q: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """Base pose (7,): the attitude given, the position that keeps the system's CoM where it started."""
        quat = quat / np.linalg.norm(quat)
        pose = np.concatenate([np.zeros(3), quat])
        pose[:3] = self.com0 - system_com(self.robot, full_configuration(self.robot, q, pose))
        return pose

    def rates(self, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint rates (n,) and the attitude's rate (4,) at time ``t`` [s] and state ``y = [q, quat]``."""
        robot, q, quat = self.robot, y[: self.n], y[self.n :]
        q_full = full_configuration(robot, q, self.pose(q, quat))
        # one CRBA: S = H_b^-1 H_bm (base_link axes, the same at any base pose) gives J* = J_m - J_b S
        # and the base's angular velocity -S[3:] qd (the reaction coupling K = -S[3:] when it is held)
        h_b_inv, h_bm, _ = crba_blocks(robot, q_full)
        solved = h_b_inv @ h_bm
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        jac_full = pin.computeFrameJacobian(robot.model, robot.data, q_full, self.frame_id, world)
        placement = robot.data.oMf[self.frame_id]
        jac = jac_full[:, BASE_NV:] - jac_full[:, :BASE_NV] @ solved
        p_line, v_line, _, rot_line, w_line, _ = self.path.task(np.array([t]))
        target = v_line[0] + TRACK_GAIN * (p_line[0] - placement.translation)
        if rot_line is None:
            jac = jac[:3]
        else:  # the orientation too: the rotation vector [rad] from the tool's attitude to the line's, inertial axes
            error = pin.log3(rot_line[0] @ placement.rotation.T)
            target = np.concatenate([target, w_line[0] + TRACK_GAIN * error])
        if self.hold_attitude:  # the satellite's angular velocity (base_link axes) per joint rate, held at zero
            jac = np.vstack([jac, -solved[3:BASE_NV]])
            target = np.concatenate([target, np.zeros(3)])
        if self.mask is not None:
            jac = jac * self.mask
        qd = jac.T @ np.linalg.solve(jac @ jac.T + TRACK_DAMPING**2 * np.eye(len(jac)), target)
        return qd, attitude_rate(quat, -solved[3:BASE_NV] @ qd)

    def rates_and_accelerations(self, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint rates (n,) [rad/s or m/s] of the rate law and their exact time derivative (n,) [rad/s^2 or m/s^2].

        Args:
            t: time [s].
            y: the state ``[q, quat]`` (joint positions, the base's attitude quaternion).
        """
        from ..model.floating_dynamics import composite_inverse, symmetric_from_upper

        robot, model, data, fid = self.robot, self.robot.model, self.robot.data, self.frame_id
        q, quat = y[: self.n], y[self.n :]
        q_full = full_configuration(robot, q, self.pose(q, quat))
        mass = symmetric_from_upper(pin.crba(model, data, q_full))
        h_b_inv = composite_inverse(data.Ycrb[1])
        s = -h_b_inv @ mass[:BASE_NV, BASE_NV:]  # the base twist (base_link axes) per joint rate
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        jac_full = pin.computeFrameJacobian(model, data, q_full, fid, world)
        placement = data.oMf[fid]
        jac_star = jac_full[:, BASE_NV:] + jac_full[:, :BASE_NV] @ s
        p_line, v_line, a_line, rot_line, w_line, dw_line = self.path.task(np.array([t]))
        rows = 3 if rot_line is None else 6
        jac = jac_star[:rows]
        target = v_line[0] + TRACK_GAIN * (p_line[0] - placement.translation)
        if rot_line is not None:
            turn = rot_line[0] @ placement.rotation.T
            target = np.concatenate([target, w_line[0] + TRACK_GAIN * pin.log3(turn)])
        if self.hold_attitude:  # K q̇ = 0: the angular rows of S (base_link axes)
            jac, target = np.vstack([jac, s[3:BASE_NV]]), np.concatenate([target, np.zeros(3)])
        if self.mask is not None:
            jac = jac * self.mask
        a_mat = jac @ jac.T + TRACK_DAMPING**2 * np.eye(len(jac))
        mu = np.linalg.solve(a_mat, target)
        qd = jac.T @ mu
        v_full = np.concatenate([s @ qd, qd])
        # the time derivatives along the motion: M's (C + C^T), the frame Jacobian's, then S's and J*'s
        coriolis = pin.computeCoriolisMatrix(model, data, q_full, v_full)
        mass_rate = coriolis + coriolis.T
        s_rate = -h_b_inv @ (mass_rate[:BASE_NV, BASE_NV:] + mass_rate[:BASE_NV, :BASE_NV] @ s)
        pin.computeJointJacobiansTimeVariation(model, data, q_full, v_full)
        pin.updateFramePlacement(model, data, fid)
        jac_rate_full = pin.getFrameJacobianTimeVariation(model, data, fid, world)
        jac_rate = (jac_rate_full[:, BASE_NV:] + jac_rate_full[:, :BASE_NV] @ s + jac_full[:, :BASE_NV] @ s_rate)[:rows]
        if self.hold_attitude:  # dK: the angular rows of dS
            jac_rate = np.vstack([jac_rate, s_rate[3:BASE_NV]])
        if self.mask is not None:
            jac_rate = jac_rate * self.mask
        twist = jac_star @ qd  # the tool's velocity [m/s] and angular velocity [rad/s], inertial axes
        target_rate = a_line[0] + TRACK_GAIN * (v_line[0] - twist[:3])
        if rot_line is not None:
            spin = w_line[0] - turn @ twist[3:]  # the angular velocity of R_line R_tool^T (inertial axes)
            error_rate = pin.Jlog3(turn) @ turn.T @ spin
            target_rate = np.concatenate([target_rate, dw_line[0] + TRACK_GAIN * error_rate])
        if self.hold_attitude:
            target_rate = np.concatenate([target_rate, np.zeros(3)])
        a_rate = jac_rate @ jac.T + jac @ jac_rate.T
        mu_rate = np.linalg.solve(a_mat, target_rate - a_rate @ mu)
        return qd, jac_rate.T @ mu + jac.T @ mu_rate

    def _derivative(self, t: float, y: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        check_evaluations(self.evaluations, t, "the inertial tracking")
        q = y[: self.n]
        over = np.maximum(self.lower - q, q - self.upper)
        if np.any(over > 1e-6):
            j = int(np.argmax(over))
            raise SpacearmError(
                f"the inertial tracking drives joint {j + 1} out of its range at t = {t:.4g} s "
                f"(q{j + 1} = {q[j]:.4g}): the inertial line is not reachable this way; other waypoints or times"
            )
        qd, dquat = self.rates(t, y)
        out = np.concatenate([qd, dquat])
        if not np.all(np.isfinite(out)):
            raise SpacearmError(f"the inertial tracking overflows at t = {t:.4g} s (a singular generalized Jacobian)")
        return out

    def trajectory(self, t: np.ndarray, accelerations: bool = True) -> JointTrajectory:
        """The joint motion at times ``t`` [s] (within the path's): positions, rates and accelerations.

        ``accelerations=False`` leaves them zero (cheaper, for the base's reaction).
        """
        t = np.clip(np.asarray(t, dtype=float), self.path.t_knots[0], self.path.t_knots[-1])
        y = self.solution.sol(t).T
        n = self.n
        q, qd, qdd = y[:, :n].copy(), np.empty((len(t), n)), np.zeros((len(t), n))
        for i, ti in enumerate(t):
            if accelerations:
                qd[i], qdd[i] = self.rates_and_accelerations(float(ti), y[i])
            else:
                qd[i] = self.rates(float(ti), y[i])[0]
        return JointTrajectory(t, q, qd, qdd)
