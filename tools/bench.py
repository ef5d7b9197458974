"""Benchmarks of spacearm_pin, as ratios against a bare ``pinocchio.rnea`` loop in the same run.

Machines are noisy and absolute times are not comparable between them, so every figure is a
ratio to the wall time of a plain Python loop of ``pinocchio.rnea`` over as many states,
measured in the same run (best of ``--repeat`` runs for both sides).

Usage: ``python tools/bench.py [--samples N] [--repeat R] [--only NAME ...]``; the sweep of
``verify`` over every robot of example-robot-data (minutes) runs only when named:
``python tools/bench.py --only sweep [--sweep-samples 200]``; ``spacearm sweep``'s scaling on Dask
workers likewise: ``python tools/bench.py --only sweep-scaling [--scaling-samples 200]``; the
min-rotation planner likewise: ``python tools/bench.py --only plan`` (and its best against the
number of loops of its gait, minutes: ``--only plan-loops``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np
import pinocchio as pin

from spacearm_pin import find_robot_urdf, load_robot

#: Issue targets: whole-process ``verify --model closed-form`` against the bare RNEA loop.
VERIFY_TARGET, VERIFY_GOAL_JOBS2 = 2.5, 1.5


def rnea_loop_seconds(model: pin.Model, samples: int, seed: int = 0) -> float:
    """Wall time [s] of a bare Python loop of ``pinocchio.rnea`` over ``samples`` states."""
    data = model.createData()
    gen = np.random.default_rng(seed)
    q = gen.uniform(-1.5, 1.5, size=(samples, model.nq))
    v = gen.normal(size=(samples, model.nv))
    a = gen.normal(size=(samples, model.nv))
    start = time.perf_counter()
    for i in range(samples):
        pin.rnea(model, data, q[i], v[i], a[i])
    return time.perf_counter() - start


def _environment() -> dict[str, str]:
    """The processes' environment: with Python's bytecode cache, as an installed package runs.

    With ``PYTHONDONTWRITEBYTECODE`` set (as on some build machines) every start compiles the
    toolkit's modules from source, 30-40 ms that an installation (whose ``__pycache__`` is
    written on first use) does not pay, while the baselines' numpy and Pinocchio come
    precompiled by pip.
    """
    import os

    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def process_seconds(argv: list[str]) -> float:
    """Wall time [s] of a whole process (``python -m spacearm_pin ARGV``), output discarded."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "spacearm_pin", *argv], stdout=subprocess.DEVNULL, check=False, env=_environment()
    )
    return time.perf_counter() - start


def best(fn, repeat: int) -> float:
    """The shortest of ``repeat`` timings of ``fn()`` [s]."""
    return min(fn() for _ in range(repeat))


def bench_verify(samples: int, repeat: int) -> list[str]:
    """Whole-process ``verify --model closed-form`` against a bare RNEA loop over as many states."""
    model = load_robot(with_visuals=False).model
    base = best(lambda: rnea_loop_seconds(model, samples), repeat)
    lines = [f"baseline: bare pinocchio.rnea loop over {samples} states of the arm: {base:.3f} s"]
    for jobs, target in ((1, VERIFY_TARGET), (2, VERIFY_GOAL_JOBS2)):
        argv = ["verify", "--model", "closed-form", "--samples", str(samples), "--jobs", str(jobs)]
        t = best(lambda argv=argv: process_seconds(argv), repeat)
        lines.append(
            f"verify closed-form --samples {samples} --jobs {jobs}: whole process {t:.3f} s = "
            f"{t / base:.2f}x the RNEA loop (target {target}x)"
        )
    return lines


