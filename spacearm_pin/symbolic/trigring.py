"""The mass matrix and the potential of a chain in SymPy's sparse polynomial ring, then made canonical.

SymPy's expression trees (``Add``, ``Mul``, ``expand``) spend most of their time on hashing,
sorting and assumptions: on a 6-joint chain whose axes, once the fixed rotations are moved to
the front (:class:`~.kinematics.Chain`), point along several directions (kinova's, or a URDF
origin rotated by ``rpy="1.5708 ..."`` rather than pi/2 to 11 digits) the products of the
Jacobian columns took over 10 minutes, and turning products of sines and cosines into sums
as many again. Here every sine and cosine is written with ``z_a = exp(i a)`` and ``u_a = exp(-i a)``
(``cos a = (z_a + u_a)/2``, ``sin a = (z_a - u_a)/(2i)``), one pair per angle ``a`` the chain's
rotations use (a joint angle or a sum of them): a product of sines and cosines is then a
product of monomials, already the sum of the product-to-sum identities, and the arithmetic is
SymPy's polynomial ring (:func:`sympy.polys.rings.ring`, dicts of exponent tuples) in those, the
prismatic joint positions and the parameters, over the rationals, with ``i`` one more generator (URDF floats
enter as the exact binary fractions they are). Only the result becomes an expression, the real part
term by term, in the canonical form of :func:`~.canonical.canonical`.

Frames and the method are those of :class:`~.kinematics.Chain` and :func:`~.derive.mass_matrix`.
"""

from __future__ import annotations

from typing import Any

import sympy as sp
from sympy.core.add import _addsort
from sympy.polys.domains import QQ
from sympy.polys.rings import PolyElement, PolyRing

from .canonical import _trig
from .kinematics import Chain, MassElement

#: A coefficient whose denominator (reduced) is at most this stays an exact rational in the output
#: (the 1/2 of the product-to-sum identities, a URDF's 0.25); larger ones came from floats and are
#: written as 17-digit Floats, as the expression path writes them.
EXACT_DENOMINATOR = 1 << 12

Vec = list[PolyElement]
Mat = list[list[PolyElement]]


