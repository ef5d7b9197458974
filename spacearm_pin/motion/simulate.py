"""Forward simulation from torque inputs (paper sec. 2.1): ``solve_ivp`` on Pinocchio's ABA.

The state is ``(q, qd, W)`` with ``W = int tau . qd dt`` the work of the joint torques, so the
energy balance ``W = T(end) - T(0)`` (zero gravity; with gravity the potential is added)
comes out of the same integration. Joint-range events report when a joint leaves its range
and can stop the simulation there. A hand model (any
:class:`~spacearm_pin.verify.models.DynamicsModel`) can replace ABA for comparison.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..constants import SIM_ATOL, SIM_RTOL
from ..exceptions import SpacearmError, SpacearmRuntimeError
from ..finite import MAX_ROWS, check_size

#: Most evaluations of the dynamics in one simulation (about 16 us each: 8 s of work).
MAX_RHS_EVALUATIONS = 500_000
#: A mass matrix whose smallest eigenvalue is below this fraction of its largest diagonal
#: element [kg m^2, kg] is singular.
SINGULAR_MASS_RTOL = 1e-12
#: Smallest relative tolerance ``solve_ivp`` accepts (100 machine epsilons).
MIN_RTOL = 100 * float(np.finfo(float).eps)

TorqueInput = (
    np.ndarray | Sequence[tuple[float, Sequence[float]]] | Callable[[float, np.ndarray, np.ndarray], np.ndarray]
)


@dataclass(frozen=True)
class RangeEvent:
    """A joint leaving its range.

    Attributes:
        t: time [s].
        joint: 1-based joint index.
        bound: ``lower`` or ``upper``.
        limit: the limit [rad].
    """

    t: float
    joint: int
    bound: str
    limit: float


@dataclass
class SimulationResult:
    """Result of :func:`simulate`.

    Attributes:
        t: output times [s], shape (N,).
        q: joint angles [rad], shape (N, nv).
        qd: joint velocities [rad/s], shape (N, nv).
        tau: applied torques [N m], shape (N, nv).
        events: joint-range events, in time order.
        stopped: True when stopped at the first range event.
        work: work of the torques [J] at each output time, shape (N,).
        kinetic: kinetic energy [J] (Pinocchio) at each output time, shape (N,).
        potential: potential energy [J] (Pinocchio, zero in micro-gravity), shape (N,).
        model_name: ``aba`` or the hand model's name.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    events: list[RangeEvent] = field(default_factory=list)
    stopped: bool = False
    work: np.ndarray = field(default_factory=lambda: np.zeros(0))
    kinetic: np.ndarray = field(default_factory=lambda: np.zeros(0))
    potential: np.ndarray = field(default_factory=lambda: np.zeros(0))
    model_name: str = "aba"

    @property
    def energy_error(self) -> float:
        """Largest ``|W - (T + V - T0 - V0)|`` [J] over the output times."""
        balance = self.work - (self.kinetic + self.potential - self.kinetic[0] - self.potential[0])
        return float(np.max(np.abs(balance)))

    def table(self) -> tuple[list[str], np.ndarray]:
        """CSV columns ``t,q1..,dq1..,tau1..,kinetic,work`` and the rows, shape (N, 3 nv + 3)."""
        nv = self.q.shape[1]
        columns = ["t"] + [f"{p}{j + 1}" for p in ("q", "dq", "tau") for j in range(nv)] + ["kinetic", "work"]
        return columns, np.column_stack([self.t, self.q, self.qd, self.tau, self.kinetic, self.work])

    def summary(self, torque: np.ndarray) -> dict[str, Any]:
        """JSON-ready figures: final state [rad, rad/s], range events, energy balance [J].

        Args:
            torque: the constant joint torques [N m] of the run, shape (nv,).
        """
        return {
            "model": self.model_name,
            "torque_Nm": np.asarray(torque, dtype=float).tolist(),
            "rows": len(self.t),
            "t_end_s": float(self.t[-1]),
            "q_final_rad": self.q[-1].tolist(),
            "v_final_rad_s": self.qd[-1].tolist(),
            "events": event_dicts(self.events),
            "stopped_at_limit": self.stopped,
            "energy": {
                "work_J": float(self.work[-1]),
                "delta_kinetic_J": float(self.kinetic[-1] - self.kinetic[0]),
                "delta_potential_J": float(self.potential[-1] - self.potential[0]),
                "balance_error_J": self.energy_error,
            },
        }


