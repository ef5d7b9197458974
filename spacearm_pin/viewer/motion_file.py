"""A motion to show, and reading it from a profile CSV of ``spacearm torques`` or ``spacearm simulate``.

A :class:`Motion` holds the joint angles against time (what the 3-D scene plays), the base pose
of a ``--base floating`` profile, and the other columns the page plots when the CSV has them
(:data:`CURVE_PREFIXES`, :data:`CURVE_SCALARS`): a Motion built in code without them still
plays, with only its angles plotted.
"""

from __future__ import annotations

import csv
import math
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import input_problem
from ..exceptions import SpacearmError
from ..finite import MAX_ROWS

#: Animation frame rate [frames/s] (meshcat's clips are keyed by frame).
ANIMATION_FPS = 30
#: Most animation frames (2 minutes at 30 frames/s; each costs about 1 ms and 2 kB of page).
#: A longer motion plays as a time-lapse: the frames are spread evenly over it.
MAX_ANIMATION_FRAMES = 3600
#: Largest |t| [s] of a motion to show (32 years: beyond, the animation's time steps are rounding).
MAX_MOTION_TIME = 1e9
#: Largest |q| [rad or m] of a motion to show (a continuous joint may have turned 1.6e8 times).
MAX_JOINT_VALUE = 1e9
#: How far from 1 a base quaternion's norm may be (the profiles write them normalised to rounding).
QUATERNION_NORM_TOL = 1e-6
#: Farthest base_link origin [m] from the inertial origin a motion may put (a satellite drifts by metres).
MAX_BASE_OFFSET = 1e6
#: The base-pose columns of a ``--base floating`` profile.
BASE_POSE_COLUMNS = ("base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw")
#: Per-joint columns kept for the plots when present (``dq1..dqN`` [rad/s or m/s], ``tau1..tauN``
#: [N m or N]): both ``torques`` and ``simulate`` write them.
CURVE_PREFIXES = ("dq", "tau")
#: Whole-motion columns kept for the plots when present: ``tip_speed`` [m/s], ``power`` [W]
#: (``torques``), ``kinetic``, ``work`` [J] (``simulate``).
CURVE_SCALARS = ("tip_speed", "power", "kinetic", "work")


