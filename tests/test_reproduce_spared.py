"""The stored plan of the claim "the satellite can be spared": re-flown independently, and tampered with.

The joint path is rebuilt here from the file's numbers and the README's formula (a clamped cubic
B-spline through the start, the interior control points and the final joints, plus the gait
``w(s) (a sin(2πLs) + b cos(2πLs))``, ``w = 1 - cos⁸(πs)``), not with the planner's code. The
satellite's attitude is integrated along the path from zero momentum with Pinocchio's centroidal
map (``A_g v = 0``; the time scaling cancels out: the attitude depends on the path only), the base
pose stepped by the exponential map. The comparison with the claim's numbers in ``report.json``
is in ``tests/test_reproduce.py`` (its reproduction runs once for the module).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.interpolate import BSpline

from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.reproduce import spared_plan
from spacearm_pin.reproduce.spared_plan import PLAN_FILE, SparedPlanError, load_plan

from .hostile import assert_no_temporaries

#: The paper's sec. 2.2 goal [m], inertial frame (the reproduction's).
GOAL = np.array([2.0, 0.8, 0.9])
#: The issue's bound [deg]: a tenth of the 6.56 deg the paper's sec. 2.2 motion turns the satellite.
BOUND_DEG = 0.656
#: Steps in the path parameter of the test's attitude integration (400 per loop of the gait).
STEPS = 16_000


def joint_path(document: dict, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``q(s)`` and ``dq/ds`` (S, n) from the file's numbers (the README's formula, not the planner's code)."""
    p = document["path"]
    points = np.vstack([p["q0_rad"], p["interior_rad"], p["qf_rad"]])
    knots = np.concatenate([[0.0] * 3, np.linspace(0.0, 1.0, len(points) - 2), [1.0] * 3])
    spline = BSpline(knots, points, 3)
    q, dq = spline(s), spline.derivative()(s)
    loops, (a, b) = p["loops"], np.array(p["gait_rad"])
    w, dw = 1.0 - np.cos(np.pi * s) ** 8, 8.0 * np.pi * np.cos(np.pi * s) ** 7 * np.sin(np.pi * s)
    phase, c = 2.0 * np.pi * loops * s, 2.0 * np.pi * loops
    q = q + w[:, None] * (np.outer(np.sin(phase), a) + np.outer(np.cos(phase), b))
    dq = dq + dw[:, None] * (np.outer(np.sin(phase), a) + np.outer(np.cos(phase), b))
    dq = dq + (w * c)[:, None] * (np.outer(np.cos(phase), a) - np.outer(np.sin(phase), b))
    return q, dq


def reflown(document: dict, steps: int = STEPS) -> dict[str, float]:
    """The satellite's largest and final rotation [rad] and the tool's miss [m] along the file's path."""
    robot = load_floating_robot(with_visuals=False)
    edges = np.linspace(0.0, 1.0, steps + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    q_mid, dq_mid = joint_path(document, mid)
    pose, largest = pin.SE3.Identity(), 0.0
    for q, dq in zip(q_mid, dq_mid, strict=True):
        ag = pin.computeCentroidalMap(robot.model, robot.data, full_configuration(robot, q, pin.SE3ToXYZQUAT(pose)))
        twist = -np.linalg.solve(ag[:, :6], ag[:, 6:] @ dq)  # base_link axes, per unit of s
        pose = pose * pin.exp6(pin.Motion(twist / steps))
        largest = max(largest, float(np.linalg.norm(pin.log3(pose.rotation))))
    q_end = joint_path(document, np.array([1.0]))[0][0]
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, q_end, pin.SE3ToXYZQUAT(pose)))
    miss = float(np.linalg.norm(robot.data.oMf[robot.frame_id()].translation - GOAL))
    return {"largest_rad": largest, "final_rad": float(np.linalg.norm(pin.log3(pose.rotation))), "miss_m": miss}


@pytest.fixture(scope="module")
def stored() -> dict:
    return json.loads(PLAN_FILE.read_text())


def test_the_stored_plan_spares_the_satellite_when_reflown_here(stored):
    found = reflown(stored)
    assert math.degrees(found["largest_rad"]) <= BOUND_DEG, found
    assert found["miss_m"] <= 0.050 and found["final_rad"] < found["largest_rad"], found
    # control: the same path without its gait (the spline alone) turns the satellite far more
    plain = json.loads(json.dumps(stored))
    plain["path"]["gait_rad"] = [[0.0] * 3, [0.0] * 3]
    assert reflown(plain, steps=2000)["largest_rad"] > 5 * found["largest_rad"]


def test_the_stored_plan_says_what_made_it(stored):
    generator = stored["generator"]
    assert generator["tool"] == "tools/spared_plan.py" and generator["spacearm_pin_version"]
    assert generator["equivalent_command"].startswith("spacearm plan --base floating --method min-rotation")
    assert generator["settings"]["loops"] == stored["path"]["loops"] == 40


def _write(tmp_path: Path, document) -> Path:
    path = tmp_path / "plan.json"
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    return path


def _tampered(stored: dict, where: str, value) -> dict:
    document = json.loads(json.dumps(stored))
    keys = where.split(".")
    target = document
    for key in keys[:-1]:
        target = target[key]
    if value is KeyError:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value
    return document


