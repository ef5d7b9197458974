"""The ``spacearm`` command line: the parser builder and ``main``.

One function per subcommand, in a module per concern: :mod:`.verify` (``info``, ``verify``),
:mod:`.motion` (``simulate``, ``plan``, ``torques``), :mod:`.view`, :mod:`.reproduce`; what
they share (robot and satellite options, number parsing, output checks) is in :mod:`.common`.
Every input or usage error ends in one line on stderr and exit status 2; heavy imports
happen inside the subcommands that need them.
"""

from __future__ import annotations

import argparse
import contextlib
import re
import sys
from collections.abc import Callable, Sequence
from typing import Any

from ..constants import DEFAULT_ATOL, DEFAULT_RTOL, FLOATING_ATOL, FLOATING_RTOL, SIM_ATOL, SIM_RTOL
from ..exceptions import SpacearmError
from .common import (
    UsageError,
    add_base_options,
    add_urdf_options,
    job_count,
    nonnegative_float,
    positive_float,
    positive_int,
)
from .contacts import add_contact_options
from .derive import add_derive_parser
from .motion import cmd_plan, cmd_simulate, cmd_torques
from .reproduce import cmd_reproduce
from .sweep import cmd_sweep
from .verify import cmd_info, cmd_verify
from .view import cmd_view

__all__ = ["UsageError", "build_parser", "main"]

