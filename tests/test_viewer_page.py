"""The page in headless Chromium: plots drawn, a cursor that follows the animation, click to seek,
the capture sphere seen, the tool axes toggled, the live sliders posing the robot.

Scripted interaction goes through Chromium's DevTools protocol (``--remote-debugging-port``, a
tornado websocket client); the page exposes ``window.spacearmPage`` (``assets/page.js``) to read
the cursor's position back.
"""

from __future__ import annotations

import asyncio
import base64
import io
import json
import re
import subprocess
import sys
import time
import urllib.request
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from spacearm_pin import load_robot
from spacearm_pin.viewer.scene import Motion, demo_motion, static_html

from .test_viewer import CHROMIUM, PIXEL_TOL, _free_port, changed_share, needs_chromium, screenshot

#: Screen size [px] of the browser.
WINDOW = (1000, 700)
#: Seconds to wait for the page, a DevTools reply, or a condition.
WAIT = 60.0
#: Pixels the capture sphere must change at the default camera distance (about 10 px across).
MIN_SPHERE_PIXELS = 30


class Browser:
    """Headless Chromium on one page, driven through the DevTools protocol."""

    def __init__(self, url: str, profile: Path):
        self.proc = subprocess.Popen(
            [
                CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-sync",
                "--disable-background-networking", "--disable-component-update", "--remote-debugging-port=0",
                f"--user-data-dir={profile}", f"--window-size={WINDOW[0]},{WINDOW[1]}", url,
            ],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        endpoint = None
        deadline = time.monotonic() + WAIT
        while endpoint is None and time.monotonic() < deadline:
            line = self.proc.stderr.readline()
            found = re.search(r"DevTools listening on (ws://\S+)", line)
            endpoint = found and found.group(1)
        if endpoint is None:
            self.close()
            raise AssertionError("Chromium printed no DevTools address")
        port = int(re.search(r":(\d+)/", endpoint).group(1))
        page = None
        while page is None:  # the page's target may come a moment after the browser's
            assert time.monotonic() < deadline, "Chromium opened no page"
            targets = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=WAIT).read())
            page = next((t for t in targets if t["type"] == "page" and "webSocketDebuggerUrl" in t), None)
            time.sleep(0 if page else 0.1)
        self.loop = asyncio.new_event_loop()
        self.next_id = 0
        from tornado.websocket import websocket_connect

        self.ws = self.run(lambda: websocket_connect(page["webSocketDebuggerUrl"], max_message_size=2**28))

    def run(self, start):
        """Run ``start()`` (a coroutine or a tornado future) on the browser's event loop."""

        async def within():
            return await asyncio.wait_for(start(), WAIT)

        return self.loop.run_until_complete(within())

    def call(self, method: str, **params):
        self.next_id += 1
        request = json.dumps({"id": self.next_id, "method": method, "params": params})
        self.run(lambda: self.ws.write_message(request))
        while True:
            message = json.loads(self.run(self.ws.read_message))
            if message.get("id") == self.next_id:
                assert "error" not in message, message
                return message["result"]

    def js(self, expression: str):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        assert "exceptionDetails" not in result, result
        return result["result"].get("value")

    def wait_for(self, expression: str):
        deadline = time.monotonic() + WAIT
        while True:
            try:  # while the page loads, its context may not be there yet
                if self.js(f"Boolean({expression})"):
                    return
                last = "false"
            except AssertionError as exc:
                last = str(exc)
            assert time.monotonic() < deadline, f"timed out waiting for {expression}: {last}"
            time.sleep(0.1)

    def frames(self, count: int = 3) -> None:
        """Let the page draw a few animation frames."""
        self.js(f"new Promise(r => {{ let n = {count}; const f = () => --n ? requestAnimationFrame(f) : r(); f(); }})")

    def click(self, x: float, y: float) -> None:
        for kind in ("mousePressed", "mouseReleased"):
            self.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", clickCount=1)

    def screenshot(self) -> np.ndarray:
        import matplotlib.image

        data = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        return matplotlib.image.imread(io.BytesIO(data), format="png")[:, :, :3]

    def close(self) -> None:
        if hasattr(self, "ws"):

            async def shut():  # tornado closes on the loop it runs on
                self.ws.close()

            self.loop.run_until_complete(shut())
            self.loop.close()
        self.proc.kill()
        self.proc.wait()


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def pages(robot, tmp_path_factory):
    folder = tmp_path_factory.mktemp("page")
    motion = demo_motion(robot)
    long = Motion(  # 4 minutes: a time-lapse, played about twice as fast as the motion
        np.array([0.0, 240.0]), motion.q[[0, -1]], np.zeros((0, 3)), np.zeros((0, 3)), None
    )
    html = {
        "empty": static_html(robot, None),
        "demo": static_html(robot, motion),
        "long": static_html(robot, long),
        # as the page opens: the tool at the start, the capture sphere about the last waypoint (at
        # the end the tool's own 70 mm sphere holds the 50 mm one)
        "sphere": static_html(robot, motion, pose_time=0.0),
        "no sphere": static_html(robot, replace(motion, target=None), pose_time=0.0),
    }
    paths = {}
    for name, text in html.items():
        paths[name] = folder / f"{name.replace(' ', '_')}.html"
        paths[name].write_text(text)
    return paths


