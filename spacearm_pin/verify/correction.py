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

import itertools
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from ..symbolic.derive import SymbolicDynamics, canonical

#: Seeded states of the fit, and their seed.
FIT_STATES, FIT_SEED = 1500, 1234
#: A fitted coefficient differs from the correct one beyond this fraction of the joint's largest.
DIFFERENCE_RTOL = 1e-6
#: Relative tolerance of recognising a number as a rational times a parameter product.
RECOGNISE_RTOL = 1e-7
#: At most this many differing terms are listed per joint (the largest differences).
MAX_TERMS = 16
#: Small rationals tried as factors.
FACTORS = sorted(
    {Fraction(p, q) for p in range(-4, 5) for q in (1, 2, 3, 4) if p != 0},
    key=lambda f: (abs(f.numerator) + f.denominator, -f),
)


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


def state_table(expr: sp.Expr, dyn: SymbolicDynamics) -> dict[sp.Expr, sp.Expr]:
    """``expr`` as {state term: coefficient}.

    The state terms are products of rates, accelerations, one sine or cosine and prismatic
    positions; the coefficients are in parameters and numbers.
    """
    state = set(dyn.q) | set(dyn.qd) | set(dyn.qdd)
    out: dict[sp.Expr, sp.Expr] = {}
    for term in sp.Add.make_args(canonical(expr)):
        inside: list[sp.Expr] = []
        outside: list[sp.Expr] = []
        for factor in sp.Mul.make_args(term):
            (inside if factor.free_symbols & state else outside).append(factor)
        key = sp.Mul(*inside)
        out[key] = out.get(key, sp.Integer(0)) + sp.Mul(*outside)
    return {k: sp.expand(v) for k, v in out.items() if sp.expand(v) != 0}


def _rate_degree(key: sp.Expr, dyn: SymbolicDynamics) -> tuple[int, int]:
    poly = sp.Poly(key.as_independent(*dyn.qd, *dyn.qdd)[1], *dyn.qd, *dyn.qdd) if key.has(*dyn.qd, *dyn.qdd) else None
    if poly is None:
        return 0, 0
    degrees = poly.monoms()[0]
    n = dyn.n
    return sum(degrees[:n]), sum(degrees[n:])


#: Up to this many joints the fit also tries other angles and fourth-order rates (beyond, their
#: number outgrows any sample: only the correct terms and sine for cosine are fitted).
WIDE_BASIS_DOF = 3


def _slip_terms(correct: dict[sp.Expr, sp.Expr], dyn: SymbolicDynamics, prismatic: set[int]) -> list[sp.Expr]:
    """State terms of typical slips: sin for cos, other angles, fourth-order rates."""
    wide = dyn.n <= WIDE_BASIS_DOF
    angles = [dyn.q[i] for i in range(dyn.n) if i not in prismatic]
    frequencies = set(angles) | {2 * a for a in angles}
    frequencies |= {a + b for a, b in itertools.combinations(angles, 2)} | {
        a - b for a, b in itertools.combinations(angles, 2)
    }
    rate_parts = set()
    out: set[sp.Expr] = set()
    for key in correct:
        trig = [f for f in sp.Mul.make_args(key) if isinstance(f, (sp.sin, sp.cos))]
        rest = key / trig[0] if trig else key
        rate_parts.add(rest)
        if trig:
            swapped = (sp.cos if isinstance(trig[0], sp.sin) else sp.sin)(trig[0].args[0])
            out.add(sp.expand(rest * swapped))
        if wide and _rate_degree(key, dyn) == (2, 0):
            for a, b in itertools.combinations_with_replacement(dyn.qd, 2):
                out.add(key * a * b)
    for rest in rate_parts if wide else ():
        out.add(rest)
        for f in frequencies:
            out.add(rest * sp.sin(f))
            out.add(rest * sp.cos(f))
    return [k for k in sorted(out, key=sp.default_sort_key) if k not in correct]


#: Factors tried first against the correct coefficient (the usual slips: a sign, a doubled or halved term).
COMMON_FACTORS = (Fraction(-1), Fraction(2), Fraction(1, 2), Fraction(-2), Fraction(-1, 2))


def _match(value: float, target: float) -> bool:
    return abs(value - target) <= RECOGNISE_RTOL * max(abs(value), abs(target))


