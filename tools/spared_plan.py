"""Write the reproduction's stored min-rotation plan of the sec. 2.2 goal (``spacearm_pin/reproduce/data/``).

Runs the optimiser exactly as ``spacearm plan --base floating --method min-rotation --goal
2.0,0.8,0.9`` does (the default satellite, the start at the middle of the joint ranges, the arm's
collision model, ``motion/min_rotation_waypoints.py``'s ``MIN_ROTATION_SETTINGS``) and writes the found
path's parameters (start and final joints, interior control points, gait) with what produced
them. ``spacearm reproduce`` rebuilds, times, flies and scores the path from them (it trusts
nothing else in the file).

Usage: ``python tools/spared_plan.py [--out FILE.json]`` (about a minute on two cores).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _commit() -> str | None:
    """The source tree's git commit (with ``+dirty`` for local changes), or ``None`` outside a checkout."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True)  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def spared_plan(out: Path) -> dict:
    """Plan the sec. 2.2 goal with ``plan``'s settings and write the stored plan to ``out``; return the document."""
    import spacearm_pin
    from spacearm_pin.atomic import write_text_atomic
    from spacearm_pin.finite import quiet_floating_point
    from spacearm_pin.model.collision import load_collision_model
    from spacearm_pin.model.floating import load_floating_robot
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.motion.min_rotation import min_rotation_path
    from spacearm_pin.motion.min_rotation_waypoints import planner_settings
    from spacearm_pin.reproduce.run import INVERSE_TARGET
    from spacearm_pin.reproduce.spared_plan import path_parameters, plan_document
    from spacearm_pin.text import json_text

    robot, arm = load_floating_robot(with_visuals=False), load_robot(with_visuals=False)
    collision = load_collision_model(arm.path, arm.model)
    lower, upper, _ = robot.joint_ranges()
    q0 = np.where(np.isfinite(lower + upper), 0.5 * (lower + upper), 0.0)  # plan's default start
    began, began_cpu = time.perf_counter(), time.process_time()
    with quiet_floating_point():
        settings, collision = planner_settings(robot, collision)  # plan's own
        found = min_rotation_path(robot, INVERSE_TARGET, q0, collision=collision, **settings)
    goal = ",".join(f"{x:g}" for x in INVERSE_TARGET)
    document = plan_document(
        path_parameters(found), INVERSE_TARGET, robot.satellite.to_dict(), robot.tool_frame,
        generator={
            "tool": "tools/spared_plan.py", "spacearm_pin_version": spacearm_pin.__version__, "git_commit": _commit(),
            "equivalent_command": f"spacearm plan --base floating --method min-rotation --goal {goal}",
            "settings": settings, "planning_s": time.perf_counter() - began,
            "planning_cpu_s": time.process_time() - began_cpu,
        },
        planner={  # the optimiser's own figures, for information: the reproduction re-flies and re-scores
            "largest_rotation_deg": float(np.degrees(found.largest_rad)),
            "final_rotation_deg": float(np.degrees(found.final_rad)), "miss_m": found.miss_m,
        },
    )  # fmt: skip
    write_text_atomic(out, json_text(document) + "\n")
    return document


def main(argv: list[str] | None = None) -> int:
    """Command line: ``--out`` (default the package's stored plan)."""
    from spacearm_pin.reproduce.spared_plan import PLAN_FILE

    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--out", type=Path, default=PLAN_FILE, help=f"the JSON file (default {PLAN_FILE})")
    args = parser.parse_args(argv)
    document = spared_plan(args.out)
    planner = document["planner"]
    print(
        f"{args.out}: largest rotation {planner['largest_rotation_deg']:.4g} deg, final "
        f"{planner['final_rotation_deg']:.4g} deg, miss {planner['miss_m'] * 1e3:.3g} mm (the optimiser's samples), "
        f"planned in {document['generator']['planning_s']:.3g} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
