"""Reachability and capability maps: which poses of the workspace a frame reaches within the
joint limits, with which ``q``, and how dexterously.

Poses. The workspace is cut into cubic voxels of side ``resolution`` whose centres lie on the
grid ``resolution * (i, j, k)`` of the world frame, kept when the centre is within the chain's
reach: ``|c - b| <= L`` where ``b`` is the origin of the chain's first joint (fixed: the base
does not move) and ``L`` bounds the distance from it to the frame (the sum, over the chain, of
the distances between consecutive joint origins and from the last to the frame, plus every
prismatic joint's largest travel: a revolute joint turns the rest of the chain about its own
origin, so those distances never change). No centre outside that ball can be reached, so none
that could be is skipped. Each voxel gets ``K = orientations x rolls`` target orientations:
the frame's z axis along ``orientations`` approach directions spread evenly over the sphere (a
Fibonacci lattice), each with ``rolls`` turns about it; every pose's position is its voxel's
centre. A planar robot (every revolute axis along the world z, every prismatic one across it)
gets a 2-D grid in its plane (at the height of its frame) and ``K = orientations`` angles
``phi_k = 2 pi k / K`` about z, task ``x, y, rz``; ``axes="x,y,z"`` maps positions only (K = 1).

Solving. :func:`reachable` runs :func:`robojac.solve_ik_batch` (the compiled lm with numba,
without the final polish of a target whose every start stalled: on 9,900 UR5 poses it reached
none and cost 7 % of the time) on blocks of poses, each block with its own random stream derived
from ``(seed, block id)``. A map's blocks are fixed groups of whole voxels (about :data:`BLOCK`
poses), numbered along the voxels, and its chunks (the tasks) are runs of whole blocks: a pose's
answer depends on its block and the budget only, never on the chunk size or on which worker ran
it. A map first asks each voxel for its position alone (``x, y, z`` or ``x, y``, same budget): a
voxel whose centre no start reaches has every pose marked unreachable without solving them (it
can only cost false negatives, which ``scripts/bench_reach.py`` measures by re-solving a sample
with a high budget). Success is never the solver's word: ``solve_ik_batch`` checks every ``q``
by a separate Pinocchio forward kinematics (position and orientation within the tolerances on
the task axes, ``q`` within the limits).

Per voxel: the reachability index ``D = 100 * reachable / K`` (Zacharias et al., as Reuleaux),
the capability (its row of ``reachable``: which orientations, and the cone that sums it up:
:meth:`ReachabilityMap.capability_cones`, :mod:`robojac.reach_cones`) and the manipulability
``sqrt(det(J J^T))`` (Yoshikawa) of the task rows of the ``local_world_aligned`` frame Jacobian
at each reachable pose's ``q``, its maximum and mean.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument, RobojacError
from robojac.model import Robot
from robojac.reach_cones import CapabilityCones, capability_cones

# a map's IK restarts per pose (1 + restarts starts). The poses a map asks in full are those of
# voxels whose centre the position pre-pass reaches; on 26,300 of them (UR5 tool0, 526 random
# voxels of the 0.05 m map, 50 orientations) the poses marked unreachable that 100 restarts
# (another seed) reach, against the time of the whole sample (one thread, a shared machine):
# restarts 4: 6.25 %, 0.70 s; 6: 2.82 %, 0.74 s; 8: 1.02 %, 0.86 s; 10: 0.47 %, 0.99 s;
# 12: 0.29 %, 1.06 s; 16: 0.12 %, 1.34 s. 12 keeps the false negatives well under the 1 % a
# map may miss and costs 21 % less than 16.
DEFAULT_RESTARTS = 12
_SEEDED = 3  # solve_ik_batch's own seeded restarts (its table of nearest configurations)
BLOCK = 256  # poses per solve_ik_batch call (the unit of seeding): ~0.4 ms a call is noise
# poses per task. The client's share of a map grows with the tasks, not the poses: a UR5 map at
# 0.08 m (778,750 poses, 2 local workers) cost the client 4.9 CPU-s in 390 tasks of 2048 poses,
# 1.9-2.3 s in 98 of 8192 (~8 ms of scheduling and transfer a task, next to ~0.3 s of IK)
CHUNK_POSES = 8192
_SUPPORTED = ("RX", "RY", "RZ", "RevoluteUnaligned", "RUBX", "RUBY", "RUBZ")
_SUPPORTED += ("RevoluteUnboundedUnaligned", "PX", "PY", "PZ", "PrismaticUnaligned")
_TASKS = {
    ("x", "y", "z", "rx", "ry", "rz"): "pose",
    ("x", "y", "rz"): "planar",
    ("x", "y", "z"): "position",
}


class ReachError(RobojacError):
    """A map's output folder holds a different map (or files robojac did not write)."""


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class Reachability:
    """The answer of :func:`reachable`, one row per pose.

    Attributes:
        reachable: (N,) bool: the independent forward-kinematics check passed.
        q: (N, dof) user joint positions [rad or m] reaching each pose; NaN where unreachable.
        starts: (N,) IK starts spent on each pose (1 + restarts at most).
        frame: the frame placed; ``axes`` the task axes.
    """

    reachable: np.ndarray
    q: np.ndarray
    starts: np.ndarray
    frame: str
    axes: tuple[str, ...]

    def to_dict(self) -> dict:
        return {
            "frame": self.frame,
            "axes": list(self.axes),
            "reachable": self.reachable.tolist(),
            "q": [None if not ok else row.tolist() for ok, row in zip(self.reachable, self.q)],
            "starts": self.starts.tolist(),
        }


