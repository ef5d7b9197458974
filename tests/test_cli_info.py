"""``spacearm info``: text and JSON, on the arm and on example-robot-data; bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from spacearm_pin.cli import main

from .refusals import check_refusal


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_json_on_the_arm_matches_table1(capsys, paper):
    code, out, err = run(capsys, "info", "--json")
    assert code == 0 and err == ""
    info = json.loads(out)
    assert info["moving_mass_kg"] == pytest.approx(paper.total_mass)
    assert info["total_mass_kg"] == pytest.approx(paper.total_mass + 2500.0)  # with the default satellite
    assert info["total_length_m"] == pytest.approx(paper.total_length)
    assert info["dof"] == 3
    assert info["parsers_agree"] is True
    assert len(info["inertia_warnings"]) == 1 and "link1" in info["inertia_warnings"][0]
    joints = {j["name"]: j for j in info["joints"]}
    assert joints["joint2"]["axis"] == [0.0, -1.0, 0.0]


def test_info_text_on_the_arm(capsys):
    code, out, _ = run(capsys, "info")
    assert code == 0
    expected = ("joint1", "revolute", "237.5 kg moved by the joints", "3 m", "link link1: triangle inequality", "agree")
    for fragment in expected:
        assert fragment in out


@pytest.mark.parametrize("robot", ["ur5", "double_pendulum_continuous"])
def test_info_on_example_robot_data(capsys, robot):
    code, out, _ = run(capsys, "info", "--robot", robot, "--json")
    assert code == 0
    info = json.loads(out)
    assert info["parsers_agree"] is True
    assert info["total_mass_kg"] > 0 and info["inertia_warnings"] == []
    code, out, _ = run(capsys, "info", "--robot", robot)
    assert code == 0 and "total mass" in out



@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("<robot name='x'><link name='a'>", "malformed XML"),
        ("<robot name='x'><link name='a'/></robot>", "has no <joint>"),
        (
            "<robot name='x'><link name='a'/><link name='b'><inertial><mass value='-1'/>"
            "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial></link>"
            "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
            "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>",
            "link 'b': mass -1.0 kg",
        ),
    ],
)
def test_bad_urdf(capsys, write_urdf, text, fragment):
    check_refusal(*run(capsys, "info", "--urdf", str(write_urdf(text))), fragment)


def test_missing_file_and_unknown_robot(capsys, tmp_path):
    check_refusal(*run(capsys, "info", "--urdf", str(tmp_path / "x.urdf")), "file not found")
    check_refusal(*run(capsys, "info", "--robot", "ur55"), "did you mean ur5")


def test_usage_errors_are_one_line(capsys):
    check_refusal(*run(capsys, "info", "--bogus"), "unrecognized arguments")
    check_refusal(*run(capsys, "info", "--urdf", "a", "--robot", "b"), "not allowed with")


def test_console_script_real_process(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")
    proc = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", "info", "--urdf", str(bad)], capture_output=True, text=True
    )
    check_refusal(proc.returncode, proc.stdout, proc.stderr, "malformed XML")


def test_parser_disagreement_fails_info(capsys, monkeypatch):
    import spacearm_pin.model.info as info_module
    from spacearm_pin.exceptions import ParserMismatchError
    from spacearm_pin.model.crosscheck import CrosscheckReport

    def disagreeing(params):
        report = CrosscheckReport(path=params.path, compared=1)
        report.mismatches.append(ParserMismatchError("link link2", "mass [kg]", 112.5, 113.0))
        return report

    monkeypatch.setattr(info_module, "crosscheck_parsers", disagreeing)
    code, out, _ = run(capsys, "info")
    assert code == 1
    assert "DISAGREE" in out and "link link2 mass [kg]: pinocchio 112.5 vs yourdfpy 113.0" in out


ONE_JOINT = """<robot name="one">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>
  </inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>
"""


def test_info_says_degree_in_the_singular_for_one(capsys, write_urdf):
    code, out, _ = run(capsys, "info", "--urdf", str(write_urdf(ONE_JOINT)))
    assert code == 0
    assert "\n1 degree of freedom\n" in out and "degrees" not in out
    _, out, _ = run(capsys, "info")
    assert "\n3 degrees of freedom\n" in out
