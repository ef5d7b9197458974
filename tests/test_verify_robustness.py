"""Flawed or misbehaving models never pass and never crash the harness; its own numerics never blame a model."""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import DynamicsModel, load_robot, verify_dynamics
from spacearm_pin.verify.builtin import builtin_model
from spacearm_pin.verify.models import ModelError

from .arm_reference import ARM, DATA
from .arm_reference import arm_bias as _bias
from .arm_reference import arm_mass as _mass


def test_singular_mass_matrix_fails_naming_the_joint():
    """A forgotten inertia (here: joint 3's row and column of M zeroed) is a FAIL, not a LinAlgError."""

    def forgotten(q):
        m = _mass(q)
        m[2, :] = m[:, 2] = 0.0
        return m

    report = verify_dynamics(DynamicsModel("forgotten", 3, mass_matrix=forgotten, bias=_bias), samples=30)
    assert not report.passed and [j.joint for j in report.failing] == [2, 3]  # M23 is gone from joint 2 too
    checks = {c.name: c for c in report.structural}
    assert checks["mass_matrix_positive_definite"].passed is False
    assert "singular" in checks["mass_matrix_positive_definite"].detail
    assert "joint 3 (joint3)" in checks["mass_matrix_positive_definite"].detail
    # the robot's M is far from singular there: a model within tolerance would be too, so it is a finding
    for name in ("forward_dynamics_vs_aba", "energy_balance"):
        assert checks[name].passed is False and "singular" in checks[name].detail
        assert "v mostly joint 3 (joint3)" in checks[name].detail, checks[name].detail


def test_model_of_zeros_and_velocity_only_models_fail():
    zeros = DynamicsModel("zeros", 3, tau=lambda q, v, a: np.zeros(3))
    velocity_only = DynamicsModel("velocity only", 3, mass_matrix=lambda q: np.zeros((3, 3)), bias=_bias)
    for model in (zeros, velocity_only):
        report = verify_dynamics(model, samples=20)
        assert not report.passed
        assert {c.name: c.passed for c in report.structural}["mass_matrix_positive_definite"] is False


def test_indefinite_mass_matrix_fails():
    report = verify_dynamics(DynamicsModel("neg", 3, mass_matrix=lambda q: -_mass(q), bias=_bias), samples=20)
    check = {c.name: c for c in report.structural}["mass_matrix_positive_definite"]
    assert check.passed is False and "indefinite" in check.detail


class _RaisingArray:
    def __array__(self, *args, **kwargs):
        raise SystemExit(0)


@pytest.mark.parametrize(
    ("fn", "fragment"),
    [
        (lambda q, v, a: sys.exit(0), "called sys.exit(0)"),
        (lambda q, v, a: _RaisingArray(), "conversion to an array called sys.exit(0)"),
        (lambda q, v, a: np.array([0.0, np.inf, 0.0]), "non-finite"),
    ],
)
def test_exits_and_bad_arrays_are_model_errors(fn, fragment):
    with pytest.raises(ModelError, match=fragment.replace("(", r"\(").replace(")", r"\)")) as info:
        verify_dynamics(DynamicsModel("bad", 3, tau=fn), samples=5)
    assert "\n" not in str(info.value) and "qd=[" in str(info.value)


def test_generator_exit_subclass_of_base_exception_is_a_model_error():
    class Stop(BaseException):
        pass

    def fn(q, v, a):
        raise Stop("no")

    with pytest.raises(ModelError, match="raised Stop: no"):
        verify_dynamics(DynamicsModel("bad", 3, tau=fn), samples=5)


@pytest.mark.parametrize(("samples", "seed"), [(15, 0), (10, 5), (10, 6), (10, 8)])
def test_paper_diverging_check_motion_is_a_fail_with_a_report(samples, seed):
    """The check's own motion diverging under eq. (7) is inconclusive; eq. (7) fails on its terms."""
    report = verify_dynamics(builtin_model("paper", load_robot(with_visuals=False)), samples=samples, seed=seed)
    assert not report.passed and 2 in [j.joint for j in report.failing]
    energy = {c.name: c for c in report.structural}["energy_balance"]
    assert energy.passed in (False, None)


def test_the_model_is_never_blamed_for_the_check_motion():
    """A correct model that is NaN off the sampled positions: the energy motion is inconclusive, the model passes."""
    from spacearm_pin.verify.states import sample_states

    sampled = {tuple(q) for q in sample_states(ARM, 50, 0).q}

    def fragile(q, v, a):
        if tuple(q) not in sampled:
            return np.full(3, np.nan)
        return pin.rnea(ARM, DATA, q, v, a)

    report = verify_dynamics(DynamicsModel("fragile", 3, tau=fragile), samples=50, seed=0)
    assert report.passed
    energy = {c.name: c for c in report.structural}["energy_balance"]
    assert energy.passed is None and "check's own motion" in energy.detail


