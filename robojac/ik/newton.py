"""The chapter's Newton-Raphson (section 6.3), a readable transcription: solve J h = f by Gauss
elimination, theta <- theta - h.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np

from robojac.ik.damped import _Attempt
from robojac.ik.results import TraceStep

if TYPE_CHECKING:
    from robojac.ik.problem import _Problem


_NEWTON_ITERATIONS = 100
_SINGULAR_COND = 1e12  # newton: cond(J) above this is singular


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
