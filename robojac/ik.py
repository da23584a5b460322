"""Inverse kinematics: the chapter's Newton-Raphson (section 6.3), Levenberg-Marquardt and damped
least squares with joint limits and seeded restarts, many targets at once, and every posture of a
target.

The residual (one definition for every method)::

    f(theta) = ( p(theta) - p*,  log3(R(theta) R*^T) )            (6,)  [m, rad]

``p`` is the frame origin and ``R`` its orientation, both in world axes; ``p*``, ``R*`` the
target. The rotational part is the rotation vector, in world axes, of the rotation that carries
the target orientation onto the current one (its norm is the angle between them, wrapped to
[0, pi]). ``axes`` picks rows of ``f`` (a subset of ``x y z rx ry rz``, kept in that order); the
chapter's planar example uses ``x, y, rz``, and then ``f = (x - x*, y - y*, Phi - Phi*)`` with
``Phi - Phi*`` wrapped to (-pi, pi].

Its Jacobian ``df/dtheta`` (m, dof) is exact: the rows ``(vx, vy, vz)`` of the
``local_world_aligned`` frame Jacobian, and for the rotation rows ``Jl^-1(f_rot) omega`` where
``Jl^-1`` is the inverse left Jacobian of SO(3) (the identity at the root and whenever ``f_rot``
is parallel to every joint's angular velocity, as for a planar arm). So for ``planar_3r`` with
``x, y, rz`` it is the chapter's J, rows ``(vx, vy, wz)``.

Methods:

* ``newton`` — the chapter's Newton-Raphson for square tasks (as many axes as degrees of freedom):
  solve ``J h = f`` by Gauss elimination (``numpy.linalg.solve``), ``theta <- theta - h``. No
  limits, no damping, no restarts; a singular J stops with status ``"singular"``.
* ``lm`` — Levenberg-Marquardt: ``(J^T J + lambda I) d = -J^T f`` solved in task space, with the
  damping ``lambda`` adapted by the gain ratio (Nielsen's rule, the damping cut at most tenfold
  a step), so it never breaks down at a singular configuration and becomes Gauss-Newton near a
  regular root.
* ``dls`` — damped least squares with the damping following the error (Sugihara's
  ``lambda = |f|^2 + lambda_bar``); every step is taken.

For ``lm`` and ``dls`` every iterate is projected onto the joint limits (a joint pushed against a
limit is frozen for that step and the step re-solved without it); continuous joints are unbounded,
and a revolute joint whose range spans a full turn is not stopped at its limits: its angle is
brought back into them by a multiple of 2 pi (the same pose) in the answer (the trace shows the
iterates as the solver had them). A start that stalls (the damping blows up, ``|f|^2`` does not
halve in 5 iterations, or 200 iterations pass, unless the error still heads for zero: a steady, slow
fall, as near a singular root, runs on to the budget) is restarted: the first three restarts from
the configurations of a fixed table of 512 (per robot and frame) whose frame poses are nearest the
target (when the task has a position axis or all three rotation axes to measure by; otherwise every
restart is random), the later ones from seeded random configurations within the limits, both for the
joints that move the frame (its chain, a mimic follower standing for its leader; the others, another
leg or the fingers, keep their start); when every start has stalled, the best one is polished into
its (non-zero) minimum and returned as the best effort, with status ``"unreachable"`` only when it
is a local minimum of the error (see :class:`IKResult`). A start that is below 1e-2 x the tolerances
and no longer converging quadratically (a singular root) counts as converged.

``solve_ik_batch`` runs the same lm/dls for many targets at once (see its docstring).

Where to compute (``kinematics=``): lm and dls run either as a Python loop over Pinocchio's
``computeFrameJacobian`` (~20 us an iteration) or, with numba installed, compiled whole
(:mod:`robojac._ik_numba`, ~0.5 us a UR5 iteration): the same loop, operation for operation, on a
forward kinematics of the frame's chain built from Pinocchio's joint placements and axes (tested
against Pinocchio to 1e-12). ``"auto"`` picks the compiled loop once a process has asked for
100 targets, so a single ``robojac ik`` command does not pay numba's ~0.5 s import; the first
compilation on a machine takes ~15 s and is cached (``cache=True``). A trace always comes from
the Python loop.

Success is never the solver's word: the returned ``q`` is evaluated again by a separate
Pinocchio forward kinematics pass (``forwardKinematics`` and ``updateFramePlacement`` in a
``pin.Data`` no solver uses; the orientation error from ``pin.log3`` in ``solve_ik``, from
``_log3_batch``, the same rotation vector for all targets at once, tested against
``pin.log3``, in ``solve_ik_batch``) and ``success`` is true only when the position error <=
``position_tolerance``, the orientation error <= ``orientation_tolerance`` (both on the task
axes) and ``q`` is within the joint limits.
"""

from __future__ import annotations

import math
import operator
import os
import time
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import eigenpy
import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument
from robojac.model import JointPositions, Robot
from robojac.planar import default_ik_axes, square_ik_axes
from robojac.screws import skew

Method = Literal["newton", "lm", "dls"]
METHODS: tuple[str, ...] = ("newton", "lm", "dls")
AXES: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
STATUSES: tuple[str, ...] = (
    "converged",  # the independent check passed
    "max_iterations",  # the iteration budget ran out first
    "max_time",  # the time budget ran out first
    "singular",  # newton: J(theta) is singular, J h = f has no unique solution
    "diverged",  # newton: the iterates left every finite value
    "unreachable",  # lm, dls: every start stalled; the best is a local minimum of the error
    "stalled",  # lm, dls: every start stalled, without evidence of a local minimum
    "check_failed",  # the solver converged but the independent check refused the answer
)

_ITERATIONS_PER_START = 50  # lm/dls: default budget, per start allowed
_ATTEMPT_CAP = 200  # lm/dls: iterations a start may run unless it is still heading for zero
_NEWTON_ITERATIONS = 100
_SINGULAR_COND = 1e12  # newton: cond(J) above this is singular
_PLATEAU_WINDOW = 5  # a start whose |f|^2 does not halve in this many iterations has stalled,
_PLATEAU_FACTOR = 0.5  # unless it is heading for zero (see _heading_to_zero)
_LAM0 = 1e-2  # initial lm damping, relative to max diag(J J^T)
_LAMBDA_MAX = 1e10  # lm: damping (relative to the initial scale) that means "stalled"
# lm: an accepted step multiplies the damping by max(_LAM_DOWN, 1 - (2 rho - 1)^3) (Nielsen's
# rule, whose usual floor is 1/3). Near the root the damping, not the Jacobian, sets the rate
# (the error falls ~100x an iteration while the damping falls 3x): with 1/10, over 40000 random
# targets and starts, mean iterations per target ur5 15.95 -> 15.10, panda 21.39 -> 20.41, the
# targets left unsolved after 50 restarts 0 -> 0 and 8 -> 6.
_LAM_DOWN = 0.1
# lm/dls restarts: the first _SEED_RESTARTS start from the configurations of a fixed table of
# _SEEDS (per robot and frame) whose frame poses are nearest the target, nearest first; later ones
# are random (all of them when the task has neither a position row nor all three rotation rows:
# :meth:`_Static.seed_weights`). Distance: squared position error of the task's position rows
# plus, when the task has all three rotation rows, _SEED_ROTATION_WEIGHT x (the table's largest
# squared distance from its mean position) x the squared chordal distance |R - R*|_F^2. On ur5 /
# panda (2000 random targets and starts) the mean iterations per target fall from 17.7 / 28.5
# (random restarts only) to 16.0 / 20.4.
_SEEDS = 512
_SEED_RESTARTS = 3
_SEED_ROTATION_WEIGHT = 0.1
_SEED_STREAM = 20261213  # the table's random stream: the same table in every process
_SUPPORTED_JOINTS = ("revolute", "continuous", "prismatic")
_PLAIN_JOINTS = ("revolute", "prismatic")


# --------------------------------------------------------------------------------------------
# Results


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
              succeed.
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
        status: N statuses (see :data:`STATUSES`).
        iterations: (N,) iterations per target, over all its starts.
        restarts: (N,) restarts per target (seeded and random).
        position_error: (N,) [m] (NaN when the task has no position axis).
        orientation_error: (N,) [rad] (NaN when the task has no rotation axis).
        within_limits: (N,) bool.
        method: ``lm`` or ``dls``.
        frame: the frame that was placed.
        axes: the task axes.
        kinematics: ``"numba"`` (the compiled loop), ``"numpy"`` (vectorised chain) or
            ``"pinocchio"`` (a loop over targets).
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


# --------------------------------------------------------------------------------------------
# Targets and task axes


def target_pose(
    position: Sequence[float] | np.ndarray,
    *,
    rpy: Sequence[float] | np.ndarray | None = None,
    quaternion: Sequence[float] | np.ndarray | None = None,
    rotation: Sequence[Sequence[float]] | np.ndarray | None = None,
) -> pin.SE3:
    """Build a target pose from a position and at most one rotation.

    Args:
        position: (3,) [m] in world axes.
        rpy: (3,) roll, pitch, yaw [rad], URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
        quaternion: (4,) ``(w, x, y, z)``, normalised here.
        rotation: (3, 3) rotation matrix (checked orthonormal within 1e-6).

    Returns:
        The pose (identity rotation when none is given).

    Raises:
        InvalidArgument: wrong sizes, non-finite numbers, several rotations, a zero quaternion or
            a matrix that is not a rotation.
    """
    p = _finite(position, (3,), "target position")
    given = [x is not None for x in (rpy, quaternion, rotation)]
    if sum(given) > 1:
        raise InvalidArgument("give the target rotation once: rpy, quaternion or rotation")
    R = np.eye(3)
    if rpy is not None:
        r = _finite(rpy, (3,), "target rpy")
        R = pin.rpy.rpyToMatrix(float(r[0]), float(r[1]), float(r[2]))
    elif quaternion is not None:
        w = _finite(quaternion, (4,), "target quaternion (w, x, y, z)")
        n = float(np.linalg.norm(w))
        if n < 1e-12:
            raise InvalidArgument("target quaternion (w, x, y, z) is zero")
        w = w / n
        R = pin.Quaternion(float(w[0]), float(w[1]), float(w[2]), float(w[3])).toRotationMatrix()
    elif rotation is not None:
        R = _finite(rotation, (3, 3), "target rotation matrix")
        if np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
            raise InvalidArgument(
                "target rotation matrix is not a rotation (R R^T != I or det < 0)"
            )
    return pin.SE3(np.array(R, dtype=float), p)


