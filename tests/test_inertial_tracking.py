"""--track inertial: the tool reaches its waypoints in the inertial frame with the satellite free."""

from __future__ import annotations

import contextlib
import io
import itertools
import json

import numpy as np
import pytest

from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot

from .cases import PAPER

#: The tracked tool's miss [m] at the waypoints (inertial frame), and the open-loop replay's.
TRACK_ATOL, REPLAY_ATOL = 1e-6, 1e-4
WAYPOINTS = "t,x,y,z\n0,2.5,0.0,0.3\n4,2.0,0.8,0.6\n8,2.2,-0.3,0.9\n"


def _profile(tmp_path, capsys, *options):
    waypoints, out = tmp_path / "w.csv", tmp_path / "p.csv"
    waypoints.write_text(WAYPOINTS)
    code = main(
        ["torques", str(waypoints), "--base", "floating", "--rate", "200", "--out", str(out), "--json", *options]
    )
    assert code == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out), np.loadtxt(out, delimiter=",", skiprows=1)


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    """The rows of the README's example tracked in the inertial frame (200 Hz)."""
    folder = tmp_path_factory.mktemp("tracked")
    waypoints, out = folder / "w.csv", folder / "p.csv"
    waypoints.write_text(WAYPOINTS)
    with contextlib.redirect_stdout(io.StringIO()) as text:
        argv = ["torques", str(waypoints), "--base", "floating", "--rate", "200", "--track", "inertial", "--json"]
        assert main([*argv, "--out", str(out)]) == 0
    return json.loads(text.getvalue()), np.loadtxt(out, delimiter=",", skiprows=1)


def test_tracking_in_the_inertial_frame_captures_where_the_fixed_base_plan_misses(tmp_path, capsys, tracked):
    fixed, _ = _profile(tmp_path, capsys)
    tracked, table = tracked
    assert tracked["tip_speed_frame"] == "inertial" and tracked["timing_speed_frame"] is None  # timed by t
    assert fixed["max_waypoint_miss_inertial_m"] > PAPER.capture_tolerance
    assert tracked["max_waypoint_miss_inertial_m"] < TRACK_ATOL
    assert tracked["max_momentum"] < 1e-9 and tracked["max_base_rotation_rad"] > 1e-3
    # between the waypoints the tool is on the straight lines of the inertial frame
    points = np.loadtxt(WAYPOINTS.splitlines()[1:], delimiter=",")
    t, xyz = table[:, 0], table[:, 13:16]
    for k in range(2):
        inside = (t > points[k, 0]) & (t < points[k + 1, 0])
        a, b = points[k, 1:], points[k + 1, 1:]
        off = np.cross(xyz[inside] - a, b - a) / np.linalg.norm(b - a)
        assert np.max(np.linalg.norm(off, axis=1)) < TRACK_ATOL


def _replay(t: np.ndarray, tau: np.ndarray, q0: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """The tool's inertial positions at ``knots`` [s] of the arm driven open loop by the torques ``tau`` (N, 3).

    Written here, independent of the toolkit's simulation: scipy's ``solve_ivp`` on Pinocchio's
    free-flyer ABA, state ``[q_full, v_full]`` (base twist in base_link axes, the quaternion's rate
    by hand), from rest at the identity base pose. The torques are interpolated by a cubic spline
    in each segment between waypoints (their derivative jumps at a waypoint, where the line is at rest).
    """
    import pinocchio as pin
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    robot = load_floating_robot(with_visuals=False)
    model, data = robot.model, robot.data
    splines = []
    for a, b in itertools.pairwise(knots):
        inside = (t >= a - 1e-12) & (t <= b + 1e-12)
        splines.append(CubicSpline(t[inside], tau[inside]))

    def torque(time: float) -> np.ndarray:
        k = min(int(np.searchsorted(knots, time, side="right")) - 1, len(splines) - 1)
        return splines[max(k, 0)](time)

    def rhs(time, y):
        q_full, v_full = y[: model.nq].copy(), y[model.nq :]
        quat = q_full[3:7] / np.linalg.norm(q_full[3:7])
        q_full[3:7] = quat
        x, yq, z, w = quat
        rotation = pin.Quaternion(w, x, yq, z).toRotationMatrix()
        wx, wy, wz = v_full[3:6]  # d quat / dt = quat * (omega, 0) / 2, omega in base_link axes
        quat_rate = 0.5 * np.array([w * wx + yq * wz - z * wy, w * wy + z * wx - x * wz,
                                    w * wz + x * wy - yq * wx, -x * wx - yq * wy - z * wz])  # fmt: skip
        accel = pin.aba(model, data, q_full, v_full, np.concatenate([np.zeros(6), torque(time)]))
        return np.concatenate([rotation @ v_full[:3], quat_rate, v_full[6:], accel])

    q_start = np.concatenate([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], q0])
    y0 = np.concatenate([q_start, np.zeros(model.nv)])
    sol = solve_ivp(rhs, (knots[0], knots[-1]), y0, t_eval=knots, rtol=1e-11, atol=1e-12, method="DOP853")
    assert sol.success, sol.message
    out = []
    for y in sol.y.T:
        q_full = y[: model.nq].copy()
        q_full[3:7] /= np.linalg.norm(q_full[3:7])
        pin.framesForwardKinematics(model, data, q_full)
        out.append(data.oMf[model.getFrameId("tool")].translation.copy())
    return np.array(out)


