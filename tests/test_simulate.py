"""Forward simulation: energy balance, range events, hand models, torque inputs."""

from __future__ import annotations

import numpy as np
import pytest

from spacearm_pin.exceptions import SpacearmError
from spacearm_pin.motion.simulate import simulate, torque_function
from spacearm_pin.verify.builtin import builtin_model

from .cases import PAPER, rng

#: Energy balance [J] expected of the default integrator tolerances.
ENERGY_ATOL = 1e-6


@pytest.fixture(scope="module")
def robot(arm_robot):
    return arm_robot


def _m11_at_zero_pose() -> float:
    """Joint-1 inertia [kg m^2] at the zero pose, from table 2 (l_ic = l_i / 2)."""
    (m1, m2, m3), (l1, l2, l3) = PAPER.masses, PAPER.lengths
    izz = [d[2] for d in PAPER.inertia_diag]
    return sum(izz) + m1 * (l1 / 2) ** 2 + m2 * (l1 + l2 / 2) ** 2 + m3 * (l1 + l2 + l3 / 2) ** 2


def test_rows_at_every_step_and_energy_balance(robot):
    res = simulate(robot.model, np.array([5.0, 1.0, 0.2]), duration=5.0, dt=0.1)
    np.testing.assert_allclose(res.t, np.arange(51) * 0.1, atol=1e-12)
    assert res.energy_error < ENERGY_ATOL
    assert res.work[-1] > 0


def test_joint1_alone_accelerates_uniformly_and_reaches_its_limit_on_time(robot):
    tau = 50.0
    m11 = _m11_at_zero_pose()
    t_limit = np.sqrt(2 * (np.pi / 2) * m11 / tau)
    res = simulate(robot.model, np.array([tau, 0, 0]), duration=t_limit + 1.0, dt=0.1)
    np.testing.assert_allclose(res.qd[:, 0], tau / m11 * res.t, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(res.q[:, 1:], 0.0, atol=1e-12)
    assert [(e.joint, e.bound) for e in res.events] == [(1, "upper")]
    assert res.events[0].t == pytest.approx(t_limit, rel=1e-6)
    stopped = simulate(robot.model, np.array([tau, 0, 0]), duration=t_limit + 1.0, dt=0.1, stop_at_limits=True)
    assert stopped.stopped and stopped.t[-1] == pytest.approx(t_limit, rel=1e-6)  # the last row is the stop
    assert stopped.q[-1, 0] == pytest.approx(np.pi / 2, abs=1e-9) and np.all(np.diff(stopped.t) > 0)


def test_hand_model_closed_form_matches_aba(robot):
    tau = np.array([3.0, 2.0, 0.5])
    q0 = np.array([0.1, 0.4, -0.3])
    aba = simulate(robot.model, tau, q0=q0)
    cf = simulate(robot.model, tau, q0=q0, hand_model=builtin_model("closed-form", robot))
    assert cf.model_name == "closed-form"
    np.testing.assert_allclose(cf.q, aba.q, atol=1e-7)
    paper = simulate(robot.model, tau, q0=q0, hand_model=builtin_model("paper", robot))
    assert np.max(np.abs(paper.q - aba.q)) > 1e-3


def test_piecewise_and_function_torques(robot):
    schedule = [(0.0, [1.0, 0.0, 0.0]), (2.0, [0.0, 0.0, 0.0])]
    res = simulate(robot.model, schedule, duration=4.0, dt=0.5)
    np.testing.assert_allclose(res.tau[res.t >= 2.0], 0.0)
    v_after = res.qd[res.t >= 2.0, 0]
    np.testing.assert_allclose(v_after, v_after[0], rtol=1e-6)
    res2 = simulate(robot.model, lambda t, q, v: -2.0 * v, v0=np.array([0.1, 0.0, 0.0]), duration=2.0, dt=0.5)
    assert res2.work[-1] < 0 and abs(res2.qd[-1, 0]) < 0.1


def test_bad_inputs(robot):
    with pytest.raises(SpacearmError, match="must have 3 torques"):
        torque_function([(0.0, [1.0, 2.0])], 3)
    with pytest.raises(SpacearmError, match="begin at 0"):
        torque_function([(1.0, [1.0, 2.0, 3.0])], 3)
    with pytest.raises(SpacearmError, match="must be > 0"):
        simulate(robot.model, np.zeros(3), dt=0.0)


def test_a_hand_model_with_a_singular_mass_matrix_is_one_error(robot):
    from spacearm_pin.exceptions import SpacearmError
    from spacearm_pin.verify.models import DynamicsModel

    zero = DynamicsModel("zero", 3, tau_batch=lambda q, qd, qdd: np.zeros_like(q))
    with pytest.raises(SpacearmError, match="model zero: its mass matrix is singular"):
        simulate(robot.model, np.ones(3), duration=0.1, dt=0.1, hand_model=zero)


def test_a_sampled_profile_is_numpys_interpolation():
    """``sampled_torques`` against ``numpy.interp`` joint by joint: between, at and beyond the samples."""
    from spacearm_pin.motion.simulate import sampled_torques

    gen = rng(60)
    t = np.cumsum(gen.uniform(0.01, 0.2, size=40)) - 0.5
    tau = gen.normal(size=(40, 3))
    feed = sampled_torques(t, tau)
    for tt in [*gen.uniform(t[0] - 1, t[-1] + 1, size=300), *t, t[0] - 5, t[-1] + 5]:
        want = [np.interp(tt, t, tau[:, j]) for j in range(3)]
        np.testing.assert_allclose(feed(tt, None, None), want, rtol=0, atol=1e-14, err_msg=f"t = {tt}")


@pytest.mark.parametrize(
    ("t", "tau"),
    [
        ([0.0, 0.0, 1.0], np.zeros((3, 3))),
        ([0.0, np.nan], np.zeros((2, 3))),
        ([0.0, 1.0], np.zeros((3, 3))),
        ([0.0], np.zeros((1, 3))),
    ],
)
def test_a_sampled_profile_refuses_bad_times(t, tau):
    from spacearm_pin.motion.simulate import sampled_torques

    with pytest.raises(SpacearmError, match="sampled torques"):
        sampled_torques(np.array(t), tau)
