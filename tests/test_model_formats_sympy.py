"""``--model file.py:NAME`` with NAME SymPy: the same verdicts as the same model in Python.

The arm's correct equations are derived here, independently of the code under test, by
Lagrange's equations from the kinetic energy T = 1/2 qd' M(q) qd, M(q) typed in by hand (zero
products of inertia, CoMs on the link axes: the hand derivation of
``spacearm_pin/dynamics/closed_form.py``'s docstring). Pinocchio, inside ``verify``, is the
reference that decides pass or fail.
"""

from __future__ import annotations

import json
import textwrap

import pytest
import sympy as sp

from spacearm_pin.cli import main

from .refusals import refused

PARAMS = "m1 m2 m3 l1 l2 l3 l1c l2c l3c I1xx I1yy I1zz I2xx I2yy I2zz I3xx I3yy I3zz"
#: tau2's slip planted in the "slip" models: the paper's fault (a), half the qd2*qd3 term.
SLIP = "l2*l3c*m3*sin(q3)*qd2*qd3"


def correct_arm_tau() -> list[sp.Expr]:
    """tau1..3 of the arm by Lagrange's equations (symbols q1.., qd1.., qdd1.. and PARAMS)."""
    q = sp.symbols("q1:4", real=True)
    qd = sp.symbols("qd1:4", real=True)
    qdd = sp.symbols("qdd1:4", real=True)
    m1, m2, m3, l1, l2, _l3, l1c, l2c, l3c, *inertia = sp.symbols(PARAMS, positive=True)
    _, _, i1zz, i2xx, i2yy, i2zz, i3xx, i3yy, i3zz = inertia
    c2, s2, c3 = sp.cos(q[1]), sp.sin(q[1]), sp.cos(q[2])
    c23, s23 = sp.cos(q[1] + q[2]), sp.sin(q[1] + q[2])
    r2, r3 = l1 + l2c * c2, l1 + l2 * c2 + l3c * c23
    m11 = i1zz + m1 * l1c**2 + m2 * r2**2 + m3 * r3**2 + i2xx * s2**2 + i2zz * c2**2 + i3xx * s23**2 + i3zz * c23**2
    m22 = i2yy + i3yy + m2 * l2c**2 + m3 * (l2**2 + l3c**2 + 2 * l2 * l3c * c3)
    m23 = i3yy + m3 * (l3c**2 + l2 * l3c * c3)
    m33 = i3yy + m3 * l3c**2
    mass = sp.Matrix([[m11, 0, 0], [0, m22, m23], [0, m23, m33]])
    v = sp.Matrix(qd)
    energy = (v.T * mass * v)[0] / 2
    tau = []
    for k in range(3):
        p = sp.diff(energy, qd[k])
        dt = sum(sp.diff(p, q[j]) * qd[j] + sp.diff(p, qd[j]) * qdd[j] for j in range(3))
        tau.append(sp.expand(dt - sp.diff(energy, q[k])))
    return tau


def sympy_source(tau: list[sp.Expr], slip: bool = False) -> str:
    """A user's file: the model as a SymPy Matrix ``TAU``, a list ``TAU_LIST`` and a function ``model()``."""
    rows = [str(e) for e in tau]
    if slip:
        rows[1] = f"{rows[1]} + {SLIP}"
    return textwrap.dedent(
        f"""
        import sympy as sp
        from sympy import sin, cos
        q1, q2, q3, qd1, qd2, qd3, qdd1, qdd2, qdd3 = sp.symbols("q1:4 qd1:4 qdd1:4")
        {", ".join(PARAMS.split())} = sp.symbols("{PARAMS}")
        TAU = sp.Matrix([{", ".join(rows)}])
        TAU_LIST = list(TAU)
        def model():
            return TAU
        """
    )


def python_source(tau: list[sp.Expr], slip: bool = False) -> str:
    """The same model as a plain Python ``tau(q, qd, qdd)`` (numbers substituted, numpy)."""
    from spacearm_pin.symbolic.symbols import robot_parameters

    values = robot_parameters(None)
    rows = [str(e) for e in tau]
    if slip:
        rows[1] = f"{rows[1]} + {SLIP}"
    assigns = "\n".join(f"    {name} = {values[name]!r}" for name in PARAMS.split() if name in values)
    return (
        "import numpy as np\nfrom numpy import sin, cos\n"
        "def tau(q, qd, qdd):\n"
        "    q1, q2, q3 = q\n    qd1, qd2, qd3 = qd\n    qdd1, qdd2, qdd3 = qdd\n"
        f"{assigns}\n"
        f"    return np.array([{', '.join(rows)}])\n"
    )


@pytest.fixture(scope="module")
def arm_tau():
    return correct_arm_tau()


def verify_json(capsys, *argv):
    code = main(["verify", "--json", "--samples", "300", *argv])
    out, err = capsys.readouterr()
    return code, json.loads(out), err


def same_verdicts(a: dict, b: dict) -> None:
    """Per joint the same pass/fail and the same worst errors (to 1e-9 of the joint's scale)."""
    assert a["pass"] == b["pass"]
    for ja, jb in zip(a["per_joint"], b["per_joint"], strict=True):
        assert ja["ok"] == jb["ok"], (ja["joint"], ja["ok"], jb["ok"])
        for key in ("inertial_max_abs", "velocity_max_abs", "gravity_max_abs", "nonseparable_max_abs"):
            if key in ja:
                assert abs(ja[key] - jb[key]) <= 1e-9 * ja["scale"] + 1e-9, (ja["joint"], key, ja[key], jb[key])
    assert [s["status"] for s in a["structural"]] == [s["status"] for s in b["structural"]]


