"""Torque profiles from waypoint lists: waypoints -> IK -> smooth joint trajectory -> RNEA.

Input: a CSV with a header, columns ``x,y,z`` (tool positions [m] in the base frame) or
``q1,q2,q3`` ([rad]), and an optional ``t`` [s]. Without ``t`` the timing follows the tip
speed limit: segment durations proportional to the tool's travel, then scaled so that the
peak tip speed equals the limit exactly (a uniform time scaling scales every speed by the
same factor).

The motion starts and ends at rest, passes exactly through every waypoint (the output has a
row at each waypoint's time), has continuous velocity and acceleration
(:func:`~spacearm_pin.trajectory.through_waypoints`) and must stay within the joint ranges.
"""

from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import write_atomic
from .batch import BatchRnea
from .exceptions import SpacearmError
from .kinematics import ArmKinematics, UnreachableError
from .model import Robot
from .trajectory import JointTrajectory, sample_times, through_waypoints

#: Table 1: largest tip linear speed [m/s].
TIP_SPEED_LIMIT = 0.3
#: Table 1: peak power [W].
PEAK_POWER_LIMIT = 2000.0
#: Table 1: capture tolerance [m] (+-50 mm, read as a sphere of that radius).
CAPTURE_TOLERANCE = 0.050
#: Samples used to find the peak tip speed when timing a motion.
TIMING_SAMPLES = 20_000
#: Joint-range tolerance [rad] of the sampled motion.
RANGE_TOL = 1e-9

PROFILE_COLUMNS = [
    "t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "ddq1", "ddq2", "ddq3",
    "tau1", "tau2", "tau3", "x", "y", "z", "tip_speed", "power",
]  # fmt: skip


class WaypointError(SpacearmError):
    """A waypoint file that cannot be used.

    Attributes:
        path: the file.
        row: the 1-based line number of the offending row (``None`` for the whole file).
        reason: what is wrong.
    """

    def __init__(self, path: str | Path, reason: str, row: int | None = None):
        self.path = str(path)
        self.row = row
        self.reason = reason
        where = f" row {row}" if row is not None else ""
        super().__init__(f"{self.path}{where}: {reason}")


@dataclass(frozen=True)
class Waypoints:
    """Waypoints read from a CSV.

    Attributes:
        path: the file.
        kind: ``xyz`` (tool positions [m], base frame) or ``q`` (joint angles [rad]).
        values: the waypoints, shape (K, 3).
        times: their times [s], shape (K,), or ``None`` (timing by tip speed).
        rows: the 1-based line number of each waypoint in the file.
    """

    path: Path
    kind: str
    values: np.ndarray
    times: np.ndarray | None
    rows: list[int]


