"""The four commands of a sweep, one sample each: the library functions behind ``spacearm COMMAND``.

Each runner takes the :class:`~spacearm_pin.sweep.commands.SweepJob` and the sample (its robot,
its options with the swept parameters in their place) and returns the output columns it knows
(see :mod:`~spacearm_pin.sweep.commands` for their meaning); the options were checked by the
command's own parser and checks before the sweep started.
"""

from __future__ import annotations

import contextlib
import os
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .commands import SweepJob, _Sample


def _margin(value: float | None, limit: float | None) -> float | None:
    if value is None or limit is None or not np.isfinite(limit) or limit <= 0:
        return None
    return 1.0 - float(value) / float(limit)


def _contact_sweep(job: SweepJob, robot: Any) -> Any:
    """The contact check of the motion (as the command's), or ``None`` when not asked for or no geometry."""
    if not {"contact", "contact_depth"} & set(job.outputs):
        return None
    from ..model.collision import load_collision_model
    from ..motion.contacts import ContactSweep

    collision = load_collision_model(robot.path, robot.model, pairs_file=job.options.get("collision_pairs"))
    return None if collision is None else ContactSweep(collision)


def _contact_outputs(sweep: Any) -> dict[str, Any]:
    """``contact`` and ``contact_depth`` [m] of a fed contact sweep (no value without geometry)."""
    if sweep is None:
        return {"contact": None, "contact_depth": None}
    first = sweep.report().first
    return {"contact": first is not None, "contact_depth": 0.0 if first is None else float(first.depth_m)}


def _torques(job: SweepJob, s: _Sample) -> dict[str, Any]:
    """``spacearm torques``: :func:`~spacearm_pin.motion.profiles.plan_profile`, every block, the summary."""
    from dataclasses import replace

    from ..model.frames import add_payload, default_frame
    from ..model.limits import CAPTURE_TOLERANCE, TIP_SPEED_LIMIT
    from ..motion.profiles import plan_profile, read_waypoints

    o = job.options
    robot = s.robot()
    waypoints = read_waypoints(s.file(o["waypoints"]), robot.joint_names, robot.model.nv)
    speed = s.option("speed", "speed")
    floating = s.floating()
    payload = s.option("payload", "payload")
    if payload:
        model = add_payload(robot.model, o.get("frame"), payload)
        robot = replace(robot, model=model, data=model.createData())
        if floating is not None:
            held = add_payload(floating.model, o.get("frame") or default_frame(robot.model), payload)
            floating = replace(floating, model=held, data=held.createData())
    plan = plan_profile(
        waypoints, robot, rate=s.option("rate", "rate"), speed=TIP_SPEED_LIMIT if speed is None else speed, jobs=1,
        frame=o.get("frame"), path=o.get("path", "joint"), elbow=o.get("elbow"), floating=floating,
        track=o.get("track", "base"), table1=job.table1,
    )  # fmt: skip
    contacts = _contact_sweep(job, robot)
    q_columns = [plan.columns.index(f"q{k + 1}") for k in range(robot.model.nv)]
    for block in plan.blocks():
        if contacts is not None:
            contacts.feed(block[:, 0], block[:, q_columns])
    summary = {**plan.tracker.summary(), **plan.floating_summary()}
    out: dict[str, Any] = {}
    for k, (peak, limit) in enumerate(zip(summary["peak_torque_Nm"], summary["effort_limit_Nm"], strict=True)):
        out[f"peak_torque_j{k + 1}"] = float(peak)
        out[f"torque_margin_j{k + 1}"] = _margin(peak, limit)
    out["peak_power"] = float(summary["peak_power_W"])
    out["power_margin"] = _margin(summary["peak_power_W"], summary["power_limit_W"])
    out["peak_tip_speed"] = float(summary["peak_tip_speed_m_s"])
    out["tip_speed_margin"] = _margin(summary["peak_tip_speed_m_s"], summary["tip_speed_limit_m_s"])
    miss = summary.get("max_waypoint_miss_inertial_m") if floating is not None else summary.get("waypoint_miss_m")
    out["miss"] = miss
    out["miss_margin"] = _margin(miss, CAPTURE_TOLERANCE)
    out["base_rotation"] = summary.get("max_base_rotation_rad")
    out["within_limits"] = bool(summary["within_all_limits"])
    out.update(_contact_outputs(contacts))
    return out