def bench_lagrange_euler(robot: str, samples: int, repeat: int) -> list[str]:
    """Lagrange-Euler per state on ``robot`` against the bare RNEA loop."""
    from spacearm_pin.dynamics.lagrange_euler import LagrangeEuler

    path = find_robot_urdf(robot)
    model = load_robot(path, with_visuals=False).model
    le = LagrangeEuler(path, joint_names=list(model.names)[1:])
    gen = np.random.default_rng(0)
    q, v, a = (gen.uniform(-1, 1, size=(samples, model.nv)) for _ in range(3))
    base = best(lambda: rnea_loop_seconds(model, samples), repeat)

    def run() -> float:
        start = time.perf_counter()
        for lo in range(0, samples, 5000):
            le.inverse_dynamics(q[lo : lo + 5000], v[lo : lo + 5000], a[lo : lo + 5000])
        return time.perf_counter() - start

    t = best(run, repeat)
    return [
        f"lagrange-euler on {robot} ({model.nv} DOF), batches of 5000: {1e6 * t / samples:.2f} us/state, "
        f"RNEA loop {1e6 * base / samples:.2f} us/state: ratio {t / base:.2f}x"
    ]


#: Issue targets of the sweep over every robot of example-robot-data: total and per robot [s].
SWEEP_TOTAL_TARGET, SWEEP_ROBOT_TARGET = 600.0, 60.0


def bench_sweep(samples: int, model_name: str = "lagrange-euler") -> list[str]:
    """``verify`` of a built-in model on every robot of example-robot-data (each URDF once), in process.

    Per robot: wall time, and per state (random plus probes) against a bare ``pinocchio.rnea`` loop
    over as many states of the same robot.
    """
    from spacearm_pin.exceptions import SpacearmError
    from spacearm_pin.model.robots import robot_names, robot_urdfs
    from spacearm_pin.verify.builtin import builtin_model
    from spacearm_pin.verify.harness import verify_dynamics

    unique: dict[object, str] = {}
    for name in robot_names():
        unique.setdefault(robot_urdfs()[name], name)
    rows, total, worst = [], 0.0, ("", 0.0)
    for path, name in sorted(unique.items(), key=lambda item: item[1]):
        try:
            robot = load_robot(path, with_visuals=False)
        except SpacearmError:
            continue
        if robot.model.nv == 0:
            continue
        start = time.perf_counter()
        report = verify_dynamics(builtin_model(model_name, robot), robot, samples=samples)
        seconds = time.perf_counter() - start
        states = len(report.states)
        base = rnea_loop_seconds(robot.model, states)
        total += seconds
        worst = max(worst, (name, seconds), key=lambda x: x[1])
        rows.append(
            f"  {name:30s} nv {robot.model.nv:3d}  {'pass' if report.passed else 'FAIL'}  {seconds:6.2f} s  "
            f"{1e6 * seconds / states:9.0f} us/state  rnea {1e6 * base / states:5.1f} us/state"
        )
    return [
        f"sweep: {model_name} --samples {samples} on {len(rows)} robots of example-robot-data: total {total:.1f} s "
        f"(target {SWEEP_TOTAL_TARGET:g} s), slowest {worst[0]} {worst[1]:.1f} s (target {SWEEP_ROBOT_TARGET:g} s)",
        *rows,
    ]


BARE_RNEA_SCRIPT = """
import sys, numpy as np, pinocchio as pin
model = pin.buildModelFromUrdf(sys.argv[1]); data = model.createData()
n = int(sys.argv[2]); gen = np.random.default_rng(0)
q, v, a = (gen.uniform(-1, 1, size=(n, 3)) for _ in range(3))
for i in range(n):
    pin.rnea(model, data, q[i], v[i], a[i])
"""

BARE_SIM_SCRIPT = """
import sys, numpy as np, pinocchio as pin
from scipy.integrate import solve_ivp
model = pin.buildModelFromUrdf(sys.argv[1]); data = model.createData()
model.gravity = pin.Motion.Zero()
tau = np.array([1.0, 0.5, 0.2])
def rhs(t, y):
    return np.concatenate([y[3:], pin.aba(model, data, y[:3], y[3:], tau)])
sol = solve_ivp(rhs, (0.0, 5.0), np.zeros(6), t_eval=np.arange(51) * 0.1, rtol=1e-9, atol=1e-11)
"""

#: Issue targets: ``spacearm torques`` against a whole process running the bare RNEA loop (issue 21),
#: ``simulate`` against a whole process of bare ``solve_ivp``; peak memory [MB] of a 1-hour profile;
#: ``torques --base floating`` against the fixed base, wall time (issue 21).
TORQUES_TARGET, SIMULATE_TARGET, STREAM_RSS_TARGET_MB, FLOATING_TORQUES_TARGET = 1.0, 1.2, 300.0, 2.0

