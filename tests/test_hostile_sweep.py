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

from pathlib import Path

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
