"""Findings of the second hostile-input pass over ``verify``'s model formats (SymPy, LaTeX, symbol maps).

Found by feeding hostile models to ``spacearm verify``: a LaTeX or SymPy power of a huge
exponent (``\\ddot\\theta_1^{99999999}``, ``10^{10^{10^{10}}}``) hung SymPy for ever (the
correction's polynomial degree, the lambdify's common subexpressions); a relation
(``\\theta_1 > 0``) was taken for a torque and gave a FAIL verdict instead of an input error;
a symbol map's value was handed to ``sympify``, which runs it as Python (``__import__("os")``
ran, then a traceback), a bare function name (``"sin"``) was a traceback too; a symbol map that
is a FIFO blocked the command (and ``/dev/zero`` was read until the memory ran out).
"""

from __future__ import annotations

import os

import pytest

from spacearm_pin.cli import main

from .hostile import assert_one_line_error, run_cli

THREE = r"$$\tau_1 = {a}$$ $$\tau_2 = \ddot\theta_2$$ $$\tau_3 = \ddot\theta_3$$"


def _one_line(capsys, argv, *fragments):
    capsys.readouterr()
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert err.count("\n") == 1 and err.startswith("spacearm: error: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


@pytest.mark.parametrize(
    ("a", "fragment"),
    [
        (r"\ddot\theta_1^{99999999}", r"power \ddot\theta_1**99999999"),
        (r"10^{10^{10^{10}}}", "power 10**(10**(10**10))"),
    ],
)
def test_a_latex_power_beyond_the_limit_is_one_line_not_a_hang(tmp_path, a, fragment):
    """Both hung (more than 150 s) in SymPy: run in a subprocess with a timeout, so that a regression fails."""
    path = tmp_path / "eqs.tex"
    path.write_text(THREE.replace("{a}", a))
    proc = run_cli(["verify", "--model", path], timeout=60)
    assert_one_line_error(proc, 2, ["line 1", "tau_1", fragment, "MAX_POWER = 100"])


def test_a_latex_relation_is_an_input_error_not_a_verdict(tmp_path, capsys):
    """``\\tau_1 = \\theta_1 > 0`` was evaluated as 0/1 torques: exit 1, a FAIL naming joint 1."""
    path = tmp_path / "eqs.tex"
    path.write_text(THREE.replace("{a}", r"\theta_1 > 0"))
    _one_line(capsys, ["verify", "--model", str(path)], "tau_1", "(StrictGreaterThan) is no expression")


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        ("TAU = [q1**1000, 0, 0]", "tau1: power q1**1000"),
        ("TAU = [sp.Eq(q1, 1), 0, 0]", "tau1: Eq(q1, 1) (Equality) is no expression"),
    ],
)
def test_a_sympy_model_of_a_huge_power_or_a_relation_is_one_line(tmp_path, capsys, body, fragment):
    path = tmp_path / "model.py"
    path.write_text(f"import sympy as sp\nq1 = sp.Symbol('q1')\n{body}\n")
    _one_line(capsys, ["verify", "--model", f"{path}:TAU"], fragment)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [('__import__("pathlib").Path("{marker}").touch()', "unexpected '__import__"),
     ('open("{marker}", "w")', "open(...) is not a function of the map"),
     ("q1.real", "unexpected '.real'"), ("", "empty text")],
)  # fmt: skip
def test_a_symbol_map_value_is_never_run_as_python(tmp_path, capsys, value, fragment):
    """sympify ran the map's text as Python: the marker file was created, then xreplace raised a traceback."""
    marker = tmp_path / "ran"
    tex = tmp_path / "eqs.tex"
    tex.write_text(THREE.replace("{a}", r"J \ddot\theta_1"))
    symbols = tmp_path / "map.toml"
    symbols.write_text(f"'J' = '{value.format(marker=marker)}'\n")
    _one_line(capsys, ["verify", "--model", str(tex), "--symbols", str(symbols)], "'J'", fragment)
    assert not marker.exists()


def test_a_symbol_map_value_that_is_a_function_is_one_line(tmp_path, capsys):
    """``'J' = "sin"`` is a SymPy function class, not a quantity: xreplace raised a traceback."""
    tex = tmp_path / "eqs.tex"
    tex.write_text(THREE.replace("{a}", r"J \ddot\theta_1"))
    symbols = tmp_path / "map.toml"
    symbols.write_text("'J' = \"sin\"\n")
    _one_line(capsys, ["verify", "--model", str(tex), "--symbols", str(symbols)], "J = 'sin' is not a quantity")


def test_a_symbol_map_that_is_a_fifo_is_one_line_not_a_hang(tmp_path):
    tex = tmp_path / "eqs.tex"
    tex.write_text(THREE.replace("{a}", r"\ddot\theta_1"))
    os.mkfifo(tmp_path / "map.toml")
    proc = run_cli(["verify", "--model", tex, "--symbols", tmp_path / "map.toml"], timeout=60)
    assert_one_line_error(proc, 2, ["map.toml", "is not a regular file (a FIFO)", "expected a TOML file"])


def test_a_latex_model_that_is_a_fifo_is_one_line_not_a_hang(tmp_path):
    """``--model eqs.tex`` read a FIFO with read_text: blocked for ever."""
    os.mkfifo(tmp_path / "eqs.tex")
    proc = run_cli(["verify", "--model", tmp_path / "eqs.tex"], timeout=60)
    assert_one_line_error(proc, 2, ["eqs.tex", "is not a regular file (a FIFO), expected a .tex file"])


@pytest.mark.parametrize("suffix", ["", ":TAU"])
def test_a_python_model_that_is_a_fifo_or_folder_is_not_called_missing(tmp_path, capsys, suffix):
    """A FIFO or a folder named model.py was reported as "file model.py not found"."""
    os.mkfifo(tmp_path / "model.py")
    (tmp_path / "dir.py").mkdir()
    _one_line(capsys, ["verify", "--model", f"{tmp_path / 'model.py'}{suffix}"], "is not a regular file (a FIFO)")
    _one_line(capsys, ["verify", "--model", f"{tmp_path / 'dir.py'}{suffix}"], "dir.py: is a folder")
