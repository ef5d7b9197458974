"""verify --base floating: the reduced free-floating dynamics as the reference."""

from __future__ import annotations

import numpy as np
import pytest

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.verify.floating_reference import FloatingReference
from spacearm_pin.verify.harness import verify_dynamics
from spacearm_pin.verify.models import DynamicsModel

from .cases import SEED, rng
from .floating_reference import Satellite, reduced_torques
from .floating_reference import generalized_inertia as hand_inertia

#: Agreement [N m] of the reference with the hand derivation, and of C* qd with c*.
TORQUE_ATOL, CORIOLIS_ATOL = 1e-9, 1e-6


@pytest.fixture(scope="module")
def floating():
    return load_floating_robot(with_visuals=False)


@pytest.fixture(scope="module")
def satellite(floating):
    sat = floating.satellite
    return Satellite(sat.mass, np.asarray(sat.com), np.asarray(sat.inertia))


@pytest.fixture(scope="module")
def reference(floating, arm_robot):
    return FloatingReference(floating, arm_robot.model)


def _states(count, offset=0):
    gen = rng(80 + offset)
    return gen.uniform(-1.4, 1.4, (count, 3)), gen.normal(size=(count, 3)), gen.normal(size=(count, 3))


def test_reference_matches_a_hand_derived_free_floating_arm(reference, satellite):
    q, qd, qdd = _states(10)
    tau = reference.rnea(q, qd, qdd)
    for i in range(len(q)):  # Routh reduction by hand, complex-step derivatives, no Pinocchio
        expected = np.real(reduced_torques(q[i], qd[i], qdd[i], satellite))
        np.testing.assert_allclose(tau[i], expected, atol=TORQUE_ATOL, err_msg=f"seed {SEED} state {i}")
        np.testing.assert_allclose(reference.mass_matrix(q[i : i + 1])[0], np.real(hand_inertia(q[i], satellite)),
                                   atol=1e-9)  # fmt: skip


def test_christoffel_matrix_gives_the_velocity_torques_and_the_skew_property(reference):
    q, qd, _ = _states(5, 1)
    coriolis = reference.coriolis_matrix(q, qd)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", coriolis, qd), reference.bias(q, qd), atol=CORIOLIS_ATOL)
    h = 1e-5
    mdot = (reference.mass_matrix(q + h * qd) - reference.mass_matrix(q - h * qd)) / (2 * h)
    skew = mdot - 2 * coriolis
    assert np.max(np.abs(skew + np.swapaxes(skew, 1, 2))) < 1e-5


def _model(function, name):
    return DynamicsModel(name, 3, tau_batch=function)


def test_a_correct_reduced_model_passes_and_the_fixed_base_model_fails(arm_robot, reference, satellite):
    def correct(q, qd, qdd):
        return np.array([np.real(reduced_torques(a, b, c, satellite)) for a, b, c in zip(q, qd, qdd, strict=True)])

    report = verify_dynamics(_model(correct, "hand-reduced"), arm_robot, samples=30, reference=reference)
    assert report.passed, f"seed {SEED}: {[(j.joint, j.parts) for j in report.joints if not j.ok]}"
    assert report.base.startswith("free-floating")
    from spacearm_pin.verify.builtin import builtin_model

    fixed = verify_dynamics(builtin_model("closed-form", arm_robot), arm_robot, samples=60, reference=reference,
                            energy=False)  # fmt: skip
    assert not fixed.passed
    worst = {j.joint: max(j.parts, key=lambda p: j.parts[p].max_abs) for j in fixed.joints}
    assert all(part in ("inertial", "velocity") for part in worst.values())  # the base coupling it lacks


def test_a_planted_base_coupling_error_fails_at_its_joint_and_term(arm_robot, reference, satellite):
    def planted(q, qd, qdd):
        tau = np.array([np.real(reduced_torques(a, b, c, satellite)) for a, b, c in zip(q, qd, qdd, strict=True)])
        tau[:, 1] += 3.0 * np.cos(q[:, 1]) * qd[:, 0] ** 2  # a wrong centrifugal coupling on joint 2
        return tau

    report = verify_dynamics(_model(planted, "planted"), arm_robot, samples=40, reference=reference, energy=False)
    failing = {j.joint: j for j in report.joints if not j.ok}
    assert set(failing) == {2}
    parts = failing[2].parts
    assert parts["velocity"].max_abs > 1.0 and parts["inertial"].max_abs < 1e-6


def test_cli_verify_base_floating(tmp_path, capsys):
    from spacearm_pin.cli import main

    assert main(["verify", "--model", "closed-form", "--base", "floating", "--samples", "50", "--no-structure"]) == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "free-floating" in out


