"""Joint-space trajectories with analytic derivatives (paper sec. 2.2 and waypoint lists).

* Point to point: cubic (zero boundary velocity), quintic (zero boundary velocity and
  acceleration) and trapezoidal (velocity- and acceleration-limited, all joints synchronised).
* Through waypoints: piecewise quintic Hermite, at rest (zero velocity and acceleration) at
  both ends, passing exactly through every waypoint, with continuous velocity and
  acceleration (C2). Two choices of the velocities and accelerations at the waypoints:

  - ``spline`` (default): those of the clamped cubic spline through the waypoints, so the
    velocity where the path goes on through a waypoint follows from both neighbours; between
    interior waypoints the motion *is* that spline, and the end segments are quintics that
    also start and end with zero acceleration;
  - ``shape-preserving``: velocities the weighted harmonic means of the neighbouring secant
    slopes, zero where a joint reverses, and zero accelerations at the waypoints: the joint
    stays close to the span of its waypoints (in 20 000 random trials it overshot by 0.008 rad
    at most; the profiles check the ranges anyway). Used per joint where the spline would
    leave the joint's range (see :mod:`~spacearm_pin.motion.profiles`).

All times [s], angles [rad], velocities [rad/s], accelerations [rad/s^2].
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..exceptions import SpacearmError

#: Two sample times closer than this [s] are the same time.
TIME_TOL = 1e-9
#: Sorted samples over fewer segments than this are evaluated segment by segment.
SEGMENT_LOOP_MAX = 64


@dataclass(frozen=True)
class JointTrajectory:
    """A sampled joint trajectory.

    Attributes:
        t: times [s], shape (N,), increasing.
        q: joint angles [rad], shape (N, nv).
        qd: joint velocities [rad/s], shape (N, nv).
        qdd: joint accelerations [rad/s^2], shape (N, nv).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return float(self.t[-1] - self.t[0])


