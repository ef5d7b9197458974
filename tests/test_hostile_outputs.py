"""Hostile output paths: nothing the user owns is lost or replaced, every failure is one line.

Each case runs ``spacearm`` as a subprocess (see ``hostile.py``) and checks the exit status,
the single stderr line, and the folders it touched, byte for byte and mode for mode.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from spacearm_pin.reproduce.folder import FILES_KEY, MARK_KEY, MARK_VALUE

from .hostile import (
    assert_no_temporaries,
    assert_one_line_error,
    assert_unchanged,
    fake_reproduction,
    run_cli,
    snapshot,
    start_cli,
)

WAYPOINTS = "x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.5,1.0\n"
HEADER = "t,q1,q2,q3,"
IS_ROOT = os.geteuid() == 0


@pytest.fixture
def work(tmp_path):
    """A folder with a waypoint list and some files of the user's."""
    (tmp_path / "w.csv").write_text(WAYPOINTS)
    (tmp_path / "mine.txt").write_text("the user's notes\n")
    (tmp_path / "old.csv").write_text("an older profile\n")
    os.chmod(tmp_path / "old.csv", 0o604)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "deep.txt").write_text("deeper\n")
    return tmp_path


def _device(path: str | Path) -> tuple[int, int, int]:
    st = os.lstat(path)
    return stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode), st.st_rdev


@pytest.fixture
def devices(tmp_path_factory):
    """Paths of a null and a full character device: as root private copies (``mknod``), so that a
    regression replaces a copy and not the machine's /dev/null; else /dev/null and /dev/full."""
    system = {"null": "/dev/null", "full": "/dev/full"}
    if not IS_ROOT:
        return system
    folder = tmp_path_factory.mktemp("dev")
    found = {}
    try:
        for name, minor in (("null", 3), ("full", 7)):
            path = folder / name
            os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, minor))
            with open(path, "rb"):  # fails on a file system mounted nodev
                pass
            found[name] = str(path)
    except OSError:
        return system
    return found


# --- reproduce --out: never anyone else's folder -------------------------------------------------


@pytest.mark.parametrize(
    ("out", "cwd", "fragment"),
    [
        (".", ".", "is the current folder"),
        ("..", "sub", "is the current folder or contains it"),
        ("sub", ".", "is not empty and is not a reproduction"),
        ("mine.txt", ".", "exists and is not a folder"),
        ("", ".", "expected a folder name"),
        ("/", ".", "is the root folder"),
        ("no/such/dir", ".", "does not exist"),
    ],
)
def test_reproduce_refuses_folders_it_did_not_write(work, out, cwd, fragment):
    before = snapshot(work)
    proc = run_cli(["reproduce", "--out", out], cwd=work / cwd)
    line = assert_one_line_error(proc, 2, fragment)
    assert "--out" in line or "does not exist" in line  # says how to fix it
    assert_unchanged(before, work)


def test_reproduce_refuses_a_reproduction_holding_a_user_file(work):
    fake_reproduction(work / "rep", {"my_notes.txt": "keep me\n"})
    before = snapshot(work)
    proc = run_cli(["reproduce", "--out", "rep"], cwd=work)
    assert_one_line_error(proc, 2, ["'my_notes.txt'", "spacearm did not write"])
    assert_unchanged(before, work)


def test_reproduce_refuses_a_folder_with_a_foreign_report_json(work):
    (work / "data").mkdir()
    (work / "data" / "report.json").write_text('{"claims": [], "paper": "someone else"}')
    before = snapshot(work)
    assert_one_line_error(run_cli(["reproduce", "--out", "data"], cwd=work), 2, "is not a reproduction")
    assert_unchanged(before, work)


