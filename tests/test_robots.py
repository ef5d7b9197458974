"""example-robot-data robots are found by name and load with their meshes."""

from __future__ import annotations

from pathlib import Path

import pytest

from spacearm_pin import RobotNotFoundError, find_robot_urdf, load_example_robot, robot_names


@pytest.mark.parametrize("name", ["ur5", "panda", "double_pendulum_continuous"])
def test_find_and_load_with_meshes(name):
    path = find_robot_urdf(name)
    assert path.is_file() and path.suffix == ".urdf"
    robot = load_example_robot(name)
    assert robot.model.nv >= 2
    meshes = [g.meshPath for g in robot.visual_model.geometryObjects if g.meshPath]
    assert meshes and all(Path(m).is_file() for m in meshes)


def test_ur5_has_six_joints():
    assert load_example_robot("ur5", with_visuals=False).model.nv == 6


def test_wrong_name_lists_the_available_ones():
    with pytest.raises(RobotNotFoundError) as info:
        find_robot_urdf("ur55")
    message = str(info.value)
    assert "'ur55'" in message and "ur5" in message and "panda" in message
    assert set(info.value.available) == set(robot_names())


def test_names_are_unique_and_resolve():
    names = robot_names()
    assert len(names) == len(set(names)) and len(names) > 20
    assert "anymal_b_simple/anymal" in names and "anymal" not in names
