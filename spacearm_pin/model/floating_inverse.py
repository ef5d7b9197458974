"""Reduced free-floating inverse dynamics, batched: the joint torques of an arm on a satellite.

For joint positions, rates and accelerations ``(q, qd, qdd)`` the torques are those of the
full system (satellite + arm, Pinocchio's RNEA with the free-flyer) at the base twist that
zero momentum implies and the base acceleration that a zero base wrench implies:

    v_b = -H_b^-1 H_bm qd                        (zero momentum)
    f   = RNEA(q, [v_b, qd], [0, qdd])            (base rows f_b, joint rows f_m)
    a_b = -H_b^-1 f_b                             (zero wrench on the base)
    tau = f_m + H_bm^T a_b  = RNEA(q, [v_b, qd], [a_b, qdd])[joints]

``H_b``, ``H_bm`` are CRBA blocks (:mod:`.floating_dynamics`), computed for a chunk of states at
once (:class:`~.batch_crba.BatchCrba`, states last) and never inverted: ``H_b^-1 f`` is solved from
the system's composite (:func:`solve_base_inertia`); the RNEA runs through ``rneaInParallel``.
No gravity, no external wrench; the result does not depend on the base pose (the dynamics are
invariant under a rigid motion of the whole system), so every state is evaluated at the
identity pose and base quantities come out in base_link axes, which are then the inertial axes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .batch_crba import BatchCrba, CrbaBlocks, cross3
from .floating import BASE_NV, FloatingRobot
from .floating_state import full_configuration

#: Above this ``m |c|^2 / lambda_min(I_C)`` of the whole system (its mass, its CoM's distance from
#: base_link's origin, its smallest principal moment), ``I_C`` is summed about the CoM body by body
#: (the batch) or read from Pinocchio's composite (``data.Ycrb[1]``) state by state: recovering it
#: from ``H_b`` loses about ``eps`` times this ratio (2e-12 relative at the limit).
CANCELLATION_RATIO = 1e4
#: States per chunk of :meth:`ReducedInverseDynamics.solve` (bounds the memory of the CRBA blocks).
CHUNK = 2048
#: Chunks whose CRBA blocks are kept (:meth:`ReducedInverseDynamics._blocks`): a block of 16 384 rows.
CACHED_CHUNKS = 8


def symmetric_inverses(inertia: np.ndarray) -> np.ndarray:
    """Inverses of N symmetric positive-definite 3x3 matrices (3, 3, N) by their adjugates, shape (3, 3, N)."""
    rows = inertia[0], inertia[1], inertia[2]
    adjugate = np.stack([cross3(rows[1], rows[2]), cross3(rows[2], rows[0]), cross3(rows[0], rows[1])])
    return adjugate / np.einsum("in,in->n", rows[0], adjugate[0])


def solve_base_inertia(blocks: CrbaBlocks, k: np.ndarray, force: np.ndarray) -> np.ndarray:
    """``H_b^-1 f`` for N spatial forces (or stacks of them), states last, from the system's composite.

    With ``f = (f_lin, f_ang)`` about base_link's origin: ``omega = I_C^-1 (f_ang - C x f_lin)``,
    ``v = f_lin / m + C x omega`` (no 6x6 matrix is built; no cancellation beyond ``I_C``'s own).

    Args:
        blocks: the states' :class:`~.batch_crba.CrbaBlocks` (mass, centre of mass ``C``).
        k: ``I_C^-1`` [1/(kg m^2)], shape (3, 3, N).
        force: forces [N, N m] (or momenta), base axes, shape (6, N) or (6, M, N).

    Returns:
        The twists (or accelerations), linear then angular, the shape of ``force``.
    """
    centre = blocks.centre.reshape((3,) + (1,) * (force.ndim - 2) + blocks.centre.shape[1:])
    linear = force[:3]
    omega = np.einsum("ijn,j...n->i...n", k, force[3:] - cross3(centre, linear))
    return np.concatenate([linear / blocks.mass + cross3(centre, omega), omega])


class _Chunk(NamedTuple):
    """What a chunk of configurations' CRBA gives, states last (kept by :meth:`ReducedInverseDynamics._blocks`)."""

    q_t: np.ndarray  # Pinocchio configurations, (nq, N)
    crba: CrbaBlocks
    k: np.ndarray  # I_C^-1, (3, 3, N)
    solved: np.ndarray  # S = H_b^-1 H_bm, (6, n, N)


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
        self._cache: dict[bytes, _Chunk] = {}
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
        parts = []
        for i in range(0, len(q), CHUNK):
            part = slice(i, i + CHUNK)
            blocks, tau, v_b, f_b = self._solve_chunk(q[part], qd[part], qdd[part])
            parts.append((tau.T, v_b.T, -solve_base_inertia(blocks.crba, blocks.k, f_b).T))
        if not parts:
            empty = np.zeros((0, BASE_NV))
            return ReducedDynamics(np.zeros((0, self.robot.n)), empty, empty)
        return ReducedDynamics(*(np.concatenate(x) for x in zip(*parts, strict=True)))

    def _solve_chunk(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[Any, ...]:
        """``(blocks, tau, v_b, f_b)`` of a chunk, states last: (n, N), (6, N) and the RNEA's base rows (6, N).

        With ``S = H_b^-1 H_bm`` (6, n, N): ``v_b = -S qd``, ``f = RNEA(q, [v_b, qd], [0, qdd])``,
        ``tau = f_m - S^T f_b`` (``H_b`` is symmetric); the base acceleration is ``-H_b^-1 f_b``.
        """
        blocks = self._blocks(q)
        solved = blocks.solved
        qd_t = qd.T
        v_b = -np.einsum("ijn,jn->in", solved, qd_t)
        v_full = np.concatenate([v_b, qd_t])
        a_full = np.zeros_like(v_full)
        a_full[BASE_NV:] = qdd.T
        forces = np.empty_like(a_full)
        pin.rneaInParallel(self.jobs, self.pool, blocks.q_t, v_full, a_full, forces)  # releases the GIL
        f_b = forces[:BASE_NV]
        return blocks, forces[BASE_NV:] - np.einsum("kjn,kn->jn", solved, f_b), v_b, f_b

    def _blocks(self, q: np.ndarray) -> _Chunk:
        """The :class:`_Chunk` of configurations ``q`` (N, n): CRBA blocks, ``I_C^-1`` and ``S``, states last.

        Computed once per chunk of configurations: a second call with the same ``q`` (the base's
        reaction after the torques of the same rows) returns the same arrays (read-only).
        """
        key = np.ascontiguousarray(q, dtype=float).tobytes() + bytes(str(np.shape(q)), "ascii")
        found = self._cache.get(key)
        if found is None:
            found = self._compute_blocks(q)
            for array in (found.q_t, *vars(found.crba).values(), found.k, found.solved):
                array.flags.writeable = False
            if len(self._cache) >= CACHED_CHUNKS:
                del self._cache[next(iter(self._cache))]  # the oldest
            self._cache[key] = found
        return found

    def _compute_blocks(self, q: np.ndarray) -> _Chunk:
        q_full = full_configuration(self.robot, q)
        blocks = self._crba_blocks(q_full)
        k = symmetric_inverses(blocks.inertia_centre)
        return _Chunk(np.ascontiguousarray(q_full.T), blocks, k, solve_base_inertia(blocks, k, blocks.h_bm))

    def _crba_blocks(self, q_full: np.ndarray) -> CrbaBlocks:
        """The CRBA of every state: batched (:class:`~.batch_crba.BatchCrba`), else one Pinocchio call per state.

        With :attr:`exact` the system's composite about its centre of mass comes from the bodies
        (the batch) or Pinocchio's ``data.Ycrb[1]``, not from ``H_b``.
        """
        if self._batch is not None:
            return self._batch(q_full, exact=self.exact)
        model, data, crba = self.robot.model, self._data, pin.crba
        mass = np.empty((len(q_full), model.nv, model.nv))
        if not self.exact:
            for i, qf in enumerate(q_full):
                mass[i] = crba(model, data, qf)
            return CrbaBlocks.from_matrices(mass)
        masses, centres, inertias = np.empty(len(q_full)), np.empty((len(q_full), 3)), np.empty((len(q_full), 3, 3))
        for i, qf in enumerate(q_full):  # the composite Pinocchio keeps (mass, CoM, I_C): slower, no cancellation
            mass[i] = crba(model, data, qf)
            system = data.Ycrb[1]
            masses[i], centres[i], inertias[i] = system.mass, system.lever, system.inertia
        return CrbaBlocks.from_matrices(mass, (masses, centres, inertias))

    def base_motion(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The base's twist at zero momentum and the system's CoM, both in base_link axes, for N states.

        Args:
            q: arm joint positions [rad or m], shape (N, n).
            qd: joint rates [rad/s or m/s], shape (N, n).

        Returns:
            ``twist``: velocity [m/s] of the base_link origin and angular velocity [rad/s],
            base_link axes, shape (N, 6) (``-H_b^-1 H_bm qd``); ``com``: the system's centre of
            mass [m] in the base_link frame, shape (N, 3).
        """
        q, qd = np.atleast_2d(np.asarray(q, dtype=float)), np.atleast_2d(np.asarray(qd, dtype=float))
        twists, coms = [np.zeros((0, BASE_NV))], [np.zeros((0, 3))]
        for i in range(0, len(q), CHUNK):
            blocks = self._blocks(q[i : i + CHUNK])
            twists.append(-np.einsum("ijn,nj->ni", blocks.solved, qd[i : i + CHUNK]))
            coms.append(blocks.crba.centre.T)
        return np.concatenate(twists), np.concatenate(coms)

    @staticmethod
    def _reduced_inertia(blocks: _Chunk) -> np.ndarray:
        """``H* = H_mm - H_bm^T S`` of a chunk, states last, shape (n, n, N)."""
        return blocks.crba.h_mm - np.einsum("kin,kjn->ijn", blocks.crba.h_bm, blocks.solved)

    def generalized_inertias(self, q: np.ndarray) -> np.ndarray:
        """Generalized inertia matrices ``H*(q)`` [SI] of N configurations (N, n) [rad or m], shape (N, n, n)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        parts = [
            np.moveaxis(self._reduced_inertia(self._blocks(q[i : i + CHUNK])), -1, 0) for i in range(0, len(q), CHUNK)
        ]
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
            blocks, tau, _, _ = self._solve_chunk(q[part], qd[part], qdd[part])
            total.append(tau.T)
            velocity.append((tau - np.einsum("ijn,nj->in", self._reduced_inertia(blocks), qdd[part])).T)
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
