"""The fast paths of ``spacearm reproduce`` against the straightforward computations, and its process pool.

* :func:`~spacearm_pin.motion.trajectory.waypoint_evaluator` (coefficients once, one time at
  a time) gives the numbers of :func:`~spacearm_pin.motion.trajectory.through_waypoints` bit
  for bit, on seeded waypoints.
* :class:`~spacearm_pin.model.floating_dynamics.BaseRate` (the attitude integration's base
  rate) against :func:`~spacearm_pin.model.floating_dynamics.zero_momentum_velocity` and
  against Pinocchio's centroidal momentum, which the rate must make zero (also on a heavy
  satellite far off base_link's origin).
* :func:`~spacearm_pin.reproduce.parallel.run_tasks`: results in the order given whatever the
  number of workers, errors propagate, no worker is left behind.
* A reproduction interrupted while its workers run (SIGTERM to it, Ctrl-C to its process
  group) ends with one line, leaves no temporary and no worker process.

The serial and the parallel reproduction writing the same report is checked in
``tests/test_reproduce.py`` (its page-only run is serial, its folder run parallel).
"""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_dynamics import BaseRate, zero_momentum_velocity
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.motion.trajectory import through_waypoints, waypoint_derivatives, waypoint_evaluator
from spacearm_pin.reproduce.parallel import run_tasks

from .hostile import assert_no_temporaries, interrupt, start_cli, wait_for

SEED = 20261219
#: Relative agreement of two computations of the same base rate (rounding only).
RATE_RTOL = 1e-12


def test_waypoint_evaluator_is_through_waypoints_bit_for_bit():
    gen = np.random.default_rng(SEED)
    for trial in range(30):
        count = int(gen.integers(2, 90))
        t_knots = np.cumsum(gen.uniform(0.01, 2.0, count))
        q_knots = gen.normal(size=(count, int(gen.integers(1, 8))))
        evaluate = waypoint_evaluator(t_knots, q_knots)
        knots = waypoint_derivatives(t_knots, q_knots)
        singles = [np.array([t]) for t in [*gen.uniform(t_knots[0], t_knots[-1], 40), *t_knots]]
        batches = [np.sort(gen.uniform(t_knots[0], t_knots[-1], int(gen.integers(2, 300)))), t_knots]
        for t in singles + batches:
            fast, plain = evaluate(t), through_waypoints(t_knots, q_knots, t, knots)
            for name in ("q", "qd", "qdd"):
                assert np.array_equal(getattr(fast, name), getattr(plain, name)), (SEED, trial, name, t[:3])


@pytest.mark.parametrize(
    "satellite", [{}, {"base_mass": 1e9, "base_inertia": (1e9, 1e9, 1e9), "base_com": (1.0, -0.5, 0.3)}]
)
def test_base_rate_is_the_zero_momentum_rate(satellite):
    robot = load_floating_robot(with_visuals=False, **satellite)
    rate = BaseRate(robot)
    gen = np.random.default_rng(SEED)
    worst = 0.0
    for _ in range(200):
        q, qd = gen.uniform(-2.5, 2.5, robot.n), gen.uniform(-1.0, 1.0, robot.n)
        omega = rate(q, qd)
        plain = zero_momentum_velocity(robot, q, qd)
        assert np.allclose(omega, plain[3:6], rtol=RATE_RTOL, atol=RATE_RTOL * np.max(np.abs(plain[3:6]))), (SEED, q)
        # Pinocchio's own momentum about the CoM, with the linear part from the straightforward computation
        v_full = np.concatenate([plain[:3], omega, qd])
        h = pin.computeCentroidalMomentum(robot.model, robot.data, full_configuration(robot, q), v_full).vector
        arm = np.concatenate([np.zeros(6), qd])
        scale = np.max(
            np.abs(pin.computeCentroidalMomentum(robot.model, robot.data, full_configuration(robot, q), arm))
        )
        worst = max(worst, float(np.max(np.abs(h)) / scale))
    assert worst < 1e-9, (SEED, worst)


def _seeded(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=1000).cumsum()


def _fails() -> None:
    raise ValueError("part 2 failed")


def _cannot_write() -> None:
    from spacearm_pin.atomic import OutputError

    raise OutputError("rep/fig.png", "no space left on the device")


