"""Targets and task axes: building and validating poses, the axes of a task, and the rotation
helpers for many targets at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument

AXES: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")


def target_pose(
    position: Sequence[float] | np.ndarray,
    *,
    rpy: Sequence[float] | np.ndarray | None = None,
    quaternion: Sequence[float] | np.ndarray | None = None,
    rotation: Sequence[Sequence[float]] | np.ndarray | None = None,
) -> pin.SE3:
    """Build a target pose from a position and at most one rotation.

    Args:
        position: (3,) [m] in world axes.
        rpy: (3,) roll, pitch, yaw [rad], URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
        quaternion: (4,) ``(w, x, y, z)``, normalised here.
        rotation: (3, 3) rotation matrix (checked orthonormal within 1e-6).

    Returns:
        The pose (identity rotation when none is given).

    Raises:
        InvalidArgument: wrong sizes, non-finite numbers, several rotations, a zero quaternion or
            a matrix that is not a rotation.
    """
    p = _finite(position, (3,), "target position")
    given = [x is not None for x in (rpy, quaternion, rotation)]
    if sum(given) > 1:
        raise InvalidArgument("give the target rotation once: rpy, quaternion or rotation")
    R = np.eye(3)
    if rpy is not None:
        r = _finite(rpy, (3,), "target rpy")
        R = pin.rpy.rpyToMatrix(float(r[0]), float(r[1]), float(r[2]))
    elif quaternion is not None:
        w = _finite(quaternion, (4,), "target quaternion (w, x, y, z)")
        n = float(np.linalg.norm(w))
        if n < 1e-12:
            raise InvalidArgument("target quaternion (w, x, y, z) is zero")
        w = w / n
        R = pin.Quaternion(float(w[0]), float(w[1]), float(w[2]), float(w[3])).toRotationMatrix()
    elif rotation is not None:
        R = _finite(rotation, (3, 3), "target rotation matrix")
        if np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
            raise InvalidArgument(
                "target rotation matrix is not a rotation (R R^T != I or det < 0)"
            )
    return pin.SE3(np.array(R, dtype=float), p)


def _finite(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgument(f"{what}: not numbers: {value!r}") from None
    if arr.shape != shape:
        raise InvalidArgument(f"{what}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidArgument(f"{what}: must be finite, got {arr.tolist()}")
    return arr


def parse_axes(axes: str | Sequence[str] | None, *, has_rotation: bool = True) -> tuple[str, ...]:
    """Validate task axes: ``"x,y,rz"`` or ``["x", "y", "rz"]`` -> ``("x", "y", "rz")``.

    ``None`` means all six when the target has a rotation, else ``x, y, z``. The result follows
    the order ``x y z rx ry rz``.
    """
    if axes is None:
        return AXES if has_rotation else AXES[:3]
    items = axes.split(",") if isinstance(axes, str) else list(axes)
    names = [str(a).strip().lower() for a in items]
    if not names or any(not a for a in names):
        raise InvalidArgument(f"axes: empty entry in {axes!r}; use a subset of {' '.join(AXES)}")
    for a in names:
        if a not in AXES:
            raise InvalidArgument(f"axes: unknown axis {a!r}; use a subset of {' '.join(AXES)}")
    if len(set(names)) != len(names):
        raise InvalidArgument(f"axes: an axis is given twice in {axes!r}")
    if not has_rotation and any(a.startswith("r") for a in names):
        raise InvalidArgument("axes rx, ry, rz need a target rotation (rpy, quaternion, matrix)")
    return tuple(a for a in AXES if a in names)


def _is_rotation(r0: Sequence[float], r1: Sequence[float], r2: Sequence[float]) -> bool:
    """Whether the matrix of rows r0, r1, r2 (3 floats each, or more: the first 3 count) is
    finite, orthonormal and of determinant +1, within 1e-6 (in Python floats: numpy spends
    microseconds on 3x3 products)."""
    a0, a1, a2, b0, b1, b2, c0, c1, c2 = (
        r0[0],
        r0[1],
        r0[2],
        r1[0],
        r1[1],
        r1[2],
        r2[0],
        r2[1],
        r2[2],
    )
    if not math.isfinite(a0 + a1 + a2 + b0 + b1 + b2 + c0 + c1 + c2):  # NaN, inf
        return False
    det = a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)
    return (
        max(
            abs(a0 * a0 + a1 * a1 + a2 * a2 - 1.0),
            abs(b0 * b0 + b1 * b1 + b2 * b2 - 1.0),
            abs(c0 * c0 + c1 * c1 + c2 * c2 - 1.0),
            abs(a0 * b0 + a1 * b1 + a2 * b2),
            abs(a0 * c0 + a1 * c1 + a2 * c2),
            abs(b0 * c0 + b1 * c1 + b2 * c2),
            abs(det - 1.0),
        )
        <= 1e-6
    )


def _rotations_ok(R: np.ndarray) -> np.ndarray:
    """(N,) whether each of R (N, 3, 3) is orthonormal with determinant +1 within 1e-6 (the
    test of :func:`_is_rotation`, row by row over all N at once: stacked 3x3 products and
    ``numpy.linalg.det`` cost ten times more)."""
    a, b, c = R[:, 0], R[:, 1], R[:, 2]  # the rows, (N, 3) each

    def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]

    det = dot(a, _cross(b, c))
    err = np.abs(dot(a, a) - 1.0)
    for e in (dot(b, b) - 1.0, dot(c, c) - 1.0, dot(a, b), dot(a, c), dot(b, c), det - 1.0):
        err = np.maximum(err, np.abs(e))
    return err <= 1e-6  # NaN compares False


def _as_target_matrix(target: Any) -> tuple[np.ndarray, bool]:
    """-> ((4, 4) homogeneous matrix of the pose, whether a rotation was given), checked as
    :func:`_as_target` checks it (one conversion of a ``pin.SE3``: its ``translation`` and
    ``rotation`` cost one each)."""
    if isinstance(target, pin.SE3):
        H = target.homogeneous
        _check_se3(H)
        return H, True
    pose, has_rotation = _as_target(target)
    return pose.homogeneous, has_rotation


def _check_se3(H: np.ndarray) -> None:
    r0, r1, r2, _ = H.tolist()
    if not (_is_rotation(r0, r1, r2) and math.isfinite(r0[3] + r1[3] + r2[3])):
        raise InvalidArgument(
            "target pinocchio.SE3 does not hold a finite position and a rotation matrix "
            "(R R^T = I and det R = +1 within 1e-6)"
        )


def _as_target(target: Any) -> tuple[pin.SE3, bool]:
    """-> (pose, whether a rotation was given)."""
    if isinstance(target, pin.SE3):
        _check_se3(target.homogeneous)
        return target, True  # read only: the problem copies its position and rotation
    try:
        arr = np.asarray(target, dtype=float) if not isinstance(target, str | bytes) else None
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.shape == (4, 4):
        _finite(arr, (4, 4), "target pose")
        return target_pose(arr[:3, 3], rotation=arr[:3, :3]), True
    if arr is not None and arr.shape == (3,):
        return target_pose(arr), False
    raise InvalidArgument(
        "target must be a pinocchio.SE3, a (4, 4) homogeneous matrix or a (3,) position; "
        "build one with robojac.ik.target_pose(position, rpy=..., quaternion=..., rotation=...)"
    )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (``np.cross`` spends its time on axis checks)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _target_vectors(P: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(n, 12) target vectors of positions P (n, 3) and rotations R (n, 3, 3): the position,
    then R^T row-major (the kernel's layout of a target, and of the seed table's poses;
    ``_Problem`` writes its one vector in place)."""
    out = np.empty((len(P), 12))
    out[:, :3] = P
    out[:, 3:] = np.transpose(R, (0, 2, 1)).reshape(len(P), 9)
    return out