@pytest.mark.slow  # two whole reproductions at once: 28 s on 2 cores
def test_two_reproductions_at_once_replace_a_marked_folder_through_a_link(work):
    """The swap is safe with two runs into one folder; a marked folder is replaced; modes follow the umask."""
    fake_reproduction(work / "rep")
    (work / "replink").symlink_to("rep")
    user = {k: v for k, v in snapshot(work).items() if not k.startswith("rep")}
    runs = [start_cli(["reproduce", "--out", "replink"], cwd=work, umask=0o027) for _ in range(2)]
    results = [(p.wait(timeout=180), *p.communicate()) for p in runs]
    for code, _, err in results:
        assert code == 0 and err == "", (code, err)
    assert (work / "replink").is_symlink() and os.readlink(work / "replink") == "rep"
    report = json.loads((work / "rep" / "report.json").read_text())
    assert report[MARK_KEY] == MARK_VALUE and "# old report" not in (work / "rep" / "report.md").read_text()
    assert sorted(os.listdir(work / "rep")) == sorted(report[FILES_KEY])
    assert stat.S_IMODE(os.stat(work / "rep").st_mode) == 0o750
    assert all(stat.S_IMODE(os.stat(work / "rep" / n).st_mode) == 0o640 for n in report[FILES_KEY])
    assert_no_temporaries(work)
    assert {k: v for k, v in snapshot(work).items() if not k.startswith("rep")} == user


SWAPPER = """
import json, os, sys
from pathlib import Path
from spacearm_pin.reproduce.folder import FILES_KEY, MARK_KEY, MARK_VALUE
from spacearm_pin.reproduce.folder import make_work_folder, resolve_target, swap_into_place
for k in range(int(sys.argv[2])):
    work = make_work_folder(resolve_target(sys.argv[1]))
    (work / "report.md").write_text(f"run {os.getpid()} {k}")
    (work / "report.json").write_text(json.dumps({MARK_KEY: MARK_VALUE, FILES_KEY: ["report.md", "report.json"]}))
    swap_into_place(work, sys.argv[1])
"""


def test_concurrent_swaps_never_collide(work):
    """Four processes swapping 100 finished folders each into one target: no error, no leftover."""
    procs = [
        subprocess.Popen([sys.executable, "-c", SWAPPER, "rep", "100"], cwd=work, stderr=subprocess.PIPE, text=True)
        for _ in range(4)
    ]
    errors = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    assert all(code == 0 for code, _ in errors), errors
    assert sorted(os.listdir(work / "rep")) == ["report.json", "report.md"]
    assert (work / "rep" / "report.md").read_text().startswith("run ")
    assert_no_temporaries(work)


# --- single output files: devices, FIFOs, links, folders, full and read-only disks -----------------


@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_dev_full_is_an_error_and_stays_a_device(work, devices, option):
    full = devices["full"]
    before, device = snapshot(work), _device(full)
    proc = run_cli(["torques", "w.csv", option, full], cwd=work)
    assert_one_line_error(proc, 2, [repr(full), "no space left"])
    assert _device(full) == device
    assert_unchanged(before, work)


def test_dev_null_is_written_in_place_not_replaced(work, devices):
    null = devices["null"]
    device = _device(null)
    proc = run_cli(["torques", "w.csv", "--out", null, "--plot", null], cwd=work)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert _device(null) == device and os.path.getsize(null) == 0


def test_fifo_without_reader_is_refused_with_reader_written_in_place(work):
    fifo = work / "pipe"
    os.mkfifo(fifo)
    before = snapshot(work)
    assert_one_line_error(run_cli(["torques", "w.csv", "--out", "pipe"], cwd=work, timeout=30), 2, "nobody reads")
    assert_unchanged(before, work)
    received: list[bytes] = []
    proc = start_cli(["torques", "w.csv", "--out", "pipe"], cwd=work)
    reader = threading.Thread(target=lambda: received.append(Path(fifo).read_bytes()))
    reader.start()  # open() for reading blocks until the writer comes
    code = proc.wait(timeout=60)
    reader.join(30)
    assert code == 0, proc.stderr.read()
    assert received and received[0].decode().startswith(HEADER) and received[0].count(b"\n") > 100
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert_unchanged(before, work)


@pytest.mark.parametrize(
    ("target", "fragment"),
    [
        ("sub", "is a folder"),
        ("sublink", "is a folder"),
        ("sub/", "expected a file name"),
        ("nowhere/p.csv", "does not exist"),
        ("mine.txt/p.csv", "not a directory"),
        ("loop", "too many levels of symbolic links"),
        ("x" * 256 + ".csv", "file name too long"),
        ("bad\nname/p.csv", "'bad\\nname"),
    ],
)
def test_unwritable_output_paths_are_one_line(work, target, fragment):
    (work / "sublink").symlink_to("sub")
    (work / "loop").symlink_to("loop")
    before = snapshot(work)
    proc = run_cli(["torques", "w.csv", "--out", target, "--plot", "p.png"], cwd=work)
    assert_one_line_error(proc, 2, fragment)
    assert_unchanged(before, work)


