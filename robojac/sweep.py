"""Batched workspace sweeps: ``sweep(robot, samples=N, seed=S) -> SweepResult``.

A sweep samples configurations uniformly within the joint limits and computes, for each one,
the frame Jacobian, its singular values, Yoshikawa's manipulability and the condition number.

How it stays fast (``scripts/bench_sweep.py`` measures it against the alternatives):

* Pinocchio's ``q`` is built for all samples at once with numpy (cos/sin for continuous joints,
  mimic followers from their leaders), not with ``robot.to_pinocchio`` per sample.
* The only per-configuration Python is one call to ``pin.computeFrameJacobian`` (which runs
  the forward kinematics itself) written into a preallocated ``(chunk, 6, nv)`` stack, with one
  reused ``pin.Data``; the frame position is copied out of ``data.oMf`` in the same loop.
* The singular values come from ONE batched ``np.linalg.eigvalsh`` over the Gram matrices of
  the stack -- ``J J^T`` or ``J^T J``, whichever is smaller -- instead of one SVD per matrix
  (``sigma_i = sqrt(lambda_i)``; about twice as cheap as a batched ``np.linalg.svd``).

Accuracy of the Gram route: eigenvalues of ``G = J J^T`` carry an absolute error of about
``eps * sigma_max^2``, so ``sigma_i`` has a relative error of about ``eps * (sigma_max /
sigma_i)^2`` -- negligible for well-conditioned Jacobians, useless near a singularity. Every
configuration whose bound ``eps * kappa^2`` exceeds ``accuracy`` (default ``1e-10``, i.e.
condition numbers above ~670) is therefore recomputed with ``np.linalg.svd`` (a few percent of
a typical sweep), so every singular value agrees with LAPACK's SVD to ``accuracy`` relative
(tested to 1e-9 against a per-configuration loop). ``accuracy=0`` uses the SVD everywhere,
``accuracy=inf`` never.
"""

from __future__ import annotations

import io
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from robojac._ties import order_ascending
from robojac.exceptions import InvalidArgument, InvalidConfiguration
from robojac.jacobian import _PIN_REFERENCE, check_reference
from robojac.model import Robot
from robojac.planar import Plane

DEFAULT_SAMPLES = 10_000
DEFAULT_NEAR_SINGULAR = 1e-2
"""Default threshold on the inverse condition number ``sigma_min / sigma_max``."""
DEFAULT_ACCURACY = 1e-10
"""Default relative accuracy of the singular values (see the module docstring)."""

_CHUNK = 4096  # configurations per block: bounds memory, gives the progress bar its steps
_EPS = float(np.finfo(float).eps)
_AUTO_PROGRESS_SAMPLES = 50_000

Progress = bool | Callable[[int, int], None] | None

# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class Distribution:
    """Order statistics of one per-configuration quantity over a sweep (NaN-free samples).

    Attributes:
        min, p5, p25, median, p75, p95, max, mean: in the quantity's unit.
    """

    min: float
    p5: float
    p25: float
    median: float
    p75: float
    p95: float
    max: float
    mean: float

    @classmethod
    def of(cls, values: np.ndarray) -> Distribution:
        v = np.asarray(values, dtype=float)
        v = v[~np.isnan(v)]
        if v.size == 0:
            return cls(*([math.nan] * 8))
        with np.errstate(invalid="ignore", over="ignore"):
            # condition numbers are inf at exact singularities: interpolating between two
            # infs gives nan, which here means inf
            p = np.percentile(v, [0, 5, 25, 50, 75, 95, 100])
            p[np.isnan(p)] = np.inf
            mean = float(np.mean(v))
        return cls(*(float(x) for x in p), mean=mean)

    def to_dict(self) -> dict:
        return {
            "min": self.min,
            "p5": self.p5,
            "p25": self.p25,
            "median": self.median,
            "p75": self.p75,
            "p95": self.p95,
            "max": self.max,
            "mean": self.mean,
        }


@dataclass(frozen=True)
class SingularSample:
    """One of the most singular configurations a sweep found.

    Attributes:
        index: row in the sweep's arrays.
        q: (dof,) user joint positions [rad or m].
        position: (3,) frame position in the world [m].
        sigma_min: smallest singular value [mixed m/s, rad/s per joint rate].
        inverse_condition: ``sigma_min / sigma_max`` (0 = singular, 1 = isotropic).
        manipulability: product of the singular values.
    """

    index: int
    q: np.ndarray
    position: np.ndarray
    sigma_min: float
    inverse_condition: float
    manipulability: float

    def to_dict(self) -> dict:
        return {
            "index": self.index,
            "q": self.q.tolist(),
            "position": self.position.tolist(),
            "sigma_min": self.sigma_min,
            "inverse_condition": self.inverse_condition,
            "manipulability": self.manipulability,
        }


