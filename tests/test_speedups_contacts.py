"""Issue 21: following an open contact without every row gives the row-by-row end and depth.

The reference everywhere is the straightforward loop of the sweep before issue 21: the pair's
distance at every row after the contact, stopping at the first row that ends it (``d > 0`` once
a penetration was sampled, else ``d >= RESOLUTION_M``), the depth the deepest ``-d`` before.
On synthetic distances (known Lipschitz functions, any scenario) and on seeded motions of the
arm through the satellite, fed block by block as ``torques`` streams them.
"""

from __future__ import annotations

import numpy as np
import pytest

from spacearm_pin.model.collision import load_collision_model
from spacearm_pin.model.robot import load_robot
from spacearm_pin.motion.contact_follow import FOLLOW_SLACK_M, follow_contact
from spacearm_pin.motion.contacts import RESOLUTION_M, ContactSweep

#: coal's GJK/EPA tolerances are 1e-6 m: Pinocchio's cached GJK guess moves a distance by less than this [m].
COAL_TOL_M = 1e-5


def rows_follow(values, depth: float, resolution: float) -> tuple[int | None, float]:
    """The straightforward follow: the first row that ends the contact, and the depth before it."""
    for i, d in enumerate(values):
        if (d > 0.0 and depth > 0.0) or d >= resolution:
            return i, depth
        depth = max(depth, -d)
    return None, depth


class RowByRowSweep(ContactSweep):
    """The sweep with the follow of before issue 21: every row, through ``distance(row, pair)``."""

    def __init__(self, collision, distance) -> None:
        super().__init__(collision)
        self._distance = distance

    def _follow(self, q: np.ndarray) -> None:
        if self._open is None or self.first is None:
            return
        from dataclasses import replace

        pair = self._open
        end, self._depth = rows_follow((self._distance(row, pair) for row in q), self._depth, self.resolution)
        if end is not None:
            self._open = None
        self.first = replace(self.first, depth_m=self._depth)


def _synthetic(seed: int):
    """A 2-joint path (with stops) and a distance 1-Lipschitz in the levers' metric."""
    gen = np.random.default_rng(seed)
    n = int(gen.integers(2, 3000))
    steps = gen.normal(scale=gen.choice([1e-4, 1e-3, 1e-2]), size=(n, 2)) * (gen.random((n, 1)) > 0.2)  # rests
    q = np.cumsum(steps, axis=0) + gen.uniform(-2, 2, 2)
    lever = gen.uniform(0.1, 2.0, 2)
    offset = gen.uniform(-0.6, 0.6) * float(lever.sum())
    scale = gen.uniform(0.2, 1.0, 2)  # 1: the bound is tight

    def distance(row: np.ndarray) -> float:
        return float(offset + scale[0] * lever[0] * np.sin(row[0]) + scale[1] * lever[1] * np.cos(row[1]))

    depth = float(gen.choice([0.0, 0.0, gen.uniform(0, 0.1)]))
    resolution = float(gen.choice([RESOLUTION_M, 0.05, 0.3]))
    return q, lever, distance, depth, resolution


@pytest.mark.parametrize("seed", range(300))
def test_follow_gives_the_row_by_row_end_and_depth_on_known_functions(seed):
    q, lever, distance, depth, resolution = _synthetic(seed)
    values = [distance(row) for row in q]
    found = follow_contact(lambda i: distance(q[i]), lever, q, depth, resolution, slack=1e-12)
    end, deepest = rows_follow(values, depth, resolution)
    assert (found.end, found.depth_m) == (end, deepest), f"seed {seed}: {len(q)} rows"
    assert found.evaluations <= len(q)


