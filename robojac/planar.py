"""Planar mechanisms: robots whose joints keep a frame moving in one plane.

A fixed-base chain is *planar* for a frame when every joint that moves the frame keeps it in one
plane: all revolute (and continuous) axes are parallel, every prismatic axis lies in the plane
normal to them, and every URDF ``planar`` joint moves in that plane. The property holds at every
configuration as soon as it holds at one (turning about parallel axes and sliding in the plane
keep the axes parallel and in the plane), so :func:`detect_plane` checks the joint axes at the
zero configuration, with an angular tolerance (URDFs round pi/2).

Such a frame has three task coordinates at most: two in-plane translations and the rotation
about the normal. The analyses (:func:`robojac.singularity`, :func:`robojac.propagate_errors`,
:func:`robojac.sweep.sweep`, the report and IK) use them by default, expressed in the plane:
``x, y, rz`` when the mechanism has at least three degrees of freedom that move the frame,
``x, y`` (its position) when it has fewer. With all six rows a planar 2R arm is never "singular"
(rank 2 of 2), although stretched out it cannot move along itself.

API:

* :func:`detect_plane` ``(robot, frame=None, *, tol=1e-6) -> Plane | None`` (cached per robot);
  ``Plane.task`` / ``Plane.world_axes()`` name its task. :func:`robojac.singularity.task_for`
  turns it into the rows every analysis uses.
* :func:`default_ik_axes` ``(robot, frame=None, positions=None, rotations=None,
  has_rotation=True) -> str | None``: the IK task rows (world axes ``x y z rx ry rz``) that pin
  a planar mechanism's frame down in its plane; None for a non-planar robot or a target off
  the plane.
* :func:`planar_note` ``(plane, task=None) -> str``: the line human output prints.
* :func:`square_ik_axes` ``(robot, frame=None, *, has_rotation=True) -> str | None``: task rows
  with as many axes as degrees of freedom whose Jacobian has full rank, when there are.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robojac._ties import first_max_index
from robojac.model import Robot

__all__ = ["Plane", "default_ik_axes", "detect_plane", "planar_note", "square_ik_axes"]

DEFAULT_PLANE_TOL = 1e-6
"""[rad] angular tolerance of the planarity test (a URDF's rounded pi/2 is off by ~1e-9)."""

_WORLD = "xyz"


@dataclass(frozen=True)
class Plane:
    """The plane a planar mechanism moves its frame in.

    Attributes:
        frame: the frame whose motion was tested.
        normal: (3,) unit normal, world axes (the first revolute axis, else the cross product
            of the first two prismatic axes).
        axes: (3, 3) columns ``e1, e2, n``: in-plane axes and the normal, world axes (right
            handed). When the normal is along a world axis (within the tolerance) these are
            world axes: ``x, y, z`` for a normal along +-z, ``y, z, x`` along +-x, ``z, x, y``
            along +-y.
        aligned: index (0, 1, 2) of the world axis the normal is along, or None.
        point: (3,) the frame's origin at the zero configuration [m]: the plane is the one
            through it.
        joints: names of the joints that move the frame (its path in the tree).
        dof: number of degrees of freedom that move the frame: the path's, and for a closed
            chain at most the mechanism's mobility (``robot.loops.mobility``).
        rotation: (3, 3) the frame's orientation at the zero configuration (every reachable
            orientation is this one turned about the normal).
    """

    frame: str
    normal: np.ndarray
    axes: np.ndarray
    aligned: int | None
    point: np.ndarray
    joints: tuple[str, ...]
    dof: int
    rotation: np.ndarray

    @property
    def task(self) -> tuple[str, ...]:
        """The planar task: ``("x", "y", "rz")`` for three or more degrees of freedom, else
        ``("x", "y")`` (in the plane's own axes ``e1, e2, n``)."""
        return ("x", "y", "rz") if self.dof >= 3 else ("x", "y")

    def world_axes(self) -> tuple[str, ...] | None:
        """The task as world axis names when the plane is aligned (``x, y, rz`` for the xy
        plane, ``y, z, rx`` for yz, ``z, x, ry`` for zx), else None."""
        if self.aligned is None:
            return None
        a = self.aligned
        names = (_WORLD[(a + 1) % 3], _WORLD[(a + 2) % 3], "r" + _WORLD[a])
        return names[: len(self.task)]

    def describe(self) -> str:
        """The plane in words, e.g. ``"the xy plane (z = 0 m)"``."""
        if self.aligned is not None:
            a = self.aligned
            name = _WORLD[(a + 1) % 3] + _WORLD[(a + 2) % 3]
            if name == "zx":
                name = "xz"
            offset = float(self.point[a])
            offset = 0.0 if abs(offset) < 1e-12 else offset
            return f"the {name} plane ({_WORLD[a]} = {offset:.4g} m)"
        n = ", ".join(f"{v:.4g}" for v in self.normal)
        p = ", ".join(f"{0.0 if abs(v) < 1e-12 else v:.4g}" for v in self.point)
        return f"the plane through ({p}) m with normal ({n})"

    def to_dict(self) -> dict:
        return {
            "frame": self.frame,
            "normal": self.normal.tolist(),
            "axes": {
                "e1": self.axes[:, 0].tolist(),
                "e2": self.axes[:, 1].tolist(),
                "n": self.axes[:, 2].tolist(),
            },
            "aligned": None if self.aligned is None else _WORLD[self.aligned],
            "point": self.point.tolist(),
            "joints": list(self.joints),
            "dof": self.dof,
            "task": list(self.task),
            "description": self.describe(),
        }


def detect_plane(
    robot: Robot, frame: str | None = None, *, tol: float = DEFAULT_PLANE_TOL
) -> Plane | None:
    """The plane ``frame`` moves in, if the joints that move it keep it in one.

    Args:
        robot: the robot (a floating base is never planar).
        frame: the frame (default: the tool).
        tol: angular tolerance [rad] on parallel and perpendicular axes.

    Returns:
        A :class:`Plane`, or None when the robot is not planar for this frame (or nothing
        moves it, or its joints do not fix a plane: a single prismatic joint).
    """
    fid = robot.frame_id(frame)
    loops = getattr(robot, "loops", None)  # set after the tree is built: part of the key
    key = (id(robot), fid, float(tol), None if loops is None else int(loops.mobility))
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is robot:  # IK calls this once per solve: keep it cheap
        return hit[1]
    plane = _detect_plane(robot, fid, tol)
    _CACHE[key] = (weakref.ref(robot, lambda _, key=key: _CACHE.pop(key, None)), plane)
    return plane


_CACHE: dict[tuple[int, int, float, int | None], tuple[weakref.ref, Plane | None]] = {}


def _detect_plane(robot: Robot, fid: int, tol: float) -> Plane | None:
    if robot.floating_base:
        return None
    model = robot.model
    support = set(model.supports[model.frames[fid].parentJoint])
    chain = [j for j in robot.joints if j.pin_id in support]
    if not chain:
        return None
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.to_pinocchio(np.zeros(robot.dof)))
    turning: list[np.ndarray] = []  # revolute axes and planar-joint normals, world
    sliding: list[np.ndarray] = []  # prismatic axes, world
    for j in chain:
        R = data.oMi[j.pin_id].rotation
        if j.type in ("revolute", "continuous"):
            turning.append(R @ j.axis)
        elif j.type == "prismatic":
            sliding.append(R @ j.axis)
        elif j.type == "planar":  # robojac builds it in its joint frame's xy plane
            turning.append(R[:, 2].copy())
        else:
            return None
    if turning:
        normal = turning[0] / np.linalg.norm(turning[0])
    else:
        normal = None
        for a in sliding[1:]:
            c = np.cross(sliding[0], a)
            if np.linalg.norm(c) > tol:
                normal = c / np.linalg.norm(c)
                break
        if normal is None:
            return None
    if any(np.linalg.norm(np.cross(normal, v / np.linalg.norm(v))) > tol for v in turning):
        return None
    if any(abs(float(normal @ v) / np.linalg.norm(v)) > tol for v in sliding):
        return None
    dofs = set()
    for j in chain:
        if j.mimic is not None:
            leader = next(k for k in robot.joints if k.name == j.mimic.leader)
            dofs.add(leader.dof_index)
        else:
            dofs.update(range(j.dof_index, j.dof_index + j.nv))
    dof = len(dofs)
    loops = getattr(robot, "loops", None)
    if loops is not None:
        # a closed chain: the loops tie the path's joints to the rest of the mechanism, so the
        # frame has at most the mechanism's mobility (a five-bar's tool on a 3-joint path
        # still has 2 degrees of freedom: task x, y)
        dof = min(dof, int(loops.mobility))
    k = first_max_index(np.abs(normal))
    aligned = k if abs(abs(float(normal[k])) - 1.0) <= tol * tol else None
    if aligned is not None:
        axes = np.eye(3)[:, [(k + 1) % 3, (k + 2) % 3, k]]
    else:
        from robojac.screws import planar_joint_rotation

        axes = planar_joint_rotation(normal)
    arrays = {
        "normal": normal + 0.0,
        "axes": axes,
        "point": data.oMf[fid].translation.copy(),
        "rotation": data.oMf[fid].rotation.copy(),
    }
    for a in arrays.values():  # shared by every caller (cached)
        a.flags.writeable = False
    return Plane(
        frame=model.frames[fid].name,
        aligned=aligned,
        joints=tuple(j.name for j in chain),
        dof=dof,
        **arrays,
    )


