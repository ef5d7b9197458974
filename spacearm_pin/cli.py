"""The ``spacearm`` command line: a parser builder, one function per subcommand, ``main``.

Every input or usage error ends in one line on stderr and exit status 2; heavy imports
happen inside the subcommands that need them.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .exceptions import SpacearmError


class UsageError(SpacearmError):
    """A command-line usage error (bad option, bad value)."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, raised as :class:`UsageError`."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message} (see '{self.prog} --help')")


def _resolve_urdf(args: argparse.Namespace) -> Path | None:
    """The URDF named by ``--urdf`` or ``--robot`` (``None``: the paper's arm)."""
    if getattr(args, "robot", None):
        from .robots import find_robot_urdf

        return find_robot_urdf(args.robot)
    return Path(args.urdf) if getattr(args, "urdf", None) else None


def _add_urdf_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--urdf", metavar="PATH", help="URDF file (default: the paper's arm)")
    group.add_argument("--robot", metavar="NAME", help="a robot of example-robot-data, e.g. ur5, panda")


def cmd_info(args: argparse.Namespace) -> int:
    """``spacearm info``: joints, links, totals, inertia warnings, parser cross-check."""
    from .info import format_info, robot_info

    info = robot_info(_resolve_urdf(args))
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Build the ``spacearm`` argument parser with all subcommands."""
    parser = _Parser(
        prog="spacearm",
        description="Pinocchio-based verification toolkit for the 3-DOF space manipulator "
        "of Wang et al. (2019) and any URDF.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    info = sub.add_parser("info", help="describe a URDF: joints, links, totals, inertia checks")
    _add_urdf_options(info)
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=cmd_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``spacearm`` command line.

    Args:
        argv: arguments without the program name; ``None`` means ``sys.argv[1:]``.

    Returns:
        Exit status: 0 success, 1 a check failed, 2 usage or input error.
    """
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except SpacearmError as exc:
        print(f"spacearm: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("spacearm: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
