"""Browser inspection, tested in a real (headless) Chromium.

These tests skip only when no Chromium is installed (``.ci/run`` installs Debian's), and
then say so.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spacearm_pin import load_robot
from spacearm_pin.viewer.scene import demo_motion, static_html
from spacearm_pin.viewer.server import MeshcatServer, port_is_free

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="browser test not run: it needs Chromium, which only .ci/run installs (apt-get install chromium)",
)
#: Share of pixels that must differ for two screenshots to show different scenes.
MIN_CHANGED_SHARE = 0.005
#: Per-channel difference [0, 1] above which a pixel counts as changed.
PIXEL_TOL = 0.05


def _free_port() -> int:
    """A port nothing listens on now (the kernel's choice), for the live-server tests."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


#: The live-server tests' port, chosen when the tests start.
TEST_PORT = _free_port()


def screenshot(url: str, path: Path, profile: Path) -> np.ndarray:
    """Load a URL in headless Chromium, save a screenshot and return its pixels (H, W, 3)."""
    import matplotlib.image

    profile.mkdir(parents=True, exist_ok=True)
    subprocess.run(
        [
            CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={profile}", "--window-size=800,600", "--virtual-time-budget=4000",
            f"--screenshot={path}", url,
        ],
        check=True, capture_output=True, timeout=120,
    )  # fmt: skip
    return matplotlib.image.imread(path)[:, :, :3]


def changed_share(a: np.ndarray, b: np.ndarray) -> float:
    """Share of pixels whose colour differs by more than PIXEL_TOL."""
    return float(np.mean(np.max(np.abs(a - b), axis=2) > PIXEL_TOL))


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def static_pages(robot, tmp_path_factory):
    folder = tmp_path_factory.mktemp("pages")
    motion = demo_motion(robot)
    pages = {
        "empty": static_html(robot, None),
        "start": static_html(robot, motion, pose_time=0.0),
        "end": static_html(robot, motion, pose_time=float(motion.t[-1])),
        "animated": static_html(robot, motion),
    }
    paths = {}
    for name, html in pages.items():
        paths[name] = folder / f"{name}.html"
        paths[name].write_text(html)
    return paths


@needs_chromium
def test_static_page_draws_the_arm_and_it_moves(static_pages, tmp_path):
    shots = {
        name: screenshot(path.as_uri(), tmp_path / f"{name}.png", tmp_path / name)
        for name, path in static_pages.items()
    }
    assert changed_share(shots["start"], shots["empty"]) > MIN_CHANGED_SHARE
    assert changed_share(shots["animated"], shots["empty"]) > MIN_CHANGED_SHARE
    assert changed_share(shots["start"], shots["end"]) > MIN_CHANGED_SHARE


def test_static_page_is_self_contained(static_pages):
    html = static_pages["animated"].read_text()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert not re.search(r"""src=["']https?://""", html)


def _listeners(pid: int) -> list[str]:
    """Local addresses of the TCP sockets a process listens on (from ``ss -ltnp``)."""
    out = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True, check=True).stdout
    return [line.split()[3] for line in out.splitlines() if f"pid={pid}," in line]


def _start_view(*argv: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "spacearm_pin", "view", *argv],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    url = proc.stdout.readline().strip()
    if not url.startswith("http"):
        proc.kill()
        raise AssertionError(f"no URL printed: {url!r} {proc.stderr.read()}")
    return proc, url


def _no_meshcat_processes() -> bool:
    out = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
    return "meshcat.servers.zmqserver" not in out


