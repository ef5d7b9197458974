"""A uniform view of a hand-derived model for the harness, whatever form the user gives.

Accepted forms (all in angle coordinates, Pinocchio's joint order, SI units):

* ``tau(q, qd, qdd) -> tau`` per state, arrays of shape (nv,);
* ``tau_batch(Q, QD, QDD) -> TAU`` over a batch, arrays of shape (N, nv);
* ``mass_matrix(q) -> M`` (nv, nv) and ``bias(q, qd) -> h = C qd + g`` (nv,), per state, or
  ``mass_matrix(q)`` with ``coriolis(q, qd) -> C`` (nv, nv) and optionally ``gravity(q) -> g``
  (nv,) (zero when not given), per state;
* a *structured* object (:class:`~.structured.StructuredModel`, the built-in models) with
  ``terms(Q, QD, QDD) -> (inertial, velocity, gravity)`` batched, and optionally
  ``mass_matrix(Q)``, ``coriolis_matrix(Q, QD)`` and the other methods of :mod:`.structured`.

Positions ``q`` [rad or m], velocities ``qd`` [rad/s or m/s], accelerations ``qdd``
[rad/s^2 or m/s^2], torques [N m or N]. Whatever the form, the parts are recovered from
evaluations: gravity ``f(q, 0, 0)``, inertial ``f(q, 0, qdd) - f(q, 0, 0)``, velocity
``f(q, qd, 0) - f(q, 0, 0)``, and what is left, ``f(q, qd, qdd)`` minus the three, is a
*non-separable* part a rigid-body model cannot have.
"""

from __future__ import annotations

import contextlib
import numbers
import os
import warnings
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ..exceptions import SpacearmError
from .structured import StructuredModel, StructuredParts

Array = np.ndarray


class ProcessExitCalled(SystemExit):
    """The user's code called ``os._exit`` while it was guarded (:func:`guard_process_exit`)."""


@contextlib.contextmanager
def guard_process_exit() -> Iterator[None]:
    """Within the block, ``os._exit(n)`` from Python code raises :class:`ProcessExitCalled`.

    ``os._exit`` ends the process on the spot, with the status the user's code chose (0 would
    read as "the model matches"); guarded, it becomes a model error like ``sys.exit``.
    """
    real = os._exit

    def refuse(status: int) -> None:
        raise ProcessExitCalled(status)

    os._exit = refuse  # type: ignore[assignment]
    try:
        yield
    finally:
        os._exit = real


def describe_exception(exc: BaseException) -> str:
    """One line for an exception raised by the user's code (``SystemExit`` included)."""
    if isinstance(exc, ProcessExitCalled):
        return f"called os._exit({exc.code!r})"
    if isinstance(exc, SystemExit):
        return f"called sys.exit({exc.code!r})"
    text = " ".join(str(exc).split())
    return f"raised {type(exc).__name__}: {text}" if text else f"raised {type(exc).__name__}"


class ModelError(SpacearmError):
    """A hand model failed: it raised, or returned the wrong shape or a non-finite value.

    Attributes:
        model: the model's name.
        problem: what went wrong.
    """

    def __init__(self, model: str, problem: str):
        self.model = model
        self.problem = problem
        super().__init__(f"model {model}: {problem}")


class NonFiniteOutput(ModelError):
    """A hand model returned NaN or inf (a wrong model, reported as a finding where the harness can)."""


def _fmt_state(*arrays: Array) -> str:
    """``q=[...] qd=[...] qdd=[...]`` for as many of the three as given."""
    return " ".join(
        f"{name}=[" + ", ".join(f"{float(y):.4g}" for y in np.ravel(x)) + "]"
        for name, x in zip(("q", "qd", "qdd"), arrays, strict=False)
    )


class _LazyWhere:
    """``at state i (q=... qd=... qdd=...)``, formatted only when an error message needs it."""

    def __init__(self, i: int, arrays: tuple[Array, ...]):
        self.i, self.arrays = i, arrays

    def __str__(self) -> str:
        return f"at state {self.i} ({_fmt_state(*(x[self.i] for x in self.arrays))})"


#: numpy dtype kinds accepted as torques: signed and unsigned integers, floats.
REAL_KINDS = frozenset("iuf")
_KIND_NAMES = {
    "c": "complex values",
    "U": "strings",
    "S": "bytes",
    "b": "booleans",
    "O": "objects that are not numbers",
    "M": "dates",
    "m": "time spans",
    "V": "raw records",
}


