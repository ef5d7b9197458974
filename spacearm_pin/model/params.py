"""Reading a URDF with yourdfpy into plain numbers, independently of Pinocchio.

This is the second parser of the toolkit: :mod:`spacearm_pin.model.crosscheck` compares what it
reads with what Pinocchio reads, number by number.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import UrdfError
from ..interrupts import raise_if_interrupted, signals_deferred
from .urdf_file import check_urdf_file

#: URDF joint types that move (one degree of freedom).
MOVING_JOINT_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class LinkParams:
    """Inertial parameters of one URDF link.

    Attributes:
        name: link name.
        mass: mass [kg].
        com: centre of mass [m] in the link frame, shape (3,).
        inertia: rotational inertia [kg m^2] about the CoM, axes of the link frame, (3, 3).
    """

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class JointParams:
    """Kinematic parameters of one URDF joint.

    Attributes:
        name: joint name.
        type: URDF type (``revolute``, ``continuous``, ``prismatic``, ``fixed``, ...).
        parent: parent link name.
        child: child link name.
        origin: transform child-joint frame -> parent-link frame, (4, 4), [m].
        axis: unit axis in the joint frame, shape (3,).
        lower: lower position limit [rad or m], ``None`` when the URDF gives none.
        upper: upper position limit [rad or m], ``None`` when the URDF gives none.
        effort: effort limit [N m or N], ``None`` when the URDF gives none.
        velocity: velocity limit [rad/s or m/s], ``None`` when the URDF gives none.
    """

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None


@dataclass(frozen=True)
class UrdfParams:
    """Everything the toolkit reads from a URDF, as plain numbers.

    Attributes:
        path: the URDF file.
        name: the robot's name.
        links: link parameters by name, in file order.
        joints: joint parameters by name, in file order.
        root: the root link's name.
    """

    path: Path
    name: str
    links: dict[str, LinkParams]
    joints: dict[str, JointParams]
    root: str

    @property
    def moving_joints(self) -> list[JointParams]:
        """Joints with one degree of freedom, in file order."""
        return [j for j in self.joints.values() if j.type in MOVING_JOINT_TYPES]

    @property
    def total_mass(self) -> float:
        """Sum of all link masses [kg]."""
        return float(sum(link.mass for link in self.links.values()))

    @property
    def moving_mass(self) -> float:
        """Mass [kg] of the links a joint moves: all but the root link and the links fixed to it.

        The arm's own mass (the root link is the satellite, or the robot's base).
        """
        fixed = {self.root}
        changed = True
        while changed:
            changed = False
            for joint in self.joints.values():
                if joint.type == "fixed" and joint.parent in fixed and joint.child not in fixed:
                    fixed.add(joint.child)
                    changed = True
        return float(sum(link.mass for name, link in self.links.items() if name not in fixed))

    @functools.cached_property
    def _children(self) -> dict[str, list[JointParams]]:
        """Parent link name -> its child joints, in file order (built once)."""
        out: dict[str, list[JointParams]] = {}
        for joint in self.joints.values():
            out.setdefault(joint.parent, []).append(joint)
        return out

    def child_joints(self, link: str) -> list[JointParams]:
        """Joints whose parent is ``link``."""
        return list(self._children.get(link, ()))

    @property
    def total_length(self) -> float:
        """Longest root-to-leaf path [m]: the sum of joint-origin offsets along it.

        For a serial arm this is its length stretched out (3.0 m for the paper's arm).
        Computed without recursion, in time linear in the number of joints.
        """
        reach = {self.root: 0.0}
        stack = [self.root]
        while stack:
            link = stack.pop()
            for joint in self._children.get(link, ()):
                reach[joint.child] = reach[link] + float(np.linalg.norm(joint.origin[:3, 3]))
                stack.append(joint.child)
        return max(reach.values())


def _limit(limit: object, attr: str) -> float | None:
    value = getattr(limit, attr, None) if limit is not None else None
    return None if value is None else float(value)


def read_urdf_params(urdf: str | Path | None = None) -> UrdfParams:
    """Read a URDF with yourdfpy into :class:`UrdfParams`.

    Args:
        urdf: path of the URDF; ``None`` means the paper's arm.

    Returns:
        The link and joint parameters, SI units, frames as in the URDF.

    Raises:
        UrdfError: the file is unusable (see :func:`~spacearm_pin.model.urdf_file.check_urdf_file`)
            or yourdfpy rejects it.
    """
    path = check_urdf_file(urdf)
    with signals_deferred():  # trimesh swallows an interrupt in its optional imports, which rtree prints: held
        import yourdfpy  # imported here: it pulls in trimesh, slow to import

    logging.getLogger("yourdfpy").setLevel(logging.CRITICAL + 1)  # its errors become ours, in one line
    try:
        robot = yourdfpy.URDF.load(
            str(path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
        ).robot
    except Exception as exc:  # yourdfpy raises lxml and ValueError alike
        raise_if_interrupted()  # an interrupt that lxml turned into an error
        raise UrdfError(str(path), f"yourdfpy cannot read it: {exc}") from None
    links: dict[str, LinkParams] = {}
    for link in robot.links:
        inertial = link.inertial
        if inertial is None or inertial.mass is None:
            links[link.name] = LinkParams(link.name, 0.0, np.zeros(3), np.zeros((3, 3)))
            continue
        origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float)
        rot = origin[:3, :3]
        inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
        links[link.name] = LinkParams(link.name, float(inertial.mass), origin[:3, 3].copy(), rot @ inertia @ rot.T)
    joints: dict[str, JointParams] = {}
    for joint in robot.joints:
        axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, float)
        norm = np.linalg.norm(axis)
        if joint.type in MOVING_JOINT_TYPES and norm == 0.0:
            raise UrdfError(str(path), f"joint {joint.name}: axis is zero, expected a direction")
        joints[joint.name] = JointParams(
            name=joint.name,
            type=joint.type,
            parent=joint.parent,
            child=joint.child,
            origin=np.eye(4) if joint.origin is None else np.asarray(joint.origin, float),
            axis=axis / norm if norm > 0 else axis,
            lower=_limit(joint.limit, "lower") if joint.type != "continuous" else None,
            upper=_limit(joint.limit, "upper") if joint.type != "continuous" else None,
            effort=_limit(joint.limit, "effort"),
            velocity=_limit(joint.limit, "velocity"),
        )
    children = {j.child for j in joints.values()}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise UrdfError(str(path), f"expected one root link, found {roots}")
    return UrdfParams(path=path, name=robot.name, links=links, joints=joints, root=roots[0])
