"""spacearm_pin: a Pinocchio-based rigid-body verification toolkit.

Starting point: the 3-DOF space manipulator of Wang Yiquan et al. (2019). The arm's URDF is
``urdf/spacearm.urdf``; any other URDF works too.

Names are imported lazily (PEP 562) so that ``spacearm`` subcommands only pay for what they use.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "EARTH_GRAVITY": "model",
    "Robot": "model",
    "load_robot": "model",
    "CrosscheckReport": "crosscheck",
    "crosscheck_parsers": "crosscheck",
    "InertiaWarning": "exceptions",
    "ParserMismatchError": "exceptions",
    "RobotNotFoundError": "exceptions",
    "SpacearmError": "exceptions",
    "UrdfError": "exceptions",
    "InertiaIssue": "inertia",
    "check_inertias": "inertia",
    "check_link_inertia": "inertia",
    "find_robot_urdf": "robots",
    "load_example_robot": "robots",
    "robot_names": "robots",
    "default_urdf_path": "urdf_file",
    "JointParams": "urdf_params",
    "LinkParams": "urdf_params",
    "UrdfParams": "urdf_params",
    "read_urdf_params": "urdf_params",
    "assert_dynamics_match": "testing",
    "verify_dynamics": "verify.harness",
    "DynamicsModel": "verify.models",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])