def _kind(out: Any) -> str | None:
    """The numpy dtype kind of a model's output (``None``: it cannot be made an array)."""
    if type(out) is np.ndarray and out.dtype.kind != "O":  # the usual case, without the warnings' context
        return out.dtype.kind
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = out if isinstance(out, np.ndarray) else np.asarray(out)
    except KeyboardInterrupt:
        raise
    except BaseException:  # the user's __array__ may raise anything: _check says what
        return None
    if arr.dtype.kind == "O":  # numbers of mixed kinds, Fractions, ...: real when each element is
        real = all(isinstance(x, numbers.Real) and not isinstance(x, bool | np.bool_) for x in arr.ravel())
        return "f" if real else "O"
    return arr.dtype.kind


class DynamicsModel:
    """Adapter of a hand model; see the module docstring for the accepted forms.

    Args:
        name: name shown in reports.
        nv: number of degrees of freedom.
        tau: per-state inverse dynamics ``tau(q, qd, qdd)``.
        tau_batch: batched inverse dynamics ``tau_batch(Q, QD, QDD)``.
        mass_matrix: per-state M(q).
        bias: per-state h(q, qd).
        structured: a :class:`~.structured.StructuredModel` (batched ``terms``, optionally
            ``mass_matrix``, ``coriolis_matrix`` and the other methods of :mod:`.structured`).
        coriolis: per-state C(q, qd): used for the skew-symmetry check, and with
            ``mass_matrix`` (and ``gravity``) as the model when ``bias`` is not given.
        gravity: per-state g(q), with ``mass_matrix`` and ``coriolis``.

    Raises:
        ModelError: no usable form given, or ``structured`` without a ``terms`` method.
    """

    def __init__(
        self,
        name: str,
        nv: int,
        *,
        tau: Callable[[Array, Array, Array], Any] | None = None,
        tau_batch: Callable[[Array, Array, Array], Any] | None = None,
        mass_matrix: Callable[[Array], Any] | None = None,
        bias: Callable[[Array, Array], Any] | None = None,
        structured: StructuredModel | None = None,
        coriolis: Callable[[Array, Array], Any] | None = None,
        gravity: Callable[[Array], Any] | None = None,
    ):
        if not any(x is not None for x in (tau, tau_batch, structured)) and (
            mass_matrix is None or (bias is None and coriolis is None)
        ):
            raise ModelError(
                name, "give tau, tau_batch, a structured model, or mass_matrix with bias (or with coriolis and gravity)"
            )
        if structured is not None and not isinstance(structured, StructuredModel):
            kind = type(structured).__name__
            raise ModelError(name, f"the structured model ({kind}) has no terms(q, qd, qdd) method")
        self.name = name
        self.nv = nv
        self._tau, self._tau_batch = tau, tau_batch
        self._mass, self._bias = mass_matrix, bias
        self._structured = None if structured is None else StructuredParts.of(structured)
        self._coriolis = coriolis
        self._gravity = gravity
        self._keep_nonfinite = False

    @contextlib.contextmanager
    def keeping_nonfinite(self) -> Iterator[None]:
        """Within the block, NaN and inf from the model are returned as they are, not raised.

        The harness compares under it, so that a model NaN on some states fails at the joints
        concerned (naming the first such state) instead of ending the verification.
        """
        old, self._keep_nonfinite = self._keep_nonfinite, True
        try:
            yield
        finally:
            self._keep_nonfinite = old

    # -- evaluation with checks ---------------------------------------------------------
    def _check(self, out: Any, shape: tuple[int, ...], where: str) -> Array:
        kind = _kind(out)
        if kind is not None and kind not in REAL_KINDS:
            what = _KIND_NAMES.get(kind, f"values of dtype kind {kind!r}")
            raise ModelError(self.name, f"returned {what} {where}, expected numbers (real: integers or floats)")
        try:
            arr = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(self.name, f"returned {type(out).__name__} {where}, expected numbers") from None
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # the user's __array__ may raise anything
            problem = f"returned {type(out).__name__} whose conversion to an array {describe_exception(exc)}"
            raise ModelError(self.name, f"{problem} {where}") from None
        if arr.shape != shape:
            raise ModelError(self.name, f"returned shape {arr.shape} {where}, expected {shape}")
        if not np.all(np.isfinite(arr)):
            if self._keep_nonfinite:
                return arr
            raise NonFiniteOutput(self.name, f"returned a non-finite value (NaN or inf) {where}")
        return arr

    def _call(self, fn: Callable[..., Any], *args: Any, where: object) -> Any:
        try:
            return fn(*args)
        except (ModelError, KeyboardInterrupt):
            raise
        except BaseException as exc:  # SystemExit and the like must not end verify
            raise ModelError(self.name, f"{describe_exception(exc)} {where}") from None

    def _per_state(self, fn: Callable[..., Any], arrays: tuple[Array, ...], shape: tuple[int, ...]) -> Array:
        n = arrays[0].shape[0]
        out = np.empty((n, *shape))
        for i in range(n):
            value = self._call(fn, *(x[i].copy() for x in arrays), where=_LazyWhere(i, arrays))
            try:
                good = _kind(value) in REAL_KINDS
                arr = np.asarray(value, dtype=float)
                good = good and arr.shape == shape and (self._keep_nonfinite or bool(np.isfinite(arr).all()))
            except KeyboardInterrupt:
                raise
            except BaseException:  # _check below says what is wrong
                good = False
            if good:
                out[i] = arr
            else:
                self._check(value, shape, str(_LazyWhere(i, arrays)))  # raises, with the reason
        return out

    def inverse_dynamics(self, q: Array, qd: Array, qdd: Array) -> Array:
        """Torques [N m or N], shape (N, nv), for states ``q``, ``qd``, ``qdd`` of shape (N, nv)."""
        n = q.shape[0]
        if self._structured is not None:
            return self.terms(q, qd, qdd)[3]
        if self._tau_batch is not None:
            out = self._call(self._tau_batch, q, qd, qdd, where=f"on a batch of {n} states")
            return self._check(out, (n, self.nv), f"on a batch of {n} states")
        if self._tau is not None:
            return self._per_state(self._tau, (q, qd, qdd), (self.nv,))
        mm = self.mass_matrix(q)
        return np.einsum("nij,nj->ni", mm, qdd) + self._bias_values(q, qd)

    def _bias_values(self, q: Array, qd: Array) -> Array:
        """h(q, qd) from the given bias, or from C(q, qd) qd + g(q)."""
        if self._bias is not None:
            return self._per_state(self._bias, (q, qd), (self.nv,))
        assert self._coriolis is not None  # checked in __init__
        out = np.einsum("nij,nj->ni", self._per_state(self._coriolis, (q, qd), (self.nv, self.nv)), qd)
        if self._gravity is not None:
            out += self._per_state(self._gravity, (q,), (self.nv,))
        return out

    def terms(self, q: Array, qd: Array, qdd: Array) -> tuple[Array, Array, Array, Array, Array]:
        """Inertial, velocity, gravity, total and non-separable parts [N m or N], each (N, nv).

        Args:
            q: joint positions [rad or m], shape (N, nv).
            qd: joint velocities [rad/s or m/s], shape (N, nv).
            qdd: joint accelerations [rad/s^2 or m/s^2], shape (N, nv).
        """
        n = q.shape[0]
        if self._structured is not None:
            structured = self._structured
            parts = self._call(lambda *args: tuple(structured.terms(*args)), q, qd, qdd, where="in terms()")
            if len(parts) != 3:
                expected = "expected 3 (inertial, velocity, gravity)"
                raise ModelError(self.name, f"terms() returned {len(parts)} parts, {expected}")
            inertial, velocity, gravity = (self._check(p, (n, self.nv), "from terms()") for p in parts)
            total = inertial + velocity + gravity
            return inertial, velocity, gravity, total, np.zeros_like(total)
        zeros = np.zeros_like(qd)
        gravity = self.inverse_dynamics(q, zeros, zeros)
        inertial = self.inverse_dynamics(q, zeros, qdd) - gravity
        velocity = self.inverse_dynamics(q, qd, zeros) - gravity
        total = self.inverse_dynamics(q, qd, qdd)
        return inertial, velocity, gravity, total, total - inertial - velocity - gravity

    def velocity_torques(self, q: Array, qd: Array) -> Array:
        """Velocity part only [N m or N], shape (N, nv), for ``q``, ``qd`` of shape (N, nv)."""
        zeros = np.zeros_like(qd)
        if self._structured is not None:
            if self._structured.velocity_torques is not None:
                out = self._call(self._structured.velocity_torques, q, qd, where="in velocity_torques()")
                return self._check(out, qd.shape, "from velocity_torques()")
            return self.terms(q, qd, zeros)[1]
        return self.inverse_dynamics(q, qd, zeros) - self.inverse_dynamics(q, zeros, zeros)

    @property
    def has_velocity_tensor(self) -> bool:
        """True when the model gives its velocity torques as a tensor ``h_mjk`` (built-in models)."""
        return self._structured is not None and self._structured.velocity_tensor is not None

    def velocity_tensor(self, q: Array) -> Array:
        """``h[:, m, j, k]`` with velocity torques ``sum_jk h_mjk qd_j qd_k`` [SI], (N, nv, nv, nv).

        Raises:
            ModelError: the model gives no tensor (see :attr:`has_velocity_tensor`).
        """
        n = q.shape[0]
        if self._structured is None or self._structured.velocity_tensor is None:
            raise ModelError(self.name, "gives no velocity tensor")
        out = self._call(self._structured.velocity_tensor, q, where="in velocity_tensor()")
        return self._check(out, (n, self.nv, self.nv, self.nv), "from velocity_tensor()")

    def velocity_with_offset(self, q: Array, qd: Array) -> Array:
        """The velocity part plus a function of q alone [N m or N], (N, nv): one evaluation per state.

        ``f(q, qd, 0)`` for a plain model (its gravity part is the offset), the velocity part itself
        for a structured one. Differences at the same q remove the offset.
        """
        if self._structured is not None:
            return self.velocity_torques(q, qd)
        return self.inverse_dynamics(q, qd, np.zeros_like(qd))

    def bias_parts(self, q: Array, qd: Array) -> tuple[Array, Array]:
        """Velocity and gravity parts [N m or N], each (N, nv) (one evaluation where the model allows)."""
        zeros = np.zeros_like(qd)
        if self._structured is not None:
            if self._structured.bias_terms is not None:
                parts = self._call(self._structured.bias_terms, q, qd, where="in bias_terms()")
                velocity, gravity = (self._check(p, qd.shape, "from bias_terms()") for p in parts)
                return velocity, gravity
            _, velocity, gravity, _, _ = self.terms(q, qd, zeros)
            return velocity, gravity
        gravity = self.inverse_dynamics(q, zeros, zeros)
        return self.inverse_dynamics(q, qd, zeros) - gravity, gravity

    def gravity_torques(self, q: Array) -> Array:
        """Gravity part [N m or N], shape (N, nv), for positions ``q`` of shape (N, nv)."""
        zeros = np.zeros_like(q)
        if self._structured is not None:
            if self._structured.gravity_torques is not None:
                out = self._call(self._structured.gravity_torques, q, where="in gravity_torques()")
                return self._check(out, q.shape, "from gravity_torques()")
            return self.terms(q, zeros, zeros)[2]
        return self.inverse_dynamics(q, zeros, zeros)

    def mass_matrix(self, q: Array) -> Array:
        """M(q) [SI], shape (N, nv, nv), for positions of shape (N, nv): given, or from unit accelerations."""
        n = q.shape[0]
        if self._structured is not None and self._structured.mass_matrix is not None:
            out = self._call(self._structured.mass_matrix, q, where="in mass_matrix()")
            return self._check(out, (n, self.nv, self.nv), "from mass_matrix()")
        if self._mass is not None:
            return self._per_state(self._mass, (q,), (self.nv, self.nv))
        zeros = np.zeros((n, self.nv))
        columns = []
        for j in range(self.nv):
            unit = zeros.copy()
            unit[:, j] = 1.0
            if self._structured is not None:
                columns.append(self.terms(q, zeros, unit)[0])
            else:
                columns.append(self.inverse_dynamics(q, zeros, unit) - self.inverse_dynamics(q, zeros, zeros))
        return np.stack(columns, axis=2)

    @property
    def has_coriolis(self) -> bool:
        """True when the model gives its own C(q, qd) matrix."""
        return self._coriolis is not None or (
            self._structured is not None and self._structured.coriolis_matrix is not None
        )

    def coriolis_matrix(self, q: Array, qd: Array) -> Array:
        """C(q, qd) [SI], shape (N, nv, nv), for ``q``, ``qd`` of shape (N, nv), when the model gives one.

        Raises:
            ModelError: the model gives none (see :attr:`has_coriolis`).
        """
        n = q.shape[0]
        if self._structured is not None and self._structured.coriolis_matrix is not None:
            out = self._call(self._structured.coriolis_matrix, q, qd, where="in coriolis_matrix()")
            return self._check(out, (n, self.nv, self.nv), "from coriolis_matrix()")
        if self._coriolis is None:
            raise ModelError(self.name, "gives no Coriolis matrix")
        return self._per_state(self._coriolis, (q, qd), (self.nv, self.nv))