@needs_chromium
def test_live_server_loopback_only_draws_and_stops_on_ctrl_c(static_pages, tmp_path):
    assert port_is_free(TEST_PORT)
    proc, url = _start_view("--demo", "--port", str(TEST_PORT), "--for", "120")
    try:
        assert url == f"http://127.0.0.1:{TEST_PORT}/static/"
        listeners = _listeners(proc.pid)
        assert f"127.0.0.1:{TEST_PORT}" in listeners
        assert listeners and all(addr.startswith("127.0.0.1:") for addr in listeners), listeners
        live = screenshot(url, tmp_path / "live.png", tmp_path / "live")
        empty = screenshot(static_pages["empty"].as_uri(), tmp_path / "empty.png", tmp_path / "empty")
        assert changed_share(live, empty) > MIN_CHANGED_SHARE
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert port_is_free(TEST_PORT)
    assert _no_meshcat_processes()
    with pytest.raises(ProcessLookupError):
        os.kill(proc.pid, 0)


def test_for_seconds_ends_cleanly():
    proc, _ = _start_view("--demo", "--port", str(TEST_PORT), "--for", "1")
    assert proc.wait(timeout=30) == 0
    assert "stopped" in proc.stderr.read()
    assert port_is_free(TEST_PORT) and _no_meshcat_processes()


def test_busy_port():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", TEST_PORT))
        busy.listen()
        proc = subprocess.run(
            [sys.executable, "-m", "spacearm_pin", "view", "--demo", "--port", str(TEST_PORT), "--for", "1"],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1
        assert f"port {TEST_PORT}: is busy" in proc.stderr and "Traceback" not in proc.stderr
    with MeshcatServer() as first, MeshcatServer() as second:
        assert second.port > first.port


def test_busy_default_port_takes_the_next():
    with MeshcatServer() as first:
        proc, url = _start_view("--demo", "--for", "1")
        assert url != first.web_url and url.startswith("http://127.0.0.1:")
        assert proc.wait(timeout=30) == 0


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["{missing}"], "file not found"),
        (["{no_t}"], "missing column(s) t"),
        (["{no_q}"], "has 1 joint column(s)"),
        (["--demo", "--port", "70000"], "port 70000: expected a TCP port"),
        (["--demo", "--port", "0"], "port 0: expected a TCP port"),
        ([], "give a PROFILE.csv or --demo"),
        (["--demo", "--html", "/no/such/dir/x.html"], "does not exist"),
    ],
)
def test_bad_input(tmp_path, argv, fragment):
    no_t = tmp_path / "no_t.csv"
    no_t.write_text("q1,q2,q3\n0,0,0\n0.1,0,0\n")
    no_q = tmp_path / "no_q.csv"
    no_q.write_text("t,q1\n0,0\n1,0.1\n")
    args = [a.format(missing=tmp_path / "none.csv", no_t=no_t, no_q=no_q) for a in argv]
    proc = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", "view", *args, "--for", "1"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert fragment in proc.stderr
    assert _no_meshcat_processes()


def test_html_export_of_a_profile(tmp_path, capsys):
    from spacearm_pin.cli import main

    profile = tmp_path / "profile.csv"
    waypoints = tmp_path / "w.csv"
    waypoints.write_text("x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n")
    assert main(["torques", str(waypoints), "--out", str(profile), "--rate", "20"]) == 0
    capsys.readouterr()
    plan = tmp_path / "plan.json"
    assert main(["plan", "--method", "bisection", "--start", "2.5,0,0.3", "--goal", "2.0,0.8,0.6", "--json"]) == 0
    plan.write_text(capsys.readouterr().out)
    out = tmp_path / "motion.html"
    argv = ["view", str(profile), "--waypoints", str(waypoints), "--plan", str(plan), "--html", str(out)]
    assert main(argv) == 0
    html = out.read_text()
    assert "MeshCat.Viewer" in html and len(html) > 100_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.html", "plan.json", "profile.csv", "w.csv"]


