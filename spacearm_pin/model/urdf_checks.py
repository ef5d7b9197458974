"""Checks of a URDF's tree and numbers, in one linear pass, before any parser sees the file.

Pinocchio's URDF reader (urdfdom) crashes the process on some malformed trees (a joint
whose child is its own parent: a segmentation fault), prints its complaints on stderr and
then loads the file anyway (an ``<inertial>`` without ``<mass>``), overflows its stack on
deep chains and needs memory growing as the cube of the number of degrees of freedom. The
checks here refuse all of that first, each with one line naming the link or joint and what
was expected, by raising :class:`~spacearm_pin.exceptions.UrdfError`.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections import deque

from ..exceptions import UrdfError

#: Most degrees of freedom: Pinocchio's ``Data`` holds nv x nv x nv tensors, about
#: :data:`DATA_BYTES_PER_DOF3` nv^3 bytes (0.5 GB at 200, 4 GB at 400, measured).
MAX_DOF = 200
#: Bytes per nv^3 of one Pinocchio ``Data`` (measured on Pinocchio 4.1: 600 MB at nv = 200).
DATA_BYTES_PER_DOF3 = 64
#: Most links: Pinocchio's URDF reader takes time quadratic in the number of links
#: (1.4 s at 10 000 links, 146 s at 100 000, measured).
MAX_LINKS = 10_000
#: Seconds Pinocchio takes to read :data:`MAX_LINKS` links (for the estimate in the message).
SECONDS_AT_MAX_LINKS = 1.4
#: Most links on one root-to-leaf path: deeper chains overflow the C++ reader's stack
#: (a crash between 3000 and 4000 links, measured).
MAX_DEPTH = 1_000

#: Deepest nesting of XML elements: yourdfpy's XML parser (lxml) stops at 256 levels and then
#: reads the file differently; a URDF needs about 6.
MAX_XML_DEPTH = 100
#: Largest magnitude of any number of a URDF: beyond it products of lengths, masses and
#: inertias overflow (example-robot-data's largest is a joint limit of 1e16).
MAX_MAGNITUDE = 1e18

#: Joint types of the URDF specification, with their degrees of freedom (velocity dimension).
JOINT_DOF = {"revolute": 1, "continuous": 1, "prismatic": 1, "fixed": 0, "floating": 6, "planar": 3}

# A decimal number as urdfdom accepts it (no nan, inf, hex, underscores, non-ASCII digits).
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


class _Checker:
    """Number parsing with errors naming the element (one instance per file)."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, reason: str) -> UrdfError:
        return UrdfError(self.path, reason)

    def numbers(
        self, where: str, element: ET.Element, attr: str, count: int, default: str | None = None
    ) -> list[float]:
        """``count`` finite numbers from a whitespace-separated attribute."""
        text = element.get(attr, default)
        expected = "a finite decimal number" if count == 1 else f"{count} finite decimal numbers"
        if text is None:
            raise self.fail(f"{where}: <{element.tag}> has no {attr!r}, expected {expected}")
        words = text.split()
        if len(words) != count or not all(_NUMBER.fullmatch(w) for w in words):
            raise self.fail(f"{where}: <{element.tag} {attr}={text!r}>, expected {expected}")
        values = [float(w) for w in words]
        if not all(abs(v) <= MAX_MAGNITUDE for v in values):
            raise self.fail(
                f"{where}: <{element.tag} {attr}={text!r}>, "
                f"expected {expected} within +-MAX_MAGNITUDE = {MAX_MAGNITUDE:g}"
            )
        return values

    def number(self, where: str, element: ET.Element, attr: str, default: str | None = None) -> float:
        return self.numbers(where, element, attr, 1, default)[0]

    def optional(self, where: str, element: ET.Element | None, attrs: tuple[str, ...]) -> dict[str, float]:
        """The attributes of ``attrs`` that ``element`` has, as finite numbers."""
        if element is None:
            return {}
        return {a: self.number(where, element, a) for a in attrs if element.get(a) is not None}

    def origin(self, where: str, parent: ET.Element) -> None:
        origin = parent.find("origin")
        if origin is not None:
            self.numbers(where, origin, "xyz", 3, "0 0 0")
            self.numbers(where, origin, "rpy", 3, "0 0 0")


