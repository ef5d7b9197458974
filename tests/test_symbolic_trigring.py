"""The polynomial ring of ``derive`` (:mod:`spacearm_pin.symbolic.trigring`) against SymPy's own expressions.

The references are SymPy's: ``sp.diff`` of the ring's result, ``canonical`` (the product-to-sum
table on expressions) of the same products written as expressions, and the terms rebuilt by
``Add``/``Mul`` with their full flattening.
"""

from __future__ import annotations

import sympy as sp

from spacearm_pin.model.params import read_urdf_params
from spacearm_pin.model.robot import load_robot
from spacearm_pin.symbolic.canonical import canonical
from spacearm_pin.symbolic.kinematics import Chain, tree
from spacearm_pin.symbolic.symbols import joint_symbols, parameter_table
from spacearm_pin.symbolic.trigring import TrigRing, dot
from tests.test_derive_pinocchio import BRANCHED

#: A chain whose origins are rotated by angles that are not multiples of pi/2 (dense rotations).
SKEWED = """<?xml version="1.0"?>
<robot name="skewed">
  <link name="base"/>
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="l1"><inertial><origin xyz="0.1 0.02 0"/><mass value="2"/>
    <inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
  <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0" rpy="1.5708 0.2 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="l2"><inertial><origin xyz="0.1 0 0.01"/><mass value="1"/>
    <inertia ixx="0.05" ixy="0" ixz="0.002" iyy="0.06" iyz="0" izz="0.07"/></inertial></link>
  <joint name="c" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.1 0 0" rpy="0 -0.4 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l3"><inertial><origin xyz="0 0.03 0"/><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
</robot>
"""


def _setup(path, numbers=False):
    robot = load_robot(path, with_visuals=False)
    order = [str(name) for name in robot.joint_names]
    params = read_urdf_params(path)
    table = parameter_table(params)
    q, _, _ = joint_symbols(len(order))
    joints, elements = tree(params, order, table)
    chain = Chain(joints, q)
    values = {table.symbols[k]: v for k, v in table.values.items()} if numbers else None
    return chain, elements, TrigRing(chain, elements, values=values), q


def _expression(ring, poly):
    """A ring element written back as a SymPy expression in sin/cos (the reference's input)."""
    m = len(ring.angles)
    out = sp.Integer(0)
    for monom, coeff in poly.items():
        term = sp.Rational(int(coeff.numerator), int(coeff.denominator)) * sp.I ** monom[2 * m]
        for k, angle in enumerate(ring.angles):
            term *= sp.exp(sp.I * angle) ** monom[k] * sp.exp(-sp.I * angle) ** monom[m + k]
        term *= sp.Mul(*[g**e for g, e in zip(ring.gens[2 * m + 1 :], monom[2 * m + 1 :], strict=True)])
        out += term
    return out


def test_kinetic_products_equal_the_expression_paths_canonical_form(write_urdf):
    for text in (BRANCHED, SKEWED):
        _, elements, ring, q = _setup(write_urdf(text))
        n = len(q)
        for element in elements:
            columns = ring.columns(element, n)
            for i in range(n):
                if columns[i] is None:
                    continue
                poly = ring.reduce(dot(columns[i][0], columns[i][0]))
                mine = ring.canonical(poly)
                # the reference: the same polynomial via exp -> sin/cos, then the expression path's canonical form
                reference = canonical(sp.expand(sp.expand_complex(_expression(ring, poly)).rewrite(sp.cos)))
                difference = canonical(mine - reference)
                assert all(abs(float(c)) < 1e-12 for c in [t.as_coeff_Mul()[0] for t in sp.Add.make_args(difference)])


def test_the_ring_derivative_equals_sympys(write_urdf):
    _, elements, ring, q = _setup(write_urdf(SKEWED))
    element = elements[-1]
    columns = ring.columns(element, len(q))
    poly = ring.reduce(dot(columns[0][0], columns[0][0]))
    expr = ring.canonical(poly)
    for k in range(len(q)):
        difference = canonical(ring.canonical(ring.diff(poly, k)) - sp.diff(expr, q[k]))
        assert all(abs(float(t.as_coeff_Mul()[0])) < 1e-12 for t in sp.Add.make_args(difference)), k


def test_terms_are_built_as_sympy_builds_them(write_urdf):
    for numbers in (False, True):
        _, elements, ring, q = _setup(write_urdf(SKEWED), numbers)
        columns = ring.columns(elements[-1], len(q))
        expr = ring.canonical(ring.reduce(dot(columns[0][0], columns[1][0])))
        rebuilt = sp.Add(*[sp.Mul(*t.args) if t.is_Mul else t for t in sp.Add.make_args(expr)])
        assert expr == rebuilt and len(sp.Add.make_args(expr)) > 5
