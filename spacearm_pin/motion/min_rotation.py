"""Least satellite rotation for a non-redundant arm on a free satellite: an optimised joint path.

At zero momentum the satellite's angular velocity (base_link axes) is ``ω_b = K(q) q̇``
(:func:`~.reactionless.reaction_coupling`), so its attitude after a joint motion depends on the
geometric path ``q(s)``, ``s ∈ [0, 1]``, and not on its timing: ``dR/ds = R [K(q) q'(s)]×``.
A candidate path is therefore scored without time or torques, by integrating that ODE along
:data:`PATH_SAMPLES` segments (the rotation of each segment taken at its midpoint, exact on
``SO(3)``). The path is a clamped cubic B-spline in joint space from the start to a final
configuration ``q_f``, with :data:`CONTROL_POINTS` free interior control points per joint (its
convex hull keeps it within the joint ranges when the control points are). The system is
non-holonomic: loops of the joints turn the satellite and can turn it back.

SLSQP minimises the largest squared rotation angle over the samples (an epigraph variable) plus
a small weight on the final one, subject to the capture: the tool at the goal in the inertial
frame given the satellite's final attitude and the system's fixed centre of mass
(``p = c_0 + R_f (p_b(q_f) - c_b(q_f))``), an equality solved with the path. Several seeded
shapes are tried; the best is timed afterwards by a quintic rest-to-rest scaling of ``s`` slow
enough for the joint velocity limits and the tool's inertial speed limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import SpacearmError
from ..model.floating import BASE_NV, FloatingRobot
from ..model.floating_state import full_configuration
from ..model.limits import CAPTURE_TOLERANCE
from .min_rotation_gait import gait_rates, gait_seeds, gait_shapes
from .min_rotation_grid import JointGrid, exp3_many

#: Segments of the path on which the attitude is integrated during the optimisation.
PATH_SAMPLES = 96
#: Free interior control points of the B-spline, per joint.
CONTROL_POINTS = 6
#: Weight of the final squared rotation against the largest one in the objective.
FINAL_WEIGHT = 0.5
#: Peak of the quintic scaling's slope, ``max ds/dτ`` for ``s = 10τ³ - 15τ⁴ + 6τ⁵``.
QUINTIC_PEAK = 1.875
#: The found path is re-scored on this many times the optimiser's samples, with the CRBA.
RESCORE_FACTOR = 4
#: Margin [rad or m] the optimiser keeps from the joint limits (the path between its samples stays within).
JOINT_MARGIN = 0.01
#: Clearance [m] the optimiser keeps between the checked pairs (the found path is swept after).
CLEARANCE_MARGIN = 0.03
#: Every how many samples the clearance is constrained.
CLEARANCE_STRIDE = 2
#: Robots of at most this many joints get their coupling tabulated (:class:`JointGrid`).
GRID_JOINTS = 3
#: Capture residual [m] at which SLSQP's equality counts as solved.
CAPTURE_SOLVED_M = 1e-6


def joint_spline(q0: np.ndarray, qf: np.ndarray, interior: np.ndarray):
    """The clamped cubic B-spline ``q(s)``, ``s ∈ [0, 1]`` (a ``scipy.interpolate.BSpline``, values (n,)).

    Args:
        q0: start joint positions [rad], shape (n,).
        qf: final joint positions [rad], shape (n,).
        interior: the interior control points [rad], shape (k, n).
    """
    from scipy.interpolate import BSpline

    points = np.vstack([q0, interior, qf])
    count, degree = len(points), 3
    knots = np.concatenate([np.zeros(degree), np.linspace(0.0, 1.0, count - degree + 1), np.ones(degree)])
    return BSpline(knots, points, degree)


def spline_path(q0: np.ndarray, qf: np.ndarray, interior: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint path ``q(s)`` [rad] (S, n) and ``dq/ds`` [rad] (S, n) at path parameters ``s`` (S,)."""
    spline = joint_spline(q0, qf, interior)
    return spline(s), spline.derivative()(s)