def test_bias_check_has_an_absolute_floor():
    """max |h| of order 1e-17 (a robot at rest, zero gravity) must not fail a correct model."""
    report = verify_dynamics(DynamicsModel("M and h", 3, mass_matrix=_mass, bias=_bias), samples=20, seed=4)
    bias = {c.name: c for c in report.structural}["bias_vs_nonlinear_effects"]
    assert bias.passed is True and bias.tolerance >= 1e-9
    assert "N m" in bias.detail and "relative" not in bias.detail


def test_seed_and_samples_are_validated():
    model = DynamicsModel("m", 3, mass_matrix=_mass, bias=_bias)
    for kwargs, fragment in (({"seed": -1}, "seed -1"), ({"samples": 0}, "samples 0"), ({"seed": 1.5}, "seed 1.5")):
        with pytest.raises(Exception, match=fragment):
            verify_dynamics(model, **kwargs)


def _rnea(q, v, a):
    return pin.rnea(ARM, DATA, q, v, a).copy()


@pytest.mark.parametrize(
    ("fn", "fragment"),
    [
        (lambda q, v, a: _rnea(q, v, a) + 1000j, "complex values"),
        (lambda q, v, a: np.array(["1", "2", "3"]), "strings"),
        (lambda q, v, a: ["1", "2", "3"], "strings"),
        (lambda q, v, a: np.array([b"1", b"2", b"3"]), "bytes"),
        (lambda q, v, a: np.array([True, False, True]), "booleans"),
        (lambda q, v, a: [True, False, True], "booleans"),
        (lambda q, v, a: np.array([1.0, "x", 2.0], dtype=object), "objects that are not numbers"),
    ],
)
def test_non_real_outputs_are_model_errors_naming_the_state(fn, fragment):
    """Complex torques (even with the right real part), strings and booleans are not accepted as numbers."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning or other warning printed
        with pytest.raises(ModelError, match=fragment) as info:
            verify_dynamics(DynamicsModel("odd", 3, tau=fn), samples=5)
        with pytest.raises(ModelError, match=fragment):
            batched = lambda q, v, a: np.array([fn(*s) for s in zip(q, v, a, strict=True)])  # noqa: E731
            batch = DynamicsModel("odd batch", 3, tau_batch=batched)
            verify_dynamics(batch, samples=5)
    text = str(info.value)
    assert "\n" not in text and text.startswith("model odd: returned") and "at state 0 (q=[" in text


def test_real_outputs_of_every_numeric_kind_pass():
    """Plain lists, long doubles and Fractions are numbers: a correct model returning them passes."""
    from fractions import Fraction

    for fn in (
        lambda q, v, a: _rnea(q, v, a).tolist(),
        lambda q, v, a: _rnea(q, v, a).astype(np.longdouble),
        lambda q, v, a: np.array([Fraction(x) for x in _rnea(q, v, a)], dtype=object),
    ):
        assert verify_dynamics(DynamicsModel("real", 3, tau=fn), samples=10).passed


@pytest.mark.parametrize("robot", ["arm", "ur5"])
def test_a_correct_model_passes_at_max_gravity(robot):
    from spacearm_pin.model.robots import find_robot_urdf
    from spacearm_pin.verify.limits import MAX_GRAVITY

    urdf = None if robot == "arm" else find_robot_urdf("ur5")
    g = MAX_GRAVITY * np.array([0.6, 0.0, -0.8])  # |g| = MAX_GRAVITY
    loaded = load_robot(urdf, gravity=g, with_visuals=False)
    report = verify_dynamics(builtin_model("lagrange-euler", loaded), loaded, samples=200, seed=3)
    assert report.passed, [(c.name, c.detail) for c in report.structural if c.passed is False]


@pytest.mark.parametrize("gravity", [(1e10, 0.0, 0.0), (0.0, 0.0, -1e300), (1.01e4, 0.0, 0.0), (np.nan, 0.0, 0.0)])
def test_gravity_beyond_max_gravity_is_refused(gravity):
    from spacearm_pin.verify.limits import MAX_GRAVITY

    model = DynamicsModel("rnea", 3, tau=_rnea)
    with pytest.raises(Exception, match=f"MAX_GRAVITY = {MAX_GRAVITY:g}") as info:
        verify_dynamics(model, samples=5, gravity=gravity)
    assert "\n" not in str(info.value)


def test_too_many_samples_is_refused_before_allocating():
    from spacearm_pin.finite import TooLargeError
    from spacearm_pin.verify.limits import MAX_SAMPLES

    model = DynamicsModel("rnea", 3, tau=_rnea)
    for samples in (MAX_SAMPLES + 1, 10**20):
        with pytest.raises(TooLargeError) as info:
            verify_dynamics(model, samples=samples)
        assert info.value.limit_name == "MAX_SAMPLES" and info.value.estimate == float(samples)


def test_a_negative_principal_moment_is_refused_but_the_papers_triangle_violation_is_verified(tmp_path):
    """Link 1 of table 2 breaks only the triangle inequality: still verified; izz = -5000 (M indefinite) is refused."""
    import warnings

    from spacearm_pin import check_inertias, read_urdf_params
    from spacearm_pin.exceptions import UrdfError
    from spacearm_pin.model.urdf_file import default_urdf_path

    arm = load_robot(with_visuals=False)
    issues = check_inertias(read_urdf_params(), warn=False)
    assert issues and all("triangle" in i.inequality for i in issues)
    assert verify_dynamics(builtin_model("lagrange-euler", arm), arm, samples=50).passed

    text = default_urdf_path().read_text()
    at = text.index('izz="', text.index('<link name="link1">'))
    path = tmp_path / "neg.urdf"
    path.write_text(text[:at] + 'izz="-5000' + text[text.index('"', at + 5) :])
    bad = load_robot(path, with_visuals=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        negative = "link link1: inertia has a negative principal moment -5000 kg m"
        with pytest.raises(UrdfError, match=negative) as info:
            verify_dynamics(builtin_model("lagrange-euler", bad), bad, samples=20)
    assert info.value.path == str(bad.path) and "nothing to verify against" in str(info.value)
    # a negative moment that leaves M positive-definite (ixx of link 2, about its own axis): verified, passes
    at = text.index('ixx="', text.index('<link name="link2">'))
    path.write_text(text[:at] + 'ixx="-5' + text[text.index('"', at + 5) :])
    odd = load_robot(path, with_visuals=False)
    assert verify_dynamics(builtin_model("lagrange-euler", odd), odd, samples=50).passed


def test_a_mass_matrix_not_positive_definite_is_refused():
    from spacearm_pin.exceptions import UrdfError
    from spacearm_pin.verify.limits import check_rigid_body
    from spacearm_pin.verify.reference import PinocchioReference

    arm = load_robot(with_visuals=False)

    class Flipped(PinocchioReference):
        def mass_matrix(self, q):
            return -super().mass_matrix(q)

    q = np.zeros((2, 3))
    check_rigid_body(arm, PinocchioReference(arm.model), q)  # the arm itself is fine
    with pytest.raises(UrdfError, match=r"mass matrix is not positive-definite at q=\[0, 0, 0\]"):
        check_rigid_body(arm, Flipped(arm.model), q)


@pytest.mark.parametrize("returned", [(), "scalar", "two parts"])
def test_a_structured_model_with_the_wrong_number_of_parts_is_a_model_error(returned):
    """``terms()`` must give (inertial, velocity, gravity); anything else is one ModelError, no traceback."""
    from spacearm_pin.verify.models import DynamicsModel, ModelError

    class Wrong:
        def terms(self, q, qd, qdd):
            return {"scalar": 3.0, "two parts": (q, q)}.get(returned, returned)

    model = DynamicsModel("wrong", 3, structured=Wrong())
    zeros = np.zeros((2, 3))
    for call in (model.terms, model.inverse_dynamics):
        with pytest.raises(ModelError, match="model wrong: "):
            call(zeros, zeros, zeros)


def test_a_model_calling_os_exit_is_an_error_not_a_pass(tmp_path):
    """``os._exit(0)`` would end the process with status 0, read as "the model matches"."""
    from .hostile import assert_one_line_error, run_cli

    (tmp_path / "per_call.py").write_text("import os\ndef tau(q, qd, qdd):\n    os._exit(0)\n")
    (tmp_path / "at_import.py").write_text("import os\nos._exit(0)\ndef tau(q, qd, qdd):\n    return q\n")
    for spec in ("per_call.py:tau", "at_import.py:tau"):
        proc = run_cli(["verify", "--model", spec, "--samples", "5"], cwd=tmp_path)
        assert_one_line_error(proc, contains=("called os._exit(0)",))


def test_the_os_exit_guard_is_lifted_after_its_block():
    import os

    from spacearm_pin.verify.models import ProcessExitCalled, guard_process_exit

    real = os._exit
    with pytest.raises(ProcessExitCalled), guard_process_exit():
        os._exit(3)
    assert os._exit is real
