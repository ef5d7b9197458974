"""``plan --base floating``: the reactionless plan of the Panda on a satellite end to end, and bad input.

The written profile is re-flown in the test: the satellite's pose integrated from the written
joint rows alone (Pinocchio's centroidal map, zero momentum, exponential-map steps), the tool
placed by the free-flyer kinematics. Then the same file goes through ``torques`` and
``view --html`` as it is.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.model.robots import find_robot_urdf

from .reflight import reflown_poses, rotation_angles

SATELLITE = ("--base-mass", "200", "--base-inertia", "20,20,20", "--base-com", "0,0,-0.5")
GOAL = np.array([0.5, 0.1, 0.5])
#: The issue's bound on the attitude over a reactionless motion [rad].
ATTITUDE_BOUND = 1e-6


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def reflown(robot, t, q, substeps=2):
    """The largest rotation [rad] over the rows and the final base pose (7,), from the joint rows alone."""
    poses = reflown_poses(robot, t, q, substeps)
    return float(np.max(rotation_angles(poses))), pin.SE3ToXYZQUAT(poses[-1])


def test_panda_reactionless_through_plan_torques_and_view(capsys, tmp_path):
    out_csv, html = tmp_path / "plan.csv", tmp_path / "plan.html"
    code, out, err = run(capsys, "plan", "--base", "floating", "--method", "reactionless", "--robot", "panda",
                         *SATELLITE, "--goal", ",".join(map(str, GOAL)), "--out", out_csv, "--plot", tmp_path / "p.png",
                         "--json")  # fmt: skip
    assert code == 0, err
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    data = json.loads(out)
    assert data["captured"] and data["contacts"]["first_contact"] is None
    assert np.radians(data["largest_rotation_deg"]) <= ATTITUDE_BOUND
    assert data["fixed_base_plan"]["largest_rotation_deg"] > 0.1  # the comparison turns it: the check can fail
    table = np.genfromtxt(out_csv, delimiter=",", names=True)
    robot = load_floating_robot(find_robot_urdf("panda"), base_mass=200.0, base_inertia=(20, 20, 20),
                                base_com=(0, 0, -0.5), with_visuals=False)  # fmt: skip
    q = np.column_stack([table[f"q{k + 1}"] for k in range(robot.n)])
    largest, pose = reflown(robot, table["t"], q)
    assert largest <= ATTITUDE_BOUND, largest
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q[-1], pose))
    tool = robot.data.oMf[robot.frame_id()].translation
    assert np.linalg.norm(tool - GOAL) <= 1e-3
    assert np.linalg.norm(tool - [table["x"][-1], table["y"][-1], table["z"][-1]]) <= 1e-4
    # the same file through torques and view, as it is
    code, out, err = run(capsys, "torques", out_csv, "--robot", "panda", "--base", "floating", *SATELLITE, "--json")
    assert code == 0, err
    assert json.loads(out)["max_base_rotation_rad"] <= ATTITUDE_BOUND
    code, _, err = run(capsys, "view", out_csv, "--robot", "panda", "--base", "floating", *SATELLITE, "--html", html)
    assert code == 0, err
    assert html.stat().st_size > 10_000
    assert '"satellite_axes_path":["meshcat","motion","satellite_axes"]' in html.read_text()  # its attitude shown


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (("--method", "min-rotation", "--goal", "2,0.8,0.9"), "--base floating"),
        (("--method", "smooth", "--goal", "2,0.8,0.9"), "--out is for --base floating"),
        (("--method", "smooth", "--base", "floating", "--goal", "2,0.8,0.9"), "reactionless or min-rotation"),
        (("--method", "reactionless", "--base", "floating", "--goal", "2,0.8,0.9"), "at least 6"),
        (("--method", "min-rotation", "--base", "floating", "--goal", "2,0.8"), "--goal"),
        (("--method", "min-rotation", "--base", "floating", "--goal", "2,0.8,0.9", "--tol", "0.1"), "--tol"),
        (("--method", "min-rotation", "--base", "floating", "--goal", "2,0.8,0.9", "--q0", "0,0"), "--q0"),
        (("--method", "min-rotation", "--base", "floating", "--goal", "2,0.8,0.9", "--q0", "0,2,0"),
         "--q0: joint 2 (joint2) at 2 is outside its range [-1.5708, 1.5708]"),
        (("--method", "min-rotation", "--base", "floating", "--goal", "2,0.8,0.9", "--q0", "0,0,0", "--start",
          "2,0,0.3"), "--q0 and --start both give the start"),
        (("--method", "smooth", "--start", "2.5,0,0.3", "--goal", "2,0.8,0.9", "--q0", "0,0,0"),
         "--q0 is for --base floating"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, words):
    out_csv = tmp_path / "plan.csv"
    code, out, err = run(capsys, "plan", *argv, "--out", out_csv)
    assert code == 2 and out == "" and not out_csv.exists()
    assert err.startswith("spacearm: error:") and len(err.strip().splitlines()) == 1 and words in err, err


@pytest.mark.slow
def test_min_rotation_on_the_paper_goal_reflown_from_the_written_csv(capsys, tmp_path):
    """The sec. 2.2 goal through the command (about a minute): the written joints re-flown agree with the summary."""
    out_csv = tmp_path / "plan.csv"
    goal = np.array([2.0, 0.8, 0.9])
    code, out, err = run(capsys, "plan", "--base", "floating", "--method", "min-rotation", "--goal", "2.0,0.8,0.9",
                         "--out", out_csv, "--plot", tmp_path / "map.png", "--json")  # fmt: skip
    assert code == 0, err
    assert (tmp_path / "map.png").stat().st_size > 50_000  # three panels, the disturbance map among them
    data = json.loads(out)
    table = np.genfromtxt(out_csv, delimiter=",", names=True)
    robot = load_floating_robot(with_visuals=False)
    q = np.column_stack([table[f"q{k + 1}"] for k in range(robot.n)])
    keep = np.unique(np.append(np.arange(0, len(q), 10), len(q) - 1))  # every 10th row, four steps each
    largest, pose = reflown(robot, table["t"][keep], q[keep], substeps=4)
    final = float(np.linalg.norm(pin.log3(pin.XYZQUATToSE3(pose).rotation)))
    assert abs(largest - np.radians(data["largest_rotation_deg"])) <= 2e-4
    assert abs(final - np.radians(data["final_rotation_deg"])) <= 2e-4
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q[-1], pose))
    miss = np.linalg.norm(robot.data.oMf[robot.frame_id()].translation - goal)
    assert miss <= 0.05 and abs(miss - data["miss_m"]) <= 2e-3
    assert data["contacts"]["first_contact"] is None
    assert data["largest_rotation_deg"] < data["fixed_base_plan"]["largest_rotation_deg"] / 3


def test_a_written_profile_as_waypoints_is_bounded_in_size(tmp_path, capsys, monkeypatch):
    from spacearm_pin.cli import main, plan_floating

    profile = tmp_path / "p.csv"
    profile.write_text("t,q1,q2,q3,dq1,dq2,dq3\n0,0,0,0,0,0,0\n1,0.1,0.2,0.3,0,0,0\n")
    monkeypatch.setattr(plan_floating, "MAX_PROFILE_INPUT_BYTES", 40)
    code = main(["torques", str(profile)])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "more than MAX_PROFILE_INPUT_BYTES = 40" in err


@pytest.mark.slow
def test_panda_min_rotation_through_plan_torques_and_view(capsys, tmp_path):
    """min-rotation on a robot of more than three joints (the untabulated settings, about a minute): re-flown
    from the written rows, then through torques and view as it is."""
    out_csv, html = tmp_path / "plan.csv", tmp_path / "plan.html"
    code, out, err = run(capsys, "plan", "--base", "floating", "--method", "min-rotation", "--robot", "panda",
                         *SATELLITE, "--goal", ",".join(map(str, GOAL)), "--out", out_csv, "--json")  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    assert data["captured"] and data["contacts"]["first_contact"] is None
    # a tenth of the fixed-base plan's rotation at most (measured: 0.065 deg against 1.34 deg)
    assert data["largest_rotation_deg"] <= 0.1 * data["fixed_base_plan"]["largest_rotation_deg"]
    table = np.genfromtxt(out_csv, delimiter=",", names=True)
    robot = load_floating_robot(find_robot_urdf("panda"), base_mass=200.0, base_inertia=(20, 20, 20),
                                base_com=(0, 0, -0.5), with_visuals=False)  # fmt: skip
    q = np.column_stack([table[f"q{k + 1}"] for k in range(robot.n)])
    largest, pose = reflown(robot, table["t"], q)
    assert abs(largest - np.radians(data["largest_rotation_deg"])) <= 2e-4, (largest, data["largest_rotation_deg"])
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q[-1], pose))
    assert np.linalg.norm(robot.data.oMf[robot.frame_id()].translation - GOAL) <= 2e-3
    code, out, err = run(capsys, "torques", out_csv, "--robot", "panda", "--base", "floating", *SATELLITE, "--json")
    assert code == 0, err
    assert abs(json.loads(out)["max_base_rotation_rad"] - np.radians(data["largest_rotation_deg"])) <= 2e-4
    code, _, err = run(capsys, "view", out_csv, "--robot", "panda", "--base", "floating", *SATELLITE, "--html", html)
    assert code == 0, err
    assert '"satellite_axes_path":["meshcat","motion","satellite_axes"]' in html.read_text()


def test_q0_starts_the_reactionless_plan_where_it_is_given(capsys, tmp_path):
    q0 = [0.1, -0.2, 0.05, -1.9, 0.0, 1.8, 0.6, 0.02, 0.02]  # [rad] the arm, [m] the fingers, within the ranges
    out_csv = tmp_path / "plan.csv"
    code, out, err = run(capsys, "plan", "--base", "floating", "--method", "reactionless", "--robot", "panda",
                         *SATELLITE, "--goal", "0.45,0.05,0.55", "--q0", ",".join(map(str, q0)), "--out", out_csv,
                         "--json")  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    assert data["q_start_rad"] == q0
    table = np.genfromtxt(out_csv, delimiter=",", names=True)
    assert [table[f"q{k + 1}"][0] for k in range(9)] == pytest.approx(q0, abs=1e-12)
    assert data["captured"]
