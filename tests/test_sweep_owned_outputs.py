"""``spacearm sweep`` never replaces or deletes a file of the user's at a name it derives from ``--out``.

The derived names are the CSV twin ``R.csv``, the default ``--out`` (the spec's name), the parts
folder ``R.parquet.parts`` and, with link parameters, the worst sample's URDF ``R.worst.urdf``.
A file there that the sweep did not write is refused in one line before any work (exit 2, nothing
changed); a worst-sample URDF the sweep wrote (its mark on the second line) is replaced by the next
run. The sweep runs in process (the engine's :class:`InProcess` executor).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from spacearm_pin.cli import main
from spacearm_pin.cli import sweep as cli_sweep
from spacearm_pin.model.urdf_file import default_urdf_path
from spacearm_pin.sweep.engine import InProcess
from spacearm_pin.sweep.worst import MARK

from .hostile import assert_no_temporaries, assert_unchanged, snapshot
from .refusals import refused

WAYPOINTS = "x,y,z\n2.0,0.5,1.0\n1.8,-0.4,1.2\n2.2,0.3,0.6\n"
#: Three quick fixed-base samples with a link parameter: the sweep writes ``R.worst.urdf``.
LINKED = """
command = "torques"
[options]
waypoints = "wp.csv"
rate = 20
[parameters]
"link.link2.mass_scale" = {values = [1.0, 1.5, 1.25]}
"""


@pytest.fixture
def in_process(monkeypatch):
    """Run ``spacearm sweep`` on the in-process executor (no cluster start-up)."""
    monkeypatch.setattr(cli_sweep, "_executor", lambda args, todo: InProcess())


def _write(folder: Path, text: str = LINKED) -> Path:
    (folder / "wp.csv").write_text(WAYPOINTS)
    spec = folder / "spec.toml"
    spec.write_text(text)
    return spec


def _link2_mass(urdf: Path) -> float:
    """Link 2's mass [kg] in a URDF, read by Pinocchio (an independent reader of the written file)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    return float(model.inertias[model.getJointId("joint2")].mass)


@pytest.mark.parametrize(
    "content",
    [
        "nominal",  # the user's own copy of the arm's URDF, a valid URDF without the mark
        "",  # an empty file
        f"<?xml version='1.0'?>\n<robot name='mine'>\n{MARK} of r.parquet -->\n</robot>\n",  # the mark, not line 2
    ],
    ids=["users-urdf", "empty", "mark-elsewhere"],
)
def test_a_users_worst_urdf_is_refused_before_any_work_and_kept(tmp_path, capsys, in_process, content):
    spec = _write(tmp_path)
    mine = tmp_path / "r.worst.urdf"
    mine.write_text(Path(default_urdf_path()).read_text() if content == "nominal" else content)
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")],
            f"{mine} exists and is not a sweep's worst-sample URDF", "move it away, or give --out another")  # fmt: skip
    assert_unchanged(before, tmp_path)  # no table, no parts folder, the user's file as it was


def test_a_link_named_like_the_worst_urdf_keeps_the_users_file_it_points_to(tmp_path, capsys, in_process):
    spec = _write(tmp_path)
    (tmp_path / "mine.urdf").write_text(Path(default_urdf_path()).read_text())
    (tmp_path / "r.worst.urdf").symlink_to(tmp_path / "mine.urdf")
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")], "r.worst.urdf exists and is not")
    assert_unchanged(before, tmp_path)


def test_the_default_outs_worst_urdf_is_checked_too(tmp_path, capsys, in_process, monkeypatch):
    spec = _write(tmp_path)
    monkeypatch.chdir(tmp_path)
    Path("spec.worst.urdf").write_text("my notes\n")
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec)], "spec.worst.urdf exists and is not a sweep's worst-sample URDF")
    assert_unchanged(before, tmp_path)


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_a_worst_urdf_name_that_is_no_regular_file_is_refused_at_once(tmp_path, capsys, in_process, kind):
    spec = _write(tmp_path)
    path = tmp_path / "r.worst.urdf"
    os.mkfifo(path) if kind == "fifo" else path.mkdir()
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")], f"{path} is not a regular file")
    assert_unchanged(before, tmp_path)