class TrigRing:
    """A chain's rotations, positions and Jacobian columns as ring elements.

    Args:
        chain: the chain (its joints, their parameters and angles).
        elements: the mass elements on its bodies.
        extra: further expressions whose symbols must be generators (e.g. gravity).
        values: parameter symbol -> value to substitute as it enters (``--numbers``: the ring's
            generators are then the angles' and the prismatic joints' only).
    """

    def __init__(
        self,
        chain: Chain,
        elements: list[MassElement],
        extra: tuple[sp.Expr, ...] = (),
        values: dict[sp.Symbol, float] | None = None,
    ):
        self.chain = chain
        self._values = {symbol: sp.Rational(value) for symbol, value in (values or {}).items()}
        self._floats = values is not None
        n = len(chain.joints)
        self.pairs = [(a, b) for b in range(n) for a in [-1, *range(n)] if a != b and chain.is_ancestor(a, b)]
        self._factors = {pair: chain.factors(*pair) for pair in self.pairs}
        angles: list[sp.Expr] = []
        for _, factors in self._factors.values():
            angles += [angle for _, angle in factors if angle not in angles]
        self.angles = angles
        symbols: set[sp.Symbol] = set()
        for joint in chain.joints:
            symbols |= joint.translation.free_symbols
        for element in elements:
            symbols |= element.com.free_symbols | element.inertia.free_symbols | sp.sympify(element.mass).free_symbols
        for expr in extra:
            symbols |= sp.sympify(expr).free_symbols
        prismatic = [chain.q[j.index] for j in chain.joints if j.prismatic]
        symbols -= set(chain.q) | set(self._values)
        m = len(angles)
        self.trig_count = 2 * m + 1
        exps = [sp.Dummy(f"z{k}") for k in range(m)] + [sp.Dummy(f"u{k}") for k in range(m)] + [sp.Dummy("i")]
        self.gens: list[sp.Symbol] = [*exps, *prismatic, *sorted(symbols, key=str)]
        self.ring: PolyRing = PolyRing(self.gens, QQ)
        self._gen = dict(zip(self.gens, self.ring.gens, strict=True))
        zs, us, i = self.ring.gens[:m], self.ring.gens[m : 2 * m], self.ring.gens[2 * m]
        self._cos = [(z + u) * QQ(1, 2) for z, u in zip(zs, us, strict=True)]
        self._sin = [(z - u) * i * QQ(-1, 2) for z, u in zip(zs, us, strict=True)]
        self._rotations: dict[tuple[int, int], Mat] = {}
        self._columns: dict[int, tuple[MassElement, list[tuple[Vec, Vec] | None]]] = {}
        self._functions: dict[tuple[str, tuple[int, ...]], tuple[sp.Expr, int]] = {}
        self._frequencies = [tuple(int(angle.coeff(q)) for q in chain.q) for angle in angles]

    # conversion in
    def element(self, expr: Any) -> PolyElement:
        """A polynomial expression in the parameters (and prismatic positions) as a ring element."""
        expr = sp.sympify(expr).xreplace(self._values)
        expr = expr.xreplace({f: sp.Rational(f) for f in expr.atoms(sp.Float)})
        return self.ring.from_expr(expr) if expr.free_symbols else self.ring.ground_new(QQ.from_sympy(expr))

    def vector(self, values: sp.Matrix) -> Vec:
        """A (3, 1) matrix of such expressions as a ring vector."""
        return [self.element(values[i]) for i in range(3)]

    def matrix(self, values: sp.Matrix) -> Mat:
        """A (3, 3) matrix of such expressions as a ring matrix (rows)."""
        return [[self.element(values[i, j]) for j in range(3)] for i in range(3)]

    # kinematics
    def rotation(self, ancestor: int, body: int) -> Mat:
        """:meth:`Chain.rotation` as ring elements."""
        key = (ancestor, body)
        if ancestor == body:
            return _identity(self.ring)
        if key not in self._rotations:
            fixed, factors = self._factors[key]
            out = self.matrix(fixed)
            for axis, angle in factors:
                k = self.angles.index(angle)
                out = self.reduced(_matmul(out, self._axis_rotation(axis, self._cos[k], self._sin[k])))
            self._rotations[key] = out
        return self._rotations[key]

    def _axis_rotation(self, axis: sp.Matrix, c: PolyElement, s: PolyElement) -> Mat:
        a = [self.element(axis[i]) for i in range(3)]
        k = [[self.ring.zero, -a[2], a[1]], [a[2], self.ring.zero, -a[0]], [-a[1], a[0], self.ring.zero]]
        k2 = _matmul(k, k)
        one = self.ring.one
        zero = self.ring.zero
        return [[(one if i == j else zero) + s * k[i][j] + (one - c) * k2[i][j] for j in range(3)] for i in range(3)]

    def _moved(self, k: int) -> Vec:
        joint = self.chain.joints[k]
        moved = joint.translation
        if joint.prismatic:
            moved = moved + joint.rotation * joint.axis * self.chain.q[k]
        return self.vector(moved)

    def origin_in(self, joint: int, body: int) -> Vec:
        """:meth:`Chain.origin_in` as ring elements."""
        out = [self.ring.zero] * 3
        for k in self.chain.path(joint, body):
            out = _add(out, _matvec(_transpose(self.rotation(self.chain.joints[k].parent, body)), self._moved(k)))
        return out

    def world_position(self, body: int, point: Vec) -> Vec:
        """:meth:`Chain.world_position` as ring elements."""
        out = _matvec(self.rotation(-1, body), point)
        for k in self.chain.path(-1, body):
            parent = self.chain.joints[k].parent
            moved = self._moved(k)
            out = _add(out, _matvec(self.rotation(-1, parent), moved) if parent >= 0 else moved)
        return out

    def columns(self, element: MassElement, n: int) -> list[tuple[Vec, Vec] | None]:
        """Per joint: (linear velocity of the CoM, angular velocity) columns in the body's frame, or None."""
        if id(element) not in self._columns:
            self._columns[id(element)] = (element, self._new_columns(element, n))
        return self._columns[id(element)][1]

    def products(self, elements: list[MassElement], n: int) -> int:
        """How many term products the mass matrix takes: its work, known before it is done.

        The sum over the elements and the pairs of columns ``i <= j`` of the terms of one times those
        of the other (linear, plus three times angular: the inertia between them).
        """
        total = 0
        for element in elements:
            sizes = [
                None if c is None else (sum(len(x) for x in c[0]), sum(len(x) for x in c[1]))
                for c in self.columns(element, n)
            ]
            for i, si in enumerate(sizes):
                for sj in sizes[i:]:
                    if si is not None and sj is not None:
                        total += si[0] * sj[0] + 3 * si[1] * sj[1]
        return total

    def _new_columns(self, element: MassElement, n: int) -> list[tuple[Vec, Vec] | None]:
        com = self.vector(element.com)
        out: list[tuple[Vec, Vec] | None] = []
        for j in range(n):
            if not self.chain.is_ancestor(j, element.body):
                out.append(None)
                continue
            joint = self.chain.joints[j]
            axis = _matvec(_transpose(self.rotation(j, element.body)), self.vector(joint.axis))
            if joint.prismatic:
                out.append((axis, [self.ring.zero] * 3))
            else:
                out.append((self.reduced(_cross(axis, _add(self.origin_in(j, element.body), com))), axis))
        return out

    def reduced(self, values: list) -> list:
        """Ring vectors or matrices with every ``z_a u_a`` made 1 (a smaller sum, the same value)."""
        if isinstance(values, PolyElement):
            return self.reduce(values)  # type: ignore[return-value]
        return [self.reduced(v) for v in values]

    def reduce(self, poly: PolyElement) -> PolyElement:
        """``poly`` with every ``z_a u_a`` made 1 and ``i^2`` made -1."""
        m = len(self.angles)
        out: dict[tuple[int, ...], Any] = {}
        for monom, coeff in poly.items():
            if monom[2 * m] > 1 or any(monom[k] and monom[m + k] for k in range(m)):
                low = [min(monom[k], monom[m + k]) for k in range(m)]
                e = monom[2 * m]
                if e // 2 % 2:
                    coeff = -coeff
                monom = tuple(
                    [monom[k] - low[k] for k in range(m)]
                    + [monom[m + k] - low[k] for k in range(m)]
                    + [e % 2, *monom[2 * m + 1 :]]
                )
            out[monom] = out.get(monom, QQ.zero) + coeff
        return self.ring.from_dict({k: c for k, c in out.items() if c})

    # conversion out
    def diff(self, poly: PolyElement, k: int) -> PolyElement:
        """``d poly / d q_k`` (``d z_a / d q_k = i (d a / d q_k) z_a``, a prismatic position as a polynomial)."""
        m = len(self.angles)
        weights = [f[k] for f in self._frequencies]
        q = self.chain.q[k]
        position = self.gens.index(q) if q in self.gens else None
        out: dict[tuple[int, ...], Any] = {}
        for monom, coeff in poly.items():
            w = sum(weights[a] * (monom[a] - monom[m + a]) for a in range(m) if weights[a])
            if w:
                key = (*monom[: 2 * m], monom[2 * m] + 1, *monom[2 * m + 1 :])
                out[key] = out.get(key, QQ.zero) + w * coeff
            if position is not None and monom[position]:
                key = (*monom[:position], monom[position] - 1, *monom[position + 1 :])
                out[key] = out.get(key, QQ.zero) + monom[position] * coeff
        return self.reduce(self.ring.from_dict({key: c for key, c in out.items() if c}))

    def canonical(self, poly: PolyElement) -> sp.Expr:
        """The ring element's real part as an expression in :func:`~.canonical.canonical` form.

        A term ``c z^f u^g`` is ``c exp(i (f - g) . a)``, whose real part is
        ``Re(c) cos((f - g) . a) - Im(c) sin((f - g) . a)`` (``i`` is a generator too, ``i^2 = -1``).
        """
        m = len(self.angles)
        n = len(self.chain.q)
        t = self.trig_count
        frequencies = self._frequencies
        total: dict[tuple[str, tuple[int, ...]], dict[tuple[int, ...], Any]] = {}
        for monom, coeff in poly.items():
            rest = (0,) * t + monom[t:]
            f = [0] * n
            for k in range(m):
                e = monom[k] - monom[m + k]
                if e:
                    for i, v in enumerate(frequencies[k]):
                        f[i] += e * v
            if monom[2 * m] % 2:  # an imaginary coefficient i^e c
                pair = (("cos", QQ.zero), ("sin", -coeff if monom[2 * m] % 4 == 1 else coeff))
            else:
                pair = (("cos", coeff if monom[2 * m] % 4 == 0 else -coeff), ("sin", QQ.zero))
            for kind, c in pair:
                if c:
                    kind2, frequency, sign = _normalised(kind, tuple(f))
                    if sign:
                        row = total.setdefault((kind2, frequency), {})
                        row[rest] = row.get(rest, QQ.zero) + sign * c
        terms = []
        for (kind, frequency), row in total.items():
            function, sign = self._function(kind, frequency)
            for rest, c in row.items():
                if c:
                    factors = self._monomial(rest)
                    number = _number(sign * c, self._floats)
                    terms.append(_term(number, function) if not factors else sp.Mul(number, *factors, function))
        # the terms are distinct products: SymPy's own order of an Add's terms, without its collection
        return sp.Add._from_args(_addsort_copy(terms)) if len(terms) > 1 else (terms[0] if terms else sp.Integer(0))

    def _function(self, kind: str, frequency: tuple[int, ...]) -> tuple[sp.Expr, int]:
        """``(kind(angle), sign)`` of a frequency vector, the angle's sign normalised as :func:`canonical` does."""
        key = (kind, frequency)
        if key not in self._functions:
            if kind == "1":
                self._functions[key] = (sp.Integer(1), 1)
            else:
                angle = sp.Add(*[f * q for f, q in zip(frequency, self.chain.q, strict=True) if f])
                kind2, angle2, sign = _trig(kind, angle)
                self._functions[key] = ({"sin": sp.sin, "cos": sp.cos}[kind2](angle2), sign)
        return self._functions[key]

    def _monomial(self, monom: tuple[int, ...]) -> list[sp.Expr]:
        return [g**e if e > 1 else g for g, e in zip(self.gens, monom, strict=True) if e]


