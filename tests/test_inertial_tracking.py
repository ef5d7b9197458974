"""--track inertial: the tool reaches its waypoints in the inertial frame with the satellite free."""

from __future__ import annotations

import json

import numpy as np

from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.motion.floating_motion import simulate_floating

from .cases import PAPER

#: The tracked tool's miss [m] at the waypoints (inertial frame), and the open-loop replay's.
TRACK_ATOL, REPLAY_ATOL = 1e-6, 2e-3
WAYPOINTS = "t,x,y,z\n0,2.5,0.0,0.3\n4,2.0,0.8,0.6\n8,2.2,-0.3,0.9\n"


def _profile(tmp_path, capsys, *options):
    waypoints, out = tmp_path / "w.csv", tmp_path / "p.csv"
    waypoints.write_text(WAYPOINTS)
    code = main(
        ["torques", str(waypoints), "--base", "floating", "--rate", "200", "--out", str(out), "--json", *options]
    )
    assert code == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out), np.loadtxt(out, delimiter=",", skiprows=1)


def test_tracking_in_the_inertial_frame_captures_where_the_fixed_base_plan_misses(tmp_path, capsys):
    fixed, _ = _profile(tmp_path, capsys)
    tracked, table = _profile(tmp_path, capsys, "--track", "inertial")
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


def test_the_tracked_torques_replayed_open_loop_reach_the_waypoints(tmp_path, capsys):
    """Independent of the planning: Pinocchio's free-flyer ABA driven by the profile's torques."""
    _, table = _profile(tmp_path, capsys, "--track", "inertial")
    t, tau = table[:, 0], table[:, 10:13]

    def torque(time: float) -> np.ndarray:
        return np.array([np.interp(time, t, tau[:, j]) for j in range(3)])

    q0 = table[0, 1:4]
    motion = simulate_floating(load_floating_robot(with_visuals=False), torque, q0=q0, duration=8.0, dt=4.0)
    points = np.loadtxt(WAYPOINTS.splitlines()[1:], delimiter=",")[:, 1:]
    np.testing.assert_allclose(motion.p_frame, points, atol=REPLAY_ATOL)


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
