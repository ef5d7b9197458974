"""``spacearm verify``: exit codes, JSON, Markdown report, user models, bad input."""

from __future__ import annotations

import json
import textwrap

import pytest

from spacearm_pin.cli import main

from .cases import TREE_URDF
from .refusals import check_refusal

GOOD_MODEL = """
import numpy as np
import pinocchio as pin
from spacearm_pin import load_robot

_model = load_robot(with_visuals=False).model
_data = _model.createData()

def tau(q, v, a):
    return pin.rnea(_model, _data, q, v, a)

def tau_wrong(q, v, a):
    return pin.rnea(_model, _data, q, v, a) + np.array([0.0, 0.0, 0.5 * v[0] ** 2])

def batch(q, v, a):
    return np.array([tau(q[i], v[i], a[i]) for i in range(len(q))])
batch.batched = True

def short(q, v, a):
    return np.zeros(2)

def boom(q, v, a):
    raise RuntimeError("derivation not finished")

def nan(q, v, a):
    return np.full(3, np.nan)

not_callable = 3
"""


@pytest.fixture
def user_file(tmp_path):
    path = tmp_path / "mymodel.py"
    path.write_text(textwrap.dedent(GOOD_MODEL))
    return path


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_closed_form_passes_with_json(capsys):
    code, out, _ = run(capsys, "verify", "--model", "closed-form", "--samples", "500", "--json")
    data = json.loads(out)
    assert code == 0 and data["pass"] is True and data["samples"] == 500
    assert [j["joint"] for j in data["per_joint"]] == [1, 2, 3]
    for j in data["per_joint"]:
        assert j["ok"] is True and j["inertial_max_abs"] < 1e-9 * j["scale"] + 1e-9
        assert j["velocity_max_abs"] < 1e-9 * j["scale"] + 1e-9


def test_paper_fails_with_exit_1_and_names_joint_2(capsys, tmp_path):
    report = tmp_path / "paper.md"
    code, out, _ = run(capsys, "verify", "--model", "paper", "--report", str(report))
    assert code == 1
    assert "joint 2 (joint2): FAIL" in out and "hint" in out
    text = report.read_text()
    assert text.startswith("# Dynamics verification: `paper`") and "## Joint 2" in text


def test_lagrange_euler_on_robots(capsys, write_urdf):
    for argv in (["--robot", "ur5", "--gravity", "0,0,-9.81"], ["--urdf", str(write_urdf(TREE_URDF))]):
        code, out, _ = run(capsys, "verify", "--model", "lagrange-euler", "--samples", "300", "--json", *argv)
        assert code == 0 and json.loads(out)["pass"] is True


def test_user_models_from_file(capsys, user_file):
    assert run(capsys, "verify", "--model", f"{user_file}:tau", "--samples", "100")[0] == 0
    assert run(capsys, "verify", "--model", f"{user_file}:batch", "--samples", "100")[0] == 0
    code, out, _ = run(capsys, "verify", "--model", f"{user_file}:tau_wrong", "--samples", "100", "--json")
    data = json.loads(out)
    assert code == 1
    assert [j["ok"] for j in data["per_joint"]] == [True, True, False]
    assert data["per_joint"][2]["worst_part"] == "velocity"
    assert any("qd1^2" in term for term in data["per_joint"][2]["diagnosis"])


def test_user_model_from_module(capsys, user_file, monkeypatch):
    monkeypatch.syspath_prepend(str(user_file.parent))
    assert run(capsys, "verify", "--model", "mymodel:tau", "--samples", "50")[0] == 0



@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("nosuchmodule_xyz:f", "cannot import module nosuchmodule_xyz"),
        ("{file}:missing", "has no attribute 'missing'"),
        ("{file}:not_callable", "is not callable"),
        ("{file}:short", "returned shape (2,)"),
        ("{file}:boom", "raised RuntimeError: derivation not finished"),
        ("{file}:nan", "non-finite"),
        ("no_colon", "not a built-in model"),
        ("/no/such/file.py:f", "not found"),
    ],
)
def test_bad_models(capsys, user_file, spec, fragment):
    check_refusal(*run(capsys, "verify", "--model", spec.format(file=user_file), "--samples", "5"), fragment)