def test_an_error_with_data_in_a_worker_reaches_the_caller_whole():
    """Found by the full-disk test: an OutputError (path, reason) did not unpickle and the pool hung."""
    from spacearm_pin.atomic import OutputError

    before = set(_children(os.getpid()))  # children of earlier tests are not ours
    for jobs in (1, 2):
        with pytest.raises(OutputError) as raised:
            run_tasks([("a", lambda: 1), ("figures", _cannot_write)], jobs=jobs)
        assert raised.value.path == "rep/fig.png" and raised.value.reason == "no space left on the device"
        assert str(raised.value) == "cannot write 'rep/fig.png': no space left on the device" or "rep/fig.png" in str(
            raised.value
        )
    assert not set(_children(os.getpid())) - before


def _disk_full():
    import errno

    raise OSError(errno.ENOSPC, "No space left on device")


def test_an_os_error_in_a_worker_keeps_its_errno_and_message():
    """Found by the full-disk test: rebuilt from its args alone it said "(28, 'No space left on device')"."""
    import errno

    for jobs in (1, 2):
        with pytest.raises(OSError) as raised:
            run_tasks([("a", lambda: 1), ("figures", _disk_full)], jobs=jobs)
        assert raised.value.errno == errno.ENOSPC and raised.value.strerror == "No space left on device"


def test_then_runs_once_its_tasks_are_in_with_any_number_of_workers():
    for jobs in (1, 2):
        seen: list[dict] = []
        out = run_tasks([(f"part {k}", lambda k=k: k * k) for k in range(4)], jobs=jobs, then=({0, 2}, seen.append))
        assert out == [0, 1, 4, 9] and len(seen) == 1
        assert {0, 2} <= set(seen[0]) and seen[0][0] == 0 and seen[0][2] == 4


def test_run_tasks_keeps_the_order_given_with_any_number_of_workers():
    before = set(_children(os.getpid()))  # children of earlier tests (a session fixture's server) are not ours
    tasks = [(f"part {k}", lambda k=k: (k, os.getpid(), _seeded(k))) for k in range(5)]
    serial = run_tasks(tasks, jobs=1)
    parallel = run_tasks(tasks, jobs=2)
    assert [r[0] for r in parallel] == list(range(5))
    assert all(np.array_equal(a[2], b[2]) for a, b in zip(serial, parallel, strict=True))
    assert {r[1] for r in serial} == {os.getpid()}  # one job: here
    assert os.getpid() not in {r[1] for r in parallel}  # several: in workers
    with pytest.raises(ValueError, match="part 2 failed"):
        run_tasks([("a", lambda: 1), ("b", _fails), ("c", lambda: 3)], jobs=2)
    assert not set(_children(os.getpid())) - before  # every worker ended


def _children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux /proc)."""
    found = []
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{task}/children") as handle:
                found += [int(c) for c in handle.read().split()]
        except OSError:
            continue
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().split(") ")[1][0] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("how", ["sigterm", "ctrl-c"])
def test_an_interrupt_while_the_workers_run_ends_them_and_leaves_nothing(tmp_path, how):
    proc = start_cli(["reproduce", "--out", "rep", "--jobs", "2"], cwd=tmp_path, env={"PYTHONDONTWRITEBYTECODE": "1"})
    try:
        assert wait_for(lambda: len(_children(proc.pid)) >= 2 or proc.poll() is not None, 120, 0.02)
        workers = _children(proc.pid)
        assert len(workers) >= 2 and proc.poll() is None, (workers, proc.poll())
        time.sleep(0.5)  # into the parts: figures being written
        if how == "sigterm":
            code, _, err = interrupt(proc, signal.SIGTERM)
            signum = signal.SIGTERM
        else:  # the terminal sends SIGINT to the whole foreground group: the parent and its workers
            for pid in [proc.pid, *workers]:
                os.kill(pid, signal.SIGINT)
            code, _, err = interrupt(proc, 0)
            signum = signal.SIGINT
    finally:
        if proc.poll() is None:
            proc.kill()
    assert code == 128 + signum, (code, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert wait_for(lambda: not any(_alive(w) for w in workers), 10), workers
    assert os.listdir(tmp_path) == [], os.listdir(tmp_path)
    assert_no_temporaries(tmp_path)