@pytest.fixture
def browser(tmp_path):
    opened = []

    def open_page(url: str) -> Browser:
        opened.append(Browser(url, tmp_path / f"profile{len(opened)}"))
        opened[-1].wait_for("window.spacearmPage && window.spacearmPage.ready && viewer.animator")
        # the scene's commands are fetched asynchronously: the animation is there when its clips are
        opened[-1].wait_for("viewer.animator.actions.length > 0")
        return opened[-1]

    yield open_page
    for b in opened:
        b.close()


def test_the_page_is_one_offline_file(pages):
    html = pages["demo"].read_text()
    assert not re.search(r"""<(script|link|img|iframe)[^>]+(src|href)=["']?(https?:)?//""", html, re.I)
    assert "spacearmPage" in html and 'id="spacearm-data"' in html and "MeshCat.Viewer" in html


@needs_chromium
def test_plots_are_drawn(pages, tmp_path):
    shots = {
        name: screenshot(pages[name].as_uri(), tmp_path / f"{name}.png", tmp_path / name) for name in ("demo", "empty")
    }
    width = shots["demo"].shape[1]
    side = slice(int(0.6 * width), width)  # the plots' column
    assert changed_share(shots["demo"][:, side], shots["empty"][:, side]) > 0.05
    scene = slice(0, int(0.55 * width))
    assert changed_share(shots["demo"][:, scene], shots["empty"][:, scene]) > 0.005  # the arm is still drawn


@needs_chromium
@pytest.mark.parametrize("name", ["demo", "long"])
def test_cursor_follows_the_animation_and_a_click_seeks(pages, browser, name):
    page = browser(pages[name].as_uri())
    time_data = page.js("JSON.parse(document.getElementById('spacearm-data').textContent).curves.time")
    t0, t1, speedup = time_data["t0"], time_data["t1"], time_data["speedup"]
    assert (speedup > 1.9) == (name == "long")
    page.js("viewer.animator.pause()")
    xs = []
    for t in (t0 + 0.2 * (t1 - t0), t0 + 0.7 * (t1 - t0)):
        page.js(f"spacearmPage.seekMotion({t})")
        page.frames()
        assert page.js("viewer.animator.time") == pytest.approx((t - t0) / speedup, abs=1e-6)
        assert page.js("spacearmPage.motionTime()") == pytest.approx(t, abs=1e-6)
        x = page.js("spacearmPage.cursorX(0)")
        assert x == pytest.approx(page.js(f"spacearmPage.panels[0].xOf({t})"), abs=1e-6)
        red = page.js(  # the cursor's pixels, read back from the canvas
            f"(() => {{ const c = spacearmPage.panels[0].canvas; const x = Math.round({x} * devicePixelRatio);"
            " return Array.from(c.getContext('2d').getImageData(x - 1, Math.round(c.height / 2), 3, 1).data); })()"
        )
        pixels = np.reshape(red, (3, 4))
        assert any(r > 180 and g < 60 and b < 60 for r, g, b, _ in pixels), pixels
        xs.append(x)
    assert xs[1] - xs[0] > 50  # it moved with the animation time
    panels = page.js("spacearmPage.panels.length")
    target = t0 + 0.4 * (t1 - t0)
    box = page.js(f"spacearmPage.plotBox({panels - 1})")
    x = page.js(f"spacearmPage.xOf({panels - 1}, {target})")
    page.js(f"document.getElementById('spacearm-plot-{panels - 1}').scrollIntoView()")
    box = page.js(f"spacearmPage.plotBox({panels - 1})")
    page.click(x, (box["top"] + box["bottom"]) / 2)
    page.frames()
    seconds_per_pixel = (t1 - t0) / (box["right"] - box["left"])
    assert page.js("spacearmPage.motionTime()") == pytest.approx(target, abs=2 * seconds_per_pixel)
    clips = page.js("Math.max(...viewer.animator.actions.map(a => a.time))")  # the scene moved there too
    assert clips == pytest.approx((target - t0) / speedup, abs=2 * seconds_per_pixel / speedup)
    assert page.js("spacearmPage.cursorX(0)") == pytest.approx(page.js(f"spacearmPage.panels[0].xOf({target})"), abs=2)


