"""The contact check of the motion commands: ``--collision-pairs FILE``, the summary's contact entry."""

from __future__ import annotations

import argparse
from typing import Any


def add_contact_options(parser: argparse.ArgumentParser) -> None:
    """``--collision-pairs FILE`` (an SRDF-style file of pairs to disable or enable)."""
    parser.add_argument(
        "--collision-pairs", metavar="FILE.srdf",
        help="pairs of links not to check (<disable_collisions link1= link2=/>) or to check although adjacent "
        "or touching at the zero pose (<enable_collisions .../>)",
    )  # fmt: skip


def contact_model(args: argparse.Namespace, robot):
    """The collision model of the command's robot, or ``None`` when its URDF has no ``<collision>``.

    Args:
        args: the command's options (``--collision-pairs``).
        robot: the fixed-base :class:`~spacearm_pin.model.robot.Robot` (a free satellite moves every
            body rigidly: contacts depend on the joints only).

    Raises:
        UsageError: ``--collision-pairs`` for a robot without collision geometry.
    """
    from ..model.collision import load_collision_model
    from .common import UsageError

    pairs = getattr(args, "collision_pairs", None)
    if pairs is not None and not pairs.strip():
        raise UsageError(f"--collision-pairs {pairs!r}: expected a file name")
    model = load_collision_model(robot.path, robot.model, pairs_file=pairs)
    if model is None and pairs is not None:
        raise UsageError(f"--collision-pairs {pairs}: the robot's URDF has no <collision> element to check")
    return model


def contact_sweep(args: argparse.Namespace, robot):
    """A :class:`~spacearm_pin.motion.contacts.ContactSweep` for the robot, or ``None`` (no geometry)."""
    from ..motion.contacts import ContactSweep

    model = contact_model(args, robot)
    return None if model is None else ContactSweep(model)


def contact_summary(sweep) -> dict[str, Any]:
    """The summary's ``contacts`` entry (``None`` when the robot has no collision geometry)."""
    return {"contacts": None if sweep is None else sweep.report().summary()}


def contact_lines(summary: dict[str, Any], strict: bool) -> str:
    """The terminal lines of the contact entry, with how ``--strict`` treats a contact."""
    from ..motion.contacts import format_contacts

    contacts = summary.get("contacts")
    if contacts is None:
        return "contacts: not checked (the URDF has no <collision> element)"
    line = format_contacts(contacts)
    if contacts["first_contact"] is not None:
        line += " (--strict: exit status 1)" if strict else " (add --strict to exit 1 on a contact)"
    return line


def touched(summary: dict[str, Any]) -> bool:
    """True when the summary's motion touches something."""
    contacts = summary.get("contacts")
    return contacts is not None and contacts["first_contact"] is not None


def info_collision(urdf) -> dict[str, Any]:
    """``info``'s ``collision`` entry: the pairs and each joint's collision-free range, others at zero.

    ``None`` entries when the URDF has no collision geometry or joints of several DOF (no sweep).
    """
    from ..exceptions import SpacearmError
    from ..model.batch import check_one_dof_joints
    from ..model.collision import load_collision_model
    from ..model.robot import load_robot
    from ..motion.contacts_ranges import collision_free_ranges
    from ..motion.frame_kinematics import angle_limits

    try:
        robot = load_robot(urdf, with_visuals=False)
        check_one_dof_joints(robot.model)
        model = load_collision_model(robot.path, robot.model)
    except SpacearmError as exc:
        from ..text import one_line

        return {"collision": None, "collision_note": one_line(str(exc))}  # Pinocchio's message has several lines
    if model is None:
        return {"collision": None, "collision_note": "no <collision> element"}
    lower, upper = angle_limits(robot.model)
    ranges = collision_free_ranges(model, lower, upper)
    names = robot.joint_names
    return {
        "collision": {**model.summary(), "free_ranges": [{"joint": n, **r} for n, r in zip(names, ranges, strict=True)]}
    }


def format_info_collision(entry: dict[str, Any]) -> str:
    """Terminal lines of :func:`info_collision`."""
    import math

    collision = entry["collision"]
    if collision is None:
        return f"collisions: not checked ({entry.get('collision_note', '')})"
    lines = [
        f"collisions: {len(collision['checked_pairs'])} pairs checked, {len(collision['excluded_pairs'])} excluded "
        f"({', '.join('-'.join(e['links']) + ': ' + e['reason'] for e in collision['excluded_pairs'])})",
        "collision-free range of each joint, the others at 0 [rad (deg)]:",
    ]

    def end(r: dict[str, Any], side: str) -> str:
        touch = r[f"{side}_contact"]
        value = f"{r[side]:.4g} ({math.degrees(r[side]):.1f} deg)"
        return value + (f", {touch[0]} touches {touch[1]}" if touch else "")

    lines += [f"  {r['joint']}: {end(r, 'lower')} .. {end(r, 'upper')}" for r in collision["free_ranges"]]
    return "\n".join(lines)