class MotionFileError(SpacearmError):
    """A motion CSV that cannot be shown.

    Attributes:
        path: the file.
        reason: what is wrong.
    """

    def __init__(self, path: str | Path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


@dataclass(frozen=True)
class Motion:
    """A motion to show.

    Attributes:
        t: times [s], shape (N,), increasing.
        q: joint angles [rad], shape (N, n).
        waypoints: tool positions [m] to mark, shape (K, 3).
        planner_points: extra points [m] to mark (e.g. a planner's), shape (M, 3).
        target: the goal [m] around which the capture tolerance is drawn, or ``None``.
        base_pose: with the satellite free (a ``--base floating`` profile), base_link's pose in the
            inertial frame at each row, origin [m] and quaternion (qx, qy, qz, qw), shape (N, 7);
            ``None`` for a fixed base.
        columns: further curves by CSV column name, each of shape (N,) (``dq1``, ``tau1``,
            ``tip_speed``, ``power``, ...: see :data:`CURVE_PREFIXES`, :data:`CURVE_SCALARS`);
            empty for a motion without them.
        waypoint_times: times [s] of the waypoints, shape (K,), to mark on the plots; ``None``
            when unknown.
        contact: the motion's first contact (:meth:`~spacearm_pin.motion.contacts.Contact.to_dict`),
            shown from its time on, or ``None``.
    """

    t: np.ndarray
    q: np.ndarray
    waypoints: np.ndarray
    planner_points: np.ndarray
    target: np.ndarray | None
    base_pose: np.ndarray | None = None
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    waypoint_times: np.ndarray | None = None
    contact: dict | None = None

    def base_at(self, time: float | np.ndarray) -> np.ndarray:
        """Base pose (7,) or (F, 7) at a time [s] or times (F,): positions interpolated, quaternions normalised."""
        assert self.base_pose is not None
        pose = np.stack([np.interp(time, self.t, self.base_pose[:, j]) for j in range(7)], axis=-1)
        pose[..., 3:7] /= np.linalg.norm(pose[..., 3:7], axis=-1, keepdims=True)
        return pose

    def at(self, time: float | np.ndarray) -> np.ndarray:
        """Joint angles [rad] at a time [s], shape (n,), or at times of shape (F,), shape (F, n).

        Linear interpolation between rows.
        """
        return np.stack([np.interp(time, self.t, self.q[:, j]) for j in range(self.q.shape[1])], axis=-1)

    def frame_times(self) -> tuple[np.ndarray, float]:
        """Times [s] of the animation frames and the time-lapse factor (1: real time).

        Animation time ``a`` [s] (meshcat's clip time, frame index / :data:`ANIMATION_FPS`) shows
        the motion at ``t[0] + speedup * a``.

        Returns:
            ``(times, speedup)``: at :data:`ANIMATION_FPS` frames per second of the motion, or,
            for a motion longer than :data:`MAX_ANIMATION_FRAMES` frames, that many frames
            spread evenly over it, played ``speedup`` times faster than the motion.
        """
        duration = float(self.t[-1] - self.t[0])
        frames = int(np.floor(duration * ANIMATION_FPS)) + 1 if duration * ANIMATION_FPS < MAX_ANIMATION_FRAMES else 0
        if frames:
            return self.t[0] + np.arange(frames) / ANIMATION_FPS, 1.0
        times = np.linspace(self.t[0], self.t[-1], MAX_ANIMATION_FRAMES)
        return times, duration / ((MAX_ANIMATION_FRAMES - 1) / ANIMATION_FPS)


def _joint_column_count(header: list[str]) -> int:
    """How many consecutive joint columns ``q1, q2, ...`` a header has."""
    count = 0
    while f"q{count + 1}" in header:
        count += 1
    return count


def _header_names(path: Path, header: list[str]) -> list[str]:
    """The columns kept, in order: ``t``, ``q1..qN``, the base pose, then the curve columns present.

    Raises:
        MotionFileError: no ``t`` or ``q1``, a gap in ``q1..qN``, a kept column twice.
    """
    count = _joint_column_count(header)
    missing = [c for c in ("t", "q1") if c not in header]
    if missing:
        raise MotionFileError(path, f"missing column(s) {', '.join(missing)} (expected at least t,q1..qN)")
    names = ["t", *(f"q{k + 1}" for k in range(count))]
    if all(c in header for c in BASE_POSE_COLUMNS):
        names += list(BASE_POSE_COLUMNS)
    elif any(c in header for c in BASE_POSE_COLUMNS):  # some of the satellite's pose: not a fixed-base motion either
        missing = [c for c in BASE_POSE_COLUMNS if c not in header]
        raise MotionFileError(
            path, f"has some of the satellite's pose columns but not {', '.join(missing)} (expected all of "
            f"{','.join(BASE_POSE_COLUMNS)}, as torques and simulate --base floating write them, or none)",
        )  # fmt: skip
    stray = sorted(h for h in header if h[:1] == "q" and h[1:].isdigit() and h not in names)
    if stray:
        raise MotionFileError(path, f"column {stray[0]} without the columns before it (expected q1..qN)")
    for prefix in CURVE_PREFIXES:  # all N of them or none
        group = [f"{prefix}{k + 1}" for k in range(count)]
        if all(c in header for c in group):
            names += group
    names += [c for c in CURVE_SCALARS if c in header]
    twice = [c for c in names if header.count(c) > 1]
    if twice:
        raise MotionFileError(path, f"column {twice[0]} appears twice in the header")
    return names


def read_motion_csv(path: str | Path) -> Motion:
    """Read a profile CSV with ``t,q1..qN`` (UTF-8, a byte-order mark ignored).

    The file is streamed: only those columns, the base pose and the curve columns are kept
    (8 bytes a value), at most :data:`~spacearm_pin.finite.MAX_ROWS` rows. Whether N matches
    the robot is the caller's check (:func:`~spacearm_pin.viewer.scene.check_motion_joints`).

    Raises:
        MotionFileError: missing file, no ``t`` or ``q1`` column, a gap in ``q1..qN``, a bad
            cell, fewer than two rows, too many rows, times not increasing.
    """
    problem = input_problem(path)
    if problem is not None:
        shown = str(path) if str(path).strip() else "''"
        raise MotionFileError(shown, f"{problem} (expected a profile CSV with t,q1..qN)")
    path = Path(path)
    values = array("d")
    lines: list[int] = []
    names: list[str] = []
    cols: list[int] | None = None
    try:  # utf-8-sig: a byte-order mark is no part of the header
        with open(path, encoding="utf-8-sig", newline="") as handle:
            reader = csv.reader(handle)
            for row in reader:
                if not (row and any(c.strip() for c in row)):
                    continue
                if cols is None:
                    header = [h.strip().lower() for h in row]
                    names = _header_names(path, header)
                    cols = [header.index(c) for c in names]
                    continue
                number = reader.line_num
                try:
                    record = [float(row[c]) for c in cols]
                except (ValueError, IndexError):
                    raise MotionFileError(path, f"row {number}: expected numbers in {','.join(names)}") from None
                if not all(math.isfinite(x) for x in record):
                    raise MotionFileError(path, f"row {number}: a value is not finite")
                values.extend(record)
                lines.append(number)
                if len(lines) > MAX_ROWS:
                    raise MotionFileError(path, f"has more than MAX_ROWS = {MAX_ROWS} rows")
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise MotionFileError(path, f"cannot be read ({exc})") from None
    if cols is None:
        raise MotionFileError(path, "is empty (expected a header with t,q1..qN)")
    if len(lines) < 2:
        raise MotionFileError(path, "has fewer than two rows")
    table = np.frombuffer(values, dtype=float).reshape(len(lines), len(names))
    far = np.flatnonzero(np.abs(table[:, 0]) > MAX_MOTION_TIME)
    if far.size:
        raise MotionFileError(
            path, f"row {lines[far[0]]}: time {table[far[0], 0]:.6g} s (expected |t| <= MAX_MOTION_TIME = "
            f"{MAX_MOTION_TIME:g} s)",
        )  # fmt: skip
    bad = np.flatnonzero(np.diff(table[:, 0]) <= 0)
    if bad.size:
        raise MotionFileError(path, f"row {lines[bad[0] + 1]}: time does not increase")
    count = _joint_column_count(names)
    wild = np.argwhere(np.abs(table[:, 1 : 1 + count]) > MAX_JOINT_VALUE)
    if len(wild):
        row, joint = wild[0]
        raise MotionFileError(
            path, f"row {lines[row]}: q{joint + 1} = {table[row, 1 + joint]:.6g} (expected |q| <= MAX_JOINT_VALUE = "
            f"{MAX_JOINT_VALUE:g} rad or m)",
        )  # fmt: skip
    base = None
    if BASE_POSE_COLUMNS[0] in names:
        first = names.index(BASE_POSE_COLUMNS[0])
        base = table[:, first : first + len(BASE_POSE_COLUMNS)].copy()
        largest = np.max(np.abs(base[:, 3:7]), axis=1, keepdims=True)  # scaled: no overflow for 1e200
        norms = largest[:, 0] * np.linalg.norm(base[:, 3:7] / np.where(largest > 0, largest, 1.0), axis=1)
        off = np.flatnonzero(np.abs(norms - 1.0) > QUATERNION_NORM_TOL)
        if off.size:
            raise MotionFileError(
                path, f"row {lines[off[0]]}: the base quaternion base_qx..base_qw has norm {norms[off[0]]:.6g} "
                f"(expected a unit quaternion, within {QUATERNION_NORM_TOL:g})",
            )  # fmt: skip
        far = np.flatnonzero(np.max(np.abs(base[:, :3]), axis=1) > MAX_BASE_OFFSET)
        if far.size:
            raise MotionFileError(
                path, f"row {lines[far[0]]}: the base is {np.max(np.abs(base[far[0], :3])):.6g} m from the inertial "
                f"origin (expected at most MAX_BASE_OFFSET = {MAX_BASE_OFFSET:g} m)",
            )  # fmt: skip
        base[:, 3:7] /= norms[:, None]
    kept = {name: table[:, k].copy() for k, name in enumerate(names) if k > count and name not in BASE_POSE_COLUMNS}
    q = table[:, 1 : 1 + count].copy()
    return Motion(table[:, 0].copy(), q, np.zeros((0, 3)), np.zeros((0, 3)), None, base, kept)
