"""``view`` of a motion with a contact: the two bodies turn red from its time on, the plots mark it."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from spacearm_pin import load_robot
from spacearm_pin.model.collision import load_collision_model
from spacearm_pin.motion.contacts import check_motion
from spacearm_pin.viewer.contact_marks import CONTACT_RGBA
from spacearm_pin.viewer.scene import Motion, static_html

from .test_viewer import needs_chromium, screenshot

#: Largest per-channel distance [0, 1] of a pixel from the contact red to count as red.
RED_TOL = 0.25


@pytest.fixture(scope="module")
def dipping():
    """Link 2 down into the satellite and back (θ2 from 0.2 to -0.8 rad and back in 8 s)."""
    robot = load_robot()
    t = np.linspace(0.0, 8.0, 801)
    q = np.zeros((len(t), 3))
    q[:, 1] = 0.2 - 0.5 * (1 - np.cos(np.pi * t / 4))
    motion = Motion(t, q, np.zeros((0, 3)), np.zeros((0, 3)), None)
    first = check_motion(load_collision_model(robot.path, robot.model), t, q).first
    assert first is not None and (first.link_a, first.link_b) == ("base_link", "link2")
    return robot, replace(motion, contact=first.to_dict())


def _red_pixels(image: np.ndarray) -> int:
    """Pixels near the contact colour, in the 3-D scene's half (the left)."""
    scene = image[:, : image.shape[1] // 2]
    return int(np.sum(np.max(np.abs(scene / max(scene.max(), 1e-9) - CONTACT_RGBA[:3]), axis=2) < RED_TOL))


def test_the_page_marks_the_contact_time(dipping):
    robot, motion = dipping
    html = static_html(robot, motion)
    data = json.loads(re.search(r'"contact":(\{[^}]*\})', html).group(1))
    assert data["t"] == pytest.approx(motion.contact["t_s"]) and data["label"] == "contact base_link - link2"


@pytest.mark.slow  # two Chromium screenshots: about 20 s on a busy 2-core machine
@needs_chromium
def test_the_bodies_turn_red_from_the_contact_on(dipping, tmp_path):
    robot, motion = dipping
    t_contact = motion.contact["t_s"]
    counts = {}
    for name, time in (("before", 0.5 * t_contact), ("after", 4.0)):
        path = tmp_path / f"{name}.html"
        path.write_text(static_html(robot, motion, pose_time=time))
        counts[name] = _red_pixels(screenshot(path.as_uri(), tmp_path / f"{name}.png", tmp_path / name))
    # after: the satellite and link 2 are red (a large share of the scene); before: only the small tool sphere
    assert counts["after"] > 20 * max(counts["before"], 1) and counts["after"] > 10_000, counts