@pytest.mark.parametrize(
    ("name", "make", "fragment"),
    [
        ("r.csv", lambda p: p.write_text("my,own\n1,2\n"), "r.csv exists and is not a sweep's results"),
        ("r.parquet.parts", lambda p: p.write_text("mine\n"), "exists and is not a sweep's part folder"),
        ("r.parquet.parts", lambda p: (p.mkdir(), (p / "notes.txt").write_text("mine\n")),
         "exists and is not a sweep's part folder"),
        ("r.worst.urdf", lambda p: p.write_text("<robot/>\n"), "r.worst.urdf exists and is not"),
    ],
    ids=["csv-twin", "parts-file", "parts-folder", "worst-urdf"],
)  # fmt: skip
def test_every_derived_name_holding_a_users_file_is_refused_and_kept(tmp_path, capsys, in_process, name, make,
                                                                     fragment):  # fmt: skip
    spec = _write(tmp_path)
    make(tmp_path / name)
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")], fragment, "move it away")
    assert_unchanged(before, tmp_path)


def test_the_sweeps_own_worst_urdf_is_marked_loadable_and_replaced_by_the_next_run(tmp_path, capsys, in_process):
    spec = _write(tmp_path)
    worst = tmp_path / "r.worst.urdf"
    nominal = _link2_mass(Path(default_urdf_path()))
    masses = []
    for scales in ("[1.0, 1.5, 1.25]", "[0.5, 0.75]"):
        spec.write_text(LINKED.replace("[1.0, 1.5, 1.25]", scales))
        capsys.readouterr()
        assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--json"]) == 0
        summary = json.loads(capsys.readouterr().out)
        lines = worst.read_text().splitlines()
        assert lines[0].startswith("<?xml") and lines[1].startswith(MARK) and "r.parquet" in lines[1]
        scale = summary["worst"]["parameters"]["link.link2.mass_scale"]
        assert "--urdf " + str(worst) in summary["worst"]["command"]
        masses.append(_link2_mass(worst))  # Pinocchio reads the marked file: link 2 has the worst sample's mass
        assert abs(masses[-1] - scale * nominal) <= 1e-12 * nominal, (masses, scale, nominal)
    assert masses[0] != masses[1]  # the second run replaced the first run's file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.parquet", "r.worst.urdf", "spec.toml", "wp.csv"]
    assert_no_temporaries(tmp_path)


def test_resume_checks_the_worst_urdf_again_and_an_interrupt_leaves_only_the_parts(tmp_path, capsys, in_process,
                                                                                   monkeypatch):  # fmt: skip
    from spacearm_pin.sweep import results

    spec = _write(tmp_path)
    write, calls = results.PartStore.write, []

    def dies(self, rows):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt  # Ctrl-C after the first finished sample
        return write(self, rows)

    with monkeypatch.context() as m:
        m.setattr(results.PartStore, "write", dies)
        capsys.readouterr()
        assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet")]) == 130
    assert "1 of 3 samples kept" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.parquet.parts", "spec.toml", "wp.csv"]
    mine = tmp_path / "r.worst.urdf"
    mine.write_text("mine\n")  # the user's file appears before the resume: refused, the parts kept
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume"], "r.worst.urdf exists")
    assert_unchanged(before, tmp_path)
    mine.unlink()  # moved away, as the message says
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume", "--json"]) == 0
    assert pq.read_table(tmp_path / "r.parquet").column("sample").to_pylist() == [0, 1, 2]
    assert mine.read_text().splitlines()[1].startswith(MARK)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.parquet", "r.worst.urdf", "spec.toml", "wp.csv"]


def test_an_interrupt_during_the_first_sample_leaves_nothing(tmp_path, capsys, in_process, monkeypatch):
    from spacearm_pin.sweep import commands

    spec = _write(tmp_path)
    before = snapshot(tmp_path)

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(commands, "sample_row", interrupted)
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet")]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no sample had finished: nothing kept" in err, err
    assert_unchanged(before, tmp_path)
