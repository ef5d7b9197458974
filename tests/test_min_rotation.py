"""The non-redundant planner (least satellite rotation), re-simulated independently from its written joints.

The satellite's attitude and position are integrated in the test from the timed joint rows alone:
the joint path through them (scipy's CubicSpline), the base twist from zero momentum with
Pinocchio's centroidal map (``A_g v = 0``, another algorithm than the planner's CRBA blocks),
the base pose stepped by the exponential map on a grid finer than the rows. The tool is then
placed by Pinocchio's free-flyer forward kinematics and compared with the goal.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from scipy.interpolate import CubicSpline

from spacearm_pin.model.collision import load_collision_model
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.model.limits import CAPTURE_TOLERANCE, TIP_SPEED_LIMIT
from spacearm_pin.motion.contacts import check_motion
from spacearm_pin.motion.min_rotation import min_rotation_path
from spacearm_pin.motion.min_rotation_timing import path_duration, timed_path

#: The paper's sec. 2.2 goal [m], inertial frame.
GOAL = np.array([2.0, 0.8, 0.9])
#: Agreement of the test's rotation [rad] and miss [m] with the planner's.
ROTATION_TOL, MISS_TOL = 2e-4, 2e-3


def _integrate_base(robot, t, q, substeps=4):
    """Base poses (rows, 7) at the rows, from the joint rows only (the centroidal map, zero momentum)."""
    spline = CubicSpline(t, q, axis=0)
    rate = spline.derivative()
    pose = pin.SE3.Identity()
    poses = [pin.SE3ToXYZQUAT(pose)]
    for a, b in itertools.pairwise(t):
        for c, d in itertools.pairwise(np.linspace(a, b, substeps + 1)):
            mid = 0.5 * (c + d)
            q_full = full_configuration(robot, spline(mid), pin.SE3ToXYZQUAT(pose))
            ag = pin.computeCentroidalMap(robot.model, robot.data, q_full)
            twist = -np.linalg.solve(ag[:, :6], ag[:, 6:] @ rate(mid))  # base_link axes
            pose = pose * pin.exp6(pin.Motion(twist * (d - c)))
        poses.append(pin.SE3ToXYZQUAT(pose))
    return np.array(poses)


@pytest.fixture(scope="module")
def planned():
    robot = load_floating_robot(with_visuals=False)
    collision = load_collision_model(robot.path, pin.buildModelFromUrdf(str(robot.path)))
    path = min_rotation_path(
        robot, GOAL, control_points=4, samples=48, max_iterations=25, seeds=["straight"], collision=collision
    )
    duration = path_duration(robot, path)
    return robot, path, timed_path(path, duration, rate=20.0)


def test_the_reported_rotation_and_miss_are_those_of_the_written_joints(planned):
    robot, path, motion = planned
    poses = _integrate_base(robot, motion.t, motion.q)
    angles = np.array([np.linalg.norm(pin.log3(pin.XYZQUATToSE3(p).rotation)) for p in poses])
    assert abs(angles.max() - path.largest_rad) <= ROTATION_TOL, (angles.max(), path.largest_rad)
    assert abs(angles[-1] - path.final_rad) <= ROTATION_TOL, (angles[-1], path.final_rad)
    fid = robot.frame_id()
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, motion.q[-1], poses[-1]))
    miss = np.linalg.norm(robot.data.oMf[fid].translation - GOAL)
    assert miss <= CAPTURE_TOLERANCE and abs(miss - path.miss_m) <= MISS_TOL, (miss, path.miss_m)
    # the tool's inertial speed, from the test's own base poses, within the limit
    tool = []
    for q, p in zip(motion.q, poses, strict=True):
        pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q, p))
        tool.append(robot.data.oMf[fid].translation.copy())
    speed = np.linalg.norm(np.diff(tool, axis=0), axis=1) / np.diff(motion.t)
    assert speed.max() <= TIP_SPEED_LIMIT * 1.01, speed.max()


def test_the_optimised_path_beats_the_straight_joint_path(planned):
    """Control: the straight joint path between the same ends turns the satellite more (the check can fail)."""
    robot, path, _ = planned
    s = np.linspace(0.0, 1.0, 400)[:, None]
    q = path.q0 + s * (path.qf - path.q0)
    t = np.arange(len(q), dtype=float)
    poses = _integrate_base(robot, t, q, substeps=1)
    straight = max(np.linalg.norm(pin.log3(pin.XYZQUATToSE3(p).rotation)) for p in poses)
    assert path.largest_rad < 0.8 * straight, (path.largest_rad, straight)


def test_within_the_joint_ranges_and_rates_and_free_of_contacts(planned):
    robot, _, motion = planned
    lower, upper, _ = robot.joint_ranges()
    assert np.all(motion.q >= lower - 1e-9) and np.all(motion.q <= upper + 1e-9)
    assert np.all(np.abs(motion.qd) <= np.asarray(robot.model.velocityLimit[6:]) + 1e-9)
    assert motion.qd[0] == pytest.approx(np.zeros(3), abs=1e-12) and motion.qd[-1] == pytest.approx(
        np.zeros(3), abs=1e-9
    )
    collision = load_collision_model(robot.path, pin.buildModelFromUrdf(str(robot.path)))
    assert collision is not None
    assert check_motion(collision, motion.t, motion.q).contact_free
