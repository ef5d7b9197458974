"""The satellite's attitude by Magnus steps with the body rate evaluated where the steps need it.

:func:`~.magnus.magnus_attitudes` interpolates the rate between the rows; across a
waypoint of a spline (its third derivative jumps) or a planner's knot that interpolation is
poor and its estimate sends the block to ``solve_ivp`` (in the reproduction every planner
motion of the satellite-mass sweep did: 40-200 ms each instead of 15). Here the steps are the
rows' intervals split at the motion's known breaks, and the rate is computed at each step's
Gauss nodes from the joint motion itself (``f(t) -> (q, qd)``, batched through the reduced
dynamics): fourth-order Magnus on a smooth piece, no interpolation. Each step is taken whole and
as two halves; the halves are kept, and their error is Richardson's estimate for a fourth-order
method, the rotation [rad] between the two results over 2^4 - 1. Where the estimates sum above
the tolerance, every interval is split into as many equal steps as the estimate asks for (at most
:data:`MAX_SPLIT`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: Most steps an interval between rows is split into (beyond, ``solve_ivp`` is as fast).
MAX_SPLIT = 8
#: ``sqrt(3) / 6``: the two Gauss-Legendre nodes of a step of length h are at its middle -+ this times h.
_GAUSS = np.sqrt(3.0) / 6.0


def _magnus_step(h: np.ndarray, w1: np.ndarray, w2: np.ndarray) -> np.ndarray:
    """Fourth-order Magnus rotation vectors (K, 3) of steps h (K,) from the rates at their two Gauss nodes (K, 3)."""
    return 0.5 * h[:, None] * (w1 + w2) + (np.sqrt(3.0) / 12.0) * (h * h)[:, None] * np.cross(w1, w2)


def _exp_quaternion(theta: np.ndarray) -> np.ndarray:
    """Unit quaternions (qx, qy, qz, qw), shape (K, 4), of rotation vectors theta (K, 3) [rad]."""
    angle = np.linalg.norm(theta, axis=1, keepdims=True)
    return np.concatenate([0.5 * np.sinc(angle / (2.0 * np.pi)) * theta, np.cos(0.5 * angle)], axis=1)


def node_magnus_attitudes(
    times: np.ndarray,
    rate: Callable[[np.ndarray], np.ndarray],
    quat0: np.ndarray,
    breaks: np.ndarray | None,
    tolerance: float,
    max_step: float,
) -> tuple[np.ndarray, float] | None:
    """Attitudes at ``times`` from ``quat0`` at ``times[0]``, or ``None`` where the estimate cannot vouch for them.

    Args:
        times: row times [s], increasing, shape (M,), M >= 2.
        rate: the body's angular velocity [rad/s] in its own axes at any times (K,), shape (K, 3).
        quat0: the attitude ``(qx, qy, qz, qw)`` at ``times[0]``, shape (4,).
        breaks: times [s] where the motion's derivatives may jump (a spline's waypoints), or None.
        tolerance: largest sum of the steps' error estimates [rad].
        max_step: largest rotation [rad] of one half step.

    Returns:
        Unit quaternions (M, 4) and the sum of the estimates [rad]; ``None`` above ``tolerance``
        (after splitting the intervals in at most :data:`MAX_SPLIT` steps) or ``max_step``.
    """
    times = np.asarray(times, dtype=float)
    fine = times
    if breaks is not None and len(breaks):
        inside = np.asarray(breaks, dtype=float)
        fine = np.union1d(times, inside[(inside > times[0]) & (inside < times[-1])])
    split = 1
    while True:
        grid = fine if split == 1 else (fine[:-1, None] + np.diff(fine)[:, None] * (np.arange(split) / split)).ravel()
        grid = grid if split == 1 else np.append(grid, fine[-1])
        steps, total = _half_steps(grid, rate)
        if total <= tolerance:
            break
        wanted = int(np.ceil(split * (total / tolerance) ** 0.25))  # the estimate falls as h^4
        if split > 1 or wanted > MAX_SPLIT:
            return None
        split = wanted
    if not np.all(np.linalg.norm(steps, axis=1) <= max_step):
        return None
    from .magnus import quaternions_of_steps

    quats = quaternions_of_steps(np.asarray(quat0, dtype=float), steps)
    return quats[2 * np.searchsorted(grid, times)], total


def _half_steps(grid: np.ndarray, rate: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, float]:
    """Rotation vectors (2K, 3) of the half steps of the intervals of ``grid`` (K + 1,), and the summed error [rad]."""
    from .magnus import quaternion_product

    h = np.diff(grid)
    start, half = grid[:-1], 0.5 * h
    centres = (start + half, start + 0.5 * half, start + 1.5 * half)  # the whole step, its two halves
    widths = (h, half, half)
    nodes = np.concatenate([c + s * _GAUSS * w for c, w in zip(centres, widths, strict=True) for s in (-1, 1)])
    w = rate(nodes).reshape(6, len(h), 3)
    whole = _magnus_step(h, w[0], w[1])
    first, second = _magnus_step(half, w[2], w[3]), _magnus_step(half, w[4], w[5])
    composed = quaternion_product(_exp_quaternion(first), _exp_quaternion(second))
    gap = quaternion_product(_exp_quaternion(whole) * [-1.0, -1.0, -1.0, 1.0], composed)  # whole^-1 * halves
    steps = np.empty((2 * len(h), 3))
    steps[0::2], steps[1::2] = first, second
    return steps, float(np.sum(2.0 * np.linalg.norm(gap[:, :3], axis=1))) / (2**4 - 1)
