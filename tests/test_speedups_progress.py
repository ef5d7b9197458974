"""Progress on stderr (``spacearm_pin/progress.py``): shown on a terminal, nothing otherwise or with ``--json``.

The commands run with their stderr on a pseudo-terminal (``pty``): ``torques`` shows a bar over
its rows, ``verify`` its stage and a bar over the states, ``simulate`` its stage, and the
reproduction's parts (``reproduce/parallel.py``) a stage per part and a bar over them. The
same commands with stderr on a pipe, or with ``--json``, print nothing but what they printed
before (stderr empty).
"""

from __future__ import annotations

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

from spacearm_pin import progress
from spacearm_pin.reproduce.parallel import run_tasks

from .hostile import run_cli

WAYPOINTS = "t,x,y,z\n0,2.5,0.0,0.3\n20,2.0,0.8,0.6\n40,2.2,-0.5,1.0\n60,2.2,0.3,0.2\n"
TIMEOUT = 120


def _terminal() -> tuple[int, int]:
    """A pseudo-terminal (master, slave) of 40 x 100 characters (a fresh one has none: tqdm would draw nothing)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 100, 0, 0))
    return master, slave


def _on_terminal(args: list[str], cwd: Path) -> tuple[int, str]:
    """Run ``spacearm ARGS`` with stderr on a pseudo-terminal (stdout discarded); its exit status and stderr."""
    master, slave = _terminal()
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "100"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "spacearm_pin", *args], cwd=cwd, env=env,
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=slave,
    )  # fmt: skip
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # EIO: the terminal's other end closed (the process ended)
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return proc.wait(timeout=TIMEOUT), b"".join(chunks).decode("utf-8", "replace")


@pytest.fixture
def work(tmp_path):
    (tmp_path / "w.csv").write_text(WAYPOINTS)
    return tmp_path


def test_torques_shows_a_bar_over_its_rows_on_a_terminal_only(work):
    argv = ["torques", "w.csv", "--rate", "1000", "--out", "p.csv"]
    code, err = _on_terminal(argv, work)
    assert code == 0, err
    assert "torques:" in err and "60001" in err and "row/s" in err, err  # tqdm: rows done of 60 001, the rate
    piped = run_cli(argv, cwd=work)
    assert piped.returncode == 0 and piped.stderr == "", piped.stderr
    code, err = _on_terminal([*argv, "--json"], work)
    assert code == 0 and err == "", err


def test_verify_shows_its_stage_and_a_bar_over_the_states(work):
    argv = ["verify", "--model", "closed-form", "--samples", "20000", "--no-structure"]
    code, err = _on_terminal(argv, work)
    assert code == 0, err
    assert "spacearm verify: comparing the model with Pinocchio on 20000 random states" in err, err
    assert "verify:" in err and "state/s" in err, err
    piped = run_cli(argv, cwd=work)
    assert piped.returncode == 0 and piped.stderr == "", piped.stderr
    code, err = _on_terminal([*argv, "--json"], work)
    assert code == 0 and err == "", err


def test_simulate_shows_its_stage(work):
    argv = ["simulate", "--torque", "1,0.5,0.2", "--duration", "2"]
    code, err = _on_terminal(argv, work)
    assert code == 0 and "spacearm simulate: integrating 2 s of motion (3 joints)" in err, err
    assert run_cli(argv, cwd=work).stderr == ""
    code, err = _on_terminal([*argv, "--base", "floating"], work)
    assert code == 0 and "spacearm simulate: integrating 2 s of motion with the satellite free" in err, err
    code, err = _on_terminal([*argv, "--json"], work)
    assert code == 0 and err == "", err


def _part(k: int) -> int:
    return k * k


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_reproductions_parts_show_a_stage_each_and_a_bar(jobs, monkeypatch):
    master, slave = _terminal()
    terminal = os.fdopen(slave, "w", buffering=1)
    monkeypatch.setattr(sys, "stderr", terminal)
    try:
        assert progress.configure(True, "spacearm reproduce")
        tasks = [(f"part {k}", lambda k=k: _part(k)) for k in range(3)]
        assert run_tasks(tasks, jobs=jobs) == [0, 1, 4]
    finally:
        progress.configure(False)
        terminal.close()
    out = b""
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:
            break
        if not data:
            break
        out += data
    os.close(master)
    text = out.decode("utf-8", "replace")
    if jobs == 1:
        assert all(f"spacearm reproduce: part {k}" in text for k in range(3)), text
    else:
        assert "spacearm reproduce: 3 parts in 2 processes" in text, text
        assert all(f"spacearm reproduce: done: part {k}" in text for k in range(3)), text
    assert "claims:" in text and ("part/s" in text or "3/3" in text), text  # tqdm's bar over the parts


def test_without_a_terminal_the_parts_print_nothing(capfd):
    progress.configure(True, "spacearm reproduce")  # stderr is captured: not a terminal, so off
    try:
        assert not progress.enabled()
        assert run_tasks([(f"part {k}", lambda k=k: _part(k)) for k in range(3)], jobs=2) == [0, 1, 4]
    finally:
        progress.configure(False)
    assert capfd.readouterr().err == ""
