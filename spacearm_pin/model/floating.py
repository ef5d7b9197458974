"""The arm on a free-floating satellite: a Pinocchio model with a free-flyer root joint.

The satellite is the URDF's root link (``base_link`` of the paper's arm). Zero gravity and no
external wrench: the system's linear and angular momentum are conserved.

Frames and coordinates used by every floating-base function of the toolkit:

- **inertial frame**: Pinocchio's world, which coincides with the root link (base_link) at
  t = 0 for a motion that starts at the identity base pose.
- **full configuration** ``q_full``, shape (nq,) = (7 + nq_arm,): Pinocchio's. ``q_full[:3]``
  is the base_link origin [m] in the inertial frame, ``q_full[3:7]`` its orientation as a unit
  quaternion ``(qx, qy, qz, qw)`` (scalar last), then the arm joints (continuous joints as
  (cos, sin) pairs).
- **full velocity** ``v_full``, shape (nv,) = (6 + n,): Pinocchio's. ``v_full[:3]`` is the
  velocity [m/s] of the base_link origin and ``v_full[3:6]`` the base's angular velocity
  [rad/s], both expressed in the *base_link frame* (Pinocchio's LOCAL convention); then the
  joint rates.
- **arm coordinates** ``q``, ``qd``, ``qdd``, shape (n,): one number per arm joint (angle
  [rad] or displacement [m]), in Pinocchio's joint order, as everywhere in the toolkit.
- **base pose** ``base_pose``, shape (7,): ``q_full[:7]``. **Base twist** ``base_twist``,
  shape (6,): velocity [m/s] of the base_link origin and angular velocity [rad/s], both in
  the *inertial* frame; :func:`twist_local_to_world` and :func:`twist_world_to_local`
  convert to and from Pinocchio's ``v_full[:6]``.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import InertiaWarning, SpacearmError, UrdfError
from .urdf_file import check_urdf_file, package_dirs_for

#: Default satellite mass [kg]: ETS-VII's chaser satellite (NASDA, 1997; 2,540 kg at launch,
#: with its 2 m, 6-DOF arm), rounded. ETS-VII is the free-floating space-robot experiment the
#: paper's literature (Yoshida, Nenchev & Umetani) is built on; the paper's 3 m, 237.5 kg arm
#: is about a tenth of this mass, the same ratio as ETS-VII's arm to its chaser.
DEFAULT_SATELLITE_MASS = 2500.0
#: Default satellite edge [m]: a uniform cube 2.0 m on a side (bulk density 312 kg/m^3).
DEFAULT_SATELLITE_EDGE = 2.0
#: Default principal moments IXX, IYY, IZZ [kg m^2] about the satellite's CoM, base_link axes:
#: those of the uniform cube, m * a^2 / 6 = 1666.67 kg m^2 each. An assumption, not data.
DEFAULT_SATELLITE_INERTIA = (DEFAULT_SATELLITE_MASS * DEFAULT_SATELLITE_EDGE**2 / 6.0,) * 3
#: Default satellite CoM [m] in the base_link frame: the arm's joint 1 (the base_link origin)
#: sits at the centre of the cube's top (+z) face, so the cube's centre is 1.0 m below it.
DEFAULT_SATELLITE_COM = (0.0, 0.0, -DEFAULT_SATELLITE_EDGE / 2.0)

#: Largest satellite mass [kg], principal moment [kg m^2] and CoM offset [m] accepted; the smallest
#: mass and moment are these times :data:`SATELLITE_RANGE` (beyond, the dynamics are not finite in
#: double precision: a 1e300 kg satellite makes H_b singular, a 1e-300 kg one infinite rates).
MAX_SATELLITE_MASS, MAX_SATELLITE_MOMENT, MAX_SATELLITE_COM = 1e12, 1e15, 1e3
#: Dynamic range of the satellite's mass and moments (smallest / largest).
SATELLITE_RANGE = 1e-18

#: Number of configuration and velocity coordinates of the free-flyer root.
BASE_NQ, BASE_NV = 7, 6


class SatelliteParamsError(SpacearmError):
    """A satellite parameter is unusable.

    Attributes:
        name: the parameter (``base_mass``, ``base_inertia``, ``base_com``).
        value: what was given.
        expected: what was expected, in words.
    """

    def __init__(self, name: str, value: object, expected: str):
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"satellite {name} {value!r}: expected {expected}")


@dataclass(frozen=True)
class SatelliteParams:
    """Inertial parameters of the satellite body.

    The root link's own, without the links fixed to it.

    Attributes:
        mass: mass [kg].
        com: centre of mass [m] in the root-link (base_link) frame, shape (3,).
        inertia: rotational inertia [kg m^2] about the CoM, base_link axes, shape (3, 3).
        source: where each of mass, inertia, com came from: ``argument``, ``urdf`` or
            ``default``, and for the inertia also ``scaled`` (a mass given without inertia: the
            URDF's or default body, same shape and size, at the given mass), e.g.
            ``{"mass": "argument", "inertia": "scaled", "com": "urdf"}``.
        scaled_from: with ``source["inertia"] == "scaled"``, the mass [kg] the inertia was
            scaled from and where that body came from (``urdf`` or ``default``); else ``None``.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    source: dict[str, str] = field(default_factory=dict)
    scaled_from: tuple[float, str] | None = None

    def as_pinocchio(self) -> pin.Inertia:
        """The satellite as a Pinocchio spatial inertia in the base_link frame."""
        return pin.Inertia(self.mass, np.asarray(self.com, float), np.asarray(self.inertia, float))

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: ``mass_kg``, ``com_m`` (base_link frame), ``inertia_kg_m2`` (3x3 about the CoM), ``source``."""
        return {
            "mass_kg": self.mass,
            "com_m": np.asarray(self.com, float).tolist(),
            "inertia_kg_m2": np.asarray(self.inertia, float).tolist(),
            "source": dict(self.source),
            **(
                {}
                if self.scaled_from is None
                else {"inertia_scaled_from": {"mass_kg": self.scaled_from[0], "source": self.scaled_from[1]}}
            ),
        }

    def describe(self) -> str:
        """One line: each parameter and where it came from (:func:`describe_satellite`)."""
        return describe_satellite(self.to_dict())


def describe_satellite(satellite: dict) -> str:
    """One line of a satellite's parameters and where each came from (given, the URDF's, default, scaled).

    Args:
        satellite: :meth:`SatelliteParams.to_dict`'s form (as in the commands' JSON summaries).
    """
    names = {"argument": "given", "urdf": "the URDF's", "default": "default"}
    source = satellite.get("source", {})
    tensor = np.asarray(satellite["inertia_kg_m2"], float)
    diagonal = bool(np.allclose(tensor, np.diag(np.diag(tensor)), rtol=0.0, atol=0.0))
    moments = np.diag(tensor) if diagonal else np.linalg.eigvalsh(tensor)
    scaled = satellite.get("inertia_scaled_from")
    if scaled is not None:
        body = "the URDF's" if scaled["source"] == "urdf" else "the default"
        where = f"{body} {scaled['mass_kg']:g} kg body's, scaled to {satellite['mass_kg']:g} kg: same shape and size"
    else:
        where = names.get(source.get("inertia", "default"), "?")
    return (
        f"satellite: mass {satellite['mass_kg']:g} kg ({names.get(source.get('mass', 'default'), '?')}), inertia "
        f"{'diagonal' if diagonal else 'principal moments'} {', '.join(f'{x:.6g}' for x in moments)} kg m^2 "
        f"({where}), CoM {', '.join(f'{x:g}' for x in satellite['com_m'])} m in base_link "
        f"({names.get(source.get('com', 'default'), '?')})"
    )


@dataclass(frozen=True)
class ArmLayout:
    """Where the arm joints sit in Pinocchio's vectors (precomputed index arrays).

    Attributes:
        plain_q: ``q_full`` indices of the one-coordinate joints (revolute, prismatic).
        plain_v: their ``v_full`` indices.
        cont_q: ``q_full`` index of the cos coordinate of each continuous joint (sin follows).
        cont_v: their ``v_full`` indices.
        plain_slices: ``((q_start, q_stop), (v_start, v_stop))`` when the plain joints occupy
            contiguous ranges (every robot without continuous joints), else ``None``.
    """

    plain_q: np.ndarray
    plain_v: np.ndarray
    cont_q: np.ndarray
    cont_v: np.ndarray
    plain_slices: tuple[tuple[int, int], tuple[int, int]] | None

    @classmethod
    def of(cls, model: pin.Model) -> ArmLayout:
        """The layout of a free-flyer model's arm joints (joints 2 onwards)."""
        joints = list(model.joints)[2:]
        plain = [(j.idx_q, j.idx_v) for j in joints if j.nq == 1]
        cont = [(j.idx_q, j.idx_v) for j in joints if j.nq == 2]
        p_q, p_v = (np.array([x[k] for x in plain], dtype=int) for k in (0, 1))
        c_q, c_v = (np.array([x[k] for x in cont], dtype=int) for k in (0, 1))
        contiguous = len(p_q) > 0 and all(np.all(np.diff(a) == 1) for a in (p_q, p_v))
        slices = ((int(p_q[0]), int(p_q[-1]) + 1), (int(p_v[0]), int(p_v[-1]) + 1)) if contiguous else None
        return cls(p_q, p_v, c_q, c_v, slices)


