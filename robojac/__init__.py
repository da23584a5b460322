"""robojac: Jacobians, singularities, inverse kinematics and kinematic regression tests for
URDF robots, with Pinocchio's Jacobians audited against the textbook's joint screws.

The public API is flat::

    import robojac
    robot = robojac.load("puma560")
    J = robojac.jacobian(robot, [0, 0.3, 0, 0, 0.5, 0])

Core analyses are imported eagerly: several share their module's name (``robojac.jacobian`` is
a module and a function), and an eager ``from ... import`` binds the function for good, where a
lazy attribute would be replaced by the module as soon as anyone imports the submodule. The
viewer (meshcat) and the report (matplotlib) load on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from robojac.audit import AuditResult, audit
from robojac.exceptions import (
    AssemblyError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    JointNotFound,
    RobojacError,
    RobotNotFound,
    SnapshotError,
    URDFError,
)
from robojac.jacobian import jacobian, jacobian_time_variation, numerical_jacobian
from robojac.loops import ClosedConfiguration, LoopClosure, Loops, assemble
from robojac.model import Joint, Mimic, Robot, available_robots, load
from robojac.parallel import ClosedIKResult, inverse_jacobian, solve_closed_ik
from robojac.planar import Plane, detect_plane
from robojac.preflight import CheckResult, Problem, check_urdf
from robojac.propagation import ErrorReport, propagate_errors
from robojac.regress import diff_robots, regress, snapshot
from robojac.screws import angular_jacobian, joint_screws, planar_jacobian, screw_jacobian
from robojac.singularity import SingularityReport, singularity
from robojac.sweep import SweepResult, sweep

__version__ = "0.1.0"

_LAZY = {
    "solve_ik": "robojac.ik",
    "solve_ik_batch": "robojac.ik",
    "IKResult": "robojac.ik",
    "write_report": "robojac.report",
    "Viewer": "robojac.viewer",
    "reachable": "robojac.reach",
    "reachability_map": "robojac.reach",
    "Reachability": "robojac.reach",
    "ReachabilityMap": "robojac.reach",
}

__all__ = [
    "AssemblyError",
    "AuditResult",
    "CheckResult",
    "ClosedConfiguration",
    "ClosedIKResult",
    "ErrorReport",
    "FrameNotFound",
    "IKResult",
    "InvalidArgument",
    "InvalidConfiguration",
    "Joint",
    "JointNotFound",
    "LoopClosure",
    "Loops",
    "Mimic",
    "Plane",
    "Problem",
    "Reachability",
    "ReachabilityMap",
    "RobojacError",
    "Robot",
    "RobotNotFound",
    "SingularityReport",
    "SnapshotError",
    "SweepResult",
    "URDFError",
    "Viewer",
    "__version__",
    "angular_jacobian",
    "assemble",
    "audit",
    "available_robots",
    "check_urdf",
    "detect_plane",
    "diff_robots",
    "inverse_jacobian",
    "jacobian",
    "jacobian_time_variation",
    "joint_screws",
    "load",
    "numerical_jacobian",
    "planar_jacobian",
    "propagate_errors",
    "reachability_map",
    "reachable",
    "regress",
    "screw_jacobian",
    "singularity",
    "snapshot",
    "solve_closed_ik",
    "solve_ik",
    "solve_ik_batch",
    "sweep",
    "write_report",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'robojac' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
