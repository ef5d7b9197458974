"""Hostile numbers and files given to torques, simulate, plan and view: bounded work, no NaN, one line.

Each case runs the command line in a subprocess with its outputs pointed into a temporary folder,
then checks the exit status, a single stderr line without a traceback, and that the folder holds
exactly what it held before (no output, no temporary file, the user's files untouched).
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from spacearm_pin.motion.planners import MAX_PLAN_POINTS
from spacearm_pin.motion.profiles import MAX_PROFILE_ROWS, MIN_SEGMENT_DURATION

from .hostile import assert_one_line_error, assert_unchanged, run_cli, snapshot

XYZ = "x,y,z\n2.5,0,0.3\n2.0,0.8,0.6\n"


def _refused(tmp_path, argv, fragments, files=None):
    """Run ``argv`` in ``tmp_path`` (after writing ``files``) and assert a clean refusal."""
    for name, text in (files or {}).items():
        (tmp_path / name).write_text(text)
    before = snapshot(tmp_path)
    line = assert_one_line_error(run_cli(argv, cwd=tmp_path), 2, fragments)
    assert_unchanged(before, tmp_path)
    return line


@pytest.mark.parametrize(
    ("csv", "options", "fragments"),
    [
        ("t,q1,q2,q3\n0,0,0,0\n1e-300,0.1,0,0\n", [],
         ["1e-300 s apart", f"MIN_SEGMENT_DURATION = {MIN_SEGMENT_DURATION:g}"]),
        ("t,q1,q2,q3\n0,0,0,0\n1e308,0.1,0,0\n", [], ["row 3: time 1e308 s", "MAX_WAYPOINT_TIME = 1e+06 s"]),
        ("t,q1,q2,q3\n0,0,0,0\n1e9,0.1,0,0\n", [], ["row 3: time 1e9 s", "subtract the start time"]),
        ("t,q1,q2,q3\n0,0,0,0\n1e6,0.1,0,0\n", [],
         ["would have 1e+08 rows", f"MAX_PROFILE_ROWS = {MAX_PROFILE_ROWS}", "lower --rate"]),
        ("t,q1,q2,q3\n1e15,0,0,0\n1000000000000001,0.1,0,0\n", [], ["MAX_WAYPOINT_TIME"]),
        (XYZ, ["--rate", "1e9"], ["rows, more than MAX_PROFILE_ROWS", "at 1e+09 Hz: lower --rate"]),
        (XYZ, ["--rate", "2e6"], ["rows, more than MAX_PROFILE_ROWS"]),  # was a 6 GB temporary file
        (XYZ, ["--speed", "1e-300"], ["more than MAX_WAYPOINT_TIME", "raise --speed"]),
        ("x,y,z\n2.5,0,0.3\nnan,0.8,0.6\n", [], ["row 3", "'nan' is not a finite number"]),
        ("x,y,z\n2.5,0,0.3\n1e999,0.8,0.6\n", [], ["row 3", "'1e999' is not a finite number"]),
        ("x,y,z\n2.5,0,0.3\n-1e300,0.8,0.6\n", [], ["row 3", "outside the workspace"]),
        ("\x00\x01\x02garbage\n", [], ["unknown column"]),
        ("", [], ["is empty"]),
    ],
    ids=["t-1e-300", "t-1e308", "t-1e9", "t-1e6", "t-1e15-plus-1", "rate-1e9", "rate-1e6", "speed-1e-300",
         "nan-cell", "1e999-cell", "huge-cell", "binary", "empty"],
)  # fmt: skip
def test_torques_refuses_cleanly(tmp_path, csv, options, fragments):
    argv = ["torques", "w.csv", "--out", "p.csv", "--plot", "p.png", *options]
    _refused(tmp_path, argv, fragments, {"w.csv": csv})


def test_torques_on_a_folder_or_a_utf16_file(tmp_path):
    (tmp_path / "folder.csv").mkdir()
    _refused(tmp_path, ["torques", "folder.csv", "--out", "p.csv"], "is a folder")
    (tmp_path / "w16.csv").write_bytes(XYZ.encode("utf-16"))
    _refused(tmp_path, ["torques", "w16.csv", "--out", "p.csv"], "cannot be read")


def test_a_utf8_bom_is_accepted_by_torques_and_view(tmp_path):
    """Spreadsheet programs write a byte-order mark; it was read as part of the column name."""
    (tmp_path / "w.csv").write_bytes(b"\xef\xbb\xbf" + XYZ.encode())
    proc = run_cli(["torques", "w.csv", "--out", "p.csv", "--json"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    profile = (tmp_path / "p.csv").read_text()
    (tmp_path / "p_bom.csv").write_bytes(b"\xef\xbb\xbf" + profile.encode())
    proc = run_cli(["view", "p_bom.csv", "--waypoints", "w.csv", "--html", "v.html"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "v.html").stat().st_size > 10_000


def test_torques_strict_gates_on_the_limits(tmp_path):
    (tmp_path / "fast.csv").write_text("t,q1,q2,q3\n0,0,0,0\n0.5,1.2,0.5,-0.5\n")  # far too fast for table 1
    (tmp_path / "slow.csv").write_text("t,q1,q2,q3\n0,0,0,0\n60,0.1,0,0\n")
    report = run_cli(["torques", "fast.csv"], cwd=tmp_path)
    assert report.returncode == 0 and "EXCEEDED" in report.stdout
    assert "add --strict to exit 1 when a limit is exceeded" in report.stdout
    strict = run_cli(["torques", "fast.csv", "--strict"], cwd=tmp_path)
    assert strict.returncode == 1 and "(--strict: exit status 1)" in strict.stdout
    strict_json = run_cli(["torques", "fast.csv", "--strict", "--json"], cwd=tmp_path)
    assert strict_json.returncode == 1 and json.loads(strict_json.stdout)["within_all_limits"] is False
    met = run_cli(["torques", "slow.csv", "--strict"], cwd=tmp_path)
    assert met.returncode == 0 and "all limits met (--strict: exit status 0)" in met.stdout


def test_a_very_short_motion_reports_its_real_peaks(tmp_path):
    """A motion of 19 us: at 100 Hz its only rows are its two ends, at rest.

    The peaks were those of the rows (all zero, "ok"); they are now taken between the rows too.
    """
    (tmp_path / "w.csv").write_text("t,x,y,z\n0,2.5,0.0,0.3\n1.9e-5,2.0,0.8,0.6\n")
    proc = run_cli(["torques", "w.csv", "--json"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["samples"] == 2
    assert summary["peak_tip_speed_m_s"] > 1e4  # about 1.2 m in 19 us
    assert summary["within_tip_speed_limit"] is False and summary["within_velocity_limits"] is False


def test_an_absurd_speed_is_held_by_the_joints_speed_limits(tmp_path):
    """--speed 1e300 timed the motion in 1e-300 s (refused); the joints' limits now set its time."""
    (tmp_path / "w.csv").write_text(XYZ)
    proc = run_cli(["torques", "w.csv", "--speed", "1e300", "--json"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["duration_s"] > 0.1 and summary["within_velocity_limits"]
    assert any("hold the motion below --speed" in note for note in summary["interpolation"]["notes"])


@pytest.mark.parametrize(
    ("options", "fragments"),
    [
        (["--duration", "1e9"], ["would have 1e+10 rows", "MAX_ROWS", "raise --dt or shorten --duration"]),
        (["--dt", "1e-9"], ["would have 5e+09 rows", "MAX_ROWS"]),
        (["--duration", "1e308", "--dt", "1e-308"], ["infinitely many rows"]),
        (["--rtol", "1e-300"], ["MIN_RTOL"]),
        (["--rtol", "1"], ["below 1 (a relative error of 100 %)"]),  # found by fuzzing: accepted silently
        (["--rtol", "1e300", "--base", "floating"], ["below 1"]),
        (["--v0", "1e300,0,0"], ["the motion overflows at t = 0 s"]),
        (["--torque", "nan,0,0"], ["--torque 'nan,0,0': expected finite numbers"]),
        (["--torque", "1_0,0,0"], ["--torque '1_0,0,0': expected comma-separated decimal numbers"]),
        (["--q0", "1e999,0,0"], ["--q0 '1e999,0,0': expected finite numbers"]),
        (["--q0", ""], ["--q0 '': expected comma-separated numbers"]),
        (["--duration", "inf"], ["must be a finite number > 0"]),
        (["--dt", "-1"], ["must be a finite number > 0"]),
    ],
    ids=["duration-1e9", "dt-1e-9", "duration-1e308", "rtol-1e-300", "rtol-1", "rtol-1e300-floating", "v0-1e300",
         "torque-nan", "torque-1_0", "q0-1e999", "q0-empty", "duration-inf", "dt-negative"],
)  # fmt: skip
def test_simulate_refuses_cleanly(tmp_path, options, fragments):
    argv = ["simulate", "--torque", "1,1,1", "--out", "s.csv", "--plot", "s.png", *options]
    if options[0] == "--torque":
        argv = ["simulate", "--out", "s.csv", *options]
    _refused(tmp_path, argv, fragments)


def test_simulate_bounds_the_integration_effort(monkeypatch):
    """A fast spinning arm over a long time needed millions of steps (7 minutes): bounded by a named limit."""
    import spacearm_pin.motion.simulate as sim
    from spacearm_pin import load_robot
    from spacearm_pin.exceptions import SpacearmError

    monkeypatch.setattr(sim, "MAX_RHS_EVALUATIONS", 3000)
    model = load_robot(with_visuals=False).model
    with pytest.raises(SpacearmError, match="more than MAX_RHS_EVALUATIONS = 3000 evaluations"):
        sim.simulate(model, np.array([1000.0, 1000.0, 1000.0]), duration=100.0, dt=1.0)


def test_simulate_a_vanishing_duration_has_its_two_rows():
    """--duration 1e-300 with the default step crashed (AttributeError on an empty solution)."""
    from spacearm_pin import load_robot
    from spacearm_pin.motion.simulate import simulate

    result = simulate(load_robot(with_visuals=False).model, np.ones(3), duration=1e-300, dt=0.1)
    assert result.t.tolist() == [0.0, 1e-300]
    assert np.all(np.isfinite(result.q))


@pytest.mark.parametrize(
    ("options", "fragments"),
    [
        (["--method", "linear", "--step", "1e-12"], ["points, more than MAX_PLAN_POINTS", "raise --step"]),
        (["--method", "linear", "--points", "1000000000"], [f"MAX_PLAN_POINTS = {MAX_PLAN_POINTS}", "lower --points"]),
        (["--method", "smooth", "--speed", "1e-300"], ["MAX_PLAN_POINTS", "raise --speed"]),
        (["--method", "linear", "--start=1e308,0,0", "--goal=-1e308,0,0"], ["their distance overflows"]),
        (["--method", "linear", "--goal", "nan,0,0"], ["--goal 'nan,0,0': expected finite numbers"]),
    ],
    ids=["step-1e-12", "points-1e9", "smooth-speed-1e-300", "overflowing-distance", "nan-goal"],
)
def test_plan_refuses_cleanly(tmp_path, options, fragments):
    argv = ["plan", "--geometry-only", *options]
    if not any(o.startswith("--start") for o in options):
        argv += ["--start", "2.5,0,0.3"]
    if not any(o.startswith("--goal") for o in options):
        argv += ["--goal", "2,0.5,0.5"]
    _refused(tmp_path, argv, fragments)


def _profile(path, duration: float, rows: int) -> None:
    t = np.linspace(0.0, duration, rows)
    q = 0.5 * np.sin(np.outer(t / duration * 2 * np.pi, [1.0, 0.5, 0.3]))
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header="t,q1,q2,q3", comments="", fmt="%.9g")


def test_view_of_a_long_profile_is_bounded(tmp_path):
    """100 000 rows ending at t = 1e7 s: 3e8 animation frames before (and ~50 s for 100 000 rows)."""
    _profile(tmp_path / "long.csv", 1e7, 100_000)
    proc = run_cli(["view", "long.csv", "--html", "v.html"], cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "plays 8.34e+04 times faster" in proc.stderr  # 1e7 s in 3600 frames at 30 frames/s
    assert (tmp_path / "v.html").stat().st_size < 20_000_000


@pytest.mark.parametrize(
    ("plan", "fragments"),
    [
        ('{"points": [[2, 0, 0.3]], "goal": [NaN, 0, 0]}', ["goal [nan, 0.0, 0.0] is not finite"]),
        ('{"points": [[2, 0, 0.3]], "goal": [Infinity, 0, 0]}', ["is not finite"]),
        ('{"points": [[2, 0], [1, 1], [0, 0]]}', ["'points' has shape (3, 2)"]),
        ('{"points": ' + "[" * 100_000 + "]" * 100_000 + "}", ["nested too deeply"]),
        ('{"points": [[1e999, 0, 0]]}', ["a point is not finite"]),
        ("not json", ["expected JSON with a 'points' list"]),
    ],
    ids=["nan-goal", "inf-goal", "two-columns", "deeply-nested", "1e999-point", "not-json"],
)
def test_view_plan_refuses_cleanly(tmp_path, plan, fragments):
    files = {"plan.json": plan}
    _refused(tmp_path, ["view", "--demo", "--plan", "plan.json", "--html", "v.html"], fragments, files)


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["view", "--demo", "--waypoints", "", "--html", "v.html"], "--waypoints '': expected a file name"),
        (["view", "--demo", "--html", ""], "--html '': expected a file name"),
        (["view", "", "--html", "v.html"], "PROFILE.csv '': expected a file name"),
    ],
    ids=["waypoints", "html", "profile"],
)
def test_view_empty_names_are_errors(tmp_path, argv, fragment):
    _refused(tmp_path, argv, fragment)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["simulate", "--torque", "-1,0,0", "--q0", "-0.5,0,0", "--duration", "0.01", "--json"], None),
        (["simulate", "--torque", "-1e3,2,-.5", "--duration", "0.01", "--json"], None),
        (
            ["plan", "--method", "linear", "--start", "-1,0,0", "--goal", "-.5,-2e-1,0", "--json", "--geometry-only"],
            [-1.0, 0.0, 0.0],
        ),
    ],
    ids=["simulate-torque-q0", "simulate-exponent", "plan-start"],
)
def test_a_negative_first_number_is_a_value_not_an_option(tmp_path, argv, expected):
    proc = run_cli(argv, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    if argv[0] == "plan":
        assert data["start"] == expected and data["goal"] == [-0.5, -0.2, 0.0]
    else:
        assert data["torque_Nm"][0] < 0, data


def test_a_negative_non_finite_value_is_refused_as_not_finite(tmp_path):
    _refused(tmp_path, ["simulate", "--torque", "-inf,0,0"], "--torque '-inf,0,0': expected finite numbers")


def test_options_and_help_still_parse_beside_negative_values(tmp_path):
    proc = run_cli(["simulate", "-h"], cwd=tmp_path)
    assert proc.returncode == 0 and "--torque" in proc.stdout
    _refused(tmp_path, ["simulate", "--torque", "-x,0,0"], "--torque: expected one argument")


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--torque", "1,0,0", "--out", "", "--plot", ""],
        ["simulate", "--torque", "1,0,0", "--plot", "  "],
        ["torques", "w.csv", "--out", ""],
        ["verify", "--model", "closed-form", "--samples", "5", "--report", ""],
    ],
    ids=["simulate-out-plot", "simulate-blank-plot", "torques-out", "verify-report"],
)
def test_an_empty_output_name_is_refused(tmp_path, argv):
    line = _refused(tmp_path, argv, "empty name", {"w.csv": XYZ})
    assert "--out ''" in line or "--plot '  '" in line or "--report ''" in line


