"""The reduced free-floating dynamics' cached CRBA blocks against the straightforward row-by-row computation.

``ReducedInverseDynamics`` keeps the CRBA blocks of the last chunks of configurations, so that
the torques and the base's reaction of one block of rows (``torques --base floating``) run one
CRBA per state, not two. Checked on seeded states: the torques against the full system solved
row by row (Pinocchio's CRBA and RNEA, numpy's solve: zero momentum, zero base wrench), and a
second call on the same states (from the cache) against a fresh instance, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.model.floating import BASE_NV, load_floating_robot
from spacearm_pin.model.floating_inverse import CHUNK, ReducedInverseDynamics
from spacearm_pin.model.floating_state import full_configuration

SEED = 2112
#: Relative agreement of the batched torques with the row-by-row solve (rounding of two algorithms).
TORQUE_RTOL = 1e-9


def _row_by_row(robot, q, qd, qdd):
    """Torques and base twists from the full system: H v = 0 (momentum), H [a_b; qdd] + c = [0; tau]."""
    taus, twists = [], []
    data = robot.model.createData()
    for qi, qdi, qddi in zip(q, qd, qdd, strict=True):
        q_full = full_configuration(robot, qi)
        mass = pin.crba(robot.model, data, q_full)
        mass = np.triu(mass) + np.triu(mass, 1).T
        h_b, h_bm, h_mm = mass[:BASE_NV, :BASE_NV], mass[:BASE_NV, BASE_NV:], mass[BASE_NV:, BASE_NV:]
        v_b = -np.linalg.solve(h_b, h_bm @ qdi)
        v_full = np.concatenate([v_b, qdi])
        bias = pin.rnea(robot.model, data, q_full, v_full, np.zeros(robot.model.nv))
        a_b = -np.linalg.solve(h_b, h_bm @ qddi + bias[:BASE_NV])
        taus.append(h_bm.T @ a_b + h_mm @ qddi + bias[BASE_NV:])
        twists.append(v_b)
    return np.array(taus), np.array(twists)


def test_cached_blocks_give_the_row_by_row_torques_and_the_fresh_reaction():
    robot = load_floating_robot(with_visuals=False)
    gen = np.random.default_rng(SEED)
    rows = CHUNK + 300  # two chunks
    q, qd, qdd = (
        gen.uniform(-2, 2, (rows, robot.n)),
        gen.uniform(-1, 1, (rows, robot.n)),
        gen.normal(size=(rows, robot.n)),
    )
    dynamics = ReducedInverseDynamics(robot)
    tau = dynamics(q, qd, qdd)
    twist, com = dynamics.base_motion(q, qd)  # the same configurations: from the cache
    fresh_twist, fresh_com = ReducedInverseDynamics(robot).base_motion(q, qd)
    assert np.array_equal(twist, fresh_twist) and np.array_equal(com, fresh_com)
    assert np.array_equal(dynamics(q, qd, qdd), tau)  # again, from the cache
    pick = gen.choice(rows, 150, replace=False)
    reference, ref_twist = _row_by_row(robot, q[pick], qd[pick], qdd[pick])
    scale = np.max(np.abs(reference))
    worst = np.max(np.abs(tau[pick] - reference)) / scale
    assert worst < TORQUE_RTOL, (SEED, worst, pick[np.argmax(np.max(np.abs(tau[pick] - reference), axis=1))])
    assert np.max(np.abs(twist[pick] - ref_twist)) < TORQUE_RTOL * np.max(np.abs(ref_twist)), SEED
    other = gen.uniform(-2, 2, (rows, robot.n))  # other configurations are not mistaken for cached ones
    assert not np.array_equal(dynamics(other, qd, qdd), tau)
    fast = dynamics(other[:150], qd[:150], qdd[:150])
    assert np.max(np.abs(fast - _row_by_row(robot, other[:150], qd[:150], qdd[:150])[0])) < TORQUE_RTOL * scale


XYZ = np.array([[2.5, 0.0, 0.3], [2.0, 0.8, 0.6], [2.2, -0.5, 1.0], [2.2, 0.3, 0.2]])


def _tables(plan):
    """The plan's rows and floating summary with the batched rows, then with Pinocchio row by row."""
    batched = np.concatenate(list(plan.blocks(rows=700)))
    summary = plan.floating_summary()
    plan.floating.kin = None  # the straightforward path: forward kinematics and centroidal momentum per row
    plan._probes = None
    plan.set_floating(plan.floating.robot, plan.floating.frame)
    plan.floating.kin = None
    plain = np.concatenate(list(plan.blocks(rows=700)))
    assert len(plan.floating.reaction.rotations) > 0  # the loop's per-row orientations: it did run
    return batched, summary, plain, plan.floating_summary()


def test_batched_floating_rows_are_the_row_by_row_ones(arm_robot):
    """``torques --base floating`` rows: the frame from the fixed-base kinematics against Pinocchio per row."""
    from pathlib import Path

    from spacearm_pin.motion.profiles import plan_profile
    from spacearm_pin.motion.waypoints import Waypoints

    w = Waypoints(Path("w"), "xyz", XYZ, np.array([0.0, 6.0, 12.0, 20.0]), [2, 3, 4, 5])
    plan = plan_profile(w, arm_robot, rate=100, floating=load_floating_robot(with_visuals=False))
    assert plan.floating.kin is not None  # the fast path is the one taken
    batched, summary, plain, plain_summary = _tables(plan)
    assert batched.shape == plain.shape == (2001, len(plan.columns))
    scale = np.maximum(np.max(np.abs(plain), axis=0), 1e-300)
    worst = np.max(np.abs(batched - plain) / scale, axis=0)
    assert np.all(worst < 1e-12), dict(zip(plan.columns, worst, strict=True))
    assert summary["max_momentum"] < 1e-9 and plain_summary["max_momentum"] < 1e-9
    assert np.allclose(summary["waypoint_miss_inertial_m"], plain_summary["waypoint_miss_inertial_m"], atol=1e-12)
    assert summary["max_base_rotation_rad"] == pytest.approx(plain_summary["max_base_rotation_rad"], rel=1e-12)
