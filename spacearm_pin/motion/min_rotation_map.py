"""The disturbance map of an arm on a free satellite (Dubowsky and Torres, 1991).

At a configuration ``q`` the tool's inertial velocity is ``v = J*_p(q) q̇`` (the position rows
of the generalized Jacobian) and the satellite's angular velocity ``ω = K(q) q̇``
(:func:`~.reactionless.reaction_coupling`). For a 3-joint arm moving its tool in direction
``d`` (a unit vector, inertial axes = base axes at the satellite's current attitude), the
satellite turns by ``|K J*_p⁻¹ d|`` radians per metre of tool motion. Mapped over (θ2, θ3) with
θ1 = 0 (the default satellite is symmetric about joint 1's axis), it shows where in the workspace
the tool moves with the least disturbance. Near a singular ``J*_p`` the value grows without
bound (``inf`` where it is singular to :data:`SINGULAR_RCOND`).
"""

from __future__ import annotations

import numpy as np

from ..model.floating import FloatingRobot
from ..model.floating_dynamics import generalized_jacobian
from .reactionless import reaction_coupling

#: Reciprocal condition number of ``J*_p`` below which the map is ``inf``.
SINGULAR_RCOND = 1e-9


def rotation_per_tool_motion(robot: FloatingRobot, q: np.ndarray, frame: str | None = None) -> np.ndarray:
    """``K J*_p⁻¹`` (3, 3): the satellite's rotation [rad, base axes] per tool displacement [m], at ``q`` (3,).

    Raises:
        numpy.linalg.LinAlgError: ``J*_p`` singular.
    """
    jac = generalized_jacobian(robot, q, frame=frame)[:3]
    if np.linalg.cond(jac) * SINGULAR_RCOND > 1.0:
        raise np.linalg.LinAlgError("singular generalized Jacobian")
    return reaction_coupling(robot, q) @ np.linalg.inv(jac)


def disturbance_map(
    robot: FloatingRobot, theta2: np.ndarray, theta3: np.ndarray, direction: np.ndarray, frame: str | None = None
) -> np.ndarray:
    """The satellite's rotation [rad] per metre of tool motion along ``direction`` over a (θ2, θ3) grid, θ1 = 0.

    Args:
        robot: a 3-joint arm on its satellite.
        theta2: joint 2 angles [rad], shape (A,).
        theta3: joint 3 angles [rad], shape (B,).
        direction: the tool's direction of motion (inertial = base axes), shape (3,), normalised here.
        frame: the tool frame (default the robot's).

    Returns:
        Shape (A, B) [rad/m]; ``inf`` at a singular ``J*_p``.
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    out = np.empty((len(theta2), len(theta3)))
    for i, a in enumerate(theta2):
        for j, b in enumerate(theta3):
            try:
                out[i, j] = np.linalg.norm(rotation_per_tool_motion(robot, np.array([0.0, a, b]), frame) @ d)
            except np.linalg.LinAlgError:
                out[i, j] = np.inf
    return out
