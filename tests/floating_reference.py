"""An independent formulation of the paper's arm on a free-floating satellite, written by hand.

No Pinocchio and nothing from spacearm_pin: the geometry and masses are the paper's tables
(``cases.PAPER``, l_ic = l_i / 2), the kinematics are written out below, and the dynamics come
from momentum conservation and Routh reduction rather than from a recursive algorithm:

- Full inertia matrix in the coordinates (base origin velocity v0, base angular velocity w0,
  joint rates qd), all in base axes with the base at the identity pose:
  ``M = sum_i A_i^T diag(m_i 1, I_i) A_i`` with ``A_i = [[1, -[r_i]x, J_Ti], [0, 1, J_Ri]]``
  for every body i (satellite included), r_i its CoM.
- Generalized inertia ``H* = H_mm - H_bm^T H_b^-1 H_bm`` (Umetani & Yoshida 1989).
- At zero momentum, zero external wrench, the joints obey the Euler-Lagrange equations of
  the reduced kinetic energy ``T* = 1/2 qd^T H*(q) qd`` (Routh reduction at momentum 0: the
  magnetic term is proportional to the momentum and vanishes), so
  ``tau = H* qdd + c*``, ``c*_i = sum_jk Gamma_ijk qd_j qd_k`` with the Christoffel symbols
  of H*. Their derivatives are taken by complex-step differentiation (exact to rounding):
  every function here is written to accept complex joint angles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cases import PAPER

#: Complex step [rad] of the derivatives of H*.
COMPLEX_STEP = 1e-30


@dataclass(frozen=True)
class Satellite:
    """Satellite mass [kg], CoM [m] in base axes (3,), inertia [kg m^2] about its CoM (3, 3)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0 * t], [s, c, 0 * t], [0 * t, 0 * t, 1 + 0 * t]])


def _rot_minus_y(t):
    """Rotation by t about -y (joints 2 and 3: positive angles lift the arm)."""
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0 * t, -s], [0 * t, 1 + 0 * t, 0 * t], [s, 0 * t, c]])


def _skew(r):
    return np.array([[0 * r[0], -r[2], r[1]], [r[2], 0 * r[0], -r[0]], [-r[1], r[0], 0 * r[0]]])


def _cross(a, b):
    """``a x b`` of two 3-vectors (numpy's ``cross`` costs 15 us a call on these)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def arm_kinematics(q):
    """Per link: (CoM [m], rotation link->base, J_T (3, 3), J_R (3, 3)), base axes; tool point."""
    l1, l2, l3 = PAPER.lengths
    rot1 = _rz(q[0])
    rot2 = rot1 @ _rot_minus_y(q[1])
    rot3 = rot2 @ _rot_minus_y(q[2])
    origins = [np.zeros(3, dtype=complex), rot1 @ np.array([l1, 0, 0]), None]
    origins[2] = origins[1] + rot2 @ np.array([l2, 0, 0])
    axes = [np.array([0, 0, 1.0]) + 0j, rot1 @ np.array([0, -1.0, 0]), rot2 @ np.array([0, -1.0, 0])]
    rots = [rot1, rot2, rot3]
    links = []
    for i, (rot, length) in enumerate(zip(rots, PAPER.lengths, strict=True)):
        com = origins[i] + rot @ np.array([length / 2, 0, 0])
        j_t = np.zeros((3, 3), dtype=complex)
        j_r = np.zeros((3, 3), dtype=complex)
        for j in range(i + 1):
            j_t[:, j] = _cross(axes[j], com - origins[j])
            j_r[:, j] = axes[j]
        links.append((com, rot, j_t, j_r))
    tool = origins[2] + rot3 @ np.array([l3, 0, 0])
    return links, tool


def full_inertia(q, sat: Satellite):
    """Inertia matrix (9, 9) in (v0, w0, qd) coordinates, base at the identity pose."""
    q = np.asarray(q, dtype=complex)
    links, _ = arm_kinematics(q)
    eye = np.eye(3)
    mass = np.zeros((9, 9), dtype=complex)
    bodies = [(sat.mass, sat.com + 0j, eye + 0j, sat.inertia, np.zeros((3, 3)), np.zeros((3, 3)))]
    for (com, rot, j_t, j_r), m, diag in zip(links, PAPER.masses, PAPER.inertia_diag, strict=True):
        bodies.append((m, com, rot, np.diag(diag), j_t, j_r))
    for m, com, rot, inertia, j_t, j_r in bodies:
        a_mat = np.zeros((6, 9), dtype=complex)
        a_mat[:3, :3] = eye
        a_mat[:3, 3:6] = -_skew(com)
        a_mat[:3, 6:] = j_t
        a_mat[3:, 3:6] = eye
        a_mat[3:, 6:] = j_r
        weight = np.zeros((6, 6), dtype=complex)
        weight[:3, :3] = m * eye
        weight[3:, 3:] = rot @ inertia @ rot.T
        mass += a_mat.T @ weight @ a_mat
    return mass


def generalized_inertia(q, sat: Satellite):
    """H*(q) (3, 3): Umetani & Yoshida's generalized inertia matrix."""
    mass = full_inertia(q, sat)
    h_b, h_bm, h_mm = mass[:6, :6], mass[:6, 6:], mass[6:, 6:]
    return h_mm - h_bm.T @ np.linalg.solve(h_b, h_bm)


def reduced_torques(q, qd, qdd, sat: Satellite) -> np.ndarray:
    """tau = H* qdd + c*(q, qd) [N m], shape (3,), at zero momentum (Routh reduction)."""
    q = np.asarray(q, dtype=float)
    h_star = generalized_inertia(q, sat).real
    dh = np.empty((3, 3, 3))  # dh[k] = dH*/dq_k
    for k in range(3):
        step = np.zeros(3, dtype=complex)
        step[k] = 1j * COMPLEX_STEP
        dh[k] = generalized_inertia(q + step, sat).imag / COMPLEX_STEP
    # c*_i = sum_jk (dH_ij/dq_k - 1/2 dH_jk/dq_i) qd_j qd_k
    coriolis = np.einsum("kij,j,k->i", dh, qd, qd) - 0.5 * np.einsum("ijk,j,k->i", dh, qd, qd)
    return h_star @ qdd + coriolis
