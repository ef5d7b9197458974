"""``spacearm derive``'s formats: text, LaTeX, a Python function, a MATLAB/Octave function, SymPy source.

Each equation is written grouped by joint acceleration (qdd_j), by rate product (qd_j qd_k) and
gravity. The generated code shares common subexpressions (``sympy.cse``) and sets the
parameters to their URDF values at its top, where a user may change them.
"""

from __future__ import annotations

import re

import sympy as sp
from sympy.printing.repr import ReprPrinter

from .derive import SymbolicDynamics

FORMATS = ("text", "latex", "python", "matlab", "sympy")
#: Words a MATLAB/Octave function may not be named (``iskeyword`` of both), and the longest name
#: (``namelengthmax``: a longer one is cut, and no longer the file's name).
_MATLAB_KEYWORDS_TEXT = (
    "__FILE__ __LINE__ arguments break case catch classdef continue do else elseif end end_try_catch "
    "end_unwind_protect endarguments endclassdef endenumeration endevents endfor endfunction endif endmethods "
    "endparfor endproperties endspmd endswitch endwhile enumeration events for function global if methods "
    "otherwise parfor persistent properties return spmd switch try until unwind_protect unwind_protect_cleanup while"
)
MATLAB_KEYWORDS = frozenset(_MATLAB_KEYWORDS_TEXT.split())
MATLAB_NAME_LENGTH = 63


def _terms(dyn: SymbolicDynamics, i: int) -> list[tuple[sp.Expr, sp.Expr]]:
    """(coefficient, monomial) of joint i's equation: qdd_j, then qd_j qd_k (j <= k), then gravity (monomial 1)."""
    out = [(dyn.M[i, j], dyn.qdd[j]) for j in range(dyn.n) if dyn.M[i, j] != 0]
    out += [(c, dyn.qd[j] * dyn.qd[k]) for (j, k), c in sorted(dyn.velocity[i].items())]
    if dyn.gravity[i] != 0:
        out.append((dyn.gravity[i], sp.Integer(1)))
    return out


def _display_symbols(dyn: SymbolicDynamics) -> dict[sp.Symbol, sp.Symbol]:
    if not dyn.arm:
        return {}
    out: dict[sp.Symbol, sp.Symbol] = {}
    for i in range(dyn.n):
        out[dyn.q[i]] = sp.Symbol(f"θ{i + 1}", real=True)
        out[dyn.qd[i]] = sp.Symbol(f"θ\u0307{i + 1}", real=True)
        out[dyn.qdd[i]] = sp.Symbol(f"θ\u0308{i + 1}", real=True)
    return out


def _joints(dyn: SymbolicDynamics, joint: int | None) -> list[int]:
    return list(range(dyn.n)) if joint is None else [joint - 1]


def _header(dyn: SymbolicDynamics, comment: str) -> list[str]:
    g = dyn.gravity_vector
    if dyn.base == "floating":
        lines = [
            f"{comment} spacearm derive: {dyn.robot_name}, {dyn.n} joints ({', '.join(dyn.joint_names)}), base "
            "floating (a free satellite: zero momentum, no external wrench, zero gravity)",
            f"{comment} tau = H*(q) qdd + c*(q, qd) [N m or N], the reduced model; q [rad or m] in Pinocchio's joint "
            "order; checked against the reduced inverse dynamics (Pinocchio CRBA + RNEA) on seeded states",
            f"{comment} written in named intermediates (Mtot: system mass; s: its first moment about base_link's "
            "origin; Pj = ds/dqj; LOj, Lj: angular momentum per unit qdj about base_link's origin and the system CoM; "
            "Isys_, Icom_: system inertia about them; K = Icom^-1; _qk: d/dqk)",
        ]
    else:
        lines = [
            f"{comment} spacearm derive: {dyn.robot_name}, {dyn.n} joints ({', '.join(dyn.joint_names)}), base "
            f"{dyn.base}, gravity ({g[0]:g}, {g[1]:g}, {g[2]:g}) m/s^2 in the base frame",
            f"{comment} tau = M(q) qdd + C(q, qd) qd + g(q) [N m or N]; q [rad or m] in Pinocchio's joint order; "
            "checked against Pinocchio (RNEA) on seeded states",
        ]
    if dyn.symbols:
        values = ", ".join(f"{name} = {value!r}" for name, value in dyn.values.items())
        lines.append(f"{comment} parameters [SI] (URDF values): {values}")
    else:
        lines.append(f"{comment} parameters: the URDF's values, substituted (--numbers)")
    return lines


