"""Errors and warnings of spacearm_pin.

Every error the toolkit raises on bad input derives from :class:`SpacearmError`. Each one
carries the offending data as attributes and renders as a single line that says what was
wrong and what was expected, so the command line can print ``str(error)`` and exit 2.
"""

from __future__ import annotations

from collections.abc import Sequence


class SpacearmError(Exception):
    """Base class of every input or usage error of the toolkit.

    Attributes:
        exit_code: process exit status the command line uses for this error.
    """

    exit_code = 2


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
        self.name = name
        self.available = list(available)
        super().__init__(f"unknown robot {name!r} in example-robot-data; available: {', '.join(self.available)}")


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