def test_bad_options_and_robots(capsys, write_urdf):
    check_refusal(*run(capsys, "verify", "--model", "closed-form", "--samples", "0"), "--samples: 0 must be > 0")
    check_refusal(*run(capsys, "verify", "--model", "closed-form", "--samples", "-3"), "must be > 0")
    check_refusal(*run(capsys, "verify", "--model", "closed-form", "--robot", "ur5"), "3-DOF arm only")
    floating = TREE_URDF.replace('<joint name="d" type="revolute">', '<joint name="d" type="floating">')
    check_refusal(
        *run(capsys, "verify", "--model", "lagrange-euler", "--urdf", str(write_urdf(floating))),
        "joint d has type 'floating'",
    )
    check_refusal(*run(capsys, "verify", "--model", "closed-form", "--gravity", "0,0"), "expected 3 comma-separated")
    check_refusal(*run(capsys, "verify", "--model", "closed-form", "--report", "/no/dir/r.md"), "does not exist")


CHATTY_MODEL = """
import numpy as np
import pinocchio as pin
from spacearm_pin import load_robot

print("importing my2r")
_model = load_robot(with_visuals=False).model
_data = _model.createData()

def tau(q, qd, qdd):
    print("tau called")
    return pin.rnea(_model, _data, q, qd, qdd)
"""

MODULE_FORM = """
import numpy as np
import pinocchio as pin
from spacearm_pin import EARTH_GRAVITY, load_robot

_model = load_robot(gravity=EARTH_GRAVITY, with_visuals=False).model
_data = _model.createData()

def M(q):
    m = pin.crba(_model, _data, q)
    return np.triu(m) + np.triu(m, 1).T

def C(q, qd):
    return pin.computeCoriolisMatrix(_model, _data, q, qd).copy()

def g(q):
    return pin.computeGeneralizedGravity(_model, _data, q).copy()
"""


def test_module_in_the_current_folder_and_prints_go_to_stderr(capsys, tmp_path, monkeypatch):
    (tmp_path / "my2r.py").write_text(textwrap.dedent(CHATTY_MODEL))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.path", [p for p in __import__("sys").path if p not in ("", str(tmp_path))])
    code, out, err = run(capsys, "verify", "--model", "my2r:tau", "--samples", "20", "--json")
    assert code == 0 and json.loads(out)["pass"] is True  # stdout is the JSON alone
    assert "importing my2r" in err and "tau called" in err


def test_model_given_as_m_c_g_module(capsys, tmp_path):
    path = tmp_path / "mcg.py"
    path.write_text(textwrap.dedent(MODULE_FORM))
    code, out, _ = run(capsys, "verify", "--model", str(path), "--samples", "30", "--gravity", "0,0,-9.80665", "--json")
    data = json.loads(out)
    assert code == 0 and data["pass"] is True
    assert {c["name"]: c["passed"] for c in data["structural"]}["mdot_minus_2c_skew"] is True
    # the same module checked at zero gravity: its g is Earth's, so the gravity part fails at joints 2 and 3
    code, out, _ = run(capsys, "verify", "--model", str(path), "--samples", "30", "--json")
    data = json.loads(out)
    assert code == 1 and [j["worst_part"] for j in data["per_joint"] if not j["ok"]] == ["gravity", "gravity"]


def test_exit_at_import_or_per_call_is_an_error_not_a_pass(capsys, tmp_path):
    (tmp_path / "quits.py").write_text("import sys\nsys.exit(0)\ndef tau(q, qd, qdd):\n    return q\n")
    (tmp_path / "quits_per_call.py").write_text("import sys\ndef tau(q, qd, qdd):\n    sys.exit(0)\n")
    check_refusal(*run(capsys, "verify", "--model", f"{tmp_path / 'quits.py'}:tau"), "called sys.exit(0)")
    check_refusal(*run(capsys, "verify", "--model", f"{tmp_path / 'quits_per_call.py'}:tau"), "called sys.exit(0)")


@pytest.mark.parametrize(("name", "closest"), [("closed_form", "closed-form"), ("papr", "paper")])
def test_unknown_builtin_names_suggest_the_closest(capsys, name, closest):
    code, out, err = run(capsys, "verify", "--model", name)
    check_refusal(code, out, err, f"did you mean {closest}?")
    assert "paper, closed-form, lagrange-euler" in err


