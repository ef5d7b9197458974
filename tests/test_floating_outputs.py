"""What the floating-base commands say and write: which speed is which, where the satellite's parameters
came from, one column order for every table, the viewer showing a floating profile floating."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import load_robot
from spacearm_pin.cli import main
from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_dynamics import generalized_inertia

#: Untimed Cartesian waypoints of the arm (timed by --speed, 0.3 m/s by default).
WAYPOINTS = "x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.3,0.9\n"
#: The columns, written out by hand, of the four tables (the arm: 3 joints).
JOINTS = [f"{p}{k}" for p in ("q", "dq") for k in (1, 2, 3)]
TAU = ["tau1", "tau2", "tau3"]
DDQ = ["ddq1", "ddq2", "ddq3"]
BASE = [f"base_{c}" for c in ("x", "y", "z", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz")]
EXPECTED_HEADERS = {
    "torques": ["t", *JOINTS, *DDQ, *TAU, "x", "y", "z", "tip_speed", "power"],
    "torques floating": ["t", *JOINTS, *DDQ, *TAU, "x", "y", "z", "tip_speed", "power", *BASE],
    "simulate": ["t", *JOINTS, *TAU, "kinetic", "work"],
    "simulate floating": ["t", *JOINTS, *TAU, "kinetic", "work", "x", "y", "z", *BASE],
}
#: The documented superset order (README, "Motion"): every table is a subsequence of it.
SUPERSET = ["t", *JOINTS, *DDQ, *TAU, "kinetic", "work", "x", "y", "z", "tip_speed", "power", *BASE]


def _run(capsys, *argv: str) -> dict:
    code = main([*argv, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def _table(path) -> tuple[list[str], np.ndarray]:
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


@pytest.fixture(scope="module")
def floating_profile(tmp_path_factory):
    """``torques --base floating`` of the untimed waypoints: its summary, header and rows."""
    folder = tmp_path_factory.mktemp("speeds")
    (folder / "w.csv").write_text(WAYPOINTS)
    out = folder / "p.csv"
    with pytest.MonkeyPatch.context() as mp:
        import io
        import sys

        buffer = io.StringIO()
        mp.setattr(sys, "stdout", buffer)
        code = main(["torques", str(folder / "w.csv"), "--base", "floating", "--rate", "50", "--json", "--out",
                     str(out)])  # fmt: skip
    assert code == 0
    header, table = _table(out)
    return json.loads(buffer.getvalue()), header, table, out


def test_the_floating_summary_says_which_tip_speed_is_which(floating_profile):
    """--speed times the tool's speed relative to the satellite; the tip_speed column is the inertial one.

    The base-frame speed is rebuilt independently from the CSV's joints by Pinocchio's fixed-base
    frame Jacobian, the joints' share of their limits from the CSV's rates and the URDF's limits.
    """
    summary, header, table, _ = floating_profile
    assert summary["tip_speed_frame"] == "inertial" and summary["timing_speed_frame"] == "base"
    arm = load_robot(with_visuals=False)
    model, data = arm.model, arm.data
    fid = model.getFrameId("tool")
    q, qd = table[:, 1:4], table[:, 4:7]
    relative = []
    for qi, vi in zip(q, qd, strict=True):
        jac = pin.computeFrameJacobian(model, data, qi, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        relative.append(np.linalg.norm(jac[:3] @ vi))
    base_peak = summary["peak_tip_speed_base_frame_m_s"]
    assert max(relative) <= base_peak * (1 + 1e-9) and max(relative) > 0.3 * (1 - 2e-3)
    assert base_peak == pytest.approx(0.3, rel=1e-4)  # the speed --speed (0.3 m/s) times
    inertial = table[:, header.index("tip_speed")]
    assert summary["peak_tip_speed_inertial_m_s"] == summary["peak_tip_speed_m_s"] >= np.max(inertial)
    assert summary["peak_tip_speed_inertial_m_s"] < 0.8 * base_peak  # the satellite's reaction slows the tool
    fraction = np.max(np.abs(qd) / model.velocityLimit)
    assert fraction <= summary["peak_joint_speed_fraction_of_limit"] <= fraction * (1 + 1e-2)
    (note,) = [n for n in summary["interpolation"]["notes"] if "--speed" in n]
    assert "relative to the satellite, in the base frame" in note and "hold the motion below" not in note
    assert f"{summary['peak_tip_speed_inertial_m_s']:.4g} m/s" in note
    assert f"{summary['peak_joint_speed_fraction_of_limit']:.3g} of their speed limits" in note


def test_a_fixed_base_summary_has_the_same_speed_keys(tmp_path, capsys):
    (tmp_path / "w.csv").write_text(WAYPOINTS)
    summary = _run(capsys, "torques", str(tmp_path / "w.csv"), "--rate", "20")
    assert summary["tip_speed_frame"] == summary["timing_speed_frame"] == "base"
    assert summary["peak_tip_speed_base_frame_m_s"] == summary["peak_tip_speed_inertial_m_s"]
    assert summary["peak_tip_speed_m_s"] == summary["peak_tip_speed_base_frame_m_s"]
    assert not any("--speed" in note for note in summary["interpolation"]["notes"])  # timed at 0.3 m/s: no note


def test_a_robot_without_a_power_limit_says_so_once(tmp_path, capsys):
    (tmp_path / "w.csv").write_text("x,y,z\n0.4,0.1,0.4\n0.3,-0.3,0.5\n")
    assert main(["torques", str(tmp_path / "w.csv"), "--robot", "ur5", "--rate", "20"]) == 0
    lines = capsys.readouterr().out.splitlines()
    (power,) = [line for line in lines if line.startswith("peak power")]
    assert power.endswith(" W (no limit)") and power.count("no limit") == 1
    (tip,) = [line for line in lines if line.startswith("peak tip speed")]
    assert tip.endswith(" m/s (no limit)")


#: The default satellite: a uniform cube of edge S [m] and mass M [kg] (urdf/spacearm.urdf's base_link).
CUBE_EDGE, CUBE_MASS = 2.0, 2500.0


def test_a_mass_alone_scales_the_satellite_inertia(tmp_path, capsys):
    """--base-mass 500: the same 2 m cube at 500 kg, I = m s^2 / 6 = 333.33 kg m^2 (by hand), and said."""
    by_hand = 500.0 * CUBE_EDGE**2 / 6.0
    assert by_hand == pytest.approx(333.3333333)
    robot = load_floating_robot(base_mass=500.0, with_visuals=False)
    np.testing.assert_allclose(robot.satellite.inertia, by_hand * np.eye(3), rtol=1e-14)
    assert robot.satellite.source == {"mass": "argument", "com": "urdf", "inertia": "scaled"}
    default = load_floating_robot(with_visuals=False)
    np.testing.assert_allclose(default.satellite.inertia, CUBE_MASS * CUBE_EDGE**2 / 6.0 * np.eye(3), rtol=1e-12)
    assert default.satellite.source["inertia"] == "urdf"
    given = load_floating_robot(base_mass=500.0, base_inertia=(10.0, 20.0, 30.0), with_visuals=False)
    np.testing.assert_allclose(given.satellite.inertia, np.diag([10.0, 20.0, 30.0]))
    assert given.satellite.source["inertia"] == "argument"
    # the model carries it: Pinocchio's composite of the root body is the satellite's plus the default's
    # fixed parts, which the mass change leaves alone
    moved = robot.model.inertias[1].toDynamicParameters() - default.model.inertias[1].toDynamicParameters()
    centre = np.array([0.0, 0.0, -CUBE_EDGE / 2])
    small, large = (pin.Inertia(m, centre, m * CUBE_EDGE**2 / 6.0 * np.eye(3)) for m in (500.0, CUBE_MASS))
    np.testing.assert_allclose(moved, small.toDynamicParameters() - large.toDynamicParameters(), atol=1e-9)
    # the commands say where each parameter came from, in the text and in --json
    (tmp_path / "w.csv").write_text(WAYPOINTS)
    summary = _run(capsys, "simulate", "--base", "floating", "--base-mass", "500", "--torque", "1,0,0",
                   "--duration", "0.2")  # fmt: skip
    assert summary["satellite"]["source"]["inertia"] == "scaled"
    assert summary["satellite"]["inertia_scaled_from"] == {"mass_kg": CUBE_MASS, "source": "urdf"}
    np.testing.assert_allclose(summary["satellite"]["inertia_kg_m2"], by_hand * np.eye(3), rtol=1e-14)
    assert main(["torques", str(tmp_path / "w.csv"), "--base", "floating", "--base-mass", "500", "--rate", "5"]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("satellite: mass")]
    assert "mass 500 kg (given)" in line and "333.333, 333.333, 333.333 kg m^2" in line
    assert "the URDF's 2500 kg body's, scaled to 500 kg" in line and "(the URDF's)" in line


def test_a_root_link_without_inertial_scales_the_default_cube(write_urdf):
    """No <inertial> on the root: the default 2 m cube, at the mass given: 100 * 2^2 / 6 kg m^2."""
    path = write_urdf(
        '<?xml version="1.0"?><robot name="r"><link name="sat"/>'
        '<link name="arm"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
        '<joint name="j" type="revolute"><parent link="sat"/><child link="arm"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    robot = load_floating_robot(path, base_mass=100.0, with_visuals=False)
    np.testing.assert_allclose(robot.satellite.inertia, 100.0 * 4.0 / 6.0 * np.eye(3), rtol=1e-14)
    assert robot.satellite.source == {"mass": "argument", "com": "default", "inertia": "scaled"}
    assert "the default 2500 kg body's, scaled to 100 kg" in robot.satellite.describe()


@pytest.fixture(scope="module")
def four_tables(tmp_path_factory, floating_profile):
    folder = tmp_path_factory.mktemp("tables")
    (folder / "w.csv").write_text(WAYPOINTS)
    paths = {name: folder / f"{name.replace(' ', '_')}.csv" for name in EXPECTED_HEADERS}
    paths["torques floating"] = floating_profile[3]
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["torques", str(folder / "w.csv"), "--rate", "20", "--out", str(paths["torques"])]) == 0
        sim = ["simulate", "--torque", "10,2,0.5", "--duration", "2", "--dt", "0.01"]
        assert main([*sim, "--out", str(paths["simulate"])]) == 0
        assert main([*sim, "--base", "floating", "--out", str(paths["simulate floating"]), "--json"]) == 0
    return paths


def test_every_table_follows_the_one_column_order(four_tables):
    for name, path in four_tables.items():
        header = path.read_text().splitlines()[0].split(",")
        assert header == EXPECTED_HEADERS[name], name
        positions = [SUPERSET.index(c) for c in header]
        assert positions == sorted(positions), name  # a subsequence of the documented order


def test_the_floating_simulation_has_kinetic_energy_work_and_the_final_state(four_tables, capsys):
    """T = 1/2 qd^T H*(q) qd at zero momentum (the generalized inertia, not Pinocchio's kinetic energy
    of the full state the simulation uses) and W by the trapezoid rule on tau . qd of the rows."""
    header, table = _table(four_tables["simulate floating"])
    col = {name: k for k, name in enumerate(header)}
    robot = load_floating_robot(with_visuals=False)
    q, qd, tau = table[:, 1:4], table[:, 4:7], table[:, 7:10]
    h_star = generalized_inertia(robot, q[::20])
    by_reduction = 0.5 * np.einsum("ni,nij,nj->n", qd[::20], h_star, qd[::20])
    np.testing.assert_allclose(table[::20, col["kinetic"]], by_reduction, rtol=1e-9, atol=1e-12)
    power = np.sum(tau * qd, axis=1)
    trapezoid = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(table[:, 0]))])
    np.testing.assert_allclose(table[:, col["work"]], trapezoid, atol=1e-4 * np.max(np.abs(trapezoid)))
    summary = _run(capsys, "simulate", "--torque", "10,2,0.5", "--duration", "2", "--dt", "0.01",
                   "--base", "floating")  # fmt: skip
    np.testing.assert_allclose(summary["v_final_rad_s"], qd[-1], rtol=1e-12)
    energy = summary["energy"]
    assert energy["work_J"] == pytest.approx(table[-1, col["work"]], rel=1e-12)
    last = 0.5 * qd[-1] @ generalized_inertia(robot, q[-1]) @ qd[-1]  # from rest: T(0) = 0
    assert energy["delta_kinetic_J"] == pytest.approx(last, rel=1e-9)
    assert energy["delta_kinetic_J"] == pytest.approx(table[-1, col["kinetic"]] - table[0, col["kinetic"]], rel=1e-12)
    assert energy["balance_error_J"] < 1e-7 and energy["work_J"] > 0.1
    assert main(["simulate", "--torque", "10,2,0.5", "--duration", "2", "--base", "floating"]) == 0
    text = capsys.readouterr().out
    assert "final qd [rad/s]" in text and "energy: work" in text and "satellite: mass 2500 kg" in text


def test_the_viewer_reads_the_new_floating_simulation(four_tables):
    from spacearm_pin.viewer.motion_file import read_motion_csv

    header, table = _table(four_tables["simulate floating"])
    motion = read_motion_csv(four_tables["simulate floating"])
    start = header.index("base_x")
    np.testing.assert_allclose(motion.base_pose, table[:, start : start + 7], rtol=1e-15, atol=1e-15)
    np.testing.assert_array_equal(motion.columns["kinetic"], table[:, header.index("kinetic")])
    np.testing.assert_array_equal(motion.q, table[:, 1:4])


def test_view_shows_a_profile_with_base_columns_floating(floating_profile, tmp_path, capsys, monkeypatch):
    """Without --base floating: drawn floating (the satellite robot handed to the page), and said on stderr."""
    from spacearm_pin.model.floating import FloatingRobot
    from spacearm_pin.viewer import scene

    seen = {}

    def page(robot, motion, *, frame=None, floating=None, pose_time=None):
        seen.update(motion=motion, floating=floating)
        return "<html></html>"

    monkeypatch.setattr(scene, "static_html", page)
    profile = floating_profile[3]
    assert main(["view", str(profile), "--html", str(tmp_path / "v.html")]) == 0
    err = capsys.readouterr().err
    assert "shown with the satellite free" in err and "base_x..base_qw" in err
    assert isinstance(seen["floating"], FloatingRobot) and seen["motion"].base_pose is not None


def test_view_refuses_a_fixed_base_profile_with_base_floating(four_tables, tmp_path, capsys):
    out = tmp_path / "v.html"
    assert main(["view", str(four_tables["torques"]), "--base", "floating", "--html", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("spacearm: error: ")
    assert "leave out --base floating" in err[0] and not out.exists()
