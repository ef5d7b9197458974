"""``spacearm sweep`` on real Dask clusters, on 127.0.0.1 only: a worker killed, the scheduler gone.

The rows on the cluster are compared with the same spec run in process (the engine's
:class:`InProcess`): the same samples, the same numbers, whatever the worker count or a worker
killed on the way.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from spacearm_pin.cli import main
from spacearm_pin.cli import sweep as cli_sweep
from spacearm_pin.sweep.engine import DaskCluster, InProcess

WAYPOINTS = "x,y,z\n2.0,0.5,1.0\n1.8,-0.4,1.2\n2.2,0.3,0.6\n"
SPEC = """
command = "torques"
draws = 12
chunk = 1
[options]
waypoints = "wp.csv"
rate = 400
[parameters]
"payload" = {uniform = [0, 20], seed = 21}
"link.link3.inertia_scale" = {lognormal = [1, 0.1], seed = 22}
"""
#: Seconds a cluster test may take at most.
DEADLINE_S = 120


def _spec(folder: Path) -> Path:
    (folder / "wp.csv").write_text(WAYPOINTS)
    (folder / "spec.toml").write_text(SPEC)
    return folder / "spec.toml"


def _key(rows: list[dict]) -> list[dict]:
    return [{k: "nan" if isinstance(v, float) and math.isnan(v) else v for k, v in r.items()} for r in rows]


def _in_process(folder: Path, spec: Path, monkeypatch) -> list[dict]:
    with monkeypatch.context() as m:
        m.setattr(cli_sweep, "_executor", lambda args, todo: InProcess())
        assert main(["sweep", str(spec), "--out", str(folder / "serial.parquet"), "--json"]) == 0
    return pq.read_table(folder / "serial.parquet").to_pylist()


def _kill_when_parts_appear(parts: Path, pids: list[int], count: int, killed: list[int]) -> threading.Thread:
    """A thread that SIGKILLs ``pids[0]`` once ``count`` parts are written (the sweep then mid-way)."""

    def watch() -> None:
        end = time.monotonic() + DEADLINE_S
        while time.monotonic() < end:
            if parts.exists() and len(list(parts.glob("chunk-*.parquet"))) >= count:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])
                return
            time.sleep(0.02)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def test_a_worker_killed_mid_sweep_the_sweep_completes(tmp_path, capsys, monkeypatch):
    from distributed import LocalCluster

    from spacearm_pin.sweep.engine import BLAS_THREAD_VARIABLES

    for name in BLAS_THREAD_VARIABLES:  # Dask's own LocalCluster sets them in this process: put back after
        monkeypatch.setenv(name, "")  # (records the value to put back, also when there is none)
        monkeypatch.delenv(name)
    spec = _spec(tmp_path)
    serial = _in_process(tmp_path, spec, monkeypatch)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        # the workers' processes from their nannies: no second Client in this process beside the sweep's
        # (two clients on two event loops of one process can fail to gather a rescheduled result)
        pids = [nanny.process.pid for nanny in cluster.workers.values()]
        assert len(pids) == 2
        killed: list[int] = []
        out = tmp_path / "dask.parquet"
        thread = _kill_when_parts_appear(out.with_name("dask.parquet.parts"), pids, 2, killed)
        start = time.monotonic()
        code = main(["sweep", str(spec), "--out", str(out), "--scheduler", cluster.scheduler_address, "--json"])
        thread.join(5)
        assert code == 0, capsys.readouterr().err
        assert time.monotonic() - start < DEADLINE_S
        assert killed == pids[:1]
        with pytest.raises(ProcessLookupError):
            os.kill(killed[0], 0)  # that worker is gone (its nanny starts another)
    rows = pq.read_table(out).to_pylist()
    assert [r["sample"] for r in rows] == list(range(12))
    assert _key(rows) == _key(serial)  # bit for bit the in-process rows, two workers and one of them killed


@pytest.mark.slow
def test_the_scheduler_gone_then_resumed_on_another_cluster(tmp_path, capsys, monkeypatch):
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1; the scheduler killed mid-sweep."""
    spec = _spec(tmp_path)
    serial = _in_process(tmp_path, spec, monkeypatch)
    info = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    scheduler = subprocess.Popen(
        [*dask, "--host", "127.0.0.1", "--port", "0", "--scheduler-file", str(info), "--no-dashboard"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    worker = None
    try:
        end = time.monotonic() + 30
        while not info.exists() and time.monotonic() < end:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(info), "--nworkers", "2",
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        from distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            assert client.get_versions(check=True)  # the README's check: the workers' versions are the client's
        out = tmp_path / "r.parquet"
        killed: list[int] = []
        thread = _kill_when_parts_appear(out.with_name("r.parquet.parts"), [scheduler.pid], 3, killed)
        code = main(["sweep", str(spec), "--out", str(out), "--scheduler", address])
        thread.join(5)
        err = capsys.readouterr().err
        assert killed == [scheduler.pid]
        assert code == 3, err
        assert "samples kept in" in err and "--resume" in err
        kept = len(list(out.with_name("r.parquet.parts").glob("chunk-*.parquet")))
        assert 3 <= kept < 12
    finally:
        for process in (worker, scheduler):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait(10)
    with monkeypatch.context() as m:  # resumed on a local cluster of one worker
        m.setattr(cli_sweep, "_executor", lambda args, todo: DaskCluster(workers=1))
        assert main(["sweep", str(spec), "--out", str(out), "--resume", "--json"]) == 0
    assert _key(pq.read_table(out).to_pylist()) == _key(serial)


def test_a_scheduler_nobody_runs_is_one_error_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    import socket

    from spacearm_pin.sweep import engine

    with socket.socket() as probe:  # a free port on 127.0.0.1, closed again: nobody listens there
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    spec = _spec(tmp_path)
    out = tmp_path / "r.parquet"
    begun = time.monotonic()
    assert main(["sweep", str(spec), "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{port}"]) == 3
    assert time.monotonic() - begun < engine.CONNECT_TIMEOUT_S / 2  # refused at once, not after Dask's retries
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot reach the Dask scheduler" in err and "nothing kept" in err, err
    assert main(["sweep", str(spec), "--out", str(out), "--scheduler", "127.0.0.1:8786"]) == 2
    assert "expected a Dask scheduler's address, tcp://HOST:PORT" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml", "wp.csv"]


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGKILL])
def test_ctrl_c_or_a_kill_stops_a_local_cluster_sweep_and_resume_finishes_it(tmp_path, monkeypatch, signum):
    """The command in its own process on a local cluster of 2 workers; a signal once 2 chunks are written."""
    spec = _spec(tmp_path)
    serial = _in_process(tmp_path, spec, monkeypatch)
    out = tmp_path / "r.parquet"
    process = subprocess.Popen(
        [sys.executable, "-m", "spacearm_pin", "sweep", str(spec), "--out", str(out), "--workers", "2"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        end = time.monotonic() + DEADLINE_S
        parts = out.with_name("r.parquet.parts")
        while time.monotonic() < end and not (parts.exists() and len(list(parts.glob("chunk-*.parquet"))) >= 2):
            time.sleep(0.05)
        process.send_signal(signum)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(10)
    if signum == signal.SIGINT:
        assert process.returncode == 130, err
        last = err.strip().splitlines()[-1]
        assert last.startswith("spacearm: interrupted by SIGINT; ") and "--resume" in last, err
    else:
        assert process.returncode == -signal.SIGKILL
    assert not out.exists() and len(list(out.with_name("r.parquet.parts").glob("chunk-*.parquet"))) >= 2
    with monkeypatch.context() as m:
        m.setattr(cli_sweep, "_executor", lambda args, todo: InProcess())
        assert main(["sweep", str(spec), "--out", str(out), "--resume", "--json"]) == 0
    assert _key(pq.read_table(out).to_pylist()) == _key(serial)


def test_a_local_worker_shares_the_cores_blas_threads_runs_no_profiler_and_leaves_no_scratch(tmp_path, monkeypatch):
    """Dask starts workers with one BLAS thread; one worker on this machine gets all the cores' threads."""
    import tempfile

    from spacearm_pin.sweep.engine import cpu_count

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with DaskCluster(workers=1) as cluster:
        assert [p.name for p in tmp_path.iterdir()] == [Path(cluster.scratch).name]
        seen = cluster.client.run(
            lambda: (os.environ.get("OMP_NUM_THREADS"), os.environ.get("OPENBLAS_NUM_THREADS"),
                     __import__("dask").config.get("distributed.worker.profile.enabled"))
        )  # fmt: skip
    assert list(seen.values()) == [(str(cpu_count()), str(cpu_count()), False)]
    with DaskCluster(workers=cpu_count()) as cluster:
        seen = cluster.client.run(lambda: os.environ.get("OMP_NUM_THREADS"))
    assert sorted(seen.values()) == ["1"] * cpu_count()
    assert list(tmp_path.iterdir()) == []  # Dask's dask-scratch-space went with the cluster's folder
