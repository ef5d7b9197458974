"""``spacearm simulate``, ``spacearm plan`` and ``spacearm torques``: motions of any robot."""

from __future__ import annotations

import argparse
from typing import Any

from .. import progress
from ..constants import FLOATING_ATOL, FLOATING_RTOL, SIM_ATOL, SIM_RTOL
from ..text import json_text
from .common import (
    UsageError,
    check_outputs,
    floating_robot,
    gravity_option,
    motion_robot,
    parse_vector,
    resolve_urdf,
    robot_label,
)

#: ``plan``'s defaults: tip speed [m/s] (``--speed``) and bisection capture precision [m] (``--tol``).
PLAN_DEFAULT_SPEED, PLAN_DEFAULT_TOL = 0.3, 0.1


def cmd_simulate(args: argparse.Namespace) -> int:
    """``spacearm simulate``: a robot's motion under constant joint torques."""
    import numpy as np

    from ..motion.frame_kinematics import angle_limits
    from ..motion.simulate import format_simulation, simulate

    check_outputs({"--out": args.out, "--plot": args.plot}, inputs=[resolve_urdf(args)])
    progress.configure(not args.json, "spacearm simulate")  # the stages on a terminal
    robot = motion_robot(args)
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
    floating = floating_robot(args)
    if floating is not None:
        return _simulate_floating(args, floating, torque, q0, v0, fixed=robot)
    hand = None
    if args.model != "aba":
        if gravity_option(args) is not None and any(gravity_option(args) or ()):
            raise UsageError(f"--model {args.model} with --gravity: {args.model} models the arm in micro-gravity")
        from ..verify.builtin import builtin_model

        hand = builtin_model(args.model, robot)
    from ..finite import check_finite, quiet_floating_point

    with quiet_floating_point():
        progress.stage(f"integrating {args.duration:g} s of motion ({nv} joints)")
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
            from ..csv_table import write_table_csv

            write_table_csv(args.out, columns, table)
        if args.plot:
            from ..model.limits import urdf_limit
            from ..motion.frame_kinematics import joint_units
            from ..plots import plot_joint_motion

            plot_joint_motion(
                result.t, result.q, result.qd, args.plot, f"torque {torque.tolist()} ({result.model_name})",
                tau=result.tau, units=joint_units(robot.model), joint_names=robot.joint_names,
                limits={"lower": lower, "upper": upper, "velocity": urdf_limit(robot.model.velocityLimit),
                        "effort": urdf_limit(robot.model.effortLimit)},
            )  # fmt: skip
    from .contacts import contact_lines, contact_summary, contact_sweep, touched

    sweep = contact_sweep(args, robot)
    if sweep is not None:
        sweep.feed(result.t, result.q)
    summary = {**result.summary(torque), **contact_summary(sweep)}
    print(json_text(summary) if args.json else format_simulation(summary) + "\n" + contact_lines(
        summary, args.strict))
    return 1 if args.strict and touched(summary) else 0