def _recognise(
    value: float, key: sp.Expr, correct: dict[sp.Expr, sp.Expr], dyn: SymbolicDynamics
) -> tuple[sp.Expr | None, str | None]:
    """``value`` (the model's coefficient of ``key``) as (expression, factor vs correct), or (None, None).

    Tried in this order (the robot's parameters may coincide, e.g. the arm's m2 = m3 and l2 = 2 l2c:
    the first reading found is given): a common factor times the correct coefficient; the
    correct coefficient with one l_i and l_ic exchanged; a small rational times a parameter
    monomial of the correct coefficient of the same term, then of the terms with the same rates,
    then of the joint's equation, then any product of up to three parameters; last, any small
    rational factor of the correct coefficient.
    """
    subs = {dyn.symbols[n]: v for n, v in dyn.values.items() if n in dyn.symbols}
    c = correct.get(key, sp.Integer(0))
    c_value = float(c.xreplace(subs)) if c != 0 else 0.0
    if c_value != 0.0:
        for f in COMMON_FACTORS:
            if _match(value, float(f) * c_value):
                return sp.Rational(f.numerator, f.denominator) * c, str(f)
        for a, b in _length_swaps(dyn):
            for old, new in ((a, b), (b, a)):
                swapped = c.xreplace({old: new})
                if swapped != c and _match(float(swapped.xreplace(subs)), value):
                    return swapped, None
    factors = np.array([float(f) for f in FACTORS])
    for group in _product_groups(key, correct, dyn):
        if not group:
            continue
        values = np.array([v for _, v in group])
        targets = factors[:, None] * values[None, :]  # (factor, product), factors in order of preference
        hits = np.abs(value - targets) <= RECOGNISE_RTOL * np.maximum(abs(value), np.abs(targets))
        if hits.any():
            f_index, p_index = np.unravel_index(int(np.argmax(hits.ravel())), hits.shape)
            f = FACTORS[int(f_index)]
            return sp.Rational(f.numerator, f.denominator) * group[int(p_index)][0], None
    if c_value != 0.0:
        for f in FACTORS:
            if _match(value, float(f) * c_value):
                return sp.Rational(f.numerator, f.denominator) * c, str(f)
    return None, None


def _reading(model_value: float, c: sp.Expr, dyn: SymbolicDynamics) -> str:
    """The model's coefficient as the correct one with one parameter for another, in words, or ''."""
    subs = {dyn.symbols[n]: v for n, v in dyn.values.items() if n in dyn.symbols}
    if c == 0 or not subs:
        return ""
    for a, b in _length_swaps(dyn):
        for old, new in ((b, a), (a, b)):
            swapped = c.xreplace({old: new})
            if swapped != c and _match(float(swapped.xreplace(subs)), model_value):
                return f"{new} for {old}"
    difference = model_value - float(c.xreplace(subs))
    present = sorted(c.free_symbols, key=lambda x: x.name)
    for old in present:  # a parameter of the same kind first: an inertia for an inertia, a length for a length
        for new in sorted(dyn.symbols.values(), key=lambda x: x.name[0] != old.name[0]):
            if new != old and _match(float((new - old).xreplace(subs)), difference):
                return f"{new} for {old}"
    return ""


def _length_swaps(dyn: SymbolicDynamics) -> list[tuple[sp.Symbol, sp.Symbol]]:
    out = []
    for name, symbol in dyn.symbols.items():
        if name.endswith("c") and name[:-1] in dyn.symbols:
            out.append((dyn.symbols[name[:-1]], symbol))
    return out


def _rate_part(key: sp.Expr) -> sp.Expr:
    return sp.Mul(*[f for f in sp.Mul.make_args(key) if not isinstance(f, (sp.sin, sp.cos))])


_PRODUCTS: dict[tuple[tuple[str, float], ...], list[tuple[sp.Expr, float]]] = {}