def test_the_tracked_torques_replayed_open_loop_reach_the_waypoints(tracked):
    """Independent of the planning: Pinocchio's free-flyer ABA driven by the profile's torques, 0.1 mm.

    (With the joint accelerations from finite differences of the rate law, the torques were off by
    up to 2e-3 N m.)"""
    points = np.loadtxt(WAYPOINTS.splitlines()[1:], delimiter=",")
    table = tracked[1]
    reached = _replay(table[:, 0], table[:, 10:13], table[0, 1:4], points[:, 0])
    np.testing.assert_allclose(reached, points[:, 1:], atol=REPLAY_ATOL)


def test_the_tracked_rates_and_accelerations_are_the_derivatives_of_the_written_positions(tracked):
    """q, dq, ddq of the CSV by finite differences of its own rows (200 Hz), and ddq against central
    differences of the rate law at a fine step; at the rest ends ddq is zero to rounding."""
    from spacearm_pin.motion.inertial_tracking import InertialTracking
    from spacearm_pin.motion.line_path import LinePath

    table = tracked[1]
    t, q, qd, qdd = table[:, 0], table[:, 1:4], table[:, 4:7], table[:, 7:10]
    knots = np.loadtxt(WAYPOINTS.splitlines()[1:], delimiter=",")[:, 0]
    # rows with two neighbours 5 ms apart on both sides, away from a waypoint (where the jerk jumps); five-point
    # differences (error h^4/30 times the fifth derivative: 1e-11 here), so that a 1e-6 error shows
    h = 5e-3
    step = np.diff(t)
    even = np.abs(step - h) < 1e-9
    i = 2 + np.flatnonzero(even[:-3] & even[1:-2] & even[2:-1] & even[3:])
    i = i[np.min(np.abs(t[i, None] - knots[None, :]), axis=1) > 2.5 * h]
    assert len(i) > 1000

    def rate(x):  # d/dt of the rows x at i
        return (8 * (x[i + 1] - x[i - 1]) - (x[i + 2] - x[i - 2])) / (12 * h)

    np.testing.assert_allclose(rate(q), qd[i], atol=1e-7)
    np.testing.assert_allclose(rate(qd), qdd[i], atol=1e-6)  # the dense output is the flow to ~2e-7 rad/s^2
    second = (-q[i + 2] + 16 * q[i + 1] - 30 * q[i] + 16 * q[i - 1] - q[i - 2]) / (12 * h * h)
    # (the written q carry the integration's ~1e-11 rad, times 64 / (12 h^2) here: a coarser check)
    np.testing.assert_allclose(second, qdd[i], atol=3e-5)
    # the closed form against the rate law's own central differences (h = 1e-4 s: error of order h^2), on the
    # first waypoint's line to a nearby point (a short integration)
    robot = load_floating_robot(with_visuals=False)
    points = np.array([[2.5, 0.0, 0.3], [2.3, 0.3, 0.45]])
    tracking = InertialTracking(robot, LinePath(np.array([0.0, 1.5]), points, None), q[0])
    h = 1e-4
    for time in (0.11, 0.37, 0.8, 1.2, 1.43):
        y = tracking.solution.sol(time)
        rate, accel = tracking.rates_and_accelerations(time, y)
        np.testing.assert_allclose(rate, tracking.rates(time, y)[0], rtol=1e-12, atol=1e-15)
        before, after = (tracking.rates(s, tracking.solution.sol(s))[0] for s in (time - h, time + h))
        np.testing.assert_allclose(accel, (after - before) / (2 * h), atol=1e-6)
        assert np.max(np.abs(accel)) > 1e-3  # a real acceleration, not zero everywhere
    # at rest at the start and the end: zero to rounding (one-sided differences of the rates gave 3e-6 rad/s^2)
    assert np.max(np.abs(qdd[0])) < 1e-10 and np.max(np.abs(qdd[-1])) < 1e-7
    assert np.max(np.abs(qd[0])) < 1e-12 and np.max(np.abs(qd[-1])) < 1e-8


#: ur5 pose waypoints (times given: the tool's roll, pitch, yaw [rad] as in a URDF's rpy).
UR5_POSES = (
    "t,x,y,z,roll,pitch,yaw\n0,0.4,0.1,0.4,3.1,0.1,0.2\n3,0.3,-0.3,0.5,3.0,0.2,0.5\n6,0.35,0.2,0.35,2.9,-0.1,0.3\n"
)
#: Orientation miss [rad] of the tracked pose.
TURN_ATOL = 1e-6


