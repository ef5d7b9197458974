"""The disturbance map against finite differences of the free-floating kinematics (Pinocchio's centroidal map)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.motion.min_rotation_map import disturbance_map

STEP = 1e-6


@pytest.fixture(scope="module")
def robot():
    return load_floating_robot(with_visuals=False)


def _base_twist(robot, q, dq):
    """The base twist (base axes) for a joint step, zero momentum, from the centroidal map."""
    ag = pin.computeCentroidalMap(robot.model, robot.data, full_configuration(robot, q))
    return -np.linalg.solve(ag[:, :6], ag[:, 6:] @ dq)


def _tool_after(robot, q, dq):
    pose = pin.exp6(pin.Motion(_base_twist(robot, q + dq / 2, dq)))
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q + dq, pin.SE3ToXYZQUAT(pose)))
    return robot.data.oMf[robot.frame_id()].translation.copy()


@pytest.mark.parametrize(
    ("angles", "direction"), [((0.4, 0.8), (1, 0, 0)), ((-0.3, 1.2), (0, 0, 1)), ((0.2, 0.6), (0, 1, 1))]
)
def test_rotation_per_metre_matches_finite_differences(robot, angles, direction):
    q = np.array([0.0, *angles])
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q))
    p0 = robot.data.oMf[robot.frame_id()].translation.copy()
    jac = np.column_stack([(_tool_after(robot, q, STEP * e) - p0) / STEP for e in np.eye(3)])
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    dq = np.linalg.solve(jac, d)
    expected = np.linalg.norm(_base_twist(robot, q, dq)[3:])
    value = disturbance_map(robot, np.array([angles[0]]), np.array([angles[1]]), np.array(direction))[0, 0]
    assert value == pytest.approx(expected, rel=1e-4)
    assert value > 1e-3  # the satellite does turn: not a trivial zero


def test_a_grid_is_per_angle_pair(robot):
    theta2, theta3 = np.array([-0.3, 0.2]), np.array([0.6, 1.2, 1.5])
    grid = disturbance_map(robot, theta2, theta3, np.array([0.0, 0.0, 1.0]))
    assert grid.shape == (2, 3)
    assert grid[1, 2] == disturbance_map(robot, theta2[1:], theta3[2:], np.array([0.0, 0.0, 2.0]))[0, 0]
