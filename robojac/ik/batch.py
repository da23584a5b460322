""":func:`solve_ik_batch`: many targets at once, on the compiled kernel (threads) or target after
target on Pinocchio.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from robojac.exceptions import InvalidArgument
from robojac.ik.check import _batch_finish
from robojac.ik.damped import _ATTEMPT_CAP, _KERNEL_REASONS
from robojac.ik.kernel import _auto_kernel, _Kernel
from robojac.ik.options import IKOptions, Method, options
from robojac.ik.problem import _Problem, _Static, _static
from robojac.ik.restarts import (
    _BATCH_REASONS,
    _LazyRng,
    _random_starts,
    _with_restarts,
    needs_polish,
)
from robojac.ik.results import IKBatchResult
from robojac.ik.targets import _as_targets, _target_vectors, parse_axes
from robojac.model import Robot
from robojac.planar import default_ik_axes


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
    classify: bool = True,
    polish: bool = True,
) -> IKBatchResult:
    """Solve many targets at once: :func:`solve_ik`'s ``lm``/``dls``, compiled, the targets
    spread over threads.

    With the compiled kernel (``kinematics="numba"``), every start of every target runs
    :func:`solve_ik`'s compiled loop, the targets spread over threads; rounds of starts follow
    one another until each target has converged or spent its restarts. Otherwise
    (``"pinocchio"``) the targets are solved one after another by :func:`solve_ik`'s Python loop
    on Pinocchio's kinematics: the same method, step for step. Each target keeps its own
    damping, restarts and budget. Success is decided per target by a separate Pinocchio forward
    kinematics pass, as in :func:`solve_ik` (the orientation error from a vectorised log3,
    tested against ``pin.log3``).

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
            ``max_time`` is checked between rounds of starts), ``"pinocchio"`` (a loop of
            single solves), or ``"auto"`` (numba when the chain is modelled and the process has
            asked for 100 targets, this batch included, or loaded the kernel already; else
            Pinocchio). ``"numpy"``, the name of a numpy-batched copy of the method that is
            gone, means ``"pinocchio"``.
        classify: seek the reason of every refused answer (``"unreachable"`` needs a local
            minimum of the error: one Jacobian per refused target, about as much as the failed
            solve itself on a UR5). ``False`` gives them the status ``"failed"``: for callers
            that need ``success`` and ``q`` alone, such as reachability maps, where most
            targets are out of reach. ``success`` and ``q`` are the same either way.
        polish: when every start of a target stalled, run its best start on until its error
            stops falling (as :func:`solve_ik` does); now and then that reaches a root it was
            approaching slowly. ``False`` skips it: reachability maps, where on 9,900 UR5 poses
            it reached none and cost 7 % of the time.

    Returns:
        An :class:`IKBatchResult` (``result[i]`` is the :class:`IKResult` of target i).
    """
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
    if opts.method == "newton":
        raise InvalidArgument(
            "solve_ik_batch runs 'lm' or 'dls'; the chapter's newton is solve_ik(method='newton')"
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
    if kinematics in ("auto", "numba"):  # "numpy", "pinocchio": the Python loop
        kernel = st.kernel() if kinematics == "numba" else _auto_kernel(st, N)
        if kernel is None and kinematics == "numba":
            raise InvalidArgument(
                f"the chain of frame {st.frame!r} has a joint the compiled kernel does not model"
            )
    theta = _starts(robot, st, q0, N)
    deadline = opts.deadline()
    rng = _LazyRng(seed)
    vectors = None
    kin_name = "pinocchio" if kernel is None else kernel.name
    with st.lock:  # one solve of (robot, frame) at a time: its data and buffers are shared
        if kernel is not None:
            task, vectors = st.task(task_axes), _target_vectors(P, Rt)
            solved = _kernel_batch(st, kernel, task, vectors, theta, opts, deadline, rng, polish)
        else:
            solved = _loop_batch(st, task_axes, P, Rt, theta, opts, deadline, rng, polish)
        return _batch_finish(
            st, task_axes, opts, kin_name, P, Rt, *solved, classify=classify, kernel=kernel,
            vectors=vectors,
        )  # fmt: skip


def _starts(robot: Robot, st: _Static, q0: Any, N: int) -> np.ndarray:
    """(N, dof) first starts from ``q0`` ((dof,) shared or (N, dof); default zeros), clipped
    into the limits as solve_ik clips its q0."""
    if q0 is None:
        theta = np.zeros((N, st.dof))
    else:
        theta = np.array(q0, dtype=float)
        if theta.ndim == 1:
            theta = np.broadcast_to(robot.as_array(theta), (N, st.dof)).copy()
        elif theta.shape != (N, st.dof):
            raise InvalidArgument(f"q0: expected ({st.dof},) or ({N}, {st.dof}), got {theta.shape}")
        elif not np.all(np.isfinite(theta)):
            raise InvalidArgument("q0: joint positions must be finite")
    return np.minimum(np.maximum(theta, st.lower), st.upper)


def _loop_batch(
    st: _Static,
    axes: tuple[str, ...],
    P: np.ndarray,
    Rt: np.ndarray,
    theta: np.ndarray,
    opts: IKOptions,
    deadline: float | None,
    rng: _LazyRng,
    polish: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_with_restarts` on Pinocchio's kinematics, target after target (the random
    restarts drawn from one stream); -> (theta (N, dof), iterations (N,), restarts (N,), reason
    codes (N,) indexing :data:`_BATCH_REASONS`)."""
    N = len(theta)
    out = np.array(theta, dtype=float)
    its = np.zeros(N, dtype=np.int64)
    n_restarts = np.zeros(N, dtype=np.int64)
    reasons = np.zeros(N, dtype=np.int64)
    for k in range(N):
        prob = _Problem.for_target(st, axes, P[k], Rt[k])
        out[k], its[k], n_restarts[k], why = _with_restarts(
            prob, out[k], opts, deadline, rng, polish=polish
        )
        reasons[k] = _BATCH_REASONS.index(why)
    return out, its, n_restarts, reasons


