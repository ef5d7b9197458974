"""Timing of a geometric joint path (:mod:`.min_rotation`) to the joints' and the tool's speed limits.

The satellite's attitude depends on the path, not its timing, so the path is timed afterwards:
``s(t) = 10τ³ - 15τ⁴ + 6τ⁵``, ``τ = t / T`` (rest to rest), with ``T`` the shortest for which the
peak ``ṡ = 1.875 / T`` keeps every joint within its velocity limit and the tool within its speed
limit in the inertial frame (``|dp/ds|`` measured along the path, the satellite's motion included),
times :data:`TIMING_MARGIN`.
"""

from __future__ import annotations

import numpy as np

from ..model.floating import FloatingRobot
from ..model.limits import TIP_SPEED_LIMIT
from .min_rotation import QUINTIC_PEAK, MinRotationPath, PathAttitude
from .trajectory import JointTrajectory

#: Samples of the path on which its speeds per unit ``s`` are measured.
TIMING_SAMPLES = 2000
#: Headroom of the duration over the limits (the speeds between the samples).
TIMING_MARGIN = 1.02
#: Step in ``s`` of the central difference that gives ``d²q/ds²``.
SECOND_DERIVATIVE_STEP = 1e-6


def path_duration(
    robot: FloatingRobot, path: MinRotationPath, *, frame: str | None = None, tip_speed: float = TIP_SPEED_LIMIT
) -> float:
    """The duration [s] of the quintic timing that keeps the joint rates and the tool's inertial speed within limits.

    Args:
        robot: the arm on its satellite.
        path: the geometric path.
        frame: the tool frame (default the robot's).
        tip_speed: the tool's speed limit [m/s], inertial frame.
    """
    s = np.linspace(0.0, 1.0, TIMING_SAMPLES + 1)
    q, dq = path.joints(s)
    attitude = PathAttitude(robot, path.q0, frame)
    rotations = attitude.rotations(q)
    p = np.array([attitude.inertial_frame(qi, r) for qi, r in zip(q, rotations, strict=True)])
    tool_per_s = float(np.max(np.linalg.norm(np.diff(p, axis=0), axis=1))) * TIMING_SAMPLES
    limits = np.asarray(robot.model.velocityLimit[6:], dtype=float)
    joints_per_s = float(np.max(np.abs(dq) / limits))
    return TIMING_MARGIN * QUINTIC_PEAK * max(joints_per_s, tool_per_s / tip_speed)


def timed_path(path: MinRotationPath, duration: float, rate: float = 100.0) -> JointTrajectory:
    """The path timed by the quintic scaling over ``duration`` [s], at ``rate`` rows per second [Hz].

    Returns:
        The :class:`~.trajectory.JointTrajectory` (positions [rad], rates [rad/s], accelerations [rad/s²]).
    """
    t = np.linspace(0.0, duration, int(np.ceil(duration * rate)) + 1)
    tau = t / duration
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    q, dq = path.joints(s)
    h = SECOND_DERIVATIVE_STEP  # the path's second derivative by central differences of its exact first
    ddq = (path.joints(np.clip(s + h, 0, 1))[1] - path.joints(np.clip(s - h, 0, 1))[1]) / (
        np.clip(s + h, 0, 1) - np.clip(s - h, 0, 1)
    )[:, None]
    return JointTrajectory(t, q, dq * sd[:, None], ddq * sd[:, None] ** 2 + dq * sdd[:, None])
