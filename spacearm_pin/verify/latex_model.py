r"""A model typeset in LaTeX: ``--model eqs.tex [--symbols map.toml]``.

The file holds one equation ``\tau_i = ...`` per joint, as a paper prints them (the paper's
eqs. (6)-(8) are ``tests/data/paper_eqs_6_8.tex``). :mod:`.latex_text` finds the equations and
prepares their text, SymPy's LaTeX parser (``sympy.parsing.latex.parse_latex``, antlr
backend) reads each, :mod:`.latex_symbols` maps the LaTeX names to the robot's symbols, and
the result is a :class:`~.sympy_model.SymbolicModel` (its ``sympy_tau`` are the equations in
the robot's symbols).

Checks, each an error naming the file, the line and what was expected (exit 2): an equation
per joint ``1..nv``, each once; text the parser cannot read; a parse that lost a quantity (the
parser is asked to read every quantity as a placeholder, and each must come back); LaTeX names
that neither the defaults nor the map know (all listed at once).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from .latex_symbols import default_symbol, load_symbol_map
from .latex_text import Equation, LatexModelError, equations_from_latex, tokenize
from .sympy_model import MAX_LISTED, SymbolicModel, power_problem


def _read(path: str) -> str:
    from ..atomic import input_problem

    problem = input_problem(path)
    if problem is not None and problem != "file not found":  # a FIFO would block, /dev/zero fill the memory
        raise LatexModelError(path, f"{problem}, expected a .tex file")
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise LatexModelError(path, "file not found") from None
    except IsADirectoryError:
        raise LatexModelError(path, "is a folder, expected a .tex file") from None
    except UnicodeDecodeError:
        raise LatexModelError(path, "is not UTF-8 text") from None
    except OSError as exc:
        raise LatexModelError(path, f"cannot be read ({(exc.strerror or str(exc)).lower()})") from None


def _by_joint(path: str, equations: list[Equation], nv: int) -> list[Equation]:
    """One equation per joint 1..nv, in joint order."""
    found: dict[int, Equation] = {}
    for eq in equations:
        if not 1 <= eq.joint <= nv:
            raise LatexModelError(path, f"line {eq.line}: \\tau_{eq.joint}, but the robot has joints 1..{nv}")
        if eq.joint in found:
            raise LatexModelError(
                path,
                f"line {eq.line}: a second equation for \\tau_{eq.joint} (the first at line {found[eq.joint].line})",
            )
        found[eq.joint] = eq
    missing = [i for i in range(1, nv + 1) if i not in found]
    if missing:
        listed = ", ".join(f"\\tau_{i}" for i in missing)
        raise LatexModelError(path, f"no equation for {listed} (expected one \\tau_i = ... per joint, 1..{nv})")
    return [found[i] for i in range(1, nv + 1)]


#: A + or - that follows one of these (spaces aside) is a sign, not a sum: no split there.
_OPERATOR_BEFORE = re.compile(r"(\\cdot|\\times|\\div|\\pm|\\mp|[*/^_=+\-({\[])\s*$")


def top_level_terms(text: str) -> list[str]:
    r"""The terms of a sum in LaTeX: ``text`` cut before every + or - outside braces, brackets and parentheses.

    A sign that follows an operator (``a \cdot -b``, ``x^-1``) or starts the text stays in its
    term. Concatenated, the terms are ``text``.
    """
    terms, depth, start = [], 0, 0
    for i, char in enumerate(text):
        if char in "{([":
            depth += 1
        elif char in "})]":
            depth -= 1
        elif char in "+-" and depth == 0 and text[start:i].strip() and not _OPERATOR_BEFORE.search(text[start:i]):
            terms.append(text[start:i])
            start = i
    terms.append(text[start:])
    return terms


def _parse_terms(text: str, parse_latex: Any) -> Any:
    """The sum of the terms of ``text`` (:func:`top_level_terms`) parsed one by one, or ``None``.

    SymPy's antlr parser takes seconds on a long sum and far less on its terms (the reproduction's
    eq. (7) read-back 4 times faster). ``None`` when there is one term or a term does not parse
    alone: the whole text is then parsed, with its error.
    """
    import sympy as sp

    terms = top_level_terms(text)
    if len(terms) < 2:
        return None
    try:
        return sp.Add(*(parse_latex(term, backend="antlr") for term in terms))
    except Exception:  # a term that needs its neighbours: the parser decides on the whole
        return None


def _parse(path: str, eq: Equation) -> tuple[Any, list[str]]:
    """The right-hand side parsed, in placeholders ``X_{k}``, and the LaTeX name of each."""
    import sympy as sp

    text, names = tokenize(eq.rhs, path, eq.line)
    try:
        from sympy.parsing.latex import parse_latex

        expr = _parse_terms(text, parse_latex)
        if expr is None:
            expr = parse_latex(text, backend="antlr")
    except ImportError as exc:  # the antlr runtime is a dependency: a broken install
        raise LatexModelError(path, f"SymPy's LaTeX parser is unavailable ({exc}); pip install "
                              "'antlr4-python3-runtime==4.11.*'") from None  # fmt: skip
    except Exception as exc:  # LaTeXParsingError and the parser's own errors
        detail = " ".join(str(exc).split("\n")[0].split())
        for k, name in enumerate(names):  # the parser's message in the file's names
            detail = detail.replace(f"(X_{{{k}}})", name)
        shown = eq.rhs if len(eq.rhs) <= 60 else eq.rhs[:57] + "..."
        raise LatexModelError(
            path, f"line {eq.line}: \\tau_{eq.joint} = {shown} cannot be parsed (SymPy's LaTeX parser: {detail[:200]})"
        ) from None
    expected = {f"X_{{{k}}}" for k in range(len(names))}
    got = {str(s) for s in expr.free_symbols}
    functions = expr.atoms(sp.core.function.AppliedUndef)
    if got != expected or functions:
        lost = sorted(names[int(s[3:-1])] for s in expected - got)
        what = f"lost {', '.join(lost)}" if lost else "read something else"
        raise LatexModelError(
            path, f"line {eq.line}: \\tau_{eq.joint} is not read faithfully by the parser ({what}); put explicit "
            "\\cdot between the factors there"
        )  # fmt: skip
    return expr, names


def latex_model(path: str, robot: Any, symbols: str | None = None, satellite: Any = None) -> SymbolicModel:
    """The model of ``--model eqs.tex [--symbols map.toml]``.

    Args:
        path: the ``.tex`` file.
        robot: the robot it is checked on (:class:`~spacearm_pin.model.robot.Robot`).
        symbols: a TOML symbol map (see :mod:`.latex_symbols`), or ``None`` for the defaults.
        satellite: the free satellite's parameters (``--base floating``; ``None``: base fixed).

    Returns:
        A :class:`~.sympy_model.SymbolicModel` named ``path``.

    Raises:
        LatexModelError: see the module docstring.
        SymbolicModelError: a map value naming unknown symbols.
    """
    overrides = load_symbol_map(symbols) if symbols is not None else {}
    expressions = latex_expressions(_read(path), path, robot, overrides, symbols)
    return SymbolicModel(path, robot, expressions, satellite)


def latex_expressions(
    text: str, path: str, robot: Any, overrides: dict[str, str | float] | None = None, symbols: str | None = None
) -> list[Any]:
    r"""tau_1..tau_nv of a LaTeX text as SymPy expressions in the robot's symbols.

    Args:
        text: LaTeX holding one equation ``\tau_i = ...`` per joint.
        path: where the text comes from (for messages).
        robot: the robot (its parameter names and number of joints).
        overrides: normalised LaTeX name -> meaning, over the defaults (:mod:`.latex_symbols`).
        symbols: the map's file name (for messages).

    Raises:
        LatexModelError: see the module docstring.
    """
    import sympy as sp

    from ..symbolic.symbols import joint_symbols, parameter_table

    overrides = overrides or {}
    nv = int(robot.model.nv)
    table = parameter_table(robot)
    equations = _by_joint(path, equations_from_latex(text, path), nv)
    parsed = [_parse(path, eq) for eq in equations]
    for eq, (expr, names) in zip(equations, parsed, strict=True):
        problem = power_problem(expr)  # before the names are replaced (that would evaluate a tower of powers)
        if problem is not None:
            for k, name in enumerate(names):
                problem = problem.replace(f"X_{{{k}}}", name)
            raise LatexModelError(path, f"line {eq.line}: \\tau_{eq.joint}: {problem}")
    q, qd, qdd = joint_symbols(nv)
    local = {str(s): s for s in (*q, *qd, *qdd)} | dict(table.symbols)
    meanings: dict[str, Any] = {}
    unknown: list[str] = []
    for name in dict.fromkeys(n for _, names in parsed for n in names):
        value = overrides.get(name, default_symbol(name, nv, table.values))
        if value is None:
            unknown.append(name)
            continue
        try:
            meanings[name] = sp.sympify(value, locals=local) if isinstance(value, str) else sp.Float(value)
        except (sp.SympifyError, SyntaxError, TypeError) as exc:
            where = f"--symbols {symbols}" if name in overrides else "the default map"
            raise LatexModelError(path, f"{where}: {name} = {value!r} is not SymPy text ({exc})") from None
        if not isinstance(meanings[name], sp.Expr):  # "sin" alone is a function, not a quantity
            where = f"--symbols {symbols}" if name in overrides else "the default map"
            raise LatexModelError(path, f'{where}: {name} = {value!r} is not a quantity (expected e.g. "qd2 + qd3")')
    if unknown:
        shown = ", ".join(unknown[:MAX_LISTED]) + (
            f", ... ({len(unknown)} in all)" if len(unknown) > MAX_LISTED else ""
        )
        raise LatexModelError(
            path, f"unknown LaTeX names {shown}: the defaults know \\theta_i, \\dot\\theta_i, \\ddot\\theta_i, q_i, "
            "s_i, c_i (and sums like \\dot\\theta_{23}, s_{23}) and the robot's parameters; give their meaning with "
            "--symbols map.toml (e.g. 'l_{2c}' = \"l2c\")"
        )  # fmt: skip
    expressions = [
        expr.xreplace({sp.Symbol(f"X_{{{k}}}"): meanings[name] for k, name in enumerate(names)})
        for expr, names in parsed
    ]
    return expressions
