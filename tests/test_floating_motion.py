"""--base floating: simulation and the satellite's reaction to a prescribed joint motion."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_dynamics import momentum, system_com
from spacearm_pin.model.floating_state import full_configuration, full_velocity
from spacearm_pin.motion.floating_motion import BASE_COLUMNS, BaseReaction, simulate_floating
from spacearm_pin.motion.profiles import plan_profile

from .cases import SEED

#: Momentum left, relative to the arm's own momentum (the issue's bound), and CoM drift [m].
MOMENTUM_RTOL, COM_ATOL = 1e-9, 1e-9
#: Base pose agreement between the simulation and the reconstruction from the joint motion.
POSE_ATOL = 1e-6

XYZ = "t,x,y,z\n0,2.5,0.0,0.3\n6,2.0,0.8,0.6\n12,2.2,-0.5,1.0\n"


@pytest.fixture(scope="module")
def floating_arm():
    return load_floating_robot(with_visuals=False)


@pytest.fixture(scope="module")
def simulated(floating_arm):
    return simulate_floating(floating_arm, np.array([10.0, 2.0, 0.5]), v0=np.array([0.1, -0.05, 0.02]),
                             duration=2.0, dt=0.005)  # fmt: skip


def test_simulation_keeps_momentum_zero_and_the_centre_of_mass_fixed(floating_arm, simulated):
    assert simulated.momentum_drift < MOMENTUM_RTOL and simulated.com_drift < COM_ATOL
    # independent of the simulation's own figures: Pinocchio's centroidal momentum of the table's state
    for i in (0, len(simulated.t) // 2, -1):
        q_full = full_configuration(floating_arm, simulated.q[i], simulated.base_pose[i])
        v_full = full_velocity(floating_arm, simulated.base_pose[i], simulated.base_twist[i], simulated.qd[i])
        assert np.max(np.abs(momentum(floating_arm, q_full, v_full))) < 1e-8
        np.testing.assert_allclose(system_com(floating_arm, q_full), system_com(floating_arm, full_configuration(
            floating_arm, simulated.q[0], simulated.base_pose[0])), atol=COM_ATOL)  # fmt: skip


def test_base_reaction_reconstructs_the_simulated_base(floating_arm, simulated):
    """Two computations: ABA forward dynamics, and zero momentum integrated along the joint motion."""
    spline = CubicHermiteSpline(simulated.t, simulated.q, simulated.qd)

    def joint_motion(t):
        return spline(t), spline(t, 1)

    reaction = BaseReaction(floating_arm, joint_motion)
    rows = np.concatenate([
        reaction.advance(simulated.t[i : i + 100], simulated.q[i : i + 100], simulated.qd[i : i + 100])
        for i in range(0, len(simulated.t), 100)
    ])  # fmt: skip
    worst = np.max(np.abs(rows[:, :7] - simulated.base_pose))
    assert worst < POSE_ATOL, f"seed {SEED}: base pose differs by {worst}"
    np.testing.assert_allclose(rows[:, 7:13], simulated.base_twist, atol=1e-8)
    np.testing.assert_allclose(rows[:, 13:16], simulated.p_frame, atol=POSE_ATOL)


def test_floating_profile_columns_momentum_and_the_miss(tmp_path, capsys):
    waypoints = tmp_path / "w.csv"
    waypoints.write_text(XYZ)
    out = tmp_path / "p.csv"
    assert main(["torques", str(waypoints), "--base", "floating", "--rate", "20", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    header = out.read_text().splitlines()[0].split(",")
    assert header[-13:] == BASE_COLUMNS and header[-16:-13] == ["z", "tip_speed", "power"]
    assert summary["base"] == "floating" and summary["max_momentum"] < 1e-9
    assert summary["max_base_rotation_rad"] > 1e-3  # the satellite turns
    assert summary["max_waypoint_miss_inertial_m"] > 0.05  # ... and the fixed-base plan misses in inertial space
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[0, -13:-6], [0, 0, 0, 0, 0, 0, 1], atol=1e-15)  # starts at the inertial origin


def test_a_huge_satellite_recovers_the_fixed_base_profile(arm_robot):
    from spacearm_pin.motion.waypoints import Waypoints

    w = Waypoints(Path("w"), "xyz", np.loadtxt(XYZ.splitlines()[1:], delimiter=",")[:, 1:],
                  np.array([0.0, 6.0, 12.0]), [2, 3, 4])  # fmt: skip
    fixed = plan_profile(w, arm_robot, rate=10).profile()
    heavy = load_floating_robot(with_visuals=False, base_mass=1e9, base_inertia=(1e12, 1e12, 1e12))
    free = plan_profile(w, arm_robot, rate=10, floating=heavy).profile()
    np.testing.assert_allclose(free.tau, fixed.tau, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(free.p_tool, fixed.p_tool, atol=1e-6)


def test_floating_cli_refuses_contradictions(tmp_path, capsys):
    waypoints = tmp_path / "w.csv"
    waypoints.write_text(XYZ)
    for argv, fragment in (
        (["torques", str(waypoints), "--base-mass", "10"], "add --base floating"),
        (["torques", str(waypoints), "--base", "floating", "--gravity", "0,0,-9.81"], "zero gravity"),
        (["simulate", "--torque", "1,1,1", "--base", "floating", "--base-mass", "-5"], "base_mass"),
        (["simulate", "--torque", "1,1,1", "--base", "floating", "--model", "paper"], "ABA"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert fragment in err and err.count("\n") == 1, err


def test_ur5_on_a_satellite_end_to_end(tmp_path, capsys):
    waypoints = tmp_path / "u.csv"
    waypoints.write_text("x,y,z\n0.4,0.1,0.4\n0.3,-0.3,0.5\n")
    assert main(["torques", str(waypoints), "--robot", "ur5", "--base", "floating", "--base-mass", "30",
                 "--rate", "20", "--json"]) == 0  # fmt: skip
    summary = json.loads(capsys.readouterr().out)
    assert summary["satellite"]["mass_kg"] == 30.0 and summary["max_momentum"] < 1e-9
    assert main(["simulate", "--robot", "ur5", "--torque", "1,1,1,0,0,0", "--base", "floating", "--duration", "0.5",
                 "--json"]) == 0  # fmt: skip
    result = json.loads(capsys.readouterr().out)
    assert result["momentum_drift_relative"] < MOMENTUM_RTOL and result["com_drift_m"] < COM_ATOL


def test_floating_work_is_bounded_and_out_of_range_tracking_refused(tmp_path, capsys, monkeypatch):
    """Found by fuzzing: huge torques ran for minutes; a tracked line left joint 3's range and stalled."""
    import spacearm_pin.motion.simulate as sim

    monkeypatch.setattr(sim, "MAX_RHS_EVALUATIONS", 2000)
    assert main(["simulate", "--torque", "1e6,1e6,1e6", "--base", "floating"]) == 2
    assert "MAX_RHS_EVALUATIONS = 2000" in capsys.readouterr().err
    monkeypatch.undo()
    waypoints = tmp_path / "far.csv"
    waypoints.write_text("x,y,z\n2.5,0.0,0.3\n0.02,2.9,0.3\n")
    assert main(["torques", str(waypoints), "--base", "floating", "--track", "inertial"]) == 2
    err = capsys.readouterr().err
    assert "out of its range" in err and err.count("\n") == 1


