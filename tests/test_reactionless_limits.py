"""The reactionless planner keeps the joints inside their ranges by a gradient in the null space of ``[J*_p; K]``.

A Panda start with joint 7 near its end (-2.704 of -2.8973 rad) and a goal 16 cm away: the
least-norm reactionless motion (``centring_gain=0``) takes joint 7 0.12 rad past its end; with the
centring it stays inside, the satellite's attitude (integrated in the test from the written joint
rows: tests/test_min_disturbance.py's centroidal-map integration) still within 1e-6 rad and the goal
reached. The joint ranges are read from the URDF by yourdfpy, not through the planner's model.
Then ``plan --strict`` on the same start: exit 0 and "within the joint ranges"; exit 1 and the
joint named when the planner is the least-norm one.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.model.robots import find_robot_urdf
from spacearm_pin.motion import reactionless
from spacearm_pin.motion.limit_report import limit_report

from .test_min_disturbance import ATTITUDE_BOUND, GOAL_TOL, _integrate_base

#: Start joints [rad] (fingers [m]): joint 7 0.19 rad from its lower end.
Q0 = np.array([-0.031, -0.011, 0.041, -1.534, -0.025, 1.547, -2.704, 0.02, 0.02])
#: The goal's offset [m] from the start's tool position, inertial frame.
OFFSET = np.array([-0.155, -0.044, 0.007])
SATELLITE = ("--base-mass", "200", "--base-inertia", "20,20,20", "--base-com", "0,0,-0.5")
#: Least excess [rad] of the least-norm motion past joint 7's end, for the case to mean something.
MIN_EXCESS = 0.05


@pytest.fixture(scope="module")
def panda():
    return load_floating_robot(
        find_robot_urdf("panda"), base_mass=200.0, base_inertia=(20, 20, 20), base_com=(0, 0, -0.5), with_visuals=False
    )


@pytest.fixture(scope="module")
def urdf_ranges(panda):
    """Lower and upper ends [rad] of the seven arm joints, from the URDF by yourdfpy."""
    import yourdfpy

    urdf = yourdfpy.URDF.load(str(find_robot_urdf("panda")), load_meshes=False, build_scene_graph=False)
    joints = {j.name: j for j in urdf.robot.joints}
    names = [f"panda_joint{k}" for k in range(1, 8)]
    return np.array([joints[n].limit.lower for n in names]), np.array([joints[n].limit.upper for n in names])


def _goal(panda) -> np.ndarray:
    q_full = full_configuration(panda, Q0)
    pin.framesForwardKinematics(panda.model, panda.data, q_full)
    return panda.data.oMf[panda.frame_id()].translation + OFFSET  # the satellite at the identity pose


def _excess(q, ranges) -> np.ndarray:
    """How far [rad] each arm joint goes past its ends over the rows, shape (7,) (negative: inside)."""
    lower, upper = ranges
    return np.max(np.maximum(q[:, :7] - upper, lower - q[:, :7]), axis=0)


def test_the_centring_keeps_joint_7_inside_where_the_least_norm_motion_leaves(panda, urdf_ranges):
    goal = _goal(panda)
    plain = reactionless.reactionless_motion(panda, Q0, goal, 1.0, rate=100, joints=np.arange(7), centring_gain=0.0)
    assert _excess(plain.q, urdf_ranges)[6] > MIN_EXCESS  # the case: joint 7 leaves its range without the centring
    centred = reactionless.reactionless_motion(panda, Q0, goal, 1.0, rate=100, joints=np.arange(7))
    excess = _excess(centred.q, urdf_ranges)
    assert np.all(excess < 0.0), excess
    pose, largest = _integrate_base(panda, centred.t, centred.q)
    assert largest <= ATTITUDE_BOUND, largest
    pin.framesForwardKinematics(panda.model, panda.data, full_configuration(panda, centred.q[-1], pose))
    assert np.linalg.norm(panda.data.oMf[panda.frame_id()].translation - goal) <= GOAL_TOL
    # the centring moved the joints (in the null space of the task), it did not just slow down
    assert np.max(np.abs(centred.q[-1, :7] - plain.q[-1, :7])) > MIN_EXCESS


def _plan(capsys, monkeypatch, panda, tmp_path, *, least_norm: bool):
    from spacearm_pin.cli import plan_floating

    monkeypatch.setattr(plan_floating, "_start", lambda args, robot, attitude: Q0.copy())
    if least_norm:
        plain = functools.partial(reactionless.reactionless_motion, centring_gain=0.0, clearance_gain=0.0)
        monkeypatch.setattr(reactionless, "reactionless_motion", plain)
    goal = ",".join(f"{x:.6f}" for x in _goal(panda))
    out = tmp_path / "plan.csv"
    argv = ["plan", "--base", "floating", "--method", "reactionless", "--robot", "panda", *SATELLITE, "--goal", goal,
            "--strict", "--out", str(out)]  # fmt: skip
    code_text = main(argv)
    text = capsys.readouterr().out
    code_json = main([*argv, "--json"])
    data = json.loads(capsys.readouterr().out)
    table = np.genfromtxt(out, delimiter=",", names=True)
    q = np.column_stack([table[f"q{k}"] for k in range(1, 8)])
    return code_text, code_json, text, data, q


def test_plan_reports_the_ranges_and_strict_exits_1_outside(capsys, monkeypatch, panda, urdf_ranges, tmp_path):
    code, code_json, text, data, q = _plan(capsys, monkeypatch, panda, tmp_path, least_norm=False)
    assert code == code_json == 0, text
    assert "  within the joint ranges" in text and "within the velocity limits" in text
    assert data["limits"]["within_joint_ranges"] and data["limits"]["within_velocity_limits"]
    assert np.all(_excess(q, urdf_ranges) < 0.0)  # the written rows, checked against the URDF
    assert np.radians(data["largest_rotation_deg"]) <= ATTITUDE_BOUND and data["captured"]
    code, code_json, text, data, q = _plan(capsys, monkeypatch, panda, tmp_path, least_norm=True)
    assert code == code_json == 1, text
    assert "NOT within the joint ranges: panda_joint7 goes 0.1" in text
    limits = data["limits"]
    assert not limits["within_joint_ranges"] and limits["range_joint"] == "panda_joint7"
    assert limits["range_excess"] == pytest.approx(_excess(q, urdf_ranges)[6], abs=1e-6)


def test_limit_report_by_hand():
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([[0.0, 0.0], [1.2, -0.5], [0.9, 5.0]])
    qd = np.array([[0.0, 0.0], [2.0, -1.0], [0.5, 3.0]])
    report = limit_report(
        t, q, qd, np.array([-1.0, -np.inf]), np.array([1.0, np.inf]), np.array([1.0, 4.0]), ["a", "b"]
    )
    assert not report.within_ranges and report.range_joint == "a" and report.range_excess == pytest.approx(0.2)
    assert report.range_time_s == 1.0  # b has no range: 5.0 is not out
    assert not report.within_velocity and report.velocity_joint == "a" and report.velocity_ratio == pytest.approx(2.0)
    inside = limit_report(t, 0.5 * q[:, :1], 0.4 * qd[:, :1], np.array([-1.0]), np.array([1.0]), np.array([1.0]), ["a"])
    assert inside.ok and inside.range_excess == pytest.approx(-0.4) and inside.range_time_s is None
    assert inside.velocity_ratio == pytest.approx(0.8)


def test_limit_report_without_ranges_and_a_bad_gain(panda):
    from spacearm_pin.exceptions import SpacearmError

    t, q = np.array([0.0, 1.0]), np.array([[0.0], [7.0]])
    report = limit_report(t, q, q, np.array([-np.inf]), np.array([np.inf]), np.array([np.inf]), ["c"])
    assert report.ok and report.range_joint is None and json.dumps(report.to_dict(), allow_nan=False)
    assert "no joint that moves has a finite range" in report.line()
    with pytest.raises(SpacearmError, match="centring_gain -1"):
        reactionless.reactionless_motion(panda, Q0, _goal(panda), 1.0, centring_gain=-1.0)
