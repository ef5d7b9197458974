"""Locating and sanity-checking URDF files before any parser sees them.

Pinocchio's and yourdfpy's own errors on a bad file are tracebacks from C++ or lxml; the
checks here turn the common problems (missing file, malformed XML, no joints, negative mass)
into one-line :class:`~spacearm_pin.exceptions.UrdfError` messages.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from .exceptions import UrdfError

_PACKAGE_DIR = Path(__file__).resolve().parent


def default_urdf_path() -> Path:
    """Path of the paper's arm, ``urdf/spacearm.urdf``.

    Returns:
        The file shipped inside the wheel (``spacearm_pin/_urdf``) or, in a source checkout,
        the repository's top-level ``urdf/spacearm.urdf``.
    """
    for candidate in (
        _PACKAGE_DIR / "_urdf" / "spacearm.urdf",
        _PACKAGE_DIR.parent / "urdf" / "spacearm.urdf",
    ):
        if candidate.is_file():
            return candidate
    raise UrdfError("urdf/spacearm.urdf", "the arm's URDF is not installed with the package")


def check_urdf_file(urdf: str | Path | None, *, require_joints: bool = True) -> Path:
    """Check that a URDF file exists, is well-formed XML and is usable for dynamics.

    Args:
        urdf: path of the URDF file; ``None`` means the paper's arm.
        require_joints: reject a URDF without any ``<joint>`` (nothing to move).

    Returns:
        The absolute path of the file.

    Raises:
        UrdfError: missing file, malformed XML, no ``<robot>`` root, no joint, or a link
            with negative or non-finite mass.
    """
    path = default_urdf_path() if urdf is None else Path(urdf)
    if not path.exists():
        raise UrdfError(str(path), "file not found (expected a path to a .urdf file)")
    if not path.is_file():
        raise UrdfError(str(path), "is not a file (expected a path to a .urdf file)")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise UrdfError(str(path), f"malformed XML ({exc})") from None
    except OSError as exc:
        raise UrdfError(str(path), f"cannot be read ({exc.strerror})") from None
    if root.tag != "robot":
        raise UrdfError(str(path), f"root element is <{root.tag}>, expected <robot>")
    if not root.findall("link"):
        raise UrdfError(str(path), "has no <link>")
    if require_joints and not root.findall("joint"):
        raise UrdfError(str(path), "has no <joint>: nothing to move (expected at least one)")
    for link in root.findall("link"):
        mass = link.find("inertial/mass")
        if mass is None:
            continue
        text = mass.get("value", "")
        try:
            value = float(text)
        except ValueError:
            raise UrdfError(str(path), f"link {link.get('name')}: mass value {text!r} is not a number") from None
        if not value >= 0.0 or value == float("inf"):
            raise UrdfError(
                str(path),
                f"link {link.get('name')}: mass {value} kg, expected a finite mass >= 0",
            )
    return path.resolve()


def package_dirs_for(path: Path) -> list[str]:
    """Directories in which ``package://NAME/...`` mesh URIs of a URDF may be resolved.

    Every ancestor folder of the file is a candidate: example-robot-data's URDFs refer to
    ``package://example-robot-data/robots/...``, found under its ``share`` folder.

    Args:
        path: the URDF file.

    Returns:
        Ancestor folders, nearest first.
    """
    return [str(p) for p in path.resolve().parents]