def test_scene_holds_the_arm_path_points_and_animation(robot):
    from dataclasses import replace

    from meshcat.servers.tree import find_node, walk

    from spacearm_pin.viewer.scene import build_scene

    motion = replace(demo_motion(robot), planner_points=np.array([[2.0, 0.0, 0.5], [2.1, 0.1, 0.5]]))
    with MeshcatServer(serve_web=False) as server:
        vis = build_scene(server.zmq_url, robot, motion)
        vis.window.zmq_socket.close()
        tree = server._bridge.tree
        for path in (
            ["meshcat", "motion", "tool_path"],
            ["meshcat", "motion", "capture_tolerance"],
            ["meshcat", "motion", "planner", "1"],
        ):
            assert find_node(tree, path).object is not None, path
        assert len(find_node(tree, ["meshcat", "motion", "waypoints"])) == len(motion.waypoints)
        assert any(node.animation is not None for node in walk(tree))
        arm = find_node(tree, ["meshcat", "spacearm"])
        assert sum(1 for node in walk(arm) if node.object is not None) == robot.visual_model.ngeoms


@pytest.fixture(scope="module")
def ur5_pages(tmp_path_factory):
    """A UR5 profile posed in a page with its meshes, and the same page without them."""
    from dataclasses import replace

    import pinocchio as pin

    from spacearm_pin import find_robot_urdf
    from spacearm_pin.viewer.scene import Motion

    ur5 = load_robot(find_robot_urdf("ur5"))
    assert ur5.visual_model is not None and ur5.visual_model.ngeoms > 0
    assert all(Path(g.meshPath).is_file() for g in ur5.visual_model.geometryObjects)  # package:// resolved
    q = np.array([[0.0, -1.2, 1.0, -0.5, 0.3, 0.0], [0.4, -1.0, 1.3, -0.8, 0.1, 0.5]])
    motion = Motion(np.array([0.0, 1.0]), q, np.zeros((0, 3)), np.zeros((0, 3)), None)
    folder = tmp_path_factory.mktemp("ur5")
    bare = replace(ur5, visual_model=pin.GeometryModel())
    pages = {"meshes": static_html(ur5, motion, pose_time=0.0), "bare": static_html(bare, motion, pose_time=0.0)}
    for name, html in pages.items():
        (folder / f"{name}.html").write_text(html)
    return {name: folder / f"{name}.html" for name in pages}


@needs_chromium
def test_another_robots_meshes_render(ur5_pages, tmp_path):
    shots = {name: screenshot(p.as_uri(), tmp_path / f"{name}.png", tmp_path / name) for name, p in ur5_pages.items()}
    assert changed_share(shots["meshes"], shots["bare"]) > MIN_CHANGED_SHARE


def test_a_profile_of_another_robot_is_refused_with_both_counts(tmp_path):
    profile = tmp_path / "ur5.csv"
    profile.write_text("t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n1,0.1,0.1,0.1,0.1,0.1,0.1\n")
    for argv, fragment in (
        ([str(profile), "--html", str(tmp_path / "a.html")], "has 6 joint column(s) (q1..q6) but arm"),
        ([str(profile), "--robot", "xarm7", "--html", str(tmp_path / "b.html")], "but xarm7 has 7 joint(s)"),
    ):
        proc = subprocess.run([sys.executable, "-m", "spacearm_pin", "view", *argv], capture_output=True, text=True)
        assert proc.returncode == 2 and fragment in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ur5.csv"]
    argv = [str(profile), "--robot", "ur5", "--html", str(tmp_path / "c.html")]
    proc = subprocess.run([sys.executable, "-m", "spacearm_pin", "view", *argv], capture_output=True, text=True)
    assert proc.returncode == 0 and (tmp_path / "c.html").stat().st_size > 1_000_000, proc.stderr  # meshes embedded


def test_a_plan_of_another_robot_is_refused(tmp_path):
    plan = tmp_path / "plan.json"
    proc = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", "plan", "--method", "smooth", "--robot", "ur5", "--start",
         "0.4,0.1,0.4", "--goal", "0.3,-0.3,0.5", "--json"], capture_output=True, text=True,
    )  # fmt: skip
    plan.write_text(proc.stdout)
    argv = ["view", "--demo", "--plan", str(plan), "--html", str(tmp_path / "v.html")]
    proc = subprocess.run([sys.executable, "-m", "spacearm_pin", *argv], capture_output=True, text=True)
    assert proc.returncode == 2 and "is a plan for ur5, not for arm" in proc.stderr
    assert not (tmp_path / "v.html").exists()


