"""Helpers of :mod:`.min_rotation`: many rotation vectors to matrices, and a function of the joints on a grid."""

from __future__ import annotations

import numpy as np


def exp3_many(turns: np.ndarray) -> np.ndarray:
    """Rotation matrices (S, 3, 3) of rotation vectors (S, 3) [rad] (Rodrigues)."""
    angle = np.linalg.norm(turns, axis=1)
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    x, y, z = turns.T
    zero = np.zeros_like(x)
    skew = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)
    return np.eye(3) + a[:, None, None] * skew + b[:, None, None] * (skew @ skew)


class JointGrid:
    """A function of the joints tabulated over their ranges and interpolated (cubic B-splines, ``scipy.ndimage``).

    For the optimiser's many evaluations (the coupling ``K``, the clearance); the path found is
    re-scored with Pinocchio itself.

    Args:
        function: ``f(q (n,)) -> array`` of a fixed shape.
        lower, upper: the joint ranges [rad], shape (n,), finite.
        points: grid points per joint.
    """

    def __init__(self, function, lower: np.ndarray, upper: np.ndarray, points: int = 25):
        from scipy.ndimage import spline_filter

        n = len(lower)
        self.lower, self.step = np.asarray(lower, float), (np.asarray(upper, float) - lower) / (points - 1)
        axes = [np.linspace(lo, hi, points) for lo, hi in zip(lower, upper, strict=True)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n)
        values = np.array([np.asarray(function(q), float) for q in grid])
        self.shape = values.shape[1:]
        table = values.reshape(*([points] * n), -1)
        self.coefficients = [spline_filter(table[..., c], order=3, mode="nearest") for c in range(table.shape[-1])]

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """The interpolated values at joint positions ``q`` (M, n), shape (M, *shape)."""
        from scipy.ndimage import map_coordinates

        where = ((q - self.lower) / self.step).T
        values = [map_coordinates(c, where, order=3, mode="nearest", prefilter=False) for c in self.coefficients]
        return np.stack(values, -1).reshape(len(q), *self.shape)
