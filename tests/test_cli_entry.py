"""The command line's entry: ``--version``, one ``spacearm: error:`` prefix, ``info --list-robots``."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from spacearm_pin.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_version_is_the_package_metadata():
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    done = subprocess.run([sys.executable, "-m", "spacearm_pin", "--version"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stderr == ""
    assert done.stdout == f"spacearm {version}\n"


@pytest.mark.parametrize(
    ("argv", "first_line"),
    [
        ([], "spacearm: error: the following arguments are required: command (see 'spacearm --help')"),
        (
            ["verify"],
            "spacearm: error: verify: the following arguments are required: --model (see 'spacearm verify --help')",
        ),
        (["info", "--bogus"], "spacearm: error: unrecognized arguments: --bogus (see 'spacearm --help')"),
    ],
)
def test_usage_errors_have_one_prefix(capsys, argv, first_line):
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.splitlines() == [first_line]


def _erd_urdfs() -> dict[str, Path]:
    """URDF files with links under example-robot-data's robots/ folder, found by a plain walk."""
    found = {}
    for path in (Path(sys.prefix) / "lib").rglob("example-robot-data/robots/**/*.urdf"):
        if "<link" in path.read_text(errors="replace"):
            found.setdefault(path.stem, path)
    assert found, "example-robot-data is a test dependency: its robots/ folder should be installed"
    return found


def test_list_robots_text_and_json(capsys):
    code, out, err = _run(capsys, "info", "--list-robots")
    names = out.splitlines()
    assert code == 0 and err == "" and len(names) > 50 and names == sorted(names)
    code, out, _ = _run(capsys, "info", "--list-robots", "--json")
    assert code == 0 and json.loads(out) == names
    stems = _erd_urdfs()
    # every URDF of the distribution is listed: by its stem, its stem without _robot, or PACKAGE/STEM
    for stem in stems:
        assert stem in names or stem.removesuffix("_robot") in names or any(n.endswith("/" + stem) for n in names)
    for name in names:
        assert name.rpartition("/")[2] in stems or name + "_robot" in stems
    assert "ur5" in names and "panda" in names
    code, out, _ = _run(capsys, "info", "--robot", names[0], "--json")
    assert code == 0 and json.loads(out)["dof"] >= 1


def test_unknown_robot_points_to_the_list(capsys):
    code, out, err = _run(capsys, "info", "--robot", "ur55")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "did you mean ur5" in err and "list them with spacearm info --list-robots" in err
    code, out, err = _run(capsys, "info", "--list-robots", "--robot", "ur5")
    assert code == 2 and out == "" and "--list-robots with --robot" in err
