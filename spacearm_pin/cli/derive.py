"""``spacearm derive``: the equations of motion of a small robot in closed form (thin CLI)."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from .common import UsageError, check_outputs, floating_robot, gravity_option, motion_robot

#: --out suffix -> the format it implies when --format is not given.
_SUFFIX_FORMATS = {".tex": "latex", ".py": "python", ".m": "matlab", ".txt": "text"}


def add_derive_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``spacearm derive`` on the subcommand parsers."""
    from .common import add_base_options, add_urdf_options

    derive = sub.add_parser(
        "derive",
        help="tau = M(q) qdd + C(q, qd) qd + g(q) of a small robot in closed form (SymPy), checked against Pinocchio",
        description="Symbolic in the robot's own parameters (the paper's m1..m3, l1..l3, l1c..l3c, I1xx..I3zz for the "
        "arm; m_<link>, c_<link>_x, I_<link>_xx, p_<joint>_x otherwise), grouped by joint acceleration, rate product "
        "and gravity. With --base floating: the reduced model tau = H*(q) qdd + c*(q, qd) of the arm on its free "
        "satellite (up to 3 joints; also in the satellite's m0, c0x.., I0xx..). Formats: text, latex (one align "
        "environment), python (tau(q, qd, qdd) for verify --model), "
        "matlab (an Octave/MATLAB function file), sympy (pickle-free SymPy source).",
    )
    add_urdf_options(derive)
    add_base_options(derive)
    derive.add_argument("--gravity", metavar="GX,GY,GZ", help="gravity [m/s^2] in the base frame (default 0)")
    derive.add_argument(
        "--joint", type=int, metavar="N",
        help="only joint N's equation (1-based; a python or matlab function then returns that torque alone)",
    )  # fmt: skip
    derive.add_argument("--numbers", action="store_true", help="substitute the URDF's values (faster, shorter)")
    derive.add_argument("--format", choices=["text", "latex", "python", "matlab", "sympy"], help="default text "
                        "(or from --out's suffix: .tex, .py, .m)")  # fmt: skip
    derive.add_argument("--out", metavar="FILE", help="write to FILE (default: standard output)")
    derive.set_defaults(func=cmd_derive)


def cmd_derive(args: argparse.Namespace) -> int:
    """``spacearm derive``: derive, check against Pinocchio, write (exit 0; a failed check is exit 3)."""
    from .. import progress
    from ..atomic import write_text_atomic
    from ..symbolic.derive import MAX_DERIVE_DOF, DeriveLimitError, derive, estimated_seconds
    from ..symbolic.floating import MAX_FLOATING_DOF, FloatingLimitError

    check_outputs({"--out": args.out}, inputs=[args.urdf])
    fmt = args.format or _SUFFIX_FORMATS.get(Path(args.out).suffix.lower(), "text") if args.out else args.format
    fmt = fmt or "text"
    name = "tau_model"
    if fmt == "matlab" and args.out:
        from ..symbolic.codegen import MATLAB_KEYWORDS, MATLAB_NAME_LENGTH

        name = Path(args.out).stem
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):  # a letter first, ASCII (Octave's identifiers)
            raise UsageError(f"--out {args.out!r}: a MATLAB function file's name must be an identifier (tau_arm.m)")
        if name in MATLAB_KEYWORDS or len(name) > MATLAB_NAME_LENGTH:
            raise UsageError(
                f"--out {args.out!r}: {name!r} cannot name a MATLAB function (a keyword, or longer than "
                f"MATLAB_NAME_LENGTH = {MATLAB_NAME_LENGTH}); expected another name, e.g. tau_arm.m"
            )
    floating = floating_robot(args)
    robot = motion_robot(args) if floating is None else floating
    n = robot.model.nv if floating is None else floating.n
    if floating is not None and n > MAX_FLOATING_DOF:
        raise FloatingLimitError(n)
    if n > MAX_DERIVE_DOF:
        raise DeriveLimitError(n, MAX_DERIVE_DOF, estimated_seconds(n))
    if args.joint is not None and not 1 <= args.joint <= n:
        raise UsageError(f"--joint {args.joint}: expected a joint from 1 to {n}")
    progress.configure(True)
    if floating is None:
        progress.stage(f"deriving {n} joints with SymPy and checking them against Pinocchio")
        dynamics = derive(robot, gravity=gravity_option(args), numbers=args.numbers)
    else:
        progress.stage(f"deriving the reduced model of {n} joints on the free satellite and checking it")
        dynamics = derive(floating, base="floating", numbers=args.numbers)
    from ..symbolic.codegen import render

    text = render(dynamics, fmt, args.joint, name)
    if args.out:
        write_text_atomic(args.out, text)
    else:
        sys.stdout.write(text)
    return 0
