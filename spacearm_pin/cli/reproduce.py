"""``spacearm reproduce``: the paper end to end, with a verdict per claim."""

from __future__ import annotations

import argparse
import sys

from .common import (
    check_outputs,
)


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``spacearm reproduce``: sections 2 and 3 of the paper and the verification, with verdicts."""
    from .. import progress
    from ..reproduce.output import DEFAULT_OUT, format_verdicts, reproduce, robot_urdf

    # --html alone writes only the page; --out (or neither option) writes the folder
    out = args.out if args.out is not None else (None if args.html is not None else DEFAULT_OUT)
    check_outputs({"--html": args.html}, inputs=[robot_urdf()])
    progress.configure(True, "spacearm reproduce")  # the stages and a bar on a terminal's stderr
    report = reproduce(out, html=args.html, jobs=args.jobs)
    # the page written to standard output (--html /dev/stdout): the verdicts go to stderr, not into the page
    print(format_verdicts(report), file=sys.stderr if args.html and is_stdout(args.html) else sys.stdout)
    return 0


def is_stdout(path: str) -> bool:
    """True when ``path`` names the file standard output writes to (``/dev/stdout``, a redirection's file)."""
    import os

    try:
        return os.path.samestat(os.stat(path), os.fstat(sys.stdout.fileno()))
    except (OSError, ValueError):
        return False
