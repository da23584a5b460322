"""Where to put the robot: inverse reachability from a map, confirmed with real IK.

A base placement is ``(x, y, yaw)`` on the floor (the robot's world frame moved to
``(x, y, z_floor)`` and turned by ``yaw`` about the vertical). A task pose ``T`` (world) seen
from a base ``B`` is ``B^-1 T``; the map answers for it by its nearest sample: the voxel whose
centre is nearest the position (none outside the map: unreachable) and, in it, the map
orientation nearest the pose's (largest ``trace(R_k^T R)``). Every candidate of a grid over the
floor (the map's resolution, every task within the map's reach bound) and ``yaw_steps`` yaws is
scored by how many task poses land on a reachable map pose, then by the mean manipulability of
those voxels. The best ``confirm`` candidates are then solved for real: :func:`robojac.reach.
reachable` on the task poses in the base frame (independent forward-kinematics check), and the
placement that reaches the most task poses (then the highest mean manipulability at the
solutions) is the answer.

A planar map is the robot's plane: a task pose off it (its height above the floor not the
plane's, or its frame tilted out of the turns about the plane's normal) is refused, naming
the pose, rather than moved onto the plane. The tolerances are the map's own IK tolerances
(``position_tolerance``, ``orientation_tolerance``; 1e-6 m and 1e-6 rad by default): the
robot cannot leave its plane at all, so the voxel size (which only samples x and y) is no
measure of what it can reach, and any larger slack would let the confirmation report as
reached a pose the robot misses by that much.
"""

from __future__ import annotations

import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robojac._ties import TIE_RTOL, first_max_index, order_descending
from robojac.exceptions import InvalidArgument
from robojac.model import Robot
from robojac.reach import ReachabilityMap, reachable


@dataclass(frozen=True)
class Placement:
    """One base placement and how it serves the task.

    Attributes:
        x, y: base position on the floor [m]; ``yaw`` its turn about the vertical [rad].
        map_reached: task poses whose nearest map pose is reachable.
        map_manipulability: mean max-manipulability of those voxels.
        reached: task poses solved by IK (None before confirmation).
        q: (T, dof) joint positions reaching each task pose (NaN where not), when confirmed.
        manipulability: mean Yoshikawa manipulability at the solutions (confirmed).
    """

    x: float
    y: float
    yaw: float
    map_reached: int
    map_manipulability: float
    reached: int | None = None
    q: np.ndarray | None = None
    manipulability: float | None = None

    def to_dict(self) -> dict:
        return {
            "x": self.x,
            "y": self.y,
            "yaw": self.yaw,
            "map_reached": self.map_reached,
            "map_manipulability": self.map_manipulability,
            "reached": self.reached,
            "q": None
            if self.q is None
            else [None if np.isnan(r).any() else r.tolist() for r in self.q],
            "manipulability": self.manipulability,
        }


@dataclass(frozen=True)
class PlacementResult:
    """The answer of :func:`place`.

    Attributes:
        robot, frame: the map's robot and frame; ``tasks`` the number of task poses.
        ranking: the best candidates by the map, best first (``confirm`` of them confirmed).
        best: the confirmed best placement.
        candidates: (C, 5) every candidate ``x, y, yaw, map_reached, map_manipulability``.
        floor: the floor height the base stands on [m].
    """

    robot: str
    frame: str
    tasks: int
    ranking: tuple[Placement, ...]
    best: Placement
    candidates: np.ndarray
    floor: float

    def to_dict(self) -> dict:
        return {
            "robot": self.robot,
            "frame": self.frame,
            "tasks": self.tasks,
            "floor": self.floor,
            "candidates": len(self.candidates),
            "best": self.best.to_dict(),
            "ranking": [p.to_dict() for p in self.ranking],
        }