def test_longest_name_works_though_the_temporary_name_is_longer(work):
    name = "y" * 251 + ".csv"  # 255 bytes: the limit; the temporary name is shortened to fit
    proc = run_cli(["torques", "w.csv", "--out", name], cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert (work / name).read_text().startswith(HEADER)
    assert_no_temporaries(work)


def test_link_to_a_file_is_written_through_and_kept_modes_follow_open(work):
    (work / "link.csv").symlink_to("old.csv")
    proc = run_cli(["torques", "w.csv", "--out", "link.csv", "--plot", "new.png"], cwd=work, umask=0o027)
    assert proc.returncode == 0, proc.stderr
    assert os.readlink(work / "link.csv") == "old.csv"
    assert (work / "old.csv").read_text().startswith(HEADER)
    assert stat.S_IMODE(os.stat(work / "old.csv").st_mode) == 0o604  # a replaced file keeps its mode
    assert stat.S_IMODE(os.stat(work / "new.png").st_mode) == 0o640  # a new one: 0666 & ~umask
    assert (work / "mine.txt").read_text() == "the user's notes\n"
    assert_no_temporaries(work)


def test_all_outputs_or_none(work, devices):
    """--out succeeds, --plot fails: the command fails and the CSV is not left either."""
    before = snapshot(work)
    proc = run_cli(["torques", "w.csv", "--out", "old.csv", "--plot", devices["full"]], cwd=work)
    assert_one_line_error(proc, 2, "no space left")
    assert_unchanged(before, work)


@pytest.mark.skipif(not IS_ROOT, reason="needs root: checks that root, who bypasses permission bits, writes there")
def test_read_only_folder_as_root_is_written(work):
    # as root a mode-0555 folder is writable (as for every program): the write succeeds, nothing is left
    os.chmod(work / "sub", 0o555)
    try:
        proc = run_cli(["torques", "w.csv", "--out", "sub/p.csv"], cwd=work)
    finally:
        os.chmod(work / "sub", 0o755)
    assert proc.returncode == 0 and (work / "sub" / "p.csv").exists()
    assert_no_temporaries(work)


#: What lets root ignore permission bits: dropped from the child's bounding set when the tests run as root.
BYPASS_CAPABILITIES = "-dac_override,-dac_read_search,-fowner"


@pytest.fixture
def user_work(work):
    """``(folder, run)``: the work folder and a runner of the CLI subject to permission bits.

    Root bypasses permission bits through three capabilities; as root the CLI runs in a child
    without them (``setpriv --bounding-set``; uid 0 stays, so the interpreter under /root stays
    readable, and the folder's mode bits decide as they do for an ordinary user). As an ordinary
    user, the test's own runner.
    """
    if not IS_ROOT:
        yield work, run_cli
        return
    import shutil

    from .hostile import _command, _env

    setpriv = shutil.which("setpriv")
    prefix = [setpriv or "setpriv", f"--bounding-set={BYPASS_CAPABILITIES}", "--"]
    probe = work / "probe"
    probe.mkdir(mode=0o555)
    try:
        tried = subprocess.run(
            [*prefix, sys.executable, "-c", f"open({str(probe / 'x')!r}, 'w')"], capture_output=True, text=True
        ) if setpriv else None  # fmt: skip
    finally:
        os.chmod(probe, 0o755)
        shutil.rmtree(probe)
    if tried is None or "PermissionError" not in tried.stderr:
        why = "no setpriv" if tried is None else f"the child could still write: {tried.stderr.strip()[-200:]!r}"
        pytest.skip(f"running as root and cannot drop the capabilities that bypass permission bits ({why})")

    def run(args, cwd):
        return subprocess.run(
            [*prefix, *_command(args)], cwd=cwd, env=_env(None), capture_output=True, text=True, timeout=120,
            stdin=subprocess.DEVNULL,
        )  # fmt: skip

    yield work, run


def test_read_only_folder_is_one_line(user_work):
    """A folder or a file you may not write is refused in one line (as root: without the bypassing capabilities)."""
    work, run = user_work
    os.chmod(work / "sub", 0o555)
    os.chmod(work / "mine.txt", 0o444)
    try:
        before = snapshot(work)
        assert_one_line_error(run(["torques", "w.csv", "--out", "sub/p.csv"], cwd=work), 2, "not writable")
        assert_one_line_error(run(["reproduce", "--out", "sub/rep"], cwd=work), 2, "not writable")
        assert_one_line_error(run(["torques", "w.csv", "--out", "mine.txt"], cwd=work), 2, "read-only")
        assert_unchanged(before, work)
    finally:
        os.chmod(work / "sub", 0o755)


def _mount_tmpfs(folder: Path, options: str) -> None:
    folder.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True)
    if done.returncode != 0:
        folder.rmdir()
        reason = done.stderr.decode().strip() or "not root"
        pytest.skip(f"cannot mount a tmpfs here ({reason}); the /dev/full cases cover ENOSPC")