def _finite(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgument(f"{what}: not numbers: {value!r}") from None
    if arr.shape != shape:
        raise InvalidArgument(f"{what}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidArgument(f"{what}: must be finite, got {arr.tolist()}")
    return arr


def parse_axes(axes: str | Sequence[str] | None, *, has_rotation: bool = True) -> tuple[str, ...]:
    """Validate task axes: ``"x,y,rz"`` or ``["x", "y", "rz"]`` -> ``("x", "y", "rz")``.

    ``None`` means all six when the target has a rotation, else ``x, y, z``. The result follows
    the order ``x y z rx ry rz``.
    """
    if axes is None:
        return AXES if has_rotation else AXES[:3]
    items = axes.split(",") if isinstance(axes, str) else list(axes)
    names = [str(a).strip().lower() for a in items]
    if not names or any(not a for a in names):
        raise InvalidArgument(f"axes: empty entry in {axes!r}; use a subset of {' '.join(AXES)}")
    for a in names:
        if a not in AXES:
            raise InvalidArgument(f"axes: unknown axis {a!r}; use a subset of {' '.join(AXES)}")
    if len(set(names)) != len(names):
        raise InvalidArgument(f"axes: an axis is given twice in {axes!r}")
    if not has_rotation and any(a.startswith("r") for a in names):
        raise InvalidArgument("axes rx, ry, rz need a target rotation (rpy, quaternion, matrix)")
    return tuple(a for a in AXES if a in names)


def _is_rotation(R: Sequence[Sequence[float]]) -> bool:
    """Whether R (3 rows of 3 floats) is finite, orthonormal and of determinant +1, within 1e-6
    (in Python floats: numpy spends microseconds on 3x3 products)."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = R
    if not math.isfinite(a0 + a1 + a2 + b0 + b1 + b2 + c0 + c1 + c2):  # NaN, inf
        return False
    det = a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)
    return (
        max(
            abs(a0 * a0 + a1 * a1 + a2 * a2 - 1.0),
            abs(b0 * b0 + b1 * b1 + b2 * b2 - 1.0),
            abs(c0 * c0 + c1 * c1 + c2 * c2 - 1.0),
            abs(a0 * b0 + a1 * b1 + a2 * b2),
            abs(a0 * c0 + a1 * c1 + a2 * c2),
            abs(b0 * c0 + b1 * c1 + b2 * c2),
            abs(det - 1.0),
        )
        <= 1e-6
    )


def _rotations_ok(R: np.ndarray) -> np.ndarray:
    """(N,) whether each of R (N, 3, 3) is orthonormal with determinant +1 within 1e-6 (the
    test of :func:`_is_rotation`, row by row over all N at once: stacked 3x3 products and
    ``numpy.linalg.det`` cost ten times more)."""
    a, b, c = R[:, 0], R[:, 1], R[:, 2]  # the rows, (N, 3) each

    def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]

    det = dot(a, _cross(b, c))
    err = np.abs(dot(a, a) - 1.0)
    for e in (dot(b, b) - 1.0, dot(c, c) - 1.0, dot(a, b), dot(a, c), dot(b, c), det - 1.0):
        err = np.maximum(err, np.abs(e))
    return err <= 1e-6  # NaN compares False


def _as_target(target: Any) -> tuple[pin.SE3, bool]:
    """-> (pose, whether a rotation was given)."""
    if isinstance(target, pin.SE3):
        r0, r1, r2, _ = target.homogeneous.tolist()
        if not (_is_rotation((r0[:3], r1[:3], r2[:3])) and math.isfinite(r0[3]) and
                math.isfinite(r1[3]) and math.isfinite(r2[3])):  # fmt: skip
            raise InvalidArgument(
                "target pinocchio.SE3 does not hold a finite position and a rotation matrix "
                "(R R^T = I and det R = +1 within 1e-6)"
            )
        return target, True  # read only: the problem copies its position and rotation
    arr = np.asarray(target, dtype=float) if not isinstance(target, str) else None
    if arr is not None and arr.shape == (4, 4):
        _finite(arr, (4, 4), "target pose")
        return target_pose(arr[:3, 3], rotation=arr[:3, :3]), True
    if arr is not None and arr.shape == (3,):
        return target_pose(arr), False
    raise InvalidArgument(
        "target must be a pinocchio.SE3, a (4, 4) homogeneous matrix or a (3,) position; "
        "build one with robojac.ik.target_pose(position, rpy=..., quaternion=..., rotation=...)"
    )


# --------------------------------------------------------------------------------------------
# The problem: kinematics in a private pin.Data, the residual and its Jacobian


_SEED_SEQUENCES: dict[int, np.random.SeedSequence] = {}


class _LazyRng:
    """A seeded ``numpy.random.Generator`` made on first use (most solves never restart).

    The stream is ``numpy.random.default_rng(seed)``'s; the seed's ``SeedSequence`` (half the
    cost of making the generator) is kept for the next solve with the same seed."""

    def __init__(self, seed: int | None):
        self.seed = seed
        self._rng: np.random.Generator | None = None

    def get(self) -> np.random.Generator:
        if self._rng is None:
            seed = self.seed
            if isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0:
                seq = _SEED_SEQUENCES.get(seed)
                if seq is None:
                    seq = _SEED_SEQUENCES.setdefault(seed, np.random.SeedSequence(seed))
                    if len(_SEED_SEQUENCES) > 1024:  # callers that vary the seed every solve
                        _SEED_SEQUENCES.clear()
                self._rng = np.random.Generator(np.random.PCG64(seq))
            else:
                self._rng = np.random.default_rng(seed)
        return self._rng


class _Static:
    """What IK needs of a robot and a frame, built once per (robot, frame) and cached."""

    def __init__(self, robot: Robot, fid: int):
        for j in robot.joints:
            if j.type not in _SUPPORTED_JOINTS:
                raise InvalidArgument(
                    f"inverse kinematics supports revolute, continuous and prismatic joints; "
                    f"joint {j.name!r} of robot {robot.name!r} is {j.type}"
                )
        if robot.dof == 0:
            raise InvalidArgument(f"robot {robot.name!r} has no degree of freedom to solve for")
        self._robot_ref = weakref.ref(robot)  # the cache must not keep robots alive
        self.fid = fid
        self.frame = robot.model.frames[fid].name
        self.dof = robot.dof
        self.lower = robot.lower
        self.upper = robot.upper
        self.bounded = np.isfinite(self.lower) | np.isfinite(self.upper)
        self.continuous = np.zeros(self.dof, dtype=bool)
        self.angular = np.zeros(self.dof, dtype=bool)
        for j in robot.joints:
            if j.dof_index is not None:
                self.continuous[j.dof_index] = j.type == "continuous"
                self.angular[j.dof_index] = j.type in ("revolute", "continuous")
        self.revolute = self.angular & ~self.continuous
        self.has_revolute = bool(self.revolute.any())
        self.has_continuous = bool(self.continuous.any())
        # revolute joints whose range spans a full turn wrap round instead of stopping
        self.wraps = self.angular & self.bounded & (self.upper - self.lower >= 2 * math.pi - 1e-9)
        self.clipped = self.bounded & ~self.wraps
        self.has_clipped = bool(self.clipped.any())
        self.has_wraps = bool(self.wraps.any())
        self.clip_lower = np.where(self.clipped, self.lower, -np.inf)
        self.clip_upper = np.where(self.clipped, self.upper, np.inf)
        self.lower_list = self.lower.tolist()  # for checks of one q without numpy's overhead
        self.upper_list = self.upper.tolist()
        self.revolute_list = np.flatnonzero(self.revolute).tolist()
        self.wraps_list = self.wraps.tolist()
        # Robot.random_configurations' sampling box (unlimited joints: [-pi, pi]), so that
        # random starts need not run its loop over the joints
        self.sample_lower = np.where(np.isfinite(self.lower), self.lower, -math.pi)
        self.sample_span = (
            np.where(np.isfinite(self.upper), self.upper, math.pi) - self.sample_lower
        )
        # the user joints that move the frame: its parent joint's supports, a mimic follower
        # standing for its leader; restarts (seeded and random) set only these (the others, e.g.
        # another leg or the fingers, keep their start) and postures are told apart by these only
        by_name = {j.name: j for j in robot.joints}
        supports = set(robot.model.supports[robot.model.frames[fid].parentJoint])
        self.support = np.zeros(self.dof, dtype=bool)
        for j in robot.joints:
            if j.pin_id in supports:
                lead = j if j.mimic is None else by_name[j.mimic.leader]
                self.support[lead.dof_index : lead.dof_index + j.nv] = True
        self.all_support = bool(self.support.all())
        self.fixed_columns = np.flatnonzero(~self.support)
        self.model = robot.model
        # the solvers' pin.Data (_Problem.evaluate, _LoopKinematics), apart from the robot's
        # own so that IK never disturbs its cached kinematics
        self.data = robot.model.createData()
        # the independent check's own pin.Data (_Problem.verify, _batch_finish): no solver uses it
        self.check_data = robot.model.createData()
        self._kernel: _Kernel | bool | None = False  # False: not built yet
        self._seeds: tuple[np.ndarray, np.ndarray, float, np.ndarray] | None = None
        self._seed_w: dict[tuple[str, ...], np.ndarray | None] = {}
        self._tasks: dict[tuple[str, ...], dict] = {}
        self._merged: dict[tuple[str, ...], dict] = {}
        M = robot.velocity_map
        self.M = None if M.shape[0] == M.shape[1] and np.array_equal(M, np.eye(len(M))) else M
        self.plain = robot.nq == robot.dof and all(
            j.type in _PLAIN_JOINTS and j.mimic is None for j in robot.joints
        )
        self._lin: tuple[np.ndarray, ...] | None = None
        self._cs: tuple[np.ndarray, ...] | None = None
        if not self.plain:
            self._build_q_map(robot)

    def _build_q_map(self, robot: Robot) -> None:
        lin: list[tuple[int, int, float, float]] = []
        cs: list[tuple[int, int, float, float]] = []
        by_name = {j.name: j for j in robot.joints}
        for j in robot.joints:
            if j.mimic is None:
                col, mul, off = j.dof_index, 1.0, 0.0
            else:
                col = by_name[j.mimic.leader].dof_index
                mul, off = j.mimic.multiplier, j.mimic.offset
            (cs if j.type == "continuous" else lin).append((j.idx_q, col, mul, off))
        for rows, name in ((lin, "_lin"), (cs, "_cs")):
            if rows:
                iq, col, mul, off = (np.array(v) for v in zip(*rows))
                setattr(self, name, (iq.astype(int), col.astype(int), mul, off))

    def q_pin(self, theta: np.ndarray) -> np.ndarray:
        """User joint positions theta (..., dof) -> Pinocchio q (..., nq), row by row as
        :meth:`Robot.to_pinocchio` maps them (tested equal); theta itself when the map is the
        identity."""
        if self.plain:
            return theta
        q = np.empty((*theta.shape[:-1], self.model.nq))
        qT = q.T  # joints first, whatever the shape (indexing q[..., iq] costs twice as much)
        if self._lin is not None:
            iq, col, mul, off = self._lin
            qT[iq] = (mul * theta.take(col, -1) + off).T
        if self._cs is not None:
            iq, col, mul, off = self._cs
            a = (mul * theta.take(col, -1) + off).T
            qT[iq] = np.cos(a)
            qT[iq + 1] = np.sin(a)
        return q

    def kernel(self) -> _Kernel | None:
        """The compiled lm/dls for this chain (None without numba or for a chain it does not
        model), built on first use."""
        if self._kernel is False:
            mod = _numba_module()
            chain = _ChainKinematics.build(self) if mod is not None else None
            self._kernel = None if chain is None else _Kernel(self, mod, chain)
        return self._kernel  # type: ignore[return-value]

    def seed_table(self) -> tuple[np.ndarray, np.ndarray]:
        """The restart seeds: (_SEEDS, dof) configurations uniform within the limits (as
        :func:`_random_starts`, from the fixed stream _SEED_STREAM) and (_SEEDS, 12) the frame's
        pose at each by Pinocchio, laid out as a target vector (position, transposed rotation
        row-major). Built on first use (~3 ms)."""
        if self._seeds is None:
            rng = np.random.default_rng(_SEED_STREAM)
            theta = self.sample_lower + self.sample_span * rng.random((_SEEDS, self.dof))
            H = _frame_poses(self, self.q_pin(theta), self.data)
            poses = _target_vectors(H[:, :3, 3], H[:, :3, :3])
            p = poses[:, :3]
            spread = float(((p - p.mean(0)) ** 2).sum(1).max())
            self._seeds = (theta, poses, spread if spread > 0 else 1.0, poses.T.copy())
        return self._seeds[0], self._seeds[1]

    def seed_poses_T(self) -> np.ndarray:
        """(12, _SEEDS): :meth:`seed_table`'s poses, a seed a column (the kernel's layout)."""
        self.seed_table()
        return self._seeds[3]  # type: ignore[index]

    def seed_weights(self, task: dict) -> np.ndarray | None:
        """(12,) weights of the squared differences between a seed's pose vector and a target
        vector (see _SEED_ROTATION_WEIGHT), or None when the task has no row they measure
        (then every restart is random)."""
        axes = task["axes"]
        if axes not in self._seed_w:
            self.seed_table()
            w = np.zeros(12)
            w[task["pos_index"]] = 1.0
            if len(task["rot_rows"]) == 3:
                w[3:] = _SEED_ROTATION_WEIGHT * self._seeds[2]  # type: ignore[index]
            self._seed_w[axes] = w if w.any() else None
        return self._seed_w[axes]

    def nearest_seeds(
        self, task: dict, targets: np.ndarray, kernel: _Kernel | None = None
    ) -> np.ndarray:
        """(n, K) rows of the seed table nearest each target vector of targets (n, 12),
        nearest first, K = _SEED_RESTARTS; (n, 0) when :meth:`seed_weights` is None. With a
        ``kernel``, its compiled ranking (``_ik_numba.nearest_seeds``, ~1 us a target against
        numpy's ~15 us; the two agree but for rounding, tested)."""
        w = self.seed_weights(task)
        targets = np.atleast_2d(targets)
        if w is None:
            return np.empty((len(targets), 0), dtype=np.int64)
        _, poses = self.seed_table()
        K = _SEED_RESTARTS
        if kernel is not None:
            P = self.seed_poses_T()
            return np.array([kernel.mod.nearest_seeds(P, w, t, K) for t in targets])
        cols = np.flatnonzero(w)
        out = np.empty((len(targets), K), dtype=np.int64)
        for a in range(0, len(targets), 64):  # (64, _SEEDS, 12) at most at a time
            diff = poses[None, :, cols] - targets[a : a + 64, None, cols]
            d = (diff * diff) @ w[cols]  # (n, _SEEDS)
            part = np.argpartition(d, K - 1, axis=1)[:, :K]
            order = np.argsort(np.take_along_axis(d, part, 1), axis=1, kind="stable")
            out[a : a + 64] = np.take_along_axis(part, order, 1)
        return out

    def seed_starts(self, rows: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Seeds ``rows`` (n,) as starts (n, dof): their joints that move the frame, theta's
        (n, dof) for the others."""
        out = np.array(theta, dtype=float)
        sup = self.support
        out[:, sup] = self.seed_table()[0][rows][:, sup]
        return out

    def task(self, axes: tuple[str, ...]) -> dict:
        """What a task's axes imply (row indices, flags), cached per axes."""
        info = self._tasks.get(axes)
        if info is None:
            rows = np.array([AXES.index(a) for a in axes], dtype=np.int64)
            pos_rows = [int(i) for i in rows if i < 3]
            rot_rows = [int(i) for i in rows if i >= 3]
            info = {
                "axes": axes,
                "rows": rows,
                "pos_rows": pos_rows,
                "rot_rows": rot_rows,
                "pos_index": np.array(pos_rows, dtype=int),
                "rot_index": np.array(rot_rows, dtype=int) - 3,
                "m": len(axes),
                "full": axes == AXES,
                "pos_only": not rot_rows,
                "has_pos": bool(pos_rows),
                "has_rot": bool(rot_rows),
            }
            self._tasks[axes] = info
        return info

    def problem_dict(self, axes: tuple[str, ...]) -> dict:
        """The attributes a :class:`_Problem` on these axes starts from (this object's and the
        task's), merged once per axes."""
        merged = self._merged.get(axes)
        if merged is None:
            merged = {**self.__dict__, **self.task(axes)}
            merged.pop("_merged")
            self._merged[axes] = merged
        return merged

    @property
    def robot(self) -> Robot:
        robot = self._robot_ref()
        if robot is None:  # pragma: no cover - callers hold the robot
            raise RuntimeError("the robot of this IK cache entry is gone")
        return robot


_STATIC_CACHE: dict[tuple[int, int], tuple[weakref.ref, _Static]] = {}


def _static(robot: Robot, frame: str | None) -> _Static:
    fid = robot.frame_id(frame)
    key = (id(robot), fid)
    hit = _STATIC_CACHE.get(key)
    if hit is not None and hit[0]() is robot:
        return hit[1]
    st = _Static(robot, fid)
    _STATIC_CACHE[key] = (weakref.ref(robot), st)
    weakref.finalize(robot, _STATIC_CACHE.pop, key, None).atexit = False
    return st


def _random_starts(
    st: _Static, rng: _LazyRng, n: int, base: np.ndarray | None = None
) -> np.ndarray:
    """(n, dof) uniform within the limits: ``Robot.random_configurations(n, rng)``, the same
    numbers (tested) without its loop over the joints, except that the joints which do not
    move the frame keep their value in ``base`` ((dof,) or (n, dof); default zero)."""
    out = st.sample_lower + st.sample_span * rng.get().random((n, st.dof))
    if not st.all_support:
        c = st.fixed_columns
        out[:, c] = 0.0 if base is None else np.asarray(base)[..., c]
    return out


class _Problem:
    """Robot + frame + task axes + target; evaluates f(theta) and df/dtheta quickly.

    Works in user joint positions theta (dof,). For revolute, continuous and prismatic joints a
    user coordinate is also the tangent coordinate, so ``theta - h`` is a valid step and the user
    Jacobian is ``J_pin @ velocity_map``.
    """

    def __init__(self, robot: Robot, frame: str | None, axes: tuple[str, ...], target: pin.SE3):
        self._setup(_static(robot, frame), axes, target)

    @classmethod
    def for_target(
        cls, st: _Static, axes: tuple[str, ...], position: np.ndarray, rotation: np.ndarray
    ) -> _Problem:
        prob = cls.__new__(cls)
        prob._setup(st, axes, pin.SE3(np.array(rotation), np.array(position)))
        return prob

    def _setup(self, st: _Static, axes: tuple[str, ...], target: pin.SE3) -> None:
        self.__dict__.update(st.problem_dict(axes))  # shared, read-only arrays
        self.st = st
        self.kernel: _Kernel | None = None  # set by the caller that wants the compiled loop
        self.kvec: np.ndarray | None = None  # the kernel's target and settings, see _Kernel
        self.kvec_key: tuple | None = None
        vec = np.empty(12)  # _target_vectors' layout, for one target without its overhead
        vec[:3] = target.translation
        vec[3:].reshape(3, 3)[:] = target.rotation.T
        self.target_vec = vec
        self.p_target = vec[:3]
        self.R_target_T = vec[3:].reshape(3, 3)

    def evaluate(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """-> (f (m,), df/dtheta (m, dof)) at theta, see the module docstring."""
        J = pin.computeFrameJacobian(
            self.model, self.data, self.st.q_pin(theta), self.fid, pin.LOCAL_WORLD_ALIGNED
        )  # (6, nv); also places the frame in data.oMf
        if J.ndim == 1:  # Pinocchio returns (6,) when nv == 1
            J = J.reshape(6, 1)
        if self.M is not None:
            J = J @ self.M
        oMf = self.data.oMf[self.fid]
        if self.pos_only:
            e = oMf.translation - self.p_target
            if self.m == 3:
                return e, J[:3]
            return e[self.rows], J[self.rows]
        Re = oMf.rotation @ self.R_target_T
        e = np.empty(6)
        e[:3] = oMf.translation - self.p_target
        e[3:] = pin.log3(Re)
        J[3:] = (pin.Jlog3(Re) @ Re.T) @ J[3:]  # Jl^-1(f_rot) omega
        if self.full:
            return e, J
        return e[self.rows], J[self.rows]

    def clip(self, theta: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(theta, self.lower), self.upper)

    def inside(self, q: np.ndarray) -> bool:
        """Whether q (dof,) is within the joint limits."""
        ql = q.tolist()
        return all(map(operator.le, self.lower_list, ql)) and all(
            map(operator.le, ql, self.upper_list)
        )

    def tidy(self, theta: np.ndarray) -> np.ndarray:
        """Same pose, tidier numbers: continuous joints wrapped to [-pi, pi), revolute joints
        outside their limits shifted by a multiple of 2 pi into them when one fits."""
        q = np.array(theta, dtype=float)
        if self.has_continuous:
            c = self.continuous
            q[c] = (q[c] + math.pi) % (2 * math.pi) - math.pi
        if self.has_revolute:  # Python floats: a numpy scalar per joint costs more than this
            ql = q.tolist()
            lower, upper = self.lower_list, self.upper_list
            moved = False
            for i in self.revolute_list:
                x = ql[i]
                if lower[i] <= x <= upper[i]:
                    continue
                k = math.ceil((lower[i] - x) / (2 * math.pi))
                shifted = x + 2 * math.pi * k
                if shifted <= upper[i]:
                    ql[i] = shifted
                elif self.wraps_list[i]:  # a range of 2 pi less rounding: the same angle, clipped
                    ql[i] = min(max(shifted - 2 * math.pi, lower[i]), upper[i])
                else:
                    continue
                moved = True
            if moved:
                q = np.array(ql)
        return q

    def local_minimum(self, theta: np.ndarray) -> bool:
        """Whether theta (dof,) is a local minimum of |f| at a non-zero error, to first order:
        the gradient ``J^T f`` (of joints that a limit does not hold) is at most
        ``_MINIMUM_GRADIENT`` x ``|J| |f|`` (f is nearly orthogonal to every direction the
        frame can move in)."""
        f, J = self.evaluate(theta)
        nf = math.sqrt(f.dot(f))
        if nf == 0.0:
            return False
        g = J.T.dot(f)  # theta - g is downhill
        if self.has_clipped:
            held = ((theta <= self.clip_lower) & (g > 0)) | ((theta >= self.clip_upper) & (g < 0))
            g = np.where(held, 0.0, g)
        size = float(np.linalg.norm(J, 2))
        return bool(np.linalg.norm(g) <= _MINIMUM_GRADIENT * size * nf)

    def verify(
        self, q: np.ndarray, position_tolerance: float, orientation_tolerance: float
    ) -> tuple[bool, float | None, float | None, bool]:
        """The independent check: a fresh Pinocchio forward kinematics of ``q``
        (``forwardKinematics`` and ``updateFramePlacement`` in a ``pin.Data`` that no solver
        uses; ``q`` mapped as :meth:`Robot.to_pinocchio` maps it, tested equal).

        Returns:
            (success, position error [m] or None, orientation error [rad] or None, within
            limits).
        """
        pin.forwardKinematics(self.model, self.check_data, self.st.q_pin(q))
        T = pin.updateFramePlacement(self.model, self.check_data, self.fid)
        pe = oe = None
        if self.has_pos:
            dp = T.translation - self.p_target
            if len(self.pos_rows) < 3:
                dp = dp[self.pos_index]
            pe = math.sqrt(dp.dot(dp))
        if self.has_rot:
            dr = pin.log3(T.rotation.dot(self.R_target_T))
            if len(self.rot_rows) < 3:
                dr = dr[self.rot_index]
            oe = math.sqrt(dr.dot(dr))
        inside = self.inside(q)
        ok = (
            inside
            and (pe is None or pe <= position_tolerance)
            and (oe is None or oe <= orientation_tolerance)
        )
        return bool(ok), pe, oe, inside


# --------------------------------------------------------------------------------------------
# The compiled kernel (numba), when installed


_NUMBA: Any = None  # robojac._ik_numba once imported, False when numba is missing or disabled
# kinematics="auto" loads the kernel once the process has asked for this many targets: loading
# numba and the cached machine code takes ~0.5 s (a first compilation on a machine ~15 s), the
# price of ~1000 solves in the Pinocchio loop, too much for one `robojac ik` command
_AUTO_AFTER = 100
_auto_targets = 0


def _auto_kernel(st: _Static, targets: int) -> _Kernel | None:
    """The kernel ``kinematics="auto"`` uses for ``targets`` more targets, or None."""
    global _auto_targets
    if _NUMBA is None:
        _auto_targets += targets
        if _auto_targets < _AUTO_AFTER:
            return None
    return st.kernel()


def _numba_module() -> Any:
    """robojac._ik_numba, or None when numba is not importable or ``ROBOJAC_NUMBA=0``."""
    global _NUMBA
    if _NUMBA is None:
        _NUMBA = False
        if os.environ.get("ROBOJAC_NUMBA", "1") != "0":
            try:
                from robojac import _ik_numba

                _NUMBA = _ik_numba
            except ImportError:
                pass
    return _NUMBA or None


class _Kernel:
    """The compiled lm/dls of :mod:`robojac._ik_numba` for one (robot, frame): the chain, the
    limits and the solver's constants packed into one array, and a workspace."""

    name = "numba"

    def __init__(self, st: _Static, mod: Any, chain: _ChainKinematics):
        self.mod = mod
        self.n = len(chain.steps)
        limits = np.vstack([st.lower, st.upper, st.clip_lower, st.clip_upper])
        self.mf = mod.pack_model(
            chain.steps, chain.R_frame, chain.t_frame, limits, st.has_clipped,
            (_LAM0, _LAMBDA_MAX, _PLATEAU_WINDOW, _PLATEAU_FACTOR, _LAM_DOWN),
        )  # fmt: skip
        self.ws = np.empty(mod.workspace_shape(self.n, st.dof, 6, _PLATEAU_WINDOW))
        self._cfgs: dict[tuple, np.ndarray] = {}

    def cfg(self, task: dict, lm: bool, tol: float, accept: float) -> np.ndarray:
        """The kernel's settings: tol, accept, lm, has rotation rows, m, the task rows."""
        key = (task["axes"], lm, tol, accept)
        cfg = self._cfgs.get(key)
        if cfg is None:
            head = [tol, accept, float(lm), float(task["has_rot"]), task["m"]]
            cfg = self._cfgs[key] = np.array(head + task["rows"].tolist(), dtype=float)
        return cfg

    def kvec(self, prob: _Problem, lm: bool, tol: float, accept: float) -> np.ndarray:
        """Target and settings of one problem for :func:`robojac._ik_numba.descend` (kept on
        the problem: every start of a solve shares them)."""
        key = (lm, tol, accept)
        if prob.kvec_key != key:
            cfg = self.cfg(prob.__dict__, lm, tol, accept)
            kv = np.empty(12 + len(cfg))
            kv[:12] = prob.target_vec
            kv[12:] = cfg
            prob.kvec, prob.kvec_key = kv, key
        return prob.kvec

    def descend_many(
        self,
        task: dict,
        thetas: np.ndarray,
        targets: np.ndarray,
        budgets: np.ndarray,
        *,
        lm: bool,
        tol: float,
        accept: float,
        plateau: bool,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One start for each target (in parallel threads): thetas (n, dof), targets (n, 12),
        budgets (n,) -> (theta (n, dof), |f| (n,), iterations (n,), reason codes (n,))."""
        out = np.array(thetas, dtype=float, order="C")
        err, its, codes = self.mod.descend_many(
            out, np.ascontiguousarray(targets), np.ascontiguousarray(budgets, dtype=np.int64),
            self.cfg(task, lm, tol, accept), self.mf, plateau,
        )  # fmt: skip
        return out, err, its, codes


_KERNEL_REASONS = ("converged", "stalled", "budget")


# --------------------------------------------------------------------------------------------
# One start of lm / dls


class _Attempt(NamedTuple):
    theta: np.ndarray
    error: float  # |f| at theta
    iterations: int
    reason: str  # converged | stalled | budget | time (newton: singular | diverged too)


def _descend(
    prob: _Problem,
    theta: np.ndarray,
    *,
    method: str,
    tol: float,
    budget: int,
    deadline: float | None,
    accept: float,
    trace: list[TraceStep] | None,
    first_iteration: int,
    plateau: bool = True,
    cap: int | None = None,
    start: int = 0,
) -> _Attempt:
    """Run lm or dls from ``theta`` (already within limits) until converged or stalled.

    ``accept``: an error norm below which a stall counts as converged (the numerical floor of a
    singular root lies between ``tol`` and the user's tolerances). ``plateau=False`` keeps going
    while the error still falls at all (to polish a best effort at a non-zero minimum). After
    ``cap`` iterations (None: ``budget``) the start ends (reason ``"budget"``) unless it is still
    heading for zero (:func:`_heading_to_zero`), as near a singular root, where the error falls
    steadily but slowly; then it may run on to ``budget``.

    Without a trace, the compiled kernel ``prob.kernel`` (when set) runs the same loop; it
    cannot read the clock, so ``deadline`` is then checked before the start only.
    """
    if prob.kernel is not None and trace is None:
        late = deadline is not None and time.perf_counter() > deadline
        k = prob.kernel
        out = np.array(theta, dtype=float)  # the start in, the end point out
        err, its, code = k.mod.descend(
            out, k.kvec(prob, method == "lm", float(tol), float(accept)), k.mf, k.ws,
            0 if late else int(budget), int(budget if cap is None else cap), plateau,
        )  # fmt: skip
        reason = _KERNEL_REASONS[code]
        return _Attempt(out, err, its, "time" if late and reason != "converged" else reason)
    lower, upper = prob.lower, prob.upper
    has_clipped = prob.has_clipped
    clip_lo, clip_hi = prob.clip_lower, prob.clip_upper
    evaluate = prob.evaluate
    llt = eigenpy.LLT
    eye = np.eye(prob.m)
    one_row = prob.m == 1
    lm = method == "lm"
    f, J = evaluate(theta)
    E = f.dot(f)
    tol2 = tol * tol
    accept2 = accept * accept
    lam = -1.0
    lam_scale = 1.0
    nu = 2.0
    slow = rejected = since_best = 0
    best_E, best_theta = E, theta
    history = [E]  # E before each iteration, to notice a plateau
    it = 0
    reason = "budget"
    cap_ = budget if cap is None else cap
    while it < budget:
        if tol2 >= E:
            reason = "converged"
            break
        if deadline is not None and time.perf_counter() > deadline:
            reason = "time"
            break
        JT = J.T
        A = J.dot(JT)  # (m, m)
        if lam < 0:
            lam_scale = max(float(A.diagonal().max()), 1e-12)
            lam = _LAM0 * lam_scale
        damping = lam if lm else E + 1e-4 * lam_scale
        A += damping * eye
        y = llt(A).solve(f)
        if one_row:  # eigenpy returns a (1, 1) matrix for a vector of one entry
            y = y.reshape(1)
        h = JT.dot(y)  # the step (J^T J + damping I)^-1 J^T f: theta_new = theta - h
        new = theta - h
        exact = True  # h is the undistorted damped step
        if has_clipped:
            blocked = (new < clip_lo) | (new > clip_hi)
            if np.count_nonzero(blocked):
                # freeze the joints the step pushes through a limit; re-solve for the others
                frozen = blocked & ((theta <= lower) | (theta >= upper))
                if np.count_nonzero(frozen):
                    Jf = J.copy()
                    Jf[:, frozen] = 0.0
                    A = Jf.dot(Jf.T)
                    A += damping * eye
                    new = theta - Jf.T.dot(llt(A).solve(f).reshape(prob.m))
                new = np.minimum(np.maximum(new, clip_lo), clip_hi)
                h = theta - new
                exact = False
        # full-turn joints are not clipped: their angle is brought back into the limits (the
        # same pose) when the answer is tidied
        it += 1
        f_new, J_new = evaluate(new)
        E_new = f_new.dot(f_new)
        if lm:
            # the linear model's residual f - J h; for the undistorted step J J^T y = A y -
            # damping y, so it is damping * y
            if exact:
                predicted = E - damping * damping * y.dot(y)
            else:
                r = f - J.dot(h)
                predicted = E - r.dot(r)
            if E_new < E and predicted > 0:
                rho = (E - E_new) / predicted
                lam *= max(_LAM_DOWN, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                slow = slow + 1 if E - E_new < 1e-9 * E else 0
                rejected = 0
                accepted = True
            else:
                lam *= nu
                nu *= 2.0
                rejected += 1
                accepted = False
        else:
            accepted = True
        if trace is not None:
            trace.append(
                TraceStep(
                    first_iteration + it - 1,
                    theta.copy(),
                    f.copy(),
                    h if accepted else np.zeros(prob.dof),
                    J.copy(),
                    start,
                    not plateau,
                )
            )
        if accepted:
            floor = E_new <= accept2 and E_new > 0.25 * E
            theta, f, J, E = new, f_new, J_new, E_new
            if floor:
                reason = "converged"  # below the acceptance floor and no longer quadratic
                break
        history.append(E)
        if (
            plateau
            and it >= _PLATEAU_WINDOW
            and _PLATEAU_FACTOR * history[it - _PLATEAU_WINDOW] < E
            and not _heading_to_zero(history, it)
        ):
            reason = "stalled"  # a plateau: a local minimum, often against a joint limit
            break
        if lm:
            if lam > _LAMBDA_MAX * lam_scale or slow >= 3 or rejected >= 6:
                reason = "stalled"
                break
        elif best_E * (1 - 1e-9) > E:
            best_E, best_theta, since_best = E, theta, 0
        else:
            since_best += 1
            if since_best >= 10:
                reason = "stalled"
                break
        if it >= cap_ and not _heading_to_zero(history, it):
            break  # reason "budget": this start has had its share
    if reason == "budget" and tol2 >= E:
        reason = "converged"
    if trace is not None:  # the last iterate (dls may then return an earlier, better one)
        row = TraceStep(
            first_iteration + it, theta.copy(), f.copy(), None, J.copy(), start, not plateau
        )
        trace.append(row)
    if not lm and best_E < E:
        theta, E = best_theta, best_E
    if reason == "stalled" and accept2 >= E:
        reason = "converged"
    return _Attempt(theta, math.sqrt(E), it, reason)


def _heading_to_zero(history: list[float], it: int) -> bool:
    """Whether ``|f|^2`` (``history[j]`` after iteration j) still heads for zero: over the last
    two plateau windows it fell (by more than rounding, 1e-9 of it), and the geometric
    extrapolation of that fall (decrements d1, then d2 < d1: what remains to fall is
    d2^2 / (d1 - d2)) takes off at least a quarter of the current value. Near a singular root
    the error falls like a power of the iteration count (slowly, but towards zero: the
    extrapolation takes off a large part); towards a non-zero minimum it falls geometrically
    onto that minimum and the rule lets go once within a third of it. The same rule runs in
    :mod:`robojac._ik_numba` and :func:`_batch_descend`."""
    w = _PLATEAU_WINDOW
    if it < 2 * w:
        return False
    E = history[it]
    d1 = history[it - 2 * w] - history[it - w]
    d2 = history[it - w] - E
    return d2 > 1e-9 * E and (d2 >= d1 or d2 * d2 >= 0.25 * E * (d1 - d2))


# --------------------------------------------------------------------------------------------
# The chapter's Newton-Raphson


def _newton(
    prob: _Problem,
    theta: np.ndarray,
    *,
    tol: float,
    budget: int,
    deadline: float | None,
    trace: list[TraceStep] | None,
    first_iteration: int = 0,
    start: int = 0,
) -> _Attempt:
    """-> (theta, |f| at theta (inf when theta is not finite), iterations, reason) with reason
    converged | singular | diverged | budget | time."""
    it = 0
    while True:
        f, J = prob.evaluate(theta)  # every exit below leaves f = f(theta)
        error = float(np.linalg.norm(f))
        if error <= tol:
            reason = "converged"
            break
        if it >= budget:
            reason = "budget"
            break
        if deadline is not None and time.perf_counter() > deadline:
            reason = "time"
            break
        try:
            singular = np.linalg.cond(J) > _SINGULAR_COND
            h = None if singular else np.linalg.solve(J, f)  # Gauss elimination, never J^-1
        except np.linalg.LinAlgError:
            h = None
        if h is None or not np.all(np.isfinite(h)):
            reason = "singular"
            break
        if trace is not None:
            row = TraceStep(first_iteration + it, theta.copy(), f.copy(), h.copy(), J.copy(), start)
            trace.append(row)
        new = theta - h
        it += 1
        if not np.all(np.isfinite(new)) or np.abs(new).max() > 1e12:
            reason = "diverged"
            break
        theta = new
    if trace is not None:
        trace.append(TraceStep(first_iteration + it, theta.copy(), f.copy(), None, J.copy(), start))
    return _Attempt(theta, error if np.all(np.isfinite(theta)) else math.inf, it, reason)


# --------------------------------------------------------------------------------------------
# solve_ik


def solve_ik(
    robot: Robot,
    target: pin.SE3 | np.ndarray | Sequence[float],
    *,
    frame: str | None = None,
    method: Method = "lm",
    q0: JointPositions | None = None,
    axes: str | Sequence[str] | None = None,
    tol: float = 1e-10,
    max_iterations: int | None = None,
    max_time: float | None = None,
    restarts: int = 50,
    seed: int | None = 0,
    trace: bool = False,
    all_solutions: bool = False,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    kinematics: Literal["auto", "numba", "pinocchio"] = "auto",
) -> IKResult:
    """Joint positions that place ``frame`` at ``target``.

    Args:
        robot: the robot (revolute, continuous and prismatic joints; mimic joints follow their
            leaders).
        target: a ``pin.SE3``, a (4, 4) homogeneous matrix, or a (3,) position [m] (then the
            task is position only); see :func:`target_pose` to build one from rpy/quaternion.
        frame: the frame to place; default ``robot.tool_frame``.
        method: ``"lm"`` (default), ``"dls"`` or ``"newton"`` (see the module docstring).
        q0: (dof,) start [rad or m] or a dict keyed by joint name; default the zero
            configuration. lm/dls clip it into the limits; newton starts exactly there.
        axes: task axes, a subset of ``x y z rx ry rz`` (``"x,y,rz"`` or a sequence); default
            all six, or ``x y z`` for a position-only target.
        tol: the solver stops when the task residual norm |f| <= ``tol`` [mixed m, rad].
        max_iterations: iteration budget over all starts; default 100 for newton, else
            50 per start.
        max_time: wall-clock budget of the solver [s]; None for none. The independent check
            of the answer afterwards (one forward kinematics) is not counted.
        restarts: lm/dls: restarts allowed when a start stalls: the first three from the
            configurations of a fixed table whose frame poses are nearest the target (when
            the task has a position axis or all three rotation axes), then random ones (with
            ``all_solutions``: the number of extra starts, all random, all of which are run).
        seed: seed of the random restarts (None: fresh entropy).
        trace: record every iterate (``result.trace``).
        all_solutions: run every start to its end and return the distinct solutions in
            ``result.solutions`` (only the joints that move the frame compared, angles of
            continuous joints and of revolute joints whose range spans a full turn modulo
            2 pi, so each posture counts once).
        position_tolerance: success threshold on the position error [m].
        orientation_tolerance: success threshold on the orientation error [rad].
        kinematics: how lm/dls evaluate f and df/dtheta. ``"numba"``: the whole loop of a
            start compiled by numba (``robojac._ik_numba``; the frame's chain built from
            Pinocchio's joint placements; ``max_time`` is then checked between starts);
            ``"pinocchio"``: a Python loop over Pinocchio's ``computeFrameJacobian``; ``"auto"``
            (default): numba when it is installed, the chain is modelled, no ``trace`` is
            asked for and the process has asked for 100 targets (loading numba costs ~0.5 s,
            which a single solve should not pay), else Pinocchio. newton always runs the
            Python loop. Either way the answer is checked by Pinocchio.

    Returns:
        An :class:`IKResult`; an unreachable target gives ``success=False`` with the best
        effort, never an exception.

    Raises:
        InvalidArgument: unknown method or axes, a non-square task for newton, bad target,
            unsupported joint types, bad budgets.
        InvalidConfiguration: a ``q0`` of the wrong size or with unknown joint names.
    """
    method = _check_method(method)
    pose, has_rotation = _as_target(target)
    if axes is None:  # a planar mechanism and a target in its plane: the planar task
        axes = default_ik_axes(robot, frame, pose.translation, pose.rotation, has_rotation)
    task_axes = parse_axes(axes, has_rotation=has_rotation)
    prob = _Problem(robot, frame, task_axes, pose)
    if method == "newton" and prob.m != prob.dof:
        square = (
            f"newton needs a square task, as many task axes as degrees of freedom: robot "
            f"{robot.name!r} has {prob.dof} but the task has {prob.m} axes "
            f"({', '.join(task_axes)}); "
        )
        if prob.dof > len(AXES):
            raise InvalidArgument(
                square + f"a task has at most {len(AXES)} axes, so use method 'lm' or 'dls' "
                "for a redundant robot"
            )
        hint = square_ik_axes(robot, frame, has_rotation=has_rotation)
        rotated = None if has_rotation else square_ik_axes(robot, frame, has_rotation=True)
        raise InvalidArgument(
            square
            + (f"axes {hint} (--axes {hint}) would make it square; " if hint else "")
            + (
                f"axes {rotated} with a target rotation would make it square; "
                if rotated and not hint
                else ""
            )
            + (f"choose {prob.dof} of x,y,z,rx,ry,rz " if not (hint or rotated) else "")
            + "or use method 'lm' or 'dls'"
        )
    _check_budgets(
        tol, max_iterations, max_time, restarts, position_tolerance, orientation_tolerance
    )
    prob.kernel = _single_kernel(prob.st, kinematics, method, trace)
    if (
        type(q0) is np.ndarray
        and q0.shape == (prob.dof,)
        and q0.dtype == np.float64
        and math.isfinite(q0.sum())  # NaN and inf propagate; an overflow takes the long way
    ):
        start = q0.copy()
    else:
        start = robot.as_array(robot.neutral() if q0 is None else q0)
    deadline = None if max_time is None else time.perf_counter() + max_time
    rng = _LazyRng(seed)
    accept = min(position_tolerance, orientation_tolerance) * 1e-2
    rows: list[TraceStep] | None = [] if trace else None
    if all_solutions:
        return _all_solutions(
            prob, start, method, tol, max_iterations, deadline, restarts, rng, rows, accept,
            position_tolerance, orientation_tolerance,
        )  # fmt: skip

    if method == "newton":
        budget = _NEWTON_ITERATIONS if max_iterations is None else max_iterations
        att = _newton(prob, start, tol=tol, budget=budget, deadline=deadline, trace=rows)
        theta, iterations, reason, n_restarts = att.theta, att.iterations, att.reason, 0
    else:
        budget_total = (
            _ITERATIONS_PER_START * (restarts + 1) if max_iterations is None else max_iterations
        )
        theta, iterations, n_restarts, reason = _with_restarts(
            prob, prob.clip(start), method=method, tol=tol, budget=budget_total,
            restarts=restarts, deadline=deadline, accept=accept, rng=rng, trace=rows,
        )  # fmt: skip
    return _finish(
        prob, method, theta, iterations, n_restarts, reason, rows,
        position_tolerance, orientation_tolerance,
    )  # fmt: skip


def _single_kernel(st: _Static, kinematics: str, method: str, trace: bool) -> _Kernel | None:
    """The compiled kernel solve_ik uses, or None for the Python loop."""
    if kinematics not in ("auto", "numba", "pinocchio"):
        raise InvalidArgument(f"kinematics must be auto, numba or pinocchio, got {kinematics!r}")
    if kinematics == "pinocchio" or (kinematics == "auto" and (trace or method == "newton")):
        return None
    if kinematics == "auto":
        return _auto_kernel(st, 1)
    if kinematics == "numba":
        if method == "newton" or trace:
            raise InvalidArgument(
                "kinematics='numba' runs lm and dls without a trace; newton and trace=True use "
                "the Python loop (kinematics='auto' or 'pinocchio')"
            )
        if _numba_module() is None:
            raise InvalidArgument(
                "kinematics='numba' needs numba (pip install numba); 'auto' falls back to "
                "Pinocchio without it"
            )
        if st.kernel() is None:
            raise InvalidArgument(
                f"the chain of frame {st.frame!r} has a joint the compiled kernel does not model"
            )
    return st.kernel()


def _with_restarts(
    prob: _Problem,
    theta: np.ndarray,
    *,
    method: str,
    tol: float,
    budget: int,
    restarts: int,
    deadline: float | None,
    accept: float,
    rng: _LazyRng,
    trace: list[TraceStep] | None,
    iterations: int = 0,
    n_restarts: int = 0,
) -> tuple[np.ndarray, int, int, str]:
    """lm / dls from ``theta``, restarting while a start stalls: from the seeds nearest the
    target (:meth:`_Static.nearest_seeds`), then from random configurations.

    ``iterations`` and ``n_restarts`` already spent count against ``budget`` and ``restarts``.

    Returns:
        (best theta, iterations, restarts, reason: converged | time | budget | unreachable).
    """
    best: _Attempt | None = None
    pending: np.ndarray | None = None
    near: np.ndarray | None = None  # the nearest seeds' rows, found at the first restart
    while True:
        att = _descend(
            prob,
            theta,
            method=method,
            tol=tol,
            budget=budget - iterations,
            deadline=deadline,
            accept=accept,
            trace=trace,
            first_iteration=iterations,
            cap=_ATTEMPT_CAP,
            start=n_restarts,
        )
        iterations += att.iterations
        if best is None or att.error < best.error:
            best, best_start = att, n_restarts
        if att.reason in ("converged", "time"):
            reason = att.reason
            break
        if iterations >= budget:
            reason = "budget"
            break
        if n_restarts >= restarts:
            reason = "unreachable"
            break
        if near is None:
            near = prob.st.nearest_seeds(prob.__dict__, prob.target_vec, prob.kernel)[0]
        if n_restarts < len(near):  # the seeds nearest the target first
            theta = prob.st.seed_starts(near[n_restarts : n_restarts + 1], theta[None])[0]
        else:
            if pending is None or not len(pending):
                pending = _random_starts(prob.st, rng, 8, theta)
            theta, pending = pending[0], pending[1:]
        n_restarts += 1
    if reason == "unreachable" and best.reason == "stalled" and iterations < budget:
        # every start stalled: polish the best one into its (non-zero) minimum
        att = _descend(
            prob,
            best.theta,
            method=method,
            tol=tol,
            budget=min(_ATTEMPT_CAP, budget - iterations),
            deadline=deadline,
            accept=accept,
            trace=trace,
            first_iteration=iterations,
            plateau=False,
            start=best_start,
        )
        iterations += att.iterations
        if att.error <= best.error:
            best = att
        if att.reason == "converged":
            reason = "converged"
    return best.theta, iterations, n_restarts, reason


_REASON_STATUS = {
    "budget": "max_iterations",
    "time": "max_time",
    "singular": "singular",
    "diverged": "diverged",
}
# "unreachable" needs evidence of a local minimum of |f| (see _Problem.local_minimum): the
# gradient J^T f, projected on the joint limits, below this fraction of |J| |f| ...
_MINIMUM_GRADIENT = 1e-3
# ... at an error this many times the success tolerance or more
_MINIMUM_ERROR = 100.0


def _failure_status(
    prob: _Problem,
    reason: str,
    q: np.ndarray,
    pe: float | None,
    oe: float | None,
    position_tolerance: float,
    orientation_tolerance: float,
) -> str:
    """The status of an answer the independent check refused."""
    if reason == "converged":
        return "check_failed"
    if reason != "unreachable":  # the solver's own reason: budget, time, singular, diverged
        return _REASON_STATUS.get(reason, reason)
    # every start ended without reaching the target: unreachable only with evidence
    large = (pe is not None and pe >= _MINIMUM_ERROR * position_tolerance) or (
        oe is not None and oe >= _MINIMUM_ERROR * orientation_tolerance
    )
    return "unreachable" if large and prob.local_minimum(q) else "stalled"


def _finish(
    prob: _Problem,
    method: str,
    theta: np.ndarray,
    iterations: int,
    n_restarts: int,
    reason: str,
    rows: list[TraceStep] | None,
    position_tolerance: float,
    orientation_tolerance: float,
    solutions: tuple[np.ndarray, ...] = (),
) -> IKResult:
    q = prob.tidy(theta)
    ok, pe, oe, inside = prob.verify(q, position_tolerance, orientation_tolerance)
    if ok:
        status = "converged"
    else:
        status = _failure_status(prob, reason, q, pe, oe, position_tolerance, orientation_tolerance)
    return IKResult(
        success=ok,
        status=status,
        q=q,
        iterations=iterations,
        restarts=n_restarts,
        position_error=pe,
        orientation_error=oe,
        within_limits=inside,
        method=method,
        frame=prob.frame,
        axes=prob.axes,
        trace=tuple(rows or ()),
        solutions=solutions,
    )


def _all_solutions(
    prob: _Problem,
    start: np.ndarray,
    method: str,
    tol: float,
    max_iterations: int | None,
    deadline: float | None,
    restarts: int,
    rng: _LazyRng,
    rows: list[TraceStep] | None,
    accept: float,
    position_tolerance: float,
    orientation_tolerance: float,
) -> IKResult:
    if method != "newton":
        start = prob.clip(start)
    starts = start[None]
    if restarts:
        starts = np.vstack([start, _random_starts(prob.st, rng, restarts, start)])
    per_start = _NEWTON_ITERATIONS if method == "newton" else _ATTEMPT_CAP
    budget_total = per_start * len(starts) if max_iterations is None else max_iterations
    found: list[np.ndarray] = []
    best_theta, best_error = None, math.inf
    iterations = 0
    reason = "unreachable"
    for k, theta0 in enumerate(starts):
        budget = min(per_start, budget_total - iterations)
        if budget <= 0:
            reason = "budget"
            break
        if deadline is not None and time.perf_counter() > deadline:
            reason = "time"
            break
        if method == "newton":
            att = _newton(
                prob, theta0, tol=tol, budget=budget, deadline=deadline, trace=rows,
                first_iteration=iterations, start=k,
            )  # fmt: skip
        else:
            att = _descend(
                prob, theta0, method=method, tol=tol, budget=budget,
                deadline=deadline, accept=accept, trace=rows, first_iteration=iterations,
                start=k,
            )  # fmt: skip
        theta, its, why, err = att.theta, att.iterations, att.reason, att.error
        iterations += its
        if err < best_error:
            best_theta, best_error = theta, err
        if why == "converged":
            q = prob.tidy(theta)
            if prob.verify(q, position_tolerance, orientation_tolerance)[0] and not any(
                _same(q, s, prob.continuous | prob.wraps, prob.support) for s in found
            ):
                found.append(q)
    if found:
        theta, reason = found[0], "converged"
    else:
        theta = best_theta if best_theta is not None else start
    return _finish(
        prob, method, theta, iterations, max(len(starts) - 1, 0), reason, rows,
        position_tolerance, orientation_tolerance, solutions=tuple(found),
    )  # fmt: skip


def _same(
    a: np.ndarray, b: np.ndarray, periodic: np.ndarray, support: np.ndarray, tol: float = 1e-5
) -> bool:
    """Whether two solutions are one posture: the joints that move the frame (``support``)
    compared, the angles of ``periodic`` joints (continuous, and revolute joints whose range
    spans a full turn) modulo 2 pi."""
    d = a - b
    d[periodic] = (d[periodic] + math.pi) % (2 * math.pi) - math.pi
    d = d[support]
    return bool(len(d) == 0 or np.abs(d).max() <= tol)


# --------------------------------------------------------------------------------------------
# Many targets at once


_AXIS_OF = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _joint_motion(jm: Any) -> tuple[str, np.ndarray, str] | None:
    """Pinocchio joint model -> (kind "R" or "P", unit axis (3,), aligned axis letter or "")."""
    name = jm.shortname()
    for prefix, kind in (("JointModelRUB", "R"), ("JointModelR", "R"), ("JointModelP", "P")):
        rest = name[len(prefix) :] if name.startswith(prefix) else None
        if rest in _AXIS_OF:
            return kind, np.array(_AXIS_OF[rest]), rest
    if name in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
        return "R", np.array(jm.extract().axis, dtype=float), ""
    if name == "JointModelPrismaticUnaligned":
        return "P", np.array(jm.extract().axis, dtype=float), ""
    return None


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (``np.cross`` spends its time on axis checks)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


class _ChainKinematics:
    """Forward kinematics and the ``local_world_aligned`` Jacobian of one frame for many
    configurations at once, in numpy, from Pinocchio's own joint placements and axes.

    ``None`` from :meth:`build` when the chain has a joint this does not model. Tested against
    Pinocchio (``tests/test_ik.py``).
    """

    name = "numpy"

    def __init__(self, st: _Static, steps: list, frame: pin.SE3):
        self.st = st
        self.steps = steps  # (kind, axis, letter, K, K2, Rp, tp, col, mul, off)
        self.R_frame = np.array(frame.rotation)
        self.t_frame = np.array(frame.translation)

    @classmethod
    def build(cls, st: _Static) -> _ChainKinematics | None:
        model = st.model
        frame = model.frames[st.fid]
        by_pin = {j.pin_id: j for j in st.robot.joints}
        by_name = {j.name: j for j in st.robot.joints}
        steps = []
        for jid in list(model.supports[frame.parentJoint])[1:]:
            motion = _joint_motion(model.joints[jid])
            if motion is None or jid not in by_pin:
                return None
            kind, axis, letter = motion
            joint = by_pin[jid]
            if joint.mimic is None:
                col, mul, off = joint.dof_index, 1.0, 0.0
            else:
                col = by_name[joint.mimic.leader].dof_index
                mul, off = joint.mimic.multiplier, joint.mimic.offset
            K = skew(axis)
            placement = model.jointPlacements[jid]
            steps.append(
                (
                    kind,
                    axis,
                    letter,
                    K,
                    K @ K,
                    np.array(placement.rotation),
                    np.array(placement.translation),
                    col,
                    mul,
                    off,
                )
            )
        return cls(st, steps, frame.placement)

    def __call__(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """theta (n, dof) -> (p (n, 3) [m], R (n, 3, 3), J (n, 6, dof) rows (v; omega))."""
        n = theta.shape[0]
        R: np.ndarray | None = None  # (n, 3, 3), C-contiguous
        p: np.ndarray | None = None  # (n, 3)
        joints = []
        for kind, axis, letter, K, K2, Rp, tp, col, mul, off in self.steps:
            if R is None:
                R = np.repeat(Rp[None], n, axis=0)
                p = np.repeat(tp[None], n, axis=0)
            else:  # stacked 3x3 products as one (3n, 3) GEMM
                p = p + (R.reshape(-1, 3) @ tp).reshape(n, 3)
                R = (R.reshape(-1, 3) @ Rp).reshape(n, 3, 3)
            q = theta[:, col] if mul == 1.0 and off == 0.0 else mul * theta[:, col] + off
            if kind == "R":
                c = np.cos(q)[:, None]
                s = np.sin(q)[:, None]
                if letter:
                    i, j, k = {"X": (1, 2, 0), "Y": (2, 0, 1), "Z": (0, 1, 2)}[letter]
                    Ri, Rj = R[:, :, i], R[:, :, j]
                    out = np.empty((n, 3, 3))
                    out[:, :, i] = c * Ri + s * Rj
                    out[:, :, j] = c * Rj - s * Ri
                    out[:, :, k] = R[:, :, k]
                    R = out
                    w = R[:, :, k]
                else:
                    RK = (R.reshape(-1, 3) @ K).reshape(n, 3, 3)
                    RK2 = (R.reshape(-1, 3) @ K2).reshape(n, 3, 3)
                    R = R + s[:, :, None] * RK + (1.0 - c)[:, :, None] * RK2
                    w = (R.reshape(-1, 3) @ axis).reshape(n, 3)
                joints.append(("R", p, w, col, mul))
            else:
                w = (R.reshape(-1, 3) @ axis).reshape(n, 3)
                p = p + w * q[:, None]
                joints.append(("P", p, w, col, mul))
        if R is None:  # the frame hangs on the universe
            R = np.zeros((n, 3, 3)) + np.eye(3)
            p = np.zeros((n, 3))
        p_frame = p + (R.reshape(-1, 3) @ self.t_frame).reshape(n, 3)
        R_frame = (R.reshape(-1, 3) @ self.R_frame).reshape(n, 3, 3)
        J = np.zeros((n, 6, self.st.dof))
        for kind, pj, w, col, mul in joints:
            if kind == "R":
                v = _cross(w, p_frame - pj)
                J[:, :3, col] += v if mul == 1.0 else mul * v
                J[:, 3:, col] += w if mul == 1.0 else mul * w
            else:
                J[:, :3, col] += w if mul == 1.0 else mul * w
        return p_frame, R_frame, J


class _LoopKinematics:
    """The same outputs as :class:`_ChainKinematics` from Pinocchio, one configuration at a
    time (for chains the numpy version does not model)."""

    name = "pinocchio"

    def __init__(self, st: _Static):
        self.st = st
        self.data = st.data  # the solvers' pin.Data, never the independent check's

    def __call__(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        st = self.st
        n = theta.shape[0]
        P = np.empty((n, 3))
        R = np.empty((n, 3, 3))
        J = np.empty((n, 6, st.dof))
        Q = st.q_pin(theta)
        for k in range(n):
            Jk = pin.computeFrameJacobian(
                st.model, self.data, Q[k], st.fid, pin.LOCAL_WORLD_ALIGNED
            ).reshape(6, -1)  # (6,) when nv == 1
            J[k] = Jk if st.M is None else Jk @ st.M
            oMf = self.data.oMf[st.fid]
            P[k] = oMf.translation
            R[k] = oMf.rotation
        return P, R, J


def _log3_batch(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (n, 3) [rad] of rotations (n, 3, 3), robust near 0 and pi."""
    tr = R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2]
    cos = np.clip(0.5 * (tr - 1.0), -1.0, 1.0)
    v = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1)
    th = np.arctan2(0.5 * np.sqrt(np.einsum("ni,ni->n", v, v)), cos)  # accurate near 0 and pi
    small = th < 1e-4
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(small, 0.5 + th * th / 12.0, th / (2.0 * np.sin(th)))
    out = k[:, None] * v
    near_pi = th > math.pi - 1e-3
    if near_pi.any():
        for i in np.flatnonzero(near_pi):
            B = 0.5 * (R[i] + R[i].T) - cos[i] * np.eye(3)  # (1 - cos) a a^T
            col = int(np.argmax(np.diag(B)))
            a = B[:, col] / math.sqrt(max(B[col, col], 1e-300))
            a /= np.linalg.norm(a)
            if a @ v[i] < 0:
                a = -a
            out[i] = th[i] * a
    return out


def _jlinv_apply(phi: np.ndarray, W: np.ndarray) -> np.ndarray:
    """``Jl^-1(phi) @ W`` for rotation vectors phi (n, 3) and angular Jacobians W (n, 3, k):
    the inverse left Jacobian of SO(3), ``I - [phi]/2 + beta [phi]^2`` with
    ``beta = 1/th^2 - 1/(2 th tan(th/2))``, ``[phi]^2 = phi phi^T - th^2 I``."""
    th2 = np.einsum("ni,ni->n", phi, phi)
    th = np.sqrt(th2)
    small = th < 1e-4
    with np.errstate(divide="ignore", invalid="ignore"):
        beta = np.where(
            small, 1.0 / 12.0 + th2 / 720.0, 1.0 / th2 - 1.0 / (2.0 * th * np.tan(0.5 * th))
        )
    x, y, z = phi[:, 0, None], phi[:, 1, None], phi[:, 2, None]
    Wx, Wy, Wz = W[:, 0], W[:, 1], W[:, 2]
    dot = x * Wx + y * Wy + z * Wz  # phi . W  (n, k)
    b = beta[:, None]
    out = np.empty_like(W)
    out[:, 0] = Wx - 0.5 * (y * Wz - z * Wy) + b * (x * dot - th2[:, None] * Wx)
    out[:, 1] = Wy - 0.5 * (z * Wx - x * Wz) + b * (y * dot - th2[:, None] * Wy)
    out[:, 2] = Wz - 0.5 * (x * Wy - y * Wx) + b * (z * dot - th2[:, None] * Wz)
    return out


class _BatchTask:
    """f and df/dtheta for many targets (see the module docstring for the definition)."""

    def __init__(self, kin: Any, task: dict, P: np.ndarray, RT: np.ndarray):
        self.kin = kin
        self.info = task
        self.axes = task["axes"]
        self.rows = task["rows"]
        self.pos_only = task["pos_only"]
        self.full = task["full"]
        self.P = P  # (N, 3) target positions
        self.RT = RT  # (N, 3, 3) transposed target rotations

    def target_vecs(self, idx: np.ndarray) -> np.ndarray:
        """(n, 12) :func:`_target_vectors` of targets idx."""
        return _target_vectors(self.P[idx], np.transpose(self.RT[idx], (0, 2, 1)))

    def __call__(self, idx: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, R, J = self.kin(theta)
        n = len(idx)
        if self.pos_only:
            e = p - self.P[idx]
        else:
            Re = R @ self.RT[idx]
            e = np.empty((n, 6))
            e[:, :3] = p - self.P[idx]
            e[:, 3:] = _log3_batch(Re)
            J[:, 3:] = _jlinv_apply(e[:, 3:], J[:, 3:])
        if self.full:
            return e, J
        if self.pos_only and len(self.rows) == 3:
            return e, J[:, :3]
        return e[:, self.rows], J[:, self.rows]


def _target_vectors(P: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(n, 12) target vectors of positions P (n, 3) and rotations R (n, 3, 3): the position,
    then R^T row-major (the kernel's layout of a target, and of the seed table's poses;
    ``_Problem`` writes its one vector in place)."""
    out = np.empty((len(P), 12))
    out[:, :3] = P
    out[:, 3:] = np.transpose(R, (0, 2, 1)).reshape(len(P), 9)
    return out


def _frame_poses(st: _Static, Qp: np.ndarray, data: Any) -> np.ndarray:
    """(n, 4, 4) Pinocchio's placement of the frame at configurations Qp (n, nq), computed in
    ``data``: ``forwardKinematics`` and ``updateFramePlacement`` row by row."""
    model, fid = st.model, st.fid
    H = np.empty((len(Qp), 4, 4))
    fk, place = pin.forwardKinematics, pin.updateFramePlacement
    for k in range(len(Qp)):
        fk(model, data, Qp[k])
        H[k] = place(model, data, fid).homogeneous  # one conversion per pose
    return H


def _as_targets(targets: Any) -> tuple[np.ndarray, np.ndarray, bool]:
    """-> (positions (N, 3), rotations (N, 3, 3), whether rotations were given)."""
    arr = targets if isinstance(targets, np.ndarray) else None
    if (
        arr is None
        and isinstance(targets, Sequence)
        and targets
        and all(isinstance(T, pin.SE3) for T in targets)
    ):
        H = np.array([T.homogeneous for T in targets])  # one conversion per pose
        R = np.ascontiguousarray(H[:, :3, :3])
        ok = np.all(np.isfinite(H), axis=(1, 2))
        ok[ok] = _rotations_ok(R[ok])
        if not ok.all():
            raise InvalidArgument(
                f"targets: pose {int(np.flatnonzero(~ok)[0])} (a pinocchio.SE3) does not hold a "
                "finite position and a rotation matrix"
            )
        return np.ascontiguousarray(H[:, :3, 3]), R, True
    if arr is None:
        try:
            arr = np.array(targets, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgument(
                "targets must be N poses (pinocchio.SE3 or (4, 4)) or N positions (3,), "
                "or an (N, 4, 4) or (N, 3) array"
            ) from None
    arr = np.asarray(arr, dtype=float)
    if arr.ndim == 2 and arr.shape[1] == 3 and len(arr):
        if not np.all(np.isfinite(arr)):
            raise InvalidArgument("targets: positions must be finite")
        return arr.copy(), np.repeat(np.eye(3)[None], len(arr), axis=0), False
    if arr.ndim == 3 and arr.shape[1:] == (4, 4) and len(arr):
        if not np.all(np.isfinite(arr)):
            raise InvalidArgument("targets: poses must be finite")
        R = arr[:, :3, :3]
        bad = ~_rotations_ok(R)
        if bad.any():
            raise InvalidArgument(
                f"targets: pose {int(np.flatnonzero(bad)[0])} does not hold a rotation matrix"
            )
        return arr[:, :3, 3].copy(), R.copy(), True
    raise InvalidArgument(
        f"targets: expected (N, 4, 4) poses or (N, 3) positions with N >= 1, got shape {arr.shape}"
    )


def solve_ik_batch(
    robot: Robot,
    targets: Any,
    *,
    frame: str | None = None,
    method: Method = "lm",
    q0: np.ndarray | Sequence[float] | None = None,
    axes: str | Sequence[str] | None = None,
    tol: float = 1e-10,
    max_iterations: int | None = None,
    max_time: float | None = None,
    restarts: int = 50,
    seed: int | None = 0,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    kinematics: Literal["auto", "numba", "numpy", "pinocchio"] = "auto",
) -> IKBatchResult:
    """Solve many targets at once: :func:`solve_ik`'s ``lm``/``dls`` with the linear algebra
    vectorised across targets.

    With numba installed (``kinematics="numba"``, the default then), every start of every
    target runs :func:`solve_ik`'s compiled loop, the targets spread over threads; rounds of
    starts follow one another until each target has converged or spent its restarts.
    Otherwise every iteration evaluates the kinematics of all unfinished targets in one call — a
    vectorised numpy forward kinematics of the frame's chain built from Pinocchio's joint
    placements (``kinematics="numpy"``, the default when the chain allows it), or a loop over
    Pinocchio (``"pinocchio"``) — then forms the stacked (n, m, m) damped systems and solves them
    with one batched ``numpy.linalg.solve``. Each target keeps its own damping, restarts and
    budget. Success is decided per target by a separate Pinocchio forward kinematics pass, as
    in :func:`solve_ik` (the orientation error from a vectorised log3, tested against
    ``pin.log3``).

    Args:
        robot: the robot.
        targets: N poses (``pin.SE3`` or (4, 4)), an (N, 4, 4) array, or N positions / an
            (N, 3) array [m] (position-only task).
        frame, method, axes, tol, restarts, seed, position_tolerance, orientation_tolerance:
            as :func:`solve_ik` (``method`` is ``"lm"`` or ``"dls"``).
        q0: (dof,) start shared by all targets or (N, dof) one per target; default zeros.
            Clipped into the limits, as :func:`solve_ik` clips its ``q0``.
        max_iterations: iteration budget per target over all its starts; default 50 per start.
        max_time: wall-clock budget of the solver for the whole batch [s]. The independent
            check of every answer afterwards (one Pinocchio forward kinematics per target,
            a few microseconds each) is not counted.
        kinematics: ``"numba"`` (every target's lm/dls compiled, targets spread over threads;
            ``max_time`` is checked between rounds of starts), ``"numpy"``, ``"pinocchio"``, or
            ``"auto"`` (numba when installed, the chain is modelled and the process has asked
            for 100 targets, this batch included; else numpy, else Pinocchio).

    Returns:
        An :class:`IKBatchResult` (``result[i]`` is the :class:`IKResult` of target i).
    """
    method = _check_method(method)
    if method == "newton":
        raise InvalidArgument(
            "solve_ik_batch runs 'lm' or 'dls'; the chapter's newton is solve_ik(method='newton')"
        )
    _check_budgets(
        tol, max_iterations, max_time, restarts, position_tolerance, orientation_tolerance
    )
    P, Rt, has_rotation = _as_targets(targets)
    if axes is None:  # a planar mechanism and targets in its plane: the planar task
        axes = default_ik_axes(robot, frame, P, Rt, has_rotation)
    task_axes = parse_axes(axes, has_rotation=has_rotation)
    st = _static(robot, frame)
    N = len(P)
    if kinematics not in ("auto", "numba", "numpy", "pinocchio"):
        raise InvalidArgument(
            f"kinematics must be auto, numba, numpy or pinocchio, got {kinematics!r}"
        )
    kernel = None
    if kinematics in ("auto", "numba"):
        if kinematics == "numba" and _numba_module() is None:
            raise InvalidArgument(
                "kinematics='numba' needs numba (pip install numba); 'auto' falls back to "
                "numpy without it"
            )
        kernel = st.kernel() if kinematics == "numba" else _auto_kernel(st, N)
        if kernel is None and kinematics == "numba":
            raise InvalidArgument(
                f"the chain of frame {st.frame!r} has a joint the compiled kernel does not model"
            )
    kin: Any = kernel
    if kin is None:
        kin = None if kinematics == "pinocchio" else _ChainKinematics.build(st)
    if kin is None:
        if kinematics == "numpy":
            raise InvalidArgument(
                f"the chain of frame {st.frame!r} has a joint the numpy kinematics does not model"
            )
        kin = _LoopKinematics(st)
    RT = np.transpose(Rt, (0, 2, 1)).copy()
    if q0 is None:
        theta = np.zeros((N, st.dof))
    else:
        start = np.array(q0, dtype=float)
        if start.ndim == 1:
            start = np.broadcast_to(robot.as_array(start), (N, st.dof)).copy()
        elif start.shape != (N, st.dof):
            raise InvalidArgument(f"q0: expected ({st.dof},) or ({N}, {st.dof}), got {start.shape}")
        elif not np.all(np.isfinite(start)):
            raise InvalidArgument("q0: joint positions must be finite")
        theta = start
    budget = _ITERATIONS_PER_START * (restarts + 1) if max_iterations is None else max_iterations
    deadline = None if max_time is None else time.perf_counter() + max_time
    accept = min(position_tolerance, orientation_tolerance) * 1e-2
    rng = _LazyRng(seed)
    theta = np.minimum(np.maximum(theta, st.lower), st.upper)  # as solve_ik clips its q0
    if kernel is not None:
        theta, iterations, n_restarts, reasons = _kernel_batch(
            st, kernel, st.task(task_axes), _target_vectors(P, Rt), theta,
            method=method, tol=tol, budget=budget, restarts=restarts, deadline=deadline,
            accept=accept, rng=rng,
        )  # fmt: skip
    else:
        theta, iterations, n_restarts, reasons = _batch_descend(
            st, _BatchTask(kin, st.task(task_axes), P, RT), theta,
            method=method, tol=tol, budget=budget, restarts=restarts, deadline=deadline,
            accept=accept, rng=rng,
        )  # fmt: skip
    return _batch_finish(
        st, task_axes, method, kin.name, P, Rt, theta, iterations, n_restarts, reasons,
        position_tolerance, orientation_tolerance,
    )  # fmt: skip


def _batch_descend(
    st: _Static,
    task: _BatchTask,
    theta: np.ndarray,
    *,
    method: str,
    tol: float,
    budget: int,
    restarts: int,
    deadline: float | None,
    accept: float,
    rng: _LazyRng,
    handoff: int = 16,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """lm / dls for all targets; -> (theta (N, dof), iterations (N,), restarts (N,), reason
    codes (N,) indexing :data:`_BATCH_REASONS`).

    One kinematics call per iteration evaluates the trial points of the targets that step and
    the fresh starts of the targets that restarted. When at most ``handoff`` targets remain,
    they finish one by one with :func:`_with_restarts` (a nearly empty batch costs more than
    single solves).
    """
    N, dof = theta.shape
    lm = method == "lm"
    lower, upper = st.lower, st.upper
    clip_lo, clip_hi = st.clip_lower, st.clip_upper
    m = len(task.rows)
    eye = np.eye(m)
    tol2, accept2 = tol * tol, accept * accept
    f = np.zeros((N, m))
    J = np.zeros((N, m, dof))
    E = np.full(N, np.inf)
    lam = np.ones(N)
    scale = np.ones(N)
    nu = np.full(N, 2.0)
    rejected = np.zeros(N, dtype=int)
    slow = np.zeros(N, dtype=int)
    since_best = np.zeros(N, dtype=int)
    attempt_its = np.zeros(N, dtype=int)
    its = np.zeros(N, dtype=int)
    n_restarts = np.zeros(N, dtype=int)
    W = _PLATEAU_WINDOW
    ring = 2 * W + 1  # |f|^2 after iteration t of the start at t % ring (_heading_to_zero)
    history = np.zeros((N, ring))
    best_theta, best_E = theta.copy(), np.full(N, np.inf)
    attempt_best_theta, attempt_best_E = theta.copy(), np.full(N, np.inf)
    reason = np.full(N, -1)  # -1 running; else an index into _BATCH_REASONS
    pending = np.ones(N, dtype=bool)  # theta is a start not evaluated yet
    near = np.full((N, _SEED_RESTARTS), -1)  # the nearest seeds' rows, found at a first restart
    while True:
        a = np.flatnonzero(reason < 0)
        if len(a) <= handoff and not pending[a].any():
            break
        if deadline is not None and time.perf_counter() > deadline:
            reason[a] = 3
            break
        fresh = pending[a]
        a_new, a_step = a[fresh], a[~fresh]
        n_step = len(a_step)
        if n_step:
            Ja, fa, Ea, th = J[a_step], f[a_step], E[a_step], theta[a_step]
            JT = np.transpose(Ja, (0, 2, 1))
            A = Ja @ JT  # (n, m, m)
            damping = lam[a_step] if lm else Ea + 1e-4 * scale[a_step]
            A += damping[:, None, None] * eye
            y = np.linalg.solve(A, fa[:, :, None])  # (n, m, 1)
            new = th - (JT @ y)[:, :, 0]
            exact = None  # rows whose step was not distorted by a limit (None: all)
            if st.has_clipped:
                blocked = (new < clip_lo) | (new > clip_hi)
                frozen = blocked & ((th <= lower) | (th >= upper))
                rows = np.flatnonzero(frozen.any(1))
                if len(rows):  # freeze joints pushed through a limit, re-solve for the others
                    Jf = Ja[rows] * (~frozen[rows])[:, None, :]
                    JfT = np.transpose(Jf, (0, 2, 1))
                    Af = Jf @ JfT + damping[rows, None, None] * eye
                    new[rows] = th[rows] - (JfT @ np.linalg.solve(Af, fa[rows, :, None]))[:, :, 0]
                new = np.minimum(np.maximum(new, clip_lo), clip_hi)
                exact = ~blocked.any(1)  # the frozen rows are among the blocked ones
            h = th - new
            points = np.concatenate([new, theta[a_new]]) if len(a_new) else new
        else:
            points = theta[a_new]
        f_all, J_all = task(np.concatenate([a_step, a_new]), points)
        E_all = np.einsum("ni,ni->n", f_all, f_all)

        if len(a_new):  # fresh starts: take the evaluation as the first iterate
            f[a_new], J[a_new], E[a_new] = f_all[n_step:], J_all[n_step:], E_all[n_step:]
            # max diag(J J^T), as in _descend and the kernel
            diag = np.einsum("nij,nij->ni", J_all[n_step:], J_all[n_step:])
            scale[a_new] = np.maximum(diag.max(1), 1e-12)
            lam[a_new] = _LAM0 * scale[a_new]
            nu[a_new] = 2.0
            attempt_its[a_new] = rejected[a_new] = since_best[a_new] = slow[a_new] = 0
            history[a_new] = 0.0
            history[a_new, 0] = E[a_new]
            attempt_best_E[a_new] = E[a_new]
            attempt_best_theta[a_new] = theta[a_new]
            pending[a_new] = False
            reason[a_new[E[a_new] <= tol2]] = 0
        if not n_step:
            continue

        f_new, J_new, E_new = f_all[:n_step], J_all[:n_step], E_all[:n_step]
        a = a_step
        its[a] += 1
        attempt_its[a] += 1
        if lm:
            # the linear model's residual f - J h is damping * y for an undistorted step
            yy = np.einsum("ni,ni->n", y[:, :, 0], y[:, :, 0])
            predicted = Ea - damping * damping * yy
            if exact is not None and not exact.all():
                d = np.flatnonzero(~exact)
                r = fa[d] - (Ja[d] @ h[d, :, None])[:, :, 0]
                predicted[d] = Ea[d] - np.einsum("ni,ni->n", r, r)
            acc = (E_new < Ea) & (predicted > 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                rho = np.where(acc, (Ea - E_new) / predicted, 0.0)
            lam[a] *= np.where(acc, np.maximum(_LAM_DOWN, 1.0 - (2.0 * rho - 1.0) ** 3), nu[a])
            nu[a] = np.where(acc, 2.0, nu[a] * 2.0)
            rejected[a] = np.where(acc, 0, rejected[a] + 1)
            # accepted steps that barely lower |f|^2, three in a row: stalled (as _descend)
            slow[a] = np.where(acc, np.where(Ea - E_new < 1e-9 * Ea, slow[a] + 1, 0), slow[a])
        else:
            acc = np.isfinite(E_new)
        # below the acceptance floor and no longer quadratic: done
        floor = acc & (E_new <= accept2) & (E_new > 0.25 * Ea)
        ka = a[acc]
        theta[ka], f[ka], J[ka], E[ka] = new[acc], f_new[acc], J_new[acc], E_new[acc]
        Ea = E[a]
        done = floor | (Ea <= tol2)
        # plateau: |f|^2 did not halve over the last window of iterations, and is not
        # heading for zero (_heading_to_zero)
        t = attempt_its[a]
        history[a, t % ring] = Ea
        mid = history[a, (t - W) % ring]
        d1 = history[a, (t - 2 * W) % ring] - mid
        d2 = mid - Ea
        heading = (
            (t >= 2 * W) & (d2 > 1e-9 * Ea) & ((d2 >= d1) | (d2 * d2 >= 0.25 * Ea * (d1 - d2)))
        )
        stalled = (t >= W) & (Ea > _PLATEAU_FACTOR * mid) & ~heading
        if lm:
            stalled |= (lam[a] > _LAMBDA_MAX * scale[a]) | (slow[a] >= 3) | (rejected[a] >= 6)
        else:
            better = Ea < attempt_best_E[a] * (1 - 1e-9)
            kb = a[better]
            attempt_best_E[kb], attempt_best_theta[kb] = E[kb], theta[kb]
            since_best[a] = np.where(better, 0, since_best[a] + 1)
            stalled |= since_best[a] >= 10
        stalled |= (t >= _ATTEMPT_CAP) & ~heading
        out_of_budget = ~done & (its[a] >= budget)
        ended = (stalled | out_of_budget) & ~done
        reason[a[done]] = 0
        if not ended.any():
            continue
        k_end = a[ended]
        if not lm:  # dls wanders: an ended start keeps the best point it visited
            back = attempt_best_E[k_end] < E[k_end]
            kb = k_end[back]
            theta[kb], E[kb] = attempt_best_theta[kb], attempt_best_E[kb]
        kb = k_end[E[k_end] < best_E[k_end]]
        best_E[kb], best_theta[kb] = E[kb], theta[kb]
        low = E[k_end] <= accept2
        reason[k_end[low]] = 0
        spent = out_of_budget[ended] & ~low
        reason[k_end[spent]] = 2
        k_stall = k_end[~low & ~spent]
        reason[k_stall[n_restarts[k_stall] >= restarts]] = 1
        k_restart = k_stall[n_restarts[k_stall] < restarts]
        if len(k_restart):
            seeded = k_restart[n_restarts[k_restart] < _SEED_RESTARTS]
            if len(seeded) and st.seed_weights(task.info) is not None:
                ranks = n_restarts[seeded]  # restart r starts from the r-th nearest seed
                new_near = seeded[near[seeded, 0] < 0]
                if len(new_near):
                    near[new_near] = st.nearest_seeds(task.info, task.target_vecs(new_near))
                theta[seeded] = st.seed_starts(near[seeded, ranks], theta[seeded])
                k_random = k_restart[n_restarts[k_restart] >= _SEED_RESTARTS]
            else:
                k_random = k_restart
            n_restarts[k_restart] += 1
            theta[k_random] = _random_starts(st, rng, len(k_random), theta[k_random])
            pending[k_restart] = True
    gave_up = reason > 0  # a target still running (-1) keeps its current start for the handoff
    worse = gave_up & (best_E < E)
    theta[worse] = best_theta[worse]
    E[worse] = best_E[worse]
    # the last few targets: a loop of single solves is cheaper than a nearly empty batch
    for k in np.flatnonzero(reason < 0):
        prob = _Problem.for_target(st, task.axes, task.P[k], task.RT[k].T)
        theta[k], its[k], n_restarts[k], why = _with_restarts(
            prob, theta[k].copy(), method=method, tol=tol, budget=budget, restarts=restarts,
            deadline=deadline, accept=accept, rng=rng, trace=None,
            iterations=int(its[k]), n_restarts=int(n_restarts[k]),
        )  # fmt: skip
        reason[k] = _BATCH_REASONS.index(why)
    for k in np.flatnonzero(reason == 1):  # every start stalled: polish the best effort
        if its[k] >= budget:
            continue
        prob = _Problem.for_target(st, task.axes, task.P[k], task.RT[k].T)
        att = _descend(
            prob, theta[k].copy(), method=method, tol=tol,
            budget=min(_ATTEMPT_CAP, budget - int(its[k])), deadline=deadline, accept=accept,
            trace=None, first_iteration=int(its[k]), plateau=False,
        )  # fmt: skip
        its[k] += att.iterations
        if att.error**2 <= E[k]:
            theta[k] = att.theta
        if att.reason == "converged":
            reason[k] = 0
    return theta, its, n_restarts, reason


_BATCH_REASONS = ("converged", "unreachable", "budget", "time")  # _with_restarts' reasons


def _kernel_batch(
    st: _Static,
    kernel: _Kernel,
    task: dict,
    targets: np.ndarray,
    theta: np.ndarray,
    *,
    method: str,
    tol: float,
    budget: int,
    restarts: int,
    deadline: float | None,
    accept: float,
    rng: _LazyRng,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_with_restarts` for every target at once with the compiled kernel: each round
    runs one start of every target still going (``targets`` (N, 12): positions and transposed
    rotations); -> as :func:`_batch_descend`."""
    N, dof = theta.shape
    lm = method == "lm"
    its = np.zeros(N, dtype=np.int64)
    n_restarts = np.zeros(N, dtype=np.int64)
    reason = np.full(N, -1)
    best_theta = np.array(theta, dtype=float)
    best_err = np.full(N, np.inf)
    best_code = np.full(N, -1, dtype=np.int64)
    cfg = kernel.cfg(task, lm, float(tol), float(accept))
    targets = np.ascontiguousarray(targets)
    active = np.arange(N)
    starts = np.array(theta, dtype=float)
    base = starts.copy()  # the joints that do not move the frame keep these values
    w = st.seed_weights(task)
    if w is None:  # every restart random
        n_seeded, seeds, poses_T, w = 0, np.zeros((1, dof)), np.zeros((12, 1)), np.zeros(12)
    else:
        n_seeded = _SEED_RESTARTS
        seeds, poses_T = st.seed_table()[0], st.seed_poses_T()
    support = st.support.astype(float)
    pool_size = 8  # random starts drawn ahead per target and round
    first = True
    while len(active):
        if deadline is not None and time.perf_counter() > deadline:
            reason[active] = 3
            break
        n = len(active)
        # the first round's restarts are the seeds': the few targets that need more come
        # back for random ones (status 4)
        ahead = 0 if first and n_seeded else min(pool_size, restarts)
        first = False
        held = None if st.all_support else np.repeat(base[active], ahead, axis=0)
        pool = _random_starts(st, rng, n * ahead, held).reshape(n, ahead, dof)
        sub = [its[active], n_restarts[active], best_theta[active], best_err[active]]
        sub += [best_code[active], np.empty(n, dtype=np.int64)]
        kernel.mod.solve_many(
            starts, pool, targets[active], *sub, int(budget), _ATTEMPT_CAP, int(restarts), cfg,
            kernel.mf, seeds, poses_T, w, n_seeded, support,
        )  # fmt: skip
        its[active], n_restarts[active], best_theta[active], best_err[active] = sub[:4]
        best_code[active] = sub[4]
        status = sub[5]
        done = status != 4
        reason[active[done]] = status[done]
        active = active[~done]
        n_restarts[active] += 1  # the pool ran out: one more start, drawn afresh
        starts = _random_starts(st, rng, len(active), base[active])
    # every start stalled: polish the best one into its (non-zero) minimum
    k = np.flatnonzero((reason == 1) & (best_code == 1) & (its < budget))
    if len(k) and not (deadline is not None and time.perf_counter() > deadline):
        out, err, it, code = kernel.descend_many(
            task, best_theta[k], targets[k], np.minimum(_ATTEMPT_CAP, budget - its[k]),
            lm=lm, tol=tol, accept=accept, plateau=False,
        )  # fmt: skip
        its[k] += it
        better = err <= best_err[k]
        best_theta[k[better]], best_err[k[better]] = out[better], err[better]
        reason[k[code == 0]] = 0
    return best_theta, its, n_restarts, reason


def _batch_finish(
    st: _Static,
    axes: tuple[str, ...],
    method: str,
    kin_name: str,
    P: np.ndarray,
    Rt: np.ndarray,
    theta: np.ndarray,
    iterations: np.ndarray,
    n_restarts: np.ndarray,
    reasons: np.ndarray,
    position_tolerance: float,
    orientation_tolerance: float,
) -> IKBatchResult:
    """The independent check of every answer: Pinocchio's forward kinematics
    (``forwardKinematics``, ``updateFramePlacement``) target by target in ``st.check_data``,
    the ``pin.Data`` no solver uses, then the errors for all targets at once, the rotation's
    with :func:`_log3_batch` (tested against ``pin.log3``)."""
    N = len(theta)
    Q = theta.copy()  # wrap continuous joints, bring full-turn joints into their limits
    if st.has_continuous:
        c = st.continuous
        Q[:, c] = (Q[:, c] + math.pi) % (2 * math.pi) - math.pi
    if st.has_wraps:
        w = st.wraps
        lo, hi = st.lower[w], st.upper[w]
        inside = (Q[:, w] >= lo) & (Q[:, w] <= hi)
        Q[:, w] = np.where(inside, Q[:, w], np.clip(lo + np.mod(Q[:, w] - lo, 2 * math.pi), lo, hi))
    task = st.task(axes)
    has_pos, has_rot = task["has_pos"], task["has_rot"]
    pe = np.full(N, np.nan)
    oe = np.full(N, np.nan)
    inside = np.all((st.lower <= Q) & (st.upper >= Q), axis=1)
    H = _frame_poses(st, st.q_pin(Q), st.check_data)  # the pin.Data no solver uses
    if has_pos:
        dp = (H[:, :3, 3] - P)[:, task["pos_index"]]
        pe = np.sqrt(np.einsum("ni,ni->n", dp, dp))
    if has_rot:
        dr = _log3_batch(H[:, :3, :3] @ np.transpose(Rt, (0, 2, 1)))[:, task["rot_index"]]
        oe = np.sqrt(np.einsum("ni,ni->n", dr, dr))
    ok = inside.copy()
    if has_pos:
        ok &= pe <= position_tolerance
    if has_rot:
        ok &= oe <= orientation_tolerance
    status = ["converged"] * N
    for k in np.flatnonzero(~ok):
        prob = _Problem.for_target(st, axes, P[k], Rt[k])
        status[k] = _failure_status(
            prob, _BATCH_REASONS[reasons[k]], Q[k],
            None if math.isnan(pe[k]) else float(pe[k]),
            None if math.isnan(oe[k]) else float(oe[k]),
            position_tolerance, orientation_tolerance,
        )  # fmt: skip
    return IKBatchResult(
        q=Q,
        success=ok,
        status=tuple(status),
        iterations=iterations,
        restarts=n_restarts,
        position_error=pe,
        orientation_error=oe,
        within_limits=inside,
        method=method,
        frame=st.frame,
        axes=axes,
        kinematics=kin_name,
    )


def _check_method(method: str) -> str:
    m = str(method).lower()
    if m not in METHODS:
        raise InvalidArgument(f"unknown IK method {method!r}; use one of: {', '.join(METHODS)}")
    return m


def _check_budgets(
    tol: float,
    max_iterations: int | None,
    max_time: float | None,
    restarts: int,
    position_tolerance: float,
    orientation_tolerance: float,
) -> None:
    if not (tol > 0 and math.isfinite(tol)):
        raise InvalidArgument(f"tol must be a positive number, got {tol!r}")
    if max_iterations is not None and max_iterations < 1:
        raise InvalidArgument(f"max_iterations must be at least 1, got {max_iterations!r}")
    if max_time is not None and not max_time > 0:
        raise InvalidArgument(f"max_time must be positive [s], got {max_time!r}")
    if restarts < 0:
        raise InvalidArgument(f"restarts must be >= 0, got {restarts!r}")
    if not position_tolerance > 0:
        raise InvalidArgument(
            f"position_tolerance must be positive [m], got {position_tolerance!r}"
        )
    if not orientation_tolerance > 0:
        raise InvalidArgument(
            f"orientation_tolerance must be positive [rad], got {orientation_tolerance!r}"
        )


__all__ = [
    "AXES",
    "METHODS",
    "STATUSES",
    "IKBatchResult",
    "IKResult",
    "TraceStep",
    "parse_axes",
    "solve_ik",
    "solve_ik_batch",
    "target_pose",
]
