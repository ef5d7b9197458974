"""Loading a URDF into Pinocchio: model, data and visual geometry.

The paper's arm is in micro-gravity, so every model loaded here has **zero gravity** unless
``gravity=`` asks for it (ground tests).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .exceptions import UrdfError
from .urdf_file import check_urdf_file, package_dirs_for

#: Standard gravity [m/s^2] along -z of the world frame, for ``gravity=EARTH_GRAVITY``.
EARTH_GRAVITY = (0.0, 0.0, -9.80665)


@dataclass
class Robot:
    """A URDF loaded into Pinocchio.

    Attributes:
        path: the URDF file.
        model: Pinocchio model (joint placements in parent-joint frames, SI units).
        data: a data object for ``model``.
        visual_model: visual geometry with ``package://`` meshes resolved; ``None`` when
            loaded without geometry.
    """

    path: Path
    model: pin.Model
    data: pin.Data = field(repr=False)
    visual_model: pin.GeometryModel | None = field(default=None, repr=False)

    @property
    def joint_names(self) -> list[str]:
        """Names of the moving joints, in Pinocchio's order (universe excluded)."""
        return list(self.model.names)[1:]


def load_robot(
    urdf: str | Path | None = None,
    *,
    gravity: Sequence[float] | np.ndarray | None = None,
    with_visuals: bool = True,
) -> Robot:
    """Load a URDF into Pinocchio.

    Args:
        urdf: path of the URDF; ``None`` means the paper's arm (``urdf/spacearm.urdf``).
        gravity: gravity vector [m/s^2] in the world (base) frame, shape (3,). ``None``
            (default) gives zero gravity, the paper's micro-gravity; use
            :data:`EARTH_GRAVITY` for a ground test.
        with_visuals: also build the visual geometry model (meshes resolved from the
            URDF's ancestor folders and ``ROS_PACKAGE_PATH``).

    Returns:
        The loaded :class:`Robot`.

    Raises:
        UrdfError: the file is missing, malformed, has no joint, a negative mass, or a mesh
            that cannot be found.
    """
    path = check_urdf_file(urdf)
    try:
        if with_visuals:
            model, visual_model = pin.buildModelsFromUrdf(
                str(path),
                package_dirs=package_dirs_for(path),
                geometry_types=[pin.GeometryType.VISUAL],
            )
        else:
            model, visual_model = pin.buildModelFromUrdf(str(path)), None
    except (ValueError, RuntimeError) as exc:
        raise UrdfError(str(path), f"Pinocchio cannot load it: {exc}") from None
    g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float).reshape(3)
    model.gravity = pin.Motion(np.concatenate([g, np.zeros(3)]))
    return Robot(path=path, model=model, data=model.createData(), visual_model=visual_model)


def joint_axis_in_joint_frame(model: pin.Model, joint_id: int) -> np.ndarray:
    """Unit axis of a one-DOF joint, in its own joint frame.

    Args:
        model: Pinocchio model.
        joint_id: index of a joint with one velocity (revolute, continuous, prismatic).

    Returns:
        Axis, shape (3,): the angular part of the motion subspace for a revolute joint,
        the linear part for a prismatic one.
    """
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    jac = pin.getJointJacobian(model, data, joint_id, pin.ReferenceFrame.LOCAL)
    column = jac[:, model.joints[joint_id].idx_v]
    linear, angular = column[:3], column[3:]
    return angular if np.linalg.norm(angular) > np.linalg.norm(linear) else linear
