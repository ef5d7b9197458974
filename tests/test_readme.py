"""Keeps the README from drifting away from the code."""

from __future__ import annotations

import re
from pathlib import Path

from spacearm_pin.cli import build_parser

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()


def test_quick_start_is_exactly_two_lines():
    block = README.split("## Quick start", 1)[1].split("```", 2)[1]
    lines = [line for line in block.strip().splitlines()]
    assert lines == [
        'python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[test]" && spacearm reproduce',
        "pytest",
    ]


def test_every_documented_subcommand_exists():
    documented = set(re.findall(r"^\| `spacearm (\w+)", README, flags=re.M))
    parser = build_parser()
    actions = [a for a in parser._actions if a.dest == "command"]
    available = set(actions[0].choices)
    assert documented and documented <= available
    assert available <= documented, f"undocumented subcommands: {available - documented}"


def _resolves(dotted: str) -> bool:
    """A module, or a name defined in one (``spacearm_pin.exceptions.SpacearmError``)."""
    import importlib

    module, _, attr = dotted, "", ""
    while module:
        try:
            obj = importlib.import_module(module)
        except ImportError:
            module, _, last = module.rpartition(".")
            attr = f"{last}.{attr}" if attr else last
            continue
        for part in filter(None, attr.split(".")):
            if not hasattr(obj, part):
                return False
            obj = getattr(obj, part)
        return True
    return False


def test_every_module_the_readme_names_exists():
    dotted = set(re.findall(r"`(spacearm_pin(?:\.\w+)+)`", README))
    paths = set(re.findall(r"`(spacearm_pin/[\w/]+\.py)`", README))
    assert dotted or paths
    missing = [name for name in dotted if not _resolves(name)]
    root = Path(__file__).resolve().parent.parent
    missing += [p for p in paths if not (root / p).is_file()]
    assert not missing, f"the README names modules or names that do not exist: {missing}"


def test_the_drift_check_sees_a_missing_name():
    assert _resolves("spacearm_pin.exceptions.SpacearmError")
    assert _resolves("spacearm_pin.motion.kinematics")
    assert not _resolves("spacearm_pin.exceptions.NoSuchError")
    assert not _resolves("spacearm_pin.kinematics")


def _other_robot_examples(heading: str = "### Other robots") -> tuple[dict[str, str], list[list[str]]]:
    """The waypoint files and commands of a README section ("Other robots" by default)."""
    import shlex

    section = README.split(heading, 1)[1].split("\n## ", 1)[0].split("\n### ", 1)[0]
    files = {}
    for block in re.findall(r"```csv\n(.*?)```", section, flags=re.S):
        name = re.match(r"# (\S+\.csv)", block).group(1)
        files[name] = block
    commands = re.findall(r"```console\n(.*?)```", section, flags=re.S)[0].strip().splitlines()
    return files, [shlex.split(line) for line in commands]


def test_every_other_robot_example_of_the_readme_runs(tmp_path):
    files, commands = _other_robot_examples()
    assert {"ur5_waypoints.csv", "xarm7_waypoints.csv"} <= set(files) and len(commands) >= 5
    _run_examples(tmp_path, files, commands)


def test_the_arm_example_of_the_readme_runs_inside_its_shell(tmp_path):
    import numpy as np

    files, commands = _other_robot_examples("### An example on the arm")
    assert set(files) == {"arm_waypoints.csv"} and len(commands) == 2
    points = np.loadtxt(files["arm_waypoints.csv"].splitlines()[2:], delimiter=",")
    reach = np.linalg.norm(points - [0.3, 0.0, 0.0], axis=1)  # from joint 2 (the URDF's joint2 origin)
    assert np.all((reach > 1.909) & (reach < 2.7)), reach
    _run_examples(tmp_path, files, commands)


def _run_examples(tmp_path, files: dict[str, str], commands: list[list[str]]) -> None:
    import subprocess
    import sys

    for name, text in files.items():
        (tmp_path / name).write_text(text)
    for argv in commands:
        assert argv[0] == "spacearm"
        proc = subprocess.run(
            [sys.executable, "-m", "spacearm_pin", *argv[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=300
        )
        assert proc.returncode == 0, f"{' '.join(argv)}: {proc.stderr}"
        for option in ("--out", "--html", "--plot"):
            if option in argv:
                assert (tmp_path / argv[argv.index(option) + 1]).stat().st_size > 0
