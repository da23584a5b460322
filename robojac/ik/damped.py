"""The damped method (lm and dls): one start, from a configuration to convergence or a stall, each
rule of the method a named function.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any, NamedTuple

import eigenpy
import numpy as np

from robojac.ik.results import TraceStep

if TYPE_CHECKING:
    from robojac.ik.options import IKOptions
    from robojac.ik.problem import _Problem


_ITERATIONS_PER_START = 50  # lm/dls: default budget, per start allowed
_ATTEMPT_CAP = 200  # lm/dls: iterations a start may run unless it is still heading for zero
_PLATEAU_WINDOW = 4  # a start whose |f|^2 does not halve in this many iterations has stalled,
_PLATEAU_FACTOR = 0.5  # unless it is heading for zero (see heading_to_zero)
# 4 rather than 5: over random reachable targets and starts (lm, the Pinocchio loop, which runs
# the kernel's iterates), mean iterations per target ur5 15.16 -> 14.72, panda 20.67 -> 19.35,
# kinova 16.17 -> 16.04 (4000 each), xarm7 15.60 -> 15.23, talos_arm 18.73 -> 18.01,
# tiago_no_hand 12.94 -> 12.25 (3000 each), none more left unsolved; on poses drawn in a 2 m box
# (most out of reach) the same ones solved and 15 % fewer iterations on the others (ur5 507 ->
# 431, panda 547 -> 460); a window of 3 left some reachable targets unsolved
_LAM0 = 1e-2  # initial lm damping, relative to max diag(J J^T)
_LAMBDA_MAX = 1e10  # lm: damping (relative to the initial scale) that means "stalled"
# lm: an accepted step multiplies the damping by max(_LAM_DOWN, 1 - (2 rho - 1)^3) (Nielsen's
# rule, whose usual floor is 1/3). Near the root the damping, not the Jacobian, sets the rate
# (the error falls ~100x an iteration while the damping falls 3x): with 1/10, over 40000 random
# targets and starts, mean iterations per target ur5 15.95 -> 15.10, panda 21.39 -> 20.41, the
# targets left unsolved after 50 restarts 0 -> 0 and 8 -> 6.
_LAM_DOWN = 0.1
_LAM_UP = 2.0  # lm: a rejected step multiplies the damping by nu, then nu by this (from 2)
_DLS_DAMPING = 1e-4  # dls: damping |f|^2 + this x max diag(J J^T) (Sugihara's lambda_bar)
_SCALE_FLOOR = 1e-12  # the damping's scale, max diag(J J^T), at least this
_ROUNDING = 1e-9  # a relative change of |f|^2 below this is rounding, not progress
_SLOW_STEPS = 3  # lm: this many accepted steps in a row that lower |f|^2 by rounding: stalled
_REJECTED_STEPS = 6  # lm: this many rejected steps in a row: stalled
_DLS_PATIENCE = 10  # dls: this many iterations without a new best |f|^2: stalled
# an accepted step below the acceptance floor that lowers |f|^2 by less than this factor is no
# longer converging quadratically: the numerical floor of a (singular) root, converged; the same
# fraction is what the extrapolation of a slow fall must still take off to be heading for zero
_QUADRATIC = 0.25
_HISTORY = 2 * _PLATEAU_WINDOW + 1  # |f|^2 after iteration j of a start at j % _HISTORY
_KERNEL_REASONS = ("converged", "stalled", "budget")
_REASONS = (*_KERNEL_REASONS, "time")  # the reason codes of a start (the kernel's, and time)


# --------------------------------------------------------------------------------------------
# The rules of the method, each once: plain Python on floats, called by the Pinocchio loop below
# and compiled into the kernel (robojac.ik._numba inlines them; its RULES_SHA256 names their
# source and this module's constants, rules_digest(), so that an edit of a rule reaches numba's
# cache, which is keyed to that file)


def initial_damping(diag_max: float) -> tuple[float, float]:
    """-> (lm damping, its scale) at a start: ``_LAM0`` x the scale, ``max diag(J J^T)``."""
    scale = max(diag_max, _SCALE_FLOOR)
    return _LAM0 * scale, scale


def damping(lm: bool, lam: float, E: float, scale: float) -> float:
    """The damping of this iteration's system ``(J J^T + damping I) y = f``: lm's adapted
    ``lam``; dls's follows the error, ``|f|^2 + _DLS_DAMPING x scale``."""
    return lam if lm else E + _DLS_DAMPING * scale