def _simulate_floating(args: argparse.Namespace, robot, torque, q0, v0, fixed=None) -> int:
    """``simulate --base floating``: ABA with the free-flyer; the base's pose and twist in the table."""
    import numpy as np

    from ..finite import check_finite, quiet_floating_point
    from ..motion.floating_motion import simulate_floating
    from ..motion.floating_summary import floating_simulation_summary, floating_simulation_table
    from ..motion.simulate import format_events

    if args.model != "aba":
        raise UsageError("--base floating simulates with Pinocchio's ABA: leave out --model")
    with quiet_floating_point():
        progress.stage(f"integrating {args.duration:g} s of motion with the satellite free")
        motion = simulate_floating(
            robot, torque, q0=q0, v0=v0, duration=args.duration, dt=args.dt, stop_at_limits=args.stop_at_limits,
            rtol=FLOATING_RTOL if args.rtol is None else args.rtol,
            atol=FLOATING_ATOL if args.atol is None else args.atol,
        )  # fmt: skip
        columns, table = floating_simulation_table(motion)
        check_finite(dict(zip(columns, table.T, strict=True)), "the motion overflows (expected smaller torques)")
        if args.out:
            from ..csv_table import write_table_csv

            write_table_csv(args.out, columns, table)
        if args.plot:
            from ..motion.floating_motion import rotation_angle
            from ..plots import plot_joint_motion

            plot_joint_motion(
                motion.t, motion.q, motion.qd, args.plot,
                f"torque {torque.tolist()} N m, satellite free ({robot.satellite.mass:g} kg)",
                tau=motion.tau, joint_names=robot.joint_names,
                satellite=(rotation_angle(motion.base_pose[:, 3:7]),
                           np.linalg.norm(motion.base_pose[:, :3] - motion.base_pose[0, :3], axis=1)),
            )  # fmt: skip
    summary = floating_simulation_summary(robot, motion, torque)
    from .contacts import contact_lines, contact_summary, contact_sweep, touched

    sweep = contact_sweep(args, fixed if fixed is not None else motion_robot(args))
    if sweep is not None:
        sweep.feed(motion.t, motion.q)
    summary.update(contact_summary(sweep))
    if args.json:
        print(json_text(summary))
    else:
        from ..model.floating import describe_satellite

        energy = summary["energy"]
        print(
            f"simulated {summary['t_end_s']:g} s ({summary['rows']} rows, floating base, satellite "
            f"{robot.satellite.mass:g} kg)\n"
            f"final q [rad]    {np.round(motion.q[-1], 6).tolist()}\n"
            f"final qd [rad/s] {np.round(motion.qd[-1], 6).tolist()}\n"
            f"energy: work {energy['work_J']:.6g} J, change of kinetic energy {energy['delta_kinetic_J']:.6g} J "
            f"(balance error {energy['balance_error_J']:.3g} J)\n"
            f"satellite: largest rotation {summary['max_base_rotation_rad']:.4g} rad, largest displacement "
            f"{summary['max_base_displacement_m']:.4g} m\n"
            f"{describe_satellite(summary['satellite'])}\n"
            f"momentum drift {summary['momentum_drift_relative']:.3g} (relative), centre of mass drift "
            f"{summary['com_drift_m']:.3g} m" + "".join(f"\n{line}" for line in format_events(summary["events"]))
        )
        print(contact_lines(summary, args.strict))
    return 1 if args.strict and touched(summary) else 0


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
    from ..motion.kinematics import UnreachableError
    from ..motion.profiles import motion_kinematics

    robot = motion_robot(args)
    kin = motion_kinematics(robot, args.frame)
    out: dict[str, Any] = {"robot": robot_label(args), "frame": kin.frame}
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

    from ..finite import check_finite, quiet_floating_point
    from ..motion.planners import bisection_plan, linear_plan, linear_points_count, smooth_plan

    if args.method in ("reactionless", "min-rotation") or args.base == "floating":
        from .plan_floating import plan_floating

        return plan_floating(args)
    given = (("--q0", args.q0), ("--out", args.out), ("--plot", args.plot), ("--base-mass", args.base_mass),
             ("--base-inertia", args.base_inertia), ("--base-com", args.base_com))  # fmt: skip
    floating_only = [option for option, value in given if value]
    if floating_only:
        raise UsageError(f"{floating_only[0]} is for --base floating (--method reactionless or min-rotation)")
    if args.start is None:
        raise UsageError(f"--method {args.method} needs --start X,Y,Z (the base frame)")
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
    contacts: dict[str, Any] = {}
    if args.geometry_only:
        reach: dict[str, Any] = {}
    else:  # the start, every point of the plan in order (each IK seeded with the previous), the goal
        targets = {"--start": start, **{f"point P{i}": p for i, p in enumerate(plan.points, start=1)}, "--goal": goal}
        reach = _check_reachable(args, targets)
        from .plan_contacts import plan_contacts

        contacts = plan_contacts(args, reach, plan)
        reach = {key: value for key, value in reach.items() if not key.startswith("q_point")}
    data = {
        "method": plan.method,
        "start": start.tolist(),
        "goal": goal.tolist(),
        "count": plan.count,
        "final_error": plan.final_error,
        "points": plan.points.tolist(),
        **reach,
        **contacts,
    }
    if plan.times is not None:
        data["times_s"] = plan.times.tolist()
    if args.json:
        print(json_text(data))
    else:
        where = (
            f"start, goal and every point reachable by {reach['robot']}, frame {reach['frame']}"
            if reach
            else "geometry only"
        )
        print(f"{plan.method}: {plan.count} interpolation points, final error {plan.final_error:.6g} m ({where})")
        for i, p in enumerate(plan.points, start=1):
            print(f"  P{i}: ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g})")
        if contacts:
            from .contacts import contact_lines

            print(contact_lines(contacts, args.strict))
    from .contacts import touched

    return 1 if args.strict and touched(contacts) else 0


#: Rows kept for ``--plot`` (a longer profile is plotted through every k-th row).
MAX_PLOT_ROWS = 200_000


