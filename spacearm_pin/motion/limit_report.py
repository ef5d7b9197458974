"""Whether a joint motion stays within its joint ranges and velocity limits, and where it leaves them.

Used by ``plan --base floating`` to report on the planned rows (the reactionless planner keeps
the joints inside their ranges by a gradient in its null space, not a constraint: a goal can
still take a joint out).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: A joint this far [rad or m] past the end of its range still counts as within it (rounding).
RANGE_TOL = 1e-9
#: A joint rate this share above its velocity limit still counts as within it (rounding).
VELOCITY_TOL = 1e-9


@dataclass(frozen=True)
class LimitReport:
    """The joint ranges and velocity limits over a motion.

    Attributes:
        within_ranges: every joint inside its range at every row (within :data:`RANGE_TOL`).
        within_velocity: every joint rate within its velocity limit at every row (:data:`VELOCITY_TOL`).
        range_joint: the joint (name) that goes farthest past its range (or comes nearest its end);
            ``None`` when no joint has a finite range.
        range_excess: how far it goes past [rad or m]; negative: its smallest distance to the end
            (``None`` with ``range_joint``).
        range_time_s: the first time [s] a joint is outside its range, ``None`` when none is.
        velocity_joint: the joint (name) with the largest rate against its limit.
        velocity_ratio: that joint's peak ``|q̇| / limit`` (above 1: over the limit).
        range_unit: the unit of ``range_excess`` (``rad``, or ``m`` for a prismatic joint).
    """

    within_ranges: bool
    within_velocity: bool
    range_joint: str | None
    range_excess: float | None
    range_time_s: float | None
    velocity_joint: str | None
    velocity_ratio: float
    range_unit: str = "rad"

    @property
    def ok(self) -> bool:
        """Within both."""
        return self.within_ranges and self.within_velocity

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "within_joint_ranges": self.within_ranges, "within_velocity_limits": self.within_velocity,
            "range_joint": self.range_joint, "range_excess": self.range_excess, "range_time_s": self.range_time_s,
            "velocity_joint": self.velocity_joint, "peak_velocity_ratio": self.velocity_ratio,
        }  # fmt: skip

    def line(self) -> str:
        """One line for the summary."""
        if self.range_joint is None or self.range_excess is None:
            ranges = "no joint that moves has a finite range"
        elif self.within_ranges:
            nearest = f"{self.range_joint} comes nearest: {-self.range_excess:.3g} {self.range_unit} from its end"
            ranges = f"within the joint ranges ({nearest})"
        else:
            ranges = (
                f"NOT within the joint ranges: {self.range_joint} goes {self.range_excess:.3g} {self.range_unit} past "
                f"its end (first joint out at t = {self.range_time_s:.4g} s)"
            )
        speed = "within" if self.within_velocity else "NOT within"
        return (
            f"  {ranges}; {speed} the velocity limits (peak {self.velocity_ratio:.3g} of the limit, "
            f"{self.velocity_joint})"
        )


def limit_report(
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    velocity_limit: np.ndarray,
    names: list[str],
    units: list[str] | None = None,
) -> LimitReport:
    """Check a motion's rows against the joint ranges and velocity limits.

    Args:
        t: times [s], shape (N,).
        q: joint positions [rad or m], shape (N, n).
        qd: joint rates [rad/s or m/s], shape (N, n).
        lower: the ranges' lower ends, shape (n,) (``-inf``: no range, not checked).
        upper: their upper ends, shape (n,) (``inf``: no range).
        velocity_limit: shape (n,) (0 or ``inf``: no limit, not checked).
        names: the joints' names, n of them.
        units: their position units (``rad`` or ``m``), n of them (default all ``rad``).
    """
    q, qd = np.atleast_2d(q), np.atleast_2d(qd)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    excess = np.where(bounded, np.maximum(q - upper, lower - q), -np.inf)  # (N, n)
    range_joint: str | None = None
    range_excess: float | None = None
    range_time = None
    range_unit = "rad"
    if np.any(bounded):
        worst = int(np.argmax(excess.max(axis=0)))
        range_joint, range_excess = names[worst], float(excess[:, worst].max())
        range_unit = "rad" if units is None else units[worst]
        out = np.flatnonzero(np.any(excess > RANGE_TOL, axis=1))
        range_time = float(t[out[0]]) if len(out) else None
    limited = np.isfinite(velocity_limit) & (velocity_limit > 0)
    ratio = np.where(limited, np.abs(qd) / np.where(limited, velocity_limit, 1.0), 0.0)
    velocity_joint, velocity_ratio = None, 0.0
    if np.any(limited):
        worst = int(np.argmax(ratio.max(axis=0)))
        velocity_joint, velocity_ratio = names[worst], float(ratio[:, worst].max())
    within_ranges = range_excess is None or range_excess <= RANGE_TOL
    return LimitReport(
        within_ranges, velocity_ratio <= 1.0 + VELOCITY_TOL, range_joint, range_excess, range_time,
        velocity_joint, velocity_ratio, range_unit,
    )  # fmt: skip