def _check_link(check: _Checker, link: ET.Element, name: str) -> None:
    where = f"link {name!r}"
    inertial = link.find("inertial")
    if inertial is not None:
        check.origin(where, inertial)
        mass, inertia = inertial.find("mass"), inertial.find("inertia")
        if mass is None or inertia is None:
            missing = "<mass>" if mass is None else "<inertia>"
            raise check.fail(f"{where}: <inertial> has no {missing}, expected both <mass> and <inertia>")
        value = check.number(where, mass, "value")
        if value < 0.0:
            raise check.fail(f"{where}: mass {value} kg, expected a finite mass >= 0")
        for attr in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            check.number(where, inertia, attr)
    for tag in ("visual", "collision"):
        for shape in link.findall(tag):
            check.origin(where, shape)
            geometry = shape.find("geometry")
            for element in () if geometry is None else list(geometry):
                sizes = {"box": ("size", 3), "cylinder": ("radius", 1), "sphere": ("radius", 1), "mesh": ("scale", 3)}
                values: list[float] = []
                if element.tag in sizes and element.get(sizes[element.tag][0]) is not None:
                    values = check.numbers(where, element, *sizes[element.tag])
                if element.tag == "cylinder" and element.get("length") is not None:
                    values.append(check.number(where, element, "length"))
                if element.tag != "mesh" and any(v < 0.0 for v in values):  # a mesh's negative scale mirrors it
                    raise check.fail(f"{where}: <{tag}> <{element.tag}> has a negative size {values}, expected "
                                     "sizes >= 0 [m]")  # fmt: skip


def _check_joint(check: _Checker, joint: ET.Element, name: str) -> str:
    """Check one joint's type and numbers; return its type."""
    where = f"joint {name!r}"
    kind = joint.get("type")
    if kind is None:
        raise check.fail(f'{where}: no type, expected type="{"|".join(JOINT_DOF)}"')
    if kind not in JOINT_DOF:
        raise check.fail(f"{where}: type {kind!r}, expected one of {', '.join(JOINT_DOF)}")
    check.origin(where, joint)
    axis_element = joint.find("axis")
    if kind in ("revolute", "continuous", "prismatic", "planar"):
        axis = [1.0, 0.0, 0.0] if axis_element is None else check.numbers(where, axis_element, "xyz", 3)
        if not any(axis):
            raise check.fail(f"{where}: axis is zero, expected a direction")
    limit = joint.find("limit")
    if limit is None and kind in ("revolute", "prismatic"):
        raise check.fail(f"{where}: a {kind} joint needs <limit effort=... velocity=...>")
    if limit is not None:
        values = check.optional(where, limit, ("lower", "upper"))
        for attr in ("effort", "velocity"):
            value = check.number(where, limit, attr)  # urdfdom requires both on any joint
            if value < 0.0:
                raise check.fail(f"{where}: {attr} limit {value:g}, expected >= 0")
        lower, upper = values.get("lower", 0.0), values.get("upper", 0.0)
        if kind in ("revolute", "prismatic") and lower > upper:
            raise check.fail(f"{where}: lower limit {lower:g} > upper limit {upper:g}, expected lower <= upper")
    check.optional(where, joint.find("dynamics"), ("damping", "friction"))
    check.optional(where, joint.find("calibration"), ("rising", "falling"))
    check.optional(
        where, joint.find("safety_controller"), ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")
    )
    check.optional(where, joint.find("mimic"), ("multiplier", "offset"))  # Pinocchio ignores mimic joints
    return kind


def _names(check: _Checker, elements: list[ET.Element], what: str) -> list[str]:
    names: list[str] = []
    seen: set[str] = set()
    for element in elements:
        name = element.get("name")
        if not name:
            raise check.fail(f'a <{what}> has no name, expected name="..."')
        if name in seen:
            raise check.fail(f"two {what}s are named {name!r}, expected unique names")
        seen.add(name)
        names.append(name)
    return names


def _endpoint(check: _Checker, joint: ET.Element, name: str, tag: str, links: set[str]) -> str:
    element = joint.find(tag)
    link = None if element is None else element.get("link")
    if not link:
        raise check.fail(f'joint {name!r}: no <{tag} link="..."/>, expected one')
    if link not in links:
        raise check.fail(f"joint {name!r}: {tag} link {link!r} is not a <link> of the file")
    return link


