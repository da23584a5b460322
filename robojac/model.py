"""Loading robots: ``load(source) -> Robot``.

A :class:`Robot` owns the Pinocchio model and data, the (expanded) URDF text, the joint table
as users know it, and the tool frame. It converts between *user joint positions* (one number per
degree of freedom: a continuous joint is one angle, a mimic follower has none) and Pinocchio's
``q`` (cos/sin for continuous joints, a quaternion for a free-flyer), and it runs the forward
kinematics once per configuration so that no analysis reads stale ``pin.Data``.

Data flows one way: source -> preflight -> Robot -> analyses.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import re
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import (
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    JointNotFound,
    RobojacError,
    RobotNotFound,
    URDFError,
    _close_matches,
)

if TYPE_CHECKING:
    from robojac.preflight import _Element

ROBOTS_DIR = Path(__file__).resolve().parent / "robots"  # in an installed wheel (setup.py)
if not ROBOTS_DIR.is_dir():  # the source tree (a checkout, an editable install)
    ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"
"""Folder of the bundled robots (the book's robots)."""

FREE_FLYER_NAME = "root_joint"

JointPositions = Sequence[float] | np.ndarray | Mapping[str, float]


# --------------------------------------------------------------------------------------------
# The joint table


@dataclass(frozen=True)
class Mimic:
    """A mimic joint follows ``leader``: ``q = multiplier * q_leader + offset``."""

    leader: str
    multiplier: float = 1.0
    offset: float = 0.0

    def to_dict(self) -> dict:
        return {"leader": self.leader, "multiplier": self.multiplier, "offset": self.offset}


@dataclass(frozen=True)
class Joint:
    """One moving joint of the Pinocchio model, as ``inspect`` lists it.

    Attributes:
        name: joint name (the URDF's; ``root_joint`` for an added free-flyer).
        type: ``revolute``, ``continuous``, ``prismatic``, ``floating`` or ``planar``.
        parent: parent link name (``world`` for an added free-flyer).
        child: child link name.
        axis: (3,) unit joint axis in the joint frame (zeros for multi-DoF joints).
        lower: (ndof,) lower position limits [rad or m] in user coordinates (-inf if none).
        upper: (ndof,) upper position limits [rad or m] in user coordinates (+inf if none).
        idx_q: first index in Pinocchio's ``q``; nq: its size there.
        idx_v: first index in Pinocchio's velocity ``v``; nv: its size there.
        dof_index: first index in user joint positions, or None for a mimic follower.
        mimic: the leader, for a mimic follower.
        pin_id: the Pinocchio joint index.
    """

    name: str
    type: str
    parent: str
    child: str
    axis: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    idx_q: int
    nq: int
    idx_v: int
    nv: int
    dof_index: int | None
    mimic: Mimic | None
    pin_id: int

    @property
    def ndof(self) -> int:
        """Number of user degrees of freedom (0 for a mimic follower)."""
        return 0 if self.mimic is not None else self.nv

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "type": self.type,
            "parent": self.parent,
            "child": self.child,
            "axis": self.axis.tolist(),
            "lower": _limit_list(self.lower),
            "upper": _limit_list(self.upper),
            "idx_q": self.idx_q,
            "idx_v": self.idx_v,
            "dof_index": self.dof_index,
            "mimic": self.mimic.to_dict() if self.mimic else None,
        }


def _limit_list(values: np.ndarray) -> float | list | None:
    out = [None if not math.isfinite(v) else float(v) for v in values]
    return out[0] if len(out) == 1 else out


@dataclass(frozen=True)
class FrameInfo:
    """A Pinocchio frame: ``name``, ``type`` (body, joint, fixed_joint, op_frame) and the joint
    that carries it."""

    name: str
    type: str
    joint: str

    def to_dict(self) -> dict:
        return {"name": self.name, "type": self.type, "joint": self.joint}


# --------------------------------------------------------------------------------------------
# The robot


