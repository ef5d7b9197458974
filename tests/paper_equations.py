"""Eqs. (5)-(8) of Wang et al. (2019), re-typed from the paper's text for the tests (not from the package).

Typed from the full text (sec. 1.4) term by term, in the paper's order, with its readings as the
README states them: one scalar I_i per link (I1 = Izz of link 1, I2 = Iyy of link 2, I3 = Iyy of
link 3, table 2), l_ic = l_i / 2, th23 = th2 + th3, and every printed slip kept: eq. (5)'s and
eq. (7)'s ``l2c`` in the link-3 radius, eq. (7)'s fourth-order term
``- m3 th23' th3' l2 l3c s3 th2' th3'``. Parameters come from :data:`tests.cases.PAPER` (tables 1
and 2 typed in). Arrays: angles ``q`` [rad], velocities ``v`` [rad/s], accelerations ``a``
[rad/s^2], each (N, 3); torques [N m] (N, 3); energies [J] (N,).

Each torque is split as the paper prints it: inertial terms (in the accelerations), quadratic
velocity terms, and eq. (7)'s quartic term, so that a test can take the coefficient of each
velocity pair from the quadratic part exactly.
"""

from __future__ import annotations

import numpy as np

from .cases import PAPER

M1, M2, M3 = PAPER.masses
L1, L2, L3 = PAPER.lengths
L1C, L2C, L3C = L1 / 2, L2 / 2, L3 / 2
I1 = PAPER.inertia_diag[0][2]  # link 1 turns about the vertical axis: its Izz
I2 = PAPER.inertia_diag[1][1]  # links 2 and 3 turn about y: their Iyy
I3 = PAPER.inertia_diag[2][1]


def _trig(q: np.ndarray):
    t2, t3 = q[:, 1], q[:, 2]
    return np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3), np.cos(t2 + t3), np.sin(t2 + t3)


def kinetic_energy_eq5(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Eq. (5) as printed [J], (N,)."""
    c2, _, c3, _, c23, _ = _trig(q)
    d1, d2, d3 = v.T
    d23 = d2 + d3
    return (
        0.5 * I1 * d1**2
        + 0.5 * I2 * (d1**2 + d2**2)
        + 0.5 * I3 * (d1**2 + d23**2)
        + 0.5 * M1 * d1**2 * L1C**2
        + 0.5 * M2 * d2**2 * L2C**2
        + 0.5 * M3 * d23**2 * L3C**2
        + 0.5 * M3 * d2**2 * L2**2
        + 0.5 * M2 * (L1 + L2C * c2) ** 2 * d1**2
        + 0.5 * M3 * ((L1 + L2C * c2 + L3C * c23) ** 2 * d1**2 + 2 * d2 * d23 * L2 * L3C * c3)
    )


def mass_matrix_eq6_8(q: np.ndarray) -> np.ndarray:
    """The coefficients of the accelerations in eqs. (6)-(8) [kg m^2], (N, 3, 3): row i is tau_i."""
    c2, _, c3, _, c23, _ = _trig(q)
    n = len(q)
    m = np.zeros((n, 3, 3))
    m[:, 0, 0] = (I1 + I2 + I3) + M1 * L1C**2 + M2 * (L1 + L2C * c2) ** 2 + M3 * (L1 + L2 * c2 + L3C * c23) ** 2
    # eq. (7): (...) th2'' + (I3 + m3 l3c^2 + m3 l2 l3c c3) th23'', th23'' = th2'' + th3''
    b = I3 + M3 * L3C**2 + M3 * L2 * L3C * c3
    m[:, 1, 1] = I2 + M2 * L2C**2 + M3 * L2**2 + M3 * L2 * L3C * c3 + b
    m[:, 1, 2] = b
    # eq. (8): I3 th23'' + m3 l3c^2 th23'' + m3 l2 l3c c3 th2''
    m[:, 2, 1] = I3 + M3 * L3C**2 + M3 * L2 * L3C * c3
    m[:, 2, 2] = I3 + M3 * L3C**2
    return m


def quadratic_velocity_eq6_8(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The terms of eqs. (6)-(8) quadratic in the velocities [N m], (N, 3)."""
    c2, s2, _, s3, c23, s23 = _trig(q)
    d1, d2, d3 = v.T
    d23 = d2 + d3
    tau1 = (
        -2 * (M2 * (L1 + L2C * c2) * L2C * s2 + M3 * (L1 + L2 * c2 + L3C * c23) * L2 * s2) * d1 * d2
        - 2 * M3 * (L1 + L2 * c2 + L3C * c23) * L3C * s23 * d1 * d23
    )
    tau2 = (
        -M3 * L2 * L3C * s3 * d2 * d3
        + M2 * (L1 + L2C * c2) * d1**2 * L2C * s2
        + M3 * (L1 + L2C * c2 + L3C * c23) * d1**2 * L3C * s23
    )
    tau3 = M3 * (L1 + L2 * c2 + L3C * c23) * L3C * s23 * d1**2 + M3 * L2 * L3C * s3 * d2**2
    return np.stack([tau1, tau2, tau3], axis=1)


def quartic_velocity_eq7(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Eq. (7)'s printed ``- m3 th23' th3' l2 l3c s3 th2' th3'`` [as printed], (N, 3): only tau2."""
    s3 = np.sin(q[:, 2])
    d2, d3 = v[:, 1], v[:, 2]
    out = np.zeros_like(v)
    out[:, 1] = -M3 * (d2 + d3) * d3 * L2 * L3C * s3 * d2 * d3
    return out


def torques_eq6_8(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Eqs. (6)-(8) as printed [N m], (N, 3)."""
    return (
        np.einsum("nij,nj->ni", mass_matrix_eq6_8(q), a) + quadratic_velocity_eq6_8(q, v) + quartic_velocity_eq7(q, v)
    )
