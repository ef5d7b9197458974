"""A planned floating-base joint motion flown as a torque profile: the table of ``torques --base floating``.

The joints follow the planned rows (a cubic Hermite interpolant of their positions and rates);
the satellite's attitude is integrated in time by :class:`~.floating_motion.BaseReaction`
(``solve_ivp``, zero momentum: another integration than the planners' own), the joint torques are
the reduced free-floating inverse dynamics. Also the comparison plan: the straight joint path to
the fixed-base IK of the same goal, timed the same way, flown with the satellite free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.floating import FloatingRobot
from ..model.limits import TIP_SPEED_LIMIT
from .columns import motion_columns
from .floating_motion import FloatingProfile, rotation_angle
from .trajectory import JointTrajectory

#: Peak of the quintic scaling's slope (``s = 10τ³ - 15τ⁴ + 6τ⁵``).
QUINTIC_PEAK = 1.875


@dataclass
class FlownPlan:
    """A joint motion flown with the satellite free.

    Attributes:
        columns: the table's columns (those of ``torques --base floating``).
        table: the rows, shape (N, len(columns)).
        largest_rad, final_rad: the satellite's largest and final rotation from its start [rad].
        miss_m: the frame's distance from the goal at the end [m], inertial frame.
        peak_torques: the largest ``|tau|`` of each joint [N m or N], shape (n,).
        peak_power_w: the largest sum of ``|tau qd|`` [W].
        peak_tip_speed: the frame's largest inertial speed [m/s].
        duration_s: [s].
    """

    columns: list[str]
    table: np.ndarray
    largest_rad: float
    final_rad: float
    miss_m: float
    peak_torques: np.ndarray
    peak_power_w: float
    peak_tip_speed: float
    duration_s: float

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures (degrees for the rotations)."""
        return {
            "duration_s": self.duration_s,
            "largest_rotation_deg": float(np.degrees(self.largest_rad)),
            "final_rotation_deg": float(np.degrees(self.final_rad)),
            "miss_m": self.miss_m,
            "peak_torques": [float(x) for x in self.peak_torques],
            "peak_power_w": self.peak_power_w,
            "peak_tip_speed_m_s": self.peak_tip_speed,
        }


def fly(robot: FloatingRobot, motion: JointTrajectory, goal: np.ndarray, frame: str | None = None) -> FlownPlan:
    """Fly the joint motion with the satellite free (at rest at the identity pose at the start).

    Args:
        robot: the arm on its satellite.
        motion: the joint rows (positions [rad or m], rates, accelerations).
        goal: the frame's goal [m] in the inertial frame, shape (3,).
        frame: the followed frame (default the robot's tool frame).
    """
    from scipy.interpolate import CubicHermiteSpline

    t, q, qd, qdd = motion.t, motion.q, motion.qd, motion.qdd
    spline = CubicHermiteSpline(t, q, qd, axis=0)
    rate = spline.derivative()

    def joint_motion(times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        times = np.clip(times, t[0], t[-1])
        return spline(times), rate(times)

    profile = FloatingProfile(robot, joint_motion, frame)
    tau = profile.torques(q, qd, qdd)
    base, tool, speed = profile.rows(t, q, qd)
    power = np.sum(np.abs(tau * qd), axis=1)
    columns = motion_columns(robot.n, accelerations=True, profile=True, base=True)
    table = np.column_stack([t, q, qd, qdd, tau, tool, speed, power, base])
    angles = rotation_angle(base[:, 3:7])
    return FlownPlan(
        columns, table, float(np.max(angles)), float(angles[-1]), float(np.linalg.norm(tool[-1] - goal)),
        np.max(np.abs(tau), axis=0), float(np.max(power)), float(np.max(speed)), float(t[-1]),
    )  # fmt: skip


def quintic_line(q0: np.ndarray, qf: np.ndarray, duration: float, rate: float) -> JointTrajectory:
    """The straight joint path from ``q0`` to ``qf`` (n,) timed by a quintic over ``duration`` [s]."""
    t = np.linspace(0.0, duration, int(np.ceil(duration * rate)) + 1)
    tau = t / duration
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    step = qf - q0
    return JointTrajectory(t, q0 + s[:, None] * step, sd[:, None] * step, sdd[:, None] * step)


def line_duration(robot: FloatingRobot, q0: np.ndarray, qf: np.ndarray, frame: str | None = None) -> float:
    """The quintic's duration [s] for the straight joint path: joint velocity limits and the tool's speed limit.

    The tool's path length per unit ``s`` is measured in the base frame (the fixed-base plan's
    timing rule), times 1.02 of headroom.
    """
    import pinocchio as pin

    from ..model.floating_state import full_configuration

    fid = robot.frame_id(frame)
    points = []
    for s in np.linspace(0.0, 1.0, 401):
        pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q0 + s * (qf - q0)))
        points.append(robot.data.oMf[fid].translation.copy())
    per_s = float(np.max(np.linalg.norm(np.diff(points, axis=0), axis=1))) * 400
    limits = np.asarray(robot.model.velocityLimit[6:], dtype=float)
    return 1.02 * QUINTIC_PEAK * max(float(np.max(np.abs(qf - q0) / limits)), per_s / TIP_SPEED_LIMIT)