@dataclass(frozen=True)
class ReachabilityMap:
    """A reachability and capability map (see the module docstring).

    Attributes:
        robot: robot name; ``frame`` the frame placed; ``axes`` the task axes.
        kind: ``"pose"`` (6-D), ``"planar"`` (x, y, rz in the plane) or ``"position"``.
        resolution: voxel side [m].
        base: (3,) origin of the chain's first joint [m]; ``radius`` the reach bound [m].
        centers: (V, 3) voxel centres [m], world frame (each pose's position).
        rotations: (K, 3, 3) target orientations, world frame.
        reachable: (V, K) bool.
        q: (V, K, dof) joint positions reaching each pose [rad or m], NaN where unreachable.
        index: (V,) reachability index D = 100 reachable / K [%].
        manipulability: (V,) max Yoshikawa manipulability over the voxel's reachable poses
            (0 where none) [m^a rad^b: the task rows' units]; ``manipulability_mean`` the mean.
        budget: the IK budget (``restarts``, ``max_iterations``, tolerances, ``seed``, method).
        seconds: wall time [s]; ``workers`` processes used; ``chunks`` tasks,
            ``chunks_resumed`` of them read back from a previous run.
    """

    robot: str
    frame: str
    axes: tuple[str, ...]
    kind: str
    resolution: float
    orientations: int
    rolls: int
    base: np.ndarray
    radius: float
    centers: np.ndarray
    rotations: np.ndarray
    reachable: np.ndarray
    q: np.ndarray
    index: np.ndarray
    manipulability: np.ndarray
    manipulability_mean: np.ndarray
    dof_names: tuple[str, ...]
    budget: dict
    seconds: float = 0.0
    workers: int = 1
    chunks: int = 1
    chunks_resumed: int = 0
    pose_manipulability: np.ndarray | None = field(default=None, repr=False)

    @property
    def voxels(self) -> int:
        return len(self.centers)

    @property
    def poses(self) -> int:
        return int(self.reachable.size)

    @property
    def fraction_reachable(self) -> float:
        return float(self.reachable.mean()) if self.reachable.size else 0.0

    def capability_cones(self) -> CapabilityCones:
        """Per voxel, the cone of reachable approach directions (planar: the arc of reachable
        angles), fitted by Zacharias' shape fit error: :mod:`robojac.reach_cones`. Computed
        once from ``reachable`` and kept."""
        got = self.__dict__.get("_cones")
        if got is None:
            fitted = self.__dict__.get("_cones_fitted")  # read back from reach.npz
            got = capability_cones(
                self.kind, self.rotations, self.reachable, self.orientations, self.rolls, fitted
            )
            for arr in (got.axis, got.angle, got.error, got.reached):
                arr.flags.writeable = False
            self.__dict__["_cones"] = got  # a cache: frozen fields stay untouched
        return got

    def to_dict(self) -> dict:
        """The summary (``reach.json``, ``robojac reach --json``)."""
        reached = self.index > 0
        return {
            "robot": self.robot,
            "frame": self.frame,
            "axes": list(self.axes),
            "kind": self.kind,
            "resolution": self.resolution,
            "orientations": self.orientations,
            "rolls": self.rolls,
            "orientations_per_voxel": int(self.rotations.shape[0]),
            "voxels": self.voxels,
            "voxels_reachable": int(reached.sum()),
            "poses": self.poses,
            "poses_reachable": int(self.reachable.sum()),
            "fraction_reachable": self.fraction_reachable,
            "index_mean_reachable_voxels": float(self.index[reached].mean())
            if reached.any()
            else 0.0,
            "manipulability_max": float(self.manipulability.max()) if self.voxels else 0.0,
            "base": self.base.tolist(),
            "radius": self.radius,
            "seconds": self.seconds,
            "poses_per_second": self.poses / self.seconds if self.seconds > 0 else None,
            "workers": self.workers,
            "chunks": self.chunks,
            "chunks_resumed": self.chunks_resumed,
            **self.capability_cones().summary(),
            **self.budget,
        }

    def arrays(self) -> dict[str, np.ndarray]:
        """What ``reach.npz`` holds (``cone_*``: :meth:`capability_cones`, recomputed from
        ``reachable`` when a map is read back)."""
        cones = self.capability_cones()
        return {
            "centers": self.centers,
            "rotations": self.rotations,
            "reachable": self.reachable,
            "q": self.q,
            "index": self.index,
            "manipulability": self.manipulability,
            "manipulability_mean": self.manipulability_mean,
            "base": self.base,
            "cone_axis": cones.axis,
            "cone_angle": cones.angle,
            "cone_error": cones.error,
        }


