"""Structural checks any correct rigid-body model passes, independent of the term split.

* M(q) symmetric and positive-definite;
* ``dM/dt - 2C`` skew-symmetric, where the model gives its own C (dM/dt by central
  differences along qd);
* ``h = C qd + g`` against Pinocchio's ``nonLinearEffects``; where the model gives C, C against
  ``computeCoriolisMatrix`` (information only: C is not unique);
* forward dynamics ``qdd = M^-1 (tau - h)`` of the model against Pinocchio's ABA;
* energy balance along a short simulated motion of the model under a smooth torque: the
  work of the non-gravity torques equals the change of kinetic energy,
  ``int (tau - g) . qd dt = T(t_end) - T(0)``, ``T = 1/2 qd' M qd`` (both from the model).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .models import DynamicsModel
from .reference import PinocchioReference
from .states import StateSet

#: Relative tolerance of the symmetry, positive-definiteness and ABA checks.
STRUCTURE_RTOL = 1e-8
#: Step [s, or the state's units] of the central differences for dM/dt.
DIFF_STEP = 1e-5
#: Relative tolerance of the skew-symmetry check (limited by the central differences).
SKEW_RTOL = 1e-6
#: Duration [s] of the energy-balance motion.
ENERGY_DURATION = 0.3
#: Fixed RK4 steps of the energy-balance motions (5 ms each: the RK4 error is far below the tolerance).
ENERGY_STEPS = 60
#: Motions integrated together (as one batch) for the energy balance.
ENERGY_MOTIONS = 4
#: Relative tolerance of the energy balance.
ENERGY_RTOL = 1e-6


@dataclass(frozen=True)
class StructuralCheck:
    """Result of one structural check.

    Attributes:
        name: short name (``mass_matrix_symmetric``, ...).
        passed: True when within tolerance (``None`` when not applicable).
        value: the measured figure (relative error, smallest eigenvalue, ...).
        tolerance: the bound it is held to.
        detail: one line of explanation.
    """

    name: str
    passed: bool | None
    value: float
    tolerance: float
    detail: str

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "passed": self.passed,
            "value": self.value,
            "tolerance": self.tolerance,
            "detail": self.detail,
        }


def _rel(err: float, scale: float) -> float:
    return err / scale if scale > 0 else err


def structural_checks(
    model: DynamicsModel, reference: PinocchioReference, states: StateSet, seed: int = 0
) -> list[StructuralCheck]:
    """Run the structural checks on a few states.

    Args:
        model: the hand model.
        reference: Pinocchio reference of the same robot.
        states: a small set of states (all are used).
        seed: seed of the energy-balance torque profile.

    Returns:
        One :class:`StructuralCheck` per check.
    """
    q, v = states.q, states.v
    mm = model.mass_matrix(q)
    scale = float(np.max(np.abs(mm)))
    asym = float(np.max(np.abs(mm - np.swapaxes(mm, 1, 2))))
    checks = [
        StructuralCheck(
            "mass_matrix_symmetric",
            _rel(asym, scale) <= STRUCTURE_RTOL,
            _rel(asym, scale),
            STRUCTURE_RTOL,
            f"max |M - M^T| = {asym:.3g} over {len(q)} states (relative to max |M|)",
        )
    ]
    eig = np.linalg.eigvalsh(0.5 * (mm + np.swapaxes(mm, 1, 2)))
    worst = int(np.argmin(eig[:, 0]))
    checks.append(
        StructuralCheck(
            "mass_matrix_positive_definite",
            bool(eig[worst, 0] > STRUCTURE_RTOL * scale),
            float(eig[worst, 0]),
            STRUCTURE_RTOL * scale,
            f"smallest eigenvalue of M {eig[worst, 0]:.6g} at q = {np.round(q[worst], 4).tolist()}",
        )
    )
    if model.has_coriolis:
        mdot = (model.mass_matrix(q + DIFF_STEP * v) - model.mass_matrix(q - DIFF_STEP * v)) / (2 * DIFF_STEP)
        coriolis, coriolis_ref = model.coriolis_matrix(q, v), reference.coriolis_matrix(q, v)
        n_mat = mdot - 2.0 * coriolis
        skew = float(np.max(np.abs(n_mat + np.swapaxes(n_mat, 1, 2))))
        mscale = float(np.max(np.abs(mdot))) or 1.0
        checks.append(
            StructuralCheck(
                "mdot_minus_2c_skew",
                _rel(skew, mscale) <= SKEW_RTOL,
                _rel(skew, mscale),
                SKEW_RTOL,
                f"max |N + N^T| = {skew:.3g} = {_rel(skew, mscale):.2g} of max |dM/dt|, N = dM/dt - 2C",
            )
        )
        diff = float(np.max(np.abs(coriolis - coriolis_ref)))
        cscale = float(np.max(np.abs(coriolis_ref))) or 1.0
        same = _rel(diff, cscale) <= STRUCTURE_RTOL
        checks.append(
            StructuralCheck(
                "coriolis_matrix_vs_pinocchio",
                True if same else None,
                _rel(diff, cscale),
                STRUCTURE_RTOL,
                "equal to Pinocchio's computeCoriolisMatrix (the Christoffel factorization)"
                if same
                else f"differs from Pinocchio's computeCoriolisMatrix by {diff:.3g} (information only: a valid C "
                "need not be the Christoffel one; the skew-symmetry check decides)",
            )
        )
    else:
        checks.append(
            StructuralCheck("mdot_minus_2c_skew", None, float("nan"), SKEW_RTOL, "not applicable: no C(q, qd) given")
        )
    gen = np.random.default_rng(seed)
    tau = gen.normal(size=q.shape) * np.max(np.abs(mm), axis=(1, 2))[:, None]
    h = model.velocity_torques(q, v) + model.gravity_torques(q)
    h_ref = reference.bias(q, v)
    h_err = float(np.max(np.abs(h - h_ref)))
    h_scale = float(np.max(np.abs(h_ref))) or 1.0
    checks.append(
        StructuralCheck(
            "bias_vs_nonlinear_effects",
            _rel(h_err, h_scale) <= STRUCTURE_RTOL,
            _rel(h_err, h_scale),
            STRUCTURE_RTOL,
            f"max |h(q, qd) - nonLinearEffects| = {h_err:.3g} (relative to max |h|), h = C qd + g",
        )
    )
    qdd = np.linalg.solve(mm, (tau - h)[..., None])[..., 0]
    qdd_ref = reference.aba(q, v, tau)
    err = float(np.max(np.abs(qdd - qdd_ref)))
    ref_scale = float(np.max(np.abs(qdd_ref)))
    checks.append(
        StructuralCheck(
            "forward_dynamics_vs_aba",
            _rel(err, ref_scale) <= STRUCTURE_RTOL,
            _rel(err, ref_scale),
            STRUCTURE_RTOL,
            f"max |M^-1 (tau - h) - ABA| = {err:.3g} [rad/s^2] (relative to max |qdd|)",
        )
    )
    motions = slice(0, min(ENERGY_MOTIONS, len(q)))
    checks.append(_energy_balance(model, q[motions], v[motions], tau_scale=float(np.max(np.abs(tau))), seed=seed))
    return checks


def _rk4(rhs, y0: np.ndarray, duration: float, steps: int) -> np.ndarray:
    """Classical fixed-step Runge-Kutta. Written out rather than scipy.integrate, whose import
    (about 0.5 s) would cost more than a whole 300 000-state verification."""
    y, dt = y0.copy(), duration / steps
    for i in range(steps):
        t = i * dt
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def _energy_balance(
    model: DynamicsModel, q0: np.ndarray, v0: np.ndarray, tau_scale: float, seed: int
) -> StructuralCheck:
    """Energy balance of ``ENERGY_MOTIONS`` motions of the model, integrated as one batch."""
    nv = q0.shape[1]
    gen = np.random.default_rng(seed + 1)
    amplitude = gen.normal(size=q0.shape) * 0.2 * tau_scale
    omega = 2 * np.pi / ENERGY_DURATION

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:, :nv], y[:, nv : 2 * nv]
        mm = model.mass_matrix(q)
        _, velocity, gravity, _, _ = model.terms(q, v, np.zeros_like(v))
        tau = amplitude * np.sin(omega * t)
        qdd = np.linalg.solve(mm, (tau - velocity - gravity)[..., None])[..., 0]
        power = np.einsum("ni,ni->n", tau - gravity, v)
        return np.concatenate([v, qdd, power[:, None]], axis=1)

    def kinetic(y: np.ndarray) -> np.ndarray:
        v = y[:, nv : 2 * nv]
        return 0.5 * np.einsum("ni,nij,nj->n", v, model.mass_matrix(y[:, :nv]), v)

    y0 = np.concatenate([q0, v0, np.zeros((q0.shape[0], 1))], axis=1)
    y_end = _rk4(rhs, y0, ENERGY_DURATION, ENERGY_STEPS)
    if not np.all(np.isfinite(y_end)):
        return StructuralCheck("energy_balance", False, float("nan"), ENERGY_RTOL, "the motion diverged")
    work = y_end[:, -1]
    delta_t = kinetic(y_end) - kinetic(y0)
    scale = np.maximum.reduce([np.abs(work), kinetic(y0), kinetic(y_end), np.full(len(work), 1e-12)])
    rel = np.abs(work - delta_t) / scale
    worst = int(np.argmax(rel))
    return StructuralCheck(
        "energy_balance",
        bool(rel[worst] <= ENERGY_RTOL),
        float(rel[worst]),
        ENERGY_RTOL,
        f"{len(work)} motions of {ENERGY_DURATION} s, worst: work of (tau - g) {work[worst]:.6g} J, "
        f"change of kinetic energy {delta_t[worst]:.6g} J",
    )
