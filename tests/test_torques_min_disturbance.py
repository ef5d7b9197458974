"""``torques --track inertial --method reactionless|min-rotation``, checked from the written CSV alone.

The satellite's attitude is integrated in the test from the CSV's joint rows (a cubic spline
through them, the base twist from zero momentum with Pinocchio's centroidal map ``A_g v = 0``,
exponential-map steps on a grid finer than the rows), not from the planner's state; the tool is
placed at the waypoints by Pinocchio's fixed-base forward kinematics of the CSV's joints carried by
the CSV's base pose; the momentum is Pinocchio's centroidal momentum of the CSV's joint rates and
base twist; the accelerations are compared with finite differences of the written rates.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.model.limits import CAPTURE_TOLERANCE
from spacearm_pin.model.robots import find_robot_urdf

from .reflight import reflown_poses, rotation_angles

#: The issue's bound on the satellite's attitude over a reactionless motion [rad].
ATTITUDE_BOUND = 1e-6
#: The reactionless track's miss at the waypoints [m] (inertial frame) and its momentum left [kg m/s, kg m^2/s].
TRACK_ATOL, MOMENTUM_ATOL = 1e-6, 1e-9
SATELLITE = ("--base-mass", "200", "--base-inertia", "20,20,20", "--base-com", "0,0,-0.5")
#: Panda waypoints [m] (the first at the tool of the middle of its ranges, where plan starts).
PANDA_WAYPOINTS = "x,y,z\n0.612,0.0,0.556\n0.5,0.1,0.5\n0.55,-0.1,0.45\n"
#: UR5 waypoints [m] where its six joints hold the attitude with moderate rates (3 cm lines at 3 cm/s).
UR5_WAYPOINTS = "x,y,z\n0.27,0.185,-0.083\n0.30,0.185,-0.083\n0.29,0.205,-0.06\n"
#: The README's arm waypoints [m].
ARM_WAYPOINTS = "x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.3,0.9\n"
#: A cheap optimisation for the tests (the command's own takes about a minute a segment).
CHEAP = {"control_points": 4, "samples": 48, "max_iterations": 15, "seeds": ["straight"]}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def reflown(robot, t, q, substeps=2):
    """The satellite's rotation [rad] from its start at every row, from the joint rows alone, shape (N,)."""
    return rotation_angles(reflown_poses(robot, t, q, substeps))


def columns(table, prefix, n):
    return np.column_stack([table[f"{prefix}{k + 1}"] for k in range(n)])


def tool_at_rows(robot, fixed, table, rows):
    """The tool's inertial position [m] at ``rows``: fixed-base FK of the CSV's joints, moved by the CSV's base pose."""
    q = columns(table, "q", robot.n)
    out = []
    fid = fixed.getFrameId(robot.tool_frame)
    data = fixed.createData()
    for i in rows:
        pin.framesForwardKinematics(fixed, data, q[i])
        base = Rotation.from_quat([table[f"base_q{c}"][i] for c in "xyzw"])
        out.append([table[f"base_{c}"][i] for c in "xyz"] + base.apply(data.oMf[fid].translation))
    return np.array(out)


def momentum(robot, table):
    """The largest norm of the system's centroidal momentum over the rows (Pinocchio, from the CSV's columns)."""
    q, qd = columns(table, "q", robot.n), columns(table, "dq", robot.n)
    worst = 0.0
    for i in range(0, len(q), 5):
        pose = np.array([table[c][i] for c in ("base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz",
                                               "base_qw")])  # fmt: skip
        turn = Rotation.from_quat(pose[3:]).as_matrix().T  # inertial axes to base_link's
        v_base = np.concatenate([turn @ [table[f"base_v{c}"][i] for c in "xyz"],
                                 turn @ [table[f"base_w{c}"][i] for c in "xyz"]])  # fmt: skip
        q_full = full_configuration(robot, q[i], pose)
        h = pin.computeCentroidalMomentum(robot.model, robot.data, q_full, np.concatenate([v_base, qd[i]]))
        worst = max(worst, float(np.linalg.norm(h.vector)))
    return worst


