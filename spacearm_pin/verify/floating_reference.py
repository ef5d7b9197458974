"""The reference of ``verify --base floating``: the arm's reduced dynamics on a free satellite.

With the satellite free (zero momentum, zero base wrench, zero gravity) the joints obey
``H*(q) qdd + c*(q, qd) = tau`` (:mod:`~spacearm_pin.model.floating_dynamics`). The torques are
Pinocchio's full-system RNEA at the base twist and acceleration that zero momentum and zero
base wrench imply (:class:`~spacearm_pin.model.floating_inverse.ReducedInverseDynamics`); the
term split is inertial ``H* qdd`` and velocity ``c*``; there is no gravity.

At zero momentum the reduced motion is Lagrangian with the kinetic energy ``qd^T H* qd / 2``
(the momentum map's curvature terms carry the momentum, which is zero), so ``c* = C* qd`` with
``C*`` the Christoffel matrix of ``H*``: :meth:`FloatingReference.coriolis_matrix` builds it
from central differences of ``H*`` (Richardson-extrapolated, error about 1e-8 of ``|H*|``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.floating import FloatingRobot
from ..model.floating_inverse import ReducedInverseDynamics

#: Factor on ``eps * m |c|^2 / lambda_min(I_C)``: the rounding a hand model inherits from the base
#: block of the CRBA (``I_C + m [c]x^T [c]x``), whose ``I_C`` is lost to that relative precision.
#: A 1e12 kg satellite with its CoM 1 m from base_link: 5e8, so rtol at least 4.9e-7 (a
#: textbook model solving with that block differs from the reference by 2e-8).
CONDITIONING_SAFETY = 4.0
#: Step [rad or m] of the central differences of ``H*``.
INERTIA_DIFF_STEP = 1e-4


class FloatingReference:
    """Reference dynamics of the arm on a free satellite, with :class:`~.reference.PinocchioReference`'s interface.

    Args:
        robot: the arm on its satellite.
        fixed_model: the same URDF with a fixed base (joint order, parents and types for the
            diagnosis).
        jobs: threads for the batched RNEA.
    """

    zero_gravity = True
    #: How the report names the base.
    base = "free-floating (the satellite moves: zero momentum, zero base wrench, zero gravity)"

    def __init__(self, robot: FloatingRobot, fixed_model: pin.Model, jobs: int = 1):
        self.robot = robot
        self.model = fixed_model
        self.dynamics = ReducedInverseDynamics(robot, jobs)
        #: The relative precision a model computed from Pinocchio's H_b matrix can reach (see
        #: :data:`CONDITIONING_SAFETY`): the verifier's rtol is not set below it.
        self.min_rtol = CONDITIONING_SAFETY * float(np.finfo(float).eps) * self.dynamics.cancellation_ratio
        self.precision_note = (
            f"the satellite's mass far from base_link's origin (m |c|^2 / I_C_min = "
            f"{self.dynamics.cancellation_ratio:.3g}) limits any model built from the 6x6 base inertia about that "
            f"origin to a relative precision of about {self.min_rtol:.2g}"
        )
        sat = robot.satellite
        self.note = (
            f"the satellite ({sat.mass:g} kg, CoM {np.round(sat.com, 4).tolist()} m in base_link, "
            f"principal moments {np.round(np.linalg.eigvalsh(sat.inertia), 4).tolist()} kg m^2); the reference is "
            "the reduced dynamics H*(q) qdd + c*(q, qd)"
        )

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Reduced joint torques [N m or N], shape (N, n), for states of shape (N, n)."""
        return self.dynamics(q, qd, qdd)

    def terms(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, ...]:
        """Inertial ``H* qdd``, velocity ``c*``, gravity (zero) and the total, each (N, n)."""
        total, velocity = self.dynamics.with_velocity_part(q, qd, qdd)
        return total - velocity, velocity, np.zeros_like(total), total

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Generalized inertia matrices ``H*(q)`` [SI], shape (N, n, n)."""
        return self.dynamics.generalized_inertias(q)

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``c*(q, qd)`` [SI], shape (N, n)."""
        return self.rnea(q, qd, np.zeros_like(qd))

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Zero: the satellite is in orbit. Shape (N, n)."""
        return np.zeros_like(np.atleast_2d(q))

    def aba(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Forward dynamics ``H*^-1 (tau - c*)`` [SI], shape (N, n)."""
        rhs = np.asarray(tau, dtype=float) - self.bias(q, qd)
        return np.linalg.solve(self.mass_matrix(q), rhs[:, :, None])[:, :, 0]

    def coriolis_matrix(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Christoffel matrix ``C*(q, qd)`` of ``H*`` [SI], shape (N, n, n); ``C* qd = c*``."""
        q, qd = np.atleast_2d(q), np.atleast_2d(qd)
        n_states, n = q.shape
        # H* at q +- h e_k and q +- 2h e_k for every state and joint, in one batch: (N, n, 4, n, n)
        offsets = np.array([1.0, -1.0, 2.0, -2.0])[None, :, None] * INERTIA_DIFF_STEP * np.eye(n)[:, None, :]
        shifted = q[:, None, None, :] + offsets[None]
        inertia = self.dynamics.generalized_inertias(shifted.reshape(-1, n)).reshape(n_states, n, 4, n, n)
        d1 = (inertia[:, :, 0] - inertia[:, :, 1]) / (2 * INERTIA_DIFF_STEP)
        d2 = (inertia[:, :, 2] - inertia[:, :, 3]) / (4 * INERTIA_DIFF_STEP)
        derivative = (4 * d1 - d2) / 3  # derivative[s, k] = dH*/dq_k, Richardson-extrapolated
        # C_ij = sum_k 1/2 (dH_ij/dq_k + dH_ik/dq_j - dH_jk/dq_i) qd_k
        dk = np.einsum("skij,sk->sij", derivative, qd)
        dj = np.einsum("sjik,sk->sij", derivative, qd)
        di = np.einsum("sijk,sk->sij", derivative, qd)
        return 0.5 * (dk + dj - di)


#: Names under which a user's module gives its generalized Jacobian ``J*(q)``.
JACOBIAN_NAMES = ("generalized_jacobian", "J_star")
#: Relative tolerance of the generalized Jacobian check (of its largest entry), and its floor.
JACOBIAN_RTOL, JACOBIAN_ATOL = 1e-8, 1e-12


def check_generalized_jacobian(function, reference: FloatingReference, q: np.ndarray, name: str = "model"):
    """The user's ``J*(q)`` against the generalized Jacobian of the tool frame, at the states ``q`` (N, n).

    Args:
        function: ``J*(q)`` for one configuration [rad or m], shape (n,), returning (6, n) (linear
            then angular rows, inertial axes) or (3, n) (the linear rows only).
        reference: the reference (its robot and tool frame).
        q: states, shape (N, n).
        name: the model's name, for errors.

    Returns:
        A :class:`~spacearm_pin.verify.structure.StructuralCheck` ``generalized_jacobian``.

    Raises:
        ModelError: the function raises or returns the wrong shape or non-finite numbers.
    """
    from ..model.floating_dynamics import generalized_jacobian
    from .models import ModelError, describe_exception
    from .structure import StructuralCheck

    worst, scale, at = 0.0, 0.0, (0, 0, 0)
    for s, qq in enumerate(np.atleast_2d(q)):
        try:
            given = np.asarray(function(qq.copy()), dtype=float)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # the user's code: any error (sys.exit too) is the model's
            raise ModelError(name, f"generalized_jacobian {describe_exception(exc)}") from None
        expected = generalized_jacobian(reference.robot, qq)
        n = expected.shape[1]
        if given.shape not in ((6, n), (3, n)):
            raise ModelError(name, f"generalized_jacobian returned shape {given.shape}, expected (6, {n}) or (3, {n})")
        if not np.all(np.isfinite(given)):
            raise ModelError(name, f"generalized_jacobian returned a value that is not finite at q = {qq.tolist()}")
        diff = np.abs(given - expected[: given.shape[0]])
        scale = max(scale, float(np.max(np.abs(expected))))
        if diff.max() > worst:
            index = np.unravel_index(int(np.argmax(diff)), diff.shape)
            worst, at = float(diff.max()), (s, int(index[0]), int(index[1]))
    tol = JACOBIAN_RTOL * scale + JACOBIAN_ATOL
    s, row, col = at
    part = "linear" if row < 3 else "angular"
    return StructuralCheck(
        "generalized_jacobian",
        worst <= tol,
        worst,
        tol,
        f"max |J* - reference| = {worst:.3g} over {len(np.atleast_2d(q))} states (tolerance {tol:.3g}); worst entry: "
        f"{part} row {row % 3 + 1}, joint {col + 1}, at q = {np.round(np.atleast_2d(q)[s], 4).tolist()}",
    )