@needs_chromium
def test_the_capture_sphere_is_seen_at_the_default_distance(pages, tmp_path):
    shots = {
        name: screenshot(pages[name].as_uri(), tmp_path / f"{name}.png", tmp_path / name.replace(" ", "_"))
        for name in ("sphere", "no sphere")
    }
    changed = int(np.sum(np.max(np.abs(shots["sphere"] - shots["no sphere"]), axis=2) > PIXEL_TOL))
    assert changed >= MIN_SPHERE_PIXELS, changed


@needs_chromium
def test_tool_axes_follow_the_tool_and_toggle(robot, pages, browser):
    from spacearm_pin.motion.profiles import motion_kinematics

    motion = demo_motion(robot)
    page = browser(pages["demo"].as_uri())
    page.js("viewer.animator.pause()")
    path = '["meshcat", "motion", "tool_axes"]'
    assert page.js(f"viewer.scene_tree.find({path}).object.visible") is True
    for t in (0.0, 5.0):  # frame times: the animation shows them exactly
        page.js(f"spacearmPage.seekMotion({t})")
        page.frames()
        axes = page.js(f"viewer.scene_tree.find({path}).object.position.toArray()")
        expected = motion_kinematics(robot).tool_position(motion.at(t))
        np.testing.assert_allclose(axes, expected, atol=1e-5)  # the animation's tracks are float32
    before = page.screenshot()
    page.js("document.getElementById('spacearm-axes').click()")
    page.frames()
    assert page.js(f"viewer.scene_tree.find({path}).object.visible") is False
    assert page.js("document.getElementById('spacearm-axes').textContent") == "show tool axes"
    after = page.screenshot()
    assert np.sum(np.max(np.abs(before - after), axis=2) > PIXEL_TOL) > 20  # the axes left the picture


@needs_chromium
def test_live_sliders_pose_the_robot_and_read_the_tool(browser, tmp_path):
    from spacearm_pin.motion.profiles import motion_kinematics

    proc = subprocess.Popen(
        [sys.executable, "-m", "spacearm_pin", "view", "--demo", "--port", str(_free_port()), "--for", "120"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:"), proc.stderr.read()
        page = browser(url)
        page.wait_for("document.querySelectorAll('#spacearm-sliders input').length === 3")
        q = [0.3, -0.4, 0.8]
        for k, value in enumerate(q):
            page.js(
                f"(() => {{ const s = document.querySelectorAll('#spacearm-sliders input')[{k}];"
                f" s.value = {value}; s.dispatchEvent(new Event('input')); }})()"
            )
        sliders = "Array.from(document.querySelectorAll('#spacearm-sliders input')).map(s => +s.value)"
        page.wait_for(  # the last slider's answer is in
            f"!spacearmPage.state.posing && spacearmPage.state.lastPose"
            f" && JSON.stringify(spacearmPage.state.lastPose.q) === JSON.stringify({sliders})"
        )
        text = page.js("document.getElementById('spacearm-tool').textContent")
        assert text.endswith(" m in base_link"), text
        shown = [float(x) for x in re.search(r"\((.*)\)", text).group(1).split(",")]
        posted = page.js(sliders)
        np.testing.assert_allclose(posted, q, atol=1e-12)
        expected = motion_kinematics(load_robot(with_visuals=False)).tool_position(np.array(q))
        np.testing.assert_allclose(shown, expected, atol=1e-4)  # the page shows 4 decimals
        for node in ("'spacearm', 'visuals', 'tool_0'", "'motion', 'tool_axes'"):  # the scene's robot moved there
            where = page.js(f"viewer.scene_tree.find(['meshcat', {node}]).object.position.toArray()")
            np.testing.assert_allclose(where, expected, atol=1e-9)
        assert page.js("viewer.animator.playing") is False  # posing paused the animation
        assert page.js("spacearmPage.panels.length") >= 5  # the live page has the curves too
    finally:
        proc.kill()
        proc.wait()
