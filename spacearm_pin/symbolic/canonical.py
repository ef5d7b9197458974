"""A canonical form of trigonometric polynomials: every product of sines and cosines made a sum.

After :func:`canonical`, an expression is a sum of (coefficients) x ``sin`` or ``cos`` of integer
combinations of angles, in which two equal expressions have the same terms: what ``derive``
prints and what the correction compares, without ``simplify()``.
"""

from __future__ import annotations

import sympy as sp


def canonical(expr: sp.Expr) -> sp.Expr:
    """``expr`` expanded with every product of sines and cosines turned into a sum.

    The result is a sum of (parameters) x ``sin``/``cos`` of integer combinations of the angles, a
    form in which two equal expressions have the same terms. The product-to-sum identities are
    applied factor by factor on a table of (kind, angle) -> coefficient (SymPy's ``TR8`` does the
    same on expression trees, 100x slower on the products of a 6-joint robot).
    """
    expr = sp.expand(expr)
    if not expr.has(sp.sin, sp.cos):
        return expr
    total: dict[tuple[str, sp.Expr], list[sp.Expr]] = {}
    for term in sp.Add.make_args(expr):
        rest: list[sp.Expr] = []
        partial: dict[tuple[str, sp.Expr], sp.Rational] = {("1", sp.Integer(0)): sp.Integer(1)}
        for factor in sp.Mul.make_args(term):
            base, exp = factor.as_base_exp()
            if isinstance(base, (sp.sin, sp.cos)) and exp.is_Integer and exp > 0:
                kind = "sin" if isinstance(base, sp.sin) else "cos"
                for _ in range(int(exp)):
                    partial = _times(partial, kind, base.args[0])
            else:
                rest.append(factor)
        coefficient = sp.Mul(*rest)
        for key, c in partial.items():
            total.setdefault(key, []).append(c * coefficient)
    out = []
    for (kind, angle), parts in total.items():
        function = {"1": lambda _: sp.Integer(1), "sin": sp.sin, "cos": sp.cos}[kind]
        out.append(sp.expand(sp.Add(*parts)) * function(angle))
    return sp.expand(sp.Add(*out))


def _trig(kind: str, angle: sp.Expr) -> tuple[str, sp.Expr, int]:
    """``kind(angle)`` normalised: a positive leading sign, sin 0 = 0, cos 0 = 1 -> (kind, angle, sign)."""
    angle = sp.expand(angle)
    if angle == 0:
        return ("1", sp.Integer(0), 1) if kind != "sin" else ("1", sp.Integer(0), 0)
    if angle.could_extract_minus_sign():
        return (kind, -angle, -1 if kind == "sin" else 1)
    return (kind, angle, 1)


def _times(
    partial: dict[tuple[str, sp.Expr], sp.Rational], kind: str, angle: sp.Expr
) -> dict[tuple[str, sp.Expr], sp.Rational]:
    """The table ``partial`` (a sum of c * kind(angle)) multiplied by ``kind(angle)``."""
    out: dict[tuple[str, sp.Expr], sp.Rational] = {}
    half = sp.Rational(1, 2)

    def add(k: str, a: sp.Expr, c: sp.Rational) -> None:
        k, a, sign = _trig(k, a)
        if sign:
            out[(k, a)] = out.get((k, a), sp.Integer(0)) + sign * c

    for (k2, a2), c in partial.items():
        if k2 == "1":
            add(kind, angle, c)
        elif k2 == "cos" and kind == "cos":
            add("cos", a2 - angle, half * c)
            add("cos", a2 + angle, half * c)
        elif k2 == "sin" and kind == "sin":
            add("cos", a2 - angle, half * c)
            add("cos", a2 + angle, -half * c)
        elif k2 == "sin":  # sin a2 cos angle
            add("sin", a2 + angle, half * c)
            add("sin", a2 - angle, half * c)
        else:  # cos a2 sin angle
            add("sin", angle + a2, half * c)
            add("sin", angle - a2, half * c)
    return {key: c for key, c in out.items() if c != 0}
