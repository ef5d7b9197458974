"""The satellite's pose re-integrated from written joint rows alone: the tests' independent reference.

A cubic spline through the joint rows gives the joint rates; zero momentum gives the base twist
(Pinocchio's centroidal map ``A_g v = 0``, solved for the base's six columns); exponential-map
steps on ``substeps`` sub-intervals of every row interval carry the pose. Nothing of the
planner's or the profile's own integration is used.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

from spacearm_pin.model.floating_state import full_configuration


def reflown_poses(robot, t: np.ndarray, q: np.ndarray, substeps: int = 2) -> list:
    """The base pose (``pin.SE3``, inertial frame = base_link at the start) at every row of ``t`` (N,).

    Args:
        robot: the :class:`~spacearm_pin.model.floating.FloatingRobot`.
        t: row times [s], shape (N,).
        q: joint positions at them [rad or m], shape (N, n).
        substeps: exponential-map steps a row interval (at the middle of each).
    """
    spline = CubicSpline(t, q, axis=0)
    rate = spline.derivative()
    pose, poses = pin.SE3.Identity(), [pin.SE3.Identity()]
    for a, b in itertools.pairwise(t):
        for c, d in itertools.pairwise(np.linspace(a, b, substeps + 1)):
            mid = 0.5 * (c + d)
            ag = pin.computeCentroidalMap(
                robot.model, robot.data, full_configuration(robot, spline(mid), pin.SE3ToXYZQUAT(pose))
            )
            pose = pose * pin.exp6(pin.Motion(-np.linalg.solve(ag[:, :6], ag[:, 6:] @ rate(mid)) * (d - c)))
        poses.append(pose.copy())
    return poses


def rotation_angles(poses: list) -> np.ndarray:
    """The rotation [rad] of each pose from the identity, shape (N,)."""
    return np.array([float(np.linalg.norm(pin.log3(p.rotation))) for p in poses])
