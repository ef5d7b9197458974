"""Independent parts of the reproduction on several cores, their results in a fixed order.

:func:`run_tasks` runs named, independent functions in a pool of forked processes (at most
one per core, :func:`default_jobs`) and returns their results in the order given, so the
report is the one a serial run writes, bit for bit (each part is seeded and depends on no
other). With one job, or one task, everything runs in this process.

The tasks are closures: a forked worker inherits them (nothing is pickled but the index of
the task and its result). Progress: the workers print nothing (:mod:`~spacearm_pin.progress`
is off in them); this process shows a stage line per part done and a bar over the parts.

An interrupt (Ctrl-C, SIGTERM, SIGHUP: a :class:`KeyboardInterrupt`) or an error in a part
terminates the pool and waits for its workers to end before it propagates, so the caller's
clean-up (removing the work folder) runs after the last worker has written its last file.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Sequence
from typing import Any

from .. import progress
from ..interrupts import forget_interrupts, raise_if_interrupted, signals_deferred

#: The tasks of the pool being run, inherited by its forked workers.
_TASKS: list[Callable[[], Any]] = []


def default_jobs() -> int:
    """The number of worker processes by default: the machine's cores (at least 1)."""
    return max(1, os.cpu_count() or 1)


def _worker_init() -> None:
    """In each worker: no progress output (the parent reports the parts), and signals that end it quietly.

    The parent's handlers would raise an interrupt inside the worker, which multiprocessing reports
    with a traceback; everything a worker writes is inside the caller's work folder, which the
    caller removes as a whole, so a worker may end on the spot. An ignored signal stays ignored.
    An interrupt the parent had received when it forked the worker is not the worker's.
    """
    progress.configure(False)
    forget_interrupts()  # a worker forked after the parent's interrupt (the pool replacing one that ended) starts clean
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(signum) is not signal.SIG_IGN:
            signal.signal(signum, signal.SIG_DFL)


class _Raised:
    """An exception of a worker, sent back without its ``__init__`` (the toolkit's errors carry data as arguments).

    Pickling an exception calls its class with ``args`` on the way back, which fails for an
    :class:`~spacearm_pin.atomic.OutputError` (path, reason) and would leave the pool waiting; here
    its class, ``args`` and attributes travel, and :meth:`rebuild` puts them back together.
    """

    def __init__(self, exc: Exception):
        self.kind, self.args, self.state = type(exc), exc.args, dict(vars(exc))
        #: An OSError's errno, message and file live outside ``args`` and ``vars`` (a full disk's "No space left").
        self.os_error = (exc.errno, exc.strerror, exc.filename) if isinstance(exc, OSError) else None

    def rebuild(self) -> Exception:
        if self.os_error is not None and self.os_error[0] is not None:
            exc = self.kind(*self.os_error) if self.os_error[2] is not None else self.kind(*self.os_error[:2])
        else:
            exc = self.kind.__new__(self.kind)
            exc.args = self.args
        vars(exc).update(self.state)
        return exc


def _run_one(index: int) -> tuple[int, Any]:
    try:
        return index, _TASKS[index]()
    except Exception as exc:  # a failed part: the parent raises it
        return index, _Raised(exc)


def run_tasks(
    tasks: Sequence[tuple[str, Callable[[], Any]]],
    jobs: int | None = None,
    meanwhile: tuple[str, Callable[[], None]] | None = None,
    then: tuple[set[int], Callable[[dict[int, Any]], None]] | None = None,
) -> list[Any]:
    """Run independent tasks, in parallel where ``jobs`` allows, and return their results in order.

    Args:
        tasks: ``(what, function)`` pairs; ``what`` names the part in the progress lines. Start the
            longest first: the workers take the tasks in this order.
        jobs: worker processes (default :func:`default_jobs`; never more than there are tasks);
            1 runs the tasks here, one after the other.
        meanwhile: ``(what, function)`` run in this process while the workers run (before the
            tasks with ``jobs`` 1): work of its own, otherwise this process would only wait.
        then: ``(indices, function)``: ``function(results)`` (index -> result) run in this process as
            soon as the tasks of ``indices`` have ended, while the others may still run (with ``jobs``
            1: after the last of them).

    Returns:
        ``[function() for each task]``, in the order of ``tasks``.

    Raises:
        Whatever a task raises (run here: the first in the order given; in the pool: the first to
        fail), after the pool has ended.
    """
    jobs = min(default_jobs() if jobs is None else max(1, int(jobs)), len(tasks))
    results: list[Any] = []
    with progress.bar(total=len(tasks), desc="claims", unit="part") as advance:
        if jobs <= 1:
            if meanwhile is not None:
                progress.stage(meanwhile[0])
                meanwhile[1]()
            for what, function in tasks:
                progress.stage(what)
                results.append(function())
                advance(1)
                if then is not None and len(results) - 1 == max(then[0]):
                    then[1](dict(enumerate(results)))
            return results
        import multiprocessing

        _TASKS[:] = [function for _, function in tasks]
        progress.stage(f"{len(tasks)} parts in {jobs} processes")
        pool = None
        try:
            # a signal in the middle of the forks would be swallowed by their at-fork hooks (logging's lock):
            # held back until every worker is started, then acted on (and the pool terminated) as usual
            with signals_deferred():
                pool = multiprocessing.get_context("fork").Pool(jobs, initializer=_worker_init)
            found: dict[int, Any] = {}
            results_in_order = pool.imap_unordered(_run_one, range(len(tasks)))  # the workers start on them
            if meanwhile is not None:
                progress.stage(f"{len(tasks)} parts in {jobs} processes; here: {meanwhile[0]}")
                meanwhile[1]()
                raise_if_interrupted()  # swallowed in it (trimesh's imports): the workers it killed never answer
            for index, result in results_in_order:  # as they end
                if isinstance(result, _Raised):
                    raise result.rebuild()
                found[index] = result
                progress.stage(f"done: {tasks[index][0]}")
                advance(1)
                if then is not None and index in then[0] and then[0] <= found.keys():
                    then[1](dict(found))
            results = [found[i] for i in range(len(tasks))]
            pool.close()
        except BaseException:
            if pool is not None:
                pool.terminate()  # the workers end (SIGTERM) before the caller removes what they wrote into
            raise
        finally:
            if pool is not None:
                pool.join()
            _TASKS.clear()
    return results