#: The least a process writing the fixed-base profile's table must do: import numpy and Pinocchio,
#: the batched RNEA over the states, the table of 18 columns in the same exact format (orjson's
#: shortest round-trip numbers serialised flat, every 18th comma a line end: one process), the file.
#: A reference point for ``torques``.
FLOOR_SCRIPT = """
import sys, numpy as np, pinocchio as pin, orjson
model = pin.buildModelFromUrdf(sys.argv[1]); data = model.createData()
n = int(sys.argv[2]); gen = np.random.default_rng(0)
q, v, a = (gen.uniform(-1, 1, size=(n, 3)) for _ in range(3))
tau = np.empty((3, n))
pin.rneaInParallel(2, pin.ModelPool(model, 2), q.T.copy(), v.T.copy(), a.T.copy(), tau)
table = np.column_stack([np.arange(n) * 1e-3, q, v, a, tau.T, gen.uniform(-1, 1, size=(n, 5))])
text = bytearray(orjson.dumps(table.reshape(-1), option=orjson.OPT_SERIALIZE_NUMPY))
chars = np.frombuffer(text, dtype=np.uint8)
chars[np.flatnonzero(chars == 44)[17::18]] = 10
with open(sys.argv[3], "wb") as out:
    out.write(memoryview(text)[1:-1])
"""
#: Waypoints of the other robots' benchmark (Cartesian: the IK is part of the cost).
ROBOT_WAYPOINTS = "t,x,y,z\n0,0.4,0.1,0.4\n20,0.3,-0.3,0.5\n40,0.5,0.2,0.25\n60,0.35,0.0,0.6\n"

BARE_RNEA_ANY_SCRIPT = """
import sys, numpy as np, pinocchio as pin
model = pin.buildModelFromUrdf(sys.argv[1]); data = model.createData()
n = int(sys.argv[2])
gen = np.random.default_rng(0)
q, v, a = (gen.uniform(-1, 1, size=(n, model.nv)) for _ in range(3))
for i in range(n):
    pin.rnea(model, data, q[i], v[i], a[i])
"""


def script_seconds(script: str, *args: str) -> float:
    """Wall time [s] of ``python -c SCRIPT ARGS``."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", script, *args], check=True, env=_environment())
    return time.perf_counter() - start


def _script_cpu(script: str, *args: str) -> float:
    """CPU time [s] (user + system) of ``python -c SCRIPT ARGS``."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    script_seconds(script, *args)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _peak_rss_mb(argv: list[str]) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [MB] of a whole ``spacearm`` process."""
    import resource

    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "spacearm_pin", *argv], stdout=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - start
    return wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0


