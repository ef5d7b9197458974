"""Interrupts: SIGINT, SIGTERM and SIGHUP in the middle of writing leave nothing; SIGKILL's leftovers go next time.

Each case starts ``spacearm`` as a subprocess, waits until its temporary output exists (so the
signal arrives while it is writing), signals it, then checks the exit status (128 + signal),
the single stderr line and the folder.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spacearm_pin.atomic import TEMP_PATTERN

from .hostile import (
    assert_no_temporaries,
    assert_unchanged,
    fake_reproduction,
    interrupt,
    run_cli,
    snapshot,
    start_cli,
    temporaries,
    wait_for,
)

#: A long motion: at 60 kHz its profile is ~1.35 million rows, written for a few seconds (the writer got fast).
WAYPOINTS = "x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.5,1.0\n2.2,0.3,0.2\n"
BIG = ["--rate", "60000"]
#: Seconds after reproduce's work folder appears before it is signalled: inside the verification, away from
#: the milliseconds in which Pinocchio reads the URDF with stdout/stderr captured (a model-loading case).
REPRODUCE_DELAY = 0.3


@pytest.fixture
def work(tmp_path):
    (tmp_path / "w.csv").write_text(WAYPOINTS)
    (tmp_path / "mine.txt").write_text("the user's\n")
    return tmp_path


def _signal_while_writing(
    proc: subprocess.Popen, folder: Path, signum: int, delay: float = 0.0
) -> tuple[int, str, str]:
    """Wait for a temporary of ``proc`` in ``folder`` (and ``delay`` seconds more), then send ``signum``."""
    mark = f".spacearm-{proc.pid}-"

    seen = wait_for(lambda: any(mark in name for name in os.listdir(folder)) or proc.poll() is not None, 60, 0.005)
    time.sleep(delay)
    if proc.poll() is not None or not seen:
        _, err = proc.communicate()
        raise AssertionError(f"the command ended before its output was being written: {proc.returncode} {err!r}")
    return interrupt(proc, signum)


def _assert_interrupted(code: int, err: str, signum: int) -> None:
    assert code == 128 + signum, (code, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"spacearm: interrupted by {signal.Signals(signum).name}"), err


@pytest.mark.parametrize(
    ("signum", "args"),
    [
        (signal.SIGTERM, ["--out", "p.csv"]),
        (signal.SIGHUP, ["--out", "p.csv"]),
        (signal.SIGINT, ["--out", "p.csv"]),
        (signal.SIGTERM, ["--plot", "p.png"]),
        (signal.SIGTERM, ["--out", "p.csv", "--plot", "p.png"]),
    ],
)
def test_signal_while_writing_a_profile_leaves_nothing(work, signum, args):
    before = snapshot(work)
    proc = start_cli(["torques", "w.csv", *BIG, *args], cwd=work)
    code, _, err = _signal_while_writing(proc, work, signum)
    _assert_interrupted(code, err, signum)
    assert_unchanged(before, work)


def test_sigterm_during_reproduce_leaves_nothing_and_keeps_the_old_one(work):
    fake_reproduction(work / "rep")
    before = snapshot(work)
    proc = start_cli(["reproduce", "--out", "rep"], cwd=work)
    # into the verification (0.3 s after its work folder appears); see REPRODUCE_DELAY
    code, _, err = _signal_while_writing(proc, work, signal.SIGTERM, REPRODUCE_DELAY)
    _assert_interrupted(code, err, signal.SIGTERM)
    assert_unchanged(before, work)  # the earlier reproduction is intact, no work folder left


def test_sigkill_leftovers_are_ours_and_removed_by_the_next_run(work):
    proc = start_cli(["torques", "w.csv", *BIG, "--out", "p.csv"], cwd=work)
    mark = f".spacearm-{proc.pid}-"
    assert wait_for(lambda: any(mark in n for n in os.listdir(work)), 60, 0.005)
    proc.kill()
    proc.wait(timeout=30)
    left = temporaries(work)
    assert len(left) == 1 and left[0].startswith(".p.csv" + mark), left  # recognisable: name and PID
    match = TEMP_PATTERN.match(left[0])
    assert match and int(match["pid"]) == proc.pid
    # not ours to remove: a live process's temporary, and a user's file that only looks similar
    (work / f".q.csv.spacearm-{os.getpid()}-0123abcd.tmp").write_text("a live run's\n")
    (work / ".notes.spacearm-backup.tmp").write_text("the user's\n")
    keep = {k: v for k, v in snapshot(work).items() if k not in left}
    again = run_cli(["torques", "w.csv", "--out", "p.csv"], cwd=work)
    assert again.returncode == 0, again.stderr
    after = snapshot(work)
    assert left[0] not in after
    assert {k: after[k] for k in keep} == keep
    assert set(after) == set(keep) | {"p.csv"}


def test_sigkill_during_reproduce_leftover_removed_by_the_next_reproduce(work):
    proc = start_cli(["reproduce", "--out", "rep"], cwd=work)
    mark = f".spacearm-{proc.pid}-"
    assert wait_for(lambda: any(mark in n for n in os.listdir(work)), 60, 0.005)
    time.sleep(0.5)  # let it write a figure or two into its work folder
    proc.kill()
    proc.wait(timeout=30)
    stale = temporaries(work)
    assert stale and all(mark in s for s in stale), stale
    proc = start_cli(["reproduce", "--out", "rep"], cwd=work)
    mark2 = f".spacearm-{proc.pid}-"
    code, _, err = _signal_while_writing(proc, work, signal.SIGTERM, REPRODUCE_DELAY)  # the stale one is gone
    _assert_interrupted(code, err, signal.SIGTERM)
    assert not [n for n in os.listdir(work) if ".spacearm-" in n], os.listdir(work)
    assert mark2 != mark
    assert_no_temporaries(work)


def test_interrupt_message_is_one_line_for_every_command(work):
    """An interrupt in the middle of a long computation (here about 10 s of verify) is one line too."""
    proc = start_cli(["verify", "--model", "lagrange-euler", "--samples", "1000000"], cwd=work)
    time.sleep(1.5)
    code, _, err = interrupt(proc, signal.SIGHUP)
    _assert_interrupted(code, err, signal.SIGHUP)
    assert re.fullmatch(r"spacearm: interrupted by SIGHUP; [^\n]*\n", err)


def test_reader_going_away_is_quiet(work):
    """``spacearm ... | head``: the closed pipe ends the command quietly (no 'Exception ignored' lines)."""
    proc = start_cli(
        ["plan", "--method", "linear", "--start", "0,0,0", "--goal", "1,1,1", "--geometry-only", "--json"], cwd=work
    )
    proc.stdout.close()
    assert proc.wait(timeout=60) == 0
    assert proc.stderr.read() == ""
    assert_no_temporaries(work)


def test_signals_deferred_holds_a_signal_until_the_block_ends():
    """In-process: a SIGTERM inside ``signals_deferred`` lets the block finish, then interrupts."""
    from spacearm_pin.interrupts import Terminated, signals_deferred, termination_signals

    finished = []
    with termination_signals(), pytest.raises(Terminated) as caught:
        with signals_deferred():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)  # a signal that were not held back would interrupt here
            finished.append(True)
        time.sleep(1.0)  # delivered on leaving the block, so this never completes
        finished.append(False)
    assert finished == [True] and caught.value.signum == signal.SIGTERM


def test_a_process_forked_while_signals_are_held_ends_on_a_signal():
    """Found by a hung suite: a pool worker forked in ``signals_deferred`` held the pool's SIGTERM for ever.

    The parent (``run_tasks``) forks its workers inside the block; one whose task list ended before
    it set its own handlers got ``terminate()``'s SIGTERM in the inherited ``hold`` handler, noted
    it, and waited on the task queue while the parent waited for it to exit.
    """
    from spacearm_pin.interrupts import signals_deferred

    with signals_deferred():
        pid = os.fork()
        if pid == 0:  # the child: the signal arrives before it has any handler of its own
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)
            finally:  # never back into pytest, whatever the handler did
                os._exit(0)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.01)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        pytest.fail("the forked child kept running after SIGTERM")
    assert os.waitstatus_to_exitcode(status) == 128 + signal.SIGTERM


SWALLOWING = """
import os, signal, sys, time
from spacearm_pin import cli
from spacearm_pin.atomic import write_text_atomic

