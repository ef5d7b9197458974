r"""Eq. (7) as printed, as it should read, and their difference, in the paper's notation.

The printed equation is the paper's LaTeX (copied from the full text, as in
``tests/data/paper_eqs_6_8.tex``). The corrected equation and the difference are written here
in the paper's notation (I_2 = I_{2yy}, I_3 = I_{3yy}: the README's reading of the scalar I_i),
term by term, and every one of them is *checked before it is shown*: each LaTeX line is read
back with the LaTeX model reader (:func:`~spacearm_pin.verify.latex_model.latex_expressions`)
and the sums are compared exactly with ``spacearm derive``'s tau2
(:func:`~spacearm_pin.symbolic.derive.derive`, itself checked against Pinocchio):
``corrected - derived = 0`` and ``printed + difference - derived = 0`` after
:func:`~spacearm_pin.symbolic.derive.canonical`. Should either fail, the page shows derive's own
tau2 and the raw difference instead (``"checked": false`` says so).

:func:`render_png` draws the three with matplotlib's mathtext (no TeX, no network): a PNG the
HTML page embeds like every figure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: Eq. (7) as printed (the right-hand side), from the paper's full text.
PRINTED = (
    r"(I_{2} + m_{2}l_{2c}^{2} + m_{3}l_{2}^{2} + m_{3}l_{2}l_{3c}c_{3})\ddot{\theta}_{2} + (I_{3} + m_{3}l_{3c}^{2} + "
    r"m_{3}l_{2}l_{3c}c_{3})\ddot{\theta}_{23} - m_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{2}\dot{\theta}_{3} - "
    r"m_{3}\dot{\theta}_{23}\dot{\theta}_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{2}\dot{\theta}_{3} + m_{2}(l_{1} + "
    r"l_{2c}c_{2})\dot{\theta}_{1}^{2}l_{2c}s_{2} + m_{3}(l_{1} + l_{2c}c_{2} + l_{3c}c_{23})\dot{\theta}_{1}^{2}"
    r"l_{3c}s_{23}"
)
#: The corrected eq. (7), one term a line (the first sign of each line is its own).
CORRECTED = (
    r"(I_{2} + m_{2}l_{2c}^{2} + m_{3}l_{2}^{2} + m_{3}l_{2}l_{3c}c_{3})\ddot{\theta}_{2}",
    r"+ (I_{3} + m_{3}l_{3c}^{2} + m_{3}l_{2}l_{3c}c_{3})\ddot{\theta}_{23}",
    r"- 2m_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{2}\dot{\theta}_{3} - m_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{3}^{2}",
    r"+ m_{2}(l_{1} + l_{2c}c_{2})l_{2c}s_{2}\dot{\theta}_{1}^{2}",
    r"+ m_{3}(l_{1} + l_{2}c_{2} + l_{3c}c_{23})(l_{2}s_{2} + l_{3c}s_{23})\dot{\theta}_{1}^{2}",
    r"+ ((I_{2zz} - I_{2xx})s_{2}c_{2} + (I_{3zz} - I_{3xx})s_{23}c_{23})\dot{\theta}_{1}^{2}",
)
#: Corrected minus printed, term by term, with what each term repairs.
DIFFERENCE = (
    (r"- m_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{2}\dot{\theta}_{3}", "the Coriolis term's factor 2"),
    (r"- m_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{3}^{2}", "the missing centrifugal term of joint 3"),
    (
        r"+ m_{3}\dot{\theta}_{23}\dot{\theta}_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{2}\dot{\theta}_{3}",
        "removes the printed term of 4th order in the rates",
    ),
    (r"+ m_{3}(l_{2} - l_{2c})c_{2}l_{3c}s_{23}\dot{\theta}_{1}^{2}", "l_2 where the print has l_2c"),
    (r"+ m_{3}(l_{1} + l_{2}c_{2} + l_{3c}c_{23})l_{2}s_{2}\dot{\theta}_{1}^{2}", "the missing l_2 s_2 part"),
    (
        r"+ ((I_{2zz} - I_{2xx})s_{2}c_{2} + (I_{3zz} - I_{3xx})s_{23}c_{23})\dot{\theta}_{1}^{2}",
        "table 2's tensor instead of one scalar I_i",
    ),
)


def _tau2(rhs: str, robot: Any) -> Any:
    """tau2 of a right-hand side in LaTeX, read as a model would be (the default symbol map)."""
    from ..verify.latex_model import latex_expressions

    text = rf"\begin{{align}} \tau_1 &= 0 \\ \tau_2 &= {rhs} \\ \tau_3 &= 0 \end{{align}}"
    return latex_expressions(text, "eq. (7)", robot)[1]


def eq7_correction(robot: Any) -> dict[str, Any]:
    """The printed, corrected and difference LaTeX of eq. (7), checked against ``derive``.

    Args:
        robot: the paper's arm (:class:`~spacearm_pin.model.robot.Robot`).

    Returns:
        ``printed``, ``corrected`` and ``difference`` (LaTeX, one term a line, each a list of
        strings), ``difference_notes`` (what each difference term repairs), ``checked`` (True when
        both identities hold exactly) and ``source`` (how the corrected equation was obtained).
    """
    import sympy as sp

    from ..symbolic.canonical import canonical
    from ..symbolic.codegen import latex_parameter
    from ..symbolic.derive import derive

    derived = derive(robot).tau[1]
    printed = _tau2(PRINTED, robot)
    corrected = _tau2(" ".join(CORRECTED), robot)
    difference = _tau2(" ".join(t for t, _ in DIFFERENCE), robot)
    checked = canonical(corrected - derived) == 0 and canonical(printed + difference - derived) == 0
    out: dict[str, Any] = {
        "printed": [PRINTED],
        "checked": bool(checked),
        "source": "spacearm derive's tau2, symbolic in the arm's parameters; the paper-style form checked equal to it",
    }
    if checked:
        out |= {"corrected": list(CORRECTED), "difference": [t for t, _ in DIFFERENCE]}
        out["difference_notes"] = [note for _, note in DIFFERENCE]
        return out
    names = {s: latex_parameter(str(s)) for s in derived.free_symbols if not str(s).startswith("q")}
    for i in (1, 2, 3):
        names[sp.Symbol(f"q{i}", real=True)] = rf"\theta_{{{i}}}"
        names[sp.Symbol(f"qd{i}", real=True)] = rf"\dot{{\theta}}_{{{i}}}"
        names[sp.Symbol(f"qdd{i}", real=True)] = rf"\ddot{{\theta}}_{{{i}}}"
    out |= {
        "corrected": [sp.latex(derived, symbol_names=names)],
        "difference": [sp.latex(sp.expand(derived - printed), symbol_names=names)],
        "difference_notes": [],
        "source": "spacearm derive (tau2), its own form: the paper-style form did not check",
    }
    return out


def markdown(found: dict[str, Any]) -> list[str]:
    """Lines of ``report.md``: the three equations as LaTeX display math."""
    lines = ["", "Eq. (7) as printed:", "", "$$", r"\tau_2 = " + " ".join(found["printed"]), "$$"]
    lines += ["", f"Corrected ({found['source']}; I_2 = I_{{2yy}}, I_3 = I_{{3yy}}, the README's reading of the scalar "
              "I_i):", "", "$$", r"\tau_2 = " + " ".join(found["corrected"]), "$$"]  # fmt: skip
    lines += ["", "Corrected minus printed:", "", "$$", r"\Delta\tau_2 = " + " ".join(found["difference"]), "$$"]
    if found["difference_notes"]:
        lines += ["", "Term by term: " + "; ".join(found["difference_notes"]) + "."]
    return lines


def _wrapped(first: str, terms: list[str], width: int = 95) -> list[str]:
    """Display lines of at most about ``width`` characters of LaTeX, starting with ``first``."""
    import re

    pieces: list[str] = []
    for term in terms:  # split long terms at top-level + and - (outside parentheses)
        depth, start = 0, 0
        for i, ch in enumerate(term):
            depth += ch in "({"
            depth -= ch in ")}"
            if ch in "+-" and depth == 0 and i > 0 and term[i - 1] == " ":
                pieces.append(term[start:i].strip())
                start = i
        pieces.append(term[start:].strip())
    lines, current = [], first
    for piece in (p for p in pieces if p):
        if len(re.sub(r"\\[a-z]+|[{}_^]", "", current + piece)) > width and current.strip() != first.strip():
            lines.append(current)
            current = r"\quad " + piece
        else:
            current += " " + piece
    lines.append(current)
    return lines


def render_png(found: dict[str, Any], path: Path) -> None:
    """Draw the three equations with matplotlib's mathtext into the PNG ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    blocks = [
        ("eq. (7) as printed", _wrapped(r"\tau_2 =", found["printed"])),
        ("corrected (checked against spacearm derive)", _wrapped(r"\tau_2 =", found["corrected"])),
        ("corrected minus printed", _wrapped(r"\Delta\tau_2 =", found["difference"])),
    ]
    rows = sum(len(lines) + 1.5 for _, lines in blocks)
    fig = plt.figure(figsize=(13, 0.42 * rows + 0.3))
    y, step = 1.0 - 0.2 / (0.42 * rows + 0.3), 1.0 / (rows + 0.8)
    for k, (title, lines) in enumerate(blocks):
        y -= 0.5 * step if k else 0.0
        fig.text(0.01, y, title, fontsize=12, fontweight="bold", va="top")
        y -= step
        for line in lines:
            fig.text(0.03, y, f"${line}$", fontsize=13, va="top")
            y -= step
    from ..atomic import write_atomic

    try:  # as every figure: a temporary file renamed into place, an OSError said as an OutputError
        write_atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    finally:
        plt.close(fig)
