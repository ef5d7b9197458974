"""Pinocchio's own terms of the arm, the reference that hand-written test models start from."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from spacearm_pin import load_robot

#: The arm's model (no visuals) and one data, shared by the tests of a module.
ARM = load_robot(with_visuals=False).model
DATA = ARM.createData()


def arm_mass(q: np.ndarray) -> np.ndarray:
    """M(q) [kg m²], shape (3, 3), full (Pinocchio's CRBA fills the upper triangle)."""
    m = pin.crba(ARM, DATA, q)
    return np.triu(m) + np.triu(m, 1).T


def arm_bias(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C(q, q̇) q̇ + g(q) [N m], shape (3,) (zero gravity: the URDF's default model)."""
    return pin.nonLinearEffects(ARM, DATA, q, v).copy()