def to_text(dyn: SymbolicDynamics, joint: int | None = None) -> str:
    """Readable text: one block per joint, one line per acceleration, rate product and gravity."""
    names = _display_symbols(dyn)
    tau = "τ"
    lines = _header(dyn, "#")
    for i in _joints(dyn, joint):
        lines.append("")
        terms = _terms(dyn, i)
        if not terms:
            lines.append(f"{tau}{i + 1} = 0")
        for k, (c, mono) in enumerate(terms):
            coefficient = sp.sstr(c.xreplace(names))
            mono_text = "" if mono == 1 else "·" + sp.sstr(mono.xreplace(names)).replace("**", "^").replace("*", "·")
            lead = f"{tau}{i + 1} = " if k == 0 else " " * (len(str(i + 1)) + 2) + "+ "
            label = "" if mono != 1 else "   (gravity)"
            lines.append(f"{lead}({coefficient}){mono_text}{label}")
    if dyn.definitions:
        lines += ["", "where"]
        lines += [f"  {symbol} = {sp.sstr(expr.xreplace(names))}" for symbol, expr in dyn.definitions]
    return "\n".join(lines) + "\n"


def _latex_names(dyn: SymbolicDynamics) -> dict[sp.Symbol, str]:
    out: dict[sp.Symbol, str] = {}
    letter = r"\theta" if dyn.arm else "q"
    for i in range(dyn.n):
        out[dyn.q[i]] = rf"{letter}_{{{i + 1}}}"
        out[dyn.qd[i]] = rf"\dot{{{letter}}}_{{{i + 1}}}"
        out[dyn.qdd[i]] = rf"\ddot{{{letter}}}_{{{i + 1}}}"
    for name, symbol in dyn.symbols.items():
        out[symbol] = latex_parameter(name)
    for symbol, _ in dyn.definitions:
        out[symbol] = latex_intermediate(symbol.name)
    return out


#: LaTeX of the floating base's intermediates by kind (the others keep their letter: P, L, K, s).
_LATEX_KINDS = {"Isys": "I^{O}", "Icom": "I^{C}", "LO": "L^{O}", "Mtot": r"M_{\mathrm{tot}}", "detIcom": r"\det I^{C}"}


def latex_intermediate(name: str) -> str:
    r"""LaTeX of a floating-base intermediate: ``P1x`` -> ``P_{1x}``, ``Icom_xy_q2`` -> ``\partial_{q_{2}} I^{C}_{xy}``.

    A ``_qk`` suffix is the derivative in ``qk``.
    """
    head, _, derivative = name.partition("_q")
    match = re.fullmatch(r"(Isys|Icom|K|P|LO|L|s|Mtot|detIcom)(\d*)_?([xyz]*)", head)
    if match is None:
        body = rf"\mathrm{{{head}}}"
    else:
        kind, index, axes = match.groups()
        symbol = _LATEX_KINDS.get(kind, kind)
        sub = index + axes
        body = f"{symbol}_{{{sub}}}" if sub else symbol
    return rf"\partial_{{q_{{{derivative}}}}} {body}" if derivative else body


def latex_parameter(name: str) -> str:
    r"""LaTeX of a parameter name: ``m_{1}``, ``l_{2c}``, ``I_{2yy}``; generic names as ``m_{\mathrm{link}}``."""
    match = re.fullmatch(r"([mlI])(\d)(c|xx|yy|zz|xy|xz|yz)?", name)
    if match:
        return f"{match.group(1)}_{{{match.group(2)}{match.group(3) or ''}}}"
    if re.fullmatch(r"(m0|c0[xyz]|I0(xx|xy|xz|yy|yz|zz))", name):
        return f"{name[0]}_{{{name[1:]}}}"
    head, _, rest = name.partition("_")
    escaped = rest.replace("_", "\\_")
    return f"{head}_{{\\mathrm{{{escaped}}}}}" if rest else name


