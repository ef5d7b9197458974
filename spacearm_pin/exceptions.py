"""Errors and warnings of spacearm_pin, all reachable from here.

Every error the toolkit raises derives from :class:`SpacearmError`. Each one carries the
offending data as attributes and renders as a single line that says what was wrong and what
was expected, so the command line can print ``str(error)`` and exit with its ``exit_code``:
2 for bad input or usage (the default), 3 for a :class:`SpacearmRuntimeError` (valid input,
but a computation or a service failed). The classes that live beside the code that raises
them (``OutputError`` in :mod:`.atomic`, ``ModelError`` in :mod:`.verify.models`, ...) are
re-exported here lazily, so that this module stays at the bottom of the layers.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence


class SpacearmError(Exception):
    """Base class of every input or usage error of the toolkit.

    Attributes:
        exit_code: process exit status the command line uses for this error.
    """

    exit_code = 2


class SpacearmRuntimeError(SpacearmError):
    """Valid input, but a computation or a service failed (an integrator, the viewer's server).

    The command line exits 3 for it, so scripts can tell it from a usage error (2).
    """

    exit_code = 3


class UrdfError(SpacearmError):
    """A URDF file cannot be used: missing, malformed, or physically impossible.

    Attributes:
        path: the URDF file.
        reason: what is wrong with it, in words.
    """

    def __init__(self, path: str, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"URDF {self.path}: {reason}")


def _compact(value: object) -> str:
    """One-line text of a number or an array."""
    if isinstance(value, str):
        return value
    import numpy as np

    return str(np.asarray(value, dtype=float).round(12).tolist())


class ParserMismatchError(SpacearmError):
    """Pinocchio and yourdfpy read different numbers from the same URDF.

    Attributes:
        item: the link or joint concerned, e.g. ``"link link2"``.
        field: the quantity, e.g. ``"mass [kg]"``.
        pinocchio_value: what Pinocchio read.
        yourdfpy_value: what yourdfpy read.
    """

    def __init__(self, item: str, field: str, pinocchio_value: object, yourdfpy_value: object):
        self.item = item
        self.field = field
        self.pinocchio_value = pinocchio_value
        self.yourdfpy_value = yourdfpy_value
        super().__init__(
            f"parsers disagree on {item} {field}: pinocchio {_compact(pinocchio_value)} "
            f"vs yourdfpy {_compact(yourdfpy_value)}"
        )


class RobotNotFoundError(SpacearmError):
    """No robot of that name in the installed example-robot-data.

    Attributes:
        name: the name asked for.
        available: the names that exist.
    """

    def __init__(self, name: str, available: Sequence[str]):
        import difflib

        self.name = name
        self.available = list(available)
        close = difflib.get_close_matches(name, self.available, n=3, cutoff=0.5)
        guess = f"did you mean {', '.join(close)}? " if close else "no close name "
        examples = ", ".join(n for n in ("ur5", "panda", "talos") if n in self.available and n not in close)
        listing = "spacearm info --list-robots"
        super().__init__(
            f"unknown robot {name!r} in example-robot-data; {guess}({len(self.available)} available"
            f"{', e.g. ' + examples if examples else ''}; list them with {listing})"
        )


class CollisionPairsError(SpacearmError):
    """A collision-pairs file (SRDF ``<disable_collisions>``/``<enable_collisions>``) cannot be used.

    Attributes:
        path: the file.
        reason: what is wrong with it (unreadable, malformed XML, an unknown link), in words.
    """

    def __init__(self, path: str, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"collision pairs {self.path}: {reason}")


class InertiaWarning(UserWarning):
    """A link's inertial parameters cannot belong to a rigid body.

    The data is kept as given; this only reports.

    Attributes:
        link: the link name.
        inequality: the violated condition, in words with numbers.
    """

    def __init__(self, link: str, inequality: str):
        self.link = link
        self.inequality = inequality
        super().__init__(f"link {link}: {inequality}")


#: Error classes defined beside their code -> the module (relative to the package) that defines them.
_ELSEWHERE = {
    "OutputError": "atomic",
    "TooLargeError": "finite",
    "NonFiniteError": "finite",
    "Terminated": "interrupts",
    "UsageError": "cli",
    "NotTheArmError": "model.arm",
    "SatelliteParamsError": "model.floating",
    "UnsupportedUrdfError": "dynamics.lagrange_euler",
    "ModelError": "verify.models",
    "ProcessExitCalled": "verify.models",
    "NonFiniteOutput": "verify.models",
    "ModelSpecError": "verify.loader",
    "FrameError": "model.frames",
    "PayloadError": "model.frames",
    "UnreachableError": "motion.kinematics",
    "LineUnreachableError": "motion.line_path",
    "WaypointError": "motion.waypoints",
    "MotionFileError": "viewer.motion_file",
    "PortError": "viewer.server",
    "PoseRequestError": "viewer.posing",
    "SweepSpecError": "sweep.spec",
    "SweepRuntimeError": "sweep.engine",
    "ResumeError": "sweep.results",
    "EverySampleFailsError": "sweep.first_samples",
    "SymbolsOptionError": "verify.formats",
    "LatexModelError": "verify.latex_text",
    "OctaveModelError": "verify.octave_model",
    "SymbolicModelError": "verify.sympy_model",
    "DeriveLimitError": "symbolic.derive",
    "DeriveSizeError": "symbolic.derive",
    "DeriveBugError": "symbolic.derive",
    "FloatingLimitError": "symbolic.floating",
    "SegmentError": "motion.min_rotation_waypoints",
    "SparedPlanError": "reproduce.spared_plan",
}


def __getattr__(name: str) -> object:
    """The error classes of :data:`_ELSEWHERE`, imported on first access (PEP 562)."""
    if name in _ELSEWHERE:
        module = importlib.import_module(f"{__package__}.{_ELSEWHERE[name]}")
        value = getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
