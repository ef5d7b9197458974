"""Structural checks any correct rigid-body model passes, independent of the term split.

* M(q) symmetric and positive-definite;
* ``dM/dt - 2C`` skew-symmetric, where the model gives its own C (dM/dt by central
  differences along qd, with a step-doubling error estimate);
* ``h = C qd + g`` against Pinocchio's ``nonLinearEffects``; where the model gives C, C against
  ``computeCoriolisMatrix`` (information only: C is not unique);
* forward dynamics ``qdd = M^-1 (tau - h)`` of the model against Pinocchio's ABA;
* energy balance along short simulated motions of the model (see :mod:`.energy`).

Every tolerance is the error a model within the user's ``rtol``/``atol`` may have, carried
through the check, plus a bound on the check's own numerical error; a check whose own error
could hide what it looks for, or whose numbers cannot be trusted (a numerically singular
M of the robot itself), says ``inconclusive`` (``passed is None``) with the reason and does not
change the verdict.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .degenerate import degenerate_mass
from .energy import energy_balance
from .models import DynamicsModel, NonFiniteOutput
from .reference import PinocchioReference
from .states import StateSet

#: Smallest relative tolerance of the structural checks (below it, rounding in the reference decides).
STRUCTURE_RTOL = 1e-8
#: Step [s] of the central differences for dM/dt (and twice it, for the error estimate).
DIFF_STEP = 1e-4
#: Rounding allowance, in units of machine epsilon times nv times the matrix scale.
ROUNDING_FACTOR = 64.0
#: Condition number of M above which forward dynamics is not compared (rounding would decide).
MAX_CONDITION = 1e10
EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class StructuralCheck:
    """Result of one structural check.

    Attributes:
        name: short name (``mass_matrix_symmetric``, ...).
        passed: True when within tolerance, False when not, ``None`` when not applicable or
            inconclusive (``detail`` says which and why).
        value: the measured figure (an absolute error, the smallest eigenvalue, ...).
        tolerance: the bound it is held to, in the same units.
        detail: one line of explanation.
    """

    name: str
    passed: bool | None
    value: float
    tolerance: float
    detail: str

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (``status`` is ``pass``, ``fail``, ``inconclusive`` or ``n/a``)."""
        return {
            "name": self.name,
            "passed": self.passed,
            "status": ("inconclusive" if self.detail.startswith("inconclusive") else "n/a")
            if self.passed is None
            else ("pass" if self.passed else "fail"),
            "value": self.value,
            "tolerance": self.tolerance,
            "detail": self.detail,
        }


def _state(q: np.ndarray) -> str:
    return "q = " + str(np.round(q, 4).tolist())


def _joint_of(vector: np.ndarray, names: list[str] | None) -> str:
    """``joint k (name)`` of the largest component of a vector (an eigenvector)."""
    k = int(np.argmax(np.abs(vector)))
    return f"joint {k + 1}" + (f" ({names[k]})" if names else "")


def structural_checks(
    model: DynamicsModel,
    reference: PinocchioReference,
    states: StateSet,
    seed: int = 0,
    *,
    rtol: float = STRUCTURE_RTOL,
    atol: float = 1e-9,
    joint_names: list[str] | None = None,
    energy: bool = True,
    static: bool = True,
) -> list[StructuralCheck]:
    """Run the structural checks on a few states.

    Args:
        model: the hand model.
        reference: Pinocchio reference of the same robot.
        states: a small set of states (all are used), angle coordinates, each (N, nv).
        seed: seed of the forward-dynamics torques and the energy-balance excitation.
        rtol: the user's relative tolerance (at least :data:`STRUCTURE_RTOL` is used).
        atol: the user's absolute tolerance [N m or N].
        joint_names: names for the messages, in state order.
        energy: include the energy balance.
        static: include the checks at the states (symmetry, positive-definiteness, skew symmetry,
            bias, forward dynamics).

    Returns:
        One :class:`StructuralCheck` per check.
    """
    rtol = max(rtol, STRUCTURE_RTOL)
    q, qd = states.q, states.qd
    mm_ref = reference.mass_matrix(q)
    checks: list[StructuralCheck] = []
    if static:
        try:
            checks += _static_checks(model, reference, q, qd, mm_ref, seed, rtol, atol, joint_names)
        except NonFiniteOutput as exc:  # NaN at the unit velocities or accelerations of the checks
            checks.append(StructuralCheck("model_finite", False, float("nan"), 0.0, exc.problem))
    if energy:
        support = None if reference.zero_gravity else reference.gravity
        checks.append(
            energy_balance(
                model,
                q,
                qd,
                mm_ref,
                seed=seed,
                rtol=rtol,
                atol=atol,
                support=support,
                reference_mass=reference.mass_matrix,
                names=joint_names,
            )
        )
    return checks


