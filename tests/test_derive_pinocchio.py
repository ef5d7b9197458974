"""``derive`` equals Pinocchio's RNEA numerically on seeded states, robot by robot.

The equations are evaluated here with SymPy's own ``lambdify`` at the URDF's values (not with the
code ``derive`` generates) and compared with ``pinocchio.rnea`` on states drawn in the test.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from spacearm_pin.model.robot import load_robot
from spacearm_pin.model.robots import find_robot_urdf
from spacearm_pin.symbolic.derive import MAX_DERIVE_DOF, MAX_DERIVE_SECONDS, DeriveLimitError, DeriveSizeError, derive

SEED = 7
STATES = 30
RTOL = 1e-9

#: A branched tree: a turret (z) carrying an elbow (y, off-axis) and, on a second branch, a
#: prismatic slide (x); a mass fixed to the elbow's link, an inertial frame rotated by rpy.
BRANCHED = """<?xml version="1.0"?>
<robot name="branched">
  <link name="base"/>
  <joint name="turret" type="continuous">
    <parent link="base"/><child link="body"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="body">
    <inertial><origin xyz="0.02 0.01 0.1" rpy="0 0 0"/><mass value="5"/>
      <inertia ixx="0.3" ixy="0.01" ixz="0" iyy="0.2" iyz="0.02" izz="0.1"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="body"/><child link="arm"/>
    <origin xyz="0.3 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.2 0 0.01" rpy="0.3 0 0.2"/><mass value="2"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.09"/></inertial>
  </link>
  <joint name="hand_mount" type="fixed">
    <parent link="arm"/><child link="hand"/><origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="body"/><child link="carriage"/>
    <origin xyz="0 0.15 0.05" rpy="0 0 1.5707963267948966"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="100" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0 0.03 0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial>
  </link>
