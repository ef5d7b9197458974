"""The reproduction's 3-D motions as meshcat pages, for embedding in the HTML report.

Each motion (the sec. 2.2 plan under both torque sets, the planners driving the arm) becomes
a :class:`~spacearm_pin.viewer.scene.Motion` and meshcat's self-contained static page
(:func:`~spacearm_pin.viewer.scene.static_html`). Every such page carries the same 850 kB
meshcat library; :func:`share_library` takes it out of all pages but one place, so that the
report carries it once: each page's first script then loads it from the report (the pages
are ``srcdoc`` iframes, of the report's own origin). A page whose library cannot be found
where meshcat puts it is kept whole.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from ..viewer.motion_file import Motion

#: ``id`` of the element of the report holding the shared meshcat library.
LIBRARY_ID = "meshcat-library"
#: The first inline script of meshcat's static page: the library (``MeshCat.Viewer``).
_FIRST_SCRIPT = re.compile(r"<script>(?P<code>.*?)</script>", re.DOTALL)
#: What the library's script becomes in each page: the shared copy, run in the page's own window.
LOADER = (
    "var s = document.createElement('script');"
    f"s.textContent = parent.document.getElementById('{LIBRARY_ID}').textContent;"
    "document.head.appendChild(s);"
)


@dataclass(frozen=True)
class Scene:
    """One embedded 3-D motion.

    Attributes:
        claim: the id of the claim it illustrates.
        title: what it shows.
        page: a self-contained HTML page (meshcat's), or, after :func:`share_library`, one that
            needs the report's shared library.
        frames: animation frames.
    """

    claim: str
    title: str
    page: str
    frames: int


@dataclass(frozen=True)
class LapseMotion(Motion):
    """A :class:`~spacearm_pin.viewer.motion_file.Motion` shown in ``frames`` animation frames, faster than real time.

    Attributes:
        frames: animation frames, spread evenly over the motion (at least 2).
    """

    frames: int = 2

    def frame_times(self) -> tuple[np.ndarray, float]:
        """Times [s] of the ``frames`` frames and the time-lapse factor (real time when that needs fewer frames)."""
        from ..viewer.motion_file import ANIMATION_FPS

        duration = float(self.t[-1] - self.t[0])
        frames = max(2, self.frames)
        if duration * ANIMATION_FPS < frames:
            return super().frame_times()
        return np.linspace(self.t[0], self.t[-1], frames), duration / ((frames - 1) / ANIMATION_FPS)


def build_scenes(motions: list[dict[str, Any]]) -> list[Scene]:
    """Meshcat pages of the reproduction's motions.

    Args:
        motions: each with ``claim``, ``title``, ``t`` [s] (N,), ``q`` [rad] (N, 3), ``target``
            [m] (3,) in the base frame, optionally ``points`` [m] (K, 3), planner points to mark, and
            ``base_pose`` (N, 7): the satellite free, base_link's pose in the inertial frame (then
            ``target`` is in the inertial frame), optionally ``frames``: that many animation frames
            spread over the motion, played faster than real time (:class:`LapseMotion`; a long
            motion's page stays small).

    Returns:
        One :class:`Scene` per motion, in order.
    """
    from ..model.robot import load_robot
    from ..viewer.scene import static_html

    robot = load_robot(with_visuals=True)
    floating = None
    scenes = []
    for m in motions:
        points = m.get("points")
        kind = Motion if m.get("frames") is None else partial(LapseMotion, frames=int(m["frames"]))
        motion = kind(
            np.asarray(m["t"], float),
            np.asarray(m["q"], float),
            np.zeros((0, 3)),
            np.zeros((0, 3)) if points is None else np.asarray(points, float),
            np.asarray(m["target"], float),
            None if m.get("base_pose") is None else np.asarray(m["base_pose"], float),
        )
        if motion.base_pose is not None and floating is None:
            from ..model.floating import load_floating_robot

            floating = load_floating_robot(with_visuals=True)
        frames = len(motion.frame_times()[0])
        page = static_html(robot, motion, floating=floating if motion.base_pose is not None else None)
        scenes.append(Scene(m["claim"], m["title"], page, frames))
    return scenes


def share_library(scenes: list[Scene]) -> tuple[str | None, list[Scene]]:
    """Take meshcat's library out of the pages.

    Returns:
        ``(library, scenes)``: the library's code (``None`` when no page had it where
        expected: the pages are returned unchanged) and the pages, each loading the shared
        code instead of carrying it. The library is never taken out of a page whose code
        differs from the first page's or that would end a ``<script>`` element early.
    """
    library: str | None = None
    shared = []
    for scene in scenes:
        match = _FIRST_SCRIPT.search(scene.page)
        code = match.group("code") if match else None
        if code is None or "MeshCat" not in code or re.search(r"</script|<!--", code, re.IGNORECASE):
            shared.append(scene)
            continue
        if library is None:
            library = code
        if code != library:
            shared.append(scene)
            continue
        assert match is not None
        page = scene.page[: match.start("code")] + LOADER + scene.page[match.end("code") :]
        shared.append(Scene(scene.claim, scene.title, page, scene.frames))
    return library, shared