def _static_checks(
    model: DynamicsModel,
    reference: PinocchioReference,
    q: np.ndarray,
    qd: np.ndarray,
    mm_ref: np.ndarray,
    seed: int,
    rtol: float,
    atol: float,
    joint_names: list[str] | None,
) -> list[StructuralCheck]:
    """The checks at the states themselves (all but the energy balance)."""
    n, nv = q.shape
    mm = model.mass_matrix(q)
    m_scale = float(np.max(np.abs(mm_ref)))
    rounding = ROUNDING_FACTOR * nv * EPS * m_scale
    tol_m = rtol * m_scale + atol + rounding
    asym = np.max(np.abs(mm - np.swapaxes(mm, 1, 2)), axis=(1, 2))
    worst = int(np.argmax(asym))
    checks = [
        StructuralCheck(
            "mass_matrix_symmetric",
            bool(asym[worst] <= tol_m),
            float(asym[worst]),
            tol_m,
            f"max |M - M^T| = {asym[worst]:.3g} over {n} states (tolerance rtol*max|M| + atol = {tol_m:.3g})",
        )
    ]
    checks.append(_positive_definite(mm, mm_ref, q, tol_m, joint_names))
    checks += _coriolis_checks(model, reference, q, qd, mm_ref, rtol, atol)
    h = np.add(*model.bias_parts(q, qd))
    h_ref = reference.bias(q, qd)
    h_err = np.max(np.abs(h - h_ref), axis=1)
    tol_h = rtol * float(np.max(np.abs(h_ref))) + atol
    worst = int(np.argmax(h_err))
    checks.append(
        StructuralCheck(
            "bias_vs_nonlinear_effects",
            bool(h_err[worst] <= tol_h),
            float(h_err[worst]),
            tol_h,
            f"max |h(q, qd) - nonLinearEffects| = {h_err[worst]:.3g} [N m or N] (tolerance rtol*max|h| + atol = "
            f"{tol_h:.3g}), h = C qd + g",
        )
    )
    gen = np.random.default_rng(seed)
    tau = gen.normal(size=q.shape) * np.max(np.abs(mm_ref), axis=(1, 2))[:, None] + h_ref
    checks.append(_forward_dynamics(mm, mm_ref, h, tau, q, qd, reference, tol_m, rtol, atol, joint_names))
    return checks


def _positive_definite(
    mm: np.ndarray, mm_ref: np.ndarray, q: np.ndarray, tol: float, names: list[str] | None
) -> StructuralCheck:
    """M positive-definite: fails where M is indefinite, or singular where the robot's is not."""
    sym = 0.5 * (mm + np.swapaxes(mm, 1, 2))
    eig, vec = np.linalg.eigh(sym)
    low = eig[:, 0]
    low_ref = np.linalg.eigvalsh(mm_ref)[:, 0]
    indefinite = low < -tol
    singular = (np.abs(low) <= tol) & (low_ref > 2 * tol)
    bad = np.flatnonzero(indefinite | singular)
    name = "mass_matrix_positive_definite"
    if len(bad):
        i = int(bad[np.argmin(low[bad])])
        kind = "indefinite" if indefinite[i] else "singular"
        return StructuralCheck(
            name,
            False,
            float(low[i]),
            tol,
            f"M is {kind}: smallest eigenvalue {low[i]:.6g} (Pinocchio's {low_ref[i]:.6g}) at {_state(q[i])}; "
            f"its eigenvector is mostly {_joint_of(vec[i, :, 0], names)}",
        )
    unclear = np.flatnonzero(low <= tol)
    if len(unclear):
        i = int(unclear[0])
        return StructuralCheck(
            name,
            None,
            float(low[i]),
            tol,
            f"inconclusive: the robot's own M is numerically singular at {_state(q[i])} (smallest eigenvalue "
            f"{low_ref[i]:.3g}, within the tolerance {tol:.3g})",
        )
    i = int(np.argmin(low))
    return StructuralCheck(
        name, True, float(low[i]), tol, f"smallest eigenvalue of M {low[i]:.6g} (> {tol:.3g}) at {_state(q[i])}"
    )


