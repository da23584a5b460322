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
from dataclasses import replace
from typing import Any

import numpy as np

from robojac.loops import (
    ClosedConfiguration,
    _lstsq,
    configuration,
    constraint_jacobian,
)
from robojac.model import Robot

__all__ = ["closed_singularity", "inverse_jacobian"]


def _svd_measure(A: np.ndarray) -> tuple[float, np.ndarray]:
    """-> (sigma_min / sigma_max over the columns, right singular vectors Vt)."""
    if A.size == 0:
        return 1.0, np.zeros((A.shape[1], A.shape[1]))
    _, s, Vt = np.linalg.svd(A)
    n = A.shape[1]
    if s.size < n:  # fewer rows than columns: the missing singular values are 0
        s = np.concatenate([s, np.zeros(n - s.size)])
    return (float(s[-1] / s[0]) if s[0] > 0 else 0.0), Vt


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
    """:func:`robojac.singularity` for a closed-chain robot (see the module docstring).

    Returns:
        A :class:`robojac.singularity.SingularityReport` over the actuated joints (``q`` the
        actuated positions, null motions in actuator rates) whose classification has
        architecture ``"parallel mechanism"``, kinds among ``serial`` / ``parallel``, and both
        measures in ``details``.
    """
    from robojac.jacobian import tree_jacobian
    from robojac.singularity import (
        Classification,
        LostDirection,
        SingularKind,
        _canonical_sign,
        analyse_jacobian,
        check_reference,
        direction_words,
        task_rows,
    )

    ref = check_reference(reference)
    rows, labels = task_rows(ref, axes)
    loops = robot.loops
    config = configuration(robot, q)
    frame_name = robot.tool_frame if frame is None else frame
    a_idx, p_idx = loops.actuated_index, loops.passive_index
    C = constraint_jacobian(robot, config.joints)
    Ca, Cp = C[:, a_idx], C[:, p_idx]
    Jt = tree_jacobian(robot, config.joints, frame_name, ref)[rows]  # (m, dof)
    S = np.zeros((robot.dof, a_idx.size))
    S[a_idx] = np.eye(a_idx.size)
    S[p_idx] = -_lstsq(Cp, Ca)
    J = Jt @ S  # (m, n_a)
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
    parallel_measure, Vt = _svd_measure(Cp)
    _, s_cp, _ = np.linalg.svd(Cp) if Cp.size else (None, np.zeros(0), None)
    s_cp = np.concatenate([s_cp, np.zeros(max(0, p_idx.size - s_cp.size))])
    free = [Vt[i] for i in range(p_idx.size) if s_cp[i] <= geometry_tol * max(s_cp[0], 1e-300)]
    parallel = bool(free)
    parallel_lost: list[LostDirection] = []
    parallel_joints: list[str] = []
    for v in free:
        twist = Jt[:, p_idx] @ v
        parallel_joints += [n for n in _dominant(passive, v) if n not in parallel_joints]
        norm = float(np.linalg.norm(twist))
        if norm <= 1e-12 * max(1.0, float(np.max(np.abs(Jt)))):
            continue  # a self-motion of the passive joints that does not move the tool
        vec = _canonical_sign(twist / norm)
        words = direction_words(vec, labels).replace("no ", "", 1)
        parallel_lost.append(
            LostDirection(vec, labels, 0.0, f"uncontrolled {words} (actuators locked)")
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
    report = replace(report, classification=classification)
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
