"""The page's curves: what each kind of profile gives, limits, waypoint marks, thinning (no browser)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from spacearm_pin import find_robot_urdf, load_robot
from spacearm_pin.viewer.curves import (
    LIMIT_VIEW_FACTOR,
    MAX_CURVE_POINTS,
    base_rotation_deg,
    match_waypoint_times,
    motion_curves,
)
from spacearm_pin.viewer.motion_file import Motion, read_motion_csv
from spacearm_pin.viewer.scene import mark_motion

WAYPOINTS = "x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.5,1.0\n"


def _cli(*argv: str) -> None:
    proc = subprocess.run([sys.executable, "-m", "spacearm_pin", *argv], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


@pytest.fixture(scope="module")
def arm():
    return load_robot(with_visuals=False)


@pytest.fixture(scope="module")
def profiles(tmp_path_factory):
    """The four kinds of CSV the viewer reads: torques and simulate, fixed and floating base."""
    folder = tmp_path_factory.mktemp("profiles")
    (folder / "w.csv").write_text(WAYPOINTS)
    files = {name: folder / f"{name}.csv" for name in ("torques", "torques_floating", "simulate", "simulate_floating")}
    torques = ["torques", str(folder / "w.csv"), "--rate", "20"]
    _cli(*torques, "--out", str(files["torques"]))
    _cli(*torques, "--base", "floating", "--out", str(files["torques_floating"]))
    sim = ["simulate", "--torque", "10,2,0.5", "--duration", "2"]
    _cli(*sim, "--out", str(files["simulate"]))
    _cli(*sim, "--base", "floating", "--out", str(files["simulate_floating"]))
    files["waypoints"] = folder / "w.csv"
    return files


def _titles(curves) -> list[str]:
    return [panel["title"] for panel in curves["panels"]]


JOINTS = ["joint angles", "joint velocities", "torques"]
TOOL = ["tip speed", "power (sum of |joint powers|)"]
ROTATION = ["satellite rotation from its start attitude"]


@pytest.mark.parametrize(
    ("kind", "expected"),
    [
        ("torques", JOINTS + TOOL),
        ("simulate", [*JOINTS, "energy"]),
        ("torques_floating", JOINTS + TOOL + ROTATION),
        ("simulate_floating", [*JOINTS, "energy", *ROTATION]),
    ],
)
def test_each_profile_gives_its_panels_with_units(profiles, arm, kind, expected):
    motion = read_motion_csv(profiles[kind])
    curves = motion_curves(motion, arm)
    assert _titles(curves) == expected
    units = {panel["title"]: panel["unit"] for panel in curves["panels"]}
    assert units["joint angles"] == "rad" and units["joint velocities"] == "rad/s" and units["torques"] == "N m"
    for panel in curves["panels"]:
        assert panel["unit"] and len(panel["t"]) == len(panel["series"][0]["values"]) == len(motion.t)
    if "floating" in kind:
        rotation = curves["panels"][-1]
        assert rotation["unit"] == "deg" and rotation["series"][0]["values"][0] == 0.0
        assert max(rotation["series"][0]["values"]) > 0.01


def test_limits_drawn_and_far_ones_left_out_with_a_note(profiles, arm):
    curves = motion_curves(read_motion_csv(profiles["torques"]), arm)
    panels = {panel["title"]: panel for panel in curves["panels"]}
    angles = panels["joint angles"]  # +-90 deg, within 5x the peak angle
    assert sorted({round(limit["value"], 6) for limit in angles["limits"]}) == [-1.570796, 1.570796]
    assert angles["note"] == ""
    torques = panels["torques"]  # 1350..3000 N m against tens of N m: left out, and said so
    assert torques["limits"] == [] and f"beyond {LIMIT_VIEW_FACTOR:g}x the peak" in torques["note"]
    assert panels["tip speed"]["limits"] == [{"series": 0, "value": 0.3}]  # table 1, the paper's arm


def test_another_robots_limits_come_from_its_urdf():
    ur5 = load_robot(find_robot_urdf("ur5"), with_visuals=False)
    t = np.linspace(0, 1, 50)
    q = np.outer(np.sin(t), [5.0, 1, 1, 1, 1, 1])
    tau = {f"tau{j + 1}": 30 * q[:, j] for j in range(6)}
    motion = Motion(t, q, np.zeros((0, 3)), np.zeros((0, 3)), None, columns=tau)
    curves = motion_curves(motion, ur5)
    assert _titles(curves) == ["joint angles", "torques"]  # no dq columns: no velocity panel
    angle_limits = {(limit["series"], round(limit["value"], 6)) for limit in curves["panels"][0]["limits"]}
    assert (0, round(2 * np.pi, 6)) in angle_limits and (2, round(-np.pi, 6)) in angle_limits
    effort = {(limit["series"], limit["value"]) for limit in curves["panels"][1]["limits"]}
    assert {(0, 150.0), (0, -150.0), (5, 28.0)} <= effort
    assert curves["time"] == {"t0": 0.0, "t1": 1.0, "speedup": 1.0, "fps": 30}


def test_a_motion_built_in_code_has_its_angles_only(arm):
    motion = Motion(np.array([0.0, 1.0]), np.zeros((2, 3)), np.zeros((0, 3)), np.zeros((0, 3)), None)
    curves = motion_curves(motion, arm)
    assert _titles(curves) == ["joint angles"] and curves["marks"] == []


def test_long_motions_are_thinned_keeping_the_peaks(arm):
    rng = np.random.default_rng(13)
    t = np.linspace(0, 600, 100_001)
    q = rng.normal(0, 0.1, (len(t), 3))
    q[54_321, 1] = 1.2345  # a spike the thinning must keep
    curves = motion_curves(Motion(t, q, np.zeros((0, 3)), np.zeros((0, 3)), None), arm)
    panel = curves["panels"][0]
    assert len(panel["t"]) <= MAX_CURVE_POINTS + 2
    assert max(panel["series"][1]["values"]) == 1.2345 and panel["t"][-1] == 600.0
    assert curves["time"]["speedup"] == pytest.approx(600 / (3599 / 30))


def test_base_rotation_angle():
    angle = np.radians(30.0)
    pose = np.zeros((3, 7))
    pose[:, 6] = 1.0
    pose[1, 3:7] = [0, 0, np.sin(angle / 2), np.cos(angle / 2)]
    pose[2, 3:7] = [0, 0, -np.sin(angle / 2), -np.cos(angle / 2)]  # the same attitude, other sign
    np.testing.assert_allclose(base_rotation_deg(pose), [0.0, 30.0, 30.0], atol=1e-6)


def test_waypoint_times_found_on_the_profile(profiles, arm):
    motion = mark_motion(read_motion_csv(profiles["torques"]), arm, waypoints=profiles["waypoints"])
    assert motion.waypoint_times is not None and len(motion.waypoint_times) == 3
    assert motion.waypoint_times[0] == 0.0 and motion.waypoint_times[-1] == motion.t[-1]
    assert 0 < motion.waypoint_times[1] < motion.t[-1]
    assert motion_curves(motion, arm)["marks"] == pytest.approx(list(motion.waypoint_times))
    other = np.array([[2.4, 0.0, 0.3]])  # not on the motion: no marks rather than wrong ones
    assert match_waypoint_times(motion, other, lambda q: motion_kinematics_positions(arm, q)) is None


def motion_kinematics_positions(robot, q):
    from spacearm_pin.motion.profiles import motion_kinematics

    return motion_kinematics(robot).tool_position(q)


def test_waypoint_times_from_the_waypoint_file(tmp_path, profiles, arm):
    timed = tmp_path / "timed.csv"
    timed.write_text("t,x,y,z\n0,2.5,0.0,0.3\n1,2.0,0.8,0.6\n")
    motion = mark_motion(read_motion_csv(profiles["simulate"]), arm, waypoints=timed)
    np.testing.assert_array_equal(motion.waypoint_times, [0.0, 1.0])


def test_late_motions_keep_their_times_apart(arm):
    """Found by review: times rounded to 6 digits of their size put t = 1e6 + 0..10 s on two instants."""
    t = 1e6 + np.linspace(0.0, 10.0, 101)
    motion = Motion(t, np.zeros((101, 3)), np.zeros((0, 3)), np.zeros((0, 3)), None)
    times = np.array(motion_curves(motion, arm)["panels"][0]["t"])
    np.testing.assert_allclose(times - 1e6, t - 1e6, atol=1e-4 * 10.0)
    assert len(np.unique(times)) == 101
