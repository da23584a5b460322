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

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from robojac.loops import (
    ClosedConfiguration,
    _lstsq,
    configuration,
    constraint_jacobian,
    least_squares_rate_map,
)
from robojac.model import Robot

__all__ = [
    "CLOSED_IK_METHODS",
    "ClosedIKResult",
    "closed_singularity",
    "inverse_jacobian",
    "solve_closed_ik",
]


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

CLOSED_IK_METHODS = ("lm", "dls", "newton")
"""The methods of :func:`solve_closed_ik`, as :func:`robojac.solve_ik`'s."""

_ITERATIONS_PER_START = 200  # lm/dls: default budget per start allowed, and each start's cap
_NEWTON_ITERATIONS = 100  # newton: default budget (one start), as robojac.solve_ik's newton
_RESTART_DRAWS = 20  # a random restart that cannot be assembled is drawn again, this many times
_DLS_HALVINGS = 8  # dls: a step that cannot be assembled is halved, at most this many times
_SINGULAR_COND = 1e12  # newton: cond(J) above this is singular (robojac.solve_ik's rule)


@dataclass(frozen=True)
class ClosedIKResult:
    """Inverse kinematics of a closed-chain robot.

    Attributes:
        robot: robot name.
        frame: the solved frame.
        axes: the task axes (``x y z rx ry rz`` subset).
        method: ``"lm"``, ``"dls"`` or ``"newton"``.
        success: the re-assembled mechanism (the actuators alone, loops closed again from the
            solution) puts the frame within both tolerances of the target, and every joint is
            within its limits.
        status: ``"converged"`` (``success``); ``"outside_limits"`` (the target is reached
            with a joint outside its limits); ``"check_failed"`` (the solver reached ``tol``
            but the check refused the answer: ``tol`` looser than the tolerances); else why the
            best start ended: ``"stalled"`` (lm, dls: the error stopped falling: out of reach,
            or a singularity or a limit in the way), ``"max_iterations"``, ``"max_time"``,
            ``"singular"`` (newton: J singular), ``"assembly_failed"`` (newton: the step left
            the actuator positions at which the loops close).
        q: (n_a,) actuated joint positions [rad or m], ``loops.actuated`` order.
        joints: ``{joint name: position}`` of every tree joint (accepted back by ``--q``).
        iterations: steps taken over all starts.
        restarts: restarts used (random actuator positions, assembled from the first start).
        position_error: |p - p_target| [m] over the task's linear axes (None if none).
        orientation_error: angle of R R_target^T [rad] if a rotational axis is in the task.
        within_limits: every joint within its limits.
        inverse_jacobian: (n_a, m) actuator rates per task rate at the solution
            (:func:`inverse_jacobian` over ``axes``).
    """

    robot: str
    frame: str
    axes: tuple[str, ...]
    method: str
    success: bool
    status: str
    q: np.ndarray
    joints: dict[str, float]
    iterations: int
    restarts: int
    position_error: float | None
    orientation_error: float | None
    within_limits: bool
    inverse_jacobian: np.ndarray

    def to_dict(self) -> dict:
        """What ``robojac ik --json`` prints for a closed chain: the keys of the open-chain
        ``IKResult.to_dict`` (but ``trace`` and ``solutions``, which a closed chain does not
        produce), then ``robot``, ``joints`` and ``inverse_jacobian``."""
        return {
            "success": self.success,
            "status": self.status,
            "q": self.q.tolist(),
            "iterations": self.iterations,
            "restarts": self.restarts,
            "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            "within_limits": self.within_limits,
            "method": self.method,
            "frame": self.frame,
            "axes": list(self.axes),
            "robot": self.robot,
            "joints": dict(self.joints),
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


@dataclass(frozen=True)
class _ClosedTask:
    """One closed-chain IK problem: the robot, the frame, the target and the task rows."""

    robot: Robot
    frame: str
    goal: Any  # pin.SE3
    rows: list[int]

    @property
    def lower(self) -> np.ndarray:
        """(n_a,) the actuators' lower limits [rad or m]."""
        return self.robot.lower[self.robot.loops.actuated_index]

    @property
    def upper(self) -> np.ndarray:
        """(n_a,) the actuators' upper limits [rad or m]."""
        return self.robot.upper[self.robot.loops.actuated_index]

    def error(self, config: ClosedConfiguration) -> tuple[np.ndarray, np.ndarray]:
        """-> (task error (m,) [m, rad], (m, 6) its rate per local-world-aligned twist)."""
        T = self.robot.transform_frame_to_world(config.joints, self.frame)
        return _task_error(T, self.goal, self.rows)

    def jacobian(self, config: ClosedConfiguration, D: np.ndarray) -> np.ndarray:
        """(m, n_a) the task error's rate per actuator rate on the constraint manifold."""
        from robojac.jacobian import tree_jacobian

        C = constraint_jacobian(self.robot, config.joints)
        S = least_squares_rate_map(self.robot, C)  # (dof, n_a)
        return D @ tree_jacobian(self.robot, config.joints, self.frame) @ S

    def assemble(self, actuated: np.ndarray, start: ClosedConfiguration):
        """The loops closed at ``actuated`` continuing from ``start``; None if they cannot
        be."""
        from robojac.loops import AssemblyError, assemble

        try:
            return assemble(self.robot, actuated, start=start.joints)
        except AssemblyError:
            return None


class _Start(NamedTuple):
    """The end of one start: its assembly, |task error| there, steps, why it ended
    (``converged`` at ``tol``, ``stalled``, ``max_iterations``, ``max_time``, ``singular``,
    ``assembly_failed``)."""

    config: ClosedConfiguration
    error: float
    iterations: int
    reason: str


def _late(deadline: float | None) -> bool:
    return deadline is not None and time.perf_counter() > deadline


def _descend_damped(
    task: _ClosedTask,
    config: ClosedConfiguration,
    *,
    lm: bool,
    tol: float,
    budget: int,
    deadline: float | None,
    plateau: bool = True,
) -> _Start:
    """lm or dls from the assembly ``config``, with the damping rules of
    :mod:`robojac.ik.damped` (lm: gain-ratio damping, a step is taken only when it lowers the
    error; dls: damping ``|f|^2 + 1e-4 max diag(J J^T)``, every step taken, the best point kept).
    Each step ``h = J^T (J J^T + damping I)^-1 f`` is taken in the actuators (clipped to their
    limits) and the loops closed again from the last assembly; a step whose loops cannot be
    closed is rejected (lm) or halved (dls). A start whose ``|f|^2`` does not halve in four
    steps, unless it still heads for zero, has stalled (the same plateau rule);
    ``plateau=False`` keeps going while lm's or dls's own rules let it (to polish a best effort
    into its minimum)."""
    from robojac.ik.damped import (  # the open chain's rules and constants, not copies
        _HISTORY,
        _LAM_UP,
        damping,
        dls_progress,
        heading_to_zero,
        initial_damping,
        lm_stalled,
        lm_update,
        on_plateau,
    )

    e, D = task.error(config)
    E = float(e @ e)
    J = task.jacobian(config, D)
    lam, scale = initial_damping(float((J * J).sum(1).max()) if J.size else 0.0)
    nu, slow, rejected, since_best = _LAM_UP, 0, 0, 0
    best, best_E = config, E
    eye = np.eye(e.size)
    history = [0.0] * _HISTORY  # |f|^2 after step j at j % _HISTORY, to notice a plateau
    history[0] = E
    tol2 = tol * tol
    it, reason = 0, "max_iterations"
    while it < budget:
        if tol2 >= E:
            reason = "converged"
            break
        if _late(deadline):
            reason = "max_time"
            break
        it += 1
        h = J.T @ np.linalg.solve(J @ J.T + damping(lm, lam, E, scale) * eye, e)  # (n_a,)
        qa, trial = _step(task, config, h, 0 if lm else _DLS_HALVINGS)
        if trial is None and not lm:
            reason = "stalled"
            break
        if trial is None:  # lm: the step leaves the assemblies: a rejected step
            lam, nu, slow, rejected, _ = lm_update(lam, nu, slow, rejected, E, math.inf, 0.0)
        else:
            e_t, D_t = task.error(trial)
            E_t = float(e_t @ e_t)
            accepted = True
            if lm:
                r = e + J @ (qa - config.actuated)  # the linear model's error after the step
                predicted = E - float(r @ r)
                lam, nu, slow, rejected, accepted = lm_update(
                    lam, nu, slow, rejected, E, E_t, predicted
                )
            if accepted:
                config, e, D, E = trial, e_t, D_t, E_t
                J = task.jacobian(config, D)
        history[it % _HISTORY] = E
        if plateau and on_plateau(history, it, heading_to_zero(history, it)):
            reason = "stalled"
            break
        if lm:
            if lm_stalled(lam, scale, slow, rejected):
                reason = "stalled"
                break
        else:
            better, since_best, stalled = dls_progress(best_E, E, since_best)
            if better:
                best, best_E = config, E
            if stalled:
                reason = "stalled"
                break
    if not lm and best_E < E:
        config, E = best, best_E
    if reason != "converged" and tol2 >= E:
        reason = "converged"
    return _Start(config, math.sqrt(E), it, reason)


def _step(
    task: _ClosedTask, config: ClosedConfiguration, h: np.ndarray, halvings: int
) -> tuple[np.ndarray, ClosedConfiguration | None]:
    """The actuators moved by ``-h`` (clipped to their limits) and the loops closed there from
    ``config``; while they cannot be, ``h`` halved, at most ``halvings`` times. -> (the
    actuator positions tried last (n_a,), their assembly or None)."""
    for _ in range(halvings + 1):
        qa = np.clip(config.actuated - h, task.lower, task.upper)
        trial = task.assemble(qa, config)
        if trial is not None:
            break
        h = h / 2
    return qa, trial


def _descend_newton(
    task: _ClosedTask,
    config: ClosedConfiguration,
    *,
    tol: float,
    budget: int,
    deadline: float | None,
) -> _Start:
    """The chapter's Newton-Raphson in the actuators (a square task): ``J h = f`` by Gauss
    elimination, ``theta_a <- theta_a - h`` (not clipped, as :func:`robojac.solve_ik`'s
    newton), the loops closed again from the last assembly."""
    it = 0
    while True:
        e, D = task.error(config)
        error = float(np.linalg.norm(e))
        if error <= tol:
            return _Start(config, error, it, "converged")
        if it >= budget:
            return _Start(config, error, it, "max_iterations")
        if _late(deadline):
            return _Start(config, error, it, "max_time")
        J = task.jacobian(config, D)
        if np.linalg.cond(J) > _SINGULAR_COND:
            return _Start(config, error, it, "singular")
        h = np.linalg.solve(J, e)  # Gauss elimination, never J^-1
        it += 1
        trial = task.assemble(config.actuated - h, config)
        if trial is None:
            return _Start(config, error, it, "assembly_failed")
        config = trial


def _random_start(
    task: _ClosedTask, rng: np.random.Generator, first: ClosedConfiguration
) -> ClosedConfiguration | None:
    """A restart: actuator positions drawn uniformly within their limits, assembled continuing
    from the first start ``first`` (so on its branch); drawn again up to
    :data:`_RESTART_DRAWS` times while the loops cannot be closed, then None."""
    lo, hi = task.lower, task.upper
    for _ in range(_RESTART_DRAWS):
        config = task.assemble(lo + (hi - lo) * rng.random(lo.size), first)
        if config is not None:
            return config
    return None


def _tidy_angles(robot: Robot, config: ClosedConfiguration) -> ClosedConfiguration:
    """The same assembly, tidier numbers (as :func:`robojac.solve_ik` tidies its answer):
    continuous joints wrapped to [-pi, pi), revolute joints outside their limits shifted by a
    multiple of 2 pi into them when one fits (continuation may carry a passive joint round
    past pi). Turns of 2 pi change no pose, so the loops stay closed."""
    q = config.joints.copy()
    for joint in robot.joints:
        i = joint.dof_index
        if i is None or joint.type not in ("revolute", "continuous"):
            continue
        if joint.type == "continuous":
            q[i] = (q[i] + math.pi) % (2 * math.pi) - math.pi
            continue
        lo, hi = float(robot.lower[i]), float(robot.upper[i])
        if lo <= q[i] <= hi or not (math.isfinite(lo) and math.isfinite(hi)):
            continue
        shifted = q[i] + 2 * math.pi * math.ceil((lo - q[i]) / (2 * math.pi))
        if shifted <= hi:
            q[i] = shifted
    if np.array_equal(q, config.joints):
        return config
    actuated = q[robot.loops.actuated_index].copy()
    return ClosedConfiguration(actuated, q, config.residual, config.names)


class _Verdict(NamedTuple):
    """The independent check of an answer: the actuators alone assembled again, then the
    forward kinematics."""

    config: ClosedConfiguration
    position_error: float | None  # [m]
    orientation_error: float | None  # [rad]
    reached: bool  # within both tolerances
    within_limits: bool
    error: float  # |task error| at the check's assembly [m, rad], to rank starts

    @property
    def success(self) -> bool:
        return self.reached and self.within_limits


def _verify(
    task: _ClosedTask,
    config: ClosedConfiguration,
    position_tolerance: float,
    orientation_tolerance: float,
) -> _Verdict:
    """Assemble ``config.actuated`` again (from ``config``) and measure the frame's errors."""
    import pinocchio as pin

    from robojac.loops import assemble

    robot = task.robot
    check = _tidy_angles(robot, assemble(robot, config.actuated, start=config.joints))
    T = robot.transform_frame_to_world(check.joints, task.frame)
    lin = [i for i in task.rows if i < 3]
    ang = [i for i in task.rows if i >= 3]
    goal = task.goal
    pos = float(np.linalg.norm((T.translation - goal.translation)[lin])) if lin else None
    rot = float(np.linalg.norm(pin.log3(T.rotation @ goal.rotation.T))) if ang else None
    reached = (pos is None or pos <= position_tolerance) and (
        rot is None or rot <= orientation_tolerance
    )
    within = bool(robot.within_limits(check.joints, tol=1e-12))
    error = float(np.linalg.norm(_task_error(T, goal, task.rows)[0]))
    return _Verdict(check, pos, rot, bool(reached), within, error)


def _better(new: _Verdict, old: _Verdict | None) -> bool:
    """``new`` beats ``old``: a success, then a reached target, then a smaller error (ties,
    within :data:`robojac._ties.TIE_RTOL`, keep the earlier start)."""
    from robojac._ties import TIE_RTOL

    if old is None:
        return True
    rank_new, rank_old = (new.success, new.reached), (old.success, old.reached)
    if rank_new != rank_old:
        return rank_new > rank_old
    return new.error < old.error * (1 - TIE_RTOL)


def _closed_status(verdict: _Verdict, reason: str) -> str:
    """The result's status from the check of the best start and why that start ended."""
    if verdict.success:
        return "converged"
    if verdict.reached:
        return "outside_limits"
    return "check_failed" if reason == "converged" else reason


def _check_closed_options(
    method: str, restarts: int, max_iterations: int | None, max_time: float | None, tol: float
) -> str:
    """Validate the options of :func:`solve_closed_ik`; -> the method, lower case."""
    from robojac.exceptions import InvalidArgument

    name = str(method).lower()
    if name not in CLOSED_IK_METHODS:
        raise InvalidArgument(
            f"unknown IK method {method!r}; use one of: {', '.join(CLOSED_IK_METHODS)}"
        )
    if isinstance(restarts, bool) or not isinstance(restarts, (int, np.integer)) or restarts < 0:
        raise InvalidArgument(f"restarts must be an integer >= 0, got {restarts!r}")
    if max_iterations is not None and max_iterations < 1:
        raise InvalidArgument(f"max_iterations must be at least 1, got {max_iterations!r}")
    if max_time is not None and not max_time > 0:
        raise InvalidArgument(f"max_time must be positive [s], got {max_time!r}")
    if not (tol > 0 and math.isfinite(tol)):
        raise InvalidArgument(f"tol must be a positive number, got {tol!r}")
    return name


def _refuse_non_square_newton(robot: Robot, names: tuple[str, ...]) -> None:
    from robojac.exceptions import InvalidArgument

    n_a = len(robot.loops.actuated)
    raise InvalidArgument(
        f"method newton needs a square task, as many task axes as actuated joints: the closed "
        f"chain {robot.name!r} has {n_a} ({', '.join(robot.loops.actuated)}) but the task has "
        f"{len(names)} axes ({', '.join(names)}); choose {n_a} axes (--axes) or use method "
        "'lm' or 'dls'"
    )


def solve_closed_ik(
    robot: Robot,
    target: Any,
    *,
    frame: str | None = None,
    axes: str | Sequence[str] | None = None,
    method: str = "lm",
    q0: Any = None,
    max_iterations: int | None = None,
    max_time: float | None = None,
    restarts: int = 50,
    seed: int | None = 0,
    tol: float = 1e-12,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
) -> ClosedIKResult:
    """Actuator positions that put ``frame`` at ``target``, the loops closed.

    The methods of :func:`robojac.solve_ik`, in the actuators' space: each step solves the
    closed-chain Jacobian's task rows for the actuator change, and the loops are closed again
    from the previous assembly (:func:`robojac.loops.assemble`), so every iterate is an
    assembly on the same branch as ``q0``. lm and dls use :mod:`robojac.ik.damped`'s damping
    rules; newton (square tasks) is the chapter's Newton-Raphson, one start. The answer of a
    start is checked by re-assembling the actuators alone and running the forward kinematics;
    while the check fails, lm and dls restart from random actuator positions within the limits
    (seeded by ``seed``, assembled continuing from the first start), up to ``restarts`` times,
    and the best start's answer is returned.

    Args:
        robot: a closed-chain robot.
        target: a (3,) position [m] or a ``pin.SE3`` pose.
        frame: the frame (default: the tool).
        axes: task axes, default all six for a pose, ``x y z`` for a position; for a planar
            mechanism and a target in its plane its planar task, as :func:`robojac.solve_ik`
            (:func:`robojac.planar.default_ik_axes`).
        method: ``"lm"`` (default), ``"dls"`` or ``"newton"``.
        q0: start (anything :func:`robojac.loops.configuration` accepts; default the
            reference assembly).
        max_iterations: step budget over all starts; default 200 per start allowed (lm, dls;
            each start has at most 200), 100 for newton.
        max_time: wall-clock budget of the solver [s] (None: none), checked every step.
        restarts: lm, dls: restarts allowed while the check fails (newton: must be 0).
        seed: seed of the random restarts (None: fresh entropy).
        tol: a start stops when the task error's norm is below this [m, rad].
        position_tolerance, orientation_tolerance: success thresholds [m], [rad].

    Raises:
        InvalidArgument: bad axes, target, method or budgets; newton on a non-square task or
            with restarts. AssemblyError: ``q0`` cannot be assembled.
    """
    import pinocchio as pin

    from robojac.exceptions import InvalidArgument
    from robojac.singularity import AXES, task_rows

    name = _check_closed_options(method, restarts, max_iterations, max_time, tol)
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
    if name == "newton":
        if len(rows) != len(loops.actuated):
            _refuse_non_square_newton(robot, names)
        if restarts:
            raise InvalidArgument(
                f"restarts={restarts}: method newton runs one start (the chapter's "
                "Newton-Raphson from q0); use method 'lm' or 'dls' for restarts"
            )
    task = _ClosedTask(robot, frame_name, goal, rows)
    first = configuration(robot, q0 if q0 is not None else loops.reference[loops.actuated_index])
    if max_iterations is not None:
        budget = int(max_iterations)
    elif name == "newton":
        budget = _NEWTON_ITERATIONS
    else:
        budget = _ITERATIONS_PER_START * (int(restarts) + 1)
    deadline = None if max_time is None else time.perf_counter() + float(max_time)
    rng = np.random.default_rng(seed)
    start: ClosedConfiguration | None = first
    best: tuple[_Verdict, str] | None = None
    iterations = used = 0
    while True:
        if start is not None:
            cap = min(_ITERATIONS_PER_START, budget - iterations)
            if name == "newton":
                att = _descend_newton(task, start, tol=tol, budget=cap, deadline=deadline)
            else:
                att = _descend_damped(
                    task, start, lm=name == "lm", tol=tol, budget=cap, deadline=deadline
                )
            iterations += att.iterations
            verdict = _verify(task, att.config, position_tolerance, orientation_tolerance)
            if _better(verdict, best[0] if best else None):
                best = (verdict, att.reason)
            if verdict.success or att.reason == "max_time":
                break
            if att.reason == "converged" and not verdict.reached:
                break  # |f| <= tol yet the check refuses: tol is looser than the tolerances
        if used >= restarts or iterations >= budget:
            break
        used += 1
        start = _random_start(task, rng, first)
    verdict, reason = best  # type: ignore[misc]  # the first start always runs
    if name != "newton" and reason == "stalled" and not verdict.reached and iterations < budget:
        # every start stalled on a plateau: polish the best into its (non-zero) minimum
        att = _descend_damped(
            task,
            verdict.config,
            lm=name == "lm",
            tol=tol,
            budget=min(_ITERATIONS_PER_START, budget - iterations),
            deadline=deadline,
            plateau=False,
        )
        iterations += att.iterations
        polished = _verify(task, att.config, position_tolerance, orientation_tolerance)
        if not _better(verdict, polished):
            # the starts stalled; the polish only refines the best effort (unless it converged)
            verdict = polished
            reason = att.reason if att.reason in ("converged", "max_time") else "stalled"
    check = verdict.config
    return ClosedIKResult(
        robot=robot.name,
        frame=frame_name,
        axes=names,
        method=name,
        success=verdict.success,
        status=_closed_status(verdict, reason),
        q=check.actuated.copy(),
        joints=check.by_name,
        iterations=iterations,
        restarts=used,
        position_error=verdict.position_error,
        orientation_error=verdict.orientation_error,
        within_limits=verdict.within_limits,
        inverse_jacobian=inverse_jacobian(robot, check, frame_name, axes=names),
    )