def default_ik_axes(
    robot: Robot,
    frame: str | None = None,
    positions: np.ndarray | None = None,
    rotations: np.ndarray | None = None,
    has_rotation: bool = True,
) -> str | None:
    """IK's default task axes for a planar mechanism (None for any other robot, and when a
    target given in ``positions`` (N, 3) [m] / ``rotations`` (N, 3, 3) lies off the plane:
    the full task then reports it unreachable). ``rotations`` count only with
    ``has_rotation``.

    IK measures its residual in world axes. For a plane along a world axis these are the
    plane's own rows (``x,y,rz`` for the xy plane; ``x,y`` for fewer than three degrees of
    freedom or a target without rotation). For a tilted plane the position rows are the two
    world axes other than the one closest to the normal (the frame stays in the plane, so they
    fix its position there) and the rotation row the one closest to it.
    """
    plane = detect_plane(robot, frame)
    if plane is None:
        return None
    if positions is not None:  # vectorised: a batch may hold many targets
        tol = 1e-6
        P = np.asarray(positions, dtype=float).reshape(-1, 3)
        if np.any(np.abs((P - plane.point) @ plane.normal) > tol):
            return None
        if rotations is not None and has_rotation:
            R = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
            turned_n = R @ (plane.rotation.T @ plane.normal)  # (N, 3)
            if np.any(np.linalg.norm(turned_n - plane.normal, axis=1) > tol):
                return None
    k = plane.aligned if plane.aligned is not None else first_max_index(np.abs(plane.normal))
    position = [_WORLD[i] for i in range(3) if i != k]
    if plane.aligned is not None:
        position = [_WORLD[(k + 1) % 3], _WORLD[(k + 2) % 3]]
    if plane.dof >= 3 and has_rotation:
        return ",".join([*position, "r" + _WORLD[k]])
    return ",".join(position)


