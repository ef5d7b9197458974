"""Does the paper's fixed-base assumption hold? The same motions with the satellite free.

For the sec. 2.2 motion (quintic from rest at the zero pose to the target in 10 s) and the
planners of sec. 3 driving the real arm (the line and bisection timed to 0.3 m/s, and ours),
the joints follow the fixed-base plan while the satellite floats (zero momentum): the
satellite turns and drifts (:class:`~spacearm_pin.motion.floating_motion.BaseReaction`), and
the tool misses the goal in the inertial frame. The miss is computed for the default satellite
(the URDF's base_link inertial: 2500 kg, a 2 m cube) and swept over the satellite's mass (a 2 m
cube of that mass, its CoM where the default's is) to find the smallest mass for which the
fixed-base plan still captures within table 1's +-50 mm.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..model.floating import DEFAULT_SATELLITE_COM, DEFAULT_SATELLITE_EDGE, load_floating_robot
from ..model.floating_state import full_configuration
from ..model.limits import CAPTURE_TOLERANCE
from ..motion.floating_motion import BaseReaction, rotation_angle
from ..motion.trajectory import point_to_point, waypoint_evaluator
from ..viewer.motion_file import ANIMATION_FPS

#: Satellite masses [kg] of the sweep (log-spaced, 10 kg to 100 t, 2.15 times apart).
SWEEP_MASSES = np.geomspace(10.0, 1e5, 13)
#: Rows per second at which the base's reaction is sampled. At 100 Hz the attitude is a Magnus
#: quadrature on the rows (``magnus.magnus_attitudes`` vouches for 1e-11 rad); at 20 Hz its
#: estimate failed and every motion went through ``solve_ivp``, 2.8 times the CPU time of the sweep
#: for the same misses (to 1e-11 m) and rotations (to 1e-10 rad, the largest now on a finer grid).
REACTION_RATE = 100.0
#: Rows integrated per row kept by :func:`floating_rows`.
ROWS_OVERSAMPLING = 4

JointMotion = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def satellite_of_mass(mass: float):
    """The arm on a 2 m uniform cube of ``mass`` [kg] (CoM as the default's), loaded free-floating."""
    moments = (mass * DEFAULT_SATELLITE_EDGE**2 / 6.0,) * 3
    return load_floating_robot(with_visuals=False, base_mass=mass, base_inertia=moments, base_com=DEFAULT_SATELLITE_COM)


def inertial_miss(
    floating, motion: JointMotion, duration: float, goal: np.ndarray, keep: list | None = None
) -> dict[str, float]:
    """The satellite's reaction to a joint motion and the tool's miss of ``goal`` [m] at its end.

    Args:
        floating: the arm on its satellite.
        motion: the joint motion, ``f(t) -> (q, qd)`` for times [s] from 0 to ``duration``.
        duration: its duration [s].
        goal: the goal [m] in the inertial frame (= the base frame at t = 0).
        keep: when given, extended with the times [s] (N,) and the satellite's rotation [rad] (N,).

    Returns:
        ``miss_m`` (tool to goal at the end, inertial frame), ``max_rotation_rad`` (the
        satellite's largest rotation), ``max_displacement_m`` (of the base_link origin).
    """
    t, _, rows = _reaction(floating, motion, duration, REACTION_RATE)
    if keep is not None:
        keep.extend([t, rotation_angle(rows[:, 3:7])])
    return {
        "miss_m": float(np.linalg.norm(rows[-1, 13:16] - goal)),
        "max_rotation_rad": float(np.max(rotation_angle(rows[:, 3:7]))),
        "max_displacement_m": float(np.max(np.linalg.norm(rows[:, :3], axis=1))),
    }


def floating_rows(floating, motion: JointMotion, duration: float, rate: float = ANIMATION_FPS):
    """A joint motion with the satellite free: times [s] (N,), joint angles [rad] (N, 3), base poses (N, 7).

    The base pose is base_link's origin [m] and quaternion (qx, qy, qz, qw) in the inertial frame, as
    :func:`inertial_miss` integrates it, at ``rate`` rows per second: integrated on
    :data:`ROWS_OVERSAMPLING` times as many rows, where the Magnus quadrature vouches for the
    attitude (at the 30 frames a second of the 3-D scene it fell back to ``solve_ivp``: 0.66 s of
    CPU against 0.02 s), every such row kept.
    """
    steps = max(1, int(np.ceil(duration * rate)))
    t = np.linspace(0.0, duration, steps * ROWS_OVERSAMPLING + 1)
    q, qd = motion(t)
    rows = BaseReaction(floating, motion).advance(t, q, qd)[::ROWS_OVERSAMPLING]
    return t[::ROWS_OVERSAMPLING], q[::ROWS_OVERSAMPLING], rows[:, :7]


def _reaction(floating, motion: JointMotion, duration: float, rate: float):
    """Times (N,), joint angles (N, 3) and :class:`BaseReaction` rows (N, 16) at ``rate`` rows per second."""
    t = np.linspace(0.0, duration, max(2, int(np.ceil(duration * rate)) + 1))
    q, qd = motion(t)
    return t, q, BaseReaction(floating, motion).advance(t, q, qd)


class _KnotMotion:
    """The joint spline through a plan's knots, ``f(t) -> (q, qd)``; ``breaks``: the knot times [s].

    The satellite's attitude integration splits its steps at the breaks, where the spline's
    third derivative jumps (:meth:`~spacearm_pin.motion.floating_motion.BaseReaction._attitudes_at_nodes`).
    """

    def __init__(self, t_knots: np.ndarray, q_knots: np.ndarray):
        self.breaks = np.asarray(t_knots, dtype=float)
        self._evaluate = waypoint_evaluator(t_knots, q_knots)  # once: the attitude integration asks for many times

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        traj = self._evaluate(np.clip(t, self.breaks[0], self.breaks[-1]))
        return traj.q, traj.qd


def paper_motions(robot, inverse_target: np.ndarray, inverse_duration: float, start, goal) -> dict[str, Any]:
    """The motions to check: ``name -> (joint motion, duration [s], goal [m], fixed-base miss [m])``.

    Args:
        robot: the arm (fixed base) for its kinematics.
        inverse_target: the sec. 2.2 target [m]; its motion starts at rest at the zero pose.
        inverse_duration: its duration [s].
        start: the planner comparison's start configuration [rad], shape (3,).
        goal: the planner comparison's goal [m], shape (3,).
    """
    from ..motion.kinematics import ArmKinematics
    from ..motion.planners import bisection_plan, linear_plan, smooth_plan
    from .comparison import BISECTION_TOL, LINEAR_POINTS, SMOOTH_RATE, SMOOTH_SPEED_MARGIN, plan_knots

    kin = ArmKinematics.from_model(robot.model)
    q_goal = kin.inverse(inverse_target, np.zeros(3))

    def inverse(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        traj = point_to_point(np.zeros(3), q_goal, inverse_duration, np.clip(t, 0.0, inverse_duration), "quintic")
        return traj.q, traj.qd

    def fixed_miss(motion: JointMotion, duration: float, target: np.ndarray) -> float:
        return float(np.linalg.norm(kin.tool_position(motion(np.array([duration]))[0][0]) - target))

    out: dict[str, Any] = {
        "sec. 2.2 quintic": (
            inverse,
            inverse_duration,
            inverse_target,
            fixed_miss(inverse, inverse_duration, inverse_target),
        )
    }
    p_start = kin.tool_position(np.asarray(start, float))
    for name, plan, timing in (
        ("linear, 0.3 m/s", linear_plan(p_start, goal, LINEAR_POINTS), "speed"),
        ("bisection, 0.3 m/s", bisection_plan(p_start, goal, BISECTION_TOL), "speed"),
        ("smooth (ours)", smooth_plan(p_start, goal, SMOOTH_SPEED_MARGIN * 0.3, rate=SMOOTH_RATE), "plan"),
    ):
        t_knots, q_knots = plan_knots(kin, np.asarray(start, float), plan, timing)
        motion, duration, target = _KnotMotion(t_knots, q_knots), float(t_knots[-1]), np.asarray(goal, float)
        out[name] = (motion, duration, target, fixed_miss(motion, duration, target))
    return out


def fixed_base_check(robot, motions: dict[str, Any], keep: dict[str, list] | None = None) -> dict[str, Any]:
    """Misses and rotations for the default satellite, and the mass sweep of every motion.

    ``keep``, when given, gets per motion its times [s] and the default satellite's rotation [rad].

    Returns:
        JSON-ready: ``default`` (per motion), ``sweep`` (masses [kg] and misses [m] per motion),
        ``smallest_mass_kg`` (per motion: the mass at which the miss falls to
        :data:`~spacearm_pin.model.limits.CAPTURE_TOLERANCE`, interpolated log-log between the two
        swept masses around it, every heavier swept satellite capturing; ``None`` when even the
        heaviest misses, the lightest when all capture).
    """
    default = default_satellite_misses(motions, keep)
    return fixed_base_summary(default, SWEEP_MASSES, sweep_misses(motions, SWEEP_MASSES))


def default_satellite_misses(motions: dict[str, Any], keep: dict[str, list] | None = None) -> dict[str, Any]:
    """The default ``satellite`` and, under ``default``, each motion's :func:`inertial_miss` and fixed-base miss.

    ``keep``, when given, gets per motion its times [s] and the default satellite's rotation [rad].
    """
    default = load_floating_robot(with_visuals=False)
    return {
        "satellite": default.satellite.to_dict(),
        "default": {
            name: {
                **inertial_miss(default, m, d, g, None if keep is None else keep.setdefault(name, [])),
                "fixed_base_miss_m": fixed,
            }
            for name, (m, d, g, fixed) in motions.items()
        },
    }


def sweep_misses(motions: dict[str, Any], masses: np.ndarray) -> dict[str, list[float]]:
    """Each motion's miss [m] on a 2 m cube of each mass [kg] (:func:`satellite_of_mass`), in the order of ``masses``.

    The samples go through the sweep engine, in process (``sweep.run.map_samples``).
    """
    from ..sweep.run import map_samples

    satellites = [satellite_of_mass(float(mass)) for mass in masses]
    samples = [(name, k) for name in motions for k in range(len(satellites))]

    def miss(sample: tuple[str, int]) -> float:
        motion, duration, goal, _ = motions[sample[0]]
        return inertial_miss(satellites[sample[1]], motion, duration, goal)["miss_m"]

    found = dict(zip(samples, map_samples(miss, samples), strict=True))
    return {name: [found[name, k] for k in range(len(satellites))] for name in motions}


def fixed_base_summary(default: dict[str, Any], masses: np.ndarray, misses: dict[str, list[float]]) -> dict[str, Any]:
    """:func:`fixed_base_check`'s result from its parts (the default satellite's, and the sweep's ``misses``)."""
    out: dict[str, Any] = {**default, "sweep": {"masses_kg": np.asarray(masses).tolist()}, "smallest_mass_kg": {}}
    for name, found in misses.items():
        out["sweep"][name] = list(found)
        inside = np.asarray(found) <= CAPTURE_TOLERANCE
        smallest = None
        for k in range(len(masses)):  # the first swept mass from which every heavier one captures
            if np.all(inside[k:]):
                smallest = float(masses[k])
                if k > 0:  # log-log interpolation to the tolerance between the last miss and this capture
                    lm, lx = np.log(masses[k - 1 : k + 1]), np.log(np.asarray(found[k - 1 : k + 1]))
                    share = (np.log(CAPTURE_TOLERANCE) - lx[0]) / (lx[1] - lx[0])
                    smallest = float(np.exp(lm[0] + share * (lm[1] - lm[0])))
                break
        out["smallest_mass_kg"][name] = smallest
    return out


def tracked_miss(floating, q0: np.ndarray, goal: np.ndarray, duration: float) -> dict[str, float]:
    """The tool driven on a straight line to ``goal`` [m] in the inertial frame (``--track inertial``).

    Args:
        floating: the arm on its satellite.
        q0: start configuration [rad], shape (3,), at rest.
        goal: the goal [m] in the inertial frame.
        duration: the line's duration [s] (quintic time scaling, at rest at both ends).

    Returns:
        ``miss_m`` at the end, ``max_rotation_rad`` of the satellite on the way.
    """
    from ..motion.floating_motion import frame_in_inertial
    from ..motion.inertial_tracking import InertialTracking
    from ..motion.line_path import LinePath

    start = frame_in_inertial(floating, full_configuration(floating, np.asarray(q0, float))[None])[0]
    tracking = InertialTracking(floating, LinePath(np.array([0.0, duration]), np.array([start, goal])), q0)
    t = np.linspace(0.0, duration, max(2, int(np.ceil(duration * REACTION_RATE)) + 1))
    y = tracking.solution.sol(t).T
    poses = np.array([tracking.pose(row[:3], row[3:]) for row in y])
    end = frame_in_inertial(floating, full_configuration(floating, y[-1, :3], poses[-1])[None])[0]
    return {
        "miss_m": float(np.linalg.norm(end - goal)),
        "max_rotation_rad": float(np.max(rotation_angle(poses[:, 3:7]))),
    }
