"""Findings of the second hostile-input pass over ``spacearm sweep``: one error line, nothing run or left.

Each case was found by feeding hostile specs and tampered parts folders to the command: an
option ``help = true`` printed torques' help and exited 0 (a sweep that did nothing), an option
named ``""`` became a bare ``--`` (an error not naming the key), a ``sweep.json`` that is a FIFO
hung ``--resume`` forever, and a part with a sample number beyond the sweep's, or with another
sample's parameters (a part of another spec copied in, a file edited), was joined into the
results: the first looped on "4 of 3 samples came back; run again with --resume", the second
wrote a table whose parameters and outputs belong to different samples.
"""

from __future__ import annotations

import os

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from spacearm_pin.cli import main
from spacearm_pin.cli import sweep as cli_sweep
from spacearm_pin.sweep.engine import InProcess

from .hostile import assert_one_line_error, assert_unchanged, run_cli, snapshot
from .test_hostile_sweep import SMALL, _interrupted_parts, _one_line, _write


@pytest.fixture
def in_process(monkeypatch):
    """Run ``spacearm sweep`` on the in-process executor (no cluster start-up)."""
    monkeypatch.setattr(cli_sweep, "_executor", lambda args, todo: InProcess())


@pytest.mark.parametrize(
    ("option", "fragment"),
    [("help = true", "options.help"), ("he = true", "options.he"), ('"" = 1', "options.''"),
     ('"--rate" = 1', "options.'--rate'")],
)  # fmt: skip
def test_an_option_that_is_help_or_no_name_is_one_line_naming_it(tmp_path, capsys, option, fragment):
    """help = true printed torques' help on stdout and exited 0; "" = 1 said "unrecognized arguments: 1"."""
    spec = _write(tmp_path, SMALL.replace("rate = 20\n", f"rate = 20\n{option}\n"))
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "", captured.out
    err = captured.err
    assert err.count("\n") == 1 and err.startswith("spacearm: error: ") and fragment in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml", "wp.csv"]


def test_a_description_that_is_a_fifo_is_one_line_not_a_hang(tmp_path):
    """--resume read sweep.json with read_text: a FIFO there blocked the command forever."""
    spec = _write(tmp_path)
    parts = tmp_path / "r.parquet.parts"
    parts.mkdir()
    os.mkfifo(parts / "sweep.json")
    before = snapshot(tmp_path)
    proc = run_cli(["sweep", spec, "--out", tmp_path / "r.parquet", "--resume"], timeout=60)
    assert_one_line_error(proc, 2, ["r.parquet.parts", "is not a sweep's part folder"])
    assert_unchanged(before, tmp_path)


def _tamper(part, column: str, value) -> None:
    table = pq.read_table(part)
    kind = table.schema.field(column).type
    table = table.set_column(table.column_names.index(column), column, pa.array([value], kind))
    pq.write_table(table, part)


@pytest.mark.parametrize(
    ("column", "value", "fragment"),
    [("sample", 7, "sample 7, expected 0 to 2"), ("sample", -1, "sample -1, expected 0 to 2"),
     ("payload", 99.0, "sample 0 has payload = 99.0, this sweep's is 1.0")],
)  # fmt: skip
def test_a_part_of_other_samples_is_one_line_naming_it_and_is_kept(
    tmp_path, capsys, monkeypatch, in_process, column, value, fragment
):
    """A part with a sample number beyond the sweep's, or another sample's parameters, was joined."""
    spec = _write(tmp_path)
    parts = _interrupted_parts(tmp_path, spec, monkeypatch, capsys)
    part = parts / "chunk-000000000-000000000.parquet"
    _tamper(part, column, value)
    before = snapshot(tmp_path)
    _one_line(capsys, 2, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume"],
              part.name, "is not a part of this sweep", fragment)  # fmt: skip
    assert_unchanged(before, tmp_path)


def test_a_part_of_another_specs_sweep_is_refused(tmp_path, capsys, monkeypatch, in_process):
    """A part copied from the parts folder of a sweep of other payloads (same columns) was joined silently."""
    other = tmp_path / "other"
    other.mkdir()
    other_parts = _interrupted_parts(other, _write(other, SMALL.replace("[1, 2, 3]", "[5, 6, 7]")), monkeypatch, capsys)
    spec = _write(tmp_path)
    parts = _interrupted_parts(tmp_path, spec, monkeypatch, capsys)
    foreign = parts / "chunk-000000001-000000001.parquet"
    foreign.write_bytes((other_parts / "chunk-000000000-000000000.parquet").read_bytes())
    _tamper(foreign, "sample", 1)
    _one_line(capsys, 2, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume"],
              foreign.name, "sample 1 has payload = 5.0, this sweep's is 2.0")  # fmt: skip
    foreign.unlink()  # moved away, as the message says: the sample is computed again
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--resume", "--json"]) == 0
    assert pq.read_table(tmp_path / "r.parquet").column("payload").to_pylist() == [1.0, 2.0, 3.0]


def test_a_csv_twin_or_default_table_that_is_not_a_sweeps_is_kept(tmp_path, capsys, monkeypatch, in_process):
    """--out r.parquet replaced the user's own r.csv (never named), and no --out replaced the user's spec.parquet."""
    spec = _write(tmp_path)
    mine = tmp_path / "r.csv"
    mine.write_text("my,own,data\n")
    before = snapshot(tmp_path)
    _one_line(capsys, 2, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")],
              f"{mine} exists and is not a sweep's results", "move it away")  # fmt: skip
    assert_unchanged(before, tmp_path)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.parquet").write_text("mine\n")
    before = snapshot(tmp_path)
    _one_line(capsys, 2, ["sweep", str(spec)], "spec.parquet exists and is not a sweep's results")
    assert_unchanged(before, tmp_path)
    (tmp_path / "spec.parquet").unlink()
    for _ in range(2):  # a sweep's own table and twin are replaced by the next run
        assert main(["sweep", str(spec), "--json"]) == 0
    assert pq.read_table(tmp_path / "spec.parquet").num_rows == 3
    mine.unlink()
    (tmp_path / "r.parquet").write_text("named on the command line: replaced\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--json"]) == 0
    assert pq.read_table(tmp_path / "r.parquet").num_rows == 3