def test_a_six_joint_robot_tracks_poses_in_the_inertial_frame(tmp_path, capsys):
    """ur5 on a 30 kg satellite: the tool's inertial pose at the waypoints, rebuilt independently (yourdfpy FK
    of the CSV's joints, the CSV's base quaternion by scipy), is the waypoint's; untracked, it is not."""
    import yourdfpy
    from scipy.spatial.transform import Rotation

    from spacearm_pin import find_robot_urdf

    waypoints = tmp_path / "poses.csv"
    waypoints.write_text(UR5_POSES)
    wanted = np.loadtxt(UR5_POSES.splitlines()[1:], delimiter=",")
    urdf = yourdfpy.URDF.load(str(find_robot_urdf("ur5")), load_meshes=False, build_scene_graph=True)
    joints = urdf.actuated_joint_names
    worst = {}
    for track in ("base", "inertial"):
        out = tmp_path / f"{track}.csv"
        argv = ["torques", str(waypoints), "--robot", "ur5", "--base", "floating", "--base-mass", "30",
                "--rate", "50", "--track", track, "--out", str(out), "--json"]  # fmt: skip
        assert main(argv) == 0, capsys.readouterr().err
        summary = json.loads(capsys.readouterr().out)
        table = np.genfromtxt(out, delimiter=",", names=True)
        misses, turns = [], []
        for t, *pose in wanted:
            row = table[np.argmin(np.abs(table["t"] - t))]
            urdf.update_cfg({name: row[f"q{k + 1}"] for k, name in enumerate(joints)})
            tool_in_base = np.array(urdf.get_transform("tool0"), dtype=float)
            base = Rotation.from_quat([row[f"base_q{c}"] for c in "xyzw"])
            p_base = np.array([row[f"base_{c}"] for c in "xyz"])
            p_tool = p_base + base.apply(tool_in_base[:3, 3])
            r_tool = base * Rotation.from_matrix(tool_in_base[:3, :3])
            misses.append(np.linalg.norm(p_tool - np.array(pose[:3])))
            turns.append((Rotation.from_euler("xyz", pose[3:]).inv() * r_tool).magnitude())
        np.testing.assert_allclose(misses, summary["waypoint_miss_inertial_m"], atol=1e-9)
        np.testing.assert_allclose(turns, summary["waypoint_orientation_miss_inertial_rad"], atol=1e-9)
        worst[track] = (max(misses), max(turns))
    assert worst["inertial"][0] < TRACK_ATOL and worst["inertial"][1] < TURN_ATOL, worst
    assert worst["base"][0] > 1e-3 and worst["base"][1] > 1e-4, worst


def test_the_arm_cannot_track_a_pose(tmp_path, capsys):
    waypoints = tmp_path / "p.csv"
    waypoints.write_text("x,y,z,roll,pitch,yaw\n2.5,0,0.3,0,0,0\n2.0,0.8,0.6,0,0,0.3\n")
    assert main(["torques", str(waypoints), "--base", "floating", "--track", "inertial"]) == 2
    err = capsys.readouterr().err
    assert "not also orient it" in err and err.count("\n") == 1


def test_peaks_between_the_rows_are_probed_on_the_inertial_track(tmp_path, capsys):
    """Found by fuzzing: at 5 Hz only the rows were checked and a motion 9x over its effort limit passed
    --strict. The peaks must not depend on the output rate."""
    waypoints = tmp_path / "fast.csv"
    waypoints.write_text("t,x,y,z\n0,2.0,0.5,0.8\n0.2,2.2,-0.3,0.9\n0.4,2.2,0.3,0.5\n")
    peaks = []
    for rate in ("5", "400"):
        argv = ["torques", str(waypoints), "--base", "floating", "--track", "inertial", "--rate", rate, "--strict"]
        assert main([*argv, "--json"]) == 1  # the effort limits are exceeded at either rate
        summary = json.loads(capsys.readouterr().out)
        peaks.append([*summary["peak_torque_Nm"], *summary["peak_joint_speed_rad_s"], summary["peak_tip_speed_m_s"]])
    np.testing.assert_allclose(peaks[0], peaks[1], rtol=0.02)
    assert peaks[0][0] > 3000.0  # joint 1's effort limit, the URDF's


def test_probed_speeds_need_no_base_attitude():
    """The frame's inertial speed taken at the identity base pose equals the one at the integrated pose."""
    from spacearm_pin.motion.floating_motion import FloatingProfile

    robot = load_floating_robot(with_visuals=False)
    rates = np.array([1.0, 1.7, 2.3])

    def motion(tt):
        return 0.5 * np.sin(np.outer(tt, rates)), 0.5 * np.cos(np.outer(tt, rates)) * rates

    t = np.linspace(0.0, 2.0, 41)
    q, qd = motion(t)
    profile = FloatingProfile(robot, motion, None)
    _, _, at_rows = profile.rows(t, q, qd)
    assert profile.max_rotation > 1e-3  # the base has turned: the poses differ from identity
    np.testing.assert_allclose(profile.frame_speeds(q, qd), at_rows, rtol=1e-12, atol=1e-15)
