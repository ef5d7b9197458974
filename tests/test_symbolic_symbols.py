"""The canonical symbols: the arm's paper names and values, another robot's generic names.

The reference values are read here with yourdfpy directly (not through the toolkit's reader).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
import yourdfpy

from spacearm_pin.model.robot import load_robot
from spacearm_pin.model.robots import find_robot_urdf
from spacearm_pin.symbolic.symbols import (
    canonical_joint_name,
    joint_symbols,
    parameter_symbols,
    parameter_table,
    robot_parameters,
    satellite_parameters,
)

ARM_NAMES = ["m1", "m2", "m3", "l1", "l2", "l3", "l1c", "l2c", "l3c"] + [
    f"I{i}{k}" for i in (1, 2, 3) for k in ("xx", "yy", "zz")
]


def _yourdfpy(path):
    return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False).robot


def test_arm_names_and_values_against_yourdfpy():
    robot = load_robot(with_visuals=False)
    params = robot_parameters(robot)
    assert list(params) == ARM_NAMES
    urdf = _yourdfpy(robot.path)
    links = {link.name: link for link in urdf.links}
    joints = {joint.name: joint for joint in urdf.joints}
    for i in (1, 2, 3):
        inertial = links[f"link{i}"].inertial
        assert params[f"m{i}"] == inertial.mass
        assert params[f"l{i}c"] == inertial.origin[0, 3]
        for k, axis in enumerate(("xx", "yy", "zz")):
            assert params[f"I{i}{axis}"] == inertial.inertia[k, k]
    assert params["l1"] == joints["joint2"].origin[0, 3] == 0.3
    assert params["l2"] == joints["joint3"].origin[0, 3] == 1.35
    assert params["l3"] == joints["tool_joint"].origin[0, 3] == 1.35
    symbols = parameter_symbols(robot)
    assert list(symbols) == ARM_NAMES
    assert all(s.is_positive for s in symbols.values())


def test_arm_extra_entries_take_generic_names(tmp_path):
    text = load_robot(with_visuals=False).path.read_text()
    joint1 = '<origin xyz="0 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>'
    text = text.replace(joint1, joint1.replace('xyz="0 0 0"', 'xyz="0 0 0.25"'))
    text = text.replace('ixx="0.6889" ixy="0"', 'ixx="0.6889" ixy="0.01"', 1)
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    params = robot_parameters(path)
    assert params["p_joint1_z"] == 0.25
    assert params["I_link2_xy"] == 0.01
    assert list(params)[: len(ARM_NAMES)] == ARM_NAMES


def test_example_robot_generic_names_against_yourdfpy():
    path = find_robot_urdf("double_pendulum")
    robot = load_robot(path, with_visuals=False)
    params = robot_parameters(robot)
    urdf = _yourdfpy(path)
    moving = {j.child for j in urdf.joints if j.type != "fixed"}
    for link in urdf.links:
        if link.name not in moving or link.inertial is None:
            continue
        assert params[f"m_{link.name}"] == link.inertial.mass
        for k, axis in enumerate("xyz"):
            value = link.inertial.origin[k, 3]
            assert params.get(f"c_{link.name}_{axis}", 0.0) == value
        pairs = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
        for (i, j), key in zip(pairs, ["xx", "xy", "xz", "yy", "yz", "zz"], strict=True):
            assert params.get(f"I_{link.name}_{key}", 0.0) == link.inertial.inertia[i, j]
    for joint in urdf.joints:
        for k, axis in enumerate("xyz"):
            assert params.get(f"p_{joint.name}_{axis}", 0.0) == joint.origin[k, 3]
    assert all(value != 0.0 for value in params.values())
    assert "m_base_link" not in params and not any(name.endswith("_base_link") for name in params)


def test_ur5_names_are_identifiers_and_table_is_consistent():
    robot = load_robot(find_robot_urdf("ur5"), with_visuals=False)
    table = parameter_table(robot)
    assert all(name.isidentifier() for name in table.values)
    assert set(table.values) == set(table.symbols)
    for link, mass in table.mass.items():
        assert float(mass.xreplace(table.substitutions())) == pytest.approx(
            {link.name: link.inertial.mass for link in _yourdfpy(robot.path).links if link.inertial}[link]
        )


def test_joint_symbols_and_aliases():
    q, qd, qdd = joint_symbols(3)
    assert [s.name for s in q + qd + qdd] == ["q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3"]
    assert all(s.is_real for s in q)
    cases = {
        "theta_2": "q2", "theta{2}": "q2", "θ2": "q2", "q_2": "q2", "q2": "q2",
        "dtheta_2": "qd2", "theta_dot_2": "qd2", "dθ2": "qd2", "qd_2": "qd2", "dq_2": "qd2", "qdot_2": "qd2",
        "ddtheta_2": "qdd2", "theta_ddot_2": "qdd2", "qdd_2": "qdd2", "ddq_2": "qdd2", "qddot_2": "qdd2",
    }  # fmt: skip
    for spelling, canonical in cases.items():
        assert canonical_joint_name(spelling, 3) == canonical, spelling
    assert canonical_joint_name("theta_4", 3) is None
    assert canonical_joint_name("theta_0", 3) is None
    assert canonical_joint_name("m2", 3) is None


def test_satellite_parameters():
    class Sat:
        mass = 2500.0
        com = np.array([0.0, 0.0, -1.0])
        inertia = np.diag([10.0, 20.0, 30.0])

    values, mass, com, inertia = satellite_parameters(Sat())
    assert values == {"m0": 2500.0, "c0z": -1.0, "I0xx": 10.0, "I0yy": 20.0, "I0zz": 30.0}
    assert com[0] == 0 and com[2].name == "c0z"
    assert inertia[0, 1] == 0 and inertia == inertia.T
    assert isinstance(mass, sp.Symbol)
