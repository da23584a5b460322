"""The independent check: a Pinocchio forward kinematics no solver uses decides success; the status
of an answer it refuses.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robojac.ik.options import IKOptions
from robojac.ik.problem import _frame_poses, _Problem, _Static
from robojac.ik.restarts import _BATCH_REASONS
from robojac.ik.results import IKBatchResult, IKResult, TraceStep
from robojac.ik.targets import _target_vectors

if TYPE_CHECKING:
    from robojac.ik.kernel import _Kernel

_REASON_STATUS = {
    "budget": "max_iterations",
    "time": "max_time",
    "singular": "singular",
    "diverged": "diverged",
}


# "unreachable" needs evidence of a local minimum of |f| (see local_minimum): the
# gradient J^T f, projected on the joint limits, below this fraction of |J| |f| ...
_MINIMUM_GRADIENT = 1e-3
# ... at an error this many times the success tolerance or more
_MINIMUM_ERROR = 100.0


def _failure_status(
    prob: _Problem, reason: str, q: np.ndarray, pe: float | None, oe: float | None, opts: IKOptions
) -> str:
    """The status of an answer the independent check refused."""
    if reason == "converged":
        return "check_failed"
    if reason != "unreachable":  # the solver's own reason: budget, time, singular, diverged
        return _REASON_STATUS.get(reason, reason)
    # every start ended without reaching the target: unreachable only with evidence
    large = (pe is not None and pe >= _MINIMUM_ERROR * opts.position_tolerance) or (
        oe is not None and oe >= _MINIMUM_ERROR * opts.orientation_tolerance
    )
    return "unreachable" if large and local_minimum(prob, q) else "stalled"


def _finish(
    prob: _Problem,
    opts: IKOptions,
    theta: np.ndarray,
    iterations: int,
    n_restarts: int,
    reason: str,
    rows: list[TraceStep] | None,
    solutions: tuple[np.ndarray, ...] = (),
) -> IKResult:
    """The :class:`IKResult` of ``theta`` (tidied), as the independent check judges it."""
    q = prob.tidy(theta)
    ok, pe, oe, inside = verify(prob, q, opts.position_tolerance, opts.orientation_tolerance)
    status = "converged" if ok else _failure_status(prob, reason, q, pe, oe, opts)
    return IKResult._of(
        ok, status, q, iterations, n_restarts, pe, oe, inside, opts.method, prob.frame,
        prob.axes, tuple(rows or ()), solutions,
    )  # fmt: skip


def _batch_finish(
    st: _Static,
    axes: tuple[str, ...],
    opts: IKOptions,
    kin_name: str,
    P: np.ndarray,
    Rt: np.ndarray,
    theta: np.ndarray,
    iterations: np.ndarray,
    n_restarts: np.ndarray,
    reasons: np.ndarray,
    *,
    classify: bool = True,
    kernel: _Kernel | None = None,
    vectors: np.ndarray | None = None,
) -> IKBatchResult:
    """The independent check of every answer: Pinocchio's forward kinematics
    (``forwardKinematics``, ``updateFramePlacement``) target by target in ``st.check_data``,
    the ``pin.Data`` no solver uses, then the errors of every answer by :func:`pose_errors`, as
    :func:`verify` computes them: compiled for all at once given the ``kernel`` (loaded
    already; ``_numba.pose_check_many``), else in Python floats (``vectors`` (N, 12): the
    targets as the kernel takes them, made when not given). ``classify=False`` gives a refused
    answer the status ``"failed"`` instead of seeking its reason (a Jacobian per target for the
    ``unreachable`` / ``stalled`` evidence)."""
    N = len(theta)
    Q = theta.copy()  # wrap continuous joints, bring full-turn joints into their limits
    if st.has_continuous:
        c = st.continuous
        Q[:, c] = (Q[:, c] + math.pi) % (2 * math.pi) - math.pi
    if st.has_wraps:
        w = st.wraps
        lo, hi = st.lower[w], st.upper[w]
        Qw = Q[:, w]
        outside = (Qw < lo) | (Qw > hi)
        rows = np.flatnonzero(outside.any(axis=1))  # few: the rest of the work on those only
        if len(rows):
            Qr = Qw[rows]
            wrapped = np.clip(lo + np.mod(Qr - lo, 2 * math.pi), lo, hi)
            Q[np.ix_(rows, w)] = np.where(outside[rows], wrapped, Qr)
    task = st.task(axes)
    has_pos, has_rot = task["has_pos"], task["has_rot"]
    H = _frame_poses(st, st.q_pin(Q), st.check_data)  # the pin.Data no solver uses
    vectors = np.ascontiguousarray(_target_vectors(P, Rt) if vectors is None else vectors)
    if kernel is not None:  # pose_errors compiled, as verify runs it for a single solve
        pe, oe, near_pi, inside = kernel.mod.pose_check_many(H, vectors, task["rows"], Q, kernel.mf)
    else:  # in Python floats, answer by answer (~3 us each; the Pinocchio loop took ~0.5 ms)
        pos_rows, rot_rows = task["pos_rows"], task["rot_rows"]
        errors = [
            pose_errors(h, t, pos_rows, rot_rows) for h, t in zip(H.tolist(), vectors.tolist())
        ]
        pe, oe, near_pi = (np.array(column) for column in zip(*errors))
        inside = np.all((st.lower <= Q) & (st.upper >= Q), axis=1)
    for k in np.flatnonzero(near_pi):  # the rare case pose_errors leaves to pin.log3
        oe[k] = _log3_error(H[k], Rt[k].T, task["rot_index"])
    ok = inside.copy()
    if has_pos:
        ok &= pe <= opts.position_tolerance
    if has_rot:
        ok &= oe <= opts.orientation_tolerance
    status = ["converged"] * N
    for k in np.flatnonzero(~ok):
        if not classify:
            status[k] = "failed"
            continue
        prob = _Problem.for_target(st, axes, P[k], Rt[k])
        pe_k = None if math.isnan(pe[k]) else float(pe[k])
        oe_k = None if math.isnan(oe[k]) else float(oe[k])
        status[k] = _failure_status(prob, _BATCH_REASONS[reasons[k]], Q[k], pe_k, oe_k, opts)
    return IKBatchResult(
        q=Q,
        success=ok,
        status=tuple(status),
        iterations=iterations,
        restarts=n_restarts,
        position_error=pe,
        orientation_error=oe,
        within_limits=inside,
        method=opts.method,
        frame=st.frame,
        axes=axes,
        kinematics=kin_name,
    )


def verify(
    prob: _Problem, q: np.ndarray, position_tolerance: float, orientation_tolerance: float
) -> tuple[bool, float | None, float | None, bool]:
    """The independent check: a fresh Pinocchio forward kinematics of ``q``
    (``forwardKinematics`` and ``updateFramePlacement`` in a ``pin.Data`` that no solver
    uses; ``q`` mapped as :meth:`Robot.to_pinocchio` maps it, tested equal), then the errors of
    that pose (:func:`pose_errors`; compiled when the problem runs on the compiled kernel, whose
    code is loaded already, else in Python floats) and the joint limits.

    Returns:
        (success, position error [m] or None, orientation error [rad] or None, within
        limits).
    """
    pin.forwardKinematics(prob.model, prob.check_data, prob.st.q_pin(q))
    H = pin.updateFramePlacement(prob.model, prob.check_data, prob.fid).homogeneous
    k = prob.kernel
    if k is not None:
        pe, oe, near_pi, inside = k.mod.pose_check(H, prob.target_vec, prob.rows, q, k.mf)
    else:  # Python floats: numpy spends microseconds on each 3-vector
        t = prob.target_vec.tolist()
        pe, oe, near_pi = pose_errors(H.tolist(), t, prob.pos_rows, prob.rot_rows)
        inside = prob.inside(q)
    if near_pi:  # the rare case pose_errors leaves to pin.log3
        oe = _log3_error(H, prob.R_target_T, prob.rot_index)
    pe = pe if prob.has_pos else None
    oe = oe if prob.has_rot else None
    ok = (
        inside
        and (pe is None or pe <= position_tolerance)
        and (oe is None or oe <= orientation_tolerance)
    )
    return bool(ok), pe, oe, bool(inside)


def _log3_error(H: np.ndarray, R_target_T: np.ndarray, rot_index: np.ndarray) -> float:
    """The orientation error on the task's rotation rows (``rot_index``, of 0 1 2) of the frame
    pose H (4, 4) against the target rotation R* (given transposed), by ``pin.log3`` of
    R R*^T."""
    dr = pin.log3(H[:3, :3].dot(R_target_T))[rot_index]
    return math.sqrt(dr.dot(dr))


def pose_errors(H: Any, t: Any, pos_rows: Any, rot_rows: Any) -> tuple[float, float, bool]:
    """The errors of the frame pose H against the target vector t on the task rows: -> (position
    error [m] on ``pos_rows`` (of 0 1 2), orientation error [rad] on ``rot_rows`` (of 3 4 5),
    whether to take the latter from ``pin.log3`` instead); NaN for a task without such rows.

    One definition, run two ways: here in Python floats (H a (4, 4) nested list, t a list: the
    position, then R*^T row-major) and compiled into the kernel (``robojac.ik._numba.pose_check``,
    H and t arrays; ``robojac.ik.damped.rules_digest`` names this source). The rotation vector
    of M = R R*^T as ``pin.log3`` gives it (tested against it), its angle
    alone for all three rotation rows; near a half turn, where the vector part of M no longer
    fixes the axis, a task with fewer rotation rows asks for ``pin.log3``."""
    r00, r01, r02, x = H[0][0], H[0][1], H[0][2], H[0][3]
    r10, r11, r12, y = H[1][0], H[1][1], H[1][2], H[1][3]
    r20, r21, r22, z = H[2][0], H[2][1], H[2][2], H[2][3]
    pe = oe = math.nan
    near_pi = False
    if len(pos_rows):
        dx, dy, dz = x - t[0], y - t[1], z - t[2]
        if len(pos_rows) == 3:
            pe = math.sqrt(dx * dx + dy * dy + dz * dz)
        else:
            acc = 0.0
            for i in pos_rows:
                d = dx if i == 0 else (dy if i == 1 else dz)
                acc += d * d
            pe = math.sqrt(acc)
    if len(rot_rows):
        a0, a1, a2, b0, b1, b2 = t[3], t[4], t[5], t[6], t[7], t[8]
        c0, c1, c2 = t[9], t[10], t[11]  # M_ij = sum_k R_ik R*^T_kj
        m00 = r00 * a0 + r01 * b0 + r02 * c0
        m11 = r10 * a1 + r11 * b1 + r12 * c1
        m22 = r20 * a2 + r21 * b2 + r22 * c2
        v0 = (r20 * a1 + r21 * b1 + r22 * c1) - (r10 * a2 + r11 * b2 + r12 * c2)  # M21 - M12
        v1 = (r00 * a2 + r01 * b2 + r02 * c2) - (r20 * a0 + r21 * b0 + r22 * c0)  # M02 - M20
        v2 = (r10 * a0 + r11 * b0 + r12 * c0) - (r00 * a1 + r01 * b1 + r02 * c1)  # M10 - M01
        nv = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        th = math.atan2(0.5 * nv, min(max(0.5 * (m00 + m11 + m22 - 1.0), -1.0), 1.0))
        if len(rot_rows) == 3:
            oe = th  # |log3(M)|
        elif th > math.pi - 1e-3:
            near_pi = True
        else:
            k = 0.5 + th * th / 12.0 if th < 1e-4 else th / (2.0 * math.sin(th))
            acc = 0.0
            for i in rot_rows:
                w = k * (v0 if i == 3 else (v1 if i == 4 else v2))
                acc += w * w
            oe = math.sqrt(acc)
    return pe, oe, near_pi


def local_minimum(prob: _Problem, theta: np.ndarray) -> bool:
    """Whether theta (dof,) is a local minimum of |f| at a non-zero error, to first order:
    the gradient ``J^T f`` (of joints that a limit does not hold) is at most
    ``_MINIMUM_GRADIENT`` x ``|J| |f|`` (f is nearly orthogonal to every direction the
    frame can move in)."""
    f, J = prob.evaluate(theta)
    nf = math.sqrt(f.dot(f))
    if nf == 0.0:
        return False
    g = J.T.dot(f)  # theta - g is downhill
    if prob.has_clipped:
        held = ((theta <= prob.clip_lower) & (g > 0)) | ((theta >= prob.clip_upper) & (g < 0))
        g = np.where(held, 0.0, g)
    size = float(np.linalg.norm(J, 2))
    return bool(np.linalg.norm(g) <= _MINIMUM_GRADIENT * size * nf)