@pytest.fixture
def small_disk(work):
    """A 64 KiB tmpfs (full after the first few rows) holding a file of the user's, and a read-only one."""
    full, ro = work / "full", work / "ro"
    _mount_tmpfs(full, "size=64k")
    (full / "keep.txt").write_text("x" * 1000)
    try:
        _mount_tmpfs(ro, "ro,size=64k")
    except BaseException:
        subprocess.run(["umount", str(full)])
        raise
    yield full, ro
    subprocess.run(["umount", str(full)])
    subprocess.run(["umount", str(ro)])


def test_full_and_read_only_file_systems(work, small_disk):
    before = snapshot(work)
    for args, fragment in [
        (["torques", "w.csv", "--out", "full/p.csv"], "no space left"),
        (["torques", "w.csv", "--plot", "full/p.png"], "no space left"),
        (["reproduce", "--out", "full/rep"], "no space left"),
        (["torques", "w.csv", "--out", "ro/p.csv"], "read-only file system"),
        (["reproduce", "--out", "ro/rep"], "read-only file system"),
    ]:
        assert_one_line_error(run_cli(args, cwd=work), 2, fragment)
    assert_unchanged(before, work)


@pytest.mark.parametrize(
    "args",
    [
        ["torques", "w.csv", "--out", "a\nb/\rp.csv"],
        ["reproduce", "--out", "new\nline/rep"],
        ["info", "--urdf", "no\nsuch\u2028file.urdf"],
        ["view", "--demo", "--html", "x\n/y.html"],
    ],
)
def test_a_newline_in_a_path_does_not_split_the_error(work, args):
    before = snapshot(work)
    line = assert_one_line_error(run_cli(args, cwd=work), 2)
    assert "\\n" in line
    assert_unchanged(before, work)


def test_an_output_never_replaces_an_input_or_another_output(tmp_path):
    """``--out`` naming the waypoint file (directly, through a link or a hard link), a report
    naming the user's model file, and two outputs on one file are refused before any work."""
    wp = tmp_path / "wp.csv"
    wp.write_text("q1,q2,q3\n0,0,0\n0.1,0.2,0.3\n")
    model = tmp_path / "mymodel.py"
    model.write_text("def tau(q, qd, qdd):\n    return qdd\n")
    (tmp_path / "link.csv").symlink_to(wp)
    os.link(wp, tmp_path / "hard.csv")
    before = snapshot(tmp_path)
    for out in ("wp.csv", "link.csv", "hard.csv"):
        proc = run_cli(["torques", "wp.csv", "--out", out], cwd=tmp_path)
        assert_one_line_error(proc, contains=("is the input file",))
    proc = run_cli(["torques", "wp.csv", "--out", "a.csv", "--plot", "./a.csv"], cwd=tmp_path)
    assert_one_line_error(proc, contains=("--out and --plot both name",))
    proc = run_cli(["verify", "--model", "mymodel.py:tau", "--report", "mymodel.py", "--samples", "5"], cwd=tmp_path)
    assert_one_line_error(proc, contains=("is the input file",))
    assert_unchanged(before, tmp_path)


def test_simulate_never_replaces_its_input_urdf(tmp_path):
    """``--out``/``--plot`` naming the ``--urdf`` file (by name, ``./name`` or a link) are refused."""
    arm = tmp_path / "arm.urdf"
    arm.write_text((Path(__file__).parent.parent / "urdf" / "spacearm.urdf").read_text())
    (tmp_path / "link.urdf").symlink_to(arm)
    before = snapshot(tmp_path)
    for option, out in (("--out", "arm.urdf"), ("--plot", "arm.urdf"), ("--out", "./arm.urdf"), ("--out", "link.urdf")):
        proc = run_cli(["simulate", "--torque", "1,0,0", "--urdf", "arm.urdf", option, out], cwd=tmp_path)
        assert_one_line_error(proc, contains=("is the input file",))
    assert_unchanged(before, tmp_path)


