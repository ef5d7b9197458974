"""Free-floating dynamics of an arm on a satellite (Umetani & Yoshida 1989; Yoshida's SpaceDyn).

With no external wrench and zero gravity the system's momentum is conserved. Writing
Pinocchio's joint-space inertia in blocks (base twist in base_link axes first, then the n
joint rates),

    M = [[H_b, H_bm], [H_bm^T, H_mm]],   momentum (base_link axes, about its origin)
    h = H_b v_b + H_bm qd,

zero momentum gives the base twist ``v_b = -H_b^-1 H_bm qd`` and the arm obeys
``H*(q) qdd + c*(q, qd) = tau`` with the generalized inertia matrix
``H* = H_mm - H_bm^T H_b^-1 H_bm``. Nothing here depends on the base pose except the
inertial-frame expression of velocities (the dynamics are invariant under a rigid motion of
the whole system). Arm coordinates, base pose and twist: see :mod:`.floating`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import SpacearmError
from .floating import BASE_NV, FloatingRobot
from .floating_state import IDENTITY_POSE, full_configuration, twist_local_to_world, twist_world_to_local


def symmetric_inverse(m: np.ndarray) -> np.ndarray:
    """Inverse of a symmetric positive-definite 3x3 matrix by its adjugate (cheaper than LAPACK for one).

    One matrix at a time, on per-state paths; :func:`~.floating_inverse.symmetric_inverses` is the
    same adjugate over stacks (3, 3, N), about 6 times slower for a single matrix.
    """
    a, b, c, d, e, f = m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2]
    cof = np.array(
        [[d * f - e * e, c * e - b * f, b * e - c * d], [c * e - b * f, a * f - c * c, b * c - a * e],
         [b * e - c * d, b * c - a * e, a * d - b * b]]
    )  # fmt: skip
    return cof / (a * cof[0, 0] + b * cof[0, 1] + c * cof[0, 2])


def composite_inverse(composite: pin.Inertia) -> np.ndarray:
    """Inverse (6, 6) of a rigid body's spatial inertia from its mass, CoM and inertia about the CoM.

    Built from the parts Pinocchio composes (``data.Ycrb[1]`` after a CRBA: the whole system
    seen from base_link), never from the 6x6 matrix about base_link's origin, whose rotational
    block ``I_C + m [c]x^T [c]x`` loses ``I_C`` to rounding when a heavy satellite's CoM lies off
    the origin (1e12 kg one metre away: ``m |c|^2`` is 1e12 against ``I_C`` of 1e3 kg m^2):
    ``[[1/m - C K C, C K], [-K C, K]]`` with ``C = [c]x`` and ``K = I_C^-1`` (``omega = K (n - c x f)``,
    ``v = f / m + c x omega``).

    Args:
        composite: the body's ``pin.Inertia``, in the frame the inverse is wanted in.
    """
    skew = pin.skew(np.asarray(composite.lever))
    k = symmetric_inverse(np.asarray(composite.inertia))
    skew_k = skew @ k
    out = np.empty((BASE_NV, BASE_NV))
    out[:3, :3] = -skew_k @ skew
    out[[0, 1, 2], [0, 1, 2]] += 1.0 / composite.mass
    out[:3, 3:], out[3:, :3], out[3:, 3:] = skew_k, skew_k.T, k  # -K C = (C K)^T: K symmetric, C skew
    return out


#: Row and column indices that read a symmetric matrix of each size from its upper triangle.
_UPPER: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def symmetric_from_upper(m: np.ndarray) -> np.ndarray:
    """Symmetric matrices (..., n, n) from the upper triangles of ``m`` (what Pinocchio's ``crba`` fills)."""
    n = m.shape[-1]
    if n not in _UPPER:
        index = np.arange(n)
        _UPPER[n] = np.minimum.outer(index, index), np.maximum.outer(index, index)
    row, col = _UPPER[n]
    return m[..., row, col]


def crba_blocks(robot: FloatingRobot, q_full: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(H_b^-1 (6, 6), H_bm (6, n), H_mm (n, n))`` of Pinocchio's CRBA at one configuration ``q_full`` (nq,).

    ``H_b^-1`` from the composite (:func:`composite_inverse`); the blocks are in base_link axes and
    the same at any base pose.
    """
    mass = pin.crba(robot.model, robot.data, q_full)  # the upper triangle: H_bm complete, H_mm symmetrised
    h_mm = symmetric_from_upper(mass[BASE_NV:, BASE_NV:])
    return composite_inverse(robot.data.Ycrb[1]), mass[:BASE_NV, BASE_NV:].copy(), h_mm


def generalized_inertia(robot: FloatingRobot, q: np.ndarray) -> np.ndarray:
    """Generalized inertia matrix ``H*(q) = H_mm - H_bm^T H_b^-1 H_bm`` (Umetani & Yoshida).

    The inertia the joints feel when the satellite floats at zero momentum; independent of the
    base pose.

    Args:
        robot: the floating robot.
        q: arm joint positions [rad or m], shape (n,) or (N, n).

    Returns:
        ``H*`` [kg m^2 for revolute joints], symmetric positive-definite, shape (n, n) or
        (N, n, n).
    """
    q = np.asarray(q, dtype=float)
    q_full = full_configuration(robot, np.atleast_2d(q))
    out = np.empty((q_full.shape[0], robot.n, robot.n))
    for i, qf in enumerate(q_full):
        h_b_inv, h_bm, h_mm = crba_blocks(robot, qf)
        out[i] = h_mm - h_bm.T @ h_b_inv @ h_bm
        out[i] = 0.5 * (out[i] + out[i].T)
    return out[0] if q.ndim == 1 else out


def base_velocity(
    robot: FloatingRobot,
    q: np.ndarray,
    qd: np.ndarray,
    *,
    base_pose: np.ndarray | None = None,
    momentum: np.ndarray | None = None,
) -> np.ndarray:
    """The satellite's twist that the joint rates imply at a given total momentum.

    ``v_b = H_b^-1 (h - H_bm qd)`` in base_link axes (``h`` the momentum in those axes about
    the base_link origin), returned in the inertial frame.

    Args:
        robot: the floating robot.
        q: arm joint positions [rad or m], shape (n,).
        qd: joint rates [rad/s or m/s], shape (n,).
        base_pose: base pose (7,), default identity.
        momentum: total momentum ``[P, L]`` in the inertial frame, shape (6,): linear [kg m/s]
            and angular [kg m^2/s] about the inertial origin; ``None`` means zero.

    Returns:
        Base twist: velocity of the base_link origin [m/s] and angular velocity [rad/s], both
        in the inertial frame, shape (6,).
    """
    pose = IDENTITY_POSE if base_pose is None else np.asarray(base_pose, dtype=float)
    h_b_inv, h_bm, _ = crba_blocks(robot, full_configuration(robot, q, pose))
    rhs = -h_bm @ np.asarray(qd, dtype=float)
    if momentum is not None:
        placement = pin.XYZQUATToSE3(pose)
        rhs += placement.actInv(pin.Force(np.asarray(momentum, dtype=float))).vector
    if base_pose is None:  # base_link axes are the inertial axes
        return h_b_inv @ rhs
    return twist_local_to_world(pose, h_b_inv @ rhs)


def generalized_jacobian(
    robot: FloatingRobot, q: np.ndarray, *, base_pose: np.ndarray | None = None, frame: str | None = None
) -> np.ndarray:
    """Generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm`` of a frame (Umetani & Yoshida).

    ``J* qd`` is the frame's twist when the satellite floats at zero momentum.

    Args:
        robot: the floating robot.
        q: arm joint positions [rad or m], shape (n,).
        base_pose: base pose (7,), default identity (J* turns with the base's attitude).
        frame: frame name, default ``robot.tool_frame``.

    Returns:
        Shape (6, n): rows 0-2 map qd to the velocity [m/s] of the frame's origin, rows 3-5 to
        its angular velocity [rad/s], both in inertial axes (Pinocchio's LOCAL_WORLD_ALIGNED).
    """
    pose = IDENTITY_POSE if base_pose is None else np.asarray(base_pose, dtype=float)
    q_full = full_configuration(robot, q, pose)
    h_b_inv, h_bm, _ = crba_blocks(robot, q_full)
    jac = pin.computeFrameJacobian(
        robot.model, robot.data, q_full, robot.frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    return jac[:, BASE_NV:] - jac[:, :BASE_NV] @ h_b_inv @ h_bm


def system_com(robot: FloatingRobot, q_full: np.ndarray) -> np.ndarray:
    """Centre of mass [m] of the whole system (satellite and arm), inertial frame, shape (3,).

    Args:
        robot: the floating robot.
        q_full: Pinocchio configuration, shape (nq,).
    """
    return np.array(pin.centerOfMass(robot.model, robot.data, np.asarray(q_full, dtype=float)))


def momentum(robot: FloatingRobot, q_full: np.ndarray, v_full: np.ndarray, *, about: str = "origin") -> np.ndarray:
    """Total momentum of the system, inertial axes.

    Args:
        robot: the floating robot.
        q_full: Pinocchio configuration, shape (nq,).
        v_full: Pinocchio velocity, shape (nv,) (base twist in base_link axes).
        about: point of the angular momentum: ``origin`` (the inertial origin) or ``com``
            (the system's centre of mass).

    Returns:
        ``[P, L]``, shape (6,): linear momentum [kg m/s] and angular momentum [kg m^2/s].
    """
    if about not in ("origin", "com"):
        raise SpacearmError(f"momentum about {about!r}: expected 'origin' or 'com'")
    q_full, v_full = np.asarray(q_full, dtype=float), np.asarray(v_full, dtype=float)
    h_g = pin.computeCentroidalMomentum(robot.model, robot.data, q_full, v_full)
    linear, angular = np.array(h_g.linear), np.array(h_g.angular)
    if about == "origin":
        angular = angular + np.cross(robot.data.com[0], linear)
    return np.concatenate([linear, angular])


def zero_momentum_velocity(
    robot: FloatingRobot, q: np.ndarray, qd: np.ndarray, base_pose: np.ndarray | None = None
) -> np.ndarray:
    """Pinocchio's ``v_full`` (nv,) for joint rates ``qd`` (n,) at zero total momentum.

    The start of a simulation from given joint rates: the base twist (in base_link axes) is
    :func:`base_velocity`'s, converted with the base pose (7,) (default identity).
    """
    if base_pose is None:  # base_link axes are the inertial axes
        return np.concatenate([base_velocity(robot, q, qd), np.asarray(qd, dtype=float)])
    pose = np.asarray(base_pose, dtype=float)
    twist = base_velocity(robot, q, qd, base_pose=pose)
    return np.concatenate([twist_world_to_local(pose, twist), np.asarray(qd, dtype=float)])


class BaseRate:
    """The base's angular velocity at zero momentum, one state at a time, with little overhead.

    The right-hand side of an attitude integration (thousands of single states): one CRBA, then
    ``omega = -K (h_ang - c x h_lin)`` with ``h = H_bm qd`` (the joints' momentum about base_link's
    origin, base_link axes) and ``K = I_C^-1`` of the whole system, from the composite Pinocchio
    keeps (``data.Ycrb[1]``: mass, CoM ``c``, ``I_C``; no cancellation on a heavy satellite). The
    angular rows of :func:`base_velocity` at the identity pose, without its batched 6x6 inverse.

    Args:
        robot: the floating robot.
    """

    def __init__(self, robot: FloatingRobot):
        self.robot = robot
        self.model, self.data = robot.model, robot.model.createData()
        self._q_full = full_configuration(robot, np.zeros(robot.n))
        self._plain = robot.model.nq == robot.model.nv + 1  # no continuous joint: q copies in as it is

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Angular velocity [rad/s] (3,) in base_link axes for joint positions ``q`` (n,) and rates ``qd`` (n,)."""
        if self._plain:
            q_full = self._q_full
            q_full[BASE_NV + 1 :] = q
        else:
            q_full = full_configuration(self.robot, q)
        h = pin.crba(self.model, self.data, q_full)[:BASE_NV, BASE_NV:] @ qd  # upper triangle: complete here
        system = self.data.Ycrb[1]
        cx, cy, cz = system.lever
        hx, hy, hz = h[:3]
        torque = np.array([h[3] - (cy * hz - cz * hy), h[4] - (cz * hx - cx * hz), h[5] - (cx * hy - cy * hx)])
        return -np.linalg.solve(system.inertia, torque)
