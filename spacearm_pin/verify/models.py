"""A uniform view of a hand-derived model for the harness, whatever form the user gives.

Accepted forms (all in angle coordinates, Pinocchio's joint order, SI units):

* ``tau(q, v, a) -> tau`` per state, arrays of shape (nv,);
* ``tau_batch(Q, V, A) -> TAU`` over a batch, arrays of shape (N, nv);
* ``mass_matrix(q) -> M`` (nv, nv) and ``bias(q, v) -> h = C qd + g`` (nv,), per state;
* an object with ``terms(Q, V, A) -> (inertial, velocity, gravity)`` batched (the built-in
  models), optionally ``mass_matrix(Q)`` and ``coriolis_matrix(Q, V)`` batched.

Whatever the form, the parts are recovered from evaluations: gravity ``f(q, 0, 0)``, inertial
``f(q, 0, a) - f(q, 0, 0)``, velocity ``f(q, v, 0) - f(q, 0, 0)``, and what is left,
``f(q, v, a)`` minus the three, is a *non-separable* part a rigid-body model cannot have.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..exceptions import SpacearmError

Array = np.ndarray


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


def _fmt_state(*arrays: Array) -> str:
    """``q=[...] v=[...] a=[...]`` for as many of the three as given."""
    return " ".join(
        f"{name}=[" + ", ".join(f"{float(y):.4g}" for y in np.ravel(x)) + "]"
        for name, x in zip("qva", arrays, strict=False)
    )


class DynamicsModel:
    """Adapter of a hand model; see the module docstring for the accepted forms.

    Args:
        name: name shown in reports.
        nv: number of degrees of freedom.
        tau: per-state inverse dynamics.
        tau_batch: batched inverse dynamics.
        mass_matrix: per-state M(q).
        bias: per-state h(q, v).
        structured: an object with batched ``terms`` (and optionally ``mass_matrix`` and
            ``coriolis_matrix``).
        coriolis: per-state C(q, v), used for the skew-symmetry check.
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
        structured: Any = None,
        coriolis: Callable[[Array, Array], Any] | None = None,
    ):
        if not any(x is not None for x in (tau, tau_batch, structured)) and (mass_matrix is None or bias is None):
            raise ModelError(name, "give tau, tau_batch, a structured model, or both mass_matrix and bias")
        self.name = name
        self.nv = nv
        self._tau, self._tau_batch = tau, tau_batch
        self._mass, self._bias = mass_matrix, bias
        self._structured = structured
        self._coriolis = coriolis

    # -- evaluation with checks ---------------------------------------------------------
    def _check(self, out: Any, shape: tuple[int, ...], where: str) -> Array:
        try:
            arr = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(self.name, f"returned {type(out).__name__} {where}, expected numbers") from None
        if arr.shape != shape:
            raise ModelError(self.name, f"returned shape {arr.shape} {where}, expected {shape}")
        if not np.all(np.isfinite(arr)):
            raise ModelError(self.name, f"returned a non-finite value (NaN or inf) {where}")
        return arr

    def _call(self, fn: Callable[..., Any], *args: Any, where: str) -> Any:
        try:
            return fn(*args)
        except ModelError:
            raise
        except Exception as exc:
            raise ModelError(self.name, f"raised {type(exc).__name__}: {exc} {where}") from None

    def _per_state(self, fn: Callable[..., Any], arrays: tuple[Array, ...], shape: tuple[int, ...]) -> Array:
        n = arrays[0].shape[0]
        out = np.empty((n, *shape))
        for i in range(n):
            args = tuple(x[i].copy() for x in arrays)
            where = f"at state {i} ({_fmt_state(*args)})"
            out[i] = self._check(self._call(fn, *args, where=where), shape, where)
        return out

    def inverse_dynamics(self, q: Array, v: Array, a: Array) -> Array:
        """Torques [SI], shape (N, nv), for states of shape (N, nv)."""
        n = q.shape[0]
        if self._structured is not None:
            parts = self._call(self._structured.terms, q, v, a, where="in terms()")
            return self._check(sum(parts), (n, self.nv), "from terms()")
        if self._tau_batch is not None:
            out = self._call(self._tau_batch, q, v, a, where=f"on a batch of {n} states")
            return self._check(out, (n, self.nv), f"on a batch of {n} states")
        if self._tau is not None:
            return self._per_state(self._tau, (q, v, a), (self.nv,))
        assert self._bias is not None  # checked in __init__
        mm = self.mass_matrix(q)
        return np.einsum("nij,nj->ni", mm, a) + self._per_state(self._bias, (q, v), (self.nv,))

    def terms(self, q: Array, v: Array, a: Array) -> tuple[Array, Array, Array, Array, Array]:
        """Inertial, velocity, gravity, total and non-separable parts [SI], each (N, nv)."""
        n = q.shape[0]
        if self._structured is not None:
            parts = self._call(self._structured.terms, q, v, a, where="in terms()")
            inertial, velocity, gravity = (self._check(p, (n, self.nv), "from terms()") for p in parts)
            total = inertial + velocity + gravity
            return inertial, velocity, gravity, total, np.zeros_like(total)
        zeros = np.zeros_like(v)
        gravity = self.inverse_dynamics(q, zeros, zeros)
        inertial = self.inverse_dynamics(q, zeros, a) - gravity
        velocity = self.inverse_dynamics(q, v, zeros) - gravity
        total = self.inverse_dynamics(q, v, a)
        return inertial, velocity, gravity, total, total - inertial - velocity - gravity

    def velocity_torques(self, q: Array, v: Array) -> Array:
        """Velocity part only [SI], shape (N, nv)."""
        zeros = np.zeros_like(v)
        if self._structured is not None:
            return self.terms(q, v, zeros)[1]
        return self.inverse_dynamics(q, v, zeros) - self.inverse_dynamics(q, zeros, zeros)

    def gravity_torques(self, q: Array) -> Array:
        """Gravity part [SI], shape (N, nv)."""
        zeros = np.zeros_like(q)
        return (
            self.terms(q, zeros, zeros)[2] if self._structured is not None else self.inverse_dynamics(q, zeros, zeros)
        )

    def mass_matrix(self, q: Array) -> Array:
        """M(q) [SI], shape (N, nv, nv): given, or from unit accelerations."""
        n = q.shape[0]
        if self._structured is not None and hasattr(self._structured, "mass_matrix"):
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
        return self._coriolis is not None or hasattr(self._structured, "coriolis_matrix")

    def coriolis_matrix(self, q: Array, v: Array) -> Array:
        """C(q, qd) [SI], shape (N, nv, nv), when the model gives one."""
        n = q.shape[0]
        if hasattr(self._structured, "coriolis_matrix"):
            out = self._call(self._structured.coriolis_matrix, q, v, where="in coriolis_matrix()")
            return self._check(out, (n, self.nv, self.nv), "from coriolis_matrix()")
        if self._coriolis is None:
            raise ModelError(self.name, "gives no Coriolis matrix")
        return self._per_state(self._coriolis, (q, v), (self.nv, self.nv))