@dataclass(frozen=True)
class SweepSummary:
    """What ``robojac sweep`` prints (and ``--json`` / ``sweep.json`` hold).

    Attributes:
        robot, frame, reference: what was swept; ``rows`` the Jacobian rows used.
        samples: number of configurations; ``seed`` the sampling seed (None if given).
        dof_names: the joint order of ``q``.
        manipulability, condition_number, sigma_min, sigma_max: distributions over the sweep
            (``condition_number`` is inf at exact singularities).
        near_singular_threshold: threshold on ``sigma_min / sigma_max``.
        near_singular_count, near_singular_fraction: configurations below it.
        most_singular: the configurations with the smallest ``sigma_min / sigma_max``.
        position_min, position_max: (3,) bounding box of the frame positions [m].
        refined_fraction: share of configurations whose singular values were recomputed with
            an SVD for accuracy (see the module docstring).
        seconds: wall time of the sweep [s]; ``workers`` the processes used.
        plane: the plane of a planar mechanism when its planar task was chosen by default.
        closed: for a closed-chain robot, the samples drawn, assembled and dropped and the
            passive constraint block's measures
            (:class:`robojac.closed_sweep.ClosedSweepSummary`); None for an open chain.
    """

    robot: str
    frame: str
    reference: str
    rows: tuple[str, ...]
    samples: int
    seed: int | None
    dof_names: tuple[str, ...]
    manipulability: Distribution
    condition_number: Distribution
    sigma_min: Distribution
    sigma_max: Distribution
    near_singular_threshold: float
    near_singular_count: int
    near_singular_fraction: float
    most_singular: tuple[SingularSample, ...]
    position_min: np.ndarray
    position_max: np.ndarray
    refined_fraction: float
    seconds: float
    workers: int = 1
    plane: Plane | None = None
    closed: Any = None  # robojac.closed_sweep.ClosedSweepSummary | None

    @property
    def display_scales(self) -> dict[str, float]:
        """What each quantity is compared with to decide that a value is zero to rounding
        (``robojac._io.zero_to_rounding``) in human output: singular values with the largest
        sigma_max of the sweep, manipulabilities with the largest manipulability, position
        coordinates with the largest coordinate, ``sigma_min / sigma_max`` with 1."""
        pos = np.concatenate([self.position_min, self.position_max])
        return {
            "manipulability": float(self.manipulability.max),
            "sigma_min": float(self.sigma_max.max),
            "sigma_max": float(self.sigma_max.max),
            "inverse_condition": 1.0,
            "position": float(np.max(np.abs(pos))) if np.all(np.isfinite(pos)) else 0.0,
        }

    def to_dict(self) -> dict:
        return {
            "robot": self.robot,
            "frame": self.frame,
            "reference": self.reference,
            "rows": list(self.rows),
            "samples": self.samples,
            "seed": self.seed,
            "dof_names": list(self.dof_names),
            "manipulability": self.manipulability.to_dict(),
            "condition_number": self.condition_number.to_dict(),
            "sigma_min": self.sigma_min.to_dict(),
            "sigma_max": self.sigma_max.to_dict(),
            "near_singular_threshold": self.near_singular_threshold,
            "near_singular_count": self.near_singular_count,
            "near_singular_fraction": self.near_singular_fraction,
            "most_singular": [s.to_dict() for s in self.most_singular],
            "position_min": self.position_min.tolist(),
            "position_max": self.position_max.tolist(),
            "refined_fraction": self.refined_fraction,
            "seconds": self.seconds,
            "workers": self.workers,
            "planar": self.plane.to_dict() if self.plane is not None else None,
            "closed_chain": self.closed.to_dict() if self.closed is not None else None,
        }


