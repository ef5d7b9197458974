"""The satellite's attitude in the 3-D scene: its body axes, and the inertial axes to compare them with.

A motion with base poses (a ``--base floating`` profile) gets two triads (x red, y green, z blue):

- ``motion/satellite_axes/body``: base_link's axes at its origin, moved with the base pose in
  every animation frame (the same placement as the drawn satellite);
- ``motion/satellite_axes/inertial``: the same axes fixed where base_link is at the motion's
  start, translucent, so that the satellite's rotation shows as the angle between the two.

Both are under ``motion/satellite_axes``, which the page's "satellite axes" button hides and
shows. Their length is :data:`SATELLITE_AXES_SHARE` times the edge of the uniform cube of the
satellite's mass and mean principal moment (``a = √(6 I / m)``: 2 m for the default satellite),
so that they stand out of a satellite of any size, with or without a visual of its body.
"""

from __future__ import annotations

import numpy as np

#: Scene path of the two triads (the page's toggle hides and shows this node).
SATELLITE_AXES_PATH = "motion/satellite_axes"
#: Paths of the moving body axes and of the fixed inertial axes.
BODY_AXES_PATH, INERTIAL_AXES_PATH = f"{SATELLITE_AXES_PATH}/body", f"{SATELLITE_AXES_PATH}/inertial"
#: Length of the satellite's axes, as a share of its equivalent cube's edge (1.5 m on the default satellite).
SATELLITE_AXES_SHARE = 0.75
#: Opacity of the inertial axes (the body axes are opaque).
INERTIAL_AXES_OPACITY = 0.35
#: Colours (0xRRGGBB) of the x, y, z axes.
AXIS_COLORS = (0xE00000, 0x00B000, 0x0040FF)


def satellite_edge(floating) -> float:
    """Edge [m] of the uniform cube with the satellite's mass and mean principal moment: ``√(6 I / m)``.

    Args:
        floating: the :class:`~spacearm_pin.model.floating.FloatingRobot`.
    """
    satellite = floating.satellite
    moment = float(np.mean(np.linalg.eigvalsh(np.asarray(satellite.inertia, dtype=float))))
    return float(np.sqrt(6.0 * moment / satellite.mass))


def draw_axes(node, length: float, opacity: float = 1.0) -> None:
    """Three cylinders along x (red), y (green), z (blue) of a node's frame, each ``length`` [m] long."""
    import meshcat.geometry as g
    import meshcat.transformations as tf

    radius = length / 30
    turns = {
        "x": tf.rotation_matrix(-np.pi / 2, [0, 0, 1]),
        "y": np.eye(4),
        "z": tf.rotation_matrix(np.pi / 2, [1, 0, 0]),
    }
    for (name, turn), color in zip(turns.items(), AXIS_COLORS, strict=True):
        axis = node[name]
        material = g.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1.0)
        axis.set_object(g.Cylinder(length, radius), material)
        axis.set_transform(turn @ tf.translation_matrix([0, length / 2, 0]))  # meshcat's cylinders lie along y


def draw_satellite_axes(vis, floating, base_pose_start: np.ndarray) -> None:
    """Draw both triads: the body axes (placed later by :func:`place_body_axes`) and the inertial ones.

    Args:
        vis: the meshcat visualizer.
        floating: the robot on its satellite.
        base_pose_start: base_link's pose at the motion's start, (x, y, z [m], qx, qy, qz, qw), inertial frame.
    """
    import pinocchio as pin

    length = SATELLITE_AXES_SHARE * satellite_edge(floating)
    draw_axes(vis[BODY_AXES_PATH], length)
    draw_axes(vis[INERTIAL_AXES_PATH], length, INERTIAL_AXES_OPACITY)
    vis[INERTIAL_AXES_PATH].set_transform(pin.XYZQUATToSE3(np.asarray(base_pose_start, dtype=float)).homogeneous)


def place_body_axes(node_vis, q_full: np.ndarray) -> None:
    """Put the body axes where base_link is in a free-flyer configuration (its first 7 entries: the base pose)."""
    import pinocchio as pin

    node_vis[BODY_AXES_PATH].set_transform(pin.XYZQUATToSE3(np.asarray(q_full[:7], dtype=float)).homogeneous)