def cmd_torques(args: argparse.Namespace) -> int:
    """``spacearm torques``: a torque profile through waypoints (exit 1 with ``--strict`` and a limit exceeded)."""
    from dataclasses import replace

    from ..finite import quiet_floating_point
    from ..model.frames import add_payload
    from ..motion.peaks import format_summary
    from ..motion.profiles import plan_profile, read_waypoints

    urdf = resolve_urdf(args)
    method = getattr(args, "method", None)
    if method is not None and (args.base != "floating" or args.track != "inertial"):
        raise UsageError(
            f"--method {method} chooses the planner of --track inertial: add --base floating --track inertial"
        )
    check_outputs({"--out": args.out, "--plot": args.plot}, inputs=[args.waypoints, urdf])
    progress.configure(not args.json, "spacearm torques")  # a bar over the rows on a terminal
    robot = motion_robot(args)
    from .plan_floating import profile_waypoints  # a written profile (plan --out, torques --out) as it is

    waypoints = profile_waypoints(args.waypoints, robot.model.nv) or read_waypoints(
        args.waypoints, robot.joint_names, robot.model.nv
    )
    if args.speed is not None and waypoints.times is not None:
        raise UsageError(
            f"--speed times waypoints without times, and {waypoints.path.name} has a t column: leave one out"
        )
    if args.elbow is not None and waypoints.kind == "q":
        raise UsageError(f"--elbow chooses the IK branch of x,y,z waypoints; {waypoints.path.name} gives joint angles")
    from ..model.limits import TIP_SPEED_LIMIT

    speed = TIP_SPEED_LIMIT if args.speed is None else args.speed
    from .contacts import contact_lines, contact_summary, contact_sweep, touched

    sweep = contact_sweep(args, robot)
    floating = floating_robot(args)
    if args.payload:
        model = add_payload(robot.model, args.frame, args.payload)  # refuses a frame fixed to the base
        robot = replace(robot, model=model, data=model.createData())
        if floating is not None:  # the same point mass, at the same frame, on the satellite-borne arm
            from ..model.frames import default_frame

            held = add_payload(floating.model, args.frame or default_frame(robot.model), args.payload)
            floating = replace(floating, model=held, data=held.createData())
    if args.jobs is None:
        import os

        args.jobs = max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1))
    with quiet_floating_point():
        plan = plan_profile(
            waypoints, robot, rate=args.rate, speed=speed, jobs=args.jobs, frame=args.frame, path=args.path,
            elbow=args.elbow, floating=floating, track=args.track, method=method or "jacobian",
            collision=sweep.collision if sweep is not None and method == "min-rotation" else None,
        )  # fmt: skip
        kept: list = []
        stride = max(1, -(-len(plan.t) // MAX_PLOT_ROWS))

        q_columns = [plan.columns.index(f"q{k + 1}") for k in range(robot.model.nv)]

        def blocks():
            offset = 0
            with progress.bar(total=len(plan.t), desc="torques", unit="row") as advance:
                for block in plan.blocks():
                    if sweep is not None:
                        sweep.feed(block[:, 0], block[:, q_columns])
                    if args.plot:
                        kept.append(block[(-offset) % stride :: stride])
                    offset += len(block)
                    advance(len(block))
                    yield block

        if args.out:
            from ..csv_table import write_csv_blocks

            write_csv_blocks(args.out, plan.columns, blocks)
        else:
            for _ in blocks():
                pass
        if args.plot:
            import numpy as np

            from ..motion.frame_kinematics import angle_limits, joint_units
            from ..plots import plot_joint_motion

            table = np.concatenate(kept)
            nv = robot.model.nv
            title = f"torque profile: {waypoints.path.name} ({robot_label(args)})"
            q, qd, tau = (table[:, 1 + k * nv : 1 + (k + 1) * nv] for k in (0, 1, 3))
            lower, upper = angle_limits(robot.model)
            checks = {check.name: check for check in plan.tracker.checks()}
            limits = {
                "lower": lower, "upper": upper, "velocity": plan.tracker.velocity_limit,
                "effort": plan.tracker.effort_limit, "tip_speed": checks["peak tip speed"].limit[0],
                "power": checks["peak power"].limit[0],
            }  # fmt: skip
            satellite = None
            if floating is not None:  # the base columns after the profile's: its pose, the rotation from the start
                from ..motion.floating_motion import rotation_angle

                base = table[:, 4 * nv + 6 :]
                satellite = (rotation_angle(base[:, 3:7]), np.linalg.norm(base[:, :3] - base[0, :3], axis=1))
                title += f", satellite free ({floating.satellite.mass:g} kg)"
            plot_joint_motion(
                table[:, 0], q, qd, args.plot, title, tau=tau, units=joint_units(robot.model), limits=limits,
                marks=plan.t_knots, tip_speed=table[:, 4 * nv + 4], power=table[:, 4 * nv + 5],
                joint_names=robot.joint_names, satellite=satellite,
            )  # fmt: skip
    summary = {
        "robot": robot_label(args),
        "gravity_m_s2": list(gravity_option(args) or (0.0, 0.0, 0.0)),
        "payload_kg": float(args.payload or 0.0),
        **plan.tracker.summary(),
        **plan.floating_summary(),
        **contact_summary(sweep),
    }
    if args.json:
        print(json_text(summary))
    else:
        print(format_summary(summary, strict=args.strict))
        print(contact_lines(summary, args.strict))  # last: with --strict a contact overrides the limits' status
    return 1 if args.strict and (not summary["within_all_limits"] or touched(summary)) else 0