def write_floating_profile(folder: Path) -> Path:
    """``torques --base floating`` of the arm over 6 s at 10 Hz (the satellite turns by degrees): the CSV."""
    waypoints, profile = folder / "w.csv", folder / "p.csv"
    waypoints.write_text("t,x,y,z\n0,2.5,0.0,0.3\n6,2.0,0.8,0.6\n")
    proc = subprocess.run(
        [sys.executable, "-m", "spacearm_pin", "torques", str(waypoints), "--base", "floating", "--rate", "10",
         "--out", str(profile)], capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return profile


@needs_chromium
def test_floating_base_profile_moves_the_satellite(tmp_path):
    """The same joint angles drawn with the base fixed and with the base where the profile says it is."""
    from spacearm_pin.model.floating import load_floating_robot
    from spacearm_pin.viewer.scene import read_motion_csv

    profile = write_floating_profile(tmp_path)
    motion = read_motion_csv(profile)
    assert motion.base_pose is not None and np.linalg.norm(motion.base_pose[-1, :3]) > 1e-3
    arm, floating = load_robot(), load_floating_robot()
    pages = {
        "fixed": static_html(arm, motion, pose_time=6.0),
        "floating": static_html(arm, motion, pose_time=6.0, floating=floating),
    }
    shots = {}
    for name, html in pages.items():
        (tmp_path / f"{name}.html").write_text(html)
        shots[name] = screenshot((tmp_path / f"{name}.html").as_uri(), tmp_path / f"{name}.png", tmp_path / name)
    assert changed_share(shots["fixed"], shots["floating"]) > MIN_CHANGED_SHARE


@pytest.mark.parametrize(
    ("quaternion", "position", "fragment"),
    [
        ("0,0,0,0", "0,0,0", "row 3: the base quaternion base_qx..base_qw has norm 0"),
        ("0,0,0.6,0", "0,0,0", "has norm 0.6"),
        ("0,0,0,1.000002", "0,0,0", "has norm 1"),
        ("0,0,0,1", "1e300,0,0", "row 3: the base is 1e+300 m from the inertial origin"),
        ("0,0,0,1e200", "0,0,0", "has norm 1e+200"),  # no overflow on the way
    ],
)
def test_a_floating_profile_with_a_bad_base_pose_is_refused(tmp_path, capsys, quaternion, position, fragment):
    """Found by fuzzing: a quaternion of norm 0.6 passed (the check was norm > 0.5) and 1e300 m reached the page."""
    from spacearm_pin.cli import main

    profile = tmp_path / "f.csv"
    header = "t,q1,q2,q3,base_x,base_y,base_z,base_qx,base_qy,base_qz,base_qw"
    profile.write_text(f"{header}\n0,0,0,0,0,0,0,0,0,0,1\n1,0.1,0,0,{position},{quaternion}\n")
    out = tmp_path / "page.html"
    assert main(["view", str(profile), "--base", "floating", "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1, err
    assert not out.exists()


@pytest.mark.parametrize(
    ("rows", "fragment"),
    [
        ("0,1e308,0,0\n1,-1e308,0,0\n2,1e308,0,0", "row 2: q1 = 1e+308 (expected |q| <= MAX_JOINT_VALUE"),
        ("-1e308,0,0,0\n1e308,0.1,0,0", "row 2: time -1e+308 s (expected |t| <= MAX_MOTION_TIME"),
    ],
)
def test_huge_finite_motions_are_refused(tmp_path, capsys, rows, fragment):
    """Found by fuzzing: alternating q1 = +-1e308 (or times +-1e308) overflowed the interpolation: a traceback."""
    from spacearm_pin.cli import main

    profile = tmp_path / "huge.csv"
    profile.write_text(f"t,q1,q2,q3\n{rows}\n")
    assert main(["view", str(profile), "--html", str(tmp_path / "page.html")]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1, err
