"""``spacearm derive --base floating``: the reduced H*(q), c*(q, qd) against independent references.

References: the project's numeric reduced dynamics (Pinocchio's free-flyer CRBA and RNEA at zero
momentum), Pinocchio's fixed-base CRBA (the limit of an infinitely heavy satellite), and a planar
2R arm on a free satellite whose H* is written out here by hand (the Schur complement of its
5x5 planar mass matrix, built with SymPy from the bodies' positions), and its c* from the
Christoffel symbols of that H* by central differences.
"""

from __future__ import annotations

import runpy
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from spacearm_pin.cli import main
from spacearm_pin.exceptions import SpacearmError
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_inverse import ReducedInverseDynamics, reduced_inverse_dynamics
from spacearm_pin.model.robot import load_robot
from spacearm_pin.symbolic.codegen import render
from spacearm_pin.symbolic.derive import derive, lambdified

#: Seed of the states of these tests (not derive's own check states).
SEED = 7
#: A satellite unlike the URDF's, light and off-centre, so that the base's motion matters.
SATELLITE = {"base_mass": 300.0, "base_com": (0.1, 0.2, -0.5), "base_inertia": (150.0, 180.0, 210.0)}


def _states(n, count=30, seed=SEED):
    return np.random.default_rng(seed).uniform(-2.5, 2.5, size=(3, count, n))


def _inertia_of(function, q):
    """H*(q) (N, n, n) from a torque function: tau at qd = 0, qdd = e_j is column j."""
    n = q.shape[1]
    zero = np.zeros_like(q)
    return np.stack([function(q, zero, np.tile(np.eye(n)[j], (len(q), 1))) for j in range(n)], axis=2)


@pytest.fixture(scope="module")
def floating_arm():
    robot = load_floating_robot(with_visuals=False, **SATELLITE)
    dyn = derive(robot, base="floating")
    return robot, dyn, lambdified(dyn)