def test_checks_can_be_selected(capsys):
    code, out, _ = run(capsys, "verify", "--model", "closed-form", "--samples", "20", "--checks", "joints", "--json")
    assert code == 0 and json.loads(out)["structural"] == []
    code, out, _ = run(capsys, "verify", "--model", "closed-form", "--samples", "20", "--no-structure", "--json")
    assert code == 0 and json.loads(out)["structural"] == []
    code, out, _ = run(capsys, "verify", "--model", "closed-form", "--samples", "20", "--checks", "energy", "--json")
    assert [c["name"] for c in json.loads(out)["structural"]] == ["energy_balance"]
    check_refusal(
        *run(capsys, "verify", "--model", "closed-form", "--checks", "joints,speed"), "expected comma-separated"
    )


def test_seed_must_be_a_non_negative_whole_number(capsys):
    check_refusal(*run(capsys, "verify", "--model", "closed-form", "--seed", "-1"), "expected a seed >= 0")
    check_refusal(*run(capsys, "verify", "--model", "closed-form", "--seed", "x"), "is not a whole number")


def test_paper_with_few_samples_fails_with_the_report(capsys, tmp_path):
    report = tmp_path / "r.md"
    code, out, err = run(capsys, "verify", "--model", "paper", "--samples", "15", "--report", str(report))
    assert code == 1 and "FAIL: model paper" in out and "Traceback" not in err
    text = report.read_text()
    # table cells escape the | of the structural checks' details
    rows = [line for line in text.splitlines() if line.startswith("| mass_matrix_symmetric")]
    assert rows and r"max \|M - M^T\|" in rows[0] and rows[0].count(" | ") == 2
    assert "fixed (root link welded to the world)" in text and "model − reference" in text


def test_one_dof_and_no_moving_joint_urdfs(capsys, write_urdf):
    from .cases import box_link, chain_urdf

    one = write_urdf(chain_urdf([box_link("b", 1, 1, 1, 1), box_link("l1", 1.0, 0.01, 0.02, 0.03)]))
    code, out, _ = run(capsys, "verify", "--model", "lagrange-euler", "--urdf", str(one), "--samples", "30", "--json")
    data = json.loads(out)
    assert code == 0 and data["pass"] is True and len(data["per_joint"]) == 1
    assert data["base"] == "fixed (root link welded to the world)"
    check_refusal(*run(capsys, "verify", "--model", "lagrange-euler", "--robot", "iris_simple"), "no moving joint")


def test_text_report_states_base_and_residual_sign(capsys):
    code, out, _ = run(capsys, "verify", "--model", "paper", "--samples", "50")
    assert code == 1
    out = " ".join(out.split())  # wrapped at the terminal's width
    assert "base: fixed (root link welded to the world)" in out
    assert "residual = model - reference" in out and "residual (model - Pinocchio) ≈" in out


def test_a_bare_module_name_in_the_current_folder_gets_a_hint(capsys, tmp_path, monkeypatch):
    (tmp_path / "my2r.py").write_text("def tau(q, qd, qdd):\n    return q\n")
    monkeypatch.chdir(tmp_path)
    check_refusal(*run(capsys, "verify", "--model", "my2r"), "give --model my2r:FUNCTION")


def test_verify_loads_the_robot_once_and_passes_it_with_its_gravity(capsys, monkeypatch):
    from spacearm_pin.verify import harness

    def load_again(*args, **kwargs):
        raise AssertionError("verify_dynamics loaded the robot again")

    monkeypatch.setattr(harness, "load_robot", load_again)
    argv = ["verify", "--model", "lagrange-euler", "--samples", "30", "--gravity", "0,0,-9.81", "--json"]
    code, out, _ = run(capsys, *argv, "--checks", "joints")
    data = json.loads(out)
    assert code == 0 and data["pass"] is True
    assert data["gravity_m_s2"] == [0.0, 0.0, -9.81]


# -- limits and refusals (one line, exit 2, in a subprocess: no traceback, no OOM) -------------------
CHDIR_MODEL = """
import os
import pinocchio as pin
from spacearm_pin import load_robot

_model = load_robot(with_visuals=False).model
_data = _model.createData()
os.chdir({target!r})

def tau(q, v, a):
    os.chdir({target!r})
    return pin.rnea(_model, _data, q, v, a)
"""