def _all_products(dyn: SymbolicDynamics) -> list[tuple[sp.Expr, float]]:
    """Every product of one to three parameters with its value (built once per parameter set)."""
    key = tuple((n, v) for n, v in dyn.values.items() if n in dyn.symbols)
    if key not in _PRODUCTS:
        items = [(dyn.symbols[n], v) for n, v in key]
        out = []
        for degree in (1, 2, 3):
            for combo in itertools.combinations_with_replacement(items, degree):
                out.append((sp.Mul(*[c[0] for c in combo]), float(np.prod([c[1] for c in combo]))))
        _PRODUCTS.clear()
        _PRODUCTS[key] = out
    return _PRODUCTS[key]


def _product_groups(
    key: sp.Expr, correct: dict[sp.Expr, sp.Expr], dyn: SymbolicDynamics
) -> list[list[tuple[sp.Expr, float]]]:
    """Parameter monomials in order of preference (see :func:`_recognise`), with their values."""
    subs = {dyn.symbols[n]: v for n, v in dyn.values.items() if n in dyn.symbols}
    seen: set[sp.Expr] = set()

    def group(coefficients: list[sp.Expr]) -> list[tuple[sp.Expr, float]]:
        out = []
        for coefficient in coefficients:
            for term in sp.Add.make_args(coefficient):
                monomial = term.as_coeff_Mul()[1]
                if monomial != 1 and monomial not in seen:
                    seen.add(monomial)
                    out.append((monomial, float(monomial.xreplace(subs))))
        return out

    rate = _rate_part(key)
    groups = [
        group([correct[key]] if key in correct else []),
        group([c for k, c in correct.items() if _rate_part(k) == rate]),
        group(list(correct.values())),
    ]
    groups.append([(m, v) for m, v in _all_products(dyn) if m not in seen])
    return [[(m, v) for m, v in g if v != 0.0] for g in groups]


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


def _evaluate_terms(
    keys: list[sp.Expr], dyn: SymbolicDynamics, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    function = sp.lambdify([*dyn.q, *dyn.qd, *dyn.qdd], keys, modules="numpy", cse=True)
    values = function(*q.T, *qd.T, *qdd.T)
    return np.stack([np.broadcast_to(np.asarray(v, dtype=float), (q.shape[0],)) for v in values], axis=1)


def _states(
    dyn: SymbolicDynamics, lower: np.ndarray, upper: np.ndarray, count: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(FIT_SEED)
    q = rng.uniform(lower, upper, size=(count, dyn.n))
    qd = rng.uniform(-1.0, 1.0, size=(count, dyn.n))
    qdd = rng.uniform(-1.0, 1.0, size=(count, dyn.n))
    return q, qd, qdd


#: The fit's basis (state terms, states, their values) of the last few (equation, joint, ranges).
_BASES: dict[tuple[int, int, bytes, bytes, tuple[int, ...]], tuple[Any, ...]] = {}
_BASES_KEPT = 8


def _fit_basis(
    dyn: SymbolicDynamics, i: int, correct: dict[sp.Expr, sp.Expr], lo: np.ndarray, hi: np.ndarray, prismatic: set[int]
) -> tuple[list[sp.Expr], tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    key = (id(dyn), i, lo.tobytes(), hi.tobytes(), tuple(sorted(prismatic)))
    if key not in _BASES:
        keys = list(correct) + _slip_terms(correct, dyn, prismatic)
        states = _states(dyn, lo, hi, max(FIT_STATES, 2 * len(keys)))
        if len(_BASES) >= _BASES_KEPT:
            _BASES.pop(next(iter(_BASES)))
        _BASES[key] = (dyn, keys, states, _evaluate_terms(keys, dyn, *states))  # dyn kept: its id stays unique
    _, keys, states, values = _BASES[key]
    return keys, states, values


def _least_squares(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Min |a x - b| by the normal equations, columns scaled to unit norm.

    The state terms are sines and cosines times rate monomials of order one on the fit's states,
    well conditioned; an SVD when they are singular (a slip term equal to another on these states).
    """
    norms = np.linalg.norm(a, axis=0)
    norms[norms == 0.0] = 1.0
    scaled = a / norms
    gram = scaled.T @ scaled
    try:
        x = np.linalg.solve(gram, scaled.T @ b)
        if np.linalg.cond(gram) > 1e10:
            raise np.linalg.LinAlgError("ill-conditioned")
    except np.linalg.LinAlgError:
        x = np.linalg.lstsq(scaled, b, rcond=None)[0]
    return x / norms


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
