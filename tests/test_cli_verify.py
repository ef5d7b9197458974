"""``spacearm verify``: exit codes, JSON, Markdown report, user models, bad input."""

from __future__ import annotations

import json
import textwrap

import pytest
from cases import TREE_URDF

from spacearm_pin.cli import main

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


def _one_line(code, out, err, fragment):
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert fragment in err


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("nosuchmodule_xyz:f", "cannot import module nosuchmodule_xyz"),
        ("{file}:missing", "has no attribute 'missing'"),
        ("{file}:not_callable", "is not callable"),
        ("{file}:short", "returned shape (2,)"),
        ("{file}:boom", "raised RuntimeError: derivation not finished"),
        ("{file}:nan", "non-finite"),
        ("no_colon", "expected MODULE:FUNCTION"),
        ("/no/such/file.py:f", "not found"),
    ],
)
def test_bad_models(capsys, user_file, spec, fragment):
    _one_line(*run(capsys, "verify", "--model", spec.format(file=user_file), "--samples", "5"), fragment)


def test_bad_options_and_robots(capsys, write_urdf):
    _one_line(*run(capsys, "verify", "--model", "closed-form", "--samples", "0"), "--samples: 0 must be > 0")
    _one_line(*run(capsys, "verify", "--model", "closed-form", "--samples", "-3"), "must be > 0")
    _one_line(*run(capsys, "verify", "--model", "closed-form", "--robot", "ur5"), "3-DOF arm only")
    floating = TREE_URDF.replace('<joint name="d" type="revolute">', '<joint name="d" type="floating">')
    _one_line(
        *run(capsys, "verify", "--model", "lagrange-euler", "--urdf", str(write_urdf(floating))),
        "joint d has type 'floating'",
    )
    _one_line(*run(capsys, "verify", "--model", "closed-form", "--gravity", "0,0"), "expected 3 comma-separated")
    _one_line(*run(capsys, "verify", "--model", "closed-form", "--report", "/no/dir/r.md"), "does not exist")