def _simulate(job: SweepJob, s: _Sample) -> dict[str, Any]:
    """``spacearm simulate``: :func:`~spacearm_pin.motion.simulate.simulate` or its free-flyer twin."""
    from ..constants import FLOATING_ATOL, FLOATING_RTOL, SIM_ATOL, SIM_RTOL
    from ..exceptions import SpacearmError
    from ..motion.frame_kinematics import angle_limits

    o = job.options
    robot = s.robot()
    nv = robot.model.nv
    torque = np.asarray(o["torque"], float)
    q0 = np.zeros(nv) if o.get("q0") is None else np.asarray(o["q0"], float)
    v0 = np.zeros(nv) if o.get("v0") is None else np.asarray(o["v0"], float)
    lower, upper = angle_limits(robot.model)
    bad = np.flatnonzero((q0 < lower - 1e-12) | (q0 > upper + 1e-12))
    if bad.size:
        raise SpacearmError(f"q0: q{bad[0] + 1} = {q0[bad[0]]:g} is outside joint {bad[0] + 1}'s range")
    floating = s.floating()
    rtol, atol = o.get("rtol"), o.get("atol")
    out: dict[str, Any] = {}
    if floating is not None:
        from ..motion.floating_motion import simulate_floating

        motion = simulate_floating(
            floating, torque, q0=q0, v0=v0, duration=o["duration"], dt=o["dt"], stop_at_limits=o["stop_at_limits"],
            rtol=FLOATING_RTOL if rtol is None else rtol, atol=FLOATING_ATOL if atol is None else atol,
        )  # fmt: skip
        summary = motion.summary()
        out["base_rotation"] = summary["max_base_rotation_rad"]
        out["base_displacement"] = summary["max_base_displacement_m"]
        q_final = motion.q[-1]
        rows = (motion.t, motion.q)
    else:
        from ..motion.simulate import simulate

        hand = None
        if o.get("model", "aba") != "aba":
            from ..verify.builtin import builtin_model

            hand = builtin_model(o["model"], robot)
        result = simulate(
            robot.model, torque, q0=q0, v0=v0, duration=o["duration"], dt=o["dt"],
            rtol=SIM_RTOL if rtol is None else rtol, atol=SIM_ATOL if atol is None else atol,
            stop_at_limits=o["stop_at_limits"], hand_model=hand,
        )  # fmt: skip
        summary = result.summary(torque)
        out["energy_error"] = summary["energy"]["balance_error_J"]
        q_final = result.q[-1]
        rows = (result.t, result.q)
    contacts = _contact_sweep(job, robot)
    if contacts is not None:
        contacts.feed(*rows)
    out.update(_contact_outputs(contacts))
    out.update({f"final_q_j{k + 1}": float(q) for k, q in enumerate(q_final)})
    out["limit_events"] = float(len(summary["events"]))
    return out


def _plan(job: SweepJob, s: _Sample) -> dict[str, Any]:
    """``spacearm plan``: the planner, then (unless geometry only) the frame reaching every point."""
    from ..motion.planners import bisection_plan, linear_plan, linear_points_count, smooth_plan

    o = job.options
    start, goal = np.asarray(o["start"], float), np.asarray(o["goal"], float)
    speed = s.option("speed", "speed")
    speed = 0.3 if speed is None else speed
    if o["method"] == "linear":
        points = o.get("points")
        if points is None:
            points = linear_points_count(start, goal, speed, o["step"]) if o.get("step") is not None else 100
        plan = linear_plan(start, goal, points)
    elif o["method"] == "bisection":
        plan = bisection_plan(start, goal, 0.1 if o.get("tol") is None else o["tol"])
    else:
        plan = smooth_plan(start, goal, speed)
    if not o.get("geometry_only"):
        from ..motion.profiles import motion_kinematics

        kin = motion_kinematics(s.robot(), o.get("frame"))
        previous = None
        for target in [start, *plan.points, goal]:
            previous = kin.inverse(target, previous)
    return {
        "points": float(plan.count),
        "miss": float(plan.final_error),
        "duration": None if plan.times is None else float(plan.times[-1]),
    }


def _verify(job: SweepJob, s: _Sample) -> dict[str, Any]:
    """``spacearm verify``: :func:`~spacearm_pin.verify.harness.verify_dynamics` on the sample's robot."""
    from ..verify.builtin import BUILTIN_MODELS, builtin_model
    from ..verify.harness import require_moving_joints, verify_dynamics
    from ..verify.loader import model_from_spec
    from ..verify.models import guard_process_exit

    o = job.options
    robot = s.robot()
    require_moving_joints(robot)
    checks = o["checks"]
    with contextlib.redirect_stdout(open(os.devnull, "w")), guard_process_exit():
        if o["model"] in BUILTIN_MODELS:
            model = builtin_model(o["model"], robot)
        else:
            model = model_from_spec(o["model"], robot.model.nv, BUILTIN_MODELS)
        reference = None
        floating = s.floating()
        if floating is not None:
            from ..verify.floating_reference import FloatingReference

            reference = FloatingReference(floating, robot.model, jobs=1)
        report = verify_dynamics(
            model, robot, samples=o["samples"], seed=o["seed"], rtol=o["rtol"], atol=o["atol"], jobs=1,
            structure="structure" in checks, energy="energy" in checks, diagnose="diagnosis" in checks,
            reference=reference,
        )  # fmt: skip
    errors = [jr.total.max_abs for jr in report.joints]
    worst = int(np.argmax(errors))
    return {"verdict": bool(report.passed), "worst_error": float(errors[worst]), "worst_joint": float(worst + 1)}


#: Command -> the function computing one sample's outputs.
RUNNERS = {"torques": _torques, "simulate": _simulate, "plan": _plan, "verify": _verify}