def _coriolis_checks(
    model: DynamicsModel,
    reference: PinocchioReference,
    q: np.ndarray,
    qd: np.ndarray,
    mm_ref: np.ndarray,
    rtol: float,
    atol: float,
) -> list[StructuralCheck]:
    if not model.has_coriolis:
        return [StructuralCheck("mdot_minus_2c_skew", None, float("nan"), 0.0, "not applicable: no C(q, qd) given")]
    # dM/dt along qd by central differences at steps h and 2h; their difference bounds the error.
    h = DIFF_STEP
    stacked = model.mass_matrix(np.concatenate([q + h * qd, q - h * qd, q + 2 * h * qd, q - 2 * h * qd]))
    plus1, minus1, plus2, minus2 = np.split(stacked, 4)
    d1 = (plus1 - minus1) / (2 * h)
    d2 = (plus2 - minus2) / (4 * h)
    mdot = (4 * d1 - d2) / 3  # Richardson
    diff_error = float(np.max(np.abs(d1 - d2)))
    coriolis, coriolis_ref = model.coriolis_matrix(q, qd), reference.coriolis_matrix(q, qd)
    n_mat = mdot - 2.0 * coriolis
    skew = float(np.max(np.abs(n_mat + np.swapaxes(n_mat, 1, 2))))
    scale = float(np.max(np.abs(mm_ref))) * (1.0 + float(np.max(np.abs(qd))))
    rounding = ROUNDING_FACTOR * EPS * float(np.max(np.abs(mm_ref))) / h
    tol = 2 * (rtol * scale + atol) + 2 * diff_error + rounding
    if diff_error > 0.1 * scale:
        check = StructuralCheck(
            "mdot_minus_2c_skew",
            None,
            skew,
            tol,
            f"inconclusive: the central differences of M disagree by {diff_error:.3g} between steps {h:g} and "
            f"{2 * h:g} s (M is not smooth enough along qd)",
        )
    else:
        check = StructuralCheck(
            "mdot_minus_2c_skew",
            bool(skew <= tol),
            skew,
            tol,
            f"max |N + N^T| = {skew:.3g}, N = dM/dt - 2C (tolerance {tol:.3g}, of which the differencing error "
            f"estimate {2 * diff_error:.2g})",
        )
    diff = float(np.max(np.abs(coriolis - coriolis_ref)))
    c_tol = rtol * float(np.max(np.abs(coriolis_ref))) + atol
    same = diff <= c_tol
    info = StructuralCheck(
        "coriolis_matrix_vs_pinocchio",
        True if same else None,
        diff,
        c_tol,
        "equal to Pinocchio's computeCoriolisMatrix (the Christoffel factorization)"
        if same
        else f"differs from Pinocchio's computeCoriolisMatrix by {diff:.3g} (information only: a valid C "
        "need not be the Christoffel one; the skew-symmetry check decides)",
    )
    return [check, info]


def _forward_dynamics(
    mm: np.ndarray,
    mm_ref: np.ndarray,
    h: np.ndarray,
    tau: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    reference: PinocchioReference,
    tol_m: float,
    rtol: float,
    atol: float,
    names: list[str] | None = None,
) -> StructuralCheck:
    """``M^-1 (tau - h)`` of the model against ABA, per state, with the error a model within tolerance may have.

    With ``|dM| <= tol_m`` per entry and ``|dh| <= tol_tau``, the accelerations of such a model differ
    from the true ones by at most ``||M^-1|| (nv tol_m |qdd| + sqrt(nv) tol_tau)`` (first order), plus
    rounding of both solves, about ``cond(M) eps |qdd|``. A model's M that cannot be solved with
    where the robot's can (see :mod:`.degenerate`) fails the check, naming the joint.
    """
    name = "forward_dynamics_vs_aba"
    nv = q.shape[1]
    qdd_ref = reference.aba(q, qd, tau)
    eig_ref = np.linalg.eigvalsh(mm_ref)
    cond = eig_ref[:, -1] / np.maximum(eig_ref[:, 0], np.finfo(float).tiny)
    usable = cond < MAX_CONDITION
    found, unclear = degenerate_mass(mm, mm_ref, tol_m, names)
    if found is not None:  # a model within tolerance could not be singular there
        return StructuralCheck(name, False, found.value, nv * tol_m, f"{found.text}, at {_state(q[found.index])}")
    usable &= ~unclear
    if not np.any(usable):
        return StructuralCheck(
            name, None, float("nan"), 0.0, f"inconclusive: M is ill-conditioned (cond > {MAX_CONDITION:g}) everywhere"
        )
    idx = np.flatnonzero(usable)
    qdd = np.linalg.solve(mm[idx], (tau[idx] - h[idx])[..., None])[..., 0]
    err = np.linalg.norm(qdd - qdd_ref[idx], axis=1)
    size = np.linalg.norm(qdd_ref[idx], axis=1)
    tol_tau = rtol * float(np.max(np.abs(tau - h))) + atol
    tol = (nv * tol_m * size + np.sqrt(nv) * tol_tau) / eig_ref[idx, 0] + ROUNDING_FACTOR * nv * EPS * cond[idx] * size
    ratio = err / tol
    worst = int(np.argmax(ratio))
    skipped = f"; {len(q) - len(idx)} ill-conditioned states skipped" if len(idx) < len(q) else ""
    return StructuralCheck(
        name,
        bool(ratio[worst] <= 1.0),
        float(err[worst]),
        float(tol[worst]),
        f"|M^-1 (tau - h) - ABA| up to {float(np.max(err)):.3g} [rad/s^2 or m/s^2]; worst against its tolerance: "
        f"{err[worst]:.3g} against {tol[worst]:.3g} "
        f"(|qdd| {size[worst]:.3g}, cond(M) {cond[idx][worst]:.3g}){skipped}",
    )
