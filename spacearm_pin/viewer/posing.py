"""Posing the robot by hand on the live page: joint sliders, checked on the server, FK by Pinocchio.

The page posts ``{"q": [q1, ..., qN]}`` (joint positions [rad or m], Pinocchio's joint order, a
continuous joint by its angle) to the server's pose endpoint (:mod:`~spacearm_pin.viewer.server`:
loopback, Host-checked, with the server's token). :class:`Poser` checks the values (count,
finite numbers, within the slider ranges), places the scene's robot there (every visual and
the tool axes, in the server's scene tree and on every open page) and answers with the
followed frame's position [m] in the base frame (the robot's root link).

The sliders span the URDF's position limits; a continuous joint (no limits) spans +-pi. With the
satellite free the scene's satellite stays at its pose at the motion's start.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ..exceptions import SpacearmError
from ..model.robot import Robot
from .motion_file import Motion

#: Slider range [rad] of a continuous joint: one turn.
CONTINUOUS_RANGE = math.pi
#: Slack [rad or m] on the ranges: a slider's end posts its limit up to rounding of its step.
POSE_RANGE_TOL = 1e-9
#: Largest request body [bytes] (200 joints of 17 digits fit in 5 kB).
MAX_POSE_BYTES = 64 * 1024


class PoseRequestError(SpacearmError, ValueError):
    """A pose request the server refuses.

    Attributes:
        status: the HTTP status (400: not the expected JSON; 422: values out of range).
        message: what is wrong, one line.
    """

    def __init__(self, status: int, message: str):
        self.status = status
        self.message = message
        super().__init__(message)


class Poser:
    """Places the scene's robot at posted joint positions and gives the followed frame's position.

    Args:
        robot: the robot (fixed base: forward kinematics in the base frame).
        motion: the motion shown (the sliders start at its first row; its base pose at the
            first row places a free satellite).
        frame: the followed frame (default: the arm's tool, another robot's last frame).
        floating: the robot on its free satellite when the scene shows one, else ``None``.
    """

    def __init__(self, robot: Robot, motion: Motion, *, frame: str | None = None, floating=None):
        import pinocchio as pin

        from ..model.frames import frame_index
        from ..motion.frame_kinematics import angle_limits, joint_units

        self.robot = robot
        self.floating = floating if floating is not None and motion.base_pose is not None else None
        self.frame_id = frame_index(robot.model, frame)
        self.frame = robot.model.frames[self.frame_id].name
        self.base_frame = next(f.name for f in robot.model.frames if f.type == pin.FrameType.BODY)
        lower, upper = angle_limits(robot.model)
        self.lower = np.where(np.isfinite(lower), lower, -CONTINUOUS_RANGE)
        self.upper = np.where(np.isfinite(upper), upper, CONTINUOUS_RANGE)
        self.units = joint_units(robot.model)
        start = np.where(np.isfinite(lower), motion.q[0], np.angle(np.exp(1j * motion.q[0])))  # continuous: (-pi, pi]
        self.q0 = np.clip(start, self.lower, self.upper)
        self.base_pose: np.ndarray | None = None
        if self.floating is not None and motion.base_pose is not None:
            self.base_pose = motion.base_pose[0]
        self._data = robot.model.createData()
        shown = self.floating if self.floating is not None else robot
        self._shown_model, self._visuals = shown.model, shown.visual_model
        self._shown_data = shown.model.createData()
        self._visual_data = pin.GeometryData(shown.visual_model) if shown.visual_model is not None else None
        self._shown_frame = self.floating.frame_id(frame) if self.floating is not None else self.frame_id

    def slider_data(self, endpoint: str, token: str) -> dict[str, Any]:
        """The page's sliders: ``{"endpoint", "token", "q0", "joints": [{"name", "min", "max", "unit"}]}``."""
        joints = [
            {"name": name, "min": float(lo), "max": float(hi), "unit": unit}
            for name, lo, hi, unit in zip(self.robot.joint_names, self.lower, self.upper, self.units, strict=True)
        ]
        return {"endpoint": endpoint, "token": token, "q0": [float(x) for x in self.q0], "joints": joints}

    def parse(self, body: bytes) -> np.ndarray:
        """Joint positions [rad or m], shape (nv,), from a request body ``{"q": [...]}``.

        Raises:
            PoseRequestError: 400 for a body that is not that JSON (too large, not UTF-8, not an
                object with a list ``q`` of numbers), 422 for a wrong count, a value not finite or
                out of its slider range (naming the joint, the value and the range).
        """
        expected = 'expected JSON {"q": [q1, ..., qN]} with numbers [rad or m]'
        if len(body) > MAX_POSE_BYTES:
            raise PoseRequestError(400, f"body larger than MAX_POSE_BYTES = {MAX_POSE_BYTES}; {expected}")
        try:
            data = json.loads(body.decode("utf-8"), parse_constant=float)
            values = data["q"]
        except (UnicodeDecodeError, ValueError, KeyError, TypeError, RecursionError):
            raise PoseRequestError(400, expected) from None
        if not isinstance(values, list) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in values
        ):
            raise PoseRequestError(400, expected)
        nv = self.robot.model.nv
        if len(values) != nv:
            raise PoseRequestError(422, f"{len(values)} joint value(s), expected {nv} (q1..q{nv})")
        try:
            q = np.array([float(v) for v in values])
        except OverflowError:  # an integer of hundreds of digits
            k = next(k for k, v in enumerate(values) if isinstance(v, int) and abs(v) > 1e308)
            raise PoseRequestError(
                422,
                f"q{k + 1} ({self.robot.joint_names[k]}) = an integer of {len(str(abs(values[k])))} digits "
                f"is outside its range [{self.lower[k]:.6g}, {self.upper[k]:.6g}]",
            ) from None
        for k, (value, lo, hi) in enumerate(zip(q, self.lower, self.upper, strict=True)):
            name = self.robot.joint_names[k]
            if not math.isfinite(value):
                raise PoseRequestError(422, f"q{k + 1} ({name}) = {value} is not finite")
            if not lo - POSE_RANGE_TOL <= value <= hi + POSE_RANGE_TOL:
                raise PoseRequestError(422, f"q{k + 1} ({name}) = {value:.6g} outside its range [{lo:.6g}, {hi:.6g}]")
        return np.clip(q, self.lower, self.upper)

    def tool_position(self, q: np.ndarray) -> np.ndarray:
        """The followed frame's origin [m] in the base frame at joint positions ``q`` (nv,), shape (3,)."""
        import pinocchio as pin

        from ..model.batch import configuration_from_angles

        pin.framesForwardKinematics(
            self.robot.model, self._data, configuration_from_angles(self.robot.model, q[None])[0]
        )
        return self._data.oMf[self.frame_id].translation.copy()

    def __call__(self, vis, q: np.ndarray) -> dict[str, Any]:
        """Place the scene's robot and tool axes at ``q`` (nv,) through ``vis`` and answer the request.

        Returns:
            ``{"q": [...], "position": [x, y, z] [m], "frame": ..., "base_frame": ...}``.
        """
        import pinocchio as pin

        from ..model.batch import configuration_from_angles
        from .scene import TOOL_AXES_PATH

        if self.floating is not None and self.base_pose is not None:
            from ..model.floating_state import full_configuration

            full = full_configuration(self.floating, q[None], self.base_pose[None])[0]
        else:
            full = configuration_from_angles(self.robot.model, q[None])[0]
        model, data = self._shown_model, self._shown_data
        pin.framesForwardKinematics(model, data, full)
        visuals, visual_data = self._visuals, self._visual_data
        if visuals is not None and visual_data is not None:
            pin.updateGeometryPlacements(model, data, visuals, visual_data)
            for index, visual in enumerate(visuals.geometryObjects):
                transform = visual_data.oMg[index].homogeneous.copy()
                transform[:3, :3] = transform[:3, :3] @ np.diag(visual.meshScale)
                vis[f"spacearm/visuals/{visual.name}"].set_transform(transform)
        vis[TOOL_AXES_PATH].set_transform(data.oMf[self._shown_frame].homogeneous)
        if self.floating is not None and self.base_pose is not None:  # the satellite's axes where it is posed
            from .satellite_axes import place_body_axes

            place_body_axes(vis, full)
        position = self.tool_position(q)
        return {
            "q": [float(x) for x in q],
            "position": [float(x) for x in position],
            "frame": self.frame,
            "base_frame": self.base_frame,
        }