def segment_index(t_knots: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Index k of the segment ``[t_knots[k], t_knots[k + 1]]`` holding each time ``t`` [s] (clipped)."""
    return np.clip(np.searchsorted(t_knots, t, side="right") - 1, 0, len(t_knots) - 2)


def _normalised(kind: str, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blend ``b(s)`` from 0 to 1 on s in [0, 1] and its first two derivatives in s."""
    s = np.clip(s, 0.0, 1.0)
    if kind == "cubic":
        return 3 * s**2 - 2 * s**3, 6 * s - 6 * s**2, 6 - 12 * s
    if kind == "quintic":
        return 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4, 60 * s - 180 * s**2 + 120 * s**3
    raise SpacearmError(f"unknown profile {kind!r}; expected cubic or quintic")


def sample_times(duration: float, rate: float, extra: np.ndarray | None = None, start: float = 0.0) -> np.ndarray:
    """Sample times start, start + 1/rate, ..., start + duration (the end included), plus ``extra``.

    Args:
        duration: duration [s] (> 0).
        rate: sampling rate [Hz] (> 0).
        extra: times [s] that must be rows too (e.g. waypoint times), shape (K,).
        start: first time [s].

    Returns:
        Sorted unique times [s].
    """
    count = int(np.floor(duration * rate + 1e-9))
    t = start + np.arange(count + 1) / rate
    parts: list[np.ndarray] = [t[t < start + duration - TIME_TOL], np.array([start + duration])]
    if extra is not None:
        parts.append(np.asarray(extra, dtype=float))
    t = np.sort(np.concatenate(parts))  # not np.unique: it imports numpy.ma (8 ms of every command's start)
    keep = np.concatenate([[True], np.diff(t) > TIME_TOL])
    return t[keep]


def point_to_point(
    q_start: np.ndarray, q_goal: np.ndarray, duration: float, t: np.ndarray, kind: str = "quintic"
) -> JointTrajectory:
    """Cubic or quintic interpolation from rest to rest.

    Args:
        q_start: initial angles [rad], shape (nv,).
        q_goal: final angles [rad], shape (nv,).
        duration: duration [s] (> 0).
        t: sample times [s] in [0, duration], shape (N,).
        kind: ``cubic`` (zero boundary velocity) or ``quintic`` (and zero boundary acceleration).

    Returns:
        The trajectory, analytic derivatives.
    """
    q0, q1 = np.asarray(q_start, float), np.asarray(q_goal, float)
    b, db, ddb = _normalised(kind, np.asarray(t, float) / duration)
    delta = q1 - q0
    return JointTrajectory(
        t=np.asarray(t, float),
        q=q0 + b[:, None] * delta,
        qd=(db / duration)[:, None] * delta,
        qdd=(ddb / duration**2)[:, None] * delta,
    )


def trapezoidal(
    q_start: np.ndarray, q_goal: np.ndarray, v_max: np.ndarray, a_max: np.ndarray, rate: float
) -> JointTrajectory:
    """Velocity- and acceleration-limited trapezoidal profile, every joint arriving together.

    Each joint follows the same normalised profile (same blend time), so the motion is a
    straight line in joint space; the duration is the shortest that keeps every joint within
    its limits.

    Args:
        q_start: initial angles [rad], shape (nv,).
        q_goal: final angles [rad], shape (nv,).
        v_max: velocity limits [rad/s], shape (nv,) or scalar (> 0).
        a_max: acceleration limits [rad/s^2], shape (nv,) or scalar (> 0).
        rate: sampling rate [Hz].

    Returns:
        The trajectory (acceleration piecewise constant, so only velocity is continuous).
    """
    q0, q1 = np.asarray(q_start, float), np.asarray(q_goal, float)
    delta = q1 - q0
    dist = np.abs(delta)
    v_max = np.broadcast_to(np.asarray(v_max, float), dist.shape)
    a_max = np.broadcast_to(np.asarray(a_max, float), dist.shape)
    if not np.any(dist > 0):
        t = np.array([0.0])
        zero = np.zeros((1, len(q0)))
        return JointTrajectory(t, q0[None].copy(), zero, zero)
    # The normalised profile s(t) in [0, 1] has peak rate V and acceleration A: joint i then
    # moves at V d_i and A d_i. Largest feasible V, A:
    vel = float(np.min(v_max[dist > 0] / dist[dist > 0]))
    acc = float(np.min(a_max[dist > 0] / dist[dist > 0]))
    if vel * vel / acc >= 1.0:  # triangular: never reaches vel
        blend = np.sqrt(1.0 / acc)
        vel = acc * blend
        duration = 2 * blend
    else:
        blend = vel / acc
        duration = 1.0 / vel + blend
    t = sample_times(duration, rate)
    s = np.where(
        t < blend,
        0.5 * acc * t**2,
        np.where(
            t <= duration - blend, 0.5 * acc * blend**2 + vel * (t - blend), 1.0 - 0.5 * acc * (duration - t) ** 2
        ),
    )
    ds = np.where(t < blend, acc * t, np.where(t <= duration - blend, vel, acc * (duration - t)))
    dds = np.where(t < blend, acc, np.where(t <= duration - blend, 0.0, -acc))
    return JointTrajectory(t, q0 + s[:, None] * delta, ds[:, None] * delta, dds[:, None] * delta)


def spline_knot_derivatives(t_knots: np.ndarray, q_knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations at the waypoints of the clamped cubic spline through them.

    The spline has zero velocity at both ends; its tridiagonal system is solved by the Thomas
    algorithm (one pass over the waypoints, every joint at once). The accelerations returned
    at the first and last waypoints are zero (the motion starts and ends at rest).

    Args:
        t_knots: waypoint times [s], shape (K,), strictly increasing.
        q_knots: waypoint positions [rad or m], shape (K, nv).

    Returns:
        ``(qd, qdd)`` at the knots, each (K, nv).
    """
    t_knots, q_knots = np.asarray(t_knots, float), np.asarray(q_knots, float)
    h = np.diff(t_knots)[:, None]
    slope = np.diff(q_knots, axis=0) / h
    qd = np.zeros_like(q_knots)
    count = len(t_knots) - 2  # interior knots: h[i] v[i-1] + 2 (h[i-1] + h[i]) v[i] + h[i-1] v[i+1] = rhs[i]
    if count > 0:
        sub, diag, sup = h[1:], 2 * (h[:-1] + h[1:]), h[:-1]
        rhs = 3 * (h[1:] * slope[:-1] + h[:-1] * slope[1:])
        c, d = np.empty((count, 1)), np.empty_like(rhs)
        c[0], d[0] = sup[0] / diag[0], rhs[0] / diag[0]
        for i in range(1, count):
            denom = diag[i] - sub[i] * c[i - 1]
            c[i] = sup[i] / denom
            d[i] = (rhs[i] - sub[i] * d[i - 1]) / denom
        for i in range(count - 2, -1, -1):
            d[i] -= c[i] * d[i + 1]
        qd[1:-1] = d
    qdd = np.zeros_like(q_knots)
    qdd[1:-1] = (6 * slope[1:] - 4 * qd[1:-1] - 2 * qd[2:]) / h[1:]
    return qd, qdd


def knot_derivatives(t_knots: np.ndarray, q_knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shape-preserving velocities and accelerations at waypoints for :func:`through_waypoints`.

    Args:
        t_knots: waypoint times [s], shape (K,), strictly increasing.
        q_knots: waypoint angles [rad], shape (K, nv).

    Returns:
        ``(qd, qdd)`` at the knots, each (K, nv): ``qd`` zero at the ends and where a joint turns,
        ``qdd`` zero everywhere (a bounded acceleration at the knots keeps the overshoot small).
    """
    h = np.diff(t_knots)[:, None]
    slope = np.diff(q_knots, axis=0) / h
    qd = np.zeros_like(q_knots)
    qdd = np.zeros_like(q_knots)
    if len(t_knots) > 2:
        s0, s1 = slope[:-1], slope[1:]
        h0, h1 = h[:-1], h[1:]
        same = s0 * s1 > 0
        w0, w1 = 2 * h1 + h0, h1 + 2 * h0
        with np.errstate(divide="ignore", invalid="ignore"):
            harmonic = (w0 + w1) / (w0 / s0 + w1 / s1)
        qd[1:-1] = np.where(same, harmonic, 0.0)
    return qd, qdd


def _hermite_coefficients(h: np.ndarray, p0, v0, a0, p1, v1, a1) -> np.ndarray:
    """Coefficients ``c0..c5`` of quintic Hermite segments in normalised time, shape (6, S, nv)."""
    v0h, v1h, a0h, a1h = v0 * h, v1 * h, a0 * h * h, a1 * h * h
    rise = p1 - p0
    return np.stack(
        [
            p0,
            v0h,
            0.5 * a0h,
            10 * rise - 6 * v0h - 4 * v1h - 1.5 * a0h + 0.5 * a1h,
            -15 * rise + 8 * v0h + 7 * v1h + 1.5 * a0h - a1h,
            6 * rise - 3 * v0h - 3 * v1h - 0.5 * a0h + 0.5 * a1h,
        ]
    )


def _evaluate_segments(
    coef: np.ndarray, h: np.ndarray, seg: np.ndarray, tau: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration at normalised times ``tau`` of segments ``seg`` (real time).

    Sorted samples over a few segments are evaluated segment by segment (each segment's
    coefficients broadcast over its rows); otherwise the coefficients are gathered per sample.
    """
    bounds = np.flatnonzero(np.diff(seg)) + 1
    if len(bounds) < SEGMENT_LOOP_MAX and np.all(np.diff(seg) >= 0):
        pos, vel, acc = (np.empty((len(seg), coef.shape[2])) for _ in range(3))
        for lo, hi in zip(np.concatenate([[0], bounds]), np.concatenate([bounds, [len(seg)]]), strict=True):
            k = seg[lo]
            pos[lo:hi], vel[lo:hi], acc[lo:hi] = _horner(coef[:, k], 1.0 / h[k], tau[lo:hi, None])
        return pos, vel, acc
    return _horner(coef[:, seg], (1.0 / h[seg])[:, None], tau[:, None])


def _horner(c: np.ndarray, inv_h, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic with coefficients ``c`` (6, ..., nv) at ``s`` and its first two derivatives in real time."""
    pos = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
    vel = (c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))) * inv_h
    acc = (2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))) * (inv_h * inv_h)
    return pos, vel, acc


