"""Capability maps: the reachable approach directions of each voxel as a cone (Zacharias et al.).

Zacharias, Borst and Hirzinger ("Capturing robot workspace structure: representing robot
capabilities", IROS 2007), and Reuleaux's ``map_creator`` after them, summarise which
directions a voxel is reachable from by a shape: a cone whose apex is the voxel's centre,
given by its axis and opening angle, chosen to minimise the shape fit error

    SFE = (r + v) / R

where ``R`` is the number of reachable directions, ``r`` those outside the cone and ``v`` the
unreachable ones inside it. Here, per voxel:

* the directions are the map's approach directions (the frame's z axis of each orientation,
  a Fibonacci lattice); a direction counts as reachable when at least one of its rolls is;
* the axes tried are the normalised mean of the reachable directions, the centre of their
  smallest enclosing ball (Badoiu and Clarkson's iteration, :data:`ENCLOSING_STEPS` steps:
  for a set within a hemisphere, the axis of the narrowest cone that holds it, which the mean
  misses when the directions are spread unevenly) and every lattice direction, in that order;
* for each axis, every cut of the directions sorted by their angle to it is a cone, its
  half-opening angle halfway between the farthest direction inside and the nearest one
  outside (the boundary's best estimate on the lattice), but for the cut that leaves none
  outside: that is the sphere, kept for the voxels reached from every direction;
* the cone of least SFE wins (exactly: SFE's numerator is an integer), then the narrowest
  (half-angles within :data:`ANGLE_TIE` tied), then the earliest candidate;
* a voxel that reaches no direction has no cone (axis, angle and error NaN); one that reaches
  every direction is the full sphere: angle ``pi``, error 0, axis NaN (every axis fits).

The axis is the approach direction itself (the direction the frame's z axis points along,
into the voxel), not the side the tool comes from. The cones are the fields ``cone_axis (V, 3)``,
``cone_angle (V,)`` [rad] and ``cone_error (V,)`` of ``reach.npz``, and the rows of
``/Capability/capability_dataset`` in ``reach.h5`` (:mod:`robojac.reach_io`).

Planar maps. Every orientation of a planar map shares one approach direction (the frame's
neutral one, turned about the plane's normal), so a cone of approach directions would be
that single direction. What varies is the angle ``phi`` of the turn: the "cone" of a planar
map is the arc of reachable ``phi``: ``axis = (cos phi0, sin phi0, 0)`` (``phi0`` the arc's
middle, relative to the frame's neutral orientation) and ``angle`` its half-width [rad], fitted
by the same rule on the unit vectors ``(cos phi_k, sin phi_k, 0)``. A position map (one
orientation) has no cone: every entry NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ANGLE_TIE = 1e-9
"""Cone half-angles closer than this count as tied, as do directions this close in angle to
an axis (no cut between them) [rad]."""

ENCLOSING_STEPS = 200
"""Steps of Badoiu and Clarkson's smallest-enclosing-ball iteration (its error falls as
1 / sqrt(steps); 200 separated every test cap of 30 to 150 degrees on 400 and 2000
directions, 50 did not always)."""

_BATCH_ENTRIES = 4_000_000  # booleans per batch of voxels x candidate axes x directions


@dataclass(frozen=True)
class CapabilityCones:
    """Per voxel, the cone of reachable directions (module docstring).

    Attributes:
        kind: ``"cone"`` (a 6-D map: approach directions), ``"arc"`` (planar: angles about the
            plane's normal) or ``"none"`` (a position map: no orientations).
        directions: (N, 3) unit directions, world frame (planar: ``(cos phi, sin phi, 0)``).
        reached: (V, N) bool: which directions each voxel reaches (any roll).
        axis: (V, 3) unit cone axis, world frame; NaN where no or every direction is reached.
        angle: (V,) half-opening angle [rad], in (0, pi), ``pi`` exactly where every
            direction is reached (the sphere), NaN where none is.
        error: (V,) shape fit error SFE = (r + v) / R [-]; NaN where none is reached.
    """

    kind: str
    directions: np.ndarray
    reached: np.ndarray
    axis: np.ndarray
    angle: np.ndarray
    error: np.ndarray

    def summary(self) -> dict:
        """``reach.json``'s capability: the voxels with a cone (some directions reached, not
        all) and their mean half-angle [deg], the voxels reached from every direction, and the
        mean fit error over both."""
        some = np.isfinite(self.angle)
        full = some & (self.angle >= math.pi)
        part = some & ~full
        return {
            "capability_kind": self.kind,
            "capability_voxels_cones": int(part.sum()),
            "capability_voxels_all_directions": int(full.sum()),
            "capability_cone_angle_mean_deg": float(np.degrees(self.angle[part].mean()))
            if part.any()
            else None,
            "capability_cone_error_mean": float(self.error[some].mean()) if some.any() else None,
        }


def _cut_angles(theta_sorted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half-angles of the cones that hold the first ``i + 1`` directions of each sorted row,
    and whether that cut is allowed (no direction tied in angle with the next one).

    Args:
        theta_sorted: (..., N) angles to an axis, ascending along the last axis [rad].
    """
    nxt = np.concatenate(
        [theta_sorted[..., 1:], np.full((*theta_sorted.shape[:-1], 1), math.pi)], axis=-1
    )
    alpha = 0.5 * (theta_sorted + nxt)
    alpha[..., -1] = math.pi
    ok = np.ones(theta_sorted.shape, dtype=bool)
    ok[..., :-1] = theta_sorted[..., 1:] - theta_sorted[..., :-1] > ANGLE_TIE
    return alpha, ok


