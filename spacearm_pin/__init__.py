"""spacearm_pin: a Pinocchio-based rigid-body verification toolkit.

Starting point: the 3-DOF space manipulator of Wang Yiquan et al. (2019). The arm's URDF is
``urdf/spacearm.urdf``; any other URDF works too.
"""

from .crosscheck import CrosscheckReport, crosscheck_parsers
from .exceptions import (
    InertiaWarning,
    ParserMismatchError,
    RobotNotFoundError,
    SpacearmError,
    UrdfError,
)
from .inertia import InertiaIssue, check_inertias, check_link_inertia
from .model import EARTH_GRAVITY, Robot, load_robot
from .robots import find_robot_urdf, load_example_robot, robot_names
from .urdf_file import default_urdf_path
from .urdf_params import JointParams, LinkParams, UrdfParams, read_urdf_params

__version__ = "0.1.0"

__all__ = [
    "EARTH_GRAVITY",
    "CrosscheckReport",
    "InertiaIssue",
    "InertiaWarning",
    "JointParams",
    "LinkParams",
    "ParserMismatchError",
    "Robot",
    "RobotNotFoundError",
    "SpacearmError",
    "UrdfError",
    "UrdfParams",
    "check_inertias",
    "check_link_inertia",
    "crosscheck_parsers",
    "default_urdf_path",
    "find_robot_urdf",
    "load_example_robot",
    "load_robot",
    "read_urdf_params",
    "robot_names",
]