def freeze(theta: float, new: float, lower: float, upper: float, lo: float, hi: float) -> int:
    """The limit rule for one joint: 0 when the step leaves it within its clip range
    ``[lo, hi]``; 1 when the step pushes it through (it is clipped); 2 when it is also at a
    limit already (``theta`` at or beyond ``lower`` / ``upper``): frozen for this step, the
    step re-solved without it."""
    if not (new < lo or new > hi):
        return 0
    return 2 if (theta <= lower or theta >= upper) else 1


def lm_update(
    lam: float, nu: float, slow: int, rejected: int, E: float, E_new: float, predicted: float
) -> tuple[float, float, int, int, bool]:
    """The gain-ratio rule (Nielsen's, the cut floored at ``_LAM_DOWN``): a step that lowers
    ``|f|^2`` from E to E_new while the linear model predicted ``predicted`` is accepted and
    the damping scaled by ``max(_LAM_DOWN, 1 - (2 rho - 1)^3)``; otherwise it is rejected and
    the damping multiplied by nu, nu by ``_LAM_UP``. -> (lam, nu, slow steps in a row,
    rejected steps in a row, accepted)."""
    if E_new < E and predicted > 0:
        rho = (E - E_new) / predicted
        lam *= max(_LAM_DOWN, 1.0 - (2.0 * rho - 1.0) ** 3)
        slow = slow + 1 if E - E_new < _ROUNDING * E else 0
        return lam, _LAM_UP, slow, 0, True
    return lam * nu, nu * _LAM_UP, slow, rejected + 1, False


def at_floor(E_new: float, E: float, accept2: float) -> bool:
    """An accepted step to ``|f|^2 = E_new`` below the acceptance floor ``accept2`` that no
    longer falls quadratically: converged (the numerical floor of a singular root)."""
    return E_new <= accept2 and E_new > _QUADRATIC * E


def heading_to_zero(history: Any, it: int) -> bool:
    """Whether ``|f|^2`` (``history[j % _HISTORY]`` after iteration j) still heads for zero:
    over the last two plateau windows it fell (by more than rounding), and the geometric
    extrapolation of that fall (decrements d1, then d2 < d1: what remains to fall is
    d2^2 / (d1 - d2)) takes off at least ``_QUADRATIC`` of the current value. Near a singular
    root the error falls like a power of the iteration count (slowly, but towards zero: the
    extrapolation takes off a large part); towards a non-zero minimum it falls geometrically
    onto that minimum and the rule lets go once within a third of it."""
    w = _PLATEAU_WINDOW
    if it < 2 * w:
        return False
    E = history[it % _HISTORY]
    mid = history[(it - w) % _HISTORY]
    d1 = history[(it - 2 * w) % _HISTORY] - mid
    d2 = mid - E
    return d2 > _ROUNDING * E and (d2 >= d1 or d2 * d2 >= _QUADRATIC * E * (d1 - d2))


def on_plateau(history: Any, it: int, heading: bool) -> bool:
    """``|f|^2`` did not fall by ``_PLATEAU_FACTOR`` over the last ``_PLATEAU_WINDOW``
    iterations and is not ``heading`` for zero (:func:`heading_to_zero`): stalled (a local
    minimum, often against a limit)."""
    w = _PLATEAU_WINDOW
    return (
        it >= w
        and _PLATEAU_FACTOR * history[(it - w) % _HISTORY] < history[it % _HISTORY]
        and not heading
    )


def lm_stalled(lam: float, scale: float, slow: int, rejected: int) -> bool:
    """lm has stalled: the damping blew up, or too many slow or rejected steps in a row."""
    return lam > _LAMBDA_MAX * scale or slow >= _SLOW_STEPS or rejected >= _REJECTED_STEPS


