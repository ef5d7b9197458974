"""``--model tau.m`` run by GNU Octave: the same verdicts as the same model in Python; bad files one line.

The Octave files are written by the test from the arm's correct equations (the independent
Lagrangian of :mod:`tests.test_model_formats_sympy`) with SymPy's Octave printer: one per state
(column vectors), one vectorised over rows. Tests that need Octave skip only when it is not
installed, saying how to install it.
"""

from __future__ import annotations

import os
import shutil

import pytest
import sympy as sp

from .refusals import refused
from .test_model_formats_sympy import PARAMS, SLIP, correct_arm_tau, python_source, same_verdicts, verify_json

needs_octave = pytest.mark.skipif(
    shutil.which("octave") is None, reason="GNU Octave is not installed: apt-get install octave"
)


def octave_source(name: str, tau: list[sp.Expr], *, vectorised: bool, slip: bool = False, prints: bool = False) -> str:
    """An Octave function file ``tau = name(q, qd, qdd)`` of the arm's equations."""
    from spacearm_pin.symbolic.symbols import robot_parameters

    values = robot_parameters(None)
    exprs = list(tau)
    if slip:
        exprs[1] = exprs[1] + sp.sympify(SLIP)
    lines = [f"function tau = {name}(q, qd, qdd)"]
    if prints:
        lines.append("  printf('the model prints this\\n');")
    for i in range(3):
        col = f"(:, {i + 1})" if vectorised else f"({i + 1})"
        lines += [f"  q{i + 1} = q{col};", f"  qd{i + 1} = qd{col};", f"  qdd{i + 1} = qdd{col};"]
    lines += [f"  {p} = {values[p]!r};" for p in PARAMS.split() if p in values]
    rows = [sp.octave_code(e) for e in exprs]  # elementwise operators: works per state and per row
    lines.append(f"  tau = [{', '.join(rows)}];" if vectorised else f"  tau = [{'; '.join(rows)}];")
    lines.append("end")
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def arm_tau():
    return correct_arm_tau()


#: The energy check integrates motions: about 1800 model calls of ~10 ms each through Octave.
FAST_CHECKS = ("--checks", "joints,diagnosis,structure")


def compare_with_python(capsys, tmp_path, arm_tau, slip, checks, forms):
    py = tmp_path / "arm_py.py"
    py.write_text(python_source(arm_tau, slip))
    code_py, ref, _ = verify_json(capsys, "--model", f"{py}:tau", *checks)
    assert code_py == (1 if slip else 0)
    for name, vectorised in forms:
        path = tmp_path / f"{name}.m"
        path.write_text(octave_source(name, arm_tau, vectorised=vectorised, slip=slip, prints=True))
        code, got, err = verify_json(capsys, "--model", str(path), *checks)
        assert code == code_py, (name, err)
        same_verdicts(got, ref)
        assert "the model prints this" in err  # on stderr, the JSON on stdout parsed above


@needs_octave
@pytest.mark.parametrize("slip", [False, True])
def test_octave_model_gives_the_python_models_verdicts(capsys, tmp_path, arm_tau, slip):
    # the per-state form is checked against Pinocchio below, and in the slow test like this one
    compare_with_python(capsys, tmp_path, arm_tau, slip, FAST_CHECKS, [("arm_by_rows", True)])


@pytest.mark.slow
@needs_octave
@pytest.mark.parametrize("slip", [False, True])
def test_octave_model_gives_the_python_models_verdicts_with_every_check(capsys, tmp_path, arm_tau, slip):
    compare_with_python(capsys, tmp_path, arm_tau, slip, (), [("arm_by_rows", True), ("arm_by_state", False)])