def test_arm_matches_the_reduced_dynamics(floating_arm):
    robot, dyn, function = floating_arm
    assert dyn.base == "floating" and {"m0", "c0x", "c0y", "c0z", "I0xx", "I0yy", "I0zz"} <= set(dyn.symbols)
    q, qd, qdd = _states(3)
    mine = function(q, qd, qdd)
    ref = reduced_inverse_dynamics(robot, q, qd, qdd)
    assert np.max(np.abs(mine - ref)) <= 1e-10 * np.max(np.abs(ref))
    inertia = ReducedInverseDynamics(robot).generalized_inertias(q)
    assert np.max(np.abs(_inertia_of(function, q) - inertia)) <= 1e-10 * np.max(np.abs(inertia))
    # the base matters: the fixed-base torques are far from these
    fixed = load_robot(with_visuals=False)
    data = fixed.model.createData()
    rnea = np.array([pin.rnea(fixed.model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
    assert np.max(np.abs(rnea - ref)) > 0.05 * np.max(np.abs(ref))


def test_symbolic_in_the_satellite_mass_tends_to_the_fixed_base(floating_arm):
    _, dyn, function = floating_arm
    heavy = 1e12
    scale = heavy / dyn.values["m0"]
    values = {
        name: value * scale if name in ("m0", "I0xx", "I0yy", "I0zz") else value for name, value in dyn.values.items()
    }
    q = _states(3)[0]
    h_heavy = _inertia_of(lambdified(replace(dyn, values=values)), q)
    fixed = load_robot(with_visuals=False)
    data = fixed.model.createData()
    crba = []
    for x in q:
        m = pin.crba(fixed.model, data, x)
        crba.append(np.triu(m) + np.triu(m, 1).T)
    crba = np.array(crba)
    assert np.max(np.abs(h_heavy - crba)) <= 1e-8 * np.max(np.abs(crba))
    # and at the satellite's own mass it is not the fixed-base M
    assert np.max(np.abs(_inertia_of(function, q) - crba)) > 0.05 * np.max(np.abs(crba))


_PLANAR = """<?xml version="1.0"?>
<robot name="planar2r">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="a"/><origin xyz="{b} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/>
  </joint>
  <link name="a">
    <inertial><origin xyz="{a1c} 0 0"/><mass value="{m1}"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="{i1}"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="a"/><child link="b"/><origin xyz="{a1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/>
  </joint>
  <link name="b">
    <inertial><origin xyz="{a2c} 0 0"/><mass value="{m2}"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="{i2}"/></inertial>
  </link>
</robot>
"""


def _hand_planar_inertia(p, q_values):
    """H* of the planar 2R arm on a free planar satellite, by hand: base (x0, y0, phi0) and q1, q2.

    T = 1/2 sum m |r_dot|^2 + I w^2 over the satellite (CoM c0 in its frame, w = phi0_dot), link 1
    (w = phi0_dot + q1_dot) and link 2 (w = phi0_dot + q1_dot + q2_dot); H* is the Schur complement
    of the 3x3 base block of its mass matrix (zero momentum).
    """
    x0, y0, f0, q1, q2 = sp.symbols("x0 y0 f0 q1 q2")
    coords = [x0, y0, f0, q1, q2]
    rates = sp.symbols("vx vy w0 w1 w2")

    def point(angle, x, y):  # base position + rotation by angle of (x, y)
        return sp.Matrix([x * sp.cos(angle) - y * sp.sin(angle), x * sp.sin(angle) + y * sp.cos(angle)])

    origin = sp.Matrix([x0, y0])
    joint1 = origin + point(f0, p["b"], 0)
    r0 = origin + point(f0, p["c0x"], p["c0y"])
    r1 = joint1 + point(f0 + q1, p["a1c"], 0)
    joint2 = joint1 + point(f0 + q1, p["a1"], 0)
    r2 = joint2 + point(f0 + q1 + q2, p["a2c"], 0)
    bodies = [(p["m0"], p["i0"], r0, rates[2]), (p["m1"], p["i1"], r1, rates[2] + rates[3]),
              (p["m2"], p["i2"], r2, rates[2] + rates[3] + rates[4])]  # fmt: skip
    energy = 0
    for m, inertia, r, w in bodies:
        v = r.jacobian(coords) * sp.Matrix(rates)
        energy += sp.Rational(1, 2) * (m * v.dot(v) + inertia * w**2)
    full = sp.hessian(energy, rates)
    f = sp.lambdify([f0, q1, q2], full)
    out = []
    for a, b in q_values:
        h = np.array(f(0.3, a, b), dtype=float)  # any base attitude: H* does not depend on it
        out.append(h[3:, 3:] - h[3:, :3] @ np.linalg.solve(h[:3, :3], h[:3, 3:]))
    return np.array(out)


def test_planar_arm_on_a_satellite_against_a_hand_derivation(tmp_path):
    p = {"b": 0.4, "a1": 1.1, "a1c": 0.45, "a2c": 0.6, "m1": 7.0, "m2": 4.0, "i1": 0.8, "i2": 0.35,
         "m0": 40.0, "i0": 9.0, "c0x": -0.3, "c0y": 0.25}  # fmt: skip
    urdf = tmp_path / "planar2r.urdf"
    urdf.write_text(_PLANAR.format(**p))
    robot = load_floating_robot(
        urdf,
        with_visuals=False,
        base_mass=p["m0"],
        base_inertia=(5.0, 6.0, p["i0"]),
        base_com=(p["c0x"], p["c0y"], 0.0),
    )
    function = lambdified(derive(robot, base="floating"))
    q = _states(2)[0]
    hand = _hand_planar_inertia(p, q)
    mine = _inertia_of(function, q)
    assert np.max(np.abs(mine - hand)) <= 1e-10 * np.max(np.abs(hand))
    assert np.max(np.abs(np.diff(hand[:, 0, 0]))) > 1e-3  # H* depends on q (not a trivial case)
    # c* from the hand H* (Christoffel symbols, central differences) against derive's tau(q, qd, 0)
    step = 1e-5
    qd = _states(2, seed=SEED + 1)[1]
    slopes = [(_hand_planar_inertia(p, q + step * e) - _hand_planar_inertia(p, q - step * e)) / (2 * step)
              for e in np.eye(2)]  # fmt: skip
    dh = np.stack(slopes, axis=3)  # dh[s, i, j, k] = dH*_ij / dq_k
    c_hand = np.einsum("sijk,sj,sk->si", dh, qd, qd) - 0.5 * np.einsum("sjki,sj,sk->si", dh, qd, qd)
    c_mine = function(q, qd, np.zeros_like(q))
    assert np.max(np.abs(c_mine - c_hand)) <= 1e-7 * np.max(np.abs(c_hand))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_generated_python_passes_verify_floating(floating_arm, capsys, tmp_path):
    _, dyn, _ = floating_arm
    out = tmp_path / "floating_tau.py"
    out.write_text(render(dyn, "python"))
    assert runpy.run_path(str(out))["tau"].batched is True
    options = ["--base-mass", "300", "--base-com", "0.1,0.2,-0.5", "--base-inertia", "150,180,210"]
    common = ["verify", "--base", "floating", "--model", str(out), "--samples", "200", "--no-structure"]
    code, stdout, _ = run(capsys, *common, *options)
    assert code == 0 and stdout.startswith("PASS")
    # the file holds this satellite's numbers: on the URDF's own satellite it fails
    code, stdout, _ = run(capsys, *common)
    assert code == 1 and stdout.startswith("FAIL")


def test_formats_carry_the_intermediates(floating_arm, tmp_path):
    _, dyn, function = floating_arm
    text = render(dyn, "text")
    assert "base floating" in text and "where" in text and "Kxx = " in text and "m0" in text
    tex = render(dyn, "latex")
    assert tex.count(r"\begin{align}") == 1 and r"I^{C}_{xx}" in tex and r"\partial_{q_{2}}" in tex
    source = tmp_path / "floating_sympy.py"
    source.write_text(render(dyn, "sympy"))
    namespace = runpy.run_path(str(source))
    tau, definitions = namespace["tau"], namespace["DEFINITIONS"]
    defined = {symbol for symbol, _ in definitions}
    allowed = {*(f"{k}{i}" for k in ("q", "qd", "qdd") for i in (1, 2, 3)), *dyn.values}
    used = set()
    for k, (_, expr) in enumerate(definitions):  # each from the parameters, q and the ones above it
        assert expr.free_symbols - {s for s, _ in definitions[:k]} <= {
            s for s in expr.free_symbols if s.name in allowed
        }
        used |= {s.name for s in expr.free_symbols}
    assert {"m0", "c0z", "I0zz"} <= used
    assert {s.name for s in tau.free_symbols - defined} <= allowed
    # the rebuilt expressions, evaluated intermediate by intermediate, give the derived torques
    rng = np.random.default_rng(SEED)
    q, qd, qdd = rng.uniform(-2, 2, size=(3, 1, 3))
    point = {sp.Symbol(name, positive=True): value for name, value in dyn.values.items()}
    point.update({sp.Symbol(name, real=True): value for name, value in dyn.values.items()})
    for k, name in enumerate(("q", "qd", "qdd")):
        point.update({sp.Symbol(f"{name}{i + 1}", real=True): float((q, qd, qdd)[k][0, i]) for i in range(3)})
    for symbol, expr in definitions:
        point[symbol] = float(expr.xreplace(point))
    got = np.array([float(t.xreplace(point)) for t in tau])
    assert np.allclose(got, function(q, qd, qdd)[0], rtol=1e-10, atol=1e-9)


def test_one_joint_and_a_fixed_robot(floating_arm, tmp_path):
    _, dyn, function = floating_arm
    source = tmp_path / "joint2.py"
    source.write_text(render(dyn, "python", joint=2))
    q, qd, qdd = _states(3, count=5)
    only = runpy.run_path(str(source))["tau"](q, qd, qdd)
    assert only.shape == (5, 1) and np.allclose(only[:, 0], function(q, qd, qdd)[:, 1], rtol=1e-12, atol=1e-9)
    with pytest.raises(SpacearmError, match="needs the robot on its satellite"):
        derive(load_robot(with_visuals=False), base="floating")


def test_cli_refuses_more_than_three_joints(capsys):
    code, out, err = run(capsys, "derive", "--base", "floating", "--robot", "ur5")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("spacearm: error: derive --base floating: 6 moving joints")
    assert "at most 3" in err
