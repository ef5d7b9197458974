"""torques options held to what the README says: --strict keeps its file, quaternion waypoints, MAX_WAYPOINTS,
--jobs, and the help naming both bases."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import load_example_robot
from spacearm_pin.cli import main
from spacearm_pin.motion.waypoints import MAX_WAYPOINTS, read_waypoints

#: Arm waypoints 0.2 s apart: far over the effort limits.
TOO_FAST = "t,x,y,z\n0,2.0,0.5,0.8\n0.2,2.2,-0.3,0.9\n0.4,2.2,0.3,0.5\n"
#: Pose agreement: position [m] and rotation angle [rad] of the tool at a waypoint.
POSE_ATOL, TURN_ATOL = 1e-6, 1e-6


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("spacearm: error: "), err
    return err[0]


def test_strict_over_a_limit_exits_1_and_keeps_its_files(tmp_path, capsys):
    """By design: the profile and its plot are the evidence of the exceeded limit."""
    (tmp_path / "w.csv").write_text(TOO_FAST)
    out, plot = tmp_path / "p.csv", tmp_path / "p.png"
    argv = ["torques", str(tmp_path / "w.csv"), "--strict", "--rate", "50", "--out", str(out), "--plot", str(plot)]
    assert main([*argv, "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["within_effort_limits"] is False
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert len(table) == summary["samples"] and plot.stat().st_size > 0
    assert np.max(np.abs(table[:, 10:13])) > 3000.0  # the CSV shows the torque over joint 1's 3000 N m


def test_quaternion_waypoints_are_followed_in_orientation(tmp_path, capsys):
    """ur5: waypoints made from Pinocchio's frame placement at known joints; the profile's joints at each
    waypoint time put tool0 there again (position and orientation), on both paths."""
    robot = load_example_robot("ur5", with_visuals=False)
    model, data = robot.model, robot.data
    fid = model.getFrameId("tool0")
    known = np.array(
        [[0.1, -1.2, 1.3, -0.4, 1.2, 0.3], [0.5, -1.0, 1.0, -0.2, 1.4, -0.2], [-0.2, -1.4, 1.5, -0.6, 1.1, 0.6]]
    )
    rows = []
    for q in known:
        pin.framesForwardKinematics(model, data, q)
        placement = data.oMf[fid]
        x, y, z, w = pin.Quaternion(placement.rotation).coeffs()  # Pinocchio's coeffs are (x, y, z, w)
        rows.append([float(v) for v in (*placement.translation, x, y, z, w)])
    text = "t,x,y,z,qx,qy,qz,qw\n" + "".join(f"{2.0 * k},{','.join(repr(v) for v in row)}\n" for k, row in
                                              enumerate(rows))  # fmt: skip
    (tmp_path / "poses.csv").write_text(text)
    for path in ("joint", "line"):
        out = tmp_path / f"{path}.csv"
        argv = ["torques", str(tmp_path / "poses.csv"), "--robot", "ur5", "--path", path, "--rate", "20"]
        assert main([*argv, "--out", str(out)]) == 0, capsys.readouterr().err
        capsys.readouterr()
        table = np.loadtxt(out, delimiter=",", skiprows=1)
        for k, row in enumerate(rows):
            (i,) = np.flatnonzero(np.abs(table[:, 0] - 2.0 * k) < 1e-12)
            pin.framesForwardKinematics(model, data, table[i, 1:7])
            got = data.oMf[fid]
            wanted = pin.Quaternion(row[6], row[3], row[4], row[5]).toRotationMatrix()
            np.testing.assert_allclose(got.translation, row[:3], atol=POSE_ATOL)
            assert np.linalg.norm(pin.log3(wanted.T @ got.rotation)) < TURN_ATOL, (path, k)


def test_max_waypoints_is_accepted_and_one_more_refused_in_one_line(tmp_path, capsys):
    body = "".join(f"{0.1 * np.sin(k)},{0.1 * np.cos(k)},0.2\n" for k in range(MAX_WAYPOINTS + 1))
    at_limit, over = tmp_path / "limit.csv", tmp_path / "over.csv"
    lines = body.splitlines(keepends=True)
    at_limit.write_text("q1,q2,q3\n" + "".join(lines[:MAX_WAYPOINTS]))
    over.write_text("q1,q2,q3\n" + body)
    assert len(read_waypoints(at_limit, ["joint1", "joint2", "joint3"], 3).values) == MAX_WAYPOINTS
    out = tmp_path / "p.csv"
    assert main(["torques", str(over), "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert f"more than MAX_WAYPOINTS = {MAX_WAYPOINTS}" in line and "over.csv" in line and not out.exists()


def test_jobs_reaches_the_batched_rnea_and_changes_nothing_else(tmp_path, capsys, monkeypatch):
    (tmp_path / "w.csv").write_text("x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.3,0.9\n")
    threads = []
    real = pin.rneaInParallel

    def counting(jobs, *args):
        threads.append(jobs)
        return real(jobs, *args)

    monkeypatch.setattr(pin, "rneaInParallel", counting)
    outputs = {}
    for jobs in ("1", "3"):
        out = tmp_path / f"p{jobs}.csv"
        assert main(["torques", str(tmp_path / "w.csv"), "--rate", "100", "--jobs", jobs, "--out", str(out)]) == 0
        outputs[jobs] = out.read_bytes()
        assert threads and set(threads) == {int(jobs)}
        threads.clear()
    capsys.readouterr()
    assert outputs["1"] == outputs["3"]
    assert main(["torques", str(tmp_path / "w.csv"), "--jobs", "0"]) == 2
    assert "--jobs" in _one_error_line(capsys)


@pytest.mark.parametrize("argv", [["--help"], ["torques", "--help"]])
def test_the_help_names_both_bases(argv, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    text = " ".join(capsys.readouterr().out.split())
    assert "fixed-base robot" not in text and "--base floating" in text