def check_urdf_tree(root: ET.Element, path: str) -> None:
    """Check a parsed URDF: names, tree structure, numbers and sizes, in time linear in its size.

    Args:
        root: the ``<robot>`` element.
        path: the file, for the messages.

    Raises:
        UrdfError: a missing or duplicate name; a joint naming an unknown link, a link with two
            parent joints, a joint whose child is its own parent, a cycle, several roots; an
            unknown joint type; a number that is not a finite decimal (NaN, inf, 1e999, hex),
            a zero axis, a negative mass, effort or velocity limit, a negative box, sphere or
            cylinder size, a lower limit above the upper one, an ``<inertial>`` without ``<mass>``
            or ``<inertia>``; more than :data:`MAX_LINKS` links, :data:`MAX_DOF` degrees of
            freedom or a chain deeper than :data:`MAX_DEPTH` links.
    """
    check = _Checker(path)
    stack = [(root, 1)]
    while stack:
        element, level = stack.pop()
        if level > MAX_XML_DEPTH:
            raise check.fail(f"XML elements nested more than MAX_XML_DEPTH = {MAX_XML_DEPTH} deep, expected a URDF")
        stack.extend((child, level + 1) for child in element)
    if not root.get("name"):
        raise check.fail('<robot> has no name, expected <robot name="...">')
    link_elements, joint_elements = root.findall("link"), root.findall("joint")
    if len(link_elements) > MAX_LINKS:
        estimate = SECONDS_AT_MAX_LINKS * (len(link_elements) / MAX_LINKS) ** 2
        raise check.fail(
            f"{len(link_elements)} links: Pinocchio would take about {estimate:.0f} s to read them (quadratic); "
            f"at most MAX_LINKS = {MAX_LINKS} links are accepted"
        )
    link_names = _names(check, link_elements, "link")
    joint_names = _names(check, joint_elements, "joint")
    links = set(link_names)
    for link, name in zip(link_elements, link_names, strict=True):
        _check_link(check, link, name)
    parent_joint: dict[str, str] = {}
    parent_link: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    dof = 0
    for joint, name in zip(joint_elements, joint_names, strict=True):
        dof += JOINT_DOF[_check_joint(check, joint, name)]
        parent = _endpoint(check, joint, name, "parent", links)
        child = _endpoint(check, joint, name, "child", links)
        if parent == child:
            raise check.fail(f"joint {name!r}: link {child!r} is both its parent and its child, expected two links")
        if child in parent_joint:
            raise check.fail(
                f"link {child!r} is the child of joints {parent_joint[child]!r} and {name!r}, "
                "expected one parent joint per link (a tree)"
            )
        parent_joint[child], parent_link[child] = name, parent
        children.setdefault(parent, []).append(child)
    if dof > MAX_DOF:
        gigabytes = DATA_BYTES_PER_DOF3 * dof**3 / 1e9
        raise check.fail(
            f"{dof} degrees of freedom: Pinocchio's data for them would take about {gigabytes:.3g} GB "
            f"(it grows as dof^3); at most MAX_DOF = {MAX_DOF} are accepted"
        )
    roots = [name for name in link_names if name not in parent_joint]
    if len(roots) > 1:
        shown = ", ".join(repr(r) for r in roots[:5]) + (", ..." if len(roots) > 5 else "")
        raise check.fail(f"{len(roots)} root links ({shown}), expected one tree (join them with joints)")
    depth = {roots[0]: 1} if roots else {}
    queue = deque(roots)
    while queue:
        parent = queue.popleft()
        for child in children.get(parent, ()):
            depth[child] = depth[parent] + 1
            if depth[child] > MAX_DEPTH:
                raise check.fail(
                    f"a chain of more than MAX_DEPTH = {MAX_DEPTH} links (at link {child!r}): too deep for "
                    "Pinocchio's reader, expected a shallower tree"
                )
            queue.append(child)
    if len(depth) < len(link_names):
        raise check.fail(f"joints {_cycle(link_names, depth, parent_link, parent_joint)} form a cycle, expected a tree")


def _cycle(
    link_names: list[str], reached: dict[str, int], parent_link: dict[str, str], parent_joint: dict[str, str]
) -> str:
    """The joints of a cycle among the links not reached from the root, in order, quoted."""
    link = next(name for name in link_names if name not in reached)
    order: dict[str, int] = {}
    while link not in order:  # every unreached link has a parent (else it would be a root)
        order[link] = len(order)
        link = parent_link[link]
    cycle = [name for name, k in order.items() if k >= order[link]]
    return " -> ".join(repr(parent_joint[name]) for name in reversed(cycle))