def test_the_synthetic_cases_cover_every_way_a_contact_goes():
    """Not vacuous: ends before and after a penetration, lasts, starts deep, saves evaluations."""
    seen, saved = set(), 0
    for seed in range(300):
        q, lever, distance, depth, resolution = _synthetic(seed)
        values = np.array([distance(row) for row in q[:: max(1, len(q) // 300)]])  # enough to classify
        end, _ = rows_follow(values, depth, resolution)
        penetrated = depth > 0 or bool(np.any(values[: len(values) if end is None else end] < 0))
        seen.add((end is None, penetrated, depth > 0))
        found = follow_contact(lambda i, q=q, distance=distance: distance(q[i]), lever, q, depth, resolution)
        saved += found.evaluations < len(q) / 4
    assert seen >= {(True, True, True), (False, True, True), (True, True, False), (False, True, False),
                    (False, False, False)}  # fmt: skip
    assert saved > 50


def test_a_nan_distance_proves_nothing():
    """A NaN row is skipped by the loop (no end, no depth); the follow must look at every row near it."""
    q = np.linspace(0.0, 1.2, 1201).reshape(-1, 1)
    values = -0.01 - 0.3 * np.sin(np.pi * q[:, 0])  # 0.94-Lipschitz; deepest at row 500, ends after row 1010
    for nan in ([500], [500, 1009], [0, 499, 501]):
        with_nan = values.copy()
        with_nan[nan] = np.nan
        found = follow_contact(lambda i, v=with_nan: float(v[i]), np.array([1.0]), q, 0.01, RESOLUTION_M)
        assert (found.end, found.depth_m) == rows_follow(with_nan, 0.01, RESOLUTION_M), nan


@pytest.fixture(scope="module")
def arm_collision():
    robot = load_robot(None, with_visuals=False)
    return load_collision_model(robot.path, robot.model)


def test_distances_are_those_of_the_configuration_alone(arm_collision):
    """The same bits in any order, one pair or all; Pinocchio's cached GJK guess to coal's tolerance."""
    import pinocchio as pin

    gen = np.random.default_rng(7)
    q = gen.uniform(-1.6, 1.6, size=(300, 3))
    forward = np.array([[arm_collision.pair_distance(row, k) for k in range(8)] for row in q])
    backward = np.array([[arm_collision.pair_distance(row, k) for k in reversed(range(8))] for row in q[::-1]])
    assert np.array_equal(forward, backward[::-1, ::-1])
    every = np.array([arm_collision.distances(row) for row in q[::-1]])[::-1]
    assert np.array_equal(forward, every)
    cached = pin.GeometryData(arm_collision.geometry)  # Pinocchio's default: each GJK from the pair's last result
    model, data, geometry = arm_collision.model, arm_collision.model.createData(), arm_collision.geometry
    before = []
    for row in q:
        pin.computeDistances(model, data, geometry, cached, arm_collision.configuration(row))
        before.append([r.min_distance for r in cached.distanceResults])
    assert np.max(np.abs(forward - np.array(before))) < COAL_TOL_M
    assert np.any(forward < 0) and np.any(forward > 0)


def _motion(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A seeded smooth motion of the arm at 1 kHz that may dip link 2 into the satellite."""
    gen = np.random.default_rng(seed)
    t = np.arange(int(gen.integers(2000, 8000))) * 1e-3
    centre = np.array([gen.uniform(-0.5, 0.5), gen.uniform(-0.9, 0.0), gen.uniform(-1.0, 1.5)])
    amplitude, omega, phase = gen.uniform(0.0, 0.6, 3), gen.uniform(0.2, 3.0, 3), gen.uniform(0, 2 * np.pi, 3)
    q = centre + amplitude * np.sin(np.outer(t, omega) + phase)
    hold = gen.integers(0, len(t), 2)  # a stop: the same row repeated
    q[min(hold) : max(hold) // 2 + min(hold) // 2] = q[min(hold)]
    return t, q


def _feed(sweep: ContactSweep, t: np.ndarray, q: np.ndarray, sizes) -> None:
    start = 0
    for size in sizes:
        sweep.feed(t[start : start + size], q[start : start + size])
        start += size
    sweep.feed(t[start:], q[start:])


@pytest.mark.parametrize("seed", range(12))
def test_first_contact_and_depth_are_those_of_the_row_by_row_sweep(arm_collision, seed):
    t, q = _motion(seed)
    sizes = np.random.default_rng(seed).integers(1, 3000, 6)
    new = ContactSweep(arm_collision)
    _feed(new, t, q, sizes)
    exact = RowByRowSweep(arm_collision, arm_collision.pair_distance)
    _feed(exact, t, q, sizes)
    before = RowByRowSweep(arm_collision, lambda row, pair: float(arm_collision.distances(row)[pair]))  # as before
    _feed(before, t, q, sizes)
    if exact.first is None:
        assert new.first is None and before.first is None
        return
    a = new.first
    for reference in (exact, before):
        first = reference.first
        assert (a.link_a, a.link_b, a.geometries, a.t_s) == (first.link_a, first.link_b, first.geometries, first.t_s)
        assert np.array_equal(a.q_rad, first.q_rad)
        assert a.depth_m == first.depth_m, f"seed {seed}"  # the same rows' distances: the same bits
        assert (new._open is None) == (reference._open is None)
    assert new.evaluations < exact.evaluations or exact.evaluations < 100


def test_the_seeded_motions_touch_leave_and_save(arm_collision):
    """Not vacuous: most motions touch, some leave the satellite again, and the follow saves rows."""
    touched = left = 0
    for seed in range(12):
        t, q = _motion(seed)
        sweep = ContactSweep(arm_collision)
        sweep.feed(t, q)
        if sweep.first is not None:
            touched += 1
            left += sweep._open is None
            rows_after = int(np.sum(t > sweep.first.t_s))
            assert sweep.evaluations < max(200, rows_after / 4), f"seed {seed}"
    assert touched >= 6 and left >= 2, (touched, left)


def test_the_slack_covers_coals_error_between_close_configurations(arm_collision):
    """FOLLOW_SLACK_M against the largest change of a pair's distance beyond the Lipschitz bound."""
    gen = np.random.default_rng(11)
    worst = 0.0
    for _ in range(300):
        q = gen.uniform(-1.6, 1.6, 3)
        dq = gen.normal(size=3) * 10.0 ** gen.uniform(-9, -4)
        for k in range(arm_collision.pair_count):
            change = abs(arm_collision.pair_distance(q, k) - arm_collision.pair_distance(q + dq, k))
            worst = max(worst, change - float(arm_collision.levers[k] @ np.abs(dq)))
    assert worst < FOLLOW_SLACK_M / 2
