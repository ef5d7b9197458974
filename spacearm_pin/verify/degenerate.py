"""A hand model's mass matrix that cannot be solved with: singular or indefinite where the robot's is not.

The checks that solve with, or factor, the *model's* ``M(q)`` (forward dynamics, the energy
balance's integration) call :func:`degenerate_mass` first. A model within the user's tolerance
has every entry of ``M`` within ``tol_m`` of the robot's, so its singular values (and the
eigenvalues of its symmetric part) are within ``nv tol_m`` of the robot's (Weyl). A model's
``M`` that is singular (or indefinite) where the robot's smallest singular value (eigenvalue) is
above that margin is therefore a finding of the check, named by the joint its null vector
points at: ``M v = 0`` with ``v`` mostly along joint j is a degenerate column j (the ``qdd_j``
term), ``u^T M = 0`` with ``u`` mostly along joint k a degenerate row k (joint k's equation).
Where the robot's own M is that close to singular, the check cannot tell (inconclusive).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Rounding allowance of a singular value, in units of machine epsilon times nv times the largest one.
SINGULAR_ROUNDING = 64.0
EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class DegenerateMass:
    """The first state where the model's M is singular or indefinite and the robot's is not.

    Attributes:
        index: index of the state in the batch given.
        kind: ``singular``, ``indefinite`` or ``non-finite``.
        value: the smallest singular value (singular), the smallest eigenvalue of the symmetric
            part (indefinite) [SI], or NaN (non-finite).
        reference_value: the robot's smallest singular value (eigenvalue) there [SI].
        text: one line naming the joint of the degenerate column or row.
    """

    index: int
    kind: str
    value: float
    reference_value: float
    text: str


def _joint(k: int, names: list[str] | None) -> str:
    return f"joint {k + 1}" + (f" ({names[k]})" if names and k < len(names) else "")


def _direction(vector: np.ndarray) -> int:
    return int(np.argmax(np.abs(vector)))


def degenerate_mass(
    mm: np.ndarray,
    mm_ref: np.ndarray,
    tol_m: float,
    names: list[str] | None = None,
    *,
    definite: bool = False,
) -> tuple[DegenerateMass | None, np.ndarray]:
    """Find the states where the model's M is singular (or indefinite) beyond what a tolerance allows.

    Args:
        mm: the model's M at the states [SI], shape (N, nv, nv).
        mm_ref: the robot's M at the same states [SI], shape (N, nv, nv).
        tol_m: error a model within tolerance may have per entry of M [SI].
        names: joint names, in state order, for the text.
        definite: also call an indefinite M degenerate (for a Cholesky factorization).

    Returns:
        ``(finding, unclear)``: the first degenerate state where the robot's M is not (``None``
        when there is none), and a boolean mask (N,) of the states where the model's M is
        degenerate but the robot's is itself within ``nv tol_m`` of singular (the check cannot tell).
    """
    n, nv = mm.shape[:2]
    finite = np.isfinite(mm).all(axis=(1, 2))
    sv = np.full((n, nv), np.nan)
    u = np.zeros((n, nv, nv))
    vt = np.zeros((n, nv, nv))
    if np.any(finite):
        u[finite], sv[finite], vt[finite] = np.linalg.svd(mm[finite])
    sv_ref = np.linalg.svd(mm_ref, compute_uv=False)
    margin = nv * tol_m
    singular = finite & (sv[:, -1] <= SINGULAR_ROUNDING * nv * EPS * sv[:, 0] + np.finfo(float).tiny)
    low = np.full(n, np.nan)
    eig_vec = np.zeros((n, nv, nv))
    ref_low = sv_ref[:, -1]
    indefinite = np.zeros(n, dtype=bool)
    if definite and np.any(finite):
        sym = 0.5 * (mm[finite] + np.swapaxes(mm[finite], 1, 2))
        eig, vec = np.linalg.eigh(sym)
        low[finite], eig_vec[finite] = eig[:, 0], vec
        indefinite = finite & ~singular & (low <= SINGULAR_ROUNDING * nv * EPS * np.abs(sv[:, 0]))
        ref_low = np.where(indefinite, np.linalg.eigvalsh(mm_ref)[:, 0], ref_low)
    bad = ~finite | singular | indefinite
    judged = bad & (ref_low > margin)
    unclear = bad & ~judged
    if not np.any(judged):
        return None, unclear
    i = int(np.flatnonzero(judged)[0])
    if not finite[i]:
        rows, cols = np.nonzero(~np.isfinite(mm[i]))
        text = (
            f"the model's M has a non-finite entry (NaN or inf) in the column of {_joint(int(cols[0]), names)} "
            f"(the qdd{int(cols[0]) + 1} term), row of {_joint(int(rows[0]), names)}"
        )
        return DegenerateMass(i, "non-finite", float("nan"), float(ref_low[i]), text), unclear
    if singular[i]:
        col, row = _direction(vt[i, -1]), _direction(u[i, :, -1])
        text = (
            f"the model's M is singular (smallest singular value {sv[i, -1]:.3g}, the robot's {ref_low[i]:.6g}): "
            f"M v = 0 with v mostly {_joint(col, names)} (a degenerate column: the qdd{col + 1} term), "
            f"u^T M = 0 with u mostly {_joint(row, names)} (a degenerate row: tau{row + 1}'s equation)"
        )
        return DegenerateMass(i, "singular", float(sv[i, -1]), float(ref_low[i]), text), unclear
    k = _direction(eig_vec[i, :, 0])
    text = (
        f"the model's M is indefinite (smallest eigenvalue of its symmetric part {low[i]:.6g}, the robot's "
        f"{ref_low[i]:.6g}): its eigenvector is mostly {_joint(k, names)} (row and column {k + 1}: the qdd{k + 1} "
        f"term of tau{k + 1})"
    )
    return DegenerateMass(i, "indefinite", float(low[i]), float(ref_low[i]), text), unclear
