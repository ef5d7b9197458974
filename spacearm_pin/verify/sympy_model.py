"""A model given as SymPy expressions: ``--model file.py:NAME`` (and the LaTeX models' back end).

``NAME`` is a SymPy ``Matrix`` (nv x 1 or 1 x nv), a list or tuple of nv expressions, or a
function of no arguments returning one of those: tau_i, one per joint in Pinocchio's order.
Their free symbols must be

* the joint variables, by the canonical names ``q1 .. qn``, ``qd1 .. qdn``, ``qdd1 .. qddn`` or one
  of the spellings of :data:`~spacearm_pin.symbolic.symbols.JOINT_ALIASES` (``theta_1``,
  ``dtheta_1``, ``ddtheta_1``, ``theta_dot_1``, ``qdot_1``, ...);
* the robot's parameters as :func:`~spacearm_pin.symbolic.symbols.robot_parameters` names them
  (the paper's arm: ``m1 m2 m3 l1 l2 l3 l1c l2c l3c I1xx .. I3zz``; any other robot
  ``m_<link>``, ``c_<link>_x``, ``I_<link>_xx``, ``p_<joint>_x``, ...), which take the URDF's
  values.

Symbols are matched by name, whatever their SymPy assumptions. Any other free symbol, or an
undefined function, is an error that lists them and the names expected (exit 2).

The model evaluates the expressions with ``sympy.lambdify`` (numpy, common subexpressions
shared), once per batch of states. It keeps the expressions: :attr:`SymbolicModel.sympy_tau`
is the tuple of tau_i in the canonical symbols (:func:`~spacearm_pin.symbolic.symbols.joint_symbols`
and :func:`~spacearm_pin.symbolic.symbols.parameter_symbols`, the very same SymPy objects), so an
exact comparison with a derivation needs no renaming.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..exceptions import SpacearmError
from .models import DynamicsModel, describe_exception

#: How many unknown names an error lists before "...".
MAX_LISTED = 12
#: Largest magnitude of a power's exponent in a model: rigid-body equations have small powers
#: (rates squared, a sine squared); ``qdd1**99999999`` or ``10**(10**(10**10))`` would hang SymPy.
MAX_POWER = 100


class SymbolicModelError(SpacearmError):
    """A SymPy model that cannot be used: wrong kind of object, wrong length, unknown symbols.

    Attributes:
        spec: the ``--model`` value.
        reason: what is wrong, and what was expected.
        unknown: the unknown free symbols' names (empty when that is not the problem).
    """

    def __init__(self, spec: str, reason: str, unknown: tuple[str, ...] = ()):
        self.spec = spec
        self.reason = reason
        self.unknown = unknown
        super().__init__(f"--model {spec}: {reason}")


def _listed(names: Sequence[str]) -> str:
    shown = ", ".join(names[:MAX_LISTED])
    return shown + (f", ... ({len(names)} in all)" if len(names) > MAX_LISTED else "")


def expected_names(nv: int, parameters: Sequence[str]) -> str:
    """The names a symbolic model may use, for messages."""
    joints = f"q1..q{nv}, qd1..qd{nv}, qdd1..qdd{nv} (or theta_1, dtheta_1, ddtheta_1, ...)"
    return f"joint variables {joints} and the robot's parameters {_listed(list(parameters)) or '(none)'}"


def is_sympy_object(value: Any) -> bool:
    """True for a SymPy matrix or expression, or a non-empty list or tuple of them (numbers allowed)."""
    if "sympy" not in sys.modules:  # nothing can be a SymPy object before SymPy is imported
        return False
    import sympy as sp

    if isinstance(value, sp.MatrixBase | sp.Basic):
        return True
    if isinstance(value, list | tuple) and value:
        return any(isinstance(x, sp.Basic) for x in value) and all(
            isinstance(x, sp.Basic | int | float) and not isinstance(x, bool) for x in value
        )
    return False


def power_problem(expr: Any) -> str | None:
    """Why ``expr`` is no torque expression (a relation, an exponent beyond :data:`MAX_POWER`), or ``None``.

    Looks at the expression as given (nothing is evaluated: a tower of powers stays unevaluated).
    """
    import sympy as sp

    if not isinstance(expr, sp.Expr):
        return f"{_short(expr)} ({type(expr).__name__}) is no expression: expected a torque, e.g. m1*qdd1"
    for node in sp.preorder_traversal(expr):
        if not isinstance(node, sp.Pow) or not node.exp.is_number:
            continue
        exponent = node.exp if node.exp.is_Number else node.exp.evalf(15)  # mpmath: a huge exponent is cheap
        if not exponent.is_extended_real or abs(exponent) > MAX_POWER:
            return f"power {_short(node)}: expected exponents within +-MAX_POWER = {MAX_POWER}"
    return None


def _short(value: Any) -> str:
    text = str(value)
    return text if len(text) <= 60 else f"{text[:40]}...({len(text)} characters)"


def takes_no_arguments(fn: Callable[..., Any]) -> bool:
    """True for a function callable without arguments (a SymPy model's factory, not ``tau(q, qd, qdd)``)."""
    import inspect

    if not inspect.isfunction(fn):
        return False
    try:
        signature = inspect.signature(fn)
    except (TypeError, ValueError):
        return False
    return all(p.default is not p.empty or p.kind is p.VAR_KEYWORD for p in signature.parameters.values())


def _as_list(spec: str, value: Any, nv: int) -> list[Any]:
    import sympy as sp

    if isinstance(value, sp.MatrixBase):
        if 1 not in value.shape:
            raise SymbolicModelError(spec, f"is a {value.rows}x{value.cols} matrix, expected {nv}x1 (tau per joint)")
        items = list(value)
    elif isinstance(value, list | tuple):
        items = list(value)
    elif isinstance(value, sp.Basic):
        items = [value]
    else:
        raise SymbolicModelError(
            spec, f"is a {type(value).__name__}, expected a SymPy Matrix or a list of {nv} SymPy expressions"
        )
    if len(items) != nv:
        raise SymbolicModelError(spec, f"has {len(items)} expressions, expected {nv} (one tau per joint)")
    out = [sp.sympify(x) for x in items]
    for i, expr in enumerate(out):
        problem = power_problem(expr)
        if problem is not None:
            raise SymbolicModelError(spec, f"tau{i + 1}: {problem}")
    return out


class SymbolicModel(DynamicsModel):
    """A :class:`~.models.DynamicsModel` from SymPy expressions in the robot's symbols.

    Args:
        name: name shown in reports (the ``--model`` value).
        robot: the robot (:class:`~spacearm_pin.model.robot.Robot`) whose parameters the
            expressions use.
        expressions: tau_i [N m or N], one per joint: a SymPy Matrix, list or tuple.

    Attributes:
        sympy_tau: tau_i as SymPy expressions in the canonical symbols (tuple of nv).
        sympy_symbols: ``(q, qd, qdd)`` of :func:`~spacearm_pin.symbolic.symbols.joint_symbols`.
        sympy_parameters: parameter name -> SymPy symbol (those of the robot, all of them).
        parameter_values: parameter name -> URDF value [SI].

    Raises:
        SymbolicModelError: not a matrix or list of nv expressions, unknown free symbols,
            undefined functions.
    """

    def __init__(self, name: str, robot: Any, expressions: Any, satellite: Any = None):
        import sympy as sp

        from ..symbolic.symbols import canonical_joint_name, joint_symbols, parameter_table, satellite_symbols

        nv = int(robot.model.nv)
        items = _as_list(name, expressions, nv)
        table = parameter_table(robot)
        q, qd, qdd = joint_symbols(nv)
        parameters = dict(table.symbols)
        values = dict(table.values)
        if satellite is not None:  # a free satellite: its m0, c0x, ..., I0xx, ... too (as derive names them)
            satellite_values, satellite_symbols_ = satellite_symbols(satellite)
            values |= satellite_values
            parameters |= satellite_symbols_
        by_name = {str(s): s for s in (*q, *qd, *qdd)} | parameters
        functions = sorted({str(f.func) for e in items for f in e.atoms(sp.core.function.AppliedUndef)})
        if functions:
            raise SymbolicModelError(
                name, f"undefined functions {_listed(functions)}: expected expressions of the joint variables and "
                "parameters (sin, cos, ... are fine)"
            )  # fmt: skip
        renames: dict[Any, Any] = {}
        unknown: set[str] = set()
        for symbol in set().union(*(e.free_symbols for e in items)):
            text = str(symbol)
            canonical = text if text in by_name else canonical_joint_name(text, nv)
            if canonical is None or canonical not in by_name:
                unknown.add(text)
            else:
                renames[symbol] = by_name[canonical]
        if unknown:
            names = sorted(unknown)
            raise SymbolicModelError(
                name, f"unknown symbols {_listed(names)}; expected {expected_names(nv, list(parameters))} "
                "(a parameter whose URDF value is 0 is not a symbol: write 0)", tuple(names)
            )  # fmt: skip
        self.sympy_tau: tuple[Any, ...] = tuple(e.xreplace(renames) for e in items)
        self.sympy_symbols = (q, qd, qdd)
        self.sympy_parameters = parameters
        self.parameter_values = values
        numeric = [e.xreplace({parameters[key]: value for key, value in values.items()}) for e in self.sympy_tau]
        try:
            fn = sp.lambdify([*q, *qd, *qdd], numeric, modules="numpy", cse=True)
        except Exception as exc:  # an expression numpy cannot evaluate
            raise SymbolicModelError(name, f"cannot be made a numpy function ({describe_exception(exc)})") from None
        self._numeric = fn
        super().__init__(name, nv, tau_batch=self._evaluate)

    def _evaluate(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The torques [N m or N], (N, nv), for states of shape (N, nv): one call of the lambdified expressions."""
        n = q.shape[0]
        with np.errstate(all="ignore"):  # NaN and inf are reported by the harness, naming the state
            columns = self._numeric(*q.T, *qd.T, *qdd.T)
        return np.stack([np.broadcast_to(np.asarray(c, dtype=float), (n,)) for c in columns], axis=1)


def sympy_model_from_spec(spec: str, value: Any, robot: Any, satellite: Any = None) -> SymbolicModel:
    """The model of ``--model file.py:NAME`` where ``NAME`` is SymPy (or a function of no arguments returning it).

    Args:
        spec: the ``--model`` value.
        value: the object ``NAME`` names.
        robot: the robot it is checked on.
        satellite: the free satellite's parameters (``--base floating``; ``None``: base fixed).

    Raises:
        SymbolicModelError: see :class:`SymbolicModel`; also when the function raises or returns
            something else.
    """
    if callable(value) and not is_sympy_object(value):  # a function of no arguments (takes_no_arguments)
        try:
            value = value()
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            raise SymbolicModelError(spec, f"{describe_exception(exc)} when called without arguments") from None
        if not is_sympy_object(value):
            raise SymbolicModelError(
                spec, f"returned a {type(value).__name__}, expected a SymPy Matrix or a list of SymPy expressions"
            )
    return SymbolicModel(spec, robot, value, satellite)
