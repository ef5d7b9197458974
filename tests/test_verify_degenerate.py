"""Planted slips that break the model's M or its numbers: a FAIL naming the joint, never a traceback.

The slips are typed against Pinocchio's RNEA and CRBA (the reference the verifier compares with,
here only the source of a correct model to spoil): a forgotten inertia (the qdd3 column zero,
so M is singular), a sign slip on a diagonal term (M indefinite), and a model that is NaN on
part of the states (a derivation dividing by zero somewhere).
"""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import DynamicsModel, verify_dynamics
from spacearm_pin.cli import main
from spacearm_pin.verify.degenerate import degenerate_mass

from .arm_reference import ARM, DATA
from .arm_reference import arm_bias as _bias
from .arm_reference import arm_mass as _mass

CHECKS = (
    "mass_matrix_symmetric",
    "mass_matrix_positive_definite",
    "mdot_minus_2c_skew",
    "bias_vs_nonlinear_effects",
    "forward_dynamics_vs_aba",
    "energy_balance",
)

SLIPS = """
import numpy as np
import pinocchio as pin
from spacearm_pin import load_robot

_model = load_robot(with_visuals=False).model
_data = _model.createData()

def zero_column(q, v, a):  # forgot joint 3's inertia: qdd3 enters nowhere
    a = np.array(a, dtype=float)
    a[2] = 0.0
    return pin.rnea(_model, _data, q, v, a)

def negative_diagonal(q, v, a):  # M33 with the wrong sign
    m33 = pin.crba(_model, _data, q)[2, 2]
    return pin.rnea(_model, _data, q, v, a) - np.array([0.0, 0.0, 2.0 * m33 * a[2]])

def nan_some(q, v, a):  # tau3 NaN where q3 > 0.5 rad (about a third of the states)
    tau = pin.rnea(_model, _data, q, v, a).copy()
    if q[2] > 0.5:
        tau[2] = np.nan
    return tau
"""

#: slip -> (the check that names the joint, what it says)
EXPECTED = {
    "zero_column": ("forward_dynamics_vs_aba", "singular"),
    "negative_diagonal": ("energy_balance", "indefinite"),
}


@pytest.fixture
def slips(tmp_path):
    path = tmp_path / "slips.py"
    path.write_text(textwrap.dedent(SLIPS))
    return path


def _refuse_non_json(token):
    raise AssertionError(f"--json wrote {token}, which is not JSON (RFC 8259)")


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("slip", ["zero_column", "negative_diagonal", "nan_some"])
def test_slip_through_the_cli_is_a_full_report_naming_joint_3(capsys, tmp_path, slips, slip):
    report = tmp_path / "r.md"
    spec = f"{slips}:{slip}"
    code, out, err = _run(capsys, "verify", "--model", spec, "--samples", "60", "--report", str(report))
    assert code == 1 and "Traceback" not in out + err, err
    assert out.startswith("FAIL: model")
    assert "  joint 3 (joint3): FAIL" in out
    for k in (1, 2, 3):
        assert f"  joint {k} (joint{k}): " in out
    assert "  structural checks:" in out and all(f" {name}: " in out for name in CHECKS)
    assert report.read_text().startswith("# Dynamics verification:") and "## Structural checks" in report.read_text()
    code, out, err = _run(capsys, "verify", "--model", spec, "--samples", "60", "--json")
    data = json.loads(out, parse_constant=_refuse_non_json)  # strict JSON: no NaN or Infinity tokens
    assert code == 1 and data["pass"] is False and "Traceback" not in err
    assert [j["joint"] for j in data["per_joint"]] == [1, 2, 3] and data["per_joint"][2]["ok"] is False
    checks = {c["name"]: c for c in data["structural"]}
    assert set(CHECKS) <= set(checks)
    if slip in EXPECTED:
        name, kind = EXPECTED[slip]
        assert checks[name]["status"] == "fail" and kind in checks[name]["detail"]
        assert "joint 3 (joint3)" in checks[name]["detail"]
    else:
        joint3 = data["per_joint"][2]
        assert 0 < joint3["nonfinite_states"] < 76 and joint3["first_nonfinite_state"]["q"][2] > 0.5
        assert all(j["nonfinite_states"] == 0 for j in data["per_joint"][:2])