def bench_torques(repeat: int) -> list[str]:
    """Whole-process ``torques`` (60 s at 1 kHz) against a whole process running the bare RNEA loop.

    Also UR5 and xarm7 (7 DOF) with Cartesian waypoints (numerical IK included), and the time
    and peak memory of 10 minutes and of 1 hour at 1 kHz (streamed; time linear in length).
    """
    import tempfile
    from pathlib import Path

    from spacearm_pin import default_urdf_path

    folder = Path(tempfile.mkdtemp())
    waypoints = folder / "w.csv"
    waypoints.write_text("t,x,y,z\n0,2.5,0.0,0.3\n20,2.0,0.8,0.6\n40,2.2,-0.5,1.0\n60,2.2,0.3,0.2\n")
    samples = 60_001
    model = load_robot(with_visuals=False).model
    loop = best(lambda: rnea_loop_seconds(model, samples), repeat)
    bare = best(lambda: script_seconds(BARE_RNEA_SCRIPT, str(default_urdf_path()), str(samples)), repeat)
    argv = ["torques", str(waypoints), "--out", str(folder / "p.csv"), "--rate", "1000"]
    t = best(lambda: process_seconds(argv), repeat)
    floating = best(lambda: process_seconds([*argv, "--base", "floating"]), repeat)
    floor = best(
        lambda: script_seconds(FLOOR_SCRIPT, str(default_urdf_path()), str(samples), str(folder / "f.csv")), repeat
    )
    lines = [
        f"torques, 60 s, 4 waypoints, 1 kHz ({samples} rows): whole process {t:.3f} s = {t / bare:.2f}x a whole "
        f"process running the bare RNEA loop over as many states ({bare:.3f} s; target {TORQUES_TARGET}x); "
        f"{t / loop:.2f}x the loop alone ({loop:.3f} s)",
        f"a process that only imports, runs the batched RNEA and writes a table of that shape in the same format "
        f"(one process): {floor:.3f} s = {floor / bare:.2f}x the bare process",
        f"the same with --base floating (the satellite's reaction, the reduced torques): {floating:.3f} s = "
        f"{floating / t:.2f}x the fixed base (target {FLOATING_TORQUES_TARGET:g}x), {floating / bare:.2f}x the bare "
        "process",
    ]
    cpu_fixed = min(_wall_and_cpu(argv)[1] for _ in range(repeat))
    cpu_floating = min(_wall_and_cpu([*argv, "--base", "floating"])[1] for _ in range(repeat))
    lines.append(
        f"CPU time of the same processes: fixed base {cpu_fixed:.2f} s, --base floating {cpu_floating:.2f} s = "
        f"{cpu_floating / cpu_fixed:.2f}x (target 2x)"
    )
    cpu_bare = min(_script_cpu(BARE_RNEA_SCRIPT, str(default_urdf_path()), str(samples)) for _ in range(repeat))
    lines.append(
        f"CPU time of the bare RNEA process {cpu_bare:.3f} s: the fixed base's {cpu_fixed / cpu_bare:.2f}x "
        "(a loaded machine inflates wall times, CPU times less)"
    )
    robot_waypoints = folder / "r.csv"
    robot_waypoints.write_text(ROBOT_WAYPOINTS)
    for name in ("ur5", "xarm7"):
        urdf = str(find_robot_urdf(name))
        bare_r = best(lambda urdf=urdf: script_seconds(BARE_RNEA_ANY_SCRIPT, urdf, str(samples)), repeat)
        argv = [
            "torques",
            str(robot_waypoints),
            "--robot",
            name,
            "--out",
            str(folder / f"{name}.csv"),
            "--rate",
            "1000",
        ]
        t = best(lambda argv=argv: process_seconds(argv), repeat)
        lines.append(
            f"torques --robot {name}, Cartesian waypoints, 60 s at 1 kHz: whole process {t:.3f} s = {t / bare_r:.2f}x "
            f"a whole process running the bare RNEA loop on {name} ({bare_r:.3f} s)"
        )
    for minutes in (10, 60):
        long = folder / f"long{minutes}.csv"
        end = 60 * minutes
        long.write_text(
            f"t,x,y,z\n0,2.5,0.0,0.3\n{end / 3:g},2.0,0.8,0.6\n{2 * end / 3:g},2.2,-0.5,1.0\n{end},2.2,0.3,0.2\n"
        )
        wall, rss = _peak_rss_mb(["torques", str(long), "--out", str(folder / "long.csv"), "--rate", "1000"])
        rows = end * 1000 + 1
        lines.append(
            f"torques, {minutes} min at 1 kHz ({rows} rows, streamed): {wall:.1f} s "
            f"({wall / rows * 1e6:.2f} us a row), peak RSS of the processes so far {rss:.0f} MB "
            f"(target {STREAM_RSS_TARGET_MB:g} MB)"
        )
        (folder / "long.csv").unlink()
    return lines


def bench_simulate(repeat: int) -> list[str]:
    """Whole-process ``simulate`` (5 s) against a process of bare ``solve_ivp`` on ABA."""
    from spacearm_pin import default_urdf_path

    bare = best(lambda: script_seconds(BARE_SIM_SCRIPT, str(default_urdf_path())), repeat)
    t = best(lambda: process_seconds(["simulate", "--torque", "1,0.5,0.2", "--duration", "5", "--dt", "0.1"]), repeat)
    return [
        f"simulate 5 s: whole process {t:.3f} s = {t / bare:.2f}x a whole process of bare solve_ivp + ABA at the "
        f"same tolerances ({bare:.3f} s; target {SIMULATE_TARGET}x)"
    ]


