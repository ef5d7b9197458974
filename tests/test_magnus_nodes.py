"""The satellite's attitude by Magnus steps with the rate at the Gauss nodes, against tight references.

References: ``solve_ivp`` (DOP853, rtol 1e-13) on ``dq/dt = 1/2 q * (omega, 0)`` with the rate
evaluated exactly where the integrator asks for it: a seeded analytic rate, and for the arm
Pinocchio's state-by-state base rate (:class:`~spacearm_pin.model.floating_dynamics.BaseRate`,
``pinocchio.crba`` per state) along a spline through seeded waypoints.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_dynamics import BaseRate
from spacearm_pin.model.floating_state import quaternion_rate
from spacearm_pin.motion.floating_motion import BaseReaction, rotation_angle
from spacearm_pin.motion.magnus import quaternion_product
from spacearm_pin.motion.magnus_nodes import node_magnus_attitudes
from spacearm_pin.motion.trajectory import waypoint_evaluator

SEED = 122026
#: Attitude error bound [rad] of the node steps at the toolkit's tolerance (1e-11 rad of estimates).
ATTITUDE_BOUND = 1e-10
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def _reference(rate, times: np.ndarray) -> np.ndarray:
    """Unit quaternions at ``times`` from DOP853 (rtol 1e-13) on the exact rate ``rate(t) -> (3,)``."""
    sol = solve_ivp(
        lambda t, y: quaternion_rate(tuple(y / np.linalg.norm(y)), tuple(rate(t))),
        (times[0], times[-1]), IDENTITY, t_eval=times, method="DOP853", rtol=1e-13, atol=1e-15,
    )  # fmt: skip
    assert sol.success
    return sol.y.T / np.linalg.norm(sol.y.T, axis=1, keepdims=True)


def _angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return rotation_angle(quaternion_product(b * np.array([-1.0, -1.0, -1.0, 1.0]), a))


def _kinked_rate(gen, kink: float):
    """A smooth rate plus a term whose second derivative jumps at ``kink`` [s]: (K,) -> (K, 3)."""
    amp, freq, phase = gen.uniform(0.2, 1.0, (3,)), gen.uniform(0.5, 2.0, (3,)), gen.uniform(0, 6.3, (3,))
    jump = gen.uniform(1.0, 2.0, (3,))

    def rate(t):
        t = np.asarray(t, dtype=float)[..., None]
        return amp * np.sin(freq * t + phase) + jump * np.maximum(t - kink, 0.0) ** 2

    return rate


def test_node_steps_match_the_reference_and_are_fourth_order():
    gen = np.random.default_rng(SEED)
    rate = _kinked_rate(gen, kink=1.7)
    errors = []
    for rows in (21, 41, 81):
        times = np.linspace(0.0, 3.0, rows)
        found = node_magnus_attitudes(times, rate, IDENTITY, [1.7], tolerance=1.0, max_step=1.0)
        assert found is not None
        quats, estimate = found
        error = float(np.max(_angle_between(quats, _reference(lambda t: rate(np.array([t]))[0], times))))
        assert error <= 20 * estimate + 1e-14, f"seed {SEED}, {rows} rows: error {error:.3g} > estimate {estimate:.3g}"
        errors.append(error)
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(10.0 < r < 40.0 for r in ratios), f"seed {SEED}: errors {errors}, ratios {ratios}"


def test_a_known_break_is_worth_knowing():
    """With the kink given as a break the steps end there: a far smaller error than straddling it."""
    gen = np.random.default_rng(SEED + 1)
    rate = _kinked_rate(gen, kink=1.234)
    times = np.linspace(0.0, 3.0, 121)
    reference = _reference(lambda t: rate(np.array([t]))[0], times)
    with_break = node_magnus_attitudes(times, rate, IDENTITY, [1.234], tolerance=1.0, max_step=1.0)
    without = node_magnus_attitudes(times, rate, IDENTITY, None, tolerance=1.0, max_step=1.0)
    assert with_break is not None and without is not None
    err_with = float(np.max(_angle_between(with_break[0], reference)))
    err_without = float(np.max(_angle_between(without[0], reference)))
    assert err_with * 10 < err_without, f"seed {SEED + 1}: {err_with:.3g} with the break, {err_without:.3g} without"


def test_steps_are_split_to_the_tolerance_or_refused():
    gen = np.random.default_rng(SEED + 2)
    rate = _kinked_rate(gen, kink=0.9)
    times = np.linspace(0.0, 2.0, 41)
    found = node_magnus_attitudes(times, rate, IDENTITY, [0.9], tolerance=1e-11, max_step=0.05)
    assert found is not None and found[1] <= 1e-11
    error = float(np.max(_angle_between(found[0], _reference(lambda t: rate(np.array([t]))[0], times))))
    assert error <= ATTITUDE_BOUND, f"seed {SEED + 2}: {error:.3g} rad"
    assert node_magnus_attitudes(times[::20], rate, IDENTITY, None, tolerance=1e-11, max_step=0.05) is None


def test_the_arm_along_a_waypoint_spline_matches_pinocchio_state_by_state():
    """The satellite's reaction to a spline through seeded waypoints: no solve_ivp, within the bound."""
    gen = np.random.default_rng(SEED + 3)
    t_knots = np.cumsum(np.r_[0.0, gen.uniform(0.3, 0.8, 9)])
    q_knots = gen.uniform(-1.0, 1.0, (10, 3))
    evaluate = waypoint_evaluator(t_knots, q_knots)

    class Motion:
        breaks = t_knots

        def __call__(self, t):
            traj = evaluate(np.clip(t, t_knots[0], t_knots[-1]))
            return traj.q, traj.qd

    motion = Motion()
    for base_mass in (None, 50.0):  # the default satellite, and a light one that turns far
        robot = load_floating_robot(with_visuals=False, base_mass=base_mass)
        times = np.linspace(t_knots[0], t_knots[-1], int(100 * t_knots[-1]) + 1)
        reaction = BaseReaction(robot, motion)
        q, qd = motion(times)
        quats = reaction.advance(times, q, qd)[:, 3:7]
        assert reaction.ivp_blocks == 0
        exact = BaseRate(robot)

        def rate(t, exact=exact):
            q1, qd1 = motion(np.array([t]))
            return exact(q1[0], qd1[0])

        error = _angle_between(quats, _reference(rate, times))
        worst = int(np.argmax(error))
        assert error[worst] <= ATTITUDE_BOUND, (
            f"seed {SEED + 3}, base mass {base_mass}: {error[worst]:.3g} rad at t = {times[worst]:.3f} s"
        )