@pytest.mark.parametrize("slip", [False, True])
def test_sympy_model_gives_the_python_models_verdicts(capsys, tmp_path, arm_tau, slip):
    sym = tmp_path / "arm_sym.py"
    sym.write_text(sympy_source(arm_tau, slip))
    py = tmp_path / "arm_py.py"
    py.write_text(python_source(arm_tau, slip))
    code_py, ref, _ = verify_json(capsys, "--model", f"{py}:tau")
    assert code_py == (1 if slip else 0)
    if slip:  # the slip is found on joint 2's velocity part, nowhere else
        assert [j["ok"] for j in ref["per_joint"]] == [True, False, True]
        assert ref["per_joint"][1]["velocity_max_abs"] > 1.0
    for name in ("TAU", "TAU_LIST", "model"):
        code, got, _ = verify_json(capsys, "--model", f"{sym}:{name}")
        assert code == code_py, name
        same_verdicts(got, ref)


def test_the_model_keeps_its_expressions_in_the_canonical_symbols(tmp_path, arm_tau):
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.symbolic.symbols import joint_symbols, parameter_symbols
    from spacearm_pin.verify.loader import model_from_spec

    sym = tmp_path / "arm_sym.py"
    sym.write_text(sympy_source(arm_tau))
    robot = load_robot(with_visuals=False)
    model = model_from_spec(f"{sym}:TAU", 3, robot=robot)
    q, qd, qdd = joint_symbols(3)
    params = parameter_symbols(robot)
    allowed = {*q, *qd, *qdd, *params.values()}
    assert len(model.sympy_tau) == 3
    for got, expected in zip(model.sympy_tau, arm_tau, strict=True):
        assert got.free_symbols <= allowed  # the very symbols derive uses (assumptions included)
        renamed = expected.xreplace({s: params.get(str(s), s) for s in expected.free_symbols})
        assert sp.simplify(got - renamed) == 0


def test_other_spellings_of_the_joint_variables(tmp_path, capsys):
    # a 1-joint pendulum-free check: tau = I qdd on a single revolute joint written as theta_1
    src = "import sympy as sp\ntheta_1, dtheta_1, ddtheta_1 = sp.symbols('theta_1 dtheta_1 ddtheta_1')\n"
    src += "WRONG = [2 * ddtheta_1 + theta_1 * dtheta_1]\n"
    (tmp_path / "pend.py").write_text(src)
    urdf = tmp_path / "one.urdf"
    urdf.write_text(
        '<?xml version="1.0"?><robot name="one"><link name="base"/>'
        '<link name="arm"><inertial><origin xyz="0 0 0"/><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="2"/></inertial></link>'
        '<joint name="j" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint></robot>'
    )
    code, data, _ = verify_json(capsys, "--model", f"{tmp_path / 'pend.py'}:WRONG", "--urdf", str(urdf))
    # Pinocchio: tau = Izz qdd = 2 qdd; the model's extra theta_1*dtheta_1 is a velocity-part error
    assert code == 1 and data["per_joint"][0]["inertial_max_abs"] < 1e-12
    assert data["per_joint"][0]["velocity_max_abs"] > 0.1




def test_unknown_symbols_are_listed_with_the_names_expected(capsys, tmp_path):
    src = "import sympy as sp\nq1, qd2, g, k = sp.symbols('q1 qd2 g k')\nTAU = sp.Matrix([g * q1, k * qd2, 0])\n"
    (tmp_path / "unk.py").write_text(src)
    refused(
        capsys,
        ["verify", "--model", f"{tmp_path / 'unk.py'}:TAU"],
        "unknown symbols g, k",
        "q1..q3, qd1..qd3, qdd1..qdd3",
        "m1, m2, m3, l1",
    )


def test_the_satellites_symbols_are_known_with_the_base_floating_only(capsys, tmp_path):
    src = "import sympy as sp\nm0, qdd1 = sp.symbols('m0 qdd1')\nTAU = sp.Matrix([m0 * qdd1, 0, 0])\n"
    (tmp_path / "sat.py").write_text(src)
    spec = f"{tmp_path / 'sat.py'}:TAU"
    refused(capsys, ["verify", "--model", spec], "unknown symbols m0")  # no satellite with the base fixed
    code = main(["verify", "--model", spec, "--base", "floating", "--samples", "20", "--no-structure", "--json"])
    data = json.loads(capsys.readouterr().out)
    # a wrong model of the floating arm (m0 = 2500 kg where H*11 is a few hundred kg m^2): a FAIL, not a refusal
    assert code == 1 and data["pass"] is False and data["per_joint"][0]["inertial_max_abs"] > 100


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        ("TAU = sp.Matrix([q1, q1])", "has 2 expressions, expected 3"),
        ("TAU = sp.Matrix([[q1, q1, q1], [q1, q1, q1]])", "2x3 matrix"),
        ("f = sp.Function('f')\nTAU = [f(q1), 0, 0]", "undefined functions f"),
        ("def TAU():\n    raise ValueError('not yet')", "raised ValueError: not yet when called without arguments"),
        ("def TAU():\n    return 3", "returned a int, expected a SymPy Matrix"),
    ],
)
def test_bad_sympy_models_are_refused(capsys, tmp_path, body, fragment):
    (tmp_path / "bad.py").write_text(f"import sympy as sp\nq1 = sp.Symbol('q1')\n{body}\n")
    refused(capsys, ["verify", "--model", f"{tmp_path / 'bad.py'}:TAU"], fragment)


def test_symbols_option_only_for_latex(capsys, tmp_path):
    (tmp_path / "m.toml").write_text("")
    refused(capsys, ["verify", "--model", "paper", "--symbols", str(tmp_path / "m.toml")], "--symbols applies")