@pytest.mark.parametrize("samples", ["99999999999999999999", "1000000000"])
def test_too_many_samples_is_one_line_with_the_estimate_and_the_limit(tmp_path, samples):
    from .hostile import assert_one_line_error, assert_unchanged, run_cli, snapshot

    before = snapshot(tmp_path)
    proc = run_cli(["verify", "--model", "lagrange-euler", "--samples", samples, "--report", "r.md"], cwd=tmp_path)
    assert_one_line_error(proc, 2, ["MAX_SAMPLES = 10000000", f"{float(samples):.3g} random states"])
    assert_unchanged(before, tmp_path)


@pytest.mark.parametrize("gravity", ["1e10,0,0", "0,0,-1e300", "8000,8000,0"])
def test_gravity_beyond_max_gravity_is_one_line(tmp_path, gravity):
    from .hostile import assert_one_line_error, run_cli

    proc = run_cli(["verify", "--model", "lagrange-euler", "--gravity", gravity], cwd=tmp_path)
    assert_one_line_error(proc, 2, ["--gravity", "MAX_GRAVITY = 10000 m/s^2"])
    assert "Warning" not in proc.stderr


def test_energy_with_no_structure_is_a_contradiction(capsys):
    argv = ["verify", "--model", "lagrange-euler", "--checks", "energy", "--no-structure", "--samples", "5"]
    check_refusal(*run(capsys, *argv), "--checks energy with --no-structure: contradictory")


@pytest.mark.parametrize("name", ["closed-form", "paper"])
def test_the_papers_micro_gravity_models_with_gravity_are_refused_with_the_reason(capsys, name):
    check_refusal(
        *run(capsys, "verify", "--model", name, "--gravity", "0,0,-9.81", "--samples", "5"),
        f"{name} models the paper's arm in micro-gravity (no gravity terms)",
    )
    assert run(capsys, "verify", "--model", name, "--gravity", "0,0,0", "--samples", "5")[0] in (0, 1)


def test_unknown_model_message_is_sentences(capsys):
    code, out, err = run(capsys, "verify", "--model", "zzz", "--samples", "5")
    check_refusal(code, out, err, "(paper, closed-form, lagrange-euler). For your own model give")
    code, out, err = run(capsys, "verify", "--model", "clsed-form", "--samples", "5")
    check_refusal(code, out, err, "did you mean closed-form? For your own model give")


def test_a_model_changing_the_working_folder_does_not_move_the_report(tmp_path):
    from .hostile import run_cli

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    work = tmp_path / "work"
    work.mkdir()
    (work / "chdir_model.py").write_text(textwrap.dedent(CHDIR_MODEL.format(target=str(elsewhere))))
    proc = run_cli(["verify", "--model", "chdir_model.py:tau", "--samples", "20", "--report", "rep.md"], cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert (work / "rep.md").read_text().startswith("# Dynamics verification")
    assert list(elsewhere.iterdir()) == []


def test_a_urdf_with_a_negative_principal_moment_is_refused_not_failed(tmp_path):
    from spacearm_pin.model.urdf_file import default_urdf_path

    from .hostile import assert_one_line_error, run_cli

    text = default_urdf_path().read_text()
    at = text.index('izz="', text.index('<link name="link1">'))
    end = text.index('"', at + 5)
    (tmp_path / "neg.urdf").write_text(text[:at] + 'izz="-5000' + text[end:])
    proc = run_cli(["verify", "--model", "lagrange-euler", "--urdf", "neg.urdf", "--report", "r.md"], cwd=tmp_path)
    assert_one_line_error(
        proc, 2, ["link link1: inertia has a negative principal moment -5000 kg m^2", "nothing to verify against"]
    )
    assert "Warning" not in proc.stderr and not (tmp_path / "r.md").exists()


def test_the_help_states_the_limits(capsys):
    from spacearm_pin.verify.limits import MAX_GRAVITY, MAX_SAMPLES

    with pytest.raises(SystemExit):
        main(["verify", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"at most {MAX_SAMPLES}" in text and f"magnitude <= {MAX_GRAVITY:g}" in text
