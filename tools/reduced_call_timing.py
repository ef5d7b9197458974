"""Per-call cost of ``reduced_inverse_dynamics`` called once per state, before and after it stopped building a pool.

Usage: ``python tools/reduced_call_timing.py [--states N] [--repeat R]``. Prints microseconds per
state (best of ``--repeat``) for: the old per-call path (a new ``ReducedInverseDynamics``, with its
``ModelPool``, on every call), the convenience now (one state: one CRBA and one RNEA), one batched
call over all the states, and a bare ``pinocchio.rnea`` of the full system (the floor).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_inverse import ReducedInverseDynamics, reduced_inverse_dynamics


def best_us_per_state(run, states: int, repeat: int) -> float:
    """Best wall time of ``run()`` over ``repeat`` runs, in microseconds per state."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best / states * 1e6


def main() -> None:
    """Print the four figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=500)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    robot = load_floating_robot(with_visuals=False)
    rng = np.random.default_rng(0)
    q, qd, qdd = (rng.uniform(-1.0, 1.0, (args.states, robot.n)) for _ in range(3))
    rows = list(zip(q, qd, qdd, strict=True))
    q_full = np.concatenate([np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], (args.states, 1)), q], axis=1)
    v_full = np.concatenate([np.zeros((args.states, 6)), qd], axis=1)
    a_full = np.concatenate([np.zeros((args.states, 6)), qdd], axis=1)
    data = robot.model.createData()
    figures = {
        "old: a new ReducedInverseDynamics per call": lambda: [
            ReducedInverseDynamics(robot)(a[None], b[None], c[None]) for a, b, c in rows
        ],
        "reduced_inverse_dynamics per state (now)": lambda: [reduced_inverse_dynamics(robot, *row) for row in rows],
        "reduced_inverse_dynamics, one batched call": lambda: reduced_inverse_dynamics(robot, q, qd, qdd),
        "bare pinocchio.rnea of the full system": lambda: [
            pin.rnea(robot.model, data, *s) for s in zip(q_full, v_full, a_full, strict=True)
        ],
    }
    for name, run in figures.items():
        print(f"{name:48s} {best_us_per_state(run, args.states, args.repeat):9.1f} us/state")


if __name__ == "__main__":
    main()
