"""Reduced free-floating inverse dynamics, batched: the joint torques of an arm on a satellite.

For joint positions, rates and accelerations ``(q, qd, qdd)`` the torques are those of the
full system (satellite + arm, Pinocchio's RNEA with the free-flyer) at the base twist that
zero momentum implies and the base acceleration that a zero base wrench implies:

    v_b = -H_b^-1 H_bm qd                        (zero momentum)
    f   = RNEA(q, [v_b, qd], [0, qdd])            (base rows f_b, joint rows f_m)
    a_b = -H_b^-1 f_b                             (zero wrench on the base)
    tau = f_m + H_bm^T a_b  = RNEA(q, [v_b, qd], [a_b, qdd])[joints]

``H_b``, ``H_bm`` are CRBA blocks (see :mod:`.floating_dynamics`); the RNEA runs through
``rneaInParallel``. No gravity, no external wrench; the result does not depend on the base
pose (the dynamics are invariant under a rigid motion of the whole system), so every state is
evaluated at the identity pose and base quantities come out in base_link axes, which are then
the inertial axes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .batch_crba import BatchCrba
from .floating import BASE_NV, FloatingRobot
from .floating_dynamics import spatial_inertia_inverse
from .floating_state import full_configuration

#: Above this ``m |c|^2 / lambda_min(I_C)`` of the whole system (its mass, its CoM's distance from
#: base_link's origin, its smallest principal moment), ``H_b^-1`` is built from Pinocchio's composite
#: inertia (mass, CoM, ``I_C``) state by state: recovering ``I_C`` from ``H_b`` loses about
#: ``eps`` times this ratio (2e-12 relative at the limit).
CANCELLATION_RATIO = 1e4
#: States per chunk of :meth:`ReducedInverseDynamics.solve` (bounds the memory of the CRBA blocks).
CHUNK = 2048
#: Chunks whose CRBA blocks are kept (:meth:`ReducedInverseDynamics._blocks`): a block of 16 384 rows.
CACHED_CHUNKS = 8
#: Row and column indices that read a symmetric 3x3 matrix from its upper triangle.
_UPPER_ROW = np.minimum.outer(np.arange(3), np.arange(3))
_UPPER_COL = np.maximum.outer(np.arange(3), np.arange(3))


def _reduced_inertia(mass: np.ndarray, solved: np.ndarray) -> np.ndarray:
    """``H* = H_mm - H_bm^T S`` (N, n, n) from CRBA matrices (N, nv, nv; upper triangles) and ``S = H_b^-1 H_bm``."""
    n = mass.shape[1] - BASE_NV
    row, col = np.minimum.outer(np.arange(n), np.arange(n)), np.maximum.outer(np.arange(n), np.arange(n))
    h_mm = mass[:, BASE_NV + row, BASE_NV + col]  # CRBA fills the upper triangle: read it both ways
    return h_mm - np.swapaxes(mass[:, :BASE_NV, BASE_NV:], 1, 2) @ solved


@dataclass(frozen=True)
class ReducedDynamics:
    """Result of :meth:`ReducedInverseDynamics.solve`, for N states.

    Attributes:
        tau: joint torques [N m or N], shape (N, n).
        base_twist: base twist (base_link origin velocity [m/s], angular velocity [rad/s]) in
            base_link axes, which at the identity pose are the inertial axes, shape (N, 6).
        base_acceleration: its time derivative (Pinocchio's free-flyer acceleration) [m/s^2,
            rad/s^2], shape (N, 6).
    """

    tau: np.ndarray
    base_twist: np.ndarray
    base_acceleration: np.ndarray


class ReducedInverseDynamics:
    """Reduced inverse dynamics ``tau(q, qd, qdd)`` of a floating robot over batches of states.

    Args:
        robot: the floating robot.
        jobs: threads for ``rneaInParallel``.
    """

    def __init__(self, robot: FloatingRobot, jobs: int = 1):
        self.robot = robot
        self.jobs = max(1, int(jobs))
        self.pool = pin.ModelPool(robot.model, self.jobs)
        self._data = robot.model.createData()
        # a heavy satellite far from base_link's origin: H_b's rotational block would lose I_C to rounding
        pin.crba(robot.model, self._data, full_configuration(robot, np.zeros(robot.n)))
        system = self._data.Ycrb[1]
        ratio = system.mass * float(np.dot(system.lever, system.lever)) / float(np.linalg.eigvalsh(system.inertia)[0])
        #: ``m |c|^2 / lambda_min(I_C)`` of the whole system at q = 0 (see :data:`CANCELLATION_RATIO`).
        self.cancellation_ratio = ratio
        self.exact = not ratio < CANCELLATION_RATIO
        #: The last chunks' CRBA blocks by configuration (the torques and the base's reaction of one
        #: block of rows ask for the same states): at most :data:`CACHED_CHUNKS`.
        self._cache: dict[bytes, tuple[np.ndarray, ...]] = {}
        #: The CRBA over a chunk of states at once (one-DOF revolute and prismatic joints), else ``None``:
        #: Pinocchio's ``crba`` state by state.
        self._batch = BatchCrba(robot.model) if BatchCrba.supports(robot.model) else None

    def solve(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> ReducedDynamics:
        """Torques, base twists and base accelerations for N states.

        Args:
            q: arm joint positions [rad or m], shape (N, n).
            qd: joint rates [rad/s or m/s], shape (N, n).
            qdd: joint accelerations [rad/s^2 or m/s^2], shape (N, n).

        Returns:
            The :class:`ReducedDynamics`.
        """
        q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        parts = [
            self._solve_chunk(q[i : i + CHUNK], qd[i : i + CHUNK], qdd[i : i + CHUNK]) for i in range(0, len(q), CHUNK)
        ]
        if not parts:
            empty = np.zeros((0, BASE_NV))
            return ReducedDynamics(np.zeros((0, self.robot.n)), empty, empty)
        return ReducedDynamics(*(np.concatenate(x) for x in zip(*parts, strict=True)))

    def _solve_chunk(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, with_inertia: bool = False
    ) -> tuple[Any, ...]:
        """``(tau, v_b, a_b)``; with ``with_inertia``, ``(tau, v_b, None, H*)`` (H* of shape (N, n, n)).

        With ``S = H_b^-1 H_bm`` (N, 6, n): ``v_b = -S qd``, ``a_b = -H_b^-1 f_b``,
        ``tau = f_m - S^T f_b`` (``H_b`` is symmetric) and ``H* = H_mm - H_bm^T S``.
        """
        prepared = self._prepare_chunk(q, qd, qdd)
        return self._finish_chunk(prepared, self._rnea_chunk(prepared), with_inertia)

    def _prepare_chunk(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, ...]:
        """The CRBA blocks of a chunk and the RNEA's inputs: ``(mass, h_b_inv, S, v_b, q_full^T, v^T, a^T)``."""
        return self._inputs(self._blocks(q), qd, qdd)

    @staticmethod
    def _inputs(blocks: tuple[np.ndarray, ...], qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, ...]:
        q_full, mass, h_b_inv, solved = blocks
        n_states, nv = mass.shape[:2]
        v_b = -np.einsum("nij,nj->ni", solved, qd)
        v_full = np.ascontiguousarray(np.concatenate([v_b, qd], axis=1).T)
        a_full = np.zeros((nv, n_states))
        a_full[BASE_NV:] = qdd.T
        return mass, h_b_inv, solved, v_b, np.ascontiguousarray(q_full.T), v_full, a_full

    def _rnea_chunk(self, prepared: tuple[np.ndarray, ...]) -> np.ndarray:
        """The full system's RNEA at the prepared states, shape (nv, N) (Pinocchio releases the GIL)."""
        q_t, v_full, a_full = prepared[4:]
        forces = np.empty_like(a_full)
        pin.rneaInParallel(self.jobs, self.pool, q_t, v_full, a_full, forces)
        return forces

    def _finish_chunk(
        self, prepared: tuple[np.ndarray, ...], forces: np.ndarray, with_inertia: bool
    ) -> tuple[Any, ...]:
        mass, h_b_inv, solved, v_b = prepared[:4]
        f_b = forces[:BASE_NV].T
        tau = forces[BASE_NV:].T - np.einsum("nij,ni->nj", solved, f_b)
        if not with_inertia:
            return tau, v_b, -np.einsum("nij,nj->ni", h_b_inv, f_b)
        return tau, v_b, None, _reduced_inertia(mass, solved)

    def _blocks(self, q: np.ndarray) -> tuple[np.ndarray, ...]:
        """Full configurations (N, nq), CRBA matrices (N, nv, nv; upper triangles), ``H_b^-1``, ``H_b^-1 H_bm``.

        Computed once per chunk of configurations: a second call with the same ``q`` (the base's
        reaction after the torques of the same rows) returns the same arrays (read-only).
        """
        key = np.ascontiguousarray(q, dtype=float).tobytes() + bytes(str(np.shape(q)), "ascii")
        found = self._cache.get(key)
        if found is None:
            found = self._compute_blocks(q)
            for array in found:
                array.flags.writeable = False
            if len(self._cache) >= CACHED_CHUNKS:
                del self._cache[next(iter(self._cache))]  # the oldest
            self._cache[key] = found
        return found

    def _compute_blocks(self, q: np.ndarray) -> tuple[np.ndarray, ...]:
        return self._blocks_from(*self._crba_matrices(q))

    def _crba_matrices(self, q: np.ndarray) -> tuple[np.ndarray, ...]:
        """The CRBA of every state: batched (:class:`~.batch_crba.BatchCrba`), else one Pinocchio call per state.

        Returns:
            Full configurations (N, nq), CRBA matrices (N, nv, nv; at least the upper triangles),
            and with :attr:`exact` the composite's masses (N,), ``[c]x`` (N, 3, 3) and ``I_C`` (N, 3, 3).
        """
        q_full = full_configuration(self.robot, q)
        if self._batch is not None:
            mass, composite = self._batch(q_full, composite=self.exact)
            return (q_full, mass) if composite is None else (q_full, mass, *composite)
        model, data, crba = self.robot.model, self._data, pin.crba
        mass = np.empty((len(q_full), model.nv, model.nv))
        if self.exact:  # the composite Pinocchio keeps (mass, CoM, I_C): slower, no cancellation
            masses, skew, inertias = np.empty(len(q_full)), np.empty((len(q_full), 3, 3)), np.empty((len(q_full), 3, 3))
            for i, qf in enumerate(q_full):
                mass[i] = crba(model, data, qf)
                system = data.Ycrb[1]
                masses[i], skew[i], inertias[i] = system.mass, pin.skew(system.lever), system.inertia
            return q_full, mass, masses, skew, inertias
        for i, qf in enumerate(q_full):
            mass[i] = crba(model, data, qf)
        return q_full, mass

    @staticmethod
    def _blocks_from(q_full: np.ndarray, mass: np.ndarray, *composite: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(q_full, mass, H_b^-1, H_b^-1 H_bm)`` from :meth:`_crba_matrices`."""
        if composite:
            masses, skew, inertias = composite
        else:  # read back from H_b (upper triangle): m, [c]x = -H_b[:3, 3:] / m, I_C = I_O + m [c]x [c]x
            masses = mass[:, 0, 0]
            skew = -mass[:, 0:3, 3:6] / masses[:, None, None]
            inertias = mass[:, 3 + _UPPER_ROW, 3 + _UPPER_COL] + masses[:, None, None] * skew @ skew
        h_b_inv = spatial_inertia_inverse(masses, skew, inertias)
        return q_full, mass, h_b_inv, h_b_inv @ mass[:, :BASE_NV, BASE_NV:]

    def base_motion(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The base's twist at zero momentum and the system's CoM, both in base_link axes, for N states.

        Args:
            q: arm joint positions [rad or m], shape (N, n).
            qd: joint rates [rad/s or m/s], shape (N, n).

        Returns:
            ``twist``: velocity [m/s] of the base_link origin and angular velocity [rad/s],
            base_link axes, shape (N, 6) (``-H_b^-1 H_bm qd``); ``com``: the system's centre of
            mass [m] in the base_link frame, shape (N, 3) (read from ``H_b``).
        """
        q, qd = np.atleast_2d(np.asarray(q, dtype=float)), np.atleast_2d(np.asarray(qd, dtype=float))
        twists, coms = [np.zeros((0, BASE_NV))], [np.zeros((0, 3))]
        for i in range(0, len(q), CHUNK):
            _, mass, _, solved = self._blocks(q[i : i + CHUNK])
            twists.append(-np.einsum("nij,nj->ni", solved, qd[i : i + CHUNK]))
            skew = -mass[:, 0:3, 3:6] / mass[:, :1, :1]  # [c]x
            coms.append(np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1))
        return np.concatenate(twists), np.concatenate(coms)

    def generalized_inertias(self, q: np.ndarray) -> np.ndarray:
        """Generalized inertia matrices ``H*(q)`` [SI] of N configurations (N, n) [rad or m], shape (N, n, n)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        parts = [_reduced_inertia(*self._blocks(q[i : i + CHUNK])[1::2]) for i in range(0, len(q), CHUNK)]
        return np.concatenate(parts) if parts else np.zeros((0, self.robot.n, self.robot.n))

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint torques [N m or N], shape (N, n), for states of shape (N, n)."""
        return self.solve(q, qd, qdd).tau

    def with_velocity_part(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Torques at ``qdd`` and their velocity part ``c* = tau - H* qdd``, each (N, n).

        One CRBA and one RNEA per state: the inertial part ``H* qdd`` comes from the CRBA's blocks
        (``H* = H_mm - H_bm^T H_b^-1 H_bm``), not from a second RNEA at zero acceleration, chunk by
        chunk. (Running a chunk's RNEA and arithmetic in a worker thread while the next chunk's CRBA
        loop runs was tried: slower on an idle 2-core machine, 0.43-0.46 s against 0.34-0.44 s for
        100 000 states, the worker's numpy calls contending for the GIL with the CRBA loop.)
        """
        q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        total, velocity = [], []
        for i in range(0, len(q), CHUNK):
            part = slice(i, i + CHUNK)
            tau, _, _, inertia = self._solve_chunk(q[part], qd[part], qdd[part], True)
            total.append(tau)
            velocity.append(tau - np.einsum("nij,nj->ni", inertia, qdd[part]))
        empty = np.zeros((0, self.robot.n))
        return (np.concatenate(total), np.concatenate(velocity)) if total else (empty, empty)


def reduced_inverse_dynamics(robot: FloatingRobot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Joint torques of the arm on a free-floating satellite (zero momentum, zero base wrench).

    One state (up to :data:`~.floating_cache.SMALL_BATCH`) costs one CRBA and one RNEA, no thread
    pool (:func:`~.floating_cache.one_state_torques`); a batch goes through a
    :class:`ReducedInverseDynamics` kept per robot (:func:`~.floating_cache.reduced_dynamics_for`:
    a new one only for a new robot or an edited model). Many states are much faster at once,
    as arrays of shape (N, n) (one batched RNEA), and with threads through the class itself::

        tau = reduced_inverse_dynamics(robot, q, qd, qdd)          # q, qd, qdd of shape (N, n)
        tau = ReducedInverseDynamics(robot, jobs=4)(q, qd, qdd)    # the same, 4 threads

    Args:
        robot: the floating robot.
        q: arm joint positions [rad or m], shape (n,) or (N, n).
        qd: joint rates [rad/s or m/s], same shape.
        qdd: joint accelerations [rad/s^2 or m/s^2], same shape.

    Returns:
        Torques [N m or N], the shape of ``q``.
    """
    from .floating_cache import reduced_torques

    states = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
    tau = reduced_torques(robot, *states)
    return tau[0] if np.ndim(q) == 1 else tau