</robot>
"""


def _compare(robot, dyn, gravity=(0.0, 0.0, 0.0)):
    values = dyn.numeric()
    n = dyn.n
    function = sp.lambdify([*dyn.q, *dyn.qd, *dyn.qdd], list(values.tau), modules="numpy")
    rng = np.random.default_rng(SEED)
    model = robot.model.copy()
    model.gravity = pin.Motion(np.concatenate([np.asarray(gravity, float), np.zeros(3)]))
    data = model.createData()
    for _ in range(STATES):
        q, qd, qdd = rng.uniform(-1.5, 1.5, size=(3, n))
        config = np.concatenate(
            [[np.cos(q[i]), np.sin(q[i])] if model.joints[i + 1].nq == 2 else [q[i]] for i in range(n)]
        )
        ref = pin.rnea(model, data, config, qd, qdd)
        mine = np.array(function(*q, *qd, *qdd), dtype=float)
        assert np.allclose(mine, ref, rtol=0, atol=RTOL * max(1.0, np.abs(ref).max())), (q, qd, qdd, SEED)


def test_double_pendulum_symbolic_with_gravity():
    robot = load_robot(find_robot_urdf("double_pendulum"), with_visuals=False)
    dyn = derive(robot, gravity=(0.0, 0.0, -9.81))
    assert all(name.startswith(("m_", "c_", "I_", "p_")) for name in dyn.symbols)
    _compare(robot, dyn, (0.0, 0.0, -9.81))


def test_branched_tree_with_prismatic_and_fixed_mass(write_urdf):
    robot = load_robot(write_urdf(BRANCHED), with_visuals=False)
    dyn = derive(robot, gravity=(0.3, -0.2, -9.81))
    assert dyn.joint_names == ("turret", "elbow", "slide")
    assert "m_hand" in dyn.symbols and "p_hand_mount_x" in dyn.symbols
    _compare(robot, dyn, (0.3, -0.2, -9.81))
    # the slide's position enters polynomially, not through a sine
    assert dyn.M[0, 0].has(dyn.q[2]) and not dyn.M[0, 0].has(sp.sin(dyn.q[2]))


def test_arm_in_its_parameters_and_joint_sums():
    robot = load_robot(with_visuals=False)
    dyn = derive(robot)
    _compare(robot, dyn)
    q2, q3 = dyn.q[1], dyn.q[2]
    assert any(f.args[0] == q2 + q3 for f in dyn.M[0, 0].atoms(sp.cos))  # cos(theta2 + theta3) arises


@pytest.mark.slow
def test_ur5_with_numbers():
    robot = load_robot(find_robot_urdf("ur5"), with_visuals=False)
    dyn = derive(robot, numbers=True)
    assert dyn.symbols == {}
    _compare(robot, dyn)


def test_refused_beyond_the_limit():
    robot = load_robot(find_robot_urdf("xarm7"), with_visuals=False)
    assert robot.model.nv > MAX_DERIVE_DOF
    with pytest.raises(DeriveLimitError) as info:
        derive(robot)
    assert "7 moving joints" in str(info.value) and "estimated" in str(info.value)


def test_refused_beyond_the_estimated_time_with_the_estimate_of_numbers():
    """kinova in symbols: 6 joints along 6 directions, over 240 s when measured; sized and refused up front."""
    robot = load_robot(find_robot_urdf("kinova"), with_visuals=False)
    start = time.perf_counter()
    with pytest.raises(DeriveSizeError) as info:
        derive(robot)
    assert time.perf_counter() - start < 30.0  # the sizing, not the derivation
    error = info.value
    assert error.estimate_s > MAX_DERIVE_SECONDS
    assert error.numbers_s is not None and error.numbers_s < MAX_DERIVE_SECONDS
    assert "estimated" in str(error) and "use --numbers" in str(error) and "\n" not in str(error)


#: Robots of example-robot-data within the limit (20 when written: ur3/5/10 and their variants, the
#: pendulums, kinova, so100, so101, bolt, hextilt, iris, finger_edu, ...).
EVERY_ROBOT_CHECKED = 20


@pytest.mark.slow
def test_every_robot_of_example_robot_data_within_the_limit_equals_pinocchio():
    """Every robot: derived (--numbers, gravity) and equal to RNEA; every other robot for a reason asserted here.

    2 min 40 s (151 s of CPU) on the loaded 2-core machine when written, so101 the slowest (70 s; README,
    "Equations in closed form"); a failure prints every robot's time and outcome.
    """
    from spacearm_pin.exceptions import UrdfError
    from spacearm_pin.model.robots import robot_names, robot_urdfs

    seen: dict[object, str] = {}
    for name in robot_names():
        seen.setdefault(robot_urdfs()[name], name)
    checked, report, failed = [], [], []
    for name in sorted(seen.values()):
        try:
            robot = load_robot(find_robot_urdf(name), with_visuals=False)
        except UrdfError as error:  # e.g. quadrotor_base, no joint: the loader's refusal, test_verify_sweep's concern
            report.append(f"{name}: not loaded ({error})")
            continue
        nv = robot.model.nv
        if nv == 0:
            report.append(f"{name}: 0 moving joints, nothing to derive")
            continue
        if nv > MAX_DERIVE_DOF:  # refused up front, before any work
            with pytest.raises(DeriveLimitError):
                derive(robot, numbers=True)
            report.append(f"{name}: {nv} moving joints, refused")
            continue
        start = time.perf_counter()
        try:
            dyn = derive(robot, gravity=(0.0, 0.0, -9.81), numbers=True)
            _compare(robot, dyn, (0.0, 0.0, -9.81))
        except Exception as error:  # reported, with every robot's time, below
            failed.append(name)
            report.append(f"{name}: {nv} joints, FAILED after {time.perf_counter() - start:.1f} s: {error!r}"[:400])
            continue
        checked.append(name)
        report.append(f"{name}: {nv} joints, equal to Pinocchio in {time.perf_counter() - start:.1f} s")
    print("\n".join(report))
    assert not failed, "\n".join(report)
    assert len(checked) >= EVERY_ROBOT_CHECKED, "\n".join(report)
