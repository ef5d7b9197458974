"""The state terms of an equation and the least-squares fit of a numeric model over them.

A *state term* is a product of rates, accelerations, one sine or cosine of an integer
combination of joint angles and powers of prismatic positions; an equation is a table
{state term: coefficient in the robot's parameters} (see :mod:`.correction`).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import sympy as sp

from ..symbolic.canonical import canonical
from ..symbolic.derive import SymbolicDynamics

#: Seeded states of the fit, and their seed.
FIT_STATES, FIT_SEED = 1500, 1234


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
