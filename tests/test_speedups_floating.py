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