def range_events(lower: np.ndarray, upper: np.ndarray, positions: np.ndarray, stop_at_limits: bool) -> list:
    """``solve_ivp`` events of joints leaving their ranges.

    Args:
        lower: lower limits [rad or m], shape (n,); ``-inf``: none.
        upper: upper limits [rad or m], shape (n,); ``inf``: none.
        positions: index of each joint's position in the integrated state ``y``, shape (n,);
            a negative index: no event (a continuous joint, whose angle is not in ``y``).
        stop_at_limits: the events are terminal (the integration stops at the first).

    Returns:
        The event functions, each carrying ``(joint index, bound, limit)`` in ``.meta``.
    """
    events = []
    for k, index in enumerate(np.asarray(positions, dtype=int)):
        for bound, limit in (("lower", lower[k]), ("upper", upper[k])):
            if index < 0 or not np.isfinite(limit):
                continue

            def ev(t, y, index=int(index), limit=float(limit)):
                return y[index] - limit

            ev.terminal = stop_at_limits  # type: ignore[attr-defined]  # solve_ivp reads these attributes
            ev.direction = -1 if bound == "lower" else 1  # type: ignore[attr-defined]
            ev.meta = (k, bound, float(limit))  # type: ignore[attr-defined]
            events.append(ev)
    return events


def events_found(events: list, sol) -> list[RangeEvent]:
    """The :class:`RangeEvent` s of a ``solve_ivp`` solution run with :func:`range_events`, in time order."""
    found = []
    for ev, times in zip(events, sol.t_events or [], strict=False):
        k, bound, limit = ev.meta
        found += [RangeEvent(float(t), k + 1, bound, limit) for t in times]
    return sorted(found, key=lambda e: e.t)


def rows_with_stop(sol) -> tuple[np.ndarray, np.ndarray]:
    """A ``solve_ivp`` solution's times (N,) and states (N, m), ending at a terminal event.

    Stopped by a terminal event, ``solve_ivp`` returns the output times before it only: the
    state at the event (the joint at its limit) is appended as the last row.
    """
    t, y = sol.t, sol.y.T
    if sol.status == 1:
        stops = [(ts[-1], ys[-1]) for ts, ys in zip(sol.t_events, sol.y_events, strict=True) if len(ts)]
        t_stop, y_stop = max(stops, key=lambda pair: pair[0])
        if len(t) == 0 or t_stop > t[-1]:
            t, y = np.append(t, t_stop), np.vstack([y, y_stop])
    return t, y


def format_events(events: list[dict[str, Any]]) -> list[str]:
    """Terminal lines of range events (``summary["events"]``)."""
    return [
        f"t = {e['t_s']:.4g} s: joint {e['joint']} leaves its range at its {e['bound']} limit {e['limit_rad']:.6g} rad"
        for e in events
    ]


def event_dicts(events: list[RangeEvent]) -> list[dict[str, Any]]:
    """JSON-ready range events."""
    return [{"t_s": e.t, "joint": e.joint, "bound": e.bound, "limit_rad": e.limit} for e in events]


def format_simulation(summary: dict[str, Any]) -> str:
    """Terminal text of :meth:`SimulationResult.summary`."""
    energy = summary["energy"]
    lines = [
        f"simulated {summary['t_end_s']:g} s ({summary['rows']} rows, {summary['model']})",
        f"final q [rad]    {np.round(summary['q_final_rad'], 6).tolist()}",
        f"final qd [rad/s] {np.round(summary['v_final_rad_s'], 6).tolist()}",
    ]
    lines += format_events(summary["events"])
    lines.append(
        f"energy: work {energy['work_J']:.6g} J, change of kinetic energy {energy['delta_kinetic_J']:.6g} J "
        f"(balance error {energy['balance_error_J']:.3g} J)"
    )
    return "\n".join(lines)


def torque_function(torque: TorqueInput, nv: int) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    """Normalise a torque input to ``tau(t, q, qd)``.

    Args:
        torque: constant torques [N m] (shape (nv,)); a piecewise-constant schedule
            ``[(t_start, torques), ...]`` (t_start [s] increasing, the first 0); or a
            function ``tau(t, q, qd)``.
        nv: number of joints.

    Raises:
        SpacearmError: wrong lengths or an unordered schedule.
    """
    if callable(torque):
        return torque
    arr = np.asarray(torque, dtype=object)
    if arr.ndim == 1 and len(arr) == nv and all(np.isscalar(x) for x in arr):
        const = np.asarray(torque, dtype=float)
        return lambda t, q, v: const
    starts = np.array([float(s) for s, _ in torque])
    values = np.array([np.asarray(v, dtype=float) for _, v in torque])
    if values.ndim != 2 or values.shape[1] != nv:
        raise SpacearmError(f"torque schedule entries must have {nv} torques")
    if starts[0] != 0.0 or np.any(np.diff(starts) <= 0):
        raise SpacearmError("torque schedule start times must begin at 0 and increase")
    return lambda t, q, v: values[max(0, int(np.searchsorted(starts, t, side="right")) - 1)]