class PathAttitude:
    """The satellite's attitude along geometric joint paths of one robot (zero momentum).

    Args:
        robot: the arm on its satellite (inertial frame = base frame at the start).
        q0: start joint positions [rad], shape (n,).
        frame: the captured frame (default the robot's tool frame).
    """

    def __init__(self, robot: FloatingRobot, q0: np.ndarray, frame: str | None = None):
        self.robot, self.frame_id = robot, robot.frame_id(frame)
        self.q0 = np.asarray(q0, dtype=float)
        self.com0 = self.local_com(self.q0)
        self.evaluations = 0

    def coupling(self, q: np.ndarray) -> np.ndarray:
        """``K(q)`` (3, n): the satellite's angular velocity [rad/s, base_link axes] per joint rate."""
        model, data = self.robot.model, self.robot.data
        mass = pin.crba(model, data, full_configuration(self.robot, q))
        mass = np.triu(mass) + np.triu(mass, 1).T
        return -np.linalg.solve(mass[:BASE_NV, :BASE_NV], mass[:BASE_NV, BASE_NV:])[3:6]

    def local_com(self, q: np.ndarray) -> np.ndarray:
        """The system's CoM [m] in base_link's frame."""
        return pin.centerOfMass(self.robot.model, self.robot.data, full_configuration(self.robot, q)).copy()

    def local_frame(self, q: np.ndarray) -> np.ndarray:
        """The frame's origin [m] in base_link's frame."""
        model, data = self.robot.model, self.robot.data
        pin.framesForwardKinematics(model, data, full_configuration(self.robot, q))
        return data.oMf[self.frame_id].translation.copy()

    def inertial_frame(self, q: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """The frame's origin [m], inertial frame, the satellite at ``rotation`` (3, 3) and the CoM fixed."""
        return self.com0 + rotation @ (self.local_frame(q) - self.local_com(q))

    def rotations(self, q: np.ndarray, coupling=None) -> np.ndarray:
        """The satellite's attitudes (S, 3, 3) along the joint samples ``q`` (S, n), the first the identity.

        Each segment turns the satellite by ``exp([K(q_mid) Δq]×)`` (base_link axes, applied on
        the right), ``q_mid`` the segment's midpoint.

        Args:
            q: joint samples [rad], shape (S, n).
            coupling: ``K`` at many configurations at once, ``f((M, n)) -> (M, 3, n)`` (a
                :class:`JointGrid`); default Pinocchio's CRBA at each midpoint.
        """
        self.evaluations += 1
        mid = 0.5 * (q[1:] + q[:-1])
        k = coupling(mid) if coupling is not None else np.array([self.coupling(m) for m in mid])
        turns = np.einsum("sij,sj->si", k, np.diff(q, axis=0))
        out = np.empty((len(q), 3, 3))
        out[0] = np.eye(3)
        steps = exp3_many(turns)
        for i in range(1, len(q)):
            out[i] = out[i - 1] @ steps[i - 1]
        return out


def rotation_angles(rotations: np.ndarray) -> np.ndarray:
    """The rotation angle [rad] of each attitude (S, 3, 3) from the identity, shape (S,)."""
    cos = np.clip((np.trace(rotations, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return np.arccos(cos)


@dataclass
class MinRotationPath:
    """An optimised geometric joint path and what it does to the satellite.

    Attributes:
        q0, qf: start and final joint positions [rad], shape (n,).
        interior: the B-spline's interior control points [rad], shape (k, n).
        largest_rad: the satellite's largest rotation along the path [rad] (the samples).
        final_rad: its rotation at the end [rad].
        miss_m: the frame's distance from the goal at the end [m], inertial frame.
        seeds: per seed tried, ``{"seed": name, "largest_deg", "final_deg", "miss_m"}``.
        loops: the gait's number of loops (0: none).
        gait: its amplitudes [rad], shape (2, n) (see :func:`gait_shapes`).
    """

    q0: np.ndarray
    qf: np.ndarray
    interior: np.ndarray
    largest_rad: float
    final_rad: float
    miss_m: float
    seeds: list[dict[str, Any]] = field(default_factory=list)
    loops: int = 0
    gait: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def joints(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``q(s)`` [rad] (S, n) and ``dq/ds`` [rad] (S, n) at path parameters ``s`` (S,)."""
        q, dq = spline_path(self.q0, self.qf, self.interior, s)
        if self.loops:
            q = q + gait_shapes(self.loops, s) @ self.gait
            dq = dq + gait_rates(self.loops, s) @ self.gait
        return q, dq

    def spline(self):
        """The path as a ``scipy.interpolate.BSpline`` of ``s``."""
        return joint_spline(self.q0, self.qf, self.interior)

    @property
    def captured(self) -> bool:
        """The goal captured within :data:`~spacearm_pin.model.limits.CAPTURE_TOLERANCE`."""
        return self.miss_m <= CAPTURE_TOLERANCE


def _inside(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    return np.clip(q, lower, upper)


def seed_shapes(q0: np.ndarray, qf: np.ndarray, lower: np.ndarray, upper: np.ndarray, k: int) -> dict[str, np.ndarray]:
    """Starting interior control points (k, n) for the optimiser, by name.

    The straight joint path, and loops of each pair of joints (out along one, back along the
    other: the non-holonomic motions whose net rotations can cancel the straight path's).
    """
    n = len(q0)
    line = q0 + np.linspace(0.0, 1.0, k + 2)[1:-1, None] * (qf - q0)
    out = {"straight": line}
    phase = np.linspace(0.0, 2.0 * np.pi, k + 2)[1:-1]
    span = 0.25 * np.minimum(upper - lower, 2.0 * np.pi)
    for a in range(n):
        for b in range(a + 1, n):
            for sign in (1.0, -1.0):
                loop = line.copy()
                loop[:, a] += span[a] * np.sin(phase)
                loop[:, b] += sign * span[b] * (1.0 - np.cos(phase)) / 2.0
                out[f"loop q{a + 1}-q{b + 1} {'+' if sign > 0 else '-'}"] = _inside(loop, lower, upper)
    return out


def fixed_base_ik(attitude: PathAttitude, goal_in_base: np.ndarray, seed: np.ndarray) -> np.ndarray:
    """Joint positions [rad] (n,) that put the frame at ``goal_in_base`` [m] with the base held (least squares)."""
    from scipy.optimize import least_squares

    lower, upper, _ = attitude.robot.joint_ranges()
    solution = least_squares(
        lambda q: attitude.local_frame(q) - goal_in_base, np.clip(seed, lower, upper), bounds=(lower, upper),
        xtol=1e-12, ftol=1e-12,
    )  # fmt: skip
    return solution.x


def min_rotation_path(
    robot: FloatingRobot,
    goal: np.ndarray,
    q0: np.ndarray | None = None,
    *,
    frame: str | None = None,
    control_points: int = CONTROL_POINTS,
    loops: int = 0,
    samples: int = PATH_SAMPLES,
    max_iterations: int = 150,
    seeds: list[str] | None = None,
    collision=None,
) -> MinRotationPath:
    """The joint path to an inertial goal that turns the satellite least (see the module's docstring).

    Args:
        robot: the arm on its satellite, at rest at the start with the satellite at the identity pose.
        goal: the frame's goal [m] in the inertial frame (base_link at the start), shape (3,).
        q0: start joint positions [rad], shape (n,) (default zero).
        frame: the captured frame (default the robot's tool frame).
        control_points: interior B-spline control points per joint.
        loops: with ``loops > 0``, a periodic gait is added to the spline: ``w(s) (a sin(2π L s) +
            b cos(2π L s))`` per joint (``L = loops``), ``a``, ``b`` optimised too.
        samples: segments of the attitude integration.
        max_iterations: SLSQP's iterations per seed.
        seeds: names of :func:`seed_shapes` to try (default all).
        collision: the robot's :class:`~spacearm_pin.model.collision.CollisionModel`: the path
            keeps every checked pair :data:`CLEARANCE_MARGIN` apart at every
            :data:`CLEARANCE_STRIDE`-th sample (``None``: no collision constraint).

    Returns:
        The best :class:`MinRotationPath` (captured ones first, then the least largest rotation).

    Raises:
        SpacearmError: the goal is out of reach (no seed captures it).
    """
    from scipy.optimize import minimize

    n = robot.n
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
    goal = np.asarray(goal, dtype=float)
    attitude = PathAttitude(robot, q0, frame)
    lower, upper, _ = robot.joint_ranges()
    inner_lower, inner_upper = lower + JOINT_MARGIN, upper - JOINT_MARGIN  # the path between the samples too
    s = np.linspace(0.0, 1.0, samples + 1)
    qf_guess = np.clip(fixed_base_ik(attitude, goal, q0), lower + JOINT_MARGIN, upper - JOINT_MARGIN)
    k = control_points
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    gait_basis = gait_shapes(loops, s)
    tabulate = n <= GRID_JOINTS and bool(np.all(np.isfinite(upper - lower)))
    grid = JointGrid(attitude.coupling, lower, upper) if tabulate else None
    clearance = None
    if collision is not None:

        def nearest(q: np.ndarray) -> float:
            return float(np.min(collision.distances(q)))

        clearance = JointGrid(nearest, lower, upper) if tabulate else (lambda q: np.array([nearest(x) for x in q]))

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return x[:n], x[n : n + k * n].reshape(k, n), x[n + k * n : -1].reshape(-1, n)

    def joints(x: np.ndarray) -> np.ndarray:
        qf, interior, gait = unpack(x)
        return spline_path(q0, qf, interior, s)[0] + gait_basis @ gait

    def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = x[:-1].tobytes()
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            rotations = attitude.rotations(joints(x), grid)
            angles = rotation_angles(rotations[1:]) ** 2
            cache[key] = (angles, attitude.inertial_frame(x[:n], rotations[-1]) - goal)
        return cache[key]

    bounds = [(lo, hi) for lo, hi in zip(inner_lower, inner_upper, strict=True)] * (k + 1)
    bounds += [(None, None)] * (len(gait_basis.T) * n)
    bounds += [(0.0, None)]
    constraints = [
        {"type": "ineq", "fun": lambda x: x[-1] - evaluate(x)[0]},
        {"type": "eq", "fun": lambda x: evaluate(x)[1]},
    ]
    if clearance is not None:
        constraints.append(
            {"type": "ineq", "fun": lambda x: clearance(joints(x)[1::CLEARANCE_STRIDE]) - CLEARANCE_MARGIN}
        )
    if loops:
        constraints.append(
            {
                "type": "ineq",
                "fun": lambda x: np.concatenate([(joints(x) - inner_lower).ravel(), (inner_upper - joints(x)).ravel()]),
            }
        )
    tried, best, best_key = [], None, None
    shapes = seed_shapes(q0, qf_guess, inner_lower, inner_upper, k)
    gaits = gait_seeds(n, loops)
    for name in seeds if seeds is not None else [f"{a}{', ' + b if b else ''}" for a in shapes for b in gaits]:
        spline_name, _, gait_name = name.partition(", ")
        x0 = np.concatenate([qf_guess, shapes[spline_name].ravel(), gaits[gait_name].ravel(), [0.0]])
        x0[-1] = float(np.max(evaluate(x0)[0]))
        solution = minimize(
            lambda x: x[-1] + FINAL_WEIGHT * evaluate(x)[0][-1], x0, method="SLSQP", bounds=bounds,
            constraints=constraints, options={"maxiter": max_iterations, "ftol": 1e-12},
        )  # fmt: skip
        x = solution.x
        angles, residual = evaluate(x)
        miss = float(np.linalg.norm(residual))
        largest, final = float(np.sqrt(np.max(angles))), float(np.sqrt(angles[-1]))
        tried.append({"seed": name, "largest_deg": np.degrees(largest), "final_deg": np.degrees(final), "miss_m": miss})
        key = (miss > CAPTURE_TOLERANCE, largest)
        if best_key is None or key < best_key:
            qf, interior, gait = unpack(x)
            best = MinRotationPath(q0, qf.copy(), interior.copy(), largest, final, miss, loops=loops, gait=gait.copy())
            best_key = key
    if best is None or not best.captured:
        raise SpacearmError(
            f"no joint path found that captures the goal {goal.tolist()} m within {CAPTURE_TOLERANCE * 1e3:g} mm "
            f"(best miss {best.miss_m if best else float('nan'):.3g} m): is it within the arm's reach?"
        )
    best.seeds = tried
    return rescored(best, attitude, goal, RESCORE_FACTOR * samples)


def rescored(path: MinRotationPath, attitude: PathAttitude, goal: np.ndarray, samples: int) -> MinRotationPath:
    """The path with its largest and final rotation and its miss taken with Pinocchio's CRBA on a finer grid."""
    rotations = attitude.rotations(path.joints(np.linspace(0.0, 1.0, samples + 1))[0])
    angles = rotation_angles(rotations)
    path.largest_rad, path.final_rad = float(np.max(angles)), float(angles[-1])
    path.miss_m = float(np.linalg.norm(attitude.inertial_frame(path.qf, rotations[-1]) - goal))
    return path
