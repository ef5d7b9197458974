"""Options the README documents that no test ran: ``verify --jobs``, ``--base-com`` (verify and simulate),
the 2 GB limit on verify's states, ``rms_extent_m`` of ``info --json``.

References: the satellite's CoM through a hand-written free-floating arm (``tests/floating_reference.py``,
no Pinocchio) and the centre of mass of the whole system, which zero momentum keeps in place;
the extents from the masses and moments by hand.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from spacearm_pin.cli import main
from spacearm_pin.model.robots import find_robot_urdf

from .cases import PAPER
from .floating_reference import arm_kinematics

ROOT = Path(__file__).resolve().parents[1]
#: The satellite's CoM given on the command line [m] (the default is (0, 0, -1)).
COM = (0.3, -0.2, -1.5)

HAND_MODEL = """
import sys
import numpy as np
sys.path.insert(0, {root!r})
from tests.floating_reference import Satellite, reduced_torques

SAT = Satellite(2500.0, np.array({com!r}), np.diag([2500 * 4 / 6.0] * 3))


def tau(q, qd, qdd):
    return np.real(reduced_torques(q, qd, qdd, SAT))
"""


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _without_time(report: dict) -> dict:
    return {k: v for k, v in report.items() if k != "seconds"}


@pytest.mark.parametrize("base", ["fixed", "floating"])
def test_verify_jobs_gives_the_same_report(capsys, base):
    argv = ["verify", "--model", "closed-form", "--base", base, "--samples", "3000", "--json", "--no-structure"]
    code1, out1, _ = _run(capsys, *argv, "--jobs", "1")
    code2, out2, _ = _run(capsys, *argv, "--jobs", "2")
    assert code1 == code2 == (0 if base == "fixed" else 1)
    assert _without_time(json.loads(out1)) == _without_time(json.loads(out2))
    for bad in ("0", "-1", "two"):
        code, out, err = _run(capsys, *argv, "--jobs", bad)
        assert code == 2 and out == "" and err.count("\n") == 1 and "--jobs" in err


def test_verify_base_com_on_the_command_line(capsys, tmp_path):
    """A hand model of the arm on a satellite with its CoM at COM passes with --base-com COM, fails without."""
    (tmp_path / "given.py").write_text(HAND_MODEL.format(root=str(ROOT), com=COM))
    # the joint terms only (the hand model's complex-step derivatives are slow): 5 random states + 16 probes
    base = ["verify", "--base", "floating", "--samples", "5", "--checks", "joints", "--json"]
    base += ["--model", f"{tmp_path / 'given.py'}:tau"]
    com = ",".join(str(c) for c in COM)
    code, out, err = _run(capsys, *base, "--base-com", com)
    assert code == 0, out[-1500:] + err
    assert "CoM [0.3, -0.2, -1.5] m in base_link" in json.loads(out)["base_note"]
    code, out, _ = _run(capsys, *base)  # the default CoM (0, 0, -1): the same model is wrong there
    assert code == 1 and json.loads(out)["pass"] is False
    code, out, err = _run(capsys, "verify", "--model", "closed-form", "--base-com", com)
    assert code == 2 and "--base-com describes a free satellite: add --base floating" in err


def _quaternion_matrix(x, y, z, w):
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _system_com(row: dict[str, float], satellite_com) -> np.ndarray:
    """Centre of mass [m] of satellite and arm in the inertial frame, by hand (tables 1 and 2)."""
    position = np.array([row["base_x"], row["base_y"], row["base_z"]])
    rotation = _quaternion_matrix(row["base_qx"], row["base_qy"], row["base_qz"], row["base_qw"])
    links, _ = arm_kinematics(np.array([row["q1"], row["q2"], row["q3"]]))
    weighted = 2500.0 * (position + rotation @ np.asarray(satellite_com))
    for (com, *_), mass in zip(links, PAPER.masses, strict=True):
        weighted = weighted + mass * (position + rotation @ np.real(com))
    return weighted / (2500.0 + sum(PAPER.masses))


def test_simulate_base_com_moves_the_satellite_about_that_com(capsys, tmp_path):
    """Zero momentum keeps the system's CoM in place: with the satellite's CoM at COM, not at the default."""
    out = tmp_path / "sim.csv"
    argv = ["simulate", "--torque", "10,2,0.5", "--base", "floating", "--duration", "2", "--out", str(out)]
    assert _run(capsys, *argv, "--base-com", ",".join(str(c) for c in COM))[0] == 0
    with out.open() as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    centres = np.array([_system_com(r, COM) for r in rows])
    defaults = np.array([_system_com(r, (0.0, 0.0, -1.0)) for r in rows])
    rotation = max(math.acos(min(1.0, abs(r["base_qw"]))) * 2 for r in rows)
    assert rotation > 1e-3  # the satellite does turn
    assert np.max(np.abs(centres - centres[0])) < 1e-9
    assert np.max(np.abs(defaults - defaults[0])) > 1e-4  # a simulation about the default CoM would be caught


def test_verify_refuses_more_than_2_gb_of_states(capsys):
    """MAX_STATE_BYTES: q, qd, qdd as float64, 24 nv bytes a state; panda has 9 moving joints (7 + 2 fingers)."""
    urdf = yourdfpy.URDF.load(str(find_robot_urdf("panda")), build_scene_graph=False, load_meshes=False)
    nv = sum(j.type in ("revolute", "prismatic", "continuous") for j in urdf.robot.joints)
    samples = 10_000_000
    assert nv == 9 and 24 * nv * samples > 2e9 > 24 * nv * samples / 1.1
    code, out, err = _run(capsys, "verify", "--model", "lagrange-euler", "--robot", "panda", "--samples", str(samples))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert f"{samples} samples x {nv} DOF would have {24 * nv * samples:.3g} bytes" in err
    assert "MAX_STATE_BYTES = 2000000000; lower --samples" in err
    code, _, err = _run(capsys, "verify", "--model", "lagrange-euler", "--robot", "panda", "--samples", "100")
    assert code == 0, err


def test_info_rms_extent_from_mass_and_moments(capsys, write_urdf):
    """sqrt of the second moment along each axis, (I_jj + I_kk - I_ii) / (2 m); a box a x b x c: a / sqrt(12)."""
    code, out, _ = _run(capsys, "info", "--json")
    links = {link["name"]: link for link in json.loads(out)["links"]}
    for k, name in enumerate(("link1", "link2", "link3")):
        ixx, iyy, izz = PAPER.inertia_diag[k]
        mass = PAPER.masses[k]
        second = [(iyy + izz - ixx) / (2 * mass), (ixx + izz - iyy) / (2 * mass), (ixx + iyy - izz) / (2 * mass)]
        expected = [math.sqrt(s) if s >= 0 else None for s in second]
        got = links[name]["rms_extent_m"]
        assert [g is None for g in got] == [e is None for e in expected], name
        assert [g for g in got if g is not None] == pytest.approx([e for e in expected if e is not None], rel=1e-12)
    assert links["link1"]["rms_extent_m"][1] is None  # the impossible Iyy of table 2: an imaginary extent
    assert round(links["link2"]["rms_extent_m"][0], 3) == 0.055  # README: 0.055 m in every direction
    a, b, c, m = 0.3, 0.2, 0.1, 2.0
    box = f"""<robot name="box"><link name="base"/>
      <link name="box"><inertial><origin xyz="0 0 0"/><mass value="{m}"/>
        <inertia ixx="{m * (b * b + c * c) / 12}" iyy="{m * (a * a + c * c) / 12}" izz="{m * (a * a + b * b) / 12}"
          ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="box"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""
    code, out, _ = _run(capsys, "info", "--urdf", str(write_urdf(box)), "--json")
    assert code == 0
    extent = next(link for link in json.loads(out)["links"] if link["name"] == "box")["rms_extent_m"]
    assert extent == pytest.approx([a / math.sqrt(12), b / math.sqrt(12), c / math.sqrt(12)], rel=1e-12)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
