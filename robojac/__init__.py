"""robojac: Jacobians, singularities, inverse kinematics and kinematic regression tests for
URDF robots, with Pinocchio's Jacobians audited against the textbook's joint screws.

The public API is flat and imported lazily, so ``import robojac`` stays fast::

    import robojac
    robot = robojac.load("puma560")
    J = robojac.jacobian(robot, [0, 0.3, 0, 0, 0.5, 0])
"""

from __future__ import annotations

import importlib
from typing import Any

from robojac.exceptions import (
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    JointNotFound,
    RobojacError,
    RobotNotFound,
    SnapshotError,
    URDFError,
)

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS = {
    "load": "robojac.model",
    "Robot": "robojac.model",
    "Joint": "robojac.model",
    "Mimic": "robojac.model",
    "available_robots": "robojac.model",
    "check_urdf": "robojac.preflight",
    "CheckResult": "robojac.preflight",
    "Problem": "robojac.preflight",
    "jacobian": "robojac.jacobian",
    "numerical_jacobian": "robojac.jacobian",
    "jacobian_time_variation": "robojac.jacobian",
    "screw_jacobian": "robojac.screws",
    "planar_jacobian": "robojac.screws",
    "angular_jacobian": "robojac.screws",
    "joint_screws": "robojac.screws",
    "audit": "robojac.audit",
    "AuditResult": "robojac.audit",
    "solve_ik": "robojac.ik",
    "solve_ik_batch": "robojac.ik",
    "IKResult": "robojac.ik",
    "singularity": "robojac.singularity",
    "SingularityReport": "robojac.singularity",
    "propagate_errors": "robojac.propagation",
    "ErrorReport": "robojac.propagation",
    "sweep": "robojac.sweep",
    "SweepResult": "robojac.sweep",
    "write_report": "robojac.report",
    "Viewer": "robojac.viewer",
    "snapshot": "robojac.regress",
    "regress": "robojac.regress",
    "diff_robots": "robojac.regress",
}

__all__ = [
    "FrameNotFound",
    "InvalidArgument",
    "InvalidConfiguration",
    "JointNotFound",
    "RobojacError",
    "RobotNotFound",
    "SnapshotError",
    "URDFError",
    "__version__",
    *_EXPORTS,
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'robojac' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)