def reactionless_end_to_end(capsys, tmp_path, name, waypoints, satellite, *options):
    """``torques --method reactionless`` then ``view --html`` of its CSV; the checks from the CSV alone."""
    wp, out_csv, html = tmp_path / "w.csv", tmp_path / "p.csv", tmp_path / "p.html"
    wp.write_text(waypoints)
    code, out, err = run(capsys, "torques", wp, "--robot", name, "--base", "floating", *satellite, "--track",
                         "inertial", "--method", "reactionless", "--out", out_csv, "--json", *options)  # fmt: skip
    assert code == 0, err
    summary = json.loads(out)
    assert summary["track_method"] == "reactionless"
    robot = load_floating_robot(find_robot_urdf(name), with_visuals=False, **satellite_arguments(satellite))
    table = np.genfromtxt(out_csv, delimiter=",", names=True)
    angles = reflown(robot, table["t"], columns(table, "q", robot.n))
    assert np.max(angles) <= ATTITUDE_BOUND, np.max(angles)
    assert summary["max_base_rotation_rad"] <= ATTITUDE_BOUND and summary["final_base_rotation_rad"] <= ATTITUDE_BOUND
    assert momentum(robot, table) <= MOMENTUM_ATOL
    rows = [int(np.argmin(np.abs(table["t"] - t))) for t in summary["waypoint_times_s"]]
    wanted = np.loadtxt(waypoints.splitlines()[1:], delimiter=",")
    misses = np.linalg.norm(tool_at_rows(robot, pin.buildModelFromUrdf(str(robot.path)), table, rows) - wanted, axis=1)
    assert np.max(misses) <= TRACK_ATOL, misses
    np.testing.assert_allclose(misses, summary["waypoint_miss_inertial_m"], atol=1e-9)
    code, _, err = run(capsys, "view", out_csv, "--robot", name, "--base", "floating", *satellite, "--html", html)
    assert code == 0, err
    assert html.stat().st_size > 10_000
    return robot, table, summary


def satellite_arguments(satellite):
    given = dict(zip(satellite[::2], satellite[1::2], strict=True))
    out = {}
    if "--base-mass" in given:
        out["base_mass"] = float(given["--base-mass"])
    for option, key in (("--base-inertia", "base_inertia"), ("--base-com", "base_com")):
        if option in given:
            out[key] = tuple(float(x) for x in given[option].split(","))
    return out


def test_panda_reactionless_holds_the_attitude_and_reaches_the_waypoints(capsys, tmp_path):
    """Panda on a 200 kg satellite (the plan README's), 100 Hz: the attitude, momentum, waypoints and the
    accelerations from the CSV; its fingers (prismatic) stay still."""
    robot, table, summary = reactionless_end_to_end(capsys, tmp_path, "panda", PANDA_WAYPOINTS, SATELLITE)
    t, qd, qdd = table["t"], columns(table, "dq", robot.n), columns(table, "ddq", robot.n)
    assert np.max(np.abs(qd[:, 7:])) == 0.0 and np.max(np.abs(qd[:, :7])) > 0.3
    knots = np.array(summary["waypoint_times_s"])
    h = 1e-2  # five-point differences of the written rates, rows 10 ms apart away from the waypoints
    step = np.diff(t)
    even = np.abs(step - h) < 1e-9
    i = 2 + np.flatnonzero(even[:-3] & even[1:-2] & even[2:-1] & even[3:])
    i = i[np.min(np.abs(t[i, None] - knots[None, :]), axis=1) > 2.5 * h]
    assert len(i) > 150
    derivative = (8 * (qd[i + 1] - qd[i - 1]) - (qd[i + 2] - qd[i - 2])) / (12 * h)
    # (the differences' own error, h^4/30 times the fifth derivative, reaches 2e-4 rad/s^2 where the jerk is
    # largest; the closed form is checked to 1e-5 against the rate law below)
    np.testing.assert_allclose(derivative, qdd[i], atol=1e-4 * np.max(np.abs(qdd)))
    assert np.max(np.abs(qdd)) > 0.5  # real accelerations


def test_the_reactionless_closed_form_accelerations_are_the_rate_laws_derivative():
    """The closed form against central differences of the rate law itself (h = 1e-4 s), on the Panda."""
    from spacearm_pin.motion.line_path import LinePath
    from spacearm_pin.motion.reactionless_tracking import ReactionlessTracking

    robot = load_floating_robot(find_robot_urdf("panda"), with_visuals=False, base_mass=200.0,
                                base_inertia=(20, 20, 20), base_com=(0, 0, -0.5))  # fmt: skip
    q0 = np.array([0.0, 0.0, 0.0, -1.571, 0.0, 1.868, 0.0, 0.02, 0.02])
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q0))
    start = robot.data.oMf[robot.frame_id()].translation.copy()
    end = start + np.array([-0.1, 0.1, -0.05])
    tracking = ReactionlessTracking(robot, LinePath(np.array([0.0, 1.0]), np.array([start, end]), None), q0)
    h = 1e-4
    for time in (0.13, 0.41, 0.77):
        y = tracking.solution.sol(time)
        rate, accel = tracking.rates_and_accelerations(time, y)
        np.testing.assert_allclose(rate, tracking.rates(time, y)[0], rtol=1e-9, atol=1e-12)
        before, after = (tracking.rates(s, tracking.solution.sol(s))[0] for s in (time - h, time + h))
        np.testing.assert_allclose(accel, (after - before) / (2 * h), atol=1e-5)
        assert np.max(np.abs(accel)) > 1e-2
        # K q̇ = 0: the satellite's angular velocity per Pinocchio's centroidal map is zero (to the damping's 1e-9)
        ag = pin.computeCentroidalMap(robot.model, robot.data, full_configuration(robot, y[: robot.n]))
        assert np.linalg.norm(np.linalg.solve(ag[:, :6], ag[:, 6:] @ rate)[3:]) < 1e-8 * np.linalg.norm(rate)


