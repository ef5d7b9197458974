"""``view`` of a floating motion: the satellite's body axes move with the base pose, the inertial axes stay.

The scene's commands are recorded on their way to meshcat (no browser): the body axes' animated
quaternion at each row time is compared with the base quaternion given (scipy's Rotation), the
inertial axes with the start pose. In headless Chromium, on a ``torques --base floating``
profile: the triad's transform at an animation time equals the CSV's base quaternion (read
from the CSV with numpy and scipy, not through the viewer's reader), and the toggle hides it.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spacearm_pin import load_robot
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.viewer import scene
from spacearm_pin.viewer.scene import Motion

from .test_viewer import PIXEL_TOL, needs_chromium, write_floating_profile

#: The body axes' node and the toggled one, as meshcat names them.
BODY = "/meshcat/motion/satellite_axes/body"
AXES = ["meshcat", "motion", "satellite_axes"]
#: Agreement of the scene's quaternions (float64 here; float32 in the browser's animation tracks).
QUAT_TOL, BROWSER_QUAT_TOL = 1e-9, 2e-6
#: The test's base motion: a turn about AXIS by ANGLE0 + RATE t [rad], a drift along x [m/s].
AXIS, ANGLE0, RATE, DRIFT = np.array([0.3, 0.4, 0.866]) / np.linalg.norm([0.3, 0.4, 0.866]), 0.2, 0.3, 0.1


@pytest.fixture(scope="module")
def robots():
    return load_robot(), load_floating_robot(with_visuals=True)


@pytest.fixture
def recorded(monkeypatch):
    """The commands the scene sends to meshcat, lowered (dicts), in order."""
    sent: list[dict] = []
    real = scene._visualizer

    def recording(url):
        vis = real(url)
        send = vis.window.send

        def record(command):
            sent.append(command.lower())
            return send(command)

        vis.window.send = record
        return vis

    monkeypatch.setattr(scene, "_visualizer", recording)
    return sent


def _turning_motion() -> tuple[Motion, np.ndarray]:
    t = np.linspace(0.0, 2.0, 21)  # rows every 0.1 s: every third animation frame (30 fps) is a row
    turn = Rotation.from_rotvec(np.outer(ANGLE0 + RATE * t, AXIS))
    pose = np.column_stack([DRIFT * t, np.zeros((len(t), 2)), turn.as_quat()])  # x, y, z, qx, qy, qz, qw
    q = np.column_stack([0.3 * t, -0.1 * t, 0.2 * t])
    return Motion(t, q, np.zeros((0, 3)), np.zeros((0, 3)), None, base_pose=pose), turn.as_quat()


def _same_rotation(a, b, tol) -> bool:
    return min(np.max(np.abs(np.asarray(a) - b)), np.max(np.abs(np.asarray(a) + b))) <= tol


def test_the_body_axes_follow_the_base_and_the_inertial_axes_stay(robots, recorded):
    arm, floating = robots
    motion, quats = _turning_motion()
    scene.static_html(arm, motion, floating=floating)
    # three cylinders each, of the length the module states: 0.75 of the cube edge √(6 I / m)
    satellite = floating.satellite
    edge = np.sqrt(6 * np.trace(np.asarray(satellite.inertia)) / 3 / satellite.mass)
    for triad in ("body", "inertial"):
        objects = [
            c
            for c in recorded
            if c["type"] == "set_object" and c["path"].startswith(f"/meshcat/motion/satellite_axes/{triad}/")
        ]
        assert sorted(c["path"][-1] for c in objects) == ["x", "y", "z"]
        for c in objects:
            assert c["object"]["geometries"][0]["height"] == pytest.approx(0.75 * edge)
    # the inertial axes: where base_link is at the start, not at the identity
    inertial = [
        c for c in recorded if c["type"] == "set_transform" and c["path"] == "/meshcat/motion/satellite_axes/inertial"
    ]
    matrix = np.reshape(inertial[-1]["matrix"], (4, 4)).T
    np.testing.assert_allclose(matrix[:3, :3], Rotation.from_rotvec(ANGLE0 * AXIS).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(matrix[:3, 3], 0.0, atol=1e-12)
    # the body axes in the animation: at each row's frame, the row's pose
    animation = next(c for c in recorded if c["type"] == "set_animation")
    clip = next(a["clip"] for a in animation["animations"] if a["path"] == BODY)
    tracks = {track["name"]: track["keys"] for track in clip["tracks"]}
    assert len(tracks[".quaternion"]) == 61
    for row in range(len(motion.t)):
        key = tracks[".quaternion"][3 * row]
        assert key["time"] == 3 * row
        assert _same_rotation(key["value"], quats[row], QUAT_TOL), (row, key["value"], quats[row])
        np.testing.assert_allclose(tracks[".position"][3 * row]["value"], [DRIFT * motion.t[row], 0, 0], atol=1e-12)
    # the rotation is visible: the body axes turn by RATE * 2 s = 0.6 rad away from the inertial ones
    end = Rotation.from_quat(tracks[".quaternion"][-1]["value"])
    assert np.linalg.norm((Rotation.from_rotvec(ANGLE0 * AXIS).inv() * end).as_rotvec()) == pytest.approx(0.6)


def test_a_fixed_base_motion_has_no_satellite_axes(robots, recorded):
    arm, _ = robots
    motion, _ = _turning_motion()
    fixed = Motion(motion.t, motion.q, motion.waypoints, motion.planner_points, None)
    html = scene.static_html(arm, fixed)
    assert recorded and not any("satellite_axes" in c.get("path", "") for c in recorded)
    assert not any(
        a["path"].find("satellite_axes") >= 0 for c in recorded if c["type"] == "set_animation" for a in c["animations"]
    )
    assert json.loads(re.search(r'"satellite_axes_path":(null|\[[^\]]*\])', html).group(1)) is None
    assert scene.page_data(arm, fixed)["satellite_axes_path"] is None


def test_a_floating_motion_with_a_contact_colours_both_bodies(robots, recorded):
    """The contact's red copies are built from the floating model's visuals too (the satellite is its root)."""
    from spacearm_pin.viewer.contact_marks import CONTACT_GROUP

    arm, floating = robots
    motion, _ = _turning_motion()
    contact = {"t_s": 1.0, "links": ["base_link", "link2"], "depth_m": 0.01}
    from dataclasses import replace

    scene.static_html(arm, replace(motion, contact=contact), floating=floating)
    copies = {
        c["path"].rsplit("/", 1)[-1] for c in recorded if c["type"] == "set_object" and CONTACT_GROUP in c["path"]
    }
    assert copies == {"contact_base_link_0", "contact_base_link_1", "contact_link2_0", "contact_link2_1"}


@pytest.fixture(scope="module")
def floating_profile(tmp_path_factory):
    """A ``torques --base floating`` profile of the arm: the satellite turns by degrees."""
    folder = tmp_path_factory.mktemp("satellite")
    profile = write_floating_profile(folder)
    html = folder / "view.html"
    proc = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", "view", str(profile), "--html", str(html)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    return profile, html


@needs_chromium
def test_the_browser_shows_the_csv_attitude_and_the_toggle_hides_it(floating_profile, tmp_path):
    from .test_viewer_page import Browser

    profile, html = floating_profile
    table = np.genfromtxt(profile, delimiter=",", names=True)
    quats = np.column_stack([table[name] for name in ("base_qx", "base_qy", "base_qz", "base_qw")])
    assert np.degrees(np.max(Rotation.from_quat(quats).magnitude())) > 1.0  # the satellite does turn
    page = Browser(html.as_uri(), tmp_path / "profile")
    try:
        page.wait_for("window.spacearmPage && window.spacearmPage.ready && viewer.animator")
        page.wait_for("viewer.animator.actions.length > 0")
        page.js("viewer.animator.pause()")
        node = f"viewer.scene_tree.find({json.dumps([*AXES, 'body'])}).object"
        assert page.js(f"viewer.scene_tree.find({json.dumps(AXES)}).object.visible") is True
        for row in (0, 30, 60):  # t = 0, 3, 6 s: rows of the profile and animation frames
            t = float(table["t"][row])
            page.js(f"spacearmPage.seekMotion({t})")
            page.frames()
            shown = page.js(f"{node}.quaternion.toArray()")  # three.js: x, y, z, w
            assert _same_rotation(shown, quats[row], BROWSER_QUAT_TOL), (t, shown, quats[row])
            position = page.js(f"{node}.position.toArray()")
            expected = [table[name][row] for name in ("base_x", "base_y", "base_z")]
            np.testing.assert_allclose(position, expected, atol=1e-5)
        assert page.js("document.getElementById('spacearm-satellite-axes').textContent") == "hide satellite axes"
        before = page.screenshot()
        page.js("document.getElementById('spacearm-satellite-axes').click()")
        page.frames()
        assert page.js(f"viewer.scene_tree.find({json.dumps(AXES)}).object.visible") is False
        assert page.js("document.getElementById('spacearm-satellite-axes').textContent") == "show satellite axes"
        after = page.screenshot()
        assert np.sum(np.max(np.abs(before - after), axis=2) > PIXEL_TOL) > 20  # the axes left the picture
    finally:
        page.close()


def test_posing_by_hand_puts_the_body_axes_at_the_start_pose(robots):
    """The live sliders pose the satellite at its start pose: its axes go there too."""
    from spacearm_pin.viewer.posing import Poser
    from spacearm_pin.viewer.satellite_axes import BODY_AXES_PATH

    class Recorder:  # stands for the visualizer: the last transform sent to each path
        def __init__(self, log, path=""):
            self.log, self.path = log, path

        def __getitem__(self, key):
            return Recorder(self.log, key)

        def set_transform(self, matrix):
            self.log[self.path] = np.asarray(matrix)

    arm, floating = robots
    motion, quats = _turning_motion()
    log: dict[str, np.ndarray] = {}
    Poser(arm, motion, floating=floating)(Recorder(log), np.array([0.1, 0.2, 0.3]))
    np.testing.assert_allclose(log[BODY_AXES_PATH][:3, :3], Rotation.from_quat(quats[0]).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(log[BODY_AXES_PATH][:3, 3], 0.0, atol=1e-12)
    assert "spacearm/visuals/base_link_0" in log  # the satellite itself was placed by the same call
