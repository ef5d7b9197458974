"""Reactionless motion of a redundant arm on a free satellite: the reaction null space (Nenchev).

At zero momentum the satellite's angular velocity (base_link axes) is ``ω_b = K(q) q̇`` with
``K`` the angular rows of ``-H_b⁻¹ H_bm`` (Pinocchio's CRBA). Joint rates in the null space of
``K`` leave the attitude where it is; among them the least-norm ones that move the frame's
origin along a straight line in the inertial frame are ``q̇ = N (J*_p N)⁺ (ṗ_ref + k (p_ref - p))``,
``N`` an orthonormal basis of ``ker K`` (``m - 3`` columns from the SVD, ``m`` moving joints),
``J*_p`` the position rows of the generalized Jacobian, ``k`` a correction of the integrator's
drift. ``N (J*_p N)⁺`` does not depend on the basis chosen, so the rates are continuous. The
line is timed by a quintic rest-to-rest scaling and integrated by classical RK4 at the output
rate. The satellite still translates (the system's CoM stays put); its attitude is held.

The joints beyond six (the Panda's seventh, more on longer arms) are free once the position and
the attitude are met: a secondary task keeps them inside their ranges where it can (gradient
projection, Liégeois): ``q̇ += N (I - (J*_p N)⁺ J*_p N) Nᵀ z`` with ``z = -k_c ∇H``, ``H(q) =
½ Σ ((q_i - c_i) / h_i)²`` (``c_i`` the middle and ``h_i`` the half-width of joint i's range,
joints without a finite range left out), ``k_c`` :data:`CENTRING_GAIN`, each entry of ``z`` held
within :data:`CENTRING_RATE_SHARE` of the joint's velocity limit. The projector is the
orthogonal one onto ``ker [J*_p; K]``: the added rates neither move the frame nor turn the
satellite, so the attitude is held to the same precision. It is a gradient, not a constraint:
a goal whose null-space motion must cross a limit still crosses it (the command reports it).
Given the robot's collision model, the pairs of bodies closer than 5 cm are pushed apart in the
same null space (:mod:`~spacearm_pin.motion.null_space_clearance`: ``z`` gains the gradient of
their distances), also a gradient, not a guarantee (the contact sweep reports what is left).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import SpacearmError
from ..model.floating import FloatingRobot
from ..model.floating_dynamics import crba_blocks, generalized_jacobian
from ..model.floating_state import full_configuration
from .null_space_clearance import CLEARANCE_GAIN, clearance_ascent

if TYPE_CHECKING:
    from ..model.collision import CollisionModel

#: Gain [1/s] of the correction toward the reference line (the integrator's drift only).
TRACKING_GAIN = 5.0
#: Least moving joints: three for the attitude, three for the position.
MIN_JOINTS = 6
#: Gain ``k_c`` [rad²/s] of the joint-range centring in the null space of ``[J*_p; K]``: a joint
#: at the end of its range, alone in that null space, is drawn back at ``k_c / h`` [rad/s]
#: (``h`` its half-width: 0.7 rad/s on the Panda's joint 4). 0 gives the least-norm motion.
CENTRING_GAIN = 1.0
#: Each joint's entry of ``-k_c ∇H`` is held within this share of its velocity limit (a joint of
#: a narrow range would otherwise be driven faster than the limits the timing is slowed down for).
CENTRING_RATE_SHARE = 0.5


def reaction_coupling(robot: FloatingRobot, q: np.ndarray) -> np.ndarray:
    """``K(q)``, shape (3, n): the satellite's angular velocity [rad/s, base_link axes] per joint rate.

    Args:
        robot: the floating robot.
        q: arm joint positions [rad or m], shape (n,).
    """
    h_b_inv, h_bm, _ = crba_blocks(robot, full_configuration(robot, q))
    return -(h_b_inv @ h_bm)[3:6]


@dataclass
class ReactionlessMotion:
    """A reactionless motion and what the planner says of it.

    Attributes:
        t: times [s], shape (N,).
        q: joint positions [rad or m], shape (N, n).
        qd: joint rates, shape (N, n).
        attitude_rad: the satellite's rotation from its start [rad] at each row, the planner's own
            account (``K(q) q̇`` integrated with the joints), shape (N,).
        miss_m: the frame's distance from the goal [m], inertial frame, at the end.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    attitude_rad: np.ndarray
    miss_m: float


def frame_in_inertial(robot: FloatingRobot, q: np.ndarray, com0: np.ndarray, frame: str | None) -> np.ndarray:
    """The frame's origin [m], inertial frame, the base attitude held at its start and the CoM at ``com0``."""
    q_full = full_configuration(robot, q)
    fid = robot.frame_id(frame)
    pin.forwardKinematics(robot.model, robot.data, q_full)
    local = pin.updateFramePlacement(robot.model, robot.data, fid).translation.copy()
    return com0 + local - pin.centerOfMass(robot.model, robot.data, q_full)


