"""Floating-base states: arm coordinates and base pose/twist <-> Pinocchio's free-flyer vectors.

Also the state derivative (ABA) a simulator integrates.

Conventions (see :mod:`.floating`): ``base_pose`` (7,) = base_link origin [m] in the inertial
frame and unit quaternion ``(qx, qy, qz, qw)``; ``base_twist`` (6,) = velocity [m/s] of the
base_link origin and angular velocity [rad/s], **inertial** frame; Pinocchio's ``v_full[:6]``
holds the same two vectors expressed in the **base_link** frame.
Every function accepts one state (leading shape ``()``) or a batch (leading shape ``(N,)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .floating import BASE_NQ, BASE_NV, FloatingRobot

#: The identity base pose: base_link at the inertial origin, axes aligned.
IDENTITY_POSE = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def quaternion_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of quaternions ``(qx, qy, qz, qw)`` (normalised first).

    Args:
        quat: shape (..., 4).

    Returns:
        Base-to-inertial rotations, shape (..., 3, 3).
    """
    quat = np.asarray(quat, dtype=float)
    x, y, z, w = np.moveaxis(quat / np.linalg.norm(quat, axis=-1, keepdims=True), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def twist_local_to_world(base_pose: np.ndarray, twist_local: np.ndarray) -> np.ndarray:
    """Pinocchio's ``v_full[:6]`` (base_link frame) -> base twist in the inertial frame.

    Args:
        base_pose: shape (..., 7).
        twist_local: velocity of the base_link origin [m/s] and angular velocity [rad/s], both
            in base_link axes, shape (..., 6).

    Returns:
        The same two vectors in inertial axes, shape (..., 6).
    """
    rot = quaternion_matrix(np.asarray(base_pose)[..., 3:7])
    twist_local = np.asarray(twist_local, dtype=float)
    lin = np.einsum("...ij,...j->...i", rot, twist_local[..., :3])
    ang = np.einsum("...ij,...j->...i", rot, twist_local[..., 3:6])
    return np.concatenate([lin, ang], axis=-1)


def twist_world_to_local(base_pose: np.ndarray, twist_world: np.ndarray) -> np.ndarray:
    """Base twist in the inertial frame -> Pinocchio's ``v_full[:6]`` (base_link frame).

    Args:
        base_pose: shape (..., 7).
        twist_world: shape (..., 6), see :func:`twist_local_to_world`.

    Returns:
        Shape (..., 6).
    """
    rot = quaternion_matrix(np.asarray(base_pose)[..., 3:7])
    twist_world = np.asarray(twist_world, dtype=float)
    lin = np.einsum("...ji,...j->...i", rot, twist_world[..., :3])
    ang = np.einsum("...ji,...j->...i", rot, twist_world[..., 3:6])
    return np.concatenate([lin, ang], axis=-1)


def full_configuration(robot: FloatingRobot, q: np.ndarray, base_pose: np.ndarray | None = None) -> np.ndarray:
    """Pinocchio configuration from arm coordinates and a base pose.

    Args:
        robot: the floating robot.
        q: arm joint positions [rad or m], shape (..., n).
        base_pose: shape (7,) or (..., 7); ``None`` is :data:`IDENTITY_POSE`.

    Returns:
        ``q_full``, shape (..., nq); continuous joints as (cos, sin) pairs.
    """
    q = np.asarray(q, dtype=float)
    lay = robot.layout
    out = np.empty((*q.shape[:-1], robot.model.nq))
    out[..., :BASE_NQ] = IDENTITY_POSE if base_pose is None else base_pose
    out[..., lay.plain_q] = q[..., lay.plain_v - BASE_NV]
    if len(lay.cont_q):
        angles = q[..., lay.cont_v - BASE_NV]
        out[..., lay.cont_q], out[..., lay.cont_q + 1] = np.cos(angles), np.sin(angles)
    return out


def arm_coordinates(robot: FloatingRobot, q_full: np.ndarray) -> np.ndarray:
    """Arm joint positions [rad or m], shape (..., n), from ``q_full`` (..., nq)."""
    q_full = np.asarray(q_full, dtype=float)
    lay = robot.layout
    out = np.empty((*q_full.shape[:-1], robot.n))
    out[..., lay.plain_v - BASE_NV] = q_full[..., lay.plain_q]
    if len(lay.cont_q):
        out[..., lay.cont_v - BASE_NV] = np.arctan2(q_full[..., lay.cont_q + 1], q_full[..., lay.cont_q])
    return out


def full_velocity(robot: FloatingRobot, base_pose: np.ndarray, base_twist: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Pinocchio velocity ``v_full`` (..., nv) from a base twist (inertial frame) and joint rates.

    Args:
        robot: the floating robot.
        base_pose: shape (..., 7).
        base_twist: base twist [m/s, rad/s] in the inertial frame, shape (..., 6).
        qd: joint rates [rad/s or m/s], shape (..., n).
    """
    return np.concatenate([twist_world_to_local(base_pose, base_twist), np.asarray(qd, dtype=float)], axis=-1)


@dataclass(frozen=True)
class FloatingState:
    """A floating-base state in the toolkit's coordinates.

    Attributes:
        base_pose: base_link origin [m] and quaternion (qx, qy, qz, qw), inertial frame, (..., 7).
        base_twist: velocity of the base_link origin [m/s] and angular velocity [rad/s],
            inertial frame, (..., 6).
        q: arm joint positions [rad or m], (..., n).
        qd: arm joint rates [rad/s or m/s], (..., n).
    """

    base_pose: np.ndarray
    base_twist: np.ndarray
    q: np.ndarray
    qd: np.ndarray


def split_state(robot: FloatingRobot, q_full: np.ndarray, v_full: np.ndarray) -> FloatingState:
    """Pinocchio's ``(q_full, v_full)`` (shapes (..., nq), (..., nv)) -> :class:`FloatingState`."""
    q_full, v_full = np.asarray(q_full, dtype=float), np.asarray(v_full, dtype=float)
    pose = q_full[..., :BASE_NQ].copy()
    return FloatingState(
        base_pose=pose,
        base_twist=twist_local_to_world(pose, v_full[..., :BASE_NV]),
        q=arm_coordinates(robot, q_full),
        qd=v_full[..., BASE_NV:].copy(),
    )


def configuration_rate(robot: FloatingRobot, q_full: np.ndarray, v_full: np.ndarray) -> np.ndarray:
    """Time derivative of ``q_full`` for the velocity ``v_full`` (one state).

    Base position: ``R v_lin``; quaternion: ``1/2 quat * (omega_local, 0)`` (Hamilton product,
    scalar last); continuous joints ``(cos, sin)``: ``(-sin, cos) * rate``; others: the rate.

    Args:
        robot: the floating robot.
        q_full: shape (nq,) (the quaternion need not be exactly unit).
        v_full: shape (nv,), Pinocchio's (base twist in base_link axes).

    Returns:
        ``dq_full/dt``, shape (nq,).
    """
    out = np.empty(robot.model.nq)
    _configuration_rate(robot, q_full, v_full, out)
    return out


def quaternion_rate(quat: tuple[float, ...], omega_local: tuple[float, ...]) -> list[float]:
    """Time derivative of an attitude quaternion: ``1/2 quat * (omega_local, 0)`` (Hamilton product).

    Plain floats: numpy's per-call overhead would dominate on 4-vectors.

    Args:
        quat: ``(qx, qy, qz, qw)``, scalar last (body-to-inertial rotation).
        omega_local: angular velocity [rad/s] in the body's own axes, 3 floats.

    Returns:
        ``d quat / dt`` [1/s], 4 floats.
    """
    x, y, z, w = quat
    ox, oy, oz = omega_local
    return [
        0.5 * (w * ox + y * oz - z * oy),
        0.5 * (w * oy + z * ox - x * oz),
        0.5 * (w * oz + x * oy - y * ox),
        -0.5 * (x * ox + y * oy + z * oz),
    ]


def _configuration_rate(robot: FloatingRobot, q_full: np.ndarray, v_full: np.ndarray, out: np.ndarray) -> float:
    """Write ``dq_full/dt`` into ``out[:nq]``; return 1 / |quat|.

    Plain floats: numpy's per-call overhead would dominate on 3-vectors.
    """
    x, y, z, w = q_full[3:7].tolist()
    vx, vy, vz, ox, oy, oz = v_full[:6].tolist()
    inv = 1.0 / math.hypot(x, y, z, w)
    ux, uy, uz, uw = x * inv, y * inv, z * inv, w * inv
    tx, ty, tz = 2.0 * (uy * vz - uz * vy), 2.0 * (uz * vx - ux * vz), 2.0 * (ux * vy - uy * vx)  # t = 2 u x v
    out[:7] = [
        vx + uw * tx + uy * tz - uz * ty,  # R v = v + w t + u x t
        vy + uw * ty + uz * tx - ux * tz,
        vz + uw * tz + ux * ty - uy * tx,
        *quaternion_rate((x, y, z, w), (ox, oy, oz)),
    ]
    lay = robot.layout
    if lay.plain_slices is not None:
        (q0, q1), (v0, v1) = lay.plain_slices
        out[q0:q1] = v_full[v0:v1]
    else:
        out[lay.plain_q] = v_full[lay.plain_v]
    if len(lay.cont_q):
        rate = v_full[lay.cont_v]
        out[lay.cont_q], out[lay.cont_q + 1] = -q_full[lay.cont_q + 1] * rate, q_full[lay.cont_q] * rate
    return inv


def state_derivative(robot: FloatingRobot, y: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Free-floating forward dynamics (Pinocchio's ABA, zero base wrench, zero gravity).

    For ``solve_ivp``: the state is ``y = [q_full, v_full]``, Pinocchio's coordinates (base
    twist in **base_link** axes; use :func:`split_state` for inertial-frame quantities). The
    quaternion is normalised before ABA but integrated as it is, so ``|quat| - 1`` measures
    the integration error.

    Args:
        robot: the floating robot.
        y: state, shape (nq + nv,).
        tau: arm joint torques [N m or N], shape (n,); no wrench acts on the base.

    Returns:
        ``dy/dt = [dq_full/dt, dv_full/dt]``, shape (nq + nv,); ``dv_full/dt[:6]`` is the
        derivative of the base twist's base_link-axes coordinates.
    """
    model = robot.model
    nq, nv = model.nq, model.nv
    out = np.empty(nq + nv)
    v_full = y[nq:]
    inv = _configuration_rate(robot, y, v_full, out)
    q_eval = y[:nq].copy()
    q_eval[3:7] *= inv
    tau_full = np.zeros(nv)
    tau_full[BASE_NV:] = tau
    out[nq:] = pin.aba(model, robot.data, q_eval, v_full, tau_full)
    return out
