"""The batched CRBA of a free-floating tree against Pinocchio's ``crba``, state by state.

Pinocchio is the reference: every state's joint-space inertia matrix (its upper triangle,
mirrored) and the system's composite (``data.Ycrb[1]``: mass, centre of mass, rotational inertia
about it). Robots with revolute joints about rotated axes (the arm), trees with prismatic joints
(Panda's fingers), unbounded joints stored as (cos, sin) (kinova), a prismatic torso (tiago).
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.exceptions import InertiaWarning
from spacearm_pin.model.batch_crba import BatchCrba, CrbaBlocks
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_inverse import ReducedInverseDynamics, solve_base_inertia, symmetric_inverses
from spacearm_pin.model.robots import find_robot_urdf

#: Agreement with Pinocchio, relative to the largest entry of each state's matrix.
MATRIX_RTOL = 1e-13
SEED = 20261220


def _random_configurations(model: pin.Model, count: int, rng: np.random.Generator) -> np.ndarray:
    """Configurations (count, nq): the identity base pose, every joint at a seeded angle in [-3, 3]."""
    out = np.tile(pin.neutral(model), (count, 1))
    for j in range(2, model.njoints):
        joint = model.joints[j]
        value = rng.uniform(-3.0, 3.0, size=count)
        if joint.nq == 2:
            out[:, joint.idx_q], out[:, joint.idx_q + 1] = np.cos(value), np.sin(value)
        else:
            out[:, joint.idx_q] = value
    return out


def _floating(name: str | None):
    return load_floating_robot(None if name is None else find_robot_urdf(name), with_visuals=False)


@pytest.mark.parametrize("name", [None, "ur5", "panda", "kinova", "tiago_no_hand"])
def test_batched_crba_equals_pinocchio_state_by_state(name):
    robot = _floating(name)
    model, data = robot.model, robot.model.createData()
    assert BatchCrba.supports(model)
    rng = np.random.default_rng(SEED)
    q_full = _random_configurations(model, 40, rng)
    blocks = BatchCrba(model)(q_full, exact=True)
    mass, masses, centres, inertias = blocks.matrices(), blocks.mass, blocks.centre.T, blocks.inertia_centre
    for s, q in enumerate(q_full):
        reference = pin.crba(model, data, q)
        reference = np.triu(reference) + np.triu(reference, 1).T
        worst = np.max(np.abs(mass[s] - reference))
        assert worst <= MATRIX_RTOL * np.max(np.abs(reference)), (name, SEED, s, q.tolist(), worst)
        system = data.Ycrb[1]
        assert masses[s] == pytest.approx(system.mass, rel=1e-14)
        np.testing.assert_allclose(centres[s], system.lever, rtol=0, atol=1e-13 * max(1.0, np.abs(system.lever).max()))
        np.testing.assert_allclose(inertias[:, :, s], system.inertia, rtol=0, atol=1e-13 * np.abs(system.inertia).max())


def test_the_base_pose_is_ignored():
    robot = _floating(None)
    q_full = _random_configurations(robot.model, 5, np.random.default_rng(SEED))
    moved = q_full.copy()
    moved[:, :3] = [1.0, -2.0, 3.0]
    moved[:, 3:7] = [0.5, 0.5, 0.5, 0.5]
    batch = BatchCrba(robot.model)
    np.testing.assert_array_equal(batch(q_full).matrices(), batch(moved).matrices())


def test_other_joints_are_not_supported():
    fixed = pin.buildModelFromUrdf(str(find_robot_urdf("ur5")))  # no free flyer
    assert not BatchCrba.supports(fixed)
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, pin.Inertia.Random(), pin.SE3.Identity())
    ball = model.addJoint(root, pin.JointModelSpherical(), pin.SE3.Random(), "ball")
    model.appendBodyToJoint(ball, pin.Inertia.Random(), pin.SE3.Identity())
    assert not BatchCrba.supports(model)
    with pytest.raises(ValueError):
        BatchCrba(model)


@pytest.mark.parametrize("name", [None, "panda"])
def test_reduced_dynamics_through_the_batch_equal_pinocchio_state_by_state(name):
    """The reduced torques and base motion with the batched CRBA against the state-by-state loop."""
    robot = _floating(name)
    rng = np.random.default_rng(SEED)
    n = robot.n
    q, qd, qdd = rng.uniform(-2, 2, (300, n)), rng.normal(size=(300, n)), rng.normal(size=(300, n))
    batched = ReducedInverseDynamics(robot)
    looped = ReducedInverseDynamics(robot)
    looped._batch = None  # Pinocchio's crba state by state
    assert batched._batch is not None
    fast, slow = batched.solve(q, qd, qdd), looped.solve(q, qd, qdd)
    for got, want in (
        (fast.tau, slow.tau),
        (fast.base_twist, slow.base_twist),
        (fast.base_acceleration, slow.base_acceleration),
    ):
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
    np.testing.assert_allclose(batched.generalized_inertias(q), looped.generalized_inertias(q), rtol=1e-12, atol=1e-12)


def _every_robot():
    from spacearm_pin.model.robots import robot_names, robot_urdfs

    seen: dict[object, str] = {}
    for name in robot_names():
        seen.setdefault(robot_urdfs()[name], name)
    return sorted(seen.values())


def test_every_robot_of_example_robot_data_on_a_satellite():
    """Every robot the toolkit loads free-floating: the batch where it applies, else it says it does not."""
    checked, unsupported = [], []
    rng = np.random.default_rng(SEED)
    for name in _every_robot():
        try:
            with warnings.catch_warnings():  # a robot whose root has a degenerate inertia: not this test's concern
                warnings.simplefilter("ignore", InertiaWarning)
                robot = _floating(name)
        except Exception:  # refused by the loader (a joint of several DOF...): test_verify_sweep's concern
            continue
        model, data = robot.model, robot.model.createData()
        if not BatchCrba.supports(model):
            unsupported.append(name)
            continue
        q_full = _random_configurations(model, 6, rng)
        mass = BatchCrba(model)(q_full).matrices()
        for s, q in enumerate(q_full):
            reference = pin.crba(model, data, q)
            reference = np.triu(reference) + np.triu(reference, 1).T
            worst = np.max(np.abs(mass[s] - reference))
            assert worst <= MATRIX_RTOL * np.max(np.abs(reference)), (name, SEED, s, worst)
        checked.append(name)
    assert len(checked) >= 30, (checked, unsupported)


@pytest.mark.parametrize("name", [None, "panda"])
def test_blocks_of_pinocchio_matrices_are_the_batchs(name):
    """``CrbaBlocks.from_matrices`` (the state-by-state fallback) reads the same blocks the batch computes."""
    robot = _floating(name)
    model, data = robot.model, robot.model.createData()
    q_full = _random_configurations(model, 30, np.random.default_rng(SEED + 1))
    batch = BatchCrba(model)(q_full)
    matrices = np.array([pin.crba(model, data, q) for q in q_full])  # upper triangles only
    read = CrbaBlocks.from_matrices(matrices)
    for field in ("h_bm", "h_mm", "mass", "first_moment", "inertia_origin", "centre", "inertia_centre"):
        want = getattr(batch, field)
        np.testing.assert_allclose(getattr(read, field), want, rtol=0, atol=1e-13 * np.abs(want).max(), err_msg=field)
    symmetric = np.triu(matrices) + np.swapaxes(np.triu(matrices, 1), 1, 2)
    np.testing.assert_array_equal(read.matrices(), symmetric)


def test_the_base_solve_is_numpys_solve():
    """``solve_base_inertia`` (closed form from the composite) against ``numpy.linalg.solve`` on ``H_b``."""
    robot = _floating("panda")
    rng = np.random.default_rng(SEED + 2)
    q_full = _random_configurations(robot.model, 50, rng)
    blocks = BatchCrba(robot.model)(q_full)
    h_b = blocks.matrices()[:, :6, :6]
    k = symmetric_inverses(blocks.inertia_centre)
    for shape in ((6, 50), (6, 4, 50)):
        force = rng.normal(size=shape)
        got = solve_base_inertia(blocks, k, force)
        flat = force.reshape(6, -1, 50)
        want = np.stack([np.linalg.solve(h_b[s], flat[:, :, s]) for s in range(50)], axis=-1).reshape(shape)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-11 * np.abs(want).max(), err_msg=f"seed {SEED + 2}")


def test_the_base_solve_is_exact_on_a_heavy_satellite():
    """The exact composite (I_C summed about the CoM) solves ``H_b x = f`` as exact rational arithmetic does.

    A 1e9 kg satellite whose CoM is 1 m from base_link's origin: ``H_b``'s rotational block holds
    ``I_C + m |c|^2`` with ``m |c|^2 = 1e9`` kg m^2, so a float solve with ``H_b`` loses ``I_C`` to rounding
    (5e-11 relative here for the composite read back from ``H_b``). The reference is SymPy's exact solve
    with ``H_b`` built in rationals from Pinocchio's composite (``data.Ycrb[1]``: mass, CoM, ``I_C``).
    """
    import sympy as sp

    robot = _floating(None)
    model = robot.model.copy()
    body = model.inertias[1]
    model.inertias[1] = pin.Inertia(1e9, np.array([0.0, 0.0, -1.0]), body.inertia)
    data = model.createData()
    rng = np.random.default_rng(SEED + 3)
    q_full = _random_configurations(model, 4, rng)
    blocks = BatchCrba(model)(q_full, exact=True)
    force = rng.normal(size=(6, 4)) * np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])[:, None]
    got = solve_base_inertia(blocks, symmetric_inverses(blocks.inertia_centre), force)
    for s, q in enumerate(q_full):
        pin.crba(model, data, q)
        system = data.Ycrb[1]
        mass, (c0, c1, c2) = sp.Rational(float(system.mass)), (sp.Rational(float(x)) for x in system.lever)
        inertia = sp.Matrix(3, 3, [sp.Rational(float(x)) for x in np.asarray(system.inertia).ravel()])
        skew = sp.Matrix([[0, -c2, c1], [c2, 0, -c0], [-c1, c0, 0]])
        h_b = sp.BlockMatrix([[mass * sp.eye(3), -mass * skew], [mass * skew, inertia - mass * skew * skew]])
        rhs = sp.Matrix([sp.Rational(float(x)) for x in force[:, s]])
        want = np.array([float(x) for x in sp.Matrix(h_b).LUsolve(rhs)])
        worst = np.max(np.abs(got[:, s] - want)) / np.max(np.abs(want))
        assert worst <= 1e-13, (SEED + 3, s, worst)
