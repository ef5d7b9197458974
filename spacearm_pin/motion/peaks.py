"""The peaks of a torque profile against its limits, taken block by block, and its summary.

Limits: the URDF's effort and velocity limits per joint (a zero or missing one is no limit,
:func:`~spacearm_pin.model.limits.urdf_limit`) and, for the paper's arm, table 1's tip speed
and peak power. A robot without a limit for a quantity still gets its peak, with ``None`` as
the limit and as the verdict.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..model.limits import CAPTURE_TOLERANCE, PEAK_POWER_LIMIT, TIP_SPEED_LIMIT, TIP_SPEED_RTOL, LimitCheck, urdf_limit

#: The summary's verdicts, one per limit (``None``: no such limit); ``within_all_limits`` is
#: true when none of them is false.
#: A motion timed by speed whose peak tip speed is below this share of it was held by the joints.
SLOWER_THAN_TIMED = 0.999

LIMIT_KEYS = ("within_effort_limits", "within_velocity_limits", "within_power_limit", "within_tip_speed_limit")


class PeakTracker:
    """Running peaks of a profile's torques, joint speeds, power and tip speed.

    Args:
        model: the robot's Pinocchio model (its URDF limits).
        speed: the tip speed [m/s] the motion was timed for.
        table1: hold the tip speed and power to table 1 (the paper's arm).
        overflow_hint: what to say when a value overflows.
        timed_by_speed: the motion was timed by ``speed`` (no waypoint times): the summary notes
            when the joints' limits held it slower.
    """

    def __init__(
        self, model: pin.Model, *, speed: float, table1: bool, overflow_hint: str = "", timed_by_speed: bool = False
    ):
        nv = model.nv
        self.effort_limit = urdf_limit(model.effortLimit)
        self.velocity_limit = urdf_limit(model.velocityLimit)
        self.speed = float(speed)
        self.timed_by_speed = timed_by_speed
        self.table1 = table1
        self.overflow_hint = overflow_hint
        self.tau, self.qd = np.zeros(nv), np.zeros(nv)
        self.power = self.tip_speed = 0.0
        self.rows = 0
        self.info: dict[str, Any] = {}
        self.waypoint_miss: float | None = None
        self.floating = False
        self.timing_frame = "base"
        self.tip_speed_base = 0.0
        #: Why the motion is slower than ``--speed``, when a planner timed it (``None``: the joints' limits).
        self.slower_reason: str | None = None

    def set_frames(self, *, floating: bool, timing: str = "base") -> None:
        """Say which frames the speeds are in.

        Args:
            floating: the satellite is free: the profile's ``tip_speed`` (and the table 1 check)
                is the frame's speed in the inertial frame, besides its speed relative to the base.
            timing: the frame whose speed ``--speed`` times: ``base`` (the plan in the base
                frame) or ``inertial`` (``--track inertial``).
        """
        self.floating = floating
        self.timing_frame = timing

    def describe(
        self,
        *,
        frame: str,
        path: str,
        waypoints: int,
        waypoint_times: np.ndarray,
        duration: float,
        shape_preserving: np.ndarray,
        notes: list[str],
    ) -> None:
        """Record what the summary states besides the peaks."""
        self.info = {
            "frame": frame,
            "path": path,
            "duration_s": float(duration),
            "waypoints": int(waypoints),
            "waypoint_times_s": [float(x) for x in waypoint_times],
            "interpolation": {
                "scheme": "straight lines, IK at every sample" if path == "line" else "clamped cubic spline (C2)",
                "shape_preserving_joints": [int(j) + 1 for j in np.flatnonzero(shape_preserving)],
                "notes": list(notes),
            },
        }

    def update(self, part, rows: bool = True) -> None:
        """Take the peaks of a block (a :class:`~spacearm_pin.motion.profile_plan.TorqueProfile`).

        Args:
            part: the block.
            rows: it is rows of the output (counted); ``False`` for probes between them.
        """
        if len(part.tau):
            self.tau = np.maximum(self.tau, np.max(np.abs(part.tau), axis=0))
            self.qd = np.maximum(self.qd, np.max(np.abs(part.trajectory.qd), axis=0))
            self.power = max(self.power, float(np.max(part.power)))
            self.tip_speed = max(self.tip_speed, float(np.max(part.tip_speed)))
            relative = getattr(part, "tip_speed_base", None)
            relative = part.tip_speed if relative is None else relative
            self.tip_speed_base = max(self.tip_speed_base, float(np.max(relative)))
        if rows:
            self.rows += len(part.tau)

    def checks(self) -> list[LimitCheck]:
        """The four checks: effort, joint speed, power, tip speed."""
        inf = float("inf")
        power_limit, tip_limit = (PEAK_POWER_LIMIT, TIP_SPEED_LIMIT) if self.table1 else (inf, inf)
        source = "table 1" if self.table1 else "none"
        return [
            LimitCheck("peak torque", "N m", tuple(self.tau.tolist()), tuple(self.effort_limit.tolist()), "URDF"),
            LimitCheck(
                "peak joint speed", "rad/s", tuple(self.qd.tolist()), tuple(self.velocity_limit.tolist()), "URDF"
            ),
            LimitCheck("peak power", "W", (self.power,), (power_limit,), source),
            LimitCheck("peak tip speed", "m/s", (self.tip_speed,), (tip_limit,), source, rtol=TIP_SPEED_RTOL),
        ]

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures: the peaks against their limits (``None`` where there is none)."""
        effort, velocity, power, tip = self.checks()

        def verdict(check: LimitCheck) -> bool | None:
            return check.passed if any(np.isfinite(check.limit)) else None

        summary: dict[str, Any] = {**self.info, "samples": self.rows}
        note = self._speed_note()
        if note and "interpolation" in summary:
            interpolation = dict(summary["interpolation"])
            interpolation["notes"] = [*interpolation["notes"], note]
            summary["interpolation"] = interpolation
        summary.update(
            {
                "peak_torque_Nm": list(effort.peak),
                "effort_limit_Nm": _limits(effort),
                "within_effort_limits": verdict(effort),
                "peak_joint_speed_rad_s": list(velocity.peak),
                "velocity_limit_rad_s": _limits(velocity),
                "within_velocity_limits": verdict(velocity),
                "peak_power_W": power.peak[0],
                "power_limit_W": power.to_dict()["limit"],
                "within_power_limit": verdict(power),
                "peak_tip_speed_m_s": tip.peak[0],
                "tip_speed_limit_m_s": tip.to_dict()["limit"],
                "timing_speed_m_s": self.speed,
                "tip_speed_frame": "inertial" if self.floating else "base",
                "timing_speed_frame": self.timing_frame if self.timed_by_speed else None,  # None: timed by t
                "peak_tip_speed_base_frame_m_s": self.tip_speed_base,
                "peak_tip_speed_inertial_m_s": self.tip_speed if self.floating else self.tip_speed_base,
                "peak_joint_speed_fraction_of_limit": self.joint_speed_fraction(),
                "within_tip_speed_limit": verdict(tip),
                "limits": [check.to_dict() for check in (effort, velocity, power, tip)],
                "waypoint_miss_m": self.waypoint_miss,
            }
        )
        summary["within_all_limits"] = all(summary[key] is not False for key in LIMIT_KEYS)
        return summary

    def joint_speed_fraction(self) -> float | None:
        """The largest peak joint speed as a share of its joint's URDF limit (``None``: no joint has one)."""
        limited = np.isfinite(self.velocity_limit) & (self.velocity_limit > 0)
        return float(np.max(self.qd[limited] / self.velocity_limit[limited])) if np.any(limited) else None

    def _speed_note(self) -> str | None:
        """The note on the tip speeds: which frame ``--speed`` times, and when the joints held the motion slower."""
        if not self.timed_by_speed:
            return None
        timed = self.tip_speed_base if self.timing_frame == "base" else self.tip_speed
        fraction = self.joint_speed_fraction()
        joints = "" if fraction is None else f"; the joints reach up to {fraction:.3g} of their speed limits"
        if self.floating:
            other = (
                f"in the inertial frame (the tip_speed column, checked against the tip speed limit) it peaks at "
                f"{self.tip_speed:.4g} m/s"
                if self.timing_frame == "base"
                else f"relative to the satellite, in the base frame, it peaks at {self.tip_speed_base:.4g} m/s"
            )
            base_frame = self.timing_frame == "base"
            where = "relative to the satellite, in the base frame" if base_frame else "in the inertial frame"
            said = f"--speed {self.speed:g} m/s times the frame's speed {where}: peak {timed:.4g} m/s; {other}{joints}"
            if timed < SLOWER_THAN_TIMED * self.speed:
                said += self.slower_reason or (
                    "; the joints' speed limits hold the motion below --speed: no segment is shorter than its "
                    "largest joint move at that joint's limit"
                )
            return said
        if timed >= SLOWER_THAN_TIMED * self.speed:
            return None
        return (
            f"the joints' speed limits hold the motion below --speed {self.speed:g} m/s (peak tip speed "
            f"{timed:.4g} m/s{joints}): no segment is shorter than its largest joint move at that joint's limit"
        )


def _limits(check: LimitCheck) -> list[float | None]:
    """Per-joint limits, ``None`` where there is none (a list even for one joint)."""
    return [float(lim) if np.isfinite(lim) else None for lim in check.limit]


def format_summary(summary: dict[str, Any], strict: bool = False) -> str:
    """Terminal text of :meth:`PeakTracker.summary`.

    Args:
        summary: the summary.
        strict: the command exits 1 when a limit is exceeded (``--strict``); the last line says
            how the exit status reflects the limits either way.
    """

    def mark(ok: bool | None) -> str:
        return "no limit" if ok is None else "ok" if ok else "EXCEEDED"

    def pairs(peaks: list[float], limits: list[float | None]) -> str:
        return ", ".join(
            f"{p:.4g}/{'none' if lim is None else f'{lim:.4g}'}" for p, lim in zip(peaks, limits, strict=True)
        )

    def scalar(value: float | None, unit: str, ok: bool | None) -> str:  # the limit and the verdict, "no limit" once
        return "(no limit)" if value is None else f"/ {value:g} {unit} (table 1)  {mark(ok)}"

    lines = [
        f"{summary['waypoints']} waypoints, {summary['duration_s']:.4g} s, {summary['samples']} rows "
        f"(frame {summary.get('frame', 'tool')}, {summary.get('path', 'joint')} path)",
        f"peak torque [N m] / effort limit:  {pairs(summary['peak_torque_Nm'], summary['effort_limit_Nm'])}  "
        f"{mark(summary['within_effort_limits'])}",
        "peak joint speed [rad/s] / limit:  "
        f"{pairs(summary['peak_joint_speed_rad_s'], summary['velocity_limit_rad_s'])}  "
        f"{mark(summary['within_velocity_limits'])}",
        f"peak power {summary['peak_power_W']:.4g} W "
        f"{scalar(summary['power_limit_W'], 'W', summary['within_power_limit'])}",
        f"peak tip speed{' (inertial frame)' if summary.get('tip_speed_frame') == 'inertial' else ''} "
        f"{summary['peak_tip_speed_m_s']:.4g} m/s "
        f"{scalar(summary['tip_speed_limit_m_s'], 'm/s', summary['within_tip_speed_limit'])}",
    ]
    if summary.get("waypoint_miss_m") is not None:
        lines.append(f"largest distance of the frame from a Cartesian waypoint: {summary['waypoint_miss_m']:.3g} m")
    if summary.get("base") == "floating":
        from ..model.floating import describe_satellite

        satellite = summary["satellite"]
        method = f", --track inertial --method {summary['track_method']}" if summary.get("track_method") else ""
        final = summary.get("final_base_rotation_rad")
        lines.append(
            f"satellite free ({satellite['mass_kg']:g} kg{method}): largest rotation "
            f"{summary['max_base_rotation_rad']:.4g} rad{'' if final is None else f', final {final:.4g} rad'}, "
            f"momentum left {summary['max_momentum']:.3g} (should be 0)"
        )
        lines.append(describe_satellite(satellite))
        if summary.get("max_waypoint_miss_inertial_m") is not None:
            misses = ", ".join(f"{m:.4g}" for m in summary["waypoint_miss_inertial_m"])
            lines.append(
                f"the frame misses the waypoints in the inertial frame by [m]: {misses} "
                f"(capture tolerance {CAPTURE_TOLERANCE:g} m)"
            )
        if summary.get("waypoint_orientation_miss_inertial_rad") is not None:
            turns = ", ".join(f"{m:.4g}" for m in summary["waypoint_orientation_miss_inertial_rad"])
            lines.append(f"and its orientation by [rad]: {turns}")
    lines += [f"note: {note}" for note in summary.get("interpolation", {}).get("notes", [])]
    lines.append(_gate_line(summary, strict))
    return "\n".join(lines)


def _gate_line(summary: dict[str, Any], strict: bool) -> str:
    """How the exit status reflects the limits (for scripts and CI)."""
    exceeded = [key.removeprefix("within_").replace("_", " ") for key in LIMIT_KEYS if summary[key] is False]
    verdict = f"limits exceeded: {', '.join(exceeded)}" if exceeded else "all limits met"
    if strict:
        return f"{verdict} (--strict: exit status {1 if exceeded else 0})"
    return f"{verdict} (exit status 0; add --strict to exit 1 when a limit is exceeded)"
