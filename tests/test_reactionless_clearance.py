"""The reactionless planner pushes near bodies apart in the null space of ``[J*_p; K]``.

The distance gradient is checked against central finite differences of coal's distances (through
Pinocchio's ``computeDistances``). A Panda start and goal whose motion without the push brings
link 5 into the right finger (found by a seeded search): with the collision model given, the
certified contact sweep finds no contact, the satellite's attitude integrated in the test from the
written rows stays within 1e-6 rad, the goal is reached; ``plan`` reports no contact, and a
contact (``--strict``: exit 1) without the push.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import load_robot
from spacearm_pin.cli import main
from spacearm_pin.model.collision import load_collision_model
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.model.robots import find_robot_urdf
from spacearm_pin.motion import reactionless
from spacearm_pin.motion.contacts import check_motion
from spacearm_pin.motion.null_space_clearance import distance_gradients

from .test_min_disturbance import ATTITUDE_BOUND, GOAL_TOL, _integrate_base

#: Start joints [rad] (fingers [m]) and the goal's offset [m] from the start's tool position.
Q0 = np.array([-0.51, -0.647, 1.268, -2.481, -1.511, 0.734, -1.679, 0.02, 0.02])
OFFSET = np.array([-0.134, 0.099, 0.089])
SATELLITE = ("--base-mass", "200", "--base-inertia", "20,20,20", "--base-com", "0,0,-0.5")
#: Agreement [m per rad] of the analytic gradient with central differences of step GRADIENT_STEP [rad]:
#: coal's distances carry about 1e-7 m of noise (its GJK tolerance), 5e-5 m per rad at this step.
GRADIENT_TOL, GRADIENT_STEP = 1e-3, 1e-3
#: Least clearance [m] the push must leave on this case.
MIN_CLEARANCE = 0.005


@pytest.fixture(scope="module")
def panda():
    urdf = find_robot_urdf("panda")
    floating = load_floating_robot(
        urdf, base_mass=200.0, base_inertia=(20, 20, 20), base_com=(0, 0, -0.5), with_visuals=False
    )
    fixed = load_robot(urdf, with_visuals=False)
    return floating, load_collision_model(fixed.path, fixed.model)


def _goal(floating) -> np.ndarray:
    pin.framesForwardKinematics(floating.model, floating.data, full_configuration(floating, Q0))
    return floating.data.oMf[floating.frame_id()].translation + OFFSET


def test_the_distance_gradient_is_the_finite_difference_one(panda):
    _, collision = panda
    distances, gradients = distance_gradients(collision, Q0)
    near = np.flatnonzero(distances < 0.15)
    assert len(near) >= 3
    step = GRADIENT_STEP
    for k in near:
        central = [
            (collision.distances(Q0 + step * e)[k] - collision.distances(Q0 - step * e)[k]) / (2 * step)
            for e in np.eye(len(Q0))[:7]  # the arm's joints, which the planner moves (the fingers stay)
        ]
        np.testing.assert_allclose(gradients[k, :7], central, atol=GRADIENT_TOL, err_msg=str(collision.pair_links[k]))


def test_the_push_avoids_the_contact_and_keeps_the_attitude(panda):
    floating, collision = panda
    goal = _goal(floating)
    plain = reactionless.reactionless_motion(floating, Q0, goal, 1.0, rate=100, joints=np.arange(7))
    first = check_motion(collision, plain.t, plain.q).first
    assert first is not None and {first.link_a, first.link_b} == {"panda_link5", "panda_rightfinger"}
    pushed = reactionless.reactionless_motion(
        floating, Q0, goal, 1.0, rate=100, joints=np.arange(7), collision=collision
    )
    assert check_motion(collision, pushed.t, pushed.q).first is None
    assert min(collision.distances(q).min() for q in pushed.q) > MIN_CLEARANCE
    pose, largest = _integrate_base(floating, pushed.t, pushed.q)
    assert largest <= ATTITUDE_BOUND, largest
    pin.framesForwardKinematics(floating.model, floating.data, full_configuration(floating, pushed.q[-1], pose))
    assert np.linalg.norm(floating.data.oMf[floating.frame_id()].translation - goal) <= GOAL_TOL


def test_plan_reports_no_contact_with_the_push_and_one_without(capsys, monkeypatch, panda):
    from spacearm_pin.cli import plan_floating

    floating, _ = panda
    monkeypatch.setattr(plan_floating, "_start", lambda args, robot, attitude: Q0.copy())
    argv = ["plan", "--base", "floating", "--method", "reactionless", "--robot", "panda", *SATELLITE,
            "--goal", ",".join(f"{x:.6f}" for x in _goal(floating)), "--strict", "--json"]  # fmt: skip
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["contacts"]["first_contact"] is None and data["captured"]
    assert np.radians(data["largest_rotation_deg"]) <= ATTITUDE_BOUND
    without = functools.partial(reactionless.reactionless_motion, clearance_gain=0.0)
    monkeypatch.setattr(reactionless, "reactionless_motion", without)
    assert main(argv) == 1
    first = json.loads(capsys.readouterr().out)["contacts"]["first_contact"]
    assert first is not None and set(first["links"]) == {"panda_link5", "panda_rightfinger"}
