"""A pytest helper for users' own test suites: ``assert_dynamics_match``.

Example::

    from spacearm_pin.testing import assert_dynamics_match

    def test_my_derivation():
        assert_dynamics_match(my_tau, urdf="my_robot.urdf", samples=500, rtol=1e-8)
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .constants import DEFAULT_ATOL, DEFAULT_RTOL
from .model import load_robot
from .verify.harness import VerificationReport, verify_dynamics
from .verify.models import DynamicsModel


def _describe(report: VerificationReport) -> str:
    lines = [
        f"dynamics model {report.model} does not match Pinocchio on {report.urdf.name} (seed {report.states.seed}):"
    ]
    for jr in report.failing:
        part = jr.worst_part
        err = jr.parts[part]
        state = report.states.state(err.state)
        lines.append(
            f"  joint {jr.joint} ({jr.name}): {part} term off by {err.max_abs:.4g} "
            f"({err.max_rel:.3g} of its scale {jr.scale:.4g}) at {state['label']} state "
            + " ".join(f"{k}={np.round(state[k], 6).tolist()}" for k in ("q", "v", "a"))
        )
        if jr.diagnosis:
            lines.append(
                f"    hint (R^2 {jr.diagnosis_r2:.4f}): residual ≈ " + " + ".join(str(t) for t in jr.diagnosis)
            )
    for check in report.structural:
        if check.passed is False:
            lines.append(f"  structural check {check.name} failed: {check.detail}")
    return "\n".join(lines)


def assert_dynamics_match(
    tau: Callable[..., Any] | None = None,
    *,
    urdf: str | Path | None = None,
    samples: int = 500,
    seed: int = 0,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    gravity: tuple[float, float, float] | None = None,
    batched: bool = False,
    mass_matrix: Callable[..., Any] | None = None,
    bias: Callable[..., Any] | None = None,
    structure: bool = True,
) -> VerificationReport:
    """Assert that a hand-derived inverse-dynamics model matches Pinocchio.

    Args:
        tau: ``tau(q, v, a) -> tau`` [N m or N] per state (arrays of shape (nv,)), or on
            batches of shape (N, nv) with ``batched=True``. State vectors are in Pinocchio's
            joint order, angles [rad] for continuous joints too.
        urdf: the robot; ``None`` means the paper's arm.
        samples: random states (the structured probes come on top).
        seed: seed of the random states.
        rtol: relative tolerance, of each joint's largest reference torque.
        atol: absolute tolerance [N m or N].
        gravity: gravity [m/s^2] in the base frame; ``None`` is zero gravity.
        batched: ``tau`` takes and returns batches.
        mass_matrix: ``M(q)`` per state, instead of (or with) ``tau``.
        bias: ``h(q, v) = C qd + g`` per state, with ``mass_matrix``.
        structure: also require the structural checks to pass.

    Returns:
        The report, when the model matches.

    Raises:
        AssertionError: naming each failing joint, the term class (inertial, velocity,
            gravity), the error, the worst state and the seed, with the diagnosis hint.
    """
    nv = load_robot(urdf, gravity=gravity, with_visuals=False).model.nv
    name = getattr(tau, "__name__", "model") if tau is not None else "M/h model"
    model = DynamicsModel(
        name,
        nv,
        tau=None if batched else tau,
        tau_batch=tau if batched else None,
        mass_matrix=mass_matrix,
        bias=bias,
    )
    report = verify_dynamics(
        model, urdf, samples=samples, seed=seed, rtol=rtol, atol=atol, gravity=gravity, structure=structure
    )
    if not report.passed:
        raise AssertionError(_describe(report))
    return report
