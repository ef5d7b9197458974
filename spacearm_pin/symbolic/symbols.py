"""The canonical symbols: joint variables and a robot's own parameters, with their URDF values.

Joint variables (Pinocchio's joint order, continuous joints by their angle):
``q1..qn`` [rad or m], ``qd1..qdn`` [rad/s or m/s], ``qdd1..qddn`` [rad/s^2 or m/s^2], real.

Parameters (SI units; a parameter whose URDF value is exactly zero is not a symbol, it is 0):

- **the paper's arm** (``urdf/spacearm.urdf``, recognised by its link and joint names
  ``link1..link3``, ``joint1..joint3``, ``tool_joint``): ``m1 m2 m3`` [kg]; ``l1 l2 l3`` [m] (joint 2's
  offset from joint 1 along x, joint 3's from joint 2, the tool frame's from joint 3); ``l1c l2c
  l3c`` [m] (each link's CoM along its x); ``I1xx I1yy I1zz .. I3zz`` [kg m^2] (table 2, about the
  CoM in the link frame). Any other non-zero entry of these links and joints (a CoM off the link
  axis, a product of inertia, joint 1's height) takes the generic name below.
- **any other robot**, named after its links and joints (non-alphanumerics -> ``_``):
  ``m_<link>`` [kg], ``c_<link>_x|y|z`` [m] (CoM in the link frame), ``I_<link>_xx|xy|xz|yy|yz|zz``
  [kg m^2] (about the CoM, in the link's inertial frame as the URDF gives it; the inertial's
  rotation stays numeric), ``p_<joint>_x|y|z`` [m] (the joint origin's translation in its parent
  frame; joint origin rotations and axes stay numeric). Links are those a joint moves (the root
  link and the links fixed to it are the base: with the base fixed they do not enter).
- **the satellite** (``--base floating``): ``m0`` [kg], ``c0x c0y c0z`` [m] (its CoM in the
  base_link frame), ``I0xx I0xy I0xz I0yy I0yz I0zz`` [kg m^2] (about its CoM, base_link axes).

Masses, diagonal inertias and positive lengths are ``positive`` SymPy symbols, the rest ``real``:
always take symbols from :func:`parameter_symbols` / :func:`joint_symbols` (SymPy tells
``Symbol('m1')`` from ``Symbol('m1', positive=True)``), or match them by name.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from ..model.params import UrdfParams, read_urdf_params

#: The paper's arm: link names and the joints whose x offsets are l1, l2, l3.
ARM_LINKS = ("link1", "link2", "link3")
ARM_JOINTS = ("joint1", "joint2", "joint3", "tool_joint")
_AXES = "xyz"
_INERTIA_KEYS = ((0, 0, "xx"), (0, 1, "xy"), (0, 2, "xz"), (1, 1, "yy"), (1, 2, "yz"), (2, 2, "zz"))

#: Other spellings of the joint variables: regular expression (full match, case-sensitive, the
#: group is the 1-based joint index) -> the canonical name's prefix (``q``, ``qd``, ``qdd``).
JOINT_ALIASES: dict[str, str] = {
    r"(?:theta|θ)_?\{?(\d+)\}?": "q",
    r"q_?\{?(\d+)\}?": "q",
    r"(?:dtheta|theta_?dot|thetadot|dθ|θdot|θ_dot)_?\{?(\d+)\}?": "qd",
    r"(?:qd|dq|qdot|q_dot)_?\{?(\d+)\}?": "qd",
    r"(?:ddtheta|theta_?ddot|thetaddot|ddθ|θddot|θ_ddot)_?\{?(\d+)\}?": "qdd",
    r"(?:qdd|ddq|qddot|q_ddot)_?\{?(\d+)\}?": "qdd",
}
_ALIAS_PATTERNS = [(re.compile(pattern), prefix) for pattern, prefix in JOINT_ALIASES.items()]


def joint_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """The canonical joint variables ``(q, qd, qdd)``, each a tuple of ``n`` real symbols.

    Args:
        n: number of moving joints (Pinocchio's nv for a fixed base).
    """
    q = tuple(sp.Symbol(f"q{i}", real=True) for i in range(1, n + 1))
    qd = tuple(sp.Symbol(f"qd{i}", real=True) for i in range(1, n + 1))
    qdd = tuple(sp.Symbol(f"qdd{i}", real=True) for i in range(1, n + 1))
    return q, qd, qdd


def canonical_joint_name(name: str, n: int) -> str | None:
    """The canonical name (``q2``, ``qd2``, ``qdd2``) of a joint variable's spelling, or ``None``.

    Args:
        name: ``theta_2``, ``theta{2}``, ``θ2``, ``dtheta_2``, ``theta_dot_2``, ``ddtheta_2``,
            ``q_2``, ``qd_2``, ``dq_2``, ``qdot_2``, ``qdd_2``, ``ddq_2``, ``qddot_2`` (and the
            canonical names themselves).
        n: number of joints: an index outside ``1..n`` is not a joint variable.
    """
    for pattern, prefix in _ALIAS_PATTERNS:
        match = pattern.fullmatch(name)
        if match and 1 <= int(match.group(1)) <= n:
            return f"{prefix}{int(match.group(1))}"
    return None


def identifier(name: str) -> str:
    """A URDF name made an identifier: every non-alphanumeric character becomes ``_``."""
    return re.sub(r"\W", "_", name, flags=re.ASCII)


@dataclass(frozen=True)
class ParameterTable:
    """A robot's parameters as SymPy expressions, ready for a derivation.

    Each entry is a symbol of :attr:`symbols`, or the number 0 where the URDF's value is 0.

    Attributes:
        values: parameter name -> URDF value [SI], in a stable order.
        symbols: parameter name -> its SymPy symbol (same order).
        mass: link -> mass [kg] (links a joint moves, and the root's fixed links for a floating base).
        com: link -> CoM [m] in the link frame, (3, 1).
        inertia: link -> rotational inertia [kg m^2] about the CoM in the link frame, (3, 3)
            (the URDF inertial frame's rotation applied numerically).
        translation: joint -> origin translation [m] in the parent link's frame, (3, 1).
        arm: True for the paper's arm (the paper's names).
    """

    values: dict[str, float]
    symbols: dict[str, sp.Symbol]
    mass: dict[str, sp.Expr]
    com: dict[str, sp.Matrix]
    inertia: dict[str, sp.Matrix]
    translation: dict[str, sp.Matrix]
    arm: bool

    def substitutions(self) -> dict[sp.Symbol, float]:
        """Symbol -> URDF value, for ``expr.xreplace``."""
        return {self.symbols[name]: value for name, value in self.values.items()}


def is_paper_arm(params: UrdfParams) -> bool:
    """Whether a URDF is the paper's arm, by its link and joint names."""
    return all(name in params.links for name in ARM_LINKS) and all(name in params.joints for name in ARM_JOINTS)


def _is_positive_kind(name: str, value: float) -> bool:
    """Masses, diagonal moments and the arm's lengths are positive symbols when their value is."""
    if value <= 0.0:
        return False
    return bool(re.fullmatch(r"m\w*|I\w*(xx|yy|zz)|l\dc?", name))


def _inertial_rotations(path: Path) -> dict[str, np.ndarray]:
    """Link -> the rotation (3, 3) of its ``<inertial><origin rpy>`` (identity when none)."""
    import pinocchio as pin

    out: dict[str, np.ndarray] = {}
    for link in ET.parse(path).getroot().iter("link"):
        origin = link.find("inertial/origin")
        rpy = [float(x) for x in origin.get("rpy", "0 0 0").split()] if origin is not None else [0.0, 0.0, 0.0]
        out[str(link.get("name"))] = np.asarray(pin.rpy.rpyToMatrix(*rpy), float)
    return out


def base_links(params: UrdfParams) -> set[str]:
    """The root link and the links fixed to it (through fixed joints only)."""
    fixed = {params.root}
    stack = [params.root]
    while stack:
        for joint in params.child_joints(stack.pop()):
            if joint.type == "fixed":
                fixed.add(joint.child)
                stack.append(joint.child)
    return fixed


class _Builder:
    """Collects named parameters: a zero value gives 0, anything else a symbol."""

    def __init__(self) -> None:
        self.values: dict[str, float] = {}
        self.symbols: dict[str, sp.Symbol] = {}

    def __call__(self, name: str, value: float) -> sp.Expr:
        value = float(value)
        if value == 0.0:
            return sp.Integer(0)
        if name in self.values and self.values[name] != value:
            raise ValueError(f"parameter name {name} given twice with different values")
        self.values[name] = value
        kind = {"positive": True} if _is_positive_kind(name, value) else {"real": True}
        self.symbols[name] = sp.Symbol(name, **kind)  # type: ignore[arg-type]
        return self.symbols[name]


def parameter_table(robot: object, *, floating_links: bool = False) -> ParameterTable:
    """A robot's parameters as symbols (see the module's docstring for the names).

    Args:
        robot: a :class:`~spacearm_pin.model.robot.Robot`, a
            :class:`~spacearm_pin.model.params.UrdfParams`, a URDF path, or ``None`` (the arm).
        floating_links: also name the links fixed to the root link (they ride on a free satellite);
            the root link itself is the satellite (:func:`satellite_parameters`).
    """
    params = _urdf_params(robot)
    arm = is_paper_arm(params)
    rotations = _inertial_rotations(params.path)
    base = base_links(params)
    new = _Builder()
    mass: dict[str, sp.Expr] = {}
    com: dict[str, sp.Matrix] = {}
    inertia: dict[str, sp.Matrix] = {}
    translation: dict[str, sp.Matrix] = {}
    paper: dict[tuple[str, str], str] = {}
    if arm:
        for i, arm_link in enumerate(ARM_LINKS, start=1):
            paper[(arm_link, "m")] = f"m{i}"
            paper[(arm_link, "c_x")] = f"l{i}c"
            for _, _, key in _INERTIA_KEYS:
                if key[0] == key[1]:
                    paper[(arm_link, f"I_{key}")] = f"I{i}{key}"
        for i, arm_joint in enumerate(ARM_JOINTS[1:], start=1):
            paper[(arm_joint, "p_x")] = f"l{i}"
        # the paper's names first, in the paper's order
        order = [f"m{i}" for i in (1, 2, 3)] + [f"l{i}" for i in (1, 2, 3)] + [f"l{i}c" for i in (1, 2, 3)]
        order += [f"I{i}{k}" for i in (1, 2, 3) for k in ("xx", "yy", "zz")]
    else:
        order = []

    def name_of(owner: str, kind: str) -> str:
        if (owner, kind) in paper:
            return paper[(owner, kind)]
        prefix, _, suffix = kind.partition("_")
        return f"{prefix}_{identifier(owner)}" + (f"_{suffix}" if suffix else "")

    for link in params.links.values():
        if link.name in base and not (floating_links and link.name != params.root):
            continue
        mass[link.name] = new(name_of(link.name, "m"), link.mass)
        com[link.name] = sp.Matrix([new(name_of(link.name, f"c_{a}"), link.com[k]) for k, a in enumerate(_AXES)])
        rot = rotations.get(link.name, np.eye(3))
        raw = rot.T @ link.inertia @ rot  # back to the URDF's inertial frame
        entries = {key: new(name_of(link.name, f"I_{key}"), raw[i, j]) for i, j, key in _INERTIA_KEYS}
        local = sp.Matrix(3, 3, [entries[_key(i, j)] for i in range(3) for j in range(3)])
        inertia[link.name] = local if np.allclose(rot, np.eye(3), rtol=0, atol=0) else _rotated(rot, local)
    for joint_params in params.joints.values():
        translation[joint_params.name] = sp.Matrix(
            [new(name_of(joint_params.name, f"p_{a}"), joint_params.origin[k, 3]) for k, a in enumerate(_AXES)]
        )
    ordered = [name for name in order if name in new.values] + [name for name in new.values if name not in order]
    return ParameterTable(
        values={name: new.values[name] for name in ordered},
        symbols={name: new.symbols[name] for name in ordered},
        mass=mass,
        com=com,
        inertia=inertia,
        translation=translation,
        arm=arm,
    )


def _key(i: int, j: int) -> str:
    a, b = sorted((i, j))
    return _AXES[a] + _AXES[b]


def _rotated(rot: np.ndarray, local: sp.Matrix) -> sp.Matrix:
    """R I R^T with a numeric R (entries rounded where they are integers to 1e-15)."""
    r = sp.Matrix(3, 3, lambda i, j: _clean(float(rot[i, j])))
    return (r * local * r.T).applyfunc(sp.expand)


def _clean(value: float, atol: float = 1e-15) -> sp.Expr:
    """A rotation entry as SymPy: exact 0, 1, -1 where within ``atol``, else a Float."""
    for exact in (0, 1, -1):
        if abs(value - exact) <= atol:
            return sp.Integer(exact)
    return sp.Float(value, 17)


def _urdf_params(robot: object) -> UrdfParams:
    if isinstance(robot, UrdfParams):
        return robot
    path = getattr(robot, "path", robot)
    return read_urdf_params(path)  # type: ignore[arg-type]


def robot_parameters(robot: object) -> dict[str, float]:
    """The robot's parameter names -> their URDF values [SI], in a stable order (zeros absent).

    Args:
        robot: a :class:`~spacearm_pin.model.robot.Robot` (or a URDF path, or ``None`` for the arm).
    """
    return dict(parameter_table(robot).values)


def parameter_symbols(robot: object) -> dict[str, sp.Symbol]:
    """The robot's parameter names -> their SymPy symbols (same names and order as :func:`robot_parameters`)."""
    return dict(parameter_table(robot).symbols)


#: Satellite parameter names: mass, CoM in base_link, inertia about the CoM in base_link axes.
SATELLITE_NAMES = ("m0", "c0x", "c0y", "c0z", "I0xx", "I0xy", "I0xz", "I0yy", "I0yz", "I0zz")


def satellite_parameters(satellite: object) -> tuple[dict[str, float], sp.Expr, sp.Matrix, sp.Matrix]:
    """The satellite's parameters as symbols.

    Args:
        satellite: a :class:`~spacearm_pin.model.floating.SatelliteParams` (``mass``, ``com``,
            ``inertia`` in the base_link frame).

    Returns:
        ``(values, mass, com, inertia)``: name -> value [SI] (zeros absent), and the mass [kg],
        CoM (3, 1) [m] and inertia (3, 3) [kg m^2] as expressions in those symbols.
    """
    new, mass, com, inertia = _satellite_built(satellite)
    return dict(new.values), mass, com, inertia


def satellite_symbols(satellite: object) -> tuple[dict[str, float], dict[str, sp.Symbol]]:
    """The satellite's parameters by name: ``(values [SI], symbols)``, as :func:`satellite_parameters` makes them."""
    new = _satellite_built(satellite)[0]
    return dict(new.values), dict(new.symbols)


def _satellite_built(satellite: object) -> tuple[_Builder, sp.Expr, sp.Matrix, sp.Matrix]:
    """The builder holding the satellite's symbols, and its mass, CoM and inertia in them."""
    new = _Builder()
    sat: Any = satellite
    mass = new("m0", float(sat.mass))
    com_values = np.asarray(sat.com, dtype=float)
    com = sp.Matrix([new(f"c0{a}", com_values[k]) for k, a in enumerate(_AXES)])
    tensor = np.asarray(sat.inertia, dtype=float)
    entries = {key: new(f"I0{key}", tensor[i, j]) for i, j, key in _INERTIA_KEYS}
    inertia = sp.Matrix(3, 3, [entries[_key(i, j)] for i in range(3) for j in range(3)])
    return new, mass, com, inertia


def display_names(table: ParameterTable, n: int) -> dict[str, tuple[str, str]]:
    """Symbol name -> (text, LaTeX) for printing: the paper's θ1.., θ̇1.., θ̈1.. for the arm.

    Args:
        table: the robot's parameters.
        n: number of joints.
    """
    out: dict[str, tuple[str, str]] = {}
    letter, tex = ("θ", r"\theta") if table.arm else ("q", "q")
    for i in range(1, n + 1):
        out[f"q{i}"] = (f"{letter}{i}", rf"{tex}_{{{i}}}")
        out[f"qd{i}"] = (f"{letter}\u0307{i}", rf"\dot{{{tex}}}_{{{i}}}")
        out[f"qdd{i}"] = (f"{letter}\u0308{i}", rf"\ddot{{{tex}}}_{{{i}}}")
    return out
