"""The stored min-rotation plan of the sec. 2.2 goal: the parameters that rebuild its joint path.

The optimisation of ``plan --base floating --method min-rotation`` takes about a minute, four
times the reproduction's budget; ``tools/spared_plan.py`` runs it once with ``plan``'s settings
and writes the found path's parameters here (:data:`PLAN_FILE`, JSON): the start and final
joints, the B-spline's interior control points, the gait's loops and amplitudes
(:class:`~spacearm_pin.motion.min_rotation.MinRotationPath`), with the goal and the satellite it
was planned for and what produced it. The reproduction takes nothing else from the file: it
rebuilds the path, times it, flies it with the satellite free and scores it
(:mod:`~spacearm_pin.reproduce.spared`); the planner's own figures (``planner``) are kept for
information only.

A file that is not JSON, lacks a key, holds a value of the wrong shape or a non-finite number,
or was planned for another goal or satellite raises :class:`SparedPlanError` (one line).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import SpacearmError

#: The stored plan, inside the package (shipped in the wheel with the package's other files).
PLAN_FILE = Path(__file__).resolve().parent / "data" / "spared_plan.json"
#: ``format`` of the file, and its version.
FORMAT, FORMAT_VERSION = "spacearm spared plan", 1
#: Largest file read [bytes] (the stored one is about 2 kB).
MAX_FILE_BYTES = 1_000_000
#: Largest number of loops of the gait accepted (``plan`` uses 40).
MAX_LOOPS = 1000
#: Tolerance [m, kg, ...] within which the file's goal and satellite must be the reproduction's.
SAME_TOL = 1e-9


class SparedPlanError(SpacearmError):
    """The stored plan cannot be used.

    Attributes:
        path: the file.
        reason: what is wrong with it, and how to fix it.
    """

    def __init__(self, path: str | Path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"stored plan {self.path}: {reason} (re-create it with: python tools/spared_plan.py)")


def plan_document(path: dict[str, Any], goal: np.ndarray, satellite: dict[str, Any], frame: str,
                  generator: dict[str, Any], planner: dict[str, Any]) -> dict[str, Any]:  # fmt: skip
    """The file's content: ``path`` (``q0_rad``, ``qf_rad``, ``interior_rad``, ``loops``, ``gait_rad``) and the rest."""
    return {
        "format": FORMAT, "format_version": FORMAT_VERSION, "generator": generator,
        "goal_inertial_m": [float(x) for x in goal], "frame": frame, "satellite": satellite,
        "path": path, "planner": planner,
    }  # fmt: skip


def path_parameters(found) -> dict[str, Any]:
    """A :class:`~spacearm_pin.motion.min_rotation.MinRotationPath`'s parameters, JSON-ready (exact floats)."""
    return {
        "q0_rad": np.asarray(found.q0, float).tolist(), "qf_rad": np.asarray(found.qf, float).tolist(),
        "interior_rad": np.asarray(found.interior, float).tolist(), "loops": int(found.loops),
        "gait_rad": np.asarray(found.gait, float).tolist(),
    }  # fmt: skip