# --------------------------------------------------------------------------------------------
# Deterministic starts


def block_seed(seed: int, block: int) -> int:
    """The random stream of one block: a pure function of ``(seed, block)``."""
    digest = hashlib.sha256(f"robojac.reach {int(seed)} {int(block)}".encode()).digest()
    return int.from_bytes(digest[:8], "little")


# --------------------------------------------------------------------------------------------
# reachable


def _kinematics() -> str:
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is in robojac[fast] and robojac[test]
        return "auto"
    return "numba"


def reachable(
    robot: Robot,
    poses: Any,
    frame: str | None = None,
    axes: str | Sequence[str] | None = None,
    *,
    blocks: np.ndarray | Sequence[int] | None = None,
    q0: np.ndarray | None = None,
    restarts: int = DEFAULT_RESTARTS,
    max_iterations: int | None = None,
    seed: int = 0,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    method: str = "lm",
) -> Reachability:
    """Whether each target pose is reachable within the joint limits, and the ``q`` reaching it.

    The poses are solved block by block, one :func:`robojac.solve_ik_batch` call a block, its
    random restarts seeded by ``(seed, block id)``: a pose's answer depends only on its block
    (which poses, in which order) and the budget, never on how blocks are grouped into calls,
    chunks or workers.

    Args:
        robot: the robot.
        poses: N targets as :func:`robojac.solve_ik_batch` takes them ((N, 4, 4), SE3s, or
            (N, 3) positions for a position-only task).
        frame: the frame to place (default the tool frame).
        axes: task axes (default all six, or ``x, y, z`` for positions).
        blocks: (N,) each pose's block id (integers >= 0); default blocks of
            :data:`BLOCK` consecutive poses.
        q0: (N, dof) each pose's first start [rad or m]; default the zero configuration.
        restarts: restarts per pose (``solve_ik_batch``'s: the first three from its table of
            nearest configurations, the others random).
        max_iterations: iteration budget per pose over all its starts (default 50 a start).
        seed: seed of the random restarts (mixed with each block id).
        position_tolerance, orientation_tolerance: of the independent check [m, rad].
        method: ``"lm"`` or ``"dls"``.

    Returns:
        :class:`Reachability`.

    Raises:
        InvalidArgument: bad budget, blocks of the wrong length, bad targets or axes.
        FrameNotFound: unknown frame.
    """
    from robojac.ik import solve_ik_batch
    from robojac.loops import require_open_chain

    require_open_chain(robot, "reachable")  # the batched IK solves the tree alone
    if int(restarts) != restarts or restarts < 0:
        raise InvalidArgument(f"restarts must be an integer >= 0, got {restarts!r}")
    if not isinstance(poses, np.ndarray):
        poses = list(poses)
    n = len(poses)
    ids = np.arange(n, dtype=np.int64) // BLOCK if blocks is None else np.asarray(blocks)
    if ids.shape != (n,) or (n and (ids.dtype.kind not in "iu" or ids.min() < 0)):
        raise InvalidArgument(f"blocks: expected {n} integer block ids >= 0, got {ids!r}")
    if q0 is not None:
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (n, robot.dof):
            raise InvalidArgument(f"q0: expected ({n}, {robot.dof}) starts, got {q0.shape}")
    kin = _kinematics()
    ok = np.zeros(n, dtype=bool)
    q = np.full((n, robot.dof), np.nan)
    starts = np.zeros(n, dtype=np.int64)
    fname, task_axes = robot.model.frames[robot.frame_id(frame)].name, ()
    for b in np.unique(ids):
        rows = np.flatnonzero(ids == b)
        sub = poses[rows] if isinstance(poses, np.ndarray) else [poses[i] for i in rows]
        res = solve_ik_batch(
            robot, sub, frame=frame, axes=axes, method=method, restarts=int(restarts),
            q0=None if q0 is None else q0[rows],
            max_iterations=max_iterations, seed=block_seed(seed, int(b)),
            position_tolerance=position_tolerance, orientation_tolerance=orientation_tolerance,
            kinematics=kin, classify=False, polish=False,
        )  # fmt: skip
        ok[rows] = res.success
        q[rows[res.success]] = res.q[res.success]
        starts[rows] = res.restarts + 1
        fname, task_axes = res.frame, res.axes
    if not n:
        from robojac.ik import parse_axes

        task_axes = parse_axes(axes)
    return Reachability(reachable=ok, q=q, starts=starts, frame=fname, axes=task_axes)


