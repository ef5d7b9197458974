"""The collision-free range of each joint, the others at the zero pose (``spacearm info``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.collision import CollisionModel
from .contacts import check_motion

#: Samples of each half-range the sweep starts from (the sweep then certifies between them).
RANGE_SAMPLES = 64


def collision_free_ranges(collision: CollisionModel, lower: np.ndarray, upper: np.ndarray) -> list[dict[str, Any]]:
    """Each joint swept from 0 (the others at 0) to each end of its range, to the first contact.

    Args:
        collision: the robot's collision model.
        lower: the joints' lower limits [rad or m], shape (nv,) (infinite: a continuous joint, -π).
        upper: their upper limits, shape (nv,) (infinite: π).

    Returns:
        One entry per joint: ``lower``/``upper`` [rad or m], the free range's ends (the joint's
        own where nothing is touched), and ``lower_contact``/``upper_contact``: the two links
        touching at that end, or ``None``.
    """
    out = []
    nv = collision.model.nv
    for k in range(nv):
        ends: dict[str, Any] = {}
        for side, limit in (("lower", lower[k]), ("upper", upper[k])):
            limit = float(limit) if np.isfinite(limit) else (-np.pi if side == "lower" else np.pi)
            start = float(np.clip(0.0, lower[k], upper[k]))
            angles = np.linspace(start, limit, RANGE_SAMPLES + 1)
            q = np.zeros((len(angles), nv))
            q[:, k] = angles
            first = check_motion(collision, np.abs(angles - start), q).first
            ends[side] = limit if first is None else float(first.q_rad[k])
            ends[f"{side}_contact"] = None if first is None else [first.link_a, first.link_b]
        out.append(ends)
    return out
