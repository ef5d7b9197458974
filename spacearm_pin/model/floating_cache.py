"""The one-call reduced inverse dynamics made cheap: one state without a pool, batches with a kept instance.

:func:`~.floating_inverse.reduced_inverse_dynamics` used to build a new
:class:`~.floating_inverse.ReducedInverseDynamics` on every call: a
Pinocchio ``ModelPool`` (a copy of the model), a data object and a CRBA to judge the
satellite's cancellation, milliseconds a call, which a user model calling it once per state
pays thousands of times. :func:`reduced_dynamics_for` keeps one per robot and builds a new one
only when the robot is new or its model changed: another model object, or the same one edited
in place (its bodies' inertias, the joints' placements or the gravity differ from those the
kept one was built with: the pool holds a copy of the model, which an edit does not reach).
The entry goes when the robot is garbage-collected. A single state (or up to
:data:`SMALL_BATCH`) needs neither: :func:`one_state_torques` runs one CRBA and one RNEA on the
robot's own data.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np
import pinocchio as pin

from .floating import BASE_NQ, BASE_NV, FloatingRobot
from .floating_dynamics import composite_inverse
from .floating_state import IDENTITY_POSE, full_configuration

#: Up to this many states the convenience evaluates them one by one (:func:`one_state_torques`).
SMALL_BATCH = 4

#: id(robot) -> (weak reference to the robot, its model object, the model's fingerprint, the instance).
_KEPT: dict[int, tuple[Any, Any, bytes, Any]] = {}


def model_fingerprint(model) -> bytes:
    """The numbers of a Pinocchio model that the dynamics read: body inertias, joint placements, gravity."""
    parts = [np.asarray(inertia.toDynamicParameters()) for inertia in model.inertias]
    parts += [np.asarray(placement.homogeneous).ravel() for placement in model.jointPlacements]
    parts.append(np.asarray(model.gravity.vector))
    return np.concatenate(parts).tobytes()


def reduced_dynamics_for(robot: FloatingRobot):
    """The kept :class:`~.floating_inverse.ReducedInverseDynamics` of ``robot`` (one thread), new when needed.

    Returns:
        The instance; :func:`cache_info` says how many were built.
    """
    from .floating_inverse import ReducedInverseDynamics

    key = id(robot)
    fingerprint = model_fingerprint(robot.model)
    entry = _KEPT.get(key)
    if entry is not None:
        ref, model, kept_fingerprint, dynamics = entry
        if ref() is robot and model is robot.model and kept_fingerprint == fingerprint:
            _STATS["hits"] += 1
            return dynamics
    dynamics = ReducedInverseDynamics(robot)

    def forget(_: object, key: int = key, kept: dict = _KEPT) -> None:  # the robot is gone (also at exit)
        kept.pop(key, None)

    _KEPT[key] = (weakref.ref(robot, forget), robot.model, fingerprint, dynamics)
    _STATS["built"] += 1
    return dynamics


#: How many instances :func:`reduced_dynamics_for` built and how many calls reused one.
_STATS = {"built": 0, "hits": 0, "one_by_one": 0}


def cache_info() -> dict[str, int]:
    """How the convenience ran: ``built``, ``hits``, ``one_by_one``, ``kept``.

    ``built``: instances made; ``hits``: calls that reused one; ``one_by_one``: calls of at most
    :data:`SMALL_BATCH` states (no instance); ``kept``: robots held now.
    """
    return {**_STATS, "kept": len(_KEPT)}


def one_state_torques(robot: FloatingRobot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Reduced joint torques [N m or N], shape (n,), of one state (n,): one CRBA, one RNEA, no pool.

    The same algorithm as :class:`~.floating_inverse.ReducedInverseDynamics` (``S = H_b^-1 H_bm``,
    ``v_b = -S qd``, ``f = RNEA(q, [v_b, qd], [0, qdd])``, ``tau = f_m - S^T f_b``), with ``H_b^-1``
    from Pinocchio's composite inertia of the whole system (mass, CoM, ``I_C``: no cancellation for
    a heavy satellite far from base_link's origin), at the identity base pose.
    """
    model, data = robot.model, robot.data
    q = np.asarray(q, dtype=float)
    plain = model.nq == BASE_NQ + robot.n  # no continuous joint: the configuration is the pose and q
    q_full = np.concatenate([IDENTITY_POSE, q]) if plain else full_configuration(robot, q)
    mass = pin.crba(model, data, q_full)
    solved = composite_inverse(data.Ycrb[1]) @ mass[:BASE_NV, BASE_NV:]  # CRBA's upper triangle holds H_bm
    qd = np.asarray(qd, dtype=float)
    v_full = np.concatenate([-solved @ qd, qd])
    a_full = np.concatenate([np.zeros(BASE_NV), np.asarray(qdd, dtype=float)])
    forces = pin.rnea(model, data, q_full, v_full, a_full)
    return forces[BASE_NV:] - solved.T @ forces[:BASE_NV]


def reduced_torques(robot: FloatingRobot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """The convenience's work: torques (N, n) of states (N, n), one by one when few, else batched and kept."""
    if len(q) <= SMALL_BATCH:
        _STATS["one_by_one"] += 1
        out = np.empty((len(q), robot.n))
        for i in range(len(q)):
            out[i] = one_state_torques(robot, q[i], qd[i], qdd[i])
        return out
    return reduced_dynamics_for(robot)(q, qd, qdd)
