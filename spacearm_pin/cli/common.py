"""What the subcommands share: the robot and satellite options, number parsing, output checks."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..exceptions import SpacearmError


class UsageError(SpacearmError):
    """A command-line usage error (bad option, bad value)."""


def resolve_urdf(args: argparse.Namespace) -> Path | None:
    """The URDF named by ``--urdf`` or ``--robot`` (``None``: neither given, the paper's arm).

    Raises:
        UsageError: an empty ``--urdf ""`` or ``--robot ""`` (never silently the paper's arm).
    """
    robot, urdf = getattr(args, "robot", None), getattr(args, "urdf", None)
    if robot is not None:
        if not robot.strip():
            raise UsageError(f"--robot {robot!r}: expected a robot name, e.g. ur5 (leave it out for the paper's arm)")
        from ..model.robots import find_robot_urdf

        return find_robot_urdf(robot)
    if urdf is not None and not urdf.strip():
        raise UsageError(f"--urdf {urdf!r}: expected a path to a .urdf file (leave it out for the paper's arm)")
    return None if urdf is None else Path(urdf)


def add_urdf_options(parser: argparse.ArgumentParser) -> None:
    """``--urdf PATH`` or ``--robot NAME`` (one of the two; neither: the paper's arm)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--urdf", metavar="PATH", help="URDF file (default: the paper's arm)")
    group.add_argument("--robot", metavar="NAME", help="a robot of example-robot-data, e.g. ur5, panda")


def parse_vector(text: str, *, length: int | None = None, name: str = "value") -> list[float]:
    """Parse ``X,Y,Z``-style numbers from the command line.

    Only plain decimals are numbers (``1``, ``-0.5``, ``2e-3``): not Python's ``1_0`` (10),
    non-ASCII digits, hexadecimal; ``nan``, ``inf`` and overflowing ones (``1e999``) are refused
    as not finite.

    Raises:
        UsageError: a non-number, a non-finite number or the wrong count.
    """
    decimal = re.compile(r"\s*[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\s*")
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"{name} {text!r}: expected comma-separated numbers") from None
    if not all(decimal.fullmatch(x) for x in text.split(",")) and all(math.isfinite(x) for x in values):
        raise UsageError(f"{name} {text!r}: expected comma-separated decimal numbers")
    if not all(math.isfinite(x) for x in values):
        raise UsageError(f"{name} {text!r}: expected finite numbers")
    if length is not None and len(values) != length:
        raise UsageError(f"{name} {text!r}: expected {length} comma-separated numbers, got {len(values)}")
    return values


def positive_type(kind: type) -> Callable[[str], Any]:
    """An argparse type: a positive whole number (``int``) or finite number (``float``)."""
    noun = "whole number" if kind is int else "number"

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {noun}") from None
        if not (value > 0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"{value} must be {'a finite number ' if kind is float else ''}> 0")
        return value

    return parse


positive_int, positive_float = positive_type(int), positive_type(float)


def nonnegative_float(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"{value} must be a finite number >= 0")
    return value


def job_count(text: str) -> int:
    """An argparse type: a thread count from 1 to :func:`~spacearm_pin.constants.max_jobs`."""
    from ..constants import max_jobs

    value = positive_int(text)
    if value > max_jobs():
        raise argparse.ArgumentTypeError(f"{value} threads: expected at most {max_jobs()} (4 per core)")
    return value


def gravity_option(args: argparse.Namespace) -> tuple[float, float, float] | None:
    """``--gravity GX,GY,GZ`` [m/s^2] in the base frame, checked (``None``: not given, zero)."""
    if getattr(args, "gravity", None) is None:
        return None
    from ..verify.limits import check_gravity

    gravity = parse_vector(args.gravity, length=3, name="--gravity")
    check_gravity(gravity, "--gravity")
    return (gravity[0], gravity[1], gravity[2])


def motion_robot(args: argparse.Namespace, *, with_visuals: bool = False):
    """The robot of ``--urdf``/``--robot`` (default the arm) with ``--gravity``, one-DOF joints only.

    Raises:
        UsageError: a robot without moving joints, or with joints of several DOF.
    """
    from ..model.batch import check_one_dof_joints
    from ..model.robot import load_robot

    robot = load_robot(resolve_urdf(args), gravity=gravity_option(args), with_visuals=with_visuals)
    shown = f"--robot {args.robot}" if getattr(args, "robot", None) else f"--urdf {args.urdf}"
    if robot.model.nv == 0:
        raise UsageError(f"{shown}: the robot has no moving joint, there is no motion to compute")
    try:
        check_one_dof_joints(robot.model)
    except SpacearmError as exc:
        raise UsageError(f"{shown}: {exc}") from None
    return robot


def add_base_options(parser: argparse.ArgumentParser) -> None:
    """``--base fixed|floating`` and the satellite's ``--base-mass``, ``--base-inertia``, ``--base-com``."""
    parser.add_argument(
        "--base", choices=["fixed", "floating"], default="fixed",
        help="fixed: the satellite does not move (the paper's assumption, default); floating: it is free "
        "(zero momentum, zero gravity)",
    )  # fmt: skip
    parser.add_argument("--base-mass", metavar="KG", help="satellite mass [kg] (floating; default 2500)")
    parser.add_argument(
        "--base-inertia", metavar="IXX,IYY,IZZ", help="satellite principal moments [kg m^2] about its CoM (floating)"
    )
    parser.add_argument("--base-com", metavar="X,Y,Z", help="satellite CoM [m] in the base_link frame (floating)")


def floating_robot(args: argparse.Namespace, with_visuals: bool = False):
    """The robot on its free satellite (``--base floating``), or ``None`` for a fixed base.

    Raises:
        UsageError: satellite options with a fixed base, or gravity with a floating one.
    """
    given = [name for name in ("base_mass", "base_inertia", "base_com") if getattr(args, name, None) is not None]
    if args.base != "floating":
        if given:
            raise UsageError(f"--{given[0].replace('_', '-')} describes a free satellite: add --base floating")
        return None
    if gravity_option(args) is not None and any(gravity_option(args) or ()):
        raise UsageError("--gravity with --base floating: the free satellite is in orbit (zero gravity)")
    from ..model.floating import load_floating_robot

    mass = parse_vector(args.base_mass, length=1, name="--base-mass")[0] if args.base_mass is not None else None
    inertia = parse_vector(args.base_inertia, length=3, name="--base-inertia") if args.base_inertia else None
    com = parse_vector(args.base_com, length=3, name="--base-com") if args.base_com is not None else None
    return load_floating_robot(
        resolve_urdf(args), base_mass=mass, base_inertia=inertia, base_com=com, with_visuals=with_visuals
    )


def robot_label(args: argparse.Namespace) -> str:
    """How the summary names the robot: ``arm``, the example robot's name, or the URDF path."""
    if getattr(args, "robot", None):
        return str(args.robot)
    return "arm (urdf/spacearm.urdf)" if getattr(args, "urdf", None) is None else str(args.urdf)


def check_outputs(outputs: dict[str, str | None], inputs: Sequence[str | Path | None] = ()) -> None:
    """Fail before any work when an output cannot be written (:func:`~spacearm_pin.atomic.check_output`).

    Args:
        outputs: option name -> output path (``None``: not asked for).
        inputs: the command's input files; no output may replace one of them.

    Raises:
        UsageError: an empty output name, or two options name the same output file.
        OutputError: an output cannot be written or is one of the inputs.
    """
    from ..atomic import check_output
    from ..text import quote

    given = {option: path for option, path in outputs.items() if path is not None}
    for option, path in given.items():
        if not path.strip():
            raise UsageError(f"{option} {path!r}: empty name, expected a file name (leave the option out for no file)")
    for path in given.values():
        check_output(path, inputs=inputs)
    seen: dict[str, str] = {}
    for option, path in given.items():
        if Path(path).is_char_device() or Path(path).is_fifo():
            continue  # written in place (/dev/null): several outputs may share it
        key = str(Path(path).resolve())
        if key in seen:
            raise UsageError(f"{seen[key]} and {option} both name {quote(path)}: give each output its own file")
        seen[key] = option
