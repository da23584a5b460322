"""The damped method (lm and dls): one start, from a configuration to convergence or a stall, each
rule of the method a named function.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, NamedTuple

import eigenpy
import numpy as np

from robojac.ik.results import TraceStep

if TYPE_CHECKING:
    from robojac.ik.problem import _Problem


_ITERATIONS_PER_START = 50  # lm/dls: default budget, per start allowed
_ATTEMPT_CAP = 200  # lm/dls: iterations a start may run unless it is still heading for zero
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
_KERNEL_REASONS = ("converged", "stalled", "budget")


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
    :mod:`robojac._ik_numba`."""
    w = _PLATEAU_WINDOW
    if it < 2 * w:
        return False
    E = history[it]
    d1 = history[it - 2 * w] - history[it - w]
    d2 = history[it - w] - E
    return d2 > 1e-9 * E and (d2 >= d1 or d2 * d2 >= 0.25 * E * (d1 - d2))