#: An argument that is a value although it starts with "-": numbers, comma-separated (checked later).
_NEGATIVE_NUMBERS = re.compile(r"^-(?:[0-9]|\.[0-9]|inf|infinity|nan)[0-9a-z.+\-]*(?:,[^,]*)*$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, raised as :class:`UsageError`.

    A value that starts with a minus sign and reads as a list of numbers (``-1,0,0``,
    ``-1e3,2``, ``-inf``) is a value, not an unknown option: argparse alone accepts only
    ``-1`` and ``-.5``.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBERS

    def error(self, message: str) -> None:  # type: ignore[override]
        # main prints "spacearm: error: ": only a subcommand's name is added ("verify: ...")
        command = self.prog.partition(" ")[2]
        raise UsageError(f"{command + ': ' if command else ''}{message} (see '{self.prog} --help')")


def _version() -> str:
    """The installed package's version (its metadata), or ``unknown`` when it is not installed."""
    import importlib.metadata

    try:
        return importlib.metadata.version("spacearm_pin")
    except importlib.metadata.PackageNotFoundError:
        return "unknown (not installed)"


class _VersionAction(argparse.Action):
    """``--version``: the package's version, read from its metadata only when asked (45 ms of every start)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, help: str | None = None):
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0, help=help)

    def __call__(self, parser: argparse.ArgumentParser, namespace: Any, values: Any, option_string: Any = None) -> None:
        print(f"spacearm {_version()}")
        parser.exit()


def _add_info(sub: argparse._SubParsersAction) -> None:
    """The ``info`` subcommand's parser."""
    info = sub.add_parser("info", help="describe a URDF: joints, links, totals, inertia checks")
    add_urdf_options(info)
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.add_argument(
        "--list-robots", action="store_true", help="list the robots of example-robot-data (names for --robot)"
    )
    info.set_defaults(func=cmd_info)


def _add_verify(sub: argparse._SubParsersAction) -> None:
    """The ``verify`` subcommand's parser."""
    from ..verify.options import parse_checks, parse_seed

    verify = sub.add_parser(
        "verify",
        help="check a hand-derived inverse-dynamics model against Pinocchio, term by term",
        description="MODEL is paper, closed-form, lagrange-euler, MODULE:FUNCTION or path/to/file.py:FUNCTION "
        "(a function f(q, qd, qdd) -> tau on arrays of shape (nv,)), or path/to/file.py exposing tau, or "
        "mass_matrix (M) with bias (h) or with coriolis (C) and gravity (g), or file.py:NAME (NAME a SymPy Matrix or "
        "list of expressions), FILE.tex (equations tau_i = ... in LaTeX), FILE.m (GNU Octave tau = f(q, qd, qdd)). "
        "Exit 0 when it matches, 1 when not.",
    )
    verify.add_argument("--model", required=True, metavar="MODEL")
    verify.add_argument(
        "--symbols", metavar="MAP.toml", help="LaTeX name -> robot symbol, for --model FILE.tex (README: Model formats)"
    )
    add_urdf_options(verify)
    verify.add_argument(
        "--samples", type=positive_int, default=2000, help="random states (default 2000, at most 10000000)"
    )
    verify.add_argument("--seed", type=parse_seed, default=0, help="seed of the random states, >= 0 (default 0)")
    verify.add_argument("--rtol", type=positive_float, default=DEFAULT_RTOL, help=f"default {DEFAULT_RTOL:g}")
    verify.add_argument("--atol", type=positive_float, default=DEFAULT_ATOL, help=f"[N m] default {DEFAULT_ATOL:g}")
    verify.add_argument(
        "--gravity", metavar="GX,GY,GZ", help="gravity [m/s^2] in the base frame, magnitude <= 10000 (default 0)"
    )
    verify.add_argument("--jobs", type=job_count, default=1, help="threads for Pinocchio (default 1)")
    add_base_options(verify)
    verify.add_argument("--json", action="store_true", help="print one JSON object")
    verify.add_argument("--report", metavar="FILE.md", help="also write a Markdown report")
    verify.add_argument(
        "--checks",
        type=parse_checks,
        metavar="LIST",
        help="checks to run, comma-separated among joints (the term-by-term comparison, always run), diagnosis, "
        "structure, energy (default: all)",
    )
    verify.add_argument(
        "--no-structure", action="store_true", help="skip the structural checks (M, C, ABA, energy balance)"
    )
    verify.set_defaults(func=cmd_verify)


def _add_simulate(sub: argparse._SubParsersAction) -> None:
    """The ``simulate`` subcommand's parser."""
    sim = sub.add_parser("simulate", help="integrate a robot's motion under constant joint torques (ABA)")
    sim.add_argument("--torque", required=True, metavar="T1,...,TN", help="joint torques [N m], one per joint")
    sim.add_argument("--q0", metavar="Q1,...,QN", help="initial angles [rad] (default 0)")
    sim.add_argument("--v0", metavar="V1,...,VN", help="initial velocities [rad/s] (default 0)")
    sim.add_argument("--gravity", metavar="GX,GY,GZ", help="gravity [m/s^2] in the base frame (default 0)")
    add_base_options(sim)
    sim.add_argument("--duration", type=positive_float, default=5.0, help="[s] (default 5)")
    sim.add_argument("--dt", type=positive_float, default=0.1, help="output step [s] (default 0.1)")
    sim.add_argument(
        "--rtol",
        type=positive_float,
        help=f"solve_ivp rtol (default {SIM_RTOL:g}; {FLOATING_RTOL:g} with --base floating)",
    )
    sim.add_argument(
        "--atol",
        type=positive_float,
        help=f"solve_ivp atol (default {SIM_ATOL:g}; {FLOATING_ATOL:g} with --base floating)",
    )
    sim.add_argument("--stop-at-limits", action="store_true", help="stop when a joint leaves its range")
    sim.add_argument("--model", choices=["aba", "closed-form", "paper"], default="aba", help="dynamics (default aba)")
    add_urdf_options(sim)
    sim.add_argument(
        "--out", metavar="sim.csv",
        help="write t,q1..,dq1..,tau1..,kinetic,work (with --base floating then x,y,z and base_x..base_wz)",
    )  # fmt: skip
    sim.add_argument("--plot", metavar="sim.png", help="plot angles and velocities")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    add_contact_options(sim)
    sim.add_argument("--strict", action="store_true", help="exit 1 when the motion touches (default: report only)")
    sim.set_defaults(func=cmd_simulate)


def _add_plan(sub: argparse._SubParsersAction) -> None:
    """The ``plan`` subcommand's parser."""
    plan = sub.add_parser("plan", help="Cartesian point-to-point planners of the paper (sec. 3)")
    plan.add_argument("--method", choices=["linear", "bisection", "smooth", "reactionless", "min-rotation"],
                      required=True,
                      help="the paper's linear, bisection, smooth; with --base floating: reactionless (six joints or "
                      "more, the satellite's attitude held) or min-rotation (an optimised joint path)")  # fmt: skip
    plan.add_argument("--start", metavar="X,Y,Z",
                      help="[m] in the base frame, must be reachable (required but with --base floating: default "
                      "the middle of the joint ranges, the arm's zero pose)")  # fmt: skip
    plan.add_argument("--q0", metavar="Q1,...,QN",
                      help="--base floating: the start joint positions [rad or m], within their ranges (instead of "
                      "--start)")  # fmt: skip
    plan.add_argument("--goal", required=True, metavar="X,Y,Z",
                      help="[m] in the base frame, reachable (--base floating: the inertial frame)")  # fmt: skip
    plan.add_argument("--points", type=positive_int, help="linear: interpolation points n (default 100)")
    plan.add_argument("--step", type=positive_float, help="linear: time step T_s [s]; n = L / (v T_s), eq. (10)")
    plan.add_argument("--speed", type=positive_float, help="[m/s] for --step and smooth (default 0.3)")
    plan.add_argument("--tol", type=positive_float, help="bisection: capture precision xi [m] (default 0.1)")
    add_urdf_options(plan)
    plan.add_argument("--frame", metavar="NAME", help="frame that must reach start and goal (default: tool)")
    plan.add_argument(
        "--geometry-only", action="store_true",
        help="no reachability check: the points alone (the paper's sec. 3 examples, 0,0,0 to 10,10,10, are "
        "geometry: no arm of table 1 reaches them)",
    )  # fmt: skip
    add_base_options(plan)
    plan.add_argument("--out", metavar="plan.csv", help="--base floating: write the motion (the columns of torques)")
    plan.add_argument("--plot", metavar="plan.png", help="--base floating: plot the satellite rotation and joints")
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    add_contact_options(plan)
    plan.add_argument("--strict", action="store_true", help="exit 1 when the motion touches (default: report only)")
    plan.set_defaults(func=cmd_plan)


def _add_torques(sub: argparse._SubParsersAction) -> None:
    """The ``torques`` subcommand's parser."""
    torques = sub.add_parser(
        "torques",
        help="torque profile through a waypoint list (CSV), for the arm or any robot of one-DOF joints, "
        "its base fixed or, with --base floating, on a free satellite",
        description="WAYPOINTS.csv has a header and columns q1..qN [rad] (or the robot's joint names), or x,y,z [m] "
        "of --frame in the base frame, optionally with qx,qy,qz,qw or roll,pitch,yaw [rad]; optional t [s]. "
        "Writes t,q1..qN,dq1..dqN,ddq1..ddqN,tau1..tauN,x,y,z,tip_speed,power (with --base floating then "
        "base_x..base_wz, and x,y,z and tip_speed in the inertial frame).",
    )
    torques.add_argument("waypoints", metavar="WAYPOINTS.csv", help="columns x,y,z [m] or q1..qN [rad], optional t [s]")
    add_urdf_options(torques)
    torques.add_argument("--out", metavar="profile.csv", help="write the profile")
    torques.add_argument(
        "--frame", metavar="NAME", help="frame of x,y,z (default: tool on the arm, else the last frame)"
    )
    torques.add_argument("--path", choices=["joint", "line"], default="joint",
                         help="joint: C2 joint-space spline through the waypoints (default); line: straight lines "
                         "between x,y,z waypoints at --speed, IK at every sample")  # fmt: skip
    torques.add_argument("--elbow", choices=["up", "down"], help="the arm's IK branch (default: nearest the previous)")
    torques.add_argument(
        "--gravity", metavar="GX,GY,GZ", help="gravity [m/s^2] in the base frame (default 0, as in orbit)"
    )
    torques.add_argument("--payload", type=nonnegative_float, help="point mass [kg] held at --frame (default 0)")
    add_base_options(torques)
    torques.add_argument(
        "--track", choices=["base", "inertial"], default="base",
        help="base: the waypoints are reached in the base frame (the fixed-base plan, default); inertial (with "
        "--base floating): in the inertial frame, the tool on straight lines by the generalized Jacobian",
    )  # fmt: skip
    torques.add_argument(
        "--method", choices=["jacobian", "reactionless", "min-rotation"],
        help="the planner of --track inertial: jacobian (the generalized Jacobian, default), reactionless (the "
        "satellite's attitude held, 6 moving joints or more), min-rotation (least-rotation joint paths)",
    )  # fmt: skip
    torques.add_argument("--rate", type=positive_float, default=100.0, help="output rate [Hz] (default 100)")
    torques.add_argument("--plot", metavar="profile.png", help="plot angles, velocities and torques")
    torques.add_argument(
        "--speed", type=positive_float, help="tip speed [m/s] of waypoints without t (default 0.3, table 1)"
    )
    torques.add_argument(
        "--jobs",
        type=job_count,
        default=None,
        help="threads for Pinocchio's batched RNEA (default: the cores, at most 4)",
    )
    torques.add_argument("--json", action="store_true", help="print the summary as JSON")
    torques.add_argument(
        "--strict", action="store_true", help="exit 1 when a limit is exceeded (default: report only, exit 0)"
    )
    add_contact_options(torques)
    torques.set_defaults(func=cmd_torques)


def _add_view(sub: argparse._SubParsersAction) -> None:
    """The ``view`` subcommand's parser."""
    view = sub.add_parser(
        "view", help="show a motion and its curves in the browser (headless meshcat on 127.0.0.1) or as HTML"
    )
    view.add_argument(
        "profile", nargs="?", metavar="PROFILE.csv",
        help="profile with t,q1..qN (torques/simulate); its dq, tau, tip_speed, power, kinetic, work, base "
        "columns are plotted",
    )  # fmt: skip
    add_urdf_options(view)
    view.add_argument("--frame", metavar="NAME", help="frame whose path is drawn (default: tool, else the last frame)")
    add_base_options(view)
    view.add_argument("--demo", action="store_true", help="a built-in motion through a few waypoints")
    view.add_argument("--waypoints", metavar="WAYPOINTS.csv", help="mark these waypoints (x,y,z or q1..qN)")
    view.add_argument("--plan", metavar="PLAN.json", help="mark a planner's points (the output of plan --json)")
    view.add_argument("--port", type=int, help="web port (default: the first free one from 7000)")
    view.add_argument("--for", dest="for_seconds", type=positive_float, help="serve this many seconds, then stop")
    view.add_argument("--html", metavar="OUT.html", help="write a self-contained page that plays offline, and exit")
    add_contact_options(view)
    view.set_defaults(func=cmd_view)


def _add_reproduce(sub: argparse._SubParsersAction) -> None:
    """The ``reproduce`` subcommand's parser."""
    rep = sub.add_parser("reproduce", help="reproduce the paper end to end, with a verdict per claim")
    rep.add_argument(
        "--out", metavar="DIR",
        help="output folder: report.md, report.json, figures (default reproduction/ unless --html is given alone); "
        "an existing one is replaced only if empty or a reproduction",
    )  # fmt: skip
    rep.add_argument(
        "--html", metavar="PAGE.html",
        help="also (or, without --out, only) write the report as one self-contained HTML page: text, verdicts, "
        "figures and the 3-D motions, no network needed (about 4 MB, a few seconds more)",
    )  # fmt: skip
    rep.add_argument(
        "--jobs", type=positive_int, metavar="N",
        help="processes for the independent claims (default: one per core); 1 runs them in one process, "
        "with the same report",
    )  # fmt: skip
    rep.set_defaults(func=cmd_reproduce)


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    """The ``sweep`` subcommand's parser."""
    sweep = sub.add_parser(
        "sweep", help="run torques, simulate, plan or verify over many samples of its parameters (grids, "
        "seeded draws) on Dask; rows in Parquet and CSV, a summary of the margins",
    )  # fmt: skip
    sweep.add_argument("spec", metavar="SPEC.toml", help="the sweep: command, options, parameters, outputs")
    sweep.add_argument("--out", metavar="results.parquet", help="the table (and its .csv twin; default SPEC.parquet)")
    sweep.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="a running Dask scheduler (default: a local cluster)"
    )
    sweep.add_argument("--workers", type=positive_int, help="local worker processes (default: the cores)")
    sweep.add_argument("--resume", action="store_true", help="finish an interrupted sweep: only the missing samples")
    sweep.add_argument("--plot", metavar="sweep.png", help="the outputs' distributions and the margins")
    sweep.add_argument("--json", action="store_true", help="print the summary as JSON")
    sweep.set_defaults(func=cmd_sweep)


