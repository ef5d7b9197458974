"""``spacearm derive``'s SymPy, LaTeX and MATLAB outputs pass ``spacearm verify`` through the format readers (slow)."""

from __future__ import annotations

import json
import shutil

import pytest

from spacearm_pin.cli import main


@pytest.mark.slow
@pytest.mark.parametrize(("fmt", "name", "suffix"), [("sympy", "arm.py", ":tau"), ("latex", "arm.tex", ""),
                                                     ("matlab", "tau_model.m", "")])  # fmt: skip
def test_derived_equations_pass_in_every_format(capsys, tmp_path, fmt, name, suffix):
    if fmt == "matlab" and shutil.which("octave") is None:
        pytest.skip("GNU Octave is not installed: apt-get install octave")
    path = tmp_path / name
    assert main(["derive", "--format", fmt, "--out", str(path)]) == 0
    capsys.readouterr()
    code = main(["verify", "--json", "--model", f"{path}{suffix}", "--checks", "joints,diagnosis,structure"])
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert code == 0 and data["pass"] is True, err
    if fmt == "latex":  # the paper's notation, read back into the robot's symbols
        assert "\\dot{\\theta}_{2}" in path.read_text()