def _as_targets(targets: Any) -> tuple[np.ndarray, np.ndarray, bool]:
    """-> (positions (N, 3), rotations (N, 3, 3), whether rotations were given)."""
    arr = targets if isinstance(targets, np.ndarray) else None
    if (
        arr is None
        and isinstance(targets, Sequence)
        and targets
        and all(isinstance(T, pin.SE3) for T in targets)
    ):
        H = np.array([T.homogeneous for T in targets])  # one conversion per pose
        R = np.ascontiguousarray(H[:, :3, :3])
        ok = np.all(np.isfinite(H), axis=(1, 2))
        ok[ok] = _rotations_ok(R[ok])
        if not ok.all():
            raise InvalidArgument(
                f"targets: pose {int(np.flatnonzero(~ok)[0])} (a pinocchio.SE3) does not hold a "
                "finite position and a rotation matrix"
            )
        return np.ascontiguousarray(H[:, :3, 3]), R, True
    if arr is None:
        try:
            arr = np.array(targets, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgument(
                "targets must be N poses (pinocchio.SE3 or (4, 4)) or N positions (3,), "
                "or an (N, 4, 4) or (N, 3) array"
            ) from None
    arr = np.asarray(arr, dtype=float)
    if arr.ndim == 2 and arr.shape[1] == 3 and len(arr):
        if not np.all(np.isfinite(arr)):
            raise InvalidArgument("targets: positions must be finite")
        return arr.copy(), np.repeat(np.eye(3)[None], len(arr), axis=0), False
    if arr.ndim == 3 and arr.shape[1:] == (4, 4) and len(arr):
        if not np.all(np.isfinite(arr)):
            raise InvalidArgument("targets: poses must be finite")
        R = arr[:, :3, :3]
        bad = ~_rotations_ok(R)
        if bad.any():
            raise InvalidArgument(
                f"targets: pose {int(np.flatnonzero(bad)[0])} does not hold a rotation matrix"
            )
        return arr[:, :3, 3].copy(), R.copy(), True
    raise InvalidArgument(
        f"targets: expected (N, 4, 4) poses or (N, 3) positions with N >= 1, got shape {arr.shape}"
    )