BARE_FLOATING_SIM_SCRIPT = """
import sys, numpy as np, pinocchio as pin
from scipy.integrate import solve_ivp
model = pin.buildModelFromUrdf(sys.argv[1], pin.JointModelFreeFlyer()); data = model.createData()
model.gravity = pin.Motion.Zero()
tau = np.concatenate([np.zeros(6), [10.0, 2.0, 0.5]])
nq = model.nq
def rhs(t, y):
    q, v = y[:nq].copy(), y[nq:]
    q[3:7] /= np.linalg.norm(q[3:7])
    return np.concatenate([_rate(q, v), pin.aba(model, data, q, v, tau)])
def _rate(q, v):
    out = np.zeros(nq)
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    out[:3] = R @ v[:3]
    x, y_, z, w = q[3:7]; ox, oy, oz = v[3:6]
    out[3:7] = 0.5 * np.array([w*ox + y_*oz - z*oy, w*oy + z*ox - x*oz, w*oz + x*oy - y_*ox, -x*ox - y_*oy - z*oz])
    out[7:] = v[6:]
    return out
y0 = np.concatenate([pin.neutral(model), np.zeros(model.nv)])
solve_ivp(rhs, (0.0, 5.0), y0, t_eval=np.arange(51) * 0.1, rtol=1e-10, atol=1e-12)
"""

BARE_FLOATING_RNEA_SCRIPT = """
import sys, numpy as np, pinocchio as pin
model = pin.buildModelFromUrdf(sys.argv[1], pin.JointModelFreeFlyer()); data = model.createData()
n = int(sys.argv[2])
gen = np.random.default_rng(0)
q = gen.uniform(-1, 1, size=(n, model.nq))
q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
v, a = (gen.uniform(-1, 1, size=(n, model.nv)) for _ in range(2))
for i in range(n):
    pin.rnea(model, data, q[i], v[i], a[i])
"""

#: Issue targets of the floating base: ``simulate`` against bare ``solve_ivp`` on the free-flyer ABA,
#: ``verify --base floating`` against a bare loop of full-system RNEA.
FLOATING_SIMULATE_TARGET, FLOATING_VERIFY_TARGET = 1.3, 2.0


def bench_floating(repeat: int, samples: int = 100_000) -> list[str]:
    """``simulate --base floating`` (5 s) and ``verify --base floating`` (100 000 states) against bare loops."""
    from spacearm_pin import default_urdf_path
    from spacearm_pin.model.floating import load_floating_robot

    urdf = str(default_urdf_path())
    bare = best(lambda: script_seconds(BARE_FLOATING_SIM_SCRIPT, urdf), repeat)
    argv = ["simulate", "--torque", "10,2,0.5", "--duration", "5", "--dt", "0.1", "--base", "floating"]
    t = best(lambda: process_seconds(argv), repeat)
    model = load_floating_robot(with_visuals=False).model
    loop = best(lambda: rnea_loop_seconds(model, samples), repeat)
    argv = ["verify", "--model", "closed-form", "--base", "floating", "--samples", str(samples), "--no-structure"]
    v = best(lambda: process_seconds(argv), repeat)
    bare_v = best(lambda: script_seconds(BARE_FLOATING_RNEA_SCRIPT, urdf, str(samples)), repeat)
    from spacearm_pin.verify.builtin import builtin_model
    from spacearm_pin.verify.floating_reference import FloatingReference
    from spacearm_pin.verify.harness import verify_dynamics

    arm = load_robot(with_visuals=False)
    floating, closed_form = load_floating_robot(with_visuals=False), builtin_model("closed-form", arm)

    def in_process() -> float:
        start = time.perf_counter()
        reference = FloatingReference(floating, arm.model)
        verify_dynamics(closed_form, arm, samples=samples, reference=reference, structure=False, energy=False)
        return time.perf_counter() - start

    inside = best(in_process, repeat)
    return [
        f"simulate --base floating, 5 s: whole process {t:.3f} s = {t / bare:.2f}x a whole process of bare "
        f"solve_ivp on the free-flyer ABA at the same tolerances ({bare:.3f} s; target {FLOATING_SIMULATE_TARGET}x)",
        f"verify --base floating, {samples} states (no structural checks; target {FLOATING_VERIFY_TARGET}x): "
        f"in process {inside:.3f} s = {inside / loop:.2f}x a bare loop of full-system RNEA over as many states "
        f"({loop:.3f} s); "
        f"whole process {v:.3f} s = {v / bare_v:.2f}x a whole process running that loop ({bare_v:.3f} s), "
        f"{v / loop:.2f}x the loop alone",
    ]


