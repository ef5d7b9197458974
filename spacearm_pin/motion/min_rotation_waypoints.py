"""``torques --track inertial --method min-rotation``: least-rotation joint paths chained through waypoints.

For each pair of consecutive x,y,z waypoints (inertial frame: base_link at t = 0), the optimised
joint path of :func:`~.min_rotation.min_rotation_path` from the previous segment's end to the next
waypoint, timed by the quintic of :mod:`~.min_rotation_timing`, the segments chained (each at rest
at its ends). The planner works in "the satellite's frame at the path's start" (base_link there,
the system's CoM at its local position: the capture formula ``p = c_0 + R_f (p_b(q_f) - c_b(q_f))``
of :mod:`.min_rotation`), so each goal is expressed in base_link's frame at the segment's start:
``g_k = R_kᵀ (g - o_k)``, ``R_k`` the satellite's attitude there (the segments' rotations chained,
each integrated with Pinocchio's CRBA on :data:`ATTITUDE_SAMPLES` steps) and ``o_k = c - R_k c_b(q_k)``
its origin (the system's CoM ``c`` fixed). The profile's own integration of the satellite
(:class:`~.floating_motion.FloatingProfile`) then gives the misses it reports.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..exceptions import SpacearmError
from ..model.floating import FloatingRobot
from ..model.limits import TIP_SPEED_LIMIT
from .min_rotation import GRID_JOINTS, MinRotationPath, PathAttitude, min_rotation_path
from .min_rotation_timing import SECOND_DERIVATIVE_STEP, path_duration
from .trajectory import JointTrajectory

#: The optimiser's settings for ``plan`` and ``torques`` (within a minute a segment on two cores for the paper's arm).
MIN_ROTATION_SETTINGS: dict[str, Any] = {"control_points": 4, "loops": 40, "samples": 1600, "max_iterations": 80,
                                         "seeds": ["straight, gait +"]}  # fmt: skip
#: The settings for robots of more than :data:`~.min_rotation.GRID_JOINTS` joints, whose coupling is
#: not tabulated (one CRBA a sample and finite-difference step): no gait, fewer samples. With
#: ``plan``'s settings the Panda (9 joints) had not finished after 15 min; with these its
#: sec. 2.2-like goal (0.5, 0.1, 0.5) m on a 200 kg satellite takes about a minute (0.065°).
UNTABULATED_SETTINGS: dict[str, Any] = {"control_points": 3, "loops": 0, "samples": 200, "max_iterations": 40,
                                        "seeds": ["straight"]}  # fmt: skip
#: Steps of the attitude integration of each segment that places the next goal in the satellite's frame.
ATTITUDE_SAMPLES = 6400


def planner_settings(robot: FloatingRobot, collision=None) -> tuple[dict[str, Any], Any]:
    """The optimiser's settings for ``robot`` and the collision model it keeps its clearance from.

    Robots of at most :data:`~.min_rotation.GRID_JOINTS` joints get :data:`MIN_ROTATION_SETTINGS`
    and ``collision``; larger ones :data:`UNTABULATED_SETTINGS` and no clearance constraint (one
    distance query a sample and finite-difference step: 9 ms each on the Panda, about 30 s an
    SLSQP iteration), their motion checked by the contact sweep afterwards like every motion.

    Returns:
        ``(settings, collision or None)``: keyword arguments of :func:`~.min_rotation.min_rotation_path`.
    """
    if robot.n <= GRID_JOINTS:
        return MIN_ROTATION_SETTINGS, collision
    return UNTABULATED_SETTINGS, None


class MinRotationTracking:
    """The chained least-rotation joint paths through inertial waypoints (see the module's docstring).

    Args:
        robot: the arm on its satellite, at rest at the start, the satellite at the identity pose.
        goals: the frame's waypoints [m] in the inertial frame, shape (K, 3); the first is the start.
        q0: joint positions [rad] with the frame at the first waypoint, shape (n,).
        frame: the tool frame (default the robot's).
        collision: the robot's collision model (the optimiser keeps its clearance), or ``None``.
        tip_speed: the frame's speed limit [m/s] in the inertial frame that times each segment.
        settings: keyword arguments of :func:`~.min_rotation.min_rotation_path` (default
            :func:`planner_settings`, which may also drop ``collision`` from the optimiser).

    Attributes:
        paths: the segments' :class:`~.min_rotation.MinRotationPath`, K - 1 of them.
        t_knots: the waypoint times [s], shape (K,).
        q_knots: the joints at the waypoints [rad], shape (K, n).
        local_goals: each segment's goal [m] in base_link's frame at its start, shape (K - 1, 3).

    Raises:
        SegmentError: a segment's goal is not captured (its index, and the planner's reason).
    """

    def __init__(
        self,
        robot: FloatingRobot,
        goals: np.ndarray,
        q0: np.ndarray,
        frame: str | None = None,
        *,
        collision=None,
        tip_speed: float = TIP_SPEED_LIMIT,
        settings: dict[str, Any] | None = None,
    ):
        if settings is None:
            settings, collision = planner_settings(robot, collision)
        goals = np.asarray(goals, dtype=float)
        q = np.asarray(q0, dtype=float)
        com = PathAttitude(robot, q, frame).local_com(q)  # the system's CoM, inertial frame (fixed)
        rotation, origin = np.eye(3), np.zeros(3)
        self.paths: list[MinRotationPath] = []
        local_goals, durations, q_knots = [], [], [q]
        for k, goal in enumerate(goals[1:]):
            local = rotation.T @ (goal - origin)
            try:
                path = min_rotation_path(robot, local, q, frame=frame, collision=collision, **settings)
            except SpacearmError as exc:
                raise SegmentError(k, str(exc)) from None
            durations.append(path_duration(robot, path, frame=frame, tip_speed=tip_speed))
            attitude = PathAttitude(robot, q, frame)
            turn = attitude.rotations(path.joints(np.linspace(0.0, 1.0, ATTITUDE_SAMPLES + 1))[0])[-1]
            rotation = rotation @ turn
            q = path.qf.copy()
            origin = com - rotation @ attitude.local_com(q)
            self.paths.append(path)
            local_goals.append(local)
            q_knots.append(q)
        self.local_goals = np.array(local_goals)
        self.q_knots = np.array(q_knots)
        self.t_knots = np.concatenate([[0.0], np.cumsum(durations)])
        self.n = robot.n

    def trajectory(self, t: np.ndarray, accelerations: bool = True) -> JointTrajectory:
        """The joint motion at times ``t`` [s]: positions [rad], rates [rad/s], accelerations [rad/s²].

        Each segment is its path ``q(s)`` with ``s`` the quintic rest-to-rest scaling of its
        duration; ``d²q/ds²`` by central differences of the exact ``dq/ds`` (as
        :func:`~.min_rotation_timing.timed_path`). ``accelerations=False`` leaves them zero.
        """
        t = np.clip(np.asarray(t, dtype=float), self.t_knots[0], self.t_knots[-1])
        segment = np.clip(np.searchsorted(self.t_knots, t, side="right") - 1, 0, len(self.paths) - 1)
        q, qd, qdd = (np.zeros((len(t), self.n)) for _ in range(3))
        for k in np.unique(segment):
            rows = segment == k
            path, start, duration = self.paths[k], self.t_knots[k], self.t_knots[k + 1] - self.t_knots[k]
            tau = np.clip((t[rows] - start) / duration, 0.0, 1.0)
            s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
            sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
            sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
            qs, dqs = path.joints(s)
            q[rows], qd[rows] = qs, dqs * sd[:, None]
            if accelerations:
                h = SECOND_DERIVATIVE_STEP
                ahead, behind = np.clip(s + h, 0.0, 1.0), np.clip(s - h, 0.0, 1.0)
                ddqs = (path.joints(ahead)[1] - path.joints(behind)[1]) / (ahead - behind)[:, None]
                qdd[rows] = ddqs * sd[:, None] ** 2 + dqs * sdd[:, None]
        return JointTrajectory(t, q, qd, qdd)

    def planner_summary(self) -> list[dict[str, Any]]:
        """Per segment, the planner's own account: largest and final rotation [deg] in it, miss [m], duration [s]."""
        out = []
        for k, p in enumerate(self.paths):
            out.append({
                "segment": k + 1, "duration_s": float(self.t_knots[k + 1] - self.t_knots[k]),
                "largest_rotation_deg": float(np.degrees(p.largest_rad)),
                "final_rotation_deg": float(np.degrees(p.final_rad)), "miss_m": p.miss_m,
                "goal_in_satellite_frame_m": self.local_goals[k].tolist(),
            })  # fmt: skip
        return out


class SegmentError(SpacearmError):
    """A segment's goal not captured by the optimiser (turned into a waypoint error by the caller).

    Attributes:
        segment: its index (0: from the first waypoint to the second).
        reason: the planner's message.
    """

    def __init__(self, segment: int, reason: str):
        self.segment, self.reason = segment, reason
        super().__init__(f"segment {segment + 1}: {reason}")
