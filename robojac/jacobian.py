"""Frame Jacobians from Pinocchio in every reference, finite differences on the manifold, and
the Jacobian's time derivative.

References (``reference=``):

* ``"world"`` — Pinocchio ``WORLD``: rows ``(v; omega)``, the spatial twist: ``v`` is the
  velocity of the (imaginary) body point at the world origin, in world axes.
* ``"local"`` — Pinocchio ``LOCAL``: rows ``(v; omega)``, the body twist in the frame's axes.
* ``"local_world_aligned"`` — Pinocchio ``LOCAL_WORLD_ALIGNED``: rows ``(v; omega)``, ``v`` the
  velocity of the frame's origin and ``omega`` the angular velocity, both in world axes.
* ``"screw"`` — the chapter's spatial Jacobian (section 6.6): rows ``(omega; s)``, where
  ``s`` is the WORLD linear part. Columns are the joint screws ``(v_i; u_i x v_i + p_i/2pi v_i)``.

Columns follow the user joint order (``robot.dof_names``); with mimic joints, a leader's column
includes its followers' motion (``J_pin @ robot.velocity_map``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument
from robojac.model import JointPositions, Robot

Reference = Literal["world", "local", "local_world_aligned", "screw"]
REFERENCES: tuple[str, ...] = ("world", "local", "local_world_aligned", "screw")

_PIN_REFERENCE = {
    "world": pin.ReferenceFrame.WORLD,
    "local": pin.ReferenceFrame.LOCAL,
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
}

ROW_LABELS = {
    "world": ("vx", "vy", "vz", "wx", "wy", "wz"),
    "local": ("vx", "vy", "vz", "wx", "wy", "wz"),
    "local_world_aligned": ("vx", "vy", "vz", "wx", "wy", "wz"),
    "screw": ("wx", "wy", "wz", "sx", "sy", "sz"),
}


def check_reference(reference: str) -> str:
    """Validate a ``reference=`` value (case-insensitive) and return it in canonical form."""
    ref = str(reference).lower().replace("-", "_")
    if ref not in REFERENCES:
        raise InvalidArgument(
            f"unknown reference {reference!r}; use one of: {', '.join(REFERENCES)}"
        )
    return ref


def twist_to_screw(J_vw: np.ndarray) -> np.ndarray:
    """Reorder Pinocchio's ``(v; omega)`` rows into the book's ``(omega; s)`` rows.

    The one place the two orderings meet. Works on (6, n) or (N, 6, n) arrays; it is its own
    inverse (the same permutation turns ``(omega; s)`` back into ``(v; omega)``).
    """
    return np.concatenate([J_vw[..., 3:6, :], J_vw[..., 0:3, :]], axis=-2)


def _frame_jacobian(model: pin.Model, data: pin.Data, fid: int, ref) -> np.ndarray:
    # (6, nv) always: Pinocchio returns a (6,) vector when nv == 1
    return pin.getFrameJacobian(model, data, fid, ref).reshape(6, model.nv)


def jacobian(
    robot: Robot,
    q: JointPositions,
    frame: str | None = None,
    reference: Reference = "local_world_aligned",
) -> np.ndarray:
    """Frame Jacobian of ``frame`` (default: the tool) at user joint positions ``q``.

    Args:
        robot: the robot.
        q: user joint positions (dof,) or a dict keyed by joint name.
        frame: frame name; default ``robot.tool_frame``.
        reference: ``"world"``, ``"local"``, ``"local_world_aligned"`` or ``"screw"``.

    Returns:
        (6, dof) array; rows ``(v; omega)`` [m/s, rad/s per unit joint rate], or
        ``(omega; s)`` for ``"screw"``. For a closed-chain robot (``robot.loops``), (6, n_a):
        one column per actuated joint, at the assembly of ``q`` (the actuated joints, or every
        joint by name; see :func:`robojac.loops.closed_jacobian`).
    """
    if robot.loops is not None:
        from robojac.loops import closed_jacobian

        return closed_jacobian(robot, q, frame, reference)
    return tree_jacobian(robot, q, frame, reference)


def tree_jacobian(
    robot: Robot,
    q: JointPositions,
    frame: str | None = None,
    reference: Reference = "local_world_aligned",
) -> np.ndarray:
    """The kinematic tree's frame Jacobian (6, dof) at tree joint positions ``q``: for an open
    chain the same as :func:`jacobian`; for a closed chain the loops are ignored (every joint
    moves independently)."""
    ref = check_reference(reference)
    fid = robot.frame_id(frame)
    robot.update(q)
    pin_ref = _PIN_REFERENCE["world" if ref == "screw" else ref]
    J = _frame_jacobian(robot.model, robot.data, fid, pin_ref) @ robot.velocity_map
    return twist_to_screw(J) if ref == "screw" else J


def all_references(robot: Robot, q: JointPositions, frame: str | None = None) -> dict:
    """All four references at once (one kinematics pass): ``{reference: (6, dof)}``. The
    tree's, also for a closed chain (``q`` its tree joint positions)."""
    fid = robot.frame_id(frame)
    robot.update(q)
    M = robot.velocity_map
    out = {
        ref: _frame_jacobian(robot.model, robot.data, fid, pref) @ M
        for ref, pref in _PIN_REFERENCE.items()
    }
    out["screw"] = twist_to_screw(out["world"])
    return out


