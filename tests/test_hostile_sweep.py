"""Hostile inputs of ``spacearm sweep`` and of the floating profiles' viewer: one error line, nothing left behind.

Each case is a finding of a hostile-input pass over the sweep (issue 20) and the floating
outputs (issue 17): a spec with numbers beyond the float range, an ``--out`` that is a FIFO or
empty, ``--workers`` far beyond the cores, a ``tls://`` scheduler without certificates, a parts
folder with a file of the user's, a corrupted part or a link for a folder, a full disk, a
Ctrl-C at the terminal (SIGINT to the whole process group, the local cluster's workers too),
and a profile with only some of the satellite's pose columns. Most run the command in this
process on the in-process executor (no cluster start-up); the Ctrl-C case runs a real local
cluster (slow).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from spacearm_pin.cli import main
from spacearm_pin.cli import sweep as cli_sweep
from spacearm_pin.sweep.engine import InProcess

from .hostile import assert_unchanged, run_cli, snapshot

WAYPOINTS = "x,y,z\n2.0,0.5,1.0\n1.8,-0.4,1.2\n2.2,0.3,0.6\n"
#: Three quick fixed-base samples.
SMALL = (
    'command = "torques"\n[options]\nwaypoints = "wp.csv"\nrate = 20\n[parameters]\n"payload" = {values = [1, 2, 3]}\n'
)


@pytest.fixture
def in_process(monkeypatch):
    """Run ``spacearm sweep`` on the in-process executor (no cluster start-up)."""
    monkeypatch.setattr(cli_sweep, "_executor", lambda args, todo: InProcess())


def _write(folder: Path, text: str = SMALL, name: str = "spec.toml") -> Path:
    (folder / "wp.csv").write_text(WAYPOINTS)
    path = folder / name
    path.write_text(text)
    return path


def _one_line(capsys, code: int, argv: list[str], *fragments: str) -> str:
    capsys.readouterr()
    assert main(argv) == code
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spacearm: error: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


def _interrupted_parts(tmp_path: Path, spec: Path, monkeypatch, capsys) -> Path:
    """The parts folder of a sweep of ``spec`` interrupted (Ctrl-C) after its first chunk."""
    from spacearm_pin.sweep import results

    write, calls = results.PartStore.write, []

    def dies(self, rows):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return write(self, rows)

    with monkeypatch.context() as m:
        m.setattr(results.PartStore, "write", dies)
        assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--json"]) == 130
    capsys.readouterr()
    parts = tmp_path / "r.parquet.parts"
    assert sorted(p.name for p in parts.iterdir()) == ["chunk-000000000-000000000.parquet", "sweep.json"]
    return parts


# --- the spec: numbers beyond the float range -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        (f'"payload" = {{values = [1{"0" * 400}]}}', "(401 characters): expected a finite number"),
        (f'"payload" = {{uniform = [1, 1{"0" * 400}], seed = 1}}', "expected a finite number"),
        ('"satellite.mass" = {linspace = [1e308, -1e308, 3]}', "beyond the float range"),
        ('"satellite.mass" = {lognormal = [100, 1e300], seed = 1}', "is not finite"),
    ],
)
def test_numbers_beyond_the_float_range_are_one_line(tmp_path, capsys, body, fragment):
    """10**400 was an OverflowError traceback; an overflowing linspace printed numpy warnings and a
    lognormal of a huge spread ran every sample with an infinite mass."""
    head = 'command = "torques"\ndraws = 2\n' if "seed" in body else 'command = "torques"\n'
    spec = _write(tmp_path, f'{head}[options]\nwaypoints = "wp.csv"\nbase = "floating"\n[parameters]\n{body}\n')
    _one_line(capsys, 2, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")], fragment)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml", "wp.csv"]


# --- the options: --out, --workers, --scheduler, before any work ------------------------------------------------


def test_an_out_that_is_a_fifo_or_empty_is_refused_before_any_work(tmp_path, capsys, monkeypatch, in_process):
    """A FIFO --out ran every sample, then failed and left a parts folder; ``--out ''`` wrote spec.parquet."""
    spec = _write(tmp_path)
    os.mkfifo(tmp_path / "fifo.parquet")
    ran = []
    monkeypatch.setattr("spacearm_pin.sweep.run.run_sweep", lambda *a, **k: ran.append(1))
    before = snapshot(tmp_path)
    _one_line(capsys, 2, ["sweep", str(spec), "--out", str(tmp_path / "fifo.parquet")], "is not a regular file")
    _one_line(capsys, 2, ["sweep", str(spec), "--out", ""], "--out '': expected a .parquet file")
    assert not ran
    assert_unchanged(before, tmp_path)


def test_workers_far_beyond_the_cores_are_refused_by_a_named_limit(tmp_path, capsys, monkeypatch):
    """--workers 1000000 started a local cluster of a million processes."""
    from spacearm_pin.sweep.engine import max_local_workers

    spec = _write(tmp_path)
    monkeypatch.setattr(cli_sweep, "_executor", lambda *a: pytest.fail("a cluster was started"))
    _one_line(capsys, 2, ["sweep", str(spec), "--workers", str(10**6)], "--workers 1000000", "MAX_WORKERS_PER_CORE")
    assert max_local_workers() >= 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml", "wp.csv"]


def test_a_tls_scheduler_without_certificates_is_one_line_and_leaves_nothing(tmp_path, capsys):
    """tls:// without Dask's TLS configuration was a TypeError traceback that left a parts folder."""
    spec = _write(tmp_path)
    out = tmp_path / "r.parquet"
    _one_line(capsys, 3, ["sweep", str(spec), "--out", str(out), "--scheduler", "tls://127.0.0.1:9"],
              "tls:// needs the client's certificates", "nothing kept")  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml", "wp.csv"]