def dls_progress(best_E: float, E: float, since_best: int) -> tuple[bool, int, bool]:
    """dls keeps its best point: -> (E is a new best, iterations since the best, stalled)."""
    if best_E * (1 - _ROUNDING) > E:
        return True, 0, False
    return False, since_best + 1, since_best + 1 >= _DLS_PATIENCE


def out_of_turn(it: int, cap: int, heading: bool) -> bool:
    """The start has had its ``cap`` iterations and is not ``heading`` for zero (reason
    budget)."""
    return it >= cap and not heading


def rules_digest() -> str:
    """SHA-256 of the rules the compiled kernel inlines (their source, and that of the check's
    ``pose_errors`` and the target's ``_is_rotation``) and of this module's constants:
    ``robojac.ik._numba.RULES_SHA256`` must equal it (numba's cache is keyed to that file
    alone)."""
    import hashlib
    import inspect

    from robojac.ik.check import pose_errors  # compiled too: the check's arithmetic,
    from robojac.ik.targets import _is_rotation  # and the target's rotation test

    rules = (initial_damping, damping, freeze, lm_update, at_floor, heading_to_zero, on_plateau)
    rules += (lm_stalled, dls_progress, out_of_turn, final_reason, pose_errors, _is_rotation)
    text = "".join(inspect.getsource(f) for f in rules)
    text += repr(sorted((k, v) for k, v in globals().items() if k.isupper() or k[1:].isupper()))
    return hashlib.sha256(text.encode()).hexdigest()


def final_reason(reason: int, E: float, tol2: float, accept2: float) -> int:
    """A start's reason code at its end (0 converged, 1 stalled, 2 budget): an end within
    ``tol`` counts as converged, and so does a stall below the acceptance floor."""
    if reason == 2 and tol2 >= E:
        return 0
    if reason == 1 and accept2 >= E:
        return 0
    return reason


class _Attempt(NamedTuple):
    theta: np.ndarray
    error: float  # |f| at theta
    iterations: int
    reason: str  # converged | stalled | budget | time (newton: singular | diverged too)


