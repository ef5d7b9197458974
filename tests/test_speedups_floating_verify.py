"""Issue 21: the reference of ``verify --base floating`` against the straightforward computation.

``ReducedInverseDynamics.with_velocity_part`` (the reference's ``terms``) works chunk by chunk on
the CRBA's blocks with the states last and solves ``S = H_b^-1 H_bm`` from the system's composite.
Checked on seeded states over several chunks against the full system solved state by state
(Pinocchio's CRBA and RNEA, numpy's solve: zero momentum, zero base wrench), for a light and a
very heavy satellite.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.model.floating import BASE_NV, load_floating_robot
from spacearm_pin.model.floating_inverse import CHUNK, ReducedInverseDynamics
from spacearm_pin.model.floating_state import full_configuration

SEED = 2121
#: Relative agreement with the state-by-state solve (the rounding of two algorithms).
RTOL = 1e-9


def _states(robot, rows: int, seed: int = SEED):
    gen = np.random.default_rng(seed)
    return gen.uniform(-2, 2, (rows, robot.n)), gen.uniform(-1, 1, (rows, robot.n)), gen.normal(size=(rows, robot.n))


def _state_by_state(robot, q, qd, qdd):
    """Torques and their velocity part from the full system: H v = 0, H [a_b; qdd] + c = [0; tau]."""
    data = robot.model.createData()
    taus, velocity = [], []
    for qi, qdi, qddi in zip(q, qd, qdd, strict=True):
        q_full = full_configuration(robot, qi)
        mass = pin.crba(robot.model, data, q_full)
        mass = np.triu(mass) + np.triu(mass, 1).T
        h_b, h_bm, h_mm = mass[:BASE_NV, :BASE_NV], mass[:BASE_NV, BASE_NV:], mass[BASE_NV:, BASE_NV:]
        v_full = np.concatenate([-np.linalg.solve(h_b, h_bm @ qdi), qdi])
        bias = pin.rnea(robot.model, data, q_full, v_full, np.zeros(robot.model.nv))
        a_b = -np.linalg.solve(h_b, h_bm @ qddi + bias[:BASE_NV])
        taus.append(h_bm.T @ a_b + h_mm @ qddi + bias[BASE_NV:])
        c_b = -np.linalg.solve(h_b, bias[:BASE_NV])  # the same at qdd = 0
        velocity.append(h_bm.T @ c_b + bias[BASE_NV:])
    return np.array(taus), np.array(velocity)


@pytest.fixture(scope="module")
def robot():
    return load_floating_robot(with_visuals=False)


@pytest.mark.parametrize("mass", [None, 1e8])
def test_terms_and_inertias_are_the_full_systems(robot, mass):
    if mass is not None:  # a heavy satellite, its inertia kept: the exact path (H_b^-1 from Pinocchio's composite)
        model = robot.model.copy()
        body = model.inertias[1]
        model.inertias[1] = pin.Inertia(mass, body.lever, body.inertia)
        robot = replace(robot, model=model, data=model.createData())
    rows = 2 * CHUNK + 5
    q, qd, qdd = _states(robot, rows, SEED + 1)
    dynamics = ReducedInverseDynamics(robot)
    assert dynamics.exact == (mass is not None)
    total, velocity = dynamics.with_velocity_part(q, qd, qdd)
    pick = np.random.default_rng(SEED).choice(rows, 120, replace=False)
    tau_ref, velocity_ref = _state_by_state(robot, q[pick], qd[pick], qdd[pick])
    scale = np.max(np.abs(tau_ref))
    assert np.max(np.abs(total[pick] - tau_ref)) <= RTOL * scale, f"seed {SEED}"
    assert np.max(np.abs(velocity[pick] - velocity_ref)) <= RTOL * scale, f"seed {SEED}"
    # H* against H_mm - H_bm^T H_b^-1 H_bm by numpy's solve
    inertia = dynamics.generalized_inertias(q[pick[:20]])
    data = robot.model.createData()
    for k, qi in zip(range(20), q[pick[:20]], strict=True):
        full = pin.crba(robot.model, data, full_configuration(robot, qi))
        full = np.triu(full) + np.triu(full, 1).T
        h_b, h_bm = full[:BASE_NV, :BASE_NV], full[:BASE_NV, BASE_NV:]
        expected = full[BASE_NV:, BASE_NV:] - h_bm.T @ np.linalg.solve(h_b, h_bm)
        assert np.allclose(inertia[k], expected, rtol=RTOL, atol=RTOL * np.max(np.abs(expected)))
