"""The satellite's attitude by Magnus steps on the rows against ``solve_ivp`` at a tight tolerance.

``torques --base floating`` integrates the base's attitude along a known joint trajectory: the
body rate is known at every row, so :func:`~spacearm_pin.motion.magnus.magnus_attitudes`
takes one fourth-order Magnus step per row instead of ``solve_ivp``. Checked on seeded inputs
against the straightforward computation: ``solve_ivp`` (RK45, rtol 1e-12) on
``dq/dt = 1/2 q * (omega, 0)`` with the rate evaluated exactly where the integrator asks for it.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_dynamics import BaseRate
from spacearm_pin.model.floating_state import quaternion_rate
from spacearm_pin.motion.floating_motion import BaseReaction, rotation_angle
from spacearm_pin.motion.magnus import magnus_attitudes, magnus_steps, quaternions_of_steps

SEED = 2121
#: The stated bound [rad]: Magnus attitudes against solve_ivp at rtol 1e-12.
ATTITUDE_BOUND = 1e-10


def _reference(rate, times: np.ndarray) -> np.ndarray:
    """Unit quaternions at ``times`` from solve_ivp (rtol 1e-12) on the exact rate ``rate(t) -> (3,)``."""
    sol = solve_ivp(
        lambda t, y: quaternion_rate(tuple(y / np.linalg.norm(y)), tuple(rate(t))),
        (times[0], times[-1]), [0.0, 0.0, 0.0, 1.0], t_eval=times, rtol=1e-12, atol=1e-14,
    )  # fmt: skip
    assert sol.success
    return sol.y.T / np.linalg.norm(sol.y.T, axis=1, keepdims=True)


def _angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] between unit quaternions, (N, 4) each."""
    conj = b * np.array([-1.0, -1.0, -1.0, 1.0])
    x1, y1, z1, w1 = conj.T
    x2, y2, z2, w2 = a.T
    product = np.stack(
        [w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 + y1 * w2 + z1 * x2 - x1 * z2,
         w1 * z2 + z1 * w2 + x1 * y2 - y1 * x2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2], axis=1,
    )  # fmt: skip
    return rotation_angle(product)


def _seeded_rate(gen):
    amp, freq, phase = gen.uniform(0.2, 1.0, (3, 3)), gen.uniform(0.5, 2.0, (3, 3)), gen.uniform(0, 6.3, (3, 3))

    def rate(t):
        return np.sum(amp * np.sin(freq * np.asarray(t)[..., None, None] + phase), axis=-1)

    return rate


def test_magnus_attitudes_match_solve_ivp_on_a_seeded_rate():
    gen = np.random.default_rng(SEED)
    rate = _seeded_rate(gen)
    times = np.linspace(0.0, 5.0, 5001)  # 1 kHz, rates of about 1 rad/s
    found = magnus_attitudes(times, rate(times), np.array([0.0, 0.0, 0.0, 1.0]))
    assert found is not None
    error = _angle_between(found[0], _reference(rate, times))
    worst = int(np.argmax(error))
    assert error[worst] <= ATTITUDE_BOUND, f"seed {SEED}: worst {error[worst]:.3g} rad at t = {times[worst]} s"


def test_magnus_steps_are_fourth_order():
    """Halving the step divides the error by about 16 (a wrong commutator sign would give 4)."""
    gen = np.random.default_rng(SEED + 1)
    rate = _seeded_rate(gen)
    errors = []
    for rows in (41, 81, 161):
        times = np.linspace(0.0, 4.0, rows)
        theta, _ = magnus_steps(times, rate(times), 0)
        quats = quaternions_of_steps(np.array([0.0, 0.0, 0.0, 1.0]), theta)
        errors.append(float(_angle_between(quats[-1:], _reference(rate, times)[-1:])[0]))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(10.0 < r < 25.0 for r in ratios), f"seed {SEED + 1}: errors {errors}, ratios {ratios}"


def test_base_reaction_in_blocks_matches_solve_ivp_and_falls_back_on_coarse_rows():
    robot = load_floating_robot(with_visuals=False)
    gen = np.random.default_rng(SEED + 2)
    amp, freq, phase = gen.uniform(0.3, 1.0, robot.n), gen.uniform(0.2, 0.6, robot.n), gen.uniform(0, 6.3, robot.n)

    def joint_motion(t):
        t = np.asarray(t, dtype=float)[:, None]
        return amp * np.sin(freq * t + phase), amp * freq * np.cos(freq * t + phase)

    exact = BaseRate(robot)

    def rate(t):
        q, qd = joint_motion(np.array([t]))
        return exact(q[0], qd[0])

    for times, blocks, magnus in ((np.linspace(0.0, 4.0, 4001), 3, True), (np.linspace(0.0, 4.0, 9), 2, False)):
        reaction = BaseReaction(robot, joint_motion)
        quats = []
        for part in np.array_split(times, blocks):
            q, qd = joint_motion(part)
            quats.append(reaction.advance(part, q, qd)[:, 3:7])
        assert (reaction.ivp_blocks == 0) == magnus
        error = _angle_between(np.concatenate(quats), _reference(rate, times))
        bound = ATTITUDE_BOUND if magnus else 1e-8  # solve_ivp at ATTITUDE_RTOL = 1e-10 on coarse rows
        assert np.max(error) <= bound, f"seed {SEED + 2}, {len(times)} rows: worst {np.max(error):.3g} rad"
