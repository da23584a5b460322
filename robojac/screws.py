"""The chapter's construction of the Jacobian from joint screws, independent of Pinocchio.

Section 6.6 builds the spatial Jacobian of a serial robot column by column: joint ``i`` with
unit axis ``v_i`` through the point ``u_i`` and pitch ``p_i`` contributes the instantaneous screw

    (v_i ; u_i x v_i + p_i / 2pi v_i)          rows (omega; s)

(pitch 0 for revolute and continuous joints), and a prismatic joint the screw ``(0 ; v_i)``.
``s`` is the velocity of the body point that is momentarily at the world origin, so the matrix
depends only on the joints between the root and the frame, not on the frame's origin.

Nothing here uses Pinocchio's kinematics: the joint tree (origins, axes, types, mimic tags) is
read from ``robot.urdf`` by yourdfpy, the forward kinematics is a numpy product of the joint
origins (yourdfpy composes each ``<origin xyz rpy>`` as ``Trans(xyz) Rz(yaw) Ry(pitch)
Rx(roll)``, the URDF convention) and joint motions (Rodrigues' formula), and only the *joint
table* of the :class:`~robojac.model.Robot` (names -> user degree-of-freedom indices) is shared.
Agreement with :func:`robojac.jacobian` is therefore evidence, not a tautology; the audit
(:mod:`robojac.audit`) relies on that.

Also here: the planar form of section 6.4 (columns ``(j_iy - y, x - j_ix)`` from the joint
positions) and the angular form of section 6.5 (columns = joint axes).

Multi-DoF joints follow Pinocchio's tangent convention so that the matrices are comparable: a
free-flyer (``load(..., floating_base=True)`` or a URDF ``floating`` joint) contributes six
columns, the body twist ``(v; omega)`` of its child link mapped to the world by the adjoint of
exercise 6.6; a URDF ``planar`` joint contributes three columns of its child link: the
translations along the plane axes ``e1``, ``e2`` and the rotation about the plane normal ``n``.

A URDF ``planar`` joint moves in the plane normal to its ``<axis>`` (the URDF specification;
the axis defaults to ``1 0 0`` like every joint's). :func:`planar_joint_rotation` names the
plane's axes ``(e1, e2, n)`` in the joint frame. Pinocchio 4.1 ignores the axis (its planar
joint always moves in its frame's xy plane), so :func:`robojac.load` rotates that joint's frame
by the same rotation; the construction here follows the specification and does not look at
Pinocchio's model, so the audit compares the two.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from robojac.exceptions import FrameNotFound, InvalidArgument, RobojacError, URDFError
from robojac.model import FREE_FLYER_NAME, JointPositions, Robot

__all__ = [
    "JointScrew",
    "adjoint_screw",
    "angular_jacobian",
    "joint_screws",
    "link_transforms",
    "planar_jacobian",
    "planar_joint_rotation",
    "rotation_about_axis",
    "screw_jacobian",
    "skew",
    "transform_frame_to_world",
]

_ONE_DOF = ("revolute", "continuous", "prismatic")
_AXIS_TOL = 1e-9  # [-] tolerance on unit-vector components for the planar form


# --------------------------------------------------------------------------------------------
# Small SE(3) helpers (numpy only)


def skew(w: np.ndarray) -> np.ndarray:
    """The 3x3 antisymmetric matrix ``[w]`` with ``[w] a = w x a`` (section 6.5, exercise 6.5).

    Args:
        w: (3,) vector.

    Returns:
        (3, 3) array.
    """
    x, y, z = (float(c) for c in np.asarray(w, dtype=float).reshape(3))
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation_about_axis(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix ``R(angle, axis)`` by Rodrigues' formula.

    Args:
        axis: (3,) unit axis.
        angle: rotation angle [rad].

    Returns:
        (3, 3) rotation matrix.
    """
    K = skew(axis)
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def planar_joint_rotation(axis: np.ndarray) -> np.ndarray:
    """The axes of a URDF planar joint's plane, in the joint frame.

    The plane is normal to the joint's axis ``n`` (URDF specification). Its first axis ``e1``
    is the projection onto the plane of the joint-frame axis that follows the one ``n`` is
    closest to (x -> y -> z -> x, ties to the first): axis ``z`` gives ``e1 = x``, axis ``x``
    gives ``e1 = y``, axis ``y`` gives ``e1 = z``; ``e2 = n x e1``. The joint's coordinates
    ``(x, y, theta)`` are the translations along ``e1``, ``e2`` and the rotation about ``n``.

    Args:
        axis: (3,) the joint's ``<axis>`` (any non-zero length).

    Returns:
        (3, 3) rotation ``[e1 e2 n]`` (columns); the identity for axis ``0 0 1``, the plane
        Pinocchio's planar joint moves in.

    Raises:
        URDFError: zero axis.
    """
    from robojac._ties import first_max_index

    a = np.asarray(axis, dtype=float).reshape(3)
    norm = float(np.linalg.norm(a))
    if not norm > 0 or not math.isfinite(norm):
        raise URDFError(f"a planar joint needs a non-zero axis, got {a.tolist()}")
    n = a / norm
    ref = np.eye(3)[(first_max_index(np.abs(n)) + 1) % 3]
    e1 = ref - (ref @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return np.column_stack([e1, e2, n])


def _exp_rotation_vector(r: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of the rotation vector ``r`` [rad] (angle |r| about r / |r|)."""
    angle = float(np.linalg.norm(r))
    if angle < 1e-12:
        return np.eye(3) + skew(r)
    return rotation_about_axis(np.asarray(r, dtype=float) / angle, angle)


def adjoint_screw(T: np.ndarray) -> np.ndarray:
    """The 6x6 matrix of exercise 6.6 that moves a screw ``(omega; s)`` by the rigid motion
    ``T = (R, t)``: ``[[R, 0], [[t] R, R]]``.

    Args:
        T: (4, 4) homogeneous transform.

    Returns:
        (6, 6) array acting on screws in the book's ``(omega; s)`` order.
    """
    R = T[:3, :3]
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    out[3:, :3] = skew(T[:3, 3]) @ R
    return out


def _translation(p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _rotation(R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


# --------------------------------------------------------------------------------------------
# The joint tree, read with yourdfpy


@dataclass(frozen=True)
class _TreeJoint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray  # (4, 4) T_parent_joint at zero motion
    axis: np.ndarray  # (3,) unit axis in the joint frame
    mimic: tuple[str, float, float] | None  # (leader, multiplier, offset)


@dataclass(frozen=True)
class _Tree:
    root: str
    links: tuple[str, ...]
    joints: dict[str, _TreeJoint]  # by joint name
    parent_joint: dict[str, str]  # child link -> joint name
    order: tuple[str, ...]  # joint names, parents before children


@lru_cache(maxsize=32)
def _tree(urdf: str) -> _Tree:
    """Parse the URDF text with yourdfpy (cached: audits call this thousands of times)."""
    import yourdfpy

    try:
        model = yourdfpy.URDF.load(
            io.BytesIO(urdf.encode("utf-8")),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises lxml and ValueError alike
        raise URDFError(f"yourdfpy could not read the URDF: {exc}") from None
    robot = model.robot
    joints: dict[str, _TreeJoint] = {}
    parent_joint: dict[str, str] = {}
    for j in robot.joints:
        axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
        norm = float(np.linalg.norm(axis))
        if j.type in _ONE_DOF and norm == 0.0:
            raise URDFError(f"joint {j.name!r} has a zero axis")
        mimic = None
        if j.mimic is not None:
            mimic = (str(j.mimic.joint), float(j.mimic.multiplier), float(j.mimic.offset))
        joints[j.name] = _TreeJoint(
            name=j.name,
            type=j.type,
            parent=j.parent,
            child=j.child,
            origin=np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float),
            axis=axis / norm if norm > 0 else axis,
            mimic=mimic,
        )
        parent_joint[j.child] = j.name
    links = tuple(link.name for link in robot.links)
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise URDFError(f"the URDF must have one root link, found {roots}")
    children: dict[str, list[str]] = {}
    for j in joints.values():
        children.setdefault(j.parent, []).append(j.name)
    order: list[str] = []
    stack = [roots[0]]
    while stack:  # iterative: URDFs can be deep
        link = stack.pop()
        for name in children.get(link, []):
            order.append(name)
            stack.append(joints[name].child)
    return _Tree(roots[0], links, joints, parent_joint, tuple(order))


# --------------------------------------------------------------------------------------------
# Forward kinematics


@dataclass(frozen=True)
class _State:
    """Everything the constructions need at one configuration."""

    T_world_link: dict[str, np.ndarray]  # link -> (4, 4)
    columns: dict[str, np.ndarray]  # moving joint -> (6, n) screws (omega; s), own motion
    target: dict[str, tuple[int, float]]  # moving joint -> (first user dof, multiplier)


def _joint_values(robot: Robot, q: JointPositions, tree: _Tree) -> tuple[dict, dict]:
    """User joint positions -> {joint: its own values} and {joint: (user dof, multiplier)}."""
    theta = robot.as_array(q)
    dof_of = {j.name: j for j in robot.joints}
    values: dict[str, np.ndarray] = {}
    target: dict[str, tuple[int, float]] = {}
    moving = [name for name in tree.order if tree.joints[name].type != "fixed"]
    if robot.floating_base:
        moving = [FREE_FLYER_NAME, *moving]
    for name in moving:
        tj = tree.joints.get(name)
        if tj is not None and tj.mimic is not None:
            leader_name, multiplier, offset = tj.mimic
            leader = dof_of.get(leader_name)
            if leader is None or leader.dof_index is None:
                raise URDFError(f"mimic joint {name!r} follows {leader_name!r}, which has no DoF")
            values[name] = np.array([multiplier * theta[leader.dof_index] + offset])
            target[name] = (leader.dof_index, multiplier)
            continue
        j = dof_of.get(name)
        if j is None or j.dof_index is None:
            raise RobojacError(
                f"joint {name!r} of the URDF is not in robot {robot.name!r}'s joint table"
            )
        values[name] = theta[j.dof_index : j.dof_index + j.nv]
        target[name] = (j.dof_index, 1.0)
    return values, target


def _motion(kind: str, axis: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(4, 4) motion of a joint in its own frame for its values ``x``."""
    if kind in ("revolute", "continuous"):
        return _rotation(rotation_about_axis(axis, float(x[0])))
    if kind == "prismatic":
        return _translation(axis * float(x[0]))
    if kind == "floating":  # user coordinates: translation [m], rotation vector [rad]
        T = _rotation(_exp_rotation_vector(x[3:6]))
        T[:3, 3] = x[:3]
        return T
    if kind == "planar":  # (x, y, theta): along e1, e2 and about the axis n (URDF)
        E = planar_joint_rotation(axis)
        T = _rotation(rotation_about_axis(E[:, 2], float(x[2])))
        T[:3, 3] = E[:, 0] * float(x[0]) + E[:, 1] * float(x[1])
        return T
    raise URDFError(f"unknown joint type {kind!r}")


def _local_basis(kind: str, axis: np.ndarray | None = None) -> np.ndarray:
    """(6, n) tangent basis of a multi-DoF joint as screws (omega; s) in its child frame."""
    if kind == "floating":  # Pinocchio's free-flyer velocity: (v_local, omega_local)
        B = np.zeros((6, 6))
        B[3:, :3] = np.eye(3)
        B[:3, 3:] = np.eye(3)
        return B
    # planar: translations along e1, e2 and the rotation about n, all fixed in the child frame
    # (the joint's motion turns about n and keeps the plane)
    E = planar_joint_rotation(axis)
    B = np.zeros((6, 3))
    B[3:, 0] = E[:, 0]
    B[3:, 1] = E[:, 1]
    B[:3, 2] = E[:, 2]
    return B


def _state(robot: Robot, q: JointPositions) -> _State:
    tree = _tree(robot.urdf)
    values, target = _joint_values(robot, q, tree)
    T_world: dict[str, np.ndarray] = {}
    columns: dict[str, np.ndarray] = {}
    if robot.floating_base:
        base = _motion("floating", np.zeros(3), values[FREE_FLYER_NAME])
        T_world[tree.root] = base
        columns[FREE_FLYER_NAME] = adjoint_screw(base) @ _local_basis("floating")
    else:
        T_world[tree.root] = np.eye(4)
    for name in tree.order:
        j = tree.joints[name]
        T_joint = T_world[j.parent] @ j.origin  # joint frame at zero motion
        if j.type == "fixed":
            T_world[j.child] = T_joint
            continue
        T_child = T_joint @ _motion(j.type, j.axis, values[name])
        T_world[j.child] = T_child
        if j.type in _ONE_DOF:
            # the joint's own motion leaves its axis fixed, so either frame gives v_i and u_i
            v = T_child[:3, :3] @ j.axis
            u = T_child[:3, 3]
            if j.type == "prismatic":
                col = np.concatenate([np.zeros(3), v])
            else:
                col = np.concatenate([v, np.cross(u, v)])  # pitch 0
            columns[name] = col.reshape(6, 1)
        else:
            columns[name] = adjoint_screw(T_child) @ _local_basis(j.type, j.axis)
    return _State(T_world, columns, target)


def link_transforms(robot: Robot, q: JointPositions) -> dict[str, np.ndarray]:
    """Forward kinematics of every link, computed with numpy from the URDF origins.

    Args:
        robot: the robot (its ``urdf`` text and joint table are used, not Pinocchio).
        q: user joint positions (dof,) or a dict keyed by joint name.

    Returns:
        ``{link name: T_world_link}``, each a (4, 4) homogeneous transform [m].
    """
    return dict(_state(robot, q).T_world_link)


def _frame_link(robot: Robot, frame: str | None) -> tuple[str, str | None]:
    """Frame name -> (name, the link whose pose it has), None for the world frame.

    Pinocchio names its frames after links (body frames) and joints; the frame of a joint (moving
    or fixed) sits at the joint origin moved by the joint, which is its child link's frame.
    """
    name = robot.tool_frame if frame is None else frame
    robot.frame_id(name)  # unknown names raise FrameNotFound with close matches
    tree = _tree(robot.urdf)
    if name in tree.links:
        return name, name
    if name in tree.joints:
        return name, tree.joints[name].child
    if name == FREE_FLYER_NAME and robot.floating_base:
        return name, tree.root
    if name == "universe":
        return name, None
    raise FrameNotFound(name, robot.name, [*tree.links, *tree.joints])


def transform_frame_to_world(
    robot: Robot, q: JointPositions, frame: str | None = None
) -> np.ndarray:
    """Pose of a frame (default: the tool) by the numpy forward kinematics.

    Returns:
        (4, 4) homogeneous transform T_world_frame [m].
    """
    _, link = _frame_link(robot, frame)
    if link is None:
        return np.eye(4)
    return _state(robot, q).T_world_link[link].copy()


def _chain(robot: Robot, link: str | None) -> list[str]:
    """Moving joints between the root and ``link``, root first."""
    if link is None:
        return []
    tree = _tree(robot.urdf)
    out = []
    while link in tree.parent_joint:
        j = tree.joints[tree.parent_joint[link]]
        if j.type != "fixed":
            out.append(j.name)
        link = j.parent
    if robot.floating_base:
        out.append(FREE_FLYER_NAME)
    return out[::-1]


# --------------------------------------------------------------------------------------------
# Joint screws and the three Jacobian forms


@dataclass(frozen=True)
class JointScrew:
    """The instantaneous screw(s) of one moving joint at a configuration (section 6.6).

    Attributes:
        name: joint name.
        type: ``revolute``, ``continuous``, ``prismatic``, ``floating`` or ``planar``.
        axis: (3,) unit axis ``v_i`` in world axes; None for multi-DoF joints.
        point: (3,) point ``u_i`` on the axis [m] (the joint origin); None for multi-DoF joints.
        pitch: ``p_i`` [m per turn]: 0 for revolute and continuous joints, ``inf`` for prismatic
            ones (a pure translation); None for multi-DoF joints.
        screws: (6, n) the joint's own unit-rate screws ``(omega; s)`` [rad/s; m/s], one column
            per joint DoF (1 for revolute, continuous and prismatic joints).
        dof_index: the user degree of freedom this joint's first column adds to.
        multiplier: the factor it adds with (the mimic multiplier, 1 for independent joints).
        leader: the leader joint of a mimic follower, else None.
    """

    name: str
    type: str
    axis: np.ndarray | None
    point: np.ndarray | None
    pitch: float | None
    screws: np.ndarray
    dof_index: int
    multiplier: float = 1.0
    leader: str | None = None

    @property
    def screw(self) -> np.ndarray:
        """(6,) the screw of a one-DoF joint."""
        if self.screws.shape[1] != 1:
            raise InvalidArgument(f"joint {self.name!r} ({self.type}) has several screws")
        return self.screws[:, 0]

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "type": self.type,
            "axis": None if self.axis is None else self.axis.tolist(),
            "point": None if self.point is None else self.point.tolist(),
            "pitch": None if self.pitch is None or math.isinf(self.pitch) else self.pitch,
            "screws": self.screws.T.tolist(),
            "dof_index": self.dof_index,
            "multiplier": self.multiplier,
            "leader": self.leader,
        }


def _joint_screw(robot: Robot, state: _State, name: str) -> JointScrew:
    tree = _tree(robot.urdf)
    cols = state.columns[name]
    dof, mult = state.target[name]
    tj = tree.joints.get(name)
    kind = "floating" if tj is None else tj.type
    leader = tj.mimic[0] if tj is not None and tj.mimic is not None else None
    if kind in _ONE_DOF:
        T_child = state.T_world_link[tj.child]
        axis = T_child[:3, :3] @ tj.axis
        point = T_child[:3, 3].copy()
        pitch = math.inf if kind == "prismatic" else 0.0
    else:
        axis = point = pitch = None
    return JointScrew(name, kind, axis, point, pitch, cols.copy(), dof, mult, leader)


def joint_screws(robot: Robot, q: JointPositions) -> tuple[JointScrew, ...]:
    """The screw of every moving joint at ``q``, in URDF tree order (a free-flyer first).

    Args:
        robot: the robot.
        q: user joint positions (dof,) or a dict keyed by joint name.

    Returns:
        One :class:`JointScrew` per moving joint, mimic followers included.
    """
    state = _state(robot, q)
    names = [FREE_FLYER_NAME] if robot.floating_base else []
    names += [n for n in _tree(robot.urdf).order if n in state.columns]
    return tuple(_joint_screw(robot, state, n) for n in names)


def _assemble(robot: Robot, state: _State, chain: list[str]) -> np.ndarray:
    J = np.zeros((6, robot.dof))  # (6, dof) rows (omega; s)
    for name in chain:
        cols = state.columns[name]
        dof, mult = state.target[name]
        J[:, dof : dof + cols.shape[1]] += mult * cols
    return J


def screw_jacobian(robot: Robot, q: JointPositions, frame: str | None = None) -> np.ndarray:
    """The chapter's spatial Jacobian (section 6.6) of ``frame``, built from joint screws.

    Column ``k`` is the sum of the screws ``(v_i ; u_i x v_i + p_i/2pi v_i)`` (``(0 ; v_i)`` for
    prismatic joints) of the joints between the root and ``frame`` that user DoF ``k`` drives, a
    mimic follower's screw counted with its multiplier in its leader's column. Computed with
    numpy from the URDF, never with Pinocchio's kinematics; it equals
    ``robojac.jacobian(robot, q, frame, "screw")``.

    Args:
        robot: the robot.
        q: user joint positions (dof,) or a dict keyed by joint name.
        frame: a Pinocchio frame name (a link or joint name); default ``robot.tool_frame``.

    Returns:
        (6, dof) array, rows ``(omega; s)`` [rad/s; m/s per unit joint rate].

    Raises:
        FrameNotFound: unknown frame (the message lists close matches).
        InvalidConfiguration: bad joint positions.
    """
    _, link = _frame_link(robot, frame)
    state = _state(robot, q)
    return _assemble(robot, state, _chain(robot, link))


def angular_jacobian(robot: Robot, q: JointPositions, frame: str | None = None) -> np.ndarray:
    """The angular-velocity Jacobian of section 6.5: the columns are the joint axes.

    A revolute or continuous joint between the root and ``frame`` adds its world axis ``v_i``
    (times its mimic multiplier) to its column; prismatic joints add nothing. A free-flyer's
    rotation columns are the base axes.

    Returns:
        (3, dof) array, rows ``(wx, wy, wz)`` [rad/s per unit joint rate].
    """
    _, link = _frame_link(robot, frame)
    state = _state(robot, q)
    J = np.zeros((3, robot.dof))
    for name in _chain(robot, link):
        s = _joint_screw(robot, state, name)
        if s.type in ("revolute", "continuous"):
            J[:, s.dof_index] += s.multiplier * s.axis
        elif s.type in ("floating", "planar"):
            J[:, s.dof_index : s.dof_index + s.screws.shape[1]] += s.screws[:3]
    return J


def planar_jacobian(robot: Robot, q: JointPositions, frame: str | None = None) -> np.ndarray:
    """The planar Jacobian of section 6.4 from the joint positions.

    For a robot moving in the xy plane, a revolute joint at ``j_i`` with axis ``+z`` moves the
    frame origin ``(x, y)`` with velocity ``(j_iy - y, x - j_ix)`` per unit rate (negated for an
    axis ``-z``); a prismatic joint along an in-plane axis ``(alpha, beta)`` contributes
    ``(alpha, beta)`` (exercise 6.3(i)).

    Returns:
        (2, dof) array, rows ``(vx, vy)`` [m/s per unit joint rate]: the first two rows of the
        ``local_world_aligned`` Jacobian.

    Raises:
        InvalidArgument: a joint of the chain does not keep the motion in the xy plane (a
            revolute axis other than +-z, a prismatic axis out of the plane, a multi-DoF joint).
    """
    name, link = _frame_link(robot, frame)
    state = _state(robot, q)
    origin = np.zeros(3) if link is None else state.T_world_link[link][:3, 3]
    x, y = float(origin[0]), float(origin[1])
    J = np.zeros((2, robot.dof))
    for jn in _chain(robot, link):
        s = _joint_screw(robot, state, jn)
        if s.type in ("revolute", "continuous") and abs(abs(s.axis[2]) - 1.0) < _AXIS_TOL:
            sign = 1.0 if s.axis[2] > 0 else -1.0
            col = sign * np.array([s.point[1] - y, x - s.point[0]])
        elif s.type == "prismatic" and abs(s.axis[2]) < _AXIS_TOL:
            col = s.axis[:2]
        else:
            axis = "-" if s.axis is None else ", ".join(f"{a:.4g}" for a in s.axis)
            raise InvalidArgument(
                f"planar_jacobian: joint {jn!r} ({s.type}, world axis ({axis})) of robot "
                f"{robot.name!r} moves frame {name!r} out of the xy plane; the planar form of "
                "section 6.4 needs revolute joints about z and prismatic joints in the plane"
            )
        J[:, s.dof_index] += s.multiplier * col
    return J