@dataclass
class Robot:
    """A loaded robot. Build it with :func:`load`.

    Attributes:
        name: the robot's name (URDF ``<robot name>``).
        source: what was loaded (path, bundled name, example-robot-data name or ``<string>``).
        path: the URDF/xacro file, when there is one (meshes are resolved from its folder).
        urdf: the URDF XML text Pinocchio was built from (xacro expanded).
        model: the Pinocchio model (mimic followers are ordinary joints there).
        joints: the moving joints in Pinocchio order (which is the user order).
        tool_frame: the default frame of every analysis.
        floating_base: whether a free-flyer root joint was added.
        warnings: what preflight and loading noticed (missing meshes, non-unit axes, ...).
        package_dirs: the folders ``package://`` URIs are resolved from, in order.
        loops: the loop closures and actuated joints of a closed-chain robot
            (:class:`robojac.loops.Loops`), None for an open tree. Joint positions, ``dof`` and
            ``joints`` are the tree's; the closed-chain analyses take the actuated joints.
        mjcf: for a robot loaded from a MuJoCo MJCF file, its text (then ``urdf`` is a URDF
            written from the Pinocchio model; see :mod:`robojac.mjcf`).
    """

    name: str
    source: str
    path: Path | None
    urdf: str
    model: pin.Model
    joints: tuple[Joint, ...]
    tool_frame: str
    floating_base: bool = False
    warnings: tuple[str, ...] = ()
    package_dirs: tuple[Path, ...] = ()
    loops: Any = None  # robojac.loops.Loops | None (imported lazily)
    mjcf: str | None = None  # the MJCF text of a robot loaded from MJCF (robojac.mjcf)
    _data: pin.Data = field(default=None, repr=False)  # type: ignore[assignment]
    _q_cached: np.ndarray | None = field(default=None, repr=False)
    _jacobians_cached: bool = field(default=False, repr=False)

    def __post_init__(self) -> None:
        self._build_maps()
        # with_tool passes on warnings that already hold these notes
        new = tuple(n for n in self._limit_notes if n not in self.warnings)
        if new:
            self.warnings = (*self.warnings, *new)

    # -- sizes and names ------------------------------------------------------------------------

    @property
    def nq(self) -> int:
        """Size of Pinocchio's configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of Pinocchio's velocity vector."""
        return self.model.nv

    @property
    def dof(self) -> int:
        """Number of user degrees of freedom (mimic followers excluded)."""
        return self._dof

    @property
    def data(self) -> pin.Data:
        """Pinocchio data. Read it only after :meth:`update` (analyses do that for you)."""
        if self._data is None:  # created on first use: a long chain's Data is costly
            self._data = self.model.createData()
        return self._data

    @property
    def dof_names(self) -> list[str]:
        """One label per user degree of freedom (``root_joint.x`` ... for a free-flyer)."""
        return list(self._dof_names)

    @property
    def joint_names(self) -> list[str]:
        """Names of the joints that own degrees of freedom, in user order."""
        return [j.name for j in self.joints if j.mimic is None]

    @property
    def frame_names(self) -> list[str]:
        """Distinct frame names (links, joints, fixed joints), in Pinocchio order."""
        return list(self._frame_index)

    @cached_property
    def frames(self) -> tuple[FrameInfo, ...]:
        """All Pinocchio frames."""
        out = []
        for f in self.model.frames:
            out.append(
                FrameInfo(
                    name=f.name,
                    type=str(f.type).split(".")[-1].lower(),
                    joint=self.model.names[f.parentJoint],
                )
            )
        return tuple(out)

    @property
    def lower(self) -> np.ndarray:
        """(dof,) lower limits in user coordinates [rad or m]; -inf where unlimited. A mimic
        leader's range is narrowed to what keeps its followers within their own limits."""
        return self._lower.copy()

    @property
    def upper(self) -> np.ndarray:
        """(dof,) upper limits in user coordinates [rad or m]; +inf where unlimited."""
        return self._upper.copy()

    @property
    def velocity_map(self) -> np.ndarray:
        """(nv, dof) matrix M with ``v = M @ dtheta``: identity for independent joints and
        the mimic multiplier in a follower's row. A Pinocchio Jacobian ``J_pin`` (6, nv) becomes
        the user Jacobian ``J_pin @ M`` (6, dof), so a leader's column includes its followers.

        Jacobian columns are velocity coordinates. For every 1-DoF joint (revolute,
        continuous, prismatic) that is the rate of its user position. For a free-flyer or a
        URDF planar joint it is Pinocchio's tangent convention: the base's linear and angular
        velocity in the base's own axes — not the rates of the (x, y, z, rotation vector)
        numbers used to give its position (those differ by the base rotation and the
        exponential map's Jacobian). Small errors and steps in these coordinates are applied
        with ``pin.integrate``."""
        return self._M.copy()

    def joint(self, name: str) -> Joint:
        """The joint called ``name``; :class:`JointNotFound` lists close matches."""
        joint = self._by_name.get(name) if isinstance(name, str) else None
        if joint is None:
            raise JointNotFound(str(name), self.name, [j.name for j in self.joints])
        return joint

    def frame_id(self, frame: str | None = None) -> int:
        """Pinocchio index of ``frame`` (default: the tool frame).

        Raises:
            FrameNotFound: unknown name (Pinocchio itself would return ``nframes``).
        """
        name = self.tool_frame if frame is None else frame
        fid = self._frame_index.get(name) if isinstance(name, str) else None
        if fid is None:
            raise FrameNotFound(str(name), self.name, self.frame_names)
        return fid

    @cached_property
    def _frame_index(self) -> dict[str, int]:
        # A link and a joint may share a name (z1's gripperStator): Pinocchio's getFrameId
        # then raises; prefer the link (body) frame, then operational, joint, fixed-joint.
        rank = {pin.FrameType.BODY: 0, pin.FrameType.OP_FRAME: 1, pin.FrameType.JOINT: 2}
        best: dict[str, tuple[int, int]] = {}
        for i, f in enumerate(self.model.frames):
            key = (rank.get(f.type, 3), i)
            if f.name not in best or key < best[f.name]:
                best[f.name] = key
        return {name: i for name, (_, i) in best.items()}

    def with_tool(self, frame: str) -> Robot:
        """A copy of this robot whose default tool frame is ``frame``."""
        self.frame_id(frame)
        return Robot(
            name=self.name,
            source=self.source,
            path=self.path,
            urdf=self.urdf,
            model=self.model,
            joints=self.joints,
            tool_frame=frame,
            floating_base=self.floating_base,
            warnings=self.warnings,
            package_dirs=self.package_dirs,
            loops=self.loops,
            mjcf=self.mjcf,
        )

    # -- joint positions ------------------------------------------------------------------------

    def _build_maps(self) -> None:
        dof = 0
        names: list[str] = []
        lower: list[float] = []
        upper: list[float] = []
        for j in self.joints:
            if j.mimic is not None:
                continue
            dof += j.nv
            if j.type == "floating":
                names += [f"{j.name}.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")]
            elif j.type == "planar":
                names += [f"{j.name}.{c}" for c in ("x", "y", "theta")]
            else:
                names.append(j.name)
            lower += list(j.lower)
            upper += list(j.upper)
        self._dof = dof
        self._dof_names = tuple(names)
        self._lower = np.array(lower, dtype=float)
        self._upper = np.array(upper, dtype=float)
        by_name = {j.name: j for j in self.joints}
        M = np.zeros((self.model.nv, dof))
        for j in self.joints:
            if j.mimic is None:
                M[j.idx_v : j.idx_v + j.nv, j.dof_index : j.dof_index + j.nv] = np.eye(j.nv)
            else:
                leader = by_name[j.mimic.leader]
                M[j.idx_v, leader.dof_index] = j.mimic.multiplier
        self._M = M
        self._by_name = by_name
        # A follower's limits bound its leader: lo_f <= m * q_leader + c <= hi_f
        notes = []
        for j in self.joints:
            if j.mimic is None or j.type not in ("revolute", "prismatic"):
                continue
            m, c = j.mimic.multiplier, j.mimic.offset
            if m == 0:
                continue
            lo, hi = sorted(((j.lower[0] - c) / m, (j.upper[0] - c) / m))
            k = by_name[j.mimic.leader].dof_index
            new_lo, new_hi = max(self._lower[k], lo), min(self._upper[k], hi)
            if new_lo > new_hi:
                notes.append(
                    f"mimic joint {j.name!r}: its limits [{j.lower[0]:g}, {j.upper[0]:g}] "
                    f"cannot be met by any position of its leader {j.mimic.leader!r} within "
                    "the leader's own limits; the follower's limits are ignored"
                )
                continue
            self._lower[k], self._upper[k] = new_lo, new_hi
        self._limit_notes = tuple(notes)

    def as_array(self, q: JointPositions) -> np.ndarray:
        """User joint positions as a (dof,) float array, validated.

        ``q`` is a sequence of ``dof`` numbers in ``inspect`` order or a dict keyed by joint
        name (missing joints take 0; a free-flyer takes ``root_joint.x`` ... keys).

        Raises:
            InvalidConfiguration: wrong length, unknown names, NaN or inf.
        """
        if isinstance(q, Mapping):
            out = np.zeros(self.dof)
            index = {n: i for i, n in enumerate(self._dof_names)}
            for key, value in q.items():
                if key not in index:
                    if key in self._by_name and self._by_name[key].mimic is not None:
                        raise InvalidConfiguration(
                            f"joint {key!r} of robot {self.name!r} is a mimic joint following "
                            f"{self._by_name[key].mimic.leader!r}; set its leader instead"
                        )
                    _, hint = _close_matches(str(key), list(index), listed=True)
                    raise InvalidConfiguration(
                        f"robot {self.name!r} has no joint {key!r}.{hint} "
                        f"Valid: {', '.join(self._dof_names)}"
                    )
                out[index[key]] = _finite_number(value, key, self.name)
            return out
        try:
            arr = np.asarray(q, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidConfiguration(
                f"joint positions for robot {self.name!r} must be numbers, got {q!r}"
            ) from None
        if arr.size != self.dof:
            raise InvalidConfiguration(
                f"robot {self.name!r} has {self.dof} degrees of freedom "
                f"({', '.join(self._dof_names)}), got {arr.size} joint positions"
            )
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            i = int(bad[0])
            raise InvalidConfiguration(
                f"joint position {self._dof_names[i]!r} of robot {self.name!r} is {arr[i]}: "
                "joint positions must be finite"
            )
        return arr

    def to_pinocchio(self, q: JointPositions) -> np.ndarray:
        """User joint positions -> Pinocchio ``q`` (nq,)."""
        theta = self.as_array(q)
        qp = np.zeros(self.model.nq)
        for j in self.joints:
            if j.mimic is None:
                x = theta[j.dof_index : j.dof_index + j.nv]
            else:
                lead = self._by_name[j.mimic.leader]
                x = np.array([j.mimic.multiplier * theta[lead.dof_index] + j.mimic.offset])
            qp[j.idx_q : j.idx_q + j.nq] = _joint_q(j.type, x)
        return qp

    def from_pinocchio(self, q_pin: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pinocchio ``q`` (nq,) -> user joint positions (dof,). Mimic followers are dropped
        (their value is implied by the leader)."""
        try:
            qp = np.asarray(q_pin, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidConfiguration(
                f"Pinocchio q of robot {self.name!r} must be numbers, got {q_pin!r}"
            ) from None
        if qp.size != self.model.nq:
            raise InvalidConfiguration(
                f"Pinocchio q of robot {self.name!r} has {self.model.nq} entries, got {qp.size}"
            )
        theta = np.zeros(self.dof)
        for j in self.joints:
            if j.mimic is None:
                theta[j.dof_index : j.dof_index + j.nv] = _joint_theta(
                    j.type, qp[j.idx_q : j.idx_q + j.nq]
                )
        return theta

    def neutral(self) -> np.ndarray:
        """User zero configuration (all joint positions 0, identity base)."""
        return np.zeros(self.dof)

    def random_configuration(self, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """A uniformly random user configuration within the limits. Unlimited revolute
        (continuous) joints sample [-pi, pi]; a free-flyer samples translation in [-1, 1] m and a
        uniformly random rotation."""
        return self.random_configurations(1, rng)[0]

    def random_configurations(
        self, n: int, rng: np.random.Generator | int | None = None
    ) -> np.ndarray:
        """(n, dof) random user configurations, see :meth:`random_configuration`.

        Raises:
            InvalidArgument: ``n`` is not a non-negative integer.
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
            raise InvalidArgument(
                f"the number of configurations must be an integer >= 0, got {n!r}"
            )
        try:
            rng = np.random.default_rng(rng)
        except (TypeError, ValueError) as exc:
            raise InvalidArgument(
                f"rng must be a seed or a numpy Generator, got {rng!r}: {exc}"
            ) from None
        lo = self._lower.copy()
        hi = self._upper.copy()
        for j in self.joints:
            if j.mimic is not None:
                continue
            s = slice(j.dof_index, j.dof_index + j.nv)
            if j.type == "floating":
                lo[s] = [-1, -1, -1, 0, 0, 0]
                hi[s] = [1, 1, 1, 0, 0, 0]
            elif j.type == "planar":
                lo[s] = np.where(np.isfinite(lo[s]), lo[s], [-1, -1, -math.pi])
                hi[s] = np.where(np.isfinite(hi[s]), hi[s], [1, 1, math.pi])
            else:
                lo[s] = np.where(np.isfinite(lo[s]), lo[s], -math.pi)
                hi[s] = np.where(np.isfinite(hi[s]), hi[s], math.pi)
        out = lo + (hi - lo) * rng.random((n, self.dof))
        for j in self.joints:
            if j.type == "floating" and j.mimic is None:
                quat = rng.normal(size=(n, 4))
                quat /= np.linalg.norm(quat, axis=1, keepdims=True)
                for k in range(n):
                    R = pin.Quaternion(quat[k, 0], *quat[k, 1:]).toRotationMatrix()
                    out[k, j.dof_index + 3 : j.dof_index + 6] = pin.log3(R)
        return out

    def within_limits(self, q: JointPositions, tol: float = 0.0) -> bool:
        """Whether user joint positions respect the joint limits (within ``tol``)."""
        theta = self.as_array(q)
        return bool(np.all(theta >= self._lower - tol) and np.all(theta <= self._upper + tol))

    # -- kinematics -----------------------------------------------------------------------------

    def update(self, q: JointPositions, *, jacobians: bool = True) -> np.ndarray:
        """Run the forward kinematics for ``q`` once (frame placements and, by default, joint
        Jacobians) and return Pinocchio's ``q``. Repeated calls with the same ``q`` are free."""
        qp = self.to_pinocchio(q)
        if jacobians:
            self.require_motion()
        stale = self._q_cached is None or not np.array_equal(qp, self._q_cached)
        if stale or (jacobians and not self._jacobians_cached):
            if jacobians:
                pin.computeJointJacobians(self.model, self.data, qp)
            else:
                pin.forwardKinematics(self.model, self.data, qp)
            pin.updateFramePlacements(self.model, self.data)
            self._q_cached = qp
            self._jacobians_cached = jacobians
        return qp

    def require_motion(self) -> None:
        """Raise :class:`RobojacError` when the robot has no moving joint: there is nothing to
        differentiate (and Pinocchio's Jacobian routines crash the process when nv is 0)."""
        if self.model.nv == 0:
            raise RobojacError(
                f"robot {self.name!r} has no moving joints (every joint is fixed): "
                "there is no Jacobian to compute"
            )

    def invalidate(self) -> None:
        """Forget the cached kinematics (call after writing into ``robot.data`` yourself)."""
        self._q_cached = None
        self._jacobians_cached = False

    def transform_frame_to_world(self, q: JointPositions, frame: str | None = None) -> pin.SE3:
        """Pose of ``frame`` (default: the tool) in the world at ``q``."""
        fid = self.frame_id(frame)
        self.update(q, jacobians=False)
        return pin.SE3(self.data.oMf[fid])

    def frame_position(self, q: JointPositions, frame: str | None = None) -> np.ndarray:
        """(3,) position [m] of ``frame`` (default: the tool) in the world at ``q``."""
        return self.transform_frame_to_world(q, frame).translation.copy()

    # -- geometry (for the viewer) ---------------------------------------------------------------

    def mesh_resolver(self):
        """A :class:`robojac.resources.MeshResolver` for this robot's meshes."""
        from robojac.resources import MeshResolver

        return MeshResolver(self.path, self.package_dirs)

    # -- reporting ------------------------------------------------------------------------------

    def summary(self) -> dict:
        """What ``robojac inspect --json`` prints."""
        return {
            "name": self.name,
            "source": self.source,
            "nq": self.nq,
            "nv": self.nv,
            "dof": self.dof,
            "floating_base": self.floating_base,
            "tool_frame": self.tool_frame,
            "joints": [j.to_dict() for j in self.joints],
            "frames": [f.to_dict() for f in self.frames],
            "warnings": list(self.warnings),
            **(self._loops_summary() if self.loops is not None else {}),
        }

    def _loops_summary(self) -> dict:
        # a closed chain: dof is the mechanism's mobility, tree_dof the tree's joint count
        return {
            "dof": self.loops.mobility,
            "tree_dof": self.dof,
            "loops": [c.to_dict() for c in self.loops.closures],
            "actuated": list(self.loops.actuated),
            "loops_file": self.loops.source,
            "reference": dict(zip(self.dof_names, self.loops.reference.tolist())),
        }


def _finite_number(value: Any, key: str, robot: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidConfiguration(
            f"joint position {key!r} of robot {robot!r} is not a number: {value!r}"
        ) from None
    if not math.isfinite(x):
        raise InvalidConfiguration(
            f"joint position {key!r} of robot {robot!r} is {x}: joint positions must be finite"
        )
    return x


def _joint_q(kind: str, x: np.ndarray) -> np.ndarray:
    if kind == "continuous":
        return np.array([math.cos(x[0]), math.sin(x[0])])
    if kind == "floating":
        quat = pin.Quaternion(pin.exp3(np.asarray(x[3:6], dtype=float)))
        return np.concatenate([x[:3], quat.coeffs()])  # coeffs: (x, y, z, w)
    if kind == "planar":
        return np.array([x[0], x[1], math.cos(x[2]), math.sin(x[2])])
    return np.asarray(x, dtype=float)


def _joint_theta(kind: str, q: np.ndarray) -> np.ndarray:
    if kind == "continuous":
        return np.array([math.atan2(q[1], q[0])])
    if kind == "floating":
        quat = pin.Quaternion(q[6], q[3], q[4], q[5])
        quat.normalize()
        return np.concatenate([q[:3], pin.log3(quat.toRotationMatrix())])
    if kind == "planar":
        return np.array([q[0], q[1], math.atan2(q[3], q[2])])
    return np.asarray(q, dtype=float)


# --------------------------------------------------------------------------------------------
# Sources


@dataclass(frozen=True)
class RobotSource:
    """A robot ``robojac list`` knows: ``name``, where it comes from, and its file."""

    name: str
    origin: str  # "bundled" or "example-robot-data"
    path: Path
    description: str = ""

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "origin": self.origin,
            "path": str(self.path),
            "description": self.description,
        }


def bundled_robots() -> list[RobotSource]:
    """The robots in ``robots/`` (the book's robots)."""
    out = []
    if ROBOTS_DIR.is_dir():
        for p in sorted(ROBOTS_DIR.glob("*.urdf")):
            out.append(RobotSource(p.stem, "bundled", p, _first_comment_line(p)))
    return out


def _first_comment_line(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:
        return ""
    start = text.find("<!--")
    if start < 0:
        return ""
    end = text.find("-->", start)
    body = text[start + 4 : end].strip().splitlines()
    return body[0].strip() if body else ""


def example_robot_data_robots() -> list[RobotSource]:
    """The example-robot-data robots that have a URDF on disk, each with the file of the robot
    it names (see :func:`_erd_sources`); names robojac refuses are left out."""
    return [source for source, refused in _erd_sources() if not refused]


def refused_robots() -> list[tuple[RobotSource, str]]:
    """Names example-robot-data knows but robojac refuses, each with the reason."""
    return [(source, refused) for source, refused in _erd_sources() if refused]


def _loader_owns(name: str, cls: type, names_of_cls: list[str]) -> bool:
    """Whether ``name`` is the robot of its example-robot-data loader: the only name of the
    loader, or the one its class is named for (``ur5`` of ``UR5Loader``, shared with ``ur3``)."""
    if len(names_of_cls) == 1:
        return True
    own = cls.__name__.lower().removesuffix("loader")
    return name.replace("_", "") == own.replace("_", "")


def _builds_model_in_python(cls: type) -> bool:
    """Whether an example-robot-data loader replaces the model its URDF gives (TalosLegsLoader
    keeps the leg joints of talos_reduced.urdf), which no URDF file on disk describes."""
    import inspect

    for klass in cls.__mro__:
        init = vars(klass).get("__init__")
        if init is None or klass.__name__ == "RobotLoader":
            continue
        try:
            source = inspect.getsource(init)
        except (OSError, TypeError):  # pragma: no cover - no source installed
            continue
        if re.search(r"self\.robot\.model\s*=", source):
            return True
    return False


def _erd_sources() -> list[tuple[RobotSource, str]]:
    """Every example-robot-data name with a URDF file, and why robojac refuses it ("" when it
    does not).

    example-robot-data's name table is not always the robot the name says: it maps ``ur3`` to
    the UR5's loader (``ur5_robot.urdf``) while ``ur3_robot.urdf`` is installed beside it. A
    name whose loader belongs to another name takes the file named for it in the same folder
    (``<name>_robot.urdf`` or ``<name>.urdf``), or is refused; so is a name whose loader builds
    its model in Python from another robot's file (``talos_legs``).
    """
    try:
        from example_robot_data import robots_loader
    except ImportError:  # pragma: no cover - a core dependency
        return []
    share = _erd_share()
    table = getattr(robots_loader, "ROBOTS", {})
    names_of: dict[type, list[str]] = {}
    for name, cls in table.items():
        names_of.setdefault(cls, []).append(name)
    out = []
    for name, cls in sorted(table.items()):
        fname = getattr(cls, "urdf_filename", "")
        if not fname:
            continue
        folder = share / cls.path / cls.urdf_subpath
        path = folder / fname
        if not path.is_file():
            continue
        refused = ""
        if not _loader_owns(name, cls, names_of[cls]):
            own = [folder / f"{name}_robot.urdf", folder / f"{name}.urdf"]
            found = next((p for p in own if p.is_file()), None)
            if found is not None:
                path, fname = found, found.name
            else:
                refused = (
                    f"example-robot-data maps {name!r} to {cls.__name__}, the loader of "
                    f"{fname}, and has no URDF file of its own for {name!r}"
                )
        if not refused and _builds_model_in_python(cls):
            refused = (
                f"example-robot-data builds {name!r} in Python from {fname} ({cls.__name__} "
                "replaces the model the file gives); no URDF file describes it"
            )
        source = RobotSource(name, "example-robot-data", path, f"{cls.path}/{fname}")
        out.append((source, refused))
    return out


def _erd_share() -> Path:
    import example_robot_data

    return Path(example_robot_data.getModelPath("")).resolve()


def available_robots() -> list[RobotSource]:
    """Every name :func:`load` accepts besides files and strings."""
    return bundled_robots() + example_robot_data_robots()


def _find_named(name: str) -> RobotSource:
    bundled = bundled_robots()
    for p in bundled:
        if p.name == name:
            return p
    erd = example_robot_data_robots()
    for p in erd:
        if p.name == name:
            return p
    for p, reason in refused_robots():
        if p.name == name:
            raise RobotNotFound(f"robojac does not load {name!r}: {reason}")
    _, hint = _close_matches(name, [p.name for p in bundled + erd])
    raise RobotNotFound(
        f"{name!r} is not a file, a URDF string, a bundled robot or an example-robot-data "
        f"robot.{hint} (`robojac list` shows the names)"
    )


# --------------------------------------------------------------------------------------------
# load()


def load(
    source: str | os.PathLike,
    *,
    floating_base: bool = False,
    package_dirs: Sequence[str | os.PathLike] = (),
    tool: str | None = None,
    xacro_args: Mapping[str, str] | None = None,
    loops: str | os.PathLike | None = None,
) -> Robot:
    """Load a robot into Pinocchio.

    Args:
        source: a ``.urdf`` path, a ``.xacro`` path, a URDF XML string, a bundled robot name
            (``planar_3r``, ``puma560``, ... from ``robots/``) or an example-robot-data name
            (``ur5``, ``panda``, ...).
        floating_base: add a free-flyer root joint (6 DoF) named ``root_joint``.
        package_dirs: extra folders to resolve ``package://`` mesh URIs from.
        tool: the default tool frame; by default ``tool`` when the robot has one, else the
            end of the longest kinematic chain.
        xacro_args: ``name: value`` arguments for a ``.xacro`` file.
        loops: a loops file (``closed_loop``, ``type``, ``name_mot``, ``reference``; see
            :mod:`robojac.loops`); by default ``ROBOT.loops.yaml`` beside ``ROBOT.urdf`` when
            it exists.

    Raises:
        RobotNotFound: unknown name or missing file.
        URDFError: the file fails preflight (names file, line and element) or Pinocchio
            refuses it (with the parser's own reason).
        InvalidArgument: an argument of the wrong kind (``source`` not a path or a string,
            ``package_dirs`` not a list of folders, ...).
    """
    robot, result = _load_checked(
        source,
        floating_base=floating_base,
        package_dirs=package_dirs,
        tool=tool,
        xacro_args=xacro_args,
        loops=loops,
    )
    result.raise_for_errors()
    assert robot is not None  # no error, so a robot
    return robot


def _load_checked(
    source: str | os.PathLike,
    *,
    floating_base: bool = False,
    package_dirs: Sequence[str | os.PathLike] = (),
    tool: str | None = None,
    xacro_args: Mapping[str, str] | None = None,
    loops: str | os.PathLike | None = None,
) -> tuple[Robot | None, Any]:
    """:func:`load` without raising for a bad file: the robot (None when the file is unusable)
    and the :class:`robojac.preflight.CheckResult` whose errors include what Pinocchio refused.
    ``robojac check`` reports this result, so that it says ``ok`` exactly when :func:`load`
    succeeds.

    Raises:
        RobotNotFound: unknown name or missing file.
        URDFError: the source cannot be read as text or its xacro expansion fails.
        FrameNotFound: ``tool`` is not a frame of the robot.
    """
    from robojac.preflight import CheckResult, Problem, _check

    package_dirs = _check_load_arguments(source, floating_base, package_dirs, tool, xacro_args)
    if isinstance(source, bytes):
        source = _decoded(source, "<bytes>")
    text, path, label, unused_args = _read_source(source, xacro_args)
    from robojac.mjcf import is_mjcf, load_mjcf

    if is_mjcf(text):  # MuJoCo: open trees and equality connect/weld loops (its own checks)
        robot = load_mjcf(text, path, label, floating_base=floating_base, tool=tool)
        return robot, CheckResult(label, (), ())
    result, parsed = _check(
        path if path is not None else label, text=text, package_dirs=package_dirs
    )
    if path is not None and path.suffix == ".xacro":
        from robojac.preflight import _map_xacro_lines

        result = _map_xacro_lines(result, text, path.read_text(encoding="utf-8", errors="replace"))
    if unused_args:
        if path is not None and path.suffix == ".xacro":
            why = f"{path.name} neither declares it (<xacro:arg>) nor reads it ($(arg ...))"
        else:
            why = f"{label} is not a .xacro file"
        notes = tuple(
            Problem(f"xacro argument {name!r} is ignored: {why}", None, None)
            for name in unused_args
        )
        result = dataclasses.replace(result, warnings=notes + result.warnings)
    if not result.ok or parsed is None:
        return None, result
    warnings = [_warning_text(result.file, w) for w in result.warnings]

    def refused(message: str) -> tuple[None, CheckResult]:
        return None, CheckResult(result.file, (Problem(message, None, None),), result.warnings)

    # urdfdom ignores elements and attributes with an undeclared namespace prefix; without
    # them, namespace-aware readers of robot.urdf (ElementTree, yourdfpy) read what Pinocchio
    # reads
    if parsed.undeclared:
        from robojac.preflight import _without_undeclared

        try:
            text = _without_undeclared(parsed)
        except ET.ParseError as exc:
            return refused(f"XML that namespace-aware parsers refuse: {exc}")

    from robojac.resources import package_search_roots

    roots = tuple(Path(p) for p in package_search_roots(path, package_dirs))
    try:
        with _capture_stderr() as err:
            if floating_base:
                model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
            else:
                model = pin.buildModelFromXML(text)
    except Exception as exc:  # Pinocchio raises RuntimeError/ValueError with little context
        reason = err.text().strip()
        return refused(
            f"Pinocchio could not build the model: {exc}"
            + (f" (parser said: {reason})" if reason else "")
        )

    root = parsed.root
    try:
        _orient_planar_joints(model, root, label)
        joints = _joint_table(model, root, floating_base)
    except URDFError as exc:
        return refused(str(exc))
    robot_name = root.get("name") or Path(label).stem
    names = {f.name for f in model.frames}
    if tool is not None:
        if tool not in names:
            raise FrameNotFound(tool, robot_name, [f.name for f in model.frames])
        tool_frame = tool
    elif "tool" in names:
        tool_frame = "tool"
    else:
        tool_frame = _default_tool(root, names)
    robot = Robot(
        name=robot_name,
        source=label,
        path=path,
        urdf=text,
        model=model,
        joints=joints,
        tool_frame=tool_frame,
        floating_base=floating_base,
        warnings=tuple(warnings),
        package_dirs=roots,
    )
    from robojac.loops_file import find_sidecar, load_sidecar

    # the loops file's errors are URDFErrors naming that file and its line: raised as they are
    sidecar = Path(loops).expanduser() if loops is not None else find_sidecar(path)
    if sidecar is not None:
        robot.loops = load_sidecar(robot, sidecar)
    return robot, result


def _check_load_arguments(
    source: Any, floating_base: Any, package_dirs: Any, tool: Any, xacro_args: Any
) -> tuple[str | os.PathLike, ...]:
    """Raises InvalidArgument for arguments of the wrong kind; returns ``package_dirs`` as a
    tuple."""
    if not isinstance(source, str | os.PathLike | bytes):
        raise InvalidArgument(
            "load() takes a file path, a URDF string or a robot name, "
            f"got {type(source).__name__} {source!r}"
        )
    if not isinstance(floating_base, bool | np.bool_):
        raise InvalidArgument(f"floating_base must be True or False, got {floating_base!r}")
    if isinstance(package_dirs, str | os.PathLike) or not isinstance(package_dirs, Sequence):
        raise InvalidArgument(f"package_dirs must be a list of folders, got {package_dirs!r}")
    bad = [d for d in package_dirs if not isinstance(d, str | os.PathLike)]
    if bad:
        raise InvalidArgument(f"package_dirs must hold folder paths, got {bad[0]!r}")
    if tool is not None and not isinstance(tool, str):
        raise InvalidArgument(f"tool must be a frame name, got {tool!r}")
    if xacro_args is not None:
        if not isinstance(xacro_args, Mapping):
            raise InvalidArgument(f"xacro_args must map names to values, got {xacro_args!r}")
        bad = [k for k, v in xacro_args.items() if not isinstance(k, str) or not isinstance(v, str)]
        if bad:
            raise InvalidArgument(
                f"xacro_args must map names to string values, got {bad[0]!r}: "
                f"{xacro_args[bad[0]]!r}"
            )
    return tuple(package_dirs)


def _decoded(data: bytes, label: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise URDFError(f"{label}: not UTF-8 text ({exc})", file=label) from None


def _orient_planar_joints(model: pin.Model, root: ET.Element, label: str) -> None:
    """Make each URDF ``planar`` joint move in the plane normal to its ``<axis>`` (the URDF
    specification; Pinocchio 4.1 always uses its joint frame's xy plane): the joint frame is
    turned onto the plane axes of :func:`robojac.screws.planar_joint_rotation`, and what the
    joint carries (frames, inertia, child joints) is turned back, so every link frame stays
    where the URDF puts it. Axis ``0 0 1`` changes nothing."""
    from robojac.screws import planar_joint_rotation

    for el in root.findall("joint"):
        if el.get("type") != "planar":
            continue
        axis_el = el.find("axis")
        xyz = (axis_el.get("xyz") if axis_el is not None else None) or "1 0 0"
        try:
            E = planar_joint_rotation(np.array([float(v) for v in xyz.split()]))
        except (URDFError, ValueError):
            raise URDFError(
                f"{label}: planar joint {el.get('name')!r} has axis {xyz!r}: it needs three "
                "numbers, not all zero (the plane it moves in is normal to its axis)",
                file=label,
            ) from None
        if np.array_equal(E, np.eye(3)):
            continue
        jid = model.getJointId(el.get("name", ""))
        turn = pin.SE3(E, np.zeros(3))
        back = turn.inverse()
        model.jointPlacements[jid] = model.jointPlacements[jid] * turn
        model.inertias[jid] = back.act(model.inertias[jid])
        for k in range(jid + 1, model.njoints):
            if model.parents[k] == jid:
                model.jointPlacements[k] = back * model.jointPlacements[k]
        for i, frame in enumerate(model.frames):
            if frame.parentJoint == jid:
                frame.placement = back * frame.placement
                model.frames[i] = frame


def _warning_text(file: str, problem: Any) -> str:
    return f"{problem.where(file)}: {problem.message}"


def _read_source(
    source: str | os.PathLike, xacro_args: Mapping[str, str] | None
) -> tuple[str, Path | None, str, list[str]]:
    """-> (URDF text, file path or None, label for messages, ``xacro_args`` names the
    source does not declare)."""
    if isinstance(source, str) and source.lstrip("\ufeff \t\r\n").startswith("<"):
        return source, None, "<string>", sorted(xacro_args or {})
    p = Path(source)
    with contextlib.suppress(RuntimeError):  # "~user" of no user: the name as written
        p = p.expanduser()
    looks_like_path = isinstance(source, os.PathLike) or any(
        s in str(source) for s in ("/", "\\", ".urdf", ".xacro", ".xml")
    )
    try:
        is_file, is_dir = p.is_file(), p.is_dir()
    except OSError as exc:  # a name too long for a path, ...
        shown = str(source) if len(str(source)) <= 80 else f"{str(source)[:77]}..."
        raise RobotNotFound(
            f"{shown!r} is neither a URDF string (it does not start with '<') nor a file "
            f"({exc.strerror or exc})"
        ) from None
    if is_file:
        p = p.resolve()
        if p.suffix == ".xacro":
            text, unused = _expand_xacro(p, xacro_args)
            return text, p, str(p), unused
        try:
            return p.read_text(encoding="utf-8"), p, str(p), sorted(xacro_args or {})
        except UnicodeDecodeError as exc:
            raise URDFError(f"{p}: not a text file ({exc})", file=str(p)) from None
        except OSError as exc:
            raise RobotNotFound(f"{p}: cannot read: {exc.strerror}") from None
    if is_dir:
        raise RobotNotFound(f"{p} is a folder, not a URDF file")
    if looks_like_path:
        raise RobotNotFound(f"{source}: no such file")
    found = _find_named(str(source))
    return found.path.read_text(encoding="utf-8"), found.path, found.name, sorted(xacro_args or {})


class _ArgsSeen(dict):
    """xacro's argument table, recording every name xacro asks about: each ``<xacro:arg>``
    (``name not in args``) and each ``$(arg name)``, in the file and the files it includes."""

    def __init__(self, values: Mapping[str, str]):
        super().__init__(values)
        self.asked: set[str] = set()

    def __contains__(self, key: object) -> bool:
        self.asked.add(str(key))
        return super().__contains__(key)

    def __getitem__(self, key: str) -> str:
        self.asked.add(str(key))
        return super().__getitem__(key)

    def get(self, key: str, default: Any = None) -> Any:
        self.asked.add(str(key))
        return super().get(key, default)


def _expand_xacro(path: Path, args: Mapping[str, str] | None) -> tuple[str, list[str]]:
    """The expanded document, and the names of ``args`` the file neither declares with
    ``<xacro:arg>`` nor reads with ``$(arg ...)`` (xacro ignores them silently)."""
    try:
        import xacro
    except ImportError:  # pragma: no cover - a core dependency
        raise RobojacError("expanding .xacro files needs the 'xacro' package") from None
    mappings = _ArgsSeen(args or {})
    try:
        with _capture_stderr() as err:
            doc = xacro.process_file(str(path), mappings=mappings)
    except Exception as exc:  # xacro raises XacroException and friends
        reason = err.text().strip()
        raise URDFError(
            f"{path}: xacro expansion failed: {exc}" + (f" ({reason})" if reason else ""),
            file=str(path),
        ) from None
    unused = sorted(name for name in mappings if name not in mappings.asked)
    return doc.toprettyxml(indent="  "), unused


class _Captured:
    def __init__(self) -> None:
        self._text = ""

    def text(self) -> str:
        return self._text


@contextlib.contextmanager
def _capture_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom's reasons go there)."""
    captured = _Captured()
    try:
        fd = 2
        saved = os.dup(fd)
    except OSError:  # pragma: no cover - no stderr at all
        yield captured
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield captured
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            captured._text = tmp.read().decode("utf-8", "replace")


# --------------------------------------------------------------------------------------------
# Joint table and the default tool frame


def _urdf_joints(root: _Element) -> dict[str, _Element]:
    return {j.get("name", ""): j for j in root.findall("joint")}


def _joint_table(model: pin.Model, root: _Element, floating_base: bool) -> tuple[Joint, ...]:
    xml_joints = _urdf_joints(root)
    out: list[Joint] = []
    dof = 0
    mimic_of: dict[str, Mimic] = {}
    for name, el in xml_joints.items():
        m = el.find("mimic")
        if m is not None:
            mimic_of[name] = Mimic(
                leader=m.get("joint", ""),
                multiplier=float(m.get("multiplier", "1") or 1),
                offset=float(m.get("offset", "0") or 0),
            )
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        name = model.names[jid]
        el = xml_joints.get(name)
        if el is None:  # the added free-flyer
            kind, parent, child = "floating", "world", _root_link(root)
            axis = np.zeros(3)
        else:
            kind = el.get("type", "")
            parent = el.find("parent").get("link")
            child = el.find("child").get("link")
            axis_el = el.find("axis")
            axis = (
                np.array([float(v) for v in axis_el.get("xyz", "1 0 0").split()])
                if axis_el is not None
                else np.array([1.0, 0.0, 0.0])
            )
            if kind in ("floating", "planar"):
                axis = np.zeros(3)
            elif np.linalg.norm(axis) > 0:
                axis = axis / np.linalg.norm(axis)
        lo = np.array(model.lowerPositionLimit[jm.idx_q : jm.idx_q + jm.nq])
        hi = np.array(model.upperPositionLimit[jm.idx_q : jm.idx_q + jm.nq])
        if kind in ("revolute", "prismatic"):
            lower, upper = lo[:1], hi[:1]
            if lower[0] > upper[0]:  # preflight warned; an empty range would sample nonsense
                lower, upper = upper, lower
        else:
            lower = np.full(jm.nv, -np.inf)
            upper = np.full(jm.nv, np.inf)
        mimic = mimic_of.get(name)
        out.append(
            Joint(
                name=name,
                type=kind,
                parent=parent,
                child=child,
                axis=axis,
                lower=lower,
                upper=upper,
                idx_q=jm.idx_q,
                nq=jm.nq,
                idx_v=jm.idx_v,
                nv=jm.nv,
                dof_index=None if mimic else dof,
                mimic=mimic,
                pin_id=jid,
            )
        )
        if mimic is None:
            dof += jm.nv
    by_name = {j.name: j for j in out}
    for j in out:
        if j.mimic is not None and j.mimic.leader not in by_name:
            raise URDFError(
                f"mimic joint {j.name!r} follows {j.mimic.leader!r}, which is not moving"
            )
        if j.mimic is not None and by_name[j.mimic.leader].mimic:
            raise URDFError(
                f"mimic joint {j.name!r} follows {j.mimic.leader!r}, itself a mimic joint"
            )
    return tuple(out)


def _root_link(root: _Element) -> str:
    children = {j.find("child").get("link") for j in root.findall("joint")}
    for link in root.findall("link"):
        if link.get("name") not in children:
            return link.get("name", "")
    return ""


_TOOL_HINTS = ("tcp", "tool", "end_effector", "endeffector", "eef", "ee", "flange", "grasp")
_GRIPPER_JOINT = re.compile(
    r"finger|gripper|jaw|knuckle|thumb|palm|hand|index|middle|pinky|ring_", re.IGNORECASE
)


def _default_tool(root: _Element, frame_names: set[str]) -> str:
    """End of the longest chain. Follow the deepest subtree of moving joints from the root
    (gripper and finger joints do not extend the arm; ties go to the first in the file), then
    prefer a fixed-attached descendant named like a tool (``tcp``, ``tool0``, ``ee_link``),
    else the deepest fixed-attached one (a flange), else the last link."""
    edges = [
        (
            j.find("parent").get("link"),
            j.find("child").get("link"),
            j.get("type") != "fixed",
            j.get("name", ""),
        )
        for j in root.findall("joint")
    ]
    arm = [e for e in edges if not (e[2] and _GRIPPER_JOINT.search(e[3]))]
    if not any(e[2] for e in arm):  # a hand: every joint is a finger joint
        arm = edges
    children: dict[str, list[tuple[str, bool]]] = {}
    for parent, child, moving, _ in arm:
        children.setdefault(parent, []).append((child, moving))
    moving_depth: dict[str, int] = {}
    link = _root_link(root)
    stack = [(link, False)]
    while stack:  # iterative post-order: URDFs can be deep
        node, done = stack.pop()
        if done:
            moving_depth[node] = max(
                (moving_depth[c] + int(mv) for c, mv in children.get(node, [])), default=0
            )
        elif node not in moving_depth:
            stack.append((node, True))
            stack.extend((c, False) for c, _ in children.get(node, []))
    while True:
        moving = [(c, mv) for c, mv in children.get(link, []) if moving_depth[c] + int(mv) > 0]
        if not moving:
            break
        # the deepest moving subtree (the arm, not the wheels); ties: the first in the file
        link = max(moving, key=lambda cm: moving_depth[cm[0]] + int(cm[1]))[0]
    fixed: list[tuple[str, int]] = []  # fixed-attached descendants of the last link
    stack2 = [(link, 0)]
    while stack2:
        node, d = stack2.pop()
        for c, mv in children.get(node, []):
            if not mv:
                fixed.append((c, d + 1))
                stack2.append((c, d + 1))
    for hint in _TOOL_HINTS:
        for c, _ in fixed:
            if hint in c.lower() and c in frame_names:
                return c
    if fixed:  # the chain's end: its deepest fixed-attached link is the flange
        best = max(fixed, key=lambda t: t[1])[0]
        if best in frame_names:
            return best
    return link
