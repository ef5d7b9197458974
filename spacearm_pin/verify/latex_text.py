r"""Equations of motion as typeset in LaTeX, made ready for SymPy's parser (text only, no SymPy).

:func:`equations_from_latex` finds the equations ``\tau_i = ...`` of a ``.tex`` file and
:func:`tokenize` turns the right-hand side of one into text that
``sympy.parsing.latex.parse_latex`` (antlr backend) reads without surprises, with every
quantity (``\dot{\theta}_{23}``, ``l_{2c}``, ``s_{23}``, ``m_3``, ...) replaced by a
placeholder ``(X_{k})`` and named in a normalised form. The steps, in order (each tested in
``tests/test_model_formats_latex.py``):

1. **Math only.** ``%`` comments are dropped; the math is what lies in ``$$...$$``, ``\[...\]``,
   ``$...$`` or the environments ``equation``, ``align``, ``gather``, ``multline``, ``eqnarray``
   (starred or not). A file without any of them is read as math as a whole.
2. **Equations.** Each math block is split at ``\\``; a line holding ``\tau_i`` before an
   ``=`` starts equation *i*, a line without ``=`` continues the previous one. ``&``,
   ``\nonumber``, ``\notag``, ``\label{..}``, ``\tag{..}``, a trailing ``\quad (N)`` and a
   trailing ``,`` ``;`` ``.`` are dropped. Of a chain ``\tau_1 = A = B`` the last side, ``B``,
   is the equation (the paper's eq. (6) prints ``\tau_1 = \frac{d}{dt}(...) = [...]``).
3. **Delimiters and spacing.** ``\left``/``\right`` are dropped with ``\left.``; ``[ ]``,
   ``\{ \}`` and ``\lbrack \rbrack`` become ``( )``; ``{}`` before a power
   (``l_{3c}{}^2``) is dropped; ``\,`` ``\;`` ``\:`` ``\!`` ``\quad`` ``\qquad`` ``~`` are
   spaces; ``\cdot``, ``\times`` and ``*`` are products.
4. **Quantities.** An optional accent (``\dot``, ``\ddot``, with or without braces, around
   the base or around base and subscript), a base (one Latin letter or a Greek letter's
   command) and an optional subscript (one character or a braced group) make one quantity.
   Its normalised name drops braces and spaces: ``\dot{\theta}_{23}`` -> ``\dot\theta_23``,
   ``l_{2c}`` -> ``l_2c``, ``\ddot\theta_2`` -> ``\ddot\theta_2``. Letters written next to each
   other are separate quantities (``ab`` is a times b), as in LaTeX math. Each quantity
   becomes the placeholder ``(X_{k})`` (parenthesised: the parser would read ``m_2(...)`` as a
   function call otherwise).
5. **Functions.** ``\sin \cos \tan \cot \sec \csc \exp \ln \log \sqrt \frac`` stay; any
   other command (``\partial``, ``\mathrm``, ...) is refused with its name.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..exceptions import SpacearmError

#: Greek letters accepted as the base of a quantity.
GREEK = frozenset(
    [
        "alpha",
        "beta",
        "gamma",
        "delta",
        "epsilon",
        "varepsilon",
        "zeta",
        "eta",
        "theta",
        "vartheta",
        "iota",
        "kappa",
        "lambda",
        "mu",
        "nu",
        "xi",
        "pi",
        "varpi",
        "rho",
        "varrho",
        "sigma",
        "varsigma",
        "tau",
        "upsilon",
        "phi",
        "varphi",
        "chi",
        "psi",
        "omega",
        "Gamma",
        "Delta",
        "Theta",
        "Lambda",
        "Xi",
        "Pi",
        "Sigma",
        "Upsilon",
        "Phi",
        "Psi",
        "Omega",
    ]
)
#: Commands passed to SymPy's parser unchanged.
FUNCTIONS = frozenset(["sin", "cos", "tan", "cot", "sec", "csc", "exp", "ln", "log", "sqrt", "frac", "cdot", "times"])
#: Accents that make a quantity (rates and accelerations).
ACCENTS = ("ddot", "dot")
#: Math environments whose content is read.
ENVIRONMENTS = ("equation", "align", "gather", "multline", "eqnarray", "displaymath", "math")


class LatexModelError(SpacearmError):
    """A ``.tex`` model that cannot be read.

    Attributes:
        path: the file.
        reason: what is wrong, and what was expected.
    """

    def __init__(self, path: str, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"--model {path}: {reason}")


@dataclass(frozen=True)
class Equation:
    r"""One equation ``\tau_joint = rhs`` of the file.

    Attributes:
        joint: the joint's number as written (1-based).
        rhs: the right-hand side, LaTeX as in the file (its last side, see the module docstring).
        line: the line of the file where the equation starts (1-based).
    """

    joint: int
    rhs: str
    line: int


_COMMENT = re.compile(r"(?<!\\)%.*")
_BLOCK = re.compile(
    r"\$\$(?P<a>.*?)\$\$|\\\[(?P<b>.*?)\\\]|\\begin\{(?P<env>(?:"
    + "|".join(ENVIRONMENTS)
    + r")\*?)\}(?P<c>.*?)\\end\{(?P=env)\}|(?<![\\$])\$(?P<d>[^$]+?)\$",
    re.DOTALL,
)
_LHS = re.compile(r"^\s*\\tau\s*_\s*(?:\{\s*(\d+)\s*\}|(\d))\s*=(?!=)")
_DROP = re.compile(r"\\(?:nonumber|notag)\b|\\(?:label|tag)\s*\{[^{}]*\}")
_TRAILING_NUMBER = re.compile(r"\\q?quad\s*\(\s*\d+\s*\)\s*$")


def _math_blocks(text: str) -> list[tuple[str, int]]:
    """The math of ``text`` as ``(content, first line)`` pairs (comments already dropped)."""
    blocks = []
    for match in _BLOCK.finditer(text):
        content = next(
            g for g in (match.group("a"), match.group("b"), match.group("c"), match.group("d")) if g is not None
        )
        start = match.start("a") if match.group("a") is not None else match.start()
        blocks.append((content, text.count("\n", 0, start) + 1))
    return blocks or [(text, 1)]


def _clean_line(line: str) -> str:
    line = _DROP.sub(" ", line).replace("&", " ")
    line = _SPACES.sub(" ", _TRAILING_NUMBER.sub("", line.rstrip()))
    return line.rstrip().rstrip(",;.").rstrip()


def equations_from_latex(text: str, path: str) -> list[Equation]:
    r"""The equations ``\tau_i = ...`` of a LaTeX text, in the file's order.

    Args:
        text: the file's content.
        path: the file's name (for messages).

    Raises:
        LatexModelError: no equation ``\tau_i = ...`` found.
    """
    text = "\n".join(_COMMENT.sub("", line) for line in text.splitlines())
    found: list[Equation] = []
    for content, first in _math_blocks(text):
        current: list[str] | None = None
        joint, start = 0, first
        offset = 0
        for piece in re.split(r"\\\\(?:\[[^\]]*\])?", content):
            line_no = first + content.count("\n", 0, offset)
            offset += len(piece) + 2
            cleaned = _clean_line(piece)
            match = _LHS.match(cleaned)
            if match:
                if current is not None:
                    found.append(Equation(joint, _last_side(" ".join(current)), start))
                joint, start = (
                    int(match.group(1) or match.group(2)),
                    line_no + piece[: len(piece) - len(piece.lstrip())].count("\n"),
                )
                current = [cleaned[match.end() :]]
            elif current is not None and cleaned.strip():
                current.append(cleaned)
        if current is not None:
            found.append(Equation(joint, _last_side(" ".join(current)), start))
    if not found:
        raise LatexModelError(path, "no equation \\tau_i = ... found (expected one per joint, e.g. \\tau_1 = ...)")
    return found


def _last_side(rhs: str) -> str:
    """The last side of ``A = B = C`` (``=`` at brace depth 0)."""
    depth, cut = 0, 0
    for i, ch in enumerate(rhs):
        depth += ch == "{"
        depth -= ch == "}"
        if ch == "=" and depth == 0:
            cut = i + 1
    return rhs[cut:].strip()


_SPACES = re.compile(r"\\[,;:!](?![a-zA-Z])|\\q?quad\b|~")
_DELIMS = (
    (r"\left.", " "),
    (r"\right.", " "),
    (r"\left", " "),
    (r"\right", " "),
    (r"\lbrack", "("),
    (r"\rbrack", ")"),
    (r"\{", "("),
    (r"\}", ")"),
    (r"\lbrace", "("),
    (r"\rbrace", ")"),
    ("[", "("),
    ("]", ")"),
)
_SUB = r"_\s*(?:\{(?P<NAME>[^{}]*)\}|(?P<NAME1>[A-Za-z0-9]))"
_BASE = r"(?:\\(?P<NAMEg>[A-Za-z]+)|(?P<NAMEl>[A-Za-z]))"
_QUANTITY = re.compile(
    r"\\(?P<acc>ddot|dot)\s*\{\s*" + _BASE.replace("NAME", "ib") + r"\s*(?:" + _SUB.replace("NAME", "is") + r")?\s*\}"
    r"\s*(?:" + _SUB.replace("NAME", "os") + r")?"
    r"|\\(?P<acc2>ddot|dot)\s*" + _BASE.replace("NAME", "bb") + r"\s*(?:" + _SUB.replace("NAME", "bs") + r")?"
    r"|" + _BASE.replace("NAME", "pb") + r"\s*(?:" + _SUB.replace("NAME", "ps") + r")?"
)


def _name(match: re.Match[str]) -> tuple[str, str | None]:
    """``(normalised name, command)`` of a quantity match; ``command`` is a non-Greek command's name."""
    g = match.groupdict()
    for accent, prefix, subs in (("acc", "ib", ("is", "os")), ("acc2", "bb", ("bs",)), (None, "pb", ("ps",))):
        base_cmd, base_letter = g[f"{prefix}g"], g[f"{prefix}l"]
        if base_cmd is None and base_letter is None:
            continue
        if base_cmd is not None and base_cmd not in GREEK:
            return "", base_cmd
        base = f"\\{base_cmd}" if base_cmd is not None else str(base_letter)
        sub = "".join((g[s] or g[f"{s}1"] or "") for s in subs).replace(" ", "")
        acc = f"\\{g[accent]}" if accent is not None else ""
        return acc + base + (f"_{sub}" if sub else ""), None
    raise AssertionError("unreachable: the pattern has three branches")