def _array(where: str, value: Any, shape: tuple[int | None, ...], path: Path) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (``None``: any length), else :class:`SparedPlanError`."""
    try:
        if isinstance(value, bool) or not isinstance(value, list):
            raise TypeError
        array = np.array(value, dtype=float)
        if any(isinstance(x, bool | str) for x in np.array(value, dtype=object).ravel()):
            raise TypeError
    except (TypeError, ValueError):
        raise SparedPlanError(path, f"{where} is {json.dumps(value)[:60]}, expected a list of numbers of shape "
                              f"{_shape_text(shape)}") from None  # fmt: skip
    if array.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, array.shape, strict=True)):
        raise SparedPlanError(path, f"{where} has shape {array.shape}, expected {_shape_text(shape)}")
    if not np.all(np.isfinite(array)):
        raise SparedPlanError(path, f"{where} holds a non-finite number")
    return array


def _shape_text(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("k" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def load_plan(path: str | Path, joints: int, goal: np.ndarray, satellite: dict[str, Any]):
    """Read the stored plan and rebuild its path (not yet timed nor scored).

    Args:
        path: the JSON file.
        joints: the arm's joints ``n``.
        goal: the goal [m] the plan must have been made for, inertial frame, shape (3,).
        satellite: the satellite it must have been made for (``FloatingRobot.satellite.to_dict()``).

    Returns:
        ``(path, document)``: the :class:`~spacearm_pin.motion.min_rotation.MinRotationPath` (its
        ``largest_rad``, ``final_rad``, ``miss_m`` NaN: not taken from the file) and the parsed file.

    Raises:
        SparedPlanError: the file cannot be read, is not this format, or does not fit the arm, goal or satellite.
    """
    from ..motion.min_rotation import MinRotationPath

    path = Path(path)
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise SparedPlanError(path, f"cannot be read ({(exc.strerror or str(exc)).lower()})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise SparedPlanError(path, f"is larger than MAX_FILE_BYTES = {MAX_FILE_BYTES}")
    try:
        document = json.loads(raw.decode("utf-8"), parse_constant=lambda c: math.nan)
    except (UnicodeDecodeError, ValueError) as exc:
        raise SparedPlanError(path, f"is not JSON ({exc})") from None
    if not isinstance(document, dict):
        raise SparedPlanError(path, "expected a JSON object")
    if document.get("format") != FORMAT or document.get("format_version") != FORMAT_VERSION:
        raise SparedPlanError(
            path, f"format {document.get('format')!r} version {document.get('format_version')!r}, expected "
            f"{FORMAT!r} version {FORMAT_VERSION}",
        )  # fmt: skip
    missing = [k for k in ("goal_inertial_m", "satellite", "path") if k not in document]
    parameters = document.get("path")
    if isinstance(parameters, dict):
        keys = ("q0_rad", "qf_rad", "interior_rad", "loops", "gait_rad")
        missing += [f"path.{k}" for k in keys if k not in parameters]
    elif "path" not in missing:
        raise SparedPlanError(path, "path is not a JSON object")
    if missing:
        raise SparedPlanError(path, f"missing {', '.join(missing)}")
    stored_goal = _array("goal_inertial_m", document["goal_inertial_m"], (3,), path)
    if not np.allclose(stored_goal, goal, rtol=0.0, atol=SAME_TOL):
        raise SparedPlanError(path, f"planned for the goal {stored_goal.tolist()} m, expected {list(goal)} m")
    _same_satellite(path, document["satellite"], satellite)
    parameters = document["path"]
    loops = parameters["loops"]
    if isinstance(loops, bool) or not isinstance(loops, int) or not 0 <= loops <= MAX_LOOPS:
        raise SparedPlanError(path, f"path.loops is {json.dumps(loops)[:40]}, expected an integer 0..{MAX_LOOPS}")
    q0 = _array("path.q0_rad", parameters["q0_rad"], (joints,), path)
    qf = _array("path.qf_rad", parameters["qf_rad"], (joints,), path)
    interior = _array("path.interior_rad", parameters["interior_rad"], (None, joints), path)
    if len(interior) < 1:
        raise SparedPlanError(path, "path.interior_rad is empty, expected at least one control point")
    gait = np.zeros((0, joints)) if loops == 0 and parameters["gait_rad"] == [] else (
        _array("path.gait_rad", parameters["gait_rad"], (2, joints), path))  # fmt: skip
    nan = float("nan")
    return MinRotationPath(q0, qf, interior, nan, nan, nan, loops=loops, gait=gait), document


def _same_satellite(path: Path, stored: Any, satellite: dict[str, Any]) -> None:
    if not isinstance(stored, dict):
        raise SparedPlanError(path, "satellite is not a JSON object")
    for key in ("mass_kg", "com_m", "inertia_kg_m2"):
        if key not in stored:
            raise SparedPlanError(path, f"missing satellite.{key}")
        expected = np.asarray(satellite[key], float)
        found = _array(f"satellite.{key}", [stored[key]] if expected.ndim == 0 else stored[key],
                       (1, *expected.shape) if expected.ndim == 0 else expected.shape, path)  # fmt: skip
        if not np.allclose(found.reshape(expected.shape), expected, rtol=SAME_TOL, atol=SAME_TOL):
            raise SparedPlanError(path, f"planned for a satellite with {key} {stored[key]}, the reproduction's "
                                  f"default satellite has {satellite[key]}")  # fmt: skip


def stored_plan(path: str | Path | None = None):
    """:func:`load_plan` of :data:`PLAN_FILE` (or ``path``) for the arm, the sec. 2.2 goal and the default satellite."""
    from ..model.floating import load_floating_robot
    from .run import INVERSE_TARGET

    robot = load_floating_robot(with_visuals=False)
    return load_plan(PLAN_FILE if path is None else path, robot.n, INVERSE_TARGET, robot.satellite.to_dict())