def swallowing(args):  # what trimesh does around its optional imports, and pybind11 with a TypeError
    write_text_atomic("out.txt", "an output\\n")
    try:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
    except BaseException as exc:
        if sys.argv[1] == "retype":
            raise TypeError("incompatible function arguments") from None
    return 0

cli.cmd_plan = swallowing
sys.exit(cli.main(["plan", "--method", "linear", "--start", "0,0,0", "--goal", "1,1,1", "--geometry-only"]))
"""


@pytest.mark.parametrize("how", ["swallow", "retype"])
def test_an_interrupt_a_library_swallows_still_interrupts(work, how):
    """The signal is noted when it arrives: swallowed or turned into another error, it still ends the command."""
    before = snapshot(work)
    proc = subprocess.run(
        [sys.executable, "-c", SWALLOWING, how], cwd=work, capture_output=True, text=True, timeout=60
    )  # fmt: skip
    _assert_interrupted(proc.returncode, proc.stderr, signal.SIGTERM)
    assert_unchanged(before, work)  # the output written before the signal is discarded


SWALLOWED_WHILE_LOADING = """
import os, signal, sys, time
import pinocchio

def swallow(prints=False):  # what trimesh and rtree (importing yourdfpy) and pybind11 (Pinocchio's URDF reader) do
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)
    except BaseException as err:
        if prints:  # rtree's finder, loading its library
            print(f"rtree.finder unexpected error: {err!s}", file=sys.stderr)