#: Each subcommand's parser builder, in the order of ``spacearm --help``.
_SUBCOMMANDS: dict[str, Callable[[argparse._SubParsersAction], None]] = {
    "info": _add_info,
    "verify": _add_verify,
    "derive": add_derive_parser,
    "simulate": _add_simulate,
    "plan": _add_plan,
    "torques": _add_torques,
    "view": _add_view,
    "reproduce": _add_reproduce,
    "sweep": _add_sweep,
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Build the ``spacearm`` argument parser.

    Args:
        command: a subcommand's name to build only its parser (a command line naming it parses
            the same; 5-10 ms less at every start than all of them); ``None``: every subcommand.
    """
    parser = _Parser(
        prog="spacearm",
        description="Pinocchio-based verification toolkit for the 3-DOF space manipulator "
        "of Wang et al. (2019) and any URDF.",
    )
    parser.add_argument("--version", action=_VersionAction, help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, add in _SUBCOMMANDS.items():
        if command is None or name == command:
            add(sub)
    return parser


def _replace_closed_streams() -> None:
    """Point a closed standard output or error (``spacearm info >&-``) at ``os.devnull``.

    Python sets ``sys.stdout`` to ``None`` when file descriptor 1 is closed; the command then
    runs as usual and its exit status is the same, what it prints is discarded. The closed
    descriptor itself is reopened on ``os.devnull``, so that C code writing to it, and files
    opened later, cannot take its place.
    """
    import os

    for fd, name in ((1, "stdout"), (2, "stderr")):
        stream = getattr(sys, name)
        if stream is not None and not stream.closed:
            continue
        try:
            os.fstat(fd)
        except OSError:  # the descriptor is closed: give it to os.devnull
            null = os.open(os.devnull, os.O_WRONLY)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
        writer = open(fd, "w", encoding="utf-8", errors="backslashreplace", closefd=False)  # noqa: SIM115 (kept open)
        setattr(sys, name, writer)


@contextlib.contextmanager
def _one_line_warnings():
    """Warnings (an impossible inertia, a library's notice) as one line ``spacearm: warning: ...`` on stderr."""
    import warnings

    from ..text import one_line

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"spacearm: warning: {one_line(str(message))}", file=sys.stderr, flush=True)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``spacearm`` command line.

    Args:
        argv: arguments without the program name; ``None`` means ``sys.argv[1:]``.

    Returns:
        Exit status: 0 success, 1 a check failed, 2 usage or input error (also a file that cannot
        be read or written, or not enough memory), 3 a computation or service failed on valid
        input, 128 + N after signal N (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP). Every error is one
        line on stderr (control characters escaped).
    """
    from ..atomic import all_or_nothing
    from ..interrupts import interrupt_signal, pending_interrupt, raise_if_interrupted, signal_name, termination_signals
    from ..text import one_line, quote

    def fail(message: str, code: int) -> int:
        print(f"spacearm: {one_line(message)}", file=sys.stderr, flush=True)
        return code

    def interrupted(signum: int) -> int:
        return fail(f"interrupted by {signal_name(signum)}; no partial output left", 128 + signum)

    _replace_closed_streams()
    try:
        with termination_signals(), _one_line_warnings():
            argv = sys.argv[1:] if argv is None else list(argv)
            named = argv[0] if argv and argv[0] in _SUBCOMMANDS else None  # build that one parser alone
            args = build_parser(named).parse_args(argv)
            with all_or_nothing():  # several outputs: all of them or none
                code = int(args.func(args))
                raise_if_interrupted()  # a library swallowed the interrupt: still interrupted, outputs discarded
            sys.stdout.flush()  # a closed pipe shows here, not in Python's exit
            return code
    except KeyboardInterrupt as exc:
        return interrupted(interrupt_signal(exc))
    except BaseException as exc:
        signum = pending_interrupt()  # an error that an interrupt turned into (inside a library)
        if signum is not None and not isinstance(exc, SystemExit | BrokenPipeError):
            return interrupted(signum)
        if isinstance(exc, SpacearmError):
            return fail(f"error: {exc}", exc.exit_code)
        if isinstance(exc, BrokenPipeError):  # `spacearm ... | head`: stop quietly, Python's exit flush too
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 0
        if isinstance(exc, OSError):  # a file error no command turned into a SpacearmError: still one line
            where = f" {quote(exc.filename)}" if exc.filename is not None else ""
            return fail(f"error:{where} {exc.strerror or exc}", 2)
        if isinstance(exc, MemoryError):
            return fail("error: not enough memory for this input; try a smaller one", 2)
        raise
