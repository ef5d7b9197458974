"""The correction of a failing joint, in the robot's symbols: what is wrong, and the right equation.

Both equations are written in one basis: *state terms* (a rate or acceleration monomial, times
``sin``/``cos`` of an integer combination of joint angles, times powers of prismatic positions)
with coefficients in the robot's parameters (:func:`~spacearm_pin.symbolic.derive.canonical`).

- A **symbolic model** (an object with ``sympy_tau``, a tuple of SymPy expressions in the canonical
  symbols of :mod:`spacearm_pin.symbolic.symbols`) is compared exactly, term by term.
- A **numeric model** (a function) is fitted by least squares on seeded states over the state
  terms of the correct equation plus those of typical slips: sine for cosine, a dropped or extra
  angle (single angles, doubles, sums and differences of two), a fourth-order rate term. Each
  fitted coefficient that differs from the correct one is recognised as a small rational times the
  correct coefficient (a factor, a sign), as the correct coefficient with ``l_i`` for ``l_ic`` (or
  back), or as a small rational times a product of up to three parameters; otherwise it is
  reported as a plain number, saying so.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import sympy as sp

from ..symbolic.derive import SymbolicDynamics
from .correction_terms import _fit_basis, _least_squares, _rate_degree, state_table
from .recognise import _match, _rate_part, _reading, _recognise

#: A fitted coefficient differs from the correct one beyond this fraction of the joint's largest.
DIFFERENCE_RTOL = 1e-6
#: At most this many differing terms are listed per joint (the largest differences).
MAX_TERMS = 16


@dataclass(frozen=True)
class TermCorrection:
    """One state term where the model differs from the correct equation.

    Attributes:
        joint: 1-based joint index.
        kind: ``factor`` (model = factor x correct, a sign included), ``missing``, ``extra``,
            ``not rigid-body`` (an extra term of order other than 2 in the rates), ``wrong`` (another
            coefficient).
        term: the state term, text (``sin(θ3)·θ̇2·θ̇3``).
        model: the model's coefficient, text (symbols where recognised), ``0`` when missing.
        correct: the correct coefficient, text.
        factor: model / correct when it is a small rational (``None`` otherwise).
        model_value, correct_value: the coefficients' values [SI] at the URDF's parameters.
        recognised: the model's coefficient is given in symbols (False: a plain number).
        latex: the line in LaTeX.
        reading: another reading of the same numbers, in words (``l3 for l3c``, ``I2xx for I2yy``),
            or empty.
    """

    joint: int
    kind: str
    term: str
    model: str
    correct: str
    factor: str | None
    model_value: float
    correct_value: float
    recognised: bool
    latex: str
    reading: str = ""
    correct_term: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "joint": self.joint, "kind": self.kind, "term": self.term, "factor": self.factor,
            "model_coefficient": self.model, "correct_coefficient": self.correct,
            "model_value": self.model_value, "correct_value": self.correct_value, "recognised": self.recognised,
            "reading": self.reading,
        }  # fmt: skip

    def text(self) -> str:
        """One line: what is wrong."""
        reading = f"   (the same number as the correct coefficient with {self.reading})" if self.reading else ""
        return self._text() + reading

    def _text(self) -> str:
        if self.kind in ("sin for cos", "cos for sin"):
            where = f"({self.correct})·{self.correct_term}"
            return f"{self.kind}: ({self.model})·{self.term}    where the correct term is {where}"
        if self.kind == "missing":
            return f"missing:  {_signed(self.correct, self.term)}"
        if self.kind in ("extra", "not rigid-body"):
            rigid = self.kind != "not rigid-body"
            note = "" if rigid else "   (not a rigid-body term: dynamics are quadratic in the rates)"
            return f"extra:    {_signed(self.model, self.term)}{note}"
        if self.kind == "factor":
            return (
                f"factor {self.factor}: ({self.model})·{self.term}    where the correct term is "
                f"({self.correct})·{self.term}"
            )
        plain = "" if self.recognised else " (a plain number: no small rational times a product of parameters matches)"
        by = self.model_value - self.correct_value
        return (
            f"wrong:    ({self.model})·{self.term}{plain}    where the correct coefficient is {self.correct}"
            f" (the model's is {by:+.6g} off)"
        )


@dataclass(frozen=True)
class JointCorrection:
    """What is wrong with one joint's equation, and the corrected equation.

    Attributes:
        joint: 1-based.
        terms: the differing terms.
        corrected: the correct equation, text.
        corrected_latex: the same in LaTeX.
        exact: True when computed symbolically, False from a fit.
        fit_r2: share of the model's torque the fit explains (``None`` when exact).
    """

    joint: int
    terms: list[TermCorrection] = field(default_factory=list)
    corrected: str = ""
    corrected_latex: str = ""
    exact: bool = False
    fit_r2: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "joint": self.joint, "exact": self.exact, "fit_r2": self.fit_r2,
            "terms": [t.to_dict() for t in self.terms], "corrected": self.corrected,
        }  # fmt: skip

    def text_lines(self) -> list[str]:
        """The block printed under the joint."""
        how = "exactly (symbolic model)" if self.exact else f"by a fit over state terms (R^2 {self.fit_r2:.6f})"
        lines = [f"    joint {self.joint}: the model has, against the correct equation ({how}),"]
        lines += [f"       {t.text()}" for t in self.terms]
        if not self.terms:
            lines.append("       no difference in the terms of the basis (the error is elsewhere)")
        lines.append("     corrected:")
        lines += [f"       {line}" for line in self.corrected.splitlines()]
        return lines


def _signed(coefficient: str, term: str) -> str:
    text = coefficient.strip()
    if text.startswith("-"):
        return f"− {text[1:].strip()}·{term}"
    return f"+ {text}·{term}"


def _pair_trig_swaps(terms: list[TermCorrection], keyed: dict[int, sp.Expr]) -> list[TermCorrection]:
    """A missing ``c cos(f)`` term and an extra ``c sin(f)`` one with the same rates become one slip."""
    out = list(terms)
    used: set[int] = set()
    for i, missing in enumerate(terms):
        if missing.kind != "missing" or i in used:
            continue
        for j, extra in enumerate(terms):
            if extra.kind != "extra" or j in used or not _match(extra.model_value, missing.correct_value):
                continue
            a, b = keyed[i], keyed[j]
            ta = [f for f in sp.Mul.make_args(a) if isinstance(f, (sp.sin, sp.cos))]
            tb = [f for f in sp.Mul.make_args(b) if isinstance(f, (sp.sin, sp.cos))]
            if (
                ta
                and tb
                and ta[0].args == tb[0].args
                and type(ta[0]) is not type(tb[0])
                and _rate_part(a) == _rate_part(b)
            ):
                kind = "sin for cos" if isinstance(tb[0], sp.sin) else "cos for sin"
                out[i] = replace(extra, kind=kind, correct=missing.correct, correct_value=missing.correct_value,
                                 correct_term=missing.term, factor=None)  # fmt: skip
                used |= {i, j}
                break
    return [t for k, t in enumerate(out) if k not in used or t.kind in ("sin for cos", "cos for sin")]


def _names(dyn: SymbolicDynamics) -> dict[sp.Symbol, sp.Symbol]:
    if not dyn.arm:
        return {}
    out = {}
    for i in range(dyn.n):
        out[dyn.q[i]] = sp.Symbol(f"θ{i + 1}")
        out[dyn.qd[i]] = sp.Symbol(f"θ\u0307{i + 1}")
        out[dyn.qdd[i]] = sp.Symbol(f"θ\u0308{i + 1}")
    return out


def _text(expr: sp.Expr, dyn: SymbolicDynamics) -> str:
    return sp.sstr(expr.xreplace(_names(dyn))).replace("**", "^").replace("*", "·")


def _latex(expr: sp.Expr, dyn: SymbolicDynamics) -> str:
    from ..symbolic.codegen import _latex_names

    return sp.latex(expr, symbol_names=_latex_names(dyn))


def corrections(
    model: Any,
    dyn: SymbolicDynamics,
    joints: list[int],
    *,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    prismatic: set[int] | None = None,
) -> list[JointCorrection]:
    """The correction of each of ``joints`` (1-based).

    Args:
        model: an object with ``sympy_tau`` (exact), or ``inverse_dynamics(q, qd, qdd)`` on (N, n) arrays.
        dyn: the correct equations (:func:`~spacearm_pin.symbolic.derive.derive`).
        joints: the failing joints.
        lower: lower end of the joint positions to fit on [rad or m], shape (n,) (default -pi).
        upper: upper end, shape (n,) (default +pi).
        prismatic: 0-based indices of prismatic joints (no trigonometric slips of them).
    """
    exact = getattr(model, "sympy_tau", None)
    out = []
    for joint in joints:
        i = joint - 1
        correct = state_table(dyn.tau[i], dyn)
        if exact is not None:
            by_name = {s.name: s for s in [*dyn.q, *dyn.qd, *dyn.qdd, *dyn.symbols.values()]}
            given = sp.sympify(exact[i])
            expr = given.xreplace({s: by_name.get(s.name, s) for s in given.free_symbols})
            if not dyn.symbols:  # the correct equation is in numbers (beyond 3 joints): so is the model's
                values = dict(getattr(model, "parameter_values", {}))
                expr = expr.xreplace({s: sp.Float(values[s.name], 17) for s in expr.free_symbols if s.name in values})
            found = state_table(expr, dyn)
            out.append(_compare(joint, correct, found, None, dyn, exact=True, r2=None))
            continue
        n = dyn.n
        lo = np.full(n, -np.pi) if lower is None else np.maximum(lower, -np.pi)
        hi = np.full(n, np.pi) if upper is None else np.minimum(upper, np.pi)
        keys, (q, qd, qdd), a = _fit_basis(dyn, i, correct, lo, hi, prismatic or set())
        b = np.asarray(model.inverse_dynamics(q, qd, qdd), dtype=float)[:, i]
        if not np.all(np.isfinite(b)):
            raise ValueError("the model is not finite on the fit's states")
        coef = _least_squares(a, b)
        residual = b - a @ coef
        r2 = 1.0 - float(residual @ residual) / max(float(b @ b), 1e-300)
        fitted = {k: float(c) for k, c in zip(keys, coef, strict=True)}
        out.append(_compare(joint, correct, None, fitted, dyn, exact=False, r2=r2))
    return out


def _compare(
    joint: int,
    correct: dict[sp.Expr, sp.Expr],
    found: dict[sp.Expr, sp.Expr] | None,
    fitted: dict[sp.Expr, float] | None,
    dyn: SymbolicDynamics,
    *,
    exact: bool,
    r2: float | None,
) -> JointCorrection:
    subs = {dyn.symbols[n]: v for n, v in dyn.values.items() if n in dyn.symbols}

    def value(e: sp.Expr) -> float:
        return float(e.xreplace(subs)) if e != 0 else 0.0

    scale = max([abs(value(c)) for c in correct.values()] + [1e-300])
    keys = list(correct) + [k for k in (found or fitted or {}) if k not in correct]
    if fitted is not None:  # the largest differences only: a fit of a model far off is no list of slips

        def off(k: sp.Expr) -> float:
            return abs(fitted.get(k, 0.0) - value(correct.get(k, sp.Integer(0))))

        keys = sorted((k for k in keys if off(k) > DIFFERENCE_RTOL * scale), key=off, reverse=True)[:MAX_TERMS]
    terms: list[TermCorrection] = []
    keyed: dict[int, sp.Expr] = {}
    for key in keys:
        c = correct.get(key, sp.Integer(0))
        if exact:
            m = (found or {}).get(key, sp.Integer(0))
            if sp.expand(m - c) == 0:
                continue
            m_value, m_expr, factor = value(m), m, None
            if c != 0 and m != 0:
                ratio = sp.nsimplify(sp.cancel(m / c))
                factor = str(ratio) if ratio.is_Rational else None
        else:
            m_value = (fitted or {}).get(key, 0.0)
            if abs(m_value - value(c)) <= DIFFERENCE_RTOL * scale:
                continue
            m_expr, factor = (
                (None, None) if abs(m_value) <= DIFFERENCE_RTOL * scale else _recognise(m_value, key, correct, dyn)
            )
            if abs(m_value) <= DIFFERENCE_RTOL * scale:
                m_expr, m_value = sp.Integer(0), 0.0
        rates = _rate_degree(key, dyn)
        if c == 0:
            kind = "not rigid-body" if rates[0] not in (0, 2) or (rates[0] and rates[1]) or rates[1] > 1 else "extra"
        elif m_expr == 0:
            kind = "missing"
        elif factor is not None:
            kind = "factor"
        else:
            kind = "wrong"
        model_text = _text(m_expr, dyn) if m_expr is not None else f"{m_value:.6g}"
        correct_text = _text(c, dyn)
        term_text = _text(key, dyn)
        model_tex = _latex(m_expr, dyn) if m_expr is not None else f"{m_value:.6g}"
        latex = (
            rf"\left({model_tex}\right) {_latex(key, dyn)} \quad\text{{where the correct term is}}\quad "
            rf"\left({_latex(c, dyn)}\right) {_latex(key, dyn)}"
        )
        reading = _reading(m_value, c, dyn) if kind in ("factor", "wrong") and not exact else ""
        terms.append(
            TermCorrection(
                joint=joint, kind=kind, term=term_text, model=model_text, correct=correct_text, factor=factor,
                model_value=m_value, correct_value=value(c), recognised=m_expr is not None, latex=latex,
                reading=reading,
            )
        )  # fmt: skip
        keyed[len(terms) - 1] = key
    terms = _pair_trig_swaps(terms, keyed)
    from ..symbolic.codegen import to_text

    corrected = "\n".join(line for line in to_text(dyn, joint).splitlines() if line and not line.startswith("#"))
    corrected_latex = rf"\tau_{{{joint}}} = " + _latex(dyn.tau[joint - 1], dyn)
    return JointCorrection(joint, terms, corrected, corrected_latex, exact, r2)


#: Up to this many joints the correct equation is symbolic in the robot's parameters; beyond,
#: it is derived with the URDF's numbers (ur5 in symbols also works, 33 s against 10 s under load,
#: but its ~40 parameters make the recognition slow and its readings many).
SYMBOLIC_CORRECTION_DOF = 3


_DERIVED: dict[tuple[str, int, bytes], SymbolicDynamics] = {}


def _derived(robot: Any) -> SymbolicDynamics:
    """``derive`` of the robot at its gravity, kept for the last few URDFs (by path and modification time)."""
    import os

    from ..symbolic.derive import derive

    pmodel = robot.model
    gravity = np.asarray(pmodel.gravity.linear, dtype=float)
    key = (str(robot.path), os.stat(robot.path).st_mtime_ns, gravity.tobytes())
    if key not in _DERIVED:
        if len(_DERIVED) >= 4:
            _DERIVED.pop(next(iter(_DERIVED)))
        _DERIVED[key] = derive(robot, gravity=gravity, numbers=pmodel.nv > SYMBOLIC_CORRECTION_DOF)
    return _DERIVED[key]


def corrections_for(model: Any, robot: Any, joints: list[int]) -> list[JointCorrection]:
    """The corrections of the failing ``joints`` (1-based) of a model on a fixed-base robot.

    Returns an empty list for a robot beyond :data:`~spacearm_pin.symbolic.derive.MAX_DERIVE_DOF`
    joints (the numeric hint stays) or whose derivation fails (never a crash of the verifier).
    """
    from ..model.batch import check_one_dof_joints
    from ..symbolic.derive import MAX_DERIVE_DOF

    pmodel = robot.model
    if not joints or pmodel.nv > MAX_DERIVE_DOF:
        return []
    try:
        check_one_dof_joints(pmodel)
        dyn = _derived(robot)
    except Exception:  # a derivation problem must not break a verification
        return []
    lower = np.asarray(pmodel.lowerPositionLimit, dtype=float)
    upper = np.asarray(pmodel.upperPositionLimit, dtype=float)
    prismatic = set()
    lo, hi = np.full(pmodel.nv, -np.pi), np.full(pmodel.nv, np.pi)
    for k in range(1, pmodel.njoints):
        joint = pmodel.joints[k]
        if joint.nq == 1:
            lo[joint.idx_v], hi[joint.idx_v] = lower[joint.idx_q], upper[joint.idx_q]
            if joint.shortname().removeprefix("JointModel").startswith("P"):
                prismatic.add(joint.idx_v)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    try:
        return corrections(model, dyn, joints, lower=lo, upper=hi, prismatic=prismatic)
    except Exception:  # the model failing on the fit's states (its verdict stands): no correction
        return []