def to_latex(dyn: SymbolicDynamics, joint: int | None = None) -> str:
    """One ``align`` environment, a line per term (the paper's style)."""
    names = _latex_names(dyn)
    lines = [*_header(dyn, "%"), r"\begin{align}"]
    rows = []
    for i in _joints(dyn, joint):
        terms = _terms(dyn, i)
        parts = []
        for c, mono in terms:
            coefficient = sp.latex(c, symbol_names=names)
            mono_tex = "" if mono == 1 else r" \, " + sp.latex(mono, symbol_names=names)
            parts.append(rf"\left({coefficient}\right){mono_tex}")
        body = (r" \nonumber \\" + "\n  &\\quad + ").join(parts) if parts else "0"
        rows.append(rf"  \tau_{{{i + 1}}} &= {body}")
    if dyn.definitions:
        rows.append(r"  &\text{where}")
        for symbol, expr in dyn.definitions:
            rows.append(f"  {names[symbol]} &= {sp.latex(expr, symbol_names=names)}")
    lines.append(" \\\\\n".join(rows))
    lines.append(r"\end{align}")
    return "\n".join(lines) + "\n"


def _cse(dyn: SymbolicDynamics, joint: int | None) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """Assignments in order (common subexpressions and the named intermediates) and the torques in them."""
    exprs = [dyn.tau[i] for i in _joints(dyn, joint)]
    if not dyn.definitions:
        return sp.cse(exprs, symbols=sp.numbered_symbols("x_"), optimizations="basic")
    defined = [expr for _, expr in dyn.definitions]
    # no "basic" optimizations here: on the floating arm's intermediates they take 5 s, the plain cse 0.7 s
    replacements, reduced = sp.cse([*defined, *exprs], symbols=sp.numbered_symbols("x_"))
    # each assignment as soon as what it uses is assigned (the intermediates depend on one another)
    pending = list(replacements) + [(symbol, reduced[k]) for k, (symbol, _) in enumerate(dyn.definitions)]
    known = {*dyn.q, *dyn.qd, *dyn.qdd, *dyn.symbols.values()}
    ordered: list[tuple[sp.Symbol, sp.Expr]] = []
    while pending:
        rest = []
        for symbol, expr in pending:
            if expr.free_symbols <= known:
                ordered.append((symbol, expr))
                known.add(symbol)
            else:
                rest.append((symbol, expr))
        if len(rest) == len(pending):
            raise ValueError("circular intermediates")
        pending = rest
    return ordered, list(reduced[len(defined) :])


def to_python(dyn: SymbolicDynamics, joint: int | None = None) -> str:
    """A Python module defining ``tau(q, qd, qdd)``, batched over rows (``tau.batched = True``)."""
    from sympy.printing.numpy import NumPyPrinter

    printer = NumPyPrinter({"fully_qualified_modules": True, "standard": "python3"})
    replacements, reduced = _cse(dyn, joint)
    n = dyn.n
    lines = ['"""' + "\n".join(h.lstrip("# ") for h in _header(dyn, "#")) + '\n"""', "", "import numpy", ""]
    for name, value in dyn.values.items():
        if name in dyn.symbols:
            lines.append(f"{name} = {value!r}")
    rows = _joints(dyn, joint)
    lines += [
        "",
        "",
        "def tau(q, qd, qdd):",
        f'    """Joint torques: arrays of shape (N, {n}) (or ({n},)) -> shape (N, {len(rows)}) (or ({len(rows)},))."""',
        "    q, qd, qdd = (numpy.asarray(a, dtype=float) for a in (q, qd, qdd))",
        "    zero = numpy.zeros(q.shape[:-1])",
    ]
    for i in range(n):
        lines.append(f"    q{i + 1}, qd{i + 1}, qdd{i + 1} = q[..., {i}], qd[..., {i}], qdd[..., {i}]")
    for symbol, expr in replacements:
        lines.append(f"    {symbol} = {printer.doprint(expr)}")
    lines.append(f"    out = numpy.empty(q.shape[:-1] + ({len(rows)},))")
    for k, expr in enumerate(reduced):
        lines.append(f"    out[..., {k}] = zero + ({printer.doprint(expr)})")
    lines += ["    return out", "", "", "tau.batched = True", ""]
    return "\n".join(lines)