def tokenize(rhs: str, path: str, line: int) -> tuple[str, list[str]]:
    """The right-hand side ready for ``parse_latex`` and the normalised name of each placeholder.

    Args:
        rhs: one equation's right-hand side (from :func:`equations_from_latex`).
        path: the file (for messages).
        line: the equation's line (for messages).

    Returns:
        ``(text, names)``: ``text`` with the k-th quantity replaced by ``(X_{k})``, and
        ``names[k]`` its normalised LaTeX name (see the module docstring).

    Raises:
        LatexModelError: a command that is neither a function nor a Greek letter.
    """
    text = _SPACES.sub(" ", rhs)
    for old, new in _DELIMS:
        text = text.replace(old, new)
    text = re.sub(r"\{\s*\}\s*(?=\^)", "", text).replace("*", r" \cdot ")
    out: list[str] = []
    names: list[str] = []
    pos = 0
    for match in re.finditer(r"\\[A-Za-z]+|[A-Za-z]", text):
        if match.start() < pos:
            continue
        cmd = match.group()[1:] if match.group().startswith("\\") else None
        if cmd in FUNCTIONS:
            continue
        if cmd in ("mathrm", "mathit", "operatorname") and re.match(
            r"\s*\{\s*(sin|cos|tan|exp)\s*\}", text[match.end() :]
        ):
            fn = re.match(r"\s*\{\s*(\w+)\s*\}", text[match.end() :])
            assert fn is not None
            out.append(text[pos : match.start()] + f"\\{fn.group(1)} ")
            pos = match.end() + fn.end()
            continue
        quantity = _QUANTITY.match(text, match.start())
        if quantity is None:  # a lone accent without a base, e.g. \dot{}
            raise LatexModelError(path, f"line {line}: cannot read {text[match.start() : match.start() + 20]!r}")
        name, command = _name(quantity)
        if command is not None:
            raise LatexModelError(
                path,
                f"line {line}: unsupported LaTeX command \\{command} (expected quantities like \\dot\\theta_1, "
                f"l_{{2c}}, functions {', '.join(sorted(FUNCTIONS - {'cdot', 'times'}))}, + - ^ and brackets)",
            )
        out.append(text[pos : match.start()] + f" (X_{{{len(names)}}}) ")
        names.append(name)
        pos = quantity.end()
    out.append(text[pos:])
    return "".join(out), names