def test_library_zero_column_and_negative_diagonal_fail_at_joint_3():
    def zero_column(q):
        m = _mass(q)
        m[:, 2] = 0.0
        return m

    def negative_diagonal(q):
        m = _mass(q)
        m[2, 2] = -m[2, 2]
        return m

    for form, kind in ((zero_column, "singular"), (negative_diagonal, "indefinite")):
        report = verify_dynamics(DynamicsModel(form.__name__, 3, mass_matrix=form, bias=_bias), samples=40)
        checks = {c.name: c for c in report.structural}
        assert not report.passed and 3 in [j.joint for j in report.failing]
        assert checks["mass_matrix_positive_definite"].passed is False
        assert checks["energy_balance"].passed is False and "joint 3 (joint3)" in checks["energy_balance"].detail
        assert kind in checks["energy_balance"].detail or kind in checks["forward_dynamics_vs_aba"].detail
    report = verify_dynamics(DynamicsModel("z", 3, mass_matrix=zero_column, bias=_bias), samples=40)
    fd = {c.name: c for c in report.structural}["forward_dynamics_vs_aba"]
    assert fd.passed is False and "v mostly joint 3 (joint3) (a degenerate column: the qdd3 term)" in fd.detail


def test_library_nan_on_some_states_fails_at_that_joint_only():
    def tau(q, v, a):
        out = pin.rnea(ARM, DATA, q, v, a).copy()
        if q[1] > 1.0:
            out[1] = np.inf
        return out

    report = verify_dynamics(DynamicsModel("nan", 3, tau=tau), samples=80)
    assert [j.joint for j in report.failing] == [2]
    joint2 = report.joints[1]
    assert joint2.nonfinite_states > 0 and report.states.q[joint2.nonfinite_state][1] > 1.0
    assert joint2.parts["inertial"].max_abs == np.inf
    # the structural checks ran on the finite states and find nothing wrong there
    assert all(c.passed is not False for c in report.structural)


def test_a_singular_robot_is_not_blamed_on_the_model():
    """Where the robot's own M is singular too, the model's singular M is no finding (inconclusive)."""
    ref = np.array([[[1.0, 0.0], [0.0, 0.0]]])
    found, unclear = degenerate_mass(ref.copy(), ref, 1e-9)
    assert found is None and unclear.tolist() == [True]
    found, unclear = degenerate_mass(np.array([[[1.0, 0.0], [0.0, 0.0]]]), np.eye(2)[None], 1e-9, ["a", "b"])
    assert found is not None and found.kind == "singular" and "v mostly joint 2 (b)" in found.text


@pytest.mark.parametrize("base", ["fixed", "floating"])
def test_gravity_hint_fits_the_base(capsys, base):
    argv = ["verify", "--model", "closed-form", "--samples", "20", "--base", base, "--no-structure"]
    code, out, err = _run(capsys, *argv)
    assert "Traceback" not in err and code in (0, 1)
    gravity_line = next(line for line in out.splitlines() if line.startswith("  gravity:"))
    if base == "fixed":
        assert "pass --gravity GX,GY,GZ" in gravity_line
    else:
        assert "--gravity" not in out and "in orbit" in gravity_line
    # asking for gravity terms with the paper's models: the refusal that fits the base
    code, out, err = _run(capsys, "verify", "--model", "paper", "--gravity", "0,0,-9.81", "--base", base)
    assert code == 2 and out == "" and err.count("\n") == 1
    if base == "fixed":
        assert "--model lagrange-euler" in err
    else:
        assert "--gravity with --base floating" in err and "lagrange-euler" not in err