class SwallowOnImport:
    def find_spec(self, name, path=None, target=None):
        if name == "yourdfpy":
            sys.meta_path.remove(self)
            swallow(prints=True)
        return None

if sys.argv[1] == "import":
    sys.modules.pop("yourdfpy", None)
    sys.meta_path.insert(0, SwallowOnImport())
else:
    build = pinocchio.buildModelFromUrdf
    def swallowing_build(*args, **kwargs):
        swallow()
        return build(*args, **kwargs)
    pinocchio.buildModelFromUrdf = swallowing_build

from spacearm_pin import cli
sys.exit(cli.main(sys.argv[2:]))
"""


@pytest.mark.parametrize(
    ("where", "argv"),
    [
        ("import", ["info"]),
        ("urdf", ["info"]),
        ("urdf", ["verify", "--model", "closed-form", "--samples", "10"]),
    ],
    ids=["info-import-yourdfpy", "info-pinocchio-urdf", "verify-pinocchio-urdf"],
)
def test_an_interrupt_swallowed_while_loading_stops_the_command_there(work, where, argv):
    """Ctrl-C while yourdfpy is imported or Pinocchio reads the URDF: exit 130, one line, no report on stdout.

    Found by the suite under load: a SIGTERM while rtree (under trimesh, under yourdfpy) loaded its library
    was printed by rtree as a second line; the import now holds the signal until it ends.
    """
    proc = subprocess.run(
        [sys.executable, "-c", SWALLOWED_WHILE_LOADING, where, *argv], cwd=work, capture_output=True, text=True,
        timeout=60,
    )  # fmt: skip
    _assert_interrupted(proc.returncode, proc.stderr, signal.SIGINT)
    assert proc.stdout == ""


def test_a_child_forked_inside_the_block_ends_quietly_on_a_signal(tmp_path):
    """A pool's worker gets the parent's handlers with fork: before it sets its own, a signal ends it (no traceback)."""
    from spacearm_pin.interrupts import termination_signals

    err = tmp_path / "child.err"
    with termination_signals():
        pid = os.fork()
        if pid == 0:  # the child: stderr to a file, then wait for the signal with the parent's handler
            fd = os.open(err, os.O_WRONLY | os.O_CREAT)
            os.dup2(fd, 2)
            try:
                time.sleep(30)
            finally:
                sys.stderr.write("the handler raised instead of ending the process\n")
                os._exit(1)
        time.sleep(0.2)
        os.kill(pid, signal.SIGTERM)
        _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 128 + signal.SIGTERM, status
    assert err.read_text() == ""
