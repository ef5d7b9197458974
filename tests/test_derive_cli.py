"""``spacearm derive`` on the command line: formats, their use by verify and Octave, bad input, the check."""

from __future__ import annotations

import runpy
import shutil
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from spacearm_pin.cli import main
from spacearm_pin.model.robot import load_robot


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _states(n, count=25, seed=3):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, size=(3, count, n))


def _rnea(robot, q, qd, qdd):
    data = robot.model.createData()
    return np.array([pin.rnea(robot.model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])


def test_python_file_passes_verify(capsys, tmp_path):
    out = tmp_path / "arm_tau.py"
    code, stdout, _ = run(capsys, "derive", "--format", "python", "--out", str(out))
    assert code == 0 and stdout == ""
    namespace = runpy.run_path(str(out))
    assert namespace["tau"].batched is True
    code, stdout, _ = run(capsys, "verify", "--model", f"{out}:tau", "--samples", "100")
    assert code == 0 and stdout.startswith("PASS")


def test_text_and_latex_in_the_papers_notation(capsys):
    code, text, _ = run(capsys, "derive", "--joint", "2")
    assert code == 0
    assert "τ2 = " in text and "τ1 = " not in text and "sin(θ3)" in text and "θ̇2·θ̇3" in text
    assert "(-2*l2*l3c*m3*sin(θ3))·θ̇2·θ̇3" in text
    code, tex, _ = run(capsys, "derive", "--format", "latex")
    assert code == 0 and tex.count(r"\begin{align}") == 1 and tex.count(r"\end{align}") == 1
    assert r"\ddot{\theta}_{1}" in tex and "l_{3c}" in tex and r"\tau_{3}" in tex


def test_sympy_source_rebuilds_the_expressions(capsys, tmp_path):
    out = tmp_path / "arm_sympy.py"
    code, _, _ = run(capsys, "derive", "--format", "sympy", "--out", str(out))
    assert code == 0
    text = out.read_text()
    assert "pickle" not in text
    namespace = runpy.run_path(str(out))
    tau, params = namespace["tau"], namespace["PARAMETERS"]
    assert set(s.name for s in params) >= {"m1", "l2", "l3c", "I2yy"}
    robot = load_robot(with_visuals=False)
    q, qd, qdd = _states(3, 5)
    for k in range(5):
        subs = dict(params)
        for i in range(3):
            subs[namespace[f"q{i + 1}"]] = q[k, i]
            subs[namespace[f"qd{i + 1}"]] = qd[k, i]
            subs[namespace[f"qdd{i + 1}"]] = qdd[k, i]
        mine = np.array([float(sp.N(t.xreplace(subs))) for t in tau])
        assert np.allclose(mine, _rnea(robot, q[k : k + 1], qd[k : k + 1], qdd[k : k + 1])[0], rtol=1e-10, atol=1e-9)


@pytest.mark.skipif(shutil.which("octave") is None, reason="GNU Octave is not installed (Debian package octave)")
def test_matlab_file_in_octave_equals_pinocchio(capsys, tmp_path, write_urdf):
    from .test_derive_pinocchio import BRANCHED

    urdf = write_urdf(BRANCHED)
    out = tmp_path / "tau_branched.m"
    code, _, _ = run(capsys, "derive", "--urdf", str(urdf), "--gravity", "0,0,-9.81", "--out", str(out))
    assert code == 0 and out.read_text().startswith("function tau = tau_branched(q, qd, qdd)")
    q, qd, qdd = _states(3)
    for name, values in (("q", q), ("qd", qd), ("qdd", qdd)):
        np.savetxt(tmp_path / f"{name}.txt", values, fmt="%.17g")
    script = (
        f"cd('{tmp_path}'); q = load('q.txt'); qd = load('qd.txt'); qdd = load('qdd.txt'); "
        "t = tau_branched(q, qd, qdd); save('-ascii', '-double', 'tau.txt', 't');"
    )
    subprocess.run(["octave", "--no-gui", "--quiet", "--eval", script], check=True, timeout=120, capture_output=True)
    mine = np.loadtxt(tmp_path / "tau.txt").reshape(len(q), 3)
    robot = load_robot(urdf, with_visuals=False, gravity=(0, 0, -9.81))
    configs = [np.array([np.cos(a[0]), np.sin(a[0]), a[1], a[2]]) for a in q]  # the turret is continuous
    ref = _rnea(robot, configs, qd, qdd)
    assert np.allclose(mine, ref, rtol=1e-10, atol=1e-9)


def test_bad_inputs_are_one_line_exit_2(capsys, tmp_path):
    cases = [
        (["derive", "--joint", "4"], "--joint 4"),
        (["derive", "--robot", "xarm7"], "at most 6"),
        (["derive", "--robot", "kinova", "--out", str(tmp_path / "kinova.py")], "use --numbers (estimated"),
        (["derive", "--gravity", "0,0"], "--gravity"),
        (["derive", "--out", str(tmp_path / "missing" / "x.py")], "missing"),
        (["derive", "--base-mass", "100"], "--base floating"),
        (["derive", "--format", "matlab", "--out", str(tmp_path / "bad-name.m")], "identifier"),
    ]
    for argv, expected in cases:
        code, out, err = run(capsys, *argv)
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, (argv, err)
        assert err.startswith("spacearm: error: ") and expected in err, (argv, err)
    # and in a process of its own: no traceback
    result = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", "derive", "--joint", "0"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert not (tmp_path / "missing").exists() and not (tmp_path / "bad-name.m").exists()
    assert not (tmp_path / "kinova.py").exists()


def test_a_failed_check_is_an_internal_error_and_writes_nothing(capsys, tmp_path, monkeypatch):
    from spacearm_pin.symbolic import derive as derive_module

    real = derive_module._velocity_terms
    monkeypatch.setattr(
        derive_module, "_velocity_terms", lambda m, q: tuple({k: 2 * c for k, c in row.items()} for row in real(m, q))
    )
    out = tmp_path / "tau.py"
    code, stdout, err = run(capsys, "derive", "--out", str(out))
    assert code == 3 and stdout == "" and not out.exists()
    assert "internal error" in err and "bug" in err and len(err.strip().splitlines()) == 1