def _normalised(kind: str, frequency: tuple[int, ...]) -> tuple[str, tuple[int, ...], int]:
    """``kind(f . q)`` with the first non-zero entry of ``f`` positive: ``(kind, f, sign)``, sign 0 for sin 0."""
    for f in frequency:
        if f:
            if f > 0:
                return kind, frequency, 1
            return kind, tuple(-x for x in frequency), -1 if kind == "sin" else 1
    return "1", frequency, 0 if kind == "sin" else 1


def _term(number: sp.Expr, function: sp.Expr) -> sp.Expr:
    """``number * function`` as ``Mul`` builds it (the number first), without its flattening."""
    if function == 1:
        return number
    if number == 1 and number.is_Integer:
        return function
    return sp.Mul._from_args((number, function))


def _addsort_copy(terms: list[sp.Expr]) -> list[sp.Expr]:
    _addsort(terms)
    return terms


def _number(c: Any, floats: bool) -> sp.Expr:
    """A coefficient as SymPy: a Float (17 digits) with ``floats`` or a large denominator, else exact."""
    value = sp.Rational(int(c.numerator), int(c.denominator))
    if not floats and value.q <= EXACT_DENOMINATOR:
        return value
    return sp.Float(value, 17)


def _identity(ring: PolyRing) -> Mat:
    return [[ring.one if i == j else ring.zero for j in range(3)] for i in range(3)]


def _matmul(a: Mat, b: Mat) -> Mat:
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)] for i in range(3)]


def _matvec(a: Mat, v: Vec) -> Vec:
    return [a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2] for i in range(3)]


def _transpose(a: Mat) -> Mat:
    return [[a[j][i] for j in range(3)] for i in range(3)]


def _add(u: Vec, v: Vec) -> Vec:
    return [u[i] + v[i] for i in range(3)]


def _cross(u: Vec, v: Vec) -> Vec:
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def dot(u: Vec, v: Vec) -> PolyElement:
    """``u . v`` of two ring vectors."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def quadratic(u: Vec, matrix: Mat, v: Vec) -> PolyElement:
    """``u^T A v``."""
    return dot(u, _matvec(matrix, v))
