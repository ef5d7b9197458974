"""reduced_inverse_dynamics called per state: the full system's RNEA, and no thread pool per call."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import find_robot_urdf
from spacearm_pin.model import floating_cache
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_inverse import ReducedInverseDynamics, reduced_inverse_dynamics

from .cases import SEED

#: Agreement [relative to the largest torque] with the reference below.
RTOL = 1e-10


def full_system_torques(robot, q, qd, qdd) -> np.ndarray:
    """The reference, written here: Pinocchio's full-system RNEA at the base twist of zero momentum
    (``M[:6] v = 0``) and the base acceleration of zero base wrench (the base rows of RNEA zero),
    both solved with numpy from Pinocchio's CRBA; at the identity base pose."""
    model, data = robot.model, robot.data
    q_full = np.concatenate([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], q])
    mass = pin.crba(model, data, q_full).copy()
    mass = np.triu(mass) + np.triu(mass, 1).T
    v_full = np.concatenate([-np.linalg.solve(mass[:6, :6], mass[:6, 6:] @ qd), qd])
    rest = pin.rnea(model, data, q_full, v_full, np.concatenate([np.zeros(6), qdd])).copy()
    a_full = np.concatenate([-np.linalg.solve(mass[:6, :6], rest[:6]), qdd])
    forces = pin.rnea(model, data, q_full, v_full, a_full)
    assert np.max(np.abs(forces[:6])) < 1e-9 * max(1.0, np.max(np.abs(forces)))  # no wrench on the base
    return forces[6:].copy()


@pytest.fixture(scope="module", params=["arm", "ur5"])
def robot(request):
    if request.param == "arm":
        return load_floating_robot(base_mass=500.0, with_visuals=False)
    return load_floating_robot(find_robot_urdf("ur5"), base_mass=30.0, with_visuals=False)


def _states(robot, count: int):
    rng = np.random.default_rng(SEED)
    return (rng.uniform(-1.0, 1.0, (count, robot.n)) for _ in range(3))


def test_per_state_and_batched_torques_are_the_full_systems(robot):
    q, qd, qdd = _states(robot, 12)
    reference = np.array([full_system_torques(robot, *s) for s in zip(q, qd, qdd, strict=True)])
    scale = np.max(np.abs(reference))
    one_by_one = np.array([reduced_inverse_dynamics(robot, *s) for s in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(one_by_one, reference, rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(reduced_inverse_dynamics(robot, q, qd, qdd), reference, rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(ReducedInverseDynamics(robot)(q, qd, qdd), reference, rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(reduced_inverse_dynamics(robot, q[:2], qd[:2], qdd[:2]), reference[:2], rtol=0,
                               atol=RTOL * scale)  # fmt: skip


def test_repeated_calls_build_no_pool(monkeypatch):
    """Structure, not time: count Pinocchio's ModelPool constructions (the old path built one a call)."""
    built = []
    real = pin.ModelPool

    def counting(*args, **kwargs):
        built.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(pin, "ModelPool", counting)
    robot = load_floating_robot(with_visuals=False)
    q, qd, qdd = _states(robot, 40)
    for state in zip(q, qd, qdd, strict=True):  # a user model calling it once per state
        reduced_inverse_dynamics(robot, *state)
    assert built == []
    before = floating_cache.cache_info()
    for _ in range(5):  # batches: one kept instance, one pool
        reduced_inverse_dynamics(robot, q, qd, qdd)
    after = floating_cache.cache_info()
    assert len(built) == 1 and after["built"] - before["built"] == 1 and after["hits"] - before["hits"] == 4
    # the model edited in place: the kept instance (its pool holds a copy of the old model) is not reused
    heavier = robot.model.inertias[2]
    robot.model.inertias[2] = pin.Inertia(2.0 * heavier.mass, heavier.lever, 2.0 * heavier.inertia)
    edited = reduced_inverse_dynamics(robot, q, qd, qdd)
    assert len(built) == 2
    reference = np.array([full_system_torques(robot, *s) for s in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(edited, reference, rtol=0, atol=RTOL * np.max(np.abs(reference)))


def test_the_composite_inverse_is_numpys_inverse():
    """``composite_inverse`` (closed form from mass, CoM, I_C) against ``numpy.linalg.inv`` of the 6x6 matrix."""
    from spacearm_pin.model.floating_dynamics import composite_inverse, symmetric_from_upper

    pin.seed(SEED)
    for _ in range(50):
        body = pin.Inertia.Random()
        want = np.linalg.inv(body.matrix())
        np.testing.assert_allclose(composite_inverse(body), want, rtol=0, atol=1e-9 * np.abs(want).max())
    upper = np.triu(np.random.default_rng(SEED).normal(size=(4, 5, 5)))
    np.testing.assert_array_equal(symmetric_from_upper(upper), upper + np.swapaxes(np.triu(upper, 1), 1, 2))