# --------------------------------------------------------------------------------------------
# Workspace, grid and orientations


@dataclass(frozen=True)
class _Workspace:
    base: np.ndarray  # (3,) [m]
    radius: float  # [m]
    planar: bool
    height: float  # the plane's z [m] (planar)
    R0: np.ndarray  # (3, 3) frame orientation at q = 0


def workspace_bound(robot: Robot, frame: str | None = None) -> _Workspace:
    """The ball that holds every position the frame can take (module docstring).

    Raises:
        InvalidArgument: a floating base, or a joint in the chain that is not revolute,
            continuous or prismatic.
    """
    if robot.floating_base:
        raise InvalidArgument(
            f"robot {robot.name!r} has a floating base: a reachability map needs a fixed base"
        )
    from robojac.loops import require_open_chain

    require_open_chain(robot, "a reachability map")  # its IK and bound treat the tree alone
    model = robot.model
    fid = robot.frame_id(frame)
    fr = model.frames[fid]
    chain = [j for j in model.supports[fr.parentJoint] if j > 0]
    if not chain:
        raise InvalidArgument(f"frame {fr.name!r} of robot {robot.name!r} does not move")
    radius = float(np.linalg.norm(fr.placement.translation))
    dof_index = {name: i for i, name in enumerate(robot.dof_names)}
    axes_world = []
    data = model.createData()
    q0 = robot.to_pinocchio(np.zeros(robot.dof))
    pin.forwardKinematics(model, data, q0)
    pin.updateFramePlacements(model, data)
    planar = True
    for k, j in enumerate(chain):
        jm = model.joints[j]
        kind = jm.shortname().replace("JointModel", "")
        if kind not in _SUPPORTED:
            raise InvalidArgument(
                f"joint {model.names[j]!r} of robot {robot.name!r} is a {kind} joint: a "
                "reachability map handles revolute, continuous and prismatic joints"
            )
        if k > 0:
            radius += float(np.linalg.norm(model.jointPlacements[j].translation))
        if kind.startswith("P"):
            i = dof_index.get(model.names[j])
            if i is not None:
                radius += float(max(abs(robot.lower[i]), abs(robot.upper[i])))
            else:  # a mimic follower: its travel is its leader's, scaled; bound by the limits
                lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
                radius += float(max(abs(lo), abs(hi)))
        axes_world.append((kind, j))
    pin.computeJointJacobians(model, data, q0)
    J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    for kind, j in axes_world:
        col = J[:, model.joints[j].idx_v]
        if kind.startswith("P"):
            planar &= abs(col[2]) < 1e-9 and np.linalg.norm(col[3:]) < 1e-9
        else:
            planar &= np.linalg.norm(col[3:5]) < 1e-9 and abs(abs(col[5]) - 1) < 1e-9
    first = data.oMi[chain[0]]
    base = np.array(first.translation)
    if model.joints[chain[0]].shortname().replace("JointModel", "").startswith("P"):
        # the first joint's own travel moves its origin: take the origin before it
        parent = model.parents[chain[0]]
        base = np.array((data.oMi[parent] * model.jointPlacements[chain[0]]).translation)
    H = data.oMf[fid]
    return _Workspace(
        base=base,
        radius=radius,
        planar=bool(planar),
        height=float(H.translation[2]),
        R0=np.array(H.rotation),
    )


