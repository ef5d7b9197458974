"""``spacearm view``: a motion in the browser (live server or one HTML file)."""

from __future__ import annotations

import argparse
import sys

from .common import (
    UsageError,
    check_outputs,
    floating_robot,
    motion_robot,
    resolve_urdf,
    robot_label,
)


def cmd_view(args: argparse.Namespace) -> int:
    """``spacearm view``: the arm playing a motion in the browser, or a static HTML page."""
    import time

    from ..model.arm import is_paper_arm
    from ..viewer.scene import check_motion_joints, demo_motion, mark_motion, read_motion_csv
    from ..viewer.server import check_port

    if args.demo == (args.profile is not None):
        raise UsageError("give a PROFILE.csv or --demo (one of the two)")
    for option, value in (("PROFILE.csv", args.profile), ("--waypoints", args.waypoints), ("--plan", args.plan),
                          ("--html", args.html)):  # fmt: skip
        if value is not None and not value.strip():
            raise UsageError(f"{option} {value!r}: expected a file name")
    if args.port is not None:
        check_port(args.port)
    urdf = resolve_urdf(args)
    check_outputs({"--html": args.html}, inputs=[args.profile, args.waypoints, args.plan, urdf])
    motion = None if args.demo else read_motion_csv(args.profile)
    robot = motion_robot(args, with_visuals=True)
    if motion is None:
        if not is_paper_arm(robot):
            raise UsageError("--demo plays the paper's arm: leave out --urdf and --robot, or give a PROFILE.csv")
        motion = demo_motion(robot)
    else:
        check_motion_joints(args.profile, motion, robot, robot_label(args))
    motion = mark_motion(
        motion, robot, waypoints=args.waypoints, plan=args.plan, frame=args.frame, robot_name=robot_label(args)
    )
    if motion.base_pose is not None and args.base != "floating":  # the satellite moved: show it moving
        print(
            f"{args.profile} has the satellite's base_x..base_qw columns (a --base floating profile): shown with the "
            "satellite free, moving by them, and the tool path in the inertial frame",
            file=sys.stderr,
        )
        args.base = "floating"
    motion, contact_line = _with_contact(args, robot, motion)
    floating = floating_robot(args, with_visuals=True)
    if floating is not None and motion.base_pose is None:
        raise UsageError(
            f"--base floating moves the satellite by the profile's base_x..base_qw columns, and "
            f"{args.profile or 'the demo'} has none: it is a fixed-base motion, leave out --base floating "
            "(or make the profile with torques or simulate --base floating)"
        )
    _, speedup = motion.frame_times()
    if speedup > 1.0:
        print(
            f"the motion lasts {motion.t[-1] - motion.t[0]:.4g} s: its animation plays {speedup:.3g} times faster "
            f"(MAX_ANIMATION_FRAMES = {len(_)} frames)",
            file=sys.stderr,
        )
    if args.html is not None:
        from ..atomic import write_text_atomic
        from ..viewer.scene import static_html

        write_text_atomic(args.html, static_html(robot, motion, frame=args.frame, floating=floating))
        print(f"wrote {args.html}")
        if contact_line:
            print(contact_line, file=sys.stderr)
        return 0
    from ..viewer.page import live_page
    from ..viewer.posing import Poser
    from ..viewer.scene import build_scene, page_data
    from ..viewer.server import POSE_ENDPOINT, MeshcatServer

    poser = Poser(robot, motion, frame=args.frame, floating=floating)
    data = page_data(robot, motion, floating=floating)
    # SIGTERM and SIGHUP raise KeyboardInterrupt like Ctrl-C (main() installs the handlers)
    server = MeshcatServer(
        args.port, page=lambda token: live_page(data | {"live": poser.slider_data(POSE_ENDPOINT, token)}), poser=poser
    ).start()
    try:
        vis = build_scene(server.zmq_url, robot, motion, frame=args.frame, floating=floating)
        print(server.web_url, flush=True)
        if contact_line:
            print(contact_line, file=sys.stderr)
        print("serving on 127.0.0.1 only; Ctrl-C to stop", file=sys.stderr, flush=True)
        end = time.monotonic() + args.for_seconds if args.for_seconds else None
        try:
            while end is None or time.monotonic() < end:
                time.sleep(0.1)
        except KeyboardInterrupt:  # Ctrl-C, SIGTERM, SIGHUP: the way to stop the server
            from ..interrupts import forget_interrupts

            forget_interrupts()
        vis.window.zmq_socket.close()
    finally:
        server.stop()
    print("stopped", file=sys.stderr)
    return 0


def _with_contact(args: argparse.Namespace, robot, motion):
    """The motion with its first contact (the scene colours the two bodies from then on), and its line.

    Returns:
        ``(motion, line)``: the line for stderr, said once the page is written or served (an error
        before that stays the only line), empty without collision geometry.
    """
    from dataclasses import replace

    from .contacts import contact_lines, contact_summary, contact_sweep

    sweep = contact_sweep(args, robot)
    if sweep is None:
        return motion, ""
    sweep.feed(motion.t, motion.q)
    line = contact_lines(contact_summary(sweep), strict=False).split(" (add --strict")[0]
    first = sweep.report().first
    return (motion if first is None else replace(motion, contact=first.to_dict())), line
