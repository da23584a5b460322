"""Analyses of closed-chain (parallel) mechanisms: Gosselin and Angeles' singularities, the
inverse Jacobian, and the audit on the constraint manifold.

Singularities (Gosselin and Angeles, 1990). With ``C = [C_a | C_p]`` the constraint Jacobian
(:mod:`robojac.loops`) and ``J_t`` the task rows of the tree's frame Jacobian, a motion of the
mechanism satisfies ``C_a da + C_p dp = 0`` and moves the tool by ``x = J_ta da + J_tp dp``:

* ``parallel`` (type II, the direct kinematic Jacobian loses rank): ``C_p`` loses column rank:
  the passive joints, hence the platform, can move with the actuators locked. The lost
  directions are the tool twists ``J_tp v`` of those motions ``v`` (``C_p v = 0``): directions
  in which the locked mechanism no longer holds the tool. Measure: ``sigma_min(C_p) /
  sigma_max(C_p)``.
* ``serial`` (type I, the inverse kinematic Jacobian loses rank): an actuator can move while
  the tool stays still, and the tool cannot move in some direction (the edge of the
  workspace). Away from type II this is the closed-chain Jacobian ``J = J_t S`` losing rank;
  its left singular vectors give the lost task directions and its right ones the actuator
  motions that do not move the tool. Measure: ``sigma_min(J) / sigma_max(J)``.

A kind holds when its measure is below ``geometry_tol``; at a parallel singularity the report's
Jacobian is the minimum-norm ``J_t [I; -C_p^+ C_a]`` (the actuator rates no longer determine the
motion) and the lost directions are the type II ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from robojac.loops import (
    ClosedConfiguration,
    _lstsq,
    configuration,
    constraint_jacobian,
    least_squares_rate_map,
)
from robojac.model import Robot

__all__ = ["ClosedIKResult", "closed_singularity", "inverse_jacobian", "solve_closed_ik"]


def _column_svd(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """-> (n,) singular values padded with zeros to one per column, descending, and the (n, n)
    right singular vectors Vt of the (m, n) matrix ``A``."""
    n = A.shape[1]
    if A.size == 0:
        return np.zeros(n), np.eye(n)
    _, s, Vt = np.linalg.svd(A)
    return np.concatenate([s, np.zeros(max(0, n - s.size))]), Vt


def _dominant(names: Sequence[str], vec: np.ndarray) -> tuple[str, ...]:
    top = float(np.max(np.abs(vec))) if vec.size else 0.0
    return tuple(n for n, v in zip(names, vec) if top > 0 and abs(v) >= 0.1 * top)


def closed_singularity(
    robot: Robot,
    q: Any,
    frame: str | None = None,
    reference: str = "local_world_aligned",
    axes: str | Sequence[str] | None = None,
    *,
    rtol: float = 1e-9,
    geometry_tol: float = 1e-6,
):
    """:func:`robojac.singularity` for a closed-chain robot (see the module docstring). The task
    rows are :func:`robojac.singularity.task_for`'s: ``axes``, else the planar task of a planar
    mechanism (its plane and the mechanism's mobility: ``x, y`` for the five-bar, ``x, y, rz``
    for the 3-RPR; ``report.plane`` says so), else all six.

    Returns:
        A :class:`robojac.singularity.SingularityReport` over the actuated joints (``q`` the
        actuated positions, null motions in actuator rates) whose classification has
        architecture ``"parallel mechanism"``, kinds among ``serial`` / ``parallel``, and both
        measures in ``details``.
    """
    from robojac._ties import canonical_sign
    from robojac.jacobian import tree_jacobian
    from robojac.singularity import (
        Classification,
        LostDirection,
        SingularKind,
        analyse_jacobian,
        check_reference,
        direction_words,
        task_for,
    )

    ref = check_reference(reference)
    loops = robot.loops
    config = configuration(robot, q)
    frame_name = robot.tool_frame if frame is None else frame
    task = task_for(robot, frame_name, ref, axes)  # a planar mechanism's task by default
    labels = task.labels
    p_idx = loops.passive_index
    C = constraint_jacobian(robot, config.joints)
    Cp = C[:, p_idx]
    Jt = task.apply(tree_jacobian(robot, config.joints, frame_name, ref))  # (m, dof)
    J = Jt @ least_squares_rate_map(robot, C)  # (m, n_a)
    report = analyse_jacobian(
        J,
        labels=labels,
        joint_names=loops.actuated,
        rtol=rtol,
        robot=robot.name,
        frame=frame_name,
        reference=ref,
        q=config.actuated,
    )
    names = robot.dof_names
    passive = [names[i] for i in p_idx]

    # type II: passive motions with the actuators locked
    s_cp, Vt = _column_svd(Cp)
    top = float(s_cp[0]) if s_cp.size else 0.0
    parallel_measure = float(s_cp[-1] / top) if top > 0 else (0.0 if s_cp.size else 1.0)
    free = [(Vt[i], float(s_cp[i])) for i in range(s_cp.size) if s_cp[i] <= geometry_tol * top]
    parallel = bool(free)
    parallel_lost: list[LostDirection] = []
    parallel_joints: list[str] = []
    for v, sigma in free:
        twist = Jt[:, p_idx] @ v
        parallel_joints += [n for n in _dominant(passive, v) if n not in parallel_joints]
        norm = float(np.linalg.norm(twist))
        if norm <= 1e-12 * max(1.0, float(np.max(np.abs(Jt)))):
            continue  # a self-motion of the passive joints that does not move the tool
        vec = canonical_sign(twist / norm)
        words = direction_words(vec, labels).replace("no ", "", 1)
        parallel_lost.append(
            LostDirection(vec, labels, sigma, f"uncontrolled {words} (actuators locked)")
        )
    # type I: J loses rank (meaningful away from type II)
    serial_measure = float(report.inverse_condition)
    serial = (not parallel) and serial_measure <= geometry_tol
    serial_joints: tuple[str, ...] = ()
    if serial and report.null_space:
        serial_joints = report.null_space[0].dominant
    details = (
        SingularKind(
            kind="serial",
            measure=serial_measure,
            unit="-",
            normalised=serial_measure,
            singular=serial,
            joints=serial_joints,
            description="serial (type I): an actuator moves while the tool stands still; the "
            "tool cannot move in the lost directions (sigma_min / sigma_max of the "
            "closed-chain Jacobian)",
        ),
        SingularKind(
            kind="parallel",
            measure=parallel_measure,
            unit="-",
            normalised=parallel_measure,
            singular=parallel,
            joints=tuple(parallel_joints),
            description="parallel (type II): the passive joints and the tool move with the "
            "actuators locked (sigma_min / sigma_max of the passive constraint Jacobian)",
        ),
    )
    kinds = tuple(d.kind for d in details if d.singular)
    nearest = min(details, key=lambda d: d.normalised).kind
    classification = Classification(
        architecture="parallel mechanism",
        kinds=kinds,
        nearest=nearest,
        details=details,
        note="Gosselin-Angeles: serial = type I, parallel = type II",
    )
    report = replace(report, classification=classification, plane=task.plane)
    if parallel:  # rank and singular values stay those of the minimum-norm Jacobian
        report = replace(report, singular=True, lost_directions=tuple(parallel_lost))
    return report


def inverse_jacobian(
    robot: Robot,
    q: Any,
    frame: str | None = None,
    reference: str = "local_world_aligned",
    axes: str | Sequence[str] | None = None,
) -> np.ndarray:
    """The inverse Jacobian of a parallel robot (exercise 6.2's route): actuator rates from the
    task twist, ``da = K x``, (n_a, m) over the task rows ``axes`` (default: all six).

    ``K`` solves ``[C; J_t] dtheta = [0; x]`` for every joint's rate and keeps the actuated
    rows (a rank-revealing least-squares solve, so redundant constraint rows and task rows that
    the mechanism cannot move along are harmless). On the task space of the mechanism
    ``K J = I`` (``J`` the closed-chain Jacobian over the same rows); at a serial singularity
    ``K`` stays finite where ``J`` loses rank.
    """
    from robojac.jacobian import tree_jacobian
    from robojac.singularity import check_reference, task_rows

    ref = check_reference(reference)
    rows, _ = task_rows(ref, axes)
    config = q if isinstance(q, ClosedConfiguration) else configuration(robot, q)
    C = constraint_jacobian(robot, config.joints)
    Jt = tree_jacobian(robot, config.joints, frame, ref)[rows]
    D = np.vstack([C, Jt])
    rhs = np.vstack([np.zeros((C.shape[0], len(rows))), np.eye(len(rows))])
    return _lstsq(D, rhs)[robot.loops.actuated_index]


# --------------------------------------------------------------------------------------------
# Inverse kinematics of a parallel robot


@dataclass(frozen=True)
class ClosedIKResult:
    """Inverse kinematics of a closed-chain robot.

    Attributes:
        robot: robot name.
        frame: the solved frame.
        axes: the task axes (``x y z rx ry rz`` subset).
        success: the re-assembled mechanism (the actuators alone, loops closed again from the
            solution) puts the frame within both tolerances of the target, and the actuators
            are within their limits.
        status: ``"converged"``, ``"max_iterations"``, ``"stalled"`` (the error stopped falling:
            out of reach or at a singularity) or ``"outside_limits"``.
        q: (n_a,) actuated joint positions [rad or m], ``loops.actuated`` order.
        joints: ``{joint name: position}`` of every tree joint (accepted back by ``--q``).
        iterations: damped least-squares steps taken.
        position_error: |p - p_target| [m] over the task's linear axes (None if none).
        orientation_error: angle of R R_target^T [rad] if a rotational axis is in the task.
        within_limits: every joint within its limits.
        inverse_jacobian: (n_a, m) actuator rates per task rate at the solution
            (:func:`inverse_jacobian` over ``axes``).
    """

    robot: str
    frame: str
    axes: tuple[str, ...]
    success: bool
    status: str
    q: np.ndarray
    joints: dict[str, float]
    iterations: int
    position_error: float | None
    orientation_error: float | None
    within_limits: bool
    inverse_jacobian: np.ndarray

    def to_dict(self) -> dict:
        return {
            "robot": self.robot,
            "frame": self.frame,
            "axes": list(self.axes),
            "success": self.success,
            "status": self.status,
            "q": self.q.tolist(),
            "joints": dict(self.joints),
            "iterations": self.iterations,
            "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            "within_limits": self.within_limits,
            "inverse_jacobian": self.inverse_jacobian.tolist(),
        }


def _task_error(T, target, rows: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """-> (error (m,) over the task rows of (p - p*; log3(R R*^T)), the (6, 6) map from the
    local-world-aligned twist (v; omega) to the error's rate)."""
    import pinocchio as pin

    E = T.rotation @ target.rotation.T
    err = np.concatenate([T.translation - target.translation, pin.log3(E)])
    D = np.eye(6)
    D[3:, 3:] = pin.Jlog3(E) @ E.T  # d log3(E) = Jlog3(E) E^T omega (omega in world axes)
    return err[rows], D[rows]


def solve_closed_ik(
    robot: Robot,
    target: Any,
    *,
    frame: str | None = None,
    axes: str | Sequence[str] | None = None,
    q0: Any = None,
    max_iterations: int = 200,
    tol: float = 1e-12,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
) -> ClosedIKResult:
    """Actuator positions that put ``frame`` at ``target``, the loops closed.

    Damped least squares in the actuators' space: each step solves the closed-chain Jacobian's
    task rows for the actuator change, and the loops are closed again from the previous
    assembly (:func:`robojac.loops.assemble`), so every iterate is an assembly on the same
    branch as ``q0``. The answer is checked by re-assembling the actuators alone and running
    the forward kinematics.

    Args:
        robot: a closed-chain robot.
        target: a (3,) position [m] or a ``pin.SE3`` pose.
        frame: the frame (default: the tool).
        axes: task axes, default all six for a pose, ``x y z`` for a position; for a planar
            mechanism and a target in its plane its planar task, as :func:`robojac.solve_ik`
            (:func:`robojac.planar.default_ik_axes`).
        q0: start (anything :func:`robojac.loops.configuration` accepts; default the
            reference assembly).
        max_iterations: step budget.
        tol: stop when the task error's norm is below this.
        position_tolerance, orientation_tolerance: success thresholds [m], [rad].

    Raises:
        InvalidArgument: bad axes or target; AssemblyError: ``q0`` cannot be assembled.
    """
    import pinocchio as pin

    from robojac.exceptions import InvalidArgument
    from robojac.jacobian import tree_jacobian
    from robojac.loops import AssemblyError, assemble
    from robojac.singularity import AXES, task_rows

    loops = robot.loops
    if isinstance(target, pin.SE3):
        goal, default_axes = pin.SE3(target), None
    else:
        p = np.asarray(target, dtype=float).reshape(-1)
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise InvalidArgument(f"target position: expected 3 finite numbers, got {target!r}")
        goal, default_axes = pin.SE3(np.eye(3), p), "x,y,z"
    frame_name = robot.tool_frame if frame is None else frame
    if axes is None:  # a planar mechanism and a target in its plane: the planar task
        from robojac.planar import default_ik_axes

        has_rotation = default_axes is None
        planar = default_ik_axes(robot, frame_name, goal.translation, goal.rotation, has_rotation)
        axes = planar if planar is not None else default_axes
    rows, _ = task_rows("local_world_aligned", axes)
    names = tuple(AXES[i] for i in rows)
    config = configuration(robot, q0 if q0 is not None else loops.reference[loops.actuated_index])
    a_idx = loops.actuated_index
    lo, hi = robot.lower[a_idx], robot.upper[a_idx]

    def error(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _task_error(robot.transform_frame_to_world(theta, frame_name), goal, rows)

    e, D = error(config.joints)
    norm = float(np.linalg.norm(e))
    damping = 1e-6
    slow = 0
    status = "max_iterations"
    iterations = 0
    for iterations in range(1, max_iterations + 1):
        if norm <= tol:
            status = "converged"
            iterations -= 1
            break
        C = constraint_jacobian(robot, config.joints)
        S = least_squares_rate_map(robot, C)
        J = D @ tree_jacobian(robot, config.joints, frame_name) @ S
        accepted = False
        for _ in range(12):
            A = J.T @ J + damping * np.eye(a_idx.size)
            step = -np.linalg.solve(A, J.T @ e)
            qa = np.clip(config.actuated + step, lo, hi)
            try:
                trial = assemble(robot, qa, start=config.joints)
            except AssemblyError:
                damping *= 10
                continue
            e_t, D_t = error(trial.joints)
            n_t = float(np.linalg.norm(e_t))
            if n_t < norm:
                slow = slow + 1 if norm - n_t <= 1e-9 * norm else 0
                config, e, D, norm = trial, e_t, D_t, n_t
                damping = max(damping / 10, 1e-12)
                accepted = True
                break
            damping *= 10
        if not accepted or slow >= 3:  # no descent, or three steps in a row that barely help
            status = "stalled"
            break
    else:
        if norm <= tol:
            status = "converged"
    # the independent check: the actuators alone, the loops closed again, forward kinematics
    check = assemble(robot, config.actuated, start=config.joints)
    T = robot.transform_frame_to_world(check.joints, frame_name)
    lin = [i for i in rows if i < 3]
    ang = [i for i in rows if i >= 3]
    pos_err = float(np.linalg.norm((T.translation - goal.translation)[lin])) if lin else None
    rot_err = float(np.linalg.norm(pin.log3(T.rotation @ goal.rotation.T))) if ang else None
    within = robot.within_limits(check.joints, tol=1e-12)
    ok = (pos_err is None or pos_err <= position_tolerance) and (
        rot_err is None or rot_err <= orientation_tolerance
    )
    if ok and not within:
        status = "outside_limits"
    if ok and status != "outside_limits":
        status = "converged"
    K = inverse_jacobian(robot, check, frame_name, axes=names)
    return ClosedIKResult(
        robot=robot.name,
        frame=frame_name,
        axes=names,
        success=bool(ok and within),
        status=status,
        q=check.actuated.copy(),
        joints=check.by_name,
        iterations=iterations,
        position_error=pos_err,
        orientation_error=rot_err,
        within_limits=bool(within),
        inverse_jacobian=K,
    )
