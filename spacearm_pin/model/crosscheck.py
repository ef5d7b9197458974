"""Cross-check of the two URDF parsers: Pinocchio against yourdfpy, number by number.

Pinocchio merges links joined by ``fixed`` joints into one rigid body per moving joint, so
masses and inertias are compared per body: the yourdfpy links of that body are combined
here (parallel-axis theorem, in plain numpy) and compared with ``model.inertias``.
Joints are compared by type, placement in the parent body frame, axis and limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import ParserMismatchError
from .bodies import ROOT_BODY, body_inertias, body_placements
from .params import UrdfParams, read_urdf_params
from .robot import joint_axis_in_joint_frame, load_robot

#: Relative tolerance for numbers both parsers read from the same text.
PARSER_RTOL = 1e-9
#: Absolute tolerance [SI] below which a difference is round-off.
PARSER_ATOL = 1e-12
#: Below this mass [kg] Pinocchio's sum of inertias divides the first moment by this, not by the
#: mass (``1 / max(m, eps)``): its CoM of the body is then m / eps times the URDF's, and immaterial.
PINOCCHIO_MASS_EPS = float(np.finfo(float).eps)

_PINOCCHIO_TYPES = {
    "revolute": ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"),
    "continuous": (
        "JointModelRUBX",
        "JointModelRUBY",
        "JointModelRUBZ",
        "JointModelRevoluteUnboundedUnaligned",
    ),
    "prismatic": ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"),
    "floating": ("JointModelFreeFlyer",),
    "planar": ("JointModelPlanar",),
}


@dataclass
class CrosscheckReport:
    """Result of :func:`crosscheck_parsers`.

    Attributes:
        path: the URDF compared.
        compared: how many numbers were compared.
        mismatches: every disagreement found, each naming its link or joint and both values.
    """

    path: Path
    compared: int = 0
    mismatches: list[ParserMismatchError] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True when the parsers agree on every number."""
        return not self.mismatches

    def raise_if_failed(self) -> None:
        """Raise the first mismatch, if any."""
        if self.mismatches:
            raise self.mismatches[0]


def _close(a: object, b: object) -> bool:
    a_arr, b_arr = np.asarray(a, float), np.asarray(b, float)
    same_inf = np.isinf(a_arr) & np.isinf(b_arr) & (np.sign(a_arr) == np.sign(b_arr))
    finite_ok = np.isclose(a_arr, b_arr, rtol=PARSER_RTOL, atol=PARSER_ATOL)
    return bool(np.all(same_inf | finite_ok))


def crosscheck_parsers(urdf: str | Path | UrdfParams | None = None) -> CrosscheckReport:
    """Compare every number Pinocchio and yourdfpy read from one URDF.

    Args:
        urdf: path of the URDF (``None`` means the paper's arm), or what yourdfpy already read.

    Returns:
        A report; ``report.passed`` is True when every mass, CoM, inertia, joint type,
        placement, axis and limit agrees within :data:`PARSER_RTOL` / :data:`PARSER_ATOL`.
    """
    params = urdf if isinstance(urdf, UrdfParams) else read_urdf_params(urdf)
    return compare_parsed(params, load_robot(params.path, with_visuals=False).model)


def compare_parsed(params: UrdfParams, model: pin.Model) -> CrosscheckReport:
    """Compare yourdfpy's parameters of a URDF with a Pinocchio model of it.

    Args:
        params: what yourdfpy read (:func:`~spacearm_pin.model.params.read_urdf_params`).
        model: what Pinocchio built from the same file.

    Returns:
        The report (see :func:`crosscheck_parsers`).
    """
    report = CrosscheckReport(path=params.path)

    def compare(item: str, what: str, pin_value: Any, urdf_value: Any) -> None:
        report.compared += int(np.size(urdf_value))
        if not _close(pin_value, urdf_value):
            report.mismatches.append(ParserMismatchError(item, what, pin_value, urdf_value))

    placements = body_placements(params)
    for body, (links, mass, com, inertia) in body_inertias(params, placements).items():
        joint_id = 0 if body == ROOT_BODY else model.getJointId(body)
        if joint_id >= model.njoints:
            report.mismatches.append(ParserMismatchError(f"joint {body}", "presence", "absent", "present"))
            continue
        item = f"link {'+'.join(links)}" + (f" (body of joint {body})" if body != ROOT_BODY else "")
        pin_inertia = model.inertias[joint_id]
        compare(item, "mass [kg]", pin_inertia.mass, mass)
        if mass > PINOCCHIO_MASS_EPS:
            compare(item, "CoM [m]", pin_inertia.lever, com)
        compare(item, "inertia [kg m^2]", pin_inertia.inertia, inertia)

    for joint in params.joints.values():
        if joint.type == "fixed":
            continue
        item = f"joint {joint.name}"
        joint_id = model.getJointId(joint.name)
        if joint_id >= model.njoints:
            report.mismatches.append(ParserMismatchError(item, "presence", "absent", "present"))
            continue
        pin_joint = model.joints[joint_id]
        shortname = pin_joint.shortname()
        report.compared += 1
        if shortname not in _PINOCCHIO_TYPES.get(joint.type, ()):
            report.mismatches.append(ParserMismatchError(item, "type", shortname, joint.type))
            continue
        parent_in_body = placements[joint.parent][1]
        expected = parent_in_body @ joint.origin
        compare(item, "origin [m]", model.jointPlacements[joint_id].homogeneous, expected)
        if joint.type not in ("revolute", "continuous", "prismatic"):
            continue
        compare(item, "axis", joint_axis_in_joint_frame(model, joint_id), joint.axis)
        iq, iv = pin_joint.idx_q, pin_joint.idx_v
        if joint.lower is not None:
            compare(item, "lower limit", model.lowerPositionLimit[iq], joint.lower)
        if joint.upper is not None:
            compare(item, "upper limit", model.upperPositionLimit[iq], joint.upper)
        if joint.effort is not None:
            compare(item, "effort limit", model.effortLimit[iv], joint.effort)
        if joint.velocity is not None:
            compare(item, "velocity limit", model.velocityLimit[iv], joint.velocity)
    return report