def to_matlab(dyn: SymbolicDynamics, joint: int | None = None, name: str = "tau_model") -> str:
    """A MATLAB/Octave function file ``function tau = NAME(q, qd, qdd)``, vectorised over rows (N, n)."""
    replacements, reduced = _cse(dyn, joint)
    n = dyn.n
    rows = _joints(dyn, joint)
    lines = [f"function tau = {name}(q, qd, qdd)"]
    lines += ["%" + h.lstrip("#") for h in _header(dyn, "#")]
    lines.append(f"% q, qd, qdd: N x {n} (one state a row) -> tau: N x {len(rows)}")
    lines.append(f"  if size(q, 2) ~= {n} && size(q, 1) == {n}, q = q.'; qd = qd.'; qdd = qdd.'; end")
    for pname, value in dyn.values.items():
        if pname in dyn.symbols:
            lines.append(f"  {pname} = {value:.17g};")
    for i in range(n):
        lines.append(f"  q{i + 1} = q(:, {i + 1}); qd{i + 1} = qd(:, {i + 1}); qdd{i + 1} = qdd(:, {i + 1});")
    lines.append("  zero = zeros(size(q, 1), 1);")
    for symbol, expr in replacements:
        lines.append(f"  {symbol} = {sp.octave_code(expr)};")
    lines.append(f"  tau = zeros(size(q, 1), {len(rows)});")
    for k, expr in enumerate(reduced):
        lines.append(f"  tau(:, {k + 1}) = zero + ({sp.octave_code(expr)});")
    lines.append("end")
    return "\n".join(lines) + "\n"


def to_sympy(dyn: SymbolicDynamics, joint: int | None = None) -> str:
    """Pickle-free Python source that rebuilds the expressions (``srepr``): ``tau``, ``M``, ``PARAMETERS``.

    With a floating base also ``DEFINITIONS``, the named intermediates ``tau`` and ``M`` are written in.
    """
    lines = [
        '"""' + "\n".join(h.lstrip("# ") for h in _header(dyn, "#")) + '\n"""',
        "",
        "from sympy import *  # noqa: F403",
        "",
    ]
    for symbol in [*dyn.q, *dyn.qd, *dyn.qdd, *dyn.symbols.values()]:
        lines.append(f"{symbol.name} = {sp.srepr(symbol)}")
    lines.append(
        "PARAMETERS = {"
        + ", ".join(f"{name}: {value!r}" for name, value in dyn.values.items() if name in dyn.symbols)
        + "}"
    )
    rows = _joints(dyn, joint)
    srepr = _NamedRepr({symbol for symbol, _ in dyn.definitions}).doprint
    if dyn.definitions:
        # tau and M in the named intermediates: substituted, the shared subexpressions would make
        # one tree SymPy walks for minutes (free_symbols, cse on the arm: about a minute each)
        lines.append("# the named intermediates (see the header): tau and M are written in them; DEFINITIONS holds")
        lines.append("# (symbol, expression) in order, each in the parameters, q and the intermediates above it:")
        lines.append("# substitute them from the last to the first to write tau in the parameters alone")
        lines += [f"{symbol.name} = {sp.srepr(symbol)}" for symbol, _ in dyn.definitions]
        lines.append("DEFINITIONS = [")
        lines += [f"    ({symbol.name}, {srepr(expr)})," for symbol, expr in dyn.definitions]
        lines.append("]")
    lines.append("tau = Matrix([")
    lines += [f"    {srepr(dyn.tau[i])}," for i in rows]
    lines.append("])")
    lines.append("M = Matrix([")
    lines += ["    [" + ", ".join(srepr(dyn.M[i, j]) for j in range(dyn.n)) + "]," for i in rows]
    lines.append("])")
    return "\n".join(lines) + "\n"


class _NamedRepr(ReprPrinter):
    """``srepr`` with the named intermediates printed as their Python variable names."""

    def __init__(self, named: set[sp.Symbol]):
        super().__init__()
        self.named = named

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return expr.name if expr in self.named else str(super()._print_Symbol(expr))


def render(dyn: SymbolicDynamics, fmt: str, joint: int | None = None, name: str = "tau_model") -> str:
    """The equations in one of :data:`FORMATS`."""
    if fmt == "text":
        return to_text(dyn, joint)
    if fmt == "latex":
        return to_latex(dyn, joint)
    if fmt == "python":
        return to_python(dyn, joint)
    if fmt == "matlab":
        return to_matlab(dyn, joint, name)
    if fmt == "sympy":
        return to_sympy(dyn, joint)
    raise ValueError(fmt)
