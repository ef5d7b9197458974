"""Collision geometry and the contact sweep, against hand-computed distances.

The arm's collision geometry (urdf/spacearm.urdf): the satellite box 2 m on a side with its top
face 0.5 m below joint 1, the pedestal (radius 0.12 m, from the top face to joint 1), link 2 a
cylinder of radius 0.06 m from joint 2 (0.3, 0, 0) along the link, link 3 radius 0.05 m, the
tool a sphere of 0.07 m. Every expected number below is worked out by hand from those.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from spacearm_pin.exceptions import CollisionPairsError
from spacearm_pin.model.collision import load_collision_model
from spacearm_pin.model.robot import load_robot
from spacearm_pin.motion.contacts import RESOLUTION_M, check_motion

#: coal's GJK/EPA distance tolerance on primitives [m].
DISTANCE_TOL = 1e-6


@pytest.fixture(scope="module")
def arm():
    robot = load_robot(None, with_visuals=False)
    return load_collision_model(robot.path, robot.model)


def _distance(cm, q, geometries):
    d = cm.distances(np.array(q, dtype=float))
    return float(d[cm.pair_geometries.index(geometries)])


def _critical_theta2() -> float:
    """θ2 < 0 at which link 2's surface reaches the box's top edge (x = 1, z = -0.5) at θ1 = θ3 = 0.

    The distance from the edge to link 2's axis, through (0.3, 0) along (cos α, -sin α), is
    0.5 cos α - 0.7 sin α; the link touches when that equals its radius 0.06.
    """
    r, phi = math.hypot(0.5, 0.7), math.atan2(0.7, 0.5)
    return -(math.acos(0.06 / r) - phi)


def test_pairs_and_exclusions_of_the_arm(arm):
    assert sorted(set(arm.pair_links)) == [
        ("base_link", "link2"), ("base_link", "link3"), ("base_link", "tool"), ("link1", "link3"), ("link1", "tool"),
    ]  # fmt: skip
    reasons = {tuple(e.to_dict()["links"]): e.reason for e in arm.excluded}
    assert reasons == {
        ("base_link", "link1"): "adjacent in the tree", ("link1", "link2"): "adjacent in the tree",
        ("link2", "link3"): "adjacent in the tree", ("link2", "tool"): "adjacent in the tree",
    }  # fmt: skip


def test_known_gaps_at_the_zero_pose(arm):
    zero = [0.0, 0.0, 0.0]
    assert _distance(arm, zero, ("satellite_box", "link2")) == pytest.approx(0.5 - 0.06, abs=DISTANCE_TOL)
    assert _distance(arm, zero, ("pedestal", "link2")) == pytest.approx(0.3 - 0.12, abs=DISTANCE_TOL)
    # link 3's end cap at x = 1.65 (radius 0.05) against the box's edge (1, y, -0.5)
    assert _distance(arm, zero, ("satellite_box", "link3")) == pytest.approx(math.hypot(0.65, 0.45), abs=DISTANCE_TOL)
    # the tool sphere at (3, 0, 0): the edge (1, y, -0.5) is sqrt(2^2 + 0.5^2) away
    assert _distance(arm, zero, ("satellite_box", "tool")) == pytest.approx(math.hypot(2.0, 0.5) - 0.07, abs=1e-6)


def test_link_through_the_box_just_touching_and_just_clear(arm):
    # link 2 straight down at x = 0.3: its way out is through the +x face, 1 - 0.3 + 0.06 = 0.76 m
    down = _distance(arm, [0.0, -math.pi / 2, 0.0], ("satellite_box", "link2"))
    assert down == pytest.approx(-0.76, abs=1e-4)
    critical = _critical_theta2()
    assert _distance(arm, [0.0, critical, 0.0], ("satellite_box", "link2")) == pytest.approx(0.0, abs=DISTANCE_TOL)
    for offset, sign in ((1e-3, 1), (-1e-3, -1)):  # 1 mrad above: clear; below: inside
        d = _distance(arm, [0.0, critical + offset, 0.0], ("satellite_box", "link2"))
        assert np.sign(d) == sign
        expected = 0.5 * math.cos(-(critical + offset)) - 0.7 * math.sin(-(critical + offset)) - 0.06
        assert d == pytest.approx(expected, abs=1e-6)


def test_first_contact_of_a_dense_motion_is_where_the_hand_says(arm):
    t = np.linspace(0.0, 10.0, 10001)
    q = np.zeros((len(t), 3))
    q[:, 1] = -0.8 * np.sin(np.pi * t / 10)
    report = check_motion(arm, t, q)
    first = report.first
    assert first is not None and (first.link_a, first.link_b) == ("base_link", "link2")
    t_touch = 10 / np.pi * math.asin(-_critical_theta2() / 0.8)
    # reported no later than the touch, and no earlier than the bodies take to close RESOLUTION_M
    closing = 0.7 / math.cos(0.55) * 0.8 * np.pi / 10 * math.cos(np.pi * t_touch / 10)  # m/s at the edge
    assert t_touch - 2 * RESOLUTION_M / closing - 1e-3 <= first.t_s <= t_touch + 1e-9
    # deepest sampled penetration at θ2 = -0.8: the edge is that far inside the cylinder's axis side
    assert first.depth_m > 0.1
    free = check_motion(arm, t, -q)  # the same motion upwards touches nothing
    assert free.contact_free and free.evaluations < 200


def test_a_sweep_between_two_rows_is_caught():
    """Two thin rods (2 mm across): a row on each side of the crossing, free at both rows."""
    from spacearm_pin.model.robot import load_robot as load

    urdf = textwrap.dedent("""\
        <robot name="rods">
          <link name="base"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
            </inertial>
            <collision><origin xyz="0 1 0"/><geometry><cylinder radius="0.001" length="1"/></geometry></collision>
          </link>
          <joint name="a" type="revolute"><parent link="base"/><child link="mid"/><axis xyz="0 0 1"/>
            <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <link name="mid"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
            </inertial></link>
          <joint name="b" type="revolute"><parent link="mid"/><child link="rod"/><axis xyz="0 0 1"/>
            <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <link name="rod"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
            </inertial>
            <collision><origin xyz="1 0 0" rpy="0 1.5707963267948966 0"/>
              <geometry><cylinder radius="0.001" length="1"/></geometry></collision>
          </link>
        </robot>""")
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "rods.urdf"
        path.write_text(urdf)
        robot = load(path, with_visuals=False)
        cm = load_collision_model(path, robot.model)
    assert cm.pair_links == [("base", "rod")]
    # the rod (0.5 to 1.5 m along its arm) crosses the fixed one at (0, 1) when a + b = pi / 2
    rows = np.array([[1.2, 0.0], [1.7, 0.1]])
    assert np.all(cm.distances(rows[0]) > 0.2) and np.all(cm.distances(rows[1]) > 0.2)
    report = check_motion(cm, np.array([0.0, 1.0]), rows)
    assert report.first is not None
    # the crossing: 1.2 + 0.6 s = pi / 2; touching 2 mm before, at 1 m: 0.002 rad at 0.6 rad/s
    crossing = (math.pi / 2 - 1.2) / 0.6
    assert crossing - 0.002 / 0.6 - 1e-3 <= report.first.t_s <= crossing + 1e-9
    assert np.min(cm.distances(report.first.q_rad)) < RESOLUTION_M


def test_pairs_file_disables_and_enables(arm, tmp_path):
    robot = load_robot(None, with_visuals=False)
    srdf = tmp_path / "arm.srdf"
    srdf.write_text(
        '<robot name="spacearm"><disable_collisions link1="base_link" link2="link2" reason="test"/>'
        '<enable_collisions link1="link2" link2="tool"/></robot>'
    )
    cm = load_collision_model(robot.path, robot.model, pairs_file=srdf)
    assert ("base_link", "link2") not in cm.pair_links and ("link2", "tool") in cm.pair_links
    assert any(e.reason.startswith("disabled in") for e in cm.excluded)
    srdf.write_text('<robot><disable_collisions link1="base_link" link2="nowhere"/></robot>')
    with pytest.raises(CollisionPairsError, match="nowhere"):
        load_collision_model(robot.path, robot.model, pairs_file=srdf)
    srdf.write_text("<robot>")
    with pytest.raises(CollisionPairsError, match="XML"):
        load_collision_model(robot.path, robot.model, pairs_file=srdf)


def test_a_robot_of_example_robot_data():
    """The UR5: its meshes as convex hulls; the elbow folded onto the shoulder is caught."""
    from spacearm_pin.model.robots import load_example_robot

    robot = load_example_robot("ur5", with_visuals=False)
    cm = load_collision_model(robot.path, robot.model)
    assert cm is not None and cm.pair_count > 5
    assert check_motion(cm, np.array([0.0, 1.0]), np.zeros((2, 6))).contact_free
    folded = np.zeros((2, 6))
    folded[1, 2] = 3.1  # the forearm turned back onto the upper arm
    report = check_motion(cm, np.array([0.0, 1.0]), folded)
    assert report.first is not None
    assert np.min(cm.distances(report.first.q_rad)) < RESOLUTION_M
