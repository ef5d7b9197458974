"""``plan``'s contact check: the joint path through the IK of the start, every point and the goal."""

from __future__ import annotations

import argparse
from typing import Any


def plan_contacts(args: argparse.Namespace, reach: dict[str, Any], plan) -> dict[str, Any]:
    """The ``contacts`` entry of ``plan`` (``contacts_time`` says what its times are).

    Args:
        args: ``plan``'s options.
        reach: :func:`~spacearm_pin.cli.motion._check_reachable`'s answer, with ``q_start_rad``,
            every ``q_point_P<i>_rad`` in order and ``q_goal_rad``.
        plan: the :class:`~spacearm_pin.motion.planners.Plan`.

    Returns:
        ``{"contacts": ..., "contacts_time": "s" | "point index"}``: the sweep of the joint path
        start, P1, ..., goal, linear in the joints between them, at the plan's times (``smooth``)
        or at the points' indices (start 0, P1 1, ..., the goal last).
    """
    import numpy as np

    from .common import motion_robot
    from .contacts import contact_summary, contact_sweep

    q = np.array([value for key, value in reach.items() if key.startswith("q_") and key.endswith("_rad")])
    sweep = contact_sweep(args, motion_robot(args))
    if plan.times is not None:
        t, axis = np.concatenate([[0.0], plan.times, [plan.times[-1]]]), "s"
    else:
        t, axis = np.arange(len(q), dtype=float), "point index"
    if sweep is not None:
        sweep.feed(t, q)
    return {**contact_summary(sweep), "contacts_time": axis}
