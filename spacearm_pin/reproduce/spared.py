"""The claim "the satellite can be spared": our min-rotation plan of the sec. 2.2 goal against the paper's plans.

The plan is the one ``plan --base floating --method min-rotation`` finds, stored as the
parameters of its joint path (:mod:`~spacearm_pin.reproduce.spared_plan`). Here the path is
rebuilt from them, timed to the joint and tip speed limits
(:func:`~spacearm_pin.motion.min_rotation_timing.path_duration`), flown with the default
satellite free (:func:`~spacearm_pin.motion.min_rotation_profile.fly`: the attitude integrated
in time from the joint motion, the torques of the free-floating inverse dynamics), swept for
contacts and checked against the joint ranges, rates and tip speed: every figure of the claim is
measured in this run. The paper's plans (sec. 2.2 quintic, the line and bisection timed to
0.3 m/s) are those of the fixed-base claim, on the same satellite.

Verdict: confirmed when ours turns the satellite by at most :data:`SHARE_OF_PAPER` of the
paper's sec. 2.2 motion, captures the goal within
:data:`~spacearm_pin.model.limits.CAPTURE_TOLERANCE`, touches nothing and stays within the
limits; refuted otherwise. Figures: the satellite's rotation over normalised time
(:data:`ROTATION_FIGURE`) and the disturbance map with our path (:data:`MAP_FIGURE`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..model.limits import CAPTURE_TOLERANCE, TIP_SPEED_LIMIT, TIP_SPEED_RTOL

#: The claim's id.
CLAIM_ID = "spared"
#: Ours must turn the satellite by at most this share of the paper's sec. 2.2 motion (the issue's target).
SHARE_OF_PAPER = 0.1
#: Rows per second at which our plan is timed and flown (an 863 s motion: 17 261 rows; its 40 loops
#: take 21.6 s each, over 400 rows apiece). At 20 Hz the satellite's attitude is a Magnus quadrature
#: on the rows (``magnus.magnus_attitudes`` vouches for it); at 10 Hz its estimate failed and
#: ``solve_ivp`` took 4.5 s of CPU against 1.9 s, for the same rotation to 2.5e-7 rad (40 Hz: 5e-10).
SPARED_RATE = 20.0
#: The paper's plans compared (names of the fixed-base check's motions).
PAPER_PLANS = ("sec. 2.2 quintic", "linear, 0.3 m/s", "bisection, 0.3 m/s")
#: Figures.
ROTATION_FIGURE, MAP_FIGURE = "spared_rotation.png", "spared_disturbance_map.png"
#: Animation frames of our plan's 3-D scene (played faster than real time).
SCENE_FRAMES = 600
#: Slack [rad, rad/s] of the joint range and rate checks on the flown rows (the rows' rounding).
LIMIT_SLACK = 1e-9


def spared_flight(plan, folder: Path) -> dict[str, Any]:
    """Time, fly and check the stored path; draw the disturbance map with it (one part of the reproduction).

    Args:
        plan: the rebuilt :class:`~spacearm_pin.motion.min_rotation.MinRotationPath`.
        folder: where :data:`MAP_FIGURE` is written.

    Returns:
        ``numbers`` (JSON-ready: the flown plan's summary, ``captured``, ``contact``, the limit
        checks) and ``series`` (``t`` [s] (N,), ``q`` [rad] (N, 3), ``base_pose`` (N, 7),
        ``rotation_rad`` (N,)), for the claim, its figure and its 3-D scene.
    """
    from ..model.collision import load_collision_model
    from ..model.floating import load_floating_robot
    from ..model.robot import load_robot
    from ..motion.contacts import check_motion
    from ..motion.floating_motion import rotation_angle
    from ..motion.min_rotation_profile import fly
    from ..motion.min_rotation_timing import path_duration, timed_path
    from .run import INVERSE_TARGET
    from .spared_figures import plot_disturbance_map

    floating = load_floating_robot(with_visuals=False)
    arm = load_robot(with_visuals=False)
    motion = timed_path(plan, path_duration(floating, plan), rate=SPARED_RATE)
    flown = fly(floating, motion, INVERSE_TARGET)
    collision = load_collision_model(arm.path, arm.model)
    assert collision is not None  # the arm's URDF has its collision geometry
    first = check_motion(collision, motion.t, motion.q).first
    lower, upper, _ = floating.joint_ranges()
    rates = np.asarray(floating.model.velocityLimit[6:], float)
    columns = flown.columns
    base = flown.table[:, columns.index("base_x") : columns.index("base_qw") + 1]
    angles = rotation_angle(base[:, 3:7])
    numbers = {
        **flown.summary(),
        "rows": len(motion.t), "rate_hz": SPARED_RATE,
        "captured": flown.miss_m <= CAPTURE_TOLERANCE,
        "contact": None if first is None else first.to_dict(),
        "within_joint_ranges": bool(np.all((motion.q >= lower - LIMIT_SLACK) & (motion.q <= upper + LIMIT_SLACK))),
        "largest_joint_rate_share": float(np.max(np.abs(motion.qd) / rates)),
        "tip_speed_ok": flown.peak_tip_speed <= TIP_SPEED_LIMIT * (1 + TIP_SPEED_RTOL),
    }  # fmt: skip
    plot_disturbance_map(floating, motion.q, folder / MAP_FIGURE)
    return {"numbers": numbers, "series": {"t": motion.t, "q": motion.q, "base_pose": base, "rotation_rad": angles}}


def spared_claim(
    claims: list,
    motions: list[dict[str, Any]],
    folder: Path,
    flight: dict[str, Any],
    fixed: dict[str, Any],
    rotations: dict[str, tuple[np.ndarray, np.ndarray]],
    paper_torques: dict[str, list[float]],
    generator: dict[str, Any],
) -> dict[str, Any]:
    """Add the claim, draw :data:`ROTATION_FIGURE` and add our plan's 3-D scene to ``motions``.

    Args:
        claims: appended to, one :class:`~spacearm_pin.reproduce.run.Claim`.
        motions: appended to, our plan's 3-D motion (satellite free).
        folder: where the figure is written.
        flight: :func:`spared_flight`'s result.
        fixed: the fixed-base check's results (``default``: per motion ``max_rotation_rad``, ``miss_m``).
        rotations: per paper plan, its times [s] (N,) and the satellite's rotation [rad] (N,) on the
            default satellite (the fixed-base check's own series).
        paper_torques: per paper plan, the peak torque of each joint [N m] of its fixed-base plan.
        generator: what produced the stored plan (the file's ``generator``), for the report.

    Returns:
        The claim's numbers, JSON-ready.
    """
    from .run import CONFIRMED, INVERSE_TARGET, REFUTED, Claim
    from .spared_figures import plot_spared_rotation

    ours = flight["numbers"]
    paper = {
        name: {
            "largest_rotation_deg": float(np.degrees(fixed["default"][name]["max_rotation_rad"])),
            "miss_m": fixed["default"][name]["miss_m"],
            "peak_torques": paper_torques[name],
        }
        for name in PAPER_PLANS
    }
    bound = SHARE_OF_PAPER * paper[PAPER_PLANS[0]]["largest_rotation_deg"]
    limits_ok = ours["within_joint_ranges"] and ours["largest_joint_rate_share"] <= 1.0 + LIMIT_SLACK
    limits_ok = limits_ok and ours["tip_speed_ok"]
    spared = ours["largest_rotation_deg"] <= bound and ours["captured"] and ours["contact"] is None and limits_ok
    numbers = {"ours": ours, "paper": paper, "bound_deg": bound, "share_of_paper": SHARE_OF_PAPER,
               "plan_file_generator": generator}  # fmt: skip
    series = flight["series"]
    plot_spared_rotation(
        {name: rotations[name] for name in PAPER_PLANS}, paper, (series["t"], series["rotation_rad"]), ours, bound,
        folder / ROTATION_FIGURE,
    )  # fmt: skip
    parts = "; ".join(
        f"{name}: {p['largest_rotation_deg']:.3g} deg, miss {p['miss_m'] * 1e3:.3g} mm, peak torques "
        f"{', '.join(f'{x:.4g}' for x in p['peak_torques'])} N m"
        for name, p in paper.items()
    )
    contact = ours["contact"]
    touches = "touches nothing (swept to 0.1 mm)" if contact is None else (
        f"{contact['links'][0]} touches {contact['links'][1]} at {contact['t_s']:.4g} s")  # fmt: skip
    claims.append(
        Claim(
            CLAIM_ID, "toolkit", "the satellite can be spared: a joint path to the sec. 2.2 goal that turns the "
            "satellite by at most a tenth of the paper's sec. 2.2 motion, captures the goal and touches nothing",
            CONFIRMED if spared else REFUTED,
            f"our min-rotation plan (the stored path of `plan --base floating --method min-rotation --goal "
            f"{','.join(f'{x:g}' for x in INVERSE_TARGET)}`, rebuilt, timed and flown here with the default satellite "
            f"free): the satellite turns by at most {ours['largest_rotation_deg']:.3g} deg (bound "
            f"{bound:.3g} deg, a tenth of the sec. 2.2 motion's) and ends {ours['final_rotation_deg']:.3g} deg "
            f"from its start; the tool misses the goal by {ours['miss_m'] * 1e3:.3g} mm "
            f"({'inside' if ours['captured'] else 'outside'} +-{CAPTURE_TOLERANCE * 1e3:g} mm); it {touches}; "
            f"{ours['duration_s']:.4g} s of motion, peak torques "
            f"{', '.join(f'{x:.3g}' for x in ours['peak_torques'])} N m, peak power {ours['peak_power_w']:.3g} W, "
            f"peak tip speed {ours['peak_tip_speed_m_s']:.3g} m/s, "
            f"{'within' if limits_ok else 'NOT within'} the joint ranges, rates and tip speed. The paper's plans "
            f"on the same satellite (their fixed-base torques): {parts}",
            figures=[ROTATION_FIGURE, MAP_FIGURE], numbers=numbers,
        )
    )  # fmt: skip
    motions.append({
        "claim": CLAIM_ID, "title": f"our min-rotation plan with the satellite free: it turns at most "
        f"{ours['largest_rotation_deg']:.3g} deg, the tool misses the target by {ours['miss_m'] * 1e3:.3g} mm "
        f"({ours['duration_s']:.4g} s, played faster)", "t": series["t"], "q": series["q"],
        "target": INVERSE_TARGET, "base_pose": series["base_pose"], "frames": SCENE_FRAMES,
    })  # fmt: skip
    return numbers