@dataclass(frozen=True)
class SweepResult:
    """Per-configuration results of :func:`sweep`. Arrays are read-only.

    Attributes:
        robot: robot name; ``frame`` the swept frame; ``reference`` the Jacobian's reference.
        rows: the Jacobian rows used (labels of ``robojac.jacobian.ROW_LABELS``).
        dof_names: (dof,) joint order of ``q``.
        seed: the sampling seed (None when configurations were given).
        q: (N, dof) user joint positions [rad or m].
        positions: (N, 3) frame positions in the world [m].
        singular_values: (N, k) descending, k = min(rows, dof) [mixed m/s, rad/s per rate].
        manipulability: (N,) Yoshikawa's ``sqrt(det(J J^T))`` = product of the singular values.
        condition_number: (N,) ``sigma_max / sigma_min`` (inf where sigma_min = 0).
        refined: (N,) bool, singular values recomputed with an SVD for accuracy.
        jacobians: (N, rows, dof) the Jacobians when ``keep_jacobians=True``, else None.
        near_singular_threshold: threshold on ``sigma_min / sigma_max`` for the summary.
        seconds: wall time [s].
        workers: processes that computed the sweep (1: this one).
        plane: the plane of a planar mechanism when its planar task was chosen by default
            (``axes`` not given; ``rows`` are then its task rows), else None.
        closed: for a closed-chain robot (:mod:`robojac.closed_sweep`), the assemblies, the
            dropped samples and the passive constraint block's measures; ``q`` then holds the
            (N, n_a) actuated positions of the N assembled samples, ``dof_names`` the actuated
            joints and the Jacobians one column per actuator. None for an open chain.
    """

    robot: str
    frame: str
    reference: str
    rows: tuple[str, ...]
    dof_names: tuple[str, ...]
    seed: int | None
    q: np.ndarray
    positions: np.ndarray
    singular_values: np.ndarray
    manipulability: np.ndarray
    condition_number: np.ndarray
    refined: np.ndarray
    jacobians: np.ndarray | None = None
    near_singular_threshold: float = DEFAULT_NEAR_SINGULAR
    seconds: float = 0.0
    workers: int = 1
    plane: Plane | None = None
    closed: Any = None  # robojac.closed_sweep.ClosedSweep | None

    @property
    def samples(self) -> int:
        return int(self.q.shape[0])

    @property
    def sigma_min(self) -> np.ndarray:
        """(N,) smallest singular value: the distance to the nearest singular Jacobian."""
        return self.singular_values[:, -1]

    @property
    def inverse_condition(self) -> np.ndarray:
        """(N,) ``sigma_min / sigma_max`` in [0, 1] (0 where the Jacobian is zero)."""
        smax = self.singular_values[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(smax > 0, self.singular_values[:, -1] / smax, 0.0)
        return out

    @property
    def near_singular(self) -> np.ndarray:
        """(N,) bool: ``sigma_min / sigma_max < near_singular_threshold``."""
        return self.inverse_condition < self.near_singular_threshold

    def most_singular(self, n: int = 5) -> tuple[SingularSample, ...]:
        """The ``n`` configurations with the smallest ``sigma_min / sigma_max``."""
        inv = self.inverse_condition
        n = max(0, min(int(n), self.samples))
        idx = order_ascending(inv)[:n]
        return tuple(
            SingularSample(
                index=int(i),
                q=self.q[i].copy(),
                position=self.positions[i].copy(),
                sigma_min=float(self.singular_values[i, -1]),
                inverse_condition=float(inv[i]),
                manipulability=float(self.manipulability[i]),
            )
            for i in idx
        )

    def summary(self, top: int = 5) -> SweepSummary:
        """Distributions, the ``top`` most singular configurations and the near-singular
        fraction."""
        near = self.near_singular
        n = self.samples
        return SweepSummary(
            robot=self.robot,
            frame=self.frame,
            reference=self.reference,
            rows=self.rows,
            samples=n,
            seed=self.seed,
            dof_names=self.dof_names,
            manipulability=Distribution.of(self.manipulability),
            condition_number=Distribution.of(self.condition_number),
            sigma_min=Distribution.of(self.singular_values[:, -1]),
            sigma_max=Distribution.of(self.singular_values[:, 0]),
            near_singular_threshold=self.near_singular_threshold,
            near_singular_count=int(near.sum()),
            near_singular_fraction=float(near.mean()) if n else 0.0,
            most_singular=self.most_singular(top),
            position_min=self.positions.min(axis=0) if n else np.full(3, np.nan),
            position_max=self.positions.max(axis=0) if n else np.full(3, np.nan),
            refined_fraction=float(self.refined.mean()) if n else 0.0,
            seconds=self.seconds,
            workers=self.workers,
            plane=self.plane,
            closed=(
                self.closed.summary(self.near_singular_threshold)
                if self.closed is not None
                else None
            ),
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """The per-configuration arrays by name (what ``sweep.npz`` holds)."""
        out = {
            "q": self.q,
            "positions": self.positions,
            "singular_values": self.singular_values,
            "manipulability": self.manipulability,
            "condition_number": self.condition_number,
            "refined": self.refined,
            "dof_names": np.array(self.dof_names),
            "rows": np.array(self.rows),
        }
        if self.jacobians is not None:
            out["jacobians"] = self.jacobians
        if self.closed is not None:
            out.update(self.closed.arrays())
        return out

    def to_dict(self, arrays: bool = False) -> dict:
        """The summary (``summary().to_dict()``), plus the arrays as lists if ``arrays``."""
        out = self.summary().to_dict()
        if arrays:
            out["arrays"] = {k: v.tolist() for k, v in self.arrays().items()}
        return out


# --------------------------------------------------------------------------------------------
# Linear algebra over stacks


def batch_singular_values(
    J: np.ndarray, accuracy: float = DEFAULT_ACCURACY
) -> tuple[np.ndarray, np.ndarray]:
    """Singular values of a stack of matrices through their Gram matrices.

    Args:
        J: (N, m, n) stack.
        accuracy: relative accuracy wanted; matrices whose Gram-route error bound
            ``eps * (sigma_max / sigma_min)^2`` exceeds it are recomputed with
            ``np.linalg.svd`` (``0``: SVD everywhere; ``inf``: never).

    Returns:
        ``(s, refined)``: (N, min(m, n)) singular values in descending order and (N,) bool,
        True where the SVD was used.
    """
    J = np.asarray(J, dtype=float)
    if J.ndim != 3:
        raise InvalidArgument(f"expected an (N, m, n) stack of matrices, got shape {J.shape}")
    N, m, n = J.shape
    if N == 0 or min(m, n) == 0:
        return np.zeros((N, min(m, n))), np.zeros(N, dtype=bool)
    if accuracy <= 0:
        return np.linalg.svd(J, compute_uv=False), np.ones(N, dtype=bool)
    Jt = J.transpose(0, 2, 1)
    G = J @ Jt if m <= n else Jt @ J  # (N, k, k), the smaller side
    lam = np.linalg.eigvalsh(G)  # ascending
    s = np.sqrt(np.maximum(lam[:, ::-1], 0.0))
    smax = s[:, 0]
    smin = s[:, -1]
    if math.isinf(accuracy):
        return s, np.zeros(N, dtype=bool)
    # eps * kappa^2 > accuracy, written without dividing (smin may be 0)
    refined = _EPS * smax * smax > accuracy * smin * smin
    if refined.any():
        s[refined] = np.linalg.svd(J[refined], compute_uv=False)
    return s, refined


def _metrics(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(manipulability, condition number) from (N, k) descending singular values."""
    manip = np.prod(s, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = s[:, 0] / s[:, -1]
    cond[s[:, -1] == 0] = np.inf
    return manip, cond


# --------------------------------------------------------------------------------------------
# Pinocchio q for many configurations


def pinocchio_configurations(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """Vectorised :meth:`Robot.to_pinocchio`: (N, dof) user joint positions -> (N, nq)."""
    Q = _check_configurations(robot, Q)
    N = Q.shape[0]
    QP = np.zeros((N, robot.nq))
    by_name = {j.name: j for j in robot.joints}
    for j in robot.joints:
        if j.mimic is None:
            x = Q[:, j.dof_index : j.dof_index + j.nv]
        else:
            lead = by_name[j.mimic.leader]
            x = j.mimic.multiplier * Q[:, lead.dof_index : lead.dof_index + 1] + j.mimic.offset
        out = QP[:, j.idx_q : j.idx_q + j.nq]
        if j.type == "continuous":
            out[:, 0] = np.cos(x[:, 0])
            out[:, 1] = np.sin(x[:, 0])
        elif j.type == "planar":
            out[:, 0:2] = x[:, 0:2]
            out[:, 2] = np.cos(x[:, 2])
            out[:, 3] = np.sin(x[:, 2])
        elif j.type == "floating":
            out[:, 0:3] = x[:, 0:3]
            out[:, 3:7] = _quaternions_xyzw(x[:, 3:6])
        else:
            out[:] = x
    return QP


def _quaternions_xyzw(r: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vectors -> (N, 4) unit quaternions (x, y, z, w), as ``pin.exp3``."""
    angle = np.linalg.norm(r, axis=1)
    # sin(a/2)/a without dividing by zero: 0.5 * sinc(a / 2pi) (np.sinc is sin(pi x)/(pi x))
    k = 0.5 * np.sinc(angle / (2 * np.pi))
    return np.concatenate([r * k[:, None], np.cos(angle / 2)[:, None]], axis=1)


def _check_configurations(robot: Robot, Q: Any) -> np.ndarray:
    try:
        arr = np.asarray(Q, dtype=float)
    except (TypeError, ValueError):
        raise InvalidConfiguration(
            f"configurations for robot {robot.name!r} must be numbers"
        ) from None
    if arr.ndim == 1 and robot.dof == arr.size:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != robot.dof:
        raise InvalidConfiguration(
            f"configurations for robot {robot.name!r} must have shape (N, {robot.dof}) "
            f"({', '.join(robot.dof_names)}), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        row = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise InvalidConfiguration(
            f"configuration {row} for robot {robot.name!r} is not finite: {arr[row].tolist()}"
        )
    return arr


# --------------------------------------------------------------------------------------------
# The sweep


@dataclass(frozen=True)
class _Plan:
    """What every block of a sweep needs, built once (and rebuilt in each worker)."""

    reference: str  # canonical (check_reference)
    fid: int
    pin_ref: Any
    rows: np.ndarray | None  # indices into Pinocchio's (v; omega) rows; None = all, in order
    selection: np.ndarray | None  # (m, 6) task rows as combinations of Pinocchio's; or None
    columns: np.ndarray | None  # nv indices forming the user columns; None = identity map
    mimic: tuple[tuple[int, int, float], ...]  # (user column, pin column, multiplier)
    m: int
    dof: int
    nv: int
    # Singular values straight from Pinocchio's columns (no fold): true when no mimic follower
    # moves the frame (its column is then zero, so J_pin has the user J's nonzero singular
    # values) and min(m, nv) = min(m, dof).
    direct: bool


def _plan(robot: Robot, frame: str | None, reference: str, axes: Any) -> tuple[_Plan, tuple]:
    from robojac.singularity import task_for  # one spelling of task axes across robojac

    ref = check_reference(reference)
    fid = robot.frame_id(frame)
    task = task_for(robot, frame, ref, axes)
    chosen = task.labels
    rows = selection = None
    if task.rows is not None:
        pin_rows = list(task.rows)
        # Pinocchio rows are (v; omega); the book's screw order is (omega; s) of the WORLD twist
        if ref == "screw":
            pin_rows = [(i + 3) % 6 for i in pin_rows]
        rows = None if pin_rows == list(range(6)) else np.array(pin_rows)
    else:  # a tilted plane's task: combinations of rows (same swap of halves for screw)
        selection = np.roll(task.matrix, 3, axis=1) if ref == "screw" else task.matrix
    M = robot.velocity_map
    nv, dof = M.shape
    columns: np.ndarray | None = None
    mimic: list[tuple[int, int, float]] = []
    if not (nv == dof and np.array_equal(M, np.eye(nv))):
        cols = np.zeros(dof, dtype=int)
        by_name = {j.name: j for j in robot.joints}
        for j in robot.joints:
            if j.mimic is None:
                cols[j.dof_index : j.dof_index + j.nv] = np.arange(j.idx_v, j.idx_v + j.nv)
            else:
                leader = by_name[j.mimic.leader]
                mimic.append((leader.dof_index, j.idx_v, float(j.mimic.multiplier)))
        columns = cols
    support = set(robot.model.supports[robot.model.frames[fid].parentJoint])
    follower_moves_frame = any(j.mimic is not None and j.pin_id in support for j in robot.joints)
    direct = columns is None or (not follower_moves_frame and len(chosen) <= dof)
    pin_ref = _PIN_REFERENCE["world" if ref == "screw" else ref]
    plan = _Plan(
        ref, fid, pin_ref, rows, selection, columns, tuple(mimic), len(chosen), dof, nv, direct
    )
    return plan, tuple(chosen), task.plane


def _fill_block(
    model: pin.Model,
    data: pin.Data,
    plan: _Plan,
    QP: np.ndarray,
    J_pin: np.ndarray,
    P: np.ndarray,
) -> None:
    """The only per-configuration loop: one ``computeFrameJacobian`` per row of ``QP``,
    written into ``J_pin`` (n, 6, nv); the frame position into ``P`` (n, 3)."""
    cfj = pin.computeFrameJacobian
    fid = plan.fid
    ref = plan.pin_ref
    # A numpy view of data.oMf[fid].translation (eigenpy maps the memory, it does not copy):
    # computeFrameJacobian updates oMf[fid] in place, so copying this view reads the position.
    # `data` outlives the loop and oMf is never reallocated.
    t = data.oMf[fid].translation
    # Pinocchio returns a (6,) vector, not (6, 1), when nv == 1
    blocks = J_pin if model.nv > 1 else J_pin[:, :, 0]
    for q, Ji, Pi in zip(QP, blocks, P):
        Ji[...] = cfj(model, data, q, fid, ref)
        Pi[...] = t


def _user_jacobians(plan: _Plan, J_pin: np.ndarray) -> np.ndarray:
    """(n, 6, nv) Pinocchio frame Jacobians -> (n, m, dof) user Jacobians (rows selected,
    mimic followers folded into their leaders' columns: ``J_pin @ velocity_map``)."""
    J = _task_rows(plan, J_pin)
    if plan.columns is None:
        return J
    out = J[:, :, plan.columns]
    for k, v, mult in plan.mimic:
        out[:, :, k] += mult * J[:, :, v]
    return out


def _task_rows(plan: _Plan, J_pin: np.ndarray) -> np.ndarray:
    """(n, 6, nv) -> (n, m, nv): the task's rows."""
    if plan.selection is not None:
        return plan.selection @ J_pin
    return J_pin if plan.rows is None else J_pin[:, plan.rows, :]


def _run_block(model, data, plan: _Plan, QP, J_pin, P, keep: bool, accuracy: float):
    """One block: Jacobians and positions (into ``P``), then the batched linear algebra.
    Returns (singular values, refined, user Jacobians or None)."""
    Jb = J_pin[: QP.shape[0]]
    _fill_block(model, data, plan, QP, Jb, P)
    if plan.direct:
        s, refined = batch_singular_values(_task_rows(plan, Jb), accuracy)
        return s, refined, (_user_jacobians(plan, Jb) if keep else None)
    J = _user_jacobians(plan, Jb)
    s, refined = batch_singular_values(J, accuracy)
    return s, refined, (J if keep else None)


def sweep(
    robot: Robot,
    samples: int = DEFAULT_SAMPLES,
    seed: int | None = 0,
    frame: str | None = None,
    reference: str = "local_world_aligned",
    workers: int = 1,
    progress: Progress = None,
    *,
    scheduler: str | None = None,
    client: Any = None,
    configurations: np.ndarray | None = None,
    axes: str | Sequence[str] | None = None,
    near_singular: float = DEFAULT_NEAR_SINGULAR,
    accuracy: float = DEFAULT_ACCURACY,
    keep_jacobians: bool = False,
) -> SweepResult:
    """Sample configurations within the limits and analyse the Jacobian of each, batched.

    A closed-chain robot (``robot.loops``) is swept by :func:`robojac.closed_sweep.closed_sweep`:
    its actuated joints are sampled, each sample assembled by continuation (the ones that
    cannot be are dropped and counted in ``result.closed``) and the closed-chain Jacobian (one
    column per actuator) analysed; ``configurations`` are then (N, n_a) actuated positions.

    Args:
        robot: the robot.
        samples: number of configurations (ignored when ``configurations`` is given).
        seed: seed of the uniform sampling (``robot.random_configurations``); same seed, same
            configurations, whatever ``workers`` is.
        frame: frame to analyse (default: the tool frame).
        reference: ``"local_world_aligned"`` (default), ``"local"``, ``"world"`` or
            ``"screw"`` (see :mod:`robojac.jacobian`; singular values of ``local`` and
            ``local_world_aligned`` agree, ``world`` measures the linear velocity at the world
            origin).
        workers: worker processes of a local Dask cluster (:mod:`robojac.engine`, the engine
            of ``robojac reach`` too; each loads the robot from its source; starting them
            costs a second or two). Worth it from about 10^6 samples; 1 runs here.
        progress: ``True`` draws a tqdm bar (rate, time left) on stderr, ``False`` never;
            ``None`` (default) draws it when stderr is a terminal and the sweep is long; a
            callable gets ``(done, total)``.
        scheduler: address of an existing Dask scheduler (``tcp://HOST:PORT``) to run the
            blocks on instead (``workers`` is then ignored).
        client: an existing ``distributed.Client`` to run the blocks on.
        configurations: (N, dof) user joint positions to analyse instead of sampling.
        axes: task rows to keep, spelled as in :func:`robojac.singularity`: ``"x,y,z"`` (the
            position Jacobian), ``"rx,ry,rz"``, ``"x,y,rz"``, ``"all"`` ...; default: the planar
            task of a planar mechanism (``result.plane`` says so), else all six.
        near_singular: threshold on ``sigma_min / sigma_max`` for the summary.
        accuracy: relative accuracy of the singular values (module docstring).
        keep_jacobians: also return the (N, rows, dof) Jacobians.

    Returns:
        :class:`SweepResult`.

    Raises:
        InvalidArgument: bad ``samples``, ``workers``, ``axes`` or thresholds.
        FrameNotFound: unknown ``frame``.
        InvalidConfiguration: ``configurations`` of the wrong shape or not finite.
    """
    start = time.perf_counter()
    if robot.dof == 0:
        raise InvalidArgument(f"robot {robot.name!r} has no degree of freedom to sweep")
    workers = _positive_int(workers, "workers")
    if not (near_singular >= 0 and math.isfinite(near_singular)):
        raise InvalidArgument(f"near_singular must be a finite number >= 0, got {near_singular}")
    if not accuracy >= 0:
        raise InvalidArgument(f"accuracy must be >= 0, got {accuracy}")
    if robot.loops is not None:  # a closed chain: the actuators sampled, each sample assembled
        from robojac.closed_sweep import closed_sweep

        return closed_sweep(
            robot,
            samples,
            seed,
            frame,
            reference,
            workers,
            progress,
            scheduler=scheduler,
            client=client,
            configurations=configurations,
            axes=axes,
            near_singular=near_singular,
            accuracy=accuracy,
            keep_jacobians=keep_jacobians,
        )
    plan, rows, plane = _plan(robot, frame, reference, axes)
    if configurations is None:
        samples = _positive_int(samples, "samples")
        Q = robot.random_configurations(samples, np.random.default_rng(seed))
    else:
        Q = _check_configurations(robot, configurations).copy()
        seed = None
    N = Q.shape[0]
    QP = pinocchio_configurations(robot, Q)
    k = min(plan.m, plan.dof)
    positions = np.empty((N, 3))
    s = np.empty((N, k))
    refined = np.empty(N, dtype=bool)
    jac = np.empty((N, plan.m, plan.dof)) if keep_jacobians else None
    bar = _progress(progress, N, f"sweep {robot.name}")
    blocks = [(i, min(i + _CHUNK, N)) for i in range(0, N, _CHUNK)]

    done = 0

    def store(a: int, b: int, sb, rb, Pb, Jb) -> None:
        nonlocal done
        s[a:b] = sb
        refined[a:b] = rb
        if Pb is not None:
            positions[a:b] = Pb
        if jac is not None:
            jac[a:b] = Jb  # copies: the single-process path reuses its block buffer
        done += b - a
        if bar is not None:
            bar.update(b - a)

    remote = scheduler is not None or client is not None
    used = 1 if workers == 1 or N <= _CHUNK else min(workers, len(blocks))
    if used == 1 and not remote:
        model = robot.model
        data = model.createData()
        J_pin = np.empty((min(_CHUNK, N), 6, plan.nv))
        for a, b in blocks:
            sb, rb, Jb = _run_block(
                model, data, plan, QP[a:b], J_pin, positions[a:b], keep_jacobians, accuracy
            )
            store(a, b, sb, rb, None, Jb)
    else:
        from robojac.engine import Engine, robot_spec

        args = (robot_spec(robot), frame, reference, axes, keep_jacobians, accuracy)
        tasks = [(i, (a, b, QP[a:b])) for i, (a, b) in enumerate(blocks)]
        with Engine(workers=None if remote else used, scheduler=scheduler, client=client) as engine:
            used = engine.workers
            engine.run(_worker_block, args, tasks, lambda i, r: store(*r), label="sweep")
    if bar is not None:
        bar.close()
    manip, cond = _metrics(s)
    for arr in (Q, positions, s, manip, cond, refined, jac):
        if arr is not None:
            arr.flags.writeable = False
    return SweepResult(
        robot=robot.name,
        frame=robot.model.frames[plan.fid].name,
        reference=plan.reference,
        rows=rows,
        dof_names=tuple(robot.dof_names),
        seed=seed,
        q=Q,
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
    )


def _positive_int(value: Any, what: str) -> int:
    try:
        n = int(value)
    except (TypeError, ValueError):
        raise InvalidArgument(f"{what} must be a positive integer, got {value!r}") from None
    if n != value or n < 1:
        raise InvalidArgument(f"{what} must be a positive integer, got {value!r}")
    return n


# --------------------------------------------------------------------------------------------
# Workers (spawned processes: everything they run is importable from this module)


_WORKER: dict = {}  # per worker process: the state of the last (robot, frame, ...) asked for


def _worker_state(spec: dict, frame, reference, axes) -> dict:
    from robojac.engine import worker_robot

    robot = worker_robot(spec)  # loaded once per process
    plan, _, _ = _plan(robot, frame, reference, axes)
    return {
        "model": robot.model,
        "data": robot.model.createData(),
        "plan": plan,
        "J_pin": np.empty((_CHUNK, 6, plan.nv)),
    }


def _worker_block(spec: dict, frame, reference, axes, keep: bool, accuracy: float, task):
    """One block on an engine worker: -> (a, b, s, refined, positions, jacobians)."""
    key = (spec["key"], frame, reference, str(axes), keep, accuracy)
    if _WORKER.get("key") != key:
        _WORKER.clear()
        _WORKER.update(_worker_state(spec, frame, reference, axes), key=key)
    a, b, QP = task
    w = _WORKER
    P = np.empty((b - a, 3))
    s, refined, J = _run_block(w["model"], w["data"], w["plan"], QP, w["J_pin"], P, keep, accuracy)
    return a, b, s, refined, P, J


# --------------------------------------------------------------------------------------------
# Progress


def _progress(progress: Progress, total: int, label: str):
    """A bar with ``update(k)`` and ``close()`` (tqdm, or a callable's wrapper), or None."""
    from robojac.engine import progress_bar

    if progress is None:
        try:
            tty = sys.stderr.isatty()
        except (AttributeError, ValueError):
            tty = False
        progress = tty and total >= _AUTO_PROGRESS_SAMPLES
    return progress_bar(progress, total, label, unit="q")


# --------------------------------------------------------------------------------------------
# Plots and files


def plot_workspace(result: SweepResult, *, max_points: int = 20_000, dpi: int = 110) -> bytes:
    """PNG of the frame positions coloured by manipulability: top view (x, y), side view
    (x, z) and the radial section (sqrt(x^2 + y^2), z). Low manipulability is drawn on top."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    P, w = _plot_subset(result, max_points)
    fig = Figure(figsize=(13, 4.2), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3)
    radius = np.hypot(P[:, 0], P[:, 1])
    views = (
        (P[:, 0], P[:, 1], "x [m]", "y [m]", "top view"),
        (P[:, 0], P[:, 2], "x [m]", "z [m]", "side view"),
        (radius, P[:, 2], "sqrt(x² + y²) [m]", "z [m]", "radial section"),
    )
    sc = None
    for ax, (u, v, xl, yl, title) in zip(axes, views):
        sc = ax.scatter(u, v, c=w, s=2, cmap="viridis", linewidths=0, rasterized=True)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(title)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    fig.colorbar(sc, ax=axes, label="manipulability sqrt(det J J^T)", shrink=0.9)
    fig.suptitle(
        f"{result.robot}: frame {result.frame}, {result.samples} configurations "
        f"({result.reference})"
    )
    return _png(fig)


def _hist_range(values: np.ndarray) -> tuple[float, float]:
    """A histogram range at least a little wide: a value that is constant up to round-off
    (a 1-DoF arm's manipulability, a floating base's condition number) would make matplotlib
    refuse to cut it into bins."""
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    pad = max(1e-6 * max(abs(lo), abs(hi)), 1e-12)
    if hi - lo < 2 * pad:
        lo, hi = lo - pad * 30, hi + pad * 30
    return lo, hi


def plot_histograms(result: SweepResult, *, dpi: int = 110) -> bytes:
    """PNG of the manipulability histogram and of the inverse condition number (log scale),
    with the near-singular threshold marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.8), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.hist(
        result.manipulability, bins=60, range=_hist_range(result.manipulability), color="#3a6ea5"
    )
    ax1.set_xlabel("manipulability sqrt(det J J^T)")
    ax1.set_ylabel("configurations")
    ax1.set_title("manipulability")
    inv = result.inverse_condition
    floor = 1e-12
    logs = np.log10(np.maximum(inv, floor))
    ax2.hist(logs, bins=60, range=_hist_range(logs), color="#a55a3a")
    ax2.axvline(
        math.log10(max(result.near_singular_threshold, floor)),
        color="k",
        ls="--",
        label=f"near singular < {result.near_singular_threshold:g}",
    )
    ax2.set_xlabel("log10(sigma_min / sigma_max)")
    ax2.set_title("inverse condition number")
    ax2.legend(loc="upper left")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    return _png(fig)


def _plot_subset(result: SweepResult, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    n = result.samples
    idx = np.arange(n)
    if n > max_points:
        idx = np.random.default_rng(0).choice(n, max_points, replace=False)
    w = result.manipulability[idx]
    order = np.argsort(-w, kind="stable")  # draw the least manipulable last (on top)
    idx = idx[order]
    return result.positions[idx], result.manipulability[idx]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def write_sweep(result: SweepResult, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``sweep.npz`` (arrays), ``sweep.json`` (summary), ``workspace.png`` and
    ``manipulability.png`` into ``out_dir`` (created), each atomically.

    Returns:
        ``{kind: path}`` of the files written.
    """
    from robojac._io import atomic_write_bytes, atomic_write_text, dumps_json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez_compressed(buf, **result.arrays())
    files = {
        "npz": out / "sweep.npz",
        "json": out / "sweep.json",
        "workspace": out / "workspace.png",
        "histogram": out / "manipulability.png",
    }
    # render everything before writing anything, so a plotting failure leaves no partial set
    payload = {
        "npz": buf.getvalue(),
        "json": dumps_json(result.to_dict()) + "\n",
        "workspace": plot_workspace(result),
        "histogram": plot_histograms(result),
    }
    for kind, path in files.items():
        data = payload[kind]
        if isinstance(data, str):
            atomic_write_text(path, data)
        else:
            atomic_write_bytes(path, data)
    return files
