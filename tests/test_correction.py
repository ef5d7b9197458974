"""The correction in the robot's symbols: planted slips are named exactly, a correct model gets none.

The planted models are Pinocchio's RNEA (the reference) plus a slip written here by hand from the
parameters typed in below (not read through the code under test).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.model.robot import load_robot
from spacearm_pin.symbolic.derive import derive
from spacearm_pin.verify.correction import corrections

#: The arm with parameters that do not coincide (the paper's m2 = m3 and l2 = 2 l2c make several
#: readings of one number equal): typed in here, the URDF written from them.
M2, M3, L2, L3, L2C, L3C = 112.5, 80.0, 1.35, 1.35, 0.6, 0.7
I2XX, I2YY, I2ZZ = 0.7, 0.5, 0.6


def _variant(path):
    text = load_robot(with_visuals=False).path.read_text()
    link2, link3 = text.index('<link name="link2">'), text.index('<link name="link3">')
    head, two, three = text[:link2], text[link2:link3], text[link3:]
    two = two.replace('<origin xyz="0.675 0 0" rpy="0 0 0"/>', f'<origin xyz="{L2C} 0 0" rpy="0 0 0"/>', 1)
    two = two.replace('ixx="0.6889" ixy="0" ixz="0" iyy="0.6869" iyz="0" izz="0.6869"',
                      f'ixx="{I2XX}" ixy="0" ixz="0" iyy="{I2YY}" iyz="0" izz="{I2ZZ}"')  # fmt: skip
    three = three.replace('<origin xyz="0.675 0 0" rpy="0 0 0"/>', f'<origin xyz="{L3C} 0 0" rpy="0 0 0"/>', 1)
    three = three.replace('<mass value="112.5"/>', f'<mass value="{M3}"/>', 1)
    path.write_text(head + two + three)
    return path


class Planted:
    """Pinocchio's torques plus ``slip(q, qd, qdd) -> (N, n)`` added."""

    def __init__(self, robot, slip):
        self.model, self.slip = robot.model, slip
        self.data = robot.model.createData()

    def inverse_dynamics(self, q, qd, qdd):
        ref = np.array([pin.rnea(self.model, self.data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
        return ref + self.slip(q, qd, qdd)


@pytest.fixture(scope="module")
def variant(tmp_path_factory):
    robot = load_robot(_variant(tmp_path_factory.mktemp("arm") / "arm.urdf"), with_visuals=False)
    return robot, derive(robot)


def _by_term(found, joint):
    (jc,) = [c for c in found if c.joint == joint]
    return {t.term: t for t in jc.terms}


def test_planted_slips_on_the_arm_are_named(variant):
    robot, dyn = variant
    k = M3 * L2 * L3C

    def slip(q, qd, qdd):
        out = np.zeros_like(q)
        out[:, 1] += (I2XX - I2YY) * qdd[:, 1]  # I2xx where I2yy belongs
        out[:, 1] += -2 * k * np.sin(q[:, 2]) * qd[:, 1] * qd[:, 2]  # factor 2 on the Coriolis term
        out[:, 2] += -2 * k * np.sin(q[:, 2]) * qd[:, 1] ** 2  # sign of the centrifugal term
        out[:, 2] += k * (np.sin(q[:, 2]) - np.cos(q[:, 2])) * qdd[:, 1]  # sin for cos
        return out

    found = corrections(Planted(robot, slip), dyn, [2, 3])
    two, three = _by_term(found, 2), _by_term(found, 3)
    assert set(two) == {"θ̈2", "θ̇2·θ̇3·sin(θ3)"}, two
    assert two["θ̈2"].kind == "wrong" and two["θ̈2"].reading == "I2xx for I2yy"
    assert two["θ̇2·θ̇3·sin(θ3)"].kind == "factor" and two["θ̇2·θ̇3·sin(θ3)"].factor == "2"
    assert two["θ̇2·θ̇3·sin(θ3)"].model == "-4·l2·l3c·m3"
    assert set(three) == {"θ̇2^2·sin(θ3)", "θ̈2·sin(θ3)"}, three
    assert three["θ̇2^2·sin(θ3)"].kind == "factor" and three["θ̇2^2·sin(θ3)"].factor == "-1"
    swap = three["θ̈2·sin(θ3)"]
    assert swap.kind == "sin for cos" and swap.correct_term == "θ̈2·cos(θ3)" and swap.model == "l2·l3c·m3"


def test_missing_term_and_l3_for_l3c(variant):
    robot, dyn = variant
    k = M3 * L2 * L3C

    def slip(q, qd, qdd):
        out = np.zeros_like(q)
        out[:, 1] += k * np.sin(q[:, 2]) * qd[:, 2] ** 2  # the qd3^2 term dropped
        out[:, 2] += M3 * L2 * (L3 - L3C) * np.cos(q[:, 2]) * qdd[:, 1]  # l3 for l3c
        return out

    found = corrections(Planted(robot, slip), dyn, [2, 3])
    two, three = _by_term(found, 2), _by_term(found, 3)
    assert set(two) == {"θ̇3^2·sin(θ3)"} and two["θ̇3^2·sin(θ3)"].kind == "missing"
    assert two["θ̇3^2·sin(θ3)"].correct == "-l2·l3c·m3"
    assert "missing:  − l2·l3c·m3·θ̇3^2·sin(θ3)" in two["θ̇3^2·sin(θ3)"].text()
    assert set(three) == {"θ̈2·cos(θ3)"} and three["θ̈2·cos(θ3)"].model == "l2·l3·m3"
    assert three["θ̈2·cos(θ3)"].reading == "l3 for l3c"


def test_a_correct_model_has_no_correction(variant):
    robot, dyn = variant
    found = corrections(Planted(robot, lambda q, qd, qdd: np.zeros_like(q)), dyn, [1, 2, 3])
    assert all(c.terms == [] for c in found) and all(c.fit_r2 > 1 - 1e-12 for c in found)


def test_symbolic_model_is_compared_exactly(variant):
    _, dyn = variant
    s = dyn.symbols
    import sympy as sp

    wrong = list(dyn.tau)
    wrong[1] = wrong[1] + 2 * s["m3"] * s["l2"] * s["l3c"] * sp.sin(dyn.q[2]) * dyn.qd[2] ** 2

    class Symbolic:
        sympy_tau = tuple(wrong)

    (jc,) = corrections(Symbolic(), dyn, [2])
    assert jc.exact and [(t.kind, t.term, t.factor) for t in jc.terms] == [("factor", "θ̇3^2·sin(θ3)", "-1")]


def test_paper_eq_7_correction():
    from spacearm_pin.verify.builtin import builtin_model
    from spacearm_pin.verify.harness import verify_dynamics

    robot = load_robot(with_visuals=False)
    report = verify_dynamics(builtin_model("paper", robot), robot, samples=200, structure=False)
    (jc,) = [c for c in report.corrections if c.joint == 2]
    terms = {t.term: t for t in jc.terms}
    coupling = terms["θ̇2·θ̇3·sin(θ3)"]
    assert coupling.kind == "factor" and coupling.factor == "1/2" and coupling.correct == "-2·l2·l3c·m3"
    assert terms["θ̇3^2·sin(θ3)"].kind == "missing" and terms["θ̇3^2·sin(θ3)"].correct == "-l2·l3c·m3"
    for quartic in ("θ̇2·θ̇3^3·sin(θ3)", "θ̇2^2·θ̇3^2·sin(θ3)"):
        assert terms[quartic].kind == "not rigid-body" and terms[quartic].model == "-l2·l3c·m3"
    assert any("θ̇1^2" in t for t in terms)  # the centrifugal qd1^2 terms
    from spacearm_pin.verify.report import report_to_dict, report_to_markdown, report_to_text

    assert "not a rigid-body term" in report_to_text(report)
    entry = report_to_dict(report)["per_joint"][1]["correction"]
    assert {"kind": "factor", "factor": "1/2"}.items() <= next(
        t for t in entry["terms"] if t["term"] == coupling.term
    ).items()
    assert r"\tau_{2} = " in report_to_markdown(report) and "$$" in report_to_markdown(report)


BRANCHED_SLIP_JOINT = 2  # the elbow


def test_branched_tree_factor_two(write_urdf):
    from .test_derive_pinocchio import BRANCHED

    robot = load_robot(write_urdf(BRANCHED), with_visuals=False)
    dyn = derive(robot)
    data = robot.model.createData()

    def slip(configs, qd, qdd):
        out = np.zeros_like(qd)
        for i, config in enumerate(configs):
            mass = pin.crba(robot.model, data, config)
            out[i, 1] = mass[1, 1] * qdd[i, 1]  # the elbow's own inertia doubled (configs: the turret as cos, sin)
        return out

    class PlantedContinuous(Planted):
        def inverse_dynamics(self, q, qd, qdd):
            configs = np.column_stack([np.cos(q[:, 0]), np.sin(q[:, 0]), q[:, 1], q[:, 2]])
            return super().inverse_dynamics(configs, qd, qdd)

    found = corrections(PlantedContinuous(robot, lambda c, v, a: slip(c, v, a)), dyn, [BRANCHED_SLIP_JOINT])
    terms = found[0].terms
    assert terms and all(t.kind == "factor" and t.factor == "2" and t.term == "qdd2" for t in terms), terms


@pytest.mark.slow
def test_ur5_with_numbers_factor_two_and_sign():
    from spacearm_pin.model.robots import find_robot_urdf

    robot = load_robot(find_robot_urdf("ur5"), with_visuals=False)
    dyn = derive(robot, numbers=True)
    data = robot.model.createData()

    def slip(q, qd, qdd):
        out = np.zeros_like(q)
        for i, config in enumerate(q):
            mass = pin.crba(robot.model, data, config)
            out[i, 2] = mass[2, 2] * qdd[i, 2]  # the elbow's own inertia doubled
            out[i, 4] = -2 * mass[4, 4] * qdd[i, 4]  # wrist 2's with the wrong sign
        return out

    found = {c.joint: c for c in corrections(Planted(robot, slip), dyn, [3, 5])}
    assert found[3].terms and all(
        t.kind == "factor" and t.factor == "2" and t.term.startswith("qdd3") for t in found[3].terms
    )
    assert found[5].terms and all(
        t.kind == "factor" and t.factor == "-1" and t.term.startswith("qdd5") for t in found[5].terms
    )