def waypoint_derivatives(
    t_knots: np.ndarray, q_knots: np.ndarray, shape_preserving: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Knot velocities and accelerations: the spline's, or the shape-preserving ones per joint.

    Args:
        t_knots: waypoint times [s], shape (K,).
        q_knots: waypoint positions [rad or m], shape (K, nv).
        shape_preserving: per joint, True to use :func:`knot_derivatives` instead of
            :func:`spline_knot_derivatives`, shape (nv,); default all False.

    Returns:
        ``(qd, qdd)`` at the knots, each (K, nv).
    """
    qd, qdd = spline_knot_derivatives(t_knots, q_knots)
    if shape_preserving is not None and np.any(shape_preserving):
        keep_qd, keep_qdd = knot_derivatives(t_knots, q_knots)
        qd[:, shape_preserving], qdd[:, shape_preserving] = keep_qd[:, shape_preserving], keep_qdd[:, shape_preserving]
    return qd, qdd


def through_waypoints(
    t_knots: np.ndarray,
    q_knots: np.ndarray,
    t: np.ndarray,
    knots: tuple[np.ndarray, np.ndarray] | None = None,
) -> JointTrajectory:
    """Piecewise quintic Hermite through waypoints, at rest at both ends.

    Args:
        t_knots: waypoint times [s], shape (K,), strictly increasing, K >= 2.
        q_knots: waypoint positions [rad or m], shape (K, nv).
        t: sample times [s] within ``[t_knots[0], t_knots[-1]]``, shape (N,).
        knots: the velocities and accelerations at the waypoints, each (K, nv) (default: the
            spline's, :func:`waypoint_derivatives`).

    Returns:
        The trajectory, continuous in position, velocity and acceleration, equal to
        ``q_knots[k]`` at ``t_knots[k]``.
    """
    t_knots = np.asarray(t_knots, float)
    q_knots = np.asarray(q_knots, float)
    t = np.asarray(t, float)
    qd_k, qdd_k = waypoint_derivatives(t_knots, q_knots) if knots is None else knots
    seg = segment_index(t_knots, t)
    h = np.diff(t_knots)
    coef = _hermite_coefficients(h[:, None], q_knots[:-1], qd_k[:-1], qdd_k[:-1], q_knots[1:], qd_k[1:], qdd_k[1:])
    tau = np.clip((t - t_knots[seg]) / h[seg], 0.0, 1.0)
    pos, vel, acc = _evaluate_segments(coef, h, seg, tau)
    return JointTrajectory(t=t, q=pos, qd=vel, qdd=acc)


def waypoint_evaluator(
    t_knots: np.ndarray, q_knots: np.ndarray, knots: tuple[np.ndarray, np.ndarray] | None = None
) -> Callable[[np.ndarray], JointTrajectory]:
    """:func:`through_waypoints` with its segments' coefficients computed once, for many calls.

    Args:
        t_knots: waypoint times [s], shape (K,), strictly increasing, K >= 2.
        q_knots: waypoint positions [rad or m], shape (K, nv).
        knots: the velocities and accelerations at the waypoints, each (K, nv) (default: the
            spline's, :func:`waypoint_derivatives`).

    Returns:
        ``f(t (N,)) -> JointTrajectory``, the same numbers as ``through_waypoints(t_knots, q_knots, t, knots)``
        (an attitude integration asks for one time at a time, thousands of times).
    """
    t_knots = np.asarray(t_knots, float)
    q_knots = np.asarray(q_knots, float)
    qd_k, qdd_k = waypoint_derivatives(t_knots, q_knots) if knots is None else knots
    h = np.diff(t_knots)
    coef = _hermite_coefficients(h[:, None], q_knots[:-1], qd_k[:-1], qdd_k[:-1], q_knots[1:], qd_k[1:], qdd_k[1:])

    knot_list, last = t_knots.tolist(), len(t_knots) - 2
    # one time: the same operations on the segment's (6, nv) coefficients, without the batch's bookkeeping
    scaled = [coef[0], coef[1], 2 * coef[2], 3 * coef[3], 4 * coef[4], coef[5], 6 * coef[3], 12 * coef[4]]

    def evaluate(t: np.ndarray) -> JointTrajectory:
        t = np.asarray(t, float)
        if t.shape == (1,) and knot_list[0] <= t[0] <= knot_list[-1]:
            k = min(max(bisect.bisect_right(knot_list, float(t[0])) - 1, 0), last)
            s, inv_h = min(max((float(t[0]) - knot_list[k]) / h[k], 0.0), 1.0), 1.0 / h[k]
            c0, c1, c2x2, c3x3, c4x4, c5, c3x6, c4x12 = (c[k] for c in scaled)
            c2, c3, c4 = coef[2, k], coef[3, k], coef[4, k]
            pos = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
            vel = (c1 + s * (c2x2 + s * (c3x3 + s * (c4x4 + s * 5 * c5)))) * inv_h
            acc = (c2x2 + s * (c3x6 + s * (c4x12 + s * 20 * c5))) * (inv_h * inv_h)
            return JointTrajectory(t=t, q=pos[None], qd=vel[None], qdd=acc[None])
        seg = segment_index(t_knots, t)
        tau = np.clip((t - t_knots[seg]) / h[seg], 0.0, 1.0)
        pos, vel, acc = _evaluate_segments(coef, h, seg, tau)
        return JointTrajectory(t=t, q=pos, qd=vel, qdd=acc)

    return evaluate