def read_task(path: str | os.PathLike) -> np.ndarray:
    """Task poses from a JSON file: a list (or ``{"poses": [...]}``) of 4x4 matrices or of
    ``{"position": [x, y, z]}`` with at most one of ``rpy``, ``quaternion`` (w, x, y, z) or
    ``rotation``. -> (T, 4, 4).

    Raises:
        InvalidArgument: unreadable file, or an entry that is not a pose (named by its index).
    """
    from robojac.ik import target_pose

    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidArgument(f"{p}: cannot read the task: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise InvalidArgument(f"{p}: not JSON: {exc}") from None
    if isinstance(data, dict):
        data = data.get("poses")
    if not isinstance(data, list) or not data:
        raise InvalidArgument(f"{p}: expected a non-empty list of poses (or {{'poses': [...]}})")
    out = []
    for i, entry in enumerate(data):
        try:
            if isinstance(entry, dict):
                unknown = set(entry) - {"position", "rpy", "quaternion", "rotation"}
                if unknown or "position" not in entry:
                    raise InvalidArgument(
                        "needs 'position' and at most one of rpy, quaternion, rotation"
                        + (f" (unknown: {', '.join(sorted(unknown))})" if unknown else "")
                    )
                out.append(target_pose(**entry).homogeneous)
            else:
                H = np.array(entry, dtype=float)
                if H.shape != (4, 4):
                    raise InvalidArgument(f"a matrix pose must be 4x4, got shape {H.shape}")
                out.append(target_pose(H[:3, 3], rotation=H[:3, :3]).homogeneous)
        except (InvalidArgument, TypeError, ValueError) as exc:
            raise InvalidArgument(f"{p}: pose {i}: {exc}") from None
    return np.array(out)


def _rz(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    R = np.zeros((len(t), 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    return R


def _in_base(tasks: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, z: float):
    """Task poses seen from each base: -> positions (C, T, 3), rotations (C, T, 3, 3)."""
    RzT = np.transpose(_rz(yaw), (0, 2, 1))  # (C, 3, 3)
    d = tasks[None, :, :3, 3] - np.stack([x, y, np.full_like(x, z)], axis=1)[:, None, :]
    P = np.einsum("cij,ctj->cti", RzT, d)
    R = np.einsum("cij,tjk->ctik", RzT, tasks[:, :3, :3])
    return P, R


class _Lookup:
    """Nearest map sample of poses expressed in the robot's base frame."""

    def __init__(self, m: ReachabilityMap) -> None:
        self.m = m
        self.ijk = np.round(m.centers / m.resolution).astype(np.int64)
        self.lo = self.ijk.min(0)
        size = self.ijk.max(0) - self.lo + 1
        self.table = np.full(tuple(size), -1, dtype=np.int64)
        self.table[tuple((self.ijk - self.lo).T)] = np.arange(len(self.ijk))
        self.Rk = m.rotations.reshape(len(m.rotations), 9)  # (K, 9)

    def voxel(self, P: np.ndarray) -> np.ndarray:
        ijk = np.round(P / self.m.resolution).astype(np.int64) - self.lo
        if self.m.kind == "planar":  # the plane: the height is the map's own
            ijk[..., 2] = 0
        inside = np.all((ijk >= 0) & (ijk < np.array(self.table.shape)), axis=-1)
        v = np.full(P.shape[:-1], -1, dtype=np.int64)
        v[inside] = self.table[tuple(ijk[inside].T)]
        return v

    def orientation(self, R: np.ndarray) -> np.ndarray:
        s = R.reshape(-1, 9) @ self.Rk.T  # trace(R Rk^T): largest for the nearest sample
        # the first sample within the tie rule of the row's best (as _ties.first_max_index)
        tol = TIE_RTOL * np.abs(s).max(axis=1, keepdims=True)
        near = s >= s.max(axis=1, keepdims=True) - tol
        return np.argmax(near, axis=1).reshape(R.shape[:-2])


def _score(look: _Lookup, tasks: np.ndarray, cand: np.ndarray, z: float):
    m = look.m
    reached = np.zeros(len(cand), dtype=np.int64)
    manip = np.zeros(len(cand))
    step = max(1, 200_000 // max(1, len(tasks)))
    for a in range(0, len(cand), step):
        c = cand[a : a + step]
        P, R = _in_base(tasks, c[:, 0], c[:, 1], c[:, 2], z)
        v = look.voxel(P)
        k = look.orientation(R)
        ok = v >= 0
        hit = np.zeros(v.shape, dtype=bool)
        hit[ok] = m.reachable[v[ok], k[ok]]
        reached[a : a + step] = hit.sum(1)
        mm = np.where(hit, m.manipulability[np.maximum(v, 0)], 0.0)
        manip[a : a + step] = mm.sum(1) / np.maximum(1, hit.sum(1))
    return reached, manip


def _rank(reached: np.ndarray, manip: np.ndarray) -> np.ndarray:
    """Candidate indices, most task poses reached first; among equal counts the larger mean
    manipulability first, values within the tie rule (:mod:`robojac._ties`) in index order."""
    groups = [np.flatnonzero(reached == c) for c in np.unique(reached)[::-1]]
    return np.concatenate([idx[order_descending(manip[idx])] for idx in groups])


def require_on_plane(m: ReachabilityMap, tasks: np.ndarray, floor: float) -> None:
    """Refuse task poses off a planar map's plane (module docstring).

    Args:
        m: a planar map; ``tasks`` (T, 4, 4) task poses, world frame; ``floor`` the height the
            base stands on [m] (a base turns about the vertical only, so heights and tilts are
            the same from every candidate).

    Raises:
        InvalidArgument: the first pose off the plane, by index, with its height (or tilt)
            against the plane's.
    """
    plane = float(m.centers[0, 2]) if len(m.centers) else 0.0  # in the robot's frame [m]
    tol_p = float(m.budget.get("position_tolerance") or 1e-6)
    tol_r = float(m.budget.get("orientation_tolerance") or 1e-6)
    height = tasks[:, 2, 3] - floor  # (T,) above the floor: the robot's frame
    off = np.flatnonzero(np.abs(height - plane) > tol_p)
    if len(off):
        i = int(off[0])
        hint = ""
        if np.ptp(tasks[:, 2, 3]) <= tol_p:  # one height for all: a floor that fits them
            hint = f"; every task pose is at z = {tasks[0, 2, 3]:.6g} m: --floor "
            hint += f"{tasks[0, 2, 3] - plane:.6g} puts the plane there"
        raise InvalidArgument(
            f"task pose {i} is {height[i]:.6g} m above the floor (z = {tasks[i, 2, 3]:.6g} m, "
            f"floor {floor:g} m) but the planar map's plane is at {plane:.6g} m: off by "
            f"{height[i] - plane:.3g} m, more than the map's position tolerance {tol_p:g} m "
            f"(a planar robot cannot leave its plane; {len(off)} of {len(tasks)} task poses "
            f"are off it){hint}"
        )
    # the plane's normal in the frame's own axes, from the map's neutral orientation
    n_frame = m.rotations[0].T @ np.array([0.0, 0.0, 1.0])
    tilt = np.arccos(np.clip(tasks[:, :3, :3] @ n_frame @ np.array([0.0, 0.0, 1.0]), -1, 1))
    off = np.flatnonzero(tilt > tol_r)
    if len(off):
        i = int(off[0])
        raise InvalidArgument(
            f"task pose {i} is tilted {math.degrees(tilt[i]):.4g} deg out of the planar map's "
            f"plane (its orientations turn about the vertical only), more than the map's "
            f"orientation tolerance {tol_r:g} rad ({len(off)} of {len(tasks)} task poses)"
        )


def place(
    robot: Robot,
    m: ReachabilityMap,
    tasks: np.ndarray,
    *,
    yaw_steps: int = 36,
    step: float | None = None,
    floor: float = 0.0,
    confirm: int = 5,
    restarts: int = 20,
) -> PlacementResult:
    """Rank base placements for ``tasks`` by the map, confirm the best with IK.

    Args:
        robot: the map's robot (its frame ``m.frame``).
        m: a reachability map of it.
        tasks: (T, 4, 4) task poses, world frame.
        yaw_steps: yaws tried, ``2 pi i / yaw_steps``.
        step: grid step of the base positions [m] (default the map's resolution).
        floor: height of the floor the base stands on [m].
        confirm: candidates solved by IK.
        restarts: IK restarts per task pose when confirming.

    Raises:
        InvalidArgument: a map of another robot, bad counts, no candidate; a task pose off a
            planar map's plane (named by its index, with its height against the plane's).
    """
    if m.robot != robot.name or len(m.dof_names) not in (0, robot.dof):
        raise InvalidArgument(f"the map is of robot {m.robot!r}, not {robot.name!r}")
    tasks = np.asarray(tasks, dtype=float)
    if tasks.ndim != 3 or tasks.shape[1:] != (4, 4) or not len(tasks):
        raise InvalidArgument(f"tasks: expected (T, 4, 4) poses, got shape {tasks.shape}")
    for value, what in ((yaw_steps, "yaw_steps"), (confirm, "confirm")):
        if int(value) != value or value < 1:
            raise InvalidArgument(f"{what} must be a positive integer, got {value!r}")
    if m.kind == "planar":
        require_on_plane(m, tasks, float(floor))
    h = float(step if step is not None else m.resolution)
    if not h > 0:
        raise InvalidArgument(f"step must be a positive length [m], got {step!r}")
    look = _Lookup(m)
    # the base must see every task within the reach bound: |task - base_origin| <= radius
    r = m.radius
    lo = tasks[:, :2, 3].max(0) - r - np.abs(m.base[:2]).max()
    hi = tasks[:, :2, 3].min(0) + r + np.abs(m.base[:2]).max()
    if np.any(lo > hi):
        raise InvalidArgument(
            f"no base position has every task pose within the reach bound ({r:.3g} m)"
        )
    xs = np.arange(math.floor(lo[0] / h), math.ceil(hi[0] / h) + 1) * h
    ys = np.arange(math.floor(lo[1] / h), math.ceil(hi[1] / h) + 1) * h
    yaws = 2 * math.pi * np.arange(int(yaw_steps)) / int(yaw_steps)
    X, Y, W = np.meshgrid(xs, ys, yaws, indexing="ij")
    cand = np.stack([X.ravel(), Y.ravel(), W.ravel()], axis=1)
    reached, manip = _score(look, tasks, cand, floor)
    order = _rank(reached, manip)
    top = order[: int(confirm)]
    confirmed = []
    from robojac.reach import _ROWS, _yoshikawa

    fid = robot.frame_id(m.frame)
    rows = [_ROWS[a] for a in m.axes]
    for i in top:
        x, y, yaw = cand[i]
        P, R = _in_base(tasks, np.array([x]), np.array([y]), np.array([yaw]), floor)
        T = np.tile(np.eye(4), (len(tasks), 1, 1))
        T[:, :3, :3], T[:, :3, 3] = R[0], P[0]
        poses = T[:, :3, 3] if m.kind == "position" else T
        res = reachable(robot, poses, m.frame, m.axes, restarts=restarts)
        mu = _yoshikawa(robot, fid, rows, res.q[res.reachable]) if res.reachable.any() else []
        confirmed.append(
            Placement(
                x=float(x),
                y=float(y),
                yaw=float(yaw),
                map_reached=int(reached[i]),
                map_manipulability=float(manip[i]),
                reached=int(res.reachable.sum()),
                q=res.q,
                manipulability=float(np.mean(mu)) if len(mu) else 0.0,
            )
        )
    most = [p for p in confirmed if p.reached == max(c.reached for c in confirmed)]
    best = most[first_max_index([p.manipulability for p in most])]
    return PlacementResult(
        robot=robot.name,
        frame=m.frame,
        tasks=len(tasks),
        ranking=tuple(confirmed),
        best=best,
        candidates=np.column_stack([cand, reached, manip]),
        floor=float(floor),
    )


def plot_placement(result: PlacementResult, tasks: np.ndarray, *, dpi: int = 110) -> bytes:
    """The candidates on the floor (best over yaw, coloured by task poses reached), the task
    positions and the confirmed best base with its heading (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = result.candidates
    xy = np.round(c[:, :2], 9)
    keys, inv = np.unique(xy, axis=0, return_inverse=True)
    best_here = np.zeros(len(keys))
    np.maximum.at(best_here, inv.ravel(), c[:, 3])
    fig, ax = plt.subplots(figsize=(6, 5), dpi=dpi)
    sc = ax.scatter(
        keys[:, 0], keys[:, 1], c=best_here, cmap="viridis", vmin=0, vmax=result.tasks,
        marker="s", s=12,
    )  # fmt: skip
    fig.colorbar(sc, label="task poses reachable (map, best yaw)")
    ax.plot(tasks[:, 0, 3], tasks[:, 1, 3], "r*", ms=10, label="task poses")
    b = result.best
    ax.plot(
        [b.x], [b.y], "wo", mec="k", ms=9, label=f"best base ({b.reached}/{result.tasks} by IK)"
    )
    ax.arrow(b.x, b.y, 0.15 * math.cos(b.yaw), 0.15 * math.sin(b.yaw), color="k", width=0.01)
    for p in result.ranking:
        if p is not b:
            ax.plot([p.x], [p.y], "o", mfc="none", mec="w", ms=7)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_title(f"{result.robot} {result.frame}: base placements", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()