def bench_sweep_scaling(samples: int = 200, repeat: int = 3) -> list[str]:
    """``spacearm sweep`` throughput: the sec. 2.2 floating profile, in one process, on 1 and 2 Dask workers.

    The sample is ``torques`` of the sec. 2.2 motion (the tool from the zero pose to (2.0, 0.8, 0.9) m
    in 10 s, 100 Hz) with the satellite free, its mass drawn (lognormal around 2500 kg). Throughput
    excludes the cluster's start-up: the workers import the toolkit before the clock starts. Each
    throughput is the best of ``repeat`` passes over the samples (the machine's noise is one-sided).
    """
    import tempfile
    from pathlib import Path

    from spacearm_pin.cli.sweep import prepare
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.motion.profiles import motion_kinematics
    from spacearm_pin.sweep.commands import run_chunk, run_sample
    from spacearm_pin.sweep.engine import DaskCluster, chunk_samples, run_chunks

    start = motion_kinematics(load_robot(with_visuals=False)).tool_position(np.zeros((1, 3)))[0]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        x, y, z = (float(v) for v in start)
        (folder / "sec22.csv").write_text(f"t,x,y,z\n0,{x!r},{y!r},{z!r}\n10,2.0,0.8,0.9\n")
        (folder / "spec.toml").write_text(
            f'command = "torques"\ndraws = {samples}\n[options]\nwaypoints = "sec22.csv"\nbase = "floating"\n'
            '[parameters]\n"satellite.mass" = {lognormal = [2500, 0.5], seed = 1}\n'
        )
        _, _, job, items, _ = prepare(folder / "spec.toml")
        indexed = list(enumerate(items))
        run_sample(job, *indexed[0])  # imports and first use off the clock, as for the workers
        serial: list = []

        def in_process() -> float:
            t0 = time.perf_counter()
            serial[:] = [run_sample(job, i, s) for i, s in indexed]
            return time.perf_counter() - t0

        alone = best(in_process, repeat)
        rates = {}
        for workers in (1, 2):
            rows: list = []
            with DaskCluster(workers=workers) as cluster:
                cluster.client.run(lambda: __import__("spacearm_pin.sweep.commands"))  # imports off the clock
                run_chunks(cluster, run_chunk, job, [indexed[:workers]], rows.extend)  # and one sample each

                def on_dask(rows: list = rows, workers: int = workers, cluster: DaskCluster = cluster) -> float:
                    rows.clear()
                    t0 = time.perf_counter()
                    run_chunks(cluster, run_chunk, job, chunk_samples(indexed, workers), rows.extend)
                    return time.perf_counter() - t0

                rates[workers] = samples / best(on_dask, repeat)
            same = sorted(rows, key=lambda r: r["sample"]) == serial
            assert same, "the Dask rows differ from the in-process ones"
    base = samples / alone
    return [
        f"sweep {samples} samples sec. 2.2 floating profile: in process {base:.2f} samples/s ({alone / samples:.3f} s "
        f"each); 1 Dask worker {rates[1]:.2f}/s ({rates[1] / base:.2f}x in process, target >= 0.9x); 2 workers "
        f"{rates[2]:.2f}/s ({rates[2] / rates[1]:.2f}x 1 worker, target >= 1.7x); rows identical",
    ]


#: Targets [s] of ``spacearm derive`` (whole process): the arm symbolic, ur5 with --numbers, the floating arm
#: (the reduced H*, c* on its satellite, symbolic in the arm's and the satellite's parameters).
DERIVE_TARGETS = {"arm": 5.0, "ur5 --numbers": 60.0, "floating arm": 60.0}


