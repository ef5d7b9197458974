"""The curves the page plots beside the 3-D scene: what a motion has, against time, with its limits.

:func:`motion_curves` turns a :class:`~spacearm_pin.viewer.motion_file.Motion` into plain data
(lists and numbers, ready for JSON) that the page's script (``assets/page.js``) draws:

- joint angles [rad, or m for a prismatic joint] with the URDF's position limits,
- joint velocities [rad/s or m/s] with the velocity limits, torques [N m or N] with the effort
  limits (``dq1..``, ``tau1..`` columns: ``torques`` and ``simulate`` profiles),
- tip speed [m/s] and power [W] (``torques``; for the paper's arm with table 1's limits),
  kinetic energy and work [J] (``simulate``),
- the satellite's rotation [deg] from its start attitude (``--base floating`` profiles).

A zero, negative, missing or infinite limit is no limit (:func:`~spacearm_pin.model.limits.urdf_limit`).
A limit further than :data:`LIMIT_VIEW_FACTOR` times the panel's peak from zero is left out (it
would flatten the curves), as ``spacearm torques --plot`` does, and the panel says so. Long
motions are thinned to :data:`MAX_CURVE_POINTS` per panel by keeping each bucket's smallest
and largest value, so that no peak is lost.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from ..model.robot import Robot
from .motion_file import Motion

#: A limit line further than this many times the panel's peak from zero is left out (the value
#: of ``spacearm_pin.plots.LIMIT_VIEW_FACTOR``, which the viewer's layer may not import).
LIMIT_VIEW_FACTOR = 5.0
#: Most points per panel sent to the page (a longer motion keeps each bucket's extremes).
MAX_CURVE_POINTS = 2000
#: Significant digits of the values sent to the page (the plots are a few hundred pixels tall).
CURVE_DIGITS = 6


def _thin(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Row indices that keep every bucket's extremes of each series, at most about :data:`MAX_CURVE_POINTS`.

    Args:
        t: times [s], shape (N,).
        values: the panel's series, shape (N, m).
    """
    n = len(t)
    if n <= MAX_CURVE_POINTS:
        return np.arange(n)
    buckets = max(1, MAX_CURVE_POINTS // (2 * max(1, values.shape[1])))
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = [0, n - 1]
    for lo, hi in itertools.pairwise(edges):
        if hi > lo:
            chunk = values[lo:hi]
            keep += list(lo + np.argmin(chunk, axis=0)) + list(lo + np.argmax(chunk, axis=0))
    return np.unique(np.array(keep))


def _rounded(values: np.ndarray) -> list:
    """Values as a flat list, rounded to :data:`CURVE_DIGITS` significant digits."""
    return [float(f"{x:.{CURVE_DIGITS}g}") for x in np.asarray(values, dtype=float).ravel()]


def _rounded_times(t: np.ndarray) -> list:
    """Times [s] rounded to :data:`CURVE_DIGITS` significant digits of the motion's duration, not of their size.

    A motion from t = 1e6 s to 1e6 + 10 s keeps its 10 s apart (rounded to 6 digits of 1e6 it
    would collapse onto two instants).
    """
    t = np.asarray(t, dtype=float).ravel()
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    largest = float(np.max(np.abs(t))) if len(t) else 0.0
    extra = int(np.ceil(np.log10(largest / span))) if span > 0 and largest > span else 0
    return [float(f"{x:.{min(17, CURVE_DIGITS + extra)}g}") for x in t]


def _panel(
    motion: Motion, title: str, unit: str, series: list[tuple[str, np.ndarray]], limits: list[tuple[int, float]]
) -> dict[str, Any]:
    """One plot: series (label, values (N,)) against the motion's time, with limit lines (series index, value)."""
    values = np.column_stack([v for _, v in series])
    peak = float(np.max(np.abs(values))) if values.size else 0.0
    shown: list[tuple[int, float]] = []
    hidden: list[tuple[int, float]] = []
    for index, value in limits:
        if not np.isfinite(value):
            continue
        (hidden if abs(value) > LIMIT_VIEW_FACTOR * peak else shown).append((index, value))
    rows = _thin(motion.t, values)
    note = ""
    if hidden:
        names = sorted({series[i][0] for i, _ in hidden})
        note = f"limits beyond {LIMIT_VIEW_FACTOR:g}x the peak not drawn ({', '.join(names)})"
    return {
        "title": title,
        "unit": unit,
        "t": _rounded_times(motion.t[rows]),
        "series": [{"label": label, "values": _rounded(v[rows])} for label, v in series],
        "limits": [{"series": i, "value": float(v)} for i, v in shown],
        "note": note,
    }


def _joint_units(robot: Robot) -> tuple[str, str, str]:
    """Units of the angle, velocity and torque panels: ``rad``/``m`` when all joints agree."""
    from ..motion.frame_kinematics import joint_units

    units = set(joint_units(robot.model))
    if units == {"m"}:
        return "m", "m/s", "N"
    if units == {"rad"}:
        return "rad", "rad/s", "N m"
    return "rad or m", "rad/s or m/s", "N m or N"


def base_rotation_deg(base_pose: np.ndarray) -> np.ndarray:
    """The satellite's rotation angle [deg] from its attitude at the first row.

    Args:
        base_pose: base_link poses, origin [m] and quaternion (qx, qy, qz, qw) in the inertial frame,
            shape (N, 7).

    Returns:
        Angle of the rotation q0^-1 q(t), in [0, 180] degrees, shape (N,).
    """
    quat = base_pose[:, 3:7] / np.linalg.norm(base_pose[:, 3:7], axis=1, keepdims=True)
    dot = np.abs(quat @ quat[0])  # cos(angle / 2) of the relative rotation (either sign of q)
    return np.degrees(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


def motion_curves(motion: Motion, robot: Robot) -> dict[str, Any]:
    """The page's plot data for a motion of a robot.

    Args:
        motion: the motion (angles; velocities, torques and the rest from ``motion.columns``).
        robot: the robot of the motion (joint names, units, URDF limits; table 1 for the paper's arm).

    Returns:
        ``{"time": {"t0", "t1", "speedup", "fps"}, "marks": [waypoint times [s]],
        "panels": [{"title", "unit", "t", "series": [{"label", "values"}], "limits":
        [{"series", "value"}], "note"}]}``; the animation at clip time ``a`` [s] shows the
        motion at ``t0 + speedup * a``.
    """
    from ..model.arm import is_paper_arm
    from ..model.limits import PEAK_POWER_LIMIT, TIP_SPEED_LIMIT, urdf_limit
    from ..motion.frame_kinematics import angle_limits
    from .motion_file import ANIMATION_FPS

    model = robot.model
    names = [f"q{k + 1} {name}" for k, name in enumerate(robot.joint_names)][: motion.q.shape[1]]
    n = len(names)
    position, rate, torque = _joint_units(robot)
    lower, upper = angle_limits(model)
    velocity, effort = urdf_limit(model.velocityLimit), urdf_limit(model.effortLimit)
    columns = motion.columns
    panels = [
        _panel(
            motion, "joint angles", position, [(names[j], motion.q[:, j]) for j in range(n)],
            [(j, b) for j in range(n) for b in (lower[j], upper[j])],
        )
    ]  # fmt: skip
    for prefix, title, unit, bound in (("dq", "joint velocities", rate, velocity), ("tau", "torques", torque, effort)):
        if all(f"{prefix}{j + 1}" in columns for j in range(n)):
            series = [(names[j], columns[f"{prefix}{j + 1}"]) for j in range(n)]
            panels.append(_panel(motion, title, unit, series, [(j, s * bound[j]) for j in range(n) for s in (-1, 1)]))
    arm = is_paper_arm(robot)
    if "tip_speed" in columns:
        limits = [(0, TIP_SPEED_LIMIT)] if arm else []
        panels.append(_panel(motion, "tip speed", "m/s", [("tip speed", columns["tip_speed"])], limits))
    if "power" in columns:
        limits = [(0, PEAK_POWER_LIMIT)] if arm else []
        panels.append(_panel(motion, "power (sum of |joint powers|)", "W", [("power", columns["power"])], limits))
    pairs = (("kinetic", "kinetic energy"), ("work", "work of the torques"))
    energy = [(label, columns[name]) for name, label in pairs if name in columns]
    if energy:
        panels.append(_panel(motion, "energy", "J", energy, []))
    if motion.base_pose is not None:
        angle = base_rotation_deg(motion.base_pose)
        panels.append(_panel(motion, "satellite rotation from its start attitude", "deg", [("rotation", angle)], []))
    _, speedup = motion.frame_times()
    marks = [] if motion.waypoint_times is None else _rounded(motion.waypoint_times)
    return {
        "time": {"t0": float(motion.t[0]), "t1": float(motion.t[-1]), "speedup": float(speedup), "fps": ANIMATION_FPS},
        "marks": marks,
        "panels": panels,
    }


#: Largest distance [m, or rad per joint] of a profile row from a waypoint for the row to mark its time.
WAYPOINT_MATCH_TOL = 1e-6
#: Most rows whose tool position is computed to find the waypoints' times (about 1 s of forward kinematics).
MAX_MATCH_ROWS = 200_000


def match_waypoint_times(motion: Motion, points: np.ndarray, tool_position=None) -> np.ndarray | None:
    """The times [s] of the rows where a motion passes its waypoints, in order.

    A profile of ``spacearm torques`` has a row at every waypoint's time; its waypoints are found
    in order, each at the first row after the previous one within :data:`WAYPOINT_MATCH_TOL`.

    Args:
        motion: the motion.
        points: the waypoints, joint positions [rad or m] of shape (K, n), or tool positions [m]
            in the base frame of shape (K, 3) with ``tool_position``.
        tool_position: forward kinematics ``q (N, n) -> positions (N, 3)`` [m, base frame], for
            Cartesian waypoints; ``None`` for joint waypoints.

    Returns:
        Times of shape (K,), or ``None`` when a waypoint is not on the motion (a motion not made
        from these waypoints, or tracked in another frame) or it has more than :data:`MAX_MATCH_ROWS` rows.
    """
    if len(motion.t) > MAX_MATCH_ROWS or len(points) == 0:
        return None
    rows = motion.q if tool_position is None else tool_position(motion.q)
    if rows.shape[1] != points.shape[1]:
        return None
    times, start = [], 0
    for point in points:
        distance = np.max(np.abs(rows[start:] - point), axis=1)
        near = np.flatnonzero(distance <= WAYPOINT_MATCH_TOL)
        if near.size == 0:
            return None
        start += int(near[0])
        times.append(float(motion.t[start]))
    return np.array(times)
