"""Run chunks of samples: in this process, or on Dask (``dask.distributed``), one API.

:func:`run_chunks` hands each chunk's rows to ``on_chunk`` as soon as it is done (the caller
writes it at once), in the order they finish. The executors:

* :class:`InProcess`: the chunks one after the other in this process (no Dask): what a
  serial loop gives, bit for bit; the reproduction uses it for its satellite-mass sweep;
* :class:`DaskCluster`: a :class:`distributed.LocalCluster` of worker processes on this
  machine (one thread each; by default as many as the cores, never more unless asked), or an
  existing cluster at a scheduler's address. A worker that dies takes its running chunk with
  it; the scheduler gives that chunk to another worker (up to Dask's
  ``distributed.scheduler.allowed-failures``). A scheduler that goes away ends the run with
  :class:`SweepRuntimeError`: every chunk finished before is kept by the caller.

Chunks (:func:`chunk_samples`) are sized so that a task is many samples when samples are fast:
:data:`CHUNKS_PER_WORKER` chunks per worker, at most :data:`MAX_DEFAULT_CHUNK` samples each.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from typing import Any

from ..exceptions import SpacearmRuntimeError

#: Chunks per worker by default (enough to balance uneven samples and to lose little with a worker).
CHUNKS_PER_WORKER = 8
#: Most samples of a default chunk.
MAX_DEFAULT_CHUNK = 64
#: Distributions whose versions must match on the client, the scheduler and every worker (besides Dask's own list).
CHECKED_PACKAGES = ("spacearm-pin", "pin", "example-robot-data", "scipy", "pyarrow")
#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT_S = 20.0
#: The environment variables that set the BLAS and OpenMP threads of a local worker.
BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
#: Most local worker processes per core (``--workers``): more only slows the sweep down and can exhaust the memory.
MAX_WORKERS_PER_CORE = 4

Task = Callable[[Any, list], list]


class SweepRuntimeError(SpacearmRuntimeError):
    """The engine failed on a valid sweep (a scheduler gone, a chunk lost): the finished chunks are kept.

    Attributes:
        reason: what failed.
    """

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(reason)


def cpu_count() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def max_local_workers() -> int:
    """The most worker processes a local cluster may have: :data:`MAX_WORKERS_PER_CORE` per core."""
    return MAX_WORKERS_PER_CORE * cpu_count()


def dask_setup(worker: Any) -> None:
    """Dask's preload hook, run in every local worker process as it starts: it ignores SIGINT.

    A Ctrl-C at the terminal goes to the whole process group; this process stops the cluster and
    says what is kept, and the workers, which would each print a ``KeyboardInterrupt`` traceback,
    are stopped by it.
    """
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def local_worker_config(workers: int) -> dict[str, Any]:
    """Dask settings of a local cluster of ``workers`` processes: BLAS threads to share the cores, no profiler.

    Dask starts each worker with one BLAS/OpenMP thread (``distributed.nanny.pre-spawn-environ``);
    a single worker on a 2-core machine would then run the samples slower than this process does
    with its two (measured: 0.79x, ``python tools/bench.py --only sweep-scaling``). Each worker gets
    ``cores // workers`` threads instead (one when there are as many workers as cores or more), and
    Dask's statistical profiler, which samples every worker thread's stack every 10 ms, is off.
    A variable set in this process's environment wins (Dask's rule): ``OMP_NUM_THREADS=1 spacearm
    sweep ...`` keeps one thread a worker.
    """
    threads = max(1, cpu_count() // max(1, workers))
    return {
        "distributed.worker.profile.enabled": False,
        **{f"distributed.nanny.pre-spawn-environ.{name}": threads for name in BLAS_THREAD_VARIABLES},
    }


def _probe(address: str) -> None:
    """Open and close a TCP connection to ``tcp://HOST:PORT`` (or ``tls://``): a refused one fails at once.

    Dask's client retries a refused connection until its timeout (:data:`CONNECT_TIMEOUT_S`);
    nobody listening at the address is known on the first try.

    Raises:
        OSError: the connection is refused, or the host is unknown or unreachable within the timeout.
    """
    import socket

    host, _, port = address.split("://", 1)[1].rpartition(":")
    with socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S):
        pass


def chunk_samples(items: Sequence[Any], workers: int, chunk: int | None = None) -> list[list[Any]]:
    """Split ``items`` into consecutive chunks (``chunk`` items each; default from ``workers``)."""
    if chunk is None:
        chunk = max(1, min(MAX_DEFAULT_CHUNK, -(-len(items) // (CHUNKS_PER_WORKER * max(1, workers)))))
    return [list(items[i : i + chunk]) for i in range(0, len(items), chunk)]


class InProcess:
    """Run the chunks in this process, in order."""

    workers = 1
    description = "in process"

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc: Any) -> None:
        return None

    def run(self, task: Task, job: Any, chunks: list[list], on_chunk: Callable[[list], None]) -> None:
        """``on_chunk(task(job, chunk))`` for every chunk, as each finishes."""
        for chunk in chunks:
            on_chunk(task(job, chunk))


class DaskCluster:
    """Run the chunks on Dask: a local cluster of processes, or the cluster of ``scheduler``.

    Args:
        scheduler: ``tcp://HOST:PORT`` of a running ``dask scheduler`` (``None``: a local cluster).
        workers: worker processes of the local cluster (default :func:`cpu_count`).
        host: the local cluster's address (127.0.0.1: nothing listens beyond this machine).
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None, host: str = "127.0.0.1"):
        self.scheduler, self.host = scheduler, host
        self.workers = workers or cpu_count()
        self.client: Any = None
        self.cluster: Any = None
        self.scratch: str | None = None
        self._saved_environ: dict[str, str | None] = {}
        self.description = scheduler or f"{self.workers} local Dask worker process(es)"

    def __enter__(self) -> DaskCluster:
        import dask
        from distributed import Client, LocalCluster

        try:
            if self.scheduler is None:
                self._saved_environ = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}
                # Dask's scratch space (lock files it leaves behind) in a folder of ours, removed at the end
                self.scratch = tempfile.mkdtemp(prefix="spacearm-dask-")
                try:
                    settings = {**local_worker_config(self.workers), "temporary-directory": self.scratch}
                    with dask.config.set(settings):
                        self.cluster = LocalCluster(
                            n_workers=self.workers, threads_per_worker=1, processes=True, host=self.host,
                            dashboard_address=None, silence_logs=logging.ERROR, preload=[__name__],
                        )  # fmt: skip
                finally:  # Dask's nanny sets them in this process too before it spawns a worker
                    self._restore_environ()
                self.client = Client(self.cluster)
            else:
                if self.scheduler.startswith("tls://") and not dask.config.get("distributed.comm.tls.ca-file", None):
                    raise TypeError("no TLS configuration")  # said below, before any connection is tried
                _probe(self.scheduler)
                self.client = Client(self.scheduler, timeout=CONNECT_TIMEOUT_S)
                # the workers' Python, Dask's packages and ours must be the client's
                self.client.get_versions(check=True, packages=list(CHECKED_PACKAGES))
                self.workers = max(
                    1, sum(w.get("nthreads", 1) for w in self.client.scheduler_info()["workers"].values())
                )
        except (OSError, TimeoutError) as exc:
            self.__exit__()
            raise SweepRuntimeError(f"cannot reach the Dask scheduler {self.scheduler or self.host}: {exc}") from None
        except TypeError as exc:  # tls:// without Dask's TLS configuration (distributed.comm.tls)
            self.__exit__()
            raise SweepRuntimeError(
                f"cannot reach the Dask scheduler {self.scheduler or self.host}: {exc} (tls:// needs the client's "
                "certificates in Dask's configuration, distributed.comm.tls.ca-file and .client.cert/.key)"
            ) from None
        except ValueError as exc:  # get_versions(check=True): mismatched packages
            self.__exit__()
            raise SweepRuntimeError(f"the Dask cluster's versions do not match this machine's: {exc}") from None
        except RuntimeError as exc:  # a local worker process that does not start
            self.__exit__()
            raise SweepRuntimeError(f"cannot start a local Dask cluster of {self.workers} worker(s): {exc}") from None
        except BaseException:  # an interrupt while the cluster starts: nothing of it (nor its scratch folder) stays
            self.__exit__()
            raise
        return self

    def _restore_environ(self) -> None:
        """Put back this process's BLAS thread variables as they were before the local cluster started."""
        for name, value in self._saved_environ.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value

    def __exit__(self, *exc: Any) -> None:
        import contextlib

        for thing in (self.client, self.cluster):
            if thing is not None:
                with contextlib.suppress(Exception):
                    thing.close()
        self.client = self.cluster = None
        self._restore_environ()  # a nanny that restarted a killed worker set them again
        if self.scratch is not None:
            shutil.rmtree(self.scratch, ignore_errors=True)
            self.scratch = None

    def run(self, task: Task, job: Any, chunks: list[list], on_chunk: Callable[[list], None]) -> None:
        """``on_chunk(task(job, chunk))`` for every chunk, as each finishes."""
        from distributed import as_completed

        client = self.client
        futures = [client.submit(task, job, chunk, pure=False) for chunk in chunks]
        try:
            for future in as_completed(futures):
                try:
                    rows = future.result()
                except Exception as exc:  # a chunk lost (KilledWorker), or the scheduler gone (CancelledError)
                    raise SweepRuntimeError(
                        f"a chunk of {len(chunks[futures.index(future)])} samples was lost on the Dask cluster "
                        f"({type(exc).__name__}: {exc})"
                    ) from None
                on_chunk(rows)
        finally:
            import contextlib

            with contextlib.suppress(Exception):
                client.cancel(futures)


def run_chunks(executor: Any, task: Task, job: Any, chunks: list[list], on_chunk: Callable[[list], None]) -> None:
    """Run ``task(job, chunk)`` for every chunk on ``executor``; ``on_chunk(rows)`` as each finishes."""
    executor.run(task, job, chunks, on_chunk)
