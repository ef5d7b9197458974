"""``torques --track inertial --method reactionless``: the tool on inertial lines, the satellite's attitude held.

The joint rates are the least-norm solution of the augmented task ``[J*_p; K(q)] q̇ = [r; 0]``
(Nenchev's reaction null space: it equals ``N (J*_p N)⁺ r``, ``N`` a basis of ``ker K``), with
``J*_p`` the position rows of the generalized Jacobian (inertial axes; the angular rows too with
orientation columns), ``K`` the angular rows of ``S = -H_b⁻¹ H_bm`` (base_link axes,
:func:`~.reactionless.reaction_coupling`) and ``r`` the line's rate with its drift correction.
It is :class:`~.inertial_tracking.InertialTracking` with the three rows of ``K`` added, so the
accelerations stay the exact time derivative of the rate law, in closed form (``dK`` is the
angular rows of ``dS``, which that class already computes). Prismatic joints (a hand's fingers)
are held still, as ``plan --method reactionless`` holds them.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import SpacearmError
from ..model.floating import FloatingRobot
from .inertial_tracking import InertialTracking
from .line_path import LinePath

#: Least moving joints: three for the attitude, three for the position (six more for a pose: nine).
MIN_JOINTS_POSITION, MIN_JOINTS_POSE = 6, 9


def moving_joints(robot: FloatingRobot) -> np.ndarray:
    """Indices (m,) of the arm joints that move: the revolute and continuous ones (prismatic fingers stay still)."""
    joints = list(robot.model.joints)[2:]  # the universe and the free flyer first
    return np.array([j.idx_v - 6 for j in joints if not j.shortname().startswith("JointModelP")], dtype=int)


class ReactionlessTracking(InertialTracking):
    """:class:`~.inertial_tracking.InertialTracking` with the satellite's angular velocity held at zero.

    Args:
        robot: the arm on its satellite (inertial frame = base frame at t = 0).
        path: the tool's path in the inertial frame.
        q0: joint positions [rad or m] at the path's start, shape (n,).
        frame: the tool frame (default the robot's).

    Raises:
        SpacearmError: fewer than :data:`MIN_JOINTS_POSITION` moving joints (the message points
            to ``--method min-rotation``), or fewer than :data:`MIN_JOINTS_POSE` with orientation
            columns.
    """

    hold_attitude = True

    def __init__(self, robot: FloatingRobot, path: LinePath, q0: np.ndarray, frame: str | None = None):
        moving = moving_joints(robot)
        if len(moving) < MIN_JOINTS_POSITION:
            raise SpacearmError(
                f"--method reactionless needs at least {MIN_JOINTS_POSITION} moving revolute joints (3 to hold the "
                f"satellite's attitude, 3 for the tool's position); the robot has {len(moving)}: use --method "
                "min-rotation"
            )
        if path.rotations is not None and len(moving) < MIN_JOINTS_POSE:
            raise SpacearmError(
                f"--method reactionless with orientation columns needs at least {MIN_JOINTS_POSE} moving revolute "
                f"joints (3 for the attitude, 6 for the tool's pose); the robot has {len(moving)}: leave out the "
                "orientation columns to track positions only"
            )
        self.mask = np.zeros(robot.n)
        self.mask[moving] = 1.0
        super().__init__(robot, path, q0, frame)
