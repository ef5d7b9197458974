r"""The map from a paper's LaTeX names to the robot's symbols (``--symbols map.toml`` and the defaults).

Names are compared in the normalised form of :mod:`.latex_text` (``\dot{\theta}_{23}`` and
``\dot\theta_{23}`` are both ``\dot\theta_23``). The value of a name is SymPy text in the
robot's symbols (``"qd2 + qd3"``, ``"sin(q2)"``, ``"I1zz"``, see
:mod:`~spacearm_pin.symbolic.symbols`) or a number.

Defaults (for nv joints; a subscript of several digits, when nv < 10, is the sum over them):

============================================  ==================================================
``\theta_i``, ``\vartheta_i``, ``q_i``        ``qi``; ``\theta_{23}`` -> ``q2 + q3``
``\dot\theta_i``, ``\dot q_i``                ``qdi``; ``\dot\theta_{23}`` -> ``qd2 + qd3`` (the paper's θ̇23)
``\ddot\theta_i``, ``\ddot q_i``              ``qddi``; ``\ddot\theta_{23}`` -> ``qdd2 + qdd3``
``s_i``, ``c_i``, ``S_i``, ``C_i``              ``sin(qi)``, ``cos(qi)``; ``s_{23}`` -> ``sin(q2 + q3)``
``m_i``, ``l_i``, ``l_{ic}``, ``I_{ixx}`` ...   the parameter of that name without ``_`` (``m1``, ``l2c``,
                                                ``I1xx``), when the robot has it (the paper's arm)
``I_i`` on the paper's arm                      ``I1zz``, ``I2yy``, ``I3yy``: the README's reading of the
                                                paper's scalar I_i (the moment about the link's own
                                                joint axis)
============================================  ==================================================

A TOML file given with ``--symbols`` adds names or replaces defaults, one ``key = value`` per
line at the top level (keys in single quotes keep their backslashes)::

    '\omega_1' = "qd1"              # another notation for a rate
    'I_2' = "I2zz"                   # another reading of a scalar inertia
    'g' = 9.81                       # a number
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .latex_text import LatexModelError, tokenize

#: The README's reading of the paper's scalar I_i on the arm (moment about the joint's axis).
ARM_SCALAR_INERTIA = {"I_1": "I1zz", "I_2": "I2yy", "I_3": "I3yy"}
_JOINT = re.compile(r"(?P<acc>\\ddot|\\dot)?(?:\\theta|\\vartheta|q)_(?P<i>\d+)")
_TRIG = re.compile(r"(?P<f>[sScC])_(?P<i>\d+)")
#: The tokens of a map's SymPy text: names, decimal numbers, + - * / ** ^ and brackets (SymPy's
#: ``sympify`` runs the text as Python, so nothing else: no dots, quotes, brackets or commas).
_NUMBER_TEXT = r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_TOKEN = re.compile(rf"\s*(?:(?P<name>[A-Za-z][A-Za-z0-9_]*)|{_NUMBER_TEXT}|\*\*|[-+*/^()])")
#: The functions a map's text may call.
MAP_FUNCTIONS = ("sin", "cos", "tan", "cot", "sec", "csc", "sqrt", "exp", "log", "Abs", "sign")


def _indices(digits: str, nv: int) -> list[int] | None:
    """Joint numbers of a subscript: one number, or (nv < 10) one joint per digit, summed."""
    if 1 <= int(digits) <= nv and not digits.startswith("0"):
        return [int(digits)]
    if nv < 10 and len(digits) > 1 and all(1 <= int(d) <= nv for d in digits):
        return [int(d) for d in digits]
    return None


def default_symbol(name: str, nv: int, parameters: Mapping[str, float]) -> str | None:
    r"""The default meaning (SymPy text in the robot's symbols) of a normalised LaTeX name, or ``None``.

    Args:
        name: normalised LaTeX name (:mod:`.latex_text`), e.g. ``\dot\theta_23``.
        nv: number of joints.
        parameters: the robot's parameter names (:func:`~spacearm_pin.symbolic.symbols.robot_parameters`).
    """
    match = _JOINT.fullmatch(name)
    if match:
        indices = _indices(match.group("i"), nv)
        if indices is None:
            return None
        prefix = {None: "q", "\\dot": "qd", "\\ddot": "qdd"}[match.group("acc")]
        return " + ".join(f"{prefix}{i}" for i in indices)
    match = _TRIG.fullmatch(name)
    if match:
        indices = _indices(match.group("i"), nv)
        if indices is None:
            return None
        fn = "sin" if match.group("f") in "sS" else "cos"
        return f"{fn}({' + '.join(f'q{i}' for i in indices)})"
    arm = nv == 3 and all(v in parameters for v in ARM_SCALAR_INERTIA.values())
    if arm and name in ARM_SCALAR_INERTIA:
        return ARM_SCALAR_INERTIA[name]
    plain = name.replace("_", "")
    if name[:1] in "mlI" and plain in parameters:
        return plain
    return None


def text_problem(text: str) -> str | None:
    """Why a map value is not plain SymPy text (see :data:`_TOKEN`, :data:`MAP_FUNCTIONS`), or ``None``."""
    position = 0
    while position < len(text.rstrip()):
        match = _TOKEN.match(text, position)
        if match is None:
            return f"unexpected {text[position:].strip()[:20]!r}"
        name = match.group("name")
        if name is not None and text[match.end() :].lstrip().startswith("(") and name not in MAP_FUNCTIONS:
            return f"{name}(...) is not a function of the map (expected {', '.join(MAP_FUNCTIONS)})"
        position = match.end()
    return None if text.strip() else "empty text"


def normalised_key(key: str, path: str) -> str:
    """The normalised form of a map key (it must name exactly one quantity).

    Raises:
        LatexModelError: the key is not one LaTeX quantity.
    """
    try:
        text, names = tokenize(key, path, 0)
    except LatexModelError:
        names, text = [], ""
    if len(names) != 1 or text.strip() != "(X_{0})":
        raise LatexModelError(
            path, f"key {key!r} is not one LaTeX quantity (expected e.g. '\\dot\\theta_1', 'l_{{2c}}', 'I_1')"
        )
    return names[0]


def load_symbol_map(path: str | Path) -> dict[str, str | float]:
    """A ``--symbols`` TOML file as normalised LaTeX name -> SymPy text or number.

    Raises:
        LatexModelError: unreadable file, bad TOML, a key that is not one quantity, a value that
            is neither a string nor a number.
    """
    import tomllib

    from ..atomic import input_problem

    shown = str(path)
    problem = input_problem(shown)
    if problem is not None:  # a FIFO would block, /dev/zero would fill the memory
        raise LatexModelError(shown, f"the symbol map {problem} (expected a TOML file)")
    try:
        raw: dict[str, Any] = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise LatexModelError(shown, f"cannot read the symbol map ({(exc.strerror or str(exc)).lower()})") from None
    except UnicodeDecodeError:
        raise LatexModelError(shown, "the symbol map is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise LatexModelError(shown, f"the symbol map is not valid TOML ({exc})") from None
    out: dict[str, str | float] = {}
    for key, value in raw.items():
        if isinstance(value, bool) or not isinstance(value, str | int | float):
            raise LatexModelError(
                shown, f'{key!r} = {value!r}: expected SymPy text in the robot\'s symbols ("qd2 + qd3") or a number'
            )
        problem = text_problem(value) if isinstance(value, str) else None
        if problem is not None:
            raise LatexModelError(
                shown, f"{key!r} = {value!r}: {problem}; expected SymPy text in the robot's symbols (\"qd2 + qd3\", "
                "\"sin(q2)\") or a number",
            )  # fmt: skip
        out[normalised_key(key, shown)] = value
    return out