def _descend(
    prob: _Problem,
    theta: np.ndarray,
    opts: IKOptions,
    *,
    budget: int,
    deadline: float | None,
    trace: list[TraceStep] | None = None,
    first_iteration: int = 0,
    plateau: bool = True,
    cap: int | None = None,
    start: int = 0,
) -> _Attempt:
    """Run lm or dls (``opts.method``) from ``theta`` (already within limits) until converged
    or stalled, for at most ``budget`` iterations.

    ``opts.accept``: an error norm below which a stall counts as converged (the numerical floor
    of a singular root lies between ``tol`` and the user's tolerances). ``plateau=False`` keeps
    going while the error still falls at all (to polish a best effort at a non-zero minimum). After
    ``cap`` iterations (None: ``budget``) the start ends (reason ``"budget"``) unless it is still
    heading for zero (:func:`heading_to_zero`), as near a singular root, where the error falls
    steadily but slowly; then it may run on to ``budget``.

    Without a trace, the compiled kernel ``prob.kernel`` (when set) runs the same loop; it
    cannot read the clock, so ``deadline`` is then checked before the start only.
    """
    if prob.kernel is not None and trace is None:
        late = deadline is not None and time.perf_counter() > deadline
        k = prob.kernel
        out = np.array(theta, dtype=float)  # the start in, the end point out
        err, its, code = k.mod.descend(
            out, k.kvec(prob, opts.lm, float(opts.tol), float(opts.accept)), k.mf, k.ws,
            0 if late else int(budget), int(budget if cap is None else cap), plateau,
        )  # fmt: skip
        reason = _KERNEL_REASONS[code]
        return _Attempt(out, err, its, "time" if late and reason != "converged" else reason)
    clip_lo, clip_hi = prob.clip_lower, prob.clip_upper
    evaluate = prob.evaluate
    eye = np.eye(prob.m)
    lm = opts.lm
    f, J = evaluate(theta)
    E = f.dot(f)
    tol2 = opts.tol * opts.tol
    accept2 = opts.accept * opts.accept
    lam, lam_scale = initial_damping(float((J * J).sum(1).max()))
    nu = _LAM_UP
    slow = rejected = since_best = 0
    best_E, best_theta = E, theta
    history = [0.0] * _HISTORY  # E after each iteration j at j % _HISTORY, to notice a plateau
    history[0] = E
    it = 0
    reason = 2  # budget
    cap_ = budget if cap is None else cap
    polish = not plateau
    while it < budget:
        if tol2 >= E:
            reason = 0
            break
        if deadline is not None and time.perf_counter() > deadline:
            reason = 3  # time
            break
        damp = damping(lm, lam, E, lam_scale)
        new, h, y, exact = _limit_step(prob, theta, f, J, damp, eye, clip_lo, clip_hi)
        # full-turn joints are not clipped: their angle is brought back into the limits (the
        # same pose) when the answer is tidied
        it += 1
        f_new, J_new = evaluate(new)
        E_new = f_new.dot(f_new)
        accepted = True
        if lm:
            # the linear model's residual f - J h; for the undistorted step J J^T y = A y -
            # damping y, so it is damping * y
            if exact:
                predicted = E - damp * damp * y.dot(y)
            else:
                r = f - J.dot(h)
                predicted = E - r.dot(r)
            lam, nu, slow, rejected, accepted = lm_update(
                lam, nu, slow, rejected, E, E_new, predicted
            )
        if trace is not None:
            step = h if accepted else np.zeros(prob.dof)
            i = first_iteration + it - 1
            trace.append(TraceStep(i, theta.copy(), f.copy(), step, J.copy(), start, polish))
        if accepted:
            floor = at_floor(E_new, E, accept2)
            theta, f, J, E = new, f_new, J_new, E_new
            if floor:
                reason = 0
                break
        history[it % _HISTORY] = E
        heading = heading_to_zero(history, it)
        if plateau and on_plateau(history, it, heading):
            reason = 1  # stalled
            break
        if lm:
            if lm_stalled(lam, lam_scale, slow, rejected):
                reason = 1
                break
        else:
            better, since_best, stalled = dls_progress(best_E, E, since_best)
            if better:
                best_E, best_theta = E, theta
            if stalled:
                reason = 1
                break
        if out_of_turn(it, cap_, heading):
            break  # reason budget: this start has had its share
    if trace is not None:  # the last iterate (dls may then return an earlier, better one)
        i = first_iteration + it
        trace.append(TraceStep(i, theta.copy(), f.copy(), None, J.copy(), start, polish))
    if not lm and best_E < E:
        theta, E = best_theta, best_E
    if reason != 3:
        reason = final_reason(reason, E, tol2, accept2)
    return _Attempt(theta, math.sqrt(E), it, _REASONS[reason])


def _limit_step(
    prob: _Problem,
    theta: np.ndarray,
    f: np.ndarray,
    J: np.ndarray,
    damp: float,
    eye: np.ndarray,
    clip_lo: np.ndarray,
    clip_hi: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """The damped step ``h = J^T (J J^T + damp I)^-1 f`` (``eye``: I (m, m)) projected on the
    joint limits by the rule of :func:`freeze` (joints pushed through a limit they are at are
    frozen and the step re-solved without them, then every joint clipped into its range).
    -> (theta - h, h, y, whether h is the undistorted damped step)."""
    m = len(f)
    A = J.dot(J.T)
    A += damp * eye
    y = eigenpy.LLT(A).solve(f).reshape(m)
    h = J.T.dot(y)
    new = theta - h
    if not prob.has_clipped:
        return new, h, y, True
    rule = list(
        map(freeze, theta.tolist(), new.tolist(), prob.lower_list, prob.upper_list,
            prob.clip_lower_list, prob.clip_upper_list)
    )  # fmt: skip
    if not any(rule):
        return new, h, y, True
    frozen = np.array(rule) == 2
    if frozen.any():
        Jf = J.copy()
        Jf[:, frozen] = 0.0
        A = Jf.dot(Jf.T)
        A += damp * eye
        yf = eigenpy.LLT(A).solve(f).reshape(m)
        new = theta - Jf.T.dot(yf)
    new = np.minimum(np.maximum(new, clip_lo), clip_hi)
    return new, theta - new, y, False