def test_non_regular_inputs_say_what_they_are(tmp_path):
    (tmp_path / "adir").mkdir()
    os.mkfifo(tmp_path / "fifo.csv")  # never opened: opening it would block
    cases = [
        (["torques", "adir"], "adir: is a folder"),
        (["torques", "/dev/null"], "/dev/null: is not a regular file (a character device)"),
        (["torques", "fifo.csv"], "fifo.csv: is not a regular file (a FIFO)"),
        (["torques", ""], "'': empty name"),
        (["torques", "missing.csv"], "missing.csv: file not found"),
        (["view", "/dev/zero", "--html", "x.html"], "/dev/zero: is not a regular file (a character device)"),
        (["view", "--demo", "--plan", "fifo.csv", "--html", "x.html"], "fifo.csv: is not a regular file (a FIFO)"),
    ]
    for argv, fragment in cases:
        _refused(tmp_path, argv, fragment)


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        (["--method", "linear", "--step", "0.1", "--points", "5"], "--points and --step"),
        (["--method", "bisection", "--points", "5"], "--points is not used by --method bisection"),
        (["--method", "smooth", "--step", "0.1"], "--step is not used by --method smooth"),
        (["--method", "linear", "--tol", "0.1"], "--tol is not used by --method linear"),
        (["--method", "smooth", "--tol", "0.1"], "--tol is not used by --method smooth"),
        (["--method", "bisection", "--speed", "0.3"], "--speed is not used by --method bisection"),
        (["--method", "linear", "--points", "5", "--speed", "0.3"], "--speed is not used by --method linear"),
    ],
    ids=["points-and-step", "points-bisection", "step-smooth", "tol-linear", "tol-smooth", "speed-bisection",
         "speed-linear-points"],
)  # fmt: skip
def test_plan_refuses_an_option_its_method_ignores(tmp_path, options, fragment):
    _refused(tmp_path, ["plan", "--start", "2.5,0,0.3", "--goal", "2,0.8,0.6", *options], fragment)


def test_plan_defaults_do_not_count_as_given(tmp_path):
    for method, extra in (("linear", ["--step", "0.5", "--speed", "0.2"]), ("bisection", ["--tol", "0.2"]),
                          ("smooth", [])):  # fmt: skip
        proc = run_cli(["plan", "--method", method, "--start", "2.5,0,0.3", "--goal", "2,0.8,0.6", *extra])
        assert proc.returncode == 0, proc.stderr


def test_a_wrong_robot_name_suggests_the_closest_in_a_short_line(tmp_path):
    line = _refused(tmp_path, ["info", "--robot", "talos_ful"], "did you mean talos_full_v2")
    assert len(line) < 300 and "spacearm info --list-robots" in line, line
    line = _refused(tmp_path, ["info", "--robot", "zzzzzzzz"], "no close name")
    assert len(line) < 300, line
