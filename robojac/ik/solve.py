""":func:`solve_ik`: one target, with newton, lm or dls, and every posture of a target."""

from __future__ import annotations

import math
import time
import weakref
from collections.abc import Sequence
from typing import Literal, NamedTuple

import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument
from robojac.ik.check import _finish, verify
from robojac.ik.damped import _ATTEMPT_CAP, _descend
from robojac.ik.kernel import _auto_kernel, _Kernel
from robojac.ik.newton import _NEWTON_ITERATIONS, _newton
from robojac.ik.options import IKOptions, Method, options
from robojac.ik.problem import _Problem, _Static, _static
from robojac.ik.restarts import _kernel_restarts, _LazyRng, _random_starts, _with_restarts
from robojac.ik.results import IKResult, TraceStep
from robojac.ik.targets import AXES, _as_target_matrix, parse_axes
from robojac.model import JointPositions, Robot
from robojac.planar import default_ik_axes, square_ik_axes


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
            start compiled by numba (``robojac.ik._numba``; the frame's chain built from
            Pinocchio's joint placements; ``max_time`` is then checked between starts);
            ``"pinocchio"``: a Python loop over Pinocchio's ``computeFrameJacobian``; ``"auto"``
            (default): numba when the chain is modelled, no ``trace`` is asked for and the
            process has asked for 100 targets or loaded the kernel already (loading it costs
            ~0.3 s, which a single solve should not pay), else Pinocchio. newton always runs the
            Python loop. Either way the answer is checked by Pinocchio.

    Returns:
        An :class:`IKResult`; an unreachable target gives ``success=False`` with the best
        effort, never an exception.

    Raises:
        InvalidArgument: unknown method or axes, a non-square task for newton, bad target,
            unsupported joint types, bad budgets.
        InvalidConfiguration: a ``q0`` of the wrong size or with unknown joint names.
    """
    key = None
    if not (trace or all_solutions or max_time is not None):
        key = (id(robot), frame, method, axes, tol, max_iterations, restarts, seed)
        key += (position_tolerance, orientation_tolerance, kinematics)
        try:
            plan = _PLANS.get(key)
        except TypeError:  # an unhashable argument (axes as a list): no plan
            plan, key = None, None
        if plan is not None and plan.robot() is robot:
            with plan.kernel.lock:  # its (robot, frame)'s buffers: one solve at a time
                posed = _posed(plan, target, q0, seed)
                if posed is not None:
                    return posed
                H, has_rotation = _as_target_matrix(target)
                if has_rotation == plan.has_rotation:
                    return _planned(plan, robot, H, q0, seed)
    opts = options(
        method=method,
        tol=tol,
        max_iterations=max_iterations,
        max_time=max_time,
        restarts=restarts,
        seed=seed,
        position_tolerance=position_tolerance,
        orientation_tolerance=orientation_tolerance,
    )
    H, has_rotation = _as_target_matrix(target)
    st = _static(robot, frame)
    planned = key is not None and not (axes is None and st.planar())
    if axes is None and st.planar():  # a target in the mechanism's plane: the planar task
        axes = default_ik_axes(robot, frame, H[:3, 3], H[:3, :3], has_rotation)
    axes = parse_axes(axes, has_rotation=has_rotation)
    prob = _Problem.for_pose(st, axes, H)
    if opts.method == "newton" and prob.m != prob.dof:
        _refuse_non_square(robot, prob, frame, has_rotation)
    prob.kernel = _single_kernel(prob.st, kinematics, opts.method, trace)
    start = _start(robot, prob, q0)
    deadline = opts.deadline()
    rng = _LazyRng(seed)
    with st.lock:  # one solve of (robot, frame) at a time: its data and buffers are shared
        rows: list[TraceStep] | None = [] if trace else None
        if all_solutions:
            return _all_solutions(prob, start, opts, deadline, rng, rows)
        if opts.method == "newton":
            att = _newton(prob, start, tol=tol, budget=opts.budget, deadline=deadline, trace=rows)
            theta, iterations, reason, n_restarts = att.theta, att.iterations, att.reason, 0
        elif prob.kernel is not None and rows is None and deadline is None:  # one kernel call
            if planned:  # the next solve with these arguments skips the set-up
                _remember(key, robot, prob, opts, has_rotation)
            theta, iterations, n_restarts, reason = _kernel_restarts(
                prob, start, opts, rng, own=True
            )
        else:
            theta, iterations, n_restarts, reason = _with_restarts(
                prob, prob.clip(start), opts, deadline, rng, rows
            )
        return _finish(prob, opts, theta, iterations, n_restarts, reason, rows)


class _Plan(NamedTuple):
    """What a single solve sets up from its arguments (all but the target and ``q0``), kept for
    the next solve with the same ones: the compiled path's validated options, problem class and
    kernel (``robot`` a weak reference)."""

    robot: weakref.ref
    problem: type[_Problem]
    opts: IKOptions
    kernel: _Kernel
    has_rotation: bool
    single: np.ndarray  # solve_one's packed settings (_Kernel.single)
    neutral: np.ndarray  # the default start (dof,)


# solve_ik's plans by their arguments (id(robot), frame, method, axes, tol, ...): a loop of
# solves with the same arguments spends ~4 us less a solve on checks and look-ups made once
_PLANS: dict[tuple, _Plan] = {}
_MAX_PLANS = 256


def _remember(
    key: tuple, robot: Robot, prob: _Problem, opts: IKOptions, has_rotation: bool
) -> None:
    if len(_PLANS) >= _MAX_PLANS:
        _PLANS.clear()
    k = prob.kernel
    single = k.single(prob.st, prob.task_info, opts)
    neutral = robot.as_array(robot.neutral())
    _PLANS[key] = _Plan(weakref.ref(robot), type(prob), opts, k, has_rotation, single, neutral)


def _posed(
    plan: _Plan, target: object, q0: JointPositions | None, seed: int | None
) -> IKResult | None:
    """:func:`_planned` for a ``pin.SE3`` target and a float array ``q0`` (or None), its first
    steps (checking the target, the problem's target vector, checking and copying the start)
    done by the kernel's ``solve_pose`` in its first call; None for other arguments, or when
    ``solve_pose`` refuses them (the general path then says what is wrong)."""
    if type(target) is not pin.SE3 or not plan.has_rotation:
        return None
    if q0 is None:
        q0 = plan.neutral
    elif type(q0) is not np.ndarray or q0.dtype != np.float64 or q0.ndim != 1:
        return None
    else:
        flags = q0.flags  # another layout, or read-only, would be another signature to compile
        if not (flags.c_contiguous and flags.writeable):
            return None
    k = plan.kernel
    prob = object.__new__(plan.problem)
    prob.kernel = k
    prob.target_vec = np.empty(12)
    first = k.mod.solve_pose(
        target.homogeneous, q0, k.th, k.no_pool, prob.target_vec, plan.single, k.ws, k.best_theta
    )
    if first[0] < 0:  # BAD_TARGET, BAD_START
        return None
    out = _kernel_restarts(prob, k.th, plan.opts, _LazyRng(seed), own=True, first=first)
    return _finish(prob, plan.opts, *out, None)


def _planned(
    plan: _Plan, robot: Robot, H: np.ndarray, q0: JointPositions | None, seed: int | None
) -> IKResult:
    """:func:`solve_ik` on the compiled path with its set-up from ``plan``: the same steps."""
    prob = _Problem.for_pose_of(plan.problem, H)
    prob.kernel = plan.kernel
    start = _start(robot, prob, q0)
    out = _kernel_restarts(prob, start, plan.opts, _LazyRng(seed), own=True)
    return _finish(prob, plan.opts, *out, None)


def _refuse_non_square(robot: Robot, prob: _Problem, frame: str | None, has_rotation: bool) -> None:
    """newton's task must be square: the error saying what to choose instead (the axes that
    would make it square, when :func:`robojac.planar.square_ik_axes` finds them)."""
    square = (
        f"newton needs a square task, as many task axes as degrees of freedom: robot "
        f"{robot.name!r} has {prob.dof} but the task has {prob.m} axes "
        f"({', '.join(prob.axes)}); "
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


def _start(robot: Robot, prob: _Problem, q0: JointPositions | None) -> np.ndarray:
    """The first start (dof,): ``q0`` (default the neutral configuration) as an array."""
    if (
        type(q0) is np.ndarray
        and q0.shape == (prob.dof,)
        and q0.dtype == np.float64
        and math.isfinite(q0.dot(q0))  # NaN and inf propagate; an overflow takes the long way
    ):
        return q0.copy()
    return robot.as_array(robot.neutral() if q0 is None else q0)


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
        if st.kernel() is None:
            raise InvalidArgument(
                f"the chain of frame {st.frame!r} has a joint the compiled kernel does not model"
            )
    return st.kernel()


def _all_solutions(
    prob: _Problem,
    start: np.ndarray,
    opts: IKOptions,
    deadline: float | None,
    rng: _LazyRng,
    rows: list[TraceStep] | None,
) -> IKResult:
    """Every start run to its end (``start``, then ``opts.restarts`` random ones): the distinct
    verified solutions, the first as the answer."""
    newton = opts.method == "newton"
    if not newton:
        start = prob.clip(start)
    starts = start[None]
    if opts.restarts:
        starts = np.vstack([start, _random_starts(prob.st, rng, opts.restarts, start)])
    per_start = _NEWTON_ITERATIONS if newton else _ATTEMPT_CAP
    given = opts.max_iterations
    budget_total = per_start * len(starts) if given is None else given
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
        if newton:
            att = _newton(
                prob,
                theta0,
                tol=opts.tol,
                budget=budget,
                deadline=deadline,
                trace=rows,
                first_iteration=iterations,
                start=k,
            )
        else:
            att = _descend(
                prob,
                theta0,
                opts,
                budget=budget,
                deadline=deadline,
                trace=rows,
                first_iteration=iterations,
                start=k,
            )
        theta, its, why, err = att.theta, att.iterations, att.reason, att.error
        iterations += its
        if err < best_error:
            best_theta, best_error = theta, err
        if why == "converged":
            q = prob.tidy(theta)
            if verify(prob, q, opts.position_tolerance, opts.orientation_tolerance)[0] and not any(
                _same(q, s, prob.continuous | prob.wraps, prob.support) for s in found
            ):
                found.append(q)
    if found:
        theta, reason = found[0], "converged"
    else:
        theta = best_theta if best_theta is not None else start
    n_restarts = max(len(starts) - 1, 0)
    return _finish(prob, opts, theta, iterations, n_restarts, reason, rows, tuple(found))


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
