"""What the solvers return: one iterate (:class:`TraceStep`), one answer (:class:`IKResult`), many
(:class:`IKBatchResult`), and the statuses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STATUSES: tuple[str, ...] = (
    "converged",  # the independent check passed
    "max_iterations",  # the iteration budget ran out first
    "max_time",  # the time budget ran out first
    "singular",  # newton: J(theta) is singular, J h = f has no unique solution
    "diverged",  # newton: the iterates left every finite value
    "unreachable",  # lm, dls: every start stalled; the best is a local minimum of the error
    "stalled",  # lm, dls: every start stalled, without evidence of a local minimum
    "check_failed",  # the solver converged but the independent check refused the answer
    "failed",  # solve_ik_batch(classify=False): the check refused the answer, reason not sought
)


@dataclass(frozen=True)
class TraceStep:
    """One iterate of a solve (the rows of the chapter's table).

    Within a start the rows follow ``theta(i+1) = theta(i) - h(i)`` exactly: ``q`` is the
    iterate as the solver had it (only the final answer, ``IKResult.q``, has its angles brought
    into the limits by multiples of 2 pi). A start's last row has ``step`` None; the next row,
    if any, begins another start. A dls start returns the best of its rows.

    Attributes:
        iteration: iterations done before this row, counted over all starts (so the last row of
            a start and the first of the next share it).
        q: (dof,) user joint positions theta(i) [rad or m].
        residual: (m,) task residual f(theta(i)) on the task axes [m, rad].
        step: (dof,) h(i) with theta(i+1) = theta(i) - h(i) (the chapter's sign), zero for a
            rejected lm trial; None on the last row of a start.
        jacobian: (m, dof) df/dtheta at theta(i) [m/rad, rad/rad].
        start: the start the row belongs to: 0 from ``q0``, k from the k-th restart (1-3 from
            the seeds nearest the target when the task has a position axis or all three
            rotation axes, the others random).
        polish: the row belongs to the final polish of the best start (``start`` is that
            start's number), run when every start stalled.
    """

    iteration: int
    q: np.ndarray
    residual: np.ndarray
    step: np.ndarray | None
    jacobian: np.ndarray | None = None
    start: int = 0
    polish: bool = False

    def to_dict(self) -> dict:
        return {
            "iteration": self.iteration,
            "start": self.start,
            "polish": self.polish,
            "q": self.q.tolist(),
            "residual": self.residual.tolist(),
            "step": None if self.step is None else self.step.tolist(),
        }


@dataclass(frozen=True)
class IKResult:
    """The answer of :func:`solve_ik`.

    Attributes:
        success: the independent forward-kinematics check passed (pose reached within the
            tolerances on the task axes, ``q`` within the joint limits).
        status: one of :data:`STATUSES`, the first that applies:

            * ``"converged"``: the independent check passed (``success``);
            * ``"check_failed"``: the solver stopped at ``|f| <= tol`` (or at the numerical
              floor of a singular root) but the check refused the answer: ``tol`` looser than
              the success tolerances, or ``q`` outside the limits;
            * ``"max_iterations"``, ``"max_time"``: the budget ran out first;
            * ``"singular"``, ``"diverged"`` (newton): J singular, or the iterates blew up;
            * ``"unreachable"`` (lm, dls): every start stalled and the best effort is, to first
              order, a local minimum of the error: ``|J^T f|`` (joints held by a limit left
              out) at most 1e-3 ``|J| |f|``, at an error at least 100 x the tolerance. The
              target is out of reach, or at least every start fell into the same trap;
            * ``"stalled"`` (lm, dls): every start stalled without that evidence (a slow
              approach to a singular root, a near miss): more iterations or restarts may
              succeed;
            * ``"failed"`` (:func:`solve_ik_batch` with ``classify=False``): the check refused
              the answer and its reason was not sought.
        q: (dof,) user joint positions [rad or m]: the solution, or the best effort.
        iterations: iterations over all starts.
        restarts: restarts used (seeded and random).
        position_error: norm of the position error on the task's position axes [m] (None
            when the task has none), from the independent check.
        orientation_error: norm of the rotation-vector error on the task's rotation axes [rad]
            (the angle to the target when all three are used; None when the task has none).
        within_limits: ``q`` respects the joint limits.
        method: ``newton``, ``lm`` or ``dls``.
        frame: the frame that was placed.
        axes: the task axes, in ``x y z rx ry rz`` order.
        trace: the iterates, with ``trace=True``.
        solutions: with ``all_solutions=True``, the distinct solutions found (each (dof,)).
    """

    success: bool
    status: str
    q: np.ndarray
    iterations: int
    restarts: int
    position_error: float | None
    orientation_error: float | None
    within_limits: bool
    method: str
    frame: str
    axes: tuple[str, ...]
    trace: tuple[TraceStep, ...] = ()
    solutions: tuple[np.ndarray, ...] = ()

    @classmethod
    def _of(
        cls,
        success: bool,
        status: str,
        q: np.ndarray,
        iterations: int,
        restarts: int,
        position_error: float | None,
        orientation_error: float | None,
        within_limits: bool,
        method: str,
        frame: str,
        axes: tuple[str, ...],
        trace: tuple[TraceStep, ...],
        solutions: tuple[np.ndarray, ...],
    ) -> IKResult:
        """``IKResult(...)`` with every field given in order, without the frozen dataclass's
        field-by-field ``__init__`` (a third of the cost of a single solve's bookkeeping)."""
        obj = object.__new__(cls)
        obj.__dict__.update(
            success=success, status=status, q=q, iterations=iterations, restarts=restarts,
            position_error=position_error, orientation_error=orientation_error,
            within_limits=within_limits, method=method, frame=frame, axes=axes, trace=trace,
            solutions=solutions,
        )  # fmt: skip
        return obj

    def to_dict(self) -> dict:
        """What ``robojac ik --json`` prints."""
        return {
            "success": bool(self.success),
            "status": self.status,
            "q": self.q.tolist(),
            "iterations": int(self.iterations),
            "restarts": int(self.restarts),
            "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            "within_limits": bool(self.within_limits),
            "method": self.method,
            "frame": self.frame,
            "axes": list(self.axes),
            "trace": [s.to_dict() for s in self.trace],
            "solutions": [s.tolist() for s in self.solutions],
        }


@dataclass(frozen=True)
class IKBatchResult:
    """The answers of :func:`solve_ik_batch`, one row per target.

    Attributes:
        q: (N, dof) user joint positions [rad or m].
        success: (N,) independent check passed.
        status: N statuses (see :data:`STATUSES`; ``"failed"`` for every refused answer
            with ``classify=False``).
        iterations: (N,) iterations per target, over all its starts.
        restarts: (N,) restarts per target (seeded and random).
        position_error: (N,) [m] (NaN when the task has no position axis).
        orientation_error: (N,) [rad] (NaN when the task has no rotation axis).
        within_limits: (N,) bool.
        method: ``lm`` or ``dls``.
        frame: the frame that was placed.
        axes: the task axes.
        kinematics: ``"numba"`` (the compiled loop) or ``"pinocchio"`` (a loop of single
            solves on Pinocchio's kinematics).
    """

    q: np.ndarray
    success: np.ndarray
    status: tuple[str, ...]
    iterations: np.ndarray
    restarts: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    within_limits: np.ndarray
    method: str
    frame: str
    axes: tuple[str, ...]
    kinematics: str

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, i: int) -> IKResult:
        pe = float(self.position_error[i])
        oe = float(self.orientation_error[i])
        return IKResult(
            success=bool(self.success[i]),
            status=self.status[i],
            q=self.q[i].copy(),
            iterations=int(self.iterations[i]),
            restarts=int(self.restarts[i]),
            position_error=None if math.isnan(pe) else pe,
            orientation_error=None if math.isnan(oe) else oe,
            within_limits=bool(self.within_limits[i]),
            method=self.method,
            frame=self.frame,
            axes=self.axes,
        )

    @property
    def success_rate(self) -> float:
        """Fraction of targets solved (independent check) in [0, 1]."""
        return float(np.mean(self.success)) if len(self) else 0.0

    def to_dict(self) -> dict:
        return {
            "count": len(self),
            "success_rate": self.success_rate,
            "kinematics": self.kinematics,
            "results": [self[i].to_dict() for i in range(len(self))],
        }