@pytest.mark.parametrize(
    ("where", "value", "fragment"),
    [
        ("path", KeyError, "missing path"),
        ("path.gait_rad", KeyError, "missing path.gait_rad"),
        ("path.qf_rad", [0.1, 0.2], "path.qf_rad has shape (2,), expected (3,)"),
        ("path.interior_rad", [[0.1, "x", 0.3]], "path.interior_rad is"),
        ("path.q0_rad", [0.0, True, 0.0], "path.q0_rad is"),
        ("path.loops", "40", 'path.loops is "40", expected an integer'),
        ("path.loops", -1, "path.loops is -1"),
        ("goal_inertial_m", [2.0, 0.8, 1.0], "planned for the goal [2.0, 0.8, 1.0] m"),
        ("satellite.mass_kg", 2000.0, "satellite with mass_kg 2000.0"),
        ("format_version", 2, "format 'spacearm spared plan' version 2"),
    ],
)
def test_a_tampered_file_is_refused_in_one_line(tmp_path, stored, where, value, fragment):
    robot = load_floating_robot(with_visuals=False)
    path = _write(tmp_path, _tampered(stored, where, value))
    with pytest.raises(SparedPlanError) as caught:
        load_plan(path, robot.n, GOAL, robot.satellite.to_dict())
    message = str(caught.value)
    assert fragment in message and str(path) in message and "\n" not in message, message
    assert "python tools/spared_plan.py" in message


@pytest.mark.parametrize(
    ("text", "fragment"),
    [("{", "is not JSON"), ("[1, 2]", "expected a JSON object"), ("\xff", "is not JSON"), ("", "is not JSON")],
)
def test_a_file_that_is_not_a_plan_is_refused(tmp_path, text, fragment):
    robot = load_floating_robot(with_visuals=False)
    path = tmp_path / "plan.json"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(SparedPlanError, match=fragment):
        load_plan(path, robot.n, GOAL, robot.satellite.to_dict())


def test_a_nan_in_the_file_is_refused(tmp_path, stored):
    text = json.dumps(stored).replace(str(stored["path"]["qf_rad"][1]), "NaN", 1)
    robot = load_floating_robot(with_visuals=False)
    with pytest.raises(SparedPlanError, match="non-finite"):
        load_plan(_write(tmp_path, text), robot.n, GOAL, robot.satellite.to_dict())


def test_reproduce_with_a_broken_plan_exits_2_in_one_line_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(spared_plan, "PLAN_FILE", _write(tmp_path, "not json"))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["reproduce", "--out", "rep"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("spacearm: error: stored plan ") and "is not JSON" in err and err.count("\n") == 1, err
    assert "Traceback" not in err and sorted(p.name for p in work.iterdir()) == []
    assert_no_temporaries(work)


def _flown_claim(tmp_path: Path, document: dict) -> dict:
    """The claim on a plan file, with the fixed-base figures of the paper's plans as the README states them."""
    from spacearm_pin.reproduce.spared import PAPER_PLANS, spared_claim, spared_flight

    robot = load_floating_robot(with_visuals=False)
    plan, document = load_plan(_write(tmp_path, document), robot.n, GOAL, robot.satellite.to_dict())
    flight = spared_flight(plan, tmp_path)
    turns = dict(zip(PAPER_PLANS, (6.56, 9.45, 9.53), strict=True))
    fixed = {"default": {name: {"max_rotation_rad": math.radians(d), "miss_m": 0.4} for name, d in turns.items()}}
    rotations = {name: (np.linspace(0.0, 10.0, 11), np.linspace(0.0, math.radians(d), 11)) for name, d in turns.items()}
    claims: list = []
    motions: list = []
    spared_claim(claims, motions, tmp_path, flight, fixed, rotations, dict.fromkeys(PAPER_PLANS, [1.0] * 3), {})
    (claim,) = claims
    assert len(motions) == 1 and motions[0]["frames"] > 0
    return {"verdict": claim.verdict, **claim.numbers["ours"], "bound_deg": claim.numbers["bound_deg"]}


def test_wrong_numbers_in_the_file_give_no_false_confirmation(tmp_path, stored):
    """The claim re-flies what the file says: a final configuration moved by 0.1 rad misses the goal."""
    moved = _tampered(stored, "path.qf_rad", [x + 0.1 * (k == 1) for k, x in enumerate(stored["path"]["qf_rad"])])
    found = _flown_claim(tmp_path, moved)
    assert found["verdict"] == "refuted" and not found["captured"] and found["miss_m"] > 0.1, found
    assert found["bound_deg"] == pytest.approx(BOUND_DEG, abs=1e-9)


def test_the_scene_of_a_long_motion_is_a_time_lapse():
    from spacearm_pin.reproduce.scenes import LapseMotion
    from spacearm_pin.viewer.motion_file import ANIMATION_FPS

    t = np.linspace(0.0, 863.0, 8631)
    motion = LapseMotion(t, np.zeros((len(t), 3)), np.zeros((0, 3)), np.zeros((0, 3)), None, frames=600)
    times, speedup = motion.frame_times()
    assert len(times) == 600 and times[0] == 0.0 and times[-1] == 863.0
    assert speedup == pytest.approx(863.0 / (599 / ANIMATION_FPS))
    short = LapseMotion(t[:11] / 100.0, np.zeros((11, 3)), np.zeros((0, 3)), np.zeros((0, 3)), None, frames=600)
    assert short.frame_times()[1] == 1.0  # shorter than its frames: real time


@pytest.mark.slow
def test_the_tool_reproduces_the_stored_plan(tmp_path, stored):
    """``tools/spared_plan.py`` again (about a minute): the same path, or one at least as good."""
    import subprocess
    import sys

    out = tmp_path / "again.json"
    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, str(root / "tools" / "spared_plan.py"), "--out", str(out)], check=True, timeout=900)
    again = json.loads(out.read_text())
    same = all(
        np.allclose(again["path"][key], stored["path"][key], rtol=0.0, atol=1e-6)
        for key in ("q0_rad", "qf_rad", "interior_rad", "gait_rad")
    )
    if not same:
        new, old = reflown(again), reflown(stored)
        assert new["miss_m"] <= 0.050 and new["largest_rad"] <= old["largest_rad"] + 1e-4, (new, old)