@dataclass
class FloatingRobot:
    """A URDF on a free-floating satellite, loaded into Pinocchio (zero gravity).

    Attributes:
        path: the URDF file.
        model: Pinocchio model; joint 1 is the free-flyer ``root_joint`` carrying the root link
            (the satellite, with the links fixed to it), nq = 7 + nq_arm, nv = 6 + n.
        data: a data object for ``model``.
        satellite: the satellite's own inertial parameters as used in ``model``.
        root_link: name of the root link (the satellite).
        tool_frame: name of the default frame of :func:`generalized_jacobian`: ``tool`` when
            the model has it, else the model's last frame.
        visual_model: visual geometry, or ``None`` when loaded without it.
        layout: index arrays of the arm joints in Pinocchio's vectors.
    """

    path: Path
    model: pin.Model
    data: pin.Data = field(repr=False)
    satellite: SatelliteParams
    root_link: str
    tool_frame: str
    visual_model: pin.GeometryModel | None = field(default=None, repr=False)
    layout: ArmLayout = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.layout = ArmLayout.of(self.model)

    @property
    def n(self) -> int:
        """Number of arm degrees of freedom (nv - 6)."""
        return self.model.nv - BASE_NV

    @property
    def joint_names(self) -> list[str]:
        """Names of the arm joints, in Pinocchio's order (root joint excluded)."""
        return list(self.model.names)[2:]

    def joint_ranges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The arm joints' ranges and where their positions sit in ``q_full``.

        Returns:
            ``lower`` and ``upper`` [rad or m], shape (n,) (``-inf``/``inf`` for continuous
            joints), and each joint's ``q_full`` index, shape (n,) (``-1`` for a continuous
            joint, whose angle is a (cos, sin) pair).
        """
        model = self.model
        lower, upper, index = np.full(self.n, -np.inf), np.full(self.n, np.inf), np.full(self.n, -1)
        for joint in list(model.joints)[2:]:
            if joint.nq == 1:
                k = joint.idx_v - BASE_NV
                lower[k], upper[k] = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
                index[k] = joint.idx_q
        return lower, upper, index

    def frame_id(self, frame: str | None = None) -> int:
        """Index of a frame (default :attr:`tool_frame`) in ``model.frames``.

        Raises:
            SpacearmError: no frame of that name; the message lists a few that exist.
        """
        name = self.tool_frame if frame is None else frame
        if not self.model.existFrame(name):
            names = [f.name for f in self.model.frames]
            raise SpacearmError(f"no frame {name!r} in the model; frames: {', '.join(names[-8:])} ...")
        return int(self.model.getFrameId(name))


def _vector(name: str, value: object, size: int, expected: str, positive: bool, bound: float) -> np.ndarray:
    """The parameter as a vector: finite entries within ``bound`` (if positive, above ``bound * SATELLITE_RANGE``)."""
    try:
        arr = np.asarray(value, dtype=float).reshape(size)
    except (TypeError, ValueError):
        raise SatelliteParamsError(name, value, expected) from None
    low = bound * SATELLITE_RANGE * (1.0 - 1e-12) if positive else -bound  # the bound the message names is accepted
    if not np.all(np.isfinite(arr)) or not np.all((arr >= low) & (arr <= bound)) or (positive and np.any(arr <= 0)):
        raise SatelliteParamsError(name, value, expected)
    return arr


def _root_inertial(path: Path, root: str) -> pin.Inertia | None:
    """The root link's own ``<inertial>`` as written in the URDF, in the link frame."""
    for link in ET.parse(path).getroot().findall("link"):
        if link.get("name") != root:
            continue
        inertial = link.find("inertial")
        mass = inertial.find("mass") if inertial is not None else None
        if inertial is None or mass is None:
            return None
        origin = inertial.find("origin")
        xyz = [float(x) for x in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(x) for x in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        tensor = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (float(tensor.get(k, 0.0)) if tensor is not None else 0.0 for k in keys)
        rot = pin.rpy.rpyToMatrix(*rpy)
        local = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        return pin.Inertia(float(mass.get("value", "0")), np.array(xyz), rot @ local @ rot.T)
    return None


def resolve_satellite(
    own: pin.Inertia | None,
    base_mass: float | None,
    base_inertia: Sequence[float] | np.ndarray | None,
    base_com: Sequence[float] | np.ndarray | None,
) -> SatelliteParams:
    """Satellite parameters, each from the first source that gives it.

    Each comes from its argument, else the URDF root link's own ``<inertial>`` (when its mass
    is positive), else the ``DEFAULT_SATELLITE_*`` constants. A mass given without an inertia
    scales that body's inertia with the mass (the same shape and size, another density: for the
    default 2 m cube ``I = m s^2 / 6``), and ``source["inertia"]`` says ``scaled``.

    Args:
        own: the root link's own inertia read from the URDF, or ``None``.
        base_mass: mass [kg] > 0.
        base_inertia: principal moments IXX, IYY, IZZ [kg m^2] > 0 about the CoM, base_link
            axes, shape (3,).
        base_com: CoM [m] in the base_link frame, shape (3,).

    Raises:
        SatelliteParamsError: a non-finite or non-positive mass or moment, a wrong length.
    """
    urdf = own if own is not None and own.mass > 0.0 else None
    fallback = "urdf" if urdf is not None else "default"
    scaled = base_mass is not None and base_inertia is None
    source = {
        "mass": "argument" if base_mass is not None else fallback,
        "com": "argument" if base_com is not None else fallback,
        "inertia": "argument" if base_inertia is not None else "scaled" if scaled else fallback,
    }
    body_mass = urdf.mass if urdf is not None else DEFAULT_SATELLITE_MASS  # the body whose inertia is kept or scaled
    if base_mass is None:
        base_mass = urdf.mass if urdf is not None else DEFAULT_SATELLITE_MASS
    if base_com is None:
        base_com = np.array(urdf.lever) if urdf is not None else DEFAULT_SATELLITE_COM
    mass = _vector(
        "base_mass", base_mass, 1, f"a mass from {MAX_SATELLITE_MASS * SATELLITE_RANGE:g} to {MAX_SATELLITE_MASS:g} kg",
        positive=True, bound=MAX_SATELLITE_MASS,
    )[0]  # fmt: skip
    com = _vector(
        "base_com", base_com, 3, f"3 numbers X,Y,Z [m] within +-{MAX_SATELLITE_COM:g} m of base_link's origin",
        positive=False, bound=MAX_SATELLITE_COM,
    )  # fmt: skip
    if base_inertia is not None:
        smallest = MAX_SATELLITE_MOMENT * SATELLITE_RANGE
        expected = f"3 moments IXX,IYY,IZZ [kg m^2] from {smallest:g} to {MAX_SATELLITE_MOMENT:g}"
        moments = _vector("base_inertia", base_inertia, 3, expected, True, MAX_SATELLITE_MOMENT)
        inertia = np.diag(moments)
    else:
        inertia = np.array(urdf.inertia) if urdf is not None else np.diag(DEFAULT_SATELLITE_INERTIA)
        if scaled:
            inertia = inertia * (float(mass) / body_mass)
    eig = np.sort(np.linalg.eigvalsh(inertia))
    if eig[0] + eig[1] < eig[2] * (1.0 - 1e-12):
        warnings.warn(
            InertiaWarning(
                "satellite",
                f"principal moments {eig.round(6).tolist()} kg m^2 break the triangle inequality (a rigid body's "
                "largest moment is at most the sum of the other two): not a physical satellite",
            ),
            stacklevel=3,
        )
    scaled_from = (float(body_mass), fallback) if scaled else None
    return SatelliteParams(mass=float(mass), com=com, inertia=inertia, source=source, scaled_from=scaled_from)


def load_floating_robot(
    urdf: str | Path | None = None,
    *,
    base_mass: float | None = None,
    base_inertia: Sequence[float] | np.ndarray | None = None,
    base_com: Sequence[float] | np.ndarray | None = None,
    with_visuals: bool = True,
) -> FloatingRobot:
    """Load a URDF on a free-floating satellite: free-flyer root joint, zero gravity.

    The root link's own ``<inertial>`` is replaced by the satellite's; the inertia of the links
    fixed to the root (which Pinocchio merges into the root body) is kept.

    Args:
        urdf: path of the URDF; ``None`` means the paper's arm.
        base_mass: satellite mass [kg]; see :func:`resolve_satellite` for the defaults.
        base_inertia: principal moments IXX, IYY, IZZ [kg m^2] about the satellite's CoM, in
            base_link axes, shape (3,).
        base_com: satellite CoM [m] in the base_link frame, shape (3,).
        with_visuals: also build the visual geometry model.

    Returns:
        The :class:`FloatingRobot`.

    Raises:
        UrdfError: the file is unusable, or an arm joint has more than one degree of freedom.
        SatelliteParamsError: a bad satellite parameter.
    """
    path = check_urdf_file(urdf)
    try:
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        visual_model = (
            pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL, package_dirs=package_dirs_for(path))
            if with_visuals
            else None
        )
    except (ValueError, RuntimeError) as exc:
        raise UrdfError(str(path), f"Pinocchio cannot load it: {exc}") from None
    for joint in model.joints[2:]:
        if joint.nv != 1:
            raise UrdfError(str(path), f"joint {model.names[joint.id]} has {joint.nv} DOF, expected 1 per arm joint")
    root = next(f.name for f in model.frames if f.parentJoint == 1 and f.type == pin.FrameType.BODY)
    own = _root_inertial(path, root)
    satellite = resolve_satellite(own, base_mass, base_inertia, base_com)
    params = model.inertias[1].toDynamicParameters() + satellite.as_pinocchio().toDynamicParameters()
    if own is not None:
        params -= own.toDynamicParameters()
    model.inertias[1] = pin.Inertia.FromDynamicParameters(params)
    model.gravity = pin.Motion.Zero()
    tool = "tool" if model.existFrame("tool") else model.frames[len(model.frames) - 1].name
    return FloatingRobot(path, model, model.createData(), satellite, root, tool, visual_model)