def bench_derive() -> list[str]:
    """Whole-process ``spacearm derive`` (derivation, check against Pinocchio, output) against its targets."""
    runs = {
        "arm": ["derive"],
        "ur5 --numbers": ["derive", "--robot", "ur5", "--numbers"],
        "floating arm": ["derive", "--base", "floating"],
    }
    lines = []
    for label, argv in runs.items():
        seconds = process_seconds(argv)
        lines.append(f"derive {label}: {seconds:.1f} s whole process (target <= {DERIVE_TARGETS[label]:g} s)")
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.symbolic.derive import check_against_pinocchio, derive

    robot = load_robot(with_visuals=False)
    derive(robot, check=False)  # yourdfpy and SymPy imported, caches warm
    start = time.perf_counter()
    result = derive(robot, check=False)
    middle = time.perf_counter()
    check_against_pinocchio(result, robot)
    end = time.perf_counter()
    lines.append(
        f"derive arm in process: derivation {middle - start:.2f} s, check against Pinocchio {end - middle:.2f} s"
    )
    return lines


def bench_contacts(repeat: int) -> list[str]:
    """The contact sweep: the arm over a 60 s motion at 1 kHz, and one evaluation of the Panda's pairs."""
    from spacearm_pin.model.collision import load_collision_model
    from spacearm_pin.motion.contacts import check_motion

    arm = load_robot(with_visuals=False)
    collision = load_collision_model(arm.path, arm.model)
    assert collision is not None  # the arm's URDF has its collision geometry
    t = np.linspace(0.0, 60.0, 60_001)
    q = np.stack([0.5 * np.sin(t / 5), 0.3 + 0.4 * np.sin(t / 7), -0.5 * np.sin(t / 3)], axis=1)
    counts: list[int] = []

    def timed(fn) -> float:
        start = time.perf_counter()
        fn()
        return time.perf_counter() - start

    sweep = best(lambda: timed(lambda: counts.append(check_motion(collision, t, q).evaluations)), repeat)
    panda = load_robot(find_robot_urdf("panda"), with_visuals=False)
    hulls = load_collision_model(panda.path, panda.model)
    assert hulls is not None
    zero = np.zeros(panda.model.nv)
    one = best(lambda: timed(lambda: hulls.distances(zero)), repeat)
    return [
        f"contacts: arm, 60 001 rows (60 s at 1 kHz, no contact): {sweep * 1e3:.3g} ms, {counts[-1]} distance "
        "evaluations",
        f"contacts: panda, one evaluation of its {hulls.pair_count} pairs (meshes as convex hulls): {one * 1e3:.3g} ms",
    ]


def _wall_and_cpu(argv: list[str]) -> tuple[float, float]:
    """Wall time [s] of a whole ``spacearm`` process and its CPU time [s] (user + system, its workers included).

    On a loaded machine the CPU time says what the work costs, the wall time what the other
    processes left of the cores.
    """
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = process_seconds(argv)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


#: Issue target: whole-process ``reproduce`` against a whole process running the bare RNEA loop over 60 000 states.
REPRODUCE_TARGET = 40.0


def bench_reproduce(repeat: int) -> list[str]:
    """Whole-process ``reproduce`` (its default parallel run, and ``--jobs 1``) against the bare RNEA process."""
    import shutil
    import tempfile
    from pathlib import Path

    from spacearm_pin import default_urdf_path

    folder = Path(tempfile.mkdtemp())
    samples = 60_000
    bare = best(lambda: script_seconds(BARE_RNEA_SCRIPT, str(default_urdf_path()), str(samples)), repeat)
    lines = []
    for extra in ([], ["--jobs", "1"]):
        argv = ["reproduce", "--out", str(folder / "rep"), *extra]
        timings = [_wall_and_cpu(argv) for _ in range(repeat)]
        t, cpu = min(w for w, _ in timings), min(c for _, c in timings)
        lines.append(
            f"reproduce {' '.join(extra) or '(one process per core)'}: whole process {t:.2f} s = {t / bare:.1f}x a "
            f"whole process running the bare RNEA loop over {samples} states ({bare:.3f} s; target "
            f"{REPRODUCE_TARGET:g}x); CPU time of the process and its workers {cpu:.1f} s"
        )
    shutil.rmtree(folder, ignore_errors=True)
    return lines


