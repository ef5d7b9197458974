"""``spacearm derive --base floating``: the reduced model H*(q), c*(q, qd) of an arm on a free satellite.

With zero total momentum (the system starts at rest, no external wrench, no gravity) the joints
obey the Euler-Lagrange equations of the reduced Lagrangian ``L* = 1/2 qd^T H*(q) qd`` (Routh's
reduction at zero momentum), so ``tau = H* qdd + c*`` with ``c*`` from the Christoffel symbols
of ``H*``. The kinetic energy the base takes away is ``1/2 h^T H_b^-1 h`` of the momentum ``h``
the joints would make with the base held, which splits at the system's centre of mass:

    H*_ij = M_ij - P_i . P_j / Mtot - L_i^T K L_j,     K = Icom^-1 = adj(Icom) / det(Icom)

- ``M``: the fixed-base mass matrix (:func:`~.derive.mass_matrix`);
- ``Mtot``: the system's mass (satellite, links fixed to it, arm);
- ``s = sum m_e r_e``: its first moment about base_link's origin (base_link axes), ``P_j = ds/dq_j``
  the linear momentum per unit ``qd_j``;
- ``LO_j = sum R_e I_e w_ej + m_e r_e x dr_e/dq_j``: angular momentum about base_link's origin per
  unit ``qd_j``, ``L_j = LO_j - s x P_j / Mtot`` the same about the system's CoM;
- ``Isys``: the system's rotational inertia about base_link's origin, ``Icom = Isys - [s]x^T [s]x / Mtot``
  about its CoM.

Every one of these is kept as a named intermediate (:attr:`SymbolicDynamics.definitions`), with
its derivatives in ``q`` (``dK/dq_k = -K dIcom/dq_k K``): H* and c* are short expressions in them,
so the rational expressions never get expanded. The result is checked against the project's
numeric reduced dynamics (:func:`~spacearm_pin.model.floating_inverse.reduced_inverse_dynamics`).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..exceptions import SpacearmError
from .canonical import canonical

#: Largest number of moving joints ``derive --base floating`` accepts.
MAX_FLOATING_DOF = 3
_AXES = "xyz"
_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


class FloatingLimitError(SpacearmError):
    """More moving joints than ``derive --base floating`` handles.

    Attributes:
        dof: the robot's number of moving joints.
        limit: :data:`MAX_FLOATING_DOF`.
    """

    def __init__(self, dof: int, limit: int = MAX_FLOATING_DOF):
        self.dof, self.limit = dof, limit
        super().__init__(
            f"derive --base floating: {dof} moving joints, expected at most {limit} (the reduced model's rational "
            "expressions grow too fast); use --base fixed, or verify --base floating's numeric hint"
        )


def _skew_gram(v: sp.Matrix) -> sp.Matrix:
    """``[v]x^T [v]x = |v|^2 1 - v v^T`` (3, 3)."""
    return v.dot(v) * sp.eye(3) - v * v.T


class _Definitions:
    """Named intermediates in order: a zero is 0, anything else a new symbol defined by its expression."""

    def __init__(self) -> None:
        self.items: list[tuple[sp.Symbol, sp.Expr]] = []

    def __call__(self, name: str, expr: sp.Expr) -> sp.Expr:
        if expr == 0:
            return sp.Integer(0)
        symbol = sp.Symbol(name, real=True)
        self.items.append((symbol, expr))
        return symbol

    def vector(self, name: str, values: sp.Matrix, suffix: str = "") -> sp.Matrix:
        return sp.Matrix([self(f"{name}{a}{suffix}", values[k]) for k, a in enumerate(_AXES)])

    def symmetric(self, name: str, values: sp.Matrix, suffix: str = "") -> sp.Matrix:
        entries = {(i, j): self(f"{name}{_AXES[i]}{_AXES[j]}{suffix}", values[i, j]) for i, j in _PAIRS}
        return sp.Matrix(3, 3, lambda i, j: entries[(min(i, j), max(i, j))])


def _poly(expr: sp.Expr) -> sp.Expr:
    return canonical(expr)


def reduced_terms(
    chain: object,
    elements: list,
    base_elements: list,
    satellite: tuple[sp.Expr, sp.Matrix, sp.Matrix],
    mass: sp.Matrix,
    q: tuple[sp.Symbol, ...],
) -> tuple[sp.Matrix, tuple[dict[tuple[int, int], sp.Expr], ...], tuple[tuple[sp.Symbol, sp.Expr], ...]]:
    """H* (n, n), the velocity coefficients of c* and the named intermediates they are written in.

    Args:
        chain: the :class:`~.kinematics.Chain` of the moving joints.
        elements: the :class:`~.kinematics.MassElement` s on moving bodies.
        base_elements: those fixed to the satellite (body -1, base_link frame).
        satellite: ``(m0, c0 (3, 1), I0 (3, 3))`` in base_link's frame, about its CoM.
        mass: the fixed-base mass matrix M(q) (n, n), canonical.
        q: the joint position symbols.

    Returns:
        ``(H*, velocity, definitions)``: ``velocity[i][(j, k)]`` the coefficient of ``qd_j qd_k``
        (j <= k) in ``c*_i``; every expression in the parameters, ``q`` and the definitions'
        symbols (each defined in terms of earlier ones).
    """
    n = len(q)
    d = _Definitions()
    m0, c0, inertia0 = satellite
    total = m0 + sum((e.mass for e in (*elements, *base_elements)), sp.Integer(0))
    mtot = d("Mtot", total)
    # the base's own part of the first moment and of the inertia about base_link's origin
    s_base = m0 * c0
    i_base = inertia0 + m0 * _skew_gram(c0)
    for e in base_elements:
        s_base += e.mass * e.com
        i_base += e.inertia + e.mass * _skew_gram(e.com)
    s_expr = sp.Matrix(s_base)
    i_expr = sp.Matrix(i_base)
    lo_expr = [sp.zeros(3, 1) for _ in range(n)]
    for e in elements:
        rot = chain.rotation(-1, e.body)  # type: ignore[attr-defined]
        r = chain.world_position(e.body, e.com)  # type: ignore[attr-defined]
        s_expr += e.mass * r
        i_expr += rot * e.inertia * rot.T + e.mass * _skew_gram(r)
        for j in range(n):
            if not chain.is_ancestor(j, e.body):  # type: ignore[attr-defined]
                continue
            joint = chain.joints[j]  # type: ignore[attr-defined]
            w = sp.zeros(3, 1) if joint.prismatic else rot * chain.rotation(j, e.body).T * joint.axis  # type: ignore[attr-defined]
            lo_expr[j] += rot * e.inertia * rot.T * w + e.mass * r.cross(sp.diff(r, q[j]))
    s_expr = s_expr.applyfunc(_poly)
    i_expr = i_expr.applyfunc(_poly)
    lo_expr = [v.applyfunc(_poly) for v in lo_expr]
    s = d.vector("s", s_expr)
    p_expr = [s_expr.diff(q[j]).applyfunc(sp.expand) for j in range(n)]
    p = [d.vector(f"P{j + 1}", p_expr[j]) for j in range(n)]
    dp: dict[tuple[int, int], sp.Matrix] = {}
    for j in range(n):
        for k in range(j, n):
            dp[(j, k)] = dp[(k, j)] = d.vector(f"P{j + 1}", p_expr[j].diff(q[k]).applyfunc(sp.expand), f"_q{k + 1}")
    lo = [d.vector(f"LO{j + 1}", lo_expr[j]) for j in range(n)]
    dlo = {
        (j, k): d.vector(f"LO{j + 1}", lo_expr[j].diff(q[k]).applyfunc(sp.expand), f"_q{k + 1}")
        for j in range(n)
        for k in range(n)
    }
    isys = d.symmetric("Isys_", i_expr)
    disys = [d.symmetric("Isys_", i_expr.diff(q[k]).applyfunc(sp.expand), f"_q{k + 1}") for k in range(n)]
    inv = 1 / mtot
    l_vec = [d.vector(f"L{j + 1}", (lo[j] - s.cross(p[j]) * inv).applyfunc(sp.expand)) for j in range(n)]
    dl = {
        (j, k): d.vector(
            f"L{j + 1}",
            (dlo[(j, k)] - (p[k].cross(p[j]) + s.cross(dp[(j, k)])) * inv).applyfunc(sp.expand),
            f"_q{k + 1}",
        )
        for j in range(n)
        for k in range(n)
    }
    icom = d.symmetric("Icom_", (isys - _skew_gram(s) * inv).applyfunc(sp.expand))
    dicom = []
    for k in range(n):
        dgram = 2 * s.dot(p[k]) * sp.eye(3) - p[k] * s.T - s * p[k].T
        dicom.append(d.symmetric("Icom_", (disys[k] - dgram * inv).applyfunc(sp.expand), f"_q{k + 1}"))
    adj = icom.adjugate().applyfunc(sp.expand)
    det = d("detIcom", sp.expand(icom[0, 0] * adj[0, 0] + icom[0, 1] * adj[1, 0] + icom[0, 2] * adj[2, 0]))
    kmat = d.symmetric("K", (adj / det).applyfunc(sp.expand))
    dk = [d.symmetric("K", (-kmat * dicom[k] * kmat).applyfunc(sp.expand), f"_q{k + 1}") for k in range(n)]
    h_star = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            h_star[i, j] = sp.expand(mass[i, j] - p[i].dot(p[j]) * inv - (l_vec[i].T * kmat * l_vec[j])[0, 0])
            h_star[j, i] = h_star[i, j]
    # dH*_ij / dq_k, from the pieces' derivatives (no differentiation of the rational expressions)
    dh = [[[sp.Integer(0)] * n for _ in range(n)] for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            for k in range(n):
                value = sp.diff(mass[i, j], q[k])
                value -= (dp[(i, k)].dot(p[j]) + p[i].dot(dp[(j, k)])) * inv
                value -= (dl[(i, k)].T * kmat * l_vec[j])[0, 0] + (l_vec[i].T * kmat * dl[(j, k)])[0, 0]
                value -= (l_vec[i].T * dk[k] * l_vec[j])[0, 0]
                dh[i][j][k] = dh[j][i][k] = sp.expand(value)
    rows = []
    for i in range(n):
        row: dict[tuple[int, int], sp.Expr] = {}
        for j in range(n):
            for k in range(j, n):
                gamma = dh[i][j][k] - dh[j][k][i] / 2
                if k != j:
                    gamma += dh[i][k][j] - dh[k][j][i] / 2
                coefficient = sp.expand(gamma)
                if coefficient != 0:
                    row[(j, k)] = coefficient
        rows.append(row)
    return h_star, tuple(rows), tuple(d.items)


def check_against_reduced(result: object, robot: object, states: int, seed: int, rtol: float, atol: float) -> None:
    """Evaluate the reduced equations on seeded states and compare with ``reduced_inverse_dynamics``.

    Raises:
        DeriveBugError: a joint differs by more than ``rtol`` of the largest torque + ``atol``.
    """
    from ..model.floating_inverse import reduced_inverse_dynamics
    from .derive import DeriveBugError, lambdified

    rng = np.random.default_rng(seed)
    n = result.n  # type: ignore[attr-defined]
    q, qd, qdd = rng.uniform(-2.0, 2.0, size=(3, states, n))
    mine = lambdified(result)(q, qd, qdd)  # type: ignore[arg-type]
    ref = reduced_inverse_dynamics(robot, q, qd, qdd)  # type: ignore[arg-type]
    for s in range(states):
        scale = max(float(np.max(np.abs(ref[s]))), 1.0)
        error = np.abs(mine[s] - ref[s])
        bad = np.flatnonzero(~(error <= rtol * scale + atol))
        if bad.size:
            j = int(bad[0])
            state = f"q={q[s].round(4).tolist()}, qd={qd[s].round(4).tolist()}, seed {seed} (reduced dynamics)"
            raise DeriveBugError(j + 1, float(error[j]), state)