HAND_MODULE = '''
import sys
import numpy as np
sys.path.insert(0, {root!r})
from tests.floating_reference import (COMPLEX_STEP, Satellite, arm_kinematics, full_inertia, generalized_inertia,
                                      reduced_torques)

SAT = Satellite(2500.0, np.array([0.0, 0.0, -1.0]), np.diag([2500 * 4 / 6.0] * 3))


def mass_matrix(q):
    return np.real(generalized_inertia(q, SAT))


def bias(q, qd):
    return np.real(reduced_torques(q, qd, np.zeros(3), SAT))


def generalized_jacobian(q):
    """By hand: J* = J_m - J_b H_b^-1 H_bm for the tool point, complex-step J_m, no Pinocchio."""
    q = np.asarray(q, dtype=float)
    tool = np.real(arm_kinematics(q)[1])
    j_m = np.empty((3, 3))
    for k in range(3):
        step = np.zeros(3, dtype=complex)
        step[k] = 1j * COMPLEX_STEP
        j_m[:, k] = arm_kinematics(q + step)[1].imag / COMPLEX_STEP
    skew = np.array([[0, -tool[2], tool[1]], [tool[2], 0, -tool[0]], [-tool[1], tool[0], 0]])
    j_b = np.hstack([np.eye(3), -skew])  # tool velocity from the base twist (v0, w0)
    mass = np.real(full_inertia(q, SAT))
    star = j_m - j_b @ np.linalg.solve(mass[:6, :6], mass[:6, 6:])
    return {wrong} star
'''


@pytest.mark.parametrize("wrong", [False, True])
def test_a_users_generalized_jacobian_is_checked(tmp_path, capsys, wrong):
    from pathlib import Path

    from spacearm_pin.cli import main

    module = tmp_path / "hand_floating.py"
    root = str(Path(__file__).resolve().parents[1])
    module.write_text(HAND_MODULE.format(root=root, wrong="j_m if True else" if wrong else ""))
    code = main(["verify", "--model", str(module), "--base", "floating", "--samples", "20", "--json"])
    import json

    report = json.loads(capsys.readouterr().out)
    checks = {c["name"]: c for c in report["structural"]}
    assert checks["generalized_jacobian"]["passed"] is (not wrong)
    assert code == (1 if wrong else 0)
    # --no-structure leaves out every structural check, the Jacobian's too
    argv = ["verify", "--model", str(module), "--base", "floating", "--samples", "20", "--json", "--no-structure"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["structural"] == []


TEXTBOOK_MODULE = '''
"""Reduced free-floating inverse dynamics the textbook way: solves with the CRBA's base block."""
import numpy as np
import pinocchio as pin

MODEL = pin.buildModelFromUrdf({urdf!r}, pin.JointModelFreeFlyer())
sat = MODEL.inertias[1]
MODEL.inertias[1] = pin.Inertia({mass!r}, sat.lever, sat.inertia)
DATA = MODEL.createData()


def tau(q, qd, qdd):
    q_full = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], q])
    mass = pin.crba(MODEL, DATA, q_full).copy()
    mass = np.triu(mass) + np.triu(mass, 1).T
    v_base = -np.linalg.solve(mass[:6, :6], mass[:6, 6:] @ qd)
    bias = pin.nonLinearEffects(MODEL, DATA, q_full, np.concatenate([v_base, qd])).copy()
    a_base = -np.linalg.solve(mass[:6, :6], mass[:6, 6:] @ qdd + bias[:6])
    return (mass @ np.concatenate([a_base, qdd]) + bias)[6:]
'''


@pytest.mark.parametrize("mass", [2500.0, 1e12])
def test_a_textbook_model_passes_on_the_heaviest_satellite(tmp_path, capsys, mass):
    """Found by fuzzing: at 1e12 kg a correct model failed at rtol 1e-8. The base block of the CRBA loses the
    satellite's I_C to rounding (m |c|^2 = 1e12 against 1666 kg m^2): the tolerance is raised to what any model
    built from it can reach, and the report says so; at the default satellite nothing changes."""
    import json

    from spacearm_pin import default_urdf_path
    from spacearm_pin.cli import main

    module = tmp_path / "textbook.py"
    module.write_text(TEXTBOOK_MODULE.format(urdf=str(default_urdf_path()), mass=mass))
    inertia = ",".join([repr(2500.0 * 2.0**2 / 6.0)] * 3)  # the module keeps the URDF's inertia
    argv = ["verify", "--model", f"{module}:tau", "--base", "floating", "--base-mass", str(mass), "--samples", "300"]
    argv += ["--base-inertia", inertia]
    assert main([*argv, "--json", "--no-structure"]) == 0, capsys.readouterr().out[-2000:]
    report = json.loads(capsys.readouterr().out)
    raised = "rtol raised" in json.dumps(report)
    assert raised is (mass > 1e6) and (report["rtol"] > 1e-7) is (mass > 1e6), report["rtol"]
