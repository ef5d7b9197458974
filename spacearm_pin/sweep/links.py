"""A link's mass, CoM or inertia changed in the URDF's text (``link.NAME.*`` parameters).

The sample's robot is the URDF with the link's ``<inertial>`` rewritten, then loaded as any
URDF: the sweep row and the command run on that file (the worst sample's is written beside the
results) are the same computation. ``mass`` and ``com`` [m, the inertial's origin in the link
frame] replace the values; ``mass_scale`` multiplies the mass; ``inertia`` replaces the diagonal
``ixx, iyy, izz`` [kg m^2] of the tensor in the inertial's frame (its products kept), which
must stay a rigid body's (:func:`inertia_problem`); ``inertia_scale`` multiplies the whole
tensor (a positive factor keeps it as consistent as it was).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .draws import triangle_problem
from .spec import Parameter, SweepSpecError

_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _parse(text: str) -> ET.ElementTree:  # type: ignore[type-arg]
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    return ET.ElementTree(ET.fromstring(text, parser=parser))


def _inertial(root: Any, link: str) -> ET.Element | None:
    for element in root.iter("link"):
        if element.get("name") == link:
            return element.find("inertial")
    return None


def link_tensor(text: str, link: str) -> np.ndarray:
    """The inertia tensor [kg m^2] of a link about its CoM in its inertial frame, shape (3, 3)."""
    inertial = _inertial(_parse(text).getroot(), link)
    values = {k: 0.0 for k in _INERTIA_KEYS}
    element = None if inertial is None else inertial.find("inertia")
    if element is not None:
        values.update({k: float(element.get(k, "0")) for k in _INERTIA_KEYS})
    v = values
    return np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])


def check_links(spec_path: str | Path, text: str, parameters: Sequence[Parameter], robot_links: Sequence[str]) -> None:
    """Refuse a link parameter naming an unknown link, or one without ``<inertial>`` to change.

    Raises:
        SweepSpecError: naming the parameter and the robot's links.
    """
    root = _parse(text).getroot()
    for p in parameters:
        if p.link is None:
            continue
        if p.link not in robot_links:
            raise SweepSpecError(spec_path, f'parameters."{p.name}"', f"no link {p.link!r}; the robot's links are "
                                 f"{', '.join(robot_links)}")  # fmt: skip
        if _inertial(root, p.link) is None:
            raise SweepSpecError(spec_path, f'parameters."{p.name}"', f"link {p.link!r} has no <inertial> to change")


def inertia_problem(text: str):
    """A consistency check for :func:`~spacearm_pin.sweep.draws.sample_values`: a link's drawn diagonal."""
    tensors: dict[str, np.ndarray] = {}

    def check(parameter: Parameter, value: Any) -> str | None:
        if parameter.link is None or parameter.name.rpartition(".")[2] != "inertia":
            return None
        if parameter.link not in tensors:
            tensors[parameter.link] = link_tensor(text, parameter.link)
        tensor = tensors[parameter.link].copy()
        tensor[np.diag_indices(3)] = value
        return triangle_problem(np.linalg.eigvalsh(tensor))

    return check


def with_link_parameters(text: str, changes: Sequence[tuple[str, str, Any]]) -> str:
    """The URDF text with links' inertials changed.

    Args:
        text: the URDF.
        changes: ``(link, what, value)``, ``what`` a key of
            :data:`~spacearm_pin.sweep.spec.LINK_PARAMETERS`; numbers, or 3-tuples for ``com`` and
            ``inertia``.

    Returns:
        The new URDF text (numbers written in their shortest exact form).
    """
    tree = _parse(text)
    root: Any = tree.getroot()
    for link, what, value in changes:
        inertial = _inertial(root, link)
        assert inertial is not None  # check_links refused it
        if what in ("mass", "mass_scale"):
            mass = inertial.find("mass")
            if mass is None:
                mass = ET.SubElement(inertial, "mass", value="0")
            old = float(mass.get("value", "0"))
            mass.set("value", repr(float(value) if what == "mass" else old * float(value)))
        elif what == "com":
            origin = inertial.find("origin")
            if origin is None:
                origin = ET.SubElement(inertial, "origin")
            origin.set("xyz", " ".join(repr(float(x)) for x in value))
        else:
            element = inertial.find("inertia")
            if element is None:
                element = ET.SubElement(inertial, "inertia", {k: "0" for k in _INERTIA_KEYS})
            if what == "inertia":
                for key, x in zip(("ixx", "iyy", "izz"), value, strict=True):
                    element.set(key, repr(float(x)))
            else:
                for key in _INERTIA_KEYS:
                    element.set(key, repr(float(element.get(key, "0")) * float(value)))
    return ET.tostring(root, encoding="unicode", xml_declaration=True)
