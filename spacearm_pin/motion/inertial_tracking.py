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

The joint accelerations are the derivative of the rates along the integrated solution
(central differences of the rate law, step :data:`RATE_DIFF_STEP`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import SpacearmError, SpacearmRuntimeError
from ..model.floating import BASE_NV, FloatingRobot
from ..model.floating_dynamics import generalized_jacobian, system_com, zero_momentum_velocity
from ..model.floating_state import IDENTITY_POSE, full_configuration
from .floating_motion import attitude_rate, check_evaluations
from .line_path import LinePath
from .trajectory import JointTrajectory

#: Feedback gain [1/s] on the tool's inertial position error (and orientation error, when tracked).
TRACK_GAIN = 20.0
#: Damping of the pseudo-inverse of J* (damped least squares) [m, or rad on the angular rows].
TRACK_DAMPING = 1e-6
#: Tolerances of the integration.
TRACK_RTOL, TRACK_ATOL = 1e-10, 1e-12
#: Time step [s] of the central differences giving the joint accelerations.
RATE_DIFF_STEP = 1e-5


class InertialTracking:
    """The joint motion that moves the tool along a line path in the inertial frame, the satellite free.

    Args:
        robot: the arm on its satellite (inertial frame = base frame at t = 0).
        path: the tool's path in the inertial frame (positions, and orientations for a robot of
            six joints or more).
        q0: joint positions [rad or m] at the path's start (the tool at its first point), shape (n,).
        frame: the tool frame (default the robot's).

    Raises:
        SpacearmRuntimeError: the integration fails (a singular J* on the way).
    """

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
        q, quat = y[: self.n], y[self.n :]
        pose = self.pose(q, quat)
        pin.framesForwardKinematics(self.robot.model, self.robot.data, full_configuration(self.robot, q, pose))
        x = self.robot.data.oMf[self.frame_id].translation
        p_line, v_line, _, rot_line, w_line, _ = self.path.task(np.array([t]))
        jac = generalized_jacobian(self.robot, q, base_pose=pose, frame=self.frame)
        target = v_line[0] + TRACK_GAIN * (p_line[0] - x)
        if rot_line is None:
            jac = jac[:3]
        else:  # the orientation too: the rotation vector [rad] from the tool's attitude to the line's, inertial axes
            error = pin.log3(rot_line[0] @ self.robot.data.oMf[self.frame_id].rotation.T)
            target = np.concatenate([target, w_line[0] + TRACK_GAIN * error])
        qd = jac.T @ np.linalg.solve(jac @ jac.T + TRACK_DAMPING**2 * np.eye(len(jac)), target)
        omega = zero_momentum_velocity(self.robot, q, qd)[3:BASE_NV]
        return qd, attitude_rate(quat, omega)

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
        n, h = self.n, RATE_DIFF_STEP
        q, qd, qdd = y[:, :n].copy(), np.empty((len(t), n)), np.zeros((len(t), n))
        lo, hi = float(self.path.t_knots[0]), float(self.path.t_knots[-1])
        for i, ti in enumerate(t):
            qd[i] = self.rates(float(ti), y[i])[0]
            if not accelerations:
                continue
            a, b = max(lo, ti - h), min(hi, ti + h)
            ya, yb = self.solution.sol(a), self.solution.sol(b)
            qdd[i] = (self.rates(b, yb)[0] - self.rates(a, ya)[0]) / (b - a)
        return JointTrajectory(t, q, qd, qdd)
