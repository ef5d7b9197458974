"""The first contact in the 3-D scene: red copies of the two bodies' visuals, shown from its time on.

The copies are a ``GeometryModel`` of their own, drawn by Pinocchio's meshcat visualizer as its
"collision" group (``spacearm/collisions``): they follow the robot in every animation frame and
the group's ``visible`` property is animated, hidden before the contact and shown after it.
They are slightly larger than the visuals (5 % and 2 mm), so that they cover them.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pinocchio as pin

#: Colour of the bodies in contact (RGBA).
CONTACT_RGBA = np.array([0.9, 0.05, 0.05, 1.0])
#: Where the copies sit in the meshcat tree (Pinocchio's collision group of the ``spacearm`` root).
CONTACT_GROUP = "spacearm/collisions"
#: Growth of the copies: relative, and absolute [m].
GROW, GROW_M = 1.05, 0.002


def _grown(geometry):
    import coal

    if isinstance(geometry, coal.Cylinder):
        return coal.Cylinder(geometry.radius * GROW + GROW_M, 2 * geometry.halfLength * GROW + GROW_M)
    if isinstance(geometry, coal.Box):
        return coal.Box(*(2 * geometry.halfSide * GROW + GROW_M))
    if isinstance(geometry, coal.Sphere):
        return coal.Sphere(geometry.radius * GROW + GROW_M)
    if isinstance(geometry, coal.Capsule):
        return coal.Capsule(geometry.radius * GROW + GROW_M, 2 * geometry.halfLength * GROW + GROW_M)
    return None


def contact_overlay(model: pin.Model, visual_model: pin.GeometryModel, links: list[str]) -> pin.GeometryModel:
    """Red, slightly grown copies of the visuals attached to ``links``.

    Args:
        model: the model the visuals belong to (fixed base or free-flyer).
        visual_model: its visual geometry.
        links: the link names (a link merged by a fixed joint is found by its frame).

    Returns:
        A ``GeometryModel`` of the copies (empty when no visual is attached to them).
    """
    overlay = pin.GeometryModel()
    for obj in visual_model.geometryObjects:
        if model.frames[obj.parentFrame].name not in links:
            continue
        copied = copy.deepcopy(obj)
        grown = _grown(obj.geometry)
        if grown is not None:
            copied.geometry = grown
        else:
            copied.meshScale = np.asarray(obj.meshScale) * GROW
        copied.name = f"contact_{obj.name}"
        copied.meshColor = CONTACT_RGBA
        copied.overrideMaterial = False
        overlay.addGeometryObject(copied)
    return overlay


def show_contact(node_vis, visible: bool) -> None:
    """Show or hide the copies (on the visualizer or on an animation frame)."""
    try:
        node_vis[CONTACT_GROUP].set_property("visible", "boolean", bool(visible))
    except TypeError:  # the visualizer itself takes (key, value)
        node_vis[CONTACT_GROUP].set_property("visible", bool(visible))


def contact_time(motion: Any) -> float | None:
    """The first contact's time [s] of a motion, or ``None``."""
    contact = getattr(motion, "contact", None)
    return None if not contact else float(contact["t_s"])
