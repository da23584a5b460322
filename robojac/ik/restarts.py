"""Restarts and seeds: the fixed seed table's constants, random starts, and the driver that
restarts a stalled start and polishes the best effort.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from robojac.ik.damped import _ATTEMPT_CAP, _KERNEL_REASONS, _Attempt, _descend
from robojac.ik.results import TraceStep

if TYPE_CHECKING:
    from robojac.ik.options import IKOptions
    from robojac.ik.problem import _Problem, _Static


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


def _with_restarts(
    prob: _Problem,
    theta: np.ndarray,
    opts: IKOptions,
    deadline: float | None,
    rng: _LazyRng,
    trace: list[TraceStep] | None = None,
    iterations: int = 0,
    n_restarts: int = 0,
    *,
    polish: bool = True,
) -> tuple[np.ndarray, int, int, str]:
    """lm / dls from ``theta``, restarting while a start stalls: from the seeds nearest the
    target (:meth:`_Static.nearest_seeds`), then from random configurations.

    ``iterations`` and ``n_restarts`` already spent count against ``opts.budget`` and
    ``opts.restarts``.

    Returns:
        (best theta, iterations, restarts, reason: converged | time | budget | unreachable).
    """
    if prob.kernel is not None and trace is None and deadline is None:
        return _kernel_restarts(prob, theta, opts, rng, iterations, n_restarts, polish=polish)

    budget = opts.budget
    best: _Attempt | None = None
    pending: np.ndarray | None = None
    near: np.ndarray | None = None  # the nearest seeds' rows, found at the first restart
    while True:
        att = _descend(
            prob,
            theta,
            opts,
            budget=budget - iterations,
            deadline=deadline,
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
        if n_restarts >= opts.restarts:
            reason = "unreachable"
            break
        if near is None:
            near = prob.st.nearest_seeds(prob.task_info, prob.target_vec, prob.kernel)[0]
        if n_restarts < len(near):  # the seeds nearest the target first
            theta = prob.st.seed_starts(near[n_restarts : n_restarts + 1], theta[None])[0]
        else:
            if pending is None or not len(pending):
                pending = _random_starts(prob.st, rng, 8, theta)
            theta, pending = pending[0], pending[1:]
        n_restarts += 1
    if polish and needs_polish(reason, best.reason, iterations, budget):
        att = _descend(
            prob,
            best.theta,
            opts,
            budget=min(_ATTEMPT_CAP, budget - iterations),
            deadline=deadline,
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


def _kernel_restarts(
    prob: _Problem,
    theta: np.ndarray,
    opts: IKOptions,
    rng: _LazyRng,
    iterations: int = 0,
    n_restarts: int = 0,
    *,
    own: bool = False,
    polish: bool = True,
    first: tuple | None = None,
) -> tuple[np.ndarray, int, int, str]:
    """:func:`_with_restarts` with the compiled kernel and no clock: the starts (seeded, then
    random ones drawn 8 at a time from ``rng`` as the Python loop draws them) run in one call
    of ``_numba.solve_one`` (its ``_restart_loop`` is the batches' too) until it needs more
    random starts; then the polish (unless ``polish`` is False). ``own``: ``theta`` is the
    caller's to overwrite. ``first``: what that first call returned when the caller made it
    (``_numba.solve_pose``, from ``theta``)."""
    k, st = prob.kernel, prob.st
    budget = opts.budget
    th = theta if own else np.array(theta, dtype=float)  # clipped into the limits by solve_one
    single = None
    pool = k.no_pool
    out = first
    while True:
        if out is None:
            if single is None:
                single = k.single(st, prob.task_info, opts)
            out = k.mod.solve_one(
                th, pool, prob.target_vec, single, k.ws, k.best_theta, iterations, n_restarts
            )
        status, iterations, n_restarts, code, err = out
        if status != 4:
            break
        drawn = _random_starts(st, rng, 8, theta)  # the Python loop's draws, in its order
        th, pool = drawn[0].copy(), drawn[1:]
        n_restarts += 1
        out = None
    reason = _BATCH_REASONS[status]
    theta_best = k.best_theta.copy()
    if polish and status == 1 and needs_polish(reason, _KERNEL_REASONS[code], iterations, budget):
        att = _descend(
            prob, theta_best, opts, budget=min(_ATTEMPT_CAP, budget - iterations),
            deadline=None, plateau=False,
        )  # fmt: skip
        iterations += att.iterations
        if att.error <= err:
            theta_best = att.theta
        if att.reason == "converged":
            reason = "converged"
    return theta_best, iterations, n_restarts, reason


_BATCH_REASONS = ("converged", "unreachable", "budget", "time")  # _with_restarts' reasons


def needs_polish(reason: str, best_reason: str, iterations: int, budget: int) -> bool:
    """Every start stalled (``reason`` unreachable) and the best of them ended stalled (not at
    the iteration cap) with budget left: polish it into its (non-zero) minimum, one more start
    from it with ``plateau=False`` (single solves and batches alike)."""
    return reason == "unreachable" and best_reason == "stalled" and iterations < budget