@pytest.mark.slow
def test_ur5_reactionless_holds_the_attitude_and_reaches_the_waypoints(capsys, tmp_path):
    """UR5 (six joints: the task is square) on a 30 kg satellite, through torques and view (14 s: slow)."""
    _, _, summary = reactionless_end_to_end(capsys, tmp_path, "ur5", UR5_WAYPOINTS, ("--base-mass", "30"),
                                            "--speed", "0.03", "--rate", "50")  # fmt: skip
    assert summary["within_velocity_limits"] is False  # the price of six joints: wrist 3 spins beyond its limit


@pytest.fixture(scope="module")
def arm_min_rotation(tmp_path_factory):
    """The README's arm waypoints with --method min-rotation (a cheap optimisation) and with --method jacobian."""
    import contextlib
    import io

    from spacearm_pin.motion import min_rotation_waypoints

    folder = tmp_path_factory.mktemp("arm")
    wp = folder / "w.csv"
    wp.write_text(ARM_WAYPOINTS)
    saved = min_rotation_waypoints.MIN_ROTATION_SETTINGS
    min_rotation_waypoints.MIN_ROTATION_SETTINGS = CHEAP
    results = {}
    try:
        for method in ("min-rotation", "jacobian"):
            out_csv = folder / f"{method}.csv"
            with contextlib.redirect_stdout(io.StringIO()) as text:
                argv = ["torques", str(wp), "--base", "floating", "--track", "inertial", "--method", method,
                        "--rate", "20"]  # fmt: skip
                assert main([*argv, "--out", str(out_csv), "--json"]) == 0
            results[method] = (json.loads(text.getvalue()), np.genfromtxt(out_csv, delimiter=",", names=True))
    finally:
        min_rotation_waypoints.MIN_ROTATION_SETTINGS = saved
    return results


def test_min_rotation_reflown_from_the_csv_agrees_with_its_summary_and_beats_the_jacobian_track(arm_min_rotation):
    summary, table = arm_min_rotation["min-rotation"]
    robot = load_floating_robot(with_visuals=False)
    assert summary["track_method"] == "min-rotation" and len(summary["planner_segments"]) == 2
    angles = reflown(robot, table["t"], columns(table, "q", robot.n), substeps=4)
    assert abs(np.max(angles) - summary["max_base_rotation_rad"]) <= 1e-5
    assert abs(angles[-1] - summary["final_base_rotation_rad"]) <= 1e-5
    rows = [int(np.argmin(np.abs(table["t"] - t))) for t in summary["waypoint_times_s"]]
    wanted = np.loadtxt(ARM_WAYPOINTS.splitlines()[1:], delimiter=",")
    misses = np.linalg.norm(tool_at_rows(robot, pin.buildModelFromUrdf(str(robot.path)), table, rows) - wanted, axis=1)
    np.testing.assert_allclose(misses, summary["waypoint_miss_inertial_m"], atol=1e-6)
    assert np.max(misses) <= CAPTURE_TOLERANCE and misses[1] > 0  # captured (the planner's, not a line's 1e-9)
    assert momentum(robot, table) <= MOMENTUM_ATOL
    assert summary["contacts"]["first_contact"] is None
    jacobian, _ = arm_min_rotation["jacobian"]
    assert summary["max_base_rotation_rad"] < jacobian["max_base_rotation_rad"]


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (("--method", "reactionless"), "add --base floating --track inertial"),
        (("--method", "jacobian", "--base", "floating"), "add --base floating --track inertial"),
        (("--method", "min-rotation", "--track", "inertial"), "add --base floating --track inertial"),
        (("--method", "reactionless", "--base", "floating", "--track", "inertial"), "use --method min-rotation"),
        (("--method", "fast", "--base", "floating", "--track", "inertial"), "invalid choice"),
    ],
)
def test_bad_combinations_are_one_line_exit_2_and_nothing_written(capsys, tmp_path, argv, words):
    wp, out_csv = tmp_path / "w.csv", tmp_path / "p.csv"
    wp.write_text(ARM_WAYPOINTS)
    code, out, err = run(capsys, "torques", wp, *argv, "--out", out_csv)
    assert code == 2 and out == "" and not out_csv.exists()
    assert err.startswith(("spacearm: error:", "usage:")) and words in err, err
    if err.startswith("spacearm: error:"):
        assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("waypoints", "argv", "words"),
    [
        (PANDA_WAYPOINTS.replace("x,y,z", "t,x,y,z").replace("\n0", "\n0,0", 1).replace("\n0.5,0.1", "\n2,0.5,0.1")
         .replace("\n0.55", "\n4,0.55"), ("--robot", "panda", "--method", "min-rotation"), "leave the t column out"),
        ("x,y,z,roll,pitch,yaw\n0.612,0.0,0.556,3.1,0,0\n0.5,0.1,0.5,3.1,0,0.2\n",
         ("--robot", "panda", "--method", "reactionless"), "at least 9 moving revolute"),
        ("x,y,z,roll,pitch,yaw\n0.612,0.0,0.556,3.1,0,0\n0.5,0.1,0.5,3.1,0,0.2\n",
         ("--robot", "panda", "--method", "min-rotation"), "plans the frame's position only"),
    ],
)  # fmt: skip
def test_bad_planner_inputs_are_one_line_exit_2(capsys, tmp_path, waypoints, argv, words):
    wp, out_csv = tmp_path / "w.csv", tmp_path / "p.csv"
    wp.write_text(waypoints)
    code, out, err = run(capsys, "torques", wp, "--base", "floating", "--track", "inertial", *argv, "--out", out_csv)
    assert code == 2 and out == "" and not out_csv.exists()
    assert err.startswith("spacearm: error:") and len(err.strip().splitlines()) == 1 and words in err, err