def read_waypoints(path: str | Path) -> Waypoints:
    """Read and validate a waypoint CSV.

    Raises:
        WaypointError: missing or empty file, unknown or missing columns, a cell that is not a
            finite number, fewer than two waypoints, duplicate or decreasing times.
    """
    path = Path(path)
    if not path.is_file():
        raise WaypointError(path, "file not found (expected a CSV of waypoints)")
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise WaypointError(path, f"cannot be read ({exc})") from None
    numbered = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise WaypointError(path, "is empty (expected a header t,x,y,z or t,q1,q2,q3 and rows)")
    header_row, header_line = numbered[0]
    header = [h.strip().lower() for h in next(csv.reader([header_line]))]
    known = {"t", "x", "y", "z", "q1", "q2", "q3"}
    for name in header:
        if name not in known:
            raise WaypointError(path, f"unknown column {name!r} (expected t and x,y,z or q1,q2,q3)", header_row)
    if len(set(header)) != len(header):
        raise WaypointError(path, "a column appears twice in the header", header_row)
    has_xyz, has_q = {"x", "y", "z"} <= set(header), {"q1", "q2", "q3"} <= set(header)
    if has_xyz == has_q:
        raise WaypointError(path, "expected columns x,y,z or q1,q2,q3 (exactly one of the two sets)", header_row)
    if (set(header) - {"t"}) not in ({"x", "y", "z"}, {"q1", "q2", "q3"}):
        raise WaypointError(path, "mixes x,y,z and q columns", header_row)
    kind = "xyz" if has_xyz else "q"
    cols = ["x", "y", "z"] if has_xyz else ["q1", "q2", "q3"]
    values, times, rows = [], [], []
    for row, line in numbered[1:]:
        cells = [c.strip() for c in next(csv.reader([line]))]
        if len(cells) != len(header):
            raise WaypointError(path, f"has {len(cells)} cells, the header {len(header)}", row)
        record = {}
        for name, cell in zip(header, cells, strict=True):
            try:
                value = float(cell)
            except ValueError:
                raise WaypointError(path, f"column {name}: {cell!r} is not a number", row) from None
            if not math.isfinite(value):
                raise WaypointError(path, f"column {name}: {cell!r} is not a finite number", row)
            record[name] = value
        values.append([record[c] for c in cols])
        times.append(record.get("t"))
        rows.append(row)
    if len(values) < 2:
        raise WaypointError(path, f"has {len(values)} waypoint(s), expected at least 2")
    t = None
    if "t" in header:
        t = np.array(times, dtype=float)
        for k in range(1, len(t)):
            if t[k] <= t[k - 1]:
                word = "repeats" if t[k] == t[k - 1] else "is before"
                raise WaypointError(path, f"time {t[k]:g} s {word} the previous row's {t[k - 1]:g} s", rows[k])
    return Waypoints(path, kind, np.array(values, dtype=float), t, rows)


@dataclass
class TorqueProfile:
    """A torque profile and its figures.

    Attributes:
        trajectory: the joint trajectory.
        tau: joint torques [N m] by Pinocchio's RNEA, shape (N, 3).
        p_tool: tool positions [m] in the base frame, shape (N, 3).
        tip_speed: tool speed [m/s], shape (N,).
        power: sum of absolute joint powers [W], shape (N,).
        knot_times: waypoint times [s], shape (K,).
        q_knots: waypoint joint angles [rad], shape (K, 3).
        summary: peak figures against table 1 and the URDF limits.
    """

    trajectory: JointTrajectory
    tau: np.ndarray
    p_tool: np.ndarray
    tip_speed: np.ndarray
    power: np.ndarray
    knot_times: np.ndarray
    q_knots: np.ndarray
    summary: dict[str, Any] = field(default_factory=dict)


def joint_waypoints(waypoints: Waypoints, kin: ArmKinematics) -> np.ndarray:
    """Joint angles [rad] of each waypoint, shape (K, 3): IK nearest the previous waypoint.

    Raises:
        WaypointError: a waypoint out of reach or out of the joint ranges, naming its row.
    """
    out = []
    previous = np.zeros(3)
    for k, value in enumerate(waypoints.values):
        if waypoints.kind == "q":
            q = value
            bad = np.flatnonzero((q < kin.lower - RANGE_TOL) | (q > kin.upper + RANGE_TOL))
            if bad.size:
                j = int(bad[0])
                raise WaypointError(
                    waypoints.path,
                    f"q{j + 1} = {q[j]:.6g} rad is outside joint {j + 1}'s range "
                    f"[{kin.lower[j]:.6g}, {kin.upper[j]:.6g}]",
                    waypoints.rows[k],
                )
        else:
            try:
                q = kin.inverse(value, previous)
            except UnreachableError as exc:
                raise WaypointError(waypoints.path, str(exc), waypoints.rows[k]) from None
        out.append(q)
        previous = q
    return np.array(out)