def test_floating_simulation_reports_and_stops_at_joint_range_events(tmp_path, capsys):
    """Joint 1 is driven past +90 deg: the event time lies where the table's q1 crosses the limit."""
    out = tmp_path / "s.csv"
    argv = ["simulate", "--torque", "300,100,50", "--duration", "3", "--dt", "0.01", "--base", "floating"]
    assert main([*argv, "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    table = np.genfromtxt(out, delimiter=",", names=True)
    limit = np.pi / 2  # the URDF's range of joint 1 (independent of the code: urdf/spacearm.urdf says +-90 deg)
    crossing = int(np.argmax(table["q1"] > limit))
    first = summary["events"][0]
    assert first["joint"] == 1 and first["bound"] == "upper" and abs(first["limit_rad"] - limit) < 1e-12
    assert table["t"][crossing - 1] <= first["t_s"] <= table["t"][crossing], (first, crossing)
    assert not summary["stopped_at_limit"] and summary["t_end_s"] == 3.0
    assert main([*argv, "--stop-at-limits", "--json"]) == 0
    stopped = json.loads(capsys.readouterr().out)
    assert stopped["stopped_at_limit"] and abs(stopped["t_end_s"] - first["t_s"]) < 1e-9
    assert abs(stopped["q_final_rad"][0] - limit) < 1e-6


def test_floating_simulation_takes_the_user_tolerances(capsys):
    """--rtol and --atol are the user's (not clamped to the defaults); below MIN_RTOL is refused."""
    argv = ["simulate", "--torque", "10,2,0.5", "--duration", "2", "--base", "floating", "--json"]
    results = []
    for tolerances in ([], ["--rtol", "1e-5", "--atol", "1e-7"]):
        assert main([*argv, *tolerances]) == 0
        results.append(json.loads(capsys.readouterr().out))
    assert results[0]["momentum_drift_relative"] < MOMENTUM_RTOL
    assert results[1]["momentum_drift_relative"] > 10 * results[0]["momentum_drift_relative"]
    assert main([*argv, "--rtol", "1e-20"]) == 2
    err = capsys.readouterr().err
    assert "MIN_RTOL" in err and err.count("\n") == 1


def test_momentum_drift_of_an_arm_at_rest_is_not_rounding_over_rounding(floating_arm):
    for torque in (0.0, 1e-300):
        still = simulate_floating(floating_arm, np.array([torque, 0.0, 0.0]), duration=1.0, dt=0.5)
        assert still.momentum_drift < MOMENTUM_RTOL, (torque, still.momentum_drift)


def test_an_impossible_satellite_inertia_is_one_warning_line(capsys):
    argv = ["simulate", "--torque", "1,1,1", "--base", "floating", "--base-inertia", "1,1,100", "--duration", "0.2"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert err.startswith("spacearm: warning: link satellite:") and "triangle inequality" in err
    assert err.count("\n") == 1 and "InertiaWarning" not in err and ".py:" not in err, err


def test_a_payload_on_the_floating_arm(tmp_path, capsys):
    """The payload rides on the satellite-borne arm: a 1e9 kg satellite gives the fixed-base payload torques,
    the default satellite keeps the momentum at zero, and a payload on the satellite itself is refused."""
    waypoints = tmp_path / "w.csv"
    waypoints.write_text(XYZ)
    tables = {}
    for name, extra in (
        ("fixed", []),
        ("heavy", ["--base", "floating", "--base-mass", "1e9", "--base-inertia", "1e12,1e12,1e12"]),
        ("free", ["--base", "floating"]),
        ("free_empty", ["--base", "floating", "--payload", "0"]),
    ):
        out = tmp_path / f"{name}.csv"
        payload = [] if "--payload" in extra else ["--payload", "50"]
        assert main(["torques", str(waypoints), *payload, *extra, "--rate", "20", "--out", str(out), "--json"]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert name == "fixed" or summary["max_momentum"] < 1e-9
        tables[name] = np.genfromtxt(out, delimiter=",", names=True)
    tau = [f"tau{j}" for j in (1, 2, 3)]
    for column in tau:
        np.testing.assert_allclose(tables["heavy"][column], tables["fixed"][column], rtol=1e-5, atol=1e-6)
    assert max(np.max(np.abs(tables["free"][c] - tables["free_empty"][c])) for c in tau) > 0.1  # it weighs
    assert main(["torques", str(waypoints), "--payload", "5", "--frame", "base_link", "--base", "floating"]) == 2
    assert "fixed to the base" in capsys.readouterr().err


def test_a_second_pass_over_a_floating_plan_starts_the_satellite_again(arm_robot):
    """Found by review: the waypoint records and the base's attitude carried over from one pass to the next."""
    from spacearm_pin.motion.waypoints import Waypoints

    w = Waypoints(Path("w"), "xyz", np.loadtxt(XYZ.splitlines()[1:], delimiter=",")[:, 1:],
                  np.array([0.0, 6.0, 12.0]), [2, 3, 4])  # fmt: skip
    plan = plan_profile(w, arm_robot, rate=10, floating=load_floating_robot(with_visuals=False))
    first = np.concatenate(list(plan.blocks()))
    summary = plan.floating_summary()
    second = np.concatenate(list(plan.blocks()))
    np.testing.assert_array_equal(first, second)
    assert plan.floating_summary() == summary and summary["waypoint_miss_inertial_m"] is not None
