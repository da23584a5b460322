"""Workspace sweeps of closed-chain robots: sample the actuators, assemble, analyse.

:func:`robojac.sweep.sweep` hands a robot with loop closures (``robot.loops``) to
:func:`closed_sweep`; the open-chain path of :mod:`robojac.sweep` is untouched. A closed chain's
sweep:

1. samples the ACTUATED joints uniformly within their limits (``robot.loops.actuated``; the
   passive joints are not free: the loops fix them);
2. assembles each sample by continuation (:mod:`robojac.loops`): each is closed by
   Gauss-Newton on the passive joints from a neighbouring sample already assembled (predicted
   along that sample's rate map ``S``, a first-order step along the constraint manifold; if
   one step fails, steps of 5% of the limits' span), so every assembly is on the reference's
   branch, reached by small steps. A sample that no neighbour closes to
   :data:`robojac.loops.CLOSURE_TOL` within the passive joints' limits is *dropped* and
   counted (out of reach, or beyond a singularity). In detail: a flood fill from the samples
   near the reference through grid cells of about 1.5 sample spacings, then across wider
   gaps (up to 4 cells or 5% of the limits' span) from the nearest assembly; a change of sign
   of ``det(U0^T C_p)`` between a start and its continuation is refused (a crossing of a
   parallel singularity, into another assembly mode). The assembled set is what
   continuation at the sampling density reaches: a few samples joined to the rest only
   through thin regions may be dropped (the five-bar's test measures it);
3. analyses the closed-chain Jacobian ``J = J_t S`` (task rows, one column per actuator) of
   every assembly, batched as in the open-chain sweep, and the passive constraint block
   ``C_p``: its ``sigma_min`` and ``sigma_min / sigma_max`` (Gosselin and Angeles' type II
   measure, as :func:`robojac.singularity` reports it) count the near-parallel-singular
   samples. Near type II, ``S`` and so ``J`` grow without bound: those samples are near
   singular by the Jacobian's measure too.

Samples are cut into the open-chain sweep's blocks of 4096, each continued from the reference
assembly on its own, so the result is the same whatever ``workers`` is.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import AssemblyError, InvalidConfiguration
from robojac.model import Robot

__all__ = ["ClosedSweep", "ClosedSweepSummary", "closed_sweep"]

_TRIES = 2  # assembled neighbours a sample is continued from before it is dropped
_STEP = 0.05  # largest actuator step of a continuation, in fractions of the limits' span
_MAX_STEPS = 25
_BRIDGE = 4  # widest gap between samples a continuation bridges, in grid cells ...
_BRIDGE_MIN = 0.05  # ... or in fractions of the limits' span (1-D samples leave wide gaps)
_ITERATIONS = 10  # Gauss-Newton steps of one closure (converges in 2-4 from a prediction)


@dataclass(frozen=True)
class ClosedSweepSummary:
    """The closed-chain lines of a sweep's summary.

    Attributes:
        actuated: the actuated joints (the columns of the Jacobians, the order of ``q``).
        mobility: the mechanism's degrees of freedom.
        drawn: samples drawn (or given); ``assembled`` how many were assembled and analysed;
            ``dropped`` how many could not be assembled (``dropped_outside_limits`` of them
            closed only with a passive joint outside its limits).
        passive_sigma_min: distribution of ``sigma_min(C_p)`` [m or rad per rad or m].
        parallel_inverse_condition: distribution of ``sigma_min(C_p) / sigma_max(C_p)``.
        near_parallel_threshold: threshold on it; ``near_parallel_count`` / ``_fraction`` the
            assembled samples below it (near a type II singularity).
    """

    actuated: tuple[str, ...]
    mobility: int
    drawn: int
    assembled: int
    dropped: int
    dropped_outside_limits: int
    passive_sigma_min: Any  # robojac.sweep.Distribution
    parallel_inverse_condition: Any
    near_parallel_threshold: float
    near_parallel_count: int
    near_parallel_fraction: float

    def to_dict(self) -> dict:
        return {
            "actuated": list(self.actuated),
            "mobility": self.mobility,
            "drawn": self.drawn,
            "assembled": self.assembled,
            "dropped": self.dropped,
            "dropped_outside_limits": self.dropped_outside_limits,
            "passive_sigma_min": self.passive_sigma_min.to_dict(),
            "parallel_inverse_condition": self.parallel_inverse_condition.to_dict(),
            "near_parallel_threshold": self.near_parallel_threshold,
            "near_parallel_count": self.near_parallel_count,
            "near_parallel_fraction": self.near_parallel_fraction,
        }


@dataclass(frozen=True)
class ClosedSweep:
    """The closed-chain arrays of a sweep (:attr:`robojac.sweep.SweepResult.closed`).
    Arrays are read-only; N assembled samples, D dropped ones.

    Attributes:
        actuated: (n_a,) actuated joint names (the sweep's ``dof_names``).
        joint_names: (dof,) every tree joint.
        mobility: the mechanism's degrees of freedom.
        joints: (N, dof) every joint's position at each assembly [rad or m].
        dropped: (D, n_a) actuated positions that could not be assembled [rad or m].
        dropped_outside_limits: how many of the dropped closed only outside a passive joint's
            limits.
        passive_sigma_min: (N,) smallest singular value of ``C_p`` (0 at a type II
            singularity).
        parallel_inverse_condition: (N,) ``sigma_min(C_p) / sigma_max(C_p)``.
    """

    actuated: tuple[str, ...]
    joint_names: tuple[str, ...]
    mobility: int
    joints: np.ndarray
    dropped: np.ndarray
    dropped_outside_limits: int
    passive_sigma_min: np.ndarray
    parallel_inverse_condition: np.ndarray

    @property
    def drawn(self) -> int:
        return int(self.joints.shape[0] + self.dropped.shape[0])

    def summary(self, threshold: float) -> ClosedSweepSummary:
        from robojac.sweep import Distribution

        near = self.parallel_inverse_condition < threshold
        n = int(self.joints.shape[0])
        return ClosedSweepSummary(
            actuated=self.actuated,
            mobility=self.mobility,
            drawn=self.drawn,
            assembled=n,
            dropped=int(self.dropped.shape[0]),
            dropped_outside_limits=self.dropped_outside_limits,
            passive_sigma_min=Distribution.of(self.passive_sigma_min),
            parallel_inverse_condition=Distribution.of(self.parallel_inverse_condition),
            near_parallel_threshold=float(threshold),
            near_parallel_count=int(near.sum()),
            near_parallel_fraction=float(near.mean()) if n else 0.0,
        )

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "joints": self.joints,
            "joint_names": np.array(self.joint_names),
            "dropped": self.dropped,
            "passive_sigma_min": self.passive_sigma_min,
            "parallel_inverse_condition": self.parallel_inverse_condition,
        }


# --------------------------------------------------------------------------------------------
# One block: assembly by continuation, then the Jacobians


class _Block:
    """Assembles and analyses one block of actuator samples (its own ``pin.Data``)."""

    def __init__(self, robot: Robot, plan: Any):
        from robojac.loops import _Closure

        loops = robot.loops
        self.robot = robot
        self.plan = plan
        self.closure = _Closure(robot, loops.closures)
        self.a_idx, self.p_idx = loops.actuated_index, loops.passive_index
        self.lower, self.upper = robot.lower, robot.upper
        self.reference = loops.reference

    def analyse(self, theta: np.ndarray, C: np.ndarray) -> tuple:
        """-> (S (dof, n_a), J_pin (6, nv), position (3,), sigma_min(C_p), its ratio,
        mode (U, sign): the row basis of C_p and the sign of det(U^T C_p)) at an
        assembly whose constraint Jacobian ``C`` the closure has just computed (its
        ``pin.Data`` then holds the joint Jacobians and frame placements there)."""
        closure, plan = self.closure, self.plan
        J_pin = pin.getFrameJacobian(closure.model, closure.data, plan.fid, plan.pin_ref)
        P = closure.data.oMf[plan.fid].translation.copy()
        S, smin, ratio, mode = self.rates(C)
        return S, np.array(J_pin).reshape(6, -1), P, smin, ratio, mode

    def rates(self, C: np.ndarray) -> tuple:
        """-> (S, sigma_min(C_p), its ratio, mode) from the constraint Jacobian (see
        :meth:`analyse`)."""
        from robojac.loops import RANK_RTOL

        Ca, Cp = C[:, self.a_idx], C[:, self.p_idx]
        n_p = self.p_idx.size
        S = np.zeros((C.shape[1], self.a_idx.size))
        S[self.a_idx] = np.eye(self.a_idx.size)
        if n_p:
            U, s, Vt = np.linalg.svd(Cp, full_matrices=False)
            keep = s > RANK_RTOL * s[0] if s.size and s[0] > 0 else np.zeros(s.size, bool)
            S[self.p_idx] = -(Vt[keep].T @ ((U[:, keep].T @ Ca) / s[keep, None]))
            full = np.concatenate([s, np.zeros(max(0, n_p - s.size))])
            smin = float(full[-1])
            ratio = smin / float(full[0]) if full[0] > 0 else 0.0
            mode = (U, float(np.sign(np.linalg.det(Vt)))) if s.size == n_p else None
        else:
            smin, ratio, mode = math.inf, 1.0, None
        return S, smin, ratio, mode

    def close_from(
        self, qa: np.ndarray, theta0: np.ndarray, S0: np.ndarray, mode0: Any, steps: int
    ):
        """:meth:`step` to ``qa`` from the assembly ``theta0`` in ``steps`` equal actuator
        steps (the prediction's rate map and the mode renewed at each): -> (theta, C,
        status) of the last step taken."""
        qa0 = theta0[self.a_idx]
        theta, S, mode = theta0, S0, mode0
        for k in range(1, steps + 1):
            theta, C, status = self.step(qa0 + (qa - qa0) * (k / steps), theta, S, mode)
            if status != "ok" or k == steps:
                return theta, C, status
            S, _, _, mode = self.rates(C)
        raise AssertionError("unreachable")  # pragma: no cover

    def step(self, qa: np.ndarray, theta0: np.ndarray, S0: np.ndarray, mode0: Any = None):
        """Gauss-Newton on the passive joints from the first-order prediction
        ``theta0 + S0 (qa - qa0)`` (full rank-revealing steps: from a prediction that close the
        convergence is quadratic, so a residual that stops shrinking means no assembly near:
        out of reach or past a singularity, and gives up early).

        Returns:
            ``(theta, C, status)``: status ``"ok"`` (closed to 1e-12, or to
            :data:`robojac.loops.CLOSURE_TOL` where round-off stops it, on the same branch:
            no passive joint moved more than the assembly's largest jump, and
            ``det(U0^T C_p)`` kept the sign it has at the start, ``mode0 = (U0, sign)``: a
            change of sign is a crossing of a parallel singularity, into another assembly
            mode), ``"open"`` or
            ``"limits"`` (closed with a passive joint outside its limits); ``C`` the
            constraint Jacobian at ``theta``.
        """
        from robojac.loops import _MAX_JUMP, CLOSURE_TOL, _lstsq

        a, p = self.a_idx, self.p_idx
        theta = theta0 + S0 @ (qa - theta0[a])
        theta[a] = qa
        previous = math.inf
        for it in range(_ITERATIONS):
            c, C = self.closure.residual(theta, jacobian=True)
            norm = float(np.linalg.norm(c))
            if norm <= 1e-12 or (norm <= CLOSURE_TOL and norm > 0.5 * previous):
                break
            if not math.isfinite(norm) or (it >= 2 and norm > 0.25 * previous):
                return theta, C, "open"
            theta[p] -= _lstsq(C[:, p], c)
            previous = norm
        else:
            return theta, C, "open"
        if p.size and float(np.max(np.abs(theta - theta0)[p])) > _MAX_JUMP:
            return theta, C, "open"
        if mode0 is not None and np.sign(np.linalg.det(mode0[0].T @ C[:, p])) != mode0[1]:
            return theta, C, "open"
        if np.any(theta < self.lower - 1e-12) or np.any(theta > self.upper + 1e-12):
            return theta, C, "limits"
        return theta, C, "ok"


def _normalised(robot: Robot, Qa: np.ndarray) -> np.ndarray:
    """Actuator positions scaled by their limit spans (2 pi for unlimited joints), origin at
    the reference assembly: the metric of the nearest-neighbour search."""
    loops = robot.loops
    a = loops.actuated_index
    span = robot.upper[a] - robot.lower[a]
    span = np.where(np.isfinite(span) & (span > 0), span, 2 * math.pi)
    return (Qa - loops.reference[a]) / span


def run_block(robot: Robot, plan: Any, Qa: np.ndarray) -> dict:
    """Assemble and analyse one block of actuator samples (n, n_a).

    Returns:
        ``{"ok": (n,) bool, "limits": (n,) bool (dropped for a passive joint's limits),
        "joints": (n, dof), "J_pin": (n, 6, nv), "S": (n, dof, n_a), "positions": (n, 3),
        "passive_sigma_min": (n,), "parallel": (n,)}`` (rows of dropped samples undefined).
    """
    block = _Block(robot, plan)
    n, n_a = Qa.shape
    dof = robot.dof
    out = {
        "ok": np.zeros(n, bool),
        "limits": np.zeros(n, bool),
        "joints": np.full((n, dof), np.nan),
        "J_pin": np.zeros((n, 6, robot.nv)),
        "S": np.zeros((n, dof, n_a)),
        "positions": np.full((n, 3), np.nan),
        "passive_sigma_min": np.full(n, np.nan),
        "parallel": np.full(n, np.nan),
    }
    if n == 0:
        return out
    ref = block.reference.copy()
    first = block.analyse(ref, block.closure.residual(ref, jacobian=True)[1])
    S_ref, mode_ref = first[0], first[5]
    modes: dict[int, Any] = {}
    U = _normalised(robot, Qa)
    h = max(1.5 * n ** (-1.0 / n_a), 1e-3)  # grid cell: a few samples per cell
    cells = np.floor(U / h).astype(int)
    grid: dict[tuple, list[int]] = {}
    for i, cell in enumerate(map(tuple, cells)):
        grid.setdefault(cell, []).append(i)
    offsets = np.array(np.meshgrid(*([[-1, 0, 1]] * n_a), indexing="ij")).reshape(n_a, -1).T
    tries = np.zeros(n, int)

    def attempt(i: int, j: int) -> bool:
        """Close sample i from assembly j (-1: the reference): one step, else small ones."""
        tries[i] += 1
        if j < 0:
            theta0, S0, mode0, u0 = ref, S_ref, mode_ref, np.zeros(n_a)
        else:
            theta0, S0, mode0, u0 = out["joints"][j], out["S"][j], modes[j], U[j]
        fine = min(_MAX_STEPS, math.ceil(float(np.max(np.abs(U[i] - u0))) / _STEP))
        for steps in (1, fine) if fine > 1 else (1,):
            theta, C, status = block.close_from(Qa[i], theta0, S0, mode0, steps)
            if status == "ok":
                S, J_pin, P, smin, ratio, modes[i] = block.analyse(theta, C)
                out["ok"][i], out["limits"][i] = True, False
                out["joints"][i], out["S"][i], out["J_pin"][i] = theta, S, J_pin
                out["positions"][i] = P
                out["passive_sigma_min"][i], out["parallel"][i] = smin, ratio
                return True
            if status == "limits":
                out["limits"][i] = True
                break
        return False

    # a flood fill through the samples: the ones near the reference from it, then each newly
    # assembled sample continues to its unassembled neighbours (nearest first)
    queue: deque[int] = deque()
    radius = np.max(np.abs(U), axis=1)
    for i in np.argsort(radius, kind="stable"):
        if radius[i] > 2 * h:
            break
        if attempt(int(i), -1):
            queue.append(int(i))

    def flood() -> None:
        while queue:
            j = queue.popleft()
            near = [
                i
                for off in offsets
                for i in grid.get(tuple(cells[j] + off), ())
                if not out["ok"][i] and tries[i] < _TRIES
            ]
            if not near:
                continue
            d = np.max(np.abs(U[near] - U[j]), axis=1)
            for k in np.argsort(d, kind="stable"):
                i = near[k]
                if not out["ok"][i] and tries[i] < _TRIES and attempt(i, j):
                    queue.append(i)

    flood()
    # gaps wider than a cell (random samples leave some, in one dimension often): each sample
    # not tried yet and within the bridge distance of an assembly is tried from the nearest
    while True:
        untried = np.flatnonzero((tries == 0) & ~out["ok"])
        done = np.flatnonzero(out["ok"])
        if untried.size == 0 or done.size == 0:
            break
        d = np.empty(untried.size)
        nearest = np.empty(untried.size, int)
        for a in range(0, untried.size, 256):
            D = np.max(np.abs(U[untried[a : a + 256], None] - U[done][None]), axis=2)
            nearest[a : a + 256] = done[np.argmin(D, axis=1)]
            d[a : a + 256] = D[np.arange(D.shape[0]), np.argmin(D, axis=1)]
        progress = False
        for k in np.argsort(d, kind="stable"):
            if d[k] > max(_BRIDGE * h, _BRIDGE_MIN):
                break
            i = int(untried[k])
            if tries[i] == 0 and not out["ok"][i] and attempt(i, int(nearest[k])):
                queue.append(i)
                flood()
                progress = True
        if not progress:
            break
    return out


def _check_actuated(robot: Robot, configurations: Any) -> np.ndarray:
    loops = robot.loops
    n_a = len(loops.actuated)
    try:
        arr = np.asarray(configurations, dtype=float)
    except (TypeError, ValueError):
        raise InvalidConfiguration(
            f"configurations for robot {robot.name!r} must be numbers"
        ) from None
    if arr.ndim == 1 and arr.size == n_a:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != n_a:
        raise InvalidConfiguration(
            f"configurations for the closed-chain robot {robot.name!r} are its actuated joint "
            f"positions: shape (N, {n_a}) ({', '.join(loops.actuated)}), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        row = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise InvalidConfiguration(
            f"configuration {row} for robot {robot.name!r} is not finite: {arr[row].tolist()}"
        )
    return arr


def _analysed(plan: Any, out: dict, accuracy: float, keep: bool) -> dict:
    """The block's Jacobians over the task rows (n_ok, m, n_a) and their singular values."""
    from robojac.sweep import _task_rows, batch_singular_values

    ok = out["ok"]
    J = _task_rows(plan, out["J_pin"][ok]) @ out["S"][ok]  # (n_ok, m, n_a): no mimic joints
    s, refined = batch_singular_values(J, accuracy)
    return {
        "ok": ok,
        "limits": out["limits"] & ~ok,
        "joints": out["joints"][ok],
        "positions": out["positions"][ok],
        "passive_sigma_min": out["passive_sigma_min"][ok],
        "parallel": out["parallel"][ok],
        "s": s,
        "refined": refined,
        "J": J if keep else None,
    }


_WORKER: dict = {}


def _worker_block(spec: dict, frame, reference, axes, keep: bool, accuracy: float, task):
    """One block on an engine worker: -> (index, analysed block)."""
    from robojac.engine import worker_robot
    from robojac.sweep import _plan

    key = (spec["key"], frame, reference, str(axes))
    if _WORKER.get("key") != key:
        robot = worker_robot(spec)
        _WORKER.clear()
        _WORKER.update(robot=robot, plan=_plan(robot, frame, reference, axes)[0], key=key)
    i, Qa = task
    out = run_block(_WORKER["robot"], _WORKER["plan"], Qa)
    return i, _analysed(_WORKER["plan"], out, accuracy, keep)


def closed_sweep(
    robot: Robot,
    samples: int,
    seed: int | None,
    frame: str | None,
    reference: str,
    workers: int,
    progress: Any,
    *,
    scheduler: str | None,
    client: Any,
    configurations: np.ndarray | None,
    axes: Any,
    near_singular: float,
    accuracy: float,
    keep_jacobians: bool,
):
    """:func:`robojac.sweep.sweep` of a closed-chain robot (arguments checked there; see the
    module docstring). ``configurations`` are (N, n_a) actuated positions.

    Returns:
        A :class:`robojac.sweep.SweepResult` over the assembled samples, with ``q`` the
        actuated positions, ``dof_names`` the actuated joints and ``closed`` a
        :class:`ClosedSweep`.
    """
    from robojac.sweep import _CHUNK, SweepResult, _metrics, _plan, _positive_int, _progress

    start = time.perf_counter()
    loops = robot.loops
    plan, rows, plane = _plan(robot, frame, reference, axes)
    a_idx = loops.actuated_index
    if configurations is None:
        samples = _positive_int(samples, "samples")
        Qa = robot.random_configurations(samples, np.random.default_rng(seed))[:, a_idx]
    else:
        Qa = _check_actuated(robot, configurations).copy()
        seed = None
    N = Qa.shape[0]
    blocks = [(i, min(i + _CHUNK, N)) for i in range(0, N, _CHUNK)]
    results: list[dict | None] = [None] * len(blocks)
    bar = _progress(progress, N, f"sweep {robot.name}")

    def store(i: int, res: dict) -> None:
        results[i] = res
        if bar is not None:
            bar.update(res["ok"].size)

    remote = scheduler is not None or client is not None
    used = 1 if workers == 1 or len(blocks) == 1 else min(workers, len(blocks))
    if used == 1 and not remote:
        for i, (a, b) in enumerate(blocks):
            store(i, _analysed(plan, run_block(robot, plan, Qa[a:b]), accuracy, keep_jacobians))
    else:
        from robojac.engine import Engine, robot_spec

        args = (robot_spec(robot), frame, reference, axes, keep_jacobians, accuracy)
        tasks = [(i, (i, Qa[a:b])) for i, (a, b) in enumerate(blocks)]
        with Engine(workers=None if remote else used, scheduler=scheduler, client=client) as engine:
            used = engine.workers
            engine.run(_worker_block, args, tasks, lambda i, r: store(*r), label="sweep")
    if bar is not None:
        bar.close()
    done = [r for r in results if r is not None]
    ok = np.concatenate([r["ok"] for r in done]) if done else np.zeros(0, bool)
    k = min(plan.m, len(loops.actuated))

    def cat(key: str, shape: tuple) -> np.ndarray:
        parts = [r[key] for r in done]
        return np.concatenate(parts) if parts else np.zeros((0, *shape))

    s = cat("s", (k,))
    manip, cond = _metrics(s)
    limits = np.concatenate([r["limits"] for r in done]) if done else np.zeros(0, bool)
    closed = ClosedSweep(
        actuated=tuple(loops.actuated),
        joint_names=tuple(robot.dof_names),
        mobility=int(loops.mobility),
        joints=cat("joints", (robot.dof,)),
        dropped=Qa[~ok],
        dropped_outside_limits=int(limits.sum()),
        passive_sigma_min=cat("passive_sigma_min", ()),
        parallel_inverse_condition=cat("parallel", ()),
    )
    jac = cat("J", (plan.m, len(loops.actuated))) if keep_jacobians else None
    arrays = [Qa, s, manip, cond, jac, closed.joints, closed.dropped]
    arrays += [closed.passive_sigma_min, closed.parallel_inverse_condition]
    q = Qa[ok]
    positions = cat("positions", (3,))
    refined = np.concatenate([r["refined"] for r in done]) if done else np.zeros(0, bool)
    for arr in (*arrays, q, positions, refined):
        if arr is not None:
            arr.flags.writeable = False
    if not ok.any():
        raise AssemblyError(
            f"sweep: none of the {N} samples of the closed-chain robot {robot.name!r} could be "
            "assembled (actuated joints: " + ", ".join(loops.actuated) + ")"
        )
    return SweepResult(
        robot=robot.name,
        frame=robot.model.frames[plan.fid].name,
        reference=plan.reference,
        rows=rows,
        dof_names=tuple(loops.actuated),
        seed=seed,
        q=q,
        positions=positions,
        singular_values=s,
        manipulability=manip,
        condition_number=cond,
        refined=refined,
        jacobians=jac,
        near_singular_threshold=float(near_singular),
        seconds=time.perf_counter() - start,
        workers=used,
        plane=plane,
        closed=closed,
    )
