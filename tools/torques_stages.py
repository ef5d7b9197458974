"""Where the CPU time of ``spacearm torques`` goes, stage by stage, against the bare RNEA loop.

Usage: ``python tools/torques_stages.py [--repeat 5]``. The benchmark's profile (``tools/bench.py
--only torques``: 60 s, 4 waypoints, 1 kHz, 60 001 rows) run in this process stage by stage, as
``cmd_torques`` runs it: the toolkit's imports, the robot, its collision model, the plan, the
profile's rows (trajectory, batched RNEA, kinematics, peaks), the contact sweep, the CSV's
formatting and writing; then a bare Python loop of ``pinocchio.rnea`` over as many states. CPU
time (``time.process_time``, every thread), the least of ``--repeat`` passes: on a loaded machine
wall times say what the other processes left, CPU times what the work costs.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

WAYPOINTS = "t,x,y,z\n0,2.5,0.0,0.3\n20,2.0,0.8,0.6\n40,2.2,-0.5,1.0\n60,2.2,0.3,0.2\n"


def main() -> None:
    """Run the stages and print their CPU times."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="passes (the least CPU time of each stage is kept)")
    parser.add_argument("--jobs", type=int, default=2, help="threads of the batched RNEA (torques: cores, at most 4)")
    args = parser.parse_args()
    start = time.process_time()
    import numpy as np
    import pinocchio as pin

    base = time.process_time()
    from spacearm_pin.cli import build_parser
    from spacearm_pin.cli.common import motion_robot
    from spacearm_pin.csv_table import CsvTableWriter
    from spacearm_pin.finite import quiet_floating_point
    from spacearm_pin.model.collision import load_collision_model
    from spacearm_pin.model.limits import TIP_SPEED_LIMIT
    from spacearm_pin.motion.contacts import ContactSweep
    from spacearm_pin.motion.profiles import plan_profile, read_waypoints

    imports = time.process_time() - base
    folder = Path(tempfile.mkdtemp())
    (folder / "w.csv").write_text(WAYPOINTS)
    stages: dict[str, list[float]] = {}

    def tick(name: str, since: float) -> float:
        now = time.process_time()
        stages.setdefault(name, []).append(now - since)
        return now

    for _ in range(args.repeat):
        t = time.process_time()
        options = build_parser().parse_args(["torques", str(folder / "w.csv"), "--out", str(folder / "p.csv")])
        robot = motion_robot(options)
        t = tick("robot", t)
        collision = load_collision_model(robot.path, robot.model)
        assert collision is not None  # the arm's URDF has its collision geometry
        t = tick("collision model", t)
        waypoints = read_waypoints(options.waypoints, robot.joint_names, robot.model.nv)
        with quiet_floating_point():
            plan = plan_profile(waypoints, robot, rate=1000, speed=TIP_SPEED_LIMIT, jobs=args.jobs)
            t = tick("plan (and its probes)", t)
            blocks = list(plan.blocks())
            t = tick("profile rows", t)
        sweep = ContactSweep(collision)
        columns = [plan.columns.index(f"q{k + 1}") for k in range(robot.model.nv)]
        for block in blocks:
            sweep.feed(block[:, 0], block[:, columns])
        t = tick("contact sweep", t)
        with open(folder / "p.tmp", "wb", buffering=1 << 20) as handle:
            writer = CsvTableWriter(handle, plan.columns)
            for block in blocks:
                writer.write(block)
        os.replace(folder / "p.tmp", folder / "p.csv")
        tick("CSV formatting, writing", t)
    rows = len(plan.t)
    data = robot.model.createData()
    gen = np.random.default_rng(0)
    q, v, a = (gen.uniform(-1, 1, size=(rows, robot.model.nv)) for _ in range(3))
    loops = []
    for _ in range(args.repeat):
        t = time.process_time()
        for i in range(rows):
            pin.rnea(robot.model, data, q[i], v[i], a[i])
        loops.append(time.process_time() - t)
    print(f"numpy and Pinocchio imported: {base - start:.3f} s of CPU; the toolkit's imports: {imports:.3f} s")
    total = imports
    for name, times in stages.items():
        total += min(times)
        print(f"{name:24s} {min(times) * 1e3:7.1f} ms")
    print(f"sum of the toolkit's stages and imports: {total:.3f} s; the bare RNEA loop over {rows} states: "
          f"{min(loops):.3f} s (CPU, least of {args.repeat})")  # fmt: skip


if __name__ == "__main__":
    main()