@needs_octave
def test_octave_runs_once_per_batch_and_finds_the_mode(tmp_path, arm_tau):
    import numpy as np

    from spacearm_pin.model.batch import BatchRnea
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.verify.octave_model import OctaveModel

    robot = load_robot(with_visuals=False)
    gen = np.random.default_rng(7)
    q, qd, qdd = (gen.uniform(-1, 1, size=(400, 3)) for _ in range(3))
    reference = BatchRnea(robot.model)(q, qd, qdd)
    for name, vectorised, mode in (("by_rows", True, "batch"), ("by_state", False, "loop")):
        path = tmp_path / f"{name}.m"
        path.write_text(octave_source(name, arm_tau, vectorised=vectorised))
        model = OctaveModel(str(path), 3)
        try:
            out = model.inverse_dynamics(q, qd, qdd)
            assert model.calls == 1 and model.mode == mode
            assert np.max(np.abs(out - reference)) < 1e-9 * np.max(np.abs(reference))
        finally:
            model.close()




@needs_octave
@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("x = 1;\n", ("is a script, not a function",)),
        ("function tau = bad(q, qd, qdd)\n  tau = (q + ;\nend\n", ("parse error",)),
        ("function tau = bad(q, qd)\n  tau = q;\nend\n", ("takes 2 arguments",)),
        ("function tau = bad(q, qd, qdd)\n  error('derivation not finished');\nend\n", ("derivation not finished",)),
        ("function tau = bad(q, qd, qdd)\n  tau = [1; 2];\nend\n", ("expected 3 numbers",)),
    ],
)
def test_bad_octave_files_are_refused(capsys, tmp_path, text, fragments):
    path = tmp_path / "bad.m"
    path.write_text(text)
    refused(capsys, ["verify", "--model", str(path), "--samples", "20"], *fragments)


def test_missing_octave_is_one_line_naming_the_package(capsys, tmp_path, monkeypatch):
    path = tmp_path / "tau.m"
    path.write_text("function tau = tau(q, qd, qdd)\n  tau = q;\nend\n")
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    refused(capsys, ["verify", "--model", str(path)], "GNU Octave is not installed", "apt-get install octave")


def test_missing_file_and_bad_name(capsys, tmp_path):
    if shutil.which("octave") is None:
        pytest.skip("GNU Octave is not installed: apt-get install octave")
    refused(capsys, ["verify", "--model", str(tmp_path / "nope.m")], "file not found")
    bad = tmp_path / "my-tau.m"
    bad.write_text("function tau = f(q, qd, qdd)\n  tau = q;\nend\n")
    refused(capsys, ["verify", "--model", str(bad)], "not a valid name")


@needs_octave
def test_no_octave_process_or_folder_is_left_behind(tmp_path, arm_tau):
    import tempfile

    from spacearm_pin.verify.octave_model import OctaveModel

    path = tmp_path / "by_rows.m"
    path.write_text(octave_source("by_rows", arm_tau, vectorised=True))
    model = OctaveModel(str(path), 3)
    model.start()
    session = model._session
    assert session is not None
    pid, work = session.process.pid, session.work
    assert os.path.isdir(work) and work.startswith(tempfile.gettempdir())
    model.close()
    assert session.process.poll() is not None and not os.path.exists(work)
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


@needs_octave
def test_a_hanging_function_is_bounded_by_the_timeout(tmp_path, monkeypatch):
    import numpy as np

    from spacearm_pin.verify import octave_model
    from spacearm_pin.verify.models import ModelError

    path = tmp_path / "slow.m"
    path.write_text("function tau = slow(q, qd, qdd)\n  pause(30);\n  tau = q;\nend\n")
    monkeypatch.setattr(octave_model, "CALL_TIMEOUT", 1.0)
    monkeypatch.setattr(octave_model, "TIMEOUT_PER_STATE", 0.0)
    model = octave_model.OctaveModel(str(path), 3)
    model.start()
    process = model._session.process
    zeros = np.zeros((2, 3))
    with pytest.raises(ModelError, match="no answer within 1 s"):
        model.inverse_dynamics(zeros, zeros, zeros)
    assert process.poll() is not None  # the hanging Octave was ended