def sampled_torques(t: np.ndarray, tau: np.ndarray) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    """``tau(t, q, qd)`` of a sampled torque profile: linear between the samples, held beyond the ends.

    What ``numpy.interp`` gives joint by joint, in one search per call (an integration asks
    thousands of times).

    Args:
        t: sample times [s], strictly increasing, shape (N,), N >= 2.
        tau: torques [N m or N] at those times, shape (N, nv).

    Raises:
        SpacearmError: other shapes, or times that are not finite and strictly increasing.
    """
    t, tau = np.asarray(t, dtype=float), np.asarray(tau, dtype=float)
    if t.ndim != 1 or len(t) < 2 or tau.shape[:1] != t.shape or tau.ndim != 2:
        raise SpacearmError(f"sampled torques of shapes {t.shape} and {tau.shape}: expected (N,) times and (N, nv)")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise SpacearmError("sampled torques: the sample times must be finite and strictly increasing")
    slopes = np.diff(tau, axis=0) / np.diff(t)[:, None]
    last = len(t) - 1

    def torque(tt: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        if tt != tt:  # NaN, as numpy.interp gives
            return np.full(tau.shape[1], np.nan)
        i = int(np.searchsorted(t, tt, side="right")) - 1
        if i < 0:
            return tau[0]
        if i >= last:
            return tau[last]
        return tau[i] + slopes[i] * (tt - t[i])  # t[i] <= tt < t[i + 1]

    return torque


def _check_mass_matrix(model: pin.Model, data: pin.Data, q0: np.ndarray) -> None:
    """Refuse a singular mass matrix at ``q0`` (a moving body without mass or inertia).

    ABA would divide by zero and the motion would be NaN.
    """
    upper = np.triu(pin.crba(model, data, q0))  # crba fills the upper triangle
    mass_matrix = upper + upper.T - np.diag(np.diag(upper))
    smallest = float(np.linalg.eigvalsh(mass_matrix)[0])
    if not smallest > SINGULAR_MASS_RTOL * max(1.0, float(np.max(np.abs(np.diag(mass_matrix))))):
        joint = int(np.argmin(np.diag(mass_matrix)))
        raise SpacearmError(
            f"the mass matrix at q0 is singular (smallest eigenvalue {smallest:.3g}): joint {joint + 1} "
            f"({model.names[joint + 1]}) moves too little mass or inertia; expected an inertia on every moving body"
        )


def simulate(
    model: pin.Model,
    torque: TorqueInput,
    *,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    duration: float = 5.0,
    dt: float = 0.1,
    rtol: float = SIM_RTOL,
    atol: float = SIM_ATOL,
    stop_at_limits: bool = False,
    hand_model=None,
) -> SimulationResult:
    """Integrate the arm's motion under torque inputs.

    Args:
        model: Pinocchio model with one-DOF joints (revolute, continuous, prismatic); states in
            angle coordinates (continuous joints by their angle), Pinocchio's joint order.
        torque: torque input (see :func:`torque_function`) [N m].
        q0: initial angles [rad], shape (nv,); default zero.
        v0: initial velocities [rad/s], shape (nv,); default zero.
        duration: simulated time [s] (> 0).
        dt: output step [s] (> 0): rows at 0, dt, ..., duration.
        rtol: relative tolerance of ``solve_ivp`` (RK45).
        atol: absolute tolerance of ``solve_ivp``.
        stop_at_limits: stop at the first joint-range event.
        hand_model: a :class:`~spacearm_pin.verify.models.DynamicsModel` to use instead of ABA.

    Returns:
        The sampled motion with events and energies.

    Raises:
        SpacearmError: a non-positive duration or step, ``rtol`` below :data:`MIN_RTOL`, more
            than :data:`~spacearm_pin.finite.MAX_ROWS` rows, more than
            :data:`MAX_RHS_EVALUATIONS` evaluations of the dynamics, a failed integration.
    """
    from scipy.integrate import solve_ivp

    if not duration > 0 or not dt > 0:
        raise SpacearmError(f"duration {duration} s and dt {dt} s must be > 0")
    if not MIN_RTOL <= rtol < 1.0:
        raise SpacearmError(
            f"rtol {rtol:g}: expected at least MIN_RTOL = {MIN_RTOL:.3g} (solve_ivp's smallest) and below 1 "
            "(a relative error of 100 %)"
        )
    steps = check_size(
        "the simulation", np.floor(duration / dt + 1e-9) + 1, "rows", MAX_ROWS, "MAX_ROWS",
        f"{duration:g} s every {dt:g} s: raise --dt or shorten --duration",
    ) - 1  # fmt: skip
    nv = model.nv
    from ..model.batch import configuration_from_angles
    from .frame_kinematics import angle_limits

    if model.nq == nv:

        def config(q):
            return q

    else:  # continuous joints: Pinocchio's (cos, sin) pairs from the angles

        def config(q):
            return configuration_from_angles(model, q.reshape(1, -1))[0]

    data = model.createData()
    q0 = np.zeros(nv) if q0 is None else np.asarray(q0, dtype=float)
    v0 = np.zeros(nv) if v0 is None else np.asarray(v0, dtype=float)
    tau_of = torque_function(torque, nv)
    lower, upper = angle_limits(model)
    _check_mass_matrix(model, data, config(q0))

    if hand_model is None:

        def accel(q, v, tau):
            return pin.aba(model, data, config(q), v, tau)

        name = "aba"
    else:
        name = hand_model.name

        def accel(q, v, tau):
            mm = hand_model.mass_matrix(q[None])[0]
            _, vel, grav, _, _ = hand_model.terms(q[None], v[None], np.zeros((1, nv)))
            try:
                return np.linalg.solve(mm, tau - vel[0] - grav[0])
            except np.linalg.LinAlgError:
                raise SpacearmError(
                    f"model {name}: its mass matrix is singular at q = {np.round(q, 6).tolist()} rad "
                    "(expected a positive-definite M(q))"
                ) from None

    evaluations = [0]

    def rhs(t, y):
        evaluations[0] += 1
        if evaluations[0] > MAX_RHS_EVALUATIONS:
            raise SpacearmError(
                f"the integration needed more than MAX_RHS_EVALUATIONS = {MAX_RHS_EVALUATIONS} evaluations of the "
                f"dynamics by t = {t:.4g} s of {duration:g} s "
                f"(joint speeds up to {np.max(np.abs(y[nv : 2 * nv])):.3g}); "
                "shorten the duration, lower the torques or raise rtol"
            )
        q, v = y[:nv], y[nv : 2 * nv]
        tau = tau_of(t, q, v)
        out = np.concatenate([v, accel(q, v, tau), [float(tau @ v)]])
        if not np.all(np.isfinite(out)):
            raise SpacearmError(
                f"the motion overflows at t = {t:.4g} s (a state or its derivative is not finite); "
                "expected smaller torques or initial velocities"
            )
        return out

    events = range_events(lower, upper, np.arange(nv), stop_at_limits)
    t_eval = np.arange(steps + 1) * dt
    if duration - t_eval[-1] > 1e-12 * duration:  # relative: a duration of 1e-300 s still ends the rows
        t_eval = np.append(t_eval, duration)
    else:
        t_eval[-1] = duration
    sol = solve_ivp(
        rhs, (0.0, float(t_eval[-1])), np.concatenate([q0, v0, [0.0]]), t_eval=t_eval,
        rtol=rtol, atol=atol, events=events or None,
    )  # fmt: skip
    if sol.status == -1:
        raise SpacearmRuntimeError(f"integration failed: {sol.message}")
    found = events_found(events, sol)
    t_rows, y = rows_with_stop(sol)
    q, v, work = y[:, :nv], y[:, nv : 2 * nv], y[:, -1]
    tau = np.array([tau_of(t, q[i], v[i]) for i, t in enumerate(t_rows)])
    kinetic = np.array([pin.computeKineticEnergy(model, data, config(q[i]), v[i]) for i in range(len(q))])
    potential = np.array([pin.computePotentialEnergy(model, data, config(q[i])) for i in range(len(q))])
    return SimulationResult(
        t=t_rows, q=q, qd=v, tau=tau, events=found, stopped=sol.status == 1, work=work,
        kinetic=kinetic, potential=potential, model_name=name,
    )  # fmt: skip
