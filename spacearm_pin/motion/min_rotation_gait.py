"""The periodic gait of :mod:`.min_rotation`'s paths: loops of the joints over the whole path, zero at its ends.

Per joint ``w(s) (a sin(2πLs) + b cos(2πLs))``, ``L`` loops, ``w = 1 - cos⁸(πs)`` (zero with zero
slope at the ends, flat between); ``a``, ``b`` [rad] are optimised with the path.
"""

from __future__ import annotations

import numpy as np


def gait_shapes(loops: int, s: np.ndarray) -> np.ndarray:
    """The gait's basis (S, 2) at ``s`` (S,): ``w(s) sin(2πLs)``, ``w(s) cos(2πLs)``; (S, 0) without loops."""
    if not loops:
        return np.zeros((len(s), 0))
    window = gait_window(s)[0]
    return np.stack([window * np.sin(2 * np.pi * loops * s), window * np.cos(2 * np.pi * loops * s)], axis=1)


def gait_seeds(n: int, loops: int) -> dict[str, np.ndarray]:
    """Starting gait amplitudes (2, n) [rad] by name: a small first joint in quadrature with the others."""
    if not loops:
        return {"": np.zeros((0, n))}
    out = {}
    for sign in (1.0, -1.0):
        gait = np.zeros((2, n))
        gait[0, 0] = 0.05
        gait[1, 1:] = sign * np.linspace(-0.3, 1.0, n - 1) if n > 2 else sign
        out[f"gait {'+' if sign > 0 else '-'}"] = gait
    return out


def gait_rates(loops: int, s: np.ndarray) -> np.ndarray:
    """``d/ds`` of :func:`gait_shapes` (S, 2)."""
    if not loops:
        return np.zeros((len(s), 0))
    w, dw = gait_window(s)
    a, c = 2 * np.pi * loops * s, 2 * np.pi * loops
    return np.stack([dw * np.sin(a) + w * c * np.cos(a), dw * np.cos(a) - w * c * np.sin(a)], axis=1)


def gait_window(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gait's envelope ``w = 1 - cos⁸(πs)`` (0 with zero slope at the ends, flat between) and ``dw/ds``."""
    c = np.cos(np.pi * s)
    return 1.0 - c**8, 8.0 * np.pi * c**7 * np.sin(np.pi * s)
