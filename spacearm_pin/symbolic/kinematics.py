"""Body Jacobians of a URDF tree in closed form, each in its own body's frame.

Every column of a body's Jacobian is written in that body's frame, so it depends only on the
joints between the column's joint and the body; rotations about the same axis with nothing in
between are composed into one rotation by the sum of their angles (``q2 + q3``), so the sums
arise by construction and no trigonometric simplification is needed to find them.

Frames: a moving joint's frame is its child link's frame (URDF); a *body* is a moving joint's
child link with every link fixed to it (through fixed joints), expressed in that link's frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..model.params import MOVING_JOINT_TYPES, UrdfParams
from .symbols import ParameterTable, _clean

#: Tolerance on rotation entries and axis components recognised as exact 0 or +-1: URDFs print
#: pi/2 to 11 digits (1.57079632679, whose cosine is 5e-12); the check against Pinocchio bounds
#: what this costs (below 1e-10 relative).
EXACT_ATOL = 1e-10


@dataclass(frozen=True)
class Joint:
    """One moving joint, relative to its parent body.

    Attributes:
        index: position in Pinocchio's order (0-based; the variable is ``q{index+1}``).
        name: URDF name.
        prismatic: True for a prismatic joint, False for revolute/continuous.
        parent: index of the parent body's joint, -1 for the base.
        rotation: fixed rotation (3, 3) from the parent body frame to the joint frame before motion.
        translation: joint origin (3, 1) [m] in the parent body frame (symbols).
        axis: unit axis (3, 1) in the joint frame (numbers).
    """

    index: int
    name: str
    prismatic: bool
    parent: int
    rotation: sp.Matrix
    translation: sp.Matrix
    axis: sp.Matrix


@dataclass(frozen=True)
class MassElement:
    """A link's inertial parameters in the frame of the body carrying it.

    Attributes:
        body: index of the body's joint (-1: the base).
        mass: mass [kg].
        com: CoM (3, 1) [m] in the body frame.
        inertia: rotational inertia (3, 3) [kg m^2] about the CoM, body axes.
    """

    body: int
    mass: sp.Expr
    com: sp.Matrix
    inertia: sp.Matrix


def _exact_matrix(values: np.ndarray) -> sp.Matrix:
    cols = values.shape[1] if values.ndim > 1 else 1
    return sp.Matrix(values.shape[0], cols, [_clean(float(v), EXACT_ATOL) for v in values.flat])


def tree(
    params: UrdfParams, order: list[str], table: ParameterTable, *, base: bool = False
) -> tuple[list[Joint], list[MassElement]]:
    """The moving joints in Pinocchio's order and the mass elements on them.

    Args:
        params: the URDF read by yourdfpy.
        order: moving joint names in Pinocchio's order.
        table: the parameter symbols.
        base: return instead the elements fixed to the root (body -1, in the root frame) that
            ``table`` names (``parameter_table(..., floating_links=True)``: they ride on a free satellite).

    Returns:
        ``(joints, elements)``; without ``base`` the links fixed to the root carry no element.
    """
    index = {name: i for i, name in enumerate(order)}
    # frame of each link relative to its body: (body index, rotation body<-link, translation in body)
    frames: dict[str, tuple[int, sp.Matrix, sp.Matrix]] = {params.root: (-1, sp.eye(3), sp.zeros(3, 1))}
    joints: dict[int, Joint] = {}
    stack = [params.root]
    while stack:
        link = stack.pop()
        body, rot, pos = frames[link]
        for joint in params.child_joints(link):
            origin_rot = _exact_matrix(np.asarray(joint.origin[:3, :3]))
            place = pos + rot * table.translation[joint.name]
            if joint.type in MOVING_JOINT_TYPES:
                i = index[joint.name]
                joints[i] = Joint(
                    index=i,
                    name=joint.name,
                    prismatic=joint.type == "prismatic",
                    parent=body,
                    rotation=rot * origin_rot,
                    translation=place,
                    axis=_exact_matrix(np.asarray(joint.axis).reshape(3, 1)),
                )
                frames[joint.child] = (i, sp.eye(3), sp.zeros(3, 1))
            else:
                frames[joint.child] = (body, rot * origin_rot, place)
            stack.append(joint.child)
    elements = []
    for name in table.mass:
        body, rot, pos = frames[name]
        if (body < 0) != base:
            continue
        elements.append(
            MassElement(
                body=body,
                mass=table.mass[name],
                com=pos + rot * table.com[name],
                inertia=(rot * table.inertia[name] * rot.T) if rot != sp.eye(3) else table.inertia[name],
            )
        )
    return [joints[i] for i in range(len(order))], elements


def _cleaned(vector: sp.Matrix) -> sp.Matrix:
    """A numeric vector with entries within :data:`EXACT_ATOL` of 0 or +-1 made exact."""
    return vector.applyfunc(lambda v: _clean(float(v), EXACT_ATOL) if v.is_number else v)


def axis_rotation(axis: sp.Matrix, angle: sp.Expr) -> sp.Matrix:
    """Rotation (3, 3) by ``angle`` [rad] about the unit ``axis`` (Rodrigues), exact for axes along x, y, z."""
    k = sp.Matrix([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return sp.eye(3) + sp.sin(angle) * k + (1 - sp.cos(angle)) * (k * k)


class Chain:
    """Rotations between bodies, with chained rotations about one axis composed by angle sums.

    Args:
        joints: the moving joints (Pinocchio's order).
        q: the joint position symbols.
    """

    def __init__(self, joints: list[Joint], q: tuple[sp.Symbol, ...]):
        self.joints = joints
        self.q = q
        self._cache: dict[tuple[int, int], sp.Matrix] = {}

    def path(self, ancestor: int, body: int) -> list[int]:
        """Joints from below ``ancestor`` down to ``body`` (inclusive), root to leaf; [] when equal."""
        out = []
        while body != ancestor:
            if body < 0:
                raise ValueError("not an ancestor")
            out.append(body)
            body = self.joints[body].parent
        return out[::-1]

    def is_ancestor(self, ancestor: int, body: int) -> bool:
        """Whether ``ancestor`` is ``body`` or above it (-1, the base, is above everything)."""
        while body >= 0:
            if body == ancestor:
                return True
            body = self.joints[body].parent
        return ancestor == -1

    def rotation(self, ancestor: int, body: int) -> sp.Matrix:
        """Rotation (3, 3) of ``body``'s frame in ``ancestor``'s frame (``ancestor <- body``).

        The product ``F_1 Rot(a_1, q_1) F_2 Rot(a_2, q_2) ...`` is rewritten as
        ``(F_1 F_2 ...) Rot(a_1', q_1) Rot(a_2', q_2) ...`` (``Rot(a, t) F = F Rot(F^T a, t)``), and
        neighbouring rotations about one axis become one rotation by the sum of their angles.
        """
        key = (ancestor, body)
        if key not in self._cache:
            fixed, factors = self.factors(ancestor, body)
            out = fixed
            for axis, angle in factors:
                out = (out * axis_rotation(axis, angle)).applyfunc(sp.expand)
            self._cache[key] = out
        return self._cache[key]

    def factors(self, ancestor: int, body: int) -> tuple[sp.Matrix, list[tuple[sp.Matrix, sp.Expr]]]:
        """``(F, [(a_1', t_1), ...])`` with :meth:`rotation` ``= F Rot(a_1', t_1) Rot(a_2', t_2) ...``.

        ``F`` (3, 3) is the product of the fixed rotations, the ``a'`` unit axes (3, 1) (numbers) and
        the ``t`` angles (a joint's symbol or a sum of neighbours' about one axis).
        """
        fixed = sp.eye(3)
        factors: list[tuple[sp.Matrix, sp.Expr]] = []
        for k in self.path(ancestor, body):
            joint = self.joints[k]
            if joint.rotation != sp.eye(3):
                fixed = fixed * joint.rotation
                factors = [(_cleaned(joint.rotation.T * axis), angle) for axis, angle in factors]
            if joint.prismatic:
                continue
            if factors and factors[-1][0] == joint.axis:
                factors[-1] = (joint.axis, factors[-1][1] + self.q[k])
            else:
                factors.append((joint.axis, self.q[k]))
        return fixed, factors

    def origin_in(self, joint: int, body: int) -> sp.Matrix:
        """Position (3, 1) [m] of ``body``'s origin relative to ``joint``'s origin, in ``body``'s frame."""
        out = sp.zeros(3, 1)
        for k in self.path(joint, body):
            parent = self.joints[k].parent
            moved = self.joints[k].translation
            if self.joints[k].prismatic:
                moved = moved + self.joints[k].rotation * self.joints[k].axis * self.q[k]
            # the translation of joint k is in its parent's frame: bring it to body's frame
            out += self.rotation(parent, body).T * moved
        return out.applyfunc(sp.expand)

    def world_position(self, body: int, point: sp.Matrix) -> sp.Matrix:
        """Position (3, 1) [m] of a point given in ``body``'s frame, in the root (base) frame."""
        out = self.rotation(-1, body) * point
        for k in self.path(-1, body):
            moved = self.joints[k].translation
            if self.joints[k].prismatic:
                moved = moved + self.joints[k].rotation * self.joints[k].axis * self.q[k]
            out += self.rotation(-1, self.joints[k].parent) * moved if self.joints[k].parent >= 0 else moved
        return out.applyfunc(sp.expand)