def square_ik_axes(
    robot: Robot, frame: str | None = None, *, has_rotation: bool = True
) -> str | None:
    """Task axes with as many rows as ``robot.dof`` whose Jacobian has full rank at generic
    configurations (so that a Newton step is well posed), or None.

    Candidates, first match wins: the planar task of a planar mechanism, ``x,y,z``,
    ``rx,ry,rz`` (three degrees of freedom), all six (six); candidates with rotation rows
    only when ``has_rotation``. Full rank is tested at three seeded random configurations.
    """
    from robojac.jacobian import jacobian
    from robojac.singularity import task_rows

    dof = robot.dof
    candidates = []
    planar = default_ik_axes(robot, frame, has_rotation=has_rotation)
    if planar is not None:
        candidates.append(planar)
    candidates += {3: ["x,y,z", "rx,ry,rz"], 6: ["x,y,z,rx,ry,rz"]}.get(dof, [])
    Q = robot.random_configurations(3, np.random.default_rng(0))
    for axes in candidates:
        names = axes.split(",")
        if len(names) != dof or (not has_rotation and any(a[0] == "r" for a in names)):
            continue
        rows, _ = task_rows("local_world_aligned", names)
        for q in Q:
            s = np.linalg.svd(jacobian(robot, q, frame)[rows], compute_uv=False)
            if s.size and s[-1] > 1e-9 * s[0]:
                return axes
    return None


def planar_note(plane: Plane, task: Sequence[str] | None = None) -> str:
    """One line for human output: the mechanism is planar and its planar task is analysed
    (``task``: the axes used instead, e.g. IK's world rows)."""
    names = plane.world_axes() if task is None else tuple(task)
    if names is None:
        e1, e2 = (", ".join(f"{v:.3g}" for v in plane.axes[:, i]) for i in range(2))
        task = f"u = ({e1}), v = ({e2})" + (", rotation about n" if len(plane.task) == 3 else "")
    else:
        task = ", ".join(names)
    return (
        f"planar mechanism: {plane.frame} moves in {plane.describe()}; analysed in that plane "
        f"({task}; {plane.dof} degree{'s' if plane.dof != 1 else ''} of freedom); --axes all "
        "for all six rows"
    )
