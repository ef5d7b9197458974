"""``spacearm info`` and ``spacearm verify``: a URDF described, a hand model checked."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable

from .. import progress
from ..text import json_text
from .common import (
    UsageError,
    check_outputs,
    floating_robot,
    parse_vector,
    resolve_urdf,
)


def cmd_info(args: argparse.Namespace) -> int:
    """``spacearm info``: joints, links, totals, inertia warnings, parser cross-check (exit 1 if it fails)."""
    from ..finite import quiet_floating_point
    from ..model.info import format_info, robot_info
    from .contacts import format_info_collision, info_collision

    if args.list_robots:
        return _list_robots(args)
    with quiet_floating_point():
        info = robot_info(resolve_urdf(args))
        info.update(info_collision(resolve_urdf(args)))
    print(json_text(info) if args.json else format_info(info) + "\n" + format_info_collision(info))
    return 0 if info["parsers_agree"] else 1


#: Width [characters] of verify's text when the output is not a terminal and $COLUMNS is not set.
TEXT_WIDTH = 100


def _list_robots(args: argparse.Namespace) -> int:
    """``spacearm info --list-robots``: the names ``--robot`` accepts, one a line (``--json``: a list)."""
    from ..model.robots import robot_names

    given = "--urdf" if args.urdf is not None else "--robot" if args.robot is not None else None
    if given:
        raise UsageError(f"--list-robots with {given}: expected one of them (the list is of all robots)")
    names = robot_names()
    if not names:
        raise UsageError(
            "--list-robots: example-robot-data is not installed; expected it (pip install example-robot-data)"
        )
    print(json_text(names) if args.json else "\n".join(names))
    return 0


class _Progress:
    """The harness's ``(done, total)`` calls as a bar over the states (:mod:`spacearm_pin.progress`).

    Use as a context manager around the verification: the bar opens at the first call (when the
    total is known) and closes at the end.
    """

    def __init__(self) -> None:
        self._stack = contextlib.ExitStack()
        self._advance: Callable[[int], None] | None = None
        self._done = 0

    def __enter__(self) -> _Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    def __call__(self, done: int, total: int) -> None:
        if self._advance is None:
            self._advance = self._stack.enter_context(progress.bar(total=total, desc="verify", unit="state"))
        self._advance(done - self._done)
        self._done = done


def cmd_verify(args: argparse.Namespace) -> int:
    """``spacearm verify``: a hand model against Pinocchio; exit 0 match, 1 mismatch."""
    import os

    from ..atomic import write_text_atomic
    from ..model.robot import load_robot
    from ..verify.builtin import BUILTIN_MODELS, builtin_model
    from ..verify.harness import require_moving_joints, verify_dynamics
    from ..verify.limits import check_gravity, check_samples
    from ..verify.loader import model_from_spec
    from ..verify.models import guard_process_exit
    from ..verify.report import report_to_dict, report_to_markdown, report_to_text

    gravity = tuple(parse_vector(args.gravity, length=3, name="--gravity")) if args.gravity else None
    if gravity is not None:
        check_gravity(gravity, "--gravity")
    if args.checks is not None and args.no_structure and args.checks & {"structure", "energy"}:
        asked = ",".join(sorted(args.checks & {"structure", "energy"}))
        raise UsageError(f"--checks {asked} with --no-structure: contradictory, expected one of them")
    urdf = resolve_urdf(args)
    progress.configure(not args.json, "spacearm verify")  # the stage and a bar over the states on a terminal
    robot = load_robot(urdf, gravity=gravity, with_visuals=False)
    require_moving_joints(robot)
    check_samples(args.samples, robot.model.nv)
    floating = floating_robot(args)  # first: its refusal of --gravity is the hint that fits the mode
    if args.model in ("paper", "closed-form") and gravity is not None and any(gravity):
        raise UsageError(
            f"--model {args.model} with --gravity {args.gravity}: {args.model} models the paper's arm in micro-gravity "
            "(no gravity terms), its gravity part would fail by construction; expected no --gravity, or "
            "--model lagrange-euler (or your own model) to check gravity terms"
        )
    if getattr(args, "symbols", None) is not None and not args.model.lower().endswith(".tex"):
        raise UsageError(f"--symbols applies to a LaTeX model (--model FILE.tex), not to --model {args.model}")
    model_file = args.model.rpartition(":")[0] if ":" in args.model else args.model
    inputs = [urdf, model_file] + ([args.symbols] if getattr(args, "symbols", None) else [])
    check_outputs({"--report": args.report}, inputs=inputs)
    # The user's model may change the working folder: the report's path is fixed before it runs.
    report_path = os.path.abspath(args.report) if args.report else None
    checks = args.checks if args.checks is not None else frozenset({"joints", "diagnosis", "structure", "energy"})
    if args.no_structure:
        checks = checks - {"structure", "energy"}
    # structure: M, C, h and ABA at the states; energy: the energy balance along motions
    # The user's code may print: its output goes to stderr, stdout carries only the report.
    with contextlib.redirect_stdout(sys.stderr), guard_process_exit():
        if args.model in BUILTIN_MODELS:
            model = builtin_model(args.model, robot)
        else:
            symbols = getattr(args, "symbols", None)
            satellite = floating.satellite if floating is not None else None
            model = model_from_spec(
                args.model, robot.model.nv, BUILTIN_MODELS, robot=robot, symbols=symbols, satellite=satellite
            )
        reference = None
        if floating is not None:
            from ..verify.floating_reference import FloatingReference

            reference = FloatingReference(floating, robot.model, jobs=args.jobs)
        progress.stage(f"comparing the model with Pinocchio on {args.samples} random states and the probes")
        with _Progress() as shown:
            report = verify_dynamics(
                model,
                robot,  # loaded once, with --gravity
                samples=args.samples,
                seed=args.seed,
                rtol=args.rtol,
                atol=args.atol,
                jobs=args.jobs,
                structure="structure" in checks,
                energy="energy" in checks,
                diagnose="diagnosis" in checks,
                progress=shown,
                reference=reference,
            )
    if reference is not None and args.model not in BUILTIN_MODELS and "structure" in checks:
        from ..verify.floating_reference import JACOBIAN_NAMES, check_generalized_jacobian
        from ..verify.loader import module_attribute

        with contextlib.redirect_stdout(sys.stderr), guard_process_exit():
            jacobian = module_attribute(args.model, JACOBIAN_NAMES)
            if jacobian is not None:  # the user's J*(q), checked on the first states of the comparison
                import dataclasses

                check = check_generalized_jacobian(jacobian, reference, report.states.q[:200], args.model)
                report = dataclasses.replace(report, structural=[*report.structural, check])
    if report_path:
        write_text_atomic(report_path, report_to_markdown(report))
    if args.json:
        print(json_text(report_to_dict(report)))
    else:  # wrapped at the terminal's width ($COLUMNS first; 100 when not a terminal)
        import shutil

        print(report_to_text(report, width=shutil.get_terminal_size((TEXT_WIDTH, 24)).columns))
    return 0 if report.passed else 1
