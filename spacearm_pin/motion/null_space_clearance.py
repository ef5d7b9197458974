"""Clearance between the robot's bodies as a secondary task: the gradient of the near pairs' distances.

For each checked pair of the collision model (:mod:`~spacearm_pin.model.collision`) closer than
:data:`CLEARANCE_ACTIVE`, coal's distance query gives the nearest points ``p_a``, ``p_b`` and the
unit normal ``n`` from a to b; the distance's gradient in the joints is ``∇d = nᵀ (J(p_b) - J(p_a))``
[m per rad, or m per m], ``J(p)`` the linear Jacobian of the point carried by its body's joint
(Pinocchio's joint Jacobian moved to the point). The ascent direction
``z = k_d Σ (1 - d / d_active) ∇d`` [rad/s] pushes the near pairs apart, the nearer the harder;
the reactionless planner projects it into the null space of ``[J*_p; K]``
(:mod:`~spacearm_pin.motion.reactionless`), where it neither moves the frame nor turns the satellite.
The distances are those of the fixed-base model: a free satellite moves every body rigidly, so
they depend on the joints only.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.collision import CollisionModel

#: Pairs closer than this [m] are pushed apart.
CLEARANCE_ACTIVE = 0.05
#: Gain ``k_d`` [rad²/(m s)]: a pair in contact, alone, is pushed apart at ``k_d ∇d`` [rad/s].
CLEARANCE_GAIN = 10.0


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def distance_gradients(
    collision: CollisionModel, angles: np.ndarray, below: float = np.inf
) -> tuple[np.ndarray, np.ndarray]:
    """Each checked pair's distance and its gradient in the joints.

    Args:
        collision: the robot's collision model.
        angles: joint positions [rad or m], shape (nv,).
        below: the gradient only of the pairs nearer than this [m] (the others' rows are zero).

    Returns:
        ``(distances, gradients)``: shape (pairs,) [m] (negative: the penetration depth) and
        (pairs, nv) [m per rad, or m per m].
    """
    model, data, geometry, geometry_data = collision.model, collision.data, collision.geometry, collision.geometry_data
    q = collision.configuration(angles)
    pin.computeDistances(model, data, geometry, geometry_data, q)
    results = geometry_data.distanceResults
    distances = np.array([result.min_distance for result in results], dtype=float)
    gradients = np.zeros((len(distances), model.nv))
    near = np.flatnonzero(distances < below)
    if len(near):
        pin.computeJointJacobians(model, data, q)
    for k in near:
        pair, result = geometry.collisionPairs[int(k)], results[int(k)]
        rows = []
        for index, point in ((pair.first, result.getNearestPoint1()), (pair.second, result.getNearestPoint2())):
            joint = geometry.geometryObjects[index].parentJoint
            jacobian = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
            rows.append(jacobian[:3] - _skew(np.asarray(point) - data.oMi[joint].translation) @ jacobian[3:])
        gradients[k] = np.asarray(result.normal) @ (rows[1] - rows[0])
    return distances, gradients


def clearance_ascent(
    collision: CollisionModel, angles: np.ndarray, gain: float = CLEARANCE_GAIN, active: float = CLEARANCE_ACTIVE
) -> np.ndarray:
    """``z = k_d Σ (1 - d / d_active) ∇d`` over the pairs closer than ``active``: joint rates, shape (nv,).

    Args:
        collision: the robot's collision model.
        angles: joint positions [rad or m], shape (nv,).
        gain: ``k_d`` [rad²/(m s)].
        active: ``d_active`` [m].
    """
    distances, gradients = distance_gradients(collision, angles, below=active)
    near = distances < active
    return gain * ((1.0 - distances[near] / active) @ gradients[near])