def _segment_lengths(q_knots: np.ndarray, kin: ArmKinematics) -> np.ndarray:
    """Tool travel [m] of each straight-in-joint-space segment, sampled finely."""
    s = np.linspace(0.0, 1.0, 50)
    lengths = []
    for a, b in itertools.pairwise(q_knots):
        pts = kin.tool_position(a + s[:, None] * (b - a))
        lengths.append(float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    return np.array(lengths)


def knot_times_for_speed(q_knots: np.ndarray, kin: ArmKinematics, speed: float, rows: list[int], path) -> np.ndarray:
    """Waypoint times [s] such that the peak tip speed of the motion is ``speed`` [m/s].

    Raises:
        WaypointError: two consecutive waypoints are the same configuration.
    """
    lengths = _segment_lengths(q_knots, kin)
    joint_steps = np.max(np.abs(np.diff(q_knots, axis=0)), axis=1)
    for k, step in enumerate(joint_steps):
        if step == 0.0:
            raise WaypointError(path, "repeats the previous waypoint (the motion would need no time)", rows[k + 1])
    lengths = np.maximum(lengths, 1e-6 * max(1.0, float(np.max(lengths))))
    t_knots = np.concatenate([[0.0], np.cumsum(lengths / speed)])
    t = np.linspace(0.0, t_knots[-1], TIMING_SAMPLES)
    traj = through_waypoints(t_knots, q_knots, t)
    peak = float(np.max(np.linalg.norm(kin.tool_velocity(traj.q, traj.qd), axis=1)))
    return t_knots * (peak / speed)


def profile_from_waypoints(
    waypoints: Waypoints, robot: Robot, *, rate: float = 100.0, speed: float = TIP_SPEED_LIMIT, jobs: int = 1
) -> TorqueProfile:
    """Torque profile through waypoints.

    Args:
        waypoints: from :func:`read_waypoints`.
        robot: the arm (Pinocchio model; its gravity is used, zero by default).
        rate: output rate [Hz]; rows also at every waypoint time.
        speed: tip speed limit [m/s] used when the waypoints have no times.
        jobs: threads for the batched RNEA.

    Raises:
        WaypointError: unreachable waypoint, or a motion leaving the joint ranges (naming the
            segment's rows).
    """
    kin = ArmKinematics.from_model(robot.model)
    q_knots = joint_waypoints(waypoints, kin)
    if waypoints.times is not None:
        t_knots = waypoints.times
    else:
        t_knots = knot_times_for_speed(q_knots, kin, speed, waypoints.rows, waypoints.path)
    t = sample_times(float(t_knots[-1] - t_knots[0]), rate, extra=t_knots, start=float(t_knots[0]))
    traj = through_waypoints(t_knots, q_knots, t)
    seg = np.clip(np.searchsorted(t_knots, t, side="right") - 1, 0, len(t_knots) - 2)
    over = np.maximum(kin.lower - traj.q, traj.q - kin.upper)
    if np.any(over > RANGE_TOL):
        i, j = np.unravel_index(np.argmax(over), over.shape)
        k = int(seg[i])
        raise WaypointError(
            waypoints.path,
            f"the motion between rows {waypoints.rows[k]} and {waypoints.rows[k + 1]} leaves joint {j + 1}'s "
            f"range [{kin.lower[j]:.6g}, {kin.upper[j]:.6g}] (reaches {traj.q[i, j]:.6g} rad at t = {t[i]:.4g} s)",
        )
    profile = profile_from_trajectory(robot, kin, traj, t_knots, q_knots, jobs=jobs)
    profile.summary = profile_summary(profile, robot, speed)
    return profile


def profile_from_trajectory(
    robot: Robot,
    kin: ArmKinematics,
    traj: JointTrajectory,
    t_knots: np.ndarray,
    q_knots: np.ndarray,
    *,
    jobs: int = 1,
) -> TorqueProfile:
    """Torques (Pinocchio's RNEA), tool positions, tip speeds and powers along a trajectory.

    Args:
        robot: the arm. kin: its kinematics. traj: the sampled joint trajectory.
        t_knots: waypoint times [s], shape (K,). q_knots: waypoint angles [rad], shape (K, 3).
        jobs: threads for the batched RNEA.

    Returns:
        The profile, without its summary.
    """
    tau = BatchRnea(robot.model, jobs=jobs)(traj.q, traj.qd, traj.qdd)
    p_tool = kin.tool_position(traj.q)
    tip_speed = np.linalg.norm(kin.tool_velocity(traj.q, traj.qd), axis=1)
    power = np.sum(np.abs(tau * traj.qd), axis=1)
    return TorqueProfile(traj, tau, p_tool, tip_speed, power, np.asarray(t_knots, float), np.asarray(q_knots))


def profile_summary(profile: TorqueProfile, robot: Robot, speed: float = TIP_SPEED_LIMIT) -> dict[str, Any]:
    """Peak figures of a profile against table 1 and the URDF's limits (JSON-ready)."""
    model = robot.model
    peak_tau = np.max(np.abs(profile.tau), axis=0)
    peak_qd = np.max(np.abs(profile.trajectory.qd), axis=0)
    effort = model.effortLimit.copy()
    velocity = model.velocityLimit.copy()
    return {
        "duration_s": profile.trajectory.duration,
        "samples": len(profile.trajectory.t),
        "waypoints": len(profile.knot_times),
        "waypoint_times_s": [float(x) for x in profile.knot_times],
        "peak_torque_Nm": [float(x) for x in peak_tau],
        "effort_limit_Nm": [float(x) for x in effort],
        "within_effort_limits": bool(np.all(peak_tau <= effort)),
        "peak_joint_speed_rad_s": [float(x) for x in peak_qd],
        "velocity_limit_rad_s": [float(x) for x in velocity],
        "within_velocity_limits": bool(np.all(peak_qd <= velocity)),
        "peak_power_W": float(np.max(profile.power)),
        "power_limit_W": PEAK_POWER_LIMIT,
        "within_power_limit": bool(np.max(profile.power) <= PEAK_POWER_LIMIT),
        "peak_tip_speed_m_s": float(np.max(profile.tip_speed)),
        "tip_speed_limit_m_s": TIP_SPEED_LIMIT,
        "timing_speed_m_s": float(speed),
        "within_tip_speed_limit": bool(np.max(profile.tip_speed) <= TIP_SPEED_LIMIT * (1 + 1e-6)),
    }


def format_summary(summary: dict[str, Any]) -> str:
    """Terminal text of :func:`profile_summary`."""

    def mark(ok: bool) -> str:
        return "ok" if ok else "EXCEEDED"

    torques = ", ".join(
        f"{t:.4g}/{lim:.4g}" for t, lim in zip(summary["peak_torque_Nm"], summary["effort_limit_Nm"], strict=True)
    )
    speeds = ", ".join(
        f"{v:.4g}/{lim:.4g}"
        for v, lim in zip(summary["peak_joint_speed_rad_s"], summary["velocity_limit_rad_s"], strict=True)
    )
    return "\n".join(
        [
            f"{summary['waypoints']} waypoints, {summary['duration_s']:.4g} s, {summary['samples']} rows",
            f"peak torque [N m] / effort limit:  {torques}  {mark(summary['within_effort_limits'])}",
            f"peak joint speed [rad/s] / limit:  {speeds}  {mark(summary['within_velocity_limits'])}",
            f"peak power {summary['peak_power_W']:.4g} W / {summary['power_limit_W']:g} W (table 1)  "
            f"{mark(summary['within_power_limit'])}",
            f"peak tip speed {summary['peak_tip_speed_m_s']:.4g} m/s / {summary['tip_speed_limit_m_s']:g} m/s "
            f"(table 1)  {mark(summary['within_tip_speed_limit'])}",
        ]
    )


def profile_table(profile: TorqueProfile) -> np.ndarray:
    """The profile as rows of :data:`PROFILE_COLUMNS`, shape (N, 18)."""
    traj = profile.trajectory
    return np.column_stack(
        [traj.t, traj.q, traj.qd, traj.qdd, profile.tau, profile.p_tool, profile.tip_speed, profile.power]
    )


def write_table_csv(path: str | Path, columns: list[str], table: np.ndarray) -> Path:
    """Write a numeric table as CSV with a header, atomically."""

    def write(tmp: Path) -> None:
        with open(tmp, "w") as handle:
            handle.write(",".join(columns) + "\n")
            np.savetxt(handle, table, fmt="%.12g", delimiter=",")

    return write_atomic(path, write)