def _kernel_batch(
    st: _Static,
    kernel: _Kernel,
    task: dict,
    targets: np.ndarray,
    theta: np.ndarray,
    opts: IKOptions,
    deadline: float | None,
    rng: _LazyRng,
    polish: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_with_restarts` for every target at once with the compiled kernel: each round
    runs one start of every target still going (``targets`` (N, 12): positions and transposed
    rotations); -> as :func:`_loop_batch`."""
    N, dof = theta.shape
    budget, restarts = opts.budget, opts.restarts
    its = np.zeros(N, dtype=np.int64)
    n_restarts = np.zeros(N, dtype=np.int64)
    reason = np.full(N, -1)
    best_theta = np.array(theta, dtype=float)
    best_err = np.full(N, np.inf)
    best_code = np.full(N, -1, dtype=np.int64)
    cfg = kernel.cfg(task, opts.lm, float(opts.tol), float(opts.accept))
    targets = np.ascontiguousarray(targets)
    active = np.arange(N)
    starts = np.array(theta, dtype=float)
    base = starts.copy()  # the joints that do not move the frame keep these values
    seeds, poses_T, w, support, n_seeded = kernel.seeding(st, task)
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
    # every start stalled: polish the best one into its (non-zero) minimum (needs_polish), asked
    # of the targets whose every start stalled only (the rest never need it; a call per target
    # cost ~0.3 us of ~12 us a UR5 target)
    stalled = np.flatnonzero(reason == _BATCH_REASONS.index("unreachable"))
    if not polish:
        stalled = stalled[:0]
    k = np.array(
        [
            j
            for j, c, i in zip(stalled.tolist(), best_code[stalled].tolist(), its[stalled].tolist())
            if c >= 0 and needs_polish("unreachable", _KERNEL_REASONS[c], i, budget)
        ],
        dtype=np.int64,
    )
    if len(k) and not (deadline is not None and time.perf_counter() > deadline):
        out, err, it, code = kernel.descend_many(
            task, best_theta[k], targets[k], np.minimum(_ATTEMPT_CAP, budget - its[k]),
            lm=opts.lm, tol=opts.tol, accept=opts.accept, plateau=False,
        )  # fmt: skip
        its[k] += it
        better = err <= best_err[k]
        best_theta[k[better]], best_err[k[better]] = out[better], err[better]
        reason[k[code == 0]] = 0
    return best_theta, its, n_restarts, reason
