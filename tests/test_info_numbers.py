"""``spacearm info`` prints every URDF number as written: parsed back, each equals yourdfpy's float exactly.

yourdfpy (the reference here) keeps origins as 4x4 matrices: the printed xyz must be their
translation and the printed rpy must compose (with yourdfpy's own ``compose_matrix``) to the
very same matrix, bit for bit.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
import yourdfpy
from yourdfpy.urdf import tra

from spacearm_pin.cli import main
from spacearm_pin.model.robots import find_robot_urdf
from spacearm_pin.model.urdf_file import default_urdf_path

TUPLE = re.compile(r"\(([^)]*)\)")


def _floats(text: str) -> list[float]:
    return [float(w) for w in text.replace(",", " ").split()]


def _sections(out: str) -> dict[str, dict[str, str]]:
    """The three tables of the text, each row by its first cell."""
    tables: dict[str, dict[str, str]] = {}
    current = None
    for line in out.splitlines():
        if line.startswith(("joint  ", "link  ")) and ("type" in line or "parent -> child" in line or "mass" in line):
            current = "limits" if "type" in line else "origins" if "parent" in line else "links"
            tables[current] = {}
        elif current and line.strip():
            tables[current][line.split()[0]] = line
        else:
            current = None
    return tables


def _compose(xyz, rpy):
    return tra.compose_matrix(translate=np.array(xyz), angles=np.array(rpy))


@pytest.mark.parametrize("robot", [None, "ur5", "panda"])
def test_printed_numbers_read_back_exactly(capsys, robot):
    argv = ["info"] + ([] if robot is None else ["--robot", robot])
    assert main(argv) == 0
    tables = _sections(capsys.readouterr().out)
    path = default_urdf_path() if robot is None else find_robot_urdf(robot)
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False)
    compared = 0
    for joint in urdf.robot.joints:
        origin = np.eye(4) if joint.origin is None else joint.origin
        row = tables["origins"][joint.name]
        assert f" {joint.parent} -> {joint.child} " in row
        xyz, rpy = (_floats(t) for t in TUPLE.findall(row))
        assert xyz == list(origin[:3, 3])
        assert np.array_equal(_compose(xyz, rpy), origin), joint.name
        limits = tables["limits"][joint.name]
        if joint.type in ("revolute", "prismatic"):
            axis = _floats(TUPLE.findall(limits)[0])
            assert np.array_equal(axis, joint.axis)
            lower, upper, effort, velocity = _floats(limits.rsplit(")", 1)[1])
            assert [lower, upper, effort, velocity] == [
                joint.limit.lower,
                joint.limit.upper,
                joint.limit.effort,
                joint.limit.velocity,
            ]
            compared += 4
        compared += 6
    for link in urdf.robot.links:
        row = tables["links"][link.name]
        if link.inertial is None:
            continue
        mass = float(row.split()[1])
        com, rpy = (_floats(t) for t in TUPLE.findall(row)[:2])
        inertia = _floats(row.rsplit(")", 1)[1])
        origin = np.eye(4) if link.inertial.origin is None else link.inertial.origin
        assert mass == link.inertial.mass and com == list(origin[:3, 3]), link.name
        assert np.array_equal(_compose(com, rpy), origin), link.name
        i = link.inertial.inertia
        assert inertia == [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]], link.name
        compared += 13
    assert compared > 40


def test_the_arm_prints_its_inertias_unrounded(capsys):
    main(["info"])
    out = capsys.readouterr().out
    assert "1666.6666666666667 1666.6666666666667 1666.6666666666667" in out  # the satellite cube, 2500 kg, 2 m
    assert "link2 -> link3" in out and "(1.35, 0.0, 0.0)" in out
