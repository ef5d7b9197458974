"""``spacearm simulate``, ``plan``, ``torques`` and ``reproduce`` from the command line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from spacearm_pin.cli import main

from .refusals import check_refusal

WAYPOINTS = "x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.5,1.0\n2.2,0.3,0.2\n"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err



def _no_files_but(folder, *names):
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)


def test_simulate_csv_json_plot(capsys, tmp_path):
    out, plot = tmp_path / "sim.csv", tmp_path / "sim.png"
    code, text, _ = run(capsys, "simulate", "--torque", "0,2,0", "--out", out, "--plot", plot, "--json")
    assert code == 0
    data = json.loads(text)
    assert data["rows"] == 51 and abs(data["energy"]["balance_error_J"]) < 1e-6
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0])[:7] == ["t", "q1", "q2", "q3", "dq1", "dq2", "dq3"]
    np.testing.assert_allclose([float(r["t"]) for r in rows], np.arange(51) * 0.1, atol=1e-9)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_reports_range_events(capsys):
    code, text, _ = run(capsys, "simulate", "--torque", "0,0,10", "--json")
    events = json.loads(text)["events"]
    assert code == 0 and events and events[0]["joint"] == 3 and events[0]["bound"] == "upper"


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--torque", "1,2"], "expected 3 comma-separated numbers, got 2"),
        (["--torque", "1,2,x"], "expected comma-separated numbers"),
        (["--torque", "1,2,3", "--dt", "0"], "--dt: 0.0 must be a finite number > 0"),
        (["--torque", "1,2,3", "--duration", "-1"], "must be a finite number > 0"),
        (["--torque", "1,2,3", "--q0", "0,3,0"], "outside joint 2's range"),
        (["--torque", "1,2,3", "--v0", "0,0"], "--v0"),
    ],
)
def test_simulate_bad_input_writes_nothing(capsys, tmp_path, argv, fragment):
    check_refusal(*run(capsys, "simulate", *argv, "--out", tmp_path / "sim.csv"), fragment)
    _no_files_but(tmp_path)


def test_plan_paper_cases(capsys):
    code, text, _ = run(
        capsys, "plan", "--method", "linear", "--start", "0,0,0", "--goal", "10,10,10", "--json", "--geometry-only"
    )
    data = json.loads(text)
    assert code == 0 and data["count"] == 100 and round(data["final_error"], 2) == 0.17
    assert len(data["points"]) == 100 and len(data["points"][0]) == 3
    code, text, _ = run(
        capsys, "plan", "--method", "bisection", "--start", "0,0,0", "--goal", "10,10,10", "--tol", "0.1", "--json",
        "--geometry-only",
    )  # fmt: skip
    data = json.loads(text)
    assert data["count"] == 8 and round(data["final_error"], 3) == 0.068


def test_plan_checks_that_the_robot_reaches_start_and_goal(capsys):
    code, _, err = run(capsys, "plan", "--method", "linear", "--start", "0,0,0", "--goal", "10,10,10")
    assert code == 2 and "--start 0,0,0" in err and "outside the joint ranges" in err
    code, text, _ = run(capsys, "plan", "--method", "linear", "--start", "2.5,0,0.3", "--goal", "2,0.8,0.6", "--json")
    data = json.loads(text)
    assert code == 0 and data["frame"] == "tool" and len(data["q_goal_rad"]) == 3
    code, _, err = run(capsys, "plan", "--method", "smooth", "--start", "0.4,0.1,0.4", "--goal", "3,0,0.4",
                       "--robot", "ur5")  # fmt: skip
    assert code == 2 and "(between start and goal)" in err and "tool0" in err  # points checked in order
    code, text, _ = run(capsys, "plan", "--method", "smooth", "--start", "0.4,0.1,0.4", "--goal", "0.3,-0.3,0.5",
                        "--robot", "ur5", "--json")  # fmt: skip
    assert code == 0 and len(json.loads(text)["q_start_rad"]) == 6


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--method", "bisection", "--tol", "0"], "--tol: 0.0 must be"),
        (["--method", "linear", "--points", "-4"], "--points: -4 must be > 0"),
        (["--method", "linear", "--points", "0"], "--points: 0 must be > 0"),
        (["--method", "circle"], "invalid choice"),
    ],
)
def test_plan_bad_input(capsys, argv, fragment):
    check_refusal(*run(capsys, "plan", "--start", "0,0,0", "--goal", "1,1,1", *argv), fragment)


def test_torques_writes_profile_plot_and_summary(capsys, tmp_path):
    waypoints = tmp_path / "w.csv"
    waypoints.write_text(WAYPOINTS)
    out, plot = tmp_path / "profile.csv", tmp_path / "profile.png"
    code, text, _ = run(capsys, "torques", waypoints, "--out", out, "--plot", plot, "--rate", "50", "--json")
    assert code == 0
    summary = json.loads(text)
    assert summary["within_effort_limits"] and summary["within_tip_speed_limit"]
    header = out.open().readline().strip().split(",")
    assert header[:16] == [
        "t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "ddq1", "ddq2", "ddq3", "tau1", "tau2", "tau3", "x", "y", "z",
    ]  # fmt: skip
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    for t in summary["waypoint_times_s"]:
        assert np.min(np.abs(table[:, 0] - t)) < 1e-9
    assert plot.exists()
    _no_files_but(tmp_path, "w.csv", "profile.csv", "profile.png")


@pytest.mark.parametrize(
    ("text", "argv", "fragment"),
    [
        ("x,y,z\n2.5,0,0.3\n", [], "expected at least 2"),
        (WAYPOINTS, ["--rate", "0"], "--rate: 0.0 must be"),
        (WAYPOINTS, ["--speed", "-1"], "--speed: -1.0 must be"),
        ("x,y,z\n2.5,0,0.3\n10,10,10\n", [], "row 3: target (10, 10, 10) m is outside the workspace"),
    ],
)
def test_torques_bad_input_writes_nothing(capsys, tmp_path, text, argv, fragment):
    waypoints = tmp_path / "w.csv"
    waypoints.write_text(text)
    check_refusal(*run(capsys, "torques", waypoints, "--out", tmp_path / "p.csv", *argv), fragment)
    _no_files_but(tmp_path, "w.csv")


def test_torques_missing_file_and_folder(capsys, tmp_path):
    check_refusal(*run(capsys, "torques", tmp_path / "nope.csv"), "file not found")
    waypoints = tmp_path / "w.csv"
    waypoints.write_text(WAYPOINTS)
    check_refusal(*run(capsys, "torques", waypoints, "--out", tmp_path / "no" / "p.csv"), "does not exist")


def test_reproduce_bad_folder(capsys, tmp_path):
    check_refusal(*run(capsys, "reproduce", "--out", tmp_path / "a" / "b"), "does not exist")


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["plan", "--method", "linear", "--start", "2.0,1.0,0.3", "--goal", "2.0,-1.0,0.3"],
         "the plan's point P7"),  # the ends are reachable, the line between them leaves the ranges
        (["plan", "--method", "smooth", "--robot", "ur5", "--start", "0.5,0,0.3", "--goal", "-0.5,0,0.3"],
         "(between start and goal)"),
    ],
)  # fmt: skip
def test_plan_checks_every_point_not_only_the_ends(capsys, argv, fragment):
    check_refusal(*run(capsys, *argv), fragment)


def test_torques_refuses_options_its_waypoints_make_useless(capsys, tmp_path):
    timed = tmp_path / "t.csv"
    timed.write_text("t,x,y,z\n0,2.5,0,0.3\n5,2.0,0.8,0.6\n")
    check_refusal(*run(capsys, "torques", timed, "--speed", "0.1"), "has a t column")
    angles = tmp_path / "q.csv"
    angles.write_text("q1,q2,q3\n0,0,0\n0.1,0.1,0.1\n")
    check_refusal(*run(capsys, "torques", angles, "--elbow", "up"), "gives joint angles")
    slow = tmp_path / "x.csv"
    slow.write_text("x,y,z\n2.5,0,0.3\n2.0,0.8,0.6\n")
    check_refusal(*run(capsys, "torques", slow, "--speed", "1e-12", "--rate", "1e-11"), "more than MAX_WAYPOINT_TIME")
    check_refusal(*run(capsys, "simulate", "--robot", "panda", "--torque", "0,0,0,0,0,0,0,0,0"), "give --q0")
