"""The comparison the paper does not make: its planners driving the real arm.

Each planner's point sequence becomes a motion of the arm: the points are timed (the paper's
1 s per point, or scaled so that the peak tip speed is table 1's 0.3 m/s), turned into joint
waypoints by IK (nearest branch), joined by the smooth waypoint trajectory
(:func:`~spacearm_pin.motion.trajectory.through_waypoints`) and fed to Pinocchio's RNEA. Figures:
peak tip speed, peak joint torque, peak power (sum of absolute joint powers), time to get
inside the capture tolerance and the final error.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.limits import CAPTURE_TOLERANCE, PEAK_POWER_LIMIT, TIP_SPEED_LIMIT, TIP_SPEED_RTOL, check_peak
from ..model.robot import Robot
from ..motion.kinematics import ArmKinematics
from ..motion.planners import Plan, bisection_plan, linear_plan, smooth_plan
from ..motion.profiles import profile_from_trajectory
from ..motion.timing import knot_times_for_speed
from ..motion.trajectory import sample_times, through_waypoints

#: Output rate [Hz] of the compared motions.
COMPARISON_RATE = 100.0
#: The paper's time per point [s].
PAPER_STEP = 1.0
#: Interpolation points of the equal-spacing line (as in the paper's example).
LINEAR_POINTS = 100
#: Bisection precision xi [m] on the real arm: a tenth of the capture tolerance.
BISECTION_TOL = CAPTURE_TOLERANCE / 10
#: Points per second of our smooth planner in the comparison [Hz].
SMOOTH_RATE = 50.0
#: Our planner cruises this much below the limit: joint-space interpolation between its
#: points (IK at 50 Hz) wobbles the tip speed by a few 1e-5 of it.
SMOOTH_SPEED_MARGIN = 0.999


def plan_knots(kin: ArmKinematics, q_start: np.ndarray, plan: Plan, timing: str) -> tuple[np.ndarray, np.ndarray]:
    """Waypoint times [s] (K,) and joint angles [rad] (K, 3) of a plan driven on the arm (IK point by point).

    Args:
        kin: the arm's kinematics.
        q_start: start configuration [rad], shape (3,).
        plan: the planner's points.
        timing: ``paper`` (1 s per point), ``speed`` (peak tip speed = 0.3 m/s) or ``plan``
            (the plan's own times).
    """
    knots = [np.asarray(q_start, float)]
    for p in plan.points:
        knots.append(kin.inverse(p, knots[-1]))
    q_knots = np.array(knots)
    if timing == "paper":
        t_knots = np.arange(len(q_knots)) * PAPER_STEP
    elif timing == "plan":
        t_knots = np.concatenate([[0.0], plan.times])
    else:
        t_knots = knot_times_for_speed(q_knots, kin, TIP_SPEED_LIMIT, list(range(len(q_knots))), "plan")
    return t_knots, q_knots


def motion_metrics(
    robot: Robot,
    kin: ArmKinematics,
    q_start: np.ndarray,
    plan: Plan,
    timing: str,
    rate: float = COMPARISON_RATE,
    keep: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Drive the arm through a plan's points and measure the motion.

    Args:
        robot: the arm.
        kin: its kinematics.
        q_start: start configuration [rad], shape (3,) (its tool position is ``plan.start``).
        plan: the planner's points.
        timing: ``paper`` (1 s per point), ``speed`` (peak tip speed = 0.3 m/s) or ``plan``
            (the plan's own times).
        rate: output rate [Hz].
        keep: when given, filled with the motion's series: ``t`` [s] (N,), ``q`` [rad] (N, 3),
            ``tip_speed`` [m/s] (N,), ``tau`` [N m] (N, 3), the plan's ``points`` [m] (K, 3)
            and ``goal`` [m] (3,).

    Returns:
        JSON-ready figures.
    """
    t_knots, q_knots = plan_knots(kin, q_start, plan, timing)
    t = sample_times(float(t_knots[-1]), rate, extra=t_knots)
    traj = through_waypoints(t_knots, q_knots, t)
    profile = profile_from_trajectory(robot, kin, traj, t_knots, q_knots)
    tip_speed, power = profile.tip_speed, profile.power
    dist = np.linalg.norm(profile.p_tool - plan.goal, axis=1)
    inside = np.flatnonzero(dist <= CAPTURE_TOLERANCE)
    tip = check_peak("peak tip speed", tip_speed, TIP_SPEED_LIMIT, "m/s", "table 1", rtol=TIP_SPEED_RTOL)
    power_check = check_peak("peak power", power, PEAK_POWER_LIMIT, "W", "table 1")
    if keep is not None:
        keep.update(t=t, q=traj.q, tip_speed=tip_speed, tau=profile.tau, points=plan.points, goal=plan.goal)
    return {
        "method": plan.method,
        "timing": timing,
        "points": plan.count,
        "duration_s": float(t[-1]),
        "peak_tip_speed_m_s": tip.peak[0],
        "tip_speed_ok": tip.passed,
        "peak_torque_Nm": float(np.max(np.abs(profile.tau))),
        "peak_torque_per_joint_Nm": np.max(np.abs(profile.tau), axis=0).tolist(),
        "peak_power_W": power_check.peak[0],
        "power_ok": power_check.passed,
        "capture_time_s": float(t[inside[0]]) if inside.size else None,
        "final_error_m": float(dist[-1]),
    }


def compare_planners(
    robot: Robot, q_start: np.ndarray, goal: np.ndarray, keep: dict[str, dict[str, Any]] | None = None
) -> list[dict[str, Any]]:
    """Linear and bisection (paper timing and speed-limited) against our smooth planner.

    Args:
        robot: the arm.
        q_start: start configuration [rad], shape (3,).
        goal: goal tool position [m] in the base frame, shape (3,).
        keep: when given, filled with label -> the motion's series (see :func:`motion_metrics`).

    Returns:
        One figure dictionary per (planner, timing), with a ``label``.
    """
    kin = ArmKinematics.from_model(robot.model)
    start = kin.tool_position(np.asarray(q_start, float))
    kin.inverse(goal, q_start)  # raises UnreachableError early when the goal is out of reach
    rows = []
    for plan in (linear_plan(start, goal, LINEAR_POINTS), bisection_plan(start, goal, BISECTION_TOL)):
        for timing in ("paper", "speed"):
            label = f"{plan.method}, {'1 s/point' if timing == 'paper' else '0.3 m/s'}"
            series: dict[str, Any] = {}
            rows.append({**motion_metrics(robot, kin, q_start, plan, timing, keep=series), "label": label})
            if keep is not None:
                keep[label] = series
    series = {}
    smooth = smooth_plan(start, goal, SMOOTH_SPEED_MARGIN * TIP_SPEED_LIMIT, rate=SMOOTH_RATE)
    rows.append({**motion_metrics(robot, kin, q_start, smooth, "plan", keep=series), "label": "smooth (ours)"})
    if keep is not None:
        keep["smooth (ours)"] = series
    return rows