def _fd_poses(
    robot: Robot, q: JointPositions, frame: str | None, eps: float
) -> tuple[pin.SE3, list[pin.SE3], list[pin.SE3]]:
    """The frame pose at ``q`` and at ``q`` moved by ``+eps`` / ``-eps`` along each user DoF's
    tangent direction ``M[:, k]`` (``pin.integrate``), in a private ``pin.Data``."""
    fid = robot.frame_id(frame)
    model = robot.model
    data = model.createData()  # never disturb the robot's cached kinematics
    q0 = robot.to_pinocchio(q)
    M = robot.velocity_map

    def pose(qp: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(model, data, qp)
        return pin.SE3(data.oMf[fid])

    T0 = pose(q0)
    plus = [pose(pin.integrate(model, q0, eps * M[:, k])) for k in range(robot.dof)]
    minus = [pose(pin.integrate(model, q0, -eps * M[:, k])) for k in range(robot.dof)]
    return T0, plus, minus


def _fd_columns(
    T0: pin.SE3, plus: list[pin.SE3], minus: list[pin.SE3], ref: str, eps: float
) -> np.ndarray:
    """(6, dof) rows ``(v; omega)`` in ``ref`` (``world``, ``local`` or
    ``local_world_aligned``) from the poses of :func:`_fd_poses`."""
    J = np.zeros((6, len(plus)))
    if ref == "local":
        for k, (Tp, Tm) in enumerate(zip(plus, minus)):
            d = pin.log6(T0.actInv(Tp)).vector - pin.log6(T0.actInv(Tm)).vector
            J[:, k] = d / (2 * eps)
    elif ref == "world":
        T0_inv = T0.inverse()
        for k, (Tp, Tm) in enumerate(zip(plus, minus)):
            d = pin.log6(Tp * T0_inv).vector - pin.log6(Tm * T0_inv).vector
            J[:, k] = d / (2 * eps)
    else:
        R0_T = T0.rotation.T
        for k, (Tp, Tm) in enumerate(zip(plus, minus)):
            dp = Tp.translation - Tm.translation
            dr = pin.log3(Tp.rotation @ R0_T) - pin.log3(Tm.rotation @ R0_T)
            J[:, k] = np.concatenate([dp, dr]) / (2 * eps)
    return J


def numerical_jacobian(
    robot: Robot,
    q: JointPositions,
    frame: str | None = None,
    reference: Reference = "local_world_aligned",
    *,
    eps: float = 1e-6,
) -> np.ndarray:
    """Central finite differences of the frame pose on the manifold.

    Each user degree of freedom ``k`` moves Pinocchio's ``q`` along the tangent direction
    ``M[:, k]`` with ``pin.integrate`` (so continuous joints, free-flyers and mimic followers
    move correctly). The pose change is measured with ``log6`` in the frame (``local``) or in
    the world (``world``, ``screw``); for ``local_world_aligned`` the frame origin's
    displacement and ``log3`` of the world rotation change are taken separately.

    Returns:
        (6, dof) array in the same layout as :func:`jacobian`; for a closed-chain robot
        (6, n_a), differences on the constraint manifold
        (:func:`robojac.loops.numerical_closed_jacobian`).
    """
    if robot.loops is not None:
        from robojac.loops import numerical_closed_jacobian

        return numerical_closed_jacobian(robot, q, frame, reference, eps=eps)
    ref = check_reference(reference)
    T0, plus, minus = _fd_poses(robot, q, frame, eps)
    if ref == "screw":
        return twist_to_screw(_fd_columns(T0, plus, minus, "world", eps))
    return _fd_columns(T0, plus, minus, ref, eps)


def numerical_all_references(
    robot: Robot, q: JointPositions, frame: str | None = None, eps: float = 1e-6
) -> dict:
    """All four references of :func:`numerical_jacobian` from one set of perturbed poses
    (the finite-difference counterpart of :func:`all_references`): ``{reference: (6, dof)}``,
    each equal to ``numerical_jacobian(robot, q, frame, reference, eps=eps)``."""
    T0, plus, minus = _fd_poses(robot, q, frame, eps)
    out = {ref: _fd_columns(T0, plus, minus, ref, eps) for ref in _PIN_REFERENCE}
    out["screw"] = twist_to_screw(out["world"])
    return out


def jacobian_time_variation(
    robot: Robot,
    q: JointPositions,
    dq: np.ndarray,
    frame: str | None = None,
    reference: Reference = "local_world_aligned",
) -> np.ndarray:
    """Time derivative dJ/dt of the frame Jacobian along user joint velocities ``dq`` (dof,).

    Uses ``pin.computeJointJacobiansTimeVariation`` + ``getFrameJacobianTimeVariation``
    (computed in a private ``pin.Data``, so the robot's cached kinematics stay valid).

    Returns:
        (6, dof) array in the same layout as :func:`jacobian` [per second].
    """
    ref = check_reference(reference)
    fid = robot.frame_id(frame)
    try:
        dq = np.asarray(dq, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidArgument(f"joint velocities must be numbers, got {dq!r}") from None
    if dq.size != robot.dof:
        raise InvalidArgument(f"joint velocities: expected {robot.dof} numbers, got {dq.size}")
    robot.require_motion()
    model = robot.model
    data = model.createData()
    qp = robot.to_pinocchio(q)
    M = robot.velocity_map
    pin.computeJointJacobiansTimeVariation(model, data, qp, M @ dq)
    pin.updateFramePlacements(model, data)
    pin_ref = _PIN_REFERENCE["world" if ref == "screw" else ref]
    dJ = pin.getFrameJacobianTimeVariation(model, data, fid, pin_ref).reshape(6, model.nv) @ M
    return twist_to_screw(dJ) if ref == "screw" else dJ
