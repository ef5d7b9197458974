"""The ``spacearm`` command line: a parser builder, one function per subcommand, ``main``.

Every input or usage error ends in one line on stderr and exit status 2; heavy imports
happen inside the subcommands that need them.
"""

from __future__ import annotations

import argparse
import json
import math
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


def parse_vector(text: str, *, length: int | None = None, name: str = "value") -> list[float]:
    """Parse ``X,Y,Z``-style numbers from the command line.

    Raises:
        UsageError: a non-number, a non-finite number or the wrong count.
    """
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"{name} {text!r}: expected comma-separated numbers") from None
    if not all(math.isfinite(x) for x in values):
        raise UsageError(f"{name} {text!r}: expected finite numbers")
    if length is not None and len(values) != length:
        raise UsageError(f"{name} {text!r}: expected {length} comma-separated numbers, got {len(values)}")
    return values


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{value} must be > 0")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{value} must be a finite number > 0")
    return value


class _Progress:
    """Progress on stderr for long sweeps, only on a terminal."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr.isatty()

    def __call__(self, done: int, total: int) -> None:
        if self.enabled and total > 50_000:
            end = "\n" if done >= total else ""
            print(f"\rverify: {done}/{total} states", end=end, file=sys.stderr, flush=True)


def cmd_verify(args: argparse.Namespace) -> int:
    """``spacearm verify``: a hand model against Pinocchio; exit 0 match, 1 mismatch."""
    from .atomic import write_text_atomic
    from .dynamics import BUILTIN_MODELS, builtin_model
    from .model import load_robot
    from .verify.harness import verify_dynamics
    from .verify.loader import model_from_spec
    from .verify.report import report_to_dict, report_to_markdown, report_to_text

    gravity = parse_vector(args.gravity, length=3, name="--gravity") if args.gravity else None
    urdf = _resolve_urdf(args)
    robot = load_robot(urdf, gravity=gravity, with_visuals=False)
    if args.model in BUILTIN_MODELS:
        model = builtin_model(args.model, robot)
    else:
        model = model_from_spec(args.model, robot.model.nv)
    if args.report:
        _check_output_folder(args.report)
    report = verify_dynamics(
        model,
        robot.path,
        samples=args.samples,
        seed=args.seed,
        rtol=args.rtol,
        atol=args.atol,
        gravity=gravity,
        jobs=args.jobs,
        progress=_Progress(not args.json),
    )
    if args.report:
        write_text_atomic(args.report, report_to_markdown(report))
    print(json.dumps(report_to_dict(report), indent=2) if args.json else report_to_text(report))
    return 0 if report.passed else 1


def _check_output_folder(path: str) -> None:
    folder = Path(path).parent
    if str(folder) and not folder.is_dir():
        raise UsageError(f"output {path}: folder {folder} does not exist")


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

    from .verify.harness import DEFAULT_ATOL, DEFAULT_RTOL

    verify = sub.add_parser(
        "verify",
        help="check a hand-derived inverse-dynamics model against Pinocchio, term by term",
        description="MODEL is paper, closed-form, lagrange-euler, MODULE:FUNCTION or path/to/file.py:FUNCTION "
        "(a function f(q, v, a) -> tau on arrays of shape (nv,)). Exit 0 when it matches, 1 when not.",
    )
    verify.add_argument("--model", required=True, metavar="MODEL")
    _add_urdf_options(verify)
    verify.add_argument("--samples", type=_positive_int, default=2000, help="random states (default 2000)")
    verify.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    verify.add_argument("--rtol", type=_positive_float, default=DEFAULT_RTOL, help=f"default {DEFAULT_RTOL:g}")
    verify.add_argument("--atol", type=_positive_float, default=DEFAULT_ATOL, help=f"[N m] default {DEFAULT_ATOL:g}")
    verify.add_argument("--gravity", metavar="GX,GY,GZ", help="gravity [m/s^2] in the base frame (default 0)")
    verify.add_argument("--jobs", type=_positive_int, default=1, help="threads for Pinocchio (default 1)")
    verify.add_argument("--json", action="store_true", help="print one JSON object")
    verify.add_argument("--report", metavar="FILE.md", help="also write a Markdown report")
    verify.set_defaults(func=cmd_verify)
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
