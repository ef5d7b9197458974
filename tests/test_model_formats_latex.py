"""``--model eqs.tex``: the paper's eqs. (6)-(8) as typeset give ``--model paper``'s verdicts; text steps; errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from spacearm_pin.cli import main
from spacearm_pin.verify.latex_text import LatexModelError, equations_from_latex, tokenize

from .refusals import refused

FIXTURE = Path(__file__).parent / "data" / "paper_eqs_6_8.tex"


def run_json(capsys, *argv):
    code = main(["verify", "--json", *argv])
    out, err = capsys.readouterr()
    return code, json.loads(out), err


def test_the_papers_latex_gives_the_builtin_papers_verdicts(capsys):
    code_paper, paper, _ = run_json(capsys, "--model", "paper")
    code_tex, tex, _ = run_json(capsys, "--model", str(FIXTURE))
    assert code_paper == code_tex == 1 and paper["pass"] is tex["pass"] is False
    assert paper["samples"] == tex["samples"] and paper["seed"] == tex["seed"]
    for a, b in zip(paper["per_joint"], tex["per_joint"], strict=True):
        assert a["ok"] == b["ok"] is False, a["joint"]  # (6), (8) fail on the scalar I, (7) for real
        assert a["scale"] == pytest.approx(b["scale"], rel=1e-12)
        tol = 1e-9 * a["scale"] + 1e-9
        for key in ("inertial_max_abs", "velocity_max_abs", "nonseparable_max_abs"):
            assert abs(a[key] - b[key]) <= tol, (a["joint"], key, a[key], b[key])
        if a["velocity_max_abs"] > tol:  # a real error: found at the same state
            assert a["velocity_worst_state"]["index"] == b["velocity_worst_state"]["index"]
    assert tex["per_joint"][1]["velocity_max_abs"] > 1e3  # eq. (7): off by 1.8e3 N m
    statuses = [(s["name"], s["status"]) for s in paper["structural"]]
    assert statuses == [(s["name"], s["status"]) for s in tex["structural"]]


def test_equations_are_found_in_displays_and_environments():
    text = r"""
    % \tau_9 = 1 in a comment is ignored
    Some prose with $x = 1$ inline.
    \begin{align*}
      \tau_1 &= \frac{d}{dt}\left(\frac{\partial T}{\partial \dot\theta_1}\right) = a + b \nonumber \\
             &\quad + c \label{eq:one} \\
      \tau_{2} &= \left[ d \right] e \tag{7}
    \end{align*}
    \[ \tau_3 = f \cdot g\,. \]
    """
    found = equations_from_latex(text, "x.tex")
    assert [e.joint for e in found] == [1, 2, 3]
    assert " ".join(found[0].rhs.split()) == "a + b + c"  # the last side of the chain, continued
    assert found[1].rhs.strip() == r"\left[ d \right] e"
    assert found[2].rhs.strip() == r"f \cdot g"
    assert found[1].line == 7


@pytest.mark.parametrize(
    ("latex", "text", "names"),
    [
        (r"\dot{\theta}_{23}", "(X_{0})", [r"\dot\theta_23"]),
        (r"\ddot\theta_2", "(X_{0})", [r"\ddot\theta_2"]),
        (r"\dot{\theta_1}^{2}", "(X_{0}) ^{2}", [r"\dot\theta_1"]),
        (r"m_3 l_{3c}{}^2", "(X_{0}) (X_{1}) ^2", ["m_3", "l_3c"]),
        (r"\left[ ab \right]", "( (X_{0}) (X_{1}) )", ["a", "b"]),
        (r"2 s_{23} \cdot c_2", r"2 (X_{0}) \cdot (X_{1})", ["s_23", "c_2"]),
        (r"\sin\theta_2", r"\sin (X_{0})", [r"\theta_2"]),
        (r"x*y", r"(X_{0}) \cdot (X_{1})", ["x", "y"]),
    ],
)
def test_tokenize_normalises_quantities(latex, text, names):
    got, got_names = tokenize(latex, "x.tex", 1)
    assert " ".join(got.split()) == " ".join(text.split())
    assert got_names == names


def test_tokenize_refuses_unknown_commands():
    with pytest.raises(LatexModelError, match=r"unsupported LaTeX command \\partial"):
        tokenize(r"\partial T", "x.tex", 3)


THREE = r"$$\tau_1 = {a}$$ $$\tau_2 = {b}$$ $$\tau_3 = {c}$$"


@pytest.mark.parametrize(
    ("a", "fragments"),
    [
        (r"k_1 \ddot\theta_1 + g", ("unknown LaTeX names k_1, g", "--symbols map.toml")),
        (r"(m_1 \ddot\theta_1", ("line 1", "cannot be parsed")),
        (r"\mathrm{d} m_1", ("unsupported LaTeX command \\mathrm",)),
    ],
)
def test_bad_latex_is_refused(capsys, tmp_path, a, fragments):
    path = tmp_path / "eqs.tex"
    path.write_text(THREE.replace("{a}", a).replace("{b}", "0").replace("{c}", "0"))
    refused(capsys, ["verify", "--model", str(path)], *fragments)


def test_missing_or_duplicate_equations_and_files(capsys, tmp_path):
    path = tmp_path / "eqs.tex"
    path.write_text(r"$$\tau_1 = 0$$ $$\tau_3 = 0$$")
    refused(capsys, ["verify", "--model", str(path)], "no equation for \\tau_2")
    path.write_text(r"$$\tau_1 = 0$$ $$\tau_1 = 1$$ $$\tau_2 = 0$$ $$\tau_3 = 0$$")
    refused(capsys, ["verify", "--model", str(path)], "a second equation for \\tau_1")
    path.write_text("no math here")
    refused(capsys, ["verify", "--model", str(path)], "no equation \\tau_i = ... found")
    refused(capsys, ["verify", "--model", str(tmp_path / "nope.tex")], "file not found")


def test_a_symbol_map_adds_names_and_changes_readings(capsys, tmp_path):
    path = tmp_path / "eqs.tex"
    # tau_1 = (I_1 + k) qdd1 with k the rest of M11 at q = 0 is not the arm: only the map's effect is checked
    path.write_text(THREE.replace("{a}", r"J \ddot q_1").replace("{b}", "0").replace("{c}", "0"))
    refused(capsys, ["verify", "--model", str(path)], "unknown LaTeX names J")
    good = tmp_path / "map.toml"
    good.write_text("'J' = \"I1zz + m1*l1c**2\"\n'\\omega' = 2.5\n")
    code, data, _ = run_json(capsys, "--model", str(path), "--symbols", str(good), "--checks", "joints")
    assert code == 1 and data["per_joint"][0]["inertial_max_abs"] > 0  # read, evaluated, compared
    bad = tmp_path / "bad.toml"
    bad.write_text("'J' = [1, 2]\n")
    refused(capsys, ["verify", "--model", str(path), "--symbols", str(bad)], "expected SymPy text")
    bad.write_text("'J K' = \"m1\"\n")
    refused(capsys, ["verify", "--model", str(path), "--symbols", str(bad)], "is not one LaTeX quantity")
    bad.write_text("J = = 1\n")
    refused(capsys, ["verify", "--model", str(path), "--symbols", str(bad)], "not valid TOML")


def test_the_default_scalar_inertia_reading_is_the_readmes(tmp_path):
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.verify.latex_model import latex_model

    path = tmp_path / "eqs.tex"
    path.write_text(THREE.replace("{a}", r"I_1 \ddot\theta_1").replace("{b}", r"I_2").replace("{c}", r"I_3 + l_{3c}"))
    model = latex_model(str(path), load_robot(with_visuals=False))
    assert [str(e) for e in model.sympy_tau] == ["I1zz*qdd1", "I2yy", "I3yy + l3c"]


def test_a_sum_is_cut_into_its_terms_outside_groups_and_after_operands_only():
    from spacearm_pin.verify.latex_model import top_level_terms

    assert top_level_terms(r"a + b c - \frac{d - e}{f}") == ["a ", r"+ b c ", r"- \frac{d - e}{f}"]
    assert top_level_terms(r"-a \cdot -b + x^-1 - (c + d)") == [r"-a \cdot -b ", "+ x^-1 ", "- (c + d)"]
    assert top_level_terms("x_{-1}") == ["x_{-1}"]
    for text in (r"a + b c - \frac{d - e}{f}", r"-a \cdot -b + x^-1 - (c + d)", "x_{-1}"):
        assert "".join(top_level_terms(text)) == text


@pytest.mark.parametrize(
    "text",
    [  # every one but the third is read term by term (|x - y| is cut open: the whole is parsed)
        r"m_{3} l_{2} s_{3} \dot{\theta}_{2}^{2} - 2 m_{3} l_{2} s_{3} \dot{\theta}_{2} \dot{\theta}_{3} + I_{2zz}",
        r"\sin \theta_{1} - \cos(\theta_{2} - \theta_{3}) + \frac{a - b}{c + d} \cdot -e",
        r"a^{-2} - |x - y| + \left(p - q\right)^{2} - \sqrt{u - v}",
        r"-x + y",
    ],
)
def test_the_sum_of_the_parsed_terms_is_the_whole_parsed(text):
    """The term-by-term parse (a speed-up) against SymPy's parse of the whole right-hand side."""
    import sympy as sp
    from sympy.parsing.latex import parse_latex

    from spacearm_pin.verify.latex_model import _parse_terms

    tokens, _ = tokenize(text, "eq.tex", 1)  # as the model reader does: names in placeholders first
    whole = parse_latex(tokens, backend="antlr")
    by_terms = _parse_terms(tokens, parse_latex)
    if "|" in text:
        assert by_terms is None  # a term that does not parse alone: the whole text is parsed
    else:
        assert by_terms is not None and sp.simplify(by_terms - whole) == 0, (text, by_terms, whole)