# --- the parts folder: only what the sweep wrote is removed; a part not ours is one line ------------------------


def test_a_file_of_the_users_in_the_parts_folder_is_kept(tmp_path, capsys, monkeypatch, in_process):
    """The end of a sweep removed the parts folder with shutil.rmtree: the user's file in it too."""
    spec = _write(tmp_path)
    parts = _interrupted_parts(tmp_path, spec, monkeypatch, capsys)
    (parts / "notes.txt").write_text("mine\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume", "--json"]) == 0
    assert sorted(p.name for p in parts.iterdir()) == ["notes.txt"]
    assert (parts / "notes.txt").read_text() == "mine\n"
    assert pq.read_table(tmp_path / "r.parquet").column("sample").to_pylist() == [0, 1, 2]


def test_a_linked_parts_folder_keeps_its_link_and_the_command_succeeds(tmp_path, capsys, monkeypatch, in_process):
    """A parts folder that is a symbolic link: rmtree refused it after the outputs were written (exit 2)."""
    spec = _write(tmp_path)
    parts = _interrupted_parts(tmp_path, spec, monkeypatch, capsys)
    elsewhere = tmp_path / "big-disk"
    elsewhere.mkdir()
    parts.rename(elsewhere / "parts")
    parts.symlink_to(elsewhere / "parts")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume", "--json"]) == 0
    assert parts.is_symlink() and list((elsewhere / "parts").iterdir()) == []
    assert pq.read_table(tmp_path / "r.parquet").num_rows == 3


@pytest.mark.parametrize("damage", ["garbage", "truncated", "foreign", "folder"])
def test_a_part_that_is_not_ours_is_one_line_naming_it_and_is_kept(tmp_path, capsys, monkeypatch, in_process, damage):
    """A corrupted, truncated or foreign part (or a folder of that name) was a pyarrow traceback."""
    spec = _write(tmp_path)
    parts = _interrupted_parts(tmp_path, spec, monkeypatch, capsys)
    part = parts / ("chunk-000000005-000000006.parquet" if damage == "foreign" else "chunk-000000000-000000000.parquet")
    if damage == "garbage":
        part.write_text("not parquet\n")
    elif damage == "truncated":
        part.write_bytes(part.read_bytes()[:100])
    elif damage == "foreign":
        pq.write_table(pa.table({"a": [1, 2]}), part)
    else:
        part.unlink()
        part.mkdir()
        (part / "keep").write_text("x\n")
    before = snapshot(tmp_path)
    _one_line(capsys, 2, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume"],
              part.name, "is not a part of this sweep")  # fmt: skip
    assert_unchanged(before, tmp_path)