def _enclosing_axis(U: np.ndarray, m: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Unit centres of the smallest balls holding each row's reached directions
    (Badoiu-Clarkson: step towards the farthest point by 1 / (t + 1)). -> (B, 3).

    Args:
        U: (N, 3) unit directions; ``m`` (B, N) bool, each row with a reached direction;
        start: (B, 3) starting centres.
    """
    c = np.array(start, dtype=float)
    for t in range(1, ENCLOSING_STEPS + 1):
        # |u - c|^2 = 1 + |c|^2 - 2 u.c: the farthest reached direction has the least u.c
        # (the first within ANGLE_TIE of it: symmetric direction sets tie in exact arithmetic,
        # and the last bits must not pick another one on another machine)
        uc = np.where(m, c @ U.T, np.inf)
        far = np.argmax(uc <= uc.min(axis=1, keepdims=True) + ANGLE_TIE, axis=1)
        c += (U[far] - c) / (t + 1)
    norm = np.linalg.norm(c, axis=1, keepdims=True)
    return c / np.where(norm > 0, norm, 1.0)


def _sorted_cuts(U: np.ndarray, m: np.ndarray, axes: np.ndarray) -> tuple:
    """Per voxel, one candidate axis each: (B, N) reached flags in order of angle to the axis,
    the cuts' half-angles and whether each cut is allowed."""
    th = np.arccos(np.clip(axes @ U.T, -1.0, 1.0))  # (B, N)
    o = np.argsort(th, axis=1, kind="stable")
    alpha, ok = _cut_angles(np.take_along_axis(th, o, axis=1))
    return np.take_along_axis(m, o, axis=1), alpha, ok


def _best_cuts(inside: np.ndarray, alpha: np.ndarray, ok: np.ndarray) -> tuple:
    """The best cone of each voxel over its candidates (module docstring's rule).

    Args:
        inside: (B, C, N) bool: the voxel reaches the ``i``-th direction nearest candidate ``c``.
        alpha: (B, C, N) half-angle of the cut after ``i``; ``ok`` (B, C, N) allowed cuts.

    Returns:
        ``(c, i, numerator)``: (B,) the winning candidate, cut, and SFE numerator ``r + v``.
    """
    B, C, N = inside.shape
    reached = np.cumsum(inside, axis=2)  # (B, C, N) reachable directions in the cone
    R = reached[:, :1, -1:]  # (B, 1, 1)
    num = R - reached + (np.arange(1, N + 1) - reached)  # r + v, an integer
    num = np.where(ok, num, np.iinfo(np.int64).max).reshape(B, C * N)
    a = alpha.reshape(B, C * N)
    best = num == num.min(axis=1, keepdims=True)
    a_best = np.where(best, a, np.inf)
    best &= a_best <= a_best.min(axis=1, keepdims=True) + ANGLE_TIE
    flat = np.argmax(best, axis=1)  # the first entry: candidate order, then cut order
    rows = np.arange(B)
    return flat // N, flat % N, num[rows, flat]


def fit_cones(directions: np.ndarray, reached: np.ndarray) -> tuple:
    """The least-SFE cone of each row of ``reached`` (module docstring).

    Args:
        directions: (N, 3) unit directions.
        reached: (V, N) bool.

    Returns:
        ``(axis (V, 3), angle (V,) [rad], error (V,) [-])``.
    """
    U = np.asarray(directions, dtype=float)
    M = np.asarray(reached, dtype=bool)
    V, N = M.shape
    axis = np.full((V, 3), np.nan)
    angle = np.full(V, np.nan)
    error = np.full(V, np.nan)
    count = M.sum(axis=1)
    angle[count == N] = math.pi
    error[count == N] = 0.0
    todo = np.flatnonzero((count > 0) & (count < N))
    if not len(todo):
        return axis, angle, error
    theta = np.arccos(np.clip(U @ U.T, -1.0, 1.0))  # (N, N): row c, angle to direction j
    order = np.argsort(theta, axis=1, kind="stable")
    lat_sorted = np.take_along_axis(theta, order, axis=1)
    lat_alpha, lat_ok = _cut_angles(lat_sorted)
    lat_ok[:, -1] = False  # the cut that takes in every direction: the sphere, for full rows
    batch = max(1, _BATCH_ENTRIES // ((N + 2) * N))
    for a in range(0, len(todo), batch):
        v = todo[a : a + batch]
        m = M[v]  # (B, N)
        mean = (m.astype(float) @ U) / count[v, None]
        norm = np.linalg.norm(mean, axis=1, keepdims=True)
        # a mean that cancels (directions all round) is no axis: its candidate never wins
        has_mean = norm[:, 0] > 1e-9
        mean = np.where(has_mean[:, None], mean / np.where(norm > 0, norm, 1.0), U[:1])
        ball = _enclosing_axis(U, m, mean)
        per_voxel = [(mean, has_mean), (ball, np.ones(len(v), dtype=bool))]
        inside, alpha, ok = [], [], []
        for axes_v, valid in per_voxel:
            i_v, a_v, ok_v = _sorted_cuts(U, m, axes_v)
            inside.append(i_v[:, None])
            alpha.append(a_v[:, None])
            ok_v[:, -1] = False
            ok.append((ok_v & valid[:, None])[:, None])
        inside.append(m[:, order])  # (B, N, N)
        alpha.append(np.broadcast_to(lat_alpha, (len(v), N, N)))
        ok.append(np.broadcast_to(lat_ok, (len(v), N, N)))
        inside, alpha, ok = (np.concatenate(x, axis=1) for x in (inside, alpha, ok))
        c, i, num = _best_cuts(inside, alpha, ok)
        rows = np.arange(len(v))
        cand = np.concatenate([mean[:, None], ball[:, None], np.broadcast_to(U, (len(v), N, 3))], 1)
        axis[v] = cand[rows, c]
        angle[v] = alpha[rows, c, i]
        error[v] = num / count[v]
    return axis, angle, error


def map_directions(kind: str, rotations: np.ndarray, orientations: int, rolls: int) -> np.ndarray:
    """The unit directions a map's cones are fitted on (module docstring). -> (N, 3).

    Args:
        kind: the map's kind (``"pose"``, ``"planar"``, ``"position"``).
        rotations: (K, 3, 3) the map's orientations (direction-major, ``rolls`` per direction).
        orientations: directions (planar: angles); ``rolls`` turns about each.
    """
    if kind == "pose":
        return np.asarray(rotations)[:: max(1, int(rolls)), :, 2].copy()
    if kind == "planar":
        rel = np.asarray(rotations) @ np.asarray(rotations)[0].T  # Rz(phi_k)
        phi = np.arctan2(rel[:, 1, 0], rel[:, 0, 0])
        return np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    return np.zeros((0, 3))


def capability_cones(
    kind: str,
    rotations: np.ndarray,
    reachable: np.ndarray,
    orientations: int,
    rolls: int,
    fitted: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> CapabilityCones:
    """The cones of a map's voxels from its ``reachable`` (V, K) rows (module docstring).

    Args:
        kind, rotations, orientations, rolls: the map's (:func:`map_directions`).
        reachable: (V, K) bool.
        fitted: ``(axis, angle, error)`` already fitted (read back from ``reach.npz``), used
            as they are when their shapes fit; else the cones are fitted here.
    """
    reachable = np.asarray(reachable, dtype=bool)
    V = len(reachable)
    U = map_directions(kind, rotations, orientations, rolls)
    if kind not in ("pose", "planar") or not len(U):
        nan = np.full(V, np.nan)
        return CapabilityCones("none", U, np.zeros((V, 0), bool), np.full((V, 3), np.nan), nan, nan)
    per = reachable.shape[1] // len(U)
    reached = reachable.reshape(V, len(U), per).any(axis=2)
    shapes = ((V, 3), (V,), (V,))
    if fitted is not None and all(np.shape(a) == sh for a, sh in zip(fitted, shapes)):
        axis, angle, error = (np.asarray(a, dtype=float) for a in fitted)
    else:
        axis, angle, error = fit_cones(U, reached)
    return CapabilityCones(
        kind="cone" if kind == "pose" else "arc",
        directions=U,
        reached=reached,
        axis=axis,
        angle=angle,
        error=error,
    )


def rotation_x_to(axis: np.ndarray) -> np.ndarray:
    """(V, 3, 3) rotations taking the x axis onto each unit ``axis`` (V, 3) by the smallest
    turn (about ``x cross axis``; half a turn about z for ``-x``); identity for a NaN axis."""
    a = np.asarray(axis, dtype=float)
    out = np.tile(np.eye(3), (len(a), 1, 1))
    for n, d in enumerate(a):
        if not np.all(np.isfinite(d)):
            continue
        c = float(np.clip(d[0], -1.0, 1.0))
        w = np.array([0.0, -d[2], d[1]])  # x cross d
        s = float(np.linalg.norm(w))
        if s < 1e-12:
            out[n] = np.eye(3) if c > 0 else np.diag([-1.0, -1.0, 1.0])
            continue
        k = w / s
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        out[n] = np.eye(3) + s * K + (1 - c) * (K @ K)
    return out