@pytest.mark.slow
def test_min_rotation_with_the_commands_settings_spares_the_satellite(capsys, tmp_path):
    """The README's figure (about 100 s of CPU): the command's own optimisation on the arm's waypoints turns the
    satellite by under a fifth of the jacobian track's, captures every waypoint, touches nothing; re-flown."""
    wp, out_csv = tmp_path / "w.csv", tmp_path / "p.csv"
    wp.write_text(ARM_WAYPOINTS)
    code, out, err = run(capsys, "torques", wp, "--base", "floating", "--track", "inertial", "--method", "min-rotation",
                         "--rate", "20", "--out", out_csv, "--json")  # fmt: skip
    assert code == 0, err
    summary = json.loads(out)
    code, out, err = run(capsys, "torques", wp, "--base", "floating", "--track", "inertial", "--json")
    assert code == 0, err
    jacobian = json.loads(out)
    assert summary["max_base_rotation_rad"] < jacobian["max_base_rotation_rad"] / 5
    assert max(summary["waypoint_miss_inertial_m"]) <= CAPTURE_TOLERANCE
    assert summary["contacts"]["first_contact"] is None and summary["within_all_limits"]
    table = np.genfromtxt(out_csv, delimiter=",", names=True)
    robot = load_floating_robot(with_visuals=False)
    angles = reflown(robot, table["t"], columns(table, "q", robot.n), substeps=4)
    assert abs(np.max(angles) - summary["max_base_rotation_rad"]) <= 2e-4


def test_the_jacobian_track_holds_the_fingers_off_the_tools_chain_still(capsys, tmp_path):
    """Panda, --method jacobian: its fingers (not between the satellite and the hand) do not move (they left
    their range by 1e-6 m before, swung by J*'s coupling alone); the waypoints are reached as before."""
    wp, out_csv = tmp_path / "w.csv", tmp_path / "p.csv"
    wp.write_text(PANDA_WAYPOINTS)
    code, out, err = run(capsys, "torques", wp, "--robot", "panda", "--base", "floating", *SATELLITE, "--track",
                         "inertial", "--rate", "20", "--out", out_csv, "--json")  # fmt: skip
    assert code == 0, err
    summary = json.loads(out)
    table = np.genfromtxt(out_csv, delimiter=",", names=True)
    robot = load_floating_robot(find_robot_urdf("panda"), with_visuals=False, **satellite_arguments(SATELLITE))
    q, qd = columns(table, "q", robot.n), columns(table, "dq", robot.n)
    assert np.max(np.abs(qd[:, 7:])) == 0.0 and np.all(q[:, 7:] == q[0, 7:])
    assert np.max(np.abs(qd[:, :7])) > 0.3
    assert max(summary["waypoint_miss_inertial_m"]) <= TRACK_ATOL
    assert summary["max_base_rotation_rad"] > 0.01  # the jacobian track turns the satellite
