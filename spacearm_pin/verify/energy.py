"""Energy balance along short simulated motions of a hand model, with an error-controlled integrator.

The model is simulated under a smooth torque from a few states: ``qdd = M^-1 (tau - h)``, with
the work of the non-gravity torques integrated alongside. A Lagrangian model satisfies
``int (tau - g) . qd dt = T(t_end) - T(0)``, ``T = 1/2 qd' M qd`` (everything from the model).

* **Excitation scaled to the robot**: ``tau = g_ref(q) + M_ref(q0) alpha sin(2 pi t / T)``, Pinocchio's
  gravity along the motion (the balance holds for any torque, the work counting ``tau - g`` of
  the model) and ``alpha`` random accelerations of size :data:`~.states.ACCELERATION_SCALE`, so
  that every robot, light or heavy, with or without gravity, moves by about the same angles.
* **Error control**: fixed-step RK4 with step doubling; the residual's change between ``N`` and
  ``2N`` steps, divided by 15, estimates the integration error of the finer one (order 4). Steps
  double until that estimate is below what a model within tolerance may produce, up to
  :data:`MAX_STEPS`.
* **Tolerance**: a model within ``rtol``/``atol`` may have torques off by ``tol_tau`` and M off by
  ``tol_M`` per entry, which changes the balance by up to ``T |qd|_1 tol_tau + nv tol_M (|qd|^2 +
  T |qd| |qdd|)``; the whole change of the residual between ``N`` and ``2N`` steps (15 times the
  asymptotic error estimate, safe before the asymptotic regime too) and rounding come on top.
* **A degenerate M** (singular or indefinite where the robot's is not, see :mod:`.degenerate`)
  along a motion fails the check, naming the joint of the degenerate column or row.
* **Inconclusive** (not a failure) when the motion leaves the velocity range the check can judge
  (diverges), when M becomes singular along the way where the robot's is too, when the model fails on a state of the
  check's own making, or when the error estimate stays above what could be detected.

Written out rather than ``scipy.integrate``, whose import (about 0.4 s) would cost more than a
whole 300 000-state verification.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .degenerate import degenerate_mass
from .models import DynamicsModel, ModelError
from .states import ACCELERATION_SCALE

#: Duration [s] of each motion.
ENERGY_DURATION = 0.3
#: Motions simulated.
ENERGY_MOTIONS = 4
#: RK4 steps of the first, coarsest pass.
FIRST_STEPS = 8
#: Most RK4 steps of the finest pass.
MAX_STEPS = 256
#: The integration error estimate should be below this share of what a model within tolerance may produce.
ERROR_SHARE = 1.0
#: A motion whose joint speed exceeds this multiple of its expected range is called diverged.
DIVERGENCE_FACTOR = 20.0
#: Rounding allowance of the balance, in machine epsilons of the energy scale per step.
ROUNDING_PER_STEP = 64.0
#: Largest ratio of the Cholesky factor's diagonal entries (about sqrt(cond M)) along a motion.
MAX_CHOLESKY_RATIO = 1e6
EPS = float(np.finfo(float).eps)


class _Inconclusive(Exception):
    """The motion cannot be judged (the reason is the message)."""


class _Degenerate(Exception):
    """The model's M cannot be solved with along the motion where the robot's can: a finding.

    Attributes:
        value: the smallest singular value or eigenvalue of the model's M [SI].
        margin: how far below the robot's a model within tolerance may be [SI].
    """

    def __init__(self, text: str, value: float, margin: float):
        super().__init__(text)
        self.value, self.margin = value, margin


def _rk4(rhs: Callable[[float, np.ndarray], np.ndarray], y0: np.ndarray, duration: float, steps: int, vmax: np.ndarray):
    """Fixed-step RK4 of ``y' = rhs(t, y)`` for a batch of motions, rows of ``y0`` (K, 2 nv + 1).

    Returns:
        ``(y_end, top_v, top_a)``: end states, and per motion the largest speed and acceleration.
    """
    nv = (y0.shape[1] - 1) // 2
    y, dt = y0.copy(), duration / steps
    top_v, top_a = np.max(np.abs(y0[:, nv : 2 * nv]), axis=1), np.zeros(len(y0))
    for i in range(steps):
        t = i * dt
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        speed = np.max(np.abs(y[:, nv : 2 * nv]), axis=1)
        if not np.all(np.isfinite(y)) or np.any(speed > vmax):
            k = int(np.argmax(~np.isfinite(speed) | (speed > vmax)))
            raise _Inconclusive(
                f"the motion diverged (joint speed {speed[k]:.3g} beyond {vmax[k]:.3g} at t = {t + dt:.3g} s)"
            )
        top_v = np.maximum(top_v, speed)
        top_a = np.maximum(top_a, np.max(np.abs(k1[:, nv : 2 * nv]), axis=1))
    return y, top_v, top_a


def _motions(
    model: DynamicsModel,
    q0: np.ndarray,
    qd0: np.ndarray,
    support: Callable[[np.ndarray], np.ndarray] | None,
    amplitude: np.ndarray,
    rtol: float,
    atol: float,
    reference_mass: Callable[[np.ndarray], np.ndarray] | None = None,
    names: list[str] | None = None,
) -> list[tuple[bool | None, str, float, float]]:
    """Motions from the rows of ``q0``, ``qd0`` (K, nv), integrated as one batch.

    Returns a ``(verdict, text, residual, tolerance)`` per motion.

    Raises:
        _Inconclusive: when any motion cannot be judged (the caller then runs them one by one).
        _Degenerate: when the model's M is singular or indefinite along a motion where the
            robot's (``reference_mass``) is not (see :mod:`.degenerate`).
    """
    count, nv = q0.shape
    omega = 2 * np.pi / ENERGY_DURATION
    vmax = DIVERGENCE_FACTOR * (np.max(np.abs(qd0), axis=1) + ACCELERATION_SCALE * ENERGY_DURATION + 1.0)
    seen_tau, seen_mass = np.zeros(count), np.zeros(count)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        nonlocal seen_tau, seen_mass
        q, qd = y[:, :nv], y[:, nv : 2 * nv]
        try:
            mm = model.mass_matrix(q)
            velocity, gravity = model.bias_parts(q, qd)
        except ModelError as exc:
            raise _Inconclusive(f"on a state of the check's own motion, {exc}") from None
        tau = amplitude * np.sin(omega * t) + (0.0 if support is None else support(q))
        force = tau - velocity - gravity
        try:
            # Cholesky: fails on an indefinite M; its diagonal bounds the conditioning (cheaply)
            diag = np.abs(np.diagonal(np.linalg.cholesky(0.5 * (mm + np.swapaxes(mm, 1, 2))), axis1=1, axis2=2))
            if not np.all(diag.min(axis=1) > diag.max(axis=1) / MAX_CHOLESKY_RATIO):
                raise np.linalg.LinAlgError
            qdd = np.linalg.solve(mm, force[..., None])[..., 0]
        except np.linalg.LinAlgError:
            _judge_mass(mm, q, t)
            raise _Inconclusive(f"the model's M became singular along the motion (t = {t:.3g} s)") from None
        seen_tau = np.maximum.reduce([seen_tau, np.max(np.abs(tau - gravity), axis=1), np.max(np.abs(force), axis=1)])
        seen_mass = np.maximum(seen_mass, np.max(np.abs(mm), axis=(1, 2)))
        return np.concatenate([qd, qdd, np.einsum("ni,ni->n", tau - gravity, qd)[:, None]], axis=1)

    def _judge_mass(mm: np.ndarray, q: np.ndarray, t: float) -> None:
        """Raise :class:`_Degenerate` when the model's M fails where the robot's would not."""
        if reference_mass is None:
            return
        mm_ref = reference_mass(q)
        tol_m = rtol * float(np.max(np.abs(mm_ref))) + atol
        found, _ = degenerate_mass(mm, mm_ref, tol_m, names, definite=True)
        if found is not None:
            state = np.round(q[found.index], 4).tolist()
            raise _Degenerate(f"{found.text}, at t = {t:.3g} s, q = {state}", found.value, nv * tol_m)

    def kinetic(y: np.ndarray) -> np.ndarray:
        qd = y[:, nv : 2 * nv]
        try:
            return 0.5 * np.einsum("ni,nij,nj->n", qd, model.mass_matrix(y[:, :nv]), qd)
        except ModelError as exc:
            raise _Inconclusive(f"on a state of the check's own motion, {exc}") from None

    y0 = np.concatenate([q0, qd0, np.zeros((count, 1))], axis=1)
    t0 = kinetic(y0)

    def residual(steps: int) -> tuple[np.ndarray, ...]:
        y, top_v, top_a = _rk4(rhs, y0, ENERGY_DURATION, steps, vmax)
        t1 = kinetic(y)
        work = y[:, -1]
        return work - (t1 - t0), top_v, top_a, np.maximum.reduce([np.abs(work), t0, t1]), work

    steps = FIRST_STEPS
    coarse = residual(steps)
    while True:
        fine = residual(2 * steps)
        error = np.abs(fine[0] - coarse[0]) / 15.0
        top_v, top_a, energy = fine[1], fine[2], fine[3]
        tol_tau = rtol * seen_tau + atol
        tol_m = rtol * seen_mass + atol
        allowance = (
            ENERGY_DURATION * nv * top_v * tol_tau
            + nv * tol_m * (nv * top_v**2 + ENERGY_DURATION * nv * top_v * top_a)
            + ROUNDING_PER_STEP * EPS * energy * 2 * steps
        )
        if np.all(error <= ERROR_SHARE * allowance) or 2 * steps >= MAX_STEPS:
            break
        steps, coarse = 2 * steps, fine
    # the whole change between N and 2N steps, not only its asymptotic 1/15
    tol = allowance + 15.0 * error
    out: list[tuple[bool | None, str, float, float]] = []
    for k in range(count):
        best, work = float(fine[0][k]), float(fine[4][k])
        if error[k] > allowance[k]:
            out.append(
                (
                    None,
                    f"integration error estimate {error[k]:.3g} J above the {allowance[k]:.3g} J a model within "
                    f"tolerance may produce, at {2 * steps} steps",
                    best,
                    float(tol[k]),
                )
            )
            continue
        text = (
            f"work of (tau - g) {work:.6g} J against a change of kinetic energy {work - best:.6g} J: "
            f"difference {best:.3g} J (tolerance {tol[k]:.3g} J, {2 * steps} RK4 steps)"
        )
        out.append((bool(abs(best) <= tol[k]), text, best, float(tol[k])))
    return out


def energy_balance(
    model: DynamicsModel,
    q: np.ndarray,
    qd: np.ndarray,
    mm_ref: np.ndarray,
    *,
    seed: int,
    rtol: float,
    atol: float,
    support: Callable[[np.ndarray], np.ndarray] | None = None,
    reference_mass: Callable[[np.ndarray], np.ndarray] | None = None,
    names: list[str] | None = None,
):
    """Energy balance of :data:`ENERGY_MOTIONS` motions of the model from the first states.

    Args:
        model: the hand model.
        q: start positions [rad or m], shape (N, nv) (the first few are used).
        qd: start velocities [rad/s or m/s], shape (N, nv).
        mm_ref: Pinocchio's M at ``q`` [SI], shape (N, nv, nv): scales the excitation.
        seed: seed of the excitation.
        rtol: relative tolerance of the comparison.
        atol: absolute tolerance [N m or N].
        support: Pinocchio's gravity torques [N m or N], (N, nv), as a function of positions (N, nv);
            ``None`` for zero gravity.
        reference_mass: the robot's M [SI], (N, nv, nv), as a function of positions (N, nv): where
            the model's M cannot be factored along a motion but the robot's can, the check fails
            (naming the joint); ``None``: such a motion is inconclusive.
        names: joint names in state order, for the messages.

    Returns:
        A :class:`~.structure.StructuralCheck` named ``energy_balance``.
    """
    from .structure import StructuralCheck

    count = min(ENERGY_MOTIONS, len(q))
    gen = np.random.default_rng(seed + 1)
    alphas = gen.normal(size=(count, q.shape[1])) * ACCELERATION_SCALE
    amplitudes = np.einsum("nij,nj->ni", mm_ref[:count], alphas)
    extra = (reference_mass, names)
    try:  # all motions in one batch; one by one only when one of them cannot be judged
        results = _motions(model, q[:count], qd[:count], support, amplitudes, rtol, atol, *extra)
    except (_Inconclusive, _Degenerate):
        results = []
        for i in range(count):
            try:
                one = slice(i, i + 1)
                results += _motions(model, q[one], qd[one], support, amplitudes[one], rtol, atol, *extra)
            except _Inconclusive as exc:
                results.append((None, str(exc), float("nan"), float("nan")))
            except _Degenerate as exc:
                results.append((False, str(exc), exc.value, exc.margin))
    failed = [i for i, r in enumerate(results) if r[0] is False]
    passed = [i for i, r in enumerate(results) if r[0] is True]
    unclear = [i for i, r in enumerate(results) if r[0] is None]
    head = f"{count} motions of {ENERGY_DURATION} s"
    note = "; inconclusive: " + "; ".join(f"motion {i + 1}: {results[i][1]}" for i in unclear) if unclear else ""
    if failed:
        i = max(failed, key=lambda k: abs(results[k][2]) / results[k][3])
        return StructuralCheck(
            "energy_balance", False, results[i][2], results[i][3], f"{head}, motion {i + 1}: {results[i][1]}{note}"
        )
    if passed:
        i = max(passed, key=lambda k: abs(results[k][2]) / results[k][3])
        return StructuralCheck(
            "energy_balance",
            True,
            results[i][2],
            results[i][3],
            f"{head}, worst: motion {i + 1}: {results[i][1]}{note}",
        )
    return StructuralCheck("energy_balance", None, float("nan"), float("nan"), f"inconclusive: {head}{note}")
