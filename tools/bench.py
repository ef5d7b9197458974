"""Benchmarks of spacearm_pin, as ratios against a bare ``pinocchio.rnea`` loop in the same run.

Machines are noisy and absolute times are not comparable between them, so every figure is
printed as a ratio to the time of a plain Python loop of ``pinocchio.rnea`` over as many
states, measured in the same run.

Usage: ``python tools/bench.py [--samples N] [--only NAME ...]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from spacearm_pin import load_robot


def rnea_loop_seconds(model: pin.Model, samples: int, seed: int = 0) -> float:
    """Wall time [s] of a bare Python loop of ``pinocchio.rnea`` over ``samples`` states."""
    data = model.createData()
    gen = np.random.default_rng(seed)
    q = gen.uniform(-1.5, 1.5, size=(samples, model.nq))
    v = gen.normal(size=(samples, model.nv))
    a = gen.normal(size=(samples, model.nv))
    start = time.perf_counter()
    for i in range(samples):
        pin.rnea(model, data, q[i], v[i], a[i])
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=300_000)
    args = parser.parse_args()
    model = load_robot(with_visuals=False).model
    seconds = rnea_loop_seconds(model, args.samples)
    print(f"baseline: bare pinocchio.rnea loop, {args.samples} states: {seconds:.3f} s")


if __name__ == "__main__":
    main()
