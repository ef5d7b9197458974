"""The attitude of a body whose angular velocity is known at rows of times: Magnus quadrature.

The attitude equation ``R' = R [omega]x`` with the body rate ``omega(t)`` known at every row (the
satellite's, from zero momentum) needs no ODE solver: a fourth-order Magnus step per row
(:func:`magnus_steps`, the rate at two Gauss points from the cubic through the rows around the
step), each with an error estimate (the neighbouring window's cubic), composed by a prefix scan of
quaternion products (:func:`quaternions_of_steps`). :func:`magnus_attitudes` returns ``None``
where the estimates cannot vouch for :data:`MAGNUS_TOLERANCE`, and the caller integrates with
``solve_ivp`` instead (:class:`~.floating_motion.BaseReaction`). Quaternions are ``(qx, qy, qz,
qw)``, scalar last, body axes.
"""

from __future__ import annotations

import numpy as np

from ..model.floating_state import quaternion_rate

#: Largest sum [rad] over a block of rows of the Magnus steps' error estimates
#: (:func:`magnus_attitudes`); above it, or with fewer than :data:`MAGNUS_MIN_POINTS` rows, the
#: block's attitude goes through ``solve_ivp``.
MAGNUS_TOLERANCE = 1e-11
#: Largest rotation [rad] of one Magnus step (the method's truncation stays far below rounding).
MAGNUS_MAX_STEP = 0.05
#: Fewest rows (with the previous block's last ones) for the cubic interpolation of the rate.
MAGNUS_MIN_POINTS = 5


def quaternion_product(p: np.ndarray, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Hamilton products ``p * q`` of quaternions ``(qx, qy, qz, qw)``, shapes (N, 4) -> (N, 4) (into ``out``)."""
    x1, y1, z1, w1 = p.T
    x2, y2, z2, w2 = q.T
    result = np.empty((len(p), 4)) if out is None else out
    result[:, 0] = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    result[:, 1] = w1 * y2 + y1 * w2 + z1 * x2 - x1 * z2
    result[:, 2] = w1 * z2 + z1 * w2 + x1 * y2 - y1 * x2
    result[:, 3] = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    return result


def _gauss_values(times: np.ndarray, omega: np.ndarray, start: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """The cubic through rows ``start .. start + 3`` of ``(times, omega)`` at ``nodes`` (2, K), shape (2, K, 3)."""
    tw = np.stack([times[start + j] for j in range(4)])  # (4, K)
    values = np.zeros((2, len(start), 3))
    for j in range(4):
        weight = np.ones_like(nodes)
        for i in range(4):
            if i != j:
                weight *= (nodes - tw[i]) / (tw[j] - tw[i])
        values += weight[..., None] * omega[start + j]
    return values


def magnus_steps(times: np.ndarray, omega: np.ndarray, first: int) -> tuple[np.ndarray, np.ndarray]:
    """Rotation vectors [rad] of the steps ``times[k] -> times[k + 1]``, ``k >= first``, from a known body rate.

    The attitude equation ``R' = R [omega]x`` with ``omega(t)`` known at the rows: fourth-order
    Magnus with two Gauss points, ``theta = h/2 (w1 + w2) + sqrt(3)/12 h^2 w1 x w2``, ``w1, w2``
    from the cubic through the four rows around the step (centred where it can be). The error
    estimate of a step is the difference [rad] from the cubic of the neighbouring window of rows
    (at the ends, a window that leaves out one of the step's rows: extrapolated, larger).

    Args:
        times: row times [s], increasing, shape (M,), M >= :data:`MAGNUS_MIN_POINTS`.
        omega: the body's angular velocity [rad/s] in its own axes at them, shape (M, 3).
        first: the first step.

    Returns:
        The steps' rotation vectors (M - 1 - first, 3) in the body's axes at each step's start,
        and their error estimates [rad], shape (M - 1 - first,).
    """
    m = len(times)
    k = np.arange(first, m - 1)
    h = times[k + 1] - times[k]
    mid, half_gap = 0.5 * (times[k] + times[k + 1]), h * (np.sqrt(3.0) / 6.0)
    nodes = np.stack([mid - half_gap, mid + half_gap])
    centred = np.clip(k - 1, 0, m - 4)  # the window of rows k - 1 .. k + 2, moved in at the ends
    other = np.where(centred + 1 <= np.minimum(k, m - 4), centred + 1, centred - 1)  # the neighbouring window
    other = np.where(other < 0, 1, other)  # step 0: rows 1 .. 4 (extrapolated, a larger estimate)
    w1, w2 = _gauss_values(times, omega, centred, nodes)
    theta = 0.5 * h[:, None] * (w1 + w2) + (np.sqrt(3.0) / 12.0) * (h * h)[:, None] * np.cross(w1, w2)
    o1, o2 = _gauss_values(times, omega, other, nodes)
    estimate = np.linalg.norm(0.5 * h[:, None] * (o1 + o2 - w1 - w2), axis=1)
    return theta, estimate


def quaternions_of_steps(quat0: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Attitudes (K + 1, 4) from ``quat0`` (4,) turned by the body-axes rotation vectors ``theta`` (K, 3) in turn.

    ``q_{k+1} = q_k * exp(theta_k / 2)``; the running products by a prefix scan (log2 K batched
    products; rounding grows with log K, not K), normalised.
    """
    angle = np.linalg.norm(theta, axis=1, keepdims=True)
    scan = np.empty((len(theta) + 1, 4))
    scan[0] = quat0
    scan[1:, :3] = 0.5 * np.sinc(angle / (2.0 * np.pi)) * theta  # sin(a/2)/a theta
    scan[1:, 3:] = np.cos(0.5 * angle)
    shift = 1
    while shift < len(scan):
        scan[shift:] = quaternion_product(scan[:-shift], scan[shift:])  # reads the old rows before writing
        shift *= 2
    return scan / np.linalg.norm(scan, axis=1, keepdims=True)


def magnus_attitudes(
    times: np.ndarray, omega: np.ndarray, quat0: np.ndarray, first: int = 0
) -> tuple[np.ndarray, float] | None:
    """Attitudes at ``times[first:]`` from ``quat0`` at ``times[first]``, or ``None`` where it cannot vouch for them.

    Args:
        times: row times [s], increasing, shape (M,) (rows before ``first``: the previous block's).
        omega: the body's angular velocity [rad/s] in its own axes at them, shape (M, 3).
        quat0: the attitude ``(qx, qy, qz, qw)`` at ``times[first]``.
        first: the row the integration starts from.

    Returns:
        Unit quaternions (M - first, 4) and the sum of the steps' error estimates [rad]; ``None``
        with fewer than :data:`MAGNUS_MIN_POINTS` rows, a step turning more than
        :data:`MAGNUS_MAX_STEP` or estimates summing above :data:`MAGNUS_TOLERANCE`.
    """
    if len(times) < MAGNUS_MIN_POINTS or not np.all(np.diff(times) > 0):
        return None
    theta, estimate = magnus_steps(times, omega, first)
    total = float(np.sum(estimate))
    if not (total <= MAGNUS_TOLERANCE and np.all(np.linalg.norm(theta, axis=1) <= MAGNUS_MAX_STEP)):
        return None
    return quaternions_of_steps(np.asarray(quat0, dtype=float), theta), total


def attitude_rate(quat: np.ndarray, omega_local: np.ndarray) -> np.ndarray:
    """``d quat / dt`` (4,) of an attitude quaternion (normalised first) turning at ``omega_local`` [rad/s]."""
    return np.array(quaternion_rate((quat / np.linalg.norm(quat)).tolist(), omega_local.tolist()))
