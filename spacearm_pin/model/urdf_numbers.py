"""The numbers of a URDF as written: origins (xyz, rpy), axes, masses and inertias.

yourdfpy keeps origins as 4x4 matrices (the rpy angles are gone) and the rest of the toolkit
works in link frames (an inertia rotated by its ``<inertial><origin rpy>``). A derivation by hand
starts from the file's own numbers: they are read here from the XML, each with ``float`` (as
yourdfpy reads them, so ``repr`` of each value is the shortest text that gives the same float).
Call only on a file that passed :func:`~spacearm_pin.model.urdf_file.check_urdf_file`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

#: The six inertia attributes of ``<inertia>``, in the URDF's order.
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


@dataclass(frozen=True)
class Origin:
    """An ``<origin>`` as written: ``xyz`` [m] and ``rpy`` [rad] (roll, pitch, yaw), each (3,)."""

    xyz: list[float]
    rpy: list[float]


@dataclass(frozen=True)
class JointNumbers:
    """A joint's numbers as written: its origin (child frame in the parent link's frame) and axis."""

    origin: Origin
    axis: list[float]


@dataclass(frozen=True)
class LinkNumbers:
    """A link's ``<inertial>`` as written.

    Attributes:
        mass: [kg] (0 without ``<inertial>``).
        origin: the CoM frame in the link frame: ``xyz`` is the CoM [m], ``rpy`` the axes of ``inertia``.
        inertia: ``ixx, ixy, ixz, iyy, iyz, izz`` [kg m^2] about the CoM, in the CoM frame's axes.
    """

    mass: float
    origin: Origin
    inertia: dict[str, float]


def _vector(element: ET.Element | None, attribute: str, default: str) -> list[float]:
    text = default if element is None else element.get(attribute, default)
    return [float(w) for w in text.split()]


def _origin(element: ET.Element | None) -> Origin:
    origin = None if element is None else element.find("origin")
    return Origin(_vector(origin, "xyz", "0 0 0"), _vector(origin, "rpy", "0 0 0"))


def urdf_numbers(path: str | Path) -> tuple[dict[str, JointNumbers], dict[str, LinkNumbers]]:
    """The joints' and links' numbers of a checked URDF, by name, in file order.

    Args:
        path: the URDF file (already checked: well-formed, numbers parse).

    Returns:
        ``(joints, links)``: joint name -> :class:`JointNumbers`, link name -> :class:`LinkNumbers`.
    """
    root = ET.parse(path).getroot()
    joints = {
        j.get("name", ""): JointNumbers(_origin(j), _vector(j.find("axis"), "xyz", "1 0 0"))
        for j in root.findall("joint")
    }
    links = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        mass = None if inertial is None else inertial.find("mass")
        inertia = None if inertial is None else inertial.find("inertia")
        links[link.get("name", "")] = LinkNumbers(
            mass=float(mass.get("value", "0")) if mass is not None else 0.0,
            origin=_origin(inertial),
            inertia={k: float(inertia.get(k, "0")) if inertia is not None else 0.0 for k in INERTIA_KEYS},
        )
    return joints, links