def _closed(fd: int):
    return lambda: os.close(fd)


@pytest.mark.parametrize(
    ("argv", "closed", "code"),
    [
        (["info"], 1, 0),
        (["info", "--robot", "ur55"], 1, 2),
        (["plan", "--method", "linear", "--start", "0,0,0", "--goal", "1,1,1", "--geometry-only"], 1, 0),
        (["verify", "--model", "closed-form", "--samples", "10"], 2, 0),
        (["info", "--robot", "ur55"], 2, 2),
    ],
    ids=["info-stdout", "bad-robot-stdout", "plan-stdout", "verify-stderr", "bad-robot-stderr"],
)
def test_a_closed_standard_stream_changes_nothing_but_the_output(tmp_path, argv, closed, code):
    """``spacearm info >&-`` and ``2>&-``: no traceback, the exit status of an open stream."""
    proc = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", *argv], cwd=tmp_path, capture_output=True, text=True, timeout=60,
        stdin=subprocess.DEVNULL, preexec_fn=_closed(closed),
    )  # fmt: skip
    assert proc.returncode == code, proc.stderr
    if closed == 1:
        assert proc.stdout == ""
        assert proc.stderr == "" if code == 0 else proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    else:
        assert proc.stderr == ""
        assert code != 0 or proc.stdout.startswith("PASS")


def test_out_to_stdout_redirected_to_a_file_keeps_both_the_profile_and_the_summary(tmp_path):
    """``--out /dev/stdout > file``: the profile goes through the inherited descriptor, so the
    summary printed after it does not overwrite its start (reopening the name would truncate)."""
    (tmp_path / "wp.csv").write_text("q1,q2,q3\n0,0,0\n0.1,0.2,0.3\n")
    out = tmp_path / "o.txt"
    with open(out, "w") as handle:
        proc = subprocess.run(
            [sys.executable, "-m", "spacearm_pin", "torques", "wp.csv", "--out", "/dev/stdout"],
            cwd=tmp_path, stdout=handle, stderr=subprocess.PIPE, text=True, check=False,
        )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    lines = out.read_text().splitlines()
    assert lines[0].startswith("t,q1,q2,q3,")
    width = lines[0].count(",")
    rows = [line for line in lines[1:] if line.count(",") == width]
    assert len(rows) >= 2 and lines[1 : 1 + len(rows)] == rows  # the profile whole, right after its header
    assert lines[-2].startswith("all limits met")  # and the summary after it,
    assert lines[-1].startswith("contacts: none")  # its contact line last


def test_stale_cleanup_removes_only_this_outputs_own_temporary_files(tmp_path):
    """Found by fuzzing: a folder named like a temporary, with the user's notes, was removed with them."""
    dead = 99999998  # no such process
    folder = tmp_path / f".mydata.spacearm-{dead}-aaaaaaaa.tmp"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep")
    own_folder = tmp_path / f".p.csv.spacearm-{dead}-bbbbbbbb.tmp"  # this output's name, but a folder
    own_folder.mkdir()
    (own_folder / "notes.txt").write_text("keep")
    other = tmp_path / f".unrelated.txt.spacearm-{dead}-cccccccc.tmp"
    other.write_text("user")
    link = tmp_path / f".p.csv.spacearm-{dead}-dddddddd.tmp"
    link.symlink_to(other)
    stale = tmp_path / f".p.csv.spacearm-{dead}-eeeeeeee.tmp"  # what a killed run writing p.csv leaves
    stale.write_text("half a profile")
    (tmp_path / "w.csv").write_text("x,y,z\n2.5,0,0.3\n2.0,0.8,0.6\n")
    proc = run_cli(["torques", "w.csv", "--out", "p.csv"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (folder / "notes.txt").read_text() == "keep" and (own_folder / "notes.txt").read_text() == "keep"
    assert other.read_text() == "user" and link.is_symlink()
    assert not stale.exists() and (tmp_path / "p.csv").is_file()
