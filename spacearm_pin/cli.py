"""The ``spacearm`` command line: a parser builder, one function per subcommand, ``main``.

Every input or usage error ends in one line on stderr and exit status 2; heavy imports
happen inside the subcommands that need them.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .constants import DEFAULT_ATOL, DEFAULT_RTOL, FLOATING_ATOL, FLOATING_RTOL, SIM_ATOL, SIM_RTOL
from .exceptions import SpacearmError


class UsageError(SpacearmError):
    """A command-line usage error (bad option, bad value)."""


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
        raise UsageError(f"{self.prog}: {message} (see '{self.prog} --help')")


def _resolve_urdf(args: argparse.Namespace) -> Path | None:
    """The URDF named by ``--urdf`` or ``--robot`` (``None``: neither given, the paper's arm).

    Raises:
        UsageError: an empty ``--urdf ""`` or ``--robot ""`` (never silently the paper's arm).
    """
    robot, urdf = getattr(args, "robot", None), getattr(args, "urdf", None)
    if robot is not None:
        if not robot.strip():
            raise UsageError(f"--robot {robot!r}: expected a robot name, e.g. ur5 (leave it out for the paper's arm)")
        from .model.robots import find_robot_urdf

        return find_robot_urdf(robot)
    if urdf is not None and not urdf.strip():
        raise UsageError(f"--urdf {urdf!r}: expected a path to a .urdf file (leave it out for the paper's arm)")
    return None if urdf is None else Path(urdf)


def _add_urdf_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--urdf", metavar="PATH", help="URDF file (default: the paper's arm)")
    group.add_argument("--robot", metavar="NAME", help="a robot of example-robot-data, e.g. ur5, panda")


def cmd_info(args: argparse.Namespace) -> int:
    """``spacearm info``: joints, links, totals, inertia warnings, parser cross-check (exit 1 if it fails)."""
    from .finite import quiet_floating_point
    from .model.info import format_info, robot_info

    with quiet_floating_point():
        info = robot_info(_resolve_urdf(args))
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    return 0 if info["parsers_agree"] else 1


def parse_vector(text: str, *, length: int | None = None, name: str = "value") -> list[float]:
    """Parse ``X,Y,Z``-style numbers from the command line.

    Only plain decimals are numbers (``1``, ``-0.5``, ``2e-3``): not Python's ``1_0`` (10),
    non-ASCII digits, hexadecimal; ``nan``, ``inf`` and overflowing ones (``1e999``) are refused
    as not finite.

    Raises:
        UsageError: a non-number, a non-finite number or the wrong count.
    """
    import re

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


def _positive(kind: type) -> Callable[[str], Any]:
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


_positive_int, _positive_float = _positive(int), _positive(float)


def _nonnegative_float(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"{value} must be a finite number >= 0")
    return value


def _jobs(text: str) -> int:
    """An argparse type: a thread count from 1 to :func:`~spacearm_pin.constants.max_jobs`."""
    from .constants import max_jobs

    value = _positive_int(text)
    if value > max_jobs():
        raise argparse.ArgumentTypeError(f"{value} threads: expected at most {max_jobs()} (4 per core)")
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
    import os

    from .atomic import write_text_atomic
    from .model.robot import load_robot
    from .verify.builtin import BUILTIN_MODELS, builtin_model
    from .verify.harness import require_moving_joints, verify_dynamics
    from .verify.limits import check_gravity, check_samples
    from .verify.loader import model_from_spec
    from .verify.models import guard_process_exit
    from .verify.report import report_to_dict, report_to_markdown, report_to_text

    gravity = tuple(parse_vector(args.gravity, length=3, name="--gravity")) if args.gravity else None
    if gravity is not None:
        check_gravity(gravity, "--gravity")
    if args.checks is not None and args.no_structure and args.checks & {"structure", "energy"}:
        asked = ",".join(sorted(args.checks & {"structure", "energy"}))
        raise UsageError(f"--checks {asked} with --no-structure: contradictory, expected one of them")
    urdf = _resolve_urdf(args)
    robot = load_robot(urdf, gravity=gravity, with_visuals=False)
    require_moving_joints(robot)
    check_samples(args.samples, robot.model.nv)
    if args.model in ("paper", "closed-form") and gravity is not None and any(gravity):
        raise UsageError(
            f"--model {args.model} with --gravity {args.gravity}: {args.model} models the paper's arm in micro-gravity "
            "(no gravity terms), its gravity part would fail by construction; expected no --gravity, or "
            "--model lagrange-euler (or your own model) to check gravity terms"
        )
    model_file = args.model.rpartition(":")[0] if ":" in args.model else args.model
    _check_outputs({"--report": args.report}, inputs=[urdf, model_file])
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
            model = model_from_spec(args.model, robot.model.nv, BUILTIN_MODELS)
        reference = None
        floating = _floating_robot(args)
        if floating is not None:
            from .verify.floating_reference import FloatingReference

            reference = FloatingReference(floating, robot.model, jobs=args.jobs)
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
            progress=_Progress(not args.json),
            reference=reference,
        )
    if reference is not None and args.model not in BUILTIN_MODELS and "structure" in checks:
        from .verify.floating_reference import JACOBIAN_NAMES, check_generalized_jacobian
        from .verify.loader import module_attribute

        with contextlib.redirect_stdout(sys.stderr), guard_process_exit():
            jacobian = module_attribute(args.model, JACOBIAN_NAMES)
            if jacobian is not None:  # the user's J*(q), checked on the first states of the comparison
                import dataclasses

                check = check_generalized_jacobian(jacobian, reference, report.states.q[:200], args.model)
                report = dataclasses.replace(report, structural=[*report.structural, check])
    if report_path:
        write_text_atomic(report_path, report_to_markdown(report))
    print(json.dumps(report_to_dict(report), indent=2) if args.json else report_to_text(report))
    return 0 if report.passed else 1


def _gravity(args: argparse.Namespace) -> tuple[float, float, float] | None:
    """``--gravity GX,GY,GZ`` [m/s^2] in the base frame, checked (``None``: not given, zero)."""
    if getattr(args, "gravity", None) is None:
        return None
    from .verify.limits import check_gravity

    gravity = parse_vector(args.gravity, length=3, name="--gravity")
    check_gravity(gravity, "--gravity")
    return (gravity[0], gravity[1], gravity[2])


def _motion_robot(args: argparse.Namespace, *, with_visuals: bool = False):
    """The robot of ``--urdf``/``--robot`` (default the arm) with ``--gravity``, one-DOF joints only.

    Raises:
        UsageError: a robot without moving joints, or with joints of several DOF.
    """
    from .model.batch import check_one_dof_joints
    from .model.robot import load_robot

    robot = load_robot(_resolve_urdf(args), gravity=_gravity(args), with_visuals=with_visuals)
    shown = f"--robot {args.robot}" if getattr(args, "robot", None) else f"--urdf {args.urdf}"
    if robot.model.nv == 0:
        raise UsageError(f"{shown}: the robot has no moving joint, there is no motion to compute")
    try:
        check_one_dof_joints(robot.model)
    except SpacearmError as exc:
        raise UsageError(f"{shown}: {exc}") from None
    return robot


def _add_base_options(parser: argparse.ArgumentParser) -> None:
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


def _floating_robot(args: argparse.Namespace, with_visuals: bool = False):
    """The robot on its free satellite (``--base floating``), or ``None`` for a fixed base.

    Raises:
        UsageError: satellite options with a fixed base, or gravity with a floating one.
    """
    given = [name for name in ("base_mass", "base_inertia", "base_com") if getattr(args, name, None) is not None]
    if args.base != "floating":
        if given:
            raise UsageError(f"--{given[0].replace('_', '-')} describes a free satellite: add --base floating")
        return None
    if _gravity(args) is not None and any(_gravity(args) or ()):
        raise UsageError("--gravity with --base floating: the free satellite is in orbit (zero gravity)")
    from .model.floating import load_floating_robot

    mass = parse_vector(args.base_mass, length=1, name="--base-mass")[0] if args.base_mass is not None else None
    inertia = parse_vector(args.base_inertia, length=3, name="--base-inertia") if args.base_inertia else None
    com = parse_vector(args.base_com, length=3, name="--base-com") if args.base_com is not None else None
    return load_floating_robot(
        _resolve_urdf(args), base_mass=mass, base_inertia=inertia, base_com=com, with_visuals=with_visuals
    )


def _robot_label(args: argparse.Namespace) -> str:
    """How the summary names the robot: ``arm``, the example robot's name, or the URDF path."""
    if getattr(args, "robot", None):
        return str(args.robot)
    return "arm (urdf/spacearm.urdf)" if getattr(args, "urdf", None) is None else str(args.urdf)


def cmd_simulate(args: argparse.Namespace) -> int:
    """``spacearm simulate``: a robot's motion under constant joint torques."""
    import numpy as np

    from .motion.frame_kinematics import angle_limits
    from .motion.simulate import format_simulation, simulate

    _check_outputs({"--out": args.out, "--plot": args.plot}, inputs=[_resolve_urdf(args)])
    robot = _motion_robot(args)
    nv = robot.model.nv
    torque = np.array(parse_vector(args.torque, length=nv, name="--torque"))
    q0 = np.array(parse_vector(args.q0, length=nv, name="--q0")) if args.q0 is not None else np.zeros(nv)
    v0 = np.array(parse_vector(args.v0, length=nv, name="--v0")) if args.v0 is not None else np.zeros(nv)
    lower, upper = angle_limits(robot.model)
    for k in range(nv):
        if not lower[k] - 1e-12 <= q0[k] <= upper[k] + 1e-12:
            given = "--q0: " if args.q0 is not None else "the default start q0 = 0 (no --q0): "
            raise UsageError(
                f"{given}q{k + 1} = {q0[k]:g} is outside joint {k + 1}'s range [{lower[k]:.6g}, {upper[k]:.6g}]"
                + ("" if args.q0 is not None else "; give --q0 inside the ranges")
            )
    floating = _floating_robot(args)
    if floating is not None:
        return _simulate_floating(args, floating, torque, q0, v0)
    hand = None
    if args.model != "aba":
        if _gravity(args) is not None and any(_gravity(args) or ()):
            raise UsageError(f"--model {args.model} with --gravity: {args.model} models the arm in micro-gravity")
        from .verify.builtin import builtin_model

        hand = builtin_model(args.model, robot)
    from .finite import check_finite, quiet_floating_point

    with quiet_floating_point():
        result = simulate(
            robot.model, torque, q0=q0, v0=v0, duration=args.duration, dt=args.dt,
            rtol=SIM_RTOL if args.rtol is None else args.rtol, atol=SIM_ATOL if args.atol is None else args.atol,
            stop_at_limits=args.stop_at_limits, hand_model=hand,
        )  # fmt: skip
        columns, table = result.table()
        check_finite(
            {**dict(zip(columns, table.T, strict=True)), "potential energy": result.potential},
            "the motion overflows (expected smaller torques, initial velocities or a shorter --duration)",
        )
        if args.out:
            from .csv_table import write_table_csv

            write_table_csv(args.out, columns, table)
        if args.plot:
            from .model.limits import urdf_limit
            from .motion.frame_kinematics import joint_units
            from .plots import plot_joint_motion

            plot_joint_motion(
                result.t, result.q, result.qd, args.plot, f"torque {torque.tolist()} ({result.model_name})",
                tau=result.tau, units=joint_units(robot.model),
                limits={"lower": lower, "upper": upper, "velocity": urdf_limit(robot.model.velocityLimit),
                        "effort": urdf_limit(robot.model.effortLimit)},
            )  # fmt: skip
    summary = result.summary(torque)
    print(json.dumps(summary, indent=2) if args.json else format_simulation(summary))
    return 0


def _simulate_floating(args: argparse.Namespace, robot, torque, q0, v0) -> int:
    """``simulate --base floating``: ABA with the free-flyer; the base's pose and twist in the table."""
    from .finite import check_finite, quiet_floating_point
    from .motion.floating_motion import BASE_COLUMNS, simulate_floating
    from .motion.simulate import format_events

    if args.model != "aba":
        raise UsageError("--base floating simulates with Pinocchio's ABA: leave out --model")
    with quiet_floating_point():
        motion = simulate_floating(
            robot, torque, q0=q0, v0=v0, duration=args.duration, dt=args.dt, stop_at_limits=args.stop_at_limits,
            rtol=FLOATING_RTOL if args.rtol is None else args.rtol,
            atol=FLOATING_ATOL if args.atol is None else args.atol,
        )  # fmt: skip
        nv = robot.n
        columns = ["t", *(f"{p}{j + 1}" for p in ("q", "dq", "tau") for j in range(nv)), *BASE_COLUMNS, "x", "y", "z"]
        import numpy as np

        table = np.column_stack([motion.t, motion.q, motion.qd, motion.tau, motion.base_table()])
        check_finite(dict(zip(columns, table.T, strict=True)), "the motion overflows (expected smaller torques)")
        if args.out:
            from .csv_table import write_table_csv

            write_table_csv(args.out, columns, table)
        if args.plot:
            from .plots import plot_joint_motion

            plot_joint_motion(motion.t, motion.q, motion.qd, args.plot, f"torque {torque.tolist()} N m (floating base)")
    summary = {
        "torque_Nm": torque.tolist(), "rows": len(motion.t), "t_end_s": float(motion.t[-1]),
        "q_final_rad": motion.q[-1].tolist(), "satellite": robot.satellite.to_dict(), **motion.summary(),
    }  # fmt: skip
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"simulated {summary['t_end_s']:g} s ({summary['rows']} rows, floating base, satellite "
            f"{robot.satellite.mass:g} kg)\n"
            f"final q [rad]    {np.round(motion.q[-1], 6).tolist()}\n"
            f"satellite: largest rotation {summary['max_base_rotation_rad']:.4g} rad, largest displacement "
            f"{summary['max_base_displacement_m']:.4g} m\n"
            f"momentum drift {summary['momentum_drift_relative']:.3g} (relative), centre of mass drift "
            f"{summary['com_drift_m']:.3g} m" + "".join(f"\n{line}" for line in format_events(summary["events"]))
        )
    return 0


#: ``plan``'s defaults: tip speed [m/s] (``--speed``) and bisection capture precision [m] (``--tol``).
PLAN_DEFAULT_SPEED, PLAN_DEFAULT_TOL = 0.3, 0.1


def _check_plan_options(args: argparse.Namespace) -> None:
    """Refuse an option of ``plan`` that its ``--method`` would ignore, or two that contradict.

    Raises:
        UsageError: ``--points`` with ``--step``; ``--points``/``--step`` without linear;
            ``--tol`` without bisection; ``--speed`` with bisection or linear without ``--step``.
    """
    method = args.method
    if args.points is not None and args.step is not None:
        raise UsageError("--points and --step both set the linear plan's point count: give one of them")
    unused = [
        ("--points", args.points is not None and method != "linear", "linear"),
        ("--step", args.step is not None and method != "linear", "linear"),
        ("--tol", args.tol is not None and method != "bisection", "bisection"),
        ("--speed", args.speed is not None and (method == "bisection" or (method == "linear" and args.step is None)),
         "smooth and linear with --step"),
    ]  # fmt: skip
    for option, ignored, users in unused:
        if ignored:
            raise UsageError(f"{option} is not used by --method {method} (only by {users}); leave it out")


def _check_reachable(args: argparse.Namespace, targets: dict[str, Any]) -> dict[str, Any]:
    """Check that the robot's frame reaches each target (the arm: its real workspace; else by IK).

    Returns:
        JSON-ready ``robot``, ``frame`` and the joint positions ``q_<name>`` [rad] reaching each.

    Raises:
        UsageError: a target out of reach, naming the option and by how much.
    """
    from .motion.kinematics import UnreachableError
    from .motion.profiles import motion_kinematics

    robot = _motion_robot(args)
    kin = motion_kinematics(robot, args.frame)
    out: dict[str, Any] = {"robot": _robot_label(args), "frame": kin.frame}
    previous = None
    for option, target in targets.items():
        try:
            previous = kin.inverse(target, previous)
        except UnreachableError as exc:
            where = f"{option} {','.join(f'{x:g}' for x in target)}"
            if option.startswith("point"):
                where = f"the plan's {where} (between start and goal)"
            raise UsageError(f"{where}: {exc}") from None
        out[f"q_{option.lstrip('-').replace(' ', '_')}_rad"] = previous.tolist()
    return out


def cmd_plan(args: argparse.Namespace) -> int:
    """``spacearm plan``: the paper's Cartesian planners (and ours)."""
    import numpy as np

    from .finite import check_finite, quiet_floating_point
    from .motion.planners import bisection_plan, linear_plan, linear_points_count, smooth_plan

    _check_plan_options(args)
    start = np.array(parse_vector(args.start, length=3, name="--start"))
    goal = np.array(parse_vector(args.goal, length=3, name="--goal"))
    speed = PLAN_DEFAULT_SPEED if args.speed is None else args.speed
    if args.geometry_only and (args.urdf or args.robot or args.frame):
        raise UsageError("--geometry-only skips the robot: leave out --urdf, --robot and --frame")
    with quiet_floating_point():
        if args.method == "linear":
            points = args.points
            if points is None:
                points = linear_points_count(start, goal, speed, args.step) if args.step is not None else 100
            plan = linear_plan(start, goal, points)
        elif args.method == "bisection":
            plan = bisection_plan(start, goal, PLAN_DEFAULT_TOL if args.tol is None else args.tol)
        else:
            plan = smooth_plan(start, goal, speed)
        check_finite(
            {"points": plan.points, "final error": plan.final_error, "times": [] if plan.times is None else plan.times},
            "the plan overflows (expected start, goal and speed in metres and metres per second)",
        )
    if args.geometry_only:
        reach: dict[str, Any] = {}
    else:  # the start, every point of the plan in order (each IK seeded with the previous), the goal
        targets = {"--start": start, **{f"point P{i}": p for i, p in enumerate(plan.points, start=1)}, "--goal": goal}
        reach = _check_reachable(args, targets)
        reach = {key: value for key, value in reach.items() if not key.startswith("q_point")}
    data = {
        "method": plan.method,
        "start": start.tolist(),
        "goal": goal.tolist(),
        "count": plan.count,
        "final_error": plan.final_error,
        "points": plan.points.tolist(),
        **reach,
    }
    if plan.times is not None:
        data["times_s"] = plan.times.tolist()
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        where = (
            f"start, goal and every point reachable by {reach['robot']}, frame {reach['frame']}"
            if reach
            else "geometry only"
        )
        print(f"{plan.method}: {plan.count} interpolation points, final error {plan.final_error:.6g} m ({where})")
        for i, p in enumerate(plan.points, start=1):
            print(f"  P{i}: ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g})")
    return 0


#: Rows kept for ``--plot`` (a longer profile is plotted through every k-th row).
MAX_PLOT_ROWS = 200_000


def cmd_torques(args: argparse.Namespace) -> int:
    """``spacearm torques``: a torque profile through waypoints (exit 1 with ``--strict`` and a limit exceeded)."""
    from dataclasses import replace

    from .finite import quiet_floating_point
    from .model.frames import add_payload
    from .motion.peaks import format_summary
    from .motion.profiles import plan_profile, read_waypoints

    urdf = _resolve_urdf(args)
    _check_outputs({"--out": args.out, "--plot": args.plot}, inputs=[args.waypoints, urdf])
    robot = _motion_robot(args)
    waypoints = read_waypoints(args.waypoints, robot.joint_names, robot.model.nv)
    if args.speed is not None and waypoints.times is not None:
        raise UsageError(
            f"--speed times waypoints without times, and {waypoints.path.name} has a t column: leave one out"
        )
    if args.elbow is not None and waypoints.kind == "q":
        raise UsageError(f"--elbow chooses the IK branch of x,y,z waypoints; {waypoints.path.name} gives joint angles")
    from .model.limits import TIP_SPEED_LIMIT

    speed = TIP_SPEED_LIMIT if args.speed is None else args.speed
    floating = _floating_robot(args)
    if args.payload:
        model = add_payload(robot.model, args.frame, args.payload)  # refuses a frame fixed to the base
        robot = replace(robot, model=model, data=model.createData())
        if floating is not None:  # the same point mass, at the same frame, on the satellite-borne arm
            from .model.frames import default_frame

            held = add_payload(floating.model, args.frame or default_frame(robot.model), args.payload)
            floating = replace(floating, model=held, data=held.createData())
    if args.jobs is None:
        import os

        args.jobs = max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1))
    with quiet_floating_point():
        plan = plan_profile(
            waypoints, robot, rate=args.rate, speed=speed, jobs=args.jobs, frame=args.frame, path=args.path,
            elbow=args.elbow, floating=floating, track=args.track,
        )  # fmt: skip
        kept: list = []
        stride = max(1, -(-len(plan.t) // MAX_PLOT_ROWS))

        def blocks():
            offset = 0
            for block in plan.blocks():
                if args.plot:
                    kept.append(block[(-offset) % stride :: stride])
                offset += len(block)
                yield block

        if args.out:
            from .csv_table import write_csv_blocks

            write_csv_blocks(args.out, plan.columns, blocks)
        else:
            for _ in blocks():
                pass
        if args.plot:
            import numpy as np

            from .motion.frame_kinematics import angle_limits, joint_units
            from .plots import plot_joint_motion

            table = np.concatenate(kept)
            nv = robot.model.nv
            title = f"torque profile: {waypoints.path.name} ({_robot_label(args)})"
            q, qd, tau = (table[:, 1 + k * nv : 1 + (k + 1) * nv] for k in (0, 1, 3))
            lower, upper = angle_limits(robot.model)
            checks = {check.name: check for check in plan.tracker.checks()}
            limits = {
                "lower": lower, "upper": upper, "velocity": plan.tracker.velocity_limit,
                "effort": plan.tracker.effort_limit, "tip_speed": checks["peak tip speed"].limit[0],
                "power": checks["peak power"].limit[0],
            }  # fmt: skip
            plot_joint_motion(
                table[:, 0], q, qd, args.plot, title, tau=tau, units=joint_units(robot.model), limits=limits,
                marks=plan.t_knots, tip_speed=table[:, 4 * nv + 4], power=table[:, 4 * nv + 5],
            )  # fmt: skip
    summary = {
        "robot": _robot_label(args),
        "gravity_m_s2": list(_gravity(args) or (0.0, 0.0, 0.0)),
        "payload_kg": float(args.payload or 0.0),
        **plan.tracker.summary(),
        **plan.floating_summary(),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary, strict=args.strict))
    return 1 if args.strict and not summary["within_all_limits"] else 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``spacearm reproduce``: sections 2 and 3 of the paper and the verification, with verdicts."""
    from .reproduce.output import DEFAULT_OUT, format_verdicts, reproduce, robot_urdf

    # --html alone writes only the page; --out (or neither option) writes the folder
    out = args.out if args.out is not None else (None if args.html is not None else DEFAULT_OUT)
    _check_outputs({"--html": args.html}, inputs=[robot_urdf()])
    report = reproduce(out, html=args.html)
    # the page written to standard output (--html /dev/stdout): the verdicts go to stderr, not into the page
    print(format_verdicts(report), file=sys.stderr if args.html and _is_stdout(args.html) else sys.stdout)
    return 0


def _is_stdout(path: str) -> bool:
    """True when ``path`` names the file standard output writes to (``/dev/stdout``, a redirection's file)."""
    import os

    try:
        return os.path.samestat(os.stat(path), os.fstat(sys.stdout.fileno()))
    except (OSError, ValueError):
        return False


def cmd_view(args: argparse.Namespace) -> int:
    """``spacearm view``: the arm playing a motion in the browser, or a static HTML page."""
    import time

    from .model.arm import is_paper_arm
    from .viewer.scene import check_motion_joints, demo_motion, mark_motion, read_motion_csv
    from .viewer.server import check_port

    if args.demo == (args.profile is not None):
        raise UsageError("give a PROFILE.csv or --demo (one of the two)")
    for option, value in (("PROFILE.csv", args.profile), ("--waypoints", args.waypoints), ("--plan", args.plan),
                          ("--html", args.html)):  # fmt: skip
        if value is not None and not value.strip():
            raise UsageError(f"{option} {value!r}: expected a file name")
    if args.port is not None:
        check_port(args.port)
    urdf = _resolve_urdf(args)
    _check_outputs({"--html": args.html}, inputs=[args.profile, args.waypoints, args.plan, urdf])
    motion = None if args.demo else read_motion_csv(args.profile)
    robot = _motion_robot(args, with_visuals=True)
    if motion is None:
        if not is_paper_arm(robot):
            raise UsageError("--demo plays the paper's arm: leave out --urdf and --robot, or give a PROFILE.csv")
        motion = demo_motion(robot)
    else:
        check_motion_joints(args.profile, motion, robot, _robot_label(args))
    motion = mark_motion(
        motion, robot, waypoints=args.waypoints, plan=args.plan, frame=args.frame, robot_name=_robot_label(args)
    )
    floating = _floating_robot(args, with_visuals=True)
    if floating is not None and motion.base_pose is None:
        raise UsageError(
            f"--base floating moves the satellite by the profile's base_x..base_qw columns, and "
            f"{args.profile or 'the demo'} has none (make it with torques or simulate --base floating)"
        )
    _, speedup = motion.frame_times()
    if speedup > 1.0:
        print(
            f"the motion lasts {motion.t[-1] - motion.t[0]:.4g} s: its animation plays {speedup:.3g} times faster "
            f"(MAX_ANIMATION_FRAMES = {len(_)} frames)",
            file=sys.stderr,
        )
    if args.html is not None:
        from .atomic import write_text_atomic
        from .viewer.scene import static_html

        write_text_atomic(args.html, static_html(robot, motion, frame=args.frame, floating=floating))
        print(f"wrote {args.html}")
        return 0
    from .viewer.page import live_page
    from .viewer.posing import Poser
    from .viewer.scene import build_scene, page_data
    from .viewer.server import POSE_ENDPOINT, MeshcatServer

    poser = Poser(robot, motion, frame=args.frame, floating=floating)
    data = page_data(robot, motion)
    # SIGTERM and SIGHUP raise KeyboardInterrupt like Ctrl-C (main() installs the handlers)
    server = MeshcatServer(
        args.port, page=lambda token: live_page(data | {"live": poser.slider_data(POSE_ENDPOINT, token)}), poser=poser
    ).start()
    try:
        vis = build_scene(server.zmq_url, robot, motion, frame=args.frame, floating=floating)
        print(server.web_url, flush=True)
        print("serving on 127.0.0.1 only; Ctrl-C to stop", file=sys.stderr, flush=True)
        end = time.monotonic() + args.for_seconds if args.for_seconds else None
        try:
            while end is None or time.monotonic() < end:
                time.sleep(0.1)
        except KeyboardInterrupt:  # Ctrl-C, SIGTERM, SIGHUP: the way to stop the server
            from .interrupts import forget_interrupts

            forget_interrupts()
        vis.window.zmq_socket.close()
    finally:
        server.stop()
    print("stopped", file=sys.stderr)
    return 0


def _check_outputs(outputs: dict[str, str | None], inputs: Sequence[str | Path | None] = ()) -> None:
    """Fail before any work when an output cannot be written (:func:`~spacearm_pin.atomic.check_output`).

    Args:
        outputs: option name -> output path (``None``: not asked for).
        inputs: the command's input files; no output may replace one of them.

    Raises:
        UsageError: an empty output name, or two options name the same output file.
        OutputError: an output cannot be written or is one of the inputs.
    """
    from .atomic import check_output
    from .text import quote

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

    from .verify.options import parse_checks, parse_seed

    verify = sub.add_parser(
        "verify",
        help="check a hand-derived inverse-dynamics model against Pinocchio, term by term",
        description="MODEL is paper, closed-form, lagrange-euler, MODULE:FUNCTION or path/to/file.py:FUNCTION "
        "(a function f(q, qd, qdd) -> tau on arrays of shape (nv,)), or path/to/file.py exposing tau, or "
        "mass_matrix (M) with bias (h) or with coriolis (C) and gravity (g). Exit 0 when it matches, 1 when not.",
    )
    verify.add_argument("--model", required=True, metavar="MODEL")
    _add_urdf_options(verify)
    verify.add_argument(
        "--samples", type=_positive_int, default=2000, help="random states (default 2000, at most 10000000)"
    )
    verify.add_argument("--seed", type=parse_seed, default=0, help="seed of the random states, >= 0 (default 0)")
    verify.add_argument("--rtol", type=_positive_float, default=DEFAULT_RTOL, help=f"default {DEFAULT_RTOL:g}")
    verify.add_argument("--atol", type=_positive_float, default=DEFAULT_ATOL, help=f"[N m] default {DEFAULT_ATOL:g}")
    verify.add_argument(
        "--gravity", metavar="GX,GY,GZ", help="gravity [m/s^2] in the base frame, magnitude <= 10000 (default 0)"
    )
    verify.add_argument("--jobs", type=_jobs, default=1, help="threads for Pinocchio (default 1)")
    _add_base_options(verify)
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

    sim = sub.add_parser("simulate", help="integrate a robot's motion under constant joint torques (ABA)")
    sim.add_argument("--torque", required=True, metavar="T1,...,TN", help="joint torques [N m], one per joint")
    sim.add_argument("--q0", metavar="Q1,...,QN", help="initial angles [rad] (default 0)")
    sim.add_argument("--v0", metavar="V1,...,VN", help="initial velocities [rad/s] (default 0)")
    sim.add_argument("--gravity", metavar="GX,GY,GZ", help="gravity [m/s^2] in the base frame (default 0)")
    _add_base_options(sim)
    sim.add_argument("--duration", type=_positive_float, default=5.0, help="[s] (default 5)")
    sim.add_argument("--dt", type=_positive_float, default=0.1, help="output step [s] (default 0.1)")
    sim.add_argument(
        "--rtol",
        type=_positive_float,
        help=f"solve_ivp rtol (default {SIM_RTOL:g}; {FLOATING_RTOL:g} with --base floating)",
    )
    sim.add_argument(
        "--atol",
        type=_positive_float,
        help=f"solve_ivp atol (default {SIM_ATOL:g}; {FLOATING_ATOL:g} with --base floating)",
    )
    sim.add_argument("--stop-at-limits", action="store_true", help="stop when a joint leaves its range")
    sim.add_argument("--model", choices=["aba", "closed-form", "paper"], default="aba", help="dynamics (default aba)")
    _add_urdf_options(sim)
    sim.add_argument("--out", metavar="sim.csv", help="write t,q1..,dq1..,tau1..,kinetic,work")
    sim.add_argument("--plot", metavar="sim.png", help="plot angles and velocities")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.set_defaults(func=cmd_simulate)

    plan = sub.add_parser("plan", help="Cartesian point-to-point planners of the paper (sec. 3)")
    plan.add_argument("--method", choices=["linear", "bisection", "smooth"], required=True)
    plan.add_argument("--start", required=True, metavar="X,Y,Z", help="[m] in the base frame, must be reachable")
    plan.add_argument("--goal", required=True, metavar="X,Y,Z", help="[m] in the base frame, must be reachable")
    plan.add_argument("--points", type=_positive_int, help="linear: interpolation points n (default 100)")
    plan.add_argument("--step", type=_positive_float, help="linear: time step T_s [s]; n = L / (v T_s), eq. (10)")
    plan.add_argument("--speed", type=_positive_float, help="[m/s] for --step and smooth (default 0.3)")
    plan.add_argument("--tol", type=_positive_float, help="bisection: capture precision xi [m] (default 0.1)")
    _add_urdf_options(plan)
    plan.add_argument("--frame", metavar="NAME", help="frame that must reach start and goal (default: tool)")
    plan.add_argument(
        "--geometry-only", action="store_true",
        help="no reachability check: the points alone (the paper's sec. 3 examples, 0,0,0 to 10,10,10, are "
        "geometry: no arm of table 1 reaches them)",
    )  # fmt: skip
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.set_defaults(func=cmd_plan)

    torques = sub.add_parser(
        "torques",
        help="torque profile through a waypoint list (CSV), for the arm or any fixed-base robot",
        description="WAYPOINTS.csv has a header and columns q1..qN [rad] (or the robot's joint names), or x,y,z [m] "
        "of --frame in the base frame, optionally with qx,qy,qz,qw or roll,pitch,yaw [rad]; optional t [s]. "
        "Writes t,q1..qN,dq1..dqN,ddq1..ddqN,tau1..tauN,x,y,z,tip_speed,power.",
    )
    torques.add_argument("waypoints", metavar="WAYPOINTS.csv", help="columns x,y,z [m] or q1..qN [rad], optional t [s]")
    _add_urdf_options(torques)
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
    torques.add_argument("--payload", type=_nonnegative_float, help="point mass [kg] held at --frame (default 0)")
    _add_base_options(torques)
    torques.add_argument(
        "--track", choices=["base", "inertial"], default="base",
        help="base: the waypoints are reached in the base frame (the fixed-base plan, default); inertial (with "
        "--base floating): in the inertial frame, the tool on straight lines by the generalized Jacobian",
    )  # fmt: skip
    torques.add_argument("--rate", type=_positive_float, default=100.0, help="output rate [Hz] (default 100)")
    torques.add_argument("--plot", metavar="profile.png", help="plot angles, velocities and torques")
    torques.add_argument(
        "--speed", type=_positive_float, help="tip speed [m/s] of waypoints without t (default 0.3, table 1)"
    )
    torques.add_argument(
        "--jobs", type=_jobs, default=None, help="threads for Pinocchio's batched RNEA (default: the cores, at most 4)"
    )
    torques.add_argument("--json", action="store_true", help="print the summary as JSON")
    torques.add_argument(
        "--strict", action="store_true", help="exit 1 when a limit is exceeded (default: report only, exit 0)"
    )
    torques.set_defaults(func=cmd_torques)

    view = sub.add_parser(
        "view", help="show a motion and its curves in the browser (headless meshcat on 127.0.0.1) or as HTML"
    )
    view.add_argument(
        "profile", nargs="?", metavar="PROFILE.csv",
        help="profile with t,q1..qN (torques/simulate); its dq, tau, tip_speed, power, kinetic, work, base "
        "columns are plotted",
    )  # fmt: skip
    _add_urdf_options(view)
    view.add_argument("--frame", metavar="NAME", help="frame whose path is drawn (default: tool, else the last frame)")
    _add_base_options(view)
    view.add_argument("--demo", action="store_true", help="a built-in motion through a few waypoints")
    view.add_argument("--waypoints", metavar="WAYPOINTS.csv", help="mark these waypoints (x,y,z or q1..qN)")
    view.add_argument("--plan", metavar="PLAN.json", help="mark a planner's points (the output of plan --json)")
    view.add_argument("--port", type=int, help="web port (default: the first free one from 7000)")
    view.add_argument("--for", dest="for_seconds", type=_positive_float, help="serve this many seconds, then stop")
    view.add_argument("--html", metavar="OUT.html", help="write a self-contained page that plays offline, and exit")
    view.set_defaults(func=cmd_view)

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
    rep.set_defaults(func=cmd_reproduce)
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

    from .text import one_line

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
    from .atomic import all_or_nothing
    from .interrupts import interrupt_signal, pending_interrupt, raise_if_interrupted, signal_name, termination_signals
    from .text import one_line, quote

    def fail(message: str, code: int) -> int:
        print(f"spacearm: {one_line(message)}", file=sys.stderr, flush=True)
        return code

    def interrupted(signum: int) -> int:
        return fail(f"interrupted by {signal_name(signum)}; no partial output left", 128 + signum)

    _replace_closed_streams()
    try:
        with termination_signals(), _one_line_warnings():
            args = build_parser().parse_args(argv)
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
