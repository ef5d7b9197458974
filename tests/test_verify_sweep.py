"""Every robot of the installed example-robot-data: a correct model passes, with and without gravity.

Two correct models per robot: the built-in Lagrange-Euler model (read with yourdfpy) and a
per-state wrapper of Pinocchio's own ``rnea`` (the reference itself, so any failure is the
harness crying wolf). Large robots get fewer random states (the probes come on top). Run the
same sweep at larger sizes with ``python tools/bench.py --only sweep``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import EARTH_GRAVITY, DynamicsModel, SpacearmError, UrdfError, load_robot, verify_dynamics
from spacearm_pin.model.robots import robot_names, robot_urdfs
from spacearm_pin.verify.builtin import builtin_model

from .cases import SEED

#: Random states per robot in CI: small robots, and robots above LARGE_NV DOF.
SAMPLES, SAMPLES_LARGE, LARGE_NV = 12, 4, 20


def _unique_robots() -> list[str]:
    seen: dict[object, str] = {}
    for name in robot_names():
        seen.setdefault(robot_urdfs()[name], name)
    return sorted(seen.values())


ROBOTS = _unique_robots()
#: The robots whose check takes longest (tiago_dual 101 DOF 25 s, tiago 9 s, g1 with hands 8 s on 2
#: cores), and the large ones of a family another of which stays (3.4-7.5 s each: talos_reduced,
#: romeo_laas_small, simple_humanoid, icub_reduced, centauro, pr2 stay): in ``pytest -m slow``, the
#: suite's default run checks the others (50 s less).
SLOWEST = (
    "tiago_dual", "tiago", "g1_29dof_with_hand_rev_1_0", "talos_full_v2", "talos_full_v2_box", "talos_reduced_box",
    "talos_reduced_corrected", "romeo", "romeo_small", "simple_humanoid_classical", "human", "tiago_pro",
    "alex_psyonic_hands",
)  # fmt: skip


def rnea_model(robot) -> DynamicsModel:
    """Pinocchio's RNEA as a user would wrap it: f(q, qd, qdd) on angle coordinates, per state."""
    model, data = robot.model, robot.model.createData()
    single = [(j.idx_q, j.idx_v) for j in model.joints[1:] if j.nq == 1]
    pairs = [(j.idx_q, j.idx_v) for j in model.joints[1:] if j.nq == 2]
    q1, v1 = (np.array(x, dtype=int) for x in zip(*single, strict=True)) if single else (np.zeros(0, int),) * 2
    q2, v2 = (np.array(x, dtype=int) for x in zip(*pairs, strict=True)) if pairs else (np.zeros(0, int),) * 2

    def tau(q, v, a):
        x = np.empty(model.nq)
        x[q1], x[q2], x[q2 + 1] = q[v1], np.cos(q[v2]), np.sin(q[v2])
        return pin.rnea(model, data, x, v, a)

    return DynamicsModel("rnea wrapper", model.nv, tau=tau)


def _why(report) -> str:
    worst = report.worst
    bad = [(c.name, c.detail) for c in report.structural if c.passed is False]
    return (
        f"seed {report.states.seed}: worst joint {worst.joint} {worst.worst_part} "
        f"{worst.parts[worst.worst_part].max_rel:.3g} at state {worst.parts[worst.worst_part].state}; {bad}"
    )


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOWEST else n for n in ROBOTS]
)
def test_correct_models_pass_on_every_robot(name):
    path = robot_urdfs()[name]
    try:
        load_robot(path, with_visuals=False)
    except UrdfError as exc:  # a URDF without any joint: an input error, one line
        assert "no <joint>" in str(exc) and "\n" not in str(exc)
        return
    for gravity in (None, EARTH_GRAVITY):
        robot = load_robot(path, gravity=gravity, with_visuals=False)
        if robot.model.nv == 0:  # only fixed joints: nothing to verify, one line
            with pytest.raises(SpacearmError, match="no moving joint"):
                verify_dynamics(rnea_model(robot), path, samples=2)
            return
        samples = SAMPLES if robot.model.nv <= LARGE_NV else SAMPLES_LARGE
        for model in (builtin_model("lagrange-euler", robot), rnea_model(robot)):
            report = verify_dynamics(model, path, samples=samples, seed=SEED % 1000, gravity=gravity)
            assert report.passed, f"{name} {model.name} gravity {gravity}: {_why(report)}"
            assert all(c.passed is not False for c in report.structural)
            assert report.base == "fixed (root link welded to the world)"


def test_the_sweep_covers_all_sizes():
    """Robots from no moving joint to over 100 DOF are in the sweep; none is silently dropped."""
    sizes = []
    for name in ROBOTS:
        try:
            sizes.append(load_robot(robot_urdfs()[name], with_visuals=False).model.nv)
        except UrdfError:
            sizes.append(-1)
    assert len(ROBOTS) > 60 and 0 in sizes and 1 < min(s for s in sizes if s > 0) < 4 and max(sizes) > 100
