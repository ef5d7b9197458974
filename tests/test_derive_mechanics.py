"""``derive`` against an independent derivation with sympy.physics.mechanics (LagrangesMethod).

The references are written here from the robots' geometry (frames, points, rigid bodies), not
from the URDF readers. The difference of the two symbolic equations is evaluated at random values
of **every** symbol (joint variables and parameters, not the URDF's values) with 50-digit
arithmetic and must vanish to 1e-35 relative: ``simplify()`` of the difference takes minutes on
the 3-DOF arm, random high-precision substitution decides the same identity with overwhelming
probability in a second.
"""

from __future__ import annotations

import random

import sympy as sp
import sympy.physics.mechanics as me

from spacearm_pin.model.robot import load_robot
from spacearm_pin.symbolic.derive import derive

PRECISION = 50
POINTS = 4

TWO_LINK = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <joint name="a" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0.1 0 0.4" rpy="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.2" ixy="0.01" ixz="0.03" iyy="0.25" iyz="0.02" izz="0.05"/>
    </inertial>
  </link>
  <joint name="b" type="revolute">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 0.8" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/>
  </joint>
  <link name="lower">
    <inertial>
      <origin xyz="0.05 0 0.3" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0.02" iyy="0.12" iyz="0" izz="0.03"/>
    </inertial>
  </link>
</robot>
"""


_N = me.ReferenceFrame("N")


def _to_plain(expr, qs, q, qd, qdd, t):
    subs = {}
    for i, f in enumerate(qs):
        subs[f.diff(t, 2)] = qdd[i]
    for i, f in enumerate(qs):
        subs[f.diff(t)] = qd[i]
    for i, f in enumerate(qs):
        subs[f] = q[i]
    return expr.subs(subs)


def _assert_same(mine, reference, symbols, seed):
    rng = random.Random(seed)
    for _ in range(POINTS):
        values = {}
        for s in symbols:
            sign = 1 if s.is_positive else rng.choice([-1, 1])
            values[s] = sp.Float(sign * rng.uniform(0.2, 2.0), PRECISION)
        for a, b in zip(mine, reference, strict=True):
            x = sp.N(a.xreplace(values), PRECISION)
            y = sp.N(b.xreplace(values), PRECISION)
            assert abs(x - y) <= sp.Float("1e-35") * (1 + abs(y)), (a, b, seed)


def test_two_link_with_gravity_and_products_of_inertia(write_urdf):
    robot = load_robot(write_urdf(TWO_LINK), with_visuals=False, gravity=(0, 0, -9.81))
    dyn = derive(robot, gravity=(0.0, 0.0, -9.81))
    s = dyn.symbols
    t = me.dynamicsymbols._t
    q1, q2 = me.dynamicsymbols("q1 q2")
    A = _N.orientnew("A", "Axis", [q1, _N.y])
    B = A.orientnew("B", "Axis", [q2, A.y])
    origin = me.Point("O")
    origin.set_vel(_N, 0)
    P = origin.locatenew("P", s["p_b_z"] * A.z)
    G1 = origin.locatenew("G1", s["c_upper_x"] * A.x + s["c_upper_z"] * A.z)
    G2 = P.locatenew("G2", s["c_lower_x"] * B.x + s["c_lower_z"] * B.z)
    P.v2pt_theory(origin, _N, A)
    G1.v2pt_theory(origin, _N, A)
    G2.v2pt_theory(P, _N, B)
    I1 = me.inertia(
        A, s["I_upper_xx"], s["I_upper_yy"], s["I_upper_zz"], s["I_upper_xy"], s["I_upper_yz"], s["I_upper_xz"]
    )
    I2 = me.inertia(B, s["I_lower_xx"], s["I_lower_yy"], s["I_lower_zz"], 0, 0, s["I_lower_xz"])
    b1 = me.RigidBody("b1", G1, A, s["m_upper"], (I1, G1))
    b2 = me.RigidBody("b2", G2, B, s["m_lower"], (I2, G2))
    g = sp.Float(9.81)
    b1.potential_energy = s["m_upper"] * g * G1.pos_from(origin).dot(_N.z)
    b2.potential_energy = s["m_lower"] * g * G2.pos_from(origin).dot(_N.z)
    method = me.LagrangesMethod(me.Lagrangian(_N, b1, b2), [q1, q2])
    eom = method.form_lagranges_equations()
    reference = [_to_plain(e, [q1, q2], dyn.q, dyn.qd, dyn.qdd, t) for e in eom]
    _assert_same(dyn.tau, reference, [*dyn.q, *dyn.qd, *dyn.qdd, *s.values()], seed=1)


def test_the_arm_in_the_papers_symbols():
    dyn = derive(load_robot(with_visuals=False))
    s = dyn.symbols
    t = me.dynamicsymbols._t
    q1, q2, q3 = me.dynamicsymbols("q1 q2 q3")
    A = _N.orientnew("A", "Axis", [q1, _N.z])
    B = A.orientnew("B", "Axis", [q2, -A.y])  # joints 2 and 3 turn about -y: positive angles lift the arm
    C = B.orientnew("C", "Axis", [q3, -B.y])
    origin = me.Point("O")
    origin.set_vel(_N, 0)
    P2 = origin.locatenew("P2", s["l1"] * A.x)
    P3 = P2.locatenew("P3", s["l2"] * B.x)
    G1 = origin.locatenew("G1", s["l1c"] * A.x)
    G2 = P2.locatenew("G2", s["l2c"] * B.x)
    G3 = P3.locatenew("G3", s["l3c"] * C.x)
    G1.v2pt_theory(origin, _N, A)
    P2.v2pt_theory(origin, _N, A)
    G2.v2pt_theory(P2, _N, B)
    P3.v2pt_theory(P2, _N, B)
    G3.v2pt_theory(P3, _N, C)
    bodies = []
    for i, (frame, point) in enumerate([(A, G1), (B, G2), (C, G3)], start=1):
        tensor = me.inertia(frame, s[f"I{i}xx"], s[f"I{i}yy"], s[f"I{i}zz"])
        bodies.append(me.RigidBody(f"b{i}", point, frame, s[f"m{i}"], (tensor, point)))
    method = me.LagrangesMethod(me.Lagrangian(_N, *bodies), [q1, q2, q3])
    eom = method.form_lagranges_equations()
    reference = [_to_plain(e, [q1, q2, q3], dyn.q, dyn.qd, dyn.qdd, t) for e in eom]
    _assert_same(dyn.tau, reference, [*dyn.q, *dyn.qd, *dyn.qdd, *s.values()], seed=2)
    # and the paper's notation: the coupling term of tau2 in qd2*qd3 is -2 m3 l2 l3c sin(theta3)
    assert sp.expand(dyn.velocity[1][(1, 2)] + 2 * s["m3"] * s["l2"] * s["l3c"] * sp.sin(dyn.q[2])) == 0