def reactionless_motion(
    robot: FloatingRobot,
    q0: np.ndarray,
    goal: np.ndarray,
    duration: float,
    *,
    rate: float = 100.0,
    frame: str | None = None,
    joints: np.ndarray | None = None,
    centring_gain: float = CENTRING_GAIN,
    collision: CollisionModel | None = None,
    clearance_gain: float = CLEARANCE_GAIN,
) -> ReactionlessMotion:
    """Move the frame's origin on a straight inertial line to ``goal`` without turning the satellite.

    Args:
        robot: the floating robot.
        q0: start joint positions [rad or m], shape (n,) (at rest, satellite at the identity pose).
        goal: the frame's goal [m] in the inertial frame (base_link at the start), shape (3,).
        duration: [s].
        rate: output rows (and RK4 steps) per second [Hz].
        frame: the frame (default the robot's tool frame).
        joints: indices of the joints that move (default all; e.g. a hand's fingers left out).
        centring_gain: ``k_c`` [rad²/s] of the joint-range centring in the null space
            (:data:`CENTRING_GAIN`; 0: the least-norm reactionless motion).
        collision: the robot's collision model: its pairs nearer than
            :data:`~spacearm_pin.motion.null_space_clearance.CLEARANCE_ACTIVE` are pushed apart in
            the same null space (``None``: not).
        clearance_gain: ``k_d`` [rad²/(m s)] of that push
            (:data:`~spacearm_pin.motion.null_space_clearance.CLEARANCE_GAIN`).

    Returns:
        The :class:`ReactionlessMotion`.

    Raises:
        SpacearmError: fewer than :data:`MIN_JOINTS` moving joints, a negative or non-finite
            ``centring_gain``.
    """
    for name, gain in (("centring_gain", centring_gain), ("clearance_gain", clearance_gain)):
        if not (np.isfinite(gain) and gain >= 0):
            raise SpacearmError(f"{name} {gain!r}: expected a finite gain >= 0 (0: none)")
    moving = np.arange(robot.n) if joints is None else np.asarray(joints, dtype=int)
    if len(moving) < MIN_JOINTS:
        raise SpacearmError(
            f"a reactionless motion needs at least {MIN_JOINTS} moving joints (3 for the attitude, 3 for the "
            f"position), got {len(moving)}"
        )
    q0 = np.asarray(q0, dtype=float)
    com0 = pin.centerOfMass(robot.model, robot.data, full_configuration(robot, q0)).copy()
    p0 = frame_in_inertial(robot, q0, com0, frame)
    goal = np.asarray(goal, dtype=float)
    centre, weight = _range_centring(robot, moving)
    limit = np.asarray(robot.model.velocityLimit[6:], dtype=float)[moving]
    cap = np.where(np.isfinite(limit) & (limit > 0), CENTRING_RATE_SHARE * limit, np.inf)

    def rates(time: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = min(max(time / duration, 0.0), 1.0)
        shape, slope = 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
        wanted = slope * (goal - p0) + TRACKING_GAIN * (
            p0 + shape * (goal - p0) - frame_in_inertial(robot, q, com0, frame)
        )
        coupling = reaction_coupling(robot, q)
        basis = np.linalg.svd(coupling[:, moving])[2][3:].T  # ker K, (m, m - 3)
        jac = generalized_jacobian(robot, q, frame=frame)[:3, moving]
        reduced = jac @ basis  # (3, m - 3)
        inverse = np.linalg.pinv(reduced, rcond=1e-8)
        qd = np.zeros(robot.n)
        qd[moving] = basis @ (inverse @ wanted)
        if centring_gain or (collision is not None and clearance_gain):
            descent = -centring_gain * weight * (q[moving] - centre)  # -k_c ∇H, (m,)
            if collision is not None and clearance_gain:
                descent = descent + clearance_ascent(collision, q, clearance_gain)[moving]
            descent = np.clip(descent, -cap, cap)
            qd[moving] += basis @ ((basis.T @ descent) - inverse @ (reduced @ (basis.T @ descent)))
        return qd, coupling @ qd

    t = np.linspace(0.0, duration, int(np.ceil(duration * rate)) + 1)
    q, qd, turn = np.empty((len(t), robot.n)), np.empty((len(t), robot.n)), np.zeros((len(t), 3))
    q[0] = q0
    for i in range(len(t)):
        qd[i], _ = rates(t[i], q[i])
        if i + 1 == len(t):
            break
        h = t[i + 1] - t[i]
        k1, w1 = qd[i], rates(t[i], q[i])[1]
        k2, w2 = rates(t[i] + h / 2, q[i] + h / 2 * k1)
        k3, w3 = rates(t[i] + h / 2, q[i] + h / 2 * k2)
        k4, w4 = rates(t[i + 1], q[i] + h * k3)
        q[i + 1] = q[i] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        turn[i + 1] = turn[i] + h / 6 * (w1 + 2 * w2 + 2 * w3 + w4)  # a small-angle account: it stays ~0
    if not np.all(np.isfinite(q)):
        raise SpacearmError("the reactionless motion diverged (a singular reaction null space on the way)")
    miss = float(np.linalg.norm(frame_in_inertial(robot, q[-1], com0, frame) - goal))
    return ReactionlessMotion(t, q, qd, np.linalg.norm(turn, axis=1), miss)


def _range_centring(robot: FloatingRobot, moving: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Middle ``c`` [rad or m] and ``1 / h²`` of the moving joints' ranges, shape (m,) each (0 without a range).

    ``∇H = (q - c) / h²`` for ``H = ½ Σ ((q_i - c_i) / h_i)²``.
    """
    lower, upper, _ = robot.joint_ranges()
    lower, upper = lower[moving], upper[moving]
    bounded = np.isfinite(lower) & np.isfinite(upper) & (upper > lower)
    centre = np.where(bounded, 0.5 * (lower + upper), 0.0)
    half = np.where(bounded, 0.5 * (upper - lower), 1.0)
    return centre, np.where(bounded, 1.0 / half**2, 0.0)
