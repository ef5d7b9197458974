"""Recognising a fitted coefficient in the robot's symbols: a factor, a swapped parameter, a product.

Used by :mod:`.correction`; the readings are tried in a fixed order of preference (see
:func:`_recognise`).
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import sympy as sp

from ..symbolic.derive import SymbolicDynamics

#: Relative tolerance of recognising a number as a rational times a parameter product.
RECOGNISE_RTOL = 1e-7
#: Small rationals tried as factors.
FACTORS = sorted(
    {Fraction(p, q) for p in range(-4, 5) for q in (1, 2, 3, 4) if p != 0},
    key=lambda f: (abs(f.numerator) + f.denominator, -f),
)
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