def fibonacci_directions(n: int) -> np.ndarray:
    """(n, 3) unit vectors spread evenly over the sphere (a Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    r = np.sqrt(np.maximum(0.0, 1 - z * z))
    phi = k * math.pi * (3 - math.sqrt(5))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def approach_rotations(directions: np.ndarray, rolls: int = 1) -> np.ndarray:
    """(n * rolls, 3, 3) rotations whose z axis is each direction, turned by ``2 pi r / rolls``
    about it (direction-major)."""
    out = []
    for d in directions:
        a = np.array([1.0, 0, 0]) if abs(d[2]) > 0.9 else np.array([0, 0, 1.0])
        x = np.cross(a, d)
        x /= np.linalg.norm(x)
        y = np.cross(d, x)
        for r in range(rolls):
            t = 2 * math.pi * r / rolls
            c, s = math.cos(t), math.sin(t)
            out.append(np.column_stack([c * x + s * y, -s * x + c * y, d]))
    return np.array(out)


def _rz(phi: np.ndarray) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    R = np.zeros((len(phi), 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    return R


def _task(axes: Any, planar: bool) -> tuple[tuple[str, ...], str]:
    from robojac.ik import parse_axes

    if axes is None:
        t = ("x", "y", "rz") if planar else ("x", "y", "z", "rx", "ry", "rz")
    else:
        t = parse_axes(axes)
    if t not in _TASKS:
        raise InvalidArgument(
            f"a reachability map's axes are all six, x,y,rz (planar) or x,y,z (positions); "
            f"got {','.join(t)}"
        )
    return t, _TASKS[t]


def _grid(ws: _Workspace, resolution: float, kind: str) -> np.ndarray:
    """(V, 3) voxel centres on the grid resolution * (i, j, k) within the reach ball."""
    lo = np.floor((ws.base - ws.radius) / resolution).astype(int)
    hi = np.ceil((ws.base + ws.radius) / resolution).astype(int)
    if kind == "planar":
        i, j = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij")
        c = np.stack([i.ravel() * resolution, j.ravel() * resolution], axis=1)
        keep = np.linalg.norm(c - ws.base[:2], axis=1) <= ws.radius + 1e-12
        c = c[keep]
        return np.column_stack([c, np.full(len(c), ws.height)])
    count = np.prod((hi - lo + 1).astype(float))
    if count > 5e8:
        raise InvalidArgument(
            f"resolution {resolution} m gives {count:.3g} grid points over a reach of "
            f"{ws.radius:.3g} m: choose a coarser resolution"
        )
    ax = [np.arange(lo[d], hi[d] + 1) * resolution for d in range(3)]
    X, Y, Z = np.meshgrid(*ax, indexing="ij")
    c = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    keep = np.linalg.norm(c - ws.base, axis=1) <= ws.radius + 1e-12
    return c[keep]


@dataclass(frozen=True)
class _Plan:
    kind: str
    axes: tuple[str, ...]
    centers: np.ndarray  # (V, 3)
    rotations: np.ndarray  # (K, 3, 3)
    ws: _Workspace
    frame: str


def plan_map(
    robot: Robot,
    resolution: float,
    orientations: int,
    frame: str | None,
    axes: Any,
    rolls: int = 1,
) -> _Plan:
    """The voxels and orientations of a map (no IK)."""
    if not (isinstance(resolution, (int, float)) and math.isfinite(resolution) and resolution > 0):
        raise InvalidArgument(f"resolution must be a positive length [m], got {resolution!r}")
    for value, what in ((orientations, "orientations"), (rolls, "rolls")):
        if int(value) != value or value < 1:
            raise InvalidArgument(f"{what} must be a positive integer, got {value!r}")
    ws = workspace_bound(robot, frame)
    t, kind = _task(axes, ws.planar)
    if kind == "planar" and not ws.planar:
        raise InvalidArgument(
            f"axes x,y,rz: robot {robot.name!r} is not planar in the world x-y plane (every "
            "revolute axis along z, every prismatic axis across it)"
        )
    if kind == "pose":
        rot = approach_rotations(fibonacci_directions(int(orientations)), int(rolls))
    elif kind == "planar":
        phi = 2 * math.pi * np.arange(int(orientations)) / int(orientations)
        phi = np.where(phi > math.pi, phi - 2 * math.pi, phi)
        rot = _rz(phi) @ ws.R0  # the frame's neutral orientation turned by phi about z
    else:
        rot = np.eye(3)[None]
    centers = _grid(ws, float(resolution), kind)
    fname = robot.model.frames[robot.frame_id(frame)].name
    return _Plan(kind=kind, axes=t, centers=centers, rotations=rot, ws=ws, frame=fname)


# --------------------------------------------------------------------------------------------
# One chunk (runs on a worker)


def _targets(centers: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    V, K = len(centers), len(rotations)
    T = np.zeros((V, K, 4, 4))
    T[:, :, :3, :3] = rotations[None]
    T[:, :, :3, 3] = centers[:, None, :]
    T[:, :, 3, 3] = 1.0
    return T.reshape(V * K, 4, 4)


def _yoshikawa(robot: Robot, fid: int, rows: list[int], Q: np.ndarray) -> np.ndarray:
    model = robot.model
    data = model.createData()
    J = np.empty((len(Q), len(rows), model.nv))
    for i, q in enumerate(Q):
        qp = robot.to_pinocchio(q)
        Jf = pin.computeFrameJacobian(model, data, qp, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        J[i] = Jf[rows]
    if not len(Q):
        return np.zeros(0)
    J = J @ robot.velocity_map  # (n, rows, dof): a leader's column includes its followers
    s = np.linalg.svd(J, compute_uv=False)
    return np.prod(s, axis=1) if J.shape[1] <= J.shape[2] else np.zeros(len(Q))


_ROWS = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}


def solve_chunk(spec: dict, params: dict, task: tuple[int, int, np.ndarray]) -> dict:
    """Solve voxels ``lo:hi`` of a map (every orientation); run by a worker.

    -> ``{"lo", "hi", "reachable" (n, K), "q_hit" (h, dof), "manip_hit" (h,)}``: the ``q`` and
    the manipulability of the h reachable poses, in the row-major order of ``reachable``; with
    the cones' ``cone_axis``, ``cone_angle``, ``cone_error`` (n, ...) of a pose or planar map.
    """
    from robojac.engine import worker_robot

    lo, hi, centers = task
    robot = worker_robot(spec)
    rotations = np.asarray(params["rotations"])
    K = len(rotations)
    frame, axes, kind = params["frame"], tuple(params["axes"]), params["kind"]
    budget = dict(
        restarts=params["restarts"], max_iterations=params["max_iterations"],
        seed=params["seed"], position_tolerance=params["position_tolerance"],
        orientation_tolerance=params["orientation_tolerance"], method=params["method"],
    )  # fmt: skip
    n = hi - lo
    ok = np.zeros((n, K), dtype=bool)
    q = np.full((n, K, robot.dof), np.nan)
    manip = np.full((n, K), np.nan)
    vox = np.arange(n)
    group = int(params["group"])  # voxels per block; lo is a multiple of it
    if kind != "position":
        # the position alone first, voxel by voxel (its own random streams: seed + 1)
        pos_axes = ("x", "y") if kind == "planar" else ("x", "y", "z")
        pre = reachable(
            robot, centers if kind != "planar" else _targets(centers, rotations[:1]), frame,
            pos_axes, blocks=(lo + vox) // group, **{**budget, "seed": budget["seed"] + 1},
        )  # fmt: skip
        vox = np.flatnonzero(pre.reachable)
    if len(vox):
        T = _targets(centers[vox], rotations)
        ids = np.repeat((lo + vox) // group, K)
        poses = T[:, :3, 3] if kind == "position" else T
        # each pose starts from the joints that reach its voxel's centre (the pre-pass's):
        # on 12,400 UR5 poses a reached pose takes 11.2 iterations instead of 14.1 from zero
        start = None if kind == "position" else np.repeat(pre.q[vox], K, axis=0)
        r = reachable(robot, poses, frame, axes, blocks=ids, q0=start, **budget)
        ok[vox] = r.reachable.reshape(len(vox), K)
        q[vox] = r.q.reshape(len(vox), K, robot.dof)
        hit = np.flatnonzero(r.reachable)
        m = np.full(len(T), np.nan)
        rows = [_ROWS[a] for a in axes]
        m[hit] = _yoshikawa(robot, robot.frame_id(frame), rows, r.q[hit])
        manip[vox] = m.reshape(len(vox), K)
    # what is reached only: most poses of a map are not, and the client receives every chunk
    out = {"lo": lo, "hi": hi, "reachable": ok, "q_hit": q[ok], "manip_hit": manip[ok]}
    if "orientations" in params:  # the capability cones of these voxels, fitted here
        cones = capability_cones(kind, rotations, ok, params["orientations"], params["rolls"])
        out |= {"cone_axis": cones.axis, "cone_angle": cones.angle, "cone_error": cones.error}
    return out


# --------------------------------------------------------------------------------------------
# reachability_map


def _take_chunk(
    reach: np.ndarray, q: np.ndarray, manip: np.ndarray, a: int, b: int, res: dict
) -> None:
    """Copy a chunk's answer (voxels a:b) into the map's arrays: :func:`solve_chunk`'s reached
    poses only, or (a checkpoint written before) whole ``q`` and ``manipulability``."""
    ok = res["reachable"]
    reach[a:b] = ok
    if "q_hit" in res:
        q[a:b][ok] = res["q_hit"]
        manip[a:b][ok] = res["manip_hit"]
    else:
        q[a:b], manip[a:b] = res["q"], res["manipulability"]


def _take_cones(cones: dict, fitted: np.ndarray, a: int, b: int, res: dict) -> None:
    """Copy a chunk's capability cones (voxels a:b) into the map's, when it has them."""
    if all(k in res for k in cones):
        for k, arr in cones.items():
            arr[a:b] = res[k]
        fitted[a:b] = True


def reachability_map(
    robot: Robot,
    resolution: float = 0.05,
    orientations: int = 50,
    frame: str | None = None,
    axes: str | Sequence[str] | None = None,
    client: Any = None,
    *,
    rolls: int = 1,
    workers: int | None = 1,
    scheduler: str | None = None,
    restarts: int = DEFAULT_RESTARTS,
    max_iterations: int | None = None,
    seed: int = 0,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    method: str = "lm",
    chunk_poses: int = CHUNK_POSES,
    checkpoint: str | os.PathLike | None = None,
    overwrite: bool = False,
    progress: Any = None,
    notify: Callable[[str], None] | None = None,
) -> ReachabilityMap:
    """Build a reachability and capability map (see the module docstring).

    Args:
        robot: the robot (fixed base).
        resolution: voxel side [m].
        orientations: approach directions per voxel (angles, for a planar robot).
        frame: frame to place (default the tool frame).
        axes: ``None`` (all six, or ``x,y,rz`` for a planar robot), ``"x,y,rz"`` or ``"x,y,z"``.
        client: a ``distributed.Client`` to run on (else ``workers`` / ``scheduler``).
        rolls: turns about each approach direction (K = orientations x rolls).
        workers: processes of a local Dask cluster; 1 (default) runs in this process.
        scheduler: address of an existing Dask scheduler.
        restarts, max_iterations, seed, position_tolerance, orientation_tolerance, method:
            the IK budget of every pose (:func:`reachable`).
        chunk_poses: poses per task (whole voxels; part of what defines the chunks).
        checkpoint: a folder where finished chunks are kept (``chunks/``) with the
            arguments that define the map; a run with the same arguments reuses them.
        overwrite: replace a checkpoint made with other arguments instead of refusing.
        progress: True / False / None (a tqdm bar on a terminal) / callable ``(done, total)``.
        notify: called with a line of news (``resumed: N of M chunks already done``).

    Returns:
        :class:`ReachabilityMap`.

    Raises:
        InvalidArgument: bad resolution, counts, budget or axes; a floating base.
        ReachError: ``checkpoint`` holds another map (and not ``overwrite``).
        EngineError: the cluster failed.
    """
    from robojac.engine import Engine, progress_bar, robot_spec
    from robojac.reach_io import Checkpoint

    start = time.perf_counter()
    plan = plan_map(robot, resolution, orientations, frame, axes, rolls)
    if int(chunk_poses) != chunk_poses or chunk_poses < 1:
        raise InvalidArgument(f"chunk_poses must be a positive integer, got {chunk_poses!r}")
    if int(restarts) != restarts or restarts < 0:
        raise InvalidArgument(f"restarts must be an integer >= 0, got {restarts!r}")
    if max_iterations is not None and (int(max_iterations) != max_iterations or max_iterations < 1):
        raise InvalidArgument(f"max_iterations must be a positive integer, got {max_iterations!r}")
    V, K = len(plan.centers), len(plan.rotations)
    budget = {
        "restarts": int(restarts),
        "max_iterations": None if max_iterations is None else int(max_iterations),
        "seed": int(seed),
        "position_tolerance": float(position_tolerance),
        "orientation_tolerance": float(orientation_tolerance),
        "method": method,
    }
    group = max(1, BLOCK // K)  # voxels per block
    params = {
        "group": group,
        "frame": plan.frame,
        "axes": list(plan.axes),
        "kind": plan.kind,
        "rotations": plan.rotations,
        "orientations": int(orientations),
        "rolls": int(rolls),
        **budget,
    }
    per = group * max(1, int(chunk_poses) // (group * K))  # whole blocks per chunk
    bounds = [(a, min(a + per, V)) for a in range(0, V, per)]
    M = len(bounds)
    reach = np.zeros((V, K), dtype=bool)
    q = np.full((V, K, robot.dof), np.nan)
    manip = np.full((V, K), np.nan)
    # the cones the workers fitted (a chunk resumed from an older checkpoint may lack them)
    cones = {"cone_axis": np.full((V, 3), np.nan), "cone_angle": np.full(V, np.nan)}
    cones["cone_error"] = np.full(V, np.nan)
    fitted = np.zeros(V, dtype=bool)
    store = None
    todo = list(range(M))
    if checkpoint is not None:
        key = {
            "robot": robot.name,
            "robot_key": hashlib.sha256(robot.urdf.encode()).hexdigest()[:16],
            "tool": robot.tool_frame,
            "frame": plan.frame,
            "axes": list(plan.axes),
            "resolution": float(resolution),
            "orientations": int(orientations),
            "rolls": int(rolls),
            "chunk_poses": int(chunk_poses),
            **budget,
        }
        store = Checkpoint(checkpoint, key, overwrite)
        todo = []
        for i, (a, b) in enumerate(bounds):
            got = store.load(i, a, b)
            if got is None:
                todo.append(i)
            else:
                _take_chunk(reach, q, manip, a, b, got)
                _take_cones(cones, fitted, a, b, got)
        if notify is not None and len(todo) < M:
            notify(f"resumed: {M - len(todo)} of {M} chunks already done")
    bar = progress_bar(progress, V * K, f"reach {robot.name}", unit="pose")
    if bar is not None and len(todo) < M:
        pending = set(todo)
        bar.update(sum(b - a for i, (a, b) in enumerate(bounds) if i not in pending) * K)

    def on_result(i: int, res: dict) -> None:
        a, b = bounds[i]
        _take_chunk(reach, q, manip, a, b, res)
        _take_cones(cones, fitted, a, b, res)
        if store is not None:
            store.save(i, res)
        if bar is not None:
            bar.update((b - a) * K)

    spec = robot_spec(robot)
    tasks = [
        (i, (bounds[i][0], bounds[i][1], plan.centers[bounds[i][0] : bounds[i][1]])) for i in todo
    ]
    try:
        with Engine(workers=workers, scheduler=scheduler, client=client) as engine:
            used = engine.workers
            engine.run(solve_chunk, (spec, params), tasks, on_result, label="reach")
    finally:
        if bar is not None:
            bar.close()
    index = 100.0 * reach.sum(axis=1) / K
    with np.errstate(invalid="ignore"):
        mmax = np.where(reach.any(axis=1), np.nanmax(np.where(reach, manip, -np.inf), axis=1), 0.0)
        mmean = np.where(
            reach.any(axis=1),
            np.nansum(np.where(reach, manip, 0.0), axis=1) / np.maximum(1, reach.sum(1)),
            0.0,
        )
    for arr in (reach, q, manip, index, mmax, mmean):
        arr.flags.writeable = False
    m = ReachabilityMap(
        robot=robot.name,
        frame=plan.frame,
        axes=plan.axes,
        kind=plan.kind,
        resolution=float(resolution),
        orientations=int(orientations),
        rolls=int(rolls) if plan.kind == "pose" else 1,
        base=plan.ws.base,
        radius=plan.ws.radius,
        centers=plan.centers,
        rotations=plan.rotations,
        reachable=reach,
        q=q,
        index=index,
        manipulability=mmax,
        manipulability_mean=mmean,
        dof_names=tuple(robot.dof_names),
        budget={**budget, "kinematics": _kinematics(), "chunk_poses": int(chunk_poses)},
        seconds=time.perf_counter() - start,
        workers=used,
        chunks=M,
        chunks_resumed=M - len(todo),
        pose_manipulability=manip,
    )
    if fitted.all():  # else capability_cones fits them all on first use
        m.__dict__["_cones_fitted"] = (cones["cone_axis"], cones["cone_angle"], cones["cone_error"])
    return m