# --- a full disk ------------------------------------------------------------------------------------------------


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KiB tmpfs (root only), unmounted after the test."""
    folder = tmp_path / "disk"
    folder.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(folder)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.decode().strip() or 'not root'})")
    yield folder
    subprocess.run(["umount", str(folder)])


def _fill(folder: Path, leave_kib: int) -> None:
    st = os.statvfs(folder)
    free = st.f_bavail * st.f_frsize
    (folder / "fill").write_bytes(b"\0" * max(0, free - leave_kib * 1024))


def test_a_full_disk_at_the_start_leaves_no_empty_parts_folder(tmp_path, capsys, small_disk, in_process):
    """No room for sweep.json left an empty parts folder, which then blocked every run ("not a sweep's")."""
    spec = _write(tmp_path)
    _fill(small_disk, 0)
    out = small_disk / "r.parquet"
    for _ in range(2):  # the second run gets the same error, not "exists and is not a sweep's part folder"
        _one_line(capsys, 2, ["sweep", str(spec), "--out", str(out)], "sweep.json", "no space left")
        assert sorted(p.name for p in small_disk.iterdir()) == ["fill"]


def test_a_full_disk_at_the_end_says_the_samples_are_kept(tmp_path, capsys, small_disk, in_process):
    """Every sample done, then no room for the table: the error named only the file, not the parts kept."""
    spec = _write(tmp_path)
    out = small_disk / "r.parquet"
    _fill(small_disk, 32)  # room for the three parts (about 6 KiB each), not for the table and its CSV
    err = _one_line(capsys, 2, ["sweep", str(spec), "--out", str(out)], "no space left",
                    f"all 3 samples are kept in {out}.parts", "--resume")  # fmt: skip
    assert not out.exists() and not out.with_suffix(".csv").exists(), err
    (small_disk / "fill").unlink()
    assert main(["sweep", str(spec), "--out", str(out), "--resume", "--json"]) == 0
    assert pq.read_table(out).column("sample").to_pylist() == [0, 1, 2]
    assert sorted(p.name for p in small_disk.iterdir()) == ["r.csv", "r.parquet"]


# --- Ctrl-C at the terminal: SIGINT to the whole process group --------------------------------------------------


@pytest.mark.slow
def test_ctrl_c_to_the_process_group_is_one_line_then_resume_finishes(tmp_path):
    """The local cluster's workers got the terminal's SIGINT too and each printed a KeyboardInterrupt traceback."""
    spec = _write(tmp_path, "chunk = 1\n" + SMALL.replace("[1, 2, 3]", "[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]"))
    out = tmp_path / "r.parquet"
    env = dict(os.environ, MPLBACKEND="Agg")
    process = subprocess.Popen(
        [sys.executable, "-m", "spacearm_pin", "sweep", str(spec), "--out", str(out), "--workers", "2"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True, env=env,
    )  # fmt: skip
    try:
        parts = tmp_path / "r.parquet.parts"
        end = time.monotonic() + 120
        while time.monotonic() < end and not (parts.exists() and len(list(parts.glob("chunk-*.parquet"))) >= 2):
            time.sleep(0.05)
        os.killpg(process.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(10)
    assert process.returncode == 130, err
    assert err.count("\n") == 1 and err.startswith("spacearm: interrupted by SIGINT; ") and "--resume" in err, err
    done = run_cli(["sweep", spec, "--out", out, "--resume", "--json", "--workers", "1"], timeout=180)
    assert done.returncode == 0, done.stderr
    rows = pq.read_table(out).to_pylist()
    assert [r["sample"] for r in rows] == list(range(12)) and all(r["error"] is None for r in rows)
    assert all(math.isfinite(r["peak_torque_j1"]) for r in rows)


# --- view: a floating profile with some of the satellite's pose columns ----------------------------------------


@pytest.mark.parametrize("dropped", [("base_qx", "base_qy"), ("base_x",)])
@pytest.mark.parametrize("base", [[], ["--base", "floating"]])
def test_view_of_a_profile_with_some_base_columns_is_one_line_naming_them(tmp_path, dropped, base):
    """Without --base floating it was shown as a fixed-base motion; with it, the error said the file has none."""
    from spacearm_pin.viewer.motion_file import BASE_POSE_COLUMNS

    header = ["t", "q1", "q2", "q3", *BASE_POSE_COLUMNS]
    row = ["0", "0.1", "0.2", "0.3", "0", "0", "0", "0", "0", "0", "1"]
    keep = [k for k, name in enumerate(header) if name not in dropped]
    lines = [header, row, ["1", *row[1:]]]
    (tmp_path / "p.csv").write_text("".join(",".join(line[k] for k in keep) + "\n" for line in lines))
    before = snapshot(tmp_path)
    proc = run_cli(["view", "p.csv", *base, "--html", "v.html"], cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert f"not {', '.join(dropped)}" in proc.stderr and "expected all of base_x" in proc.stderr, proc.stderr
    assert_unchanged(before, tmp_path)


# --- relative paths in the spec: from the spec's folder ---------------------------------------------------------


@pytest.mark.parametrize("model", ["my_model.py:tau", "my_model.py"])
def test_a_verify_model_file_is_taken_from_the_specs_folder(tmp_path, monkeypatch, model):
    """``model = "my_model.py:tau"`` was looked for in the current folder ("file my_model.py not found")."""
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "my_model.py").write_text("import numpy as np\n\n\ndef tau(q, dq, ddq):\n    return np.zeros(3)\n")
    spec = folder / "v.toml"
    spec.write_text(f'command = "verify"\n[options]\nmodel = "{model}"\nsamples = 5\n')
    monkeypatch.chdir(tmp_path)
    _, options, job, samples, _ = cli_sweep.prepare("study/v.toml")
    assert job.options["model"] == str(folder / model) == options["model"] and len(samples) == 1


# --- --plot when every sample failed ----------------------------------------------------------------------------


def test_the_plot_of_a_sweep_whose_every_sample_failed(tmp_path, capsys, in_process):
    """Every sample an error row (a satellite mass out of range): the plot's log axis of no point was a
    matplotlib traceback after all the work, and a legend of nothing a warning."""
    body = '"satellite.mass" = {values = [1e300, 1e-300]}'
    spec = _write(tmp_path, f'command = "torques"\n[options]\nwaypoints = "wp.csv"\nbase = "floating"\nrate = 20\n'
                  f"[parameters]\n{body}\n")  # fmt: skip
    out, png = tmp_path / "r.parquet", tmp_path / "r.png"
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(out), "--plot", str(png), "--json"]) == 0
    assert capsys.readouterr().err == ""
    rows = pq.read_table(out).to_pylist()
    assert [r["error"] is not None for r in rows] == [True, True]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.parquet", "r.png", "spec.toml", "wp.csv"]
