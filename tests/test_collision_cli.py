"""Contacts from the command line: the summaries, ``--json``, ``--strict``, ``--collision-pairs``, ``info``.

The expected contact is hand-derived (tests/test_collision.py): at θ1 = θ3 = 0, and for any θ3
since link 2 alone reaches the box, link 2 touches the satellite box's top edge at
θ2 = -0.55043 rad (0.5 cos α - 0.7 sin α = 0.06).
"""

from __future__ import annotations

import json
import math

import pytest

from spacearm_pin.cli import main

#: θ2 at which link 2 touches the box's edge [rad] (hand derivation above).
THETA2_TOUCH = -(math.acos(0.06 / math.hypot(0.5, 0.7)) - math.atan2(0.7, 0.5))
#: Angle [rad] within which the reported contact's θ2 lies before the touch (0.1 mm at ~0.7 m).
ANGLE_TOL = 2e-3


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def dipping(tmp_path):
    path = tmp_path / "dip.csv"
    path.write_text("t,q1,q2,q3\n0,0,0.2,0\n4,0,-0.8,0.3\n8,0,0.2,0\n")
    return path


def test_torques_names_the_first_contact(capsys, dipping):
    code, out, _ = run(capsys, "torques", dipping, "--json")
    assert code == 0
    first = json.loads(out)["contacts"]["first_contact"]
    assert first["links"] == ["base_link", "link2"] and first["geometries"] == ["satellite_box", "link2"]
    assert THETA2_TOUCH <= first["q_rad"][1] <= THETA2_TOUCH + ANGLE_TOL
    assert 0.0 < first["t_s"] < 4.0 and first["depth_m"] > 0.1
    code, out, _ = run(capsys, "torques", dipping, "--strict")
    assert code == 1 and "CONTACT: base_link (satellite_box) touches link2 at t = " in out
    assert "(--strict: exit status 1)" in out


def test_torques_floating_and_a_free_motion(capsys, dipping, tmp_path):
    code, out, _ = run(capsys, "torques", dipping, "--base", "floating", "--json")
    assert code == 0 and json.loads(out)["contacts"]["first_contact"]["links"] == ["base_link", "link2"]
    up = tmp_path / "up.csv"
    up.write_text("t,q1,q2,q3\n0,0,0.2,0\n20,0.5,0.8,-0.3\n")  # slow: within the tip speed limit
    code, out, _ = run(capsys, "torques", up, "--strict")
    assert code == 0 and "contacts: none (8 pairs checked along the whole motion to 0.0001 m, 4 excluded)" in out


def test_collision_pairs_file_overrides(capsys, dipping, tmp_path):
    srdf = tmp_path / "pairs.srdf"
    srdf.write_text('<robot name="spacearm"><disable_collisions link1="link2" link2="base_link"/></robot>')
    code, out, _ = run(capsys, "torques", dipping, "--collision-pairs", srdf, "--json")
    contacts = json.loads(out)["contacts"]
    assert code == 0 and contacts["first_contact"] is None
    assert {"links": ["base_link", "link2"], "reason": f"disabled in {srdf}"} in contacts["excluded_pairs"]
    srdf.write_text('<robot><disable_collisions link1="link2" link2="nowhere"/></robot>')
    code, out, err = run(capsys, "torques", dipping, "--collision-pairs", srdf)
    assert code == 2 and out == "" and err.count("\n") == 1 and "nowhere" in err and "Traceback" not in err


def test_simulate_strict_exits_1_on_contact(capsys):
    code, out, _ = run(capsys, "simulate", "--torque", "0,-50,0", "--duration", "3", "--json")
    first = json.loads(out)["contacts"]["first_contact"]
    assert code == 0 and first["links"] == ["base_link", "link2"]
    assert THETA2_TOUCH <= first["q_rad"][1] <= THETA2_TOUCH + ANGLE_TOL
    code, _, _ = run(capsys, "simulate", "--torque", "0,-50,0", "--duration", "3", "--strict")
    assert code == 1
    code, out, _ = run(capsys, "simulate", "--torque", "0,-50,0", "--duration", "3", "--base", "floating", "--json")
    assert json.loads(out)["contacts"]["first_contact"]["links"] == ["base_link", "link2"]
    code, _, _ = run(capsys, "simulate", "--torque", "0,5,0", "--duration", "3", "--strict")
    assert code == 0


def test_plan_checks_the_joint_path(capsys):
    argv = ["plan", "--method", "smooth", "--start", "2.5,0,0.3", "--goal", "2.0,0,-1.0"]
    code, out, _ = run(capsys, *argv, "--json")
    data = json.loads(out)
    assert code == 0 and data["contacts_time"] == "s"
    first = data["contacts"]["first_contact"]
    assert first["links"] == ["base_link", "link2"]
    assert THETA2_TOUCH <= first["q_rad"][1] <= THETA2_TOUCH + ANGLE_TOL
    assert run(capsys, *argv, "--strict")[0] == 1


def test_info_reports_the_free_ranges(capsys):
    code, out, _ = run(capsys, "info", "--json")
    ranges = {r["joint"]: r for r in json.loads(out)["collision"]["free_ranges"]}
    assert code == 0
    assert ranges["joint1"]["lower"] == pytest.approx(-math.pi / 2) and ranges["joint1"]["upper_contact"] is None
    assert ranges["joint3"]["lower"] == pytest.approx(-math.pi / 2) and ranges["joint3"]["upper"] == pytest.approx(
        math.pi / 2
    )
    assert THETA2_TOUCH <= ranges["joint2"]["lower"] <= THETA2_TOUCH + ANGLE_TOL
    assert ranges["joint2"]["lower_contact"] == ["base_link", "link2"]
