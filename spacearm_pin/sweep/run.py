"""A whole sweep: the missing samples in chunks on an executor, each chunk written as it finishes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .. import progress
from .engine import chunk_samples, run_chunks
from .results import PartStore


def map_samples(
    function: Callable[[Any], Any], items: list[Any], executor: Any = None, chunk: int | None = None
) -> list[Any]:
    """``[function(item) for item in items]`` through the engine, in the items' order.

    With the default :class:`~spacearm_pin.sweep.engine.InProcess` executor the results are those
    of that serial loop, bit for bit (the reproduction's satellite-mass sweep runs so).
    """
    from .engine import InProcess

    results: dict[int, Any] = {}

    def task(_: Any, part: list[tuple[int, Any]]) -> list[tuple[int, Any]]:
        return [(i, function(item)) for i, item in part]

    def keep(rows: list[tuple[int, Any]]) -> None:
        results.update(rows)

    chunks = chunk_samples(list(enumerate(items)), getattr(executor, "workers", 1), chunk)
    run_chunks(executor or InProcess(), task, None, chunks, keep)
    return [results[i] for i in range(len(items))]


def run_sweep(job: Any, samples: list[dict[str, float]], store: PartStore, done: set[int], executor: Any,
              chunk: int | None = None) -> int:  # fmt: skip
    """Compute the samples not in ``done``, writing a part per finished chunk.

    Args:
        job: the :class:`~spacearm_pin.sweep.commands.SweepJob`.
        samples: every sample's parameters, in order.
        store: the part folder (opened).
        done: samples already in it.
        executor: :class:`~spacearm_pin.sweep.engine.InProcess` or
            :class:`~spacearm_pin.sweep.engine.DaskCluster` (entered).
        chunk: samples per task (default: from the worker count).

    Returns:
        The number of samples computed.
    """
    from .commands import run_chunk

    todo = [(i, s) for i, s in enumerate(samples) if i not in done]
    chunks = chunk_samples(todo, executor.workers, chunk)
    with progress.bar(total=len(todo), desc="sweep", unit="sample") as advance:

        def keep(rows: list[dict[str, Any]]) -> None:
            store.write(rows)
            advance(len(rows))

        run_chunks(executor, run_chunk, job, chunks, keep)
    return len(todo)
