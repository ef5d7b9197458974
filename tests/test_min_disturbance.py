"""Reactionless motion of the Panda on a satellite (reaction null space), checked independently.

The satellite's attitude and position are integrated in the test from the written joint rows
alone: the joint path through them (scipy's CubicSpline and its derivative), the base twist
from zero momentum with Pinocchio's centroidal map (``A_g v = 0``, another algorithm than the
planner's CRBA blocks), and the base pose stepped by the exponential map on a grid four times
finer than the rows. The tool is then placed by Pinocchio's free-flyer forward kinematics.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from scipy.interpolate import CubicSpline

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.model.robots import find_robot_urdf
from spacearm_pin.motion.reactionless import reactionless_motion

#: The issue's bound on the attitude over a reactionless motion [rad].
ATTITUDE_BOUND = 1e-6
#: The goal reached in the inertial frame within [m] (the test's own integration).
GOAL_TOL = 1e-4
Q0 = np.array([0.3, 0.2, -0.2, -1.6, 0.3, 1.6, 0.5, 0.02, 0.02])


@pytest.fixture(scope="module")
def panda():
    return load_floating_robot(
        find_robot_urdf("panda"), base_mass=200.0, base_inertia=(20, 20, 20), base_com=(0, 0, -0.5), with_visuals=False
    )


def _integrate_base(robot, t, q, substeps=4):
    """Base pose (7,) at the end and the largest rotation [rad], from the joint rows only."""
    spline = CubicSpline(t, q, axis=0)
    rate = spline.derivative()
    pose = pin.SE3.Identity()
    largest = 0.0
    grid = np.linspace(t[0], t[-1], substeps * (len(t) - 1) + 1)
    for a, b in itertools.pairwise(grid):
        mid = 0.5 * (a + b)
        qm, qdm = spline(mid), rate(mid)
        q_full = full_configuration(robot, qm, pin.SE3ToXYZQUAT(pose))
        ag = pin.computeCentroidalMap(robot.model, robot.data, q_full)
        twist = -np.linalg.solve(ag[:, :6], ag[:, 6:] @ qdm)  # base_link axes
        pose = pose * pin.exp6(pin.Motion(twist * (b - a)))
        largest = max(largest, float(np.linalg.norm(pin.log3(pose.rotation))))
    return pin.SE3ToXYZQUAT(pose), largest


@pytest.mark.parametrize("offset", [(0.1, 0.0, 0.0), (0.0, -0.1, 0.0), (0.1, 0.1, 0.1)])
def test_the_satellite_does_not_turn(panda, offset):
    q_full0 = full_configuration(panda, Q0)
    fid = panda.frame_id()
    pin.framesForwardKinematics(panda.model, panda.data, q_full0)
    goal = panda.data.oMf[fid].translation + np.array(offset)
    motion = reactionless_motion(panda, Q0, goal, 4.0, rate=50, joints=np.arange(7))
    assert motion.attitude_rad.max() <= ATTITUDE_BOUND
    pose, largest = _integrate_base(panda, motion.t, motion.q)
    assert largest <= ATTITUDE_BOUND, largest
    q_end = full_configuration(panda, motion.q[-1], pose)
    pin.framesForwardKinematics(panda.model, panda.data, q_end)
    assert np.linalg.norm(panda.data.oMf[fid].translation - goal) <= GOAL_TOL
    lower, upper, _ = panda.joint_ranges()
    assert np.all(motion.q >= lower - 1e-9) and np.all(motion.q <= upper + 1e-9)
    # the satellite translates (the arm's momentum is balanced by it), so the test is not trivial
    assert np.linalg.norm(pose[:3]) > 1e-4


def test_the_independent_integration_sees_a_rotation(panda):
    """Control: the same ends joined by a straight joint path turn the satellite (the check can fail)."""
    q_full0 = full_configuration(panda, Q0)
    fid = panda.frame_id()
    pin.framesForwardKinematics(panda.model, panda.data, q_full0)
    goal = panda.data.oMf[fid].translation + np.array([0.1, 0.1, 0.1])
    motion = reactionless_motion(panda, Q0, goal, 4.0, rate=50, joints=np.arange(7))
    s = np.linspace(0.0, 1.0, len(motion.t))[:, None]
    straight = Q0 + s * (motion.q[-1] - Q0)
    _, largest = _integrate_base(panda, motion.t, straight)
    assert largest > 1e3 * ATTITUDE_BOUND