def bench_plan() -> list[str]:
    """``plan --base floating --method min-rotation`` of the sec. 2.2 goal (target: planning within 60 s)."""
    import json

    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", "plan", "--base", "floating", "--method", "min-rotation", "--goal",
         "2.0,0.8,0.9", "--json"], capture_output=True, text=True, check=False, env=_environment(),
    )  # fmt: skip
    whole = time.perf_counter() - start
    data = json.loads(done.stdout)
    return [
        f"plan --method min-rotation, sec. 2.2 goal: planning {data['planning_s']:.1f} s (CPU "
        f"{data['planning_cpu_s']:.1f} s; target <= 60 s), whole "
        f"process {whole:.1f} s; satellite largest rotation {data['largest_rotation_deg']:.3g} deg, final "
        f"{data['final_rotation_deg']:.3g} deg, miss {data['miss_m'] * 1e3:.3g} mm"
    ]


def bench_plan_loops() -> list[str]:
    """The min-rotation planner's best on the sec. 2.2 goal against the gait's number of loops (minutes)."""
    from spacearm_pin.model.collision import load_collision_model
    from spacearm_pin.model.floating import load_floating_robot
    from spacearm_pin.motion.min_rotation import min_rotation_path

    robot = load_floating_robot(with_visuals=False)
    collision = load_collision_model(robot.path, pin.buildModelFromUrdf(str(robot.path)))
    lines = []
    for loops in (0, 6, 9, 12, 16, 24, 32, 40):
        start = time.perf_counter()
        path = min_rotation_path(
            robot, np.array([2.0, 0.8, 0.9]), control_points=4, loops=loops, samples=max(40 * loops, 160),
            max_iterations=80, seeds=["straight, gait +" if loops else "straight"], collision=collision,
        )  # fmt: skip
        lines.append(
            f"min-rotation, {loops} loops: largest {np.degrees(path.largest_rad):.3g} deg, final "
            f"{np.degrees(path.final_rad):.3g} deg, miss {path.miss_m * 1e3:.3g} mm, "
            f"{time.perf_counter() - start:.0f} s"
        )
    return lines


def main() -> None:
    """Run the benchmarks asked for and print one line per figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=300_000)
    parser.add_argument("--repeat", type=int, default=3)
    names = [
        "verify", "lagrange-euler", "torques", "simulate", "floating", "reproduce", "derive", "contacts", "sweep",
        "sweep-scaling", "plan", "plan-loops",
    ]  # fmt: skip
    parser.add_argument("--only", nargs="*", choices=names, help="benchmarks to run (sweep only when named)")
    parser.add_argument("--sweep-samples", type=int, default=200, help="random states per robot of the sweep")
    parser.add_argument("--scaling-samples", type=int, default=200, help="samples of --only sweep-scaling")
    args = parser.parse_args()
    only = set(args.only or [n for n in names if n not in ("sweep", "sweep-scaling", "plan", "plan-loops")])
    process_seconds(["info"])  # writes the bytecode cache once: every measured start then reads it
    lines: list[str] = []
    if "verify" in only:
        lines += bench_verify(args.samples, args.repeat)
    if "lagrange-euler" in only:
        lines += bench_lagrange_euler("xarm7", min(args.samples, 20_000), args.repeat)
    if "torques" in only:
        lines += bench_torques(args.repeat)
    if "simulate" in only:
        lines += bench_simulate(args.repeat)
    if "floating" in only:
        lines += bench_floating(args.repeat)
    if "reproduce" in only:
        lines += bench_reproduce(args.repeat)
    if "derive" in only:
        lines += bench_derive()
    if "contacts" in only:
        lines += bench_contacts(args.repeat)
    if "sweep" in only:
        lines += bench_sweep(args.sweep_samples)
    if "sweep-scaling" in only:
        lines += bench_sweep_scaling(args.scaling_samples, args.repeat)
    if "plan" in only:
        lines += bench_plan()
    if "plan-loops" in only:
        lines += bench_plan_loops()
    print("\n".join(lines))


if __name__ == "__main__":
    main()
